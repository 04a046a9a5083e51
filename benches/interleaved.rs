//! The rapier backend against bare rapier, measured in alternating stretches.
//!
//! criterion (`benches/step.rs`) measures one bench after the other, so on a
//! shared machine the rapier backend and bare rapier are timed tens of seconds
//! apart and their ratio moves with the neighbours' load (1.16x to 1.64x at
//! 10,000 robots over five rounds of `step`). Here every round times one stretch
//! of each, back to back (each first in every other round), on fresh worlds, so
//! both see the same machine: the ratio's median over the rounds is the figure
//! the README quotes against issue 5's 1.5x target, with its spread.
//!
//! `cargo bench --bench interleaved` (1,000, 10,000 and 100,000 robots), or
//! `cargo bench --bench interleaved -- 10000 25` (sizes, then rounds, default 15).
//!
//! `cargo bench --bench interleaved -- threads 100000 15`: the ideal backend's
//! whole step (sense, classify, control, integrate) on 1 and on 2 threads, in
//! alternating stretches, and the speed-up's median (issue 13).
//! `cargo bench --bench interleaved -- stretch 100000 1`: one stretch of the
//! ideal backend on 1 thread (the last number: threads), to run under
//! callgrind for instruction counts (see the README's Performance section).
//! `cargo bench --bench interleaved -- stages 100000 5`: the ideal backend's
//! stages (sense, classify, control, guard, step) timed one by one over a
//! stretch on 1 and on 2 threads, alternating, medians over the rounds: where
//! the 2-thread speed-up is lost.
//! Not a criterion bench: criterion cannot time two routines in alternation.

mod common;

use std::time::Instant;

use swarmfind::backend::rapier::Rapier;
use swarmfind::backend::{self, BackendKind};
use swarmfind::sim::Simulation;

/// Untimed steps, then timed ones, per stretch (as in `benches/step.rs`).
const WARM: usize = 5;
const STRETCH: usize = 50;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Seconds per step of the rapier backend over one stretch from a fresh lattice.
fn time_backend(s: &swarmfind::scenario::Scenario) -> f64 {
    let mut sim = Simulation::new(s, backend::create(BackendKind::Rapier, s).expect("a rapier world"));
    for _ in 0..WARM {
        sim.observe();
        sim.advance().expect("a finite step");
    }
    let clock = Instant::now();
    for _ in 0..STRETCH {
        sim.observe();
        sim.advance().expect("a finite step");
    }
    clock.elapsed().as_secs_f64() / STRETCH as f64
}

/// Seconds per step of bare rapier over one stretch on the same bodies.
fn time_bare(s: &swarmfind::scenario::Scenario, pull: rapier2d_f64::math::Vector) -> f64 {
    let mut r = Rapier::new(s);
    for _ in 0..WARM {
        common::bare_step(&mut r, pull);
    }
    let clock = Instant::now();
    for _ in 0..STRETCH {
        common::bare_step(&mut r, pull);
    }
    clock.elapsed().as_secs_f64() / STRETCH as f64
}

/// The ideal backend and the scenario's controller and membership rule on a
/// pool of `threads` threads, as `--threads` runs them.
fn ideal_sim(s: &swarmfind::scenario::Scenario, threads: usize) -> Simulation<'_> {
    let pool = swarmfind::threads::run_pool(threads).expect("a thread pool");
    let b = backend::create_with_pool(BackendKind::Ideal, s, s.sensing_ranges(), pool.clone()).expect("an ideal world");
    let mut sim = Simulation::new(s, b);
    sim.set_threads(pool);
    sim
}

/// Seconds per step of the ideal backend on `threads` threads over one stretch from a fresh lattice.
fn time_ideal(s: &swarmfind::scenario::Scenario, threads: usize) -> f64 {
    let mut sim = ideal_sim(s, threads);
    for _ in 0..WARM {
        sim.observe();
        sim.advance().expect("a finite step");
    }
    let clock = Instant::now();
    for _ in 0..STRETCH {
        sim.observe();
        sim.advance().expect("a finite step");
    }
    clock.elapsed().as_secs_f64() / STRETCH as f64
}

/// Seconds per step of each stage of the ideal backend over one stretch on
/// `threads` threads, the loop on a thread of the pool as `Simulation::observe`
/// and `advance` run it.
fn stage_times(s: &swarmfind::scenario::Scenario, threads: usize) -> [f64; 5] {
    let mut sim = ideal_sim(s, threads);
    sim.on_pool(|sim| {
        let mut t = [0.0; 5];
        for k in 0..WARM + STRETCH {
            let c = Instant::now();
            sim.sense();
            let c1 = Instant::now();
            sim.classify();
            let c2 = Instant::now();
            sim.control();
            sim.limit();
            let c3 = Instant::now();
            sim.guard().expect("a finite state");
            let c4 = Instant::now();
            sim.step().expect("a finite step");
            let c5 = Instant::now();
            if k >= WARM {
                for (acc, d) in t.iter_mut().zip([c1 - c, c2 - c1, c3 - c2, c4 - c3, c5 - c4]) {
                    *acc += d.as_secs_f64() / STRETCH as f64;
                }
            }
        }
        t
    })
}

