//! `swarmfind robustness`: the committed docs/reports/ROBUSTNESS.md holds what the command
//! writes now, checked on a recomputed subset, and has the structure and figures the
//! full command gives it.
//!
//! The full report takes minutes (the regime's runs; see the README), too long for
//! CI, so `--subset` recomputes every row of one scan for the paper's runs and the
//! regime's rows at one of its values, and the two event sections (about 37 s of CPU),
//! and each of those rows must be in the committed report, in its section and order.

use std::path::Path;

use crate::common::{check_png, root, temp_dir};
use swarmfind_studies::robustness::{FIGURES, REGIME_SEEDS, SUBSET_REGIME_VALUE, SUBSET_SCAN};

/// The scans' headings and their figures' stems, in the report's order.
const SCANS: [(&str, &str); 7] = [
    ("## Position noise", "position_noise"),
    ("## Sensing delay", "delay"),
    ("## Observation loss", "drop_probability"),
    ("## Force limit", "max_force"),
    ("## Speed limit", "max_speed"),
    ("## Robots failing while the swarm forms", "fail"),
    ("## Wheeled robots (unicycles)", "unicycle"),
];

/// What `swarmfind robustness` runs: the report into `report`, from `scenarios`.
fn robustness(report: &Path, scenarios: &Path, seeds: u64, subset: bool) -> swarmfind::Result<String> {
    swarmfind_studies::robustness::write(&swarmfind_studies::robustness::Options {
        scenarios,
        report,
        regime_seeds: seeds,
        subset,
        progress: None,
    })
}

fn committed() -> String {
    std::fs::read_to_string(root().join("docs/reports/ROBUSTNESS.md")).expect("docs/reports/ROBUSTNESS.md is committed")
}

/// The sections of a report: each `## ` heading with the lines up to the next one.
fn sections(text: &str) -> Vec<(String, Vec<String>)> {
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    for line in text.lines() {
        if line.starts_with("## ") {
            out.push((line.to_string(), Vec::new()));
        } else if let Some((_, body)) = out.last_mut() {
            body.push(line.to_string());
        }
    }
    out
}

/// The lines that hold measurements: table rows and the lists of where claims break.
fn measured(lines: &[String]) -> Vec<&String> {
    lines
        .iter()
        .filter(|l| l.starts_with("| ") || l.starts_with("- paper_fig"))
        .collect()
}

