//! The sensing semantics both backends share: who is a neighbour, which obstacle
//! is seen, who touches whom. Backends differ only in how they find candidates.

use nalgebra::Vector2;
use rayon::prelude::*;

use crate::control::{Neighbours, ObstacleHit, ObstacleHits};
use crate::scenario::Obstacle;

/// Eq. 2: robot j is a neighbour of robot i when their centres are at most
/// `r_alpha` apart; returns the squared distance if so.
#[inline]
pub fn neighbour_distance_sq(p_i: Vector2<f64>, p_j: Vector2<f64>, r_alpha: f64) -> Option<f64> {
    let d2 = (p_i - p_j).norm_squared();
    (d2 <= r_alpha * r_alpha).then_some(d2)
}

/// Eq. 17: obstacle `k` is seen from `p` when its surface is at most `r_beta` away.
#[inline]
pub fn obstacle_hit(obstacle: &Obstacle, k: usize, p: Vector2<f64>, r_beta: f64) -> Option<ObstacleHit> {
    let s = obstacle.surface(p);
    (s.distance <= r_beta).then_some(ObstacleHit {
        obstacle: k as u32,
        distance: s.distance,
        normal: s.normal,
    })
}

/// Fills `out` with the obstacles each robot sees (eq. 17) among the candidate
/// (robot, obstacle) pairs, which come sorted by robot, then obstacle.
pub(crate) fn fill_obstacle_rows(
    obstacles: &[Obstacle],
    pos: &[Vector2<f64>],
    candidates: &[(u32, u32)],
    r_beta: f64,
    out: &mut ObstacleHits,
) {
    out.clear();
    let mut next = candidates.iter().peekable();
    for (i, &p) in pos.iter().enumerate() {
        while let Some(&&(r, k)) = next.peek() {
            if r as usize != i {
                break;
            }
            next.next();
            if let Some(h) = obstacle_hit(&obstacles[k as usize], k as usize, p, r_beta) {
                out.hits.push(h);
            }
        }
        out.end_row();
    }
}

/// [`Neighbours::fill_from_pairs`] with the rows sorted on the threads of
/// `pool`: the same ascending rows.
pub(crate) fn fill_rows_par(
    out: &mut Neighbours,
    n: usize,
    pairs: &[(u32, u32)],
    cursor: &mut Vec<u32>,
    pool: &rayon::ThreadPool,
) {
    out.scatter_pairs(n, pairs, cursor);
    // Rows in chunks of about equal length, each chunk's rows sorted on one thread.
    let chunks = 4 * pool.current_num_threads();
    let (offsets, mut rest) = (&out.offsets, &mut out.indices[..]);
    let mut jobs = Vec::with_capacity(chunks);
    let mut row = 0;
    for c in 1..=chunks {
        let end_row = n * c / chunks;
        let len = (offsets[end_row] - offsets[row]) as usize;
        let (mine, tail) = std::mem::take(&mut rest).split_at_mut(len);
        rest = tail;
        jobs.push((row, end_row, mine));
        row = end_row;
    }
    pool.install(|| {
        jobs.into_par_iter().for_each(|(a, b, mine)| {
            let base = offsets[a] as usize;
            for k in a..b {
                mine[offsets[k] as usize - base..offsets[k + 1] as usize - base].sort_unstable();
            }
        });
    });
}

/// Static obstacles binned on a coarse grid over their bounds grown by `r_beta`,
/// so that a robot finds its candidate obstacles with one lookup.
#[derive(Debug, Clone, Default)]
pub struct ObstacleIndex {
    lo: Vector2<f64>,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl ObstacleIndex {
    /// Bins `obstacles` for queries at range `r_beta`.
    pub fn new(obstacles: &[Obstacle], r_beta: f64) -> Self {
        let grow = Vector2::repeat(r_beta);
        let boxes: Vec<_> = obstacles
            .iter()
            .map(|o| {
                let (lo, hi) = o.aabb();
                (lo - grow, hi + grow)
            })
            .collect();
        if boxes.is_empty() {
            return ObstacleIndex {
                starts: vec![0, 0],
                nx: 1,
                ny: 1,
                inv_cell: 1.0,
                ..Default::default()
            };
        }
        let lo = boxes.iter().fold(Vector2::repeat(f64::INFINITY), |a, b| a.inf(&b.0));
        let hi = boxes
            .iter()
            .fold(Vector2::repeat(f64::NEG_INFINITY), |a, b| a.sup(&b.1));
        // Cells of at least r_beta, and at most 2^16 of them.
        let size = hi - lo;
        let cell = r_beta
            .max((size.x * size.y / 65536.0).sqrt())
            .max(size.x / 4096.0)
            .max(size.y / 4096.0);
        let (nx, ny) = ((size.x / cell) as usize + 1, (size.y / cell) as usize + 1);
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (k, (a, b)) in boxes.iter().enumerate() {
            let (x0, y0) = (((a.x - lo.x) / cell) as usize, ((a.y - lo.y) / cell) as usize);
            let (x1, y1) = (
                (((b.x - lo.x) / cell) as usize).min(nx - 1),
                (((b.y - lo.y) / cell) as usize).min(ny - 1),
            );
            for y in y0..=y1 {
                for x in x0..=x1 {
                    cells[y * nx + x].push(k as u32);
                }
            }
        }
        let mut starts = vec![0u32];
        let mut items = Vec::new();
        for c in cells {
            items.extend(c);
            starts.push(items.len() as u32);
        }
        ObstacleIndex {
            lo,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            starts,
            items,
        }
    }

    /// Obstacles (ascending) whose grown bounds may hold `p`.
    #[inline]
    pub fn candidates(&self, p: Vector2<f64>) -> &[u32] {
        let (fx, fy) = ((p.x - self.lo.x) * self.inv_cell, (p.y - self.lo.y) * self.inv_cell);
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.nx as f64 && fy < self.ny as f64) {
            return &[];
        }
        let c = fy as usize * self.nx + fx as usize;
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ObstacleShape;

    #[test]
    fn obstacle_index_never_misses_an_obstacle_in_range() {
        let obstacles: Vec<Obstacle> = (0..40)
            .map(|k| {
                let c = Vector2::new((k * 37 % 500) as f64, (k * 91 % 300) as f64);
                Obstacle::new(ObstacleShape::Circle {
                    center: c,
                    radius: 1.0 + (k % 4) as f64,
                })
                .unwrap()
            })
            .collect();
        let index = ObstacleIndex::new(&obstacles, 30.0);
        for x in (-60..560).step_by(7) {
            for y in (-60..360).step_by(7) {
                let p = Vector2::new(x as f64, y as f64);
                let cands = index.candidates(p);
                assert!(cands.windows(2).all(|w| w[0] < w[1]));
                for (k, o) in obstacles.iter().enumerate() {
                    if obstacle_hit(o, k, p, 30.0).is_some() {
                        assert!(cands.contains(&(k as u32)), "{p} misses obstacle {k}");
                    }
                }
            }
        }
        assert!(ObstacleIndex::new(&[], 30.0).candidates(Vector2::zeros()).is_empty());
    }
}
