//! Output files: trajectory, metrics, summary, contacts; all written atomically.

pub mod atomic;
pub mod contacts;
pub mod json;
pub mod metrics;
pub mod summary;
pub mod trajectory;

pub use contacts::{Body, Contact};
pub use metrics::Metrics;
pub use summary::Summary;
