//! The no-contact guarantee, measured: 1000 seeded random scenarios in the regime
//! the paper's gains are meant for (4-30 robots from `random_disc`/`random_box`
//! groups at least 3 robot radii apart, 0-6 obstacles of mixed shapes at least
//! 3 radii from every robot, linear and waypoint targets, Table I gains, dt 0.01)
//! run on the rapier backend without a single contact.
//!
//! The scenarios are TOML text from a seeded generator
//! (`swarmfind_studies::robustness::regime`, which the robustness report shares), loaded
//! by `Scenario::from_toml`, so the real parser and validator are exercised, and
//! run two at a time by the study kit's runner (`swarmfind_studies::kit::run`).
//! `where_the_guarantee_stops` (ignored; run it by hand, see docs/RELIABILITY.md)
//! sweeps dt, the initial spacing and the gains, and counts how often the
//! stability monitor's flag (`unstable_since`) and a contact go together.

use std::ops::Range;

use swarmfind::Result;
use swarmfind::backend::BackendKind;
use swarmfind::control::ControllerKind;
use swarmfind::scenario::Scenario;
use swarmfind_studies::kit::runner::first_contact;
use swarmfind_studies::kit::{self, Case, Edit, Source};
use swarmfind_studies::robustness::regime::{Config, PAPER, scenario_toml};

/// What one scenario did.
#[derive(Debug, Clone)]
struct Outcome {
    seed: u64,
    robots: usize,
    obstacles: usize,
    contacts: usize,
    all_members: Option<f64>,
    min_robot: f64,
    min_obstacle: Option<f64>,
    status: String,
    warned: bool,
    /// The stability monitor's `unstable_since`.
    unstable_since: Option<f64>,
    /// Start of the first contact, s.
    first_contact: Option<f64>,
    /// Mean |d_ij - r0| over neighbour pairs at the end, m.
    spacing_error: Option<f64>,
}

/// Runs one case (its `at`: the generator seed) step by step, to read the
/// contacts' times before the summary.
fn outcome(case: &Case<u64>, s: &Scenario) -> Result<Outcome> {
    let mut run = case.builder(s).start()?;
    while run.tick()? {}
    let first_contact = first_contact(&run);
    let o = run.finish()?;
    Ok(Outcome {
        seed: case.at,
        robots: s.robots.len(),
        obstacles: s.obstacles.len(),
        contacts: o.summary.contacts,
        all_members: o.summary.all_members_time,
        min_robot: o.summary.min_robot_distance.unwrap_or(f64::NAN),
        min_obstacle: o.summary.min_obstacle_distance,
        status: o.summary.status,
        warned: s.warnings.iter().any(|w| w.contains("stability bound")),
        unstable_since: o.summary.unstable_since,
        first_contact,
        spacing_error: o.summary.spacing_error,
    })
}

/// The regime's scenarios `seeds` under `edit` on `backend`, on two threads, in seed order.
fn run_edited(seeds: Range<u64>, c: &Config, edit: &Edit, backend: BackendKind) -> Vec<Outcome> {
    let sources: Vec<Source> = seeds
        .clone()
        .map(|seed| Source::text(format!("seed-{seed}.toml"), scenario_toml(seed, c)))
        .collect();
    let cases: Vec<Case<u64>> = seeds
        .zip(&sources)
        .map(|(seed, source)| Case {
            at: seed,
            source,
            edit: edit.clone(),
            backend,
            seed: None,
        })
        .collect();
    let two = kit::Options {
        jobs: Some(2),
        progress: None,
    };
    kit::run(&cases, &two, outcome).unwrap_or_else(|e| panic!("{e}"))
}

/// The regime's scenarios `seeds` as generated, on rapier.
fn run_all(seeds: Range<u64>, c: &Config) -> Vec<Outcome> {
    run_edited(seeds, c, &Edit::none(""), BackendKind::Rapier)
}

