//! The command line's integration tests: the `swarmfind` binary run as a user runs it,
//! one module per subject, in one test binary.

#[macro_use]
#[path = "../../../swarmfind/tests/it/common.rs"]
mod common;
#[path = "../../../swarmfind/tests/it/sweeps.rs"]
mod sweeps;

mod atomic_outputs;
mod bad_input;
mod checkpoint;
mod contacts;
mod deploy;
mod events;
mod falsify;
mod imperfect_input;
mod interrupt;
mod mcap_output;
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
    rejects_by(
        name,
        text,
        &[],
        &[&["run", "--backend", "ideal"], &["check"]],
        (line, column, field, phrase),
    );
}

/// [`rejects`] for a falsification file: written beside `base.toml` (the ring of
/// `scenarios/falsify_ring_base.toml`), run with `swarmfind falsify`.
pub fn rejects_falsify(name: &str, text: &str, line: usize, column: usize, field: &str, phrase: &str) {
    let base = std::fs::read_to_string(common::root().join("scenarios/falsify_ring_base.toml")).unwrap();
    rejects_by(
        name,
        text,
        &[("base.toml", &base)],
        &[&["falsify"]],
        (line, column, field, phrase),
    );
}

/// Writes `text` as `NAME.toml` (and the `beside` files next to it), runs each of
/// `commands` on it with `--quiet` (and `--out` where it writes), and checks exit
/// code 2, the location, the field and the phrase, and that nothing was written.
fn rejects_by(
    name: &str,
    text: &str,
    beside: &[(&str, &str)],
    commands: &[&[&str]],
    (line, column, field, phrase): (usize, usize, &str, &str),
) {
    let dir = temp_dir(&format!("bad-{name}"));
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    for (other, content) in beside {
        std::fs::write(dir.join(other), content).unwrap();
    }
    let out_dir = dir.join("out");
    for args in commands {
        let cmd = args[0];
        let mut c = bin();
        c.arg(cmd).arg(&file).args(&args[1..]);
        if cmd != "check" {
            c.args(["--quiet", "--out"]).arg(&out_dir);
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
