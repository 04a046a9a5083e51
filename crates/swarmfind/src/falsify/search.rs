//! The search: CMA-ES (the `cmaes` crate) with IPOP restarts over the unit box,
//! each generation's runs in parallel; uniform random sampling at the same
//! budget to compare with; and the shrink of a found contact toward the base.
//!
//! Determinism: CMA-ES draws from its own seeded generator and the crate
//! evaluates a generation in parallel but keeps its order, so the search only
//! depends on the seed; each generation's runs are recorded sorted by their
//! point, and random draws come in batches of a fixed size, so neither the
//! history nor the result depends on the number of jobs. The shrink runs one
//! run after another.

use std::sync::Mutex;
use std::time::Instant;

use cmaes::{CMAESOptions, DVector};
use rand::Rng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use toml::Value;

use super::spec::{Domain, Falsification, first_population};
use crate::backend::BackendKind;
use crate::error::{Error, Result};

/// Which part of a falsification ran a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// CMA-ES.
    Optimiser,
    /// Uniform random sampling (`--compare-random`).
    Random,
    /// The shrink of a found contact toward the base values.
    Shrink,
}

impl Phase {
    /// `"optimiser"`, `"random"`, `"shrink"` as in `history.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Optimiser => "optimiser",
            Phase::Random => "random",
            Phase::Shrink => "shrink",
        }
    }
}

/// One run of a falsification.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Which part ran it.
    pub phase: Phase,
    /// Its number within its phase, from 1.
    pub run: usize,
    /// The point in the unit box.
    pub point: Vec<f64>,
    /// The scenario values, one per dimension.
    pub values: Vec<Value>,
    /// The objective (`INFINITY` when the scenario was not valid).
    pub objective: f64,
    /// `summary.json`'s `min_robot_distance`.
    pub min_robot_distance: Option<f64>,
    /// `summary.json`'s `min_obstacle_distance`.
    pub min_obstacle_distance: Option<f64>,
    /// `summary.json`'s `status`, or why the scenario was not valid.
    pub status: String,
}

impl Evaluation {
    /// Whether the run is a contact: a negative objective.
    pub fn contact(&self) -> bool {
        self.objective < 0.0
    }
}

/// How far a falsification has got, for progress bars.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FalsifyProgress {
    /// The phase running.
    pub phase: Phase,
    /// Runs of this phase done.
    pub done: usize,
    /// Runs this phase may take (the budget; the shrink's limit).
    pub total: usize,
    /// The smallest objective of this phase so far.
    pub best: f64,
}

/// Options of [`search`].
#[derive(Default)]
pub struct SearchOptions<'a> {
    /// The backend, overriding the file's (default: rapier, as for `swarmfind run`).
    pub backend: Option<BackendKind>,
    /// Runs at once (`None`: the number of cores).
    pub jobs: Option<usize>,
    /// Spend the whole budget even after a contact.
    pub full: bool,
    /// Also sample the same budget uniformly at random.
    pub compare_random: bool,
    /// Leave a found contact as found.
    pub no_shrink: bool,
    /// Called after every run.
    pub progress: Option<&'a (dyn Fn(FalsifyProgress) + Sync)>,
}

/// What a falsification found.
#[derive(Debug, Clone)]
pub struct Falsified {
    /// The backend every run used.
    pub backend: BackendKind,
    /// Every run, in order: the optimiser's, the random ones, the shrink's.
    pub history: Vec<Evaluation>,
    /// The optimiser's run with the smallest objective (the first of equals).
    pub worst: Evaluation,
    /// The found contact moved toward the base values, if a contact was found.
    pub shrunk: Option<Evaluation>,
    /// The random run with the smallest objective, with `compare_random`.
    pub random_worst: Option<Evaluation>,
    /// Wall-clock time, s.
    pub seconds: f64,
}

impl Falsified {
    /// Whether the optimiser found a contact.
    pub fn contact(&self) -> bool {
        self.worst.contact()
    }

