//! The rapier backend's default sensing: candidate lists from queries over the
//! broad phase's BVH (docs/MODEL.md, "Backends"), kept across steps while they provably hold
//! every pair, and filtered each step by the exact tests of `backend::sensing`.

use std::sync::Arc;

use nalgebra::Vector2;
use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::prelude::*;
use rayon::prelude::*;

use super::convert::to_glam;
use crate::backend::Body;
use crate::backend::grid::CellGrid;
use crate::backend::sensing::{chunk_shift, fill_obstacle_rows, fill_rows_binned, neighbour_distance_sq, obstacle_hit};
use crate::control::{ObstacleHit, Sensing};
use crate::scenario::Obstacle;

/// Extra reach of the robot pairs filtered each step, as a fraction of `r_alpha`.
const NEAR_MARGIN: f64 = 0.2;
/// Extra reach of the wide robot pairs queried from the BVH, from which the near
/// ones are refiltered, as a fraction of `r_alpha`; below `QUERY_CELLS - 1`.
const WIDE_MARGIN: f64 = 0.35;
/// Extra reach of the (robot, obstacle) pairs, as a fraction of `r_beta`.
const HIT_MARGIN: f64 = 0.2;

/// Side of the cells of the validity tests' grid ([`blocks_hold`]), in units of `r_alpha`.
const QUERY_CELLS: f64 = 2.0;
/// Side of the cells whose robots share one BVH query, in units of the reach.
const QUERY_GROUP: f64 = 4.0;
/// The same in the turbulent mode (queries without margins, every step), where
/// the swarm has scattered and a cell holds few robots: larger groups share a
/// query's traversal among more robots. On the turbulent 10,000-robot regime
/// (`benches/regimes.rs`, one round each) the sensing ran at 3.3, 3.9, 4.5, 4.0
/// and 3.5 M robot-steps/s with sides of 4, 6, 8, 12 and 16; in the other four
/// regimes, where queries are rare and made with margins, side 8 was up to 6%
/// slower than 4 (the packed swarm), hence two sides.
const QUERY_GROUP_EXACT: f64 = 8.0;
/// Bounds of the lag threshold, in units of `r_alpha`: robots whose BVH leaf may
/// lag behind them by more than the threshold are queried one by one.
const LAG_FLOOR: f64 = 0.1;
const LAG_CAP: f64 = 0.5;

/// How often the rapier backend's BVH sensing queried its candidate lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct QueryCounts {
    /// BVH queries of the wide robot pairs.
    pub pairs: u64,
    /// Those of them made without margins (the turbulent mode).
    pub exact: u64,
    /// Robots whose leaves lagged by more than the threshold (summed over the
    /// queries of the wide pairs): their pairs and obstacle hits are read from
    /// their query group's BVH query at their current position, not from their leaves.
    pub alone: u64,
    /// Refilterings of the near robot pairs from the wide ones.
    pub near: u64,
    /// Queries of the (robot, obstacle) pairs.
    pub hits: u64,
}

/// What the lists are queried from: the world's BVH and the robots now.
pub(super) struct View<'a> {
    /// The BVH of the broad phase (leaf ids are collider handle indices), with
    /// the colliders where they were when the last step began.
    pub bvh: &'a Bvh,
    /// Robot centres now.
    pub pos: &'a [Vector2<f64>],
    /// The body behind each BVH leaf; `None` for sensors.
    pub leaf_body: &'a [Option<Body>],
    /// The obstacles, in scenario order.
    pub obstacles: &'a [Obstacle],
    /// How far each robot's BVH leaf may lag behind it, m.
    pub lag: &'a [f64],
    /// The largest of `lag`, m.
    pub slack: f64,
    /// Under `remove`/`add` events, which robots are in the world: the others
    /// are in no pair and have no obstacle hits (none: all of them are).
    pub present: Option<&'a [bool]>,
}

/// The candidate lists and their scratch space.
#[derive(Debug, Default)]
pub(super) struct BvhLists {
    r_alpha: f64,
    r_beta: f64,
    /// The neighbour pairs of this step (sorted), filtered from the near pairs.
    pairs: Vec<(u32, u32)>,
    cursor: Vec<u32>,
    /// Robot pairs within `r_alpha` + the wide margin, from the BVH (sorted).
    wide_pairs: Vec<(u32, u32)>,
    /// Those of the wide pairs within `r_alpha` + the near margin (sorted).
    near_pairs: Vec<(u32, u32)>,
    /// (robot, obstacle) pairs within `r_beta` + its margin, from the BVH (sorted).
    cand_hits: Vec<(u32, u32)>,
    /// Robot positions when the wide pairs were queried.
    pair_anchor: Vec<Vector2<f64>>,
    /// Robot positions when the near pairs were refiltered.
    near_anchor: Vec<Vector2<f64>>,
    /// Robot positions when the (robot, obstacle) pairs were queried.
    hit_anchor: Vec<Vector2<f64>>,
    queries: QueryCounts,
    /// Bounding boxes of the displacements in each cell of the pairs' query grid.
    cell_boxes: Vec<(Vector2<f64>, Vector2<f64>)>,
    /// The robots in cells of side `QUERY_CELLS r_alpha`, as at the last query of the wide pairs.
    grid: CellGrid,
    /// The margins the wide and near pairs were made with, m (0 in the turbulent mode).
    wide_margin: f64,
    near_margin: f64,
    /// Calls of `sense` since the wide pairs were queried.
    age: u64,
    /// The robots in cells of side `r_alpha` + the wide margin, whose robots share one BVH query.
    query_grid: CellGrid,
    /// Robots whose leaves lag by more than the threshold, and their positions.
    outliers: Vec<u32>,
    outlier_pos: Vec<Vector2<f64>>,
    outlier_grid: CellGrid,
    /// The outliers of the query group at hand.
    group_outliers: Vec<u32>,
    /// The outliers' (robot, obstacle) candidates, found by the last query of the
    /// wide pairs, and the lag threshold it used; `None` once stale (the next
    /// [`BvhLists::sense`]) or used.
    outlier_hits: Vec<(u32, u32)>,
    outlier_hits_for: Option<f64>,
    lag_scratch: Vec<f64>,
    /// Threads for the filtering of each step (none: this thread).
    pool: Option<Arc<rayon::ThreadPool>>,
    /// On threads: each part's neighbour pairs binned by chunk of robots, its
    /// closest pair, and its chunk's obstacle hits with their rows' lengths.
    bins: Vec<Vec<Vec<(u32, u32)>>>,
    parts: Vec<FilterPart>,
    /// On threads: the query groups (their boxes and spans of the query grid's
    /// items), and what each part of them found.
    groups: Vec<(Vector2<f64>, Vector2<f64>, u32, u32)>,
    query_parts: Vec<QueryPart>,
}

