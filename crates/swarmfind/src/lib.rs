//! # swarmfind
//!
//! A simulator for the swarm-finding formation controller of Dang & Horn,
//! "Intelligent Swarm-Finding in Formation Control of Multi-Robots to Track a
//! Moving Target" (2014): robots track a moving target through obstacles,
//! linked to their neighbours by attractive/repulsive potential fields, while
//! free robots are pulled into their swarm by a virtual attraction point.
//!
//! - [`scenario`]: TOML scenario files, validated with located errors.
//! - [`model`]: the parameters (Table I), point masses and unicycles, their
//!   imperfections and fault events.
//! - [`control`]: the [`Controller`](control::Controller) seam, the paper's
//!   controller ([`DangHorn`](control::dang_horn::DangHorn), one module per force
//!   term), extra [`ForceTerm`](control::ForceTerm)s, Olfati-Saber's flocking,
//!   and membership rules.
//! - [`backend`]: rapier2d rigid bodies with real collisions, or the idealised
//!   integrator; any [`Backend`](backend::Backend) of your own.
//! - [`sim`]: the loop ([`sim::Run`]): sense, classify, observe, control, guard, step.
//! - [`record`]: [`Observer`](record::Observer)s and the output files, all written atomically.
//! - [`compare`]: both backends in lockstep, and their divergence.
//! - [`sweep`]: parameter sweeps over a grid and seeds, sharded, resumable, merged.
//! - `plot` (cargo feature `figures`): figures (SVG and PNG) from a run's output files.
//! - [`replay`]: one self-contained HTML page that animates a run.
//!
//! ## As a library
//!
//! A scenario runs under any controller, membership rule, backend and set of
//! observers, each replaceable from your own crate. Here the paper's
//! controller gets an extra force term (a constant wind), and an observer of
//! our own counts the states in which every robot is a member:
//!
//! ```
//! use nalgebra::Vector2;
//! use swarmfind::backend::BackendKind;
//! use swarmfind::control::Snapshot;
//! use swarmfind::control::dang_horn::DangHorn;
//! use swarmfind::record::{Observer, View};
//! use swarmfind::scenario::Scenario;
//! use swarmfind::sim::Run;
//!
//! #[derive(Default)]
//! struct AllMembers(u64);
//!
//! impl Observer for AllMembers {
//!     fn step(&mut self, v: &View) -> swarmfind::Result<()> {
//!         self.0 += v.members.iter().all(|&m| m) as u64;
//!         Ok(())
//!     }
//! }
//!
//! # fn main() -> swarmfind::Result<()> {
//! # std::env::set_current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).unwrap();
//! let scenario = Scenario::from_file("scenarios/paper_fig8_9.toml".as_ref())?.with_duration(60.0);
//! let wind = |_: &Snapshot, out: &mut [Vector2<f64>]| {
//!     for f in out.iter_mut() {
//!         f.x += 0.5;
//!     }
//! };
//! let mut count = AllMembers::default();
//! let outcome = Run::builder(&scenario)
//!     .backend_kind(BackendKind::Ideal)
//!     .controller(Box::new(DangHorn::new(scenario.params.clone()).with_term(wind)))
//!     .observer(Box::new(&mut count))
//!     .start()?
//!     .run_to_end()?;
//! assert_eq!(outcome.summary.steps, 6000);
//! assert_eq!(outcome.summary.stop_reason, swarmfind::StopReason::Completed);
//! assert!(count.0 <= 6001);
//! # Ok(())
//! # }
//! ```
//!
//! `examples/custom_controller.rs` and `examples/observer.rs` do the same with
//! the standard output files.
#![warn(missing_docs)]

pub mod backend;
pub mod compare;
pub mod control;
mod error;
mod geometry;
pub mod model;
#[cfg(feature = "figures")]
pub mod plot;
pub mod record;
pub mod replay;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod threads;

pub use error::{Error, InputError, InputErrors, Result, StopReason};
