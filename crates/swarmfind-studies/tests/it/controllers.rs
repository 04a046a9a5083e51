//! `swarmfind controllers`: the committed docs/reports/CONTROLLERS.md is exactly what
//! the command writes now.

use crate::common::{assert_committed, root, temp_dir};

#[test]
fn committed_report_is_what_the_command_writes() {
    let dir = temp_dir("controllers");
    let fresh_path = dir.join("docs").join("CONTROLLERS.md");
    swarmfind_studies::controllers_report::write(&swarmfind_studies::controllers_report::Options {
        scenarios: &root().join("scenarios"),
        report: &fresh_path,
        jobs: 2,
        progress: None,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let fresh = std::fs::read_to_string(&fresh_path).expect("the report");
    assert_committed(
        "docs/reports/CONTROLLERS.md",
        &fresh,
        "Run `cargo run --release -- controllers` and commit docs/reports/CONTROLLERS.md.",
    );
    // Every scenario under every controller, and nothing of this machine or run.
    for name in ["paper_fig6_7", "paper_fig8_9", "paper_fig10", "olfati_saber_flock"] {
        assert!(fresh.contains(&format!("(`scenarios/{name}.toml`)")), "{name}");
    }
    assert_eq!(fresh.matches("| olfati_saber, d = 20 m |").count(), 4);
    assert_eq!(fresh.matches("| dang_horn |").count(), 4);
    assert!(!fresh.contains(dir.to_string_lossy().as_ref()));
    assert!(!fresh.contains("wall"));
    let _ = std::fs::remove_dir_all(&dir);
}
