//! Metrics as observers: each gives one number at the end of a run, under its
//! name, in `summary.json` and, in a sweep, in `sweep.csv` and `aggregate.csv`.
//!
//! The built-in metrics of the states (`all_members_time`,
//! `min_robot_distance`, `min_obstacle_distance`, `spacing_error`,
//! `tracking_error`) are entries of the same list as a metric registered by
//! name (`swarmfind::registry::Registry::metric`), and every run makes one
//! instance of each. They read the run's one-pass accumulator
//! ([`View::metrics`]), which the step fills from what it
//! sensed anyway. A registered metric's value is a field of `summary.json`
//! under its name and a column of `sweep.csv` (after the built-in metrics, in
//! registration order) and four columns of `aggregate.csv`. The other three
//! columns, `contacts`, `unstable_since` and `wall_seconds`, are counts the run
//! keeps itself (the backend's contacts, the stability monitor, the clock),
//! not measures of its states.

use std::sync::{LazyLock, OnceLock};

use super::observer::{Observer, View};
use super::step_metrics::Metrics;
use super::summary_metric::Metric;
use crate::scenario::Scenario;

/// A metric: an [`Observer`] of the run that gives one value.
///
/// [`MetricObserver::value`] is read once, after the last step and before the
/// observers' [`Observer::finish`]; `None` (or a non-finite value) is "not
/// defined", `null` in `summary.json` and an empty cell in `sweep.csv`.
pub trait MetricObserver: Observer + Send {
    /// The metric's value for the run so far.
    fn value(&self) -> Option<f64>;
}

/// Makes a run's instance of a metric.
pub(crate) type MakeMetric = dyn Fn(&Scenario) -> Box<dyn MetricObserver> + Send + Sync;

/// One metric of the list.
pub(crate) struct MetricEntry {
    /// The field of `summary.json` and the column of `sweep.csv`.
    pub name: String,
    /// Makes the instance of one run.
    pub make: Box<MakeMetric>,
    /// A built-in one, whose field and column are fixed ([`Metric`]).
    pub builtin: bool,
}

/// A built-in metric of the states: `of` the accumulator at the latest state.
/// (It holds nothing the accumulator does not: a run resumed from a checkpoint,
/// whose accumulator is restored, has it again at its first state.)
struct Latest {
    of: fn(&Metrics) -> Option<f64>,
    value: Option<f64>,
}

impl Observer for Latest {
    fn step(&mut self, v: &View) -> crate::error::Result<()> {
        self.value = (self.of)(v.metrics);
        Ok(())
    }
}

impl MetricObserver for Latest {
    fn value(&self) -> Option<f64> {
        self.value
    }
}

/// The built-in metrics of the states, registered as a user's are.
pub(crate) fn builtin() -> Vec<MetricEntry> {
    let entry = |metric: Metric, of: fn(&Metrics) -> Option<f64>| MetricEntry {
        name: metric.name().to_string(),
        make: Box::new(move |_: &Scenario| Box::new(Latest { of, value: None }) as Box<dyn MetricObserver>),
        builtin: true,
    };
    // The accumulator holds the run's extremes and first times at every state,
    // and the errors of the latest recorded instant (the last is the final state).
    vec![
        entry(Metric::AllMembersTime, |m| m.all_members_time),
        entry(Metric::MinRobotDistance, |m| finite(m.min_robot_distance)),
        entry(Metric::MinObstacleDistance, |m| finite(m.min_obstacle_distance)),
        entry(Metric::SpacingError, |m| m.last.and_then(|l| l.spacing_error)),
        entry(Metric::TrackingError, |m| m.last.map(|l| l.tracking_error)),
    ]
}

/// A separation that is not infinite (infinite: none seen yet).
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

static INSTALLED: OnceLock<Vec<MetricEntry>> = OnceLock::new();

/// The built-in metrics: what a process without a registry of its own has.
static BUILTIN: LazyLock<Vec<MetricEntry>> = LazyLock::new(builtin);

/// Makes `entries` the process's metrics; `false` if the list was fixed already.
pub(crate) fn install(entries: Vec<MetricEntry>) -> bool {
    INSTALLED.set(entries).is_ok()
}

/// (Reading does not fix the list: only `install` does, so that a registry
/// installed after a look at the names still takes.)
fn entries() -> &'static [MetricEntry] {
    INSTALLED.get().unwrap_or(&BUILTIN)
}

/// The registered metrics' names, in registration order: the fields they add
/// to `summary.json` and the columns they add to `sweep.csv` (none unless a
/// binary of the user's registered some; the built-in ones have their own).
pub fn registered_metrics() -> Vec<&'static str> {
    entries()
        .iter()
        .filter(|e| !e.builtin)
        .map(|e| e.name.as_str())
        .collect()
}

/// One instance of every metric for a run of `scenario`, with its name, the
/// built-in ones first.
pub(crate) fn instances(scenario: &Scenario) -> Vec<(&'static str, Box<dyn MetricObserver>)> {
    entries()
        .iter()
        .map(|e| (e.name.as_str(), (e.make)(scenario)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{End, Metrics, Summary};

    /// Keeps what the run ends with.
    #[derive(Default)]
    struct Keep(Option<(Summary, Metrics)>);

    impl Observer for Keep {
        fn finish(&mut self, end: &End) -> crate::error::Result<()> {
            self.0 = Some((end.summary.clone(), end.metrics.clone()));
            Ok(())
        }
    }

    #[test]
    fn the_built_in_metrics_are_entries_and_fill_the_summary() {
        let entries = builtin();
        let names: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "all_members_time",
                "min_robot_distance",
                "min_obstacle_distance",
                "spacing_error",
                "tracking_error"
            ]
        );
        assert!(entries.iter().all(|e| e.builtin));
        // No registry installed in this test binary: the built-ins alone, and
        // no column of their own beside the built-in columns.
        assert!(registered_metrics().is_empty());
        let text = include_str!("../../../../scenarios/paper_fig10.toml");
        let scenario = Scenario::from_toml(text, "paper_fig10.toml")
            .unwrap()
            .with_duration(200.0);
        assert_eq!(instances(&scenario).len(), 5);
        let mut keep = Keep::default();
        crate::sim::Run::builder(&scenario)
            .backend_kind(crate::backend::BackendKind::Ideal)
            .observer(Box::new(&mut keep))
            .run()
            .unwrap();
        let (summary, metrics) = keep.0.unwrap();
        let last = metrics.last.unwrap();
        assert!(
            summary.min_obstacle_distance.is_some(),
            "the paper's Fig. 10 passes obstacles"
        );
        assert_eq!(summary.all_members_time, metrics.all_members_time);
        assert_eq!(summary.min_robot_distance, Some(metrics.min_robot_distance));
        assert_eq!(summary.min_obstacle_distance, Some(metrics.min_obstacle_distance));
        assert_eq!(summary.spacing_error, last.spacing_error);
        assert_eq!(summary.tracking_error, Some(last.tracking_error));
        assert!(
            summary.metrics.is_empty(),
            "no registered metric: {:?}",
            summary.metrics
        );
    }
}
