//! Running a study: its cases (scenario x edit x backend, with a seed) on a
//! thread pool, with a line of progress per run.
//!
//! Like a sweep (`swarmfind::sweep`), a study is a grid run in a fixed order
//! (the first list varying slowest), each scenario built from its text and an
//! edit and run once; unlike a sweep it keeps in memory what the report
//! measures of each run (observers of its own, not only the summary) and
//! writes no run directories.

use std::collections::HashMap;

use rayon::prelude::*;

use super::edit::{Edit, Source};
use swarmfind::Result;
use swarmfind::backend::BackendKind;
use swarmfind::control::Controller;
use swarmfind::scenario::Scenario;
use swarmfind::sim::{Run, RunBuilder};

/// One run of a study: a scenario (`source`) under an edit, on a backend, with a seed.
#[derive(Debug, Clone)]
pub struct Case<'a, At> {
    /// Where the run belongs in the report (its table, row and column).
    pub at: At,
    /// The scenario.
    pub source: &'a Source,
    /// The edit it runs under.
    pub edit: Edit,
    /// The backend.
    pub backend: BackendKind,
    /// The run's seed, set on the parsed scenario (`None`: the scenario's own).
    pub seed: Option<u64>,
}

impl<At> Case<'_, At> {
    /// The scenario of the case: the source under the edit, with the seed.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut s = self.edit.scenario(self.source)?;
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        Ok(s)
    }

    /// The controller the case runs `scenario` (its own, [`Case::scenario`]) under.
    pub fn controller(&self, scenario: &Scenario) -> Box<dyn Controller> {
        self.edit.controller_of(scenario)
    }

    /// A run of `scenario` (the case's own) on the case's backend under its controller.
    pub fn builder<'s>(&self, scenario: &'s Scenario) -> RunBuilder<'s> {
        Run::builder(scenario)
            .backend_kind(self.backend)
            .controller(self.controller(scenario))
    }

    /// The case in a line: `paper_fig6_7 + olfati_saber, d = 20 m on rapier, seed 2`.
    pub fn describe(&self) -> String {
        let seed = self.seed.map_or(String::new(), |s| format!(", seed {s}"));
        let edit = if self.edit.label.is_empty() {
            String::new()
        } else {
            format!(" + {}", self.edit.label)
        };
        format!("{}{edit} on {}{seed}", self.source.name, self.backend)
    }
}

/// Where a case of [`grid`] is: indices into its sources and edits, and its backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Point {
    /// Into the sources.
    pub source: usize,
    /// Into the edits.
    pub edit: usize,
    /// The backend.
    pub backend: BackendKind,
}

/// Every case of `sources` x `edits` x `backends`, the sources varying slowest
/// and the backends fastest, each at its [`Point`], with the scenario's own seed.
pub fn grid<'a>(sources: &'a [Source], edits: &[Edit], backends: &[BackendKind]) -> Vec<Case<'a, Point>> {
    let mut cases = Vec::with_capacity(sources.len() * edits.len() * backends.len());
    for (s, source) in sources.iter().enumerate() {
        for (e, edit) in edits.iter().enumerate() {
            for &backend in backends {
                cases.push(Case {
                    at: Point {
                        source: s,
                        edit: e,
                        backend,
                    },
                    source,
                    edit: edit.clone(),
                    backend,
                    seed: None,
                });
            }
        }
    }
    cases
}

/// How [`run`] runs.
#[derive(Clone, Copy, Default)]
pub struct Options<'a> {
    /// Runs at once (`None`: the current thread pool's threads).
    pub jobs: Option<usize>,
    /// Called with a line per finished run: [`Case::describe`] and its wall time.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
}

