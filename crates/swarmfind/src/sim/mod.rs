//! The loop. A [`Simulation`] is one scenario on one backend under one
//! controller and membership rule; a [`Run`] drives it step by step through the
//! stages sense, classify, observe, control, guard and step, with its metrics
//! and [`Observer`]s, until it completes or fails ([`StopReason`]).

pub mod imperfect_sensing;
mod run;
mod simulation;
pub mod stability_monitor;
mod unicycle_hands;

pub use crate::error::StopReason;
pub use crate::record::observer::{End, Observer, View};
pub use run::{Outcome, Progress, Run, RunBuilder, RunOptions, run, run_threaded};
pub use simulation::Simulation;

/// Simulated time of step `k`, rounded to the nanosecond so that records read `0.3`, not `0.30000000000000004`.
pub fn time_at(step: u64, dt: f64) -> f64 {
    (step as f64 * dt * 1e9).round() / 1e9
}
