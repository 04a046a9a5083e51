//! Unicycle (wheeled, differential-drive) robots: the model's parameter types
//! and the hand-point feedback linearisation that lets any controller of point
//! masses drive them (docs/MODEL.md, "Wheeled robots", has the derivation).
//!
//! A unicycle has a centre `p`, a heading `θ` with `e = (cos θ, sin θ)` and
//! `e⊥ = (−sin θ, cos θ)`, a forward speed `v` and a turn rate `ω`, and no
//! lateral velocity: `ṗ = v e`, `θ̇ = ω`. It is driven by a forward force `F`
//! and a torque `τ`: `m v̇ = F`, `I ω̇ = τ`. Its hand point, `L` ahead of the
//! centre, is `p_h = p + L e`, with
//!
//! ```text
//! ṗ_h = v e + L ω e⊥
//! p̈_h = (v̇ − L ω²) e + (v ω + L ω̇) e⊥
//! ```
//!
//! so the hand point has exactly the acceleration `a` when
//! `v̇ = e·a + L ω²` and `ω̇ = (e⊥·a − v ω)/L` ([`drive`]). The controller's force
//! `u` asks for `a = u/m`; [`command`] turns it into `(F, τ)` and applies the
//! actuator limits.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A unicycle robot's model (`[robot] model = "unicycle"`): its initial heading,
/// its moment of inertia and its hand distance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Unicycle {
    /// Initial heading θ, rad (0: along +x).
    pub heading: f64,
    /// Moment of inertia about the centre, kg m² (default that of a uniform disc, m r²/2).
    pub inertia: f64,
    /// Distance of the hand point ahead of the centre, m (default the radius).
    pub handle: f64,
}

impl Unicycle {
    /// The unit heading vector `e = (cos θ, sin θ)` of the initial heading, as both
    /// backends start from it (the same two numbers on both).
    pub fn initial_direction(&self) -> Vector2<f64> {
        let (s, c) = self.heading.sin_cos();
        Vector2::new(c, s)
    }
}

/// The actuator limits of a unicycle (`[actuation]`); `None` means unlimited.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UnicycleLimits {
    /// N: `|F| <= max_force`.
    pub max_force: Option<f64>,
    /// m/s: `|v| <= max_speed` at the end of every step.
    pub max_speed: Option<f64>,
    /// rad/s: `|ω| <= max_angular_speed` at the end of every step.
    pub max_angular_speed: Option<f64>,
    /// N m: `|τ| <= max_torque`.
    pub max_torque: Option<f64>,
}

/// `e⊥ = (−sin θ, cos θ)` of the unit heading `e`.
#[inline]
pub fn perp(e: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-e.y, e.x)
}

/// The hand point `p + L e`.
#[inline]
pub fn hand_point(p: Vector2<f64>, e: Vector2<f64>, handle: f64) -> Vector2<f64> {
    p + e * handle
}

/// The hand point's velocity `ṗ + L ω e⊥` (with `ṗ = v e` for a robot that does not slip).
#[inline]
pub fn hand_velocity(velocity: Vector2<f64>, e: Vector2<f64>, omega: f64, handle: f64) -> Vector2<f64> {
    velocity + perp(e) * (handle * omega)
}

/// The forward and angular accelerations `(v̇, ω̇)` that give the hand point the
/// acceleration `a`, for heading `e`, forward speed `v`, turn rate `omega` and
/// hand distance `handle` > 0: `v̇ = e·a + L ω²`, `ω̇ = (e⊥·a − v ω)/L`.
#[inline]
pub fn drive(a: Vector2<f64>, e: Vector2<f64>, v: f64, omega: f64, handle: f64) -> (f64, f64) {
    let along = e.x * a.x + e.y * a.y;
    let across = -e.y * a.x + e.x * a.y;
    (along + handle * omega * omega, (across - v * omega) / handle)
}

/// The hand point's acceleration under forward acceleration `v_dot` and angular
/// acceleration `omega_dot`: `(v̇ − L ω²) e + (v ω + L ω̇) e⊥` (the inverse of [`drive`]).
pub fn hand_acceleration(v_dot: f64, omega_dot: f64, e: Vector2<f64>, v: f64, omega: f64, handle: f64) -> Vector2<f64> {
    e * (v_dot - handle * omega * omega) + perp(e) * (v * omega + handle * omega_dot)
}

