//! `swarmfind falsification`: where the no-contact claim breaks first, found by
//! the optimiser of `swarmfind falsify` and by uniform random sampling at the
//! same budget, for the paper's three runs and a scenario of the no-contact
//! test's regime, under each imperfection of the robustness report (sensing
//! noise, delay, loss, force and speed limits), the time step and the initial
//! jitter: `docs/reports/FALSIFICATION.md`, with each counterexample as a
//! scenario file in `docs/reports/falsification/`.
//!
//! Every run is on the ideal backend, where bodies pass through each other, so
//! a contact is a negative clearance. The report is a deterministic function of
//! the searches (fixed precision, no wall times or absolute paths): a golden test
//! recomputes the regime's rows (`subset`) and compares them with the committed file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use swarmfind::backend::BackendKind;
use swarmfind::falsify::{Evaluation, Falsification, Falsified, Phase, SearchOptions, scenario_file, search};
use swarmfind::record::atomic;
use swarmfind::{Error, Result};

use crate::robustness::regime;

/// The runs of each search, the optimiser's and random sampling's alike.
pub const BUDGET: usize = 18;

/// The search's seed.
pub const SEED: u64 = 1;

/// The seed of the no-contact test's regime scenario of the report.
pub const REGIME_SEED: u64 = 0;

/// The paper's scenarios of the report, by file stem.
pub const PAPER: [&str; 3] = ["paper_fig6_7", "paper_fig8_9", "paper_fig10"];

/// One axis of the report: its name, what it varies, and the `[vary]` table.
pub struct Axis {
    /// Its name in the report and in the counterexamples' file names.
    pub name: &'static str,
    /// What it varies, for the report.
    pub about: &'static str,
    /// The `[vary]` table of its falsification file.
    pub vary: &'static str,
}

/// The axes, in the report's order.
pub const AXES: [Axis; 7] = [
    Axis {
        name: "noise",
        about: "`sensing.position_noise` 0-2 m, `sensing.velocity_noise` 0-0.5 m/s, `seed` 0-999",
        vary: "\"sensing.position_noise\" = { min = 0.0, max = 2.0 }\n\
               \"sensing.velocity_noise\" = { min = 0.0, max = 0.5 }\nseed = { min = 0, max = 999 }\n",
    },
    Axis {
        name: "delay",
        about: "`sensing.delay` 0-1 s in steps of 0.1 s, `seed` 0-999",
        vary: "\"sensing.delay\" = { values = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0] }\n\
               seed = { min = 0, max = 999 }\n",
    },
    Axis {
        name: "loss",
        about: "`sensing.drop_probability` 0-0.9, `seed` 0-999",
        vary: "\"sensing.drop_probability\" = { min = 0.0, max = 0.9 }\nseed = { min = 0, max = 999 }\n",
    },
    Axis {
        name: "force",
        about: "`actuation.max_force` 0.5-20 N",
        vary: "\"actuation.max_force\" = { min = 0.5, max = 20.0 }\n",
    },
    Axis {
        name: "speed",
        about: "`actuation.max_speed` 0.2-5 m/s",
        vary: "\"actuation.max_speed\" = { min = 0.2, max = 5.0 }\n",
    },
    Axis {
        name: "dt",
        about: "`dt` one of 0.01, 0.02, 0.025, 0.05, 0.1 s",
        vary: "dt = { values = [0.01, 0.02, 0.025, 0.05, 0.1] }\n",
    },
    Axis {
        name: "jitter",
        about: "`initial_jitter` 0-10 m, `seed` 0-999",
        vary: "initial_jitter = { min = 0.0, max = 10.0 }\nseed = { min = 0, max = 999 }\n",
    },
];

/// Options of [`write`].
pub struct Options<'a> {
    /// Where the paper's scenario files are.
    pub scenarios: &'a Path,
    /// The report; the counterexamples go to `falsification/` beside it.
    pub report: &'a Path,
    /// Only the regime's rows (the golden test's part); writes no scenario file.
    pub subset: bool,
    /// Runs at once (`None`: the number of cores).
    pub jobs: Option<usize>,
    /// Told each search as it finishes.
    pub progress: Option<&'a dyn Fn(&str)>,
}

