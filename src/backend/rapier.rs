//! The rapier2d backend: robots as dynamic rigid bodies, obstacles as fixed
//! colliders, real collisions.
//!
//! rapier 0.36 speaks glam (`DVec2`, `Pose2`); this file is the only place that
//! converts between it and the nalgebra vectors of the rest of swarmfind.
//! rapier2d-f64 is used (not the f32 build) so that, contact-free, the physics
//! run and the ideal integrator agree to rounding (README, "Parity").

use nalgebra::Vector2;
use rapier2d_f64::parry::bounding_volume::Aabb;
use rapier2d_f64::prelude::*;

use super::api::Backend;
use super::contacts::{Body, Contact, ContactTracker};
use super::grid::CellGrid;
use super::sensing::{neighbour_distance_sq, obstacle_hit};
use crate::control::{ObstacleHits, Sensing, SensingRanges};
use crate::error::{Error, Result};
use crate::scenario::{Obstacle, Scenario};

const OBSTACLE_TAG: u128 = 1 << 64;
const SENSOR_TAG: u128 = 1 << 65;
/// Extra reach of the sensor colliders, m: the intersection graph is one step
/// old, so it holds every neighbour while no robot moves further than this in a step.
const SENSOR_MARGIN: f64 = 1.0;

/// How the rapier backend finds neighbours and obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RapierSensing {
    /// Candidate lists from queries on the query pipeline over the broad phase's
    /// BVH, rebuilt only when they may have lost a pair (see `sense_by_bvh`).
    #[default]
    Bvh,
    /// Sensor colliders (a ball of radius `r_alpha/2 + margin` per robot, each
    /// obstacle grown by `r_beta + margin`) in their own collision groups; the
    /// narrow phase's intersection pairs are the candidates. Falls back to
    /// `Bvh` for a step in which a robot moved more than the margin.
    Sensors,
}

/// Extra reach of the robot pairs filtered each step, as a fraction of `r_alpha`.
const NEAR_MARGIN: f64 = 0.2;
/// Extra reach of the wide robot pairs queried from the BVH, from which the near
/// ones are refiltered, as a fraction of `r_alpha`; below `QUERY_CELLS - 1`.
const WIDE_MARGIN: f64 = 0.35;
/// Extra reach of the (robot, obstacle) pairs, as a fraction of `r_beta`.
const HIT_MARGIN: f64 = 0.2;

/// Side of the cells whose robots share one BVH query, in units of `r_alpha`.
const QUERY_CELLS: f64 = 2.0;

/// How often the rapier backend's BVH sensing queried its candidate lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct QueryCounts {
    /// BVH queries of the wide robot pairs.
    pub pairs: u64,
    /// Refilterings of the near robot pairs from the wide ones.
    pub near: u64,
    /// Queries of the (robot, obstacle) pairs.
    pub hits: u64,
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

