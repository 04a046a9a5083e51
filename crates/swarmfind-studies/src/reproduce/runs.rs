//! Every run the report needs: the three paper scenarios, each under every
//! interpretation choice, on both backends, with and without its free robots.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::claims::{Row, Runs, rows};
use super::measure::{Measures, measure};
use super::paper::PaperRun;
use crate::kit::{self, Case, Edit, Source};
use swarmfind::Result;
use swarmfind::backend::BackendKind;
use swarmfind::model::FarField;
use swarmfind::record::Summary;
use swarmfind::scenario::Scenario;

/// An interpretation choice the report varies (README, interpretation notes 1
/// and 3): a column of its tables, made by an edit of the scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Choice {
    /// The scenario files as shipped: continuous VAP far field, 1 kg.
    Base,
    /// Eq. 10's far field exactly as printed (magnitude r_delta outside r_delta).
    PrintedFarField,
    /// Every robot of [`Choice::HEAVY_MASS`] (the paper gives no mass).
    Heavy,
    /// A step of [`Choice::COARSE_DT`] with [`Choice::COARSE_SUBSTEPS`] (the paper gives
    /// neither its step nor its integrator).
    CoarseStep,
}

/// The choices of the report, the base first.
pub const CHOICES: [Choice; 4] = [Choice::Base, Choice::PrintedFarField, Choice::Heavy, Choice::CoarseStep];

impl Choice {
    /// The robots' mass in [`Choice::Heavy`], kg.
    pub const HEAVY_MASS: f64 = 10.0;
    /// The step of [`Choice::CoarseStep`], s.
    pub const COARSE_DT: f64 = 0.05;
    /// The substeps per step of [`Choice::CoarseStep`].
    pub const COARSE_SUBSTEPS: u32 = 1;

    /// The edit of the scenarios, written as the column's heading.
    pub fn edit(self) -> Edit {
        match self {
            Choice::Base => Edit::none("base"),
            Choice::PrintedFarField => Edit::new("printed far field", "far field printed")
                .change(|s| s.params.vap.far_field = FarField::Printed),
            Choice::Heavy => {
                let m = Choice::HEAVY_MASS;
                Edit::new(format!("mass {m}"), format!("mass {m:.0} kg")).change(move |s| {
                    for r in &mut s.robots {
                        r.mass = m;
                    }
                })
            }
            Choice::CoarseStep => {
                let (dt, substeps) = (Choice::COARSE_DT, Choice::COARSE_SUBSTEPS);
                let label = format!("dt {dt} s, {substeps} substep{}", if substeps == 1 { "" } else { "s" });
                Edit::new(format!("dt {dt}, substeps {substeps}"), label).change(move |s| {
                    s.dt = dt;
                    s.substeps = substeps;
                })
            }
        }
    }

    /// A short column heading.
    pub fn label(self) -> String {
        self.edit().label
    }
}

/// The run of a paper scenario without its free robots: only the basic swarm's
/// first `core` robots.
fn without_free_robots(core: usize) -> Edit {
    Edit::new(format!("robots R1-R{core} only"), "without the free robots").change(move |s| {
        s.robots.truncate(core);
        s.name = format!("{} (without the free robots)", s.name);
    })
}

/// The backends, in the order of the report's columns.
pub const BACKENDS: [BackendKind; 2] = [BackendKind::Ideal, BackendKind::Rapier];

/// One `T` per choice and backend of a paper run ([`CHOICES`] x [`BACKENDS`]),
/// indexed by `(Choice, BackendKind)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunGrid<T> {
    /// Choice-major, in the order of [`CHOICES`] and [`BACKENDS`].
    cells: Vec<T>,
}

impl<T> RunGrid<T> {
    /// The position of `(choice, backend)` in choice-major order.
    fn slot(choice: Choice, backend: BackendKind) -> usize {
        let b = match backend {
            BackendKind::Ideal => 0,
            BackendKind::Rapier => 1,
        };
        choice as usize * BACKENDS.len() + b
    }

    /// The grid of `f(choice, backend)`, called in choice-major order.
    pub fn from_fn(mut f: impl FnMut(Choice, BackendKind) -> T) -> Self {
        let cells = CHOICES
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

    /// Every cell, in choice-major order.
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.cells.iter()
    }
}

impl<T> std::ops::Index<(Choice, BackendKind)> for RunGrid<T> {
    type Output = T;
    fn index(&self, (choice, backend): (Choice, BackendKind)) -> &T {
        &self.cells[Self::slot(choice, backend)]
    }
}

impl<T> std::ops::IndexMut<(Choice, BackendKind)> for RunGrid<T> {
    fn index_mut(&mut self, (choice, backend): (Choice, BackendKind)) -> &mut T {
        &mut self.cells[Self::slot(choice, backend)]
    }
}

