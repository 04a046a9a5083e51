//! `swarmfind falsify`: on the ring of `scenarios/falsify_ring.toml` the optimiser
//! finds a contact within its budget where random sampling at the same budget does
//! not; the counterexample files reproduce the objective to the bit; reruns and job
//! counts agree; a box with no contact exits 0; bad files are located.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{root, temp_dir};
use crate::{bin, rejects_falsify};

fn falsify(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let o = bin()
        .arg("falsify")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `falsify.json` without its one wall-clock field.
fn without_time(path: &Path) -> serde_json::Value {
    let mut v = json(path);
    v.as_object_mut().unwrap().remove("seconds");
    v
}

fn ring() -> PathBuf {
    root().join("scenarios/falsify_ring.toml")
}

/// Runs `file` with `swarmfind run` on the ideal backend and returns its summary.
fn run_summary(file: &Path, out: &Path) -> serde_json::Value {
    let o = bin()
        .args(["run", "--backend", "ideal", "--quiet", "--out"])
        .arg(out)
        .arg(file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    json(&out.join("summary.json"))
}

#[test]
fn the_optimiser_finds_the_ring_contact_that_random_sampling_misses() {
    let dir = temp_dir("falsify-ring");
    let out = dir.join("out");
    let o = falsify(&ring(), &out, &["--compare-random"]);
    assert_eq!(o.status.code(), Some(1), "a contact exits 1");
    let f = json(&out.join("falsify.json"));
    assert_eq!(f["budget"], 300);
    assert_eq!(f["contact"], true);
    let worst = f["worst"]["objective"].as_f64().unwrap();
    assert!(worst < 0.0, "the optimiser's worst clearance {worst}");
    let optimiser_runs = f["runs"]["optimiser"].as_u64().unwrap();
    assert!(optimiser_runs <= 300, "{optimiser_runs}");
    // Random sampling spent the whole budget and found no contact.
    assert_eq!(f["runs"]["random"], 300);
    let random = f["random"]["objective"].as_f64().unwrap();
    assert!(random > 0.0, "random sampling's worst clearance {random}");
    assert_eq!(f["random"]["contact"], false);
    // The shrunk contact is still a contact, no deeper than the found one, and
    // at least one coordinate went back to its base value 0.
    let shrunk = &f["shrunk"];
    let s = shrunk["objective"].as_f64().unwrap();
    assert!(s < 0.0 && s >= worst, "shrunk {s}, found {worst}");
    assert!(
        shrunk["values"]
            .as_object()
            .unwrap()
            .values()
            .any(|v| v.as_f64() == Some(0.0)),
        "{shrunk}"
    );
    // history.csv: one row per run of each phase, with the header the docs give.
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = history.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("phase,run,robots[0].velocity[0],robots[0].velocity[1],"),
        "{header}"
    );
    assert!(header.ends_with(",objective,contact,status"), "{header}");
    let count = |phase: &str| history.lines().filter(|l| l.starts_with(&format!("{phase},"))).count() as u64;
    assert_eq!(count("optimiser"), optimiser_runs);
    assert_eq!(count("random"), 300);
    assert_eq!(count("shrink"), f["runs"]["shrink"].as_u64().unwrap());
    // The convergence figure.
    for ext in ["svg", "png"] {
        assert!(out.join(format!("figures/convergence.{ext}")).is_file());
    }
    let svg = std::fs::read_to_string(out.join("figures/convergence.svg")).unwrap();
    assert!(svg.contains("random sampling") && svg.contains("optimiser (CMA-ES)"));
    // `swarmfind plot DIR` draws it again, the same.
    std::fs::remove_file(out.join("figures/convergence.svg")).unwrap();
    let o = bin().arg("plot").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("convergence.svg"));
    assert_eq!(
        std::fs::read_to_string(out.join("figures/convergence.svg")).unwrap(),
        svg
    );

    // worst.toml and shrunk.toml reproduce their distances, and so the objective, to the bit.
    for (name, point) in [("worst", &f["worst"]), ("shrunk", &f["shrunk"])] {
        let summary = run_summary(&out.join(format!("{name}.toml")), &dir.join(format!("run-{name}")));
        let d = summary["min_robot_distance"].as_f64().unwrap();
        assert_eq!(
            d.to_bits(),
            point["min_robot_distance"].as_f64().unwrap().to_bits(),
            "{name}"
        );
        // Every robot has radius 1: the clearance is the distance less 2.
        let objective = point["objective"].as_f64().unwrap();
        assert_eq!((d - 2.0).to_bits(), objective.to_bits(), "{name}");
        assert!(summary["contacts"].as_u64().is_some());
    }
}

