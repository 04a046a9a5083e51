//! Imperfect robots (docs/MODEL.md, "Imperfect robots"): actuation limits on both backends,
//! failing robots, imperfect sensing (parity, reruns, seeds, loss), and sweeps
//! over the new keys.

use crate::common::FOUR;
use nalgebra::Vector2;
use swarmfind::backend::BackendKind;
use swarmfind::scenario::Scenario;
use swarmfind::sim::Run;

fn scenario(extra: &str) -> Scenario {
    Scenario::from_toml(&format!("{FOUR}{extra}"), "imperfect.toml").unwrap()
}

/// Ticks `s` to its end on `kind`, calling `each` after every tick.
fn run_with(s: &Scenario, kind: BackendKind, mut each: impl FnMut(&Run)) -> Vec<Vector2<f64>> {
    let mut run = Run::builder(s).backend_kind(kind).start().unwrap();
    while run.tick().unwrap() {
        each(&run);
    }
    let end = run.sim().backend().positions().to_vec();
    let out = run.finish().unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    end
}

fn max_speed(run: &Run) -> f64 {
    run.sim()
        .backend()
        .velocities()
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max)
}

#[test]
fn without_limits_the_robots_outrun_the_caps_used_below() {
    let mut top = 0.0f64;
    run_with(&scenario(""), BackendKind::Ideal, |r| {
        top = top.max(max_speed(r));
        let f = r.sim().forces().iter().map(|f| f.norm()).fold(0.0, f64::max);
        assert!(f.is_finite());
    });
    assert!(top > 2.0, "top speed {top}");
}

both_backends!(speed_and_force_caps_hold_at_every_step, |kind| {
    let cap = 0.8;
    let s = scenario("[actuation]\nmax_force = 1.0\nmax_speed = 0.8\n");
    let mut top = 0.0f64;
    let mut steps = 0;
    run_with(&s, kind, |r| {
        let v = max_speed(r);
        assert!(
            v <= cap * (1.0 + 1e-12),
            "step {}: speed {v} above {cap}",
            r.sim().steps_done()
        );
        top = top.max(v);
        for f in r.sim().forces() {
            assert!(f.norm() <= 1.0 + 1e-12, "force {f}");
        }
        steps += 1;
    });
    assert_eq!(steps, 800);
    // The cap is reached, not just respected from afar.
    assert!(top > cap * (1.0 - 1e-6), "top speed {top}");
});

#[test]
fn actuation_limits_keep_the_backends_in_agreement_contact_free() {
    let s = scenario("[actuation]\nmax_force = 1.0\nmax_speed = 0.8\n");
    let a = run_with(&s, BackendKind::Ideal, |_| {});
    let b = run_with(&s, BackendKind::Rapier, |_| {});
    for (p, q) in a.iter().zip(&b) {
        assert!((p - q).norm() < 1e-9, "{p} vs {q}");
    }
}

/// Robot 0 at rest fails at t = 0 with robot 1 coming at it at 5 m/s, the link
/// force switched off (k1 = k3 = 0, no damping) so that nothing stops it.
const COLLIDE: &str = r#"
duration = 4.0
dt = 0.01
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [10.0, 0.0]
velocity = [-5.0, 0.0]
[target]
kind = "linear"
p0 = [0.0, 0.0]
[params.link]
k1 = 0.0
k3 = 0.0
damping = 0.0
[params.vap]
gain = 0.0
damping = 0.0
[params.target]
gain = 0.0
damping = 0.0
[[events]]
t = 0.0
kind = "fail"
robot = 0
"#;

