//! `swarmfind compare`: the same scenario on both backends in lockstep, and how
//! far their trajectories drift apart.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::backend::BackendKind;
use crate::error::Result;
use crate::record::atomic;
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

fn side(kind: BackendKind, o: &Outcome) -> BackendSide {
    BackendSide {
        backend: kind.name().into(),
        contacts: o.summary.contacts,
        wall_seconds: o.summary.wall_seconds,
        status: o.summary.status.clone(),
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
    let mut a = Run::start_threaded(
        scenario,
        BackendKind::Rapier,
        Some(&out.join("rapier")),
        require_no_contact,
        threads,
    )?;
    let mut b = Run::start_threaded(
        scenario,
        BackendKind::Ideal,
        Some(&out.join("ideal")),
        require_no_contact,
        threads,
    )?;
    let n = scenario.robots.len();
    let (mut max, mut sum_sq) = (vec![0.0f64; n], vec![0.0f64; n]);
    let (mut first_cm, mut first_m) = (None, None);
    let mut compared = 0u64;
    let steps = scenario.steps();
    loop {
        let (alive_a, alive_b) = (a.tick()?, b.tick()?);
        // Both have just observed (and, if alive, advanced from) the state at time t.
        let pa = a.sim().backend().positions();
        let pb = b.sim().backend().positions();
        if !(alive_a && alive_b) {
            break;
        }
        compared += 1;
        let t_now = a.sim().time();
        for i in 0..n {
            let d = (pa[i] - pb[i]).norm();
            max[i] = max[i].max(d);
            sum_sq[i] += d * d;
            if d > 0.01 && first_cm.is_none() {
                first_cm = Some(t_now);
            }
            if d > 1.0 && first_m.is_none() {
                first_m = Some(t_now);
            }
        }
        if let Some(p) = progress.as_mut()
            && (compared.is_multiple_of(64) || compared == steps)
        {
            p(Progress {
                step: compared,
                steps,
                t: t_now,
            });
        }
    }
    while a.tick()? {}
    while b.tick()? {}
    let (oa, ob) = (a.finish()?, b.finish()?);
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
        rapier: side(BackendKind::Rapier, &oa),
        ideal: side(BackendKind::Ideal, &ob),
    };
    crate::record::json::write(&out.join("compare.json"), &report)?;
    Ok((report, oa, ob))
}
