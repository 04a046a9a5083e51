//! The step-size check of a scenario at its initial state: the bound of the
//! stiffest force term ([`crate::control::stability`], which this module
//! re-exports) at the closest initial distances (`docs/RELIABILITY.md`,
//! "Stability bound").

use std::collections::HashMap;

use nalgebra::Vector2;

pub use crate::control::stability::*;

use super::spec::Scenario;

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
fn lightest_mass(s: &Scenario) -> f64 {
    let mass = s.robots.iter().map(|r| r.mass).fold(f64::INFINITY, f64::min);
    if mass.is_finite() { mass } else { 1.0 }
}

/// The monitor of a run of `s`: the bound of [`analyse`], evaluated on the live state.
pub fn monitor(s: &Scenario) -> StabilityMonitor {
    StabilityMonitor::new(&s.params, s.dt, s.substeps, lightest_mass(s))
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
    use crate::model::Params;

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
}
