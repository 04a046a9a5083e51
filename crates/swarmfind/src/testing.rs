//! Checks for a user's own `cargo test`: a scenario never makes two bodies touch,
//! over a list of seeds and under a falsification's search.
//!
//! ```no_run
//! use swarmfind::backend::BackendKind;
//! use swarmfind::scenario::Scenario;
//! use swarmfind::testing::{Vary, no_contact};
//!
//! # fn main() -> swarmfind::Result<()> {
//! let scenario = Scenario::from_file("scenarios/paper_fig8_9.toml".as_ref())?;
//! let vary = Vary::new().range("params.link.k3", 1.2, 2.4).range("initial_jitter", 0.0, 5.0);
//! no_contact(&scenario)
//!     .backend(BackendKind::Ideal)
//!     .seeds(0..1000)
//!     .falsify(vary, 200)
//!     .check(); // panics with the counterexample as TOML
//! # Ok(())
//! # }
//! ```

use std::path::PathBuf;

use rayon::prelude::*;
use toml::Value;

use crate::backend::BackendKind;
use crate::error::{Error, Result};
use crate::falsify::{Evaluation, Falsification, Falsified, Objective, SearchOptions, scenario_file, search};
use crate::scenario::Scenario;

/// The keys a no-contact check varies, as `[vary]` of a falsification file.
#[derive(Debug, Clone, Default)]
pub struct Vary {
    table: toml::Table,
}

impl Vary {
    /// Nothing varied yet.
    pub fn new() -> Self {
        Vary::default()
    }

    fn with(mut self, key: &str, entries: Vec<(&str, Value)>) -> Self {
        self.table.insert(
            key.to_string(),
            Value::Table(entries.into_iter().map(|(k, v)| (k.to_string(), v)).collect()),
        );
        self
    }

    /// The real scenario key `key` (a dotted key) from `min` to `max`.
    pub fn range(self, key: &str, min: f64, max: f64) -> Self {
        self.with(key, vec![("min", Value::Float(min)), ("max", Value::Float(max))])
    }

    /// The whole-number scenario key `key` (e.g. `seed`) from `min` to `max`.
    pub fn integers(self, key: &str, min: i64, max: i64) -> Self {
        self.with(key, vec![("min", Value::Integer(min)), ("max", Value::Integer(max))])
    }

    /// The vector key `key` (e.g. `robots[0].velocity`), each component in its range.
    pub fn vector(self, key: &str, min: &[f64], max: &[f64]) -> Self {
        let arr = |x: &[f64]| Value::Array(x.iter().map(|&v| Value::Float(v)).collect());
        self.with(key, vec![("min", arr(min)), ("max", arr(max))])
    }

    /// The key `key` as one of `values`.
    pub fn values(self, key: &str, values: impl IntoIterator<Item = Value>) -> Self {
        self.with(key, vec![("values", Value::Array(values.into_iter().collect()))])
    }
}

/// A no-contact check of one scenario (see [`no_contact`]).
#[derive(Debug, Clone)]
pub struct NoContact {
    source: Option<PathBuf>,
    backend: BackendKind,
    jobs: Option<usize>,
    objective: Objective,
    seeds: Vec<u64>,
    falsify: Option<(Vary, usize, u64)>,
}

/// What a passing no-contact check tried.
#[derive(Debug, Clone)]
pub struct NoContactReport {
    /// The smallest objective over the seeds (`INFINITY` without seeds).
    pub seeds_min: f64,
    /// The falsification's result, if one ran.
    pub falsified: Option<Falsified>,
}

/// A check that `scenario` makes no contact: on each of [`NoContact::seeds`], and
/// under the search of [`NoContact::falsify`]. The scenario must come from a file
/// ([`Scenario::from_file`]): the seeds and the varied keys are written into its TOML.
pub fn no_contact(scenario: &Scenario) -> NoContact {
    NoContact {
        source: scenario.source.clone(),
        backend: BackendKind::Rapier,
        jobs: None,
        objective: Objective::Clearance,
        seeds: Vec::new(),
        falsify: None,
    }
}

impl NoContact {
    /// Runs the scenario with each of these seeds.
    pub fn seeds(mut self, seeds: impl IntoIterator<Item = u64>) -> Self {
        self.seeds = seeds.into_iter().collect();
        self
    }

