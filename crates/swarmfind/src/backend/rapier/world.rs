//! The rapier backend's world: building it from a scenario, applying the
//! controller's forces, stepping, reading the state and the contacts back.
//!
//! rapier 0.36 speaks glam (`DVec2`, `Pose2`); the conversions to and from the
//! nalgebra vectors of the rest of swarmfind are in `convert.rs`, and nowhere else.
//! rapier2d-f64 is used (not the f32 build) so that, contact-free, the physics
//! run and the ideal integrator agree to rounding (docs/MODEL.md, "Parity").

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use super::bvh::{BvhLists, QueryCounts, View};
use super::convert::{OBSTACLE_TAG, SENSOR_TAG, body_of, from_glam, to_glam};
use super::sensors::{self, SENSOR_MARGIN, SensorScratch};
use crate::backend::api::Backend;
use crate::backend::{Body, Contact, ContactTracker};
use crate::control::{Sensing, SensingRanges};
use crate::error::{Error, Result};
use crate::model::unicycle::{self, Unicycle};
use crate::scenario::{Obstacle, RobotInit, Scenario};

/// How the rapier backend finds neighbours and obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RapierSensing {
    /// Candidate lists from queries on the query pipeline over the broad phase's
    /// BVH, rebuilt only when they may have lost a pair (module `bvh`).
    #[default]
    Bvh,
    /// Sensor colliders (a ball of radius `r_alpha/2 + margin` per robot, each
    /// obstacle grown by `r_beta + margin`) in their own collision groups; the
    /// narrow phase's intersection pairs are the candidates. Falls back to
    /// `Bvh` for a step in which a robot moved more than the margin, and for
    /// good once a robot has left or joined the world (`remove`/`add` events).
    Sensors,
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

/// A unicycle robot's body: rotation free, its mass and moment of inertia
/// exactly the scenario's (the collider has density 0, the body's additional
/// mass properties are `(m, I)` about its centre), no angular damping, its
/// heading the unit complex number the ideal backend starts from, and no cap on
/// its turn rate (rapier otherwise clamps ω to 45° a step, which the ideal
/// backend would have to copy).
fn unicycle_body(position: Vector2<f64>, velocity: Vector2<f64>, mass: f64, u: &Unicycle) -> RigidBody {
    let mut body = RigidBodyBuilder::dynamic()
        .translation(to_glam(position))
        .linvel(to_glam(velocity))
        .can_sleep(false)
        .linear_damping(0.0)
        .angular_damping(0.0)
        .gravity_scale(0.0)
        .additional_mass_properties(MassProperties::new(Vector::ZERO, mass, u.inertia))
        .build();
    let e = u.initial_direction();
    body.set_rotation(Rotation::from_cos_sin_unchecked(e.x, e.y), false);
    body.set_allow_fast_rotation(true);
    body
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
    /// The BVH candidate lists.
    pub(super) lists: BvhLists,
    sensor_scratch: SensorScratch,
    /// How far any robot moved in the last step: the query BVH may lag by that much.
    slack: f64,
    /// How far each robot's BVH leaf may lag behind it (twice its last step's motion), m.
    lag: Vec<f64>,
    /// Time spent in rapier's own `step` so far (for the benches).
    physics: std::time::Duration,
    touching: Vec<(Body, Body, f64)>,
    contacts: ContactTracker,
    /// Unicycle robots (all empty in a scenario of point masses only): which
    /// robots are, and every robot's heading and turn rate.
    is_unicycle: Vec<bool>,
    dir: Vec<Vector2<f64>>,
    omega: Vec<f64>,
    /// Under `remove`/`add` events, which robots are in the world (their bodies
    /// enabled) and the sensor radius for the bodies added; none: all of them.
    presence: Option<Presence>,
}

/// The robots in and out of the world, under `remove`/`add` events.
struct Presence {
    present: Vec<bool>,
    /// The neighbour sensor's radius (`RapierSensing::Sensors`), m.
    sensor_radius: Option<f64>,
}