both_backends!(a_failed_robot_applies_no_force_and_is_still_sensed, |kind| {
    let s = Scenario::from_toml(COLLIDE, "collide.toml").unwrap();
    let mut pushed = false;
    run_with(&s, kind, |r| {
        let sim = r.sim();
        assert!(sim.failed()[0] && !sim.failed()[1]);
        assert_eq!(sim.forces()[0], Vector2::zeros());
        let v0 = sim.backend().velocities()[0];
        match kind {
            // Nothing acts on a passive point mass.
            BackendKind::Ideal => assert_eq!(v0, Vector2::zeros()),
            // A passive body is pushed when robot 1 runs into it.
            BackendKind::Rapier => pushed |= v0.x < -0.1,
        }
        // It is still a neighbour of robot 1 while in range.
        let d = (sim.backend().positions()[0] - sim.backend().positions()[1]).norm();
        if d <= 30.0 {
            assert_eq!(sim.sensing().neighbours.of(1), &[0]);
        }
    });
    assert_eq!(pushed, kind == BackendKind::Rapier);
});

#[test]
fn a_robot_failing_mid_run_stops_applying_force_from_its_step_on() {
    let s = scenario("[[events]]\nt = 10.0\nkind = \"fail\"\nrobot = 2\n");
    let mut seen_before = false;
    run_with(&s, BackendKind::Ideal, |r| {
        let sim = r.sim();
        // After a tick, steps_done() = k + 1 and forces() are those of step k.
        let k = sim.steps_done() - 1;
        if k >= 200 {
            assert!(sim.failed()[2]);
            assert_eq!(sim.forces()[2], Vector2::zeros(), "step {k}");
        } else {
            assert!(!sim.failed()[2]);
            seen_before |= sim.forces()[2] != Vector2::zeros();
        }
    });
    assert!(seen_before);
}

#[test]
fn events_csv_lists_the_events_the_run_reached() {
    let dir = tempfile::tempdir().unwrap();
    let s =
        scenario("[[events]]\nt = 12.5\nkind = \"fail\"\nrobot = 3\n[[events]]\nt = 2.0\nkind = \"fail\"\nrobot = 1\n");
    swarmfind::sim::Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .out_dir(dir.path().join("a"))
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.path().join("a/events.csv")).unwrap(),
        "t,kind,robot\n2,fail,1\n12.5,fail,3\n"
    );
    // Cut before the second event: only the first happened.
    let short = s.clone().with_duration(5.0);
    swarmfind::sim::Run::builder(&short)
        .backend_kind(BackendKind::Ideal)
        .out_dir(dir.path().join("b"))
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.path().join("b/events.csv")).unwrap(),
        "t,kind,robot\n2,fail,1\n"
    );
    // No events, no file.
    let plain = scenario("");
    swarmfind::sim::Run::builder(&plain)
        .backend_kind(BackendKind::Ideal)
        .out_dir(dir.path().join("c"))
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert!(!dir.path().join("c/events.csv").exists());
}

const NOISY: &str = "[sensing]\nposition_noise = 0.5\nvelocity_noise = 0.1\ndelay = 0.2\ndrop_probability = 0.1\n";

fn trajectory(s: &Scenario, kind: BackendKind) -> String {
    let dir = tempfile::tempdir().unwrap();
    Run::builder(s)
        .backend_kind(kind)
        .out_dir(dir.path())
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap()
}

#[test]
fn noisy_runs_rerun_byte_identically_and_another_seed_gives_another_run() {
    let s = scenario(NOISY);
    let a = trajectory(&s, BackendKind::Ideal);
    assert_eq!(a, trajectory(&s, BackendKind::Ideal));
    let mut other = s.clone();
    other.seed = 4;
    assert_ne!(a, trajectory(&other, BackendKind::Ideal));
    // and the noise matters at all
    assert_ne!(a, trajectory(&scenario(""), BackendKind::Ideal));
}

#[test]
fn under_noise_both_backends_still_agree_contact_free() {
    // The paper's Figs. 8-9 run, 200 s, with every sensing error.
    let s = Scenario::from_file(&crate::common::root().join("scenarios/paper_fig8_9.toml")).unwrap();
    let text = std::fs::read_to_string(crate::common::root().join("scenarios/paper_fig8_9.toml")).unwrap();
    let s2 = Scenario::from_toml(&format!("{text}\n{NOISY}"), "fig8_9_noisy.toml")
        .unwrap()
        .with_duration(200.0);
    assert!(s.imperfect.is_none() && !s2.imperfect.is_none());
    let dir = tempfile::tempdir().unwrap();
    let (r, a, b) = swarmfind::compare::compare(&s2, dir.path(), false, None).unwrap();
    assert!(a.failure.is_none() && b.failure.is_none());
    assert_eq!(r.steps_compared, 20_000);
    assert_eq!(r.rapier.contacts, 0);
    assert!(
        r.max_deviation < 1e-9,
        "rapier and ideal drift apart by {} m",
        r.max_deviation
    );
    // The noisy run is not the perfect one.
    let (_, a0, _) = swarmfind::compare::compare(&s.with_duration(200.0), dir.path(), false, None).unwrap();
    assert_ne!(a.summary.min_robot_distance, a0.summary.min_robot_distance);
}

