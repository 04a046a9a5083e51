//! A small sweep base and helpers shared by the sweep tests.

use std::path::{Path, PathBuf};

use swarmfind::backend::BackendKind;
use swarmfind::sweep::{self, Shard, Sweep, SweepOptions, SweepReport};

/// A small scenario: four robots (jittered, so that the seed matters; the fourth
/// starts apart and joins in some runs), one obstacle, 30 s.
pub const BASE: &str = r#"
name = "sweep test"
duration = 30.0
dt = 0.05
record_every = 1.0
seed = 0
initial_jitter = 2.0
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [18.0, 0.0]
[[robots]]
position = [0.0, 18.0]
[[robots]]
position = [32.0, 12.0]
[[obstacles]]
shape = "circle"
center = [40.0, 40.0]
radius = 2.0
[target]
kind = "linear"
p0 = [70.0, 70.0]
velocity = [0.3, -0.2]
"#;

/// A temporary directory holding `base.toml` ([`BASE`]) and `sweep.toml` (`sweep`).
pub fn setup(sweep: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("base.toml"), BASE).unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(&file, sweep).unwrap();
    (dir, file)
}

/// Runs the sweep file (or one shard of it) on the ideal backend, two at a time.
pub fn run(file: &Path, out: &Path, shard: Option<Shard>) -> SweepReport {
    let s = Sweep::from_file(file).unwrap();
    sweep::run(
        &s,
        SweepOptions {
            out_dir: out,
            shard,
            jobs: Some(2),
            keep_runs: false,
            backend: Some(BackendKind::Ideal),
            allow_large: false,
            progress: None,
            checkpoint_every: None,
            interrupt: None,
        },
    )
    .unwrap()
}
