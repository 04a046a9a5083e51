//! `swarmfind compare`: the same scenario on both backends, step for step, and
//! how far their trajectories drift apart. With two threads the two runs go at
//! once, the rapier run handing each state it takes in to the ideal run's
//! comparison through a bounded channel.

use std::path::Path;

use serde::{Deserialize, Serialize};

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use nalgebra::Vector2;

use crate::backend::BackendKind;
use crate::error::Result;
use crate::record::atomic;
use crate::record::{Observer, View};
use crate::scenario::Scenario;
use crate::sim::{Outcome, Progress, Run};

/// One robot's deviation between the backends, over every step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotDeviation {
    /// Robot index.
    pub robot: usize,
    /// Largest position deviation, m.
    pub max: f64,
    /// Root mean square of the position deviation, m.
    pub rms: f64,
}

/// One backend's side of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BackendSide {
    /// `"rapier"` or `"ideal"`.
    pub backend: String,
    /// Contacts recorded.
    pub contacts: usize,
    /// Wall time of its steps, s.
    pub wall_seconds: f64,
    /// `"ok"` or the failure.
    pub status: String,
}

/// The contents of `compare.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompareReport {
    /// The scenario's name.
    pub scenario: String,
    /// Steps compared (both backends alive).
    pub steps_compared: u64,
    /// Simulated time compared, s.
    pub seconds_compared: f64,
    /// Per robot.
    pub robots: Vec<RobotDeviation>,
    /// Largest deviation of any robot, m.
    pub max_deviation: f64,
    /// First time any robot deviates by more than 0.01 m, s.
    pub first_exceeds_1cm: Option<f64>,
    /// First time any robot deviates by more than 1 m, s.
    pub first_exceeds_1m: Option<f64>,
    /// The rapier run.
    pub rapier: BackendSide,
    /// The ideal run.
    pub ideal: BackendSide,
}

fn side(o: &Outcome) -> BackendSide {
    BackendSide {
        backend: o.summary.backend.clone(),
        contacts: o.summary.contacts,
        wall_seconds: o.summary.wall_seconds,
        status: o.summary.status.clone(),
    }
}

/// The states the rapier run took in, as the ideal run's [`Deviation`] reads them.
enum Feed {
    /// Lockstep on one thread: the last state the rapier run took in.
    Lockstep(Rc<RefCell<Shared>>),
    /// The runs on two threads: every state the rapier run takes in, in step
    /// order and in batches, with a channel that hands the batches back for reuse.
    Channel {
        batches: Receiver<Batch>,
        spent: SyncSender<Batch>,
        /// The batch being read.
        current: Option<Batch>,
    },
}

/// The last state one run took in.
#[derive(Default)]
struct Shared {
    /// Step index of `positions` (`None`: nothing yet).
    step: Option<u64>,
    positions: Vec<Vector2<f64>>,
}

/// Consecutive states of the rapier run, from step `first` on: one handoff
/// between the threads for many steps, as a hand-off costs more than a small
/// swarm's step.
#[derive(Default)]
struct Batch {
    first: u64,
    /// Where each state's positions end in `positions`.
    ends: Vec<usize>,
    positions: Vec<Vector2<f64>>,
}

impl Batch {
    fn clear(&mut self) {
        self.ends.clear();
        self.positions.clear();
    }

    /// The positions at `step`, if this batch holds it.
    fn at(&self, step: u64) -> Option<&[Vector2<f64>]> {
        let k = usize::try_from(step.checked_sub(self.first)?).ok()?;
        let end = *self.ends.get(k)?;
        let start = if k == 0 { 0 } else { self.ends[k - 1] };
        Some(&self.positions[start..end])
    }

    fn next_step(&self) -> u64 {
        self.first + self.ends.len() as u64
    }
}

/// How many positions a batch holds before it is sent: a few steps of a large
/// swarm, many of a small one.
const BATCH_POSITIONS: usize = 16_384;
/// The most steps in a batch.
const BATCH_STEPS: usize = 256;
/// How many batches the rapier run may be ahead of the ideal run's comparison.
const BATCHES_AHEAD: usize = 4;

impl Feed {
    /// Calls `f` with the rapier run's positions at `step` if it took that step in.
    fn at(&mut self, step: u64, f: impl FnOnce(&[Vector2<f64>])) {
        match self {
            Feed::Lockstep(shared) => {
                let other = shared.borrow();
                if other.step == Some(step) {
                    f(&other.positions);
                }
            }
            Feed::Channel {
                batches,
                spent,
                current,
            } => loop {
                // The rapier run sends every step in order: a batch that ends
                // before `step` is done with; one that starts after it is kept.
                if let Some(b) = current.as_ref() {
                    if let Some(p) = b.at(step) {
                        f(p);
                        return;
                    }
                    if step < b.first {
                        return;
                    }
                }
                if let Some(done) = current.take() {
                    let _ = spent.try_send(done);
                }
                match batches.recv() {
                    Ok(b) => *current = Some(b),
                    // The rapier run is over: it takes in no more steps.
                    Err(_) => return,
                }
            },
        }
    }
}

