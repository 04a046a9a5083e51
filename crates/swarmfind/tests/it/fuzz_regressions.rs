//! The fuzz targets' inputs replayed in `cargo test`: every file under
//! `tests/fuzz_corpus/scenario/` goes through scenario parsing and validation,
//! every file under `tests/fuzz_corpus/controller/` through the controller, with
//! the fuzz targets' own assertions (`fuzz/src/checks.rs`): no panic, a located
//! input error or a valid scenario, finite forces.

#[path = "../../../../fuzz/src/checks.rs"]
mod checks;

use std::path::PathBuf;

fn corpus(kind: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_corpus")
        .join(kind);
    let mut files: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| {
            let p = e.path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    files
}

/// Runs `check` on every file, naming the file that panics.
fn replay(kind: &str, check: fn(&[u8])) -> usize {
    let files = corpus(kind);
    for (path, bytes) in &files {
        if let Err(e) = std::panic::catch_unwind(|| check(bytes)) {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{}: {msg}", path.display());
        }
    }
    files.len()
}

#[test]
fn scenario_inputs() {
    let n = replay("scenario", checks::scenario);
    assert!(n >= 20, "only {n} scenario inputs");
}

#[test]
fn controller_inputs() {
    let n = replay("controller", checks::controller);
    assert!(n >= 10, "only {n} controller inputs");
}
