//! One scenario on one backend, under one controller and membership rule.

use std::sync::Arc;

use nalgebra::Vector2;
use rayon::prelude::*;

use super::imperfect_sensing::SensingLayer;
use super::unicycle_hands::HandLayer;
use crate::backend::Backend;
use crate::control::membership::MembershipRule;
use crate::control::{Controller, Sensing, Snapshot, TargetState};
use crate::error::{Error, Result, StopReason};
use crate::model::EventKind;
use crate::scenario::Scenario;

/// Simulated time of step `k`, rounded to the nanosecond so that records read `0.3`, not `0.30000000000000004`.
pub fn time_at(step: u64, dt: f64) -> f64 {
    (step as f64 * dt * 1e9).round() / 1e9
}

/// One scenario on one backend, advanced step by step.
pub struct Simulation<'s> {
    scenario: &'s Scenario,
    backend: Box<dyn Backend>,
    controller: Box<dyn Controller>,
    rule: Box<dyn MembershipRule>,
    sensing: Sensing,
    members: Vec<bool>,
    target: TargetState,
    forces: Vec<Vector2<f64>>,
    inv_mass: Vec<f64>,
    step: u64,
    // Imperfect robots (docs/MODEL.md, "Imperfect robots"); unused for the paper's.
    layer: Option<SensingLayer>,
    perceived: Sensing,
    failed: Vec<bool>,
    next_event: usize,
    // `remove`/`add` events: which robots are in the world (none without such
    // events), the next of those events, and every robot's radius.
    present: Option<Vec<bool>>,
    next_presence: usize,
    radius: Vec<f64>,
    // Unicycle robots (docs/MODEL.md, "Wheeled robots"); unused for point masses.
    hand: Option<HandLayer>,
    scratch: Sensing,
    /// Threads for the checks (none: this thread).
    pool: Option<Arc<rayon::ThreadPool>>,
}

/// Fewest robots whose checks run on threads, and robots per chunk there.
const PAR_ROBOTS: usize = 4096;

/// The first error of `check(a..b)` over the chunks of `0..n`: on the threads
/// of `pool` for a large swarm, that of the lowest robot as on one thread.
fn first_error(
    n: usize,
    pool: Option<&rayon::ThreadPool>,
    check: impl Fn(usize, usize) -> Result<()> + Sync,
) -> Result<()> {
    match pool {
        Some(pool) if n >= PAR_ROBOTS => {
            let size = n.div_ceil(4 * pool.current_num_threads());
            let failure = pool.install(|| {
                (0..n.div_ceil(size))
                    .into_par_iter()
                    .find_map_first(|c| check(c * size, ((c + 1) * size).min(n)).err())
            });
            failure.map_or(Ok(()), Err)
        }
        _ => check(0, n),
    }
}

/// What a checkpoint keeps of a [`Simulation`] between two steps: the step,
/// the backend's state, the membership flags, the events reached, which robots
/// are in the world, and the sensing layer's delay buffers. The rest (sensed
/// sets, target, forces, hand points) is made anew from these at the next step.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct SimState {
    step: u64,
    backend: Vec<u8>,
    members: Vec<bool>,
    failed: Vec<bool>,
    next_event: usize,
    present: Option<Vec<bool>>,
    next_presence: usize,
    ring: Option<Ring>,
}

/// The sensing layer's delay buffers: past positions and velocities.
type Ring = (Vec<Vector2<f64>>, Vec<Vector2<f64>>);

impl<'s> Simulation<'s> {
    /// The state to save, between two steps (after [`Simulation::advance`]).
    pub(crate) fn save(&self) -> Result<SimState> {
        Ok(SimState {
            step: self.step,
            backend: self.backend.save_state()?,
            members: self.members.clone(),
            failed: self.failed.clone(),
            next_event: self.next_event,
            present: self.present.clone(),
            next_presence: self.next_presence,
            ring: self.layer.as_ref().map(|l| {
                let (p, v) = l.ring();
                (p.to_vec(), v.to_vec())
            }),
        })
    }

