//! Actuator limits (`[actuation]`): the force cap, the speed cap, and a
//! unicycle's turn-rate and torque limits (docs/MODEL.md, "Imperfect robots").

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// Actuator limits (`[actuation]`); `None` means unlimited.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Actuation {
    /// N: the controller's force is scaled down to this norm.
    pub max_force: Option<f64>,
    /// m/s: the force is projected so that the velocity it leads to at the end of
    /// the step stays within this speed (see [`limit_speed`]).
    pub max_speed: Option<f64>,
    /// rad/s: a unicycle's turn rate stays within this at the end of every step
    /// (see [`super::unicycle::command`]); point robots have none.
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
    pub fn unicycle_limits(&self) -> super::unicycle::UnicycleLimits {
        super::unicycle::UnicycleLimits {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_is_saturated_by_its_norm() {
        let f = Vector2::new(30.0, 40.0); // norm 50
        assert_eq!(limit_force(f, 10.0), Vector2::new(6.0, 8.0));
        assert_eq!(limit_force(f, 50.0), f);
        assert_eq!(limit_force(f, 60.0), f);
        assert_eq!(limit_force(Vector2::zeros(), 1.0), Vector2::zeros());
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
    fn every_substep_stays_within_the_speed_cap() {
        // v = (1, 0), f = (0, 10), m = 1, dt = 0.1: w = (1, 1), |w| = sqrt 2 > 1.2. The
        // substeps add equal parts of dt f / m, so their velocities lie on the segment
        // from v to the capped w: within the cap (a disc) at each of 4 substeps.
        let (v0, dt) = (Vector2::new(1.0, 0.0), 0.1);
        let f = limit_speed(Vector2::new(0.0, 10.0), v0, 1.0, dt, 1.2);
        let k = 1.2 / 2f64.sqrt();
        assert!((f - Vector2::new((k - 1.0) / dt, k / dt)).norm() < 1e-12, "{f}");
        let mut v = v0;
        for _ in 0..4 {
            v += f * (dt / 4.0);
            assert!(v.norm() <= 1.2 + 1e-12, "{v}");
        }
        assert!((v.norm() - 1.2).abs() < 1e-12);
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
}
