//! The idealised integrator: point masses, no physics engine, in f64.
//!
//! Semi-implicit (symplectic) Euler with the control force held over the step
//! and split into `substeps` substeps of `h = dt / substeps`; in each,
//! `v += h u / m; p += h v`, the same scheme (and operation order) as rapier's
//! substepped solver, so that the two agree to rounding when nothing touches.

use std::sync::Arc;

use nalgebra::Vector2;
use rayon::prelude::*;

use super::api::Backend;
use super::contacts::{Body, Contact, ContactTracker};
use super::grid::CellGrid;
use super::sensing::{ObstacleIndex, chunk_shift, fill_rows_binned, obstacle_hit};
use crate::control::{ObstacleHit, Sensing, SensingRanges};
use crate::error::{Error, Result};
use crate::model::unicycle;
use crate::scenario::{Obstacle, RobotInit, Scenario};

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
    /// Threads for the sensing and the integration (none: this thread).
    pool: Option<Arc<rayon::ThreadPool>>,
    parts: Vec<Part>,
    /// Each part's neighbour entries, binned by the chunk of robots whose rows they go in.
    bins: Vec<Vec<Vec<(u32, u32)>>>,
    /// Which robots are in the world, under `remove`/`add` events (none: all of them).
    present: Option<Vec<bool>>,
    /// Unicycle robots (all empty in a scenario of point masses only).
    unicycles: Unicycles,
}

/// The unicycle state of every robot, for a scenario that has unicycles.
#[derive(Debug, Default)]
struct Unicycles {
    /// Which robots are unicycles.
    is_unicycle: Vec<bool>,
    /// Unit heading vectors, as rapier's unit complex numbers.
    dir: Vec<Vector2<f64>>,
    /// Turn rates, rad/s.
    omega: Vec<f64>,
    /// 1 / inertia (0 for point masses).
    inv_inertia: Vec<f64>,
}

/// What one thread's share of the sensing found, joined in order afterwards.
// Aligned to two cache lines: the threads push to their own parts, which
// would otherwise share lines with their neighbours' (false sharing).
#[repr(align(128))]
#[derive(Debug, Default)]
struct Part {
    touching: Vec<(Body, Body, f64)>,
    closest: f64,
    /// Obstacle hits of the part's robots, and how many each robot has.
    hits: Vec<ObstacleHit>,
    row_len: Vec<u32>,
    obstacle_touching: Vec<(Body, Body, f64)>,
}

impl Ideal {
    /// Places the scenario's robots at their initial states; senses with the
    /// ranges of the scenario's controller.
    pub fn new(s: &Scenario) -> Self {
        Self::with_ranges(s, s.sensing_ranges(), None)
    }

