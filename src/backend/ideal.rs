//! The idealised integrator: point masses, no physics engine, in f64.
//!
//! Semi-implicit (symplectic) Euler with the control force held over the step
//! and split into `substeps` substeps of `h = dt / substeps`; in each,
//! `v += h u / m; p += h v`, the same scheme (and operation order) as rapier's
//! substepped solver, so that the two agree to rounding when nothing touches.

use nalgebra::Vector2;

use super::api::Backend;
use super::contacts::{Body, Contact, ContactTracker};
use super::grid::CellGrid;
use super::sensing::{ObstacleIndex, obstacle_hit};
use crate::control::{Sensing, SensingRanges};
use crate::error::Result;
use crate::scenario::{Obstacle, Scenario};

/// The ideal backend's world.
pub struct Ideal {
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    inv_mass: Vec<f64>,
    radius: Vec<f64>,
    obstacles: Vec<Obstacle>,
    obstacle_index: ObstacleIndex,
    r_alpha: f64,
    r_beta: f64,
    dt: f64,
    substeps: u32,
    grid: CellGrid,
    max_radius: f64,
    pairs: Vec<(u32, u32)>,
    cursor: Vec<u32>,
    touching: Vec<(Body, Body, f64)>,
    contacts: ContactTracker,
}

impl Ideal {
    /// Places the scenario's robots at their initial states; senses with the
    /// ranges of the scenario's controller.
    pub fn new(s: &Scenario) -> Self {
        Self::with_ranges(s, s.sensing_ranges())
    }

    /// Like [`Ideal::new`], sensing with `ranges` (those of the controller that runs).
    pub fn with_ranges(s: &Scenario, ranges: SensingRanges) -> Self {
        let r_beta = ranges.obstacles;
        Ideal {
            pos: s.robots.iter().map(|r| r.position).collect(),
            vel: s.robots.iter().map(|r| r.velocity).collect(),
            inv_mass: s.robots.iter().map(|r| 1.0 / r.mass).collect(),
            radius: s.robots.iter().map(|r| r.radius).collect(),
            obstacle_index: ObstacleIndex::new(&s.obstacles, r_beta),
            obstacles: s.obstacles.clone(),
            r_alpha: ranges.robots,
            r_beta,
            dt: s.dt,
            substeps: s.substeps,
            grid: CellGrid::default(),
            max_radius: s.robots.iter().map(|r| r.radius).fold(0.0, f64::max),
            pairs: Vec::new(),
            cursor: Vec::new(),
            touching: Vec::new(),
            contacts: ContactTracker::default(),
        }
    }
}

impl Backend for Ideal {
    fn name(&self) -> &str {
        "ideal"
    }

    fn positions(&self) -> &[Vector2<f64>] {
        &self.pos
    }

    fn velocities(&self) -> &[Vector2<f64>] {
        &self.vel
    }

    fn sense(&mut self, t: f64, out: &mut Sensing) {
        let (pos, radius, r_alpha) = (&self.pos, &self.radius, self.r_alpha);
        let n = pos.len();
        self.grid.build(pos, r_alpha);
        self.touching.clear();
        // Every neighbour pair once (eq. 2), with the closest pair and the overlaps.
        let (pairs, touching) = (&mut self.pairs, &mut self.touching);
        pairs.clear();
        let mut closest = f64::INFINITY;
        let max_reach = 2.0 * self.max_radius;
        self.grid.for_pairs(r_alpha, |i, j, d2| {
            pairs.push((i, j));
            closest = closest.min(d2);
            if d2 < max_reach * max_reach {
                let reach = radius[i as usize] + radius[j as usize];
                if d2 < reach * reach {
                    touching.push((Body::Robot(i), Body::Robot(j), reach - d2.sqrt()));
                }
            }
        });
        out.closest_pair_sq = closest;
        out.neighbours.fill_from_pairs(n, pairs, &mut self.cursor);
        // Obstacles (eq. 17).
        out.obstacles.clear();
        for (i, &p) in pos.iter().enumerate() {
            for &k in self.obstacle_index.candidates(p) {
                if let Some(h) = obstacle_hit(&self.obstacles[k as usize], k as usize, p, self.r_beta) {
                    if h.distance < radius[i] {
                        self.touching
                            .push((Body::Robot(i as u32), Body::Obstacle(k), radius[i] - h.distance));
                    }
                    out.obstacles.hits.push(h);
                }
            }
            out.obstacles.end_row();
        }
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
