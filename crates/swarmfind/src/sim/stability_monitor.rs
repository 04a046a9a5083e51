//! The stability monitor of a run: the stability bound of the paper's force
//! laws ([`crate::scenario::stability_bound`]) evaluated on the live state,
//! step by step, at the closest robot pair and the closest obstacle approach;
//! the first departure becomes `summary.unstable_since` (docs/RELIABILITY.md,
//! "Stability bound").

use std::fmt;

use nalgebra::Vector2;

use crate::control::Sensing;
use crate::model::{LinkParams, ObstacleParams, Params};
use crate::scenario::Scenario;
use crate::scenario::stability_bound::{dt_max, lightest_mass, link_stiffness, obstacle_stiffness, spectral_radius};

/// The two bodies of the closest approach where a run left the stability bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Approach {
    /// Two robots (`a < b`), under the link term.
    Robots {
        /// The lower robot index.
        a: usize,
        /// The higher robot index.
        b: usize,
    },
    /// A robot and an obstacle, under the obstacle term.
    Obstacle {
        /// The robot.
        robot: usize,
        /// The obstacle.
        obstacle: usize,
    },
}

impl fmt::Display for Approach {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Approach::Robots { a, b } => write!(f, "robots {a} and {b}"),
            Approach::Obstacle { robot, obstacle } => write!(f, "robot {robot} and obstacle {obstacle}"),
        }
    }
}

/// Which of the scheme's two stability conditions ([`crate::scenario::stability_bound`]) the closest approach broke.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Cause {
    /// Condition 1: `dt` above [`dt_max`] at that distance (the step-to-step flip).
    Flip,
    /// Condition 2: the held force's energy gain outweighs the damping there, and a
    /// perturbation of the closest approach's mode has grown by this factor
    /// (at least [`GROWTH_LIMIT`]) over the steps since it last decayed.
    Growth(f64),
}

/// The growth factor of condition 2 at which [`StabilityMonitor`] reports a
/// departure: 10. (Measured, docs/RELIABILITY.md: the no-contact regime at dt
/// 0.01 peaks below 1.7, a collapsing lattice passes 10 ten seconds before its
/// first contact.)
pub const GROWTH_LIMIT: f64 = 10.0;

/// The first instant a run left the stability bound.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Departure {
    /// Simulated time, s.
    pub t: f64,
    /// Which pair.
    pub approach: Approach,
    /// Their distance, m (centre to centre, or centre to surface).
    pub distance: f64,
    /// The largest step the broken condition allows at that distance, s: [`dt_max`]
    /// for [`Cause::Flip`], the smaller of both conditions' bounds for [`Cause::Growth`].
    pub dt_allowed: f64,
    /// The run's step, s.
    pub dt: f64,
    /// Which condition.
    pub cause: Cause,
}

impl fmt::Display for Departure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let term = match self.approach {
            Approach::Robots { .. } => "link term (eq. 15)",
            Approach::Obstacle { .. } => "obstacle term (eq. 19)",
        };
        write!(
            f,
            "at t = {} s the run left the stability bound: {} are {:.4} m apart, where the {term} \
             allows dt < {:.4} s, and dt = {} s",
            self.t, self.approach, self.distance, self.dt_allowed, self.dt
        )?;
        match self.cause {
            Cause::Flip => write!(f, " (the step-to-step flip)")?,
            Cause::Growth(g) => write!(f, " (a perturbation there has grown {g:.1}-fold)")?,
        }
        write!(
            f,
            "; the run goes on, but it is likely no longer physically meaningful (see docs/RELIABILITY.md)"
        )
    }
}

/// One closest approach: which, how far, the stiffness and damping of its mode.
struct Candidate {
    distance: f64,
    w2: f64,
    g: f64,
    which: usize,
}

/// Checks, step by step, the closest robot pair under the link term at its
/// distance and the closest obstacle approach under the obstacle term, with the
/// modes [`modes`](crate::scenario::stability_bound::modes) uses (a pair's relative coordinate, the lightest robot's mass,
/// free robots' damping), and keeps the first departure: `dt` above [`dt_max`]
/// there (condition 1), or a growth by [`GROWTH_LIMIT`] of the closest approach's
/// mode accumulated over consecutive steps from the per-step factor
/// [`spectral_radius`] (condition 2; the sum of its logarithms, floored at 0, so
/// that a close pass that separates again decays). It never stops a run.
#[derive(Debug, Clone)]
pub struct StabilityMonitor {
    link: LinkParams,
    obstacle: ObstacleParams,
    pair_damping: f64,
    obstacle_damping: f64,
    mass: f64,
    substeps: u32,
    dt: f64,
    growth: f64,
    departure: Option<Departure>,
}