/// Observer of the rapier run: hands each state it takes in to [`Deviation`].
enum Mirror {
    Lockstep(Rc<RefCell<Shared>>),
    Channel {
        batches: SyncSender<Batch>,
        spent: Receiver<Batch>,
        filling: Batch,
        /// Set when the ideal run has stopped reading.
        closed: bool,
    },
}

impl Mirror {
    /// Sends the batch being filled, if it holds anything.
    fn flush(&mut self) {
        if let Mirror::Channel {
            batches,
            spent,
            filling,
            closed,
        } = self
            && !*closed
            && !filling.ends.is_empty()
        {
            let mut next = spent.try_recv().unwrap_or_default();
            next.clear();
            next.first = filling.next_step();
            let full = std::mem::replace(filling, next);
            *closed = batches.send(full).is_err();
        }
    }
}

impl Observer for Mirror {
    fn step(&mut self, v: &View) -> Result<()> {
        match self {
            Mirror::Lockstep(shared) => {
                let mut s = shared.borrow_mut();
                s.step = Some(v.step);
                s.positions.clear();
                s.positions.extend_from_slice(v.positions);
            }
            Mirror::Channel { filling, closed, .. } => {
                if *closed {
                    return Ok(());
                }
                if filling.ends.is_empty() {
                    filling.first = v.step;
                } else if v.step != filling.next_step() {
                    self.flush();
                    return self.step(v);
                }
                filling.positions.extend_from_slice(v.positions);
                filling.ends.push(filling.positions.len());
                if filling.positions.len() >= BATCH_POSITIONS || filling.ends.len() >= BATCH_STEPS {
                    self.flush();
                }
            }
        }
        Ok(())
    }
}

impl Drop for Mirror {
    /// The last states, however the run ended.
    fn drop(&mut self) {
        self.flush();
    }
}

/// How far the runs drifted apart, per robot, over the steps compared.
struct Drift {
    max: Vec<f64>,
    sum_sq: Vec<f64>,
    first_cm: Option<f64>,
    first_m: Option<f64>,
    compared: u64,
}

impl Drift {
    fn new(n: usize) -> Self {
        Drift {
            max: vec![0.0; n],
            sum_sq: vec![0.0; n],
            first_cm: None,
            first_m: None,
            compared: 0,
        }
    }

    /// The rapier run's positions `a` against the ideal run's `b` at time `t`.
    fn add(&mut self, a: &[Vector2<f64>], b: &[Vector2<f64>], t: f64) {
        self.compared += 1;
        for (i, (a, b)) in a.iter().zip(b).enumerate() {
            let d = (a - b).norm();
            self.max[i] = self.max[i].max(d);
            self.sum_sq[i] += d * d;
            if d > 0.01 && self.first_cm.is_none() {
                self.first_cm = Some(t);
            }
            if d > 1.0 && self.first_m.is_none() {
                self.first_m = Some(t);
            }
        }
    }
}

/// Observer of the ideal run: each robot's deviation from the rapier run's state
/// of the same step, over every step after the initial one that both took in.
struct Deviation {
    other: Feed,
    drift: Drift,
}

impl Observer for Deviation {
    fn step(&mut self, v: &View) -> Result<()> {
        // The initial states are the same; a step the other run did not take in is skipped.
        if v.step == 0 {
            return Ok(());
        }
        let drift = &mut self.drift;
        self.other.at(v.step, |other| drift.add(other, v.positions, v.t));
        Ok(())
    }
}

/// Runs `scenario` on rapier and ideal side by side into `out/rapier` and
/// `out/ideal` and writes `out/compare.json`.
pub fn compare(
    scenario: &Scenario,
    out: &Path,
    require_no_contact: bool,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<(CompareReport, Outcome, Outcome)> {
    compare_threaded(scenario, out, require_no_contact, progress, 1)
}

/// [`compare`] with `threads` threads. With 2 or more, the two runs go on two
/// threads at once (the rapier run gets the larger half of the threads, the
/// ideal run the rest), so the comparison takes about as long as its slower
/// run; with 1 they go in lockstep on the calling thread. Every output is the
/// same, to the bit, for any number of threads.
pub fn compare_threaded(
    scenario: &Scenario,
    out: &Path,
    require_no_contact: bool,
    progress: Option<&mut dyn FnMut(Progress)>,
    threads: usize,
) -> Result<(CompareReport, Outcome, Outcome)> {
    atomic::prepare_dir(out)?;
    let n = scenario.total_robots();
    let (drift, oa, ob) = if threads >= 2 {
        concurrent(scenario, out, require_no_contact, progress, threads)?
    } else {
        lockstep(scenario, out, require_no_contact, progress)?
    };
    let Drift {
        max,
        sum_sq,
        first_cm,
        first_m,
        compared,
    } = drift;
    let robots: Vec<RobotDeviation> = (0..n)
        .map(|i| RobotDeviation {
            robot: i,
            max: max[i],
            rms: (sum_sq[i] / compared.max(1) as f64).sqrt(),
        })
        .collect();
    let report = CompareReport {
        scenario: scenario.name.clone(),
        steps_compared: compared,
        seconds_compared: crate::sim::time_at(compared, scenario.dt),
        max_deviation: max.iter().copied().fold(0.0, f64::max),
        robots,
        first_exceeds_1cm: first_cm,
        first_exceeds_1m: first_m,
        rapier: side(&oa),
        ideal: side(&ob),
    };
    crate::record::json::write(&out.join("compare.json"), &report)?;
    Ok((report, oa, ob))
}

/// One side of the comparison, started.
fn start<'a>(
    scenario: &'a Scenario,
    out: &Path,
    kind: BackendKind,
    require_no_contact: bool,
    threads: usize,
    observer: Box<dyn Observer + 'a>,
) -> Result<Run<'a>> {
    Run::builder(scenario)
        .backend_kind(kind)
        .threads(threads)
        .out_dir(out.join(kind.name()))
        .require_no_contact(require_no_contact)
        .observer(observer)
        .start()
}

