//! A run: a [`Simulation`] with its metrics and observers, driven to its end.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use super::checkpoint::{Checkpoint, CheckpointInfo, RunState};
use super::simulation::Simulation;
use super::stability_monitor::{Departure, StabilityMonitor};
use crate::backend::{self, Backend, BackendKind};
use crate::control::Controller;
use crate::control::membership::MembershipRule;
use crate::error::{Error, Result, StopReason};
use crate::record::events::EventsFile;
use crate::record::{End, Metric, MetricObserver, Observer, Totals, View};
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
    /// The checkpoint the run wrote when it was interrupted (`stop` is
    /// [`StopReason::Interrupted`]), from which it resumes; `None` if it was not
    /// interrupted, or cannot be checkpointed ([`RunBuilder::checkpoint_every`]).
    pub checkpoint: Option<PathBuf>,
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
    checkpoint_every: Option<f64>,
    checkpoint_file: Option<PathBuf>,
    resume: Option<Checkpoint>,
    interrupt: Option<&'a AtomicBool>,
}

impl<'a> RunBuilder<'a> {
    /// Stops the run between two steps once `flag` is set, as if its duration
    /// were over there ([`StopReason::Interrupted`]; the command line sets it on
    /// SIGTERM and SIGINT): the step under way is finished, a checkpoint is
    /// written where [`RunBuilder::checkpoint_every`] would write one (if the
    /// run can be checkpointed: [`Outcome::checkpoint`]), and the outputs so far
    /// are finished as at any other end. Polled once per step.
    pub fn interrupt(mut self, flag: &'a AtomicBool) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// Writes the run's checkpoints to `path` (default: `OUT/checkpoint`, with
    /// [`RunBuilder::out_dir`]): so a run without an output directory can be
    /// checkpointed too, its state alone (a sweep's runs are).
    pub fn checkpoint_file(mut self, path: impl AsRef<Path>) -> Self {
        self.checkpoint_file = Some(path.as_ref().to_path_buf());
        self
    }

    /// Writes a checkpoint of the run ([`Run::save`]) to `OUT/checkpoint` every
    /// `seconds` of simulated time (rounded to whole steps, at least one), as the
    /// run goes on (in [`Run::tick`]). Needs an output directory
    /// ([`RunBuilder::out_dir`]) recorded as CSV, and no observers or registered
    /// metrics beside the output files (they cannot be saved).
    pub fn checkpoint_every(mut self, seconds: f64) -> Self {
        self.checkpoint_every = Some(seconds);
        self
    }

    /// Starts the run from `checkpoint` rather than from t = 0: the scenario
    /// must be the one it was saved from (its duration may differ), and the
    /// backend the one it ran on; the output directory's files are taken up
    /// where the checkpoint left them, so that the run's every output file ends
    /// up as that of the run that was never stopped (wall-clock time aside).
    /// Any number of threads.
    pub fn resume_from(mut self, checkpoint: Checkpoint) -> Self {
        self.resume = Some(checkpoint);
        self
    }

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

    /// Starts the observers (`scenario.json` is written now), then builds the
    /// backend; from a checkpoint ([`RunBuilder::resume_from`]), puts the saved
    /// state back into them.
    pub fn start(self) -> Result<Run<'a>> {
        let scenario = self.scenario;
        let checkpoint_path = self
            .checkpoint_file
            .clone()
            .or_else(|| self.out_dir.as_ref().map(|d| d.join("checkpoint")));
        let every = match self.checkpoint_every {
            None => None,
            Some(seconds) => Some(checkpoint_plan(
                scenario,
                seconds,
                self.out_dir.as_deref(),
                checkpoint_path.clone(),
            )?),
        };
        let resume = self.resume;
        if let Some(c) = &resume {
            if c.is_simulation() {
                return Err(c.error(
                    "saved from a bare simulation (Checkpoint::of_simulation, Python's Simulation.save), \
                     not a run: load it with swarmfind.Simulation.load",
                ));
            }
            c.check_scenario(scenario)?;
            if let BackendChoice::Kind(kind) = &self.backend
                && kind.name() != c.info.backend
            {
                return Err(c.error(format!(
                    "saved from a run on {}, and this run is on {}",
                    c.info.backend,
                    kind.name()
                )));
            }
        }
        let mut files = self.out_dir.as_deref().map(OutputFiles::new);
        let mut events = match &self.out_dir {
            Some(dir) if !scenario.imperfect.events.is_empty() => Some(EventsFile::new(dir)),
            _ => None,
        };
        match &resume {
            None => {
                if let Some(f) = files.as_mut() {
                    f.start(scenario)?;
                }
                if let Some(e) = events.as_mut() {
                    e.start(scenario)?;
                }
            }
            // Checked now, taken up once the state is back in place, so that a
            // checkpoint that does not fit leaves the directory as it was.
            Some(c) => check_outputs(c, files.as_ref(), events.is_some())?,
        }
        let mut observers = self.observers;
        for o in &mut observers {
            o.start(scenario)?;
        }
        let mut metric_observers = crate::record::metric_instances(scenario);
        for (_, m) in &mut metric_observers {
            m.start(scenario)?;
        }
        let saveable = observers.is_empty() && crate::record::registered_metrics().is_empty();
        if let (Some(plan), false) = (&every, saveable) {
            return Err(Error::checkpoint(
                &plan.path,
                "a run with observers or registered metrics of its own cannot be checkpointed (their state cannot be saved)",
            ));
        }
        // Where an interrupted run saves itself: nowhere if it could not
        // be resumed (its observers, or its output format, cannot be taken up).
        let resumable = saveable
            && self
                .out_dir
                .as_deref()
                .is_none_or(|d| OutputFiles::check_resumable(d, &scenario.record_format).is_ok());
        let interrupt = self.interrupt.map(|flag| (flag, checkpoint_path.filter(|_| resumable)));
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
        let mut metrics = Metrics::new(scenario.total_robots(), controller.desired_distance());
        let mut monitor = controller
            .has_paper_stability_bound()
            .then(|| StabilityMonitor::for_scenario(scenario));
        let mut sim = Simulation::with_parts(scenario, backend, controller, rule);
        sim.set_threads(pool);
        let mut wall = Duration::ZERO;
        if let Some(c) = resume {
            let state = c.state;
            let bad = |m: String| Error::checkpoint(c.path.as_deref().unwrap_or(Path::new("(checkpoint)")), m);
            if sim.backend().name() != c.info.backend {
                return Err(bad(format!(
                    "saved from a run on {}, and this run is on {}",
                    c.info.backend,
                    sim.backend().name()
                )));
            }
            sim.restore(state.sim)
                .map_err(|m| bad(format!("does not fit this run: {m}")))?;
            if state.monitor.is_some() != monitor.is_some() {
                return Err(bad("its stability monitor does not fit this run's controller".into()));
            }
            if let (Some(m), Some(saved)) = (monitor.as_mut(), state.monitor) {
                m.restore(saved);
            }
            if state.metrics.first_member_time.len() != scenario.total_robots() {
                return Err(bad("its metrics are of another number of robots".into()));
            }
            metrics = state.metrics;
            wall = Duration::from_secs_f64(state.wall_seconds.max(0.0));
            if let (Some(f), Some(mark)) = (files.as_mut(), &state.outputs) {
                f.resume(scenario, mark)?;
            }
            if let (Some(e), Some(reached)) = (events.as_mut(), state.events_reached) {
                e.resume(scenario, reached)?;
            }
        }
        Ok(Run {
            scenario,
            sim,
            metrics,
            monitor,
            files,
            events,
            observers,
            metric_observers,
            require_no_contact: self.require_no_contact || scenario.require_no_contact,
            stop: None,
            failure: None,
            wall: wall + clock.elapsed(),
            checkpoint: every,
            interrupt,
            saved_on_interrupt: None,
        })
    }
}

/// When and where a run writes its checkpoints.
struct CheckpointPlan {
    /// Every this many steps.
    steps: u64,
    /// The interval as asked, simulated s.
    seconds: f64,
    /// `OUT/checkpoint`.
    path: PathBuf,
}

fn checkpoint_plan(
    scenario: &Scenario,
    seconds: f64,
    out: Option<&Path>,
    path: Option<PathBuf>,
) -> Result<CheckpointPlan> {
    let Some(path) = path else {
        return Err(Error::checkpoint(
            "checkpoint",
            "checkpoints go into the run's output directory or a checkpoint file, and this run has neither",
        ));
    };
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(Error::checkpoint(
            &path,
            format!("the interval must be a positive number of seconds, got {seconds}"),
        ));
    }
    if let Some(dir) = out {
        OutputFiles::check_resumable(dir, &scenario.record_format)?;
    }
    let steps = (seconds / scenario.dt).round().max(1.0);
    Ok(CheckpointPlan {
        steps: if steps >= u64::MAX as f64 {
            u64::MAX
        } else {
            steps as u64
        },
        seconds,
        path,
    })
}

