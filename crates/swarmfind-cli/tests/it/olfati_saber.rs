//! The Olfati-Saber controller through the scenario and the backends: both
//! backends agree to rounding contact-free, the flock scenario stays
//! contact-free, bad parameters are located, the records leave the default out,
//! and sweeps reach its parameters by dotted key.

use crate::bin;
use crate::common::{scenario, temp_dir};
use swarmfind::backend::BackendKind;
use swarmfind::control::ControllerKind;
use swarmfind::model::OlfatiSaberParams;
use swarmfind::scenario::{RegisteredParams, Scenario};
use swarmfind::sim::Run;

/// Runs `s` on both backends side by side and checks that they agree to
/// rounding (measured with `swarmfind compare` on the whole flock run: 0 m), with
/// no contact and no failure.
fn parity(s: &Scenario, name: &str) {
    let dir = temp_dir(&format!("os-parity-{name}"));
    let (r, a, b) = swarmfind::compare::compare(s, &dir, true, None).unwrap();
    assert!(
        a.failure.is_none() && b.failure.is_none(),
        "{name}: {:?} {:?}",
        a.failure,
        b.failure
    );
    assert_eq!(r.steps_compared, s.steps(), "{name}");
    assert!(
        r.max_deviation <= 1e-9,
        "{name}: rapier and ideal drift apart by {} m",
        r.max_deviation
    );
    assert_eq!(
        (r.rapier.contacts, a.summary.controller.as_str()),
        (0, "olfati_saber"),
        "{name}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A shipped scenario under Olfati-Saber's controller with parameters `p`.
fn under_olfati_saber(stem: &str, p: OlfatiSaberParams) -> Scenario {
    let mut s = scenario(stem);
    s.controller = ControllerKind::OlfatiSaber;
    s.controller_params = Some(RegisteredParams::of(p));
    s
}

#[test]
fn the_flock_agrees_on_both_backends() {
    let s = scenario("olfati_saber_flock");
    assert_eq!(s.controller, ControllerKind::OlfatiSaber);
    assert!(s.robots.len() >= 30 && s.obstacles.len() >= 3);
    parity(&s.with_duration(300.0), "flock");
}

#[test]
fn the_paper_runs_under_olfati_saber_agree_on_both_backends() {
    for stem in ["paper_fig8_9", "paper_fig10"] {
        for (scale, p) in [
            ("d7", OlfatiSaberParams::default()),
            ("d20", OlfatiSaberParams::default().scaled(20.0 / 7.0)),
        ] {
            let s = under_olfati_saber(stem, p).with_duration(300.0);
            parity(&s, &format!("{stem}-{scale}"));
        }
    }
}

both_backends!(the_flock_is_contact_free, |kind: BackendKind| {
    let s = scenario("olfati_saber_flock");
    let out = Run::builder(&s)
        .backend_kind(kind)
        .require_no_contact(true)
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    let m = &out.summary;
    assert!(out.failure.is_none(), "{kind}: {:?}", out.failure);
    assert_eq!((m.contacts, m.steps), (0, s.steps()), "{kind}");
    // radii 1 m: centres more than 2 m apart, more than 1 m from every surface
    let (robots, obstacles) = (m.min_robot_distance.unwrap(), m.min_obstacle_distance.unwrap());
    assert!(robots > 2.0 && obstacles > 1.0, "{kind}: {robots} m, {obstacles} m");
    // the flock follows its target and holds its spacing (d = 7 m)
    assert!(m.tracking_error.unwrap() < 10.0, "{kind}: {:?}", m.tracking_error);
    assert!(m.spacing_error.unwrap() < 1.0, "{kind}: {:?}", m.spacing_error);
});

const GOOD: &str = "duration = 10.0\n[[robots]]\nposition = [0.0, 0.0]\n[[robots]]\nposition = [5.0, 0.0]\n[target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n[controller]\nkind = \"olfati_saber\"\n";

/// `swarmfind check` and `run` on GOOD plus `extra` exit 2 naming `file:line:column` and the field.
fn rejects(name: &str, extra: &str, line: usize, column: usize, field: &str, phrase: &str) {
    crate::rejects(
        &format!("os-{name}"),
        &format!("{GOOD}{extra}"),
        line,
        column,
        field,
        phrase,
    );
}

#[test]
fn bad_olfati_saber_parameters_are_located() {
    let t = "[params.olfati_saber]\n"; // line 11; its keys from line 12
    rejects(
        "os-inf",
        &format!("{t}c1_alpha = inf\n"),
        12,
        12,
        "params.olfati_saber.c1_alpha",
        "finite",
    );
    rejects(
        "os-range",
        &format!("{t}r_obstacle = -5.0\n"),
        12,
        14,
        "params.olfati_saber.r_obstacle",
        "must be positive",
    );
    rejects(
        "os-d",
        &format!("{t}d = 8.4\n"),
        12,
        5,
        "params.olfati_saber.d",
        "must be smaller than the interaction range",
    );
    rejects(
        "os-h",
        &format!("{t}h_beta = 1.5\n"),
        12,
        10,
        "params.olfati_saber.h_beta",
        "between 0 and 1",
    );
    rejects(
        "os-ab",
        &format!("{t}a = 5.5\n"),
        12,
        5,
        "params.olfati_saber.a",
        "must not exceed b",
    );
    rejects(
        "os-dobst",
        &format!("{t}d_obstacle = 6.0\n"),
        12,
        14,
        "params.olfati_saber.d_obstacle",
        "must be smaller than the obstacle range",
    );
    rejects(
        "os-gain",
        &format!("{t}c1_beta = -4.5\n"),
        12,
        11,
        "params.olfati_saber.c1_beta",
        "must be zero or positive",
    );
    rejects(
        "os-key",
        &format!("{t}gain = 1.0\n"),
        12,
        1,
        "params.olfati_saber.gain",
        "unknown field",
    );
    let t = GOOD.replace("\"olfati_saber\"", "\"reynolds\"");
    let dir = temp_dir("os-kind");
    let file = dir.join("kind.toml");
    std::fs::write(&file, t).unwrap();
    let out = bin().arg("check").arg(&file).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "{}:10:8: field `controller.kind`: no controller is registered as `reynolds`; registered: dang_horn, olfati_saber",
            file.display()
        )),
        "{stderr}"
    );
}

