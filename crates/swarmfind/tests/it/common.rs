//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use swarmfind::backend::BackendKind;

use swarmfind::scenario::Scenario;

use swarmfind::sim::{Outcome, Run};

/// Runs the same scenario-level test on both backends: `both_backends!(name, |kind| { ... })`
/// makes `name::rapier` and `name::ideal`.
#[macro_export]
macro_rules! both_backends {
    ($name:ident, $body:expr) => {
        mod $name {
            #[allow(unused_imports)]
            use super::*;

            #[test]
            fn rapier() {
                ($body)(swarmfind::backend::BackendKind::Rapier);
            }

            #[test]
            fn ideal() {
                ($body)(swarmfind::backend::BackendKind::Ideal);
            }
        }
    };
}

/// The repository's root (the workspace's, two levels above each crate).
pub fn root() -> PathBuf {
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    crate_dir.join("../..").canonicalize().expect("the workspace root")
}

/// A shipped scenario, by file stem.
pub fn scenario(stem: &str) -> Scenario {
    let path = root().join("scenarios").join(format!("{stem}.toml"));
    Scenario::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A scenario from TOML text.
pub fn scenario_text(text: &str) -> Scenario {
    Scenario::from_toml(text, "test.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh, empty directory for one test's outputs (unique within the process:
/// the tests of a crate share one binary).
pub fn temp_dir(name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("swarmfind-test-{}-{k}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Runs to the end without output files.
pub fn run(s: &Scenario, kind: BackendKind) -> Outcome {
    Run::builder(s).backend_kind(kind).run().expect("the run starts")
}

/// Runs into `dir`.
pub fn run_into(s: &Scenario, kind: BackendKind, dir: &Path) -> Outcome {
    Run::builder(s)
        .backend_kind(kind)
        .out_dir(dir)
        .run()
        .expect("the run starts")
}

/// One row of trajectory.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    pub t: f64,
    pub robot: usize,
    pub x: f64,
    pub y: f64,
    pub member: bool,
}

/// Reads trajectory.csv.
pub fn trajectory(dir: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).expect("trajectory.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,robot,x,y,vx,vy,member"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 7, "{l}");
            Row {
                t: f[0].parse().unwrap(),
                robot: f[1].parse().unwrap(),
                x: f[2].parse().unwrap(),
                y: f[3].parse().unwrap(),
                member: f[6] == "1",
            }
        })
        .collect()
}

/// Checks that a PNG decodes, is RGB of `size`, and is a picture rather than a
/// blank (at least 40 colours, more than one pixel in 50 not white); returns
/// its pixels.
pub fn check_png(path: &Path, size: (u32, u32)) -> Vec<[u8; 3]> {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), size, "{}", path.display());
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let colours: std::collections::HashSet<_> = px.iter().collect();
    let ink = px.iter().filter(|p| **p != [255, 255, 255]).count();
    let total = (info.width * info.height) as usize;
    assert!(
        colours.len() >= 40,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    assert!(
        ink * 50 > total,
        "{}: only {ink} of {total} pixels are not background",
        path.display()
    );
    px
}

/// Fails unless `fresh` (what a report command writes now) equals the committed
/// file `doc` (relative to the repository root), naming the first line that
/// differs and saying `refresh`: how to bring the committed file up to date.
#[allow(dead_code)]
pub fn assert_committed(doc: &str, fresh: &str, refresh: &str) {
    let committed = std::fs::read_to_string(root().join(doc)).unwrap_or_else(|e| panic!("{doc} is committed: {e}"));
    if fresh != committed {
        let (n, (a, b)) = committed
            .lines()
            .chain(std::iter::repeat(""))
            .zip(fresh.lines().chain(std::iter::repeat("")))
            .enumerate()
            .find(|(_, (a, b))| a != b)
            .expect("the texts differ somewhere");
        panic!(
            "{doc} is stale: line {} is\n  {a}\nbut the command now writes\n  {b}\n{refresh}",
            n + 1
        );
    }
}

/// Four robots (the imperfect-robot tests of the library and the command line), a far target that drives them fast, no obstacle in reach.
pub const FOUR: &str = r#"
name = "imperfect test"
duration = 40.0
dt = 0.05
seed = 3
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [18.0, 0.0]
[[robots]]
position = [0.0, 18.0]
[[robots]]
position = [20.0, 22.0]
[target]
kind = "linear"
p0 = [300.0, 300.0]
velocity = [0.3, -0.2]
"#;
