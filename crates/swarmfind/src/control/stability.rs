//! The step-size bound: is `dt` small enough for the stiffest force term at the
//! scenario's closest initial distances? (`docs/RELIABILITY.md`, "Stability bound".)
//!
//! Both backends hold the controller's force `u` over the step and split the step
//! into `K = substeps` substeps of `h = dt/K`, each `v += h u/m; p += h v`. On a
//! linearised spring-damper `m x'' = -k x - c x'` (with `w2 = k/m`, `g = c/m`) one
//! step of that scheme is
//!
//! ```text
//! v' = v - dt (w2 x + g v)
//! x' = x + dt v - c_K dt^2 (w2 x + g v),      c_K = (K + 1) / (2 K)
//! ```
//!
//! whose characteristic polynomial is `z^2 - T z + D` with
//! `T = 2 - c_K W - G`, `D = 1 - G + (1 - c_K) W`, `W = w2 dt^2`, `G = g dt`.
//! Both roots lie inside the unit circle (Jury's conditions) iff
//!
//! 1. `W / K + 2 G < 4` (no root at -1: the step-to-step flip), i.e.
//!    `dt < 4 / (g + sqrt(g^2 + 4 w2 / K))`: the bound [`dt_max`] returns; for
//!    `K = 1` and `g = 0` this is the textbook `dt < 2 / omega`;
//! 2. `D < 1`, i.e. `G > W (K - 1) / (2 K)`: for `K > 1` the held force makes the
//!    scheme gain energy, and damping must outweigh it. [`spectral_radius`]
//!    gives the per-step growth factor, so this weak (slow) growth can be judged.
//!
//! (`W > 0` covers the third condition, and the first implies `D > -1`.)
//!
//! [`StabilityMonitor`] evaluates both conditions on the live state of a run, step
//! by step, at the closest robot pair and the closest obstacle approach.

use std::fmt;

use super::snapshot::Sensing;
use crate::model::{LinkParams, ObstacleParams, Params};
use nalgebra::Vector2;

/// `|dF/dd|` of the link force of eq. 15 at distance `d` (N/m): the repulsion's
/// slope `k1 q^2 (3q - 2)/(d + k2)` with `q = (r0 + k2)/(d + k2)` below `r0`,
/// the attraction's `2 k3` between `r0` and `r_alpha`, 0 beyond.
pub fn link_stiffness(d: f64, p: &LinkParams) -> f64 {
    let r0 = p.desired_distance;
    if d < r0 {
        let s = d.max(0.0) + p.k2;
        let q = (r0 + p.k2) / s;
        p.k1 * q * q * (3.0 * q - 2.0) / s
    } else if d <= p.range {
        2.0 * p.k3
    } else {
        0.0
    }
}

/// `|dF/dd|` of the obstacle force of eq. 19 at surface distance `d` (N/m):
/// `k_o q^2 (3q - 2)/(d + k_delta)` with `q = (r_beta + k_delta)/(d + k_delta)`
/// below `r_beta`, 0 at and beyond it.
pub fn obstacle_stiffness(d: f64, p: &ObstacleParams) -> f64 {
    if d >= p.range {
        return 0.0;
    }
    let s = d.max(0.0) + p.offset;
    let q = (p.range + p.offset) / s;
    p.gain * q * q * (3.0 * q - 2.0) / s
}

/// The largest stable step of the held-force substepped scheme on
/// `x'' = -w2 x - g x'` with `substeps` substeps: `4 / (g + sqrt(g^2 + 4 w2 / K))`
/// (condition 1 of the module docs). Infinite when `w2 = g = 0`.
pub fn dt_max(w2: f64, g: f64, substeps: u32) -> f64 {
    let k = substeps.max(1) as f64;
    let denom = g + (g * g + 4.0 * w2 / k).sqrt();
    if denom > 0.0 { 4.0 / denom } else { f64::INFINITY }
}

/// The spectral radius of one step of the scheme (the factor by which a
/// linearised oscillation grows, > 1, or decays, < 1, per step).
pub fn spectral_radius(w2: f64, g: f64, dt: f64, substeps: u32) -> f64 {
    let k = substeps.max(1) as f64;
    let c = (k + 1.0) / (2.0 * k);
    let (ww, gg) = (w2 * dt * dt, g * dt);
    let t = 2.0 - c * ww - gg;
    let d = 1.0 - gg + (1.0 - c) * ww;
    let disc = t * t - 4.0 * d;
    if disc >= 0.0 {
        let s = disc.sqrt();
        ((t + s) / 2.0).abs().max(((t - s) / 2.0).abs())
    } else {
        d.sqrt() // complex pair: |z|^2 = D
    }
}