/// Checks that the checkpoint `c` can take up the output files of this run:
/// it has their positions (and `events.csv`'s), and the directory holds the
/// run it was saved from (its `scenario.json`).
fn check_outputs(c: &Checkpoint, files: Option<&OutputFiles>, events: bool) -> Result<()> {
    let Some(files) = files else {
        return Ok(());
    };
    if c.state.outputs.is_none() {
        return Err(c.error("saved from a run without output files, and this run has some"));
    }
    if events && c.state.events_reached.is_none() {
        return Err(c.error("saved from a run without events.csv"));
    }
    let json = files.dir().join("scenario.json");
    let text = std::fs::read_to_string(&json).map_err(|e| Error::read(&json, e))?;
    if super::checkpoint::scenario_json_hash(&text) != Some(c.info.scenario_hash) {
        return Err(c.error(format!(
            "saved from another scenario than the run in {} (its scenario.json)",
            files.dir().display()
        )));
    }
    Ok(())
}

/// A run in progress: a [`Simulation`] with its metrics and observers.
/// [`RunBuilder::run`] drives one to the end; `compare` drives two, step for step.
pub struct Run<'a> {
    scenario: &'a Scenario,
    sim: Simulation<'a>,
    metrics: Metrics,
    monitor: Option<StabilityMonitor>,
    /// The output files (`--out`), then `events.csv`, then the caller's observers:
    /// each sees every state in that order.
    files: Option<OutputFiles>,
    events: Option<EventsFile>,
    observers: Vec<Box<dyn Observer + 'a>>,
    /// The metrics, by name: the built-in ones of the states, then those a
    /// binary registered (they see each state after the observers).
    metric_observers: Vec<(&'static str, Box<dyn MetricObserver>)>,
    require_no_contact: bool,
    stop: Option<StopReason>,
    failure: Option<Error>,
    wall: Duration,
    checkpoint: Option<CheckpointPlan>,
    /// The flag that interrupts the run, and where it then saves itself.
    interrupt: Option<(&'a AtomicBool, Option<PathBuf>)>,
    saved_on_interrupt: Option<PathBuf>,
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
            checkpoint_every: None,
            checkpoint_file: None,
            resume: None,
            interrupt: None,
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
        let mut saved = false;
        if self.stop.is_none()
            && let Some(plan) = &self.checkpoint
            && self.sim.steps_done().is_multiple_of(plan.steps)
        {
            let path = plan.path.clone();
            self.save(&path)?;
            saved = true;
        }
        if self.stop.is_none()
            && let Some((flag, path)) = &self.interrupt
            && flag.load(Ordering::Relaxed)
        {
            if let Some(path) = path.clone() {
                if !saved {
                    self.save(&path)?;
                }
                self.saved_on_interrupt = Some(path);
            }
            self.stop = Some(StopReason::Interrupted);
        }
        Ok(self.stop.is_none())
    }

    /// The run's whole state now, between two steps (after a [`Run::tick`] that
    /// returned `true`): the backend's, the simulation's, the metrics', the
    /// stability monitor's and where the output files stand (flushed and
    /// synced). Refused for a run that is over, and for one with observers or
    /// registered metrics of the caller's, whose state cannot be saved.
    pub fn checkpoint(&mut self) -> Result<Checkpoint> {
        let here = || {
            self.files
                .as_ref()
                .map(|f| f.dir().join("checkpoint"))
                .unwrap_or_else(|| PathBuf::from("checkpoint"))
        };
        if self.stop.is_some() {
            return Err(Error::checkpoint(
                here(),
                "the run is over: there is no state to resume",
            ));
        }
        if !self.observers.is_empty() || !crate::record::registered_metrics().is_empty() {
            return Err(Error::checkpoint(
                here(),
                "a run with observers or registered metrics of its own cannot be checkpointed (their state cannot be saved)",
            ));
        }
        let outputs = match self.files.as_mut() {
            Some(f) => Some(f.mark()?),
            None => None,
        };
        let info = CheckpointInfo::of(
            &self.sim,
            self.require_no_contact,
            self.checkpoint.as_ref().map(|p| p.seconds),
        );
        let state = RunState {
            sim: self.sim.save()?,
            metrics: self.metrics.clone(),
            monitor: self.monitor.as_ref().map(|m| m.saved()),
            outputs,
            events_reached: self.events.as_ref().map(|e| e.reached()),
            wall_seconds: self.wall.as_secs_f64(),
        };
        Ok(Checkpoint::new(info, state))
    }

    /// Writes [`Run::checkpoint`] to `path`, atomically.
    pub fn save(&mut self, path: &Path) -> Result<()> {
        self.checkpoint()?.write(path)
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
        if let Some(f) = self.files.as_mut() {
            f.step(&view)?;
        }
        if let Some(e) = self.events.as_mut() {
            e.step(&view)?;
        }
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
        let totals = Totals {
            contacts: sim.backend().contacts(),
            unstable_since: self.monitor.as_ref().and_then(|m| m.departure()).map(|d| d.t),
            wall_seconds: self.wall.as_secs_f64(),
        };
        let mut values: BTreeMap<String, Option<f64>> = self
            .metric_observers
            .iter_mut()
            .map(|(name, m)| {
                m.totals(&totals);
                (name.to_string(), m.value().filter(|x| x.is_finite()))
            })
            .collect();
        // The built-in metrics are fields of their own; the rest are `metrics`.
        // (Every run has every built-in one: a registry starts with them.)
        let mut value = |m: Metric| values.remove(m.name()).flatten();
        let wall_seconds = value(Metric::WallSeconds).unwrap_or_default();
        // A count of contacts, exact as an f64 below 2^53.
        let contacts = value(Metric::Contacts).map_or(0, |c| c as usize);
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
            wall_seconds,
            first_member_time: metrics.first_member_time.clone(),
            all_members_time: value(Metric::AllMembersTime),
            min_robot_distance: value(Metric::MinRobotDistance),
            min_obstacle_distance: value(Metric::MinObstacleDistance),
            spacing_error: value(Metric::SpacingError),
            tracking_error: value(Metric::TrackingError),
            contacts,
            unstable_since: value(Metric::UnstableSince),
            status: match (&self.failure, stop) {
                (Some(e), _) => e.to_string(),
                (None, StopReason::Interrupted) => "interrupted".to_string(),
                (None, _) => "ok".to_string(),
            },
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
        if let Some(f) = self.files.as_mut() {
            f.finish(&end)?;
        }
        if let Some(e) = self.events.as_mut() {
            e.finish(&end)?;
        }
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
            checkpoint: self.saved_on_interrupt,
        })
    }
}
