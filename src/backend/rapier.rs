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
use super::sensing::{neighbour_distance_sq, obstacle_hit};
use crate::control::Sensing;
use crate::error::Result;
use crate::record::contacts::{Body, Contact, ContactTracker};
use crate::scenario::{Obstacle, Scenario};

const OBSTACLE_TAG: u128 = 1 << 64;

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
    /// How far any robot moved in the last step: the query BVH may lag by that much.
    slack: f64,
    row: Vec<u32>,
    hits: Vec<crate::control::ObstacleHit>,
    touching: Vec<(Body, Body, f64)>,
    contacts: ContactTracker,
}

impl Rapier {
    /// Builds the world: one dynamic ball per robot (mass exactly the scenario's,
    /// rotation locked, no gravity, no sleeping, no damping, restitution and
    /// friction 0), one fixed collider per obstacle.
    pub fn new(s: &Scenario) -> Self {
        let mut world = PhysicsWorld::new();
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
                .build();
            world.colliders.insert_with_parent(collider, h, &mut world.bodies);
            handles.push(h);
        }
        for (k, o) in s.obstacles.iter().enumerate() {
            let collider = ColliderBuilder::new(o.parry_shape().clone())
                .position(o.pose())
                .restitution(0.0)
                .friction(0.0)
                .user_data(OBSTACLE_TAG | k as u128)
                .build();
            world.colliders.insert(collider);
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
            slack: 0.0,
            row: Vec::new(),
            hits: Vec::new(),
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
        let w = &self.world;
        let qp = w.broad_phase.as_query_pipeline(
            w.narrow_phase.query_dispatcher(),
            &w.bodies,
            &w.colliders,
            QueryFilter::default(),
        );
        let half = self.r_alpha.max(self.r_beta) + self.slack;
        out.neighbours.clear();
        out.obstacles.clear();
        let mut closest = f64::INFINITY;
        for (i, &p) in self.pos.iter().enumerate() {
            let aabb = Aabb::new(to_glam(p) - Vector::splat(half), to_glam(p) + Vector::splat(half));
            self.row.clear();
            self.hits.clear();
            for (_, co) in qp.intersect_aabb_conservative(aabb) {
                match body_of(co.user_data) {
                    Body::Robot(j) => {
                        if j as usize != i
                            && let Some(d2) = neighbour_distance_sq(p, self.pos[j as usize], self.r_alpha)
                        {
                            self.row.push(j);
                            closest = closest.min(d2);
                        }
                    }
                    Body::Obstacle(k) => {
                        if let Some(h) = obstacle_hit(&self.obstacles[k as usize], k as usize, p, self.r_beta) {
                            self.hits.push(h);
                        }
                    }
                }
            }
            self.row.sort_unstable();
            self.hits.sort_unstable_by_key(|h| h.obstacle);
            out.neighbours.indices.extend_from_slice(&self.row);
            out.neighbours.end_row();
            out.obstacles.hits.extend_from_slice(&self.hits);
            out.obstacles.end_row();
        }
        out.closest_pair_sq = closest;
    }

    fn step(&mut self, forces: &[Vector2<f64>], t: f64) -> Result<()> {
        for (h, f) in self.handles.iter().zip(forces) {
            let rb = &mut self.world.bodies[*h];
            rb.reset_forces(false);
            rb.add_force(to_glam(*f), false);
        }
        self.world.step();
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