#[test]
fn the_committed_report_holds_the_rows_the_command_recomputes() {
    let dir = temp_dir("robustness");
    let report = dir.join("ROBUSTNESS.md");
    robustness(&report, &root().join("scenarios"), REGIME_SEEDS, true).unwrap_or_else(|e| panic!("{e}"));
    assert!(!dir.join(FIGURES).exists(), "the subset draws no figures");
    let fresh = std::fs::read_to_string(&report).expect("the subset report");
    let fresh_sections = sections(&fresh);
    let committed_sections = sections(&committed());
    let names: Vec<&str> = fresh_sections.iter().map(|(h, _)| h.as_str()).collect();
    assert_eq!(
        names,
        [
            "## Sensing delay",
            "## Delay and the stability monitor",
            "## A free robot added late: swarm-finding on demand",
            "## A failed robot left in the swarm's path",
        ]
    );
    let mut checked = 0;
    for (heading, lines) in &fresh_sections {
        let (_, theirs) = committed_sections
            .iter()
            .find(|(h, _)| h == heading)
            .unwrap_or_else(|| panic!("no `{heading}` in docs/reports/ROBUSTNESS.md"));
        // each recomputed line, in order, among the committed section's lines
        let mut rest = theirs.iter();
        for line in measured(lines) {
            assert!(
                rest.any(|l| l == line),
                "`{line}` (in `{heading}`) is not in docs/reports/ROBUSTNESS.md (or not in order): run \
                 `cargo run --release -- robustness` and commit docs/reports/ROBUSTNESS.md and docs/reports/{FIGURES}/"
            );
            checked += 1;
        }
    }
    // 2 controllers x (a header, 3 runs x 6 delays, 3 break lines), the regime's header
    // and 2 rows, the delay section's header, 6 paper rows and 1 regime row, and the
    // event sections' headers and rows (2 runs x 2 backends, 1 run x 2 backends)
    assert_eq!(checked, 2 * (1 + 3 * 6 + 3) + 3 + 8 + (1 + 4) + (1 + 2), "{fresh}");
    // The robot added late joins on both backends, and nothing touches.
    for backend in ["ideal", "rapier"] {
        let row = format!("| paper_fig8_9.toml + a robot added at t = 750 s | {backend} |");
        let line = fresh
            .lines()
            .find(|l| l.starts_with(&row))
            .expect("the late robot's row");
        assert!(line.contains("| 5/5 | yes |"), "{line}");
    }
    let at = format!("| {SUBSET_REGIME_VALUE} s | dang_horn | ");
    assert!(
        fresh
            .lines()
            .any(|l| l.starts_with(&at) && l.contains(&format!("/{REGIME_SEEDS} |"))),
        "{fresh}"
    );
    assert!(fresh.contains(&format!("`{SUBSET_SCAN}`")));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_committed_report_has_every_scan_with_its_tables_and_figure() {
    let text = committed();
    let secs = sections(&text);
    let headings: Vec<&str> = secs.iter().map(|(h, _)| h.as_str()).collect();
    let mut expected: Vec<&str> = SCANS.iter().map(|(h, _)| *h).collect();
    expected.push("## Delay and the stability monitor");
    expected.push("## A free robot added late: swarm-finding on demand");
    expected.push("## A failed robot left in the swarm's path");
    assert_eq!(headings, expected);
    let figures = root().join("docs/reports").join(FIGURES);
    for ((heading, stem), (_, lines)) in SCANS.iter().zip(&secs) {
        let body = lines.join("\n");
        let link = format!("]({FIGURES}/{stem}.png)");
        assert!(body.contains(&link), "{heading}: no {link}");
        check_png(&figures.join(format!("{stem}.png")), (1200, 820));
        for sub in [
            "### The paper's runs, dang_horn",
            "### The paper's runs, olfati_saber, d = 20 m",
            &format!("### The regime, {REGIME_SEEDS} scenarios per setting"),
        ] {
            assert!(body.contains(sub), "{heading}: no `{sub}`");
        }
        // the regime: a row per value and controller, each out of REGIME_SEEDS scenarios
        let regime = &body[body.find("### The regime").expect("a regime table")..];
        let rows: Vec<&str> = regime
            .lines()
            .filter(|l| l.starts_with("| ") && !l.starts_with("| value"))
            .collect();
        assert!(rows.len() >= 8 && rows.len().is_multiple_of(2), "{heading}: {rows:?}");
        for pair in rows.chunks(2) {
            assert!(pair[0].contains("| dang_horn |") && pair[1].contains("| olfati_saber, d = 20 m |"));
            assert_eq!(pair[0].matches(&format!("/{REGIME_SEEDS} |")).count(), 5, "{}", pair[0]);
        }
        // the paper's robots, in the regime the no-contact test runs: never a contact
        assert!(
            rows[0].contains(&format!("| dang_horn | {REGIME_SEEDS}/{REGIME_SEEDS} |")),
            "{heading}: {}",
            rows[0]
        );
        assert!(regime.contains("- dang_horn: ") && regime.contains("- olfati_saber, d = 20 m: "));
    }
    // the paper's robots hold the claims of Figs. 8-9 in every scan's baseline row
    assert!(text.matches("| paper_fig8_9 | 3/3 | 3/3 | 3/3 | 3/3 |").count() >= 2 * SCANS.len());
    // exactly the linked figures are committed
    let mut committed_figures: Vec<String> = std::fs::read_dir(&figures)
        .expect("docs/reports/robustness/")
        .map(|e| e.expect("an entry").file_name().to_string_lossy().into_owned())
        .collect();
    committed_figures.sort();
    let mut linked: Vec<String> = SCANS.iter().map(|(_, s)| format!("{s}.png")).collect();
    linked.sort();
    assert_eq!(committed_figures, linked);
    // the delay section: the derived margins and the commands
    assert!(
        text.contains("| 20 (r0: the formation) | 3.6 | 4.71 |"),
        "the delay margin at r0"
    );
    assert!(text.contains("`swarmfind robustness`") && text.contains("--subset"));
    assert!(!text.contains("wall"), "no wall times in the report");
}

#[test]
fn a_missing_scenario_directory_is_bad_input_and_writes_nothing() {
    let dir = temp_dir("robustness-missing");
    let report = dir.join("docs").join("ROBUSTNESS.md");
    let e = robustness(&report, &dir.join("no-such-dir"), 1, false).expect_err("no scenarios");
    assert_eq!(e.exit_code(), 2);
    let stderr = e.to_string();
    assert!(stderr.contains("paper_fig6_7.toml"), "{stderr}");
    assert!(!Path::new(&dir.join("docs")).exists(), "nothing is written");
    std::fs::remove_dir_all(&dir).ok();
}
