//! Imperfect robots (DESIGN.md section 8): the parameter types of actuation
//! limits, imperfect sensing and fault events, and the actuator saturation.
//!
//! The scenario parses `[actuation]`, `[sensing]` and `[[events]]` into these
//! types; the simulation applies them as stages around any controller
//! ([`crate::sim::Simulation::limit`] and the sensing layer of
//! [`crate::sim::imperfect`]). All defaults are the paper's perfect robots.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::controller::SensingRanges;

/// Actuator limits (`[actuation]`); `None` means unlimited.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Actuation {
    /// N: the controller's force is scaled down to this norm.
    pub max_force: Option<f64>,
    /// m/s: the force is projected so that the velocity it leads to at the end of
    /// the step stays within this speed (see [`limit_speed`]).
    pub max_speed: Option<f64>,
    /// rad/s: a unicycle's turn rate stays within this at the end of every step
    /// (see [`crate::control::unicycle::command`]); point robots have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angular_speed: Option<f64>,
    /// N m: a unicycle's torque is clipped to this; point robots have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_torque: Option<f64>,
}

impl Actuation {
    /// True when nothing is limited (the paper's robots).
    pub fn is_unlimited(&self) -> bool {
        self.max_force.is_none()
            && self.max_speed.is_none()
            && self.max_angular_speed.is_none()
            && self.max_torque.is_none()
    }

    /// The limits of a unicycle robot.
    pub fn wheels(&self) -> crate::control::unicycle::WheelLimits {
        crate::control::unicycle::WheelLimits {
            max_force: self.max_force,
            max_speed: self.max_speed,
            max_angular_speed: self.max_angular_speed,
            max_torque: self.max_torque,
        }
    }

    /// The force a limited actuator applies when asked for `f`, on a robot of
    /// inverse mass `inv_mass` moving at `v`, over a step of `dt` s: first
    /// [`limit_force`], then [`limit_speed`].
    pub fn apply(&self, f: Vector2<f64>, v: Vector2<f64>, inv_mass: f64, dt: f64) -> Vector2<f64> {
        let mut f = f;
        if let Some(cap) = self.max_force {
            f = limit_force(f, cap);
        }
        if let Some(cap) = self.max_speed {
            f = limit_speed(f, v, inv_mass, dt, cap);
        }
        f
    }
}

/// `f` scaled down to the norm `cap` if it is longer (its direction kept).
pub fn limit_force(f: Vector2<f64>, cap: f64) -> Vector2<f64> {
    let n = f.norm();
    if n > cap { f * (cap / n) } else { f }
}

/// The force that keeps the end-of-step velocity within the speed `cap`.
///
/// Held over the step, `f` takes the velocity `v` to `w = v + dt f / m`. If
/// `|w| > cap`, the force is replaced by the one that takes `v` to the closest
/// admissible velocity, `cap w / |w|` (the projection of `w` onto the disc of
/// radius `cap`): `f' = m (cap w/|w| - v) / dt`. A robot at full speed can
/// still turn. The projection onto a convex set moves no point closer to `w`
/// than any admissible one, so when `|v| <= cap`, `|f'| <= |f|`: the speed
/// limit never undoes the force limit.
///
/// The substeps of both backends take the velocity from `v` to `w'` along the
/// segment between them (each substep adds the same increment), so when
/// `|v| <= cap` every substep's velocity is within the cap too, up to rounding.
pub fn limit_speed(f: Vector2<f64>, v: Vector2<f64>, inv_mass: f64, dt: f64, cap: f64) -> Vector2<f64> {
    let w = v + f * (inv_mass * dt);
    let n = w.norm();
    if n <= cap {
        return f;
    }
    (w * (cap / n) - v) / (inv_mass * dt)
}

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

/// What happens to a robot at an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The robot applies no more force: a passive body that others still sense
    /// (and, on rapier, collide with and push).
    Fail,
    /// The robot leaves the world: no body, not sensed by anyone, no force, no
    /// trajectory rows and no part in the metrics or membership from then on.
    Remove,
    /// A new robot (the next index) appears at the event's position and velocity.
    Add,
}

impl EventKind {
    /// `"fail"`, as in the scenario and `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Fail => "fail",
            EventKind::Remove => "remove",
            EventKind::Add => "add",
        }
    }
}

