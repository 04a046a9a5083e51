//! Whole runs in the regimes users hit (issue 13): the shipped scenarios
//! `scenarios/bench_{a_drift,b_long,c_packed,d_pile,e_turbulent}_{1k,10k}.toml`.
//!
//! For each, one whole run of the rapier backend, timed per part at every step:
//! its sensing, the controller (classification and eq. 8), its step, and within
//! that rapier's own `step` (bare rapier on exactly these states). At every step
//! the ideal backend is also timed on the same state (its sensing, the
//! controller and its integrator, from the rapier backend's positions and
//! velocities), so that "the rapier backend's step minus bare rapier's" and "the
//! ideal backend's step on those states" are measured side by side. Then one
//! whole run of the ideal backend on its own, for the wall-time ratio of the two
//! runs. Rounds alternate which run goes first; medians over the rounds.
//!
//! "bare rapier's run / ideal run" is rapier's own `step` summed over the rapier
//! run against the ideal backend's whole run: the floor under "rapier run /
//! ideal run" that no sensing can lower.
//!
//! `cargo bench --bench regimes` (every regime at 1k, then 10k; long), or
//! `cargo bench --bench regimes -- e_turbulent 10k 3` (regime filter, size, rounds).
//! `cargo bench --bench regimes -- e_turbulent 10k 3 threads=2`: both backends,
//! the membership rule and the controller on a pool of 2 threads, as `--threads 2`
//! runs them (rapier's own step stays on one; default 1).

use std::time::{Duration, Instant};

use nalgebra::Vector2;
use swarmfind::backend::ideal::Ideal;
use swarmfind::backend::rapier::Rapier;
use swarmfind::backend::{self, Backend, BackendKind};
use swarmfind::control::{self, Sensing, Snapshot};
use swarmfind::scenario::Scenario;
use swarmfind::sim::Simulation;

const REGIMES: [&str; 5] = ["a_drift", "b_long", "c_packed", "d_pile", "e_turbulent"];

/// Seconds per step of each part of one rapier run, with the ideal backend on the same states.
#[derive(Default, Clone, Copy)]
struct Parts {
    sensing: f64,
    controller: f64,
    step: f64,
    bare: f64,
    ideal_same: f64,
    rapier_run: f64,
    ideal_run: f64,
    contacts: usize,
}

/// The controller's forces, on the pool's threads if there is one (the same bits).
fn eq8(s: &Scenario, snap: &Snapshot, out: &mut [Vector2<f64>], pool: &Pool) {
    match pool {
        Some(p) => control::dang_horn::forces_par(&s.params, snap, out, p),
        None => control::dang_horn::forces(&s.params, snap, out),
    }
}

type Pool = Option<std::sync::Arc<rayon::ThreadPool>>;

fn rapier_run(s: &Scenario, pool: &Pool) -> Parts {
    // On a thread of the pool, as `Simulation` runs its stages (`Simulation::on_pool`).
    if let Some(p) = pool {
        return p.install(|| rapier_run_in(s, pool));
    }
    rapier_run_in(s, pool)
}

