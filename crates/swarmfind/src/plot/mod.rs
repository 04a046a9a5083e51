//! Figures from a run's output files (`swarmfind plot DIR`), as SVG and PNG in `DIR/figures/`.
//!
//! - `distances`: distance between pairs of robots over time, lines at `r0` and `r_alpha`
//!   (the paper's Figs. 6 and 8);
//! - `trajectories`: robot paths, target path, obstacles with their `r_beta` rings, the
//!   final links and where each robot became a member (Figs. 7, 9 and 10);
//! - `membership`: member count and a free/member timeline per robot;
//! - `compare` (for a `swarmfind compare` directory): per-robot deviation between backends;
//! - `sweep-<key>` (for a whole sweep, unsharded or merged): every metric against each grid
//!   key, the mean over seeds with its min-to-max spread, one panel per metric (`sweep`
//!   for a sweep without grid keys);
//! - the robustness report's figures (`swarmfind robustness`, docs/robustness/): the
//!   fraction of runs holding each claim and the closest approach against the level of
//!   one imperfection.
//!
//! Large swarms are thinned (at most 50 robot paths, 45 pair curves, 2000 points per
//! curve); each figure says so in its legend notes. In the SVG files the series of
//! robots carry a class (`robot-path`, `pair-distance`, `member-span`, `final-position`,
//! `robot-deviation`), and so do the sweep figures' panels, means, mean lines and spreads
//! (`sweep-panel`, `sweep-mean`, `sweep-mean-line`, `sweep-spread`), so they can be styled
//! or counted.

mod compare;
mod distances;
mod membership;
mod robustness;
mod style;
mod sweep;
mod trajectories;

pub use compare::{Compare, Deviation};
pub use distances::Distances;
pub use membership::Membership;
pub use robustness::{RobustnessFigure, RobustnessSeries};
pub use style::{Figure, TAGS, render};
pub use sweep::{PANELS, SweepFigure, file_stem, is_sweep_dir};
pub use trajectories::Trajectories;

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::record::atomic;
use crate::record::{COMPARE_RUNS, RunOutput, is_compare_dir};

/// Draws the figures of the run, `compare` or sweep output in `dir` into `dir/figures/`
/// and returns the files written (an SVG and a PNG per figure).
///
/// For a sweep directory (with a `sweep.json`) this draws one figure per grid key (see
/// [`plot_sweep`]).
///
/// For a `compare` directory (with `rapier/` and `ideal/` subdirectories) this draws
/// `dir/figures/compare.*` and the figures of each of the two runs into their own
/// `figures/` directories.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>> {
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