#[test]
fn loss_removes_observations_at_the_requested_rate() {
    // No noise and no delay: the sensed sets are the true ones less the lost observations.
    let s = scenario("[sensing]\ndrop_probability = 0.3\n");
    let (mut kept, mut offered) = (0usize, 0usize);
    run_with(&s, BackendKind::Ideal, |r| {
        let sim = r.sim();
        let (truth, sensed) = (&sim.sensing().neighbours, &sim.perceived().neighbours);
        for i in 0..truth.len() {
            // every sensed neighbour is a true one
            assert!(sensed.of(i).iter().all(|j| truth.of(i).contains(j)));
        }
        kept += sensed.indices.len();
        offered += truth.indices.len();
    });
    let rate = 1.0 - kept as f64 / offered as f64;
    // Binomial: 4 standard deviations of the loss rate over `offered` observations.
    let sd = (0.3 * 0.7 / offered as f64).sqrt();
    assert!(offered > 5000, "{offered}");
    assert!(
        (rate - 0.3).abs() < 4.0 * sd,
        "loss rate {rate} over {offered} observations"
    );
}

#[test]
fn noise_lets_a_robot_miss_a_neighbour_or_see_one_out_of_range() {
    // Robot 1 just inside r_alpha = 30 m of robot 0, robot 2 just outside; only the
    // link term acts, and k3 = 0, so nobody moves much.
    let s = Scenario::from_toml(
        r#"
duration = 20.0
dt = 0.05
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [29.7, 0.0]
[[robots]]
position = [0.0, 30.3]
[target]
kind = "linear"
p0 = [15.0, 0.0]
[params.link]
k3 = 0.0
[params.vap]
gain = 0.0
damping = 0.0
[params.target]
gain = 0.0
damping = 0.0
[sensing]
position_noise = 0.5
"#,
        "edge.toml",
    )
    .unwrap();
    let (mut missed, mut extra, mut asymmetric, mut steps) = (0, 0, 0, 0);
    run_with(&s, BackendKind::Ideal, |r| {
        let sim = r.sim();
        let (t, p) = (&sim.sensing().neighbours, &sim.perceived().neighbours);
        // the true sets: 0 and 1 neighbours, 2 alone
        assert_eq!((t.of(0), t.of(1), t.count(2)), (&[1u32][..], &[0u32][..], 0));
        missed += usize::from(!p.of(0).contains(&1));
        extra += usize::from(p.of(0).contains(&2));
        asymmetric += usize::from(p.of(0).contains(&1) != p.of(1).contains(&0));
        assert_eq!(sim.perceived().observed.len(), p.indices.len());
        steps += 1;
    });
    // The sensed distance is about 29.7 + N(0, 0.5) (and 30.3 + N): each crossing
    // happens in roughly a quarter of the steps.
    for (what, k) in [("missed", missed), ("extra", extra), ("asymmetric", asymmetric)] {
        assert!(k > steps / 10 && k < steps * 6 / 10, "{what}: {k} of {steps} steps");
    }
}

