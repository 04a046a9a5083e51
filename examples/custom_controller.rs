//! The paper's controller plus a force term of this example's own, a constant
//! wind, run on a shipped scenario through the public API with the standard
//! output files:
//!
//! ```sh
//! cargo run --release --example custom_controller [OUT_DIR]
//! ```
//!
//! The wind pushes every robot along +x with 0.5 N. Written only against
//! swarmfind's public API, as a user's crate would be.

use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use swarmfind::backend::BackendKind;
use swarmfind::control::dang_horn::DangHorn;
use swarmfind::control::{Controller, ForceTerm, Snapshot};
use swarmfind::scenario::Scenario;
use swarmfind::sim::Run;

/// A uniform wind: the same force on every robot.
struct Wind(Vector2<f64>);

impl ForceTerm for Wind {
    fn add(&mut self, _snap: &Snapshot, out: &mut [Vector2<f64>]) {
        for f in out.iter_mut() {
            *f += self.0;
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| "out/custom_controller".into());
    run(&out)
}

/// The example's work, writing into `out` (`tests/examples.rs` calls it too).
pub fn run(out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_fig8_9.toml");
    let scenario = Scenario::from_file(&path)?.with_duration(300.0);

    let controller = DangHorn::new(scenario.params.clone()).with_term(Wind(Vector2::new(0.5, 0.0)));
    let outcome = Run::builder(&scenario)
        .backend_kind(BackendKind::Rapier)
        .controller(Box::new(controller))
        .out_dir(out)
        .start()?
        .run_to_end()?;

    let s = &outcome.summary;
    println!(
        "{} with a 0.5 N wind on {}: {} steps, stop {}, contacts {}, all members at {:?} s, tracking error {:.2} m",
        s.scenario,
        s.backend,
        s.steps,
        s.stop_reason,
        s.contacts,
        s.all_members_time,
        s.tracking_error.unwrap_or(f64::NAN)
    );
    println!("outputs in {}", out.display());
    match outcome.failure {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
