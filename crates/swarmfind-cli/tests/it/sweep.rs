//! Sweeps: sharded equals unsharded, resume, failing runs, bad input, merge refusals, aggregates.

use std::path::{Path, PathBuf};

use swarmfind::backend::BackendKind;
use swarmfind::record::Metric;
use swarmfind::sweep::{self, Shard, Sweep, SweepOptions, Table};

use crate::bin;
use crate::sweeps::{BASE, run, setup};

/// Two grid keys x three seeds = 12 runs.
const SWEEP: &str = r#"
base = "base.toml"
seeds = [1, 2, 3]
backend = "ideal"
[grid]
"params.link.k3" = [1.2, 1.8]
"params.target.gain" = [1.6, 3.0]
"#;

fn without_wall(t: &Table) -> Table {
    let mut t = t.clone();
    for r in &mut t.rows {
        r.metrics[Metric::WallSeconds] = None;
    }
    t
}

/// `sweep.csv` as text with its last column (`wall_seconds`) cut off.
fn csv_without_wall(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn run_order_and_values() {
    let (dir, file) = setup(SWEEP);
    let out = dir.path().join("all");
    let r = run(&file, &out, None);
    assert_eq!((r.executed, r.skipped, r.failed), (12, 0, 0));
    let t = Table::read(&out.join("sweep.csv")).unwrap();
    assert_eq!(t, r.table);
    assert_eq!(t.keys, ["params.link.k3", "params.target.gain"]);
    // The first key slowest, the seeds fastest.
    let ids: Vec<(usize, u64, &str, &str)> = t
        .rows
        .iter()
        .map(|r| (r.run_id, r.seed, r.values[0].as_str(), r.values[1].as_str()))
        .collect();
    assert_eq!(ids[0], (0, 1, "1.2", "1.6"));
    assert_eq!(ids[2], (2, 3, "1.2", "1.6"));
    assert_eq!(ids[4], (4, 2, "1.2", "3.0"));
    assert_eq!(ids[11], (11, 3, "1.8", "3.0"));
    // Every run really ran its own scenario: the seed moves the jittered start,
    // the target gain changes how far the swarm gets.
    for r in &t.rows {
        assert_eq!(r.status, "ok");
        assert!(r.metric(Metric::MinRobotDistance).unwrap() > 0.0);
        assert!(r.metric(Metric::TrackingError).unwrap() > 0.0);
        assert_eq!(r.metric(Metric::Contacts), Some(0.0));
        let summary = swarmfind::record::Summary::read(&out.join(format!("runs/{}/summary.json", r.run_id))).unwrap();
        assert_eq!(summary.seed, r.seed);
        assert_eq!(summary.tracking_error, r.metric(Metric::TrackingError));
        assert!(!out.join(format!("runs/{}/trajectory.csv", r.run_id)).exists());
    }
    assert_ne!(
        t.rows[0].metric(Metric::MinRobotDistance),
        t.rows[1].metric(Metric::MinRobotDistance)
    );
    // The far robot joins in some runs, so the join time's cells are exercised too.
    assert!(
        t.rows
            .iter()
            .any(|r| r.metric(Metric::AllMembersTime).is_some_and(|x| x > 0.0))
    );
    assert_ne!(
        t.rows[0].metric(Metric::TrackingError),
        t.rows[3].metric(Metric::TrackingError)
    );
    // The generated scenario is kept, with the run's values.
    let text = std::fs::read_to_string(out.join("runs/4/scenario.toml")).unwrap();
    let table: toml::Table = text.parse().unwrap();
    assert_eq!(table["seed"].as_integer(), Some(2));
    assert_eq!(table["params"]["target"]["gain"].as_float(), Some(3.0));
    assert_eq!(table["params"]["link"]["k3"].as_float(), Some(1.2));
}

#[test]
fn sharded_and_merged_equals_unsharded() {
    let (dir, file) = setup(SWEEP);
    let all = dir.path().join("all");
    let whole = run(&file, &all, None);
    let mut shard_dirs = Vec::new();
    for k in 1..=3 {
        let d = dir.path().join(format!("shard-{k}"));
        let r = run(&file, &d, Some(Shard { k, n: 3 }));
        let ids: Vec<usize> = r.table.rows.iter().map(|r| r.run_id).collect();
        let expected: Vec<usize> = (0..12).filter(|i| i % 3 == k - 1).collect();
        assert_eq!(ids, expected);
        assert_eq!(r.executed, 4);
        assert!(!d.join("aggregate.csv").exists(), "a shard alone has no aggregate");
        shard_dirs.push(d);
    }
    let merged = dir.path().join("merged");
    let m = sweep::merge(&merged, &shard_dirs).unwrap();
    assert_eq!(m.shards, 3);
    assert_eq!(without_wall(&m.table), without_wall(&whole.table));
    assert_eq!(
        csv_without_wall(&merged.join("sweep.csv")),
        csv_without_wall(&all.join("sweep.csv"))
    );
    assert_eq!(
        std::fs::read_to_string(merged.join("aggregate.csv"))
            .unwrap()
            .lines()
            .count(),
        5
    );
    let manifest = sweep::Manifest::read(&merged.join("sweep.json")).unwrap();
    assert_eq!(manifest.shard, None);
    assert_eq!(manifest.fingerprint, whole.fingerprint);

    // The same through the binary, shards given in another order.
    let cli = dir.path().join("cli");
    for k in [2, 3, 1] {
        let o = bin()
            .arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(cli.join(format!("s{k}")))
            .args(["--shard", &format!("{k}/3"), "--jobs", "1", "--quiet"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = bin()
        .arg("merge")
        .arg(cli.join("merged"))
        .args([cli.join("s3"), cli.join("s1"), cli.join("s2")])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        csv_without_wall(&cli.join("merged/sweep.csv")),
        csv_without_wall(&all.join("sweep.csv"))
    );
}

#[test]
fn resume_runs_only_what_is_missing() {
    let (dir, file) = setup(SWEEP);
    let out = dir.path().join("out");
    let first = run(&file, &out, None);
    assert_eq!((first.executed, first.skipped), (12, 0));
    let first_csv = csv_without_wall(&out.join("sweep.csv"));
    let summary = |id: usize| out.join(format!("runs/{id}/summary.json"));
    let before: Vec<_> = (0..12)
        .map(|id| std::fs::metadata(summary(id)).unwrap().modified().unwrap())
        .collect();
    // "Interrupted": some runs never wrote their summary, and there is no table yet.
    for id in [1, 5, 10] {
        std::fs::remove_file(summary(id)).unwrap();
    }
    std::fs::remove_file(out.join("sweep.csv")).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    let second = run(&file, &out, None);
    assert_eq!((second.executed, second.skipped, second.failed), (3, 9, 0));
    assert_eq!(without_wall(&second.table), without_wall(&first.table));
    for (id, &was) in before.iter().enumerate() {
        let after = std::fs::metadata(summary(id)).unwrap().modified().unwrap();
        if [1, 5, 10].contains(&id) {
            assert!(summary(id).is_file(), "run {id} was run again");
        } else {
            assert_eq!(after, was, "run {id} was left alone");
            // A skipped run keeps the row it had, wall time included.
            assert_eq!(second.table.rows[id], first.table.rows[id]);
        }
    }
    assert_eq!(csv_without_wall(&out.join("sweep.csv")), first_csv);
    let third = run(&file, &out, None);
    assert_eq!((third.executed, third.skipped), (0, 12));

    // A summary with a run.json of another sweep is not taken for this one's.
    let rec = out.join("runs/7/run.json");
    let text = std::fs::read_to_string(&rec).unwrap();
    std::fs::write(&rec, text.replace(&first.fingerprint, "0000000000000000")).unwrap();
    let fourth = run(&file, &out, None);
    assert_eq!((fourth.executed, fourth.skipped), (1, 11));

    // --keep-runs needs the full outputs: every run is done again, once.
    let s = Sweep::from_file(&file).unwrap();
    let opts = || SweepOptions {
        out_dir: &out,
        shard: None,
        jobs: None,
        keep_runs: true,
        backend: None,
        allow_large: false,
        progress: None,
        checkpoint_every: None,
        interrupt: None,
    };
    let kept = sweep::run(&s, opts()).unwrap();
    assert_eq!((kept.executed, kept.skipped), (12, 0));
    assert!(out.join("runs/3/trajectory.csv").is_file());
    assert!(out.join("runs/3/metrics.csv").is_file());
    assert_eq!(without_wall(&kept.table), without_wall(&first.table));
    let again = sweep::run(&s, opts()).unwrap();
    assert_eq!((again.executed, again.skipped), (0, 12));
}

#[test]
fn a_directory_of_another_sweep_is_refused() {
    let (dir, file) = setup(SWEEP);
    let out = dir.path().join("out");
    run(&file, &out, None);
    let other = dir.path().join("other.toml");
    std::fs::write(&other, SWEEP.replace("seeds = [1, 2, 3]", "seeds = [1, 2]")).unwrap();
    let s = Sweep::from_file(&other).unwrap();
    let opts = |shard| SweepOptions {
        out_dir: &out,
        shard,
        jobs: Some(1),
        keep_runs: false,
        backend: None,
        allow_large: false,
        progress: None,
        checkpoint_every: None,
        interrupt: None,
    };
    let e = sweep::run(&s, opts(None)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("holds another sweep"), "{e}");
    // The same sweep, but a shard of it, is refused too.
    let s = Sweep::from_file(&file).unwrap();
    let e = sweep::run(&s, opts(Some(Shard { k: 1, n: 2 }))).unwrap_err();
    assert!(e.to_string().contains("holds the whole sweep"), "{e}");
    // Another backend is another sweep.
    let mut o = opts(None);
    o.backend = Some(BackendKind::Rapier);
    let e = sweep::run(&s, o).unwrap_err();
    assert!(e.to_string().contains("holds another sweep"), "{e}");
    // Through the binary: exit code 2, the message on stderr.
    let o = bin()
        .arg("sweep")
        .arg(&other)
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds another sweep"));
}

#[test]
fn a_failing_run_is_a_row_and_the_others_complete() {
    let (dir, file) = setup(
        r#"
base = "base.toml"
seeds = [4, 5]
[grid]
"params.link.desired_distance" = [20.0, 40.0]
"#,
    );
    let out = dir.path().join("out");
    let o = bin()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(["--backend", "ideal", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = Table::read(&out.join("sweep.csv")).unwrap();
    assert_eq!(t.rows.len(), 4);
    for r in &t.rows {
        if r.values[0] == "20.0" {
            assert_eq!(r.status, "ok");
            assert!(r.metric(Metric::TrackingError).is_some() && r.metric(Metric::WallSeconds).is_some());
            assert!(out.join(format!("runs/{}/summary.json", r.run_id)).is_file());
        } else {
            assert_eq!(r.values[0], "40.0");
            assert!(r.status.contains("params.link.desired_distance"), "{}", r.status);
            assert!(r.status.contains("must be smaller"), "{}", r.status);
            let label = format!(
                "base.toml [run {}: params.link.desired_distance = 40.0, seed = {}]",
                r.run_id, r.seed
            );
            assert!(r.status.starts_with(&label), "{}", r.status);
            assert_eq!(
                [Metric::TrackingError, Metric::Contacts, Metric::WallSeconds].map(|m| r.metric(m)),
                [None; 3]
            );
        }
    }
    assert_eq!(t.rows.iter().filter(|r| r.is_ok()).count(), 2);
    // The empty cells are empty.
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert!(text.lines().nth(3).unwrap().ends_with(",,,,,,,"), "{text}");
    // The statuses do not depend on where the sweep was started from.
    let o = bin()
        .current_dir(dir.path())
        .args(["sweep", "sweep.toml", "--out", "out2", "--backend", "ideal", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        csv_without_wall(&dir.path().join("out2/sweep.csv")),
        csv_without_wall(&out.join("sweep.csv"))
    );
    // The aggregate counts the failures and leaves them out of the statistics.
    let ag = sweep::aggregate::aggregate(&out).unwrap();
    assert_eq!(ag.len(), 2);
    assert_eq!((ag[0].value.as_str(), ag[0].runs, ag[0].ok), ("20.0", 2, 2));
    assert_eq!((ag[1].value.as_str(), ag[1].runs, ag[1].ok), ("40.0", 2, 0));
    assert_eq!(ag[1].stat(Metric::TrackingError).n, 0);
    assert_eq!(ag[1].stat(Metric::TrackingError).mean, None);
}

#[test]
fn aggregate_means_over_seeds_and_other_keys() {
    let (dir, file) = setup(SWEEP);
    let out = dir.path().join("out");
    let r = run(&file, &out, None);
    let ag = sweep::aggregate::aggregate(&out).unwrap();
    let keys: Vec<(&str, &str, usize)> = ag.iter().map(|a| (a.key.as_str(), a.value.as_str(), a.runs)).collect();
    assert_eq!(
        keys,
        [
            ("params.link.k3", "1.2", 6),
            ("params.link.k3", "1.8", 6),
            ("params.target.gain", "1.6", 6),
            ("params.target.gain", "3.0", 6)
        ]
    );
    let gain3: Vec<f64> = r
        .table
        .rows
        .iter()
        .filter(|row| row.values[1] == "3.0")
        .map(|row| row.metric(Metric::TrackingError).unwrap())
        .collect();
    let s = ag[3].stat(Metric::TrackingError);
    assert_eq!(s.n, 6);
    let mean = gain3.iter().sum::<f64>() / 6.0;
    assert!((s.mean.unwrap() - mean).abs() < 1e-12 * mean.abs().max(1.0));
    assert_eq!(s.min, gain3.iter().copied().reduce(f64::min));
    assert_eq!(s.max, gain3.iter().copied().reduce(f64::max));
    let csv = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
    assert!(csv.starts_with("key,value,runs,ok,all_members_time_n,all_members_time_mean,"));
    assert!(csv.lines().nth(4).unwrap().starts_with("params.target.gain,3.0,6,6,"));
    // A shard alone is not aggregated.
    let shard = dir.path().join("shard");
    run(&file, &shard, Some(Shard { k: 2, n: 2 }));
    let e = sweep::aggregate::aggregate(&shard).unwrap_err();
    assert!(e.to_string().contains("merge the shards first"), "{e}");
}

#[test]
fn nested_and_quoted_grid_keys_are_the_same_sweep() {
    let (dir, quoted) = setup(SWEEP);
    let nested = dir.path().join("nested.toml");
    std::fs::write(
        &nested,
        "base = \"base.toml\"\nseeds = [1, 2, 3]\nbackend = \"ideal\"\n[grid.params]\nlink.k3 = [1.2, 1.8]\n\
         target.gain = [1.6, 3.0]\n",
    )
    .unwrap();
    let (a, b) = (Sweep::from_file(&quoted).unwrap(), Sweep::from_file(&nested).unwrap());
    assert_eq!(a.keys(), b.keys());
    assert_eq!(a.fingerprint(BackendKind::Ideal), b.fingerprint(BackendKind::Ideal));
    assert_ne!(a.fingerprint(BackendKind::Ideal), a.fingerprint(BackendKind::Rapier));
    // Comments and layout of the base do not change the sweep; its content does.
    std::fs::write(dir.path().join("base.toml"), format!("# a comment\n{BASE}")).unwrap();
    let c = Sweep::from_file(&quoted).unwrap();
    assert_eq!(c.fingerprint(BackendKind::Ideal), a.fingerprint(BackendKind::Ideal));
    std::fs::write(
        dir.path().join("base.toml"),
        BASE.replace("duration = 30.0", "duration = 20.0"),
    )
    .unwrap();
    let d = Sweep::from_file(&quoted).unwrap();
    assert_ne!(d.fingerprint(BackendKind::Ideal), a.fingerprint(BackendKind::Ideal));
}

/// Runs the binary, expects exit code 2, returns stderr.
fn fails_with_2<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> String {
    let o = bin().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let shown: Vec<_> = args.iter().map(|a| a.as_ref().to_string_lossy().into_owned()).collect();
    assert_eq!(o.status.code(), Some(2), "{shown:?}: {stderr}");
    stderr
}

#[test]
fn bad_sweep_files_and_shards_exit_2() {
    let (dir, file) = setup(SWEEP);
    let out = dir.path().join("out");
    let sweep_args = |p: &Path| -> Vec<std::ffi::OsString> {
        vec![
            "sweep".into(),
            p.into(),
            "--out".into(),
            out.clone().into(),
            "-q".into(),
        ]
    };
    let run_bad = |text: &str| {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, text).unwrap();
        fails_with_2(&sweep_args(&p))
    };

    // An unknown top-level key.
    let e = run_bad("base = \"base.toml\"\nseedz = [1, 2]\n");
    assert!(e.contains("bad.toml:2:1: field `seedz`: unknown field `seedz`"), "{e}");
    // An unknown scenario key in the grid, located at the grid key.
    let e = run_bad("base = \"base.toml\"\n[grid]\nduration = [10.0]\n\"params.link.kk\" = [1.0]\n");
    assert!(e.contains("bad.toml:4:1: field `grid.params.link.kk`"), "{e}");
    assert!(e.contains("not a scenario key"), "{e}");
    // No `base`.
    let e = run_bad("seeds = [1]\n");
    assert!(e.contains("bad.toml:1:1: field `base`: missing field `base`"), "{e}");
    // A base that is not there.
    let e = run_bad("base = \"nowhere.toml\"\nseeds = [1]\n");
    assert!(
        e.contains("bad.toml:1:8: field `base`: cannot read the base scenario"),
        "{e}"
    );
    // Values that are not arrays, negative seeds, unknown backends.
    let e = run_bad("base = \"base.toml\"\nseeds = [1, -1]\nbackend = \"ode\"\n[grid]\nduration = 5.0\n");
    assert!(e.contains("bad.toml:2:13: field `seeds[1]`"), "{e}");
    assert!(
        e.contains("bad.toml:3:11: field `backend`: unknown backend `ode`"),
        "{e}"
    );
    assert!(
        e.contains("bad.toml:5:12: field `grid.duration`: must be an array"),
        "{e}"
    );
    // A seed or a grid value listed twice, each located at its second entry.
    let e = run_bad("base = \"base.toml\"\nseeds = [3, 4, 3]\n[grid]\nduration = [5.0, 6.0, 5.0]\n");
    assert!(
        e.contains("bad.toml:2:16: field `seeds[2]`: seed 3 is listed twice"),
        "{e}"
    );
    assert!(
        e.contains("bad.toml:4:23: field `grid.duration[2]`: the value 5.0 is listed twice"),
        "{e}"
    );
    assert!(!out.exists(), "nothing is written for a bad sweep file");

    // Bad shard specs.
    for (spec, says) in [
        ("0/3", "from 1 to N = 3"),
        ("4/3", "from 1 to N = 3"),
        ("x", "expected K/N"),
    ] {
        let mut a = sweep_args(&file);
        a.extend(["--shard".into(), spec.into()]);
        let e = fails_with_2(&a);
        assert!(e.contains("--shard") && e.contains(says), "{spec}: {e}");
    }
    assert!(!out.exists());
}

#[test]
fn merge_refuses_mismatched_overlapping_and_missing_shards() {
    let (dir, file) = setup(SWEEP);
    let shard = |f: &Path, name: &str, k, n| {
        let d = dir.path().join(name);
        run(f, &d, Some(Shard { k, n }));
        d
    };
    let a1 = shard(&file, "a1", 1, 3);
    let a2 = shard(&file, "a2", 2, 3);
    let a3 = shard(&file, "a3", 3, 3);
    let other = dir.path().join("other.toml");
    std::fs::write(&other, SWEEP.replace("[1.2, 1.8]", "[1.2, 1.9]")).unwrap();
    let b3 = shard(&other, "b3", 3, 3);
    let out = dir.path().join("merged");
    let merge = |dirs: &[&PathBuf]| {
        let mut a: Vec<std::ffi::OsString> = vec!["merge".into(), out.clone().into()];
        a.extend(dirs.iter().map(|d| d.as_os_str().to_owned()));
        fails_with_2(&a)
    };
    let e = merge(&[&a1, &a2, &b3]);
    assert!(e.contains("holds another sweep"), "{e}");
    let e = merge(&[&a1, &a2]);
    assert!(
        e.contains("4 of its 12 runs are missing: 2, 5, 8, 11 (no directory for shard 3/3)"),
        "{e}"
    );
    let e = merge(&[&a1, &a2, &a3, &a2]);
    assert!(e.contains("is given twice"), "{e}");
    // A copy of a shard in another directory overlaps it.
    let copy = dir.path().join("a2-copy");
    std::fs::create_dir(&copy).unwrap();
    for f in ["sweep.json", "sweep.csv"] {
        std::fs::copy(a2.join(f), copy.join(f)).unwrap();
    }
    let e = merge(&[&a1, &a2, &copy, &a3]);
    assert!(e.contains("overlaps shard 2/3") && e.contains("both hold run 1"), "{e}");
    // A shard that has not finished (no sweep.csv).
    std::fs::remove_file(copy.join("sweep.csv")).unwrap();
    let e = merge(&[&a1, &copy, &a3]);
    assert!(e.contains("has not finished"), "{e}");
    // A shard table that lost a row.
    let text = std::fs::read_to_string(a2.join("sweep.csv")).unwrap();
    let cut: Vec<&str> = text.lines().filter(|l| !l.starts_with("4,")).collect();
    std::fs::write(copy.join("sweep.csv"), cut.join("\n") + "\n").unwrap();
    let e = merge(&[&a1, &copy, &a3]);
    assert!(e.contains("missing runs 4"), "{e}");
    // A directory that is no sweep at all.
    let e = merge(&[&a1, &dir.path().to_path_buf()]);
    assert!(e.contains("no sweep.json"), "{e}");
    assert!(!out.exists(), "nothing is written by a refused merge");
    // And the right three merge, into a new directory but not into a shard's.
    let o = bin().arg("merge").arg(&out).args([&a1, &a2, &a3]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin().arg("merge").arg(&a1).args([&a1, &a2, &a3]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already holds shard 1/3"));
}

#[test]
fn the_shipped_example_sweep_is_valid() {
    let file = crate::common::root().join("scenarios/sweep_fig8_9.toml");
    let s = Sweep::from_file(&file).unwrap();
    assert_eq!(s.len(), 12);
    assert_eq!(
        s.keys(),
        ["params.link.k3", "params.target.gain", "initial_jitter", "duration"]
    );
    let p = s.point(5);
    let scenario = s.scenario(&p).unwrap();
    assert_eq!(
        (scenario.seed, scenario.duration, scenario.initial_jitter),
        (3, 300.0, 2.0)
    );
    assert_eq!(scenario.params.target.gain, 2.4);
    assert_eq!(scenario.robots.len(), 4);
}
