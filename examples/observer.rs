//! An observer that records a metric of its own: the swarm's mean speed and the
//! largest neighbour count, every recorded instant, into `mean_speed.csv`
//! beside the standard output files.
//!
//! ```sh
//! cargo run --release --example observer [OUT_DIR]
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};

use swarmfind::backend::BackendKind;
use swarmfind::record::{End, Observer, View};
use swarmfind::scenario::Scenario;
use swarmfind::sim::Run;

/// Mean speed (m/s) and largest neighbour count at every recorded instant.
#[derive(Default)]
struct MeanSpeed {
    rows: Vec<(f64, f64, usize)>,
    peak_speed: f64,
}

impl Observer for MeanSpeed {
    fn step(&mut self, v: &View) -> swarmfind::Result<()> {
        // Every step: the fastest robot so far.
        for vel in v.velocities {
            self.peak_speed = self.peak_speed.max(vel.norm());
        }
        // Recorded instants only (every `record_every`, and the last state).
        if v.instant.is_some() {
            let n = v.velocities.len().max(1) as f64;
            let mean = v.velocities.iter().map(|x| x.norm()).sum::<f64>() / n;
            let most = (0..v.positions.len())
                .map(|i| v.sensing.neighbours.count(i))
                .max()
                .unwrap_or(0);
            self.rows.push((v.t, mean, most));
        }
        Ok(())
    }

    fn finish(&mut self, end: &End) -> swarmfind::Result<()> {
        println!(
            "{}: {} recorded instants, peak speed {:.3} m/s, stop {}",
            end.summary.scenario,
            self.rows.len(),
            self.peak_speed,
            end.summary.stop_reason
        );
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| "out/observer".into());
    run(&out)
}

/// The example's work, writing into `out` (`tests/examples.rs` calls it too).
pub fn run(out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_fig10.toml");
    let scenario = Scenario::from_file(&path)?.with_duration(600.0);

    let mut speed = MeanSpeed::default();
    let outcome = Run::builder(&scenario)
        .backend_kind(BackendKind::Ideal)
        .out_dir(out)
        .observer(Box::new(&mut speed)) // lent: read it after the run
        .start()?
        .run_to_end()?;

    let mut csv = std::fs::File::create(out.join("mean_speed.csv"))?;
    writeln!(csv, "t,mean_speed,max_neighbours")?;
    for (t, mean, most) in &speed.rows {
        writeln!(csv, "{t},{mean},{most}")?;
    }
    println!(
        "wrote {} ({} rows); all members at {:?} s",
        out.join("mean_speed.csv").display(),
        speed.rows.len(),
        outcome.summary.all_members_time
    );
    Ok(())
}
