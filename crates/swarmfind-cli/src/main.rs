//! The `swarmfind` binary: the command line with the built-in controllers and metrics.

use std::process::ExitCode;

use swarmfind::registry::Registry;

fn main() -> ExitCode {
    swarmfind_cli::main_with(Registry::new())
}
