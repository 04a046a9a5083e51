//! The robustness report (`swarmfind robustness`, docs/reports/ROBUSTNESS.md): the paper's
//! three runs and the random scenarios of the no-contact test ([`regime`]) under
//! each imperfection of docs/MODEL.md, "Imperfect robots", one at a time, under the paper's
//! controller and Olfati-Saber's (at the paper's desired distance), and where each
//! of the paper's claims stops holding; a figure per imperfection
//! (`docs/reports/robustness/`, drawn by [`swarmfind::plot::RobustnessFigure`]).
//!
//! Every value of an imperfection is a kit [`Edit`] of the scenarios: scenario
//! keys set in the file's text (so the real parser and validator read them) or,
//! for the unicycles, a change of the parsed scenario. Every run is on the ideal
//! backend: the paper's runs for a few seeds (the seed drives the sensing noise
//! and loss; the paper's runs have no other randomness), the regime for
//! [`REGIME_SEEDS`] generator seeds. Runs that are the same (every
//! imperfection's first value is the paper's robots) run once. The report holds
//! no wall-clock time, so rerunning the command rewrites it byte for byte;
//! [`Options::subset`] recomputes a few of its rows, for a test.

use std::fmt::Write as _;
use std::path::Path;

use crate::kit::edit::event;
use crate::kit::runner::first_contact;
use crate::kit::table::{significant, trimmed};
use crate::kit::{self, Case, Edit, Number, Source, Table, edit};
use swarmfind::backend::BackendKind;
use swarmfind::plot::{RobustnessFigure, RobustnessSeries};
use swarmfind::record::atomic;
use swarmfind::scenario::Scenario;
use swarmfind::scenario::stability_bound::link_stiffness;
use swarmfind::{Error, Result};

mod events;
pub mod regime;

/// The paper's three runs, by file stem.
pub const SCENARIOS: [&str; 3] = ["paper_fig6_7", "paper_fig8_9", "paper_fig10"];

/// When the failing robots fail, s: while the swarms still form. (Once a swarm
/// tracks a linear target in formation every force is nearly zero, and a robot
/// that fails then coasts along with the others: failing at mid-run changes no
/// claim of the paper's runs.)
pub const FAIL_AT: f64 = 100.0;

/// Seeds of every paper run under every edit (the noise and the loss differ between them).
pub const SEEDS: [u64; 3] = [1, 2, 3];

/// Generator seeds (0, 1, ...) of the regime under every edit, by default.
pub const REGIME_SEEDS: u64 = 200;

/// When the failing robots fail in the regime's 120 s runs, s: mid-run, when
/// nine scenarios in ten have every robot a member (by 31 s, docs/RELIABILITY.md).
pub const REGIME_FAIL_AT: f64 = 60.0;

/// The controllers compared: the paper's, and Olfati-Saber's Algorithm 3 scaled to
/// the paper's desired distance (d = r0 = 20 m, as in docs/reports/CONTROLLERS.md).
pub fn controllers() -> [Edit; 2] {
    [edit::dang_horn(), edit::olfati_saber_at(20.0)]
}

/// The imperfection whose rows [`Options::subset`] recomputes: every paper-run row of it...
pub const SUBSET_SCAN: &str = "sensing.delay";
/// ... and the regime's rows at this value of it.
pub const SUBSET_REGIME_VALUE: f64 = 0.5;

/// One imperfection, scanned over its values.
struct Imperfection {
    title: &'static str,
    /// The scenario key it sets (or what it does, where no one key says it).
    key: &'static str,
    unit: &'static str,
    /// The file stem of its figure.
    figure: &'static str,
    values: &'static [f64],
    /// The change at a value (the first value: none, the paper's robots), given
    /// the time at which failing robots fail.
    change: fn(f64, f64) -> Edit,
    /// Whether a value above 0 makes every robot a unicycle with its hand that
    /// far ahead (0: the paper's point masses).
    unicycles: bool,
}

/// `sensing.<key> = x`; none at 0.
fn sensing(key: &str, x: f64) -> Edit {
    let key = format!("sensing.{key}");
    if x == 0.0 {
        Edit::none("")
    } else {
        Edit::new(format!("{key} = {x}"), "").set(&key, x)
    }
}

/// `actuation.<key> = x`; none when infinite.
fn actuation(key: &str, x: f64) -> Edit {
    let key = format!("actuation.{key}");
    if x.is_finite() {
        Edit::new(format!("{key} = {x}"), "").set(&key, x)
    } else {
        Edit::none("")
    }
}

