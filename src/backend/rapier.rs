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

use super::api::{Backend, BackendKind};
use super::grid::CellGrid;
use super::sensing::{neighbour_distance_sq, obstacle_hit};
use crate::control::Sensing;
use crate::error::{Error, Result};
use crate::record::contacts::{Body, Contact, ContactTracker};
use crate::scenario::{Obstacle, Scenario};

const OBSTACLE_TAG: u128 = 1 << 64;
const SENSOR_TAG: u128 = 1 << 65;
/// Extra reach of the sensor colliders, m: the intersection graph is one step
/// old, so it holds every neighbour while no robot moves further than this in a step.
const SENSOR_MARGIN: f64 = 1.0;

/// How the rapier backend finds neighbours and obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RapierSensing {
    /// One query per robot on the query pipeline over the broad phase's BVH.
    #[default]
    Bvh,
    /// Sensor colliders (a ball of radius `r_alpha/2 + margin` per robot, each
    /// obstacle grown by `r_beta + margin`) in their own collision groups; the
    /// narrow phase's intersection pairs are the candidates. Falls back to
    /// `Bvh` for a step in which a robot moved more than the margin.
    Sensors,
}

/// Extra reach of the candidate lists, as a fraction of the larger sensing range:
/// they are queried again once a robot has moved half of it.
const CANDIDATE_MARGIN: f64 = 0.1;

