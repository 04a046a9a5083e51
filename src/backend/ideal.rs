//! The idealised integrator: point masses, no physics engine, in f64.
//!
//! Semi-implicit (symplectic) Euler with the control force held over the step
//! and split into `substeps` substeps of `h = dt / substeps`; in each,
//! `v += h u / m; p += h v`, the same scheme (and operation order) as rapier's
//! substepped solver, so that the two agree to rounding when nothing touches.

use nalgebra::Vector2;

use super::api::{Backend, BackendKind};
use super::grid::SpatialHash;
use super::sensing::{is_neighbour, obstacle_hit, overlaps};
use crate::control::Sensing;
use crate::error::Result;
use crate::record::contacts::{Body, Contact, ContactTracker};
use crate::scenario::{Obstacle, Scenario};

/// The ideal backend's world.
pub struct Ideal {
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    inv_mass: Vec<f64>,
    radius: Vec<f64>,
    obstacles: Vec<Obstacle>,
    /// Obstacle bounds grown by `r_beta`.
    seen_boxes: Vec<(Vector2<f64>, Vector2<f64>)>,
    r_alpha: f64,
    r_beta: f64,
    dt: f64,
    substeps: u32,
    grid: SpatialHash,
    row: Vec<u32>,
    touching: Vec<(Body, Body, f64)>,
    contacts: ContactTracker,
}

impl Ideal {
    /// Places the scenario's robots at their initial states.
    pub fn new(s: &Scenario) -> Self {
        let r_beta = s.params.obstacle.range;
        let grow = Vector2::new(r_beta, r_beta);
        Ideal {
            pos: s.robots.iter().map(|r| r.position).collect(),
            vel: s.robots.iter().map(|r| r.velocity).collect(),
            inv_mass: s.robots.iter().map(|r| 1.0 / r.mass).collect(),
            radius: s.robots.iter().map(|r| r.radius).collect(),
            seen_boxes: s
                .obstacles
                .iter()
                .map(|o| {
                    let (lo, hi) = o.aabb();
                    (lo - grow, hi + grow)
                })
                .collect(),
            obstacles: s.obstacles.clone(),
            r_alpha: s.params.link.range,
            r_beta,
            dt: s.dt,
            substeps: s.substeps,
            grid: SpatialHash::default(),
            row: Vec::new(),
            touching: Vec::new(),
            contacts: ContactTracker::default(),
        }
    }
}

impl Backend for Ideal {
    fn kind(&self) -> BackendKind {
        BackendKind::Ideal
    }

    fn positions(&self) -> &[Vector2<f64>] {
        &self.pos
    }

    fn velocities(&self) -> &[Vector2<f64>] {
        &self.vel
    }

    fn sense(&mut self, t: f64, out: &mut Sensing) {
        let (pos, r_alpha) = (&self.pos, self.r_alpha);
        self.grid.build(pos, r_alpha);
        out.neighbours.clear();
        out.obstacles.clear();
        for (i, &p) in pos.iter().enumerate() {
            self.row.clear();
            self.grid.for_candidates(p, |j| {
                if j as usize != i && is_neighbour(p, pos[j as usize], r_alpha) {
                    self.row.push(j);
                }
            });
            self.row.sort_unstable();
            out.neighbours.indices.extend_from_slice(&self.row);
            out.neighbours.end_row();
            for (k, (o, (lo, hi))) in self.obstacles.iter().zip(&self.seen_boxes).enumerate() {
                if p.x < lo.x || p.y < lo.y || p.x > hi.x || p.y > hi.y {
                    continue;
                }
                if let Some(h) = obstacle_hit(o, k, p, self.r_beta) {
                    out.obstacles.hits.push(h);
                }
            }
            out.obstacles.end_row();
        }
        self.touching.clear();
        overlaps(pos, &self.radius, &out.neighbours, &out.obstacles, &mut self.touching);
        self.contacts.update(t, &mut self.touching);
    }

    fn step(&mut self, forces: &[Vector2<f64>], _t: f64) -> Result<()> {
        let h = self.dt / self.substeps as f64;
        for ((p, v), (f, inv_m)) in self
            .pos
            .iter_mut()
            .zip(&mut self.vel)
            .zip(forces.iter().zip(&self.inv_mass))
        {
            let incr = f * *inv_m * h;
            for _ in 0..self.substeps {
                *v += incr;
                *p += *v * h;
            }
        }
        Ok(())
    }

    fn contacts(&self) -> &[Contact] {
        self.contacts.all()
    }
}