/// One linearised spring-damper of a force term, per unit mass.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Which force term, and where it was evaluated.
    pub term: String,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping acting on the same coordinate, N s/m.
    pub damping: f64,
    /// The mass, kg (a pair's relative coordinate counts its stiffness and damping twice instead).
    pub mass: f64,
    /// [`dt_max`] of this mode, s.
    pub dt_max: f64,
}

fn mode(term: String, stiffness: f64, damping: f64, mass: f64, substeps: u32) -> Mode {
    Mode {
        dt_max: dt_max(stiffness / mass, damping / mass, substeps),
        term,
        stiffness,
        damping,
        mass,
    }
}

/// The linearised modes of every force term at the closest initial distances,
/// with the lightest robot's mass (conservative).
///
/// - link repulsion (eq. 15) at the closest initial robot distance, for the pair's
///   relative coordinate: stiffness `2 |dF/dd|`, damping `2 k_jv` plus the
///   target's and the VAP's damping (robots start free);
/// - link attraction: stiffness `2 * 2 k3`, the same damping;
/// - obstacle repulsion (eq. 19) at the closest initial surface distance:
///   `|dF/dd|`, damping `k_ov` + target + VAP;
/// - the VAP spring inside `r_delta`: `2 k_vap / r_delta`, damping VAP + target;
/// - the target spring inside `r_tau`: `k_t / r_tau`, damping target.
pub fn modes(params: &Params, substeps: u32, mass: f64, robots: Option<f64>, obstacle: Option<f64>) -> Vec<Mode> {
    let (l, o, vap, t) = (&params.link, &params.obstacle, &params.vap, &params.target);
    let individual = t.damping + vap.damping;
    let pair_damping = 2.0 * l.damping + individual;
    let mut out = Vec::new();
    if let Some(d) = robots.filter(|&d| d < l.desired_distance) {
        out.push(mode(
            format!("link repulsion (eq. 15) at the closest initial robot distance {d:.3} m"),
            2.0 * link_stiffness(d, l),
            pair_damping,
            mass,
            substeps,
        ));
    }
    out.push(mode(
        "link attraction (eq. 15, 2 k3)".to_string(),
        2.0 * 2.0 * l.k3,
        pair_damping,
        mass,
        substeps,
    ));
    if let Some(d) = obstacle.filter(|&d| d < o.range) {
        out.push(mode(
            format!("obstacle repulsion (eq. 19) at the closest initial surface distance {d:.3} m"),
            obstacle_stiffness(d, o),
            o.damping + individual,
            mass,
            substeps,
        ));
    }
    out.push(mode(
        "VAP spring (eq. 10)".to_string(),
        2.0 * vap.gain / vap.range,
        individual,
        mass,
        substeps,
    ));
    out.push(mode(
        "target spring (eq. 21)".to_string(),
        t.gain / t.range,
        t.damping,
        mass,
        substeps,
    ));
    out
}

/// The two bodies of the closest approach where a run left the stability bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Approach {
    /// Two robots (`a < b`), under the link term.
    Robots {
        /// The lower robot index.
        a: usize,
        /// The higher robot index.
        b: usize,
    },
    /// A robot and an obstacle, under the obstacle term.
    Obstacle {
        /// The robot.
        robot: usize,
        /// The obstacle.
        obstacle: usize,
    },
}

impl fmt::Display for Approach {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Approach::Robots { a, b } => write!(f, "robots {a} and {b}"),
            Approach::Obstacle { robot, obstacle } => write!(f, "robot {robot} and obstacle {obstacle}"),
        }
    }
}

/// Which of the scheme's two stability conditions (module docs) the closest approach broke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cause {
    /// Condition 1: `dt` above [`dt_max`] at that distance (the step-to-step flip).
    Flip,
    /// Condition 2: the held force's energy gain outweighs the damping there, and a
    /// perturbation of the closest approach's mode has grown by this factor
    /// (at least [`GROWTH_LIMIT`]) over the steps since it last decayed.
    Growth(f64),
}