fn imperfections() -> Vec<Imperfection> {
    vec![
        Imperfection {
            title: "Position noise",
            key: "sensing.position_noise",
            unit: "m",
            figure: "position_noise",
            values: &[0.0, 0.5, 1.0, 2.0, 4.0, 8.0],
            change: |x, _| sensing("position_noise", x),
            unicycles: false,
        },
        Imperfection {
            title: "Sensing delay",
            key: "sensing.delay",
            unit: "s",
            figure: "delay",
            values: &[0.0, 0.05, 0.1, 0.25, 0.5, 1.0],
            change: |x, _| sensing("delay", x),
            unicycles: false,
        },
        Imperfection {
            title: "Observation loss",
            key: "sensing.drop_probability",
            unit: "",
            figure: "drop_probability",
            values: &[0.0, 0.1, 0.25, 0.5],
            change: |x, _| sensing("drop_probability", x),
            unicycles: false,
        },
        Imperfection {
            title: "Force limit",
            key: "actuation.max_force",
            unit: "N",
            figure: "max_force",
            values: &[f64::INFINITY, 100.0, 20.0, 5.0, 1.0],
            change: |x, _| actuation("max_force", x),
            unicycles: false,
        },
        Imperfection {
            title: "Speed limit",
            key: "actuation.max_speed",
            unit: "m/s",
            figure: "max_speed",
            values: &[f64::INFINITY, 5.0, 2.0, 1.0, 0.5],
            change: |x, _| actuation("max_speed", x),
            unicycles: false,
        },
        Imperfection {
            title: "Robots failing while the swarm forms",
            key: "[[events]] kind = \"fail\" for R1, R1-R2, R1-R3",
            unit: "robots",
            figure: "fail",
            values: &[0.0, 1.0, 2.0, 3.0],
            change: |k, at| {
                (0..k as usize).fold(Edit::new(format!("fail R1 to R{k} at {at} s"), ""), |e, r| {
                    e.push("events", event(at, "fail", r))
                })
            },
            unicycles: false,
        },
        Imperfection {
            title: "Wheeled robots (unicycles)",
            key: "[robot] model = \"unicycle\", hand L ahead",
            unit: "m",
            figure: "unicycle",
            values: &[0.0, 0.5, 1.0, 2.0],
            change: |x, _| if x > 0.0 { edit::unicycles(x) } else { Edit::none("") },
            unicycles: true,
        },
    ]
}

/// What one run shows of the paper's claims.
#[derive(Debug, Clone, Copy)]
struct Claims {
    contacts: usize,
    min_distance: f64,
    members_at_end: usize,
    robots: usize,
    spacing_error: Option<f64>,
    tracking_error: f64,
    r_tau: f64,
    ok: bool,
    /// The stability monitor's first flag, s (the paper's controller only).
    unstable_since: Option<f64>,
    /// The start of the first contact, s.
    first_contact: Option<f64>,
}

/// The claims, in the tables' order.
const CHECKS: [fn(&Claims) -> bool; 4] = [
    Claims::no_contact,
    Claims::all_members,
    Claims::spacing,
    Claims::tracking,
];
/// Their names.
const CLAIM_NAMES: [&str; 4] = ["no contact", "members", "spacing", "tracking"];

impl Claims {
    fn no_contact(&self) -> bool {
        self.ok && self.contacts == 0
    }
    fn all_members(&self) -> bool {
        self.ok && self.members_at_end == self.robots
    }
    fn spacing(&self) -> bool {
        self.ok && self.spacing_error.is_some_and(|e| e <= 1.0)
    }
    fn tracking(&self) -> bool {
        self.ok && self.tracking_error <= self.r_tau
    }
}

/// Runs one case: what it shows of the claims.
fn measure<At>(case: &Case<At>, s: &Scenario) -> Result<Claims> {
    let mut run = case.builder(s).start()?;
    while run.tick()? {}
    let last = run.metrics().last;
    let first_contact = first_contact(&run);
    let out = run.finish()?;
    // A run that failed before its first recorded state shows none of the claims.
    Ok(Claims {
        contacts: out.summary.contacts,
        min_distance: out.summary.min_robot_distance.unwrap_or(f64::INFINITY),
        members_at_end: last.as_ref().map_or(0, |l| l.members),
        robots: s.robots.len(),
        spacing_error: last.as_ref().and_then(|l| l.spacing_error),
        tracking_error: last.as_ref().map_or(f64::INFINITY, |l| l.tracking_error),
        r_tau: s.params.target.range,
        ok: out.failure.is_none() && last.is_some(),
        unstable_since: out.summary.unstable_since,
        first_contact,
    })
}

impl Imperfection {
    /// How a value of it reads in the tables and figures.
    fn cell(&self, x: f64) -> String {
        match (self.unicycles, x > 0.0) {
            (true, true) => format!("L = {x} m"),
            (true, false) => "point".to_string(),
            (false, _) => value_cell(x, self.unit),
        }
    }

    /// Its edit at value `x`, given when failing robots fail.
    fn edit(&self, x: f64, fail_at: f64) -> Edit {
        (self.change)(x, fail_at).labelled(format!("{} = {}", self.key, self.cell(x)))
    }
}

fn value_cell(x: f64, unit: &str) -> String {
    if x.is_infinite() {
        "none".to_string()
    } else if unit.is_empty() || unit == "robots" {
        format!("{x}")
    } else {
        format!("{x} {unit}")
    }
}

fn count(claims: &[Claims], f: fn(&Claims) -> bool) -> String {
    format!("{}/{}", claims.iter().filter(|c| f(c)).count(), claims.len())
}