/// Fills `out` with the obstacles each robot sees (eq. 17) among the candidate
/// (robot, obstacle) pairs, which come sorted.
fn fill_obstacle_rows(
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

/// The BVH of the broad phase, which the query pipeline searches; its leaf ids
/// are collider handle indices. It holds the colliders where they were when the
/// last step began.
fn query_bvh(w: &PhysicsWorld) -> &Bvh {
    w.broad_phase
        .as_query_pipeline(
            w.narrow_phase.query_dispatcher(),
            &w.bodies,
            &w.colliders,
            QueryFilter::default(),
        )
        .bvh
}

/// The largest squared displacement of a robot since `anchor`, m^2.
fn farthest_sq(pos: &[Vector2<f64>], anchor: &[Vector2<f64>]) -> f64 {
    pos.iter()
        .zip(anchor)
        .fold(0.0, |far: f64, (p, a)| far.max((p - a).norm_squared()))
}

const SOLID: Group = Group::GROUP_1;
const OBSTACLE: Group = Group::GROUP_2;
const NEIGHBOUR_SENSOR: Group = Group::GROUP_3;
const OBSTACLE_SENSOR: Group = Group::GROUP_4;

fn set_leaf(table: &mut Vec<Option<Body>>, h: ColliderHandle, body: Body) {
    let k = h.into_raw_parts().0 as usize;
    if table.len() <= k {
        table.resize(k + 1, None);
    }
    table[k] = Some(body);
}

fn groups(memberships: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(memberships, filter, InteractionTestMode::And)
}

fn to_glam(v: Vector2<f64>) -> Vector {
    Vector::new(v.x, v.y)
}

fn from_glam(v: Vector) -> Vector2<f64> {
    Vector2::new(v.x, v.y)
}

fn body_of(user_data: u128) -> Body {
    if user_data & OBSTACLE_TAG != 0 {
        Body::Obstacle(user_data as u32)
    } else {
        Body::Robot(user_data as u32)
    }
}

/// The rapier backend's world.
pub struct Rapier {
    world: PhysicsWorld,
    handles: Vec<RigidBodyHandle>,
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    obstacles: Vec<Obstacle>,
    r_alpha: f64,
    r_beta: f64,
    mode: RapierSensing,
    /// The body behind each BVH leaf (a collider's handle index); `None` for sensors.
    leaf_body: Vec<Option<Body>>,
    pairs: Vec<(u32, u32)>,
    cursor: Vec<u32>,
    hit_pairs: Vec<(u32, u32)>,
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
    /// How far any robot moved in the last step: the query BVH may lag by that much.
    slack: f64,
    grid: CellGrid,
    touching: Vec<(Body, Body, f64)>,
    contacts: ContactTracker,
}

impl Rapier {
    /// Builds the world: one dynamic ball per robot (mass exactly the scenario's,
    /// rotation locked, no gravity, no sleeping, no damping, restitution and
    /// friction 0), one fixed collider per obstacle.
    pub fn new(s: &Scenario) -> Self {
        Self::with_sensing(s, RapierSensing::default())
    }

    /// Like [`Rapier::new`], with a choice of sensing (see [`RapierSensing`]).
    pub fn with_sensing(s: &Scenario, mode: RapierSensing) -> Self {
        Self::with_ranges(s, s.sensing_ranges(), mode)
    }

    /// Like [`Rapier::with_sensing`], sensing with `ranges` (those of the controller that runs).
    pub fn with_ranges(s: &Scenario, ranges: SensingRanges, mode: RapierSensing) -> Self {
        let sensors = mode == RapierSensing::Sensors;
        let mut world = PhysicsWorld::new();
        // Exact capacities: the arenas would otherwise double past the swarm's size.
        let per_robot = if sensors { 2 } else { 1 };
        world.bodies = RigidBodySet::with_capacity(s.robots.len());
        world.colliders = ColliderSet::with_capacity(per_robot * s.robots.len() + per_robot * s.obstacles.len());
        world.gravity = Vector::ZERO;
        world.integration_parameters = IntegrationParameters {
            dt: s.dt,
            num_solver_iterations: s.substeps as usize,
            // The controller decides speeds; rapier's safety cap must not.
            normalized_max_linear_velocity: Real::MAX,
            // Recycled contact points keep a stale `dist`: a body resting on an obstacle
            // would never be seen touching it.
            contact_recycling: false,
            ..IntegrationParameters::default()
        };
        let mut handles = Vec::with_capacity(s.robots.len());
        let mut leaf_body = Vec::new();
        let mut ball: Option<(f64, SharedShape)> = None;
        for (i, r) in s.robots.iter().enumerate() {
            let body = RigidBodyBuilder::dynamic()
                .translation(to_glam(r.position))
                .linvel(to_glam(r.velocity))
                .lock_rotations()
                .can_sleep(false)
                .linear_damping(0.0)
                .gravity_scale(0.0)
                .additional_mass(r.mass)
                .build();
            let h = world.bodies.insert(body);
            // Robots of one radius share one shape (one allocation, not one each).
            let shape = match &ball {
                Some((radius, shape)) if *radius == r.radius => shape.clone(),
                _ => ball.insert((r.radius, SharedShape::ball(r.radius))).1.clone(),
            };
            let collider = ColliderBuilder::new(shape)
                .density(0.0)
                .restitution(0.0)
                .friction(0.0)
                .user_data(i as u128)
                .collision_groups(groups(SOLID, SOLID | OBSTACLE | OBSTACLE_SENSOR))
                .build();
            let ch = world.colliders.insert_with_parent(collider, h, &mut world.bodies);
            set_leaf(&mut leaf_body, ch, Body::Robot(i as u32));
            if sensors {
                let sensor = ColliderBuilder::ball(ranges.robots / 2.0 + SENSOR_MARGIN)
                    .sensor(true)
                    .density(0.0)
                    .user_data(SENSOR_TAG | i as u128)
                    .collision_groups(groups(NEIGHBOUR_SENSOR, NEIGHBOUR_SENSOR))
                    .build();
                world.colliders.insert_with_parent(sensor, h, &mut world.bodies);
            }
            handles.push(h);
        }
        for (k, o) in s.obstacles.iter().enumerate() {
            let collider = ColliderBuilder::new(o.parry_shape().clone())
                .position(o.pose())
                .restitution(0.0)
                .friction(0.0)
                .user_data(OBSTACLE_TAG | k as u128)
                .collision_groups(groups(OBSTACLE, SOLID))
                .build();
            let ch = world.colliders.insert(collider);
            set_leaf(&mut leaf_body, ch, Body::Obstacle(k as u32));
            if sensors {
                let sensor = ColliderBuilder::new(o.dilated(ranges.obstacles + SENSOR_MARGIN))
                    .position(o.pose())
                    .sensor(true)
                    .user_data(SENSOR_TAG | OBSTACLE_TAG | k as u128)
                    .collision_groups(groups(OBSTACLE_SENSOR, SOLID))
                    .build();
                world.colliders.insert(sensor);
            }
        }
        debug_assert!(
            handles
                .iter()
                .enumerate()
                .all(|(k, h)| h.into_raw_parts().0 as usize == k),
            "the arena holds the robots in robot order"
        );
        // The query BVH is filled inside a step: take one of length zero.
        let dt = world.integration_parameters.dt;
        world.integration_parameters.dt = 0.0;
        world.step();
        world.integration_parameters.dt = dt;
        let mut me = Rapier {
            world,
            handles,
            pos: Vec::new(),
            vel: Vec::new(),
            obstacles: s.obstacles.clone(),
            r_alpha: ranges.robots,
            r_beta: ranges.obstacles,
            mode,
            leaf_body,
            pairs: Vec::new(),
            cursor: Vec::new(),
            hit_pairs: Vec::new(),
            wide_pairs: Vec::new(),
            near_pairs: Vec::new(),
            cand_hits: Vec::new(),
            pair_anchor: Vec::new(),
            near_anchor: Vec::new(),
            hit_anchor: Vec::new(),
            queries: QueryCounts::default(),
            cell_boxes: Vec::new(),
            slack: 0.0,
            grid: CellGrid::default(),
            touching: Vec::new(),
            contacts: ContactTracker::default(),
        };
        me.pull_state();
        me
    }

    /// The rapier world, for tests and tools.
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// The rapier world, mutably: for benchmarks of bare rapier on the same world.
    pub fn world_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.world
    }

    /// Rigid-body handles in robot order.
    pub fn handles(&self) -> &[RigidBodyHandle] {
        &self.handles
    }

    /// Copies positions and velocities out of rapier; returns the largest displacement.
    fn pull_state(&mut self) -> f64 {
        let mut moved: f64 = 0.0;
        self.pos.resize(self.handles.len(), Vector2::zeros());
        self.vel.resize(self.handles.len(), Vector2::zeros());
        for (k, (_, rb)) in self.world.bodies.iter().enumerate() {
            let p = from_glam(rb.translation());
            moved = moved.max((p - self.pos[k]).norm());
            self.pos[k] = p;
            self.vel[k] = from_glam(rb.linvel());
        }
        moved
    }

    /// Pairs in real contact (distance <= 0, not merely speculative) now.
    fn collect_contacts(&mut self, t: f64) {
        self.touching.clear();
        let colliders = &self.world.colliders;
        for pair in self.world.narrow_phase.contact_pairs() {
            let deepest = pair
                .manifolds()
                .iter()
                .flat_map(|m| m.points.iter().map(|p| p.dist))
                .fold(f64::INFINITY, f64::min);
            if deepest <= 0.0 {
                let (Some(a), Some(b)) = (colliders.get(pair.collider1), colliders.get(pair.collider2)) else {
                    continue;
                };
                self.touching
                    .push((body_of(a.user_data), body_of(b.user_data), -deepest));
            }
        }
        self.contacts.update(t, &mut self.touching);
    }
}

