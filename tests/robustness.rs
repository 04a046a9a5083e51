//! `swarmfind robustness`: the committed docs/ROBUSTNESS.md is exactly what the
//! command writes now (it runs the paper's three scenarios under every
//! imperfection, about 40 s of CPU on the ideal backend).

mod common;

use common::{assert_committed, bin, root, temp_dir};

#[test]
fn committed_robustness_report_is_what_the_command_writes() {
    let dir = temp_dir("robustness");
    let report = dir.join("ROBUSTNESS.md");
    let out = bin()
        .arg("robustness")
        .arg("--report")
        .arg(&report)
        .arg("--scenarios")
        .arg(root().join("scenarios"))
        .arg("--quiet")
        .output()
        .expect("swarmfind runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {stderr}", out.status.code());
    let fresh = std::fs::read_to_string(&report).expect("the report");
    assert_committed(
        "docs/ROBUSTNESS.md",
        &fresh,
        "Run `cargo run --release -- robustness` and commit docs/ROBUSTNESS.md.",
    );
    // Every scan is there, with its table, and the paper's robots hold the claims
    // of Figs. 6-7 and 8-9 (the baseline rows).
    for title in [
        "## Position noise",
        "## Sensing delay",
        "## Observation loss",
        "## Force limit",
        "## Speed limit",
        "## Robots failing while the swarm forms",
        "## A free robot added late: swarm-finding on demand",
        "## A failed robot left in the swarm's path",
    ] {
        assert!(fresh.contains(title), "{title}");
    }
    assert!(
        fresh.contains("| 0 m | paper_fig8_9 | 3/3 | 3/3 | 3/3 | 3/3 |"),
        "{fresh}"
    );
    // The robot added late joins on both backends, and nothing touches.
    for backend in ["ideal", "rapier"] {
        let row = format!("| paper_fig8_9.toml + a robot added at t = 750 s | {backend} |");
        let line = fresh
            .lines()
            .find(|l| l.starts_with(&row))
            .expect("the late robot's row");
        assert!(line.contains("| 5/5 | yes |"), "{line}");
    }
}