/// The ideal backend's stages on 1 and 2 threads, alternating.
fn stages(n: usize, rounds: usize) {
    let s = common::stress(n);
    let (mut one, mut two): (Vec<[f64; 5]>, Vec<[f64; 5]>) = (Vec::new(), Vec::new());
    for round in 0..rounds {
        if round % 2 == 0 {
            one.push(stage_times(&s, 1));
            two.push(stage_times(&s, 2));
        } else {
            two.push(stage_times(&s, 2));
            one.push(stage_times(&s, 1));
        }
    }
    println!("| stage ({n} robots, {rounds} rounds) | 1 thread | 2 threads | speed-up |");
    println!("|---|---|---|---|");
    for (k, name) in ["sense", "classify", "control", "guard", "step"].iter().enumerate() {
        let a = median(&mut one.iter().map(|t| t[k]).collect::<Vec<_>>());
        let b = median(&mut two.iter().map(|t| t[k]).collect::<Vec<_>>());
        println!("| {name} | {:.3} ms | {:.3} ms | {:.2} |", a * 1e3, b * 1e3, a / b);
    }
}

/// The ideal backend on 1 and 2 threads, alternating.
fn threads(n: usize, rounds: usize) {
    let s = common::stress(n);
    let (mut one, mut two, mut speedup) = (Vec::new(), Vec::new(), Vec::new());
    for round in 0..rounds {
        let (a, b) = if round % 2 == 0 {
            let a = time_ideal(&s, 1);
            (a, time_ideal(&s, 2))
        } else {
            let b = time_ideal(&s, 2);
            (time_ideal(&s, 1), b)
        };
        one.push(a);
        two.push(b);
        speedup.push(a / b);
    }
    let (lo, hi) = speedup
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    println!("| N | ideal, 1 thread | ideal, 2 threads | speed-up, median | min - max | rounds |");
    println!("|---|---|---|---|---|---|");
    println!(
        "| {n} | {:.3} ms | {:.3} ms | {:.2} | {lo:.2} - {hi:.2} | {rounds} |",
        median(&mut one) * 1e3,
        median(&mut two) * 1e3,
        median(&mut speedup)
    );
}

fn main() {
    if std::env::args().any(|a| a == "stretch") {
        // One stretch of the ideal backend on `threads` threads, for instruction
        // counts (valgrind --tool=callgrind --toggle-collect='*time_ideal*').
        let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
        let (n, threads) = (
            args.first().copied().unwrap_or(100_000),
            args.get(1).copied().unwrap_or(1),
        );
        let s = common::stress(n);
        println!(
            "{n} robots, {threads} threads: {:.3} ms per step",
            time_ideal(&s, threads) * 1e3
        );
        return;
    }
    if std::env::args().any(|a| a == "stages") {
        let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
        stages(
            args.first().copied().unwrap_or(100_000),
            args.get(1).copied().unwrap_or(5).max(1),
        );
        return;
    }
    if std::env::args().any(|a| a == "threads") {
        let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
        threads(
            args.first().copied().unwrap_or(100_000),
            args.get(1).copied().unwrap_or(15).max(1),
        );
        return;
    }
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (sizes, rounds) = match args.as_slice() {
        [] => (vec![1_000, 10_000, 100_000], 15),
        [n] => (vec![*n], 15),
        [n, r, ..] => (vec![*n], (*r).max(1)),
    };
    println!("| N | rapier backend | bare rapier | ratio, median | ratio, min - max | rounds |");
    println!("|---|---|---|---|---|---|");
    for n in sizes {
        let s = common::stress(n);
        let pull = common::pull(&s);
        let (mut full, mut bare, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
        for round in 0..rounds {
            // Which of the two goes first alternates, so neither always follows the other.
            let (t_full, t_bare) = if round % 2 == 0 {
                let t_full = time_backend(&s);
                (t_full, time_bare(&s, pull))
            } else {
                let t_bare = time_bare(&s, pull);
                (time_backend(&s), t_bare)
            };
            full.push(t_full);
            bare.push(t_bare);
            ratio.push(t_full / t_bare);
        }
        let (lo, hi) = ratio.iter().fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        println!(
            "| {n} | {:.3} ms | {:.3} ms | {:.2} | {lo:.2} - {hi:.2} | {rounds} |",
            median(&mut full) * 1e3,
            median(&mut bare) * 1e3,
            median(&mut ratio),
        );
    }
}
