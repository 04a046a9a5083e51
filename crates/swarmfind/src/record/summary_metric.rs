//! The metrics of a run that sweeps tabulate, aggregate and draw, named once.
//!
//! Each [`Metric`] is a field of `summary.json` and, under the same name, a column of
//! `sweep.csv`, four columns of `aggregate.csv` (`<name>_n`, `_mean`, `_min`, `_max`) and a
//! panel of the sweep figures (captioned `<name> (<unit>)`). [`PerMetric`] holds one value
//! per metric, indexed by the metric.

use std::ops::{Index, IndexMut};

use super::Summary;

/// A metric of a run's [`Summary`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    /// First time every robot is a member, s (undefined if never).
    AllMembersTime,
    /// Smallest centre-to-centre distance, m.
    MinRobotDistance,
    /// Smallest centre-to-surface distance, m (undefined without an obstacle in range).
    MinObstacleDistance,
    /// Number of contacts.
    Contacts,
    /// At the end: mean `|d_ij - r0|` over neighbour pairs, m.
    SpacingError,
    /// At the end: distance from the centroid to the target, m.
    TrackingError,
    /// First time the run left the stability bound, s (undefined if never).
    UnstableSince,
    /// Wall-clock time of the simulation loop, s.
    WallSeconds,
}

impl Metric {
    /// The number of metrics.
    pub const COUNT: usize = 8;

    /// Every metric, in the order of the columns of `sweep.csv` and `aggregate.csv`.
    pub const ALL: [Metric; Metric::COUNT] = [
        Metric::AllMembersTime,
        Metric::MinRobotDistance,
        Metric::MinObstacleDistance,
        Metric::Contacts,
        Metric::SpacingError,
        Metric::TrackingError,
        Metric::UnstableSince,
        Metric::WallSeconds,
    ];

    /// The field of `summary.json` and the column of `sweep.csv`, e.g. `tracking_error`.
    pub const fn name(self) -> &'static str {
        match self {
            Metric::AllMembersTime => "all_members_time",
            Metric::MinRobotDistance => "min_robot_distance",
            Metric::MinObstacleDistance => "min_obstacle_distance",
            Metric::Contacts => "contacts",
            Metric::SpacingError => "spacing_error",
            Metric::TrackingError => "tracking_error",
            Metric::UnstableSince => "unstable_since",
            Metric::WallSeconds => "wall_seconds",
        }
    }

    /// The unit, as figures write it: `s`, `m` or `count`.
    pub const fn unit(self) -> &'static str {
        match self {
            Metric::AllMembersTime | Metric::UnstableSince | Metric::WallSeconds => "s",
            Metric::MinRobotDistance | Metric::MinObstacleDistance | Metric::SpacingError | Metric::TrackingError => {
                "m"
            }
            Metric::Contacts => "count",
        }
    }

    /// The caption of its figure panel: `tracking_error (m)`.
    pub fn label(self) -> String {
        format!("{} ({})", self.name(), self.unit())
    }

    /// Whether its values are whole numbers (a count).
    pub const fn is_count(self) -> bool {
        matches!(self, Metric::Contacts)
    }

    /// The metric named `name` (see [`Metric::name`]).
    pub fn from_name(name: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Its value in `summary` (`None` where `summary.json` has null).
    pub fn of(self, summary: &Summary) -> Option<f64> {
        match self {
            Metric::AllMembersTime => summary.all_members_time,
            Metric::MinRobotDistance => summary.min_robot_distance,
            Metric::MinObstacleDistance => summary.min_obstacle_distance,
            Metric::Contacts => Some(summary.contacts as f64),
            Metric::SpacingError => summary.spacing_error,
            Metric::TrackingError => summary.tracking_error,
            Metric::UnstableSince => summary.unstable_since,
            Metric::WallSeconds => Some(summary.wall_seconds),
        }
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One `T` per [`Metric`], indexed by the metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerMetric<T>([T; Metric::COUNT]);

impl<T> PerMetric<T> {
    /// `f` of every metric, in the order of [`Metric::ALL`].
    pub fn from_fn(mut f: impl FnMut(Metric) -> T) -> Self {
        PerMetric(std::array::from_fn(|i| f(Metric::ALL[i])))
    }

    /// Every metric and its value, in the order of [`Metric::ALL`].
    pub fn iter(&self) -> impl Iterator<Item = (Metric, &T)> {
        Metric::ALL.into_iter().zip(&self.0)
    }

    /// The values, in the order of [`Metric::ALL`].
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.0.iter()
    }
}

impl<T> Index<Metric> for PerMetric<T> {
    type Output = T;
    fn index(&self, m: Metric) -> &T {
        &self.0[m as usize]
    }
}

impl<T> IndexMut<Metric> for PerMetric<T> {
    fn index_mut(&mut self, m: Metric) -> &mut T {
        &mut self.0[m as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A summary from its JSON (so that fields added later, if optional, need no change here).
    fn summary() -> Summary {
        serde_json::from_value(serde_json::json!({
            "scenario": "s", "scenario_file": null, "backend": "ideal", "steps": 10, "dt": 0.01,
            "substeps": 4, "robots": 2, "obstacles": 0, "seed": 0, "simulated_seconds": 0.1,
            "wall_seconds": 0.25, "first_member_time": [1.0, null], "all_members_time": null,
            "min_robot_distance": 3.5, "min_obstacle_distance": null, "spacing_error": 0.5,
            "tracking_error": 7.0, "contacts": 2, "status": "ok", "version": "0"
        }))
        .unwrap()
    }

    #[test]
    fn each_metric_is_the_summary_field_of_its_name() {
        let s = summary();
        let json = serde_json::to_value(&s).unwrap();
        for m in Metric::ALL {
            let field = &json[m.name()];
            assert!(!field.is_null() || m.of(&s).is_none(), "{m}");
            assert_eq!(field.as_f64(), m.of(&s), "{m}");
            assert_eq!(Metric::from_name(m.name()), Some(m));
        }
        assert_eq!(Metric::from_name("steps"), None);
        // ALL is the declaration order, so `m as usize` is its position.
        for (i, m) in Metric::ALL.iter().enumerate() {
            assert_eq!(*m as usize, i);
        }
    }

    #[test]
    fn labels_units_and_per_metric_values() {
        assert_eq!(Metric::TrackingError.label(), "tracking_error (m)");
        assert_eq!(Metric::Contacts.label(), "contacts (count)");
        assert_eq!(Metric::AllMembersTime.unit(), "s");
        assert!(Metric::Contacts.is_count() && !Metric::WallSeconds.is_count());
        let mut v = PerMetric::from_fn(|m| m.of(&summary()));
        assert_eq!(v[Metric::Contacts], Some(2.0));
        assert_eq!(v[Metric::WallSeconds], Some(0.25));
        v[Metric::WallSeconds] = None;
        let names: Vec<String> = v
            .iter()
            .filter(|(_, x)| x.is_none())
            .map(|(m, _)| m.to_string())
            .collect();
        assert_eq!(
            names,
            [
                "all_members_time",
                "min_obstacle_distance",
                "unstable_since",
                "wall_seconds"
            ]
        );
    }
}