impl Rapier {
    /// Builds the world: one dynamic ball per robot (mass exactly the scenario's,
    /// rotation locked (a unicycle's is free: see `unicycle_body`), no gravity,
    /// no sleeping, no damping, restitution and friction 0), one fixed collider
    /// per obstacle.
    pub fn new(s: &Scenario) -> Self {
        Self::with_sensing(s, RapierSensing::default())
    }

    /// Like [`Rapier::new`], with a choice of sensing (see [`RapierSensing`]).
    pub fn with_sensing(s: &Scenario, mode: RapierSensing) -> Self {
        Self::with_ranges(s, s.sensing_ranges(), mode)
    }

    /// Threads for the backend's own per-step filtering of its candidate lists
    /// (none: this thread; rapier's step stays on one): the same sets for any number.
    pub fn set_threads(&mut self, pool: Option<std::sync::Arc<rayon::ThreadPool>>) {
        self.lists.set_pool(pool);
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
            let body = match r.unicycle {
                None => RigidBodyBuilder::dynamic()
                    .translation(to_glam(r.position))
                    .linvel(to_glam(r.velocity))
                    .lock_rotations()
                    .can_sleep(false)
                    .linear_damping(0.0)
                    .gravity_scale(0.0)
                    .additional_mass(r.mass)
                    .build(),
                Some(u) => unicycle_body(r.position, r.velocity, r.mass, &u),
            };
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
            lists: BvhLists::new(ranges.robots, ranges.obstacles),
            sensor_scratch: SensorScratch::default(),
            slack: 0.0,
            lag: Vec::new(),
            physics: std::time::Duration::ZERO,
            touching: Vec::new(),
            contacts: ContactTracker::default(),
            presence: None,
            is_unicycle: if s.has_unicycles() {
                s.robots.iter().map(|r| r.unicycle.is_some()).collect()
            } else {
                Vec::new()
            },
            dir: Vec::new(),
            omega: Vec::new(),
        };
        if sensors {
            me.presence = Some(Presence {
                present: Vec::new(),
                sensor_radius: Some(ranges.robots / 2.0 + SENSOR_MARGIN),
            });
        }
        me.pull_state();
        // The zero-length step put every leaf where its robot is.
        me.lag.fill(0.0);
        me.slack = 0.0;
        me
    }

    /// The rapier world, for tests and tools.
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Rigid-body handles in robot order.
    pub fn handles(&self) -> &[RigidBodyHandle] {
        &self.handles
    }

    /// Copies positions and velocities out of rapier, and notes how far each
    /// robot moved: its BVH leaf, refreshed when the step began, may lag by that
    /// much (taken twice, with a nanometre to spare).
    fn pull_state(&mut self) {
        let n = self.handles.len();
        self.pos.resize(n, Vector2::zeros());
        self.vel.resize(n, Vector2::zeros());
        self.lag.resize(n, 0.0);
        let mut slack: f64 = 0.0;
        for (k, (_, rb)) in self.world.bodies.iter().enumerate() {
            let p = from_glam(rb.translation());
            let lag = 2.0 * (p - self.pos[k]).norm() + 1e-9;
            slack = slack.max(lag);
            self.lag[k] = lag;
            self.pos[k] = p;
            self.vel[k] = from_glam(rb.linvel());
        }
        self.slack = slack;
        if !self.is_unicycle.is_empty() {
            self.dir.resize(n, Vector2::zeros());
            self.omega.resize(n, 0.0);
            for (k, (_, rb)) in self.world.bodies.iter().enumerate() {
                let r = rb.rotation();
                self.dir[k] = Vector2::new(r.re, r.im);
                self.omega[k] = rb.angvel();
            }
        }
    }

    /// After rapier's step: a quarantined body ends the run; the contacts and the state are read.
    fn after_step(&mut self, t: f64) -> Result<()> {
        // rapier rolls back and disables a body whose state went non-finite and carries
        // on; swarmfind stops the run instead.
        if let Some(h) = self.world.quarantine().bodies().first() {
            let robot = self.handles.iter().position(|x| x == h).unwrap_or(usize::MAX);
            return Err(Error::Simulation {
                stop: crate::error::StopReason::QuarantinedBody,
                t: t + self.world.integration_parameters.dt,
                reason: format!("robot {robot}: non-finite position or velocity (rapier quarantined the body)"),
            });
        }
        // Collision detection ran at the start of the step: these contacts are those of time t.
        self.collect_contacts(t);
        self.pull_state();
        Ok(())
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

/// What a checkpoint keeps of the rapier backend: rapier's world through its
/// own serialisation (bodies, colliders, broad phase with its BVH, narrow phase
/// with its contact manifolds and warm-start impulses, islands), and the
/// backend's own state beside it. The candidate lists are not kept: a restored
/// backend queries them anew at its first sensing, which finds the same sets.
#[derive(serde::Serialize)]
struct SavedRef<'a> {
    world: &'a PhysicsWorld,
    pos: &'a [Vector2<f64>],
    vel: &'a [Vector2<f64>],
    lag: &'a [f64],
    slack: f64,
    present: Option<&'a [bool]>,
    dir: &'a [Vector2<f64>],
    omega: &'a [f64],
    contacts: &'a ContactTracker,
}

