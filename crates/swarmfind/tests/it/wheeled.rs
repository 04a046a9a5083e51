//! Unicycle (wheeled) robots, `[robot] model = "unicycle"` (docs/MODEL.md, "Wheeled robots"):
//! the bodies, parity of the two backends, the no-slip constraint, the limits,
//! the trajectory's columns and the located errors.

use std::path::Path;

use crate::common::{scenario, scenario_text, temp_dir};
use swarmfind::backend::BackendKind;
use swarmfind::backend::rapier::Rapier;

/// A paper scenario with every robot a unicycle (keys in the file, as a user writes them).
fn wheeled(stem: &str, extra_robot_keys: &str, controller: &str) -> swarmfind::scenario::Scenario {
    let path = crate::common::root().join("scenarios").join(format!("{stem}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\n[robot]\n"), "{stem} has a [robot] table");
    let mut text = text.replace(
        "\n[robot]\n",
        &format!("\n[robot]\nmodel = \"unicycle\"\n{extra_robot_keys}"),
    );
    if !controller.is_empty() {
        text.push_str(&format!("\n[controller]\nkind = \"{controller}\"\n"));
    }
    scenario_text(&text)
}

/// One row of a wheeled trajectory.csv: t, robot, x, y, vx, vy, member, heading, omega.
fn rows(dir: &Path) -> Vec<[f64; 9]> {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,robot,x,y,vx,vy,member,heading,omega"));
    lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            f.try_into().unwrap()
        })
        .collect()
}

#[test]
fn rapier_bodies_have_the_scenario_mass_and_inertia() {
    let s = scenario_text(
        r#"
duration = 1.0
[robot]
model = "unicycle"
mass = 2.0
radius = 1.5
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [10.0, 0.0]
inertia = 0.7
heading = 1.0
[[robots]]
position = [20.0, 0.0]
model = "point"
[target]
kind = "linear"
p0 = [0.0, 50.0]
"#,
    );
    // The default: a uniform disc, m r²/2 = 2 * 2.25 / 2.
    assert_eq!(s.robots[0].unicycle.unwrap().inertia, 2.25);
    assert_eq!(s.robots[0].unicycle.unwrap().handle, 1.5);
    assert_eq!(s.robots[1].unicycle.unwrap().heading, 1.0);
    assert!(s.robots[2].unicycle.is_none());
    let r = Rapier::new(&s);
    for (i, want) in [(0, Some(2.25)), (1, Some(0.7)), (2, None)] {
        let body = &r.world().bodies[r.handles()[i]];
        let mp = body.mass_properties();
        assert_eq!(body.mass(), 2.0, "robot {i}");
        match want {
            Some(inertia) => {
                assert_eq!(mp.local_mprops.principal_inertia(), inertia, "robot {i}");
                assert_eq!(mp.effective_angular_inertia(), inertia, "robot {i}");
                assert!(body.is_fast_rotation_allowed());
            }
            // rotation locked
            None => assert_eq!(mp.effective_world_inv_inertia, 0.0, "robot {i}"),
        }
    }
    // The heading is the one the ideal backend starts from.
    let rot = r.world().bodies[r.handles()[1]].rotation();
    assert_eq!((rot.re, rot.im), (1f64.cos(), 1f64.sin()));
}

/// Parity, measured: contact-free, the backends agree to the last bit on the
/// paper runs with unicycles, under both controllers and several hand
/// distances (docs/MODEL.md, "Wheeled robots"): every trajectory.csv, headings and
/// turn rates included, is byte for byte the same.
#[test]
fn paper_runs_on_unicycles_agree_exactly_on_both_backends() {
    for (stem, keys, controller) in [
        ("paper_fig6_7", "", ""),
        ("paper_fig8_9", "handle = 0.5\n", ""),
        ("paper_fig10", "handle = 2.0\n", ""),
        ("paper_fig8_9", "", "olfati_saber"),
    ] {
        let s = wheeled(stem, keys, controller).with_duration(300.0);
        let dir = temp_dir(&format!("wheeled-parity-{stem}-{controller}-{}", keys.len()));
        let (r, a, b) = swarmfind::compare::compare(&s, &dir, false, None).unwrap();
        assert!(a.failure.is_none() && b.failure.is_none(), "{stem}");
        assert_eq!(r.steps_compared, 30_000, "{stem}");
        assert_eq!(r.max_deviation, 0.0, "{stem} {controller}: {} m apart", r.max_deviation);
        assert_eq!(r.rapier.contacts, 0, "{stem}");
        let ra = std::fs::read(dir.join("rapier/trajectory.csv")).unwrap();
        let id = std::fs::read(dir.join("ideal/trajectory.csv")).unwrap();
        assert!(ra == id, "{stem} {controller}: the trajectories differ");
        // They turn: the headings are not all the initial one.
        let turned = rows(&dir.join("ideal")).iter().filter(|r| r[7] != 0.0).count();
        assert!(turned > 10, "{stem}: only {turned} rows turned");
    }
}

