//! The sweep file (see [`Sweep`]), by job: `dotted` edits a scenario's TOML at a dotted
//! key, `shard` picks a shard's runs, `parse` reads and checks the file, `sweep_file`
//! holds the checked sweep and makes each run's scenario.

mod dotted;
mod parse;
mod shard;
mod sweep_file;

pub(crate) use dotted::{Seg, get_path, parse_key, path_string, set_path};
pub(crate) use parse::read_base;
pub use shard::Shard;
pub use sweep_file::{GridKey, MAX_RUNS, RunPoint, Sweep};