#[test]
fn the_generator_is_seeded_and_varied() {
    assert_eq!(scenario_toml(5, &PAPER), scenario_toml(5, &PAPER));
    assert_ne!(scenario_toml(5, &PAPER), scenario_toml(6, &PAPER));
    let (mut shapes, mut kinds, mut targets) = ([0; 3], [0; 2], [0; 2]);
    for seed in 0..200 {
        let t = scenario_toml(seed, &PAPER);
        let s = Scenario::from_toml(&t, "gen.toml").unwrap_or_else(|e| panic!("{e}\n{t}"));
        assert!((4..=30).contains(&s.robots.len()) && s.obstacles.len() <= 6);
        for (k, w) in ["\"circle\"", "\"box\"", "\"polygon\""].iter().enumerate() {
            shapes[k] += t.matches(w).count();
        }
        kinds[0] += t.matches("random_disc").count();
        kinds[1] += t.matches("random_box").count();
        targets[usize::from(t.contains("waypoints"))] += 1;
        // the paper's regime: inside the stability bound, no warning at all
        assert!(s.warnings.is_empty(), "seed {seed}: {:?}", s.warnings);
    }
    assert!(shapes.iter().all(|&k| k > 50), "{shapes:?}");
    assert!(
        kinds.iter().all(|&k| k > 50) && targets.iter().all(|&k| k > 50),
        "{kinds:?} {targets:?}"
    );
}

#[test]
fn a_thousand_random_scenarios_never_touch() {
    let all = run_all(0..1000, &PAPER);
    assert_eq!(all.len(), 1000);
    let touched: Vec<&Outcome> = all.iter().filter(|o| o.contacts > 0 || o.status != "ok").collect();
    let formed = all.iter().filter(|o| o.all_members.is_some()).count();
    let min_robot = all.iter().map(|o| o.min_robot).fold(f64::INFINITY, f64::min);
    let min_obstacle = all.iter().filter_map(|o| o.min_obstacle).fold(f64::INFINITY, f64::min);
    let mut spacing: Vec<f64> = all.iter().filter_map(|o| o.spacing_error).collect();
    spacing.sort_by(f64::total_cmp);
    let robots: usize = all.iter().map(|o| o.robots).sum();
    let obstacles: usize = all.iter().map(|o| o.obstacles).sum();
    let flagged: Vec<(u64, f64)> = all
        .iter()
        .filter_map(|o| o.unstable_since.map(|t| (o.seed, t)))
        .collect();
    eprintln!(
        "1000 scenarios, {robots} robots, {obstacles} obstacles: {} with contacts, {} flagged unstable; all members by {} s in {formed}; \
         closest robot centres {min_robot:.3} m, closest centre to an obstacle surface {min_obstacle:.3} m; \
         spacing error at the end: median {:.3} m, 90% {:.3} m",
        touched.len(),
        flagged.len(),
        PAPER.duration,
        spacing[spacing.len() / 2],
        spacing[spacing.len() * 9 / 10]
    );
    assert!(
        touched.is_empty(),
        "contacts in {} scenarios: {touched:#?}",
        touched.len()
    );
    assert!(min_robot > 2.0 && min_obstacle > 1.0);
    // The stability monitor agrees: no run of the regime leaves the bound.
    assert!(flagged.is_empty(), "flagged unstable (seed, t): {flagged:?}");
    // long enough for the swarm to form in most scenarios (measured: see docs/RELIABILITY.md)
    assert!(
        formed >= 950,
        "only {formed} of 1000 formed a swarm in {} s",
        PAPER.duration
    );
}

