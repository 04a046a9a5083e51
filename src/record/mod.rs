//! Output files: trajectory, metrics, summary, contacts; all written atomically, and
//! read back ([`read`]) for figures and replays.

pub mod atomic;
pub mod contacts;
pub mod json;
pub mod metric;
pub mod metrics;
pub mod read;
pub mod summary;
pub mod trajectory;

pub use contacts::{Body, Contact};
pub use metric::{Metric, PerMetric};
pub use metrics::Metrics;
pub use read::{COMPARE_RUNS, RunOutput, Trajectory, is_compare_dir};
pub use summary::Summary;
