//! `swarmfind robustness`: the committed docs/ROBUSTNESS.md is exactly what the
//! command writes now (it runs the paper's three scenarios under every
//! imperfection, about 40 s of CPU on the ideal backend).

mod common;

use common::{bin, root, temp_dir};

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
    let committed =
        std::fs::read_to_string(root().join("docs").join("ROBUSTNESS.md")).expect("docs/ROBUSTNESS.md is committed");
    if fresh != committed {
        let (n, (a, b)) = committed
            .lines()
            .chain(std::iter::repeat(""))
            .zip(fresh.lines().chain(std::iter::repeat("")))
            .enumerate()
            .find(|(_, (a, b))| a != b)
            .expect("the texts differ somewhere");
        panic!(
            "docs/ROBUSTNESS.md is stale (rerun `swarmfind robustness`); line {}:\n committed: {a}\n fresh:     {b}",
            n + 1
        );
    }
    // Every scan is there, with its table, and the paper's robots hold the claims
    // of Figs. 6-7 and 8-9 (the baseline rows).
    for title in [
        "## Position noise",
        "## Sensing delay",
        "## Observation loss",
        "## Force limit",
        "## Speed limit",
        "## Robots failing while the swarm forms",
    ] {
        assert!(fresh.contains(title), "{title}");
    }
    assert!(
        fresh.contains("| 0 m | paper_fig8_9 | 3/3 | 3/3 | 3/3 | 3/3 |"),
        "{fresh}"
    );
}
