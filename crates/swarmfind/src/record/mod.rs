//! What a run records: the [`Observer`] seam, the metrics, and the output files
//! (trajectory, metrics, summary, contacts; trajectory and metrics as CSV or
//! Parquet, or the run as one MCAP file, or a registered sink's files), all
//! written atomically, and read
//! back ([`RunOutput`]) for figures and replays.

pub mod atomic;
pub mod columns;
pub mod contacts;
pub mod events;
pub mod json;
pub mod mark;
#[cfg(feature = "mcap")]
pub mod mcap;
mod metric_observer;
mod observer;
mod outputs;
#[cfg(feature = "parquet")]
pub mod parquet;
mod read;
mod sink;
mod step_metrics;
mod summary;
mod summary_metric;
pub mod table;
pub mod trajectory;

pub(crate) use metric_observer::{
    MetricEntry, builtin as builtin_metrics, install as install_metrics, instances as metric_instances,
};
pub use metric_observer::{MetricObserver, Totals, registered_metrics};
pub use observer::{End, Observer, View};
pub use outputs::{OutputFiles, scenario_json};
pub use read::{COMPARE_RUNS, RunOutput, Trajectory, is_compare_dir};
pub use sink::OutputsMark;
pub(crate) use sink::{Recording, SinkEntry, builtin as builtin_sinks, install as install_sinks};
pub use step_metrics::{Instant, Metrics};
pub use summary::{SUMMARY_FIELDS, Summary};
pub use summary_metric::{Metric, PerMetric};