/// The throwaway harness of docs/RELIABILITY.md: `SWEEP=dt|spacing|k1|obstacle|target`,
/// `SEEDS=N` (default 200), `VALUES=a,b,...` (default: a built-in list), then one
/// line per value; `DURATION=S` overrides the 120 s; `DUMP=SEED` prints that seed's
/// scenario for each value instead of running.
#[test]
#[ignore]
fn where_the_guarantee_stops() {
    let what = std::env::var("SWEEP").unwrap_or_else(|_| "dt".into());
    let seeds: u64 = std::env::var("SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(200);
    let values: Vec<f64> = match what.as_str() {
        "dt" => vec![0.01, 0.02, 0.03, 0.04, 0.05, 0.07, 0.1],
        "spacing" => vec![3.0, 2.5, 2.2, 2.1, 2.02],
        "k1" => vec![1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01],
        "obstacle" => vec![1.0, 0.3, 0.1, 0.03, 0.01, 0.003],
        "target" => vec![1.0, 3.0, 10.0, 30.0, 100.0],
        other => panic!("SWEEP={other}?"),
    };
    let values: Vec<f64> = match std::env::var("VALUES") {
        Ok(v) => v.split(',').map(|x| x.trim().parse().unwrap()).collect(),
        Err(_) => values,
    };
    let duration: f64 = std::env::var("DURATION")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(PAPER.duration);
    for v in values {
        let mut c = PAPER;
        c.duration = duration;
        match what.as_str() {
            "dt" => c.dt = v,
            "spacing" => c.spacing = v,
            "k1" => c.k1 = v,
            "obstacle" => c.obstacle = v,
            _ => c.target = v,
        }
        if let Ok(seed) = std::env::var("DUMP") {
            println!("{}", scenario_toml(seed.parse().unwrap(), &c));
            continue;
        }
        let all = run_all(0..seeds, &c);
        let touched: Vec<u64> = all.iter().filter(|o| o.contacts > 0).map(|o| o.seed).collect();
        let failed = all.iter().filter(|o| o.status != "ok").count();
        let warned = all.iter().filter(|o| o.warned).count();
        let min_robot = all.iter().map(|o| o.min_robot).fold(f64::INFINITY, f64::min);
        let min_obstacle = all.iter().filter_map(|o| o.min_obstacle).fold(f64::INFINITY, f64::min);
        let formed = all.iter().filter(|o| o.all_members.is_some()).count();
        let mut times: Vec<f64> = all.iter().filter_map(|o| o.all_members).collect();
        times.sort_by(f64::total_cmp);
        let q = |f: f64| {
            times
                .get(((times.len() as f64 * f) as usize).min(times.len().saturating_sub(1)))
                .copied()
        };
        println!(
            "{what} = {v}: all members at (s) median {:?}, 90% {:?}, max {:?}",
            q(0.5),
            q(0.9),
            times.last()
        );
        let both = |flag: bool, touch: bool| {
            all.iter()
                .filter(|o| o.unstable_since.is_some() == flag && (o.contacts > 0) == touch)
                .count()
        };
        println!(
            "{what} = {v}: flagged unstable {} (with contacts {}, without {}); unflagged {} (with contacts {}, without {})",
            both(true, true) + both(true, false),
            both(true, true),
            both(true, false),
            both(false, true) + both(false, false),
            both(false, true),
            both(false, false)
        );
        let mut leads: Vec<f64> = all
            .iter()
            .filter_map(|o| Some(o.first_contact? - o.unstable_since?))
            .collect();
        leads.sort_by(f64::total_cmp);
        println!(
            "{what} = {v}: flag before the first contact in {} of {} (lead s: min {:?}, median {:?}, max {:?})",
            leads.iter().filter(|&&l| l > 0.0).count(),
            leads.len(),
            leads.first(),
            leads.get(leads.len() / 2),
            leads.last()
        );
        println!(
            "{what} = {v}: {} of {seeds} with contacts ({} contacts), {failed} failed, {warned} warned, \
             {formed} formed; closest robots {min_robot:.3} m, obstacle {min_obstacle:.3} m; first seeds {:?}",
            touched.len(),
            all.iter().map(|o| o.contacts).sum::<usize>(),
            &touched[..touched.len().min(8)]
        );
    }
}

/// Every robot a unicycle (`Scenario::with_unicycles`: heading along the
/// initial velocity, hand `handle` m ahead, `None`: the radius), under `controller`.
fn unicycles(handle: Option<f64>, controller: ControllerKind) -> Edit {
    Edit::new(format!("unicycles {handle:?} under {controller:?}"), "").change(move |s| {
        *s = s.clone().with_unicycles(handle);
        s.controller = controller.clone();
    })
}

/// The regime on unicycles (docs/WHEELED.md): the first 100 seeds, every robot
/// a unicycle with its hand at its radius, the paper's controller, rapier:
/// measured 0 contacts, as for point masses (the larger sweep of
/// docs/WHEELED.md, by `unicycle_regime_sweep`, gives the numbers by handle
/// and controller).
#[test]
fn unicycles_in_the_regime_never_touch() {
    let edit = unicycles(None, ControllerKind::DangHorn);
    let all = run_edited(0..100, &PAPER, &edit, BackendKind::Rapier);
    assert_eq!(all.len(), 100);
    let touched: Vec<&Outcome> = all.iter().filter(|o| o.contacts > 0 || o.status != "ok").collect();
    assert!(touched.is_empty(), "contacts: {touched:#?}");
    let min_robot = all.iter().map(|o| o.min_robot).fold(f64::INFINITY, f64::min);
    assert!(min_robot > 2.0, "closest centres {min_robot} m");
}

/// The harness of docs/WHEELED.md: `SEEDS=N` (default 200), `HANDLES=a,b,...`
/// (m, default `radius`, i.e. 1), `CONTROLLER=dang_horn|olfati_saber`,
/// `BACKEND=ideal|rapier` (default ideal); one line per handle.
#[test]
#[ignore]
fn unicycle_regime_sweep() {
    let seeds: u64 = std::env::var("SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(200);
    let handles = std::env::var("HANDLES").unwrap_or_else(|_| "radius".into());
    let controller = match std::env::var("CONTROLLER").as_deref() {
        Ok("olfati_saber") => ControllerKind::OlfatiSaber,
        _ => ControllerKind::DangHorn,
    };
    let backend = match std::env::var("BACKEND").as_deref() {
        Ok("rapier") => BackendKind::Rapier,
        _ => BackendKind::Ideal,
    };
    for h in handles.split(',') {
        let edit = unicycles(h.parse::<f64>().ok(), controller.clone());
        let all = run_edited(0..seeds, &PAPER, &edit, backend);
        let touched = all.iter().filter(|o| o.contacts > 0).count();
        let failed = all.iter().filter(|o| o.status != "ok").count();
        let formed = all.iter().filter(|o| o.all_members.is_some()).count();
        let min_robot = all.iter().map(|o| o.min_robot).fold(f64::INFINITY, f64::min);
        let min_obstacle = all.iter().filter_map(|o| o.min_obstacle).fold(f64::INFINITY, f64::min);
        let mut spacing: Vec<f64> = all.iter().filter_map(|o| o.spacing_error).collect();
        spacing.sort_by(f64::total_cmp);
        let median = spacing.get(spacing.len() / 2).copied().unwrap_or(f64::NAN);
        if let Some(o) = all.iter().filter(|o| o.status != "ok").min_by_key(|o| o.seed) {
            println!("first failure, seed {}: {}", o.seed, o.status);
        }
        let flagged = all.iter().filter(|o| o.unstable_since.is_some()).count();
        println!("flagged unstable by the monitor: {flagged}");
        println!(
            "handle {h} {controller:?} {backend}: {seeds} seeds, {touched} with contacts, {failed} failed, all members in {formed}, \
             closest centres {min_robot:.3} m, closest centre-surface {min_obstacle:.3} m, median final spacing error {median:.3} m"
        );
    }
}