/// What one part of the query groups found (see [`BvhLists::query_pairs`]).
// Aligned to two cache lines: the threads push to their own parts, which
// would otherwise share lines with their neighbours' (false sharing).
#[repr(align(128))]
#[derive(Debug, Default)]
struct QueryPart {
    /// Wide pairs, unsorted.
    wide: Vec<(u32, u32)>,
    /// The outliers' candidate obstacle hits.
    outlier_hits: Vec<(u32, u32)>,
    /// Scratch: the outliers of the group at hand.
    group_outliers: Vec<u32>,
}

/// What every query group's BVH query reads (see [`BvhLists::query_pairs`]).
struct GroupQuery<'a> {
    bvh: &'a Bvh,
    pos: &'a [Vector2<f64>],
    lag: &'a [f64],
    leaf_body: &'a [Option<Body>],
    obstacles: &'a [Obstacle],
    /// The lag threshold, m.
    tau: f64,
    /// The pairs' reach (`r_alpha` plus the margin), m.
    ra: f64,
    /// The query boxes' growth: `ra + tau`, m.
    reach: f64,
    /// The obstacle candidates' reach ([`BvhLists::hit_reach`]), m.
    rb: f64,
}

impl GroupQuery<'_> {
    /// One BVH query for the robots `robots` (ascending) inside `lo..hi`: their
    /// wide pairs with the leaves it returns, and the outliers' candidate
    /// obstacle hits, into `out`.
    fn group(&self, lo: Vector2<f64>, hi: Vector2<f64>, robots: &[u32], out: &mut QueryPart) {
        let (pos, lag, tau, ra) = (self.pos, self.lag, self.tau, self.ra);
        let near = |i: u32, j: u32| neighbour_distance_sq(pos[i as usize], pos[j as usize], ra).is_some();
        let QueryPart {
            wide,
            outlier_hits,
            group_outliers,
        } = out;
        group_outliers.clear();
        group_outliers.extend(robots.iter().copied().filter(|&i| lag[i as usize] > tau));
        let grow = Vector::splat(if group_outliers.is_empty() {
            self.reach
        } else {
            self.reach.max(self.rb)
        });
        for leaf in self
            .bvh
            .intersect_aabb(&Aabb::new(to_glam(lo) - grow, to_glam(hi) + grow))
        {
            match self.leaf_body.get(leaf as usize) {
                Some(Some(Body::Robot(j))) => {
                    let j = *j;
                    if lag[j as usize] > tau {
                        continue;
                    }
                    // Each pair of two such robots (i < j) once: from i's cell,
                    // where j's leaf always shows.
                    for &i in robots {
                        if i >= j {
                            break;
                        }
                        if lag[i as usize] <= tau && near(i, j) {
                            wide.push((i, j));
                        }
                    }
                    // An outlier's pairs with them, from the outlier's cell only
                    // (its own leaf is skipped above).
                    for &o in group_outliers.iter() {
                        if near(o, j) {
                            wide.push((o.min(j), o.max(j)));
                        }
                    }
                }
                Some(Some(Body::Obstacle(k))) => {
                    let k = *k as usize;
                    for &o in group_outliers.iter() {
                        if obstacle_hit(&self.obstacles[k], k, pos[o as usize], self.rb).is_some() {
                            outlier_hits.push((o, k as u32));
                        }
                    }
                }
                _ => {}
            }
        }
    }
}

/// What one thread's share of the filtering found (see [`BvhLists::filter_par`]).
// Aligned to two cache lines: the threads push to their own parts, which
// would otherwise share lines with their neighbours' (false sharing).
#[repr(align(128))]
#[derive(Debug, Default)]
struct FilterPart {
    closest: f64,
    hits: Vec<ObstacleHit>,
    row_len: Vec<u32>,
}

/// Fewest robots whose lists are filtered on threads.
const PAR_ROBOTS: usize = 4096;

