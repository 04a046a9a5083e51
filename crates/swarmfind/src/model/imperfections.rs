//! Imperfect robots: the parameters of imperfect sensing (`[sensing]`) and all
//! of a scenario's imperfections together ([`Imperfections`]: actuation limits,
//! sensing errors, fault events). The defaults are the paper's perfect robots.
//!
//! The scenario parses `[actuation]`, `[sensing]` and `[[events]]` into these
//! types; the simulation applies them as stages around any controller
//! (docs/MODEL.md, "Imperfect robots").

use serde::{Deserialize, Serialize};

use super::actuation::Actuation;
use super::events::{AddedRobot, Event, EventKind};

/// Imperfect sensing (`[sensing]`); the default senses perfectly.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SensingErrors {
    /// m: standard deviation of the Gaussian noise on each coordinate of each
    /// sensed position (a neighbour's centre, an obstacle's closest point), drawn
    /// per observer, per observation, per step.
    pub position_noise: f64,
    /// m/s: the same for a neighbour's sensed velocity.
    pub velocity_noise: f64,
    /// Delay in whole steps: robot i sees robot j as j was `delay_steps` steps ago
    /// (and as at t = 0 before that), its own state as it is now.
    pub delay_steps: u32,
    /// Probability that an (observer, neighbour) observation is lost, each step.
    pub drop_probability: f64,
}

impl SensingErrors {
    /// Number of standard deviations of position noise the backend's ranges are
    /// widened by, so that a robot slightly out of range can be seen (a 2-D
    /// Gaussian exceeds 6 sigma with probability `exp(-18)`, about 1.5e-8).
    pub const NOISE_SIGMAS: f64 = 6.0;

    /// The speed assumed for the delay's margin when `[actuation] max_speed` is
    /// not given, m/s.
    pub const DELAY_SPEED: f64 = 10.0;

    /// True when sensing is perfect (the paper's robots).
    pub fn is_perfect(&self) -> bool {
        self.position_noise == 0.0
            && self.velocity_noise == 0.0
            && self.delay_steps == 0
            && self.drop_probability == 0.0
    }

    /// How much farther than a controller's range the backend must sense, m, so
    /// that the sensed sets can be cut from its sets: `6 position_noise` plus
    /// `delay max_speed` (or `delay` times [`Self::DELAY_SPEED`] without a speed cap).
    pub fn margin(&self, dt: f64, max_speed: Option<f64>) -> f64 {
        let delay = self.delay_steps as f64 * dt;
        Self::NOISE_SIGMAS * self.position_noise + delay * max_speed.unwrap_or(Self::DELAY_SPEED)
    }
}

/// Every imperfection of a scenario; the default is the paper's perfect robots.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Imperfections {
    /// `[actuation]`.
    pub actuation: Actuation,
    /// `[sensing]`.
    pub sensing: SensingErrors,
    /// `[[events]]`, in time order (file order among events at the same step).
    pub events: Vec<Event>,
}

impl Imperfections {
    /// The robots the `add` events put into the world, in index order (the
    /// first is robot `n`, `n` the number of robots at t = 0), with their events.
    pub fn added(&self) -> impl Iterator<Item = (&Event, &AddedRobot)> {
        self.events.iter().filter_map(|e| e.body.as_ref().map(|b| (e, b)))
    }

    /// Whether robots leave or join the world during the run (`remove` or `add`
    /// events); without them every robot is present throughout.
    pub fn changes_presence(&self) -> bool {
        self.events.iter().any(|e| e.kind != EventKind::Fail)
    }

    /// True when the robots are the paper's (no table given, or only defaults).
    pub fn is_none(&self) -> bool {
        self.actuation.is_unlimited() && self.sensing.is_perfect() && self.events.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margin_adds_noise_sigmas_and_delay_travel() {
        let s = SensingErrors {
            position_noise: 0.5,
            delay_steps: 10,
            ..Default::default()
        };
        // 6 * 0.5 + 10 * 0.01 * 3 = 3.3
        assert!((s.margin(0.01, Some(3.0)) - 3.3).abs() < 1e-12);
        // without a cap: 3 + 0.1 * 10 = 4
        assert!((s.margin(0.01, None) - 4.0).abs() < 1e-12);
        assert!(!s.is_perfect());
        assert!(SensingErrors::default().is_perfect());
    }
}