    /// Runs of `phase`.
    pub fn runs(&self, phase: Phase) -> usize {
        self.history.iter().filter(|e| e.phase == phase).count()
    }

    /// The counterexample to hand back: the shrunk contact, else the worst run.
    pub fn counterexample(&self) -> &Evaluation {
        self.shrunk.as_ref().unwrap_or(&self.worst)
    }
}

/// The weight of the optimiser's penalty for a point outside the unit box, per
/// unit of squared distance to it (in the objective's metres); the run itself
/// takes the closest point of the box.
const OUTSIDE_PENALTY: f64 = 100.0;
/// Random draws are run in batches of this many, whatever the number of jobs.
const RANDOM_BATCH: usize = 16;
/// Halvings of the distance to the base value per shrunk coordinate.
const SHRINK_HALVINGS: usize = 4;
/// Passes of the shrink over the coordinates.
const SHRINK_PASSES: usize = 2;
/// The stream of the restarts' draws and of the random sampling.
const STREAM_RESTARTS: u128 = 0x5f1_0001;
const STREAM_RANDOM: u128 = 0x5f1_0002;

impl Falsification {
    /// Runs the scenario at `point` of the unit box (clamped into it) on `backend`.
    pub fn evaluate(&self, backend: BackendKind, point: &[f64]) -> Evaluation {
        evaluate(
            self,
            backend,
            point,
            &format!("{} (a point of {})", self.base_name, self.file.display()),
        )
    }
}

/// Runs the scenario at `point` (clamped into the box); `label` names it in errors.
fn evaluate(f: &Falsification, backend: BackendKind, point: &[f64], label: &str) -> Evaluation {
    let point: Vec<f64> = point
        .iter()
        .map(|&x| if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) })
        .collect();
    let values = f.values_at(&point);
    let mut e = Evaluation {
        phase: Phase::Optimiser,
        run: 0,
        point,
        values,
        objective: f64::INFINITY,
        min_robot_distance: None,
        min_obstacle_distance: None,
        status: String::new(),
    };
    let scenario = match f.scenario(&e.values, label) {
        Ok(s) => s,
        Err(err) => {
            e.status = err.to_string();
            return e;
        }
    };
    let outcome = crate::sim::Run::builder(&scenario)
        .backend_kind(backend)
        .start()
        .and_then(|run| run.run_to_end());
    match outcome {
        Ok(o) => {
            e.objective = f.objective.value(&scenario, &o.summary);
            if e.objective.is_nan() {
                e.objective = f64::INFINITY;
            }
            e.min_robot_distance = o.summary.min_robot_distance;
            e.min_obstacle_distance = o.summary.min_obstacle_distance;
            e.status = o.summary.status;
        }
        Err(err) => e.status = err.to_string(),
    }
    e
}

/// The optimiser's objective: a run per point, recorded.
struct Runs<'a> {
    f: &'a Falsification,
    backend: BackendKind,
    label: String,
    done: Mutex<Vec<Evaluation>>,
}

impl Runs<'_> {
    fn value(&self, x: &DVector<f64>) -> f64 {
        let outside: f64 = x.iter().map(|&v| (v - v.clamp(0.0, 1.0)).powi(2)).sum();
        let e = evaluate(self.f, self.backend, x.as_slice(), &self.label);
        let value = e.objective + OUTSIDE_PENALTY * outside;
        if let Ok(mut done) = self.done.lock() {
            done.push(e);
        }
        value
    }
}