/// The growth factor of condition 2 at which [`StabilityMonitor`] reports a
/// departure: 10. (Measured, docs/RELIABILITY.md: the no-contact regime at dt
/// 0.01 peaks below 1.7, a collapsing lattice passes 10 ten seconds before its
/// first contact.)
pub const GROWTH_LIMIT: f64 = 10.0;

/// The first instant a run left the stability bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Departure {
    /// Simulated time, s.
    pub t: f64,
    /// Which pair.
    pub approach: Approach,
    /// Their distance, m (centre to centre, or centre to surface).
    pub distance: f64,
    /// The largest step the broken condition allows at that distance, s: [`dt_max`]
    /// for [`Cause::Flip`], the smaller of both conditions' bounds for [`Cause::Growth`].
    pub dt_allowed: f64,
    /// The run's step, s.
    pub dt: f64,
    /// Which condition.
    pub cause: Cause,
}

impl fmt::Display for Departure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let term = match self.approach {
            Approach::Robots { .. } => "link term (eq. 15)",
            Approach::Obstacle { .. } => "obstacle term (eq. 19)",
        };
        write!(
            f,
            "at t = {} s the run left the stability bound: {} are {:.4} m apart, where the {term} \
             allows dt < {:.4} s, and dt = {} s",
            self.t, self.approach, self.distance, self.dt_allowed, self.dt
        )?;
        match self.cause {
            Cause::Flip => write!(f, " (the step-to-step flip)")?,
            Cause::Growth(g) => write!(f, " (a perturbation there has grown {g:.1}-fold)")?,
        }
        write!(
            f,
            "; the run goes on, but it is likely no longer physically meaningful (see docs/RELIABILITY.md)"
        )
    }
}

/// One closest approach: which, how far, the stiffness and damping of its mode.
struct Candidate {
    distance: f64,
    w2: f64,
    g: f64,
    which: usize,
}

/// Checks, step by step, the closest robot pair under the link term at its
/// distance and the closest obstacle approach under the obstacle term, with the
/// modes [`modes`] uses (a pair's relative coordinate, the lightest robot's mass,
/// free robots' damping), and keeps the first departure: `dt` above [`dt_max`]
/// there (condition 1), or a growth by [`GROWTH_LIMIT`] of the closest approach's
/// mode accumulated over consecutive steps from the per-step factor
/// [`spectral_radius`] (condition 2; the sum of its logarithms, floored at 0, so
/// that a close pass that separates again decays). It never stops a run.
#[derive(Debug, Clone)]
pub struct StabilityMonitor {
    link: LinkParams,
    obstacle: ObstacleParams,
    pair_damping: f64,
    obstacle_damping: f64,
    mass: f64,
    substeps: u32,
    dt: f64,
    growth: f64,
    departure: Option<Departure>,
}

impl StabilityMonitor {
    /// A monitor for a run with these parameters, step, substeps and lightest robot mass.
    pub fn new(params: &Params, dt: f64, substeps: u32, mass: f64) -> Self {
        let individual = params.target.damping + params.vap.damping;
        StabilityMonitor {
            link: params.link.clone(),
            obstacle: params.obstacle.clone(),
            pair_damping: 2.0 * params.link.damping + individual,
            obstacle_damping: params.obstacle.damping + individual,
            mass,
            substeps,
            dt,
            growth: 0.0,
            departure: None,
        }
    }

    fn robot_mode(&self, d: f64) -> (f64, f64) {
        let m = self.mass;
        (2.0 * link_stiffness(d, &self.link) / m, self.pair_damping / m)
    }

    fn obstacle_mode(&self, d: f64) -> (f64, f64) {
        let m = self.mass;
        (obstacle_stiffness(d, &self.obstacle) / m, self.obstacle_damping / m)
    }

    /// The largest step for a robot pair at centre distance `d` by condition 1, s
    /// (`dt_max` of the first mode of [`modes`] there).
    pub fn robot_bound(&self, d: f64) -> f64 {
        let (w2, g) = self.robot_mode(d);
        dt_max(w2, g, self.substeps)
    }