/// One row: a base under an axis, and what each search found.
pub struct Row {
    /// The base's name.
    pub base: String,
    /// The axis.
    pub axis: &'static Axis,
    /// The falsification.
    pub falsification: Falsification,
    /// What it found, with random sampling beside it.
    pub found: Falsified,
}

/// The bases of the report: (name, file), the paper's (unless `subset`), then the regime's.
fn bases(opts: &Options, dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut out = Vec::new();
    if !opts.subset {
        for stem in PAPER {
            out.push((
                stem.to_string(),
                std::fs::canonicalize(opts.scenarios.join(format!("{stem}.toml")))
                    .map_err(|e| Error::read(opts.scenarios.join(format!("{stem}.toml")), e))?,
            ));
        }
    }
    let name = format!("regime_seed{REGIME_SEED}");
    let path = dir.join(format!("{name}.toml"));
    let text = regime::scenario_toml(REGIME_SEED, &regime::PAPER);
    if !opts.subset || !path.is_file() {
        atomic::prepare_dir(dir)?;
        atomic::write(&path, text.as_bytes())?;
    }
    out.push((name, path));
    Ok(out)
}

/// Runs every search of the report.
pub fn rows(opts: &Options, dir: &Path) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for (name, file) in bases(opts, dir)? {
        for axis in &AXES {
            let text = format!(
                "base = {}\nbudget = {BUDGET}\nseed = {SEED}\nbackend = \"ideal\"\n[vary]\n{}",
                toml::Value::String(file.display().to_string()),
                axis.vary
            );
            let label = format!("{name} x {}", axis.name);
            let falsification = Falsification::from_toml(&text, &label, Path::new(""))?;
            let found = search(
                &falsification,
                &SearchOptions {
                    backend: Some(BackendKind::Ideal),
                    jobs: opts.jobs,
                    compare_random: true,
                    ..SearchOptions::default()
                },
            )?;
            if let Some(p) = opts.progress {
                p(&label);
            }
            rows.push(Row {
                base: name.clone(),
                axis,
                falsification,
                found,
            });
        }
    }
    Ok(rows)
}

fn metres(e: Option<&Evaluation>) -> String {
    match e {
        Some(e) if e.objective.is_finite() => {
            let mark = if e.contact() { " **contact**" } else { "" };
            format!("{:.3}{mark}", e.objective)
        }
        Some(_) => "no valid run".into(),
        None => "-".into(),
    }
}

