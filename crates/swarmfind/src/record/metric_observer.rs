//! Metrics of the user's: observers that give one number at the end of a run.
//!
//! A metric registered by name (`swarmfind::registry::Registry::metric`) runs
//! in every run of the process. Its value is a field of `summary.json` under its
//! name and, in a sweep, a column of `sweep.csv` (after the built-in metrics,
//! in registration order) and four columns of `aggregate.csv`.

use std::sync::OnceLock;

use super::observer::Observer;
use crate::scenario::Scenario;

/// A metric of the user's: an [`Observer`] of the run that gives one value.
///
/// [`MetricObserver::value`] is read once, after the last step and before the
/// observers' [`Observer::finish`]; `None` (or a non-finite value) is "not
/// defined", `null` in `summary.json` and an empty cell in `sweep.csv`.
pub trait MetricObserver: Observer + Send {
    /// The metric's value for the run so far.
    fn value(&self) -> Option<f64>;
}

/// Makes a run's instance of a registered metric.
pub(crate) type MakeMetric = dyn Fn(&Scenario) -> Box<dyn MetricObserver> + Send + Sync;

/// One registered metric.
pub(crate) struct MetricEntry {
    /// The field of `summary.json` and the column of `sweep.csv`.
    pub name: String,
    /// Makes the instance of one run.
    pub make: Box<MakeMetric>,
}

static INSTALLED: OnceLock<Vec<MetricEntry>> = OnceLock::new();

/// Makes `entries` the process's metrics; `false` if the list was fixed already.
pub(crate) fn install(entries: Vec<MetricEntry>) -> bool {
    INSTALLED.set(entries).is_ok()
}

fn entries() -> &'static [MetricEntry] {
    INSTALLED.get_or_init(Vec::new)
}

/// The registered metrics' names, in registration order: the fields they add
/// to `summary.json` and the columns they add to `sweep.csv` (none unless a
/// binary of the user's registered some).
pub fn registered_metrics() -> Vec<&'static str> {
    entries().iter().map(|e| e.name.as_str()).collect()
}

/// One instance of every registered metric for a run of `scenario`, with its name.
pub(crate) fn instances(scenario: &Scenario) -> Vec<(&'static str, Box<dyn MetricObserver>)> {
    entries()
        .iter()
        .map(|e| (e.name.as_str(), (e.make)(scenario)))
        .collect()
}