/// The lag threshold of a query, m: every robot's lag when it is at most
/// `LAG_FLOOR r_alpha` (no robot is queried alone), else the lag that 1/64 of
/// the robots exceed, kept within `LAG_FLOOR..LAG_CAP` times `r_alpha`.
/// A few robots flung far in a step (the turbulent regime) would otherwise grow
/// every query box by their lag.
fn lag_threshold(lag: &[f64], slack: f64, r_alpha: f64, scratch: &mut Vec<f64>) -> f64 {
    if slack <= LAG_FLOOR * r_alpha || lag.is_empty() {
        return slack;
    }
    scratch.clear();
    scratch.extend_from_slice(lag);
    let k = scratch.len() - 1 - scratch.len() / 64;
    let (_, q, _) = scratch.select_nth_unstable_by(k, f64::total_cmp);
    q.clamp(LAG_FLOOR * r_alpha, LAG_CAP * r_alpha)
}

/// An upper bound on how much any two robots' displacements since `anchor`
/// differ, m: the smaller of the diagonal of the displacements' bounding box and
/// twice the largest displacement. A pair's distance has changed by at most this.
fn spread(pos: &[Vector2<f64>], anchor: &[Vector2<f64>]) -> f64 {
    let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
    let mut far: f64 = 0.0;
    for (p, a) in pos.iter().zip(anchor) {
        let d = p - a;
        lo = lo.inf(&d);
        hi = hi.sup(&d);
        far = far.max(d.norm_squared());
    }
    if pos.is_empty() {
        return 0.0;
    }
    (hi - lo).norm().min(2.0 * far.sqrt())
}

/// The largest squared displacement of a robot since `anchor`, m^2.
fn farthest_sq(pos: &[Vector2<f64>], anchor: &[Vector2<f64>]) -> f64 {
    pos.iter()
        .zip(anchor)
        .fold(0.0, |far: f64, (p, a)| far.max((p - a).norm_squared()))
}

/// Sorts pairs of indices below `n` by their first index, then their second:
/// a counting sort on the first, then a sort of each (short) run. `counts` and
/// `scratch` are reused space.
fn sort_pairs(pairs: &mut Vec<(u32, u32)>, n: usize, counts: &mut Vec<u32>, scratch: &mut Vec<(u32, u32)>) {
    counts.clear();
    counts.resize(n + 1, 0);
    for &(i, _) in pairs.iter() {
        counts[i as usize + 1] += 1;
    }
    for k in 0..n {
        counts[k + 1] += counts[k];
    }
    scratch.clear();
    scratch.resize(pairs.len(), (0, 0));
    for &(i, j) in pairs.iter() {
        let at = &mut counts[i as usize];
        scratch[*at as usize] = (i, j);
        *at += 1;
    }
    // `counts[k]` is now where run k + 1 starts.
    let mut start = 0;
    for &end in &counts[..n] {
        scratch[start..end as usize].sort_unstable();
        start = end as usize;
    }
    std::mem::swap(pairs, scratch);
}

/// Whether, in every 3x3 block of cells of `grid` (as it was built, on the
/// robots' positions at the last query of the wide pairs), the robots'
/// displacements since `anchor` have a bounding box of diagonal at most
/// `margin`; `false` for a hashed grid. `boxes` is reused space.
fn blocks_hold(
    grid: &CellGrid,
    pos: &[Vector2<f64>],
    anchor: &[Vector2<f64>],
    margin: f64,
    boxes: &mut Vec<(Vector2<f64>, Vector2<f64>)>,
) -> bool {
    let Some((nx, ny, cells)) = grid.dense_cells() else {
        return false;
    };
    let empty = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
    boxes.clear();
    boxes.resize(nx * ny, empty);
    for ((p, a), &c) in pos.iter().zip(anchor).zip(cells) {
        let d = p - a;
        let b = &mut boxes[c as usize];
        *b = (b.0.inf(&d), b.1.sup(&d));
    }
    for cy in 0..ny {
        for cx in 0..nx {
            if boxes[cy * nx + cx].0.x == f64::INFINITY {
                continue;
            }
            let (mut lo, mut hi) = empty;
            for y in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for b in &boxes[y * nx + cx.saturating_sub(1)..=y * nx + (cx + 1).min(nx - 1)] {
                    lo = lo.inf(&b.0);
                    hi = hi.sup(&b.1);
                }
            }
            if (hi - lo).norm() > margin {
                return false;
            }
        }
    }
    true
}

impl BvhLists {
    /// Empty lists for the ranges `r_alpha` (robots) and `r_beta` (obstacles).
    pub fn new(r_alpha: f64, r_beta: f64) -> Self {
        BvhLists {
            r_alpha,
            r_beta,
            ..Default::default()
        }
    }

    /// Makes every list be queried anew at the next [`BvhLists::sense`] (a robot
    /// left or joined the world).
    pub fn invalidate(&mut self) {
        self.pair_anchor.clear();
        self.near_anchor.clear();
        self.hit_anchor.clear();
        self.outlier_hits_for = None;
    }

    /// The reach of the (robot, obstacle) candidates: `r_beta` plus its margin, m.
    fn hit_reach(&self) -> f64 {
        self.r_beta + HIT_MARGIN * self.r_beta
    }

    /// How often each list has been queried so far.
    pub fn queries(&self) -> QueryCounts {
        self.queries
    }

    /// The wide and near margins of the robot pairs, m (the full ones, which the
    /// lists use unless they are in the turbulent mode).
    pub fn pair_margins(&self) -> (f64, f64) {
        (WIDE_MARGIN * self.r_alpha, NEAR_MARGIN * self.r_alpha)
    }

