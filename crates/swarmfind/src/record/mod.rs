//! What a run records: the [`Observer`] seam, the metrics, and the output files
//! (trajectory, metrics, summary, contacts; trajectory and metrics as CSV or
//! Parquet), all written atomically, and read
//! back ([`read`]) for figures and replays.

pub mod atomic;
pub mod contacts;
pub mod events;
pub mod json;
pub mod observer;
pub mod outputs;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod read;
pub mod step_metrics;
pub mod summary;
pub mod summary_metric;
pub mod table;
pub mod trajectory;

pub use contacts::{Body, Contact};
pub use observer::{End, Observer, View};
pub use outputs::OutputFiles;
pub use read::{COMPARE_RUNS, RunOutput, Trajectory, is_compare_dir};
pub use step_metrics::Metrics;
pub use summary::Summary;
pub use summary_metric::{Metric, PerMetric};