#[test]
fn reruns_and_job_counts_give_the_same_falsification() {
    let dir = temp_dir("falsify-determinism");
    let runs: Vec<PathBuf> = ["j1", "j2", "j2-again"].iter().map(|n| dir.join(n)).collect();
    falsify(&ring(), &runs[0], &["--jobs", "1"]);
    falsify(&ring(), &runs[1], &["--jobs", "2"]);
    falsify(&ring(), &runs[2], &["--jobs", "2"]);
    let first = without_time(&runs[0].join("falsify.json"));
    let history = std::fs::read(runs[0].join("history.csv")).unwrap();
    for other in &runs[1..] {
        assert_eq!(without_time(&other.join("falsify.json")), first, "{}", other.display());
        assert_eq!(std::fs::read(other.join("history.csv")).unwrap(), history);
        assert_eq!(
            std::fs::read(other.join("worst.toml")).unwrap(),
            std::fs::read(runs[0].join("worst.toml")).unwrap()
        );
    }
    // Another seed is another search.
    let text = std::fs::read_to_string(ring())
        .unwrap()
        .replace("seed = 1\n", "seed = 2\n");
    let other = dir.join("seed2.toml");
    std::fs::write(&other, text).unwrap();
    std::fs::copy(
        root().join("scenarios/falsify_ring_base.toml"),
        dir.join("falsify_ring_base.toml"),
    )
    .unwrap();
    falsify(&other, &dir.join("seed2"), &["--no-shrink"]);
    let h2 = std::fs::read_to_string(dir.join("seed2/history.csv")).unwrap();
    let h1 = String::from_utf8(history).unwrap();
    assert_eq!(h2.lines().next(), h1.lines().next(), "the same columns");
    assert_ne!(h2.lines().nth(1), h1.lines().nth(1), "another first run");
}