    /// The neighbour and obstacle sets from the candidate lists, filtered by the
    /// exact tests.
    ///
    /// The robot pairs come in two lists: wide pairs (within `r_alpha` plus
    /// `WIDE_MARGIN r_alpha`) queried from the BVH, and near pairs (plus
    /// `NEAR_MARGIN r_alpha`) refiltered from the wide ones and filtered each step.
    /// A list is rebuilt only when it may have lost a true pair: the wide pairs
    /// when [`BvhLists::wide_pairs_hold`] cannot show that they hold, the near
    /// pairs when [`BvhLists::near_pairs_hold`] cannot, the (robot, obstacle)
    /// pairs once a robot has moved more than their margin since their query
    /// ([`farthest_sq`]; obstacles stand still).
    ///
    /// Where the margins do not pay (a list made with them did not last one
    /// step, as in a turbulent swarm), the robot pairs are queried without
    /// margins (exactly the pairs within `r_alpha`) until a list with them would
    /// have lasted a step again (see [`BvhLists::query_pairs`]).
    pub fn sense(&mut self, view: &View, out: &mut Sensing) {
        let pos = view.pos;
        self.age += 1;
        self.outlier_hits_for = None;
        if !self.wide_pairs_hold(pos) {
            self.query_pairs(view);
        } else if !self.near_pairs_hold(pos) {
            self.refilter_near_pairs(pos);
        }
        let margin = HIT_MARGIN * self.r_beta;
        if self.hit_anchor.len() != pos.len() || farthest_sq(pos, &self.hit_anchor) > margin * margin {
            self.query_hits(view);
        }
        // (Under `remove`/`add` events, on this thread: the threaded filter does not
        // skip absent robots.)
        if pos.len() >= PAR_ROBOTS
            && view.present.is_none()
            && let Some(pool) = self.pool.clone()
        {
            return self.filter_par(view, out, &pool);
        }
        let r_alpha = self.r_alpha;
        self.pairs.clear();
        let mut closest = f64::INFINITY;
        let present = view.present;
        for &(i, j) in &self.near_pairs {
            if let Some(p) = present
                && !(p[i as usize] && p[j as usize])
            {
                continue;
            }
            if let Some(d2) = neighbour_distance_sq(pos[i as usize], pos[j as usize], r_alpha) {
                self.pairs.push((i, j));
                closest = closest.min(d2);
            }
        }
        out.closest_pair_sq = closest;
        out.neighbours.fill_from_pairs(pos.len(), &self.pairs, &mut self.cursor);
        fill_obstacle_rows(view.obstacles, pos, &self.cand_hits, self.r_beta, &mut out.obstacles);
    }

    /// Threads for the filtering of each step (none: this thread); the same sets
    /// for any number.
    pub fn set_pool(&mut self, pool: Option<Arc<rayon::ThreadPool>>) {
        self.pool = pool;
    }

    /// The filtering of [`BvhLists::sense`] on the threads of `pool`: each part of
    /// the near pairs (in order) keeps those within `r_alpha`, binned by the chunk
    /// of robots whose rows they go in, and each chunk fills its rows from them in
    /// order ([`fill_rows_binned`], unsorted: the pairs are sorted) and its
    /// robots' obstacle rows; the parts are joined in order. The same sets as on
    /// one thread.
    fn filter_par(&mut self, view: &View, out: &mut Sensing, pool: &rayon::ThreadPool) {
        let (pos, n, r_alpha, r_beta) = (view.pos, view.pos.len(), self.r_alpha, self.r_beta);
        let parts = 4 * pool.current_num_threads();
        let shift = chunk_shift(n, parts);
        let chunks = n.div_ceil(1 << shift);
        self.parts.resize_with(parts, FilterPart::default);
        self.bins.resize_with(parts, Vec::new);
        for b in &mut self.bins {
            b.resize_with(chunks, Vec::new);
        }
        let (near, cand, obstacles) = (&self.near_pairs[..], &self.cand_hits[..], view.obstacles);
        pool.install(|| {
            self.parts
                .par_iter_mut()
                .zip(self.bins.par_iter_mut())
                .enumerate()
                .for_each(|(k, (part, bins))| {
                    for b in bins.iter_mut() {
                        b.clear();
                    }
                    let mut closest = f64::INFINITY;
                    for &(i, j) in &near[near.len() * k / parts..near.len() * (k + 1) / parts] {
                        if let Some(d2) = neighbour_distance_sq(pos[i as usize], pos[j as usize], r_alpha) {
                            let (ci, cj) = ((i >> shift) as usize, (j >> shift) as usize);
                            bins[ci].push((i, j));
                            if cj != ci {
                                bins[cj].push((i, j));
                            }
                            closest = closest.min(d2);
                        }
                    }
                    part.closest = closest;
                    // The obstacle rows of chunk k's robots, from its run of the
                    // (robot, obstacle) candidates (sorted by robot).
                    part.hits.clear();
                    part.row_len.clear();
                    let (a, b) = ((k << shift).min(n), ((k + 1) << shift).min(n));
                    let from = cand.partition_point(|&(r, _)| (r as usize) < a);
                    let mut next = cand[from..].iter().peekable();
                    for (i, &p) in pos.iter().enumerate().take(b).skip(a) {
                        let before = part.hits.len();
                        while let Some(&&(r, o)) = next.peek() {
                            if r as usize != i {
                                break;
                            }
                            next.next();
                            if let Some(h) = obstacle_hit(&obstacles[o as usize], o as usize, p, r_beta) {
                                part.hits.push(h);
                            }
                        }
                        part.row_len.push((part.hits.len() - before) as u32);
                    }
                });
            fill_rows_binned(&mut out.neighbours, n, shift, &self.bins, false);
        });
        out.closest_pair_sq = self.parts.iter().fold(f64::INFINITY, |c, p| c.min(p.closest));
        out.obstacles.clear();
        for part in &self.parts {
            out.obstacles.hits.extend_from_slice(&part.hits);
            let mut end = *out.obstacles.offsets.last().unwrap_or(&0);
            for &len in &part.row_len {
                end += len;
                out.obstacles.offsets.push(end);
            }
        }
    }

