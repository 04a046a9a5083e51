//! Running a sweep (or one shard of it) in parallel, resuming where an earlier attempt stopped.
//!
//! `DIR/sweep.json` names the sweep (its fingerprint) and the shard; each run
//! has `DIR/runs/<id>/` with `run.json` (which run of which sweep), the
//! generated `scenario.toml` and `summary.json` (with `keep_runs`, every output
//! of `swarmfind run`). A run whose `run.json` matches and whose `summary.json`
//! is there is done and is not run again; one with a `checkpoint` there instead
//! was interrupted (or killed) in flight, and resumes from it.
//! `DIR/sweep.csv` is written at the end.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::aggregate;
use super::manifest::Manifest;
use super::spec::{RunPoint, Shard, Sweep};
use super::table::{Row, Table};
use crate::backend::BackendKind;
use crate::error::{Error, Result, StopReason};
use crate::record::{Summary, atomic};
use crate::scenario::{RecordFormat, Scenario};
use crate::sim::{Checkpoint, Outcome, Run};

/// How far a sweep has got, for progress bars.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepProgress {
    /// Runs finished (executed or skipped).
    pub done: usize,
    /// Runs in this sweep or shard.
    pub total: usize,
    /// Runs simulated now.
    pub executed: usize,
    /// Runs found complete from an earlier attempt.
    pub skipped: usize,
    /// Runs whose status is not `ok`.
    pub failed: usize,
}

/// Options of [`run`].
pub struct SweepOptions<'a> {
    /// The output directory.
    pub out_dir: &'a Path,
    /// Run only this shard (`None`: every run).
    pub shard: Option<Shard>,
    /// Runs at once (`None`: the number of cores).
    pub jobs: Option<usize>,
    /// Keep every run's full outputs (trajectory, metrics, contacts), not only its summary.
    pub keep_runs: bool,
    /// The backend, overriding the sweep file's (default: rapier, as for `swarmfind run`).
    pub backend: Option<BackendKind>,
    /// Take on more than [`super::limits::DEFAULT_MAX_RUNS`] runs (`--allow-large`).
    pub allow_large: bool,
    /// Called after every run.
    pub progress: Option<&'a (dyn Fn(SweepProgress) + Sync)>,
    /// Every run writes `runs/<id>/checkpoint` every this many simulated
    /// seconds (`None`: only when interrupted), so that a sweep killed outright
    /// resumes its runs in flight from there.
    pub checkpoint_every: Option<f64>,
    /// Once set, every run in flight stops after its step and writes its
    /// checkpoint, no run starts, and [`run`] returns [`Error::Interrupted`];
    /// the same sweep run again resumes them ([`crate::sim::RunBuilder::interrupt`]).
    pub interrupt: Option<&'a AtomicBool>,
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The backend every run used.
    pub backend: BackendKind,
    /// The sweep's fingerprint (as in `sweep.json`).
    pub fingerprint: String,
    /// The shard run, if any.
    pub shard: Option<Shard>,
    /// Runs simulated by this call.
    pub executed: usize,
    /// Runs skipped because an earlier attempt had completed them.
    pub skipped: usize,
    /// Runs resumed from the checkpoint an earlier, interrupted attempt left
    /// (counted in `executed` too).
    pub resumed: usize,
    /// Rows whose status is not `ok`.
    pub failed: usize,
    /// The table written to `sweep.csv`.
    pub table: Table,
}

/// `runs/<id>/run.json`: which run of which sweep a run directory holds.
#[derive(Debug, Serialize, Deserialize)]
struct RunRecord {
    fingerprint: String,
    run_id: usize,
    seed: u64,
    label: String,
    grid: Vec<[String; 2]>,
}

struct Ctx<'s> {
    sweep: &'s Sweep,
    backend: BackendKind,
    fingerprint: String,
    runs_dir: PathBuf,
    keep_runs: bool,
    checkpoint_every: Option<f64>,
    interrupt: Option<&'s AtomicBool>,
}

impl Ctx<'_> {
    fn interrupted(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// How a run of the sweep came to its row.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Done {
    /// An earlier attempt had completed it.
    Skipped,
    /// Run from its start.
    Executed,
    /// Run on from an earlier attempt's checkpoint.
    Resumed,
}

/// Whether `dir/run.json` says the directory holds run `point` of this sweep.
fn holds(ctx: &Ctx, dir: &Path, point: &RunPoint) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join("run.json")) else {
        return false;
    };
    serde_json::from_str::<RunRecord>(&text)
        .is_ok_and(|rec| rec.fingerprint == ctx.fingerprint && rec.run_id == point.id && rec.seed == point.seed)
}

