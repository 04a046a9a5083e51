//! `record_format = "mcap"` (and `--record-format mcap`): run.mcap in place of
//! trajectory and metrics, the other files as ever, one format per directory,
//! kept sweep runs, and plot/replay's refusal. (The messages and their schemas
//! are checked by python/tests/test_mcap.py with the reference MCAP reader.)

use std::path::Path;

use swarmfind::sweep::{self, Sweep, SweepOptions};

use crate::bin;
use crate::common::{root, temp_dir};
use crate::sweeps::setup;

/// MCAP's magic, at the start and at the end of every file.
const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn cli_run(scenario: &Path, out: &Path, extra: &[&str]) {
    let o = bin()
        .arg("run")
        .arg(scenario)
        .args(["--backend", "ideal", "--duration", "5", "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_mcap_run_writes_run_mcap_and_the_other_files() {
    let dir = temp_dir("mcap-run");
    let scenario = root().join("scenarios/olfati_saber_flock.toml");
    cli_run(&scenario, &dir, &["--record-format", "mcap"]);
    let bytes = std::fs::read(dir.join("run.mcap")).unwrap();
    assert!(bytes.len() > 2 * MAGIC.len(), "{} bytes", bytes.len());
    assert_eq!(&bytes[..MAGIC.len()], MAGIC, "header magic");
    assert_eq!(
        &bytes[bytes.len() - MAGIC.len()..],
        MAGIC,
        "footer magic: the file is complete"
    );
    for f in ["scenario.json", "contacts.csv", "summary.json"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    for f in ["trajectory.csv", "metrics.csv", "trajectory.parquet", "metrics.parquet"] {
        assert!(!dir.join(f).exists(), "{f}");
    }
    let scenario_json = std::fs::read_to_string(dir.join("scenario.json")).unwrap();
    assert!(scenario_json.contains("\"record_format\": \"mcap\""), "{scenario_json}");
    let text = String::from_utf8_lossy(&bytes);
    for topic in [
        "/scene",
        "/positions",
        "/velocities",
        "/membership",
        "/metrics",
        "/contacts",
    ] {
        assert!(text.contains(topic), "{topic}");
    }
    assert!(text.contains("foxglove.SceneUpdate"));
    // No temporary file is left.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn one_format_per_directory() {
    let dir = temp_dir("mcap-replace");
    let scenario = root().join("scenarios/learn_swarm10.toml");
    cli_run(&scenario, &dir, &[]);
    assert!(dir.join("trajectory.csv").is_file());
    cli_run(&scenario, &dir, &["--record-format", "mcap"]);
    assert!(dir.join("run.mcap").is_file());
    for f in ["trajectory.csv", "metrics.csv"] {
        assert!(!dir.join(f).exists(), "{f} is removed once run.mcap is in place");
    }
    cli_run(&scenario, &dir, &["--record-format", "parquet"]);
    assert!(dir.join("trajectory.parquet").is_file() && dir.join("metrics.parquet").is_file());
    assert!(
        !dir.join("run.mcap").exists(),
        "run.mcap is removed once the Parquet files are in place"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_record_format_value_is_exit_code_2() {
    let o = bin()
        .arg("run")
        .arg(root().join("scenarios/learn_swarm10.toml"))
        .args(["--record-format", "mcap2", "--backend", "ideal"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("allowed: csv, parquet, mcap"), "{e}");
}

#[test]
fn plot_replay_and_video_refuse_a_mcap_run_with_exit_code_2() {
    let dir = temp_dir("mcap-plot");
    cli_run(
        &root().join("scenarios/learn_swarm10.toml"),
        &dir,
        &["--record-format", "mcap"],
    );
    let video = dir.join("v.gif");
    let cases: [Vec<&std::ffi::OsStr>; 3] = [
        vec!["plot".as_ref(), dir.as_os_str()],
        vec!["replay".as_ref(), dir.as_os_str()],
        vec!["video".as_ref(), dir.as_os_str(), "--out".as_ref(), video.as_os_str()],
    ];
    for args in cases {
        let o = bin().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains("run.mcap") && e.contains("MCAP") && e.contains("trajectory.csv"),
            "{e}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn kept_sweep_runs_in_mcap_count_as_complete() {
    let (dir, file) =
        setup("base = \"base.toml\"\nseeds = [1, 2]\nbackend = \"ideal\"\n[grid]\nrecord_format = [\"mcap\"]\n");
    let out = dir.path().join("out");
    let s = Sweep::from_file(&file).unwrap();
    let opts = || SweepOptions {
        out_dir: &out,
        shard: None,
        jobs: Some(1),
        keep_runs: true,
        backend: None,
        allow_large: false,
        progress: None,
        checkpoint_every: None,
        interrupt: None,
    };
    let first = sweep::run(&s, opts()).unwrap();
    assert_eq!((first.executed, first.skipped, first.failed), (2, 0, 0));
    assert!(out.join("runs/1/run.mcap").is_file());
    assert!(!out.join("runs/1/trajectory.csv").exists());
    let again = sweep::run(&s, opts()).unwrap();
    assert_eq!(
        (again.executed, again.skipped),
        (0, 2),
        "run.mcap is a kept run's trajectory"
    );
}
