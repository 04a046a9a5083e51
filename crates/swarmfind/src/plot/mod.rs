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
//! - [`frame`]: one instant drawn as RGB pixels (a learning environment's
//!   `render()`, an animation's frames); [`video`]: a run's frames as an
//!   animated GIF (`swarmfind video`);
//! - `convergence` (for a `swarmfind falsify` directory): the smallest objective so far
//!   against the runs, for the optimiser and for random sampling;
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
mod convergence;
mod dir;
mod distances;
pub mod frame;
mod membership;
mod robustness;
mod style;
mod sweep;
mod trajectories;
pub mod video;

pub use compare::{Compare, Deviation};
pub use convergence::{Convergence, plot_falsify};
pub use dir::{plot_dir, plot_run, plot_sweep};
pub use distances::Distances;
pub use membership::Membership;
pub use robustness::{RobustnessFigure, RobustnessSeries};
pub use style::{Figure, TAGS, render};
pub use sweep::{PANELS, SweepFigure, file_stem, is_sweep_dir};
pub use trajectories::Trajectories;