#[test]
fn check_prints_the_controller() {
    let out = bin()
        .arg("check")
        .arg(crate::common::root().join("scenarios/olfati_saber_flock.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        stdout.contains(
            "controller olfati_saber (desired distance 7 m, senses robots within 8.4 m and obstacles within 5.04 m)"
        ),
        "{stdout}"
    );
    let out = bin()
        .arg("check")
        .arg(crate::common::root().join("scenarios/paper_fig8_9.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(
            "controller dang_horn (desired distance 20 m, senses robots within 30 m and obstacles within 30 m)"
        ),
        "{stdout}"
    );
}

#[test]
fn the_record_names_the_controller_only_when_it_is_not_the_default() {
    let paper = serde_json::to_string(&scenario("paper_fig8_9").record()).unwrap();
    assert!(
        !paper.contains("controller") && !paper.contains("olfati_saber"),
        "{paper}"
    );
    let flock = scenario("olfati_saber_flock").record();
    let json = serde_json::to_value(&flock).unwrap();
    assert_eq!(json["controller"], "olfati_saber");
    assert_eq!(json["olfati_saber"]["d"], 7.0);
    assert_eq!(
        json["olfati_saber"]["r_obstacle"],
        OlfatiSaberParams::default().r_obstacle
    );
    // and it reads back
    let back: swarmfind::scenario::ScenarioRecord = serde_json::from_value(json).unwrap();
    assert_eq!(back, flock);
}

#[test]
fn a_sweep_reaches_the_olfati_saber_parameters_by_dotted_key() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        crate::common::root().join("scenarios/olfati_saber_flock.toml"),
        dir.path().join("flock.toml"),
    )
    .unwrap();
    let text = "base = \"flock.toml\"\nseeds = [1]\n[grid]\n\"params.olfati_saber.d\" = [6.0, 7.5]\n\"params.olfati_saber.c1_gamma\" = [1.5]\n";
    let sweep = swarmfind::sweep::Sweep::from_toml(text, "sweep.toml", dir.path()).unwrap();
    assert_eq!(sweep.len(), 2);
    for (id, d) in [(0, 6.0), (1, 7.5)] {
        let s = sweep.scenario(&sweep.point(id)).unwrap();
        let p = s.olfati_saber_params().unwrap();
        assert_eq!((p.d, p.c1_gamma), (d, 1.5));
        assert_eq!(p.r, OlfatiSaberParams::default().r);
        assert_eq!(s.controller, ControllerKind::OlfatiSaber);
    }
    // a value the scenario rejects is that run's located error
    let text = text.replace("[6.0, 7.5]", "[9.0]");
    let sweep = swarmfind::sweep::Sweep::from_toml(&text, "sweep.toml", dir.path()).unwrap();
    let e = sweep.scenario(&sweep.point(0)).unwrap_err().to_string();
    assert!(
        e.contains("field `params.olfati_saber.d`: d = 9 must be smaller"),
        "{e}"
    );
    // a key that is not one is refused up front
    let text = text.replace("params.olfati_saber.d\"", "params.olfati_saber.dd\"");
    let e = swarmfind::sweep::Sweep::from_toml(&text, "sweep.toml", dir.path())
        .unwrap_err()
        .to_string();
    assert!(e.contains("is not a scenario key"), "{e}");
}