    /// Puts back what [`Simulation::save`] gave, on a simulation just set up for
    /// the same scenario (at t = 0, on a backend built as the saved one was).
    /// The message of an error says what does not fit.
    pub(crate) fn restore(&mut self, state: SimState) -> std::result::Result<(), String> {
        let n = self.members.len();
        let events = self.scenario.imperfect.events.len();
        if state.members.len() != n || state.failed.len() != n {
            return Err(format!(
                "it holds {} robots, and the scenario has {n}",
                state.members.len()
            ));
        }
        if state.next_event > events || state.next_presence > events {
            return Err(format!("it has reached more events than the scenario's {events}"));
        }
        if state.present.is_some() != self.present.is_some() || state.present.as_ref().is_some_and(|p| p.len() != n) {
            return Err("its robots in and out of the world do not fit the scenario's events".into());
        }
        match (&mut self.layer, state.ring) {
            (None, None) => {}
            (Some(layer), Some((pos, vel))) => {
                if !layer.set_ring(pos, vel) {
                    return Err("its sensing delay buffers do not fit the scenario's [sensing] delay".into());
                }
            }
            _ => return Err("its imperfect sensing does not fit the scenario's [sensing]".into()),
        }
        self.backend.restore_state(&state.backend).map_err(|e| e.to_string())?;
        self.step = state.step;
        self.members = state.members;
        self.failed = state.failed;
        self.next_event = state.next_event;
        self.next_presence = state.next_presence;
        if let Some(present) = state.present {
            self.controller.set_present(&present);
            self.present = Some(present);
        }
        Ok(())
    }

    /// Sets up `scenario` on `backend` at t = 0, under the scenario's own
    /// controller and membership rule.
    pub fn new(scenario: &'s Scenario, backend: Box<dyn Backend>) -> Self {
        Self::with_parts(scenario, backend, scenario.controller(), scenario.membership_rule())
    }

    /// Sets up `scenario` on `backend` at t = 0 under `controller` and `rule`.
    /// The backend should sense with the controller's
    /// [`ranges`](Controller::ranges) (see [`crate::backend::create_with_ranges`]).
    /// Under `add` events it must hold the robots to be added, absent (the
    /// built-in backends from [`crate::backend::create`] do; see
    /// [`crate::backend::add_absent_robots`]).
    pub fn with_parts(
        scenario: &'s Scenario,
        backend: Box<dyn Backend>,
        controller: Box<dyn Controller>,
        rule: Box<dyn MembershipRule>,
    ) -> Self {
        let n = scenario.total_robots();
        let errors = scenario.imperfect.sensing;
        let layer = (!errors.is_perfect()).then(|| SensingLayer::new(errors, controller.ranges(), scenario.seed, n));
        let hand = HandLayer::new(scenario, controller.ranges());
        Simulation {
            scenario,
            backend,
            controller,
            rule,
            sensing: Sensing::default(),
            members: vec![false; n],
            target: scenario.target.state(0.0),
            forces: vec![Vector2::zeros(); n],
            inv_mass: scenario
                .robots
                .iter()
                .map(|r| 1.0 / r.mass)
                .chain(scenario.imperfect.added().map(|(_, b)| 1.0 / b.mass))
                .collect(),
            step: 0,
            layer,
            perceived: Sensing::default(),
            failed: vec![false; n],
            next_event: 0,
            present: None,
            next_presence: 0,
            radius: Vec::new(),
            hand,
            scratch: Sensing::default(),
            pool: None,
        }
        .with_presence()
    }

    /// Under `remove`/`add` events: the robots at t = 0 are in the world, the
    /// added ones not yet; the controller is told.
    fn with_presence(mut self) -> Self {
        let s = self.scenario;
        if s.imperfect.changes_presence() {
            let n0 = s.robots.len();
            let mut present = vec![true; n0];
            present.resize(s.total_robots(), false);
            self.controller.set_present(&present);
            self.present = Some(present);
            self.radius = s
                .robots
                .iter()
                .map(|r| r.radius)
                .chain(s.imperfect.added().map(|(_, b)| b.radius))
                .collect();
        }
        self
    }

    /// Threads for the run (none: the caller's): the controller and the
    /// membership rule get them, the per-robot checks ([`Simulation::check`],
    /// [`Simulation::guard`]) use them, and [`Simulation::observe`] and
    /// [`Simulation::advance`] run on them. The backend takes its own when it is
    /// made ([`crate::backend::create_with_pool`]). The same results for any number.
    pub fn set_threads(&mut self, pool: Option<Arc<rayon::ThreadPool>>) {
        self.controller.set_threads(pool.clone());
        self.rule.set_threads(pool.clone());
        self.pool = pool;
    }

