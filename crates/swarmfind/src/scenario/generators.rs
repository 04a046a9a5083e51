//! Robot generators for `[[robot_groups]]`: grids and seeded random placements.

use std::collections::HashMap;

use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// The random generator used everywhere a scenario needs randomness.
pub fn rng(seed: u64, stream: u64) -> Pcg64 {
    // SplitMix64 of the pair, so that nearby seeds give unrelated streams.
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Pcg64::seed_from_u64(z ^ (z >> 31))
}

/// `rows x cols` points at `origin + (col, row) * spacing`, row by row.
pub fn grid(origin: Vector2<f64>, spacing: f64, rows: usize, cols: usize) -> Vec<Vector2<f64>> {
    let mut out = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            out.push(origin + Vector2::new(c as f64, r as f64) * spacing);
        }
    }
    out
}

/// Where a random point may fall.
#[derive(Debug, Clone, Copy)]
pub enum Region {
    /// A disc.
    Disc {
        /// m.
        center: Vector2<f64>,
        /// m.
        radius: f64,
    },
    /// An axis-aligned box.
    Box {
        /// Lower corner, m.
        min: Vector2<f64>,
        /// Upper corner, m.
        max: Vector2<f64>,
    },
}

impl Region {
    fn sample(&self, rng: &mut Pcg64) -> Vector2<f64> {
        match *self {
            Region::Disc { center, radius } => {
                let r = radius * rng.random::<f64>().sqrt();
                let a = rng.random::<f64>() * std::f64::consts::TAU;
                center + Vector2::new(a.cos(), a.sin()) * r
            }
            Region::Box { min, max } => Vector2::new(
                min.x + (max.x - min.x) * rng.random::<f64>(),
                min.y + (max.y - min.y) * rng.random::<f64>(),
            ),
        }
    }

    /// Area, m^2.
    pub fn area(&self) -> f64 {
        match *self {
            Region::Disc { radius, .. } => std::f64::consts::PI * radius * radius,
            Region::Box { min, max } => (max.x - min.x) * (max.y - min.y),
        }
    }

    /// Perimeter, m.
    pub fn perimeter(&self) -> f64 {
        match *self {
            Region::Disc { radius, .. } => std::f64::consts::TAU * radius,
            Region::Box { min, max } => 2.0 * ((max.x - min.x) + (max.y - min.y)),
        }
    }

    /// The most points at least `spacing` apart the region can hold (a packing
    /// bound): discs of radius `s/2` around them do not overlap and lie in the
    /// region grown by `s/2`, whose area is `A + P s/2 + pi s^2/4` (Steiner's
    /// formula, the region being convex), so there are at most that over `pi s^2/4`.
    pub fn packing_bound(&self, spacing: f64) -> usize {
        let s = spacing.max(f64::MIN_POSITIVE);
        let disc = std::f64::consts::PI * s * s / 4.0;
        let grown = self.area() + self.perimeter() * s / 2.0 + disc;
        let n = (grown / disc).floor();
        if n >= usize::MAX as f64 { usize::MAX } else { n as usize }
    }
}

/// `count` points in `region`, no two closer than `min_spacing`, by dart throwing
/// on a hash grid (O(count)). `None` at once if `count` is above the region's
/// [`Region::packing_bound`], and `None` if the attempt budget runs out.
pub fn random(region: Region, count: usize, min_spacing: f64, rng: &mut Pcg64) -> Option<Vec<Vector2<f64>>> {
    if count > region.packing_bound(min_spacing) {
        return None;
    }
    let mut out: Vec<Vector2<f64>> = Vec::with_capacity(count);
    let cell = min_spacing.max(f64::MIN_POSITIVE);
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let key = |p: Vector2<f64>| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let budget = 10_000 + 100 * count as u64;
    let mut tries = 0u64;
    while out.len() < count {
        tries += 1;
        if tries > budget {
            return None;
        }
        let p = region.sample(rng);
        let (kx, ky) = key(p);
        let clear = (-1..=1).all(|dx| {
            (-1..=1).all(|dy| {
                cells
                    .get(&(kx + dx, ky + dy))
                    .is_none_or(|v| v.iter().all(|&j| (out[j] - p).norm() >= min_spacing))
            })
        });
        if clear {
            cells.entry((kx, ky)).or_default().push(out.len());
            out.push(p);
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_layout() {
        let g = grid(Vector2::new(1.0, 2.0), 20.0, 2, 3);
        assert_eq!(g.len(), 6);
        assert_eq!(g[4], Vector2::new(21.0, 22.0));
    }

    #[test]
    fn random_respects_spacing_and_region() {
        let mut r = rng(7, 0);
        let region = Region::Disc {
            center: Vector2::new(5.0, 5.0),
            radius: 30.0,
        };
        let pts = random(region, 40, 3.0, &mut r).unwrap();
        for (i, a) in pts.iter().enumerate() {
            assert!((a - Vector2::new(5.0, 5.0)).norm() <= 30.0);
            for b in &pts[i + 1..] {
                assert!((a - b).norm() >= 3.0);
            }
        }
        let again = random(region, 40, 3.0, &mut rng(7, 0)).unwrap();
        assert_eq!(pts, again, "same seed, same robots");
        assert!(random(region, 10_000, 3.0, &mut rng(7, 0)).is_none(), "cannot fit");
    }

    #[test]
    fn packing_bound_by_hand() {
        let disc = Region::Disc {
            center: Vector2::new(0.0, 0.0),
            radius: 10.0,
        };
        // pi 11.5^2 / (pi 1.5^2) = 58.78: the disc grown by 1.5 m over a disc of radius 1.5 m
        assert_eq!(disc.packing_bound(3.0), 58);
        let b = Region::Box {
            min: Vector2::new(0.0, 0.0),
            max: Vector2::new(10.0, 4.0),
        };
        // (40 + 28 * 1 + pi) / pi = 22.64 at spacing 2
        assert_eq!(b.packing_bound(2.0), 22);
        // a square 10 x 10 grid at spacing 1 (121 points) fits in [0, 10]^2: the bound holds it
        let square = Region::Box {
            min: Vector2::new(0.0, 0.0),
            max: Vector2::new(10.0, 10.0),
        };
        assert!(square.packing_bound(1.0) >= 121);
        // Over the bound: refused (tests/pathological_sizes.rs checks that it is at once).
        assert!(random(disc, 3_000_000, 3.0, &mut rng(1, 0)).is_none());
        assert!(random(disc, 59, 3.0, &mut rng(1, 0)).is_none());
    }
}