impl StabilityMonitor {
    /// The monitor of a run of `s`: the bound of
    /// [`analyse`](crate::scenario::stability_bound::analyse), evaluated on the live state.
    pub fn for_scenario(s: &Scenario) -> Self {
        StabilityMonitor::new(&s.params, s.dt, s.substeps, lightest_mass(s))
    }

    /// A monitor for a run with these parameters, step, substeps and lightest robot mass.
    pub fn new(params: &Params, dt: f64, substeps: u32, mass: f64) -> Self {
        let individual = params.target.damping + params.vap.damping;
        StabilityMonitor {
            link: params.link.clone(),
            obstacle: params.obstacle.clone(),
            pair_damping: 2.0 * params.link.damping + individual,
            obstacle_damping: params.obstacle.damping + individual,
            mass,
            substeps,
            dt,
            growth: 0.0,
            departure: None,
        }
    }

    fn robot_mode(&self, d: f64) -> (f64, f64) {
        let m = self.mass;
        (2.0 * link_stiffness(d, &self.link) / m, self.pair_damping / m)
    }

    fn obstacle_mode(&self, d: f64) -> (f64, f64) {
        let m = self.mass;
        (obstacle_stiffness(d, &self.obstacle) / m, self.obstacle_damping / m)
    }

    /// The largest step for a robot pair at centre distance `d` by condition 1, s
    /// (`dt_max` of the first mode of [`modes`](crate::scenario::stability_bound::modes) there).
    pub fn robot_bound(&self, d: f64) -> f64 {
        let (w2, g) = self.robot_mode(d);
        dt_max(w2, g, self.substeps)
    }

    /// The largest step for a robot at surface distance `d` from an obstacle by condition 1, s.
    pub fn obstacle_bound(&self, d: f64) -> f64 {
        let (w2, g) = self.obstacle_mode(d);
        dt_max(w2, g, self.substeps)
    }

    /// The largest step at which a mode is stable by both conditions:
    /// `min(dt_max, 2 K g / ((K - 1) w2))` (condition 2 reads `G > W (K - 1) / (2 K)`).
    fn allowed(&self, w2: f64, g: f64) -> f64 {
        let k = self.substeps.max(1) as f64;
        let gain = if k > 1.0 && w2 > 0.0 {
            2.0 * k * g / ((k - 1.0) * w2)
        } else {
            f64::INFINITY
        };
        dt_max(w2, g, self.substeps).min(gain)
    }

    /// What the monitor has accumulated (the perturbation's log-growth and the
    /// departure, if any), for a checkpoint; the rest comes from the scenario.
    pub(crate) fn saved(&self) -> (f64, Option<Departure>) {
        (self.growth, self.departure)
    }

    /// Takes back what [`StabilityMonitor::saved`] gave.
    pub(crate) fn restore(&mut self, (growth, departure): (f64, Option<Departure>)) {
        self.growth = growth;
        self.departure = departure;
    }

    /// The first departure so far.
    pub fn departure(&self) -> Option<&Departure> {
        self.departure.as_ref()
    }

    /// Takes in the sensed state at time `t` (the closest pair from
    /// `sensing.closest_pair_sq`, the closest obstacle from its hits). Returns the
    /// departure if it happens at this call; after one, nothing more is checked.
    pub fn observe(&mut self, t: f64, positions: &[Vector2<f64>], sensing: &Sensing) -> Option<&Departure> {
        if self.departure.is_some() {
            return None;
        }
        let dr = sensing.closest_pair_sq.sqrt();
        let robots = dr.is_finite().then(|| {
            let (w2, g) = self.robot_mode(dr);
            Candidate {
                distance: dr,
                w2,
                g,
                which: usize::MAX,
            }
        });
        let obstacle = sensing
            .obstacles
            .hits
            .iter()
            .enumerate()
            .min_by(|x, y| x.1.distance.total_cmp(&y.1.distance))
            .map(|(k, hit)| {
                let (w2, g) = self.obstacle_mode(hit.distance);
                Candidate {
                    distance: hit.distance,
                    w2,
                    g,
                    which: k,
                }
            });
        // The approach whose mode grows fastest this step.
        let rho = |c: &Candidate| spectral_radius(c.w2, c.g, self.dt, self.substeps);
        let worst = match (robots, obstacle) {
            (Some(r), Some(o)) => Some(if rho(&o) > rho(&r) { o } else { r }),
            (r, o) => r.or(o),
        }?;
        let r = rho(&worst);
        self.growth = (self.growth + r.ln()).max(0.0);
        let cause = if self.dt > dt_max(worst.w2, worst.g, self.substeps) {
            Cause::Flip
        } else if self.growth >= GROWTH_LIMIT.ln() {
            Cause::Growth(self.growth.exp())
        } else {
            return None;
        };
        let approach = if worst.which == usize::MAX {
            let (a, b) = closest_neighbours(positions, sensing);
            Approach::Robots { a, b }
        } else {
            // The row holding hit k: the last robot whose row starts at or before k.
            let k = worst.which;
            Approach::Obstacle {
                robot: sensing.obstacles.offsets.partition_point(|&o| o as usize <= k) - 1,
                obstacle: sensing.obstacles.hits[k].obstacle as usize,
            }
        };
        self.departure = Some(Departure {
            t,
            approach,
            distance: worst.distance,
            dt_allowed: match cause {
                Cause::Flip => dt_max(worst.w2, worst.g, self.substeps),
                Cause::Growth(_) => self.allowed(worst.w2, worst.g),
            },
            dt: self.dt,
            cause,
        });
        self.departure.as_ref()
    }
}

