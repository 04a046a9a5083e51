//! The sensing semantics both backends share: who is a neighbour, which obstacle
//! is seen, who touches whom. Backends differ only in how they find candidates.

use nalgebra::Vector2;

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

/// The robot chunks of [`fill_rows_binned`] for `n` robots in about `chunks`
/// chunks: chunk c holds robots `c << shift..(c + 1) << shift`; returns `shift`.
pub(crate) fn chunk_shift(n: usize, chunks: usize) -> u32 {
    n.div_ceil(chunks.max(1)).max(1).next_power_of_two().trailing_zeros()
}

/// Fills the rows of `out` for `n` robots on the threads of the current rayon
/// pool, without a serial scatter: `bins[k][c]` holds the pairs `(i, j)` (j goes
/// in row i, i in row j) of source part k with i or j in chunk c of
/// [`chunk_shift`]'s `shift` (a pair across two chunks is in both chunks' bins).
/// Each chunk counts, scatters (parts in order) and, if `sort`, sorts its own
/// rows. The rows are those of [`Neighbours::fill_from_pairs`] on the same
/// pairs: each ascending when sorted; unsorted, in the pairs' order, which is
/// ascending when they are sorted with `i < j`.
pub(crate) fn fill_rows_binned(out: &mut Neighbours, n: usize, shift: u32, bins: &[Vec<Vec<(u32, u32)>>], sort: bool) {
    let chunks = n.div_ceil(1 << shift);
    // Every slot is written below: no clearing.
    out.offsets.resize(n + 1, 0);
    out.offsets[0] = 0;
    if chunks > 0 {
        let job = RowJob { n, shift, bins, sort };
        job.count(&mut out.offsets[1..], 0, chunks);
        let total = out.offsets[1..].iter().map(|&c| c as usize).sum();
        out.indices.resize(total, 0);
        job.fill(&mut out.offsets[1..], &mut out.indices, 0, chunks, 0);
    } else {
        out.indices.clear();
    }
}

/// The fixed arguments of [`fill_rows_binned`]'s recursion.
struct RowJob<'a> {
    n: usize,
    shift: u32,
    bins: &'a [Vec<Vec<(u32, u32)>>],
    sort: bool,
}

impl RowJob<'_> {
    /// Counts the entries of the rows of chunks `c0..c1` into `counts`; halves
    /// on two threads.
    fn count(&self, counts: &mut [u32], c0: usize, c1: usize) {
        if c1 - c0 > 1 {
            let mid = (c0 + c1) / 2;
            let rows = (mid << self.shift).min(self.n) - (c0 << self.shift);
            let (k0, k1) = counts.split_at_mut(rows);
            rayon::join(|| self.count(k0, c0, mid), || self.count(k1, mid, c1));
            return;
        }
        let (a, len) = (c0 << self.shift, counts.len());
        counts.fill(0);
        for part in self.bins {
            for &(i, j) in &part[c0] {
                let (ri, rj) = ((i as usize).wrapping_sub(a), (j as usize).wrapping_sub(a));
                if ri < len {
                    counts[ri] += 1;
                }
                if rj < len {
                    counts[rj] += 1;
                }
            }
        }
    }

    /// Chunks `c0..c1`: `ends` hold their rows' counts and become the rows'
    /// ends; `indices` are their entries, which start at `base` in the whole;
    /// halves on two threads.
    fn fill(&self, ends: &mut [u32], indices: &mut [u32], c0: usize, c1: usize, base: u32) {
        if c1 - c0 > 1 {
            let mid = (c0 + c1) / 2;
            let rows = (mid << self.shift).min(self.n) - (c0 << self.shift);
            let (e0, e1) = ends.split_at_mut(rows);
            let len: u32 = e0.iter().sum();
            let (i0, i1) = indices.split_at_mut(len as usize);
            rayon::join(
                || self.fill(e0, i0, c0, mid, base),
                || self.fill(e1, i1, mid, c1, base + len),
            );
            return;
        }
        let (a, len) = (c0 << self.shift, ends.len());
        let mut at = base;
        for e in ends.iter_mut() {
            let count = *e;
            *e = at;
            at += count;
        }
        for part in self.bins {
            for &(i, j) in &part[c0] {
                let (ri, rj) = ((i as usize).wrapping_sub(a), (j as usize).wrapping_sub(a));
                if ri < len {
                    indices[(ends[ri] - base) as usize] = j;
                    ends[ri] += 1;
                }
                if rj < len {
                    indices[(ends[rj] - base) as usize] = i;
                    ends[rj] += 1;
                }
            }
        }
        if self.sort {
            let mut start = 0;
            for &e in ends.iter() {
                let end = (e - base) as usize;
                indices[start..end].sort_unstable();
                start = end;
            }
        }
    }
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

    /// Binned entries make `fill_from_pairs`'s rows, sorted or (from sorted
    /// pairs) as they come, on 1 to 4 threads.
    #[test]
    fn binned_rows_are_those_of_the_pairs() {
        let n = 1000;
        let mut pairs = Vec::new();
        for i in 0..n as u32 {
            for d in [1, 7, 31, 500] {
                if i + d < n as u32 && (i * d) % 3 != 0 {
                    pairs.push((i, i + d));
                }
            }
        }
        let mut expect = Neighbours::default();
        expect.fill_from_pairs(n, &pairs, &mut Vec::new());
        for (parts, threads) in [(1, 1), (3, 2), (8, 4), (5, 3)] {
            let shift = chunk_shift(n, parts);
            let chunks = n.div_ceil(1 << shift);
            for sort in [true, false] {
                // part k takes every parts-th pair, some turned round, when sorting;
                // else a run of them in order
                let mut bins = vec![vec![Vec::new(); chunks]; parts];
                for (q, &(i, j)) in pairs.iter().enumerate() {
                    let (bin, pair) = if sort {
                        (
                            &mut bins[parts - 1 - q % parts],
                            if q % 3 == 0 { (j, i) } else { (i, j) },
                        )
                    } else {
                        (&mut bins[q * parts / pairs.len()], (i, j))
                    };
                    let (ci, cj) = ((i >> shift) as usize, (j >> shift) as usize);
                    bin[ci].push(pair);
                    if cj != ci {
                        bin[cj].push(pair);
                    }
                }
                let pool = crate::threads::pool(threads).unwrap();
                // stale contents from an earlier step are overwritten
                let mut out = Neighbours {
                    offsets: vec![5; 2000],
                    indices: vec![9; 3],
                };
                pool.install(|| fill_rows_binned(&mut out, n, shift, &bins, sort));
                assert_eq!(out, expect, "{parts} parts, sort {sort}");
            }
        }
    }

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
