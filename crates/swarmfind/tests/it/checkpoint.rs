//! Checkpoints through the library (docs/CHECKPOINTS.md): a run ticked k steps,
//! saved with `Run::save` and dropped, resumes through `RunBuilder::resume_from`
//! into files equal byte for byte to the uninterrupted run's; a checkpoint
//! survives its bytes round trip; a bad one is `Error::Checkpoint`, exit code 2.
//! A run whose interrupt flag is raised saves itself and resumes the same, and
//! so do runs recorded as Parquet.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use swarmfind::backend::BackendKind;
use swarmfind::scenario::Scenario;
use swarmfind::sim::{Checkpoint, Run};
use swarmfind::{Error, StopReason};

use crate::common::{run_into, scenario, temp_dir};

/// The bytes of every file in `dir` but the checkpoint and hidden files, with
/// the `wall_seconds` lines left out.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.') && n != "checkpoint")
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap();
            let bytes = if n.ends_with(".json") {
                String::from_utf8(bytes)
                    .unwrap()
                    .lines()
                    .filter(|l| !l.contains("\"wall_seconds\""))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes()
            } else {
                bytes
            };
            (n, bytes)
        })
        .collect();
    out.sort();
    out
}

fn short(stem: &str, seconds: f64) -> Scenario {
    scenario(stem).with_duration(seconds)
}

/// Ticks `k` steps into `dir` with a checkpoint every 0.5 s, saves at step `k`,
/// and drops the run without finishing it.
/// The run of `s` in `dir` resumed from `c` and run to its end.
fn resume_to_end(s: &Scenario, kind: BackendKind, dir: &Path, c: Checkpoint) -> swarmfind::sim::Outcome {
    Run::builder(s)
        .backend_kind(kind)
        .out_dir(dir)
        .resume_from(c)
        .start()
        .unwrap()
        .run_to_end()
        .unwrap()
}

fn stop_after(s: &Scenario, kind: BackendKind, dir: &Path, k: u64) {
    let mut run = Run::builder(s)
        .backend_kind(kind)
        .out_dir(dir)
        .checkpoint_every(0.5)
        .start()
        .unwrap();
    while run.sim().steps_done() < k {
        assert!(run.tick().unwrap());
    }
    run.save(&dir.join("checkpoint")).unwrap();
    // Dropped, not finished: only hidden temporaries hold the tables.
}

both_backends!(a_dropped_run_resumes_byte_identical, |kind| {
    let s = short("collide", 20.0);
    let dir = temp_dir("lib-ckpt");
    let (full, part) = (dir.join("full"), dir.join("part"));
    run_into(&s, kind, &full);
    stop_after(&s, kind, &part, 900);
    assert!(!part.join("trajectory.csv").exists(), "a dropped run commits no table");
    let c = Checkpoint::read(&part.join("checkpoint")).unwrap();
    assert_eq!((c.info.step, c.info.backend.as_str()), (900, kind.name()));
    // On 2 threads, the scenario read anew: the same files.
    let s = short("collide", 20.0);
    let outcome = Run::builder(&s)
        .backend_kind(kind)
        .out_dir(&part)
        .threads(2)
        .resume_from(c)
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert_eq!(outcome.summary.steps, s.steps());
    assert!(
        outcome.summary.contacts > 0,
        "collide.toml collides: contacts cross the checkpoint"
    );
    assert_eq!(files(&full), files(&part));
    std::fs::remove_dir_all(&dir).unwrap();
});

