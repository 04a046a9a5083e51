//! # swarmfind-studies
//!
//! The paper's studies, built on the [`swarmfind`] library: each writes a
//! report under `docs/reports/` that is a deterministic function of its
//! simulations (fixed precision, no wall times or paths), so a golden test
//! checks that the committed report is what the code computes.
//!
//! - [`reproduce`]: the paper's section V claim by claim, as `REPRODUCTION.md`.
//! - [`controllers_report`]: both built-in controllers side by side, as `CONTROLLERS.md`.
//! - [`robustness`]: the paper's claims under imperfect robots, as `ROBUSTNESS.md`.
//! - [`falsification_report`]: where the no-contact claim breaks first, found by an optimiser
//!   and by random sampling, as `FALSIFICATION.md`.
//! - [`wheeled_report`]: the paper's runs on unicycle robots, the generated section of `WHEELED.md`.
//!
//! Each is data (its scenarios, edits and columns) and prose on the [`kit`]:
//! a named scenario edit, a runner over scenario x edit x backend and a
//! markdown table writer.
#![warn(missing_docs)]

pub mod controllers_report;
pub mod falsification_report;
pub mod kit;
pub mod reproduce;
pub mod robustness;
pub mod wheeled_report;
