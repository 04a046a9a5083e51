//! `swarmfind wheeled`: the generated section of the committed docs/reports/WHEELED.md
//! is exactly what the command writes now, and the hand-written rest is kept.

use crate::common::{assert_committed, root, temp_dir};

#[test]
fn committed_section_is_what_the_command_writes() {
    let dir = temp_dir("wheeled-report");
    let doc = dir.join("WHEELED.md");
    std::fs::copy(root().join("docs/reports/WHEELED.md"), &doc).unwrap();
    swarmfind_studies::wheeled_report::write(&swarmfind_studies::wheeled_report::Options {
        scenarios: &root().join("scenarios"),
        doc: &doc,
        jobs: 2,
        progress: None,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let fresh = std::fs::read_to_string(&doc).unwrap();
    assert_committed(
        "docs/reports/WHEELED.md",
        &fresh,
        "Run `cargo run --release -- wheeled` and commit docs/reports/WHEELED.md.",
    );
    // Every paper scenario, both controllers, each model; nothing of this machine.
    for name in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        assert!(fresh.contains(&format!("### `scenarios/{name}.toml`")), "{name}");
    }
    assert_eq!(fresh.matches("| dang_horn | unicycle, L = 2 m |").count(), 3);
    assert_eq!(fresh.matches("| olfati_saber | point |").count(), 3);
    assert!(
        fresh.contains("## The model and the hand point"),
        "the hand-written part stays"
    );
    assert!(!fresh.contains(dir.to_string_lossy().as_ref()));
    let _ = std::fs::remove_dir_all(&dir);
}