/// The forward force `F` and the torque `τ` a unicycle applies, held over a step
/// of `dt` s, when its controller asks for the force `u` on its hand point.
///
/// `F = m v̇` and `τ = I ω̇` from [`drive`] with `a = u/m`, then the limits: `|F|`
/// clipped to `max_force`, `|τ|` to `max_torque`; then, if the step would take
/// `v` to `w = v + dt F/m` with `|w| > max_speed`, `F = m (max_speed sign(w) − v)/dt`
/// (and the same for `ω` with `max_angular_speed` and `τ`). Like the point
/// model's speed limit, this never lengthens `F` or `τ` when the robot starts
/// within its limits. With limits, the hand point no longer gets exactly `a`.
#[allow(clippy::too_many_arguments)]
pub fn command(
    u: Vector2<f64>,
    e: Vector2<f64>,
    v: f64,
    omega: f64,
    model: &Unicycle,
    mass: f64,
    limits: &UnicycleLimits,
    dt: f64,
) -> (f64, f64) {
    let (v_dot, omega_dot) = drive(u / mass, e, v, omega, model.handle);
    let mut force = mass * v_dot;
    let mut torque = model.inertia * omega_dot;
    if let Some(cap) = limits.max_force {
        force = force.clamp(-cap, cap);
    }
    if let Some(cap) = limits.max_torque {
        torque = torque.clamp(-cap, cap);
    }
    if let Some(cap) = limits.max_speed {
        let w = v + dt * force / mass;
        if w.abs() > cap {
            force = mass * (cap.copysign(w) - v) / dt;
        }
    }
    if let Some(cap) = limits.max_angular_speed {
        let w = omega + dt * torque / model.inertia;
        if w.abs() > cap {
            torque = model.inertia * (cap.copysign(w) - omega) / dt;
        }
    }
    (force, torque)
}

/// One substep of the rotation, as rapier 0.36 integrates it in 2-D
/// (`RigidBodyVelocity::integrate_linearized`): the unit complex `(c, s)` turned
/// by the small angle `dang = ω h` to `(c − dang s, s + dang c)`, then normalised.
/// Both backends turn their robots with this, so they agree to the bit.
#[inline]
pub fn turn(e: Vector2<f64>, dang: f64) -> Vector2<f64> {
    let c = e.x - dang * e.y;
    let s = e.y + dang * e.x;
    let len = (c * c + s * s).sqrt();
    if len > f64::EPSILON {
        Vector2::new(c / len, s / len)
    } else {
        Vector2::new(1.0, 0.0)
    }
}

/// The no-slip constraint as both backends enforce it after each step: the
/// velocity projected onto the heading `e`, `(vel·e) e`.
#[inline]
pub fn no_slip(velocity: Vector2<f64>, e: Vector2<f64>) -> Vector2<f64> {
    let v = velocity.x * e.x + velocity.y * e.y;
    Vector2::new(e.x * v, e.y * v)
}