    /// Whether the wide pairs still hold every pair within `r_alpha`. A pair that
    /// was not a wide pair was more than `r_alpha + M` apart at the query (M the
    /// wide margin), so it cannot be in range while its robots' displacements
    /// since then differ by at most M. That holds for all pairs when the
    /// displacements' [`spread`] is at most M (a swarm moving as a whole keeps its
    /// pairs however far it goes). Otherwise, with the robots in the query's grid
    /// of cells of side `L = 2 r_alpha`: robots in cells that do not touch were at
    /// least `L` apart and stay out of range while the spread is below
    /// `L - r_alpha` (checked with 10% to spare), and robots in touching cells lie
    /// in one 3x3 block of cells, so it is enough that every block's displacements
    /// have a bounding box of diagonal at most M ([`blocks_hold`]).
    fn wide_pairs_hold(&mut self, pos: &[Vector2<f64>]) -> bool {
        self.pairs_hold_with(pos, self.wide_margin)
    }

    /// Whether wide pairs made at the last query with the margin `margin` would
    /// still hold every pair within `r_alpha` (see [`BvhLists::wide_pairs_hold`]).
    fn pairs_hold_with(&mut self, pos: &[Vector2<f64>], margin: f64) -> bool {
        if self.pair_anchor.len() != pos.len() {
            return false;
        }
        let global = spread(pos, &self.pair_anchor);
        if global <= margin {
            return true;
        }
        if global > 0.9 * (QUERY_CELLS - 1.0) * self.r_alpha {
            return false;
        }
        blocks_hold(&self.grid, pos, &self.pair_anchor, margin, &mut self.cell_boxes)
    }

    /// Whether the near pairs still hold every pair within `r_alpha`, given that
    /// the wide pairs do. A wide pair that is not a near pair was more than
    /// `r_alpha + m` apart at the refiltering (m the near margin), and is in range
    /// only once its robots' displacements since then differ by more than m. Wide
    /// pairs were within `r_alpha + M < L` at their query, so in touching cells of
    /// the query's grid, in one 3x3 block: it is enough that the displacements'
    /// [`spread`] is at most m, or every block's is ([`blocks_hold`]).
    fn near_pairs_hold(&mut self, pos: &[Vector2<f64>]) -> bool {
        if self.near_anchor.len() != pos.len() {
            return false;
        }
        let margin = self.near_margin;
        spread(pos, &self.near_anchor) <= margin
            || blocks_hold(&self.grid, pos, &self.near_anchor, margin, &mut self.cell_boxes)
    }

    /// The wide margin of the next query: the full one, unless the wide pairs
    /// were made at the last step and cannot last this one: then none (a list
    /// made with the full margin did not last one step; one made without it stays
    /// so until the full margin would have lasted the step).
    fn next_margin(&mut self, pos: &[Vector2<f64>]) -> f64 {
        let full = WIDE_MARGIN * self.r_alpha;
        if self.pair_anchor.len() != pos.len() || self.age != 1 {
            return full;
        }
        if self.wide_margin > 0.0 || !self.pairs_hold_with(pos, full) {
            0.0
        } else {
            full
        }
    }

