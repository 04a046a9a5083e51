//! Atomic outputs: a run killed with SIGKILL part-way leaves every output file
//! either as the previous complete run left it or as a complete new one, never
//! torn; the next run sweeps the killed run's hidden temporary files away.

use std::path::Path;
use std::time::{Duration, Instant};

use crate::bin;
use crate::common::{root, temp_dir};

const FILES: [&str; 5] = [
    "trajectory.csv",
    "metrics.csv",
    "summary.json",
    "contacts.csv",
    "scenario.json",
];

fn run_stress(dir: &Path, seconds: &str) -> std::process::Command {
    let mut c = bin();
    c.arg("run")
        .arg(root().join("scenarios/stress_10k.toml"))
        .args(["--backend", "ideal", "--quiet", "--duration", seconds, "--out"])
        .arg(dir);
    c
}

/// A CSV is whole: a header, then rows with as many fields as the header, and a final newline.
fn whole_csv(name: &str, bytes: &[u8]) -> Result<(), String> {
    let text = std::str::from_utf8(bytes).map_err(|e| format!("{name}: not UTF-8: {e}"))?;
    if !text.ends_with('\n') {
        return Err(format!("{name}: does not end with a newline"));
    }
    let mut lines = text.lines();
    let header = lines.next().ok_or(format!("{name}: empty"))?;
    let n = header.split(',').count();
    for (k, l) in lines.enumerate() {
        if l.split(',').count() != n {
            return Err(format!("{name}: row {k} has the wrong number of fields: {l}"));
        }
    }
    Ok(())
}

fn whole(name: &str, bytes: &[u8]) -> Result<(), String> {
    if name.ends_with(".json") {
        serde_json::from_slice::<serde_json::Value>(bytes)
            .map(|_| ())
            .map_err(|e| format!("{name}: {e}"))
    } else {
        whole_csv(name, bytes)
    }
}

fn temp_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') && n.contains(".tmp."))
        .collect()
}

#[test]
fn sigkill_mid_run_leaves_old_or_whole_files() {
    let dir = temp_dir("atomic-kill");
    // A complete previous run: 10 s of the 10 000-robot stress swarm.
    let out = run_stress(&dir, "10").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let previous: Vec<Vec<u8>> = FILES.iter().map(|f| std::fs::read(dir.join(f)).unwrap()).collect();
    for (f, b) in FILES.iter().zip(&previous) {
        whole(f, b).unwrap();
    }
    // Kill runs at different points after their trajectory starts streaming.
    for (k, extra) in [0u64, 300, 1500].into_iter().enumerate() {
        let mut child = run_stress(&dir, "100000").spawn().unwrap();
        let tmp = dir.join(format!(".trajectory.csv.tmp.{}", child.id()));
        let start = Instant::now();
        // Part-way: the hidden trajectory holds at least 1 MiB (about 20 000 rows).
        loop {
            if std::fs::metadata(&tmp).map(|m| m.len() >= 1 << 20).unwrap_or(false) {
                break;
            }
            assert!(
                child.try_wait().unwrap().is_none(),
                "kill {k}: the run ended before it could be killed"
            );
            assert!(start.elapsed() < Duration::from_secs(120), "kill {k}: no temp file");
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(extra));
        child.kill().unwrap(); // SIGKILL on Unix
        let status = child.wait().unwrap();
        assert!(!status.success(), "kill {k}: the run was killed, not finished");
        assert!(tmp.exists(), "kill {k}: the killed run's temporary file is left behind");
        for (f, old) in FILES.iter().zip(&previous) {
            match std::fs::read(dir.join(f)) {
                Err(e) => assert_eq!(e.kind(), std::io::ErrorKind::NotFound, "kill {k}: {f}: {e}"),
                Ok(now) if &now == old => {}
                Ok(now) => whole(f, &now).unwrap_or_else(|e| panic!("kill {k}: torn file: {e}")),
            }
        }
        // Only scenario.json is written before the loop starts; the streamed and
        // end-of-run files are still the previous run's.
        for f in ["trajectory.csv", "metrics.csv", "summary.json", "contacts.csv"] {
            let i = FILES.iter().position(|x| *x == f).unwrap();
            assert!(
                std::fs::read(dir.join(f)).unwrap() == previous[i],
                "kill {k}: {f} changed"
            );
        }
    }
    // A complete run over the debris sweeps the temporary files away.
    assert!(!temp_files(&dir).is_empty());
    let out = run_stress(&dir, "10").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(temp_files(&dir), Vec::<String>::new());
    for f in FILES {
        whole(f, &std::fs::read(dir.join(f)).unwrap()).unwrap();
    }
}

#[test]
fn the_completeness_checks_can_fail() {
    assert!(whole_csv("a.csv", b"t,x\n0,1\n").is_ok());
    assert!(whole_csv("a.csv", b"t,x\n0,1\n0").is_err(), "no final newline");
    assert!(whole_csv("a.csv", b"t,x\n0,1\n0\n").is_err(), "a short row");
    assert!(whole("s.json", b"{\"a\": 1}").is_ok());
    assert!(whole("s.json", b"{\"a\": ").is_err());
}
