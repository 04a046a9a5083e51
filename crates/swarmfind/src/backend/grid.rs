//! Fixed-radius neighbour search in O(N): a uniform grid of cells of side
//! `cell`, filled by a counting sort, with each cell's points stored
//! contiguously (and a copy of their positions beside them), so that a query
//! reads three contiguous runs of memory. Points spread over a region much
//! larger than the swarm (more than about 4 cells per point) fall back to a
//! hashed grid.

use nalgebra::Vector2;
use rayon::prelude::*;

/// Largest number of dense cells per indexed point before hashing instead.
const DENSE_CELLS_PER_POINT: usize = 4;

/// Cells of indexed points, rebuilt whenever the points move.
#[derive(Debug, Default, Clone)]
pub struct CellGrid {
    inv_cell: f64,
    origin: Vector2<f64>,
    nx: i64,
    ny: i64,
    /// `true`: cells are hashed into `mask + 1` buckets.
    hashed: bool,
    mask: usize,
    starts: Vec<u32>,
    items: Vec<u32>,
    sorted: Vec<Vector2<f64>>,
    keys: Vec<u32>,
    /// Scratch space of `build`.
    fill: Vec<u32>,
    /// Scratch space of `build_par`: each chunk's (bucket, point) entries, by band of buckets.
    bins: Vec<Vec<Vec<(u32, u32)>>>,
}

/// Fewest points for which [`CellGrid::build_par`] uses threads.
const PAR_POINTS: usize = 4096;

/// The fixed arguments of [`CellGrid::build_par`]'s fill of the bands.
struct BandJob<'a> {
    buckets: usize,
    shift: u32,
    bins: &'a [Vec<Vec<(u32, u32)>>],
    points: &'a [Vector2<f64>],
}

impl BandJob<'_> {
    /// Bands `b0..b1`: `ends` are their buckets' ends, `items` and `sorted`
    /// their points, which start at `base` in the whole; halves on two threads.
    fn fill(&self, ends: &mut [u32], items: &mut [u32], sorted: &mut [Vector2<f64>], b0: usize, b1: usize, base: u32) {
        if b1 - b0 > 1 {
            let mid = (b0 + b1) / 2;
            let cells = (mid << self.shift).min(self.buckets) - (b0 << self.shift);
            let len: usize = self
                .bins
                .iter()
                .map(|b| b[b0..mid].iter().map(Vec::len).sum::<usize>())
                .sum();
            let (e0, e1) = ends.split_at_mut(cells);
            let (i0, i1) = items.split_at_mut(len);
            let (s0, s1) = sorted.split_at_mut(len);
            rayon::join(
                || self.fill(e0, i0, s0, b0, mid, base),
                || self.fill(e1, i1, s1, mid, b1, base + len as u32),
            );
            return;
        }
        let a = b0 << self.shift;
        ends.fill(0);
        for source in self.bins {
            for &(k, _) in &source[b0] {
                ends[k as usize - a] += 1;
            }
        }
        let mut at = base;
        for e in ends.iter_mut() {
            let count = *e;
            *e = at;
            at += count;
        }
        for source in self.bins {
            for &(k, i) in &source[b0] {
                let e = &mut ends[k as usize - a];
                let slot = (*e - base) as usize;
                items[slot] = i;
                sorted[slot] = self.points[i as usize];
                *e += 1;
            }
        }
    }
}

/// `floor(x)` as an integer, without a libm call.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t - 1 } else { t }
}