    /// The largest step for a robot at surface distance `d` from an obstacle by condition 1, s.
    pub fn obstacle_bound(&self, d: f64) -> f64 {
        let (w2, g) = self.obstacle_mode(d);
        dt_max(w2, g, self.substeps)
    }

    /// The largest step at which a mode is stable by both conditions:
    /// `min(dt_max, 2 K g / ((K - 1) w2))` (condition 2 reads `G > W (K - 1) / (2 K)`).
    fn allowed(&self, w2: f64, g: f64) -> f64 {
        let k = self.substeps.max(1) as f64;
        let gain = if k > 1.0 && w2 > 0.0 {
            2.0 * k * g / ((k - 1.0) * w2)
        } else {
            f64::INFINITY
        };
        dt_max(w2, g, self.substeps).min(gain)
    }

    /// The first departure so far.
    pub fn departure(&self) -> Option<&Departure> {
        self.departure.as_ref()
    }

    /// Takes in the sensed state at time `t` (the closest pair from
    /// `sensing.closest_pair_sq`, the closest obstacle from its hits). Returns the
    /// departure if it happens at this call; after one, nothing more is checked.
    pub fn observe(&mut self, t: f64, positions: &[Vector2<f64>], sensing: &Sensing) -> Option<&Departure> {
        if self.departure.is_some() {
            return None;
        }
        let dr = sensing.closest_pair_sq.sqrt();
        let robots = dr.is_finite().then(|| {
            let (w2, g) = self.robot_mode(dr);
            Candidate {
                distance: dr,
                w2,
                g,
                which: usize::MAX,
            }
        });
        let obstacle = sensing
            .obstacles
            .hits
            .iter()
            .enumerate()
            .min_by(|x, y| x.1.distance.total_cmp(&y.1.distance))
            .map(|(k, hit)| {
                let (w2, g) = self.obstacle_mode(hit.distance);
                Candidate {
                    distance: hit.distance,
                    w2,
                    g,
                    which: k,
                }
            });
        // The approach whose mode grows fastest this step.
        let rho = |c: &Candidate| spectral_radius(c.w2, c.g, self.dt, self.substeps);
        let worst = match (robots, obstacle) {
            (Some(r), Some(o)) => Some(if rho(&o) > rho(&r) { o } else { r }),
            (r, o) => r.or(o),
        }?;
        let r = rho(&worst);
        self.growth = (self.growth + r.ln()).max(0.0);
        let cause = if self.dt > dt_max(worst.w2, worst.g, self.substeps) {
            Cause::Flip
        } else if self.growth >= GROWTH_LIMIT.ln() {
            Cause::Growth(self.growth.exp())
        } else {
            return None;
        };
        let approach = if worst.which == usize::MAX {
            let (a, b) = closest_neighbours(positions, sensing);
            Approach::Robots { a, b }
        } else {
            // The row holding hit k: the last robot whose row starts at or before k.
            let k = worst.which;
            Approach::Obstacle {
                robot: sensing.obstacles.offsets.partition_point(|&o| o as usize <= k) - 1,
                obstacle: sensing.obstacles.hits[k].obstacle as usize,
            }
        };
        self.departure = Some(Departure {
            t,
            approach,
            distance: worst.distance,
            dt_allowed: match cause {
                Cause::Flip => dt_max(worst.w2, worst.g, self.substeps),
                Cause::Growth(_) => self.allowed(worst.w2, worst.g),
            },
            dt: self.dt,
            cause,
        });
        self.departure.as_ref()
    }
}

