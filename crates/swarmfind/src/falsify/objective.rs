//! What a falsification minimises: a gap between bodies over the whole run,
//! negative for a contact.

use std::fmt;
use std::str::FromStr;

use crate::record::Summary;
use crate::scenario::Scenario;

/// The objective of a falsification: the quantity the search drives down. Each
/// is a gap in metres over the whole run, negative for a contact, computed from
/// the run's `summary.json` and the scenario's radii alone, so that a run of the
/// counterexample file gives it back to the bit.
///
/// The gaps use the robots' largest radii: the robot gap is the smallest centre
/// distance minus the sum of the two largest radii, the obstacle gap the smallest
/// centre-to-surface distance minus the largest radius. With one radius for
/// every robot (the default) they are exact; with mixed radii they are a lower
/// bound, so a negative value is then a possible contact, not a certain one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Objective {
    /// The smaller of the robot gap and the obstacle gap (the default).
    #[default]
    Clearance,
    /// The smallest gap between two robots.
    ClosestPair,
    /// The smallest gap between a robot and an obstacle.
    ClosestObstacle,
}

impl Objective {
    /// Every objective, in the order the documentation lists them.
    pub const ALL: [Objective; 3] = [Objective::Clearance, Objective::ClosestPair, Objective::ClosestObstacle];

    /// Its name in a falsification file.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Clearance => "clearance",
            Objective::ClosestPair => "closest_pair",
            Objective::ClosestObstacle => "closest_obstacle",
        }
    }

    /// The objective of a run of `scenario` that ended with `summary`; `INFINITY`
    /// when the run has no such gap (a lone robot, no obstacle).
    pub fn value(self, scenario: &Scenario, summary: &Summary) -> f64 {
        let (robot, obstacle) = gaps(scenario, summary.min_robot_distance, summary.min_obstacle_distance);
        match self {
            Objective::Clearance => robot.min(obstacle),
            Objective::ClosestPair => robot,
            Objective::ClosestObstacle => obstacle,
        }
    }
}

/// The robot gap and the obstacle gap from the smallest distances of a run.
pub(super) fn gaps(scenario: &Scenario, min_robot: Option<f64>, min_obstacle: Option<f64>) -> (f64, f64) {
    let (mut r1, mut r2) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for r in scenario.robots.iter().map(|r| r.radius) {
        if r > r1 {
            r2 = r1;
            r1 = r;
        } else if r > r2 {
            r2 = r;
        }
    }
    let finite = |x: Option<f64>| x.filter(|d| d.is_finite());
    let robot = match finite(min_robot) {
        Some(d) if r2.is_finite() => d - (r1 + r2),
        _ => f64::INFINITY,
    };
    let obstacle = match finite(min_obstacle) {
        Some(d) if r1.is_finite() => d - r1,
        _ => f64::INFINITY,
    };
    (robot, obstacle)
}

impl fmt::Display for Objective {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Objective {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Objective::ALL.into_iter().find(|o| o.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Objective::ALL.iter().map(|o| o.name()).collect();
            format!("unknown objective `{s}`; allowed: {}", names.join(", "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(radii: &[f64]) -> Scenario {
        let mut text = String::from("duration = 1.0\n[target]\nkind = \"linear\"\np0 = [0.0, 0.0]\n");
        for (i, r) in radii.iter().enumerate() {
            text.push_str(&format!("[[robots]]\nposition = [{}.0, 0.0]\nradius = {r}\n", 10 * i));
        }
        Scenario::from_toml(&text, "t.toml").unwrap()
    }

    #[test]
    fn gaps_subtract_the_largest_radii() {
        let s = scenario(&[1.0, 0.5, 2.0]);
        assert_eq!(gaps(&s, Some(10.0), Some(4.0)), (10.0 - 3.0, 4.0 - 2.0));
        assert_eq!(gaps(&s, None, Some(f64::INFINITY)), (f64::INFINITY, f64::INFINITY));
        let s = scenario(&[1.0, 1.0]);
        assert_eq!(gaps(&s, Some(1.5), None), (-0.5, f64::INFINITY));
        // No pair or obstacle distance known: no gap.
        assert_eq!(gaps(&s, Some(f64::INFINITY), Some(3.0)), (f64::INFINITY, 2.0));
    }

    #[test]
    fn names_parse_back() {
        for o in Objective::ALL {
            assert_eq!(o.name().parse::<Objective>(), Ok(o));
        }
        let e = "gap".parse::<Objective>().unwrap_err();
        assert!(e.contains("clearance, closest_pair, closest_obstacle"), "{e}");
    }
}