    /// Like [`Ideal::new`], sensing with `ranges` (those of the controller that runs),
    /// sensing and integrating on the threads of `pool` (the same results to the
    /// last bit as on one thread).
    pub fn with_ranges(s: &Scenario, ranges: SensingRanges, pool: Option<Arc<rayon::ThreadPool>>) -> Self {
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
            parts: Vec::new(),
            bins: Vec::new(),
            pool,
            present: None,
            unicycles: if s.has_unicycles() {
                Unicycles {
                    is_unicycle: s.robots.iter().map(|r| r.unicycle.is_some()).collect(),
                    dir: s
                        .robots
                        .iter()
                        .map(|r| r.unicycle.map_or(Vector2::new(1.0, 0.0), |u| u.initial_direction()))
                        .collect(),
                    omega: vec![0.0; s.robots.len()],
                    inv_inertia: s
                        .robots
                        .iter()
                        .map(|r| r.unicycle.map_or(0.0, |u| 1.0 / u.inertia))
                        .collect(),
                }
            } else {
                Unicycles::default()
            },
        }
    }

    /// Puts the robots at `pos` with velocities `vel`: for the benches, which time
    /// the ideal backend on another backend's states. Not part of the library's API.
    #[doc(hidden)]
    pub fn set_state(&mut self, pos: &[Vector2<f64>], vel: &[Vector2<f64>]) {
        self.pos.copy_from_slice(pos);
        self.vel.copy_from_slice(vel);
    }

    /// The sensing of [`Backend::sense`] on the threads of `pool`: each part of
    /// the pairs' search ([`CellGrid::for_pairs_part`]) and of the robots'
    /// obstacles runs on its own, and the parts are joined in order, so that
    /// every list comes out as on one thread. Each part bins its pairs by the
    /// chunk of robots whose rows they go in, and each chunk of rows is then
    /// filled and sorted on its own ([`fill_rows_binned`]): the serial code's
    /// rows, with no serial scatter.
    fn sense_par(&mut self, t: f64, out: &mut Sensing, pool: &rayon::ThreadPool) {
        let (pos, radius, r_alpha, r_beta) = (&self.pos, &self.radius, self.r_alpha, self.r_beta);
        let n = pos.len();
        let parts = 4 * pool.current_num_threads();
        let shift = chunk_shift(n, parts);
        let chunks = n.div_ceil(1 << shift);
        self.parts.resize_with(parts, Part::default);
        self.bins.resize_with(parts, Vec::new);
        for b in &mut self.bins {
            b.resize_with(chunks, Vec::new);
        }
        let max_reach = 2.0 * self.max_radius;
        let (grid, obstacles, index) = (&mut self.grid, &self.obstacles, &self.obstacle_index);
        pool.install(|| {
            grid.build_par(pos, r_alpha);
            let grid = &*grid;
            self.parts
                .par_iter_mut()
                .zip(self.bins.par_iter_mut())
                .enumerate()
                .for_each(|(k, (part, bins))| {
                    part.touching.clear();
                    part.closest = f64::INFINITY;
                    for b in bins.iter_mut() {
                        b.clear();
                    }
                    let (touching, closest) = (&mut part.touching, &mut part.closest);
                    grid.for_pairs_part(r_alpha, k, parts, |i, j, d2| {
                        let (ci, cj) = ((i >> shift) as usize, (j >> shift) as usize);
                        bins[ci].push((i, j));
                        if cj != ci {
                            bins[cj].push((i, j));
                        }
                        *closest = closest.min(d2);
                        if d2 < max_reach * max_reach {
                            let reach = radius[i as usize] + radius[j as usize];
                            if d2 < reach * reach {
                                touching.push((Body::Robot(i), Body::Robot(j), reach - d2.sqrt()));
                            }
                        }
                    });
                    part.hits.clear();
                    part.row_len.clear();
                    part.obstacle_touching.clear();
                    for i in (k << shift).min(n)..((k + 1) << shift).min(n) {
                        let (p, before) = (pos[i], part.hits.len());
                        for &o in index.candidates(p) {
                            if let Some(h) = obstacle_hit(&obstacles[o as usize], o as usize, p, r_beta) {
                                if h.distance < radius[i] {
                                    part.obstacle_touching.push((
                                        Body::Robot(i as u32),
                                        Body::Obstacle(o),
                                        radius[i] - h.distance,
                                    ));
                                }
                                part.hits.push(h);
                            }
                        }
                        part.row_len.push((part.hits.len() - before) as u32);
                    }
                });
            fill_rows_binned(&mut out.neighbours, n, shift, &self.bins, true);
        });
        self.touching.clear();
        let mut closest = f64::INFINITY;
        for part in &self.parts {
            self.touching.extend_from_slice(&part.touching);
            closest = closest.min(part.closest);
        }
        out.closest_pair_sq = closest;
        out.obstacles.clear();
        for part in &self.parts {
            out.obstacles.hits.extend_from_slice(&part.hits);
            let mut end = *out.obstacles.offsets.last().unwrap_or(&0);
            for &len in &part.row_len {
                end += len;
                out.obstacles.offsets.push(end);
            }
            self.touching.extend_from_slice(&part.obstacle_touching);
        }
        self.contacts.update(t, &mut self.touching);
    }
}