    /// The scenario.
    pub fn scenario(&self) -> &'s Scenario {
        self.scenario
    }

    /// Steps taken so far.
    pub fn steps_done(&self) -> u64 {
        self.step
    }

    /// Simulated time now, s.
    pub fn time(&self) -> f64 {
        time_at(self.step, self.scenario.dt)
    }

    /// The backend.
    pub fn backend(&self) -> &dyn Backend {
        self.backend.as_ref()
    }

    /// The controller.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }

    /// What was sensed at the last [`Simulation::sense`]: the true sets at the
    /// controller's ranges (under imperfect sensing too; the metrics use them).
    pub fn sensing(&self) -> &Sensing {
        &self.sensing
    }

    /// What the robots sensed at the last [`Simulation::sense`], which membership
    /// and the controller act on: under imperfect sensing (`[sensing]`) the
    /// sensed sets with their observations, otherwise [`Simulation::sensing`].
    pub fn perceived(&self) -> &Sensing {
        if self.layer.is_some() || self.hand.is_some() {
            &self.perceived
        } else {
            &self.sensing
        }
    }

    /// Which robots have failed (`[[events]] kind = "fail"`) by the last
    /// [`Simulation::limit`].
    pub fn failed(&self) -> &[bool] {
        &self.failed
    }

    /// Which robots are in the world now, under `remove`/`add` events (`None`
    /// without them: every robot, throughout). An absent robot (not added yet,
    /// or removed) has no neighbours, is in no one's set, is never a member and
    /// applies no force; its entries in [`Backend::positions`] are where it will
    /// appear or where it left, and mean nothing.
    pub fn present(&self) -> Option<&[bool]> {
        self.present.as_deref()
    }

    /// Membership flags from the last [`Simulation::classify`].
    pub fn members(&self) -> &[bool] {
        &self.members
    }

    /// The target at the last [`Simulation::sense`].
    pub fn target(&self) -> TargetState {
        self.target
    }

    /// The forces of the last [`Simulation::control`], N (after [`Simulation::limit`]:
    /// for a unicycle, its forward force along its heading, in the world frame).
    pub fn forces(&self) -> &[Vector2<f64>] {
        &self.forces
    }

    /// Stage 1: senses the current state (neighbour and obstacle sets, the target);
    /// under imperfect sensing, then the sensing layer
    /// (`sim/imperfect_sensing.rs`) makes what the robots perceive of it.
    pub fn sense(&mut self) {
        let t = self.time();
        if let Some(hand) = &mut self.hand {
            self.backend.sense(t, &mut hand.raw);
            let into = match &mut self.layer {
                Some(layer) => &mut layer.raw,
                None => &mut self.perceived,
            };
            hand.perceive(self.backend.as_ref(), &self.scenario.obstacles, &mut self.sensing, into);
            if let Some(layer) = &mut self.layer {
                // Its own true sets are the hand points': the metrics keep the centres'.
                layer.perceive(self.step, &hand.pos, &hand.vel, &mut self.scratch, &mut self.perceived);
            }
        } else if let Some(layer) = &mut self.layer {
            self.backend.sense(t, &mut layer.raw);
            let (pos, vel) = (self.backend.positions(), self.backend.velocities());
            layer.perceive(self.step, pos, vel, &mut self.sensing, &mut self.perceived);
        } else {
            self.backend.sense(t, &mut self.sensing);
        }
        self.target = self.scenario.target.state(t);
    }

    /// Stage 2: classifies every robot as member or free from what was sensed
    /// ([`Simulation::perceived`]).
    pub fn classify(&mut self) {
        let sensing = if self.layer.is_some() || self.hand.is_some() {
            &self.perceived
        } else {
            &self.sensing
        };
        match &self.present {
            Some(present) => self
                .rule
                .classify_present(&sensing.neighbours, present, &mut self.members),
            None => self.rule.classify(&sensing.neighbours, &mut self.members),
        }
    }

    /// Senses and classifies ([`Simulation::sense`], then [`Simulation::classify`]).
    /// With threads, both run on one of the pool's ([`Simulation::on_pool`]).
    pub fn observe(&mut self) {
        self.on_pool(|sim| {
            sim.sense();
            sim.classify();
        })
    }

    /// Runs `f` on one of the pool's threads (none: on this one), as
    /// [`Simulation::observe`] and [`Simulation::advance`] run their stages; for
    /// a caller that drives the stages one by one. The stages'
    /// serial parts then run on a thread of the pool rather than on the caller's,
    /// which would wait while the pool's threads work and run while they spin
    /// down: a third busy thread on the pool's cores (on 2 cores, the stretch of
    /// 10,000 turbulent robots in `benches/regimes.rs` took 1.16x longer so). The
    /// same results: only where the work runs changes.
    pub fn on_pool<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        match self.pool.clone() {
            Some(pool) => pool.install(|| f(self)),
            None => f(self),
        }
    }

    /// Checks the observed state: finite positions and velocities, and no
    /// contact if `require_no_contact`.
    pub fn check(&self, require_no_contact: bool) -> Result<()> {
        let t = self.time();
        let (pos, vel) = (self.backend.positions(), self.backend.velocities());
        first_error(pos.len(), self.pool.as_deref(), |a, b| {
            for (i, (p, v)) in pos[a..b].iter().zip(&vel[a..b]).enumerate() {
                for (what, x) in [("position", p), ("velocity", v)] {
                    if !x.iter().all(|c| c.is_finite()) {
                        return Err(Error::Simulation {
                            t,
                            stop: StopReason::NonFiniteState,
                            reason: format!("robot {}: non-finite {what} ({}, {})", a + i, x.x, x.y),
                        });
                    }
                }
            }
            Ok(())
        })?;
        if require_no_contact && let Some(c) = self.backend.contacts().first() {
            return Err(Error::Simulation {
                t: c.t_start,
                stop: StopReason::ForbiddenContact,
                reason: format!(
                    "contact between {} and {} at t = {} s (depth {:.4} m), and the scenario requires none",
                    c.a, c.b, c.t_start, c.max_depth
                ),
            });
        }
        Ok(())
    }

    /// Stage 4: the controller's force on every robot, from the sensed state.
    pub fn control(&mut self) {
        let (positions, velocities) = match &self.hand {
            Some(hand) => (&hand.pos[..], &hand.vel[..]),
            None => (self.backend.positions(), self.backend.velocities()),
        };
        let snapshot = Snapshot {
            t: self.time(),
            positions,
            velocities,
            target: self.target,
            sensing: if self.layer.is_some() || self.hand.is_some() {
                &self.perceived
            } else {
                &self.sensing
            },
            members: &self.members,
        };
        self.controller.forces(&snapshot, &mut self.forces);
    }

    /// Stage 4b: the robots' imperfections act on the controller's forces. The
    /// events due by this step happen (a failed robot applies no force from then
    /// on), then the actuators of the others limit theirs (`[actuation]`: the
    /// force to `max_force` by its norm, then projected so that the velocity at
    /// the end of the step is within `max_speed`; see
    /// [`Actuation::apply`](crate::model::actuation::Actuation::apply)). A no-op
    /// for the paper's robots.
    pub fn limit(&mut self) {
        let imp = &self.scenario.imperfect;
        while let Some(e) = imp.events.get(self.next_event)
            && e.step <= self.step
        {
            if e.kind == EventKind::Fail {
                self.failed[e.robot as usize] = true;
            }
            self.next_event += 1;
        }
        let dt = self.scenario.dt;
        if let Some(hand) = &mut self.hand {
            let b = self.backend.as_ref();
            hand.command(&mut self.forces, b, &self.failed, &imp.actuation, dt);
        }
        let (limited, any_failed) = (!imp.actuation.is_unlimited(), self.next_event > 0);
        if !limited && !any_failed && self.present.is_none() {
            return;
        }
        let vel = self.backend.velocities();
        let present = self.present.as_deref();
        for (i, f) in self.forces.iter_mut().enumerate() {
            if self.hand.as_ref().is_some_and(|h| h.is_unicycle(i)) {
                // Limited above, in its own terms.
                continue;
            }
            if self.failed[i] || present.is_some_and(|p| !p[i]) {
                *f = Vector2::zeros();
            } else if limited {
                *f = imp.actuation.apply(*f, vel[i], self.inv_mass[i], dt);
            }
        }
    }

    /// Stage 5: fails on a non-finite force, or if the coming step would carry a
    /// robot's velocity or position beyond f64 (a quarter of `f64::MAX`),
    /// predicted from the scheme both backends share (force held over the step,
    /// `K` substeps): `v' = v + dt a`, `p' = p + dt v + (K+1)/(2K) dt^2 a`.
    ///
    /// The check after the step would see such a state on the ideal backend, but
    /// rapier 0.36 quarantines a body whose state goes non-finite (rolls it back,
    /// zeroes its velocity and disables it), so without this guard a blown-up
    /// rapier run would go on with frozen robots.
    pub fn guard(&self) -> Result<()> {
        const LIMIT: f64 = f64::MAX / 4.0;
        let t = self.time();
        let dt = self.scenario.dt;
        let k = self.scenario.substeps.max(1) as f64;
        let c = (k + 1.0) / (2.0 * k) * dt * dt;
        let fits = |x: &Vector2<f64>| x.iter().all(|c| c.abs() < LIMIT);
        let (pos, vel, forces, inv_mass) = (
            self.backend.positions(),
            self.backend.velocities(),
            &self.forces[..],
            &self.inv_mass[..],
        );
        first_error(pos.len(), self.pool.as_deref(), |a, b| {
            let robots = pos[a..b].iter().zip(&vel[a..b]).zip(&forces[a..b]).zip(&inv_mass[a..b]);
            for (i, (((p, v), f), inv_m)) in robots.enumerate() {
                let i = a + i;
                if !f.iter().all(|c| c.is_finite()) {
                    return Err(Error::Simulation {
                        t,
                        stop: StopReason::NonFiniteState,
                        reason: format!("robot {i}: non-finite force ({}, {})", f.x, f.y),
                    });
                }
                let acc = f * *inv_m;
                let v1 = v + acc * dt;
                let p1 = p + v * dt + acc * c;
                for (what, now, next) in [("velocity", v, v1), ("position", p, p1)] {
                    if !fits(&next) {
                        return Err(Error::Simulation {
                            t,
                            stop: StopReason::OverflowAhead,
                            reason: format!(
                                "robot {i}: non-finite {what} ahead: from ({}, {}) under the force ({}, {}) \
                                 the next step takes it to ({}, {}), beyond f64::MAX / 4, where the integration overflows",
                                now.x, now.y, f.x, f.y, next.x, next.y
                            ),
                        });
                    }
                }
            }
            Ok(())
        })
    }

    /// Stage 6: one step of the backend under the last forces; then the `remove`
    /// and `add` events of the new step happen, so that the state of that step
    /// is the first without the removed robot and the first with the added one.
    ///
    /// An added robot that would overlap a robot in the world (or one added at
    /// the same step before it) stops the run with a located error at the
    /// event's `position` ([`Error::Input`], exit code 2); its overlaps with
    /// obstacles are refused when the scenario is loaded.
    pub fn step(&mut self) -> Result<()> {
        match &self.hand {
            Some(hand) => self.backend.step_unicycles(&self.forces, &hand.torques, self.time())?,
            None => self.backend.step(&self.forces, self.time())?,
        }
        self.step += 1;
        if self.present.is_some() {
            self.presence_events()?;
        }
        Ok(())
    }

    /// The `remove` and `add` events due by now.
    fn presence_events(&mut self) -> Result<()> {
        let s = self.scenario;
        let mut changed = false;
        while let Some(e) = s.imperfect.events.get(self.next_presence)
            && e.step <= self.step
        {
            let k = self.next_presence;
            self.next_presence += 1;
            let r = e.robot as usize;
            let Some(present) = self.present.as_mut() else { break };
            match e.kind {
                EventKind::Fail => continue,
                EventKind::Remove => present[r] = false,
                EventKind::Add => {
                    let pos = self.backend.positions();
                    let p = pos[r];
                    let hit = (0..present.len())
                        .find(|&j| present[j] && (pos[j] - p).norm() < self.radius[j] + self.radius[r]);
                    if let Some(j) = hit {
                        let d = (pos[j] - p).norm();
                        let mut site = s
                            .event_sites
                            .get(k)
                            .cloned()
                            .unwrap_or_else(|| crate::error::InputError {
                                file: "(scenario)".into(),
                                line: 0,
                                column: 0,
                                field: format!("events[{k}].position"),
                                message: String::new(),
                            });
                        site.message = format!(
                            "robot {r} added at t = {} s at ({}, {}) would overlap robot {j}, at ({}, {}) then: centres {d:.3} m apart, radii sum {}",
                            e.t,
                            p.x,
                            p.y,
                            pos[j].x,
                            pos[j].y,
                            self.radius[j] + self.radius[r]
                        );
                        return Err(Error::input(site));
                    }
                    present[r] = true;
                }
            }
            self.backend.set_present(r, e.kind == EventKind::Add)?;
            changed = true;
        }
        if changed && let Some(present) = &self.present {
            self.controller.set_present(present);
        }
        Ok(())
    }

    /// Control, limit, guard and step ([`Simulation::control`],
    /// [`Simulation::limit`], [`Simulation::guard`], [`Simulation::step`]) from
    /// the observed state.
    /// With threads, all four run on one of the pool's ([`Simulation::on_pool`]).
    pub fn advance(&mut self) -> Result<()> {
        self.on_pool(|sim| {
            sim.control();
            sim.limit();
            sim.guard()?;
            sim.step()
        })
    }
}