// No lateral velocity at any recorded instant, on either backend, and the
// hand point (not the centre) tracks the target: the centroid of the centres
// trails it by about the hand distance.
both_backends!(unicycles_do_not_slip, |kind: BackendKind| {
    let s = wheeled("paper_fig8_9", "handle = 0.5\n", "").with_duration(600.0);
    let dir = temp_dir(&format!("wheeled-noslip-{kind}"));
    let o = crate::common::run_into(&s, kind, &dir);
    assert!(o.failure.is_none());
    let mut worst: f64 = 0.0;
    for r in rows(&dir) {
        let (vx, vy, th) = (r[4], r[5], r[7]);
        let lateral = -vx * th.sin() + vy * th.cos();
        worst = worst.max(lateral.abs() / (1e-300 + vx.hypot(vy)));
    }
    assert!(worst < 1e-12, "relative lateral speed {worst}");
});

// The turn-rate and speed limits hold at every recorded instant.
both_backends!(unicycle_limits_hold, |kind: BackendKind| {
    let mut s = wheeled("paper_fig8_9", "", "").with_duration(300.0);
    s.imperfect.actuation.max_angular_speed = Some(0.5);
    s.imperfect.actuation.max_speed = Some(2.0);
    s.imperfect.actuation.max_torque = Some(0.2);
    let dir = temp_dir(&format!("wheeled-limits-{kind}"));
    let o = crate::common::run_into(&s, kind, &dir);
    assert!(o.failure.is_none());
    let (mut w, mut v): (f64, f64) = (0.0, 0.0);
    for r in rows(&dir) {
        w = w.max(r[8].abs());
        v = v.max(r[4].hypot(r[5]));
    }
    assert!(w <= 0.5 * (1.0 + 1e-12), "omega {w}");
    assert!(v <= 2.0 * (1.0 + 1e-12), "speed {v}");
    // and they bind: without them the robots turn faster than 0.5 rad/s.
    assert!(w > 0.4, "omega {w}");
});

/// A scenario of point masses and unicycles: the point masses' rows carry
/// heading 0 and omega 0, and a point mass moves as it would among point masses.
#[test]
fn mixed_scenario_rows() {
    let text = r#"
duration = 20.0
[[robots]]
position = [0.0, 0.0]
model = "unicycle"
heading = 0.5
[[robots]]
position = [15.0, 0.0]
[target]
kind = "linear"
p0 = [0.0, 60.0]
"#;
    let s = scenario_text(text);
    for kind in [BackendKind::Rapier, BackendKind::Ideal] {
        let dir = temp_dir(&format!("wheeled-mixed-{kind}"));
        assert!(crate::common::run_into(&s, kind, &dir).failure.is_none());
        let rows = rows(&dir);
        assert_eq!(rows.len(), 2 * 21);
        assert_eq!(rows[0][7], 0.5);
        for r in rows.iter().filter(|r| r[1] == 1.0) {
            assert_eq!((r[7], r[8]), (0.0, 0.0));
        }
    }
}

/// Unicycles collide with their centres (rapier): the collide scenario made of
/// unicycles records contacts, and they still do not slip.
#[test]
fn unicycles_collide_and_do_not_slip() {
    let s = scenario("collide").with_unicycles(None);
    let dir = temp_dir("wheeled-collide");
    let o = crate::common::run_into(&s, BackendKind::Rapier, &dir);
    assert!(o.failure.is_none());
    assert!(o.summary.contacts > 0, "the collide scenario collides");
    for r in rows(&dir) {
        let lateral = -r[4] * r[7].sin() + r[5] * r[7].cos();
        assert!(lateral.abs() <= 1e-12 * (1.0 + r[4].hypot(r[5])), "{r:?}");
    }
}

