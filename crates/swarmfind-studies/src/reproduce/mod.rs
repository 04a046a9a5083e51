//! `swarmfind reproduce`: the paper's section V, claim by claim, measured on both
//! backends, with the interpretation choices varied, written as `docs/reports/REPRODUCTION.md`.
//!
//! The report is a deterministic function of the simulations (no wall times, dates or
//! paths in it; numbers with fixed precision), so a test can check that the committed
//! report is what the command writes.
//!
//! The modules import one way: `write` (the files) -> `markdown` (the text) and
//! `timeaxis` (the "Time axis" section: its own runs and text) -> `runs`
//! (the simulations) -> `claims` (the rows) -> `measure` (the per-step measurements);
//! `paper` (the three runs) is below them all. The runs are cases of the study kit
//! ([`crate::kit`]): each interpretation choice ([`Choice`]) and each reading of the
//! time axis at a value ([`timeaxis::Hypothesis::edit`]) is a kit edit.

mod claims;
mod markdown;
pub mod measure;
mod paper;
mod runs;
pub mod timeaxis;
mod write;

pub use paper::PaperRun;
pub use runs::Choice;
pub use write::{Options, Written, report, write};
