//! Metrics as observers: each gives one number at the end of a run, under its
//! name, in `summary.json` and, in a sweep, in `sweep.csv` and `aggregate.csv`.
//!
//! Every built-in metric of `sweep.csv` is an entry of the same list as a
//! metric registered by name (`swarmfind::registry::Registry::metric`), and
//! every run makes one instance of each. Those of the states
//! (`all_members_time`, `min_robot_distance`, `min_obstacle_distance`,
//! `spacing_error`, `tracking_error`) read the run's one-pass accumulator
//! ([`View::metrics`]), which the step fills from what it sensed anyway. The
//! other three (`contacts`, `unstable_since`, `wall_seconds`) read what the
//! run keeps itself, its [`Totals`] (the backend's contacts, the stability
//! monitor, the clock): a run that fails its no-contact check stops before its
//! observers see the failing state, and the totals still count it. A
//! registered metric's value is a field of `summary.json` under its name and a
//! column of `sweep.csv` (after the built-in metrics, in registration order)
//! and four columns of `aggregate.csv`.

use std::sync::{LazyLock, OnceLock};

use super::observer::{Observer, View};
use super::step_metrics::Metrics;
use super::summary_metric::Metric;
use crate::backend::Contact;
use crate::scenario::Scenario;

/// A metric: an [`Observer`] of the run that gives one value.
///
/// Once the run is over, [`MetricObserver::totals`] sees what the run kept
/// itself, then [`MetricObserver::value`] is read, both before the observers'
/// [`Observer::finish`]; `None` (or a non-finite value) is "not defined",
/// `null` in `summary.json` and an empty cell in `sweep.csv`.
pub trait MetricObserver: Observer + Send {
    /// The metric's value for the run so far.
    fn value(&self) -> Option<f64>;

    /// Sees the run's [`Totals`] once it is over, just before [`MetricObserver::value`]
    /// is read. By default nothing: a metric of the states needs only [`Observer::step`].
    fn totals(&mut self, _totals: &Totals) {}
}

/// What a run keeps itself rather than observes: the counts it has once it is
/// over, whether it completed or failed.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct Totals<'a> {
    /// Every contact of the run (the backend's list), the failing one included
    /// when the no-contact check stopped the run.
    pub contacts: &'a [Contact],
    /// The first time the run left the stability bound, s (`None` if it never
    /// did, or without a stability monitor).
    pub unstable_since: Option<f64>,
    /// Wall-clock time of the simulation loop, s.
    pub wall_seconds: f64,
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

/// A built-in metric of the run's own counts: `of` its [`Totals`].
struct Total {
    of: fn(&Totals) -> Option<f64>,
    value: Option<f64>,
}

impl Observer for Total {}

impl MetricObserver for Total {
    fn value(&self) -> Option<f64> {
        self.value
    }

    fn totals(&mut self, totals: &Totals) {
        self.value = (self.of)(totals);
    }
}

/// The built-in metrics, registered as a user's are, in the order of
/// [`Metric::ALL`] (the columns of `sweep.csv`).
pub(crate) fn builtin() -> Vec<MetricEntry> {
    let entry = |metric: Metric, make: Box<MakeMetric>| MetricEntry {
        name: metric.name().to_string(),
        make,
        builtin: true,
    };
    let state = |metric: Metric, of: fn(&Metrics) -> Option<f64>| {
        entry(
            metric,
            Box::new(move |_: &Scenario| Box::new(Latest { of, value: None }) as Box<dyn MetricObserver>),
        )
    };
    let total = |metric: Metric, of: fn(&Totals) -> Option<f64>| {
        entry(
            metric,
            Box::new(move |_: &Scenario| Box::new(Total { of, value: None }) as Box<dyn MetricObserver>),
        )
    };
    // The accumulator holds the run's extremes and first times at every state,
    // and the errors of the latest recorded instant (the last is the final state).
    vec![
        state(Metric::AllMembersTime, |m| m.all_members_time),
        state(Metric::MinRobotDistance, |m| finite(m.min_robot_distance)),
        state(Metric::MinObstacleDistance, |m| finite(m.min_obstacle_distance)),
        total(Metric::Contacts, |t| Some(t.contacts.len() as f64)),
        state(Metric::SpacingError, |m| m.last.and_then(|l| l.spacing_error)),
        state(Metric::TrackingError, |m| m.last.map(|l| l.tracking_error)),
        total(Metric::UnstableSince, |t| t.unstable_since),
        total(Metric::WallSeconds, |t| Some(t.wall_seconds)),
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
            Metric::ALL.map(Metric::name),
            "every column of sweep.csv, in its order"
        );
        assert!(entries.iter().all(|e| e.builtin));
        // No registry installed in this test binary: the built-ins alone, and
        // no column of their own beside the built-in columns.
        assert!(registered_metrics().is_empty());
        let text = include_str!("../../../../scenarios/paper_fig10.toml");
        let scenario = Scenario::from_toml(text, "paper_fig10.toml")
            .unwrap()
            .with_duration(200.0);
        assert_eq!(instances(&scenario).len(), Metric::COUNT);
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
        assert_eq!(summary.contacts, 0, "the ideal backend has no contacts");
        assert_eq!(summary.unstable_since, None);
        assert!(summary.wall_seconds > 0.0, "{}", summary.wall_seconds);
        assert!(
            summary.metrics.is_empty(),
            "no registered metric: {:?}",
            summary.metrics
        );
    }

    #[test]
    fn the_run_counts_are_metrics_of_the_totals() {
        let entries = builtin();
        let scenario = Scenario::from_toml(
            include_str!("../../../../scenarios/paper_fig10.toml"),
            "paper_fig10.toml",
        )
        .unwrap();
        let contact = |b: u32| Contact {
            a: crate::backend::Body::Robot(0),
            b: crate::backend::Body::Robot(b),
            t_start: 1.5,
            t_end: None,
            max_depth: 0.01,
        };
        let contacts = [contact(1), contact(2), contact(3)];
        let totals = Totals {
            contacts: &contacts,
            unstable_since: Some(12.5),
            wall_seconds: 0.25,
        };
        let value = |metric: Metric| {
            let entry = entries.iter().find(|e| e.name == metric.name()).unwrap();
            let mut m = (entry.make)(&scenario);
            assert_eq!(m.value(), None, "{metric}: nothing before the totals");
            m.totals(&totals);
            m.value()
        };
        assert_eq!(value(Metric::Contacts), Some(3.0));
        assert_eq!(value(Metric::UnstableSince), Some(12.5));
        assert_eq!(value(Metric::WallSeconds), Some(0.25));
        // A metric of the states ignores the totals.
        assert_eq!(value(Metric::TrackingError), None);
    }
}
