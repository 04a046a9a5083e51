//! Impossible sizes are refused at once (issue 14): a random group whose count is
//! above its region's packing bound, and a sweep of a million runs. The binary
//! runs under a time limit kept by the harness: a call that has not answered
//! within `LIMIT` is killed and the test fails (no timing is asserted otherwise).

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use swarmfind::sweep::limits::{DEFAULT_MAX_RUNS, check_size};
use swarmfind::sweep::{Shard, Sweep};

/// Far more than a refusal needs, far less than the 58 s the 3,000,000-robot disc took before.
const LIMIT: Duration = Duration::from_secs(10);

/// Runs `cmd`, killing it and failing if it has not exited within [`LIMIT`].
fn answer_within_limit(mut cmd: Command) -> Output {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("swarmfind starts");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > LIMIT {
            child.kill().ok();
            child.wait().ok();
            panic!("{cmd:?} did not answer within {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn check(dir: &Path, name: &str, group: &str) -> (Option<i32>, String) {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(
        &file,
        format!(
            "name = \"{name}\"\nduration = 1.0\ndt = 0.01\n[[robot_groups]]\n{group}\n\
             [target]\nkind = \"linear\"\np0 = [0.0, 500.0]\nvelocity = [0.0, 0.0]\n"
        ),
    )
    .unwrap();
    let mut cmd = crate::bin();
    cmd.arg("check").arg(&file);
    let out = answer_within_limit(cmd);
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn groups_above_their_packing_bound_are_refused_at_once() {
    let dir = crate::common::temp_dir("packing");
    // The case: a disc of radius 10 m holds at most pi 11.5^2 / (pi 1.5^2) = 58 robots 3 m apart.
    let (code, err) = check(
        &dir,
        "disc",
        "kind = \"random_disc\"\ncenter = [0.0, 0.0]\nradius = 10.0\ncount = 3000000",
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("disc.toml:8:9: field `robot_groups[0].count`"), "{err}");
    assert!(
        err.contains("3000000 robots at least 3 m apart cannot fit in this region: it holds at most 58"),
        "{err}"
    );
    // A box 30 m x 20 m at min_spacing 2: (600 + 100 * 1 + pi) / pi = 223.8.
    let (code, err) = check(
        &dir,
        "box",
        "kind = \"random_box\"\nmin = [0.0, 0.0]\nmax = [30.0, 20.0]\nmin_spacing = 2.0\ncount = 3999999",
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("field `robot_groups[0].count`"), "{err}");
    assert!(err.contains("it holds at most 223 (a packing bound)"), "{err}");
    // At the bound's edge the generator still gets its chance (and here fails quickly).
    let (code, err) = check(
        &dir,
        "edge",
        "kind = \"random_disc\"\ncenter = [0.0, 0.0]\nradius = 10.0\ncount = 58",
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("could not place 58 robots"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A sweep of `seeds` seeds x `values` values of `params.link.k3` on the paper's fig. 8-9 run.
fn sweep_file(dir: &Path, seeds: usize, values: usize) -> std::path::PathBuf {
    let base = crate::common::root().join("scenarios/paper_fig8_9.toml");
    let seeds: Vec<String> = (0..seeds).map(|s| s.to_string()).collect();
    let values: Vec<String> = (0..values).map(|v| format!("{}.0", v + 1)).collect();
    let file = dir.join("huge.toml");
    std::fs::write(
        &file,
        format!(
            "base = \"{}\"\nseeds = [{}]\n\n[grid]\n\"params.link.k3\" = [{}]\n",
            base.display(),
            seeds.join(", "),
            values.join(", ")
        ),
    )
    .unwrap();
    file
}

#[test]
fn a_sweep_of_a_million_runs_is_refused_at_once() {
    let dir = crate::common::temp_dir("huge-sweep");
    let file = sweep_file(&dir, 1000, 1000);
    let out_dir = dir.join("out");
    let mut cmd = crate::bin();
    cmd.arg("sweep").arg(&file).arg("--out").arg(&out_dir).arg("--quiet");
    let out = answer_within_limit(cmd);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("huge.toml:4:1: field `grid`"), "{err}");
    assert!(err.contains("the grid and the seeds make 1000000 runs"), "{err}");
    assert!(err.contains("--allow-large") && err.contains("--shard K/N"), "{err}");
    assert!(!out_dir.join("runs").exists(), "nothing was started");

    // The library refuses the same; a shard of few enough runs, or the flag, is let through.
    let sweep = Sweep::from_file(&file).unwrap();
    assert_eq!(sweep.len(), 1_000_000);
    assert!(check_size(&sweep, None, false).is_err());
    let e = check_size(&sweep, Some(Shard { k: 3, n: 8 }), false).unwrap_err();
    assert!(
        e.to_string()
            .contains("shard 3/8 of this sweep holds 125000 of its 1000000 runs"),
        "{e}"
    );
    assert!(check_size(&sweep, Some(Shard { k: 1, n: 10 }), false).is_ok());
    assert!(check_size(&sweep, None, true).is_ok());
    // The limit itself: 100 000 runs pass, 101 000 do not.
    let at = Sweep::from_file(&sweep_file(&dir, 100, DEFAULT_MAX_RUNS / 100)).unwrap();
    assert!(check_size(&at, None, false).is_ok());
    let over = Sweep::from_file(&sweep_file(&dir, DEFAULT_MAX_RUNS / 1000 + 1, 1000)).unwrap();
    assert_eq!(over.len(), DEFAULT_MAX_RUNS + 1000);
    assert!(check_size(&over, None, false).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
