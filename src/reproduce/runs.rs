//! Every run the report needs: the three paper scenarios, each in every variant, on
//! both backends, with and without its free robots.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::claims::{PAPERS, Paper};
use super::measure::{Measures, measure};
use crate::backend::BackendKind;
use crate::error::Result;
use crate::record::Summary;
use crate::scenario::{FarField, Scenario};

/// An interpretation choice the report measures (README, interpretation notes 1 and 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Variant {
    /// The scenario files as shipped: continuous VAP far field, 1 kg.
    Base,
    /// Eq. 10's far field exactly as printed (magnitude r_delta outside r_delta).
    PrintedFarField,
    /// Every robot of this mass, kg (the paper gives none).
    Mass(f64),
    /// Another integration step and number of substeps (the paper gives neither).
    Step {
        /// s.
        dt: f64,
        /// Substeps per step.
        substeps: u32,
    },
}

/// The variants of the report, the base first.
pub const VARIANTS: [Variant; 4] = [
    Variant::Base,
    Variant::PrintedFarField,
    Variant::Mass(10.0),
    Variant::Step { dt: 0.05, substeps: 1 },
];

impl Variant {
    /// A short column heading.
    pub fn label(&self) -> String {
        match self {
            Variant::Base => "base".into(),
            Variant::PrintedFarField => "far field printed".into(),
            Variant::Mass(m) => format!("mass {m:.0} kg"),
            Variant::Step { dt, substeps } => {
                format!("dt {dt} s, {substeps} substep{}", if *substeps == 1 { "" } else { "s" })
            }
        }
    }

    /// Changes `scenario` into this variant.
    pub fn apply(&self, scenario: &mut Scenario) {
        match self {
            Variant::Base => {}
            Variant::PrintedFarField => scenario.params.vap.far_field = FarField::Printed,
            Variant::Mass(m) => {
                for r in &mut scenario.robots {
                    r.mass = *m;
                }
            }
            Variant::Step { dt, substeps } => {
                scenario.dt = *dt;
                scenario.substeps = *substeps;
            }
        }
    }
}

/// The backends, in the order of the report's columns.
pub const BACKENDS: [BackendKind; 2] = [BackendKind::Ideal, BackendKind::Rapier];

/// One paper scenario in one variant on one backend.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The scenario as run.
    pub scenario: Scenario,
    /// Every step of the full run.
    pub full: Measures,
    /// Its summary.
    pub summary: Summary,
    /// The run without the free robots (none for Figs. 6-7).
    pub without: Option<Measures>,
}

/// All runs of one paper scenario: `[variant][backend]`, in the order of
/// [`VARIANTS`] and [`BACKENDS`].
#[derive(Debug, Clone)]
pub struct PaperRuns {
    /// Which run of the paper.
    pub paper: Paper,
    /// The measured runs.
    pub runs: Vec<Vec<Measured>>,
}

/// One simulation to do.
struct Job {
    paper: usize,
    variant: usize,
    backend: usize,
    without: bool,
    scenario: Scenario,
    out: Option<PathBuf>,
}

/// A simulation done.
struct Done {
    job: Job,
    measures: Measures,
    summary: Summary,
}

/// The directory the base run of `stem` on `kind` writes its outputs to, under `runs_dir`.
pub fn run_dir(runs_dir: &Path, stem: &str, kind: BackendKind) -> PathBuf {
    runs_dir.join(format!("{stem}-{kind}"))
}

/// Runs everything (in parallel), with the scenario files read from `scenarios`.
/// The full base runs write their output files under `runs_dir` (see [`run_dir`]) if
/// given; `progress` hears of every run done, with its wall time.
pub fn run_all(
    scenarios: &Path,
    runs_dir: Option<&Path>,
    progress: Option<&(dyn Fn(&str) + Sync)>,
) -> Result<Vec<PaperRuns>> {
    let mut jobs = Vec::new();
    for (p, paper) in PAPERS.iter().enumerate() {
        let base = Scenario::from_file(&scenarios.join(format!("{}.toml", paper.stem)))?;
        for (v, variant) in VARIANTS.iter().enumerate() {
            let mut s = base.clone();
            variant.apply(&mut s);
            for (b, &kind) in BACKENDS.iter().enumerate() {
                let out = match (variant, runs_dir) {
                    (Variant::Base, Some(dir)) => Some(run_dir(dir, paper.stem, kind)),
                    _ => None,
                };
                let job = |without: bool, scenario: Scenario, out: Option<PathBuf>| Job {
                    paper: p,
                    variant: v,
                    backend: b,
                    without,
                    scenario,
                    out,
                };
                if paper.core < s.robots.len() {
                    let mut w = s.clone();
                    w.robots.truncate(paper.core);
                    w.name = format!("{} (without the free robots)", w.name);
                    jobs.push(job(true, w, None));
                }
                jobs.push(job(false, s.clone(), out));
            }
        }
    }
    // Longest first, so that the parallel runs end together.
    jobs.sort_by_key(|j| std::cmp::Reverse(j.scenario.steps() * j.scenario.robots.len() as u64));
    let mut done: Vec<Done> = jobs
        .into_par_iter()
        .map(|j| {
            let clock = std::time::Instant::now();
            let core = PAPERS[j.paper].core;
            let (measures, summary) = measure(&j.scenario, BACKENDS[j.backend], core, j.out.as_deref())?;
            if let Some(p) = progress {
                p(&format!(
                    "{} {}{} on {}: {:.2} s wall",
                    PAPERS[j.paper].stem,
                    VARIANTS[j.variant].label(),
                    if j.without { ", without the free robots" } else { "" },
                    BACKENDS[j.backend],
                    clock.elapsed().as_secs_f64()
                ));
            }
            Ok(Done {
                job: j,
                measures,
                summary,
            })
        })
        .collect::<Result<_>>()?;
    // Back into the report's order: paper, variant, backend, the full run before the one without.
    done.sort_by_key(|d| (d.job.paper, d.job.variant, d.job.backend, d.job.without));
    let mut papers: Vec<PaperRuns> = PAPERS
        .iter()
        .map(|paper| PaperRuns {
            paper: *paper,
            runs: vec![Vec::new(); VARIANTS.len()],
        })
        .collect();
    for d in done {
        let runs = &mut papers[d.job.paper].runs[d.job.variant];
        if d.job.without {
            let last = runs.last_mut().expect("the full run sorts before the one without");
            last.without = Some(d.measures);
        } else {
            runs.push(Measured {
                scenario: d.job.scenario,
                full: d.measures,
                summary: d.summary,
                without: None,
            });
        }
    }
    Ok(papers)
}