#[test]
fn a_checkpoint_survives_its_bytes_and_refuses_damage() {
    let s = short("paper_fig8_9", 3.0);
    let dir = temp_dir("lib-ckpt-bytes");
    stop_after(&s, BackendKind::Ideal, &dir, 120);
    let path = dir.join("checkpoint");
    let bytes = std::fs::read(&path).unwrap();
    let c = Checkpoint::from_bytes(&bytes, &path).unwrap();
    assert_eq!(c.to_bytes().unwrap(), bytes, "read and written back, the same bytes");
    assert_eq!(c.info.swarmfind_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(c.info.scenario_hash, swarmfind::sim::scenario_hash(&s));
    assert_eq!(&bytes[..8], swarmfind::sim::MAGIC);
    let refused = |b: &[u8], phrase: &str| {
        let e = Checkpoint::from_bytes(b, &path).unwrap_err();
        assert!(matches!(&e, Error::Checkpoint { path: p, .. } if p == &path), "{e}");
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains(phrase), "`{phrase}` in {e}");
        assert!(e.to_string().starts_with(&path.display().to_string()), "{e}");
    };
    refused(&bytes[..bytes.len() - 1], "truncated");
    refused(&bytes[..5], "truncated");
    let mut longer = bytes.clone();
    longer.push(0);
    refused(&longer, "more than");
    for k in [30, bytes.len() / 2, bytes.len() - 1] {
        let mut bad = bytes.clone();
        bad[k] ^= 1;
        refused(&bad, "corrupted");
    }
    let mut other = bytes.clone();
    other[8] = 99;
    refused(&other, "format version 99");
    // Another scenario, and one too short to reach the checkpoint.
    let other = scenario("paper_fig6_7");
    let e = c.check_scenario(&other).unwrap_err();
    assert!(e.to_string().contains("another scenario"), "{e}");
    assert!(
        c.check_scenario(&s.clone().with_duration(60.0)).is_ok(),
        "a longer run resumes"
    );
    let e = c.check_scenario(&s.clone().with_duration(1.0)).unwrap_err();
    assert!(e.to_string().contains("beyond the run's duration"), "{e}");
    // On the other backend.
    let e = Run::builder(&s)
        .backend_kind(BackendKind::Rapier)
        .out_dir(&dir)
        .resume_from(c)
        .start()
        .err()
        .expect("refused");
    assert!(e.to_string().contains("saved from a run on ideal"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

both_backends!(an_interrupted_run_saves_itself_and_resumes_byte_identical, |kind| {
    // The flag raised from the progress callback at step 640, as a signal
    // handler would raise it: the run finishes that step, writes its checkpoint
    // though it was given no interval, and finishes its outputs so far.
    let s = short("collide", 20.0);
    let dir = temp_dir("lib-ckpt-interrupt");
    let (full, part) = (dir.join("full"), dir.join("part"));
    run_into(&s, kind, &full);
    let flag = AtomicBool::new(false);
    let outcome = Run::builder(&s)
        .backend_kind(kind)
        .out_dir(&part)
        .interrupt(&flag)
        .progress(|p| {
            if p.step == 640 {
                flag.store(true, Ordering::Relaxed);
            }
        })
        .run()
        .unwrap();
    assert_eq!(outcome.stop, StopReason::Interrupted);
    assert!(outcome.failure.is_none());
    assert_eq!(outcome.checkpoint.as_deref(), Some(part.join("checkpoint").as_path()));
    // Raised between ticks, the flag is seen at the end of the next one: after
    // step 641, whose state the checkpoint holds, not yet observed.
    assert_eq!(outcome.summary.steps, 641);
    assert_eq!(outcome.summary.status, "interrupted");
    let written = swarmfind::record::Summary::read(&part.join("summary.json")).unwrap();
    assert_eq!(written.stop_reason, StopReason::Interrupted);
    let c = Checkpoint::read(&part.join("checkpoint")).unwrap();
    assert_eq!((c.info.step, c.info.checkpoint_every), (641, None));
    // Its outputs so far are finished: the tables are the full run's first rows.
    let (f, p) = (
        std::fs::read(full.join("trajectory.csv")).unwrap(),
        std::fs::read(part.join("trajectory.csv")).unwrap(),
    );
    assert!(p.len() < f.len() && f.starts_with(&p));
    let outcome = resume_to_end(&s, kind, &part, c);
    assert_eq!((outcome.stop, outcome.checkpoint), (StopReason::Completed, None));
    assert_eq!(files(&full), files(&part));
    std::fs::remove_dir_all(&dir).unwrap();
});

#[cfg(feature = "parquet")]
both_backends!(a_dropped_parquet_run_resumes_byte_identical, |kind| {
    // Dropped unfinished: the tables are taken up from the hidden temporary
    // files, row groups and all, with the rows of the row group in progress
    // from the checkpoint.
    let s = short("collide", 20.0).with_record_format(swarmfind::scenario::RecordFormat::Parquet);
    let dir = temp_dir("lib-ckpt-parquet");
    let (full, part) = (dir.join("full"), dir.join("part"));
    run_into(&s, kind, &full);
    stop_after(&s, kind, &part, 900);
    assert!(
        !part.join("trajectory.parquet").exists(),
        "a dropped run commits no table"
    );
    let c = Checkpoint::read(&part.join("checkpoint")).unwrap();
    let outcome = resume_to_end(&s, kind, &part, c);
    assert_eq!(outcome.stop, StopReason::Completed);
    assert_eq!(files(&full), files(&part));
    std::fs::remove_dir_all(&dir).unwrap();
});

#[cfg(feature = "parquet")]
#[test]
fn an_interrupted_parquet_run_saves_itself_and_resumes_byte_identical() {
    // Its tables finished with their footers when it stops; the resumed run
    // writes them anew from the checkpoint and the first bytes of those files.
    let s = short("paper_fig8_9", 30.0).with_record_format(swarmfind::scenario::RecordFormat::Parquet);
    let dir = temp_dir("lib-ckpt-interrupt-parquet");
    let (full, part) = (dir.join("full"), dir.join("part"));
    run_into(&s, BackendKind::Ideal, &full);
    let flag = AtomicBool::new(false);
    let outcome = Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .out_dir(&part)
        .interrupt(&flag)
        .progress(|p| {
            if p.step >= 1234 {
                flag.store(true, Ordering::Relaxed);
            }
        })
        .run()
        .unwrap();
    assert_eq!(outcome.stop, StopReason::Interrupted);
    assert_eq!(outcome.checkpoint.as_deref(), Some(part.join("checkpoint").as_path()));
    assert!(part.join("trajectory.parquet").is_file() && part.join("metrics.parquet").is_file());
    let c = Checkpoint::read(&part.join("checkpoint")).unwrap();
    let outcome = resume_to_end(&s, BackendKind::Ideal, &part, c);
    assert_eq!(outcome.stop, StopReason::Completed);
    assert_eq!(files(&full), files(&part));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(feature = "mcap")]
#[test]
fn an_interrupted_run_that_cannot_be_resumed_stops_without_a_checkpoint() {
    // run.mcap cannot be taken up again: the run stops all the same, with
    // its outputs so far, and says it left no checkpoint.
    let s = short("paper_fig8_9", 3.0).with_record_format(swarmfind::scenario::RecordFormat::Mcap);
    let dir = temp_dir("lib-ckpt-interrupt-mcap");
    let flag = AtomicBool::new(true);
    let outcome = Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .out_dir(&dir)
        .interrupt(&flag)
        .run()
        .unwrap();
    assert_eq!((outcome.stop, outcome.summary.steps), (StopReason::Interrupted, 1));
    assert_eq!(outcome.checkpoint, None);
    assert!(!dir.join("checkpoint").exists());
    assert!(dir.join("run.mcap").is_file() && dir.join("summary.json").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `steps` steps of a simulation stepped by hand, as the Python bindings step
/// theirs: advance, then observe.
fn step_bare(sim: &mut swarmfind::sim::Simulation, metrics: &mut swarmfind::record::Metrics, steps: u64) {
    for _ in 0..steps {
        sim.advance().unwrap();
        sim.observe();
        let s = sim.scenario();
        let b = sim.backend();
        metrics.observe(
            sim.time(),
            b.positions(),
            sim.sensing(),
            sim.members(),
            sim.target().position,
            &s.obstacles,
            false,
        );
    }
}

both_backends!(a_bare_simulation_restores_from_its_bytes_and_steps_on, |kind| {
    use swarmfind::record::Metrics;
    use swarmfind::sim::Simulation;
    let s = short("collide", 8.0);
    let r0 = s.controller().desired_distance();
    let mut a = Simulation::new(&s, swarmfind::backend::create(kind, &s).unwrap());
    a.observe();
    let mut ma = Metrics::new(s.total_robots(), r0);
    step_bare(&mut a, &mut ma, 420);
    let bytes = Checkpoint::of_simulation(&a, &ma, false).unwrap().to_bytes().unwrap();
    let c = Checkpoint::from_bytes(&bytes, Path::new("sim.ckpt")).unwrap();
    assert!(c.is_simulation());
    assert_eq!(
        c.controller().map(|(n, r)| (n.to_string(), r)),
        Some(("dang_horn".to_string(), s.sensing_ranges()))
    );
    assert_eq!((c.info.step, c.info.backend.as_str()), (420, kind.name()));
    // The scenario it carries: the same record, so no file is needed.
    let carried = c
        .scenario()
        .unwrap()
        .expect("a simulation's checkpoint carries its scenario");
    assert_eq!(carried.record(), s.record());
    assert_eq!(c.to_bytes().unwrap(), bytes, "read and written back, the same bytes");
    let mut b = Simulation::new(&carried, swarmfind::backend::create(kind, &carried).unwrap());
    let mut mb = c.restore_simulation(&mut b).unwrap();
    assert_eq!(b.steps_done(), 420);
    assert_eq!(b.members(), a.members());
    assert_eq!(b.sensing().neighbours.indices, a.sensing().neighbours.indices);
    step_bare(&mut a, &mut ma, 300);
    step_bare(&mut b, &mut mb, 300);
    assert_eq!(a.backend().positions(), b.backend().positions());
    assert_eq!(a.backend().velocities(), b.backend().velocities());
    assert_eq!(a.backend().contacts(), b.backend().contacts());
    assert!(
        !a.backend().contacts().is_empty(),
        "collide.toml collides across the save"
    );
    assert_eq!(ma.min_robot_distance.to_bits(), mb.min_robot_distance.to_bits());
    assert_eq!(ma.first_member_time, mb.first_member_time);
});

#[test]
fn a_bare_simulation_refuses_what_is_not_its_own() {
    use swarmfind::record::Metrics;
    use swarmfind::sim::Simulation;
    let s = short("paper_fig8_9", 3.0);
    let dir = temp_dir("lib-ckpt-bare");
    stop_after(&s, BackendKind::Ideal, &dir, 120);
    let run = Checkpoint::read(&dir.join("checkpoint")).unwrap();
    assert!(!run.is_simulation() && run.controller().is_none());
    assert!(
        run.scenario().unwrap().is_none(),
        "a run's checkpoint carries no scenario"
    );
    let mut sim = Simulation::new(&s, swarmfind::backend::create(BackendKind::Ideal, &s).unwrap());
    let e = run.restore_simulation(&mut sim).unwrap_err();
    assert!(e.to_string().contains("a run's checkpoint"), "{e}");
    assert_eq!(e.exit_code(), 2);
    // Another backend, another scenario, a simulation already stepped.
    let mut a = Simulation::new(&s, swarmfind::backend::create(BackendKind::Ideal, &s).unwrap());
    a.observe();
    let m = Metrics::new(s.total_robots(), s.controller().desired_distance());
    let bytes = Checkpoint::of_simulation(&a, &m, false).unwrap().to_bytes().unwrap();
    let read = || Checkpoint::from_bytes(&bytes, Path::new("sim.ckpt")).unwrap();
    let mut rapier = Simulation::new(&s, swarmfind::backend::create(BackendKind::Rapier, &s).unwrap());
    let e = read().restore_simulation(&mut rapier).unwrap_err();
    assert!(e.to_string().contains("on ideal, and this one is on rapier"), "{e}");
    let other = scenario("paper_fig6_7");
    let mut o = Simulation::new(&other, swarmfind::backend::create(BackendKind::Ideal, &other).unwrap());
    let e = read().restore_simulation(&mut o).unwrap_err();
    assert!(e.to_string().contains("another scenario"), "{e}");
    let mut stepped = Simulation::new(&s, swarmfind::backend::create(BackendKind::Ideal, &s).unwrap());
    stepped.observe();
    stepped.advance().unwrap();
    let e = read().restore_simulation(&mut stepped).unwrap_err();
    assert!(e.to_string().contains("already stepped"), "{e}");
    // A run does not resume from a bare simulation's checkpoint.
    let e = Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .out_dir(&dir)
        .resume_from(read())
        .start()
        .err()
        .expect("refused");
    assert!(matches!(e, Error::Checkpoint { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("not a run: load it with swarmfind.Simulation.load"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