/// Side of the cells whose robots share one BVH query, in units of `r_alpha`.
const QUERY_CELLS: f64 = 2.0;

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
    /// Robot pairs and (robot, obstacle) pairs that may be in range, from the BVH.
    cand_pairs: Vec<(u32, u32)>,
    cand_hits: Vec<(u32, u32)>,
    /// Robot positions when the candidates were queried.
    anchor: Vec<Vector2<f64>>,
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
            let collider = ColliderBuilder::ball(r.radius)
                .density(0.0)
                .restitution(0.0)
                .friction(0.0)
                .user_data(i as u128)
                .collision_groups(groups(SOLID, SOLID | OBSTACLE | OBSTACLE_SENSOR))
                .build();
            let ch = world.colliders.insert_with_parent(collider, h, &mut world.bodies);
            set_leaf(&mut leaf_body, ch, Body::Robot(i as u32));
            if sensors {
                let sensor = ColliderBuilder::ball(s.params.link.range / 2.0 + SENSOR_MARGIN)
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
                let sensor = ColliderBuilder::new(o.dilated(s.params.obstacle.range + SENSOR_MARGIN))
                    .position(o.pose())
                    .sensor(true)
                    .user_data(SENSOR_TAG | OBSTACLE_TAG | k as u128)
                    .collision_groups(groups(OBSTACLE_SENSOR, SOLID))
                    .build();
                world.colliders.insert(sensor);
            }
        }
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
            r_alpha: s.params.link.range,
            r_beta: s.params.obstacle.range,
            mode,
            leaf_body,
            pairs: Vec::new(),
            cursor: Vec::new(),
            hit_pairs: Vec::new(),
            cand_pairs: Vec::new(),
            cand_hits: Vec::new(),
            anchor: Vec::new(),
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
        for (k, h) in self.handles.iter().enumerate() {
            let rb = &self.world.bodies[*h];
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
    fn kind(&self) -> BackendKind {
        BackendKind::Rapier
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
        for (h, f) in self.handles.iter().zip(forces) {
            let rb = &mut self.world.bodies[*h];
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
    /// [`Rapier::query_candidates`]), kept while no robot has moved more than half
    /// the candidates' margin since (then every true neighbour and seen obstacle
    /// is still among them), and filtered each step by the exact tests.
    fn sense_by_bvh(&mut self, out: &mut Sensing) {
        let half = CANDIDATE_MARGIN * self.r_alpha.max(self.r_beta) / 2.0;
        let moved_too_far = self.anchor.len() != self.pos.len()
            || self
                .pos
                .iter()
                .zip(&self.anchor)
                .any(|(p, a)| (p - a).norm_squared() > half * half);
        if moved_too_far {
            self.query_candidates();
        }
        let (pos, r_alpha, r_beta) = (&self.pos, self.r_alpha, self.r_beta);
        self.pairs.clear();
        let mut closest = f64::INFINITY;
        for &(i, j) in &self.cand_pairs {
            if let Some(d2) = neighbour_distance_sq(pos[i as usize], pos[j as usize], r_alpha) {
                self.pairs.push((i, j));
                closest = closest.min(d2);
            }
        }
        out.closest_pair_sq = closest;
        out.neighbours.fill_from_pairs(pos.len(), &self.pairs, &mut self.cursor);
        out.obstacles.clear();
        let mut next = self.cand_hits.iter().peekable();
        for (i, &p) in pos.iter().enumerate() {
            while let Some(&&(r, k)) = next.peek() {
                if r as usize != i {
                    break;
                }
                next.next();
                if let Some(h) = obstacle_hit(&self.obstacles[k as usize], k as usize, p, r_beta) {
                    out.obstacles.hits.push(h);
                }
            }
            out.obstacles.end_row();
        }
    }

    /// Fills the candidate lists: robot pairs within `r_alpha + margin` and
    /// (robot, obstacle) pairs within `r_beta + margin`, from one query on the
    /// BVH (`Bvh::intersect_aabb`; leaf ids are collider handle indices) per cell
    /// of a grid of side `2 r_alpha` over the robots (the cell grown by the range,
    /// the margin and the BVH's lag of one step), or per robot when the robots
    /// are too spread out for a grid.
    pub fn query_candidates(&mut self) {
        let margin = CANDIDATE_MARGIN * self.r_alpha.max(self.r_beta);
        let (ra, rb) = (self.r_alpha + margin, self.r_beta + margin);
        let w = &self.world;
        let qp = w.broad_phase.as_query_pipeline(
            w.narrow_phase.query_dispatcher(),
            &w.bodies,
            &w.colliders,
            QueryFilter::default(),
        );
        let reach = ra.max(rb) + self.slack;
        let (pos, obstacles, leaf_body) = (&self.pos, &self.obstacles, &self.leaf_body);
        let (cand_pairs, cand_hits) = (&mut self.cand_pairs, &mut self.cand_hits);
        cand_pairs.clear();
        cand_hits.clear();
        let mut visit = |lo: Vector2<f64>, hi: Vector2<f64>, robots: &[u32]| {
            let aabb = Aabb::new(to_glam(lo) - Vector::splat(reach), to_glam(hi) + Vector::splat(reach));
            for leaf in qp.bvh.intersect_aabb(&aabb) {
                match leaf_body.get(leaf as usize).copied().flatten() {
                    None => {}
                    Some(Body::Robot(j)) => {
                        for &i in robots {
                            // Each pair (i < j) once: from i's cell, where j's leaf always shows.
                            if j > i && neighbour_distance_sq(pos[i as usize], pos[j as usize], ra).is_some() {
                                cand_pairs.push((i, j));
                            }
                        }
                    }
                    Some(Body::Obstacle(k)) => {
                        for &i in robots {
                            if obstacle_hit(&obstacles[k as usize], k as usize, pos[i as usize], rb).is_some() {
                                cand_hits.push((i, k));
                            }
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
        cand_hits.sort_unstable();
        self.anchor.clear();
        self.anchor.extend_from_slice(pos);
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
        out.obstacles.clear();
        let mut next = self.hit_pairs.iter().peekable();
        for (i, &p) in self.pos.iter().enumerate() {
            while let Some(&&(r, k)) = next.peek() {
                if r as usize != i {
                    break;
                }
                next.next();
                if let Some(h) = obstacle_hit(&self.obstacles[k as usize], k as usize, p, self.r_beta) {
                    out.obstacles.hits.push(h);
                }
            }
            out.obstacles.end_row();
        }
    }
}
