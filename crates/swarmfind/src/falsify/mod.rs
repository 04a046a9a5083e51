//! Falsification: a search with an optimiser (CMA-ES with restarts) over a box of
//! scenario values for the run with the smallest gap between two bodies, a
//! contact where random sampling finds none, handed back as a scenario file.
//!
//! See `docs/FALSIFY.md` for the file format, the search, the outputs and the exit codes.

mod objective;
mod outputs;
mod parse;
mod search;
mod spec;

pub use objective::Objective;
pub use outputs::{FalsifyRecord, PointRecord, RunCounts, history_csv, record, scenario_file, write};
pub use search::{Evaluation, Falsified, FalsifyProgress, Phase, SearchOptions, search};
pub use spec::{Dimension, Domain, Falsification, MAX_BUDGET, first_population};
