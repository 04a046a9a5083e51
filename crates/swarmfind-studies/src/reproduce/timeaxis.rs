//! The report's "Time axis" section: five readings of the paper under which its events
//! would happen as late as it says, each with one free parameter fitted on one event
//! (R4 joins at 650 s, Figs. 8-9) and then checked on every other event the paper
//! times or describes.
//!
//! Each reading at a value is a kit [`Edit`] ([`Hypothesis::edit`]): the speed and
//! force caps run the paper's controller in a wrapper ([`Capped`]), built through the
//! library's extension points; the time unit, the mass and the damping factor change
//! the parsed scenario. Every run is on the ideal backend.

use std::fmt::Write;

use nalgebra::Vector2;
use rayon::prelude::*;

use super::claims::{Claim, Row, Runs, Value, find, rows};
use super::measure::{Measures, measure};
use super::paper::PaperRun;
use super::runs::{Choice, PaperRuns};
use crate::kit::table::{significant, yes_no};
use crate::kit::{self, Case, Edit, Number, Source, Table};
use swarmfind::Result;
use swarmfind::backend::BackendKind;
use swarmfind::control::dang_horn::DangHorn;
use swarmfind::control::{Controller, SensingRanges, Snapshot};
use swarmfind::model::actuation::{limit_force, limit_speed};
use swarmfind::record::Summary;
use swarmfind::scenario::{Scenario, Target};
use swarmfind::sim::Run;

/// The fitting event: R4 (Figs. 8-9) becomes a member at this time in the paper, s.
pub const FIT_TIME: f64 = 650.0;
/// The paper run of the fitting event.
pub const FIT_PAPER: PaperRun = PaperRun::Fig8_9;
/// The robot of the fitting event (R4).
pub const FIT_ROBOT: usize = 3;
/// A hypothesis is consistent with the paper if every event the paper times is
/// predicted within this factor of the paper's time (either way).
pub const TOLERANCE: f64 = 1.3;
/// The fit's values have this many significant digits (see [`fit`]).
pub const DIGITS: usize = 5;
/// The backend every run of this section is on.
pub const BACKEND: BackendKind = BackendKind::Ideal;

/// A reading of the paper with one free parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Hypothesis {
    /// (a) Every robot's speed is capped: `|v| <= v_max`.
    SpeedCap,
    /// (b) Every robot's control force is capped: `|u| <= u_max`.
    ForceCap,
    /// (c) The paper's time is `alpha` simulated seconds' worth of its clock: an event at
    /// `t` simulated seconds is at `alpha t` in the paper, and the target, whose path the
    /// paper gives in its own time, moves at its velocity / `alpha` per simulated second.
    TimeUnit,
    /// (d) Every robot has mass `m` (1 kg in the scenario files), Table I gains.
    Mass,
    /// (e) Every damping gain of Table I (and `k_ov`) is multiplied by `c`.
    Damping,
}

impl Hypothesis {
    /// The five, in the report's order.
    pub const ALL: [Hypothesis; 5] = [
        Hypothesis::SpeedCap,
        Hypothesis::ForceCap,
        Hypothesis::TimeUnit,
        Hypothesis::Mass,
        Hypothesis::Damping,
    ];

    /// The report's letter, `a` to `e`.
    pub fn letter(self) -> char {
        (b'a' + self as u8) as char
    }

    /// A short title.
    pub fn title(self) -> &'static str {
        match self {
            Hypothesis::SpeedCap => "A speed cap |v| <= v_max",
            Hypothesis::ForceCap => "A force cap |u| <= u_max",
            Hypothesis::TimeUnit => "A time unit alpha",
            Hypothesis::Mass => "A mass m with Table I gains",
            Hypothesis::Damping => "Every damping gain times c",
        }
    }

    /// The free parameter's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Hypothesis::SpeedCap => "v_max",
            Hypothesis::ForceCap => "u_max",
            Hypothesis::TimeUnit => "alpha",
            Hypothesis::Mass => "m",
            Hypothesis::Damping => "c",
        }
    }

    /// The free parameter's unit, with a leading space (empty for a pure number).
    pub fn unit(self) -> &'static str {
        match self {
            Hypothesis::SpeedCap => " m/s",
            Hypothesis::ForceCap => " N",
            Hypothesis::Mass => " kg",
            Hypothesis::TimeUnit | Hypothesis::Damping => "",
        }
    }

    /// The bracket the fit searches, `(lo, hi)` (why it holds the fit: see the report).
    pub fn bracket(self) -> (f64, f64) {
        match self {
            Hypothesis::SpeedCap => (0.3, 10.0),
            Hypothesis::ForceCap => (9e-4, 100.0),
            Hypothesis::TimeUnit => (1.0, 20.0),
            Hypothesis::Mass => (1.0, 1000.0),
            Hypothesis::Damping => (1.0, 100.0),
        }
    }

    /// Simulated time to the paper's time: an event at `t` simulated seconds is at
    /// `t * time_scale(x)` in the paper.
    pub fn time_scale(self, x: f64) -> f64 {
        match self {
            Hypothesis::TimeUnit => x,
            _ => 1.0,
        }
    }

    /// The edit of a scenario (as shipped) into its reading under this hypothesis
    /// with parameter `x`: the paper's controller wrapped in [`Capped`] for the caps
    /// (a) and (b), a change of the scenario for the others. A time unit also
    /// shortens the run to the paper's duration in simulated seconds.
    pub fn edit(self, x: f64) -> Edit {
        let edit = Edit::new(
            format!("({}) {} = {x}", self.letter(), self.symbol()),
            format!("({}) {}", self.letter(), value_text(self, x)),
        );
        match self {
            Hypothesis::SpeedCap => edit.controller(move |s| {
                let cap = Cap::Speed {
                    max: x,
                    dt: s.dt,
                    masses: s.robots.iter().map(|r| r.mass).collect(),
                };
                Box::new(Capped::new(DangHorn::new(s.params.clone()), cap))
            }),
            Hypothesis::ForceCap => {
                edit.controller(move |s| Box::new(Capped::new(DangHorn::new(s.params.clone()), Cap::Force(x))))
            }
            Hypothesis::TimeUnit => edit.change(move |s| {
                match &mut s.target {
                    Target::Linear { velocity, .. } => *velocity /= x,
                    Target::Waypoints { speed, .. } => *speed /= x,
                    Target::Circle { angular_speed, .. } => *angular_speed /= x,
                }
                *s = s.clone().with_duration(s.duration / x);
            }),
            Hypothesis::Mass => edit.change(move |s| {
                for r in &mut s.robots {
                    r.mass = x;
                }
            }),
            Hypothesis::Damping => edit.change(move |s| {
                let p = &mut s.params;
                p.vap.damping *= x;
                p.link.damping *= x;
                p.obstacle.damping *= x;
                p.target.damping *= x;
            }),
        }
    }
}

