//! Writing a 10,000-robot run's trajectory and metrics as CSV and as Parquet:
//! time and file size, in alternating rounds (README, "Parquet output").
//!
//! The run is simulated once (the stress layout of benches/common, 10,000 robots,
//! ideal backend, 100 s at dt = 0.1 s recorded every second: 101 instants, 1,010,000
//! trajectory rows); its recorded states are kept in memory. Then every round writes
//! them through the run's own writers (`TrajectoryWriter`, `MetricsWriter`) once as
//! CSV and once as Parquet, back to back, each first in every other round, into a
//! temporary directory, and reads each trajectory back as `plot` and `replay` do
//! (`Trajectory::read`). The medians over the rounds and the median of the per-round
//! ratios are printed, with the file sizes.
//!
//! `cargo bench --bench record_format` (15 rounds), or `cargo bench --bench
//! record_format -- 25` (rounds). `-- variants 7` times the default Parquet settings
//! against parquet's own defaults (dictionaries everywhere) and against no compression.

#[allow(dead_code)]
mod common;

use std::path::Path;
use std::time::Instant;

use nalgebra::Vector2;
use parquet::basic::{Compression, Encoding};
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;
use swarmfind::backend::BackendKind;
use swarmfind::record::Instant as Metrics;
use swarmfind::record::parquet::{ROW_GROUP_ROWS, STATE_COLUMNS, writer_properties};
use swarmfind::record::table::TableWriter;
use swarmfind::record::trajectory::{MetricsWriter, TRAJECTORY_COLUMNS, TrajectoryWriter};
use swarmfind::record::{Observer, Trajectory, View};
use swarmfind::scenario::RecordFormat;

struct Frame {
    t: f64,
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    members: Vec<bool>,
    metrics: Metrics,
}

#[derive(Default)]
struct Keep(Vec<Frame>);