/// Options of [`write()`].
pub struct Options<'a> {
    /// Where the paper's scenario files are.
    pub scenarios: &'a Path,
    /// The report to write. The figures go to `robustness/` beside it.
    pub report: &'a Path,
    /// Generator seeds of the regime under every edit ([`REGIME_SEEDS`] for the
    /// committed report).
    pub regime_seeds: u64,
    /// Recompute only the rows of [`SUBSET_SCAN`] (the regime's at
    /// [`SUBSET_REGIME_VALUE`]) and draw no figures: a report whose table rows are
    /// rows of the full report.
    pub subset: bool,
    /// Called with a line per finished run.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
}

/// The scenarios a row is measured on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Set {
    /// One of the paper's runs (an index into [`SCENARIOS`]), for [`SEEDS`].
    Paper(usize),
    /// The regime, for the generator seeds.
    Regime,
}

/// Where a run is in the report: imperfection `imperfection` at its value
/// `value`, on `set`, under controller `controller` (an index into [`controllers`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct At {
    imperfection: usize,
    value: usize,
    set: Set,
    controller: usize,
}

/// Every run of the report, in a fixed order: each imperfection at each value,
/// under each controller, on the paper's runs for each of [`SEEDS`], then on the
/// regime's scenarios.
fn cases<'a>(
    imperfections: &[Imperfection],
    papers: &'a [Source],
    regime: &'a [Source],
    opts: &Options,
) -> Vec<Case<'a, At>> {
    let mut cases = Vec::new();
    for (a, imperfection) in imperfections.iter().enumerate() {
        if opts.subset && imperfection.key != SUBSET_SCAN {
            continue;
        }
        for (b, &x) in imperfection.values.iter().enumerate() {
            for (k, controller) in controllers().iter().enumerate() {
                let at = |set| At {
                    imperfection: a,
                    value: b,
                    set,
                    controller: k,
                };
                let edit = imperfection.edit(x, FAIL_AT).then(controller);
                for (c, source) in papers.iter().enumerate() {
                    for &seed in &SEEDS {
                        cases.push(Case {
                            at: at(Set::Paper(c)),
                            source,
                            edit: edit.clone(),
                            backend: BackendKind::Ideal,
                            seed: Some(seed),
                        });
                    }
                }
                if opts.subset && x != SUBSET_REGIME_VALUE {
                    continue;
                }
                let edit = imperfection.edit(x, REGIME_FAIL_AT).then(controller);
                for (seed, source) in (0..).zip(regime) {
                    cases.push(Case {
                        at: at(Set::Regime),
                        source,
                        edit: edit.clone(),
                        backend: BackendKind::Ideal,
                        seed: Some(seed),
                    });
                }
            }
        }
    }
    cases
}

/// Runs every imperfection and writes the report (and, unless [`Options::subset`], its
/// figures); returns its text.
pub fn write(opts: &Options) -> Result<String> {
    let papers = SCENARIOS
        .iter()
        .map(|stem| Source::file(opts.scenarios, stem))
        .collect::<Result<Vec<_>>>()?;
    let regime: Vec<Source> = (0..opts.regime_seeds)
        .map(|seed| {
            Source::text(
                format!("regime seed {seed}"),
                regime::scenario_toml(seed, &regime::PAPER),
            )
        })
        .collect();
    let imperfections = imperfections();
    let cases = cases(&imperfections, &papers, &regime, opts);
    let run = kit::Options {
        jobs: None,
        progress: opts.progress,
    };
    let claims = kit::run(&cases, &run, measure)?;
    // R1 and R2 of Figs. 8-9 failing at mid-run, once the swarm tracks in formation.
    let base = papers[1].scenario()?;
    let mid = (base.duration / 2.0 / base.dt).round() * base.dt;
    let late = Case {
        at: (),
        source: &papers[1],
        edit: (0..2).fold(Edit::new("fail R1 and R2 at mid-run", "late failures"), |e, r| {
            e.push("events", event(mid, "fail", r))
        }),
        backend: BackendKind::Ideal,
        seed: None,
    };
    let late = measure(&late, &late.scenario()?)?;
    let data = Data {
        imperfections: &imperfections,
        papers: &papers,
        cases: &cases,
        claims: &claims,
        regime_seeds: opts.regime_seeds,
        subset: opts.subset,
    };
    let mut md = markdown(&data, (mid, late));
    md.push_str(&events::section(&papers)?);
    let dir = opts.report.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        atomic::prepare_dir(dir)?;
    }
    if !opts.subset {
        let figures = dir.unwrap_or(Path::new(".")).join(FIGURES);
        atomic::prepare_dir(&figures)?;
        for fig in figures_of(&data) {
            // PNG only, like docs/figures/: the SVG is a by-product here.
            for file in swarmfind::plot::render(&fig, &figures)? {
                if file.extension().is_some_and(|e| e == "svg") {
                    std::fs::remove_file(&file).map_err(|source| Error::write(&file, source))?;
                }
            }
        }
    }
    atomic::write(opts.report, md.as_bytes())?;
    Ok(md)
}

/// The figures' directory, beside the report.
pub const FIGURES: &str = "robustness";

/// Everything the report is written from.
struct Data<'a> {
    imperfections: &'a [Imperfection],
    papers: &'a [Source],
    cases: &'a [Case<'a, At>],
    claims: &'a [Claims],
    regime_seeds: u64,
    subset: bool,
}

