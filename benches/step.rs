//! Per-step cost from 10 to 100,000 robots: one full step on each backend, bare
//! rapier on the same world (the floor), sensing alone and the controller alone.
//!
//! `cargo bench --bench step` (all), or e.g. `cargo bench --bench step -- 'ideal_step/10000'`.
//! Throughput is in robots, so criterion's "elem/s" reads as robot-steps per second.

mod common;

use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector2;
use swarmfind::backend::rapier::{Rapier, RapierSensing};
use swarmfind::backend::{self, BackendKind};
use swarmfind::control::{self, Sensing, Snapshot};
use swarmfind::sim::Simulation;

const SIZES: [usize; 5] = [10, 100, 1_000, 10_000, 100_000];

fn config<'a>(c: &'a mut Criterion, name: &str) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(10).warm_up_time(std::time::Duration::from_millis(500));
    g.measurement_time(std::time::Duration::from_secs(3));
    g
}

/// Steps timed in one stretch from a fresh simulation (5 s simulated at dt 0.1 s):
/// the swarm changes its shape as it tracks the target (it compresses towards the
/// front), and the cost with it, so every stretch starts again from the lattice.
const STRETCH: u64 = 50;
/// Untimed steps before each stretch: a new rapier world's first steps build its islands,
/// contact graph and solver buffers.
const WARM: u64 = 5;

/// Times `iters` steps of simulations made by `make`, restarting every [`STRETCH`] steps
/// (construction, restarts and [`WARM`] steps untimed).
fn stretches<'s>(iters: u64, make: &dyn Fn() -> Simulation<'s>) -> Duration {
    let (mut total, mut done) = (Duration::ZERO, 0);
    while done < iters {
        let mut sim = make();
        for _ in 0..WARM {
            sim.observe();
            sim.advance().expect("a finite step");
        }
        let k = (iters - done).min(STRETCH);
        let clock = Instant::now();
        for _ in 0..k {
            sim.observe();
            sim.advance().expect("a finite step");
        }
        total += clock.elapsed();
        done += k;
    }
    total
}

/// One full step (sense, classify, control, integrate) of a backend.
fn full_step(c: &mut Criterion, kind: BackendKind, name: &str) {
    let mut g = config(c, name);
    for n in SIZES {
        let s = common::stress(n);
        let make = || Simulation::new(&s, backend::create(kind, &s).unwrap());
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_custom(|iters| stretches(iters, &make))
        });
    }
    g.finish();
}

fn ideal_step(c: &mut Criterion) {
    full_step(c, BackendKind::Ideal, "ideal_step");
}

fn rapier_step(c: &mut Criterion) {
    full_step(c, BackendKind::Rapier, "rapier_step");
}

/// The rapier backend with sensor colliders instead of BVH queries (measured slower; see README).
fn rapier_step_sensors(c: &mut Criterion) {
    let mut g = config(c, "rapier_step_sensors");
    for n in SIZES {
        let s = common::stress(n);
        let make = || Simulation::new(&s, Box::new(Rapier::with_sensing(&s, RapierSensing::Sensors)));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_custom(|iters| stretches(iters, &make))
        });
    }
    g.finish();
}

/// rapier's own step on the same bodies and colliders, no controller and no sensing.
/// So that the bodies move as in a run (rapier does less for bodies at rest), each
/// gets the target's far-field pull (1.6 N toward the target) as a constant force,
/// reset and added every step like the backend's forces.
fn bare_rapier_step(c: &mut Criterion) {
    let mut g = config(c, "bare_rapier_step");
    for n in SIZES {
        let s = common::stress(n);
        let pull = common::pull(&s);
        let make = || {
            let mut r = Rapier::new(&s);
            for _ in 0..WARM {
                common::bare_step(&mut r, pull);
            }
            r
        };
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_custom(|iters| {
                let (mut total, mut done) = (Duration::ZERO, 0);
                while done < iters {
                    let mut r = make();
                    let k = (iters - done).min(STRETCH);
                    let clock = Instant::now();
                    for _ in 0..k {
                        common::bare_step(&mut r, pull);
                    }
                    total += clock.elapsed();
                    done += k;
                }
                total
            })
        });
    }
    g.finish();
}

/// Neighbour and obstacle sets alone.
fn sensing(c: &mut Criterion) {
    for kind in [BackendKind::Ideal, BackendKind::Rapier] {
        let mut g = config(c, &format!("sensing_{kind}"));
        for n in SIZES {
            let s = common::stress(n);
            let mut b = backend::create(kind, &s).unwrap();
            let mut out = Sensing::default();
            g.throughput(Throughput::Elements(n as u64));
            g.bench_function(BenchmarkId::from_parameter(n), |bench| {
                bench.iter(|| b.sense(0.0, &mut out))
            });
        }
        g.finish();
    }
}

/// One rebuild of all the rapier backend's candidate lists alone (the BVH queries
/// of the wide robot pairs and of the obstacle pairs, and the near pairs' refilter;
/// done again only when a list may have lost a pair; `sensing_rapier` is the
/// per-step filter of the candidates).
fn rapier_query(c: &mut Criterion) {
    let mut g = config(c, "rapier_query");
    for n in SIZES {
        let s = common::stress(n);
        let mut r = Rapier::new(&s);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |bench| {
            bench.iter(|| r.query_candidates())
        });
    }
    g.finish();
}

/// The controller (eq. 8) alone, on a sensed snapshot.
fn controller(c: &mut Criterion) {
    let mut g = config(c, "controller");
    for n in SIZES {
        let s = common::stress(n);
        let mut b = backend::create(BackendKind::Ideal, &s).unwrap();
        let mut sensing = Sensing::default();
        b.sense(0.0, &mut sensing);
        let members = vec![false; n];
        let mut out = vec![Vector2::zeros(); n];
        let snap = Snapshot {
            t: 0.0,
            positions: b.positions(),
            velocities: b.velocities(),
            target: s.target.state(0.0),
            sensing: &sensing,
            members: &members,
        };
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |bench| {
            bench.iter(|| control::dang_horn::forces(&s.params, &snap, &mut out))
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    ideal_step,
    rapier_step,
    bare_rapier_step,
    rapier_step_sensors,
    sensing,
    rapier_query,
    controller
);
criterion_main!(benches);