impl Observer for Keep {
    fn step(&mut self, v: &View) -> swarmfind::Result<()> {
        if let Some(m) = v.instant {
            self.0.push(Frame {
                t: v.t,
                pos: v.positions.to_vec(),
                vel: v.velocities.to_vec(),
                members: v.members.to_vec(),
                metrics: *m,
            });
        }
        Ok(())
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Writes every frame into `traj` and `met`; seconds.
fn write(frames: &[Frame], mut traj: TrajectoryWriter, mut met: MetricsWriter) -> f64 {
    let clock = Instant::now();
    for f in frames {
        traj.record(f.t, &f.pos, &f.vel, &f.members).expect("written");
        met.record(&f.metrics).expect("written");
    }
    traj.finish().expect("committed");
    met.finish().expect("committed");
    clock.elapsed().as_secs_f64()
}

fn write_as(frames: &[Frame], dir: &Path, format: RecordFormat) -> f64 {
    let traj = TrajectoryWriter::create_as(&dir.join(format.file("trajectory")), &format).expect("created");
    let met = MetricsWriter::create_as(&dir.join(format.file("metrics")), &format).expect("created");
    write(frames, traj, met)
}

fn size(path: &Path) -> u64 {
    std::fs::metadata(path).expect("written").len()
}

fn read_back(path: &Path) -> f64 {
    let clock = Instant::now();
    let t = Trajectory::read(path).expect("readable");
    assert!(t.frames() > 0);
    clock.elapsed().as_secs_f64()
}

/// The default settings against others, on the trajectory only.
fn variants(frames: &[Frame], dir: &Path, rounds: usize) {
    let base = || {
        WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
    };
    let settings: Vec<(&str, WriterProperties)> = vec![
        ("default (snappy, split floats)", writer_properties()),
        ("snappy, parquet's defaults", base().build()),
        (
            "uncompressed, split floats",
            split(base().set_compression(Compression::UNCOMPRESSED)),
        ),
    ];
    let mut times = vec![Vec::new(); settings.len()];
    let mut sizes = vec![0; settings.len()];
    for round in 0..rounds {
        for k in 0..settings.len() {
            let k = (k + round) % settings.len();
            let path = dir.join(format!("v{k}.parquet"));
            let table =
                TableWriter::create_parquet_with(&path, &TRAJECTORY_COLUMNS, settings[k].1.clone()).expect("created");
            let met = MetricsWriter::create_as(&dir.join(format!("v{k}-metrics.csv")), &RecordFormat::Csv).unwrap();
            times[k].push(write(frames, TrajectoryWriter::with_table(table), met));
            sizes[k] = size(&path);
        }
    }
    // The CSV sink (a write per cell) against one `writeln!` per row, as the
    // writer before the table abstraction did: the same bytes.
    let (mut sink, mut line) = (Vec::new(), Vec::new());
    for round in 0..rounds {
        for k in 0..2 {
            if (k + round) % 2 == 0 {
                let met = MetricsWriter::create_as(&dir.join("m.csv"), &RecordFormat::Csv).unwrap();
                let traj = TrajectoryWriter::create_as(&dir.join("a.csv"), &RecordFormat::Csv).unwrap();
                sink.push(write(frames, traj, met));
            } else {
                line.push(writeln_per_row(frames, &dir.join("b.csv")));
            }
        }
    }
    assert_eq!(
        std::fs::read(dir.join("a.csv")).unwrap(),
        std::fs::read(dir.join("b.csv")).unwrap()
    );
    println!(
        "trajectory.csv: table sink {:.3} s, one writeln! per row {:.3} s (medians, {rounds} rounds; metrics.csv only with the sink)",
        median(&mut sink),
        median(&mut line)
    );
    println!("\ntrajectory.parquet under other settings, {rounds} rounds:");
    println!("{:<32} {:>12} {:>12}", "settings", "write (s)", "size (MB)");
    for (k, (name, _)) in settings.iter().enumerate() {
        println!(
            "{name:<32} {:>12.3} {:>12.1}",
            median(&mut times[k]),
            sizes[k] as f64 / 1e6
        );
    }
}

/// trajectory.csv as one `writeln!` per row into a buffered file; seconds.
fn writeln_per_row(frames: &[Frame], path: &Path) -> f64 {
    use std::io::Write;
    let clock = Instant::now();
    let mut w = std::io::BufWriter::with_capacity(1 << 16, std::fs::File::create(path).unwrap());
    writeln!(w, "t,robot,x,y,vx,vy,member").unwrap();
    for f in frames {
        for (i, (p, v)) in f.pos.iter().zip(&f.vel).enumerate() {
            writeln!(w, "{},{i},{},{},{},{},{}", f.t, p.x, p.y, v.x, v.y, f.members[i] as u8).unwrap();
        }
    }
    w.into_inner().unwrap().sync_all().unwrap();
    clock.elapsed().as_secs_f64()
}

/// `BYTE_STREAM_SPLIT` and no dictionary on the state columns, as the default has.
fn split(mut b: parquet::file::properties::WriterPropertiesBuilder) -> WriterProperties {
    for col in STATE_COLUMNS {
        b = b
            .set_column_dictionary_enabled(ColumnPath::from(col), false)
            .set_column_encoding(ColumnPath::from(col), Encoding::BYTE_STREAM_SPLIT);
    }
    b.build()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let variants_mode = args.first().is_some_and(|a| a == "variants");
    let rounds: usize = args
        .iter()
        .find_map(|a| a.parse().ok())
        .unwrap_or(if variants_mode { 7 } else { 15 });
    let mut s = common::stress(10_000).with_duration(100.0);
    s.record_every = 1.0;
    let mut keep = Keep::default();
    let clock = Instant::now();
    let out = swarmfind::sim::Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .observer(Box::new(&mut keep))
        .start()
        .expect("the run starts")
        .run_to_end()
        .expect("the run ends");
    assert!(out.failure.is_none());
    let frames = keep.0;
    let rows: usize = frames.iter().map(|f| f.pos.len()).sum();
    println!(
        "10,000 robots, {} instants, {rows} trajectory rows (simulated in {:.1} s)",
        frames.len(),
        clock.elapsed().as_secs_f64()
    );
    let dir = std::env::temp_dir().join(format!("swarmfind-bench-record-{}", std::process::id()));
    swarmfind::record::atomic::prepare_dir(&dir).expect("a temporary directory");
    if variants_mode {
        variants(&frames, &dir, rounds);
        std::fs::remove_dir_all(&dir).ok();
        return;
    }
    let formats = [RecordFormat::Csv, RecordFormat::Parquet];
    let (mut w, mut r, mut ratio_w, mut ratio_r) = ([vec![], vec![]], [vec![], vec![]], vec![], vec![]);
    for round in 0..rounds {
        let mut wt = [0.0; 2];
        let mut rt = [0.0; 2];
        for k in 0..2 {
            let k = (k + round) % 2;
            wt[k] = write_as(&frames, &dir, formats[k].clone());
            rt[k] = read_back(&dir.join(formats[k].file("trajectory")));
        }
        for k in 0..2 {
            w[k].push(wt[k]);
            r[k].push(rt[k]);
        }
        ratio_w.push(wt[1] / wt[0]);
        ratio_r.push(rt[1] / rt[0]);
    }
    let sz = |f: &RecordFormat, stem: &str| size(&dir.join(f.file(stem)));
    println!("{rounds} rounds, medians (the machine is shared: see the spread in the README):");
    println!(
        "{:<9} {:>16} {:>14} {:>16} {:>14}",
        "format", "trajectory (MB)", "metrics (kB)", "write (s)", "read (s)"
    );
    for (k, f) in formats.iter().enumerate() {
        println!(
            "{:<9} {:>16.1} {:>14.1} {:>16.3} {:>14.3}",
            f.name(),
            sz(f, "trajectory") as f64 / 1e6,
            sz(f, "metrics") as f64 / 1e3,
            median(&mut w[k]),
            median(&mut r[k])
        );
    }
    println!(
        "parquet / csv: trajectory size {:.3}, write time {:.3} (median of per-round ratios; min {:.3}, max {:.3}), \
         read time {:.3}",
        sz(&RecordFormat::Parquet, "trajectory") as f64 / sz(&RecordFormat::Csv, "trajectory") as f64,
        median(&mut ratio_w),
        ratio_w[0],
        ratio_w[ratio_w.len() - 1],
        median(&mut ratio_r)
    );
    std::fs::remove_dir_all(&dir).ok();
}
