//! `swarmfind falsification`: the regime scenario's rows of the committed
//! docs/reports/FALSIFICATION.md are what the command computes now (`subset`),
//! the committed regime scenario is the no-contact test's, and each committed
//! counterexample reproduces the clearance the report gives it.

use swarmfind::backend::BackendKind;
use swarmfind::scenario::Scenario;
use swarmfind_studies::falsification_report::{AXES, Options, REGIME_SEED, write};
use swarmfind_studies::robustness::regime;

use crate::common::{root, temp_dir};

/// The section of `base` in a report: from its heading to the next.
fn section<'a>(text: &'a str, base: &str) -> &'a str {
    let start = text
        .find(&format!("### `{base}`"))
        .unwrap_or_else(|| panic!("no section of {base}"));
    let rest = &text[start..];
    let end = rest[4..].find("\n### ").map_or(rest.len(), |k| k + 5);
    &rest[..end]
}

#[test]
fn the_regime_rows_are_what_the_command_writes() {
    let dir = temp_dir("falsification-report");
    std::fs::create_dir_all(dir.join("falsification")).unwrap();
    let base = format!("regime_seed{REGIME_SEED}");
    std::fs::copy(
        root().join(format!("docs/reports/falsification/{base}.toml")),
        dir.join(format!("falsification/{base}.toml")),
    )
    .unwrap();
    let report = dir.join("FALSIFICATION.md");
    let fresh = write(&Options {
        scenarios: &root().join("scenarios"),
        report: &report,
        subset: true,
        jobs: Some(2),
        progress: None,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let committed = std::fs::read_to_string(root().join("docs/reports/FALSIFICATION.md")).unwrap();
    assert_eq!(
        section(&fresh, &base),
        section(&committed, &base),
        "docs/reports/FALSIFICATION.md is stale: run `cargo run --release -- falsification` and commit it"
    );
    // Every axis has its row; every paper scenario its section; nothing of this machine.
    for axis in &AXES {
        assert!(
            section(&fresh, &base).contains(&format!("\n| {} |", axis.name)),
            "{}",
            axis.name
        );
    }
    for stem in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        assert!(committed.contains(&format!("### `{stem}`")), "{stem}");
    }
    assert!(!committed.contains(dir.to_string_lossy().as_ref()));
    assert!(!committed.contains(root().to_string_lossy().as_ref()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_committed_regime_scenario_is_the_no_contact_tests() {
    let committed =
        std::fs::read_to_string(root().join(format!("docs/reports/falsification/regime_seed{REGIME_SEED}.toml")))
            .unwrap();
    assert_eq!(committed, regime::scenario_toml(REGIME_SEED, &regime::PAPER));
}

#[test]
fn each_committed_counterexample_touches_as_the_report_says() {
    let committed = std::fs::read_to_string(root().join("docs/reports/FALSIFICATION.md")).unwrap();
    let mut checked = 0;
    for (at, _) in committed.match_indices("([counterexample](") {
        let rest = &committed[at + "([counterexample](".len()..];
        let file = &rest[..rest.find(')').unwrap()];
        let clearance: f64 = rest
            .split("clearance ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .unwrap()
            .parse()
            .unwrap();
        // The regime's counterexamples only: the paper runs take too long for CI.
        if !file.contains("regime_seed") {
            continue;
        }
        let s = Scenario::from_file(&root().join("docs/reports").join(file)).unwrap();
        let o = crate::common::run(&s, BackendKind::Ideal);
        let d = o
            .summary
            .min_robot_distance
            .unwrap()
            .min(o.summary.min_obstacle_distance.unwrap_or(f64::INFINITY) + 1.0);
        let gap = d - 2.0;
        assert!(gap < 0.0, "{file}: {gap}");
        assert_eq!(format!("{gap:.3}"), format!("{clearance:.3}"), "{file}");
        checked += 1;
    }
    // Whether the regime breaks is what the report found; each file it names is checked.
    assert_eq!(checked, committed.matches("falsification/regime_seed").count() - 1);
}
