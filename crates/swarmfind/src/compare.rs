//! `swarmfind compare`: the same scenario on both backends in lockstep, and how
//! far their trajectories drift apart.

use std::path::Path;

use serde::{Deserialize, Serialize};

use std::cell::RefCell;
use std::rc::Rc;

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

/// The state one run has just taken in, shared with the other run's [`Deviation`].
#[derive(Default)]
struct Shared {
    /// Step index of `positions` (`None`: nothing yet).
    step: Option<u64>,
    positions: Vec<Vector2<f64>>,
}

/// Observer of the first run: keeps the state it took in for [`Deviation`].
struct Mirror(Rc<RefCell<Shared>>);

impl Observer for Mirror {
    fn step(&mut self, v: &View) -> Result<()> {
        let mut s = self.0.borrow_mut();
        s.step = Some(v.step);
        s.positions.clear();
        s.positions.extend_from_slice(v.positions);
        Ok(())
    }
}

/// Observer of the second run: each robot's deviation from the first run's state
/// of the same step, over every step after the initial one that both took in.
struct Deviation {
    other: Rc<RefCell<Shared>>,
    max: Vec<f64>,
    sum_sq: Vec<f64>,
    first_cm: Option<f64>,
    first_m: Option<f64>,
    compared: u64,
}

impl Observer for Deviation {
    fn step(&mut self, v: &View) -> Result<()> {
        let other = self.other.borrow();
        // The initial states are the same; a step the other run did not take in is skipped.
        if v.step == 0 || other.step != Some(v.step) {
            return Ok(());
        }
        self.compared += 1;
        for (i, (a, b)) in other.positions.iter().zip(v.positions).enumerate() {
            let d = (a - b).norm();
            self.max[i] = self.max[i].max(d);
            self.sum_sq[i] += d * d;
            if d > 0.01 && self.first_cm.is_none() {
                self.first_cm = Some(v.t);
            }
            if d > 1.0 && self.first_m.is_none() {
                self.first_m = Some(v.t);
            }
        }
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

/// [`compare`] with `threads` threads within each run (`crate::run_threaded`).
pub fn compare_threaded(
    scenario: &Scenario,
    out: &Path,
    require_no_contact: bool,
    mut progress: Option<&mut dyn FnMut(Progress)>,
    threads: usize,
) -> Result<(CompareReport, Outcome, Outcome)> {
    atomic::prepare_dir(out)?;
    let n = scenario.total_robots();
    let shared = Rc::new(RefCell::new(Shared::default()));
    let mut deviation = Deviation {
        other: shared.clone(),
        max: vec![0.0; n],
        sum_sq: vec![0.0; n],
        first_cm: None,
        first_m: None,
        compared: 0,
    };
    fn start<'a>(
        scenario: &'a Scenario,
        out: &Path,
        kind: BackendKind,
        (require_no_contact, threads): (bool, usize),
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
    let how = (require_no_contact, threads);
    let mirror = Box::new(Mirror(shared.clone()));
    let mut a = start(scenario, out, BackendKind::Rapier, how, mirror)?;
    let mut b = start(scenario, out, BackendKind::Ideal, how, Box::new(&mut deviation))?;
    // Lockstep: a takes in step k, then b compares its own step k with it.
    let steps = scenario.steps();
    let mut step = 0u64;
    loop {
        let (alive_a, alive_b) = (a.tick()?, b.tick()?);
        if !(alive_a && alive_b) {
            break;
        }
        step += 1;
        if let Some(p) = progress.as_mut()
            && (step.is_multiple_of(64) || step == steps)
        {
            p(Progress {
                step,
                steps,
                t: a.sim().time(),
            });
        }
    }
    // One of them has stopped: the other runs on alone.
    let (oa, ob) = (a.run_to_end()?, b.run_to_end()?);
    let Deviation {
        max,
        sum_sq,
        first_cm,
        first_m,
        compared,
        ..
    } = deviation;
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
