//! A spatial hash for fixed-radius neighbour queries in O(N): cells of side
//! `cell`, hashed into about 2N buckets and filled by a counting sort.

use nalgebra::Vector2;

/// Buckets of point indices, rebuilt for each query batch.
#[derive(Debug, Default, Clone)]
pub struct SpatialHash {
    cell: f64,
    inv_cell: f64,
    mask: usize,
    starts: Vec<u32>,
    items: Vec<u32>,
    keys: Vec<u32>,
}

#[inline]
fn hash(cx: i64, cy: i64) -> usize {
    let h = (cx as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (cy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    (h ^ (h >> 29)) as usize
}

impl SpatialHash {
    /// Indexes `points` in cells of side `cell` (queries may use any radius up to `cell`).
    pub fn build(&mut self, points: &[Vector2<f64>], cell: f64) {
        let n = points.len();
        let buckets = (2 * n).next_power_of_two().max(16);
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.mask = buckets - 1;
        self.starts.clear();
        self.starts.resize(buckets + 1, 0);
        self.keys.clear();
        for p in points {
            let k = (self.bucket_of(*p) & self.mask) as u32;
            self.keys.push(k);
            self.starts[k as usize + 1] += 1;
        }
        for b in 0..buckets {
            self.starts[b + 1] += self.starts[b];
        }
        self.items.clear();
        self.items.resize(n, 0);
        // Fill back to front so that each bucket lists its points in ascending order.
        let mut fill = self.starts[1..].to_vec();
        for i in (0..n).rev() {
            let k = self.keys[i] as usize;
            fill[k] -= 1;
            self.items[fill[k] as usize] = i as u32;
        }
    }

    #[inline]
    fn cell_of(&self, p: Vector2<f64>) -> (i64, i64) {
        (
            (p.x * self.inv_cell).floor() as i64,
            (p.y * self.inv_cell).floor() as i64,
        )
    }

    #[inline]
    fn bucket_of(&self, p: Vector2<f64>) -> usize {
        let (cx, cy) = self.cell_of(p);
        hash(cx, cy)
    }

    /// Calls `f(j)` once for every indexed point j in the 3x3 cells around `p`
    /// (a superset of the points within `cell` of `p`).
    #[inline]
    pub fn for_candidates(&self, p: Vector2<f64>, mut f: impl FnMut(u32)) {
        let (cx, cy) = self.cell_of(p);
        let mut seen = [usize::MAX; 9];
        let mut k = 0;
        for dy in -1..=1 {
            for dx in -1..=1 {
                let b = hash(cx + dx, cy + dy) & self.mask;
                if seen[..k].contains(&b) {
                    continue;
                }
                seen[k] = b;
                k += 1;
                for &j in &self.items[self.starts[b] as usize..self.starts[b + 1] as usize] {
                    f(j);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_every_point_within_the_cell_size_once() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        for _ in 0..500 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let x = (s >> 11) as f64 / (1u64 << 53) as f64 * 400.0 - 200.0;
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let y = (s >> 11) as f64 / (1u64 << 53) as f64 * 400.0 - 200.0;
            pts.push(Vector2::new(x, y));
        }
        let mut g = SpatialHash::default();
        g.build(&pts, 30.0);
        for (i, p) in pts.iter().enumerate() {
            let mut found = Vec::new();
            g.for_candidates(*p, |j| found.push(j));
            let mut unique = found.clone();
            unique.sort_unstable();
            unique.dedup();
            assert_eq!(unique.len(), found.len(), "no duplicates");
            for (j, q) in pts.iter().enumerate() {
                if (p - q).norm() <= 30.0 {
                    assert!(found.contains(&(j as u32)), "{i} misses {j}");
                }
            }
        }
    }
}