impl Backend for Rapier {
    fn name(&self) -> &str {
        "rapier"
    }

    fn positions(&self) -> &[Vector2<f64>] {
        &self.pos
    }

    fn velocities(&self) -> &[Vector2<f64>] {
        &self.vel
    }

    fn sense(&mut self, t: f64, out: &mut Sensing) {
        if t == 0.0 {
            // Contacts of the initial poses, found by the zero-length step in `new`.
            self.collect_contacts(0.0);
        }
        if self.mode == RapierSensing::Sensors && self.slack <= SENSOR_MARGIN {
            self.sense_by_sensors(out);
        } else {
            self.sense_by_bvh(out);
        }
    }

    fn step(&mut self, forces: &[Vector2<f64>], t: f64) -> Result<()> {
        // The bodies are the robots in robot order (see `with_sensing`): walking the
        // arena is cheaper than a handle lookup per robot.
        for ((_, rb), f) in self.world.bodies.iter_mut().zip(forces) {
            rb.reset_forces(false);
            rb.add_force(to_glam(*f), false);
        }
        self.world.step();
        // rapier rolls back and disables a body whose state went non-finite and carries
        // on; swarmfind stops the run instead.
        if let Some(h) = self.world.quarantine().bodies().first() {
            let robot = self.handles.iter().position(|x| x == h).unwrap_or(usize::MAX);
            return Err(Error::Simulation {
                t: t + self.world.integration_parameters.dt,
                stop: crate::error::StopReason::QuarantinedBody,
                reason: format!("robot {robot}: non-finite position or velocity (rapier quarantined the body)"),
            });
        }
        // Collision detection ran at the start of the step: these contacts are those of time t.
        self.collect_contacts(t);
        let moved = self.pull_state();
        self.slack = 2.0 * moved + 1e-9;
        Ok(())
    }