/// Calls `progress` every 64 steps of the rapier run, and at its last.
fn report_progress(progress: &mut Option<&mut dyn FnMut(Progress)>, step: u64, steps: u64, t: f64) {
    if let Some(p) = progress.as_mut()
        && (step.is_multiple_of(64) || step == steps)
    {
        p(Progress { step, steps, t });
    }
}

/// Both runs on the calling thread: the rapier run takes in step k, then the
/// ideal run compares its own step k with it.
fn lockstep(
    scenario: &Scenario,
    out: &Path,
    require_no_contact: bool,
    mut progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<(Drift, Outcome, Outcome)> {
    let shared = Rc::new(RefCell::new(Shared::default()));
    let mut deviation = Deviation {
        other: Feed::Lockstep(shared.clone()),
        drift: Drift::new(scenario.total_robots()),
    };
    let mirror = Box::new(Mirror::Lockstep(shared));
    let mut a = start(scenario, out, BackendKind::Rapier, require_no_contact, 1, mirror)?;
    let mut b = start(
        scenario,
        out,
        BackendKind::Ideal,
        require_no_contact,
        1,
        Box::new(&mut deviation),
    )?;
    let steps = scenario.steps();
    let mut step = 0u64;
    loop {
        let (alive_a, alive_b) = (a.tick()?, b.tick()?);
        if !(alive_a && alive_b) {
            break;
        }
        step += 1;
        report_progress(&mut progress, step, steps, a.sim().time());
    }
    // One of them has stopped: the other runs on alone.
    let (oa, ob) = (a.run_to_end()?, b.run_to_end()?);
    Ok((deviation.drift, oa, ob))
}

/// The rapier run on the calling thread, the ideal run on another, at once.
/// Each stops early when the other fails with an error (a bad event, an output
/// that cannot be written); the rapier run's error comes first, as in lockstep.
fn concurrent(
    scenario: &Scenario,
    out: &Path,
    require_no_contact: bool,
    mut progress: Option<&mut dyn FnMut(Progress)>,
    threads: usize,
) -> Result<(Drift, Outcome, Outcome)> {
    let (to_ideal, batches) = sync_channel(BATCHES_AHEAD);
    let (spent_tx, spent_rx) = sync_channel(BATCHES_AHEAD + 2);
    let abort = AtomicBool::new(false);
    let (threads_a, threads_b) = (threads - threads / 2, threads / 2);
    // Each side: its outcome, or none if it stopped because the other side
    // failed with an error (then dropped unfinished, as in lockstep).
    std::thread::scope(|scope| {
        let ideal = scope.spawn(|| {
            let feed = Feed::Channel {
                batches,
                spent: spent_tx,
                current: None,
            };
            let mut deviation = Deviation {
                other: feed,
                drift: Drift::new(scenario.total_robots()),
            };
            let result = (|| {
                let mut b = start(
                    scenario,
                    out,
                    BackendKind::Ideal,
                    require_no_contact,
                    threads_b,
                    Box::new(&mut deviation),
                )?;
                while b.tick()? {
                    if abort.load(Ordering::Relaxed) {
                        return Ok(None);
                    }
                }
                b.finish().map(Some)
            })();
            if result.is_err() {
                abort.store(true, Ordering::Relaxed);
            }
            // Closing the channel (the feed goes) lets a waiting rapier run go on.
            result.map(|ob| ob.map(|ob| (deviation.drift, ob)))
        });
        let result = (|| {
            let mirror = Box::new(Mirror::Channel {
                batches: to_ideal,
                spent: spent_rx,
                filling: Batch::default(),
                closed: false,
            });
            let mut a = start(
                scenario,
                out,
                BackendKind::Rapier,
                require_no_contact,
                threads_a,
                mirror,
            )?;
            let steps = scenario.steps();
            let mut step = 0u64;
            while a.tick()? {
                if abort.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                step += 1;
                report_progress(&mut progress, step, steps, a.sim().time());
            }
            a.finish().map(Some)
        })();
        if result.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        let ideal = ideal.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        match (result?, ideal?) {
            (Some(oa), Some((drift, ob))) => Ok((drift, oa, ob)),
            _ => unreachable!("a side stops early only when the other fails, and that failure returned"),
        }
    })
}
