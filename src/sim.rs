//! The loop: sense, classify, control (eq. 8), apply and step, record.

use std::path::Path;

use nalgebra::Vector2;

use crate::backend::{self, Backend, BackendKind};
use crate::control::{self, MembershipRule, Sensing, Snapshot, membership};
use crate::error::{Error, Result};
use crate::record::contacts;
use crate::record::trajectory::{MetricsWriter, TrajectoryWriter};
use crate::record::{Metrics, Summary, atomic};
use crate::scenario::Scenario;

/// Simulated time of step `k`, rounded to the nanosecond so that records read `0.3`, not `0.30000000000000004`.
pub fn time_at(step: u64, dt: f64) -> f64 {
    (step as f64 * dt * 1e9).round() / 1e9
}

/// One scenario on one backend, advanced step by step.
pub struct Simulation<'s> {
    scenario: &'s Scenario,
    backend: Box<dyn Backend>,
    rule: Box<dyn MembershipRule>,
    sensing: Sensing,
    members: Vec<bool>,
    forces: Vec<Vector2<f64>>,
    inv_mass: Vec<f64>,
    step: u64,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
}

impl<'s> Simulation<'s> {
    /// Sets up `scenario` on `backend`, at t = 0.
    pub fn new(scenario: &'s Scenario, backend: Box<dyn Backend>) -> Self {
        Self::with_pool(scenario, backend, None)
    }