/// One paper scenario in one choice on one backend.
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

impl Measured {
    /// The rows of `paper`'s table, measured on this run.
    pub fn rows(&self, paper: PaperRun) -> Vec<Row> {
        rows(
            paper,
            &Runs {
                scenario: &self.scenario,
                full: &self.full,
                summary: &self.summary,
                without: self.without.as_ref(),
            },
        )
    }
}

/// All runs of one paper scenario, one per choice and backend.
#[derive(Debug, Clone)]
pub struct PaperRuns {
    /// Which run of the paper.
    pub paper: PaperRun,
    /// The measured runs.
    pub runs: RunGrid<Measured>,
}

/// The directory the base run of `stem` on `kind` writes its outputs to, under `runs_dir`.
pub fn run_dir(runs_dir: &Path, stem: &str, kind: BackendKind) -> PathBuf {
    runs_dir.join(format!("{stem}-{kind}"))
}

/// Where a run is in the report: which paper run, under which choice, on
/// which backend, and whether without the free robots.
type At = (PaperRun, Choice, BackendKind, bool);

/// Runs everything (in parallel), with the scenario files read from `scenarios`.
/// The full base runs write their output files under `runs_dir` (see [`run_dir`]) if
/// given; `progress` hears of every run done, with its wall time.
pub fn run_all(
    scenarios: &Path,
    runs_dir: Option<&Path>,
    progress: Option<&(dyn Fn(&str) + Sync)>,
) -> Result<Vec<PaperRuns>> {
    let sources = PaperRun::ALL
        .iter()
        .map(|p| Source::file(scenarios, p.stem()))
        .collect::<Result<Vec<_>>>()?;
    let mut cases: Vec<Case<At>> = Vec::new();
    for (paper, source) in PaperRun::ALL.into_iter().zip(&sources) {
        let free_robots = paper.core() < source.scenario()?.robots.len();
        for choice in CHOICES {
            for backend in BACKENDS {
                let case = |without: bool, edit: Edit| Case {
                    at: (paper, choice, backend, without),
                    source,
                    edit,
                    backend,
                    seed: None,
                };
                if free_robots {
                    cases.push(case(true, choice.edit().then(&without_free_robots(paper.core()))));
                }
                cases.push(case(false, choice.edit()));
            }
        }
    }
    let opts = kit::Options { jobs: None, progress };
    let done = kit::run(&cases, &opts, |case, scenario| {
        let (paper, choice, backend, without) = case.at;
        let out = match (choice, without, runs_dir) {
            (Choice::Base, false, Some(dir)) => Some(run_dir(dir, paper.stem(), backend)),
            _ => None,
        };
        let (measures, summary) = measure(case.builder(scenario), scenario, paper.core(), out.as_deref())?;
        Ok((scenario.clone(), measures, summary))
    })?;
    // Into the report's grid: the full runs, then the runs without the free robots beside them.
    let mut cells: HashMap<(PaperRun, Choice, BackendKind), Measured> = HashMap::new();
    let mut without: HashMap<(PaperRun, Choice, BackendKind), Measures> = HashMap::new();
    for (case, (scenario, full, summary)) in cases.iter().zip(done) {
        let (paper, choice, backend, is_without) = case.at;
        if is_without {
            without.insert((paper, choice, backend), full);
        } else {
            let m = Measured {
                scenario,
                full,
                summary,
                without: None,
            };
            cells.insert((paper, choice, backend), m);
        }
    }
    for (key, m) in &mut cells {
        m.without = without.remove(key);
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
    fn the_grid_is_indexed_by_choice_and_backend() {
        // CHOICES lists the choices in declaration order: `choice as usize` is its position.
        for (i, v) in CHOICES.iter().enumerate() {
            assert_eq!(*v as usize, i);
        }
        let g = RunGrid::from_fn(|v, b| format!("{} on {b}", v.label()));
        assert_eq!(g.values().count(), CHOICES.len() * BACKENDS.len());
        assert_eq!(g[(Choice::Base, BackendKind::Ideal)], "base on ideal");
        assert_eq!(g[(Choice::Base, BackendKind::Rapier)], "base on rapier");
        assert_eq!(
            g[(Choice::CoarseStep, BackendKind::Rapier)],
            "dt 0.05 s, 1 substep on rapier"
        );
        assert_eq!(g[(Choice::Heavy, BackendKind::Ideal)], "mass 10 kg on ideal");
        // Choice-major, as the report reads them.
        let order: Vec<&str> = g.values().map(String::as_str).take(3).collect();
        assert_eq!(order, ["base on ideal", "base on rapier", "far field printed on ideal"]);
        let lengths = g.map(String::len);
        assert_eq!(lengths[(Choice::Base, BackendKind::Ideal)], 13);
    }
}