    /// Fills the wide robot pairs (within `r_alpha` plus the wide margin, see
    /// [`BvhLists::next_margin`]) from the BVH, then the near pairs.
    ///
    /// Robots share one query (`Bvh::intersect_aabb`) per cell of side
    /// `QUERY_GROUP R` (`QUERY_GROUP_EXACT R` without margins; `R` the reach,
    /// `r_alpha` plus the margin), over the cell
    /// grown by `R + tau`, `tau` the lag threshold ([`lag_threshold`]): every leaf
    /// of a robot within `R` of a robot in the cell, lagging by at most `tau`,
    /// shows. The robots whose leaves lag by more (outliers: robots that moved far
    /// in the last step) are not looked for among the leaves; each of them takes
    /// its pairs with the other robots from its own cell's query, at its current
    /// position, and, as that query also returns the obstacles' leaves (obstacles
    /// stand still; the box is grown to their reach if need be), its candidate
    /// obstacle hits, which [`BvhLists::query_hits`] then uses. Pairs of two
    /// outliers, whose leaves may both lie far from them, are found among their
    /// current positions on a cell grid of their own.
    pub fn query_pairs(&mut self, view: &View) {
        let pos = view.pos;
        let margin = self.next_margin(pos);
        self.wide_margin = margin;
        self.near_margin = if margin > 0.0 { NEAR_MARGIN * self.r_alpha } else { 0.0 };
        let ra = self.r_alpha + margin;
        let tau = lag_threshold(view.lag, view.slack, self.r_alpha, &mut self.lag_scratch);
        let reach = ra + tau;
        let rb = self.hit_reach();
        let lag = view.lag;
        self.outliers.clear();
        self.outliers
            .extend((0..pos.len() as u32).filter(|&i| lag[i as usize] > tau));
        let q = GroupQuery {
            bvh: view.bvh,
            pos,
            lag,
            leaf_body: view.leaf_body,
            obstacles: view.obstacles,
            tau,
            ra,
            reach,
            rb,
        };
        let pool = self.pool.clone().filter(|_| pos.len() >= PAR_ROBOTS);
        let group = ra * if margin > 0.0 { QUERY_GROUP } else { QUERY_GROUP_EXACT };
        match &pool {
            Some(pool) => {
                pool.install(|| self.query_grid.build_par(pos, group));
                self.query_groups_par(&q, pool);
            }
            None => {
                self.query_grid.build(pos, group);
                // One part: the lists themselves (taken and put back, no copy).
                let mut part = QueryPart {
                    wide: std::mem::take(&mut self.wide_pairs),
                    outlier_hits: std::mem::take(&mut self.outlier_hits),
                    group_outliers: std::mem::take(&mut self.group_outliers),
                };
                part.wide.clear();
                part.outlier_hits.clear();
                let items = self.query_grid.items();
                self.query_grid
                    .for_each_group_span(|lo, hi, a, b| q.group(lo, hi, &items[a..b], &mut part));
                (self.wide_pairs, self.outlier_hits, self.group_outliers) =
                    (part.wide, part.outlier_hits, part.group_outliers);
            }
        }
        let wide = &mut self.wide_pairs;
        self.outlier_hits_for = Some(tau);
        if self.outliers.len() > 1 {
            let (outliers, opos) = (&self.outliers, &mut self.outlier_pos);
            opos.clear();
            opos.extend(outliers.iter().map(|&o| pos[o as usize]));
            self.outlier_grid.build(opos, ra);
            self.outlier_grid.for_pairs(ra, |a, b, _| {
                let (i, j) = (outliers[a as usize], outliers[b as usize]);
                wide.push((i.min(j), i.max(j)));
            });
        }
        // The validity tests' grid, on the positions of this query.
        match &pool {
            Some(pool) => pool.install(|| self.grid.build_par(pos, QUERY_CELLS * self.r_alpha)),
            None => self.grid.build(pos, QUERY_CELLS * self.r_alpha),
        }
        // Sorted into a new list of the exact length; the old one, grown by doubling, goes.
        sort_pairs(&mut self.wide_pairs, pos.len(), &mut self.cursor, &mut Vec::new());
        self.pair_anchor.clear();
        self.pair_anchor.extend_from_slice(pos);
        self.queries.pairs += 1;
        self.queries.exact += u64::from(margin == 0.0);
        self.queries.alone += self.outliers.len() as u64;
        self.age = 0;
        self.refilter_near_pairs(pos);
    }

    /// The query groups of [`BvhLists::query_pairs`] on the threads of `pool`:
    /// the groups are shared out in runs of about equal numbers of robots, each
    /// part queries its own, and the parts' wide pairs and outlier hits are
    /// joined in order. Both lists are sorted before use, so they are the serial ones.
    fn query_groups_par(&mut self, q: &GroupQuery, pool: &rayon::ThreadPool) {
        let parts = 4 * pool.current_num_threads();
        let groups = &mut self.groups;
        groups.clear();
        self.query_grid
            .for_each_group_span(|lo, hi, a, b| groups.push((lo, hi, a as u32, b as u32)));
        self.query_parts.resize_with(parts, QueryPart::default);
        let (items, groups, n) = (self.query_grid.items(), &self.groups[..], q.pos.len());
        pool.install(|| {
            self.query_parts.par_iter_mut().enumerate().for_each(|(k, part)| {
                part.wide.clear();
                part.outlier_hits.clear();
                // The groups whose first robot is in the k-th share of the items.
                let (from, to) = (n * k / parts, n * (k + 1) / parts);
                let a = groups.partition_point(|g| (g.2 as usize) < from);
                let b = groups.partition_point(|g| (g.2 as usize) < to);
                for &(lo, hi, s, e) in &groups[a..b] {
                    q.group(lo, hi, &items[s as usize..e as usize], part);
                }
            });
        });
        self.wide_pairs.clear();
        self.outlier_hits.clear();
        for part in &self.query_parts {
            self.wide_pairs.extend_from_slice(&part.wide);
            self.outlier_hits.extend_from_slice(&part.outlier_hits);
        }
    }

    /// Fills the near robot pairs (within `r_alpha` plus the near margin) from
    /// the wide ones, keeping their order.
    fn refilter_near_pairs(&mut self, pos: &[Vector2<f64>]) {
        let ra = self.r_alpha + self.near_margin;
        self.near_pairs.clear();
        self.near_pairs.extend(
            self.wide_pairs
                .iter()
                .filter(|&&(i, j)| neighbour_distance_sq(pos[i as usize], pos[j as usize], ra).is_some()),
        );
        self.near_anchor.clear();
        self.near_anchor.extend_from_slice(pos);
        self.queries.near += 1;
    }

