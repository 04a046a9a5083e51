//! The study kit every report is built from: a named edit of a scenario
//! ([`Edit`], applied to a [`Source`]), a runner over scenario x edit x
//! backend ([`run`] of [`Case`]s, [`grid`]), and one markdown table writer with
//! the number formats of its cells ([`Table`], [`Number`]).
//!
//! A report is then data (which scenarios, which edits, which columns) and its
//! prose:
//!
//! ```no_run
//! # fn main() -> swarmfind::Result<()> {
//! use swarmfind::backend::BackendKind;
//! use swarmfind_studies::kit::{self, Number, Source, Table, edit};
//!
//! let sources = [Source::file("scenarios".as_ref(), "paper_fig8_9")?];
//! let edits = [edit::dang_horn(), edit::olfati_saber_at(20.0)];
//! let cases = kit::grid(&sources, &edits, &[BackendKind::Ideal]);
//! let closest = kit::run(&cases, &kit::Options::default(), |case, scenario| {
//!     Ok(case.builder(scenario).start()?.run_to_end()?.summary.min_robot_distance)
//! })?;
//! let mut table = Table::new(["controller", "closest pair (m)"]);
//! for (case, d) in cases.iter().zip(closest) {
//!     table.row([case.edit.label.clone(), Number::new(2).of(d)]);
//! }
//! print!("{table}");
//! # Ok(())
//! # }
//! ```

pub mod edit;
pub mod runner;
pub mod table;

pub use edit::{Edit, Source};
pub use runner::{Case, Options, Point, grid, run};
pub use table::{Column, Number, Table};