/// What [`Capped`] caps.
#[derive(Debug, Clone, PartialEq)]
pub enum Cap {
    /// The force's norm, N.
    Force(f64),
    /// The speed, m/s, given the step (s) and every robot's mass (kg).
    Speed {
        /// The cap, m/s.
        max: f64,
        /// The step the force is held over, s.
        dt: f64,
        /// Every robot's mass, kg, in index order.
        masses: Vec<f64>,
    },
}

/// A controller whose forces are saturated: the force by its norm ([`limit_force`]) or
/// so that the speed stays within a cap ([`limit_speed`]), as `[actuation]` does.
#[derive(Debug)]
pub struct Capped<C> {
    inner: C,
    cap: Cap,
    name: String,
}

impl<C: Controller> Capped<C> {
    /// `inner`'s forces, capped.
    pub fn new(inner: C, cap: Cap) -> Self {
        let name = format!(
            "{}+{}",
            inner.name(),
            match cap {
                Cap::Force(_) => "force_cap",
                Cap::Speed { .. } => "speed_cap",
            }
        );
        Capped { inner, cap, name }
    }
}

impl<C: Controller> Controller for Capped<C> {
    fn name(&self) -> &str {
        &self.name
    }

    fn ranges(&self) -> SensingRanges {
        self.inner.ranges()
    }

    fn desired_distance(&self) -> Option<f64> {
        self.inner.desired_distance()
    }

    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        self.inner.forces(snap, out);
        match &self.cap {
            Cap::Force(max) => {
                for u in out.iter_mut() {
                    *u = limit_force(*u, *max);
                }
            }
            Cap::Speed { max, dt, masses } => {
                for ((u, v), m) in out.iter_mut().zip(snap.velocities).zip(masses) {
                    *u = limit_speed(*u, *v, 1.0 / *m, *dt, *max);
                }
            }
        }
    }
}

/// Runs `scenario` (already edited by `edit`) under `edit`'s controller on [`BACKEND`].
fn simulate(edit: &Edit, scenario: &Scenario, core: usize) -> Result<(Measures, Summary)> {
    let run = Run::builder(scenario)
        .backend_kind(BACKEND)
        .controller(edit.controller_of(scenario));
    measure(run, scenario, core, None)
}

/// One evaluation of the fit: the run of Figs. 8-9 up to the paper's 650 s.
fn r4_by_fit_time(h: Hypothesis, base: &Scenario, x: f64) -> Result<Option<f64>> {
    let edit = h.edit(x);
    let mut s = base.clone();
    edit.apply(&mut s);
    let scale = h.time_scale(x);
    let s = s.with_duration(FIT_TIME / scale);
    let (m, _) = simulate(&edit, &s, FIT_PAPER.core())?;
    Ok(m.first_member[FIT_ROBOT].map(|t| t * scale).filter(|&t| t <= FIT_TIME))
}

/// `x` (> 0) rounded to [`DIGITS`] significant digits.
fn round_significant(x: f64) -> f64 {
    significant(x, DIGITS).parse().unwrap_or(x)
}

/// The fit of one hypothesis.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The bracket searched.
    pub bracket: (f64, f64),
    /// R4's join (paper time, s) in the runs at the bracket's ends, if by 650 s.
    pub at_ends: (Option<f64>, Option<f64>),
    /// The fitted value: the end of the final bracket at which R4 is a member by 650 s
    /// (none: the bracket's ends agree, so it holds no fit).
    pub value: Option<f64>,
    /// The other end of the final bracket, next to `value` on the grid of [`DIGITS`]
    /// significant digits, at which R4 is not a member by 650 s.
    pub other: Option<f64>,
    /// Runs of the search.
    pub evaluations: usize,
}