    fn contacts(&self) -> &[Contact] {
        self.contacts.all()
    }
}

impl Rapier {
    /// The neighbour and obstacle sets from candidate lists that queries on the
    /// query pipeline over the broad phase's BVH found (see
    /// [`Rapier::query_candidates`]), filtered each step by the exact tests.
    ///
    /// The robot pairs come in two lists: wide pairs (within `r_alpha` plus
    /// `WIDE_MARGIN r_alpha`) queried from the BVH, and near pairs (plus
    /// `NEAR_MARGIN r_alpha`) refiltered from the wide ones and filtered each step.
    /// A list is rebuilt only when it may have lost a true pair: the wide pairs
    /// when [`Rapier::wide_pairs_hold`] cannot show that they hold, the near pairs
    /// when [`Rapier::near_pairs_hold`] cannot, the (robot, obstacle) pairs once a
    /// robot has moved more than their margin since their query ([`farthest_sq`];
    /// obstacles stand still).
    fn sense_by_bvh(&mut self, out: &mut Sensing) {
        if !self.wide_pairs_hold() {
            self.query_pairs();
        } else if !self.near_pairs_hold() {
            self.refilter_near_pairs();
        }
        let margin = HIT_MARGIN * self.r_beta;
        if self.hit_anchor.len() != self.pos.len() || farthest_sq(&self.pos, &self.hit_anchor) > margin * margin {
            self.query_hits();
        }
        let (pos, r_alpha, r_beta) = (&self.pos, self.r_alpha, self.r_beta);
        self.pairs.clear();
        let mut closest = f64::INFINITY;
        for &(i, j) in &self.near_pairs {
            if let Some(d2) = neighbour_distance_sq(pos[i as usize], pos[j as usize], r_alpha) {
                self.pairs.push((i, j));
                closest = closest.min(d2);
            }
        }
        out.closest_pair_sq = closest;
        out.neighbours.fill_from_pairs(pos.len(), &self.pairs, &mut self.cursor);
        fill_obstacle_rows(&self.obstacles, pos, &self.cand_hits, r_beta, &mut out.obstacles);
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
    /// have a bounding box of diagonal at most M ([`Rapier::blocks_hold`]).
    fn wide_pairs_hold(&mut self) -> bool {
        if self.pair_anchor.len() != self.pos.len() {
            return false;
        }
        let margin = WIDE_MARGIN * self.r_alpha;
        let global = spread(&self.pos, &self.pair_anchor);
        if global <= margin {
            return true;
        }
        if global > 0.9 * (QUERY_CELLS - 1.0) * self.r_alpha {
            return false;
        }
        Self::blocks_hold(&self.grid, &self.pos, &self.pair_anchor, margin, &mut self.cell_boxes)
    }

    /// Whether the near pairs still hold every pair within `r_alpha`, given that
    /// the wide pairs do. A wide pair that is not a near pair was more than
    /// `r_alpha + m` apart at the refiltering (m the near margin), and is in range
    /// only once its robots' displacements since then differ by more than m. Wide
    /// pairs were within `r_alpha + M < L` at their query, so in touching cells of
    /// the query's grid, in one 3x3 block: it is enough that the displacements'
    /// [`spread`] is at most m, or every block's is ([`Rapier::blocks_hold`]).
    fn near_pairs_hold(&mut self) -> bool {
        if self.near_anchor.len() != self.pos.len() {
            return false;
        }
        let margin = NEAR_MARGIN * self.r_alpha;
        spread(&self.pos, &self.near_anchor) <= margin
            || Self::blocks_hold(&self.grid, &self.pos, &self.near_anchor, margin, &mut self.cell_boxes)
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

    /// The wide and near margins of the robot pairs, m.
    pub fn pair_margins(&self) -> (f64, f64) {
        (WIDE_MARGIN * self.r_alpha, NEAR_MARGIN * self.r_alpha)
    }

    /// How often each candidate list has been queried so far.
    pub fn queries(&self) -> QueryCounts {
        self.queries
    }

    /// Fills both candidate lists now (see [`Rapier::query_pairs`] and
    /// [`Rapier::query_hits`]).
    pub fn query_candidates(&mut self) {
        self.query_pairs();
        self.query_hits();
    }

    /// Fills the wide robot pairs (within `r_alpha` plus the wide margin) with one
    /// BVH query (`Bvh::intersect_aabb`) per cell of a grid of side `2 r_alpha`
    /// over the robots (the cell grown by that reach and the BVH's lag), or per
    /// robot when the robots are too spread out for a grid; then the near pairs.
    pub fn query_pairs(&mut self) {
        let ra = self.r_alpha + WIDE_MARGIN * self.r_alpha;
        let reach = Vector::splat(ra + self.slack);
        let bvh = query_bvh(&self.world);
        let (pos, leaf_body, wide) = (&self.pos, &self.leaf_body, &mut self.wide_pairs);
        wide.clear();
        let mut visit = |lo: Vector2<f64>, hi: Vector2<f64>, robots: &[u32]| {
            for leaf in bvh.intersect_aabb(&Aabb::new(to_glam(lo) - reach, to_glam(hi) + reach)) {
                if let Some(Some(Body::Robot(j))) = leaf_body.get(leaf as usize) {
                    let j = *j;
                    for &i in robots {
                        // Each pair (i < j) once: from i's cell, where j's leaf always shows.
                        if j > i && neighbour_distance_sq(pos[i as usize], pos[j as usize], ra).is_some() {
                            wide.push((i, j));
                        }
                    }
                }
            }
        };
        self.grid.build(pos, QUERY_CELLS * self.r_alpha);
        if !self.grid.for_each_cell(&mut visit) {
            for (i, &p) in pos.iter().enumerate() {
                visit(p, p, &[i as u32]);
            }
        }
        // Sorted into a new list of the exact length; the old one, grown by doubling, goes.
        sort_pairs(&mut self.wide_pairs, pos.len(), &mut self.cursor, &mut Vec::new());
        self.pair_anchor.clear();
        self.pair_anchor.extend_from_slice(pos);
        self.queries.pairs += 1;
        self.refilter_near_pairs();
    }

    /// Fills the near robot pairs (within `r_alpha` plus the near margin) from
    /// the wide ones, keeping their order.
    fn refilter_near_pairs(&mut self) {
        let ra = self.r_alpha + NEAR_MARGIN * self.r_alpha;
        let pos = &self.pos;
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

    /// Fills the (robot, obstacle) pairs within `r_beta + margin` with one BVH
    /// query per obstacle, its bounds grown by that reach and the BVH's lag.
    pub fn query_hits(&mut self) {
        let rb = self.r_beta + HIT_MARGIN * self.r_beta;
        let reach = Vector::splat(rb + self.slack);
        let bvh = query_bvh(&self.world);
        let (pos, leaf_body, cand_hits) = (&self.pos, &self.leaf_body, &mut self.cand_hits);
        cand_hits.clear();
        for (k, o) in self.obstacles.iter().enumerate() {
            let (lo, hi) = o.aabb();
            for leaf in bvh.intersect_aabb(&Aabb::new(to_glam(lo) - reach, to_glam(hi) + reach)) {
                if let Some(Some(Body::Robot(i))) = leaf_body.get(leaf as usize)
                    && obstacle_hit(o, k, pos[*i as usize], rb).is_some()
                {
                    cand_hits.push((*i, k as u32));
                }
            }
        }
        cand_hits.sort_unstable();
        self.hit_anchor.clear();
        self.hit_anchor.extend_from_slice(pos);
        self.queries.hits += 1;
    }

    /// Candidates from the intersection pairs of the sensor colliders.
    fn sense_by_sensors(&mut self, out: &mut Sensing) {
        self.pairs.clear();
        self.hit_pairs.clear();
        let colliders = &self.world.colliders;
        let mut closest = f64::INFINITY;
        for (a, b, intersecting) in self.world.narrow_phase.intersection_pairs() {
            if !intersecting {
                continue;
            }
            let (Some(a), Some(b)) = (colliders.get(a), colliders.get(b)) else {
                continue;
            };
            let (ua, ub) = (a.user_data, b.user_data);
            match (body_of(ua), body_of(ub)) {
                (Body::Robot(i), Body::Robot(j)) => {
                    if let Some(d2) = neighbour_distance_sq(self.pos[i as usize], self.pos[j as usize], self.r_alpha) {
                        self.pairs.push((i, j));
                        closest = closest.min(d2);
                    }
                }
                (Body::Robot(i), Body::Obstacle(k)) | (Body::Obstacle(k), Body::Robot(i)) => {
                    self.hit_pairs.push((i, k));
                }
                _ => {}
            }
        }
        out.closest_pair_sq = closest;
        out.neighbours
            .fill_from_pairs(self.pos.len(), &self.pairs, &mut self.cursor);
        self.hit_pairs.sort_unstable();
        fill_obstacle_rows(
            &self.obstacles,
            &self.pos,
            &self.hit_pairs,
            self.r_beta,
            &mut out.obstacles,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn farthest_sq_is_the_largest_squared_displacement() {
        let anchor = [v(0.0, 0.0), v(10.0, 0.0)];
        assert_eq!(farthest_sq(&[v(3.0, 4.0), v(11.0, 0.0)], &anchor), 25.0);
        assert_eq!(farthest_sq(&anchor, &anchor), 0.0);
    }

    /// A backend on three robots at `anchor` (r_alpha = r_beta = 30 m), its lists
    /// made there, with the robots then put at `pos`.
    fn lists_made_at(anchor: [Vector2<f64>; 3], pos: [Vector2<f64>; 3]) -> Rapier {
        let mut text = String::from("duration = 1.0\ndt = 0.1\n[target]\nkind = \"linear\"\np0 = [0.0, 500.0]\n");
        for p in anchor {
            text.push_str(&format!("[[robots]]\nposition = [{}, {}]\n", p.x, p.y));
        }
        let s = Scenario::from_toml(&text, "test.toml").unwrap_or_else(|e| panic!("{e}"));
        let mut r = Rapier::new(&s);
        r.query_pairs();
        r.pos = pos.to_vec();
        r
    }

    #[test]
    fn wide_pairs_need_the_bound_on_the_spread_as_well_as_the_blocks() {
        // Cells of 60 m from x = 0: robots 0 and 1 share cell 0, robot 2 is in cell 2.
        // 1 and 2 start 60.3 m apart (no wide pair: that needs 40.5 m) and close to
        // 27.3 m, in range; each block's displacements agree, so the blocks hold,
        // and only the spread (33 m, above 0.9 x 30 m) shows the pair may be missing.
        let anchor = [v(0.0, 0.0), v(59.7, 0.0), v(120.0, 0.0)];
        let pos = [v(16.5, 0.0), v(76.2, 0.0), v(103.5, 0.0)];
        let mut r = lists_made_at(anchor, pos);
        assert!(r.wide_pairs.is_empty());
        let (wide, _) = r.pair_margins();
        assert!(Rapier::blocks_hold(
            &r.grid,
            &r.pos,
            &r.pair_anchor,
            wide,
            &mut Vec::new()
        ));
        assert!(!r.wide_pairs_hold());
        // Moved together, as a whole, the lists hold however far.
        let mut r = lists_made_at(anchor, anchor.map(|a| a + v(500.0, -300.0)));
        assert!(r.wide_pairs_hold() && r.near_pairs_hold());
    }

    #[test]
    fn near_pairs_hold_until_a_wide_pair_may_have_closed_in() {
        // Robots 0 and 1 start 36.5 m apart: a wide pair (<= 40.5 m), not a near
        // one (<= 36 m). Closing by 7 m (each 3.5 m) takes them into range: the
        // displacements differ by 7 m, more than the near margin of 6 m.
        let anchor = [v(0.0, 0.0), v(36.5, 0.0), v(300.0, 0.0)];
        let mut r = lists_made_at(anchor, [v(3.5, 0.0), v(33.0, 0.0), v(300.0, 0.0)]);
        assert_eq!((r.wide_pairs.clone(), r.near_pairs.clone()), (vec![(0, 1)], vec![]));
        assert!(r.wide_pairs_hold());
        assert!(!r.near_pairs_hold());
        // Closing by 5 m keeps them out of range (31.5 m), and the near pairs hold.
        let mut r = lists_made_at(anchor, [v(2.5, 0.0), v(34.0, 0.0), v(300.0, 0.0)]);
        assert!(r.wide_pairs_hold() && r.near_pairs_hold());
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
