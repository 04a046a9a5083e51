//! # swarmfind
//!
//! A simulator for the swarm-finding formation controller of Dang & Horn,
//! "Intelligent Swarm-Finding in Formation Control of Multi-Robots to Track a
//! Moving Target" (2014): robots track a moving target through obstacles,
//! linked to their neighbours by attractive/repulsive potential fields, while
//! free robots are pulled into their swarm by a virtual attraction point.
//!
//! - [`scenario`]: TOML scenario files, validated with located errors.
//! - [`control`]: the controller of eq. 8, one module per force term, and membership.
//! - [`backend`]: rapier2d rigid bodies with real collisions, or the idealised integrator.
//! - [`sim`]: the loop (sense, classify, control, step, record).
//! - [`record`]: output files, all written atomically.
//! - [`compare`]: both backends in lockstep, and their divergence.
//! - [`sweep`]: parameter sweeps over a grid and seeds, sharded, resumable, merged.
//! - [`plot`]: figures (SVG and PNG) from a run's output files.
//! - [`replay`]: one self-contained HTML page that animates a run.
//! - [`reproduce`]: the paper's section V claim by claim, as `docs/REPRODUCTION.md`.
#![warn(missing_docs)]

pub mod backend;
pub mod compare;
pub mod control;
pub mod error;
pub mod plot;
pub mod record;
pub mod replay;
pub mod reproduce;
pub mod scenario;
pub mod sim;
pub mod sweep;

pub use backend::BackendKind;
pub use error::{Error, Result};
pub use scenario::Scenario;
pub use sim::{Outcome, RunOptions, run, run_threaded};