/// Bisects `[lo, hi]` for where `early` changes, given `early(lo) != early(hi)`:
/// at geometric midpoints (the parameters are scales) rounded to [`DIGITS`] significant
/// digits, so that every value tried can be written exactly, until the ends are
/// neighbours on that grid. Returns the final `(lo, hi)` and the number of midpoints tried.
pub fn bisect(
    (mut lo, mut hi): (f64, f64),
    early_lo: bool,
    mut early: impl FnMut(f64) -> Result<bool>,
) -> Result<((f64, f64), usize)> {
    let mut tried = 0;
    loop {
        let mid = round_significant((lo * hi).sqrt());
        if mid <= lo || mid >= hi {
            return Ok(((lo, hi), tried));
        }
        tried += 1;
        if early(mid)? == early_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
}

/// Fits `h`: [`bisect`]s its bracket for the value at which R4's join (Figs. 8-9) crosses
/// 650 s, a value being early if R4 is a member by 650 s (each run stops there).
pub fn fit(h: Hypothesis, base: &Scenario) -> Result<Fit> {
    let (lo, hi) = h.bracket();
    let (a, b) = rayon::join(|| r4_by_fit_time(h, base, lo), || r4_by_fit_time(h, base, hi));
    let at_ends = (a?, b?);
    let mut fit = Fit {
        bracket: (lo, hi),
        at_ends,
        value: None,
        other: None,
        evaluations: 2,
    };
    let early_lo = at_ends.0.is_some();
    if early_lo == at_ends.1.is_some() {
        return Ok(fit);
    }
    let ((lo, hi), tried) = bisect((lo, hi), early_lo, |x| Ok(r4_by_fit_time(h, base, x)?.is_some()))?;
    fit.evaluations += tried;
    (fit.value, fit.other) = if early_lo {
        (Some(lo), Some(hi))
    } else {
        (Some(hi), Some(lo))
    };
    Ok(fit)
}

/// One paper run under a hypothesis at its fitted value, as the report's rows.
#[derive(Debug, Clone)]
pub struct Checked {
    /// Which run.
    pub paper: PaperRun,
    /// The rows of the report's table for it (times in simulated seconds).
    pub rows: Vec<Row>,
    /// Simulated time to the paper's time (see [`Hypothesis::time_scale`]).
    pub scale: f64,
    /// The simulated duration, s.
    pub duration: f64,
}

/// A hypothesis fitted and checked.
#[derive(Debug, Clone)]
pub struct Tested {
    /// Which.
    pub hypothesis: Hypothesis,
    /// Its fit.
    pub fit: Fit,
    /// The three paper runs at the fitted value (empty without a fit).
    pub checks: Vec<Checked>,
    /// R4's join (paper time, s) in a whole run of Figs. 8-9 at [`Fit::other`].
    pub other_join: Option<f64>,
}

impl Tested {
    /// The check of `paper`, if any.
    pub fn check(&self, paper: PaperRun) -> Option<&Checked> {
        self.checks.iter().find(|c| c.paper == paper)
    }
}

/// The whole run of `paper` under `h` at `x` (a case of [`run`]), as the report's rows.
fn check(h: Hypothesis, case: &Case<(PaperRun, f64)>, s: &Scenario) -> Result<Checked> {
    let (paper, x) = case.at;
    let (full, summary) = measure(case.builder(s), s, paper.core(), None)?;
    let rows = rows(
        paper,
        &Runs {
            scenario: s,
            full: &full,
            summary: &summary,
            without: None,
        },
    );
    Ok(Checked {
        paper,
        rows,
        scale: h.time_scale(x),
        duration: full.end(),
    })
}

/// Fits every hypothesis and checks it on the three paper runs, in parallel; the scenario
/// files are read from `scenarios`. `progress` hears of every hypothesis done.
pub fn run(scenarios: &std::path::Path, progress: Option<&(dyn Fn(&str) + Sync)>) -> Result<Vec<Tested>> {
    let sources = PaperRun::ALL
        .iter()
        .map(|p| Source::file(scenarios, p.stem()))
        .collect::<Result<Vec<_>>>()?;
    let source_of = |paper: PaperRun| {
        &sources[PaperRun::ALL
            .iter()
            .position(|p| *p == paper)
            .expect("one of the three")]
    };
    let fit_base = source_of(FIT_PAPER).scenario()?;
    Hypothesis::ALL
        .par_iter()
        .map(|&h| {
            let clock = std::time::Instant::now();
            let fit = fit(h, &fit_base)?;
            let (checks, other_join) = match (fit.value, fit.other) {
                (Some(x), Some(y)) => {
                    // The three paper runs at the fitted value, and Figs. 8-9 at the late end.
                    let case = |paper: PaperRun, x: f64| Case {
                        at: (paper, x),
                        source: source_of(paper),
                        edit: h.edit(x),
                        backend: BACKEND,
                        seed: None,
                    };
                    let mut cases: Vec<_> = PaperRun::ALL.iter().map(|&paper| case(paper, x)).collect();
                    cases.push(case(FIT_PAPER, y));
                    let mut checks = kit::run(&cases, &kit::Options::default(), |case, s| check(h, case, s))?;
                    let other = checks.pop().expect("the run at the late end");
                    let join = find(&other.rows, "free_join_1").and_then(|r| r.value.latest());
                    (checks, join.map(|t| t * other.scale))
                }
                _ => (Vec::new(), None),
            };
            if let Some(p) = progress {
                p(&format!(
                    "time axis ({}) {}: {} runs, {:.2} s wall",
                    h.letter(),
                    h.title(),
                    fit.evaluations + checks.len() + usize::from(fit.other.is_some()),
                    clock.elapsed().as_secs_f64()
                ));
            }
            Ok(Tested {
                hypothesis: h,
                fit,
                checks,
                other_join,
            })
        })
        .collect()
}

/// A time row's value in the paper's time: every time multiplied by `k`.
fn scaled(v: &Value, k: f64) -> Value {
    match v {
        Value::Time(t) => Value::Time(t.map(|t| t * k)),
        Value::Times(ts) => Value::Times(ts.iter().map(|t| t.map(|t| t * k)).collect()),
        other => other.clone(),
    }
}

/// The rows a hypothesis's table shows: every row the paper gives a time or a yes/no
/// for, Fig. 10's joins (whose order it describes) and Figs. 6-7's closest approach to
/// the obstacle.
fn listed(paper: PaperRun, r: &Row) -> bool {
    matches!(r.paper_value, Claim::Time(_) | Claim::Flag(_))
        || (paper == PaperRun::Fig10 && r.event && r.key.contains("join"))
        || (paper == PaperRun::Fig6_7 && r.key == "closest")
}

/// Is the fitting event?
fn is_fit_row(paper: PaperRun, r: &Row) -> bool {
    paper == FIT_PAPER && r.key == "free_join_1"
}

/// A claim's text up to its explanation: `First two robots link (a pair ...)` -> `First two robots link`.
fn short(claim: &str) -> &str {
    let end = [claim.find(" ("), claim.find(':')].into_iter().flatten().min();
    end.map_or(claim, |k| &claim[..k])
}

/// A ratio prediction / paper is within the tolerance.
fn within(ratio: f64) -> bool {
    (1.0 / TOLERANCE..=TOLERANCE).contains(&ratio)
}

/// A timed event of the paper under a hypothesis.
#[derive(Debug, Clone)]
struct Timed {
    paper: PaperRun,
    claim: String,
    at: f64,
    predicted: Option<f64>,
}

impl Timed {
    /// prediction / paper (`None`: never).
    fn ratio(&self) -> Option<f64> {
        self.predicted.map(|t| t / self.at)
    }
    fn within(&self) -> bool {
        self.ratio().is_some_and(within)
    }
    /// How far off, as a factor >= 1 either way (infinite: never).
    fn factor(&self) -> f64 {
        self.ratio().map_or(f64::INFINITY, |r| r.max(1.0 / r))
    }
}

/// Every event the paper times, predicted under `t`'s fitted value.
fn timed(t: &Tested) -> Vec<Timed> {
    let mut out = Vec::new();
    for c in &t.checks {
        for r in &c.rows {
            if let Claim::Time(at) = r.paper_value {
                out.push(Timed {
                    paper: c.paper,
                    claim: short(&r.claim).to_string(),
                    at,
                    predicted: r.value.latest().map(|x| x * c.scale),
                });
            }
        }
    }
    out
}

/// How many of `t`'s timed events are within the tolerance.
fn within_count(t: &Tested) -> usize {
    timed(t).iter().filter(|e| e.within()).count()
}

/// The order of the joins is the paper's in every run that describes it.
fn order_holds(t: &Tested) -> bool {
    !t.checks.is_empty()
        && t.checks
            .iter()
            .all(|c| find(&c.rows, "order").is_none_or(|r| r.value == Value::Flag(true)))
}

/// Within the tolerance on every timed event, and the joins in the paper's order.
fn consistent(t: &Tested) -> bool {
    let events = timed(t);
    !events.is_empty() && events.iter().all(Timed::within) && order_holds(t)
}

/// The worst timed event of `t` (the largest factor off; the first of equals).
fn worst(t: &Tested) -> Option<Timed> {
    timed(t)
        .into_iter()
        .reduce(|a, b| if b.factor() > a.factor() { b } else { a })
}

fn flag_of(c: Option<&Checked>, key: &str) -> Option<bool> {
    match find(&c?.rows, key)?.value {
        Value::Flag(b) => Some(b),
        _ => None,
    }
}

fn value_text(h: Hypothesis, x: f64) -> String {
    format!("{} = {}{}", h.symbol(), significant(x, DIGITS), h.unit())
}

/// A ratio prediction / paper (none: the event never happens).
const RATIO: Number = Number::new(2).none("never");
/// A time, s.
const SECONDS: Number = Number::new(2).unit("s").none("never");

/// What the section needs of the base runs.
struct Base<'a> {
    papers: &'a [PaperRuns],
}

