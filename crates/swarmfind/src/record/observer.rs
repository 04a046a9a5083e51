//! Observers: what watches a run. The output files, the metrics, `compare`'s
//! deviation and the reproduction's measurements are observers; so is anything
//! a user wants to record.
//!
//! Every method has a no-op default, so an observer implements only what it
//! needs. [`Run`](crate::sim::Run) calls [`Observer::start`] once before the first
//! step, [`Observer::step`] with a read-only [`View`] of every state it takes in
//! (after sensing and classifying, before the controller acts on it), and
//! [`Observer::finish`] once with the summary. An error from an observer ends
//! the run with that error.

use nalgebra::Vector2;

use super::step_metrics::{Instant, Metrics};
use super::summary::Summary;
use crate::backend::Contact;
use crate::control::{Sensing, TargetState};
use crate::error::Result;
use crate::scenario::Scenario;

/// A read-only view of one state of a run.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Step index of this state (0 is the initial state).
    pub step: u64,
    /// Simulated time, s.
    pub t: f64,
    /// Robot centres, m.
    pub positions: &'a [Vector2<f64>],
    /// Robot velocities, m/s.
    pub velocities: &'a [Vector2<f64>],
    /// What was sensed of this state, with the controller's ranges.
    pub sensing: &'a Sensing,
    /// Membership flags of this state.
    pub members: &'a [bool],
    /// The target at time `t`.
    pub target: TargetState,
    /// The run's metrics, this state included.
    pub metrics: &'a Metrics,
    /// This instant's metrics at recorded instants (every `record_every`, and the
    /// last state); `None` in between.
    pub instant: Option<&'a Instant>,
    /// Every contact so far.
    pub contacts: &'a [Contact],
    /// Under `remove`/`add` events, which robots are in the world at this state
    /// (`None` without them: every robot). An absent robot's entries in the
    /// arrays above are kept (indices stay fixed) but mean nothing.
    pub present: Option<&'a [bool]>,
    /// Unit heading vectors `(cos θ, sin θ)` of the robots, in a scenario with
    /// unicycle robots (point masses: `(1, 0)`); empty otherwise.
    pub headings: &'a [Vector2<f64>],
    /// Turn rates ω, rad/s, in a scenario with unicycle robots; empty otherwise.
    pub turn_rates: &'a [f64],
}

/// The end of a run.
#[derive(Debug, Clone, Copy)]
pub struct End<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The summary (`summary.json`), stop reason included.
    pub summary: &'a Summary,
    /// The run's metrics.
    pub metrics: &'a Metrics,
    /// Every contact of the run.
    pub contacts: &'a [Contact],
}

/// Watches a run. Every method defaults to doing nothing.
pub trait Observer {
    /// Before the first step.
    fn start(&mut self, _scenario: &Scenario) -> Result<()> {
        Ok(())
    }

    /// Every state the run takes in, in order.
    fn step(&mut self, _view: &View) -> Result<()> {
        Ok(())
    }

    /// Once, when the run is over (completed or failed).
    fn finish(&mut self, _end: &End) -> Result<()> {
        Ok(())
    }
}

/// An observer lent to a run: the caller keeps it and reads it afterwards.
impl<O: Observer + ?Sized> Observer for &mut O {
    fn start(&mut self, scenario: &Scenario) -> Result<()> {
        (**self).start(scenario)
    }

    fn step(&mut self, view: &View) -> Result<()> {
        (**self).step(view)
    }

    fn finish(&mut self, end: &End) -> Result<()> {
        (**self).finish(end)
    }
}