impl Ideal {
    /// [`Backend::sense`] when some robots are out of the world (`present`), on
    /// this thread: an absent robot has no neighbours, is in no one's set, has
    /// no obstacle hits and touches nothing.
    fn sense_present(&mut self, t: f64, out: &mut Sensing, present: &[bool]) {
        let (pos, radius, r_alpha) = (&self.pos, &self.radius, self.r_alpha);
        self.grid.build(pos, r_alpha);
        self.touching.clear();
        let (pairs, touching) = (&mut self.pairs, &mut self.touching);
        pairs.clear();
        let mut closest = f64::INFINITY;
        self.grid.for_pairs(r_alpha, |i, j, d2| {
            if !(present[i as usize] && present[j as usize]) {
                return;
            }
            pairs.push((i, j));
            closest = closest.min(d2);
            let reach = radius[i as usize] + radius[j as usize];
            if d2 < reach * reach {
                touching.push((Body::Robot(i), Body::Robot(j), reach - d2.sqrt()));
            }
        });
        out.closest_pair_sq = closest;
        out.neighbours.fill_from_pairs(pos.len(), pairs, &mut self.cursor);
        out.obstacles.clear();
        for (i, &p) in pos.iter().enumerate() {
            if present[i] {
                for &k in self.obstacle_index.candidates(p) {
                    if let Some(h) = obstacle_hit(&self.obstacles[k as usize], k as usize, p, self.r_beta) {
                        if h.distance < radius[i] {
                            self.touching
                                .push((Body::Robot(i as u32), Body::Obstacle(k), radius[i] - h.distance));
                        }
                        out.obstacles.hits.push(h);
                    }
                }
            }
            out.obstacles.end_row();
        }
        self.contacts.update(t, &mut self.touching);
    }
}

/// What a checkpoint keeps of the ideal backend: the state that the next step
/// starts from. The rest (grids, pairs, per-thread parts) is rebuilt at every
/// sensing.
#[derive(serde::Serialize, serde::Deserialize)]
struct IdealState {
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    present: Option<Vec<bool>>,
    dir: Vec<Vector2<f64>>,
    omega: Vec<f64>,
    contacts: ContactTracker,
}

fn state_error(message: impl Into<String>) -> Error {
    Error::Backend {
        backend: "ideal".into(),
        message: message.into(),
    }
}

impl Backend for Ideal {
    fn name(&self) -> &str {
        "ideal"
    }

    fn save_state(&self) -> Result<Vec<u8>> {
        let state = IdealState {
            pos: self.pos.clone(),
            vel: self.vel.clone(),
            present: self.present.clone(),
            dir: self.unicycles.dir.clone(),
            omega: self.unicycles.omega.clone(),
            contacts: self.contacts.clone(),
        };
        postcard::to_stdvec(&state).map_err(|e| state_error(format!("cannot save its state: {e}")))
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let state: IdealState =
            postcard::from_bytes(bytes).map_err(|e| state_error(format!("the saved state does not read: {e}")))?;
        let n = self.pos.len();
        let fits = state.pos.len() == n
            && state.vel.len() == n
            && state.present.as_ref().is_none_or(|p| p.len() == n)
            && state.dir.len() == self.unicycles.dir.len()
            && state.omega.len() == self.unicycles.omega.len();
        if !fits {
            return Err(state_error(format!(
                "the saved state is of {} robots, this world has {n}",
                state.pos.len()
            )));
        }
        self.pos = state.pos;
        self.vel = state.vel;
        self.present = state.present;
        self.unicycles.dir = state.dir;
        self.unicycles.omega = state.omega;
        self.contacts = state.contacts;
        Ok(())
    }

    fn positions(&self) -> &[Vector2<f64>] {
        &self.pos
    }

    fn velocities(&self) -> &[Vector2<f64>] {
        &self.vel
    }