/// The summary of run `point` if an earlier attempt completed it.
fn completed(ctx: &Ctx, dir: &Path, point: &RunPoint) -> Option<Summary> {
    if !holds(ctx, dir, point) {
        return None;
    }
    // Kept runs: the trajectory in any `record_format` (an MCAP run's is in run.mcap).
    let recorded = |f: &RecordFormat| f.trajectory_file().is_some_and(|name| dir.join(name).is_file());
    if ctx.keep_runs && !RecordFormat::all().iter().any(recorded) {
        return None;
    }
    let s = Summary::read(&dir.join("summary.json")).ok()?;
    (s.seed == point.seed && s.stop_reason != StopReason::Interrupted).then_some(s)
}

/// The checkpoint an earlier attempt left of run `point`, if it reads.
fn left_checkpoint(ctx: &Ctx, dir: &Path, point: &RunPoint) -> Option<Checkpoint> {
    let path = dir.join("checkpoint");
    (holds(ctx, dir, point) && path.is_file())
        .then(|| Checkpoint::read(&path).ok())
        .flatten()
}

/// Runs `scenario` into `dir`, from `resume` if it fits (else from its start).
fn simulate(ctx: &Ctx, scenario: &Scenario, dir: &Path, resume: Option<Checkpoint>) -> (Result<Outcome>, Done) {
    let builder = || {
        let mut b = Run::builder(scenario)
            .backend_kind(ctx.backend)
            .checkpoint_file(dir.join("checkpoint"));
        if ctx.keep_runs {
            b = b.out_dir(dir);
        }
        if let Some(every) = ctx.checkpoint_every {
            b = b.checkpoint_every(every);
        }
        if let Some(flag) = ctx.interrupt {
            b = b.interrupt(flag);
        }
        b
    };
    if let Some(c) = resume {
        // A checkpoint that does not fit (another `keep_runs`, a damaged run
        // directory) leaves the directory as it was: the run starts over.
        if let Ok(run) = builder().resume_from(c).start() {
            return (run.run_to_end(), Done::Resumed);
        }
    }
    (builder().start().and_then(Run::run_to_end), Done::Executed)
}

/// Runs (or skips) run `id`; `Ok(None)` if the sweep was interrupted before
/// the run was done. Only a failure to write the sweep's own files ends the
/// sweep; a failing run is a row with its status.
fn run_one(ctx: &Ctx, id: usize) -> Result<Option<(Row, Done)>> {
    let point = ctx.sweep.point(id);
    let cells = ctx.sweep.cells(&point);
    let dir = ctx.runs_dir.join(id.to_string());
    if let Some(s) = completed(ctx, &dir, &point) {
        return Ok(Some((Row::from_summary(id, point.seed, cells, &s), Done::Skipped)));
    }
    if ctx.interrupted() {
        return Ok(None);
    }
    let resume = left_checkpoint(ctx, &dir, &point);
    if resume.is_none() {
        // Not when resuming: the hidden files of a killed run are what it takes up.
        atomic::prepare_dir(&dir)?;
    }
    // A summary left by another sweep must not pass for this run's if we stop half-way.
    let summary_path = dir.join("summary.json");
    if summary_path.exists() {
        std::fs::remove_file(&summary_path).map_err(|source| Error::write(&summary_path, source))?;
    }
    let label = ctx.sweep.label(&point);
    let record = RunRecord {
        fingerprint: ctx.fingerprint.clone(),
        run_id: id,
        seed: point.seed,
        label,
        grid: ctx
            .sweep
            .keys()
            .into_iter()
            .zip(cells.iter().cloned())
            .map(|(k, v)| [k, v])
            .collect(),
    };
    crate::record::json::write(&dir.join("run.json"), &record)?;
    atomic::write(&dir.join("scenario.toml"), ctx.sweep.scenario_text(&point).as_bytes())?;
    let scenario = match ctx.sweep.scenario(&point) {
        Ok(s) => s,
        Err(e) => {
            return Ok(Some((
                Row::failed(id, point.seed, cells, &e.to_string()),
                Done::Executed,
            )));
        }
    };
    let (outcome, done) = simulate(ctx, &scenario, &dir, resume);
    let row = match outcome {
        Ok(o) if o.stop == StopReason::Interrupted => return Ok(None),
        Ok(o) => {
            if !ctx.keep_runs {
                o.summary.write(&summary_path)?;
            }
            Row::from_summary(id, point.seed, cells, &o.summary)
        }
        Err(e @ (Error::Write { .. } | Error::Csv { .. })) => return Err(e),
        Err(e) => Row::failed(id, point.seed, cells, &e.to_string()),
    };
    // The run is done: its row stands for it from now on.
    let checkpoint = dir.join("checkpoint");
    if checkpoint.exists() {
        std::fs::remove_file(&checkpoint).map_err(|source| Error::write(&checkpoint, source))?;
    }
    Ok(Some((row, done)))
}

