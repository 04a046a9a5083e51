//! Signals (docs/CHECKPOINTS.md, "Signals"): a run or a sweep sent SIGTERM or
//! SIGINT finishes its step, writes its checkpoint and its outputs so far, and
//! exits with code 75; resumed, its every output is the uninterrupted run's.
//! A run that cannot be checkpointed (recorded as MCAP) exits with 128 + the signal. A sweep
//! killed outright resumes its runs in flight from their periodic checkpoints.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::bin;
use crate::checkpoint::assert_same_outputs;
use crate::common::{root, temp_dir};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn shipped(stem: &str) -> PathBuf {
    root().join(format!("scenarios/{stem}.toml"))
}

/// `swarmfind ARGS --quiet`, which must exit 0; its stdout.
fn ok(args: &[&str]) -> String {
    let out = bin().args(args).arg("--quiet").output().unwrap();
    assert!(
        out.status.success(),
        "swarmfind {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Waits (at most 120 s) until `ready()` while `child` runs, then a little
/// longer so that the run is well under way.
fn wait_until(child: &mut Child, what: &str, ready: impl Fn() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < Duration::from_secs(120), "not {what} within 120 s");
        assert!(child.try_wait().unwrap().is_none(), "the process ended before {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(300));
}

/// Starts `c` with its output captured (a few lines: the pipes do not fill).
fn spawn(c: &mut Command) -> Child {
    c.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

/// Sends `signal` (`TERM`, `INT`, `KILL`) to `child` and waits for it.
fn signal(child: Child, signal: &str) -> Output {
    assert!(bin_kill(signal, child.id()), "kill -{signal} {} failed", child.id());
    child.wait_with_output().unwrap()
}

fn bin_kill(signal: &str, pid: u32) -> bool {
    std::process::Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(pid.to_string())
        .status()
        .unwrap()
        .success()
}

/// Whether `dir` holds a file whose name starts with `prefix`.
fn has_file(dir: &Path, prefix: &str) -> bool {
    std::fs::read_dir(dir).is_ok_and(|d| d.flatten().any(|e| e.file_name().to_string_lossy().starts_with(prefix)))
}

fn stop_reason(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["stop_reason"].as_str().unwrap().to_string()
}

/// A run on `backend` recorded as `format` sent `sig` part-way, resumed by
/// `swarmfind resume DIR` without `--duration`: exit code 75, then the
/// uninterrupted run's files.
fn interrupted_run_resumes(sig: &str, scenario: &Path, backend: &str, duration: &str, format: &str) {
    let dir = temp_dir(&format!("interrupt-{sig}-{backend}-{format}"));
    let (full, part) = (dir.join("full"), dir.join("part"));
    let args = |out: &Path| -> Vec<String> {
        [
            "run",
            s(scenario),
            "--backend",
            backend,
            "--duration",
            duration,
            "--record-format",
            format,
            "--out",
            s(out),
        ]
        .map(String::from)
        .to_vec()
    };
    let full_args = args(&full);
    ok(&full_args.iter().map(String::as_str).collect::<Vec<_>>());
    let mut child = spawn(bin().args(args(&part)).arg("--quiet"));
    // No --checkpoint-every: the streamed trajectory is the sign the run is under way.
    wait_until(&mut child, "the run started", || {
        has_file(&part, &format!(".trajectory.{format}.tmp."))
    });
    let out = signal(child, sig);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "SIG{sig}: exit code 75; stderr:\n{stderr}");
    assert!(stderr.contains("swarmfind resume"), "how to go on, in\n{stderr}");
    assert!(part.join("checkpoint").is_file(), "SIG{sig}: a checkpoint written");
    assert_eq!(stop_reason(&part), "interrupted");
    // The outputs so far are finished: the uninterrupted run's first rows.
    if format == "parquet" {
        let (f, p) = (parquet_rows(&full), parquet_rows(&part));
        assert!(
            0 < p && p < f,
            "SIG{sig}: {p} of the whole trajectory's {f} rows, readable"
        );
    } else {
        let (f, p) = (
            std::fs::read(full.join("trajectory.csv")).unwrap(),
            std::fs::read(part.join("trajectory.csv")).unwrap(),
        );
        assert!(
            p.len() < f.len() && f.starts_with(&p),
            "SIG{sig}: a prefix of the whole trajectory"
        );
    }
    // Without --duration, to the interrupted run's own duration.
    ok(&["resume", s(&part)]);
    assert_same_outputs(&full, &part);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigterm_stops_a_rapier_run_with_a_checkpoint_and_exit_code_75() {
    interrupted_run_resumes("TERM", &shipped("bench_b_long_1k"), "rapier", "60", "csv");
}

#[test]
fn sigterm_stops_a_parquet_run_with_a_checkpoint_and_exit_code_75() {
    // Long enough (some 3 s) that the signal lands mid-run on a fast machine.
    interrupted_run_resumes("TERM", &shipped("bench_b_long_10k"), "ideal", "30", "parquet");
}

#[test]
fn sigint_stops_an_ideal_run_with_a_checkpoint_and_exit_code_75() {
    interrupted_run_resumes("INT", &shipped("bench_b_long_10k"), "ideal", "30", "csv");
}

#[test]
fn an_interrupted_run_that_cannot_be_resumed_exits_with_128_plus_the_signal() {
    // run.mcap cannot be taken up again: no checkpoint, the outputs so far
    // finished (run.mcap with its summary section), exit code 128 + 15.
    let dir = temp_dir("interrupt-mcap").join("run");
    let sc = shipped("bench_b_long_1k");
    let mut child = spawn(
        bin()
            .args([
                "run",
                s(&sc),
                "--backend",
                "rapier",
                "--record-format",
                "mcap",
                "--quiet",
            ])
            .arg("--out")
            .arg(&dir),
    );
    wait_until(&mut child, "the run started", || dir.join("scenario.json").is_file());
    let out = signal(child, "TERM");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("cannot be resumed"), "{stderr}");
    assert!(!dir.join("checkpoint").exists());
    assert_eq!(stop_reason(&dir), "interrupted");
    let mcap = std::fs::read(dir.join("run.mcap")).unwrap();
    let magic = b"\x89MCAP0\r\n";
    assert!(
        mcap.len() > 2 * magic.len() && mcap.starts_with(magic) && mcap.ends_with(magic),
        "a finished run.mcap"
    );
    std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
}

/// The number of rows of `dir/trajectory.parquet` (which must read).
fn parquet_rows(dir: &Path) -> i64 {
    let file = std::fs::File::open(dir.join("trajectory.parquet")).unwrap();
    let reader = parquet::file::reader::SerializedFileReader::new(file).unwrap();
    parquet::file::reader::FileReader::metadata(&reader)
        .file_metadata()
        .num_rows()
}

/// A sweep of 4 runs of about a second each (1,024 robots, 60 s at dt 0.01).
fn slow_sweep(dir: &Path) -> PathBuf {
    let file = dir.join("slow.toml");
    let text = format!(
        "base = \"{}\"\nseeds = [1, 2, 3, 4]\n[grid]\ninitial_jitter = [0.5]\nduration = [60.0]\n",
        s(&shipped("bench_b_long_1k"))
    );
    std::fs::write(&file, text).unwrap();
    file
}

/// `sweep.csv` without its `wall_seconds` column.
fn table_without_wall(path: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().clone();
    let wall = header.iter().position(|h| h == "wall_seconds").unwrap();
    let keep = |rec: &csv::StringRecord| -> Vec<String> {
        rec.iter()
            .enumerate()
            .filter(|&(i, _)| i != wall)
            .map(|(_, c)| c.to_string())
            .collect()
    };
    let mut rows = vec![keep(&header)];
    rows.extend(r.records().map(|rec| keep(&rec.unwrap())));
    rows
}

/// How many `runs/<id>/checkpoint` files `out` holds.
fn checkpoints(out: &Path) -> usize {
    (0..4)
        .filter(|id| out.join(format!("runs/{id}/checkpoint")).is_file())
        .count()
}

/// The `(resumed N)` of a sweep's report line.
fn resumed(stdout: &str) -> usize {
    let at = stdout.find("(resumed ").expect("the report line") + "(resumed ".len();
    stdout[at..].split(')').next().unwrap().parse().unwrap()
}

#[test]
fn a_sweep_sent_sigterm_resumes_its_runs_in_flight() {
    let dir = temp_dir("interrupt-sweep");
    let file = slow_sweep(&dir);
    let (full, part) = (dir.join("full"), dir.join("part"));
    let args = |out: &Path| ["sweep", s(&file), "--backend", "ideal", "--jobs", "2", "--out", s(out)].map(String::from);
    ok(&args(&full).each_ref().map(String::as_str));
    let mut child = spawn(bin().args(args(&part)).arg("--quiet"));
    wait_until(&mut child, "a run started", || part.join("runs/0/run.json").is_file());
    let out = signal(child, "TERM");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(75), "{stderr}");
    assert!(stderr.contains("interrupted") && stderr.contains("again"), "{stderr}");
    assert!(!part.join("sweep.csv").exists(), "an interrupted sweep writes no table");
    let saved = checkpoints(&part);
    assert!(saved >= 1, "the runs in flight saved checkpoints");
    let again = ok(&args(&part).each_ref().map(String::as_str));
    assert_eq!(resumed(&again), saved, "every saved run resumed: {again}");
    assert_eq!(checkpoints(&part), 0, "a run done drops its checkpoint");
    assert_eq!(
        table_without_wall(&part.join("sweep.csv")),
        table_without_wall(&full.join("sweep.csv"))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sweep_killed_outright_resumes_from_its_periodic_checkpoints() {
    // SIGKILL: nothing is saved at the kill, but every run wrote a checkpoint
    // every 5 simulated seconds, and their tables' hidden temporaries are kept.
    let dir = temp_dir("interrupt-sweep-kill");
    let file = slow_sweep(&dir);
    let (full, part) = (dir.join("full"), dir.join("part"));
    let args = |out: &Path| {
        [
            "sweep",
            s(&file),
            "--backend",
            "ideal",
            "--jobs",
            "2",
            "--keep-runs",
            "--out",
            s(out),
        ]
        .map(String::from)
    };
    ok(&args(&full).each_ref().map(String::as_str));
    let mut child = spawn(bin().args(args(&part)).args(["--checkpoint-every", "5", "--quiet"]));
    wait_until(&mut child, "a checkpoint", || part.join("runs/0/checkpoint").is_file());
    let out = signal(child, "KILL");
    assert_eq!(out.status.code(), None, "killed");
    let saved = checkpoints(&part);
    assert!(saved >= 1);
    let again = ok(&args(&part).each_ref().map(String::as_str));
    assert_eq!(resumed(&again), saved, "{again}");
    assert_eq!(
        table_without_wall(&part.join("sweep.csv")),
        table_without_wall(&full.join("sweep.csv"))
    );
    for id in 0..4 {
        let run = format!("runs/{id}");
        assert_same_outputs(&full.join(&run), &part.join(&run));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