/// The closest pair among the sensed neighbours (`a < b`).
fn closest_neighbours(positions: &[Vector2<f64>], sensing: &Sensing) -> (usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for i in 0..sensing.neighbours.len() {
        for &j in sensing.neighbours.of(i) {
            let j = j as usize;
            if j > i {
                let d2 = (positions[i] - positions[j]).norm_squared();
                if d2 < best.0 {
                    best = (d2, i, j);
                }
            }
        }
    }
    (best.1, best.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    #[test]
    fn stiffness_by_hand() {
        let l = LinkParams::default(); // r0 20, r_alpha 30, k1 50, k2 1.2, k3 1.8
        // d = 10: q = 21.2/11.2; 50 q^2 (3q - 2) / 11.2
        assert!(close(link_stiffness(10.0, &l), 58.839_212_502_603_1));
        // d = 3 (three robot radii): q = 21.2/4.2
        assert!(close(link_stiffness(3.0, &l), 3_986.425_409_165_933_6));
        // at r0 from below: q = 1, 50 / 21.2; above: 2 k3 = 3.6; beyond r_alpha: 0
        assert!(close(link_stiffness(20.0 - 1e-12, &l), 50.0 / 21.2));
        assert_eq!(link_stiffness(25.0, &l), 3.6);
        assert_eq!(link_stiffness(30.5, &l), 0.0);
        let o = ObstacleParams::default(); // r_beta 30, k 100, k_delta 1
        // d = 10: q = 31/11; 100 q^2 (3q - 2)/11
        assert!(close(obstacle_stiffness(10.0, &o), 466.026_910_730_141_4));
        assert_eq!(obstacle_stiffness(30.0, &o), 0.0);
        // a centre on the surface: q = 31, 100 * 961 * 91 = 8 745 100
        assert!(close(obstacle_stiffness(0.0, &o), 8_745_100.0));
    }

    #[test]
    fn stiffness_is_the_slope_of_the_force() {
        let (l, o) = (LinkParams::default(), ObstacleParams::default());
        for d in [0.5, 3.0, 10.0, 19.0, 25.0] {
            let e = 1e-6;
            let slope =
                (crate::control::link::magnitude(d - e, &l) - crate::control::link::magnitude(d + e, &l)) / (2.0 * e);
            assert!(
                (slope.abs() - link_stiffness(d, &l)).abs() < 1e-4 * slope.abs().max(1.0),
                "link at {d}"
            );
            let slope = (crate::control::obstacle::magnitude(d - e, &o)
                - crate::control::obstacle::magnitude(d + e, &o))
                / (2.0 * e);
            assert!(
                (slope - obstacle_stiffness(d, &o)).abs() < 1e-4 * slope.max(1.0),
                "obstacle at {d}"
            );
        }
    }

    #[test]
    fn dt_max_by_hand() {
        // undamped, one substep: 2 / omega = 2 / 10
        assert!(close(dt_max(100.0, 0.0, 1), 0.2));
        // undamped, four substeps: 2 sqrt(K) / omega = 0.4 (not 2 K / omega = 0.8)
        assert!(close(dt_max(100.0, 0.0, 4), 0.4));
        // damped, one substep: 4 / (2 + sqrt(4 + 12)) = 2/3
        assert!(close(dt_max(3.0, 2.0, 1), 2.0 / 3.0));
        // pure damping: 2 / g
        assert!(close(dt_max(0.0, 0.9, 4), 2.0 / 0.9));
        assert_eq!(dt_max(0.0, 0.0, 4), f64::INFINITY);
    }

    #[test]
    fn the_bound_is_where_the_flip_mode_turns_unstable() {
        for (w2, g, k) in [
            (100.0, 0.0, 1),
            (3.0, 2.0, 1),
            (7_972.85, 2.9, 1),
            (100.0, 30.0, 4),
            (0.032, 0.9, 4),
        ] {
            let b = dt_max(w2, g, k);
            assert!(spectral_radius(w2, g, b * 1.01, k) > 1.0, "{w2} {g} {k}: above");
            assert!(
                spectral_radius(w2, g, b * 0.99, k) <= 1.0 + 1e-12,
                "{w2} {g} {k}: below"
            );
        }
        // K = 1: |z| = 1 exactly below the bound when undamped (symplectic Euler conserves)
        assert!(close(spectral_radius(100.0, 0.0, 0.1, 1), 1.0));
        // K = 4, undamped: the held force gains energy at any dt, |z|^2 = 1 + W (K-1)/(2K)
        assert!(close(
            spectral_radius(100.0, 0.0, 0.1, 4),
            (1.0f64 + 1.0 * 3.0 / 8.0).sqrt()
        ));
    }

    #[test]
    fn table_i_pair_at_three_metres_grows_locally_with_four_substeps() {
        // docs/RELIABILITY.md: stiffness 2 x 3986.43 N/m, damping 3.8 N s/m, dt 0.01
        let w2 = 2.0 * link_stiffness(3.0, &LinkParams::default());
        assert!((spectral_radius(w2, 3.8, 0.01, 1) - 0.980_815_986_819_138).abs() < 1e-12);
        assert!((spectral_radius(w2, 3.8, 0.01, 4) - 1.122_934_506_410_523).abs() < 1e-12);
        // at the formation distance both are damped alike
        assert!((spectral_radius(7.2, 3.8, 0.01, 4) - 0.980_953_617_659_877).abs() < 1e-12);
    }

    #[test]
    fn simulated_oscillator_agrees_with_the_spectral_radius() {
        // The scheme of the module docs, run for 200 steps, grows like rho^n.
        let (w2, g, k, dt) = (100.0, 0.5, 4u32, 0.3);
        let (mut x, mut v) = (1.0f64, 0.0f64);
        let h = dt / k as f64;
        for _ in 0..200 {
            let u = -w2 * x - g * v;
            for _ in 0..k {
                v += h * u;
                x += h * v;
            }
        }
        let rho = spectral_radius(w2, g, dt, k);
        let amp = (x * x + (v * dt) * (v * dt)).sqrt().ln() / 200.0;
        assert!((amp - rho.ln()).abs() < 0.02, "measured {} vs rho {rho}", amp.exp());
    }

    fn line_of_three(obstacle_rows: &[&[(u32, f64)]]) -> (Vec<Vector2<f64>>, Sensing) {
        use crate::control::{Neighbours, ObstacleHit};
        let pos = vec![Vector2::new(0.0, 0.0), Vector2::new(3.0, 0.0), Vector2::new(10.0, 0.0)];
        let mut s = Sensing {
            neighbours: Neighbours::from_rows(&[vec![1, 2], vec![0, 2], vec![0, 1]]),
            closest_pair_sq: 9.0,
            ..Sensing::default()
        };
        s.obstacles.clear();
        for row in obstacle_rows {
            for &(obstacle, distance) in *row {
                s.obstacles.hits.push(ObstacleHit {
                    obstacle,
                    distance,
                    normal: Vector2::new(0.0, 1.0),
                });
            }
            s.obstacles.end_row();
        }
        (pos, s)
    }

    #[test]
    fn monitor_flags_the_closest_pair_once() {
        let (pos, s) = line_of_three(&[&[], &[], &[]]);
        // Table I pair at 3 m, K = 4: dt_max 0.042932 (table_i_at_three_radii...)
        let mut quiet = StabilityMonitor::new(&Params::default(), 0.04, 4, 1.0);
        assert_eq!(quiet.observe(1.0, &pos, &s), None);
        assert!(close(quiet.robot_bound(3.0), 0.042_931_516_630_649_75));
        let mut m = StabilityMonitor::new(&Params::default(), 0.05, 4, 1.0);
        let d = *m.observe(2.5, &pos, &s).expect("dt 0.05 is above 0.0429");
        assert_eq!(d.approach, Approach::Robots { a: 0, b: 1 });
        assert_eq!((d.t, d.distance, d.dt), (2.5, 3.0, 0.05));
        assert!(close(d.dt_allowed, 0.042_931_516_630_649_75));
        // Only the first departure is kept.
        assert_eq!(m.observe(3.0, &pos, &s), None);
        assert_eq!(m.departure().map(|d| d.t), Some(2.5));
        // Twice the mass halves w2 and g: 4 / (1.9 + sqrt(1.9^2 + 3986.43)) = 0.062...
        let heavy = StabilityMonitor::new(&Params::default(), 0.05, 4, 2.0);
        let w2 = 2.0 * 3_986.425_409_165_933_6 / 2.0;
        assert!(close(heavy.robot_bound(3.0), 4.0 / (1.9 + (1.9f64 * 1.9 + w2).sqrt())));
        // Beyond r_alpha no link force: only the damping's bound 2 / g = 2 / 3.8 is left.
        assert!(close(m.robot_bound(31.0), 2.0 / 3.8));
    }

    #[test]
    fn monitor_flags_the_closest_obstacle_and_the_tighter_of_two() {
        let (pos, s) = line_of_three(&[&[(0, 10.0)], &[], &[(1, 12.0), (5, 3.0)]]);
        // obstacle at 3 m: dt_max 0.022168 (below the pair's 0.042932)
        let mut m = StabilityMonitor::new(&Params::default(), 0.03, 4, 1.0);
        let d = *m.observe(0.0, &pos, &s).expect("dt 0.03 is above 0.0222");
        assert_eq!(d.approach, Approach::Obstacle { robot: 2, obstacle: 5 });
        assert_eq!(d.distance, 3.0);
        assert!(close(d.dt_allowed, 0.022_168_311_017_673_8));
        // dt 0.05 is above both bounds: the obstacle's is the tighter.
        let mut both = StabilityMonitor::new(&Params::default(), 0.05, 4, 1.0);
        let d = *both.observe(0.0, &pos, &s).unwrap();
        assert!(matches!(d.approach, Approach::Obstacle { robot: 2, .. }));
        assert_eq!(
            d.to_string().split(':').next(),
            Some("at t = 0 s the run left the stability bound")
        );
        assert!(
            d.to_string().contains("robot 2 and obstacle 5 are 3.0000 m apart"),
            "{d}"
        );
        assert!(d.to_string().contains("allows dt < 0.0222 s"), "{d}");
    }

    #[test]
    fn monitor_agrees_with_the_initial_modes() {
        let p = Params::default();
        let m = StabilityMonitor::new(&p, 0.01, 4, 1.3);
        let modes = modes(&p, 4, 1.3, Some(4.5), Some(6.0));
        assert_eq!(m.robot_bound(4.5), modes[0].dt_max);
        assert_eq!(m.obstacle_bound(6.0), modes[2].dt_max);
    }

    #[test]
    fn monitor_flags_a_pair_held_where_the_held_force_gains_energy() {
        use crate::control::Neighbours;
        // Two robots 8 m apart at dt 0.1, K = 4 (the collapsing lattice): inside
        // condition 1, but D > 1, so the mode grows by rho every step.
        let p = Params::default();
        let pos = vec![Vector2::new(0.0, 0.0), Vector2::new(8.0, 0.0)];
        let near = Sensing {
            neighbours: Neighbours::from_rows(&[vec![1], vec![0]]),
            closest_pair_sq: 64.0,
            ..Sensing::default()
        };
        let far = Sensing {
            closest_pair_sq: 400.0,
            ..near.clone()
        };
        let mut m = StabilityMonitor::new(&p, 0.1, 4, 1.0);
        assert!(m.robot_bound(8.0) > 0.1);
        // q = 21.2/9.2; stiffness 50 q^2 (3q - 2)/9.2, w2 twice that, g = 3.8
        let q: f64 = 21.2 / 9.2;
        let w2 = 2.0 * 50.0 * q * q * (3.0 * q - 2.0) / 9.2;
        let rho = spectral_radius(w2, 3.8, 0.1, 4);
        assert!(rho > 1.2, "{rho}");
        let n = (GROWTH_LIMIT.ln() / rho.ln()).ceil() as usize; // steps to grow tenfold
        assert!(n >= 3, "{n}");
        // Steps at the formation distance, where the mode decays, set it back to 0.
        assert!(spectral_radius(7.2, 3.8, 0.1, 4) < 0.99);
        for k in 0..n - 1 {
            assert_eq!(m.observe(k as f64, &pos, &near), None, "step {k}");
        }
        for _ in 0..1000 {
            assert_eq!(m.observe(99.0, &pos, &far), None);
        }
        for k in 0..n - 1 {
            assert_eq!(
                m.observe(100.0 + k as f64, &pos, &near),
                None,
                "step {k} after the reset"
            );
        }
        let d = *m.observe(200.0, &pos, &near).expect("grown tenfold");
        assert_eq!(
            (d.t, d.approach, d.distance),
            (200.0, Approach::Robots { a: 0, b: 1 }, 8.0)
        );
        let Cause::Growth(g) = d.cause else {
            panic!("{:?}", d.cause)
        };
        assert!(g >= 10.0 && g < 10.0 * rho, "{g}");
        // condition 2: dt < 2 K g / ((K - 1) w2) = 8 * 3.8 / (3 w2)
        assert!(close(d.dt_allowed, 8.0 * 3.8 / (3.0 * w2)));
        assert!(d.dt_allowed < 0.1);
        // One substep: the held force gains nothing, only condition 1 is left.
        let mut k1 = StabilityMonitor::new(&p, 0.1, 1, 1.0);
        for k in 0..100 {
            assert_eq!(k1.observe(k as f64, &pos, &near), None);
        }
    }
}
