//! The robustness report (`swarmfind robustness`, docs/ROBUSTNESS.md): the paper's
//! three runs under each imperfection of DESIGN.md section 8, one at a time, and
//! where each of the paper's claims stops holding.
//!
//! Every run is the paper's scenario file with one table appended (so the real
//! parser and validator read it), on the ideal backend, for a few seeds (the
//! seed drives the sensing noise and loss; the paper's runs have no other
//! randomness). The report holds no wall-clock time, so rerunning the command
//! rewrites it byte for byte.

use std::fmt::Write as _;
use std::path::Path;

use rayon::prelude::*;

use crate::backend::BackendKind;
use crate::error::{Error, Result};
use crate::record::atomic;
use crate::scenario::Scenario;
use crate::sim::Run;

pub mod regime;

/// The paper's three runs, by file stem.
pub const SCENARIOS: [&str; 3] = ["paper_fig6_7", "paper_fig8_9", "paper_fig10"];

/// When the failing robots fail, s: while the swarms still form. (Once a swarm
/// tracks a linear target in formation every force is nearly zero, and a robot
/// that fails then coasts along with the others: failing at mid-run changes no
/// claim of the paper's runs.)
pub const FAIL_AT: f64 = 100.0;

/// Seeds of every setting (the noise and the loss differ between them).
pub const SEEDS: [u64; 3] = [1, 2, 3];

/// One imperfection, scanned over its values.
struct Scan {
    title: &'static str,
    key: &'static str,
    unit: &'static str,
    values: &'static [f64],
    /// The TOML appended for a value (empty: the paper's robots).
    toml: fn(f64, &Scenario) -> String,
}

fn sensing(key: &'static str) -> impl Fn(f64) -> String {
    move |x| {
        if x == 0.0 {
            String::new()
        } else {
            format!("\n[sensing]\n{key} = {x}\n")
        }
    }
}