#[test]
fn a_box_without_contact_exits_0_after_the_whole_budget() {
    let dir = temp_dir("falsify-none");
    std::fs::copy(root().join("scenarios/falsify_ring_base.toml"), dir.join("base.toml")).unwrap();
    let file = dir.join("gentle.toml");
    std::fs::write(
        &file,
        "base = \"base.toml\"\nbudget = 24\nseed = 5\nbackend = \"ideal\"\n[vary]\n\
         \"robots[0].velocity\" = { min = [-3.0, -1.0], max = [0.0, 0.0] }\n\
         duration = { min = 10.0, max = 20.0 }\nseed = { min = 0, max = 9 }\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = falsify(&file, &out, &["--full"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    let f = json(&out.join("falsify.json"));
    assert_eq!(f["contact"], false);
    assert!(f["shrunk"].is_null() && !out.join("shrunk.toml").exists());
    // 4 dimensions: populations of 8; three generations fit in 24 runs.
    assert_eq!(f["runs"]["optimiser"], 24);
    assert!(f["worst"]["objective"].as_f64().unwrap() > 0.0);
    let values = f["worst"]["values"].as_object().unwrap();
    assert!(values["seed"].is_i64(), "{values:?}");
    let d = values["duration"].as_f64().unwrap();
    assert!((10.0..=20.0).contains(&d), "{d}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("no contact within the budget"), "{stdout}");
}

#[test]
fn bad_falsification_files_are_located() {
    let head = "base = \"base.toml\"\nbudget = 10\n";
    rejects_falsify(
        "unknown-key",
        "base = \"base.toml\"\nbudget = 10\nbudgte = 3\n",
        3,
        1,
        "budgte",
        "unknown field",
    );
    rejects_falsify(
        "no-budget",
        "base = \"base.toml\"\n",
        1,
        1,
        "budget",
        "missing field `budget`",
    );
    rejects_falsify(
        "zero-budget",
        "base = \"base.toml\"\nbudget = 0\n[vary]\nduration = { min = 1.0, max = 2.0 }\n",
        2,
        10,
        "budget",
        "from 1 to",
    );
    rejects_falsify(
        "base-missing",
        "base = \"nowhere.toml\"\nbudget = 3\n[vary]\nduration = { min = 1.0, max = 2.0 }\n",
        1,
        8,
        "base",
        "cannot read the base scenario",
    );
    rejects_falsify(
        "backend",
        &format!("{head}backend = \"ode\"\n[vary]\nduration = {{ min = 1.0, max = 2.0 }}\n"),
        3,
        11,
        "backend",
        "unknown backend `ode`",
    );
    rejects_falsify(
        "objective",
        &format!("{head}objective = \"gap\"\n[vary]\nduration = {{ min = 1.0, max = 2.0 }}\n"),
        3,
        13,
        "objective",
        "allowed: clearance, closest_pair, closest_obstacle",
    );
    rejects_falsify("no-vary", head, 1, 1, "vary", "is missing");
    rejects_falsify(
        "small-budget",
        &std::fs::read_to_string(ring())
            .unwrap()
            .replace("budget = 300", "budget = 10")
            .replace("falsify_ring_base.toml", "base.toml"),
        9,
        10,
        "budget",
        "first population, 11 runs for 12 dimensions",
    );
    rejects_falsify(
        "min-max",
        &format!("{head}[vary]\nduration = {{ min = 5.0, max = 2.0 }}\n"),
        4,
        31,
        "vary.duration.max",
        "greater than `min` (5.0), got 2.0",
    );
    rejects_falsify(
        "not-a-range",
        &format!("{head}[vary]\nduration = 5.0\n"),
        4,
        12,
        "vary.duration",
        "must be `{ min = ..., max = ... }`",
    );
    rejects_falsify(
        "extra-word",
        &format!("{head}[vary]\nduration = {{ min = 1.0, max = 2.0, steps = 3 }}\n"),
        4,
        36,
        "vary.duration.steps",
        "unknown word `steps`",
    );
    rejects_falsify(
        "both",
        &format!("{head}[vary]\nduration = {{ min = 1.0, max = 2.0, values = [3.0] }}\n"),
        4,
        45,
        "vary.duration.values",
        "not both",
    );
    rejects_falsify(
        "twice",
        &format!("{head}[vary]\nseed = {{ values = [1, 2, 1] }}\n"),
        4,
        26,
        "vary.seed.values[2]",
        "listed twice",
    );
    rejects_falsify(
        "seed-real",
        &format!("{head}[vary]\nseed = {{ min = 0.5, max = 3.0 }}\n"),
        4,
        1,
        "vary.seed",
        "whole numbers >= 0",
    );
    rejects_falsify(
        "unknown-scenario-key",
        &format!("{head}[vary]\n\"params.link.kk\" = {{ min = 1.0, max = 2.0 }}\n"),
        4,
        1,
        "vary.params.link.kk",
        "unknown field `kk`",
    );
    rejects_falsify(
        "invalid-value",
        &format!("{head}[vary]\ndt = {{ min = -0.01, max = 0.01 }}\n"),
        4,
        1,
        "vary.dt",
        "`dt = -0.01`",
    );
    rejects_falsify(
        "vector-lengths",
        &format!("{head}[vary]\n\"robots[0].velocity\" = {{ min = [0.0], max = [1.0, 1.0] }}\n"),
        4,
        45,
        "vary.robots[0].velocity.max",
        "same number",
    );
    rejects_falsify(
        "no-such-robot",
        &format!("{head}[vary]\n\"robots[9].position\" = {{ min = [0.0, 0.0], max = [1.0, 1.0] }}\n"),
        4,
        1,
        "vary.robots[9].position",
        "no `robots[9].position[0]`",
    );
    rejects_falsify(
        "syntax",
        &format!("{head}[vary\n"),
        3,
        6,
        "(syntax)",
        "TOML syntax error",
    );
}