#[inline]
fn hash(cx: i64, cy: i64) -> usize {
    let h = (cx as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (cy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    (h ^ (h >> 29)) as usize
}

impl CellGrid {
    /// Indexes `points` in cells of side `cell`; queries may use any radius up to `cell`.
    pub fn build(&mut self, points: &[Vector2<f64>], cell: f64) {
        let n = points.len();
        let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let buckets = self.layout(n, lo, hi, cell);
        self.starts.clear();
        self.starts.resize(buckets + 1, 0);
        self.keys.clear();
        for p in points {
            let k = self.bucket(p) as u32;
            self.keys.push(k);
            self.starts[k as usize + 1] += 1;
        }
        for b in 0..buckets {
            self.starts[b + 1] += self.starts[b];
        }
        self.items.clear();
        self.items.resize(n, 0);
        self.sorted.clear();
        self.sorted.resize(n, Vector2::zeros());
        // Fill back to front so that each cell lists its points in ascending order.
        self.fill.clear();
        self.fill.extend_from_slice(&self.starts[1..]);
        for i in (0..n).rev() {
            let k = self.keys[i] as usize;
            self.fill[k] -= 1;
            self.items[self.fill[k] as usize] = i as u32;
            self.sorted[self.fill[k] as usize] = points[i];
        }
    }

    /// Sets the cell size, the origin `lo` and the grid's kind for `n` points
    /// within `lo..hi`; returns the number of buckets.
    fn layout(&mut self, n: usize, mut lo: Vector2<f64>, mut hi: Vector2<f64>, cell: f64) -> usize {
        self.inv_cell = 1.0 / cell;
        if n == 0 {
            lo = Vector2::zeros();
            hi = Vector2::zeros();
        }
        self.origin = lo;
        let span = (hi - lo) * self.inv_cell;
        let (nx, ny) = (span.x.min(1e9) as i64 + 1, span.y.min(1e9) as i64 + 1);
        let dense = (nx as u128 * ny as u128) <= (DENSE_CELLS_PER_POINT * n.max(16)) as u128;
        if dense {
            self.hashed = false;
            self.nx = nx;
            self.ny = ny;
            (nx * ny) as usize
        } else {
            self.hashed = true;
            let b = (2 * n).next_power_of_two().max(16);
            self.mask = b - 1;
            b
        }
    }

    /// [`CellGrid::build`] on the threads of the current rayon pool, to the same
    /// grid: the bounds are a min/max reduction; each chunk of points (in index
    /// order) computes its cells and bins its points by band of buckets; each band
    /// then counts, sums and fills its own buckets, taking the chunks in order, so
    /// that each cell lists its points in ascending order as `build` does.
    pub fn build_par(&mut self, points: &[Vector2<f64>], cell: f64) {
        let n = points.len();
        let threads = rayon::current_num_threads();
        if threads <= 1 || n < PAR_POINTS {
            return self.build(points, cell);
        }
        let size = n.div_ceil(4 * threads);
        let far = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
        let (lo, hi) = points
            .par_chunks(size)
            .map(|c| c.iter().fold(far, |(lo, hi), p| (lo.inf(p), hi.sup(p))))
            .reduce(|| far, |a, b| (a.0.inf(&b.0), a.1.sup(&b.1)));
        let buckets = self.layout(n, lo, hi, cell);
        let bshift = (buckets.div_ceil(4 * threads)).next_power_of_two().trailing_zeros();
        let bands = buckets.div_ceil(1 << bshift);
        let sources = n.div_ceil(size);
        self.bins.resize_with(sources, Vec::new);
        for b in &mut self.bins {
            b.resize_with(bands, Vec::new);
        }
        // Every slot is written below: no clearing.
        self.keys.resize(n, 0);
        self.items.resize(n, 0);
        self.sorted.resize(n, Vector2::zeros());
        self.starts.resize(buckets + 1, 0);
        self.starts[0] = 0;
        let mut bins = std::mem::take(&mut self.bins);
        let mut keys = std::mem::take(&mut self.keys);
        let me = &*self;
        keys.par_chunks_mut(size)
            .zip(points.par_chunks(size))
            .zip(bins.par_iter_mut())
            .enumerate()
            .for_each(|(s, ((keys, pts), bins))| {
                for b in bins.iter_mut() {
                    b.clear();
                }
                for (k, (key, p)) in keys.iter_mut().zip(pts).enumerate() {
                    *key = me.bucket(p) as u32;
                    bins[(*key >> bshift) as usize].push((*key, (s * size + k) as u32));
                }
            });
        let job = BandJob {
            buckets,
            shift: bshift,
            bins: &bins,
            points,
        };
        job.fill(&mut self.starts[1..], &mut self.items, &mut self.sorted, 0, bands, 0);
        self.bins = bins;
        self.keys = keys;
    }

    /// In a dense grid, its size in cells `(nx, ny)` and the cell (`cy * nx + cx`)
    /// of every indexed point, in the order they were given; `None` for a hashed grid.
    pub fn dense_cells(&self) -> Option<(usize, usize, &[u32])> {
        (!self.hashed).then_some((self.nx as usize, self.ny as usize, &self.keys[..]))
    }

    #[inline]
    fn cell_of(&self, p: &Vector2<f64>) -> (i64, i64) {
        (
            floor_i64((p.x - self.origin.x) * self.inv_cell),
            floor_i64((p.y - self.origin.y) * self.inv_cell),
        )
    }

    #[inline]
    fn bucket(&self, p: &Vector2<f64>) -> usize {
        let (cx, cy) = self.cell_of(p);
        if self.hashed {
            hash(cx, cy) & self.mask
        } else {
            (cy * self.nx + cx) as usize
        }
    }

    /// Calls `f(j, p_j)` once for every indexed point j in the 3x3 cells around
    /// `p` (a superset of the points within `cell` of `p`).
    #[inline]
    pub fn for_candidates(&self, p: Vector2<f64>, mut f: impl FnMut(u32, Vector2<f64>)) {
        let (cx, cy) = self.cell_of(&p);
        if self.hashed {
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
                    self.run(self.starts[b] as usize, self.starts[b + 1] as usize, &mut f);
                }
            }
            return;
        }
        let (x0, x1) = ((cx - 1).max(0), (cx + 1).min(self.nx - 1));
        if x0 > x1 {
            return;
        }
        for y in (cy - 1).max(0)..=(cy + 1).min(self.ny - 1) {
            let row = y * self.nx;
            self.run(
                self.starts[(row + x0) as usize] as usize,
                self.starts[(row + x1 + 1) as usize] as usize,
                &mut f,
            );
        }
    }

    /// Calls `f(i, j, d2)` once for every unordered pair of indexed points at
    /// most `radius` (<= `cell`) apart, with their squared distance. Each pair
    /// is examined once (a half stencil of cells), in no particular order.
    pub fn for_pairs(&self, radius: f64, f: impl FnMut(u32, u32, f64)) {
        self.for_pairs_part(radius, 0, 1, f);
    }

    /// Part `part` of `parts` of [`CellGrid::for_pairs`]: the parts together
    /// make the same calls in the same order as `for_pairs` (part 0's first),
    /// so that they can run on threads and their outputs be joined in order.
    pub fn for_pairs_part(&self, radius: f64, part: usize, parts: usize, mut f: impl FnMut(u32, u32, f64)) {
        let r2 = radius * radius;
        let share = |len: usize| (len * part / parts, len * (part + 1) / parts);
        if self.hashed {
            let (a, b) = share(self.items.len());
            for (&i, &p) in self.items[a..b].iter().zip(&self.sorted[a..b]) {
                self.for_candidates(p, |j, q| {
                    let d2 = (p - q).norm_squared();
                    if j > i && d2 <= r2 {
                        f(i, j, d2);
                    }
                });
            }
            return;
        }
        let (nx, ny) = (self.nx, self.ny);
        let (y0, y1) = share(ny as usize);
        let span = |c0: i64, c1: i64| (self.starts[c0 as usize] as usize, self.starts[c1 as usize + 1] as usize);
        for cy in y0 as i64..y1 as i64 {
            for cx in 0..nx {
                let c = cy * nx + cx;
                let (a, b) = span(c, c);
                if a == b {
                    continue;
                }
                // The cell itself, then the rest of its row (one cell), then the three cells above.
                let right = if cx + 1 < nx { span(c + 1, c + 1) } else { (0, 0) };
                let above = if cy + 1 < ny {
                    let row = (cy + 1) * nx;
                    span(row + (cx - 1).max(0), row + (cx + 1).min(nx - 1))
                } else {
                    (0, 0)
                };
                for k in a..b {
                    let (i, p) = (self.items[k], self.sorted[k]);
                    // One call site of `f`, which may then be inlined once.
                    for (lo, hi) in [(k + 1, b), right, above] {
                        for (j, q) in self.items[lo..hi].iter().zip(&self.sorted[lo..hi]) {
                            let d2 = (p - q).norm_squared();
                            if d2 <= r2 {
                                f(i, *j, d2);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Calls `f(lo, hi, items)` for groups of indexed points that together cover
    /// every point once, each group's points (ascending) inside the box `lo..hi`
    /// of at most one cell a side: in a dense grid, every non-empty cell with its
    /// bounds; in a hashed one, every bucket whose points lie within one cell's
    /// extent with their bounding box, and the points of the other buckets
    /// (which mix far-apart cells) one by one.
    pub fn for_each_group(&self, mut f: impl FnMut(Vector2<f64>, Vector2<f64>, &[u32])) {
        self.for_each_group_span(|lo, hi, a, b| f(lo, hi, &self.items[a..b]));
    }

    /// [`CellGrid::for_each_group`], each group given as the span `a..b` of
    /// [`CellGrid::items`] it holds (so that the groups can be listed and shared
    /// out among threads).
    pub fn for_each_group_span(&self, mut f: impl FnMut(Vector2<f64>, Vector2<f64>, usize, usize)) {
        let cell = 1.0 / self.inv_cell;
        if !self.hashed {
            for cy in 0..self.ny {
                for cx in 0..self.nx {
                    let c = (cy * self.nx + cx) as usize;
                    let (a, b) = (self.starts[c] as usize, self.starts[c + 1] as usize);
                    if a < b {
                        let lo = self.origin + Vector2::new(cx as f64, cy as f64) * cell;
                        f(lo, lo + Vector2::repeat(cell), a, b);
                    }
                }
            }
            return;
        }
        for w in self.starts.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            if a == b {
                continue;
            }
            let pts = &self.sorted[a..b];
            let (lo, hi) = pts.iter().fold(
                (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY)),
                |(lo, hi), p| (lo.inf(p), hi.sup(p)),
            );
            if (hi - lo).max() <= cell {
                f(lo, hi, a, b);
            } else {
                for (k, p) in pts.iter().enumerate() {
                    f(*p, *p, a + k, a + k + 1);
                }
            }
        }
    }

    /// The indices of the points, cell by cell (each cell's ascending), as the
    /// groups of [`CellGrid::for_each_group_span`] index them.
    pub fn items(&self) -> &[u32] {
        &self.items
    }

    #[inline]
    fn run(&self, a: usize, b: usize, f: &mut impl FnMut(u32, Vector2<f64>)) {
        for (j, q) in self.items[a..b].iter().zip(&self.sorted[a..b]) {
            f(*j, *q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize, scale: f64, seed: u64) -> Vec<Vector2<f64>> {
        let mut s = seed;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| Vector2::new(next() * scale - scale / 2.0, next() * scale - scale / 2.0))
            .collect()
    }

    fn check(pts: &[Vector2<f64>], expect_hashed: bool) {
        let mut g = CellGrid::default();
        g.build(pts, 30.0);
        assert_eq!(g.hashed, expect_hashed);
        for (i, p) in pts.iter().enumerate() {
            let mut found = Vec::new();
            g.for_candidates(*p, |j, q| {
                assert_eq!(q, pts[j as usize]);
                found.push(j)
            });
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

    fn check_pairs(pts: &[Vector2<f64>]) {
        let mut g = CellGrid::default();
        g.build(pts, 30.0);
        let mut found = Vec::new();
        g.for_pairs(30.0, |i, j, d2| {
            assert_eq!(d2, (pts[i as usize] - pts[j as usize]).norm_squared());
            found.push((i.min(j), i.max(j)))
        });
        found.sort_unstable();
        let n = found.len();
        found.dedup();
        assert_eq!(found.len(), n, "each pair once");
        let mut expect = Vec::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                if (pts[i] - pts[j]).norm_squared() <= 900.0 {
                    expect.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(found, expect);
    }

    /// The parts of `for_pairs`, one after the other, make its calls in its order.
    fn check_parts(pts: &[Vector2<f64>]) {
        let mut g = CellGrid::default();
        g.build(pts, 30.0);
        let mut whole = Vec::new();
        g.for_pairs(30.0, |i, j, d2| whole.push((i, j, d2)));
        assert!(!whole.is_empty());
        for parts in [1, 2, 3, 7] {
            let mut joined = Vec::new();
            for part in 0..parts {
                g.for_pairs_part(30.0, part, parts, |i, j, d2| joined.push((i, j, d2)));
            }
            assert_eq!(joined, whole, "{parts} parts");
        }
    }

    /// `build_par` on 2 and 3 threads builds `build`'s grid, dense and hashed.
    #[test]
    fn threaded_build_is_the_serial_one() {
        let mut sparse = points(6000, 3000.0, 10);
        sparse.push(Vector2::new(-1e7, 1e7));
        for (pts, hashed) in [(points(9000, 3000.0, 11), false), (sparse, true)] {
            let mut serial = CellGrid::default();
            serial.build(&pts, 30.0);
            assert_eq!(serial.hashed, hashed);
            for threads in [2, 3] {
                let pool = crate::threads::pool(threads).unwrap();
                let mut par = CellGrid::default();
                // twice: the second build reuses the first one's memory
                for _ in 0..2 {
                    pool.install(|| par.build_par(&pts, 30.0));
                    assert_eq!(par.starts, serial.starts, "{threads} threads");
                    assert_eq!(par.items, serial.items);
                    assert_eq!(par.sorted, serial.sorted);
                    assert_eq!(par.keys, serial.keys);
                    assert_eq!(
                        (par.origin, par.hashed, par.nx, par.ny),
                        (serial.origin, hashed, serial.nx, serial.ny)
                    );
                }
            }
        }
    }

    #[test]
    fn parts_of_the_pairs_join_into_the_whole_in_order() {
        check_parts(&points(600, 300.0, 8));
        let mut pts = points(300, 300.0, 9);
        pts.push(Vector2::new(-1e7, 1e7));
        check_parts(&pts);
    }

    #[test]
    fn pairs_are_found_once_each_dense_and_hashed() {
        check_pairs(&points(600, 300.0, 3));
        let mut pts = points(300, 300.0, 4);
        pts.push(Vector2::new(-1e7, 1e7));
        check_pairs(&pts);
        // a regular lattice at exactly r_alpha: boundary distances count
        let lattice: Vec<_> = (0..100)
            .map(|k| Vector2::new((k % 10) as f64 * 30.0, (k / 10) as f64 * 30.0))
            .collect();
        check_pairs(&lattice);
    }

    /// Every point in exactly one group, inside the group's box, which is at most
    /// one cell a side; groups ascending.
    fn check_groups(pts: &[Vector2<f64>], expect_hashed: bool) {
        let mut g = CellGrid::default();
        g.build(pts, 30.0);
        assert_eq!(g.hashed, expect_hashed);
        let mut seen = vec![0; pts.len()];
        g.for_each_group(|lo, hi, items| {
            assert!(!items.is_empty() && items.is_sorted());
            assert!(hi.x - lo.x <= 30.0 && hi.y - lo.y <= 30.0, "{lo} {hi}");
            for &i in items {
                let p = pts[i as usize];
                let e = 1e-9;
                assert!(p.x >= lo.x - e && p.y >= lo.y - e && p.x <= hi.x + e && p.y <= hi.y + e);
                seen[i as usize] += 1;
            }
        });
        assert!(seen.iter().all(|&k| k == 1), "each point in one group");
    }

    #[test]
    fn groups_cover_every_point_once_dense_and_hashed() {
        check_groups(&points(500, 400.0, 5), false);
        let mut pts = points(300, 400.0, 6);
        pts.push(Vector2::new(1e7, -1e7));
        check_groups(&pts, true);
    }

    #[test]
    fn dense_grid_finds_every_point_within_the_cell_size_once() {
        check(&points(500, 400.0, 1), false);
    }

    #[test]
    fn sparse_points_fall_back_to_hashing() {
        let mut pts = points(300, 400.0, 2);
        pts.push(Vector2::new(1e7, -1e7)); // one far-away robot makes the box huge
        check(&pts, true);
    }
}