impl Data<'_> {
    /// The claims of imperfection `a` at value `b` on `set` under controller `k`, in seed order.
    fn set(&self, a: usize, b: usize, set: Set, k: usize) -> Vec<Claims> {
        let at = At {
            imperfection: a,
            value: b,
            set,
            controller: k,
        };
        self.cases
            .iter()
            .zip(self.claims)
            .filter(|(case, _)| case.at == at)
            .map(|(_, c)| *c)
            .collect()
    }

    /// The claims of imperfection `a` at value `b` on the paper's three runs under controller `k`.
    fn paper_runs(&self, a: usize, b: usize, k: usize) -> Vec<Claims> {
        (0..self.papers.len())
            .flat_map(|c| self.set(a, b, Set::Paper(c), k))
            .collect()
    }
}

/// The smallest `min_distance` of `set` (infinite when empty).
fn closest(set: &[Claims]) -> f64 {
    set.iter().map(|c| c.min_distance).fold(f64::INFINITY, f64::min)
}

/// The fraction of `set` holding claim `f` (`NAN` when empty).
fn fraction(set: &[Claims], f: fn(&Claims) -> bool) -> f64 {
    if set.is_empty() {
        return f64::NAN;
    }
    set.iter().filter(|c| f(c)).count() as f64 / set.len() as f64
}

/// One figure per imperfection: the fraction of runs holding each claim and the closest
/// approach against the value, for the paper's runs and the regime under both controllers.
fn figures_of(data: &Data) -> Vec<RobustnessFigure> {
    data.imperfections
        .iter()
        .enumerate()
        .map(|(a, imperfection)| {
            let mut series = Vec::new();
            for (k, controller) in controllers().iter().enumerate() {
                for regime in [false, true] {
                    let sets: Vec<Vec<Claims>> = (0..imperfection.values.len())
                        .map(|b| {
                            if regime {
                                data.set(a, b, Set::Regime, k)
                            } else {
                                data.paper_runs(a, b, k)
                            }
                        })
                        .collect();
                    let label = format!("{}, {}", if regime { "regime" } else { "paper runs" }, controller.label);
                    series.push(RobustnessSeries {
                        label,
                        holds: CHECKS.map(|f| sets.iter().map(|s| fraction(s, f)).collect()),
                        closest: sets.iter().map(|s| closest(s)).collect(),
                    });
                }
            }
            let about = format!(
                "paper runs: {} runs x {} seeds per value; regime: {} scenarios per value",
                SCENARIOS.len(),
                SEEDS.len(),
                data.regime_seeds
            );
            RobustnessFigure::new(
                imperfection.figure,
                format!("Robustness: {}", imperfection.title.to_lowercase()),
                imperfection.key.to_string(),
                imperfection.values.iter().map(|&x| imperfection.cell(x)).collect(),
                CLAIM_NAMES,
                series,
                about,
            )
        })
        .collect()
}

/// Distances, spacing and tracking errors, m.
const METRES: Number = Number::new(2);

/// The table of the paper's runs of imperfection `a` under controller `k`, and where each claim
/// first fails on each run.
fn paper_table(md: &mut String, data: &Data, a: usize, k: usize) {
    let imperfection = &data.imperfections[a];
    let mut table = Table::new(["value", "run"].into_iter().chain(CLAIM_NAMES).chain([
        "closest (m)",
        "spacing (m)",
        "tracking (m)",
    ]));
    let mut breaks: Vec<String> = Vec::new();
    for (c, paper) in data.papers.iter().enumerate() {
        let stem = &paper.name;
        let mut first_fail: [Option<f64>; 4] = [None; 4];
        for (b, &x) in imperfection.values.iter().enumerate() {
            let set = data.set(a, b, Set::Paper(c), k);
            for (f, first) in CHECKS.iter().zip(first_fail.iter_mut()) {
                if first.is_none() && !set.iter().all(f) {
                    *first = Some(x);
                }
            }
            let spacing = set
                .iter()
                .map(|c| c.spacing_error.unwrap_or(f64::NAN))
                .fold(f64::NEG_INFINITY, |m, e| {
                    if e.is_nan() || m.is_nan() { f64::NAN } else { m.max(e) }
                });
            let tracking = set.iter().map(|c| c.tracking_error).fold(f64::NEG_INFINITY, f64::max);
            table.row(
                [imperfection.cell(x), stem.to_string()]
                    .into_iter()
                    .chain(CHECKS.map(|f| count(&set, f)))
                    .chain([closest(&set), spacing, tracking].map(|d| METRES.of(d))),
            );
        }
        let parts: Vec<String> = CLAIM_NAMES
            .iter()
            .zip(first_fail)
            .map(|(n, f)| match f {
                Some(x) if x == imperfection.values[0] => format!("{n} fails already for the paper's robots"),
                Some(x) => format!("{n} first fails at {}", imperfection.cell(x)),
                None => format!("{n} holds throughout"),
            })
            .collect();
        breaks.push(format!("- {stem}: {}.", parts.join("; ")));
    }
    let _ = write!(md, "{table}");
    md.push_str("\nWhere the claims stop holding (the first value scanned at which a seed fails it):\n\n");
    for b in breaks {
        md.push_str(&b);
        md.push('\n');
    }
}