    /// Fills the (robot, obstacle) pairs within `r_beta + margin` from the BVH:
    /// one query per obstacle, its bounds grown by that reach and the lag
    /// threshold `tau` ([`lag_threshold`]), for the robots whose leaves lag by at
    /// most `tau`. The others' pairs come from their query groups' queries when
    /// the wide pairs were queried at this step with the same threshold (see
    /// [`BvhLists::query_pairs`]), else from one query of the box of that reach
    /// around each of them (obstacles stand still, so their leaves are where they are).
    pub fn query_hits(&mut self, view: &View) {
        let rb = self.hit_reach();
        let tau = lag_threshold(view.lag, view.slack, self.r_alpha, &mut self.lag_scratch);
        let reach = Vector::splat(rb + tau);
        let (pos, lag, leaf_body, cand_hits) = (view.pos, view.lag, view.leaf_body, &mut self.cand_hits);
        cand_hits.clear();
        for (k, o) in view.obstacles.iter().enumerate() {
            let (lo, hi) = o.aabb();
            for leaf in view
                .bvh
                .intersect_aabb(&Aabb::new(to_glam(lo) - reach, to_glam(hi) + reach))
            {
                if let Some(Some(Body::Robot(i))) = leaf_body.get(leaf as usize)
                    && lag[*i as usize] <= tau
                    && obstacle_hit(o, k, pos[*i as usize], rb).is_some()
                {
                    cand_hits.push((*i, k as u32));
                }
            }
        }
        if self.outlier_hits_for == Some(tau) {
            // Found by this step's query of the wide pairs, with this threshold.
            cand_hits.extend_from_slice(&self.outlier_hits);
            self.outlier_hits_for = None;
        } else if !view.obstacles.is_empty() && view.slack > tau {
            let reach = Vector::splat(rb);
            for (i, (&p, &l)) in pos.iter().zip(lag).enumerate() {
                if l <= tau {
                    continue;
                }
                let p = to_glam(p);
                for leaf in view.bvh.intersect_aabb(&Aabb::new(p - reach, p + reach)) {
                    if let Some(Some(Body::Obstacle(k))) = leaf_body.get(leaf as usize)
                        && obstacle_hit(&view.obstacles[*k as usize], *k as usize, pos[i], rb).is_some()
                    {
                        cand_hits.push((i as u32, *k));
                    }
                }
            }
        }
        if let Some(p) = view.present {
            cand_hits.retain(|&(i, _)| p[i as usize]);
        }
        cand_hits.sort_unstable();
        self.hit_anchor.clear();
        self.hit_anchor.extend_from_slice(pos);
        self.queries.hits += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::rapier::Rapier;
    use crate::scenario::Scenario;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn spread_is_zero_for_a_translation_and_bounds_every_pair() {
        let anchor = [v(0.0, 0.0), v(10.0, 0.0), v(0.0, 10.0)];
        let moved: Vec<_> = anchor.iter().map(|a| a + v(7.0, -3.0)).collect();
        assert_eq!(spread(&moved, &anchor), 0.0);
        // Displacements (1, 0), (-2, 0), (0, 4): bounding box 3 x 4, diagonal 5;
        // twice the largest displacement is 8.
        let moved = [v(1.0, 0.0), v(8.0, 0.0), v(0.0, 14.0)];
        assert_eq!(spread(&moved, &anchor), 5.0);
        // One robot moved by (3, 4) and the others not: diagonal 5, twice the largest 10.
        let moved = [v(3.0, 4.0), v(10.0, 0.0), v(0.0, 10.0)];
        assert_eq!(spread(&moved, &anchor), 5.0);
        // Displacements (1, 0), (0, 1), (-1, 0): twice the largest (2) is below the diagonal (2.236).
        let moved = [v(1.0, 0.0), v(10.0, 1.0), v(-1.0, 10.0)];
        assert_eq!(spread(&moved, &anchor), 2.0);
        assert_eq!(spread(&[], &[]), 0.0);
    }

    #[test]
    fn lag_threshold_by_hand() {
        let mut scratch = Vec::new();
        // Every lag within 0.1 r_alpha (3 m): the largest, no robot alone.
        assert_eq!(lag_threshold(&[0.5, 2.0, 1.0], 2.0, 30.0, &mut scratch), 2.0);
        // 128 robots: the lag that 2 of them exceed (the 126th of 128, ascending).
        let mut lag: Vec<f64> = (0..128).map(|k| k as f64 / 10.0).collect();
        lag[127] = 900.0;
        lag[126] = 800.0;
        assert_eq!(lag_threshold(&lag, 900.0, 30.0, &mut scratch), 12.5);
        // Kept within 3 m (0.1 r_alpha) and 15 m (0.5 r_alpha).
        let small: Vec<f64> = (0..128).map(|k| if k == 0 { 50.0 } else { 1.0 }).collect();
        assert_eq!(lag_threshold(&small, 50.0, 30.0, &mut scratch), 3.0);
        let large = vec![40.0; 128];
        assert_eq!(lag_threshold(&large, 40.0, 30.0, &mut scratch), 15.0);
    }

    #[test]
    fn farthest_sq_is_the_largest_squared_displacement() {
        let anchor = [v(0.0, 0.0), v(10.0, 0.0)];
        assert_eq!(farthest_sq(&[v(3.0, 4.0), v(11.0, 0.0)], &anchor), 25.0);
        assert_eq!(farthest_sq(&anchor, &anchor), 0.0);
    }

    /// The lists of a backend on three robots at `anchor` (r_alpha = r_beta = 30 m),
    /// made there.
    fn lists_made_at(anchor: [Vector2<f64>; 3]) -> BvhLists {
        let mut text = String::from("duration = 1.0\ndt = 0.1\n[target]\nkind = \"linear\"\np0 = [0.0, 500.0]\n");
        for p in anchor {
            text.push_str(&format!("[[robots]]\nposition = [{}, {}]\n", p.x, p.y));
        }
        let s = Scenario::from_toml(&text, "test.toml").unwrap_or_else(|e| panic!("{e}"));
        let mut r = Rapier::new(&s);
        r.query_candidates();
        r.lists
    }

    #[test]
    fn wide_pairs_need_the_bound_on_the_spread_as_well_as_the_blocks() {
        // Cells of 60 m from x = 0: robots 0 and 1 share cell 0, robot 2 is in cell 2.
        // 1 and 2 start 60.3 m apart (no wide pair: that needs 40.5 m) and close to
        // 27.3 m, in range; each block's displacements agree, so the blocks hold,
        // and only the spread (33 m, above 0.9 x 30 m) shows the pair may be missing.
        let anchor = [v(0.0, 0.0), v(59.7, 0.0), v(120.0, 0.0)];
        let pos = [v(16.5, 0.0), v(76.2, 0.0), v(103.5, 0.0)];
        let mut l = lists_made_at(anchor);
        assert!(l.wide_pairs.is_empty());
        let (wide, _) = l.pair_margins();
        assert!(blocks_hold(&l.grid, &pos, &l.pair_anchor, wide, &mut Vec::new()));
        assert!(!l.wide_pairs_hold(&pos));
        // Moved together, as a whole, the lists hold however far.
        let moved = anchor.map(|a| a + v(500.0, -300.0));
        assert!(l.wide_pairs_hold(&moved) && l.near_pairs_hold(&moved));
    }

    #[test]
    fn near_pairs_hold_until_a_wide_pair_may_have_closed_in() {
        // Robots 0 and 1 start 36.5 m apart: a wide pair (<= 40.5 m), not a near
        // one (<= 36 m). Closing by 7 m (each 3.5 m) takes them into range: the
        // displacements differ by 7 m, more than the near margin of 6 m.
        let anchor = [v(0.0, 0.0), v(36.5, 0.0), v(300.0, 0.0)];
        let mut l = lists_made_at(anchor);
        assert_eq!((l.wide_pairs.clone(), l.near_pairs.clone()), (vec![(0, 1)], vec![]));
        let closer = [v(3.5, 0.0), v(33.0, 0.0), v(300.0, 0.0)];
        assert!(l.wide_pairs_hold(&closer));
        assert!(!l.near_pairs_hold(&closer));
        // Closing by 5 m keeps them out of range (31.5 m), and the near pairs hold.
        let less = [v(2.5, 0.0), v(34.0, 0.0), v(300.0, 0.0)];
        assert!(l.wide_pairs_hold(&less) && l.near_pairs_hold(&less));
    }

    #[test]
    fn a_robot_flung_far_takes_its_pairs_and_obstacle_hits_from_its_groups_query() {
        // 130 robots on a 13 x 10 lattice at 10 m (x 0..120 m), a circle of 3 m at
        // (160, 45). Robot 0 has been flung from (0, 0) to (145, 45): its leaf is
        // still at (0, 0), 145 m behind it, the others' leaves are where they are.
        let mut text = String::from("duration = 1.0\ndt = 0.1\n[target]\nkind = \"linear\"\np0 = [60.0, 500.0]\n");
        for k in 0..130 {
            text.push_str(&format!(
                "[[robots]]\nposition = [{}, {}]\n",
                (k % 13) * 10,
                (k / 13) * 10
            ));
        }
        text.push_str("[[obstacles]]\nshape = \"circle\"\ncenter = [160.0, 45.0]\nradius = 3.0\n");
        let s = Scenario::from_toml(&text, "test.toml").unwrap_or_else(|e| panic!("{e}"));
        let mut r = Rapier::new(&s);
        let mut pos: Vec<_> = s.robots.iter().map(|b| b.position).collect();
        pos[0] = v(145.0, 45.0);
        let mut lag = vec![0.0; pos.len()];
        lag[0] = 145.0;
        r.with_view_as_if(&pos, &lag, |view, lists| {
            lists.query_pairs(view);
            lists.query_hits(view);
        });
        let l = &r.lists;
        // The threshold is the floor (3 m): robot 0 alone lags by more.
        assert_eq!(l.outliers, vec![0]);
        // Every pair within r_alpha + the wide margin (40.5 m) now, robot 0's with
        // the lattice's right columns among them; by brute force.
        let (wide, _) = l.pair_margins();
        let mut expected = Vec::new();
        for i in 0..pos.len() as u32 {
            for j in i + 1..pos.len() as u32 {
                if neighbour_distance_sq(pos[i as usize], pos[j as usize], 30.0 + wide).is_some() {
                    expected.push((i, j));
                }
            }
        }
        assert!(
            expected.iter().any(|&(i, _)| i == 0),
            "robot 0 has neighbours where it is now"
        );
        assert_eq!(l.wide_pairs, expected);
        // Robot 0 is 12 m from the circle: its hit came from its group's query, and
        // it is the only (robot, obstacle) candidate within 36 m.
        assert_eq!(l.outlier_hits, vec![(0, 0)]);
        assert_eq!(l.cand_hits, vec![(0, 0)]);
        assert_eq!(l.outlier_hits_for, None, "used once");
        // The same candidates from robot 0's own query, without the pairs' query.
        let mut alone = BvhLists::new(30.0, 30.0);
        r.with_view_as_if(&pos, &lag, |view, _| alone.query_hits(view));
        assert_eq!(alone.cand_hits, vec![(0, 0)]);
    }

    #[test]
    fn sort_pairs_orders_by_first_then_second() {
        let mut pairs = vec![(3, 9), (0, 4), (3, 5), (1, 2), (0, 1), (3, 4)];
        let (mut counts, mut scratch) = (Vec::new(), Vec::new());
        sort_pairs(&mut pairs, 10, &mut counts, &mut scratch);
        assert_eq!(pairs, vec![(0, 1), (0, 4), (1, 2), (3, 4), (3, 5), (3, 9)]);
        let mut none: Vec<(u32, u32)> = Vec::new();
        sort_pairs(&mut none, 0, &mut counts, &mut scratch);
        assert!(none.is_empty());
    }
}