    /// Like [`Simulation::new`], the controller running on the threads of
    /// `pool` ([`control::forces_par`]: the same forces for any number of threads).
    pub fn with_pool(
        scenario: &'s Scenario,
        backend: Box<dyn Backend>,
        pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    ) -> Self {
        let n = scenario.robots.len();
        Simulation {
            scenario,
            backend,
            rule: membership::rule(scenario.membership),
            sensing: Sensing::default(),
            members: vec![false; n],
            forces: vec![Vector2::zeros(); n],
            inv_mass: scenario.robots.iter().map(|r| 1.0 / r.mass).collect(),
            step: 0,
            pool,
        }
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

    /// What was sensed at the last [`Simulation::observe`].
    pub fn sensing(&self) -> &Sensing {
        &self.sensing
    }

    /// Membership flags from the last [`Simulation::observe`].
    pub fn members(&self) -> &[bool] {
        &self.members
    }

    /// Senses the current state and classifies every robot as member or free.
    pub fn observe(&mut self) {
        let t = self.time();
        self.backend.sense(t, &mut self.sensing);
        self.rule.classify(&self.sensing.neighbours, &mut self.members);
    }

    /// Checks the observed state: finite positions and velocities, and no
    /// contact if the scenario forbids them.
    pub fn check(&self, require_no_contact: bool) -> Result<()> {
        let t = self.time();
        for (i, (p, v)) in self
            .backend
            .positions()
            .iter()
            .zip(self.backend.velocities())
            .enumerate()
        {
            for (what, x) in [("position", p), ("velocity", v)] {
                if !x.iter().all(|c| c.is_finite()) {
                    return Err(Error::Simulation {
                        t,
                        reason: format!("robot {i}: non-finite {what} ({}, {})", x.x, x.y),
                    });
                }
            }
        }
        if require_no_contact && let Some(c) = self.backend.contacts().first() {
            return Err(Error::Simulation {
                t: c.t_start,
                reason: format!(
                    "contact between {} and {} at t = {} s (depth {:.4} m), and the scenario requires none",
                    c.a, c.b, c.t_start, c.max_depth
                ),
            });
        }
        Ok(())
    }

    /// Fails on a non-finite force, or if the coming step would carry a robot's velocity or position beyond
    /// f64 (a quarter of `f64::MAX`), predicted from the scheme both backends
    /// share (force held over the step, `K` substeps): `v' = v + dt a`,
    /// `p' = p + dt v + (K+1)/(2K) dt^2 a`.
    ///
    /// The check after the step would see such a state on the ideal backend, but
    /// rapier 0.36 quarantines a body whose state goes non-finite (rolls it back,
    /// zeroes its velocity and disables it), so without this guard a blown-up
    /// rapier run would go on with frozen robots.
    fn overflow_guard(&self, t: f64) -> Result<()> {
        const LIMIT: f64 = f64::MAX / 4.0;
        let dt = self.scenario.dt;
        let k = self.scenario.substeps.max(1) as f64;
        let c = (k + 1.0) / (2.0 * k) * dt * dt;
        let fits = |x: &Vector2<f64>| x.iter().all(|c| c.abs() < LIMIT);
        let (pos, vel) = (self.backend.positions(), self.backend.velocities());
        for (i, (((p, v), f), inv_m)) in pos.iter().zip(vel).zip(&self.forces).zip(&self.inv_mass).enumerate() {
            if !f.iter().all(|c| c.is_finite()) {
                return Err(Error::Simulation {
                    t,
                    reason: format!("robot {i}: non-finite force ({}, {})", f.x, f.y),
                });
            }
            let a = f * *inv_m;
            let v1 = v + a * dt;
            let p1 = p + v * dt + a * c;
            for (what, now, next) in [("velocity", v, v1), ("position", p, p1)] {
                if !fits(&next) {
                    return Err(Error::Simulation {
                        t,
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
    }

    /// Eq. 8 for every robot from the observed state, then one step of the backend.
    pub fn advance(&mut self) -> Result<()> {
        let t = self.time();
        let snapshot = Snapshot {
            positions: self.backend.positions(),
            velocities: self.backend.velocities(),
            target: self.scenario.target.state(t),
            sensing: &self.sensing,
        };
        match &self.pool {
            Some(pool) => control::forces_par(&self.scenario.params, &snapshot, &self.members, &mut self.forces, pool),
            None => control::forces(&self.scenario.params, &snapshot, &self.members, &mut self.forces),
        }
        self.overflow_guard(t)?;
        self.backend.step(&self.forces, t)?;
        self.step += 1;
        Ok(())
    }
}

/// How far a run has got, for progress bars.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Steps done.
    pub step: u64,
    /// Steps in all.
    pub steps: u64,
    /// Simulated time, s.
    pub t: f64,
}

/// Options of [`run`].
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Where to write the output files (none: only the summary comes back).
    pub out_dir: Option<&'a Path>,
    /// End the run at the first contact (also set by the scenario's `require_no_contact`).
    pub require_no_contact: bool,
    /// Called now and then with the progress.
    pub progress: Option<&'a mut dyn FnMut(Progress)>,
}

/// What a run produced: its summary, and the failure that ended it early, if any.
#[derive(Debug)]
pub struct Outcome {
    /// The summary (also written to `summary.json`).
    pub summary: Summary,
    /// `Some` if the simulation failed (exit code 1); the outputs up to then are written.
    pub failure: Option<Error>,
}

/// A run in progress: a [`Simulation`] with its metrics and output files.
/// [`run`] drives one to the end; `compare` drives two in lockstep.
pub struct Run<'s> {
    scenario: &'s Scenario,
    kind: BackendKind,
    sim: Simulation<'s>,
    metrics: Metrics,
    out_dir: Option<std::path::PathBuf>,
    files: Option<(TrajectoryWriter, MetricsWriter)>,
    require_no_contact: bool,
    failure: Option<Error>,
    done: bool,
    wall: std::time::Duration,
}

impl<'s> Run<'s> {
    /// Builds the backend and opens the output files (`scenario.json` is written now).
    pub fn start(
        scenario: &'s Scenario,
        kind: BackendKind,
        out_dir: Option<&Path>,
        require_no_contact: bool,
    ) -> Result<Self> {
        Self::start_threaded(scenario, kind, out_dir, require_no_contact, 1)
    }

    /// Like [`Run::start`], on `threads` threads (see [`run_threaded`]).
    pub fn start_threaded(
        scenario: &'s Scenario,
        kind: BackendKind,
        out_dir: Option<&Path>,
        require_no_contact: bool,
        threads: usize,
    ) -> Result<Self> {
        let files = match out_dir {
            Some(dir) => {
                atomic::prepare_dir(dir)?;
                let record = scenario.record();
                // Pretty for people; compact for large swarms, where it would run to megabytes.
                let mut json = if record.robots.len() <= 1000 {
                    serde_json::to_string_pretty(&record)
                } else {
                    serde_json::to_string(&record)
                }
                .expect("a scenario always serializes");
                json.push('\n');
                atomic::write(&dir.join("scenario.json"), json.as_bytes())?;
                Some((
                    TrajectoryWriter::create(&dir.join("trajectory.csv"))?,
                    MetricsWriter::create(&dir.join("metrics.csv"))?,
                ))
            }
            None => None,
        };
        let clock = std::time::Instant::now();
        let pool = backend::thread_pool(threads)?;
        let backend = backend::create_with_pool(kind, scenario, pool.clone())?;
        Ok(Run {
            scenario,
            kind,
            sim: Simulation::with_pool(scenario, backend, pool),
            metrics: Metrics::new(scenario.robots.len(), scenario.params.link.desired_distance),
            out_dir: out_dir.map(Path::to_path_buf),
            files,
            require_no_contact: require_no_contact || scenario.require_no_contact,
            failure: None,
            done: false,
            wall: clock.elapsed(),
        })
    }

    /// The simulation (its backend, sensing and membership).
    pub fn sim(&self) -> &Simulation<'s> {
        &self.sim
    }

    /// Observes, checks and records the current state, then advances one step.
    /// Returns `false` once the run is over (its end, or a failure).
    pub fn tick(&mut self) -> Result<bool> {
        if self.done {
            return Ok(false);
        }
        let clock = std::time::Instant::now();
        let (steps, stride) = (self.scenario.steps(), self.scenario.record_stride());
        let step = self.sim.steps_done();
        let t = self.sim.time();
        self.sim.observe();
        if let Err(e) = self.sim.check(self.require_no_contact) {
            self.failure = Some(e);
            self.done = true;
            return Ok(false);
        }
        let record = step.is_multiple_of(stride) || step == steps;
        let b = self.sim.backend();
        let target = if record {
            self.scenario.target.state(t).position
        } else {
            Vector2::zeros()
        };
        let sensing = self.sim.sensing();
        let members = self.sim.members();
        let instant = self.metrics.observe(
            t,
            b.positions(),
            sensing,
            members,
            target,
            &self.scenario.obstacles,
            record,
        );
        if let (Some(instant), Some((traj, met))) = (instant, self.files.as_mut()) {
            traj.record(t, b.positions(), b.velocities(), members)?;
            met.record(&instant)?;
        }
        if step == steps {
            self.done = true;
        } else if let Err(e) = self.sim.advance() {
            self.failure = Some(e);
            self.done = true;
        }
        self.wall += clock.elapsed();
        Ok(!self.done)
    }

    /// Writes the remaining files and the summary.
    pub fn finish(self) -> Result<Outcome> {
        let finite = |x: f64| x.is_finite().then_some(x);
        let (scenario, sim, metrics) = (self.scenario, &self.sim, &self.metrics);
        let last = metrics.last;
        let summary = Summary {
            scenario: scenario.name.clone(),
            scenario_file: scenario.source.as_ref().map(|p| p.display().to_string()),
            backend: self.kind.name().to_string(),
            steps: sim.steps_done(),
            dt: scenario.dt,
            substeps: scenario.substeps,
            robots: scenario.robots.len(),
            obstacles: scenario.obstacles.len(),
            seed: scenario.seed,
            simulated_seconds: sim.time(),
            wall_seconds: self.wall.as_secs_f64(),
            first_member_time: metrics.first_member_time.clone(),
            all_members_time: metrics.all_members_time,
            min_robot_distance: finite(metrics.min_robot_distance),
            min_obstacle_distance: finite(metrics.min_obstacle_distance),
            spacing_error: last.and_then(|l| l.spacing_error),
            tracking_error: last.map(|l| l.tracking_error),
            contacts: sim.backend().contacts().len(),
            status: self
                .failure
                .as_ref()
                .map(|e| e.to_string())
                .unwrap_or_else(|| "ok".to_string()),
            version: env!("CARGO_PKG_VERSION").to_string(),
        };
        if let (Some(dir), Some((traj, met))) = (self.out_dir, self.files) {
            traj.finish()?;
            met.finish()?;
            contacts::write_csv(&dir.join("contacts.csv"), sim.backend().contacts())?;
            summary.write(&dir.join("summary.json"))?;
        }
        Ok(Outcome {
            summary,
            failure: self.failure,
        })
    }
}

/// Runs `scenario` on `kind` to the end (or to its first failure), writing the
/// output files into `opts.out_dir`.
pub fn run(scenario: &Scenario, kind: BackendKind, opts: RunOptions) -> Result<Outcome> {
    run_threaded(scenario, kind, opts, 1)
}

/// [`run`] on `threads` threads within the run (0 or 1: none beside the
/// caller's): the sensing, the controller and the ideal integrator split over
/// the robots; the outputs are the same to the byte for any number.
pub fn run_threaded(scenario: &Scenario, kind: BackendKind, mut opts: RunOptions, threads: usize) -> Result<Outcome> {
    let mut run = Run::start_threaded(scenario, kind, opts.out_dir, opts.require_no_contact, threads)?;
    let steps = scenario.steps();
    while run.tick()? {
        let step = run.sim().steps_done();
        if let Some(p) = opts.progress.as_mut()
            && (step.is_multiple_of(64) || step == steps)
        {
            p(Progress {
                step,
                steps,
                t: run.sim().time(),
            });
        }
    }
    run.finish()
}
