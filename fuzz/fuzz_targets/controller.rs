//! The controller (eq. 8) on arbitrary finite snapshots within the documented bounds.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../src/checks.rs"]
mod checks;

fuzz_target!(|data: &[u8]| checks::controller(data));