/// The closest pair among the sensed neighbours (`a < b`).
fn closest_neighbours(positions: &[Vector2<f64>], sensing: &Sensing) -> (usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for i in 0..sensing.neighbours.len() {
        for &j in sensing.neighbours.of(i) {
            let j = j as usize;
            if j > i {
                let d2 = (positions[i] - positions[j]).norm_squared();
                if d2 < best.0 {
                    best = (d2, i, j);
                }
            }
        }
    }
    (best.1, best.2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::stability_bound::modes;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    fn line_of_three(obstacle_rows: &[&[(u32, f64)]]) -> (Vec<Vector2<f64>>, Sensing) {
        use crate::control::{Neighbours, ObstacleHit};
        let pos = vec![Vector2::new(0.0, 0.0), Vector2::new(3.0, 0.0), Vector2::new(10.0, 0.0)];
        let mut s = Sensing {
            neighbours: Neighbours::from_rows(&[vec![1, 2], vec![0, 2], vec![0, 1]]),
            closest_pair_sq: 9.0,
            ..Sensing::default()
        };
        s.obstacles.clear();
        for row in obstacle_rows {
            for &(obstacle, distance) in *row {
                s.obstacles.hits.push(ObstacleHit {
                    obstacle,
                    distance,
                    normal: Vector2::new(0.0, 1.0),
                });
            }
            s.obstacles.end_row();
        }
        (pos, s)
    }

    #[test]
    fn monitor_flags_the_closest_pair_once() {
        let (pos, s) = line_of_three(&[&[], &[], &[]]);
        // Table I pair at 3 m, K = 4: dt_max 0.042932 (table_i_at_three_radii...)
        let mut quiet = StabilityMonitor::new(&Params::default(), 0.04, 4, 1.0);
        assert_eq!(quiet.observe(1.0, &pos, &s), None);
        assert!(close(quiet.robot_bound(3.0), 0.042_931_516_630_649_75));
        let mut m = StabilityMonitor::new(&Params::default(), 0.05, 4, 1.0);
        let d = *m.observe(2.5, &pos, &s).expect("dt 0.05 is above 0.0429");
        assert_eq!(d.approach, Approach::Robots { a: 0, b: 1 });
        assert_eq!((d.t, d.distance, d.dt), (2.5, 3.0, 0.05));
        assert!(close(d.dt_allowed, 0.042_931_516_630_649_75));
        // Only the first departure is kept.
        assert_eq!(m.observe(3.0, &pos, &s), None);
        assert_eq!(m.departure().map(|d| d.t), Some(2.5));
        // Twice the mass halves w2 and g: 4 / (1.9 + sqrt(1.9^2 + 3986.43)) = 0.062...
        let heavy = StabilityMonitor::new(&Params::default(), 0.05, 4, 2.0);
        let w2 = 2.0 * 3_986.425_409_165_933_6 / 2.0;
        assert!(close(heavy.robot_bound(3.0), 4.0 / (1.9 + (1.9f64 * 1.9 + w2).sqrt())));
        // Beyond r_alpha no link force: only the damping's bound 2 / g = 2 / 3.8 is left.
        assert!(close(m.robot_bound(31.0), 2.0 / 3.8));
    }

    #[test]
    fn monitor_flags_the_closest_obstacle_and_the_tighter_of_two() {
        let (pos, s) = line_of_three(&[&[(0, 10.0)], &[], &[(1, 12.0), (5, 3.0)]]);
        // obstacle at 3 m: dt_max 0.022168 (below the pair's 0.042932)
        let mut m = StabilityMonitor::new(&Params::default(), 0.03, 4, 1.0);
        let d = *m.observe(0.0, &pos, &s).expect("dt 0.03 is above 0.0222");
        assert_eq!(d.approach, Approach::Obstacle { robot: 2, obstacle: 5 });
        assert_eq!(d.distance, 3.0);
        assert!(close(d.dt_allowed, 0.022_168_311_017_673_8));
        // dt 0.05 is above both bounds: the obstacle's is the tighter.
        let mut both = StabilityMonitor::new(&Params::default(), 0.05, 4, 1.0);
        let d = *both.observe(0.0, &pos, &s).unwrap();
        assert!(matches!(d.approach, Approach::Obstacle { robot: 2, .. }));
        assert_eq!(
            d.to_string().split(':').next(),
            Some("at t = 0 s the run left the stability bound")
        );
        assert!(
            d.to_string().contains("robot 2 and obstacle 5 are 3.0000 m apart"),
            "{d}"
        );
        assert!(d.to_string().contains("allows dt < 0.0222 s"), "{d}");
    }

    #[test]
    fn monitor_agrees_with_the_initial_modes() {
        let p = Params::default();
        let m = StabilityMonitor::new(&p, 0.01, 4, 1.3);
        let modes = modes(&p, 4, 1.3, Some(4.5), Some(6.0));
        assert_eq!(m.robot_bound(4.5), modes[0].dt_max);
        assert_eq!(m.obstacle_bound(6.0), modes[2].dt_max);
    }

    #[test]
    fn monitor_flags_a_pair_held_where_the_held_force_gains_energy() {
        use crate::control::Neighbours;
        // Two robots 8 m apart at dt 0.1, K = 4 (the collapsing lattice): inside
        // condition 1, but D > 1, so the mode grows by rho every step.
        let p = Params::default();
        let pos = vec![Vector2::new(0.0, 0.0), Vector2::new(8.0, 0.0)];
        let near = Sensing {
            neighbours: Neighbours::from_rows(&[vec![1], vec![0]]),
            closest_pair_sq: 64.0,
            ..Sensing::default()
        };
        let far = Sensing {
            closest_pair_sq: 400.0,
            ..near.clone()
        };
        let mut m = StabilityMonitor::new(&p, 0.1, 4, 1.0);
        assert!(m.robot_bound(8.0) > 0.1);
        // q = 21.2/9.2; stiffness 50 q^2 (3q - 2)/9.2, w2 twice that, g = 3.8
        let q: f64 = 21.2 / 9.2;
        let w2 = 2.0 * 50.0 * q * q * (3.0 * q - 2.0) / 9.2;
        let rho = spectral_radius(w2, 3.8, 0.1, 4);
        assert!(rho > 1.2, "{rho}");
        let n = (GROWTH_LIMIT.ln() / rho.ln()).ceil() as usize; // steps to grow tenfold
        assert!(n >= 3, "{n}");
        // Steps at the formation distance, where the mode decays, set it back to 0.
        assert!(spectral_radius(7.2, 3.8, 0.1, 4) < 0.99);
        for k in 0..n - 1 {
            assert_eq!(m.observe(k as f64, &pos, &near), None, "step {k}");
        }
        for _ in 0..1000 {
            assert_eq!(m.observe(99.0, &pos, &far), None);
        }
        for k in 0..n - 1 {
            assert_eq!(
                m.observe(100.0 + k as f64, &pos, &near),
                None,
                "step {k} after the reset"
            );
        }
        let d = *m.observe(200.0, &pos, &near).expect("grown tenfold");
        assert_eq!(
            (d.t, d.approach, d.distance),
            (200.0, Approach::Robots { a: 0, b: 1 }, 8.0)
        );
        let Cause::Growth(g) = d.cause else {
            panic!("{:?}", d.cause)
        };
        assert!(g >= 10.0 && g < 10.0 * rho, "{g}");
        // condition 2: dt < 2 K g / ((K - 1) w2) = 8 * 3.8 / (3 w2)
        assert!(close(d.dt_allowed, 8.0 * 3.8 / (3.0 * w2)));
        assert!(d.dt_allowed < 0.1);
        // One substep: the held force gains nothing, only condition 1 is left.
        let mut k1 = StabilityMonitor::new(&p, 0.1, 1, 1.0);
        for k in 0..100 {
            assert_eq!(k1.observe(k as f64, &pos, &near), None);
        }
    }
}