/// A claim "stops holding" in the regime at the first value at which fewer seeds hold
/// it than this fraction of those that hold it for the paper's robots (no contact: at
/// the first contact).
const REGIME_BREAK: f64 = 0.9;

/// The regime's table of imperfection `a`: both controllers at each value, and (for the whole
/// report) where each claim stops holding.
fn regime_table(md: &mut String, data: &Data, a: usize) {
    let imperfection = &data.imperfections[a];
    let mut table = Table::new(
        ["value", "controller"]
            .into_iter()
            .chain(CLAIM_NAMES)
            .chain(["closest (m)", "flagged unstable"]),
    );
    for (b, &x) in imperfection.values.iter().enumerate() {
        for (k, controller) in controllers().iter().enumerate() {
            let set = data.set(a, b, Set::Regime, k);
            if set.is_empty() {
                continue;
            }
            let flagged = if controller.name == "dang_horn" {
                format!(
                    "{}/{}",
                    set.iter().filter(|c| c.unstable_since.is_some()).count(),
                    set.len()
                )
            } else {
                "-".to_string()
            };
            table.row(
                [imperfection.cell(x), controller.label.clone()]
                    .into_iter()
                    .chain(CHECKS.map(|f| count(&set, f)))
                    .chain([METRES.of(closest(&set)), flagged]),
            );
        }
    }
    let _ = write!(md, "{table}");
    if data.subset {
        return;
    }
    let _ = write!(
        md,
        "\nWhere the claims stop holding in the regime (the first value scanned at which fewer seeds hold \
         it than {REGIME_BREAK} of those holding it for the paper's robots; no contact: the first contact):\n\n"
    );
    for (k, controller) in controllers().iter().enumerate() {
        let sets: Vec<Vec<Claims>> = (0..imperfection.values.len())
            .map(|b| data.set(a, b, Set::Regime, k))
            .collect();
        let parts: Vec<String> = CLAIM_NAMES
            .iter()
            .zip(CHECKS)
            .enumerate()
            .map(|(i, (n, f))| {
                let held = |s: &[Claims]| s.iter().filter(|c| f(c)).count();
                let base = held(&sets[0]);
                let broken = |s: &[Claims]| {
                    if i == 0 {
                        held(s) < s.len()
                    } else {
                        (held(s) as f64) < REGIME_BREAK * base as f64
                    }
                };
                match sets.iter().zip(imperfection.values).position(|(s, _)| broken(s)) {
                    Some(0) => format!("{n} fails already for the paper's robots ({base}/{})", sets[0].len()),
                    Some(b) => format!(
                        "{n} at {} ({}/{}; {base}/{} for the paper's robots)",
                        imperfection.cell(imperfection.values[b]),
                        held(&sets[b]),
                        sets[b].len(),
                        sets[0].len()
                    ),
                    None => format!("{n} holds throughout"),
                }
            })
            .collect();
        let _ = writeln!(md, "- {}: {}.", controller.label, parts.join("; "));
    }
}