    fn sense(&mut self, t: f64, out: &mut Sensing) {
        if let Some(present) = self.present.take() {
            self.sense_present(t, out, &present);
            self.present = Some(present);
            return;
        }
        if let Some(pool) = self.pool.clone() {
            return self.sense_par(t, out, &pool);
        }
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
        let (h, substeps) = (self.dt / self.substeps as f64, self.substeps);
        if let Some(present) = &self.present {
            // As below, on this thread; absent robots stay where they are.
            for (i, (p, v)) in self.pos.iter_mut().zip(&mut self.vel).enumerate() {
                if !present[i] {
                    continue;
                }
                let incr = forces[i] * self.inv_mass[i] * h;
                for _ in 0..substeps {
                    *v += incr;
                    *p += *v * h;
                }
            }
            return Ok(());
        }
        if let Some(pool) = &self.pool {
            // Each robot on its own, as below.
            pool.install(|| {
                self.pos
                    .par_iter_mut()
                    .zip(self.vel.par_iter_mut())
                    .zip(forces.par_iter().zip(self.inv_mass.par_iter()))
                    .with_min_len(4096)
                    .for_each(|((p, v), (f, inv_m))| {
                        let incr = f * *inv_m * h;
                        for _ in 0..substeps {
                            *v += incr;
                            *p += *v * h;
                        }
                    });
            });
            return Ok(());
        }
        for ((p, v), (f, inv_m)) in self
            .pos
            .iter_mut()
            .zip(&mut self.vel)
            .zip(forces.iter().zip(&self.inv_mass))
        {
            let incr = f * *inv_m * h;
            for _ in 0..substeps {
                *v += incr;
                *p += *v * h;
            }
        }
        Ok(())
    }

    fn contacts(&self) -> &[Contact] {
        self.contacts.all()
    }

    fn add_absent(&mut self, robot: &RobotInit) -> Result<()> {
        let n = self.pos.len();
        self.present.get_or_insert_with(|| vec![true; n]).push(false);
        self.pos.push(robot.position);
        self.vel.push(robot.velocity);
        self.inv_mass.push(1.0 / robot.mass);
        self.radius.push(robot.radius);
        self.max_radius = self.max_radius.max(robot.radius);
        Ok(())
    }

    fn set_present(&mut self, robot: usize, present: bool) -> Result<()> {
        let n = self.pos.len();
        let mask = self.present.get_or_insert_with(|| vec![true; n]);
        match mask.get_mut(robot) {
            Some(m) => *m = present,
            None => {
                return Err(crate::error::Error::Backend {
                    backend: "ideal".into(),
                    message: format!("no robot {robot}: the world has {n}"),
                });
            }
        }
        Ok(())
    }

    fn headings(&self) -> &[Vector2<f64>] {
        &self.unicycles.dir
    }

    fn turn_rates(&self) -> &[f64] {
        &self.unicycles.omega
    }

    /// The unicycles by rapier's substepped scheme, operation for operation: in
    /// each of the K substeps of h, `v += h F/m`, `ω += h τ/I`, the heading turned
    /// by `ω h` ([`unicycle::turn`]), `p += h v`; after the step the velocity is
    /// projected onto the heading ([`unicycle::no_slip`]). Point masses as in
    /// [`Backend::step`]. On one thread.
    fn step_unicycles(&mut self, forces: &[Vector2<f64>], torques: &[f64], _t: f64) -> Result<()> {
        let (h, substeps) = (self.dt / self.substeps as f64, self.substeps);
        let w = &mut self.unicycles;
        if w.is_unicycle.is_empty() {
            return self.step(forces, _t);
        }
        for i in 0..self.pos.len() {
            let (p, v) = (&mut self.pos[i], &mut self.vel[i]);
            let incr = forces[i] * self.inv_mass[i] * h;
            if !w.is_unicycle[i] {
                for _ in 0..substeps {
                    *v += incr;
                    *p += *v * h;
                }
                continue;
            }
            let incr_omega = w.inv_inertia[i] * torques[i] * h;
            let (e, omega) = (&mut w.dir[i], &mut w.omega[i]);
            for _ in 0..substeps {
                *v += incr;
                *omega += incr_omega;
                *e = unicycle::turn(*e, *omega * h);
                *p += *v * h;
            }
            *v = unicycle::no_slip(*v, *e);
        }
        Ok(())
    }
}
