//! What every backend provides to the simulation loop.

use std::fmt;
use std::str::FromStr;

use nalgebra::Vector2;

use super::contacts::Contact;
use crate::control::Sensing;
use crate::error::{Error, Result};
use crate::scenario::RobotInit;

/// Which backend runs a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BackendKind {
    /// rapier2d-f64 rigid bodies with real collisions (the default).
    Rapier,
    /// The idealised point-mass integrator of the paper.
    Ideal,
}

impl BackendKind {
    /// `"rapier"` or `"ideal"`.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Rapier => "rapier",
            BackendKind::Ideal => "ideal",
        }
    }
}

impl fmt::Display for BackendKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BackendKind {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "rapier" => Ok(BackendKind::Rapier),
            "ideal" => Ok(BackendKind::Ideal),
            other => Err(format!("unknown backend `{other}`; allowed: rapier, ideal")),
        }
    }
}

/// A world that holds the robots, senses, and integrates one step at a time.
///
/// [`Run`](crate::sim::Run) takes any `Box<dyn Backend>`, so a backend of your own
/// (another engine, a recorded trajectory, hardware in the loop) runs under the
/// same loop, observers and output files.
pub trait Backend: Send {
    /// The backend's name, written to `summary.json` (`"rapier"`, `"ideal"`, ...).
    fn name(&self) -> &str;
    /// Robot centres now, m.
    fn positions(&self) -> &[Vector2<f64>];
    /// Robot velocities now, m/s.
    fn velocities(&self) -> &[Vector2<f64>];
    /// Fills the neighbour and obstacle sets of the current state; also notes
    /// which bodies touch at time `t`, for [`Backend::contacts`].
    fn sense(&mut self, t: f64, out: &mut Sensing);
    /// Applies `forces` (N, one per robot), held over the step, and advances
    /// one `dt` in `substeps` substeps. `t` is the time at the start of the step.
    fn step(&mut self, forces: &[Vector2<f64>], t: f64) -> Result<()>;
    /// Every contact so far, in the order they began.
    fn contacts(&self) -> &[Contact];

    /// Appends a robot (the next index) that is not in the world yet
    /// (`add` events, docs/MODEL.md, "Imperfect robots"): it has no body, is not sensed, does
    /// not move and is in no contact until [`Backend::set_present`] puts it in.
    /// [`create`](super::create) appends the scenario's added robots before the
    /// first step. The default refuses: a backend of your own runs scenarios
    /// without `add`/`remove` events only, unless it implements both.
    fn add_absent(&mut self, _robot: &RobotInit) -> Result<()> {
        Err(Error::Backend {
            backend: self.name().to_string(),
            message: "cannot add robots during a run (`add` events)".into(),
        })
    }

    /// Puts robot `robot` into the world (`true`, at its position and velocity
    /// now) or takes it out (`false`: no body, not sensed by anyone, in no contact,
    /// not moved, from the next [`Backend::sense`] on). The default refuses.
    fn set_present(&mut self, _robot: usize, _present: bool) -> Result<()> {
        Err(Error::Backend {
            backend: self.name().to_string(),
            message: "cannot take robots out of the world or put them in (`remove`/`add` events)".into(),
        })
    }

    /// The backend's whole state now, as bytes of its own format, for a
    /// checkpoint ([`crate::sim::Checkpoint`]): what [`Backend::restore_state`]
    /// needs to continue, on a backend built as this one was, exactly as this one
    /// would. The default refuses: a backend of your own is not saved unless it
    /// implements both.
    fn save_state(&self) -> Result<Vec<u8>> {
        Err(Error::Backend {
            backend: self.name().to_string(),
            message: "cannot save its state (checkpoints)".into(),
        })
    }

    /// Puts the backend into the state [`Backend::save_state`] gave, on a backend
    /// built for the same scenario, ranges and threads as the saved one (the
    /// robots of `add` events included). The default refuses.
    fn restore_state(&mut self, _state: &[u8]) -> Result<()> {
        Err(Error::Backend {
            backend: self.name().to_string(),
            message: "cannot restore a saved state (checkpoints)".into(),
        })
    }

    /// Unit heading vectors `(cos θ, sin θ)` of the robots now (point masses:
    /// `(1, 0)`); empty for a backend that simulates no unicycle robots.
    fn headings(&self) -> &[Vector2<f64>] {
        &[]
    }

    /// Turn rates ω of the robots now, rad/s (point masses: 0); empty for a
    /// backend that simulates no unicycle robots.
    fn turn_rates(&self) -> &[f64] {
        &[]
    }

    /// Like [`Backend::step`] for a scenario with unicycle robots: `forces` are
    /// world-frame forces (for a unicycle, its forward force along its heading
    /// at the start of the step) and `torques` the torques (N m; 0 for point
    /// masses), both held over the step. After the step, a unicycle's velocity
    /// is projected onto its new heading (no lateral slip). The default refuses:
    /// a backend must say that it simulates unicycles.
    fn step_unicycles(&mut self, forces: &[Vector2<f64>], torques: &[f64], t: f64) -> Result<()> {
        let _ = (forces, torques, t);
        Err(crate::error::Error::Backend {
            backend: self.name().to_string(),
            message: "this backend does not simulate unicycle robots".to_string(),
        })
    }
}