/// What `measure` makes of every case, in the cases' order.
///
/// Every case's scenario is built first, so that a bad one stops the study
/// before anything runs. Cases of the same source, edit name, backend and seed
/// are the same run: each runs once. The runs start longest first (steps times
/// robots), so that parallel runs end together; none depends on another.
pub fn run<At, T>(
    cases: &[Case<'_, At>],
    opts: &Options,
    measure: impl Fn(&Case<'_, At>, &Scenario) -> Result<T> + Sync,
) -> Result<Vec<T>>
where
    At: Sync,
    T: Clone + Send,
{
    // One run per distinct case; `of[i]` is case i's run.
    let mut distinct: HashMap<(&str, &str, BackendKind, Option<u64>), usize> = HashMap::new();
    let mut firsts: Vec<usize> = Vec::new();
    let of: Vec<usize> = cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let key = (c.source.name.as_str(), c.edit.name.as_str(), c.backend, c.seed);
            *distinct.entry(key).or_insert_with(|| {
                firsts.push(i);
                firsts.len() - 1
            })
        })
        .collect();
    let work = || -> Result<Vec<T>> {
        let scenarios: Vec<Scenario> = firsts.par_iter().map(|&i| cases[i].scenario()).collect::<Result<_>>()?;
        let mut order: Vec<usize> = (0..firsts.len()).collect();
        order.sort_by_key(|&r| std::cmp::Reverse(scenarios[r].steps() * scenarios[r].total_robots() as u64));
        let mut done: Vec<(usize, T)> = order
            .into_par_iter()
            .map(|r| {
                let case = &cases[firsts[r]];
                let clock = std::time::Instant::now();
                let measured = measure(case, &scenarios[r])?;
                if let Some(p) = opts.progress {
                    p(&format!(
                        "{}: {:.2} s wall",
                        case.describe(),
                        clock.elapsed().as_secs_f64()
                    ));
                }
                Ok((r, measured))
            })
            .collect::<Result<_>>()?;
        done.sort_by_key(|(r, _)| *r);
        let runs: Vec<T> = done.into_iter().map(|(_, t)| t).collect();
        Ok(of.iter().map(|&r| runs[r].clone()).collect())
    };
    match opts.jobs {
        None => work(),
        Some(jobs) => swarmfind::threads::pool(jobs.max(1))?.install(work),
    }
}

/// When the first contact of `run` began, s (none yet: `None`).
pub fn first_contact(run: &Run) -> Option<f64> {
    run.sim()
        .backend()
        .contacts()
        .iter()
        .map(|c| c.t_start)
        .min_by(f64::total_cmp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    const TEXT: &str = "duration = 0.05\ndt = 0.01\n[[robots]]\nposition = [0.0, 0.0]\n\
                        [[robots]]\nposition = [5.0, 0.0]\n[target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n";

    #[test]
    fn a_grid_runs_in_order_and_each_distinct_case_once() {
        let sources = [Source::text("a", TEXT), Source::text("b", TEXT)];
        let half = Edit::new("half", "half").change(|s| *s = s.clone().with_duration(0.02));
        // Two names for no change: one run each source and backend.
        let edits = [Edit::none("as is"), Edit::none("as is too"), half];
        let backends = [BackendKind::Ideal, BackendKind::Rapier];
        let cases = grid(&sources, &edits, &backends);
        assert_eq!(cases.len(), 12);
        assert_eq!(
            (cases[1].at, cases[2].at),
            (
                Point {
                    source: 0,
                    edit: 0,
                    backend: BackendKind::Rapier
                },
                Point {
                    source: 0,
                    edit: 1,
                    backend: BackendKind::Ideal
                }
            )
        );
        let lines = Mutex::new(Vec::new());
        let tell = |line: &str| lines.lock().unwrap().push(line.to_string());
        let opts = Options {
            jobs: Some(2),
            progress: Some(&tell),
        };
        let steps = run(&cases, &opts, |case, s| {
            let out = case.builder(s).start()?.run_to_end()?;
            Ok((case.source.name.clone(), out.summary.steps, out.summary.backend))
        })
        .unwrap();
        assert_eq!(lines.lock().unwrap().len(), 8, "{:?}", lines.lock().unwrap());
        assert_eq!(steps[0], ("a".to_string(), 5, "ideal".to_string()));
        assert_eq!(steps[3], ("a".to_string(), 5, "rapier".to_string()));
        assert_eq!(steps[5], ("a".to_string(), 2, "rapier".to_string()));
        assert_eq!(steps[6].0, "b");
        assert_eq!(
            cases[11].describe(),
            "b + half on rapier",
            "{}",
            lines.lock().unwrap().join("\n")
        );
    }

    #[test]
    fn a_bad_scenario_stops_the_study_before_it_runs() {
        let sources = [Source::text("a", TEXT)];
        let bad = Edit::new("bad", "bad").set("dt", -1.0);
        let cases = grid(&sources, &[Edit::none(""), bad], &[BackendKind::Ideal]);
        let ran = Mutex::new(0);
        let e = run(&cases, &Options::default(), |_, _| {
            *ran.lock().unwrap() += 1;
            Ok(())
        })
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert_eq!(*ran.lock().unwrap(), 0);
    }
}
