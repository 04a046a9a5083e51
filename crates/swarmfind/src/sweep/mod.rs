//! Sweeps: a base scenario run over the cross product of a grid of scenario
//! keys and a list of seeds, in parallel, sharded across machines, resumable;
//! one table (`sweep.csv`) of every run's metrics, and their aggregates per grid value.
//!
//! See `docs/SWEEPS.md` for the file format, the outputs and the cluster recipes.

pub mod aggregate;
pub mod limits;
mod manifest;
mod merge;
mod run;
mod spec;
mod table;

pub use manifest::{Manifest, ManifestKey};
pub use merge::{MergeReport, merge};
pub use run::{SweepOptions, SweepProgress, SweepReport, run};
pub use spec::{GridKey, MAX_RUNS, RunPoint, Shard, Sweep};
pub(crate) use spec::{Seg, get_path, parse_key, path_string, read_base, set_path};
pub use table::{Row, Table};