/// One fault event (`[[events]]`), at a whole step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Step index at which it takes effect: the forces computed from the state at
    /// that step on are affected.
    pub step: u64,
    /// Its time, s (`step dt`).
    pub t: f64,
    /// What happens.
    pub kind: EventKind,
    /// Which robot (for `add`, the new robot's index: the next one).
    pub robot: u32,
    /// For `add`: the new robot's state and body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<AddedRobot>,
}

/// The robot an `add` event puts into the world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AddedRobot {
    /// Its centre when it appears, m.
    pub position: Vector2<f64>,
    /// Its velocity when it appears, m/s.
    pub velocity: Vector2<f64>,
    /// kg (the scenario's `[robot] mass`).
    pub mass: f64,
    /// m (the scenario's `[robot] radius`).
    pub radius: f64,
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
    /// The ranges a backend must sense with so that the sensing layer can cut the
    /// sensed sets from its sets: the controller's `ranges`, widened under
    /// imperfect sensing by [`SensingErrors::margin`] (robots) and by
    /// [`SensingErrors::NOISE_SIGMAS`] position noises (obstacles), unchanged otherwise.
    pub fn widen(&self, ranges: SensingRanges, dt: f64) -> SensingRanges {
        if self.sensing.is_perfect() {
            return ranges;
        }
        SensingRanges {
            robots: ranges.robots + self.sensing.margin(dt, self.actuation.max_speed),
            obstacles: ranges.obstacles + SensingErrors::NOISE_SIGMAS * self.sensing.position_noise,
        }
    }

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
    fn force_is_saturated_by_its_norm() {
        let f = Vector2::new(30.0, 40.0); // norm 50
        assert_eq!(limit_force(f, 10.0), Vector2::new(6.0, 8.0));
        assert_eq!(limit_force(f, 50.0), f);
        assert_eq!(limit_force(f, 60.0), f);
    }

    #[test]
    fn speed_projection_by_hand() {
        // m = 2 (inv 0.5), dt = 0.1, v = (1, 0), f = (0, 40): w = (1, 2), |w| = sqrt 5.
        let (v, f) = (Vector2::new(1.0, 0.0), Vector2::new(0.0, 40.0));
        // cap 3 > sqrt 5: unchanged.
        assert_eq!(limit_speed(f, v, 0.5, 0.1, 3.0), f);
        // cap 1: w' = (1, 2)/sqrt 5, f' = 2 (w' - v)/0.1 = 20 (1/sqrt5 - 1, 2/sqrt5).
        let s5 = 5f64.sqrt();
        let want = Vector2::new(20.0 * (1.0 / s5 - 1.0), 40.0 / s5);
        let got = limit_speed(f, v, 0.5, 0.1, 1.0);
        assert!((got - want).norm() < 1e-12, "{got}");
        let w = v + got * 0.05;
        assert!((w.norm() - 1.0).abs() < 1e-15);
        // Not longer than the asked-for force.
        assert!(got.norm() <= f.norm());
    }

    #[test]
    fn apply_limits_force_then_speed() {
        let a = Actuation {
            max_force: Some(5.0),
            max_speed: Some(1.0),
            ..Default::default()
        };
        // At rest, f = (100, 0), m = 1, dt = 0.1: saturated to (5, 0); w = (0.5, 0): within.
        assert_eq!(
            a.apply(Vector2::new(100.0, 0.0), Vector2::zeros(), 1.0, 0.1),
            Vector2::new(5.0, 0.0)
        );
        // At v = (0.8, 0): w = (1.3, 0) -> (1, 0), f = (0.2/0.1) = (2, 0).
        let f = a.apply(Vector2::new(100.0, 0.0), Vector2::new(0.8, 0.0), 1.0, 0.1);
        assert!((f - Vector2::new(2.0, 0.0)).norm() < 1e-12, "{f}");
        assert!(Actuation::default().is_unlimited());
    }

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
        let r = SensingRanges {
            robots: 30.0,
            obstacles: 20.0,
        };
        let mut imp = Imperfections::default();
        assert_eq!(imp.widen(r, 0.01), r);
        imp.sensing = s;
        imp.actuation.max_speed = Some(3.0);
        let w = imp.widen(r, 0.01);
        assert!(
            (w.robots - 33.3).abs() < 1e-12 && (w.obstacles - 23.0).abs() < 1e-12,
            "{w:?}"
        );
    }
}