/// The section on the delay and the stability monitor: how often the monitor flags a
/// run, and whether it flags the runs that touch before they touch.
fn delay_section(md: &mut String, data: &Data) {
    let Some(a) = data.imperfections.iter().position(|s| s.key == "sensing.delay") else {
        return;
    };
    let imperfection = &data.imperfections[a];
    md.push_str(
        "\n## Delay and the stability monitor\n\n\
         `check` and `run` give no delay warning (why: below). The step-size bound of the stability \
         monitor (docs/RELIABILITY.md, \"Stability bound\") linearises the force laws without a delay; \
         how it fares on the delayed runs above under the paper's controller (`flagged`: the monitor's \
         `unstable_since` is set; `before the contact`: it is set before the first contact):\n\n",
    );
    let mut table = Table::new([
        "delay",
        "set",
        "runs",
        "with a contact",
        "flagged",
        "flagged, with a contact",
        "flagged before the contact",
        "closest (m)",
    ]);
    let mut first_contact: [Option<f64>; 2] = [None; 2];
    for (b, &x) in imperfection.values.iter().enumerate() {
        for (r, (label, set)) in [
            ("paper runs", data.paper_runs(a, b, 0)),
            ("regime", data.set(a, b, Set::Regime, 0)),
        ]
        .into_iter()
        .enumerate()
        {
            if set.is_empty() {
                continue;
            }
            let touched: Vec<&Claims> = set.iter().filter(|c| c.contacts > 0).collect();
            if first_contact[r].is_none() && !touched.is_empty() {
                first_contact[r] = Some(x);
            }
            let flagged = set.iter().filter(|c| c.unstable_since.is_some()).count();
            let both = touched.iter().filter(|c| c.unstable_since.is_some()).count();
            let before = touched
                .iter()
                .filter(|c| matches!((c.unstable_since, c.first_contact), (Some(u), Some(t)) if u < t))
                .count();
            table.row([
                imperfection.cell(x),
                label.to_string(),
                set.len().to_string(),
                touched.len().to_string(),
                flagged.to_string(),
                both.to_string(),
                before.to_string(),
                METRES.of(closest(&set)),
            ]);
        }
    }
    let _ = write!(md, "{table}");
    if data.subset {
        return;
    }
    let at = |x: Option<f64>| match x {
        Some(x) => format!("first at a delay of {}", imperfection.cell(x)),
        None => "at no delay scanned".to_string(),
    };
    let p = swarmfind::model::Params::default();
    let (l, m) = (&p.link, 1.0);
    let individual = p.target.damping + p.vap.damping;
    let margin = |d: f64| delay_margin(link_stiffness(d, l), l.damping, individual, m);
    let _ = write!(
        md,
        "\nContacts come {} in the paper's runs and {} in the regime.\n\n\
         What a derivation gives, and why it makes no warning: linearise one pair's link force \
         (eq. 15, slope k = |dF/dd| at distance d, link damping k_v on the relative velocity, each \
         robot's own damping c = k_t,v + k_vap,v = {individual} N s/m, mass m = {m} kg) with each robot's \
         own state now and the other's late by tau. The pair's relative coordinate x then obeys \
         m x'' = -k (x + x(t - tau)) - k_v (x' + x'(t - tau)) - c x', stable at tau = 0; its roots \
         cross the imaginary axis first at w^2 = 2k/m - (c/m)^2 - 2 c k_v/m^2 (none if w^2 <= 0: \
         stable for every delay), at the delay tau* = -arg(z)/w (mod 2 pi/w) with \
         z = -(k/m - w^2 + i (c + k_v) w/m)/(k/m + i k_v w/m) (`swarmfind_studies::robustness::delay_margin`). \
         At Table I gains:\n\n",
        at(first_contact[0]),
        at(first_contact[1]),
    );
    let mut table = Table::new(["pair distance d (m)", "k (N/m)", "tau* (s)"]);
    for d in [3.0, 5.0, 8.0, 12.0, l.desired_distance] {
        let formation = if d == l.desired_distance {
            " (r0: the formation)"
        } else {
            ""
        };
        table.row([
            format!("{}{formation}", trimmed(d, 3)),
            Number::new(1).of(link_stiffness(d, l)),
            sig(margin(d)),
        ]);
    }
    let _ = write!(md, "{table}");
    // The smallest delay scanned, and how the regime's runs fared there and over all delays.
    let touched = |b: usize, k: usize| data.set(a, b, Set::Regime, k).iter().filter(|c| c.contacts > 0).count();
    let runs = data.set(a, 1, Set::Regime, 0).len();
    let os_touched: usize = (1..imperfection.values.len()).map(|b| touched(b, 1)).sum();
    let _ = writeln!(
        md,
        "\nThe regime's robots start at least 3 m apart, where tau* = {} s is below one step (dt = {} s): \
         a warning at the closest initial distance, as the step-size warning is made, would fire for every \
         delay on every regime scenario, yet at the smallest delay scanned ({}) {} of {runs} touched (the \
         stiff repulsion at 3 m lasts only until the robots have pushed apart). At the formation's \
         spacing tau* = {} s, beyond every delay scanned, so a warning there would never fire, and \
         {} of {runs} touched at {}. Neither bound says when contacts come, so `check` and `run` give no \
         delay warning; the tables say what was measured. Olfati-Saber's controller (at d = 20 m) had {} \
         regime runs with a contact over all the delays scanned ({} runs).",
        sig(margin(3.0)),
        regime::PAPER.dt,
        imperfection.cell(imperfection.values[1]),
        touched(1, 0),
        sig(margin(l.desired_distance)),
        touched(imperfection.values.len() - 1, 0),
        imperfection.cell(imperfection.values[imperfection.values.len() - 1]),
        os_touched,
        runs * (imperfection.values.len() - 1),
    );
}

/// A delay margin, s, to three significant digits: `0.000953`, `0.0270`, `4.71`;
/// in words when infinite.
fn sig(x: f64) -> String {
    if x.is_finite() {
        significant(x, 3)
    } else {
        "none (stable at every delay)".to_string()
    }
}

/// The delay margin of a robot pair's linearised link mode, s: the smallest delay
/// `tau` at which `m x'' = -k (x + x(t - tau)) - k_v (x' + x'(t - tau)) - c x'` (the
/// relative coordinate of two robots each sensing the other `tau` late and itself
/// now) has a root on the imaginary axis, with `k = stiffness` (N/m, one robot's
/// `|dF/dd|`), `k_v = link_damping` and `c = damping` (each robot's own damping),
/// N s/m, `m = mass`, kg. Infinite when no delay destabilises it (`w^2 <= 0` below).
///
/// At `s = i w` the equation is `P(i w) + Q(i w) e^{-i w tau} = 0` with
/// `P = s^2 + (c + k_v)/m s + k/m` and `Q = k_v/m s + k/m`; `|P| = |Q|` gives
/// `w^2 = 2k/m - (c/m)^2 - 2 c k_v/m^2`, and `e^{-i w tau} = -P/Q` its phase.
pub fn delay_margin(stiffness: f64, link_damping: f64, damping: f64, mass: f64) -> f64 {
    let (b, kv, c) = (stiffness / mass, link_damping / mass, damping / mass);
    let a = c + kv;
    let w2 = 2.0 * b - c * c - 2.0 * c * kv;
    if w2 <= 0.0 {
        return f64::INFINITY;
    }
    let w = w2.sqrt();
    // -P/Q = -(b - w^2 + i a w)/(b + i kv w)
    let (pr, pi) = (b - w2, a * w);
    let (qr, qi) = (b, kv * w);
    let q2 = qr * qr + qi * qi;
    let (zr, zi) = (-(pr * qr + pi * qi) / q2, -(pi * qr - pr * qi) / q2);
    let phase = -zi.atan2(zr);
    phase.rem_euclid(std::f64::consts::TAU) / w
}

