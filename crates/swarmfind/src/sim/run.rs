//! A run: a [`Simulation`] with its metrics and observers, driven to its end.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::simulation::Simulation;
use super::stability_monitor::{Departure, StabilityMonitor};
use crate::backend::{self, Backend, BackendKind};
use crate::control::Controller;
use crate::control::membership::MembershipRule;
use crate::error::{Error, Result, StopReason};
use crate::record::{End, Metric, MetricObserver, Observer, View};
use crate::record::{Metrics, OutputFiles, Summary};
use crate::scenario::Scenario;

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

/// What a run produced: its summary, why it stopped, and the failure that ended
/// it early, if any.
#[derive(Debug)]
pub struct Outcome {
    /// The summary (also written to `summary.json`).
    pub summary: Summary,
    /// Why the run stopped (also `summary.stop_reason`).
    pub stop: StopReason,
    /// `Some` if the simulation failed (exit code 1); the outputs up to then are written.
    pub failure: Option<Error>,
    /// The first time the run left the stability bound (`summary.unstable_since`), if it did.
    pub unstable: Option<Departure>,
}

enum BackendChoice {
    Kind(BackendKind),
    Given(Box<dyn Backend>),
}

/// Builds a [`Run`] from its parts; every part has a default taken from the scenario.
///
/// ```no_run
/// # fn main() -> swarmfind::Result<()> {
/// use swarmfind::backend::BackendKind;
/// use swarmfind::scenario::Scenario;
/// use swarmfind::sim::Run;
/// let scenario = Scenario::from_file("scenarios/paper_fig8_9.toml".as_ref())?;
/// let outcome = Run::builder(&scenario)
///     .backend_kind(BackendKind::Ideal)
///     .out_dir("out/example")
///     .start()?
///     .run_to_end()?;
/// println!("all members at {:?} s", outcome.summary.all_members_time);
/// # Ok(())
/// # }
/// ```
pub struct RunBuilder<'a> {
    scenario: &'a Scenario,
    backend: BackendChoice,
    controller: Option<Box<dyn Controller>>,
    rule: Option<Box<dyn MembershipRule>>,
    observers: Vec<Box<dyn Observer + 'a>>,
    out_dir: Option<PathBuf>,
    require_no_contact: bool,
    threads: usize,
    progress: Option<Box<dyn FnMut(Progress) + 'a>>,
}

impl<'a> RunBuilder<'a> {
    /// Threads within the run (default 1: none beside the caller's): the
    /// controller and the ideal backend's sensing and integration split over the
    /// robots; the outputs are the same to the byte for any number.
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Runs on a built-in backend (default: rapier), built at [`RunBuilder::start`]
    /// to sense with the controller's ranges.
    pub fn backend_kind(mut self, kind: BackendKind) -> Self {
        self.backend = BackendChoice::Kind(kind);
        self
    }

    /// Runs on a backend of the caller's, at the state it is in. It should sense
    /// with the controller's [`ranges`](Controller::ranges).
    pub fn backend(mut self, backend: Box<dyn Backend>) -> Self {
        self.backend = BackendChoice::Given(backend);
        self
    }

    /// Runs this controller instead of the scenario's (`[controller]`).
    pub fn controller(mut self, controller: Box<dyn Controller>) -> Self {
        self.controller = Some(controller);
        self
    }

    /// Classifies membership with this rule instead of the scenario's (`[membership]`).
    pub fn membership(mut self, rule: Box<dyn MembershipRule>) -> Self {
        self.rule = Some(rule);
        self
    }

    /// Adds an observer (after the output files and those added before). Lend one
    /// with `Box::new(&mut mine)` to read it after the run.
    pub fn observer(mut self, observer: Box<dyn Observer + 'a>) -> Self {
        self.observers.push(observer);
        self
    }

    /// Writes the standard output files into `dir`.
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// Ends the run at the first contact (also set by the scenario's `require_no_contact`).
    pub fn require_no_contact(mut self, yes: bool) -> Self {
        self.require_no_contact = yes;
        self
    }

    /// Calls `progress` every 64 steps, and at the last, while [`RunBuilder::run`] runs.
    pub fn progress(mut self, progress: impl FnMut(Progress) + 'a) -> Self {
        self.progress = Some(Box::new(progress));
        self
    }