/// Adds the runs of one batch to `history` in a fixed order, numbered from `phase`'s count.
fn record(history: &mut Vec<Evaluation>, mut batch: Vec<Evaluation>, phase: Phase, progress: &dyn Fn(&[Evaluation])) {
    batch.sort_by(|a, b| {
        a.point
            .iter()
            .zip(&b.point)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for mut e in batch {
        e.phase = phase;
        e.run = history.iter().filter(|h| h.phase == phase).count() + 1;
        history.push(e);
        progress(history);
    }
}

fn best_of(history: &[Evaluation], phase: Phase) -> Option<&Evaluation> {
    history
        .iter()
        .filter(|e| e.phase == phase)
        .fold(None, |best: Option<&Evaluation>, e| match best {
            Some(b) if b.objective <= e.objective => Some(b),
            _ => Some(e),
        })
}

/// Runs the falsification `f`: the optimiser, then (with `compare_random`) the
/// random sampling, then the shrink of a found contact. Writes nothing.
pub fn search(f: &Falsification, opts: &SearchOptions) -> Result<Falsified> {
    let started = Instant::now();
    let backend = opts.backend.or(f.backend).unwrap_or(BackendKind::Rapier);
    let d = f.dimensions.len();
    let pool = crate::threads::pool(opts.jobs.unwrap_or(0))?;
    let tell = |phase: Phase, total: usize| {
        move |h: &[Evaluation]| {
            if let Some(p) = opts.progress {
                let best = best_of(h, phase).map_or(f64::INFINITY, |e| e.objective);
                let done = h.iter().filter(|e| e.phase == phase).count();
                p(FalsifyProgress {
                    phase,
                    done,
                    total,
                    best,
                });
            }
        }
    };
    let mut history: Vec<Evaluation> = Vec::new();

    // The optimiser: CMA-ES from the middle of the box, then IPOP restarts from
    // random points with twice the population each time.
    let runs = Runs {
        f,
        backend,
        label: format!("{} (a point of the search)", f.base_name),
        done: Mutex::new(Vec::new()),
    };
    let mut rng = Pcg64::new(u128::from(f.seed), STREAM_RESTARTS);
    let progress = tell(Phase::Optimiser, f.budget);
    pool.install(|| -> Result<()> {
        let mut population = first_population(d);
        let mut restart = 0;
        'search: loop {
            if history.len() + population > f.budget {
                break;
            }
            let mean: Vec<f64> = if restart == 0 {
                vec![0.5; d]
            } else {
                (0..d).map(|_| rng.random::<f64>()).collect()
            };
            let mut cma = CMAESOptions::new(mean, 0.3)
                .population_size(population)
                .seed(rng.random::<u64>())
                .build(|x: &DVector<f64>| runs.value(x))
                .map_err(|e| Error::Optimiser {
                    message: format!("CMA-ES refused its options: {e:?}"),
                })?;
            loop {
                if history.len() + population > f.budget {
                    break 'search;
                }
                let end = cma.next_parallel();
                let batch = std::mem::take(&mut *runs.done.lock().map_err(|_| Error::Optimiser {
                    message: "a run of the search panicked".into(),
                })?);
                let contact = batch.iter().any(Evaluation::contact);
                record(&mut history, batch, Phase::Optimiser, &progress);
                if contact && !opts.full {
                    break 'search;
                }
                if end.is_some() {
                    break;
                }
            }
            restart += 1;
            population *= 2;
        }
        Ok(())
    })?;
    let Some(worst) = best_of(&history, Phase::Optimiser).cloned() else {
        return Err(Error::Optimiser {
            message: format!(
                "a budget of {} runs is smaller than CMA-ES's first population of {} for {d} dimensions",
                f.budget,
                first_population(d)
            ),
        });
    };

    // Random sampling at the same budget.
    let mut random_worst = None;
    if opts.compare_random {
        let mut rng = Pcg64::new(u128::from(f.seed), STREAM_RANDOM);
        let progress = tell(Phase::Random, f.budget);
        let mut left = f.budget;
        while left > 0 {
            let n = left.min(RANDOM_BATCH);
            let points: Vec<Vec<f64>> = (0..n).map(|_| (0..d).map(|_| rng.random::<f64>()).collect()).collect();
            let label = format!("{} (a random point)", f.base_name);
            let batch: Vec<Evaluation> =
                pool.install(|| points.par_iter().map(|p| evaluate(f, backend, p, &label)).collect());
            let contact = batch.iter().any(Evaluation::contact);
            record(&mut history, batch, Phase::Random, &progress);
            left -= n;
            if contact && !opts.full {
                break;
            }
        }
        random_worst = best_of(&history, Phase::Random).cloned();
    }

    let shrunk = if worst.contact() && !opts.no_shrink {
        let limit = SHRINK_PASSES * d * (SHRINK_HALVINGS + 1);
        Some(shrink(
            f,
            backend,
            &worst,
            limit,
            &mut history,
            &tell(Phase::Shrink, limit),
        ))
    } else {
        None
    };
    Ok(Falsified {
        backend,
        history,
        worst,
        shrunk,
        random_worst,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Moves the contact `found` toward the base values, one coordinate at a time,
/// keeping every move that stays a contact: first the whole way to the base
/// value, else the closest of a few halvings of the way; over the coordinates
/// twice, in at most `limit` runs.
fn shrink(
    f: &Falsification,
    backend: BackendKind,
    found: &Evaluation,
    limit: usize,
    history: &mut Vec<Evaluation>,
    progress: &dyn Fn(&[Evaluation]),
) -> Evaluation {
    let label = format!("{} (a shrink of the contact)", f.base_name);
    let target = f.base_point(&found.point);
    let mut best = found.clone();
    let mut runs = 0;
    let mut try_point = |point: Vec<f64>, history: &mut Vec<Evaluation>| -> Option<Evaluation> {
        if runs >= limit {
            return None;
        }
        runs += 1;
        record(
            history,
            vec![evaluate(f, backend, &point, &label)],
            Phase::Shrink,
            progress,
        );
        history.last().filter(|e| e.contact()).cloned()
    };
    for _ in 0..SHRINK_PASSES {
        let mut moved = false;
        for (k, dim) in f.dimensions.iter().enumerate() {
            if best.values[k] == f.values_at(&target)[k] {
                continue;
            }
            let mut whole = best.point.clone();
            whole[k] = target[k];
            if let Some(e) = try_point(whole, history) {
                best = e;
                moved = true;
                continue;
            }
            if matches!(dim.domain, Domain::Choice(_)) {
                continue;
            }
            // The base value is no contact, the current one is: halve the way.
            let (mut lo, mut hi) = (target[k], best.point[k]);
            for _ in 0..SHRINK_HALVINGS {
                let mid = 0.5 * (lo + hi);
                let mut p = best.point.clone();
                p[k] = mid;
                if f.values_at(&p)[k] == best.values[k] {
                    lo = mid;
                    continue;
                }
                match try_point(p, history) {
                    Some(e) => {
                        best = e;
                        hi = mid;
                        moved = true;
                    }
                    None => lo = mid,
                }
            }
        }
        if !moved {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_populations_follow_the_usual_rule() {
        assert_eq!(first_population(1), 4);
        assert_eq!(first_population(6), 9);
        assert_eq!(first_population(12), 11);
    }

    #[test]
    fn batches_are_recorded_in_point_order_and_numbered() {
        let e = |x: f64, o: f64| Evaluation {
            phase: Phase::Optimiser,
            run: 0,
            point: vec![x, 0.5],
            values: vec![],
            objective: o,
            min_robot_distance: None,
            min_obstacle_distance: None,
            status: "ok".into(),
        };
        let mut h = Vec::new();
        record(&mut h, vec![e(0.7, 1.0), e(0.2, -1.0)], Phase::Random, &|_| {});
        record(&mut h, vec![e(0.1, 3.0)], Phase::Random, &|_| {});
        let seen: Vec<(f64, usize)> = h.iter().map(|x| (x.point[0], x.run)).collect();
        assert_eq!(seen, [(0.2, 1), (0.7, 2), (0.1, 3)]);
        assert_eq!(best_of(&h, Phase::Random).unwrap().objective, -1.0);
        assert!(best_of(&h, Phase::Shrink).is_none());
        assert!(h[0].contact() && !h[1].contact());
    }
}