impl Base<'_> {
    fn run(&self, paper: PaperRun) -> Option<&super::runs::Measured> {
        self.papers
            .iter()
            .find(|p| p.paper == paper)
            .map(|p| &p.runs[(Choice::Base, BACKEND)])
    }

    /// The report's rows of the base run of `paper` on [`BACKEND`].
    fn rows(&self, paper: PaperRun) -> Vec<Row> {
        self.run(paper).map_or_else(Vec::new, |m| m.rows(paper))
    }

    /// The ratios paper / swarmfind of the events the paper times, on the base runs.
    fn ratios(&self) -> Vec<f64> {
        PaperRun::ALL
            .iter()
            .flat_map(|&p| self.rows(p))
            .filter_map(|r| match (r.paper_value, r.value.latest()) {
                (Claim::Time(at), Some(t)) if t > 0.0 => Some(at / t),
                _ => None,
            })
            .collect()
    }

    /// Do ideal and rapier agree to the bit on every base run?
    fn backends_identical(&self) -> bool {
        self.papers.iter().all(|p| {
            let (i, r) = (
                &p.runs[(Choice::Base, BackendKind::Ideal)],
                &p.runs[(Choice::Base, BackendKind::Rapier)],
            );
            i.full == r.full && i.summary.contacts == r.summary.contacts
        })
    }

    /// The gap R4 must close to a member of Figs. 8-9: it needs two neighbours (N = 4,
    /// section IV.A), so the distance to its second nearest robot less r_alpha, m; and
    /// whether every robot starts at rest.
    fn gap(&self) -> Option<(f64, f64, bool)> {
        let s = &self.run(FIT_PAPER)?.scenario;
        let p = s.robots.get(FIT_ROBOT)?.position;
        let mut d: Vec<f64> = s
            .robots
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != FIT_ROBOT)
            .map(|(_, r)| (r.position - p).norm())
            .collect();
        d.sort_by(f64::total_cmp);
        let rest = s.robots.iter().all(|r| r.velocity == Vector2::zeros());
        Some((*d.get(1)?, d[1] - s.params.link.range, rest))
    }
}