fn scans() -> Vec<Scan> {
    vec![
        Scan {
            title: "Position noise",
            key: "sensing.position_noise",
            unit: "m",
            values: &[0.0, 0.5, 1.0, 2.0, 4.0, 8.0],
            toml: |x, _| sensing("position_noise")(x),
        },
        Scan {
            title: "Sensing delay",
            key: "sensing.delay",
            unit: "s",
            values: &[0.0, 0.1, 0.25, 0.5, 1.0],
            toml: |x, _| sensing("delay")(x),
        },
        Scan {
            title: "Observation loss",
            key: "sensing.drop_probability",
            unit: "",
            values: &[0.0, 0.1, 0.25, 0.5],
            toml: |x, _| sensing("drop_probability")(x),
        },
        Scan {
            title: "Force limit",
            key: "actuation.max_force",
            unit: "N",
            values: &[f64::INFINITY, 100.0, 20.0, 5.0, 1.0],
            toml: |x, _| {
                if x.is_finite() {
                    format!("\n[actuation]\nmax_force = {x}\n")
                } else {
                    String::new()
                }
            },
        },
        Scan {
            title: "Speed limit",
            key: "actuation.max_speed",
            unit: "m/s",
            values: &[f64::INFINITY, 5.0, 2.0, 1.0, 0.5],
            toml: |x, _| {
                if x.is_finite() {
                    format!("\n[actuation]\nmax_speed = {x}\n")
                } else {
                    String::new()
                }
            },
        },
        Scan {
            title: "Robots failing while the swarm forms",
            key: "[[events]] kind = \"fail\" for R1, R1-R2, R1-R3 at t = 100 s",
            unit: "robots",
            values: &[0.0, 1.0, 2.0, 3.0],
            toml: |k, _| {
                (0..k as usize)
                    .map(|r| format!("\n[[events]]\nt = {FAIL_AT:?}\nkind = \"fail\"\nrobot = {r}\n"))
                    .collect()
            },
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
}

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

fn run_one(s: &Scenario) -> Result<Claims> {
    let mut run = Run::builder(s).backend_kind(BackendKind::Ideal).start()?;
    while run.tick()? {}
    let last = run.metrics().last;
    let out = run.finish()?;
    let last = last.ok_or_else(|| Error::Backend {
        backend: "ideal".into(),
        message: "a run without a recorded state".into(),
    })?;
    Ok(Claims {
        contacts: out.summary.contacts,
        min_distance: out.summary.min_robot_distance.unwrap_or(f64::INFINITY),
        members_at_end: last.members,
        robots: s.robots.len(),
        spacing_error: last.spacing_error,
        tracking_error: last.tracking_error,
        r_tau: s.params.target.range,
        ok: out.failure.is_none(),
    })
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

/// Options of [`write`].
pub struct Options<'a> {
    /// Where the paper's scenario files are.
    pub scenarios: &'a Path,
    /// The report to write.
    pub report: &'a Path,
    /// Called with a line per finished setting.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
}

/// Runs every scan and writes the report; returns its text.
pub fn write(opts: &Options) -> Result<String> {
    let mut texts = Vec::new();
    for stem in SCENARIOS {
        let path = opts.scenarios.join(format!("{stem}.toml"));
        let text = std::fs::read_to_string(&path).map_err(|source| Error::Read {
            path: path.clone(),
            source,
        })?;
        let base = Scenario::from_toml(&text, &path.display().to_string())?;
        texts.push((stem, text, base));
    }
    let scans = scans();
    // Every (scan, value, scenario, seed), in a fixed order.
    let mut jobs = Vec::new();
    for (a, scan) in scans.iter().enumerate() {
        for (b, &x) in scan.values.iter().enumerate() {
            for (c, (stem, text, base)) in texts.iter().enumerate() {
                for &seed in &SEEDS {
                    let file = format!("{stem}.toml + {} = {}", scan.key, value_cell(x, scan.unit));
                    jobs.push(((a, b, c), seed, file, format!("{text}{}", (scan.toml)(x, base))));
                }
            }
        }
    }
    let results: Vec<Result<Claims>> = jobs
        .par_iter()
        .map(|(_, seed, file, text)| {
            let mut s = Scenario::from_toml(text, file)?;
            s.seed = *seed;
            let c = run_one(&s);
            if let Some(p) = opts.progress {
                p(&format!("{file}, seed {seed}"));
            }
            c
        })
        .collect();
    let mut claims = Vec::with_capacity(results.len());
    for r in results {
        claims.push(r?);
    }
    // R1 and R2 of Figs. 8-9 failing at mid-run, once the swarm tracks in formation.
    let (_, text, base) = &texts[1];
    let mid = (base.duration / 2.0 / base.dt).round() * base.dt;
    let late: String = (0..2)
        .map(|r| format!("\n[[events]]\nt = {mid:?}\nkind = \"fail\"\nrobot = {r}\n"))
        .collect();
    let late = run_one(&Scenario::from_toml(
        &format!("{text}{late}"),
        "paper_fig8_9.toml + late failures",
    )?)?;
    let stems: Vec<&str> = texts.iter().map(|t| t.0).collect();
    let md = markdown(&scans, &stems, &jobs, &claims, (mid, late));
    if let Some(dir) = opts.report.parent().filter(|d| !d.as_os_str().is_empty()) {
        atomic::prepare_dir(dir)?;
    }
    atomic::write(opts.report, md.as_bytes())?;
    Ok(md)
}

type Job = ((usize, usize, usize), u64, String, String);

fn markdown(scans: &[Scan], stems: &[&str], jobs: &[Job], claims: &[Claims], late: (f64, Claims)) -> String {
    let mut md = String::new();
    let seeds = SEEDS.map(|s| s.to_string()).join(", ");
    let _ = write!(
        md,
        "# Robustness: the paper's claims under imperfect robots\n\n\
         Written by `swarmfind robustness` (do not edit; `tests/robustness.rs` checks that it is what the \
         command writes). Each of the paper's three runs (`scenarios/paper_fig6_7.toml`, \
         `paper_fig8_9.toml`, `paper_fig10.toml`, their full durations) under one imperfection at a time \
         (README, \"Imperfect robots\"), on the ideal backend, seeds {seeds} (the seed drives the sensing \
         noise and loss; the other settings are deterministic, so their seeds agree).\n\n\
         The claims, from the final state (and, for contacts, the whole run):\n\n\
         - **no contact**: no two bodies overlapped, nor a robot and an obstacle (the ideal backend's \
         contacts: geometric overlap);\n\
         - **members**: every robot (failed ones included) is a member at the end;\n\
         - **spacing**: the mean |d_ij - r0| over neighbour pairs is within 1 m at the end;\n\
         - **tracking**: the centroid of all robots is within r_tau = 50 m of the target at the end.\n\n\
         A cell `k/n` counts the seeds in which the claim holds. `closest` is the smallest centre-to-centre \
         distance over the run and seeds (the bodies touch at 2 m); `spacing` and `tracking` are the \
         worst final values over the seeds. A run that fails (non-finite state) holds no claim.\n\n\
         Robots that fail once a swarm tracks its (linear) target in formation change nothing measured here: \
         every force is then nearly zero, and a failed robot coasts along with the others (R1 and R2 of \
         `paper_fig8_9.toml` failing at {} s leave the final tracking error at {:.1e} m and the spacing error \
         at {:.2} m); the failures below happen at t = {FAIL_AT} s, while the swarms form. A \
         failed robot then drifts off at the velocity it had, and the tracking error (the centroid of all \
         robots, failed ones included) follows it; the VAP, the centroid of all N robots, keeps pulling the \
         free robots after it too.\n\n\
         Not measured yet: the 1000-seed no-contact regime, a failed robot left in the swarm's path, a \
         robot added late (`kind = \"add\"` is not implemented), the Olfati-Saber controller, figures, \
         and a stability bound for the delay (none is derived; the delay scan is what was measured).\n",
        late.0,
        late.1.tracking_error,
        late.1.spacing_error.unwrap_or(f64::NAN),
    );
    for (a, scan) in scans.iter().enumerate() {
        let _ = write!(md, "\n## {}\n\n`{}`\n\n", scan.title, scan.key);
        md.push_str(
            "| value | run | no contact | members | spacing | tracking | closest (m) | spacing (m) | tracking (m) |\n",
        );
        md.push_str("|---|---|---|---|---|---|---|---|---|\n");
        let mut breaks: Vec<String> = Vec::new();
        for (c, stem) in stems.iter().enumerate() {
            let mut first_fail: [Option<f64>; 4] = [None; 4];
            for (b, &x) in scan.values.iter().enumerate() {
                let set: Vec<Claims> = jobs
                    .iter()
                    .zip(claims)
                    .filter(|(j, _)| j.0 == (a, b, c))
                    .map(|(_, c)| *c)
                    .collect();
                let checks: [fn(&Claims) -> bool; 4] = [
                    Claims::no_contact,
                    Claims::all_members,
                    Claims::spacing,
                    Claims::tracking,
                ];
                for (k, f) in checks.iter().enumerate() {
                    if first_fail[k].is_none() && !set.iter().all(f) {
                        first_fail[k] = Some(x);
                    }
                }
                let closest = set.iter().map(|c| c.min_distance).fold(f64::INFINITY, f64::min);
                let spacing =
                    set.iter()
                        .map(|c| c.spacing_error.unwrap_or(f64::NAN))
                        .fold(f64::NEG_INFINITY, |m, e| {
                            if e.is_nan() || m.is_nan() { f64::NAN } else { m.max(e) }
                        });
                let tracking = set.iter().map(|c| c.tracking_error).fold(f64::NEG_INFINITY, f64::max);
                let num = |x: f64| {
                    if x.is_finite() {
                        format!("{x:.2}")
                    } else {
                        "-".to_string()
                    }
                };
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    value_cell(x, scan.unit),
                    stem,
                    count(&set, Claims::no_contact),
                    count(&set, Claims::all_members),
                    count(&set, Claims::spacing),
                    count(&set, Claims::tracking),
                    num(closest),
                    num(spacing),
                    num(tracking),
                );
            }
            let names = ["no contact", "members", "spacing", "tracking"];
            let parts: Vec<String> = names
                .iter()
                .zip(first_fail)
                .map(|(n, f)| match f {
                    Some(x) if x == scan.values[0] => format!("{n} fails already for the paper's robots"),
                    Some(x) => format!("{n} first fails at {}", value_cell(x, scan.unit)),
                    None => format!("{n} holds throughout"),
                })
                .collect();
            breaks.push(format!("- {stem}: {}.", parts.join("; ")));
        }
        md.push_str("\nWhere the claims stop holding (the first value scanned at which a seed fails it):\n\n");
        for b in breaks {
            md.push_str(&b);
            md.push('\n');
        }
    }
    md
}
