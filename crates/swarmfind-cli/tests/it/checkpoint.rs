//! Checkpoints (docs/CHECKPOINTS.md): a run stopped part-way and resumed with
//! `swarmfind resume` writes every output file byte for byte as the run that was
//! never stopped (`wall_seconds` aside), on both backends, under `[sensing]`
//! noise, delay and loss, with events, with unicycles, on 2 threads, and after a
//! SIGKILL, and recorded as Parquet; a truncated, corrupted, other-format or
//! other-scenario checkpoint is refused with exit code 2, naming the file.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::bin;
use crate::common::{root, temp_dir};

/// `swarmfind ARGS --quiet`, which must exit 0.
fn ok(args: &[&str], dirs: &[&Path]) {
    let mut c = bin();
    c.args(args).arg("--quiet");
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "swarmfind {args:?} {dirs:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The output files of a run directory (not the checkpoint, not hidden files), sorted.
fn outputs(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.') && n != "checkpoint")
        .collect();
    names.sort();
    names
}

/// Every output file of `b` equals `a`'s byte for byte, but for the lines of
/// `wall_seconds` in JSON files.
pub(crate) fn assert_same_outputs(a: &Path, b: &Path) {
    let names = outputs(a);
    assert_eq!(
        names,
        outputs(b),
        "the same files in {} and {}",
        a.display(),
        b.display()
    );
    let tables = table_extension(a);
    for want in [
        format!("trajectory.{tables}"),
        format!("metrics.{tables}"),
        "summary.json".into(),
        "contacts.csv".into(),
        "scenario.json".into(),
    ] {
        assert!(names.contains(&want), "{want} in {names:?}");
    }
    for name in &names {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        if name.ends_with(".json") {
            let keep = |bytes: &[u8]| -> Vec<String> {
                String::from_utf8_lossy(bytes)
                    .lines()
                    .filter(|l| !l.contains("\"wall_seconds\""))
                    .map(str::to_string)
                    .collect()
            };
            assert_eq!(
                keep(&x),
                keep(&y),
                "{name} differs between {} and {}",
                a.display(),
                b.display()
            );
        } else {
            assert!(
                x == y,
                "{name} differs between {} and {} ({} and {} bytes)",
                a.display(),
                b.display(),
                x.len(),
                y.len()
            );
        }
    }
}

/// `parquet` if the run in `dir` was recorded as Parquet, else `csv`.
pub(crate) fn table_extension(dir: &Path) -> &'static str {
    if dir.join("trajectory.parquet").is_file() {
        "parquet"
    } else {
        "csv"
    }
}

/// Runs `scenario` on `backend` for `duration` s uninterrupted into `full/`;
/// then into `part/` with a checkpoint every `every` s, stopped at `stop` s
/// (`--duration`), and resumed to `duration` with `resume_args`; compares the two.
fn stop_and_resume(
    name: &str,
    scenario: &Path,
    backend: &str,
    times: [&str; 3],
    run_args: &[&str],
    resume_args: &[&str],
) {
    let [duration, stop, every] = times;
    let dir = temp_dir(&format!("ckpt-{name}-{backend}"));
    let (full, part) = (dir.join("full"), dir.join("part"));
    let run = |out: &Path, d: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            s(scenario),
            "--backend",
            backend,
            "--duration",
            d,
            "--out",
            s(out),
        ];
        args.extend_from_slice(run_args);
        args.extend_from_slice(extra);
        ok(&args, &[out]);
    };
    run(&full, duration, &[]);
    run(&part, stop, &["--checkpoint-every", every]);
    assert!(part.join("checkpoint").is_file(), "{name}: a checkpoint written");
    // The stopped run is not the whole run: its files end where it stopped.
    let trajectory = format!("trajectory.{}", table_extension(&full));
    let (f, p) = (
        std::fs::read(full.join(&trajectory)).unwrap(),
        std::fs::read(part.join(&trajectory)).unwrap(),
    );
    assert!(p.len() < f.len(), "{name}: the stopped run has fewer rows");
    let mut args = vec!["resume", s(&part), "--duration", duration];
    args.extend_from_slice(resume_args);
    ok(&args, &[&part]);
    assert_same_outputs(&full, &part);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn shipped(stem: &str) -> PathBuf {
    root().join(format!("scenarios/{stem}.toml"))
}