/// Checks that `out` holds nothing or this same sweep and shard, then writes its `sweep.json`.
fn claim_dir(out: &Path, manifest: &Manifest) -> Result<()> {
    let path = out.join("sweep.json");
    if path.exists() {
        let old = Manifest::read(&path)?;
        if old.fingerprint != manifest.fingerprint {
            return Err(Error::bad_output(
                &path,
                format!(
                    "this directory holds another sweep (fingerprint {}, sweep file {}, base {}, backend {}), \
                     not this one (fingerprint {}); give another --out, or remove the directory to start over",
                    old.fingerprint, old.sweep_file, old.base, old.backend, manifest.fingerprint
                ),
            ));
        }
        if old.shard != manifest.shard {
            return Err(Error::bad_output(
                &path,
                format!(
                    "this directory holds {} of this sweep, not {}; give every shard its own --out",
                    old.describe_shard(),
                    manifest.describe_shard()
                ),
            ));
        }
    } else {
        for name in ["sweep.csv", "runs"] {
            if out.join(name).exists() {
                return Err(Error::bad_output(
                    out.join(name),
                    "is there but sweep.json is not: this directory was not written by `swarmfind sweep`; \
                              give another --out",
                ));
            }
        }
    }
    atomic::prepare_dir(out)?;
    manifest.write(&path)
}

/// Runs `sweep` (or the shard `opts.shard` of it) into `opts.out_dir`, skipping
/// runs an earlier attempt completed, and writes `sweep.csv` (and, for a whole
/// sweep, `aggregate.csv`).
pub fn run(sweep: &Sweep, opts: SweepOptions) -> Result<SweepReport> {
    super::limits::check_size(sweep, opts.shard, opts.allow_large)?;
    let backend = opts.backend.or(sweep.backend).unwrap_or(BackendKind::Rapier);
    let manifest = Manifest::new(sweep, backend, opts.shard);
    claim_dir(opts.out_dir, &manifest)?;
    let runs_dir = opts.out_dir.join("runs");
    atomic::prepare_dir(&runs_dir)?;
    let ctx = Ctx {
        sweep,
        backend,
        fingerprint: manifest.fingerprint.clone(),
        runs_dir,
        keep_runs: opts.keep_runs,
        checkpoint_every: opts.checkpoint_every,
        interrupt: opts.interrupt,
    };
    let ids: Vec<usize> = (0..sweep.len())
        .filter(|&id| opts.shard.is_none_or(|s| s.holds(id)))
        .collect();
    let total = ids.len();
    let (done, executed, skipped, resumed, failed) = (
        AtomicUsize::new(0),
        AtomicUsize::new(0),
        AtomicUsize::new(0),
        AtomicUsize::new(0),
        AtomicUsize::new(0),
    );
    let pool = crate::threads::pool(opts.jobs.unwrap_or(0))?;
    let rows: Vec<Option<Row>> = pool.install(|| {
        ids.par_iter()
            .map(|&id| {
                let Some((row, how)) = run_one(&ctx, id)? else {
                    return Ok(None);
                };
                match how {
                    Done::Skipped => skipped.fetch_add(1, Ordering::Relaxed),
                    Done::Executed => executed.fetch_add(1, Ordering::Relaxed),
                    Done::Resumed => {
                        resumed.fetch_add(1, Ordering::Relaxed);
                        executed.fetch_add(1, Ordering::Relaxed)
                    }
                };
                if !row.is_ok() {
                    failed.fetch_add(1, Ordering::Relaxed);
                }
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(p) = opts.progress {
                    p(SweepProgress {
                        done: d,
                        total,
                        executed: executed.load(Ordering::Relaxed),
                        skipped: skipped.load(Ordering::Relaxed),
                        failed: failed.load(Ordering::Relaxed),
                    });
                }
                Ok(Some(row))
            })
            .collect::<Result<Vec<Option<Row>>>>()
    })?;
    let left = rows.iter().filter(|r| r.is_none()).count();
    if left > 0 {
        let saved = ids
            .iter()
            .filter(|&&id| ctx.runs_dir.join(id.to_string()).join("checkpoint").is_file())
            .count();
        return Err(Error::Interrupted {
            message: format!(
                "{} of {total} runs done, {left} not: {saved} of those saved a checkpoint to resume from \
                 (runs/<id>/checkpoint); run the same sweep into {} again to go on",
                total - left,
                opts.out_dir.display()
            ),
        });
    }
    let table = Table::new(sweep.keys(), rows.into_iter().flatten().collect());
    table.write(&opts.out_dir.join("sweep.csv"))?;
    if opts.shard.is_none() {
        aggregate::write(
            &opts.out_dir.join("aggregate.csv"),
            &table,
            &aggregate::compute(&manifest, &table),
        )?;
    }
    Ok(SweepReport {
        backend,
        fingerprint: manifest.fingerprint,
        shard: opts.shard,
        executed: executed.into_inner(),
        skipped: skipped.into_inner(),
        resumed: resumed.into_inner(),
        failed: failed.into_inner(),
        table,
    })
}
