//! The library's integration tests, one module per subject, in one test binary
//! (the allocation counter is apart: it installs its own global allocator).

#[macro_use]
mod common;
mod sweeps;

mod checkpoint;
mod determinism;
mod docs;
mod examples;
mod fuzz_regressions;
mod imperfect;
mod layers;
mod paper_claims;
mod physics;
mod properties;
mod stress_scenarios;
mod testing;
mod threads;
mod wheeled;