/// Why `h`'s bracket holds the fit, from the base runs and the scenario.
fn bracket_reason(h: Hypothesis, base: &Base, fit: &Fit) -> String {
    let (lo, hi) = fit.bracket;
    let gap = base.gap();
    match h {
        Hypothesis::SpeedCap => {
            let peaks: Vec<f64> = PaperRun::ALL
                .iter()
                .filter_map(|&p| base.run(p).map(|m| m.full.peak_speed))
                .collect();
            let (pmin, pmax) = (
                peaks.iter().copied().fold(f64::INFINITY, f64::min),
                peaks.iter().copied().fold(0.0, f64::max),
            );
            let upper = if hi > pmax {
                format!(
                    "at {hi} m/s the cap is above every base run's peak speed ({pmin:.2} to {pmax:.2} m/s), so it never binds"
                )
            } else {
                format!("{hi} m/s is the upper end")
            };
            let lower = match gap {
                Some((second, close, _)) => format!(
                    "at {lo} m/s R4 cannot be a member by {FIT_TIME:.0} s: it needs two neighbours within r_alpha \
                     (N = 4, section IV.A), its second nearest robot starts {second:.1} m away, and two robots of \
                     speed at most v_max close a gap by at most 2 v_max per second, so the {close:.1} m take at \
                     least {:.0} s",
                    close / (2.0 * lo)
                ),
                None => format!("{lo} m/s is the lower end"),
            };
            format!("{upper}; {lower}")
        }
        Hypothesis::ForceCap => {
            let mass = base
                .run(FIT_PAPER)
                .map_or(1.0, |m| m.scenario.robots.iter().map(|r| r.mass).fold(0.0, f64::max));
            let lower = match gap {
                Some((_, close, true)) => format!(
                    "at {lo} N R4 cannot be a member by {FIT_TIME:.0} s: from rest, two robots of {mass:.0} kg whose \
                     accelerations are at most u_max / m close a gap by at most (u_max / m) t^2 in a time t, \
                     so the {close:.1} m (as for (a)) take at least {:.0} s",
                    (close * mass / lo).sqrt()
                ),
                _ => format!("{lo} N is the lower end"),
            };
            let base_join = find(&base.rows(FIT_PAPER), "free_join_1").and_then(|r| r.value.latest());
            let same = match (fit.at_ends.1, base_join) {
                (Some(a), Some(b)) if a == b => ", and R4 joins there as in the base run",
                _ => "",
            };
            format!("{hi} N is the largest gain of Table I (k_ip^o){same}; {lower}")
        }
        Hypothesis::TimeUnit => {
            let top = base.ratios().into_iter().fold(0.0, f64::max);
            format!(
                "alpha = {lo} is the base run; alpha = {hi} is above the largest ratio paper / swarmfind of \
                 the base runs' timed events ({top:.1})"
            )
        }
        Hypothesis::Mass => format!("{lo} kg is the base run's mass; {hi} kg is three orders of magnitude heavier"),
        Hypothesis::Damping => format!("c = {lo} is the base run; c = {hi} is two orders of magnitude more damping"),
    }
}

/// The "Time axis" section of the report, from the base runs (for their column and the
/// brackets' reasons) and the tested hypotheses.
pub fn render(papers: &[PaperRuns], tested: &[Tested]) -> String {
    let base = Base { papers };
    let mut out = String::new();
    let w = &mut out;
    let runs: usize = tested
        .iter()
        .map(|t| t.fit.evaluations + t.checks.len() + usize::from(t.fit.other.is_some()))
        .sum();
    let _ = writeln!(w, "## Time axis\n");
    let _ = writeln!(
        w,
        "The events the paper times happen several times sooner in swarmfind (above). Five readings of \
         the paper could slow them down, each with one free parameter. Each is fitted on **one** event, \
         R4 becoming a member at {FIT_TIME:.0} s in Figs. 8-9, and nothing else is tuned; then it is checked \
         on every other event the paper times (Figs. 6-7: the first link, all members, settled, the swarm \
         meets the obstacle at 800 s; Figs. 8-9: R1-R3 are members at 200 s) or describes (the order of \
         the joins in Figs. 8-9 and Fig. 10, and the report's other yes/no claims):\n"
    );
    let _ = writeln!(
        w,
        "- **(a) a speed cap** |v| <= v_max: the paper's controller wrapped in `Capped` \
         (`crates/swarmfind-studies/src/reproduce/timeaxis.rs`, a `Controller` around `DangHorn`). With the force held over the step, \
         the velocity after it is w = v + dt u / m; if |w| > v_max, w is scaled down to v_max and u replaced \
         by the force that gives it. The substeps of a step add equal parts of dt u / m, so their velocities \
         lie on the segment from v to w, inside the disc |v| <= v_max as well;\n\
         - **(b) a force cap** |u| <= u_max: the same wrapper scales u (the sum of eq. 8) down to norm u_max;\n\
         - **(c) a time unit** alpha: t_paper = alpha t_simulated. The robots follow Table I in simulated \
         seconds and the target follows the paper's path in the paper's time, so it moves at its velocity / \
         alpha per simulated second; each run lasts the paper's duration (1500 s, Fig. 10: 3000 s), that is \
         1/alpha as many simulated seconds, and every time below is multiplied by alpha;\n\
         - **(d) a mass** m for every robot (1 kg in the scenario files), Table I gains;\n\
         - **(e) every damping gain** (k_iv^vap, k_iv^j, k_iv^t, and k_iv^o = 0) multiplied by c.\n"
    );
    let _ = writeln!(
        w,
        "The fit: the run of Figs. 8-9 stops at {FIT_TIME:.0} s of the paper's time, and a value is *early* \
         if R4 is a member by then. Each bracket has an early and a late end (checked by runs, and argued \
         below); the search bisects it at geometric midpoints rounded to {DIGITS} significant digits until \
         its ends are neighbours on that grid. The fitted value is the early end, whose R4 join is the \
         nearest to {FIT_TIME:.0} s from below; a whole run at the late end shows whether the join time is \
         continuous there. The caps and edits are made by the reproduce module alone, on the parsed \
         scenarios (the scenario files have no actuation limits). All {runs} runs of this section are on the \
         {BACKEND} backend{}. *never*: not within the run.\n",
        if base.backends_identical() {
            " (on the base runs above it agrees with rapier to the last bit, at a fraction of the cost)"
        } else {
            ""
        }
    );

    // The summary table.
    let mut table = Table::new([
        "hypothesis".to_string(),
        "bracket".into(),
        "fitted".into(),
        format!("R4 becomes a member (paper: {FIT_TIME:.0} s)"),
        format!("timed events within x{TOLERANCE}"),
        "worst timed event: prediction / paper".into(),
        "joins in the paper's order".into(),
    ]);
    for t in tested {
        let h = t.hypothesis;
        let (lo, hi) = t.fit.bracket;
        let events = timed(t);
        let r4 = events
            .iter()
            .find(|e| e.paper == FIT_PAPER && e.at == FIT_TIME)
            .and_then(|e| e.predicted);
        table.row([
            format!("({}) {}", h.letter(), h.title()),
            format!("{lo} to {hi}{}", h.unit()),
            t.fit.value.map_or("none in the bracket".into(), |x| value_text(h, x)),
            if t.checks.is_empty() {
                "-".into()
            } else {
                SECONDS.of(r4)
            },
            if events.is_empty() {
                "-".into()
            } else {
                format!("{} of {}", within_count(t), events.len())
            },
            worst(t).map_or("-".into(), |e| {
                format!("{} ({}: {})", RATIO.of(e.ratio()), e.paper.figures(), e.claim)
            }),
            if t.checks.is_empty() {
                "-"
            } else {
                yes_no(order_holds(t))
            }
            .to_string(),
        ]);
    }
    let _ = writeln!(w, "{table}");

    for t in tested {
        hypothesis_section(w, t, &base);
    }
    verdict(w, &base, tested);
    out
}