#[test]
fn a_sweep_grid_reaches_the_sensing_keys() {
    let (dir, file) = crate::sweeps::setup(
        r#"
base = "base.toml"
seeds = [1]
backend = "ideal"
[grid]
"sensing.position_noise" = [0.0, 1.0]
"actuation.max_speed" = [5.0]
"#,
    );
    let out = dir.path().join("out");
    let report = crate::sweeps::run(&file, &out, None);
    let _ = report;
    let table = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 3, "{table}");
    assert!(
        rows[0].starts_with("run_id,seed,sensing.position_noise,actuation.max_speed,status"),
        "{table}"
    );
    assert!(
        rows[1].starts_with("0,1,0.0,5.0,ok,") && rows[2].starts_with("1,1,1.0,5.0,ok,"),
        "{table}"
    );
    // The noise changed the run: the metrics differ (the columns after `status`).
    let metrics = |r: &str| r.splitn(6, ',').nth(5).unwrap().rsplit_once(',').unwrap().0.to_string();
    assert_ne!(metrics(rows[1]), metrics(rows[2]), "{table}");
}

/// Robot 0 coasts up at the cap (1 m/s); robot 1, ten times heavier, coasts
/// into its side at the cap. Every gain is 0: only the actuator cap acts.
const SIDE_HIT: &str = r#"
duration = 6.0
dt = 0.01
[[robots]]
position = [0.0, 0.0]
velocity = [0.0, 1.0]
[[robots]]
position = [-5.0, 3.0]
velocity = [1.0, 0.0]
mass = 10.0
[target]
kind = "linear"
p0 = [0.0, 0.0]
[params.link]
k1 = 0.0
k3 = 0.0
damping = 0.0
[params.vap]
gain = 0.0
damping = 0.0
[params.target]
gain = 0.0
damping = 0.0
[actuation]
max_speed = 1.0
"#;

/// On rapier, contact impulses act after the force is projected, so a robot hit
/// in a contact can exceed the cap at the end of the steps the contact lasts;
/// the projection takes it back to the cap once the contact is over. On ideal
/// nothing but the force acts.
#[test]
fn on_rapier_a_contact_can_exceed_the_cap_while_it_lasts() {
    let s = Scenario::from_toml(SIDE_HIT, "side_hit.toml").unwrap();
    for kind in [BackendKind::Ideal, BackendKind::Rapier] {
        let mut above = Vec::new();
        let mut run = Run::builder(&s).backend_kind(kind).start().unwrap();
        while run.tick().unwrap() {
            let sim = run.sim();
            for (i, v) in sim.backend().velocities().iter().enumerate() {
                if v.norm() > 1.0 + 1e-12 {
                    above.push((sim.steps_done(), i, v.norm()));
                }
            }
        }
        let contact_list = run.sim().backend().contacts().to_vec();
        let contacts = contact_list.len();
        run.finish().unwrap();
        match kind {
            BackendKind::Ideal => assert!(above.is_empty(), "{above:?}"),
            BackendKind::Rapier => {
                assert!(contacts > 0);
                // Robot 0 is knocked sideways above the cap, and is above it only at
                // the end of steps in which it touches robot 1 (the contacts of the
                // step from state k - 1 are those of time (k - 1) dt), or is about
                // to: rapier's speculative contacts push before the bodies touch (here two
                // steps before the first touching state, 3.01 s).
                assert!(!above.is_empty() && above.iter().all(|a| a.1 == 0), "{above:?}");
                let touching = |t: f64| {
                    contact_list.iter().any(|c| {
                        c.a.to_string() == "robot:0" && c.t_start <= t + 1e-9 && c.t_end.is_none_or(|e| t < e - 1e-9)
                    })
                };
                for &(k, _, v) in &above {
                    let t = (k - 1) as f64 * s.dt;
                    assert!(
                        (0..3).any(|j| touching(t + j as f64 * s.dt)),
                        "step {k}: {v} m/s without a contact"
                    );
                }
                // And within the cap from the state in which the contact is over on.
                let last = above.last().unwrap().0 as f64 * s.dt;
                let end = contact_list.iter().filter_map(|c| c.t_end).fold(0.0, f64::max);
                assert!(
                    last < end,
                    "above the cap at {last} s, after the contact ended at {end} s"
                );
                let worst = above.iter().map(|a| a.2).fold(0.0, f64::max);
                eprintln!("rapier: {} steps above the cap, worst {worst} m/s", above.len());
            }
        }
    }
}