/// [`SavedRef`] read back (the same fields in the same order).
#[derive(serde::Deserialize)]
struct Saved {
    world: PhysicsWorld,
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    lag: Vec<f64>,
    slack: f64,
    present: Option<Vec<bool>>,
    dir: Vec<Vector2<f64>>,
    omega: Vec<f64>,
    contacts: ContactTracker,
}

fn state_error(message: impl Into<String>) -> Error {
    Error::Backend {
        backend: "rapier".into(),
        message: message.into(),
    }
}

impl Backend for Rapier {
    fn name(&self) -> &str {
        "rapier"
    }

    fn save_state(&self) -> Result<Vec<u8>> {
        let saved = SavedRef {
            world: &self.world,
            pos: &self.pos,
            vel: &self.vel,
            lag: &self.lag,
            slack: self.slack,
            present: self.presence.as_ref().map(|p| &p.present[..]),
            dir: &self.dir,
            omega: &self.omega,
            contacts: &self.contacts,
        };
        postcard::to_stdvec(&saved).map_err(|e| state_error(format!("cannot save its state: {e}")))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let saved: Saved =
            postcard::from_bytes(bytes).map_err(|e| state_error(format!("the saved state does not read: {e}")))?;
        let n = self.handles.len();
        let fits = saved.world.bodies.len() == n
            && saved.pos.len() == n
            && saved.vel.len() == n
            && saved.lag.len() == n
            && saved.present.is_some() == self.presence.is_some()
            && saved.dir.len() == self.dir.len()
            && saved.omega.len() == self.omega.len()
            && saved.world.colliders.len() == self.world.colliders.len();
        if !fits {
            return Err(state_error(format!(
                "the saved world has {} bodies and {} colliders, this one {n} and {}",
                saved.world.bodies.len(),
                saved.world.colliders.len(),
                self.world.colliders.len()
            )));
        }
        // The pipelines and the CCD solver are workspaces, not state (rapier
        // skips them when it serialises): the restored world starts with new ones.
        self.world = saved.world;
        self.pos = saved.pos;
        self.vel = saved.vel;
        self.lag = saved.lag;
        self.slack = saved.slack;
        if let (Some(p), Some(present)) = (self.presence.as_mut(), saved.present) {
            p.present = present;
        }
        self.dir = saved.dir;
        self.omega = saved.omega;
        self.contacts = saved.contacts;
        self.lists.invalidate();
        Ok(())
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
        let present = self.presence.as_ref().map(|p| &p.present[..]).filter(|p| !p.is_empty());
        if self.mode == RapierSensing::Sensors && self.slack <= SENSOR_MARGIN && present.is_none() {
            let ranges = (self.r_alpha, self.r_beta);
            sensors::sense(
                &self.world,
                &self.pos,
                &self.obstacles,
                ranges,
                &mut self.sensor_scratch,
                out,
            );
        } else {
            let view = View {
                bvh: query_bvh(&self.world),
                pos: &self.pos,
                leaf_body: &self.leaf_body,
                obstacles: &self.obstacles,
                lag: &self.lag,
                slack: self.slack,
                present,
            };
            self.lists.sense(&view, out);
        }
    }

