//! What a run records: the [`Observer`] seam, the metrics, and the output files
//! (trajectory, metrics, summary, contacts), all written atomically.

pub mod atomic;
pub mod contacts;
pub mod events;
pub mod json;
pub mod metrics;
pub mod observer;
pub mod outputs;
pub mod summary;
pub mod trajectory;

pub use contacts::{Body, Contact};
pub use metrics::Metrics;
pub use observer::{End, Observer, View};
pub use outputs::OutputFiles;
pub use summary::Summary;