    /// The backend of every run (default rapier).
    pub fn backend(mut self, backend: BackendKind) -> Self {
        self.backend = backend;
        self
    }

    /// Runs at once (default: the number of cores).
    pub fn jobs(mut self, jobs: usize) -> Self {
        self.jobs = Some(jobs);
        self
    }

    /// What counts (default [`Objective::Clearance`]: any two bodies).
    pub fn objective(mut self, objective: Objective) -> Self {
        self.objective = objective;
        self
    }

    /// Then searches `vary` with the optimiser for `budget` runs (search seed 0).
    pub fn falsify(self, vary: Vary, budget: usize) -> Self {
        self.falsify_seeded(vary, budget, 0)
    }

    /// [`NoContact::falsify`] with the search's own seed.
    pub fn falsify_seeded(mut self, vary: Vary, budget: usize, seed: u64) -> Self {
        self.falsify = Some((vary, budget, seed));
        self
    }

    /// The falsification of `vary` (its file is `no_contact`, its base the scenario's file).
    fn falsification(&self, vary: &toml::Table, budget: usize, seed: u64) -> Result<Falsification> {
        let Some(source) = &self.source else {
            return Err(Error::NoScenarioFile {
                what: "testing::no_contact".into(),
            });
        };
        let base = std::path::absolute(source).map_err(|e| Error::read(source, e))?;
        let mut t = toml::Table::new();
        t.insert("base".into(), Value::String(base.display().to_string()));
        t.insert("budget".into(), Value::Integer(budget as i64));
        t.insert("seed".into(), Value::Integer(seed as i64));
        t.insert("objective".into(), Value::String(self.objective.name().into()));
        t.insert("vary".into(), Value::Table(vary.clone()));
        let text = toml::to_string(&t).expect("a TOML table always serializes");
        Falsification::from_toml(&text, "no_contact", std::path::Path::new(""))
    }

    /// Runs the check: `Err(Error::ContactFound)` with the counterexample at the
    /// first contact (the first seed in order, else the search's), or another error.
    pub fn run(&self) -> Result<NoContactReport> {
        let mut seeds_min = f64::INFINITY;
        if !self.seeds.is_empty() {
            let mut vary = toml::Table::new();
            let values = self.seeds.iter().map(|&s| Value::Integer(s as i64)).collect();
            vary.insert(
                "seed".into(),
                Value::Table([("values".to_string(), Value::Array(values))].into_iter().collect()),
            );
            let f = self.falsification(&vary, self.seeds.len().max(1), 0)?;
            let n = self.seeds.len();
            let pool = crate::threads::pool(self.jobs.unwrap_or(0))?;
            let runs: Vec<Evaluation> = pool.install(|| {
                (0..n)
                    .into_par_iter()
                    .map(|k| f.evaluate(self.backend, &[(k as f64 + 0.5) / n as f64]))
                    .collect()
            });
            if let Some(e) = runs.iter().find(|e| e.contact()) {
                return Err(Error::ContactFound {
                    what: format!("{} with seed {}", f.base.display(), e.values[0]),
                    objective: self.objective.name().into(),
                    value: e.objective,
                    scenario: f.scenario_text(&e.values),
                });
            }
            seeds_min = runs.iter().map(|e| e.objective).fold(f64::INFINITY, f64::min);
        }
        let mut falsified = None;
        if let Some((vary, budget, seed)) = &self.falsify {
            let f = self.falsification(&vary.table, *budget, *seed)?;
            let found = search(
                &f,
                &SearchOptions {
                    backend: Some(self.backend),
                    jobs: self.jobs,
                    ..SearchOptions::default()
                },
            )?;
            if found.contact() {
                let e = found.counterexample();
                return Err(Error::ContactFound {
                    what: format!(
                        "{} under a falsification of {} runs (seed {seed})",
                        f.base.display(),
                        found.history.len()
                    ),
                    objective: self.objective.name().into(),
                    value: e.objective,
                    scenario: scenario_file(&f, &found, e, "The contact"),
                });
            }
            falsified = Some(found);
        }
        Ok(NoContactReport { seeds_min, falsified })
    }

    /// [`NoContact::run`], panicking with the error's message (which holds the
    /// counterexample as TOML) when it fails: for a `#[test]`.
    pub fn check(&self) -> NoContactReport {
        match self.run() {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        }
    }
}
