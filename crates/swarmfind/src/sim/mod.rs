//! The loop. A [`Simulation`] is one scenario on one backend under one
//! controller and membership rule; a [`Run`] drives it step by step through the
//! stages sense, classify, observe, control, guard and step, with its metrics
//! and [`Observer`](crate::record::Observer)s, until it completes or fails
//! ([`StopReason`](crate::StopReason)); its [`stability_monitor`] watches the
//! step against the stability bound.

mod checkpoint;
mod imperfect_sensing;
mod run;
mod simulation;
pub mod stability_monitor;
mod unicycle_hands;

pub use checkpoint::{Checkpoint, CheckpointInfo, FORMAT_VERSION, MAGIC, scenario_hash, scenario_json_hash};
pub use run::{Outcome, Progress, Run, RunBuilder};
pub use simulation::{Simulation, time_at};