    fn step(&mut self, forces: &[Vector2<f64>], t: f64) -> Result<()> {
        // The bodies are the robots in robot order (see `with_sensing`): walking the
        // arena is cheaper than a handle lookup per robot.
        for ((_, rb), f) in self.world.bodies.iter_mut().zip(forces) {
            rb.reset_forces(false);
            rb.add_force(to_glam(*f), false);
        }
        let clock = std::time::Instant::now();
        self.world.step();
        self.physics += clock.elapsed();
        self.after_step(t)
    }

    fn contacts(&self) -> &[Contact] {
        self.contacts.all()
    }

    /// A body and collider (and sensor) as in [`Rapier::with_ranges`], appended
    /// after the others (the arena keeps robot order: nothing is ever taken out
    /// of it), then disabled: rapier treats a disabled body as removed (out of
    /// the broad phase, the contacts and the queries) until it is enabled.
    fn add_absent(&mut self, r: &RobotInit) -> Result<()> {
        let i = self.handles.len();
        let w = &mut self.world;
        let body = RigidBodyBuilder::dynamic()
            .translation(to_glam(r.position))
            .linvel(to_glam(r.velocity))
            .lock_rotations()
            .can_sleep(false)
            .linear_damping(0.0)
            .gravity_scale(0.0)
            .additional_mass(r.mass)
            .build();
        let h = w.bodies.insert(body);
        if h.into_raw_parts().0 as usize != i {
            return Err(Error::Backend {
                backend: "rapier".into(),
                message: format!("robot {i} would not be body {i} of the arena"),
            });
        }
        let collider = ColliderBuilder::ball(r.radius)
            .density(0.0)
            .restitution(0.0)
            .friction(0.0)
            .user_data(i as u128)
            .collision_groups(groups(SOLID, SOLID | OBSTACLE | OBSTACLE_SENSOR))
            .build();
        let ch = w.colliders.insert_with_parent(collider, h, &mut w.bodies);
        set_leaf(&mut self.leaf_body, ch, Body::Robot(i as u32));
        let presence = self.presence.get_or_insert_with(|| Presence {
            present: Vec::new(),
            sensor_radius: None,
        });
        if let Some(radius) = presence.sensor_radius {
            let sensor = ColliderBuilder::ball(radius)
                .sensor(true)
                .density(0.0)
                .user_data(SENSOR_TAG | i as u128)
                .collision_groups(groups(NEIGHBOUR_SENSOR, NEIGHBOUR_SENSOR))
                .build();
            w.colliders.insert_with_parent(sensor, h, &mut w.bodies);
        }
        w.bodies[h].set_enabled(false);
        if presence.present.is_empty() {
            presence.present = vec![true; i];
        }
        presence.present.push(false);
        self.handles.push(h);
        self.pos.push(r.position);
        self.vel.push(r.velocity);
        self.lag.push(0.0);
        Ok(())
    }