/// `scenarios/paper_fig8_9.toml` with `extra` appended, written into a file of its own.
fn fig8_9_with(name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(shipped("paper_fig8_9")).unwrap();
    let path = temp_dir(&format!("ckpt-scenario-{name}")).join(format!("{name}.toml"));
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

#[test]
fn paper_run_resumes_byte_identical_on_ideal() {
    // 60 s of 6000 steps, stopped at 25.37 s (not a recorded instant) from the checkpoint at 25 s.
    stop_and_resume(
        "fig8_9",
        &shipped("paper_fig8_9"),
        "ideal",
        ["60", "25.37", "5"],
        &[],
        &[],
    );
}

#[test]
fn paper_run_resumes_byte_identical_on_rapier() {
    stop_and_resume(
        "fig8_9",
        &shipped("paper_fig8_9"),
        "rapier",
        ["60", "25.37", "5"],
        &[],
        &[],
    );
}

#[test]
fn contacts_resume_byte_identical_on_rapier() {
    // Robots that collide: open contacts and warm-started manifolds cross the checkpoint.
    stop_and_resume(
        "collide",
        &shipped("collide"),
        "rapier",
        ["30", "12.3", "0.7"],
        &[],
        &[],
    );
}

#[test]
fn contacts_resume_byte_identical_on_ideal() {
    stop_and_resume("collide", &shipped("collide"), "ideal", ["30", "12.3", "0.7"], &[], &[]);
}

const NOISY: &str = "[sensing]\nposition_noise = 0.5\nvelocity_noise = 0.1\ndelay = 0.2\ndrop_probability = 0.1\n";

#[test]
fn imperfect_sensing_resumes_byte_identical() {
    let sc = fig8_9_with("noisy", NOISY);
    for backend in ["ideal", "rapier"] {
        stop_and_resume("noisy", &sc, backend, ["40", "17.033", "3.01"], &[], &[]);
    }
}

/// Four robots that link up; robot 3 fails at 4 s and is removed at 10 s, robot 4 is
/// added at 5 s 120 m away: the stop at 7.5 s falls between the events.
const EVENTS: &str = r#"
name = "checkpoint events"
duration = 30.0
dt = 0.05
record_every = 0.5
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
[[events]]
t = 4.0
kind = "fail"
robot = 1
[[events]]
t = 10.0
kind = "remove"
robot = 3
[[events]]
t = 5.0
kind = "add"
position = [-100.0, -60.0]
"#;

#[test]
fn events_resume_byte_identical() {
    let path = temp_dir("ckpt-scenario-events").join("events.toml");
    std::fs::write(&path, EVENTS).unwrap();
    for backend in ["ideal", "rapier"] {
        stop_and_resume("events", &path, backend, ["30", "7.5", "1.5"], &[], &[]);
        // events.csv is among the files compared, with all three events.
    }
}

const UNICYCLES: &str = r#"
name = "checkpoint unicycles"
duration = 40.0
dt = 0.01
record_every = 0.5
[robot]
model = "unicycle"
mass = 1.0
radius = 1.0
[[robots]]
position = [0.0, 0.0]
heading = 0.3
[[robots]]
position = [15.0, 0.0]
[[robots]]
position = [0.0, 15.0]
heading = -1.0
[[robots]]
position = [12.0, 14.0]
model = "point"
[target]
kind = "linear"
p0 = [80.0, 60.0]
velocity = [0.2, 0.1]
"#;

#[test]
fn unicycles_resume_byte_identical() {
    let path = temp_dir("ckpt-scenario-unicycles").join("unicycles.toml");
    std::fs::write(&path, UNICYCLES).unwrap();
    for backend in ["ideal", "rapier"] {
        stop_and_resume("unicycles", &path, backend, ["40", "13.37", "2"], &[], &[]);
    }
}

#[test]
fn threads_resume_byte_identical() {
    // Stopped on 2 threads, resumed on 1, and the other way round; noise and events too.
    let sc = fig8_9_with("threads", NOISY);
    for backend in ["ideal", "rapier"] {
        stop_and_resume(
            "threads2-1",
            &sc,
            backend,
            ["30", "11.11", "2"],
            &["--threads", "2"],
            &[],
        );
        stop_and_resume(
            "threads1-2",
            &sc,
            backend,
            ["30", "11.11", "2"],
            &[],
            &["--threads", "2"],
        );
    }
}

#[test]
fn a_resumed_run_resumes_again() {
    // Stop at 10 s, resume to 20 s (checkpointing on), resume again to 45 s.
    let sc = shipped("paper_fig8_9");
    let dir = temp_dir("ckpt-twice");
    let (full, part) = (dir.join("full"), dir.join("part"));
    ok(
        &[
            "run",
            s(&sc),
            "--backend",
            "rapier",
            "--duration",
            "45",
            "--out",
            s(&full),
        ],
        &[],
    );
    ok(
        &[
            "run",
            s(&sc),
            "--backend",
            "rapier",
            "--duration",
            "10",
            "--checkpoint-every",
            "4",
            "--out",
            s(&part),
        ],
        &[],
    );
    ok(&["resume", s(&part), "--duration", "20"], &[]);
    let info = swarmfind::sim::Checkpoint::read(&part.join("checkpoint")).unwrap().info;
    assert_eq!(info.t, 20.0, "the resumed run went on writing checkpoints, every 4 s");
    ok(&["resume", s(&part), "--duration", "45"], &[]);
    assert_same_outputs(&full, &part);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_killed_part_way_resumes_byte_identical() {
    // SIGKILL once a checkpoint is there: the streamed files are only the killed
    // run's hidden temporaries, which the resumed run takes up.
    let sc = shipped("paper_fig8_9");
    let dir = temp_dir("ckpt-killed");
    let (full, part) = (dir.join("full"), dir.join("part"));
    ok(&["run", s(&sc), "--backend", "rapier", "--out", s(&full)], &[]);
    let mut child = bin()
        .args([
            "run",
            s(&sc),
            "--backend",
            "rapier",
            "--quiet",
            "--checkpoint-every",
            "20",
            "--out",
            s(&part),
        ])
        .spawn()
        .unwrap();
    let start = Instant::now();
    let checkpoint = part.join("checkpoint");
    while !checkpoint.is_file() {
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint within 120 s");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first checkpoint"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!part.join("summary.json").exists(), "killed before its end");
    assert!(
        !part.join("trajectory.csv").exists(),
        "a killed run leaves no trajectory.csv"
    );
    let hidden = std::fs::read_dir(&part)
        .unwrap()
        .flatten()
        .any(|e| e.file_name().to_string_lossy().starts_with(".trajectory.csv.tmp."));
    assert!(
        hidden,
        "the killed run's temporary trajectory is what the resumed run takes up"
    );
    ok(&["resume", s(&part)], &[]);
    assert_same_outputs(&full, &part);
    let left: Vec<String> = std::fs::read_dir(&part)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(
        left.is_empty(),
        "the resumed run clears the temporaries it took up: {left:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A stopped run's directory, with its checkpoint at 4 s (`extra`: more arguments of `run`).
fn stopped_run(name: &str, scenario: &Path, extra: &[&str]) -> PathBuf {
    let out = temp_dir(&format!("ckpt-bad-{name}")).join("run");
    let mut args = vec![
        "run",
        s(scenario),
        "--backend",
        "ideal",
        "--duration",
        "5",
        "--checkpoint-every",
        "2",
        "--out",
        s(&out),
    ];
    args.extend_from_slice(extra);
    ok(&args, &[]);
    out
}

/// `swarmfind resume DIR ARGS` exits 2 with `phrase` and the checkpoint's path in its message.
fn refuses(dir: &Path, args: &[&str], phrase: &str) {
    let out = bin().arg("resume").arg(dir).args(args).arg("--quiet").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(phrase), "`{phrase}` in\n{stderr}");
    assert!(
        stderr.contains(s(&dir.join("checkpoint"))),
        "the file named in\n{stderr}"
    );
}

#[test]
fn a_bad_checkpoint_is_refused_with_exit_code_2() {
    let dir = stopped_run("file", &shipped("paper_fig8_9"), &[]);
    let path = dir.join("checkpoint");
    let good = std::fs::read(&path).unwrap();
    let before = std::fs::read(dir.join("trajectory.csv")).unwrap();
    // Truncated: half of it, and the header alone cut short.
    std::fs::write(&path, &good[..good.len() / 2]).unwrap();
    refuses(&dir, &[], "truncated");
    std::fs::write(&path, &good[..10]).unwrap();
    refuses(&dir, &[], "truncated");
    // Corrupted: one bit of the body flipped.
    let mut bad = good.clone();
    let k = good.len() - 7;
    bad[k] ^= 0x10;
    std::fs::write(&path, &bad).unwrap();
    refuses(&dir, &[], "corrupted");
    // Another format version.
    let mut other = good.clone();
    other[8..12].copy_from_slice(&99u32.to_le_bytes());
    std::fs::write(&path, &other).unwrap();
    refuses(&dir, &[], "format version 99");
    // Not a checkpoint at all.
    std::fs::write(&path, b"trajectory and metrics, not a checkpoint").unwrap();
    refuses(&dir, &[], "not a swarmfind checkpoint");
    // A refused checkpoint changes nothing in the directory.
    assert_eq!(std::fs::read(dir.join("trajectory.csv")).unwrap(), before);
    // The good one still resumes.
    std::fs::write(&path, &good).unwrap();
    ok(&["resume", s(&dir), "--duration", "6"], &[]);
    std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
}

#[test]
fn a_checkpoint_of_another_scenario_is_refused_with_exit_code_2() {
    let a = stopped_run("scenario-a", &shipped("paper_fig8_9"), &[]);
    let other = fig8_9_with("seeded", "[sensing]\nposition_noise = 0.01\n");
    let b = stopped_run("scenario-b", &other, &[]);
    // Resumed with another scenario file.
    refuses(&a, &["--scenario", s(&other)], "another scenario");
    // Copied into the directory of another scenario's run.
    std::fs::copy(a.join("checkpoint"), b.join("checkpoint")).unwrap();
    refuses(
        &b,
        &["--scenario", s(&shipped("paper_fig8_9"))],
        "another scenario than the run in",
    );
    std::fs::remove_dir_all(a.parent().unwrap()).unwrap();
    std::fs::remove_dir_all(b.parent().unwrap()).unwrap();
}

#[test]
fn parquet_runs_resume_byte_identical() {
    // trajectory.parquet and metrics.parquet, stopped inside their first row
    // group (the row groups written before a checkpoint are tested in
    // record/parquet.rs: 2^20 rows take minutes in a debug build).
    for backend in ["ideal", "rapier"] {
        stop_and_resume(
            "parquet",
            &shipped("paper_fig8_9"),
            backend,
            ["60", "25.37", "5"],
            &["--record-format", "parquet"],
            &[],
        );
    }
    // With events, and the record format given by the scenario file.
    let path = temp_dir("ckpt-scenario-events-parquet").join("events.toml");
    std::fs::write(&path, format!("record_format = \"parquet\"\n{EVENTS}")).unwrap();
    stop_and_resume("events-parquet", &path, "rapier", ["30", "7.5", "1.5"], &[], &[]);
}

#[test]
fn a_parquet_table_that_is_not_the_checkpointed_one_is_refused_with_exit_code_2() {
    let out = stopped_run("parquet", &shipped("paper_fig8_9"), &["--record-format", "parquet"]);
    let path = out.join("trajectory.parquet");
    let good = std::fs::read(&path).unwrap();
    let refused = |phrase: &str| {
        let o = bin().arg("resume").arg(&out).arg("--quiet").output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(phrase), "`{phrase}` in\n{stderr}");
        assert!(stderr.contains(s(&path)), "the table named in\n{stderr}");
    };
    // Truncated: shorter than the checkpoint's bytes of it (its magic, before
    // the first row group is written).
    std::fs::write(&path, &good[..2]).unwrap();
    refused("does not hold the 4 bytes that the checkpoint recorded");
    // As long, but other bytes there.
    let mut other = good.clone();
    other[1] ^= 1;
    std::fs::write(&path, &other).unwrap();
    refused("does not hold the 4 bytes");
    // The run's own file resumes.
    std::fs::write(&path, &good).unwrap();
    ok(&["resume", s(&out), "--duration", "6"], &[]);
    std::fs::remove_dir_all(out.parent().unwrap()).unwrap();
}

#[test]
fn checkpoints_of_mcap_runs_are_refused_with_exit_code_2() {
    let dir = temp_dir("ckpt-mcap");
    let out = bin()
        .args([
            "run",
            s(&shipped("paper_fig8_9")),
            "--backend",
            "ideal",
            "--quiet",
            "--duration",
            "3",
        ])
        .args(["--record-format", "mcap", "--checkpoint-every", "1", "--out"])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("record_format = \"mcap\": checkpoints are not supported"),
        "{stderr}"
    );
    assert!(!dir.join("run").exists(), "nothing written");
    let out = bin()
        .args(["run", s(&shipped("paper_fig8_9")), "--backend", "ideal", "--quiet"])
        .args(["--checkpoint-every", "0", "--out"])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("must be a positive number of seconds"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigkill_at_100_moments_leaves_a_checkpoint_that_resumes_byte_identical() {
    // The run and then its resumptions are killed at pseudo-random moments, 100
    // times, checkpoint writes and the resumptions' copying of the tables
    // included (a checkpoint every 2 simulated s, a few ms of wall time each).
    // After every kill the checkpoint there, if any, must read (the previous or
    // the new one, never a torn one); at the end the run goes on from the last
    // and must equal the run that was never stopped.
    let sc = shipped("paper_fig8_9");
    let dir = temp_dir("ckpt-sigkill");
    let (full, part) = (dir.join("full"), dir.join("part"));
    ok(&["run", s(&sc), "--backend", "rapier", "--out", s(&full)], &[]);
    let checkpoint = part.join("checkpoint");
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let (mut kills, mut steps_seen) = (0, std::collections::BTreeSet::new());
    let (mut finished, mut mid_write) = (false, 0);
    while kills < 100 {
        let mut c = bin();
        if checkpoint.is_file() {
            c.args(["resume", s(&part), "--quiet"]);
        } else {
            c.args([
                "run",
                s(&sc),
                "--backend",
                "rapier",
                "--quiet",
                "--checkpoint-every",
                "2",
                "--out",
                s(&part),
            ]);
        }
        let mut child = c.stderr(std::process::Stdio::null()).spawn().unwrap();
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let wait = Duration::from_micros(3_000 + (seed >> 33) % 60_000);
        std::thread::sleep(wait);
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "a run that was not killed succeeds");
            finished = true;
            break;
        }
        child.kill().unwrap();
        child.wait().unwrap();
        kills += 1;
        // A kill in the middle of a checkpoint's write leaves its hidden temporary.
        for e in std::fs::read_dir(&part).into_iter().flatten().flatten() {
            if e.file_name().to_string_lossy().starts_with(".checkpoint.tmp.") {
                mid_write += 1;
                let _ = std::fs::remove_file(e.path());
            }
        }
        if checkpoint.is_file() {
            let c = swarmfind::sim::Checkpoint::read(&checkpoint)
                .unwrap_or_else(|e| panic!("after kill {kills}, the checkpoint does not read: {e}"));
            steps_seen.insert(c.info.step);
        }
    }
    eprintln!(
        "killed {kills} times, {mid_write} of them while a checkpoint was being written; \
         checkpoints seen at {} steps; finished unkilled: {finished}",
        steps_seen.len()
    );
    assert!(
        kills >= 10 && steps_seen.len() >= 5,
        "killed {kills} times, checkpoints seen at {} steps: the kills must fall along the run",
        steps_seen.len()
    );
    if !finished {
        ok(&["resume", s(&part)], &[]);
    }
    assert_same_outputs(&full, &part);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_finds_the_scenario_by_the_path_the_run_gave_or_by_scenario() {
    // Run from the repository's root with a relative path; resumed from elsewhere
    // the path does not resolve, and --scenario names the file: the records
    // keep the path as the run gave it.
    let dir = temp_dir("ckpt-path");
    let (full, part) = (dir.join("full"), dir.join("part"));
    let rel = "scenarios/paper_fig8_9.toml";
    for (out, extra) in [
        (&full, &["--duration", "30"][..]),
        (&part, &["--duration", "10", "--checkpoint-every", "3"][..]),
    ] {
        let status = bin()
            .current_dir(root())
            .args(["run", rel, "--backend", "ideal", "--quiet", "--out", s(out)])
            .args(extra)
            .status()
            .unwrap();
        assert!(status.success());
    }
    let out = bin()
        .current_dir(&dir)
        .args(["resume", s(&part), "--duration", "30", "--quiet"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("name it with --scenario FILE"), "{stderr}");
    assert!(stderr.contains(rel), "{stderr}");
    let status = bin()
        .current_dir(&dir)
        .args([
            "resume",
            s(&part),
            "--duration",
            "30",
            "--quiet",
            "--scenario",
            s(&shipped("paper_fig8_9")),
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let json = std::fs::read_to_string(part.join("scenario.json")).unwrap();
    assert!(json.contains(&format!("\"source\": \"{rel}\"")), "{json}");
    assert_same_outputs(&full, &part);
    std::fs::remove_dir_all(&dir).unwrap();
}
