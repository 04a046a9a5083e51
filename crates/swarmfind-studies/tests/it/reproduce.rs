//! `swarmfind reproduce`: the committed report is exactly what the command writes now,
//! and its figures are there.

use std::collections::BTreeSet;
use std::path::Path;

use crate::common::{assert_committed, root, temp_dir};
use swarmfind_studies::reproduce::{Options, Written};

/// The figure files a report links under `reproduction/`.
fn linked_figures(report: &str) -> BTreeSet<String> {
    report
        .match_indices("](reproduction/")
        .map(|(at, m)| {
            let rest = &report[at + m.len()..];
            rest[..rest.find(')').expect("a closed link")].to_string()
        })
        .collect()
}

/// What `swarmfind reproduce` runs, from the scenarios in `scenarios`: its figures
/// into `dir/docs/reports/reproduction`, the report beside them, its runs into `dir/runs`.
fn reproduce(dir: &Path, scenarios: &Path) -> swarmfind::Result<Written> {
    swarmfind_studies::reproduce::write(&Options {
        scenarios,
        report: &dir.join("docs").join("REPRODUCTION.md"),
        figures: &dir.join("docs").join("reproduction"),
        runs: &dir.join("runs"),
        progress: None,
    })
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

#[test]
fn committed_report_is_what_the_command_writes() {
    let dir = temp_dir("reproduce");
    let figures = dir.join("docs").join("reproduction");
    let written = reproduce(&dir, &root().join("scenarios")).unwrap_or_else(|e| panic!("{e}"));

    // The report lands beside the figures' directory, and is the committed one.
    let fresh = std::fs::read_to_string(dir.join("docs").join("REPRODUCTION.md")).expect("the report");
    assert_committed(
        "docs/reports/REPRODUCTION.md",
        &fresh,
        "Run `cargo run --release -- reproduce` and commit docs/reports/REPRODUCTION.md and docs/reports/reproduction/.",
    );

    // Nothing of this machine or this run in it.
    let tmp = dir.to_string_lossy();
    assert!(
        !fresh.contains(tmp.as_ref()),
        "the report names the temporary directory"
    );
    assert!(!fresh.contains("wall"), "the report mentions wall times");

    // Every linked figure was drawn and is committed; no committed figure is unlinked.
    let linked = linked_figures(&fresh);
    assert!(linked.len() >= 3, "figures: {linked:?}");
    for f in &linked {
        assert!(is_png(&figures.join(f)), "{f} was not drawn");
        assert!(
            is_png(&root().join("docs/reports/reproduction").join(f)),
            "docs/reports/reproduction/{f} is not committed"
        );
    }
    let committed_figures: BTreeSet<String> = std::fs::read_dir(root().join("docs/reports/reproduction"))
        .expect("docs/reports/reproduction/")
        .map(|e| e.expect("an entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        committed_figures, linked,
        "docs/reports/reproduction/ holds exactly the linked figures"
    );

    // It says what it wrote; the base runs' outputs are kept for inspection.
    assert!(
        written.report.ends_with("REPRODUCTION.md"),
        "{}",
        written.report.display()
    );
    for stem in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        for backend in ["ideal", "rapier"] {
            let run = dir.join("runs").join(format!("{stem}-{backend}"));
            assert!(run.join("summary.json").is_file(), "{}", run.display());
        }
    }

    // The claims the brief asks for are rows of the report, on both backends.
    for row in [
        "| First two robots link",
        "| The swarm meets the obstacle",
        "| A link breaks in the obstacle window",
        "| R4 becomes a member",
        "| R4 passes between O1 and O2",
        "| R6 becomes a member",
        "| R7 becomes a member",
        "| R1-R3 centroid, with vs without R4: largest distance",
        "| R1-R5 centroid, with vs without R6 and R7: RMS over the run",
        "| At the end: distance from the centroid of all robots to the target",
    ] {
        assert!(fresh.contains(row), "no row `{row}`");
    }
    assert!(fresh.contains("| claim | paper | ideal | rapier | rapier vs paper |"));
    // The time-axis section: five hypotheses, each fitted on R4's join and checked on the
    // other events, then a verdict.
    let axis = &fresh[fresh.find("\n## Time axis\n").expect("a Time axis section")..];
    for (letter, symbol) in [("a", "v_max"), ("b", "u_max"), ("c", "alpha"), ("d", "m"), ("e", "c")] {
        let heading = format!("\n### ({letter}) ");
        let at = axis.find(&heading).unwrap_or_else(|| panic!("no section ({letter})"));
        let section = &axis[at..];
        assert!(
            section.contains(&format!("Fitted: **{symbol} = ")) || section.contains("No fit in the bracket"),
            "({letter}) has no fitted value"
        );
    }
    for row in [
        "| R4 becomes a member (**the fitting event**) | about 650 s (Fig. 8) |",
        "| Figs. 6-7 | The swarm meets the obstacle",
        "| Figs. 6-7 | A link breaks in the obstacle window",
        "| Figs. 8-9 | R4 passes between O1 and O2",
        "| Fig. 10 | R6 and R7 join after R1-R5",
        "### Verdict",
        "within a factor of 1.3",
    ] {
        assert!(axis.contains(row), "no `{row}` in the Time axis section");
    }
    assert!(fresh.contains("| claim | paper | base | far field printed | mass 10 kg |"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_missing_scenario_directory_is_bad_input_and_writes_nothing() {
    let dir = temp_dir("reproduce-missing");
    let e = reproduce(&dir, &dir.join("no-such-dir")).expect_err("no scenarios");
    assert_eq!(e.exit_code(), 2);
    let stderr = e.to_string();
    assert!(stderr.contains("paper_fig6_7.toml"), "{stderr}");
    assert!(!dir.join("docs").exists(), "nothing is written");
    std::fs::remove_dir_all(&dir).ok();
}