/// The counterexample's values, as `key = value` pairs.
fn values(f: &Falsification, e: &Evaluation) -> String {
    f.keys()
        .iter()
        .zip(&e.values)
        .map(|(k, v)| match v {
            toml::Value::Float(x) => format!("`{k}` = {x:.4}"),
            other => format!("`{k}` = {other}"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The counterexample file of a row's contact, relative to the report.
fn counterexample_name(row: &Row) -> String {
    format!("falsification/{}-{}.toml", row.base, row.axis.name)
}

/// The section of one base.
fn section(rows: &[&Row]) -> String {
    let mut s = String::new();
    let base = &rows[0].base;
    let _ = writeln!(s, "### `{base}`\n");
    let _ = writeln!(
        s,
        "| axis | optimiser's smallest clearance (m) | runs | random sampling's (m) | runs | where it breaks first |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for row in rows {
        let f = &row.found;
        let breaks = match &f.shrunk {
            Some(e) => format!(
                "{} ([counterexample]({}), clearance {:.3} m)",
                values(&row.falsification, e),
                counterexample_name(row),
                e.objective
            ),
            None if f.contact() => values(&row.falsification, &f.worst),
            None => match &f.random_worst {
                Some(r) if r.contact() => format!(
                    "the optimiser found none; random sampling did, at {}",
                    values(&row.falsification, r)
                ),
                _ => "no contact found".into(),
            },
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {breaks} |",
            row.axis.name,
            metres(Some(&f.worst)),
            f.runs(Phase::Optimiser),
            metres(f.random_worst.as_ref()),
            f.runs(Phase::Random),
        );
    }
    s
}

/// The generated part of the report.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::new();
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.base.as_str()) {
            names.push(&r.base);
        }
    }
    for name in names {
        let of: Vec<&Row> = rows.iter().filter(|r| r.base == name).collect();
        s.push_str(&section(&of));
        s.push('\n');
    }
    s
}

/// The report's text around its tables.
fn report(body: &str, subset: bool) -> String {
    let mut axes = String::new();
    for a in &AXES {
        let _ = writeln!(axes, "| `{}` | {} |", a.name, a.about);
    }
    let bases = if subset {
        "the no-contact test's regime scenario"
    } else {
        "each paper scenario and the no-contact test's regime scenario"
    };
    format!(
        "# Falsification: where the no-contact claim breaks first\n\n\
         Generated by `swarmfind falsification` (`crates/swarmfind-studies/src/falsification_report.rs`); \
         do not edit by hand. For {bases}, under each axis below, the optimiser of `swarmfind falsify` \
         (CMA-ES with restarts, [docs/FALSIFY.md](../FALSIFY.md)) and uniform random sampling each \
         spend a budget of {BUDGET} runs (search seed {SEED}) looking for the smallest clearance: the \
         smallest gap over the whole run between two robots, or a robot and an obstacle (centre \
         distance less the radii, negative for a contact). The budgets are small so that the report \
         is written in a few minutes; the optimiser stops at the last whole generation within the \
         budget, and at its first contact. Every run is on the ideal backend, where bodies pass \
         through each other, so a contact shows as a negative clearance.\n\n\
         Where only random sampling finds a contact, the row says so: the optimiser is not \
         always the better search at a small budget (on an axis of a few discrete values it can \
         settle on one), which is why the report runs both.\n\n\
         A found contact is shrunk toward the base scenario's values (no imperfection, the base's \
         `dt` and seed) while it stays a contact: what is left is where the claim breaks first along \
         that axis. Each shrunk counterexample is a scenario file beside this report; \
         `swarmfind run FILE --backend ideal` reproduces its clearance to the bit.\n\n\
         The regime scenario is the no-contact test's random scenario of seed {REGIME_SEED} \
         ([docs/RELIABILITY.md](../RELIABILITY.md)), written as \
         `docs/reports/falsification/regime_seed{REGIME_SEED}.toml`. The imperfections are those of \
         [ROBUSTNESS.md](ROBUSTNESS.md).\n\n\
         | axis | what is varied |\n|---|---|\n{axes}\n\
         ## The searches\n\n{body}"
    )
}

/// Runs the report's searches and writes the report (and, unless `subset`, the
/// counterexamples beside it); the text written comes back.
pub fn write(opts: &Options) -> Result<String> {
    let dir = opts.report.parent().unwrap_or(Path::new("")).join("falsification");
    let rows = rows(opts, &dir)?;
    if !opts.subset {
        for row in &rows {
            if let Some(e) = &row.found.shrunk {
                let text = scenario_file(&row.falsification, &row.found, e, "The shrunk contact");
                // The file names the falsification by its label and the base by the path it was
                // given; keep only what does not depend on this machine.
                let text = text.replace(&row.falsification.base.display().to_string(), &row.base);
                atomic::write(
                    &dir.join(format!("{}-{}.toml", row.base, row.axis.name)),
                    text.as_bytes(),
                )?;
            }
        }
    }
    let text = report(&markdown(&rows), opts.subset);
    if let Some(parent) = opts.report.parent() {
        atomic::prepare_dir(parent)?;
    }
    atomic::write(opts.report, text.as_bytes())?;
    Ok(text)
}