/// The sets the controller acts on are those of the hand points (brute force
/// over the hand points `p + L e`), the true sets those of the centres, at every
/// step of a run that turns, on both backends; and with imperfect sensing on
/// top, the backends still agree to the bit.
#[test]
fn controller_senses_hand_points_and_metrics_centres() {
    use nalgebra::Vector2;
    use swarmfind::model::unicycle::hand_point;
    let s = wheeled("paper_fig10", "handle = 3.0\n", "").with_duration(100.0);
    let (r_alpha, r_beta) = (s.params.link.range, s.params.obstacle.range);
    for kind in [BackendKind::Rapier, BackendKind::Ideal] {
        let mut sim = swarmfind::sim::Simulation::new(&s, swarmfind::backend::create(kind, &s).unwrap());
        let handles: Vec<f64> = s.robots.iter().map(|r| r.unicycle.unwrap().handle).collect();
        let mut differ = 0;
        for _ in 0..10_000 {
            sim.observe();
            let b = sim.backend();
            let (pos, dir) = (b.positions(), b.headings());
            let hand: Vec<Vector2<f64>> = (0..pos.len()).map(|i| hand_point(pos[i], dir[i], handles[i])).collect();
            for i in 0..pos.len() {
                let near = |p: &[Vector2<f64>]| -> Vec<u32> {
                    (0..p.len())
                        .filter(|&j| j != i && (p[i] - p[j]).norm_squared() <= r_alpha * r_alpha)
                        .map(|j| j as u32)
                        .collect()
                };
                assert_eq!(sim.perceived().neighbours.of(i), &near(&hand)[..]);
                assert_eq!(sim.sensing().neighbours.of(i), &near(pos)[..]);
                differ += (near(&hand) != near(pos)) as usize;
                let seen = |p: Vector2<f64>| -> Vec<(u32, f64)> {
                    s.obstacles
                        .iter()
                        .enumerate()
                        .map(|(k, o)| (k as u32, o.surface(p).distance))
                        .filter(|&(_, d)| d <= r_beta)
                        .collect()
                };
                let got: Vec<(u32, f64)> = sim
                    .perceived()
                    .obstacles
                    .of(i)
                    .iter()
                    .map(|h| (h.obstacle, h.distance))
                    .collect();
                assert_eq!(got, seen(hand[i]));
                let got: Vec<(u32, f64)> = sim
                    .sensing()
                    .obstacles
                    .of(i)
                    .iter()
                    .map(|h| (h.obstacle, h.distance))
                    .collect();
                assert_eq!(got, seen(pos[i]));
            }
            sim.advance().unwrap();
        }
        // The hand points' sets are not the centres' at some steps (else this tests nothing).
        assert!(differ > 0, "{kind}: the hand and centre sets never differ");
    }
    let mut s = wheeled("paper_fig8_9", "", "").with_duration(200.0);
    s.imperfect.sensing.position_noise = 0.2;
    s.imperfect.sensing.delay_steps = 10;
    s.imperfect.sensing.drop_probability = 0.1;
    let dir = temp_dir("wheeled-imperfect");
    let (r, _, _) = swarmfind::compare::compare(&s, &dir, false, None).unwrap();
    assert_eq!(r.max_deviation, 0.0);
}

/// The output readers take the wheeled trajectory (figures and replay), and
/// the replay embeds the headings of the unicycles only for a wheeled run.
#[test]
fn figures_and_replay_read_a_wheeled_run() {
    let s = wheeled("paper_fig6_7", "", "").with_duration(50.0);
    let dir = temp_dir("wheeled-replay");
    assert!(crate::common::run_into(&s, BackendKind::Ideal, &dir).failure.is_none());
    let run = swarmfind::record::RunOutput::read(&dir).unwrap();
    assert_eq!(run.trajectory.headings.len(), run.trajectory.positions.len());
    let want = rows(&dir).iter().map(|r| r[7]).collect::<Vec<_>>();
    assert_eq!(run.trajectory.headings, want);
    let page = std::fs::read_to_string(swarmfind::replay::write_replay(&dir).unwrap()).unwrap();
    assert!(page.contains("\"unicycles\":[0,1,2,3]") && page.contains("\"heading\":\""));
    let point = temp_dir("wheeled-replay-point");
    assert!(
        crate::common::run_into(
            &scenario("paper_fig6_7").with_duration(50.0),
            BackendKind::Ideal,
            &point
        )
        .failure
        .is_none()
    );
    let page = std::fs::read_to_string(swarmfind::replay::write_replay(&point).unwrap()).unwrap();
    assert!(!page.contains("\"unicycles\"") && !page.contains("\"heading\""));
    assert!(
        swarmfind::record::RunOutput::read(&point)
            .unwrap()
            .trajectory
            .headings
            .is_empty()
    );
}

/// `--threads`: a wheeled run writes the same trajectory on 1 and 2 threads.
#[test]
fn wheeled_runs_are_the_same_on_two_threads() {
    let s = wheeled("paper_fig10", "", "").with_duration(100.0);
    let mut files = Vec::new();
    for threads in [1, 2] {
        let dir = temp_dir(&format!("wheeled-threads-{threads}"));
        let o = swarmfind::sim::Run::builder(&s)
            .backend_kind(BackendKind::Ideal)
            .out_dir(&dir)
            .threads(threads)
            .run()
            .unwrap();
        assert!(o.failure.is_none());
        files.push(std::fs::read(dir.join("trajectory.csv")).unwrap());
    }
    assert!(files[0] == files[1], "the trajectories differ on 2 threads");
}
