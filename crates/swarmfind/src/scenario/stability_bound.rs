//! The stability bound: is `dt` small enough for the stiffest force term at the
//! scenario's closest initial distances? (docs/RELIABILITY.md, "Stability bound".)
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
//! [`analyse`] evaluates the bound at a scenario's closest initial distances;
//! the stability monitor of a run
//! ([`StabilityMonitor`](crate::sim::stability_monitor::StabilityMonitor))
//! evaluates both conditions on the live state, step by step, at the closest
//! robot pair and the closest obstacle approach.

use std::collections::HashMap;

use nalgebra::Vector2;

use super::spec::Scenario;
use crate::model::{LinkParams, ObstacleParams, Params};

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

/// The step-size analysis of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Closest initial centre-to-centre distance below `r0`, m (`None`: no pair that close).
    pub closest_robots: Option<f64>,
    /// Closest initial centre-to-surface distance below `r_beta`, m.
    pub closest_obstacle: Option<f64>,
    /// Every mode, in the order link repulsion, link attraction, obstacle, VAP, target.
    pub modes: Vec<Mode>,
    /// The scenario's step, s.
    pub dt: f64,
    /// Substeps per step.
    pub substeps: u32,
}

impl Analysis {
    /// The mode with the smallest bound.
    pub fn limiting(&self) -> Option<&Mode> {
        self.modes.iter().min_by(|a, b| a.dt_max.total_cmp(&b.dt_max))
    }

    /// A warning if `dt` is above the limiting mode's bound.
    pub fn warning(&self) -> Option<String> {
        let m = self.limiting()?;
        (self.dt > m.dt_max).then(|| {
            format!(
                "dt = {} s is above the stability bound {:.4} s of the stiffest force term, {} \
                 (stiffness {:.4} N/m, damping {:.4} N s/m, mass {} kg, {} substeps); \
                 the run will likely blow up: use dt < {:.4} s (see docs/RELIABILITY.md)",
                self.dt, m.dt_max, m.term, m.stiffness, m.damping, m.mass, self.substeps, m.dt_max
            )
        })
    }
}

/// The closest distance between two of `points` if it is at most `limit`
/// (hash grid, cells doubled until a pair is found: O(N log(limit / spacing))).
pub fn closest_pair(points: &[Vector2<f64>], start: f64, limit: f64) -> Option<f64> {
    let mut cell = start.max(1e-9);
    loop {
        let key = |p: Vector2<f64>| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
        let mut cells: HashMap<(i64, i64), Vec<u32>> = HashMap::with_capacity(points.len());
        let mut best = f64::INFINITY;
        for (i, &p) in points.iter().enumerate() {
            let (kx, ky) = key(p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    if let Some(list) = cells.get(&(kx + dx, ky + dy)) {
                        for &j in list {
                            best = best.min((points[j as usize] - p).norm());
                        }
                    }
                }
            }
            cells.entry((kx, ky)).or_default().push(i as u32);
        }
        // Any pair closer than `cell` sits in neighbouring cells, so `best` is exact if <= cell.
        if best <= cell {
            return (best <= limit).then_some(best);
        }
        if cell >= limit {
            return None;
        }
        cell *= 2.0;
    }
}

/// The lightest robot's mass, kg (1 without robots): the conservative choice of the bound.
pub fn lightest_mass(s: &Scenario) -> f64 {
    let mass = s.robots.iter().map(|r| r.mass).fold(f64::INFINITY, f64::min);
    if mass.is_finite() { mass } else { 1.0 }
}

/// Analyses a scenario at its initial state.
pub fn analyse(s: &Scenario) -> Analysis {
    let pos: Vec<Vector2<f64>> = s.robots.iter().map(|r| r.position).collect();
    let rmax = s.robots.iter().map(|r| r.radius).fold(0.0, f64::max);
    let closest_robots = closest_pair(&pos, 2.0 * rmax, s.params.link.desired_distance);
    let r_beta = s.params.obstacle.range;
    let mut closest_obstacle: Option<f64> = None;
    for o in &s.obstacles {
        let (lo, hi) = o.aabb();
        for &p in &pos {
            if p.x < lo.x - r_beta || p.y < lo.y - r_beta || p.x > hi.x + r_beta || p.y > hi.y + r_beta {
                continue;
            }
            let d = o.surface(p).distance;
            if d < r_beta {
                closest_obstacle = Some(closest_obstacle.map_or(d, |c| c.min(d)));
            }
        }
    }
    Analysis {
        closest_robots,
        closest_obstacle,
        modes: modes(
            &s.params,
            s.substeps,
            lightest_mass(s),
            closest_robots,
            closest_obstacle,
        ),
        dt: s.dt,
        substeps: s.substeps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    #[test]
    fn closest_pair_finds_the_pair() {
        let pts: Vec<Vector2<f64>> = (0..50).map(|i| Vector2::new(i as f64 * 20.0, 0.0)).collect();
        assert_eq!(closest_pair(&pts, 2.0, 30.0), Some(20.0));
        assert_eq!(closest_pair(&pts, 2.0, 19.0), None);
        let mut pts = pts;
        pts.push(Vector2::new(503.0, 4.0));
        assert_eq!(closest_pair(&pts, 2.0, 30.0), Some(5.0));
        assert_eq!(closest_pair(&pts[..1], 2.0, 30.0), None);
    }

    #[test]
    fn table_i_at_three_radii_is_inside_the_bound_at_dt_0_01() {
        let m = modes(&Params::default(), 4, 1.0, Some(3.0), Some(3.0));
        let worst = m.iter().min_by(|a, b| a.dt_max.total_cmp(&b.dt_max)).unwrap();
        // obstacle at 3 m: q = 31/4, 100 q^2 (3q - 2)/4 = 31 908.203125, g = 1.8; dt_max = 0.022168
        assert!(worst.term.starts_with("obstacle repulsion"), "{}", worst.term);
        assert!((worst.dt_max - 4.0 / (1.8 + (1.8f64 * 1.8 + 31_908.203_125).sqrt())).abs() < 1e-12);
        assert!((worst.dt_max - 0.022_168_311_017_673_8).abs() < 1e-12);
        assert!(worst.dt_max > 0.01);
        // link at 3 m: stiffness 2 * 3986.43, damping 2 + 0.9 + 0.9 = 3.8: 0.042932
        assert!(
            (m[0].dt_max - 0.042_931_516_630_649_75).abs() < 1e-12,
            "{}",
            m[0].dt_max
        );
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
}
