//! The command line's integration tests: the `swarmfind` binary run as a user runs it,
//! one module per subject, in one test binary.

#[macro_use]
#[path = "../../../swarmfind/tests/it/common.rs"]
mod common;
#[path = "../../../swarmfind/tests/it/sweeps.rs"]
mod sweeps;

mod atomic_outputs;
mod bad_input;
mod contacts;
mod deploy;
mod events;
mod imperfect_input;
mod olfati_saber;
mod parquet_output;
mod pathological_sizes;
mod plot;
mod replay;
mod stability;
mod stability_monitor;
mod sweep;
mod sweep_plot;
mod video;
mod wheeled_input;

use crate::common::temp_dir;

/// The `swarmfind` binary.
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_swarmfind"))
}

/// Writes `text` as a scenario, runs `swarmfind run` and `check` on it, and
/// checks exit code 2, the location `file:line:column`, the field and a phrase.
pub fn rejects(name: &str, text: &str, line: usize, column: usize, field: &str, phrase: &str) {
    let dir = temp_dir(&format!("bad-{name}"));
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out_dir = dir.join("out");
    for cmd in ["run", "check"] {
        let mut c = bin();
        c.arg(cmd).arg(&file);
        if cmd == "run" {
            c.args(["--backend", "ideal", "--quiet", "--out"]).arg(&out_dir);
        }
        let out = c.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name} ({cmd}): {stderr}");
        let at = format!("{}:{line}:{column}: field `{field}`:", file.display());
        assert!(stderr.contains(&at), "{name} ({cmd}): expected `{at}` in\n{stderr}");
        assert!(
            stderr.contains(phrase),
            "{name} ({cmd}): expected `{phrase}` in\n{stderr}"
        );
    }
    assert!(!out_dir.exists(), "{name}: nothing may be written for a bad input");
}