    /// Starts the run and runs it to its end, or to its first failure (then
    /// [`Outcome::failure`]): [`RunBuilder::start`], then [`Run::run_to_end`],
    /// reporting to [`RunBuilder::progress`].
    pub fn run(mut self) -> Result<Outcome> {
        let mut progress = self.progress.take();
        let steps = self.scenario.steps();
        let mut run = self.start()?;
        while run.tick()? {
            let step = run.sim().steps_done();
            if let Some(p) = progress.as_mut()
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

    /// Starts the observers (`scenario.json` is written now), then builds the backend.
    pub fn start(self) -> Result<Run<'a>> {
        let scenario = self.scenario;
        let mut observers: Vec<Box<dyn Observer + 'a>> = Vec::new();
        if let Some(dir) = &self.out_dir {
            observers.push(Box::new(OutputFiles::new(dir)));
            if !scenario.imperfect.events.is_empty() {
                observers.push(Box::new(crate::record::events::EventsFile::new(dir)));
            }
        }
        observers.extend(self.observers);
        for o in &mut observers {
            o.start(scenario)?;
        }
        let mut metric_observers = crate::record::metric_instances(scenario);
        for (_, m) in &mut metric_observers {
            m.start(scenario)?;
        }
        let clock = std::time::Instant::now();
        let controller = self.controller.unwrap_or_else(|| scenario.controller());
        let rule = self.rule.unwrap_or_else(|| scenario.membership_rule());
        let pool = crate::threads::run_pool(self.threads)?;
        let backend = match self.backend {
            BackendChoice::Kind(kind) => backend::create_with_pool(kind, scenario, controller.ranges(), pool.clone())?,
            BackendChoice::Given(mut b) => {
                backend::add_absent_robots(b.as_mut(), scenario)?;
                b
            }
        };
        let metrics = Metrics::new(scenario.total_robots(), controller.desired_distance());
        let monitor = controller
            .has_paper_stability_bound()
            .then(|| StabilityMonitor::for_scenario(scenario));
        Ok(Run {
            scenario,
            sim: {
                let mut sim = Simulation::with_parts(scenario, backend, controller, rule);
                sim.set_threads(pool);
                sim
            },
            metrics,
            monitor,
            observers,
            metric_observers,
            require_no_contact: self.require_no_contact || scenario.require_no_contact,
            stop: None,
            failure: None,
            wall: clock.elapsed(),
        })
    }
}

/// A run in progress: a [`Simulation`] with its metrics and observers.
/// [`RunBuilder::run`] drives one to the end; `compare` drives two, step for step.
pub struct Run<'a> {
    scenario: &'a Scenario,
    sim: Simulation<'a>,
    metrics: Metrics,
    monitor: Option<StabilityMonitor>,
    observers: Vec<Box<dyn Observer + 'a>>,
    /// The metrics, by name: the built-in ones of the states, then those a
    /// binary registered (they see each state after the observers).
    metric_observers: Vec<(&'static str, Box<dyn MetricObserver>)>,
    require_no_contact: bool,
    stop: Option<StopReason>,
    failure: Option<Error>,
    wall: Duration,
}

impl<'a> Run<'a> {
    /// A builder with the scenario's defaults: rapier, the scenario's controller
    /// and membership rule, no output files, no observers.
    pub fn builder(scenario: &'a Scenario) -> RunBuilder<'a> {
        RunBuilder {
            scenario,
            backend: BackendChoice::Kind(BackendKind::Rapier),
            controller: None,
            rule: None,
            observers: Vec::new(),
            out_dir: None,
            require_no_contact: false,
            threads: 1,
            progress: None,
        }
    }

    /// The simulation (its backend, controller, sensing and membership).
    pub fn sim(&self) -> &Simulation<'a> {
        &self.sim
    }

    /// The metrics so far.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// Takes in the current state and advances one step, stage by stage:
    /// sense, classify, (check), observe, control, guard, step. Returns `false`
    /// once the run is over (its end, or a failure).
    pub fn tick(&mut self) -> Result<bool> {
        if self.stop.is_some() {
            return Ok(false);
        }
        let clock = std::time::Instant::now();
        let last = self.sim.steps_done() == self.scenario.steps();
        self.sim.observe();
        if let Err(e) = self.sim.check(self.require_no_contact) {
            self.fail(e);
            return Ok(false);
        }
        self.observe(last)?;
        if last {
            self.stop = Some(StopReason::Completed);
        } else if let Err(e) = self.sim.advance() {
            if let Error::Input(_) = e {
                // An event the run found bad (an added robot overlapping another):
                // a scenario error, like those of `check`. The run is over, and none
                // of its streamed outputs is finished (they are atomic).
                self.stop = Some(StopReason::Completed);
                return Err(e);
            }
            self.fail(e);
        }
        self.wall += clock.elapsed();
        Ok(self.stop.is_none())
    }