fn hypothesis_section(w: &mut String, t: &Tested, base: &Base) {
    let h = t.hypothesis;
    let f = &t.fit;
    let _ = writeln!(w, "### ({}) {}\n", h.letter(), h.title());
    let (lo, hi) = f.bracket;
    let end = |x: f64, joined: Option<f64>| match joined {
        Some(at) => format!("at {x}{} R4 is a member at {at:.2} s", h.unit()),
        None => format!("at {x}{} R4 is not a member by {FIT_TIME:.0} s", h.unit()),
    };
    let bracket = format!(
        "the bracket {lo} to {hi}{} ({}; {}). Why this bracket: {}.",
        h.unit(),
        end(lo, f.at_ends.0),
        end(hi, f.at_ends.1),
        bracket_reason(h, base, f)
    );
    let Some(x) = f.value else {
        let _ = writeln!(w, "No fit in {bracket}\n");
        return;
    };
    let fitted_join = t.check(FIT_PAPER).and_then(|c| {
        find(&c.rows, "free_join_1")
            .and_then(|r| r.value.latest())
            .map(|v| v * c.scale)
    });
    let _ = writeln!(
        w,
        "Fitted: **{}**, in {} runs, from {bracket}",
        value_text(h, x),
        f.evaluations,
    );
    if let Some(y) = f.other {
        let jump = match (fitted_join, t.other_join) {
            (Some(a), Some(b)) => (b - a).abs() > 1.0,
            _ => true,
        };
        let _ = writeln!(
            w,
            "At the late end of the final bracket, {}, R4 {}{}",
            value_text(h, y),
            t.other_join
                .map_or("is not a member within the run".into(), |v| format!(
                    "is a member at {v:.2} s"
                )),
            if jump {
                format!(
                    ": R4's join time jumps there (from {} at the fitted value), so the fit sits on a \
                     discontinuity, not on a smooth crossing of {FIT_TIME:.0} s.",
                    SECONDS.of(fitted_join)
                )
            } else {
                ": the join time is continuous there.".into()
            }
        );
    }
    let _ = writeln!(w);
    let mut table = Table::new([
        "run".to_string(),
        "claim".into(),
        "paper".into(),
        format!("base ({BACKEND})"),
        format!("under ({})", h.letter()),
        "prediction / paper".into(),
        format!("within x{TOLERANCE}"),
    ]);
    // The fitting event first, then the rest in the report's order.
    let mut lines: Vec<(bool, [String; 7])> = Vec::new();
    for c in &t.checks {
        let base_rows = base.rows(c.paper);
        for r in c.rows.iter().filter(|r| listed(c.paper, r)) {
            let b = find(&base_rows, r.key);
            let pred = scaled(&r.value, c.scale);
            let (ratio, ok) = match (r.paper_value, &pred) {
                (Claim::Time(at), v) => {
                    let ratio = v.latest().map(|p| p / at);
                    (RATIO.of(ratio), yes_no(ratio.is_some_and(within)))
                }
                (Claim::Flag(p), Value::Flag(got)) => (if p == *got { "agrees" } else { "differs" }.into(), "-"),
                _ => ("-".into(), "-"),
            };
            let fitting = is_fit_row(c.paper, r);
            // The base run's wording: its late phase is in the paper's time for (c) too.
            let claim = b.map_or(&r.claim, |b| &b.claim);
            lines.push((
                fitting,
                [
                    c.paper.figures().to_string(),
                    format!("{claim}{}", if fitting { " (**the fitting event**)" } else { "" }),
                    r.paper.clone(),
                    b.map_or("-".into(), |b| b.value.cell()),
                    pred.cell(),
                    ratio,
                    ok.to_string(),
                ],
            ));
        }
    }
    lines.sort_by_key(|(fitting, _)| !fitting);
    for (_, line) in lines {
        table.row(line);
    }
    let _ = writeln!(w, "{table}");
}

