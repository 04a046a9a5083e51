//! What a checkpoint costs (docs/CHECKPOINTS.md, "Cost"): its size per robot
//! and the time to write one at 10,000 and 100,000 robots on both backends, and
//! the overhead of `--checkpoint-every 60` on whole runs of the command line.
//!
//! Part 1, in this process: the stress layout of benches/common at N robots is
//! started as a run that writes its CSV files into a temporary directory, stepped
//! twice, then every round takes and writes its checkpoint (`Run::save`, as
//! `--checkpoint-every` does: the output files flushed and synced, the state
//! captured, written to a temporary file, synced and renamed). Medians over the
//! rounds, with the file's size.
//!
//! Part 2, whole processes: `swarmfind run scenarios/bench_b_long_10k.toml
//! --backend ideal --duration 180` and `scenarios/bench_b_long_1k.toml --backend
//! rapier`, each once with `--checkpoint-every 60` (3 checkpoints) and once
//! without, back to back, which goes first alternating by round. The median of the
//! per-round ratios and the medians of the wall times. The binary is
//! `$SWARMFIND_BIN`, else `target/release/swarmfind` of the workspace: build it
//! first (`cargo build --release`).
//!
//! `cargo bench --bench checkpoint` (5 rounds), or `cargo bench --bench checkpoint
//! -- 7` (rounds); `-- 7 size` or `-- 7 runs` for one part.

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use swarmfind::backend::BackendKind;
use swarmfind::sim::Run;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".into())
}

/// Part 1: one row of size and write time.
fn size_and_write(n: usize, kind: BackendKind, rounds: usize) {
    let scenario = common::stress(n);
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mut run = Run::builder(&scenario)
        .backend_kind(kind)
        .out_dir(dir.path())
        .start()
        .expect("started");
    for _ in 0..2 {
        assert!(run.tick().expect("stepped"), "the run goes on");
    }
    let path = dir.path().join("checkpoint");
    let mut seconds = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let clock = Instant::now();
        run.save(&path).expect("written");
        seconds.push(clock.elapsed().as_secs_f64());
    }
    let bytes = std::fs::metadata(&path).expect("a checkpoint").len();
    println!(
        "| {n} | {} | {:.2} MB | {:.0} B | {:.3} s |",
        kind.name(),
        bytes as f64 / 1e6,
        bytes as f64 / n as f64,
        median(&mut seconds)
    );
}

fn binary() -> PathBuf {
    if let Some(p) = std::env::var_os("SWARMFIND_BIN") {
        return PathBuf::from(p);
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/release/swarmfind")
}

/// One whole `swarmfind run` into `out`; wall seconds.
fn whole_run(bin: &Path, scenario: &Path, backend: &str, every: Option<&str>, out: &Path) -> f64 {
    let mut cmd = Command::new(bin);
    cmd.arg("run")
        .arg(scenario)
        .args(["--backend", backend, "--duration", "180", "--quiet", "--out"])
        .arg(out);
    if let Some(s) = every {
        cmd.args(["--checkpoint-every", s]);
    }
    let clock = Instant::now();
    let status = cmd.status().expect("swarmfind started");
    let wall = clock.elapsed().as_secs_f64();
    assert!(
        status.success(),
        "swarmfind run {} failed: {status}",
        scenario.display()
    );
    if every.is_some() {
        assert!(out.join("checkpoint").is_file(), "a checkpoint was written");
    }
    wall
}

/// Part 2: one row of whole runs with and without checkpoints.
fn overhead(bin: &Path, scenario: &str, backend: &str, rounds: usize) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scenario = root.join(scenario);
    let dir = tempfile::tempdir().expect("a temporary directory");
    let (mut with, mut without, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..rounds {
        let (a, b) = (dir.path().join("with"), dir.path().join("without"));
        let (w, wo) = if round % 2 == 0 {
            let w = whole_run(bin, &scenario, backend, Some("60"), &a);
            (w, whole_run(bin, &scenario, backend, None, &b))
        } else {
            let wo = whole_run(bin, &scenario, backend, None, &b);
            (whole_run(bin, &scenario, backend, Some("60"), &a), wo)
        };
        with.push(w);
        without.push(wo);
        ratio.push(w / wo);
    }
    let (lo, hi) = ratio
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), r| (l.min(*r), h.max(*r)));
    println!(
        "| {} | {backend} | {:.2} s | {:.2} s | {:.3} ({lo:.3} to {hi:.3}) |",
        scenario.file_name().map(|f| f.to_string_lossy()).unwrap_or_default(),
        median(&mut without),
        median(&mut with),
        median(&mut ratio)
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let rounds: usize = args.iter().filter_map(|a| a.parse().ok()).next().unwrap_or(5);
    let only = |part: &str| !args.iter().any(|a| a == "size" || a == "runs") || args.iter().any(|a| a == part);
    println!("{rounds} rounds, load {} at the start\n", load());
    if only("size") {
        println!("| robots | backend | checkpoint | per robot | one written (median) |");
        println!("|---|---|---|---|---|");
        for n in [10_000, 100_000] {
            for kind in [BackendKind::Ideal, BackendKind::Rapier] {
                size_and_write(n, kind, rounds);
            }
        }
        println!();
    }
    if only("runs") {
        let bin = binary();
        assert!(
            bin.is_file(),
            "no swarmfind binary at {}: run `cargo build --release` first, or set SWARMFIND_BIN",
            bin.display()
        );
        println!("| scenario, 180 s | backend | no checkpoint | --checkpoint-every 60 | ratio, median (range) |");
        println!("|---|---|---|---|---|");
        overhead(&bin, "scenarios/bench_b_long_10k.toml", "ideal", rounds);
        overhead(&bin, "scenarios/bench_b_long_1k.toml", "rapier", rounds);
    }
    println!("\nload {} at the end", load());
}