/// The heading angle of the unit vector `e`, rad in (−π, π].
#[inline]
pub fn angle(e: Vector2<f64>) -> f64 {
    e.y.atan2(e.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn hand_point_and_velocity_by_hand() {
        // θ = 90°: e = (0, 1), e⊥ = (−1, 0).
        let e = Vector2::new(0.0, 1.0);
        assert_eq!(hand_point(Vector2::new(2.0, 3.0), e, 0.5), Vector2::new(2.0, 3.5));
        // v = 2 along e, ω = 4, L = 0.5: ṗ_h = (0, 2) + 0.5 * 4 * (−1, 0) = (−2, 2).
        assert_eq!(
            hand_velocity(Vector2::new(0.0, 2.0), e, 4.0, 0.5),
            Vector2::new(-2.0, 2.0)
        );
    }

    #[test]
    fn drive_by_hand() {
        // θ = 0, v = 1, ω = 2, L = 0.5, a = (3, 4):
        // v̇ = 3 + 0.5 * 4 = 5, ω̇ = (4 − 1 * 2)/0.5 = 4.
        let (vd, wd) = drive(Vector2::new(3.0, 4.0), Vector2::new(1.0, 0.0), 1.0, 2.0, 0.5);
        assert_eq!((vd, wd), (5.0, 4.0));
        // and back: (5 − 0.5 * 4) e + (1 * 2 + 0.5 * 4) e⊥ = (3, 4).
        let a = hand_acceleration(vd, wd, Vector2::new(1.0, 0.0), 1.0, 2.0, 0.5);
        assert_eq!(a, Vector2::new(3.0, 4.0));
    }

    /// The hand point's acceleration is the one asked for, at any heading, speed
    /// and turn rate: checked against the hand-point formula, and by finite
    /// differences of the hand point's velocity along the exact unicycle motion.
    #[test]
    fn hand_acceleration_is_the_requested_one() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(17);
        for _ in 0..1000 {
            let theta = rng.random_range(-10.0..10.0);
            let e = Vector2::new(f64::cos(theta), f64::sin(theta));
            let v = rng.random_range(-5.0..5.0);
            let omega = rng.random_range(-3.0..3.0);
            let handle = rng.random_range(0.05..3.0);
            let a = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
            let (vd, wd) = drive(a, e, v, omega, handle);
            let got = hand_acceleration(vd, wd, e, v, omega, handle);
            assert!(close(got.x, a.x, 1e-12) && close(got.y, a.y, 1e-12), "{got:?} vs {a:?}");
            // Finite differences: ṗ_h(t) = v(t) e(θ(t)) + L ω(t) e⊥(θ(t)) with
            // v(t) = v + v̇ t, ω(t) = ω + ω̇ t, θ(t) = θ + ω t + ω̇ t²/2.
            let hv = |t: f64| {
                let th = theta + omega * t + 0.5 * wd * t * t;
                let e = Vector2::new(th.cos(), th.sin());
                hand_velocity(e * (v + vd * t), e, omega + wd * t, handle)
            };
            let h = 1e-5;
            let fd = (hv(h) - hv(-h)) / (2.0 * h);
            let scale = 1.0 + a.norm() + v.abs() * omega.abs() + handle * omega * omega;
            assert!((fd - a).norm() < 1e-6 * scale, "{fd:?} vs {a:?}");
        }
    }

    #[test]
    fn command_is_mass_and_inertia_times_the_drive() {
        let model = Unicycle {
            heading: 0.0,
            inertia: 0.5,
            handle: 0.5,
        };
        // m = 2: a = u/m = (3, 4) as in drive_by_hand: F = 2 * 5, τ = 0.5 * 4.
        let (f, t) = command(
            Vector2::new(6.0, 8.0),
            Vector2::new(1.0, 0.0),
            1.0,
            2.0,
            &model,
            2.0,
            &UnicycleLimits::default(),
            0.01,
        );
        assert_eq!((f, t), (10.0, 2.0));
    }

    #[test]
    fn limits_clip_force_torque_and_speeds() {
        let model = Unicycle {
            heading: 0.0,
            inertia: 0.5,
            handle: 0.5,
        };
        let (u, e) = (Vector2::new(6.0, 8.0), Vector2::new(1.0, 0.0));
        let lim = UnicycleLimits {
            max_force: Some(4.0),
            max_torque: Some(1.5),
            ..Default::default()
        };
        assert_eq!(command(u, e, 1.0, 2.0, &model, 2.0, &lim, 0.01), (4.0, 1.5));
        // v = 1, F = 10, m = 2, dt = 0.1: w = 1.5 > 1.2, so F = 2 (1.2 − 1)/0.1 = 4.
        // ω = 2, τ = 2, I = 0.5: w = 2.4 > 2.1, so τ = 0.5 (2.1 − 2)/0.1 = 0.5.
        let lim = UnicycleLimits {
            max_speed: Some(1.2),
            max_angular_speed: Some(2.1),
            ..Default::default()
        };
        let (f, t) = command(u, e, 1.0, 2.0, &model, 2.0, &lim, 0.1);
        assert!(close(f, 4.0, 1e-12) && close(t, 0.5, 1e-12), "{f} {t}");
        // backwards: v = −1 under a braking-then-reversing force stays within −1.2.
        let (f, _) = command(Vector2::new(-40.0, 0.0), e, -1.0, 0.0, &model, 2.0, &lim, 0.1);
        assert!(close(f, 2.0 * (-1.2 + 1.0) / 0.1, 1e-12), "{f}");
    }

    #[test]
    fn turn_keeps_a_unit_vector_and_turns_by_the_angle() {
        let e = turn(Vector2::new(1.0, 0.0), 0.01);
        assert!(close(e.norm(), 1.0, 1e-15));
        // atan(0.01) exactly: (1, 0.01)/|.|
        assert!(close(angle(e), 0.01f64.atan(), 1e-15));
        // 100 small turns of 0.001 rad: close to 0.1 rad (the linearisation's error is O(dang³)).
        let mut e = Vector2::new(1.0, 0.0);
        for _ in 0..100 {
            e = turn(e, 0.001);
        }
        assert!((angle(e) - 0.1).abs() < 1e-6, "{}", angle(e));
    }

    #[test]
    fn no_slip_projects_onto_the_heading() {
        let e = Vector2::new(0.6, 0.8);
        let v = no_slip(Vector2::new(1.0, 0.0), e);
        assert!(close(v.x, 0.36, 1e-15) && close(v.y, 0.48, 1e-15));
        assert_eq!(no_slip(Vector2::new(-0.8, 0.6), e), Vector2::new(0.0, 0.0));
    }
}