fn markdown(data: &Data, late: (f64, Claims)) -> String {
    let mut md = String::new();
    let seeds = SEEDS.map(|s| s.to_string()).join(", ");
    let n = data.regime_seeds;
    if data.subset {
        let _ = writeln!(
            md,
            "# Robustness: a subset (`swarmfind robustness --subset`)\n\n\
             The rows of `{SUBSET_SCAN}` (the regime's at {SUBSET_REGIME_VALUE}), as the full report has them.",
        );
    } else {
        let os_base = data.set(0, 0, Set::Regime, 1);
        let _ = write!(
            md,
            "# Robustness: the paper's claims under imperfect robots\n\n\
             Written by `swarmfind robustness` (`cargo run --release -- robustness`; do not edit). Each \
             imperfection (docs/MODEL.md, \"Imperfect robots\") is scanned on its own, on the ideal backend, under \
             two controllers (docs/MODEL.md; docs/reports/CONTROLLERS.md): **{}**, the paper's, with Table I \
             gains, and **{}**, Olfati-Saber's Algorithm 3 with every distance scaled to the paper's desired \
             distance (d = r0 = 20 m, r = 24 m; its gains unchanged), on two sets of scenarios:\n\n\
             - **the paper's runs**: `scenarios/paper_fig6_7.toml`, `paper_fig8_9.toml`, `paper_fig10.toml`, \
             their full durations, seeds {seeds} (the seed drives the sensing noise and loss; the other \
             settings are deterministic, so their seeds agree);\n\
             - **the regime**: the random scenarios of the no-contact test (`crates/swarmfind-studies/tests/it/no_contact_seeds.rs`, \
             docs/RELIABILITY.md; generator `swarmfind_studies::robustness::regime`): 4-30 robots in one or two \
             groups 60-200 m apart (swarm-finding), 0-6 obstacles on the way, linear or waypoint targets \
             100-400 m away, 120 s, generator seeds 0 to {} ({n} per setting; the test runs 1000 on \
             rapier, this report runs {n} per setting, to stay within minutes).\n\n\
             The claims, from the final state (and, for contacts, the whole run):\n\n\
             - **no contact**: no two bodies overlapped, nor a robot and an obstacle (the ideal backend's \
             contacts: geometric overlap);\n\
             - **members**: every robot (failed ones included) is a member at the end, by the paper's \
             membership rule (for both controllers);\n\
             - **spacing**: the mean |d_ij - d| over neighbour pairs (within the controller's range) is \
             within 1 m at the end;\n\
             - **tracking**: the centroid of all robots is within r_tau = 50 m of the target at the end.\n\n\
             A cell `k/n` counts the seeds (paper runs) or scenarios (regime) in which the claim holds. \
             `closest` is the smallest centre-to-centre distance over the run and seeds (the bodies touch \
             at 2 m); `spacing` and `tracking` are the worst final values over the seeds. A run that fails \
             (non-finite state) holds no claim. `flagged unstable` counts the runs in which the stability \
             monitor set `unstable_since` (it watches the paper's controller only). In the regime, for the \
             paper's robots, every robot is a member by 120 s in most but not all scenarios, and the \
             spacing and tracking claims fail in many (the swarm is still on its way: docs/RELIABILITY.md); \
             what counts there is how the counts fall from the first row. Olfati-Saber's controller forms \
             far more slowly (its graph is first connected after about 800 s in the paper's runs: \
             docs/reports/CONTROLLERS.md) and has no swarm-finding term, so in the regime's 120 s its members and \
             tracking claims hold in few scenarios even for the paper's robots ({} and {} of {n}); its \
             contacts and closest approach compare directly.\n\n\
             Robots that fail once a swarm tracks its (linear) target in formation change nothing measured \
             here: every force is then nearly zero, and a failed robot coasts along with the others (R1 and \
             R2 of `paper_fig8_9.toml` failing at {} s leave the final tracking error at {:.1e} m and the \
             spacing error at {:.2} m); the failures below happen at t = {FAIL_AT} s in the paper's runs, \
             while the swarms form, and at t = {REGIME_FAIL_AT} s in the regime. A failed robot then drifts \
             off at the velocity it had, and the tracking error (the centroid of all robots, failed ones \
             included) follows it; the VAP, the centroid of all N robots, keeps pulling the free robots \
             after it too.\n\n\
             Each imperfection has a figure (`docs/reports/{FIGURES}/`): the fraction of runs holding each claim, and \
             the closest approach, against its value, for both sets and both controllers.\n\n\
             The last scan, **wheeled robots**, makes every robot a unicycle (`Scenario::with_unicycles`; \
             docs/reports/WHEELED.md: heading along its initial velocity, 0 at rest, inertia m r²/2, no sideways \
             slip), driven through its hand point L ahead of the axle (L = 0.5, 1 and 2 m), which sensing \
             and the controllers see; the bodies, centred on the axle, are what touch. docs/reports/WHEELED.md has \
             the model, the joins of each robot in the paper's runs, and the 1000-seed regime of the \
             no-contact test on unicycles (`crates/swarmfind-studies/tests/it/no_contact_seeds.rs`, `unicycle_regime_sweep`).\n\n\
             Commands: `swarmfind robustness` (this file and its figures; `--seeds N` for another number \
             of regime seeds, `--report FILE`, `--scenarios DIR`); `swarmfind robustness --subset --report \
             FILE` recomputes the rows of `{SUBSET_SCAN}` (the regime's at {SUBSET_REGIME_VALUE}), which \
             `crates/swarmfind-studies/tests/it/robustness.rs` checks against this file.\n\n\
             A free robot added late and a failed robot left in the swarm's path, on both backends: the \
             last two sections (recomputed whole by `--subset` too).\n",
            controllers()[0].label,
            controllers()[1].label,
            n.saturating_sub(1),
            os_base.iter().filter(|c| c.all_members()).count(),
            os_base.iter().filter(|c| c.tracking()).count(),
            late.0,
            late.1.tracking_error,
            late.1.spacing_error.unwrap_or(f64::NAN),
        );
    }
    for (a, imperfection) in data.imperfections.iter().enumerate() {
        if !data.cases.iter().any(|c| c.at.imperfection == a) {
            continue;
        }
        let _ = write!(md, "\n## {}\n\n`{}`\n\n", imperfection.title, imperfection.key);
        if !data.subset {
            let _ = write!(
                md,
                "![{}]({FIGURES}/{}.png)\n\n",
                imperfection.title, imperfection.figure
            );
        }
        for (k, controller) in controllers().iter().enumerate() {
            let _ = write!(md, "### The paper's runs, {}\n\n", controller.label);
            paper_table(&mut md, data, a, k);
            md.push('\n');
        }
        let _ = write!(md, "### The regime, {n} scenarios per setting\n\n");
        regime_table(&mut md, data, a);
    }
    delay_section(&mut md, data);
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_margin_by_hand() {
        // k = 3.6, k_v = 1, c = 1.8, m = 1: w^2 = 7.2 - 3.24 - 3.6 = 0.36, w = 0.6;
        // -P/Q = -(3.24 + 1.68 i)/(3.6 + 0.6 i) = -(0.95135 + 0.30811 i),
        // arg = -pi + 0.31331 = -2.82828, tau* = 2.82828/0.6 = 4.7138 s
        let t = delay_margin(3.6, 1.0, 1.8, 1.0);
        assert!((t - 4.7138).abs() < 1e-3, "{t}");
        // heavy own damping: |P| > |Q| at every w, stable at any delay
        assert_eq!(delay_margin(1.0, 0.0, 10.0, 1.0), f64::INFINITY);
        // undamped: w^2 = 2k, P = k - 2k = -k, Q = k: -P/Q = 1, phase 0 -> tau* = 0
        // (x'' = -k (x + x(t - tau)) is marginal at tau = 0 already)
        assert_eq!(delay_margin(2.0, 0.0, 0.0, 1.0), 0.0);
        // twice the mass halves the rates: the same roots at half the frequency
        let (a, b) = (delay_margin(8.0, 1.0, 1.0, 1.0), delay_margin(16.0, 2.0, 2.0, 2.0));
        assert!((a - b).abs() < 1e-12, "{a} {b}");
    }

    #[test]
    fn the_margin_is_where_the_delayed_pair_mode_starts_to_grow() {
        // Integrate x'' = -k (x + x_tau) - kv (v + v_tau) - c v with a fine explicit
        // scheme just below and just above tau*: the envelope decays, then grows.
        let (k, kv, c) = (20.0, 1.0, 1.8);
        let tau = delay_margin(k, kv, c, 1.0);
        assert!(tau.is_finite() && tau > 0.0);
        let growth = |tau: f64| {
            let h = 1e-4;
            let lag = (tau / h).round() as usize;
            let (mut xs, mut vs) = (vec![1.0; lag + 1], vec![0.0; lag + 1]);
            let (mut early, mut late) = (0.0f64, 0.0f64);
            let steps = 400_000;
            for n in 0..steps {
                let (x, v) = (xs[xs.len() - 1], vs[vs.len() - 1]);
                let (xd, vd) = (xs[xs.len() - 1 - lag], vs[vs.len() - 1 - lag]);
                let a = -k * (x + xd) - kv * (v + vd) - c * v;
                let v2 = v + h * a;
                xs.push(x + h * v2);
                vs.push(v2);
                if n < steps / 4 {
                    early = early.max(x.abs());
                } else if n >= steps * 3 / 4 {
                    late = late.max(x.abs());
                }
            }
            late / early
        };
        assert!(growth(0.8 * tau) < 1.0, "below the margin it decays");
        assert!(growth(1.2 * tau) > 1.0, "above it, it grows");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.000953477), "0.000953");
        assert_eq!(sig(0.0270004), "0.0270");
        assert_eq!(sig(4.713981), "4.71");
        assert_eq!(sig(144.18), "144");
        assert_eq!(sig(f64::INFINITY), "none (stable at every delay)");
    }
}