/// The controller built from outside the crate, as a user would, on a scenario
/// that does not select it, runs exactly as the scenario's own `[controller]`.
#[test]
fn built_from_the_public_api_it_runs_as_the_scenario_selects_it() {
    use swarmfind::control::olfati_saber::{BetaObstacle, OlfatiSaber};
    use swarmfind::scenario::ObstacleShape;
    let paper = scenario("paper_fig8_9").with_duration(200.0);
    let shapes = paper
        .obstacles
        .iter()
        .map(|o| match o.shape {
            ObstacleShape::Circle { radius, .. } => BetaObstacle::Circle { radius },
            _ => BetaObstacle::Wall,
        })
        .collect();
    let mine = OlfatiSaber::new(OlfatiSaberParams::default(), shapes);
    let a = Run::builder(&paper)
        .backend_kind(BackendKind::Ideal)
        .controller(Box::new(mine))
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    let mut selected = paper.clone();
    selected.controller = ControllerKind::OlfatiSaber;
    let b = Run::builder(&selected)
        .backend_kind(BackendKind::Ideal)
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    let (mut sa, mut sb) = (a.summary, b.summary);
    sa.wall_seconds = 0.0;
    sb.wall_seconds = 0.0;
    assert_eq!(sa, sb);
    assert_eq!(sa.controller, "olfati_saber");
}

proptest::proptest! {
    /// Finite forces for any finite snapshot: coincident robots, robots at
    /// exactly r, centres on and inside obstacles (circles and walls), any sets.
    #[test]
    fn forces_are_finite_for_any_finite_snapshot(
        robots in proptest::collection::vec(((-50.0..50.0f64, -50.0..50.0f64), (-20.0..20.0f64, -20.0..20.0f64)), 1..8),
        coincide in proptest::bool::ANY,
        hits in proptest::collection::vec((0usize..8, -12.0..12.0f64, 0.0..std::f64::consts::TAU, 0u32..3), 0..10),
        scale in 0.1..5.0f64,
    ) {
        use nalgebra::Vector2;
        use swarmfind::control::{Controller, Neighbours, ObstacleHit, ObstacleHits, Sensing, Snapshot, TargetState};
        use swarmfind::control::olfati_saber::{BetaObstacle, OlfatiSaber};
        let mut pos: Vec<Vector2<f64>> = robots.iter().map(|((x, y), _)| Vector2::new(*x, *y)).collect();
        let vel: Vec<Vector2<f64>> = robots.iter().map(|(_, (x, y))| Vector2::new(*x, *y)).collect();
        let n = pos.len();
        let p = OlfatiSaberParams::default().scaled(scale);
        if coincide && n > 1 {
            pos[1] = pos[0];
        }
        if n > 2 {
            pos[2] = pos[0] + Vector2::new(p.r, 0.0);
        }
        let rows: Vec<Vec<u32>> = (0..n).map(|i| (0..n as u32).filter(|&j| j as usize != i).collect()).collect();
        let mut obstacles = ObstacleHits::default();
        obstacles.clear();
        for i in 0..n {
            for &(robot, distance, angle, k) in &hits {
                if robot % n == i {
                    obstacles.hits.push(ObstacleHit { obstacle: k, distance, normal: Vector2::new(angle.cos(), angle.sin()) });
                }
            }
            obstacles.end_row();
        }
        let sensing = Sensing { neighbours: Neighbours::from_rows(&rows), obstacles, closest_pair_sq: 0.0, observed: Vec::new() };
        let members = vec![false; n];
        let snap = Snapshot {
            t: 0.0,
            positions: &pos,
            velocities: &vel,
            target: TargetState { position: Vector2::new(3.0, -4.0), velocity: Vector2::new(0.5, 0.0) },
            sensing: &sensing,
            members: &members,
        };
        // obstacle 0 a circle of radius 2 (a hit at distance -2 is its centre), 1 a wall, 2 beyond the list
        let mut c = OlfatiSaber::new(p, vec![BetaObstacle::Circle { radius: 2.0 }, BetaObstacle::Wall]);
        let mut u = vec![Vector2::zeros(); n];
        c.forces(&snap, &mut u);
        for (i, f) in u.iter().enumerate() {
            proptest::prop_assert!(f.iter().all(|x| x.is_finite()), "robot {}: {}", i, f);
        }
    }
}
