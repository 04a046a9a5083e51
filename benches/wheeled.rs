//! The cost of a step of unicycle robots against point masses, in alternating
//! stretches (docs/WHEELED.md, README "Wheeled robots").
//!
//! Each round times one stretch of the whole step (sense, classify, control,
//! limit, step: `Simulation::observe` + `advance`) on the stress lattice of
//! point masses (at dt 0.01 s) and on the same lattice of unicycles (`Scenario::with_unicycles`,
//! hand at the radius), back to back (each first in every other round), on fresh
//! worlds, on one backend; the ratio's median over the rounds is the figure
//! quoted, with its spread.
//!
//! `cargo bench --bench wheeled` (1,000 and 10,000 robots, 9 rounds, both backends),
//! or `cargo bench --bench wheeled -- 10000 15` (size, then rounds).
//! Not a criterion bench: criterion cannot time two routines in alternation.

#[allow(dead_code)]
mod common;

use std::time::Instant;

use swarmfind::backend::{self, BackendKind};
use swarmfind::sim::Simulation;

/// Untimed steps, then timed ones, per stretch (as in `benches/interleaved.rs`).
const WARM: usize = 5;
const STRETCH: usize = 50;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Seconds per step over one stretch from a fresh world.
fn time_step(s: &swarmfind::scenario::Scenario, kind: BackendKind) -> f64 {
    let mut sim = Simulation::new(s, backend::create(kind, s).expect("a world"));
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

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (sizes, rounds) = match args.as_slice() {
        [] => (vec![1_000, 10_000], 9),
        [n] => (vec![*n], 9),
        [n, r, ..] => (vec![*n], (*r).max(1)),
    };
    println!("| backend | N | point masses | unicycles | ratio, median | ratio, min - max | rounds |");
    println!("|---|---|---|---|---|---|---|");
    for kind in [BackendKind::Ideal, BackendKind::Rapier] {
        for &n in &sizes {
            // At the paper's dt: at the stress layout's 0.1 s the unicycles' lattice
            // goes non-finite within 2 s (docs/WHEELED.md, "Step size").
            let mut point = common::stress(n);
            point.dt = 0.01;
            let wheeled = point.clone().with_unicycles(None);
            let (mut a, mut b, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
            for round in 0..rounds {
                let (ta, tb) = if round % 2 == 0 {
                    let ta = time_step(&point, kind);
                    (ta, time_step(&wheeled, kind))
                } else {
                    let tb = time_step(&wheeled, kind);
                    (time_step(&point, kind), tb)
                };
                a.push(ta);
                b.push(tb);
                ratio.push(tb / ta);
            }
            let (lo, hi) = ratio.iter().fold((f64::MAX, 0.0f64), |(x, y), &r| (x.min(r), y.max(r)));
            println!(
                "| {kind} | {n} | {:.3} ms | {:.3} ms | {:.2} | {lo:.2} - {hi:.2} | {rounds} |",
                median(&mut a) * 1e3,
                median(&mut b) * 1e3,
                median(&mut ratio),
            );
        }
    }
}