    /// Ticks until the run is over, then [`Run::finish`]es it.
    pub fn run_to_end(mut self) -> Result<Outcome> {
        while self.tick()? {}
        self.finish()
    }

    fn fail(&mut self, e: Error) {
        self.stop = Some(match &e {
            Error::Simulation { stop, .. } => *stop,
            _ => StopReason::NonFiniteState,
        });
        self.failure = Some(e);
    }

    /// Stage 3: the metrics, then every observer, see the sensed and classified state.
    fn observe(&mut self, last: bool) -> Result<()> {
        let step = self.sim.steps_done();
        let record = last || step.is_multiple_of(self.scenario.record_stride());
        let (sim, b) = (&self.sim, self.sim.backend());
        if let Some(present) = sim.present() {
            self.metrics.set_present(present);
        }
        if let Some(monitor) = self.monitor.as_mut() {
            monitor.observe(sim.time(), b.positions(), sim.sensing());
        }
        let instant = self.metrics.observe(
            sim.time(),
            b.positions(),
            sim.sensing(),
            sim.members(),
            sim.target().position,
            &self.scenario.obstacles,
            record,
        );
        let view = View {
            scenario: self.scenario,
            step,
            t: sim.time(),
            positions: b.positions(),
            velocities: b.velocities(),
            sensing: sim.sensing(),
            members: sim.members(),
            target: sim.target(),
            metrics: &self.metrics,
            instant: instant.as_ref(),
            contacts: b.contacts(),
            present: sim.present(),
            headings: b.headings(),
            turn_rates: b.turn_rates(),
        };
        for o in &mut self.observers {
            o.step(&view)?;
        }
        for (_, m) in &mut self.metric_observers {
            m.step(&view)?;
        }
        Ok(())
    }

    /// Builds the summary and finishes every observer (the output files write
    /// `contacts.csv` and `summary.json` now).
    pub fn finish(mut self) -> Result<Outcome> {
        let (scenario, sim, metrics) = (self.scenario, &self.sim, &self.metrics);
        let stop = self.stop.unwrap_or(StopReason::Completed);
        let mut values: BTreeMap<String, Option<f64>> = self
            .metric_observers
            .iter()
            .map(|(name, m)| (name.to_string(), m.value().filter(|x| x.is_finite())))
            .collect();
        // The built-in metrics are fields of their own; the rest are `metrics`.
        let mut value = |m: Metric| values.remove(m.name()).flatten();
        let summary = Summary {
            scenario: scenario.name.clone(),
            scenario_file: scenario.source.as_ref().map(|p| p.display().to_string()),
            backend: sim.backend().name().to_string(),
            steps: sim.steps_done(),
            dt: scenario.dt,
            substeps: scenario.substeps,
            robots: scenario.total_robots(),
            obstacles: scenario.obstacles.len(),
            seed: scenario.seed,
            simulated_seconds: sim.time(),
            wall_seconds: self.wall.as_secs_f64(),
            first_member_time: metrics.first_member_time.clone(),
            all_members_time: value(Metric::AllMembersTime),
            min_robot_distance: value(Metric::MinRobotDistance),
            min_obstacle_distance: value(Metric::MinObstacleDistance),
            spacing_error: value(Metric::SpacingError),
            tracking_error: value(Metric::TrackingError),
            contacts: sim.backend().contacts().len(),
            unstable_since: self.monitor.as_ref().and_then(|m| m.departure()).map(|d| d.t),
            status: self
                .failure
                .as_ref()
                .map(|e| e.to_string())
                .unwrap_or_else(|| "ok".to_string()),
            version: env!("CARGO_PKG_VERSION").to_string(),
            controller: sim.controller().name().to_string(),
            stop_reason: stop,
            metrics: values,
        };
        let end = End {
            scenario,
            summary: &summary,
            metrics,
            contacts: sim.backend().contacts(),
        };
        for o in &mut self.observers {
            o.finish(&end)?;
        }
        for (_, m) in &mut self.metric_observers {
            m.finish(&end)?;
        }
        Ok(Outcome {
            summary,
            stop,
            failure: self.failure,
            unstable: self.monitor.as_ref().and_then(|m| m.departure()).copied(),
        })
    }
}
