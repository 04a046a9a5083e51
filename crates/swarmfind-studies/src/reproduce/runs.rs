//! Every run the report needs: the three paper scenarios, each in every variant, on
//! both backends, with and without its free robots.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::measure::{Measures, measure};
use super::paper::PaperRun;
use swarmfind::Result;
use swarmfind::backend::BackendKind;
use swarmfind::model::FarField;
use swarmfind::record::Summary;
use swarmfind::scenario::Scenario;

/// An interpretation choice the report measures (README, interpretation notes 1 and 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Variant {
    /// The scenario files as shipped: continuous VAP far field, 1 kg.
    Base,
    /// Eq. 10's far field exactly as printed (magnitude r_delta outside r_delta).
    PrintedFarField,
    /// Every robot of [`Variant::HEAVY_MASS`] (the paper gives no mass).
    Heavy,
    /// A step of [`Variant::COARSE_DT`] with [`Variant::COARSE_SUBSTEPS`] (the paper gives
    /// neither its step nor its integrator).
    CoarseStep,
}

/// The variants of the report, the base first.
pub const VARIANTS: [Variant; 4] = [
    Variant::Base,
    Variant::PrintedFarField,
    Variant::Heavy,
    Variant::CoarseStep,
];

impl Variant {
    /// The robots' mass in [`Variant::Heavy`], kg.
    pub const HEAVY_MASS: f64 = 10.0;
    /// The step of [`Variant::CoarseStep`], s.
    pub const COARSE_DT: f64 = 0.05;
    /// The substeps per step of [`Variant::CoarseStep`].
    pub const COARSE_SUBSTEPS: u32 = 1;

    /// A short column heading.
    pub fn label(&self) -> String {
        match self {
            Variant::Base => "base".into(),
            Variant::PrintedFarField => "far field printed".into(),
            Variant::Heavy => format!("mass {:.0} kg", Variant::HEAVY_MASS),
            Variant::CoarseStep => {
                let (dt, substeps) = (Variant::COARSE_DT, Variant::COARSE_SUBSTEPS);
                format!("dt {dt} s, {substeps} substep{}", if substeps == 1 { "" } else { "s" })
            }
        }
    }

    /// Changes `scenario` into this variant.
    pub fn apply(&self, scenario: &mut Scenario) {
        match self {
            Variant::Base => {}
            Variant::PrintedFarField => scenario.params.vap.far_field = FarField::Printed,
            Variant::Heavy => {
                for r in &mut scenario.robots {
                    r.mass = Variant::HEAVY_MASS;
                }
            }
            Variant::CoarseStep => {
                scenario.dt = Variant::COARSE_DT;
                scenario.substeps = Variant::COARSE_SUBSTEPS;
            }
        }
    }
}

/// The backends, in the order of the report's columns.
pub const BACKENDS: [BackendKind; 2] = [BackendKind::Ideal, BackendKind::Rapier];

/// One `T` per variant and backend of a paper run ([`VARIANTS`] x [`BACKENDS`]),
/// indexed by `(Variant, BackendKind)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunGrid<T> {
    /// Variant-major, in the order of [`VARIANTS`] and [`BACKENDS`].
    cells: Vec<T>,
}

impl<T> RunGrid<T> {
    /// The position of `(variant, backend)` in variant-major order.
    fn slot(variant: Variant, backend: BackendKind) -> usize {
        let b = match backend {
            BackendKind::Ideal => 0,
            BackendKind::Rapier => 1,
        };
        variant as usize * BACKENDS.len() + b
    }

    /// The grid of `f(variant, backend)`, called in variant-major order.
    pub fn from_fn(mut f: impl FnMut(Variant, BackendKind) -> T) -> Self {
        let cells = VARIANTS
            .iter()
            .flat_map(|&v| BACKENDS.map(|b| (v, b)))
            .map(|(v, b)| f(v, b))
            .collect();
        RunGrid { cells }
    }

    /// The grid of `f` of every cell.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> RunGrid<U> {
        RunGrid {
            cells: self.cells.iter().map(f).collect(),
        }
    }

    /// Every cell, in variant-major order.
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.cells.iter()
    }
}

impl<T> std::ops::Index<(Variant, BackendKind)> for RunGrid<T> {
    type Output = T;
    fn index(&self, (variant, backend): (Variant, BackendKind)) -> &T {
        &self.cells[Self::slot(variant, backend)]
    }
}