fn verdict(w: &mut String, base: &Base, tested: &[Tested]) {
    let _ = writeln!(w, "### Verdict\n");
    let ok: Vec<String> = tested
        .iter()
        .filter(|t| consistent(t))
        .map(|t| format!("({}) {}", t.hypothesis.letter(), t.hypothesis.title()))
        .collect();
    // The closest: the smallest worst factor, then the most events within the tolerance.
    let closest = tested.iter().filter_map(|t| worst(t).map(|e| (t, e))).reduce(|a, b| {
        let better =
            b.1.factor() < a.1.factor() || (b.1.factor() == a.1.factor() && within_count(b.0) > within_count(a.0));
        if better { b } else { a }
    });
    let mut text = format!(
        "Tolerance: every event the paper times predicted within a factor of {TOLERANCE} of the paper's time \
         ({:.2} to {TOLERANCE} times it), and the joins in the paper's order (Figs. 8-9 and Fig. 10). ",
        1.0 / TOLERANCE
    );
    if ok.is_empty() {
        text.push_str("**No hypothesis is consistent with the paper within this tolerance.** ");
    } else {
        let _ = write!(
            text,
            "**Consistent with the paper within this tolerance: {}.** ",
            ok.join("; ")
        );
    }
    if let Some((t, e)) = closest {
        let h = t.hypothesis;
        let yes_no = |key: &str, paper: PaperRun, yes: &str, no: &str| match flag_of(t.check(paper), key) {
            Some(true) => yes.to_string(),
            Some(false) => no.to_string(),
            None => "-".to_string(),
        };
        let _ = write!(
            text,
            "The closest (the smallest factor off on its worst timed event, a *never* being infinitely off) is \
             ({}) {}, at {}: {} of {} timed events within x{TOLERANCE}, and its worst, \"{}\" ({}), at {} against \
             the paper's {:.0} s, a ratio of {}. Under it the link {} at the obstacle in Figs. 6-7 and R4 {} \
             between the obstacles in Figs. 8-9 (the paper: it breaks; it passes). ",
            h.letter(),
            h.title().to_lowercase(),
            t.fit.value.map_or("-".into(), |x| value_text(h, x)),
            within_count(t),
            timed(t).len(),
            e.claim,
            e.paper.figures(),
            SECONDS.of(e.predicted),
            e.at,
            RATIO.of(e.ratio()),
            yes_no("window_break", PaperRun::Fig6_7, "breaks", "does not break"),
            yes_no("between", PaperRun::Fig8_9, "passes", "does not pass"),
        );
    }
    let _ = write!(
        text,
        "One parameter per hypothesis was fitted, on one event (R4 becomes a member at {FIT_TIME:.0} s, \
         Figs. 8-9); nothing else is tuned."
    );
    let _ = writeln!(w, "{text}\n");
    // Where the paper's target is when its swarm meets the obstacle.
    if let Some(m) = base.run(PaperRun::Fig6_7) {
        let s = &m.scenario;
        if let Some(o) = s.obstacles.first() {
            let target = s.target.state(800.0).position;
            let d = o.surface(target).distance;
            let r_beta = s.params.obstacle.range;
            let _ = writeln!(
                w,
                "One event constrains every reading at once. Under each of the five the target is where the \
                 paper puts it in the paper's time, so at 800 s it is at ({:.0}, {:.0}), {d:.0} m from the \
                 obstacle's surface in Figs. 6-7. The swarm meets the obstacle then only if a robot is within \
                 r_beta = {r_beta:.0} m of that surface, so at least {:.0} m behind the target: the paper's swarm \
                 must still trail its target by about that far at 800 s (the tables give when each reading's \
                 swarm meets the obstacle).\n",
                target.x,
                target.y,
                d - r_beta
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarmfind::control::{Neighbours, ObstacleHits, Sensing, TargetState};

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    /// A controller that pushes every robot with the same force.
    struct Push(Vector2<f64>);

    impl Controller for Push {
        fn name(&self) -> &str {
            "push"
        }
        fn ranges(&self) -> SensingRanges {
            SensingRanges {
                robots: 7.0,
                obstacles: 3.0,
            }
        }
        fn desired_distance(&self) -> Option<f64> {
            Some(5.0)
        }
        fn forces(&mut self, _: &Snapshot, out: &mut [Vector2<f64>]) {
            out.fill(self.0);
        }
    }

    #[test]
    fn capped_wraps_a_controller() {
        let (pos, vel) = ([v(0.0, 0.0), v(50.0, 0.0)], [v(0.0, 0.0), v(2.0, 0.0)]);
        let mut obstacles = ObstacleHits::default();
        obstacles.clear();
        obstacles.end_row();
        obstacles.end_row();
        let sensing = Sensing {
            neighbours: Neighbours::from_rows(&[vec![], vec![]]),
            obstacles,
            closest_pair_sq: 2500.0,
            observed: Vec::new(),
        };
        let snap = Snapshot {
            t: 0.0,
            positions: &pos,
            velocities: &vel,
            target: TargetState {
                position: v(0.0, 0.0),
                velocity: v(0.0, 0.0),
            },
            sensing: &sensing,
            members: &[false, false],
        };
        let mut out = [v(9.0, 9.0); 2];
        let mut c = Capped::new(Push(v(30.0, 40.0)), Cap::Force(5.0));
        assert_eq!(c.name(), "push+force_cap");
        assert_eq!(c.ranges(), Push(v(0.0, 0.0)).ranges());
        assert_eq!(c.desired_distance(), Some(5.0));
        c.forces(&snap, &mut out);
        assert_eq!(out, [v(3.0, 4.0), v(3.0, 4.0)]);
        // Speed 2.5 m/s, 1 kg and 2 kg, dt = 0.1 s: robot 0 reaches (0.3, 0.4) * 10 * 0.1 / 1 =
        // (3, 4)... capped to (1.5, 2); robot 1 from (2, 0) by (1.5, 2) to (3.5, 2), capped.
        let cap = Cap::Speed {
            max: 2.5,
            dt: 0.1,
            masses: vec![1.0, 2.0],
        };
        let mut c = Capped::new(Push(v(30.0, 40.0)), cap);
        assert_eq!(c.name(), "push+speed_cap");
        c.forces(&snap, &mut out);
        assert!((out[0] - v(15.0, 20.0)).norm() < 1e-9, "{}", out[0]);
        let w1 = vel[1] + out[1] * (0.1 / 2.0);
        assert!((w1.norm() - 2.5).abs() < 1e-12 && (w1 - v(3.5, 2.0) * (2.5 / v(3.5, 2.0).norm())).norm() < 1e-12);
    }

    #[test]
    fn values_are_written_with_five_significant_digits() {
        assert_eq!(significant(0.543_249_9, DIGITS), "0.54325");
        assert_eq!(significant(337.0199, DIGITS), "337.02");
        assert_eq!(significant(0.001_256_71, DIGITS), "0.0012567");
        assert_eq!(significant(6.3, DIGITS), "6.3000");
        assert_eq!(significant(12_345.6, DIGITS), "12346");
        assert_eq!(round_significant(6.303_349), 6.3033);
    }

    #[test]
    fn bisection_stops_at_neighbours_of_the_grid_around_the_change() {
        // Early from 2 on: the ends close in on 2, one each side.
        let mut tried = Vec::new();
        let ((lo, hi), n) = bisect((1.0, 10.0), false, |x| {
            tried.push(x);
            Ok(x >= 2.0)
        })
        .unwrap();
        assert!(lo < 2.0 && hi >= 2.0, "{lo} {hi}");
        // Neighbours: their rounded midpoint is one of them.
        let mid = round_significant((lo * hi).sqrt());
        assert!(mid == lo || mid == hi, "{lo} {mid} {hi}");
        assert!(hi / lo < 1.0 + 1e-4, "{lo} {hi}");
        assert_eq!(n, tried.len());
        // The first midpoint is the geometric one, sqrt(10) rounded.
        assert_eq!(tried[0], 3.1623);
        // Every value tried is on the grid.
        assert!(tried.iter().all(|&x| round_significant(x) == x));
        // Early below 2 instead (a decreasing event time): the same change found.
        let ((lo2, hi2), _) = bisect((1.0, 10.0), true, |x| Ok(x < 2.0)).unwrap();
        assert_eq!((lo2, hi2), (lo, hi));
    }

    fn scenario() -> Scenario {
        let text = "duration = 20.0\ndt = 0.01\n[target]\nkind = \"linear\"\np0 = [200.0, 0.0]\n\
                    velocity = [0.3, -0.2]\n[[robots]]\nposition = [0.0, 0.0]\n[[robots]]\nposition = [0.0, 100.0]\n";
        Scenario::from_toml(text, "test.toml").expect("a valid scenario")
    }

    #[test]
    fn the_scenario_edits_change_one_thing_each() {
        let base = scenario();
        let mut s = base.clone();
        Hypothesis::TimeUnit.edit(4.0).apply(&mut s);
        assert_eq!(
            s.target,
            Target::Linear {
                p0: v(200.0, 0.0),
                velocity: v(0.075, -0.05)
            }
        );
        assert_eq!(s.steps(), 500);
        assert_eq!(Hypothesis::TimeUnit.time_scale(4.0), 4.0);
        let mut s = base.clone();
        Hypothesis::Mass.edit(30.0).apply(&mut s);
        assert!(s.robots.iter().all(|r| r.mass == 30.0));
        assert_eq!((s.steps(), Hypothesis::Mass.time_scale(30.0)), (2000, 1.0));
        let mut s = base.clone();
        Hypothesis::Damping.edit(2.0).apply(&mut s);
        let p = &s.params;
        assert_eq!(
            (p.vap.damping, p.link.damping, p.obstacle.damping, p.target.damping),
            (1.8, 2.0, 0.0, 1.8)
        );
        assert_eq!(p.vap.gain, base.params.vap.gain);
        // The caps leave the scenario alone and wrap the controller.
        for h in [Hypothesis::SpeedCap, Hypothesis::ForceCap] {
            let mut s = base.clone();
            h.edit(1.0).apply(&mut s);
            assert_eq!(s.robots, base.robots);
            assert_eq!(s.params, base.params);
        }
        assert_eq!(
            Hypothesis::SpeedCap.edit(1.0).controller_of(&base).name(),
            "dang_horn+speed_cap"
        );
        assert_eq!(Hypothesis::Mass.edit(1.0).controller_of(&base).name(), "dang_horn");
        let letters: String = Hypothesis::ALL.iter().map(|h| h.letter()).collect();
        assert_eq!(letters, "abcde");
    }

    #[test]
    fn a_capped_run_never_exceeds_the_speed_cap() {
        let s = scenario();
        let (free, _) = simulate(&Hypothesis::Mass.edit(1.0), &s, 2).unwrap();
        // Without the cap the robots are faster than 1 m/s; with it, never.
        assert!(free.peak_speed > 1.5, "{}", free.peak_speed);
        let (capped, _) = simulate(&Hypothesis::SpeedCap.edit(1.0), &s, 2).unwrap();
        assert!(capped.peak_speed <= 1.0 + 1e-12, "{}", capped.peak_speed);
        assert!(capped.peak_speed > 0.99, "{}", capped.peak_speed);
    }

    #[test]
    fn short_claims_and_tolerance() {
        assert_eq!(
            short("First two robots link (a pair within r_alpha = 30 m)"),
            "First two robots link"
        );
        assert_eq!(short("Formation settled: every pair (x)"), "Formation settled");
        assert_eq!(short("R4 becomes a member"), "R4 becomes a member");
        assert!(within(1.3) && within(1.0 / 1.3) && within(1.0));
        assert!(!within(1.31) && !within(0.76));
    }
}