    /// Enables or disables the robot's body. The candidate lists are queried
    /// anew at the next sensing; a body put in is not in the broad phase's BVH
    /// until the next step, so it queries the BVH on its own then (its leaf
    /// counts as lagging without bound). Once robots come and go, the BVH
    /// lists sense, also under `RapierSensing::Sensors` (whose intersection
    /// pairs would lag a step behind an event).
    fn set_present(&mut self, robot: usize, present: bool) -> Result<()> {
        let n = self.handles.len();
        let presence = self.presence.get_or_insert_with(|| Presence {
            present: Vec::new(),
            sensor_radius: None,
        });
        if presence.present.is_empty() {
            presence.present = vec![true; n];
        }
        let (Some(flag), Some(&h)) = (presence.present.get_mut(robot), self.handles.get(robot)) else {
            return Err(Error::Backend {
                backend: "rapier".into(),
                message: format!("no robot {robot}: the world has {n}"),
            });
        };
        *flag = present;
        let rb = &mut self.world.bodies[h];
        rb.set_enabled(present);
        if present {
            // Where and how fast the backend says it is (rapier did not move it while disabled).
            rb.set_translation(to_glam(self.pos[robot]), true);
            rb.set_linvel(to_glam(self.vel[robot]), true);
            self.lag[robot] = f64::MAX;
            self.slack = f64::MAX;
        }
        self.lists.invalidate();
        Ok(())
    }

    fn headings(&self) -> &[Vector2<f64>] {
        &self.dir
    }

    fn turn_rates(&self) -> &[f64] {
        &self.omega
    }

    /// The forces and torques as external forces held over rapier's step; then
    /// each unicycle's velocity projected onto its new heading
    /// ([`unicycle::no_slip`], the same operations as the ideal backend's).
    fn step_unicycles(&mut self, forces: &[Vector2<f64>], torques: &[f64], t: f64) -> Result<()> {
        if self.is_unicycle.is_empty() {
            return self.step(forces, t);
        }
        for (((_, rb), f), tau) in self.world.bodies.iter_mut().zip(forces).zip(torques) {
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(to_glam(*f), false);
            rb.add_torque(*tau, false);
        }
        let clock = std::time::Instant::now();
        self.world.step();
        self.physics += clock.elapsed();
        for ((_, rb), &w) in self.world.bodies.iter_mut().zip(&self.is_unicycle) {
            if w {
                let r = rb.rotation();
                let v = unicycle::no_slip(from_glam(rb.linvel()), Vector2::new(r.re, r.im));
                rb.set_linvel(to_glam(v), false);
            }
        }
        self.after_step(t)
    }
}

/// Hooks for the benches and the tests, not part of the library's API: they
/// reach into the backend's world and candidate lists.
#[doc(hidden)]
impl Rapier {
    /// The rapier world, mutably: for benchmarks of bare rapier on the same world.
    pub fn world_mut(&mut self) -> &mut PhysicsWorld {
        &mut self.world
    }

    /// Time spent in rapier's own `step` so far: bare rapier on the backend's
    /// states, which a bench subtracts from the backend's step.
    pub fn physics_time(&self) -> std::time::Duration {
        self.physics
    }

    /// The wide and near margins of the robot pairs, m.
    pub fn pair_margins(&self) -> (f64, f64) {
        self.lists.pair_margins()
    }

    /// How often each candidate list has been queried so far.
    pub fn queries(&self) -> QueryCounts {
        self.lists.queries()
    }

    /// Fills both candidate lists now, as a rebuild of the lists does.
    pub fn query_candidates(&mut self) {
        let view = View {
            bvh: query_bvh(&self.world),
            pos: &self.pos,
            leaf_body: &self.leaf_body,
            obstacles: &self.obstacles,
            lag: &self.lag,
            slack: self.slack,
            present: None,
        };
        self.lists.query_pairs(&view);
        self.lists.query_hits(&view);
    }
}

#[cfg(test)]
impl Rapier {
    /// Calls `f` with a view of this world's BVH as if the robots were at `pos`
    /// now, each robot's leaf lagging behind it by `lag`, and with its lists.
    pub(super) fn with_view_as_if(&mut self, pos: &[Vector2<f64>], lag: &[f64], f: impl FnOnce(&View, &mut BvhLists)) {
        let view = View {
            bvh: query_bvh(&self.world),
            pos,
            leaf_body: &self.leaf_body,
            obstacles: &self.obstacles,
            lag,
            slack: lag.iter().copied().fold(0.0, f64::max),
            present: None,
        };
        f(&view, &mut self.lists);
    }
}