impl<T> std::ops::IndexMut<(Variant, BackendKind)> for RunGrid<T> {
    fn index_mut(&mut self, (variant, backend): (Variant, BackendKind)) -> &mut T {
        &mut self.cells[Self::slot(variant, backend)]
    }
}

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

/// All runs of one paper scenario, one per variant and backend.
#[derive(Debug, Clone)]
pub struct PaperRuns {
    /// Which run of the paper.
    pub paper: PaperRun,
    /// The measured runs.
    pub runs: RunGrid<Measured>,
}

/// One simulation to do.
struct Job {
    paper: PaperRun,
    variant: Variant,
    backend: BackendKind,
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
    for paper in PaperRun::ALL {
        let base = Scenario::from_file(&scenarios.join(paper.scenario_file()))?;
        for variant in VARIANTS {
            let mut s = base.clone();
            variant.apply(&mut s);
            for kind in BACKENDS {
                let out = match (variant, runs_dir) {
                    (Variant::Base, Some(dir)) => Some(run_dir(dir, paper.stem(), kind)),
                    _ => None,
                };
                let job = |without: bool, scenario: Scenario, out: Option<PathBuf>| Job {
                    paper,
                    variant,
                    backend: kind,
                    without,
                    scenario,
                    out,
                };
                if paper.core() < s.robots.len() {
                    let mut w = s.clone();
                    w.robots.truncate(paper.core());
                    w.name = format!("{} (without the free robots)", w.name);
                    jobs.push(job(true, w, None));
                }
                jobs.push(job(false, s.clone(), out));
            }
        }
    }
    // Longest first, so that the parallel runs end together.
    jobs.sort_by_key(|j| std::cmp::Reverse(j.scenario.steps() * j.scenario.robots.len() as u64));
    let done: Vec<Done> = jobs
        .into_par_iter()
        .map(|j| {
            let clock = std::time::Instant::now();
            let (measures, summary) = measure(&j.scenario, j.backend, j.paper.core(), j.out.as_deref())?;
            if let Some(p) = progress {
                p(&format!(
                    "{} {}{} on {}: {:.2} s wall",
                    j.paper.stem(),
                    j.variant.label(),
                    if j.without { ", without the free robots" } else { "" },
                    j.backend,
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
    // Into the report's grid: the full runs, then the runs without the free robots beside them.
    let (full, without): (Vec<Done>, Vec<Done>) = done.into_iter().partition(|d| !d.job.without);
    let mut cells: HashMap<(PaperRun, Variant, BackendKind), Measured> = full
        .into_iter()
        .map(|d| {
            let key = (d.job.paper, d.job.variant, d.job.backend);
            let m = Measured {
                scenario: d.job.scenario,
                full: d.measures,
                summary: d.summary,
                without: None,
            };
            (key, m)
        })
        .collect();
    for d in without {
        if let Some(m) = cells.get_mut(&(d.job.paper, d.job.variant, d.job.backend)) {
            m.without = Some(d.measures);
        }
    }
    Ok(PaperRun::ALL
        .into_iter()
        .map(|paper| PaperRuns {
            paper,
            runs: RunGrid::from_fn(|v, b| cells.remove(&(paper, v, b)).expect("every full run is done")),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_indexed_by_variant_and_backend() {
        // VARIANTS lists the variants in declaration order: `variant as usize` is its position.
        for (i, v) in VARIANTS.iter().enumerate() {
            assert_eq!(*v as usize, i);
        }
        let g = RunGrid::from_fn(|v, b| format!("{} on {b}", v.label()));
        assert_eq!(g.values().count(), VARIANTS.len() * BACKENDS.len());
        assert_eq!(g[(Variant::Base, BackendKind::Ideal)], "base on ideal");
        assert_eq!(g[(Variant::Base, BackendKind::Rapier)], "base on rapier");
        assert_eq!(
            g[(Variant::CoarseStep, BackendKind::Rapier)],
            "dt 0.05 s, 1 substep on rapier"
        );
        assert_eq!(g[(Variant::Heavy, BackendKind::Ideal)], "mass 10 kg on ideal");
        // Variant-major, as the report reads them.
        let order: Vec<&str> = g.values().map(String::as_str).take(3).collect();
        assert_eq!(order, ["base on ideal", "base on rapier", "far field printed on ideal"]);
        let lengths = g.map(String::len);
        assert_eq!(lengths[(Variant::Base, BackendKind::Ideal)], 13);
    }
}