fn rapier_run_in(s: &Scenario, pool: &Pool) -> Parts {
    let n = s.robots.len();
    let mut r = Rapier::new(s);
    r.set_threads(pool.clone());
    let mut shadow = Ideal::with_ranges(s, s.sensing_ranges(), pool.clone());
    let mut rule = s.membership_rule();
    let mut shadow_rule = s.membership_rule();
    rule.set_threads(pool.clone());
    shadow_rule.set_threads(pool.clone());
    let (mut sensing, mut shadow_sensing) = (Sensing::default(), Sensing::default());
    let (mut members, mut shadow_members) = (vec![false; n], vec![false; n]);
    let (mut forces, mut shadow_forces) = (vec![Vector2::zeros(); n], vec![Vector2::zeros(); n]);
    let (mut t_sense, mut t_control, mut t_step, mut t_ideal) =
        (Duration::ZERO, Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let steps = s.steps();
    for k in 0..steps {
        let t = swarmfind::sim::time_at(k, s.dt);
        let c0 = Instant::now();
        r.sense(t, &mut sensing);
        let c1 = Instant::now();
        rule.classify(&sensing.neighbours, &mut members);
        let snap = Snapshot {
            t,
            positions: r.positions(),
            velocities: r.velocities(),
            target: s.target.state(t),
            sensing: &sensing,
            members: &members,
        };
        eq8(s, &snap, &mut forces, pool);
        let c2 = Instant::now();
        r.step(&forces, t).expect("a finite step");
        let c3 = Instant::now();
        t_sense += c1 - c0;
        t_control += c2 - c1;
        t_step += c3 - c2;
        // The ideal backend on the state the rapier backend sensed at this step.
        let c5 = Instant::now();
        shadow.sense(t, &mut shadow_sensing);
        shadow_rule.classify(&shadow_sensing.neighbours, &mut shadow_members);
        let snap = Snapshot {
            t,
            positions: shadow.positions(),
            velocities: shadow.velocities(),
            target: s.target.state(t),
            sensing: &shadow_sensing,
            members: &shadow_members,
        };
        eq8(s, &snap, &mut shadow_forces, pool);
        shadow.step(&shadow_forces, t).expect("a finite step");
        t_ideal += c5.elapsed();
        // The next step's shadow starts from the rapier backend's new state.
        shadow.set_state(r.positions(), r.velocities());
    }
    let per = |d: Duration| d.as_secs_f64() / steps as f64;
    Parts {
        sensing: per(t_sense),
        controller: per(t_control),
        step: per(t_step),
        bare: per(r.physics_time()),
        ideal_same: per(t_ideal),
        rapier_run: (t_sense + t_control + t_step).as_secs_f64(),
        contacts: r.contacts().len(),
        ..Parts::default()
    }
}

/// Wall time of a whole run of the ideal backend on its own (sense, classify, control, step).
fn ideal_run(s: &Scenario, pool: &Pool) -> f64 {
    let b = backend::create_with_pool(BackendKind::Ideal, s, s.sensing_ranges(), pool.clone()).expect("an ideal world");
    let mut sim = Simulation::new(s, b);
    sim.set_threads(pool.clone());
    let clock = Instant::now();
    for _ in 0..s.steps() {
        sim.observe();
        sim.advance().expect("a finite step");
    }
    clock.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let regimes: Vec<&str> = match args.first() {
        Some(f) if REGIMES.iter().any(|r| r.contains(f.as_str())) => {
            REGIMES.iter().copied().filter(|r| r.contains(f.as_str())).collect()
        }
        _ => REGIMES.to_vec(),
    };
    let sizes: Vec<&str> = match args.iter().find(|a| a.ends_with('k')) {
        Some(k) => vec![k.as_str()],
        None => vec!["1k", "10k"],
    };
    let rounds: usize = args.iter().filter_map(|a| a.parse().ok()).next().unwrap_or(3);
    let threads: usize = args
        .iter()
        .find_map(|a| a.strip_prefix("threads=")?.parse().ok())
        .unwrap_or(1);
    let pool = swarmfind::threads::run_pool(threads).expect("a thread pool");
    println!("{threads} thread(s)\n");
    println!(
        "| regime | N | steps | rapier backend | bare rapier | backend - bare | ideal, same states | (backend - bare) / ideal | sensing | controller | rapier run / ideal run | bare rapier's run / ideal run | contacts |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for size in &sizes {
        for regime in &regimes {
            let path = format!(
                "{}/../../scenarios/bench_{regime}_{size}.toml",
                env!("CARGO_MANIFEST_DIR")
            );
            let s = Scenario::from_file(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"));
            let mut all = Vec::new();
            for round in 0..rounds {
                let (mut p, ideal) = if round % 2 == 0 {
                    let p = rapier_run(&s, &pool);
                    (p, ideal_run(&s, &pool))
                } else {
                    let ideal = ideal_run(&s, &pool);
                    (rapier_run(&s, &pool), ideal)
                };
                p.ideal_run = ideal;
                all.push(p);
            }
            let m = |f: fn(&Parts) -> f64| median(all.iter().map(f).collect());
            let n = s.robots.len() as f64;
            let rate = |t: f64| format!("{:.2} M", n / t / 1e6);
            let (step, bare, ideal) = (
                m(|p| p.sensing + p.controller + p.step),
                m(|p| p.bare),
                m(|p| p.ideal_same),
            );
            println!(
                "| {regime} | {} | {} | {} | {} | {} | {} | {:.2} (rounds: {}) | {} | {} | {:.2} (rounds: {}) | {:.2} | {} |",
                s.robots.len(),
                s.steps(),
                rate(step),
                rate(bare),
                rate(m(|p| p.sensing + p.controller + p.step - p.bare)),
                rate(ideal),
                m(|p| (p.sensing + p.controller + p.step - p.bare) / p.ideal_same),
                all.iter()
                    .map(|p| format!("{:.2}", (p.sensing + p.controller + p.step - p.bare) / p.ideal_same))
                    .collect::<Vec<_>>()
                    .join(", "),
                rate(m(|p| p.sensing)),
                rate(m(|p| p.controller)),
                m(|p| p.rapier_run / p.ideal_run),
                all.iter()
                    .map(|p| format!("{:.2}", p.rapier_run / p.ideal_run))
                    .collect::<Vec<_>>()
                    .join(", "),
                // rapier's own steps over the whole run against the ideal backend's whole run
                median(all.iter().map(|p| p.bare * s.steps() as f64 / p.ideal_run).collect()),
                all[0].contacts,
            );
        }
    }
}
