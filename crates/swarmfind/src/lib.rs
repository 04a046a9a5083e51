//! # swarmfind
//!
//! A simulator for the swarm-finding formation controller of Dang & Horn,
//! "Intelligent Swarm-Finding in Formation Control of Multi-Robots to Track a
//! Moving Target" (2014): robots track a moving target through obstacles,
//! linked to their neighbours by attractive/repulsive potential fields, while
//! free robots are pulled into their swarm by a virtual attraction point.
//!
//! ## Layers
//!
//! Bottom-up; a module imports only modules of the layers below its own
//! (`tests/it/layers.rs` reads the sources and checks it, and that no files
//! import each other in a circle; docs/ARCHITECTURE.md explains the layers):
//!
//! 0. [`Error`], [`Result`], [`StopReason`]: the error type (its module is private).
//! 1. [`model`]: the parameters (Table I, Olfati-Saber's), point masses and
//!    unicycles, their imperfections and fault events; [`threads`]: thread pools.
//! 2. [`control`]: the [`Controller`](control::Controller) seam, the paper's
//!    controller ([`DangHorn`](control::dang_horn::DangHorn), one module per
//!    force term), extra [`ForceTerm`](control::ForceTerm)s, Olfati-Saber's
//!    flocking, and membership rules. It knows nothing of scenario files.
//! 3. [`scenario`]: TOML scenario files, validated with located errors; a
//!    scenario builds its own controller; the stability bound of its step.
//! 4. [`backend`]: rapier2d rigid bodies with real collisions, or the idealised
//!    integrator; any [`Backend`](backend::Backend) of your own.
//! 5. [`record`]: [`Observer`](record::Observer)s, the metrics and the output
//!    files, all written atomically, and read back.
//! 6. [`sim`]: the loop ([`sim::Run`]): sense, classify, observe, control,
//!    guard, step; the stability monitor. [`registry`]: a binary's own
//!    controllers and metrics, by name.
//! 7. [`compare`]: both backends in lockstep, and their divergence; [`sweep`]:
//!    parameter sweeps over a grid and seeds, sharded, resumable, merged.
//! 8. [`falsify`]: a search with an optimiser for the contact that random
//!    seeds miss, handed back as a scenario file.
//! 9. `plot` (cargo feature `figures`): figures (SVG and PNG) from output files;
//!    [`replay`]: one self-contained HTML page that animates a run;
//!    [`testing`]: the no-contact check for a user's own `cargo test`.
//!
//! Every public item has one path: a layer's root re-exports the items of its
//! private files (`swarmfind::control::Snapshot`, `swarmfind::model::Params`);
//! a public submodule — a controller, a force term, a backend, a collection
//! of formulas — is the one path to what it defines
//! (`swarmfind::control::dang_horn::DangHorn`, `swarmfind::control::link::force`).
//! The crate root re-exports only the error type.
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
//! use swarmfind::control::dang_horn::DangHorn;
//! use swarmfind::control::{Controller, Snapshot};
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
pub mod falsify;
mod geometry;
pub mod model;
#[cfg(feature = "figures")]
pub mod plot;
pub mod record;
pub mod registry;
pub mod replay;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod testing;
pub mod threads;

pub use error::{EXIT_INTERRUPTED, Error, InputError, InputErrors, Result, StopReason};
