//! Drawing every figure of an output directory: a run's, a `compare`'s or a sweep's.

use std::path::{Path, PathBuf};

use super::{Compare, Deviation, Distances, Membership, SweepFigure, Trajectories, is_sweep_dir, render};
use crate::error::Result;
use crate::record::atomic;
use crate::record::{COMPARE_RUNS, RunOutput, is_compare_dir};

/// Draws the figures of the run, `compare` or sweep output in `dir` into `dir/figures/`
/// and returns the files written (an SVG and a PNG per figure).
///
/// For a falsification directory (with `falsify.json`) this draws the convergence
/// figure ([`super::plot_falsify`]).
///
/// For a sweep directory (with a `sweep.json`) this draws one figure per grid key (see
/// [`plot_sweep`]).
///
/// For a `compare` directory (with `rapier/` and `ideal/` subdirectories) this draws
/// `dir/figures/compare.*` and the figures of each of the two runs into their own
/// `figures/` directories.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>> {
    if dir.join("falsify.json").is_file() && dir.join("history.csv").is_file() {
        return super::plot_falsify(dir);
    }
    if is_sweep_dir(dir) {
        return plot_sweep(dir);
    }
    if is_compare_dir(dir) {
        let [a, b] = COMPARE_RUNS.map(|name| dir.join(name));
        let (ra, rb) = (RunOutput::read(&a)?, RunOutput::read(&b)?);
        let dev = Deviation::between(COMPARE_RUNS, &ra, &rb)?;
        let out = dir.join("figures");
        atomic::prepare_dir(&out)?;
        let mut files = render(&Compare::new(&dev), &out)?;
        for run in [&ra, &rb] {
            files.extend(plot_run(run)?);
        }
        return Ok(files);
    }
    plot_run(&RunOutput::read(dir)?)
}

/// Draws `distances`, `trajectories` and `membership` of a loaded run into `run.dir/figures/`.
pub fn plot_run(run: &RunOutput) -> Result<Vec<PathBuf>> {
    let out = run.dir.join("figures");
    atomic::prepare_dir(&out)?;
    let mut files = render(&Distances::new(run), &out)?;
    files.extend(render(&Trajectories::new(run), &out)?);
    files.extend(render(&Membership::new(run), &out)?);
    Ok(files)
}

/// Draws the figures of the whole sweep in `dir` (`sweep.json` and `sweep.csv`, from an
/// unsharded sweep or a merge) into `dir/figures/`: `sweep-<key>` per grid key, or
/// `sweep` without grid keys. A lone shard is refused, as [`crate::sweep::aggregate::aggregate()`]
/// refuses it: merge the shards first.
pub fn plot_sweep(dir: &Path) -> Result<Vec<PathBuf>> {
    let (manifest, aggregates) = crate::sweep::aggregate::load(dir)?;
    let out = dir.join("figures");
    atomic::prepare_dir(&out)?;
    let mut files = Vec::new();
    for fig in SweepFigure::all(&manifest, &aggregates) {
        files.extend(render(&fig, &out)?);
    }
    Ok(files)
}
