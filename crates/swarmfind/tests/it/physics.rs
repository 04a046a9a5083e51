//! Both backends integrate the same scheme: contact-free runs agree bit for bit,
//! a free body follows the substepped symplectic Euler formula, masses are exact.

use crate::common::{scenario, scenario_text};
use nalgebra::Vector2;
use swarmfind::backend::BackendKind;
use swarmfind::backend::{self, rapier::Rapier};

const TWO_FAR_ROBOTS: &str = r#"
duration = 1.0
dt = 0.01
[robot]
mass = 2.0
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [1000.0, 1000.0]
[target]
kind = "linear"
p0 = [0.0, 0.0]
"#;

both_backends!(free_body_under_constant_force, |kind: BackendKind| {
    let s = scenario_text(TWO_FAR_ROBOTS);
    let mut b = backend::create(kind, &s).unwrap();
    // a = F/m = 4/2 = 2 m/s^2; 100 steps of 0.01 s in 4 substeps of h = 0.0025:
    // x = a h^2 K (K + 1) / 2 with K = 400 substeps = 1.0025 (not 1.01, not 1.0)
    let forces = [Vector2::new(4.0, 0.0), Vector2::zeros()];
    for k in 0..100 {
        b.step(&forces, k as f64 * 0.01).unwrap();
    }
    let (h, n) = (0.0025f64, 400.0f64);
    let expect = 2.0 * h * h * n * (n + 1.0) / 2.0;
    assert!((expect - 1.0025).abs() < 1e-12);
    let x = b.positions()[0].x;
    assert!((x - expect).abs() < 1e-12, "{kind}: x = {x}, formula {expect}");
    assert!((b.velocities()[0].x - 2.0).abs() < 1e-12);
    assert_eq!(b.positions()[1], Vector2::new(1000.0, 1000.0));
});

#[test]
fn rapier_bodies_have_the_scenario_mass() {
    let s = scenario_text(&TWO_FAR_ROBOTS.replace("mass = 2.0", "mass = 3.7"));
    let r = Rapier::new(&s);
    for h in r.handles() {
        let body = &r.world().bodies[*h];
        assert!((body.mass() - 3.7).abs() < 1e-12, "mass {}", body.mass());
        assert!(body.is_dynamic() && !body.is_sleeping());
    }
}

/// Parity, measured: on each paper scenario the two backends agree to the last
/// bit over the whole run (measured maximum deviation: 0 m, docs/MODEL.md, "Parity"), so the
/// bound is 0.
#[test]
fn paper_scenarios_agree_exactly_on_both_backends() {
    for stem in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        let s = scenario(stem).with_duration(600.0);
        let dir = crate::common::temp_dir(&format!("parity-{stem}"));
        let (r, a, b) = swarmfind::compare::compare(&s, &dir, false, None).unwrap();
        assert!(a.failure.is_none() && b.failure.is_none());
        assert_eq!(r.steps_compared, 60_000, "{stem}");
        assert_eq!(
            r.max_deviation, 0.0,
            "{stem}: rapier and ideal drift apart by {} m",
            r.max_deviation
        );
        assert_eq!(r.rapier.contacts, 0);
    }
}

/// Classifies the robots and computes eq. 8's forces from `b`'s state and the sets `sensed`.
fn controller_forces(
    s: &swarmfind::scenario::Scenario,
    b: &dyn swarmfind::backend::Backend,
    sensed: &swarmfind::control::Sensing,
    t: f64,
    rule: &mut swarmfind::control::membership::PaperRule,
    members: &mut [bool],
    forces: &mut [Vector2<f64>],
) {
    use swarmfind::control::membership::MembershipRule;
    use swarmfind::control::{self, Snapshot};
    rule.classify(&sensed.neighbours, members);
    let snap = Snapshot {
        t,
        positions: b.positions(),
        velocities: b.velocities(),
        target: s.target.state(t),
        sensing: sensed,
        members,
    };
    control::dang_horn::forces(&s.params, &snap, forces);
}

/// The paper runs sense the same sets, row order included, on both backends,
/// step after step (30 s of each at dt 0.01 s).
#[test]
fn paper_runs_sense_the_same_sets_on_both_backends() {
    use swarmfind::backend::Backend;
    use swarmfind::control::Sensing;
    use swarmfind::control::membership::PaperRule;
    for stem in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        let s = scenario(stem);
        let mut ideal = backend::create(BackendKind::Ideal, &s).unwrap();
        let mut rapier = Rapier::new(&s);
        let (mut a, mut b) = (Sensing::default(), Sensing::default());
        let mut rule = PaperRule::default();
        let mut members = vec![false; s.robots.len()];
        let mut forces = vec![Vector2::zeros(); s.robots.len()];
        for k in 0..3000 {
            let t = k as f64 * s.dt;
            ideal.sense(t, &mut a);
            rapier.sense(t, &mut b);
            assert_eq!(a, b, "{stem}, step {k}: the backends sense different sets");
            controller_forces(&s, ideal.as_ref(), &a, t, &mut rule, &mut members, &mut forces);
            ideal.step(&forces, t).unwrap();
            rapier.step(&forces, t).unwrap();
        }
    }
}

/// The rapier backend's two ways of sensing find exactly the ideal backend's
/// neighbour and obstacle sets, step after step.
#[test]
fn rapier_sensing_modes_match_the_ideal_sets() {
    use swarmfind::backend::Backend;
    use swarmfind::backend::rapier::RapierSensing;
    use swarmfind::control::Sensing;
    use swarmfind::control::membership::PaperRule;
    let mut text = String::from(
        "duration = 100.0\ndt = 0.05\n[target]\nkind = \"circle\"\ncenter = [100.0, 100.0]\nradius = 80.0\nangular_speed = 0.05\n",
    );
    text.push_str(
        "[[robot_groups]]\nkind = \"random_box\"\nmin = [0.0, 0.0]\nmax = [200.0, 200.0]\ncount = 60\nseed = 3\n",
    );
    for (k, (x, y)) in [(60.0, 60.0), (150.0, 90.0), (90.0, 160.0)].iter().enumerate() {
        text.push_str(&match k {
            0 => format!("[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, {y}]\nradius = 0.5\n"),
            1 => {
                format!("[[obstacles]]\nshape = \"box\"\ncenter = [{x}, {y}]\nhalf_extents = [0.5, 0.3]\nangle = 0.3\n")
            }
            _ => format!(
                "[[obstacles]]\nshape = \"polygon\"\npoints = [[{x}, {y}], [{}, {y}], [{x}, {}]]\n",
                x + 0.6,
                y + 0.6
            ),
        });
    }
    let s = match swarmfind::scenario::Scenario::from_toml(&text, "sensing.toml") {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let mut ideal = backend::create(BackendKind::Ideal, &s).unwrap();
    let mut bvh = Rapier::with_sensing(&s, RapierSensing::Bvh);
    let mut sensors = Rapier::with_sensing(&s, RapierSensing::Sensors);
    let (mut a, mut b, mut c) = (Sensing::default(), Sensing::default(), Sensing::default());
    let mut rule = PaperRule::default();
    let mut members = vec![false; s.robots.len()];
    let mut forces = vec![Vector2::zeros(); s.robots.len()];
    let mut seen_hits = 0;
    for k in 0..400 {
        let t = k as f64 * s.dt;
        ideal.sense(t, &mut a);
        bvh.sense(t, &mut b);
        sensors.sense(t, &mut c);
        assert_eq!(a, b, "step {k}: BVH sensing differs from the ideal backend's");
        assert_eq!(a, c, "step {k}: sensor sensing differs from the ideal backend's");
        seen_hits += a.obstacles.hits.len();
        controller_forces(&s, ideal.as_ref(), &a, t, &mut rule, &mut members, &mut forces);
        ideal.step(&forces, t).unwrap();
        bvh.step(&forces, t).unwrap();
        sensors.step(&forces, t).unwrap();
        assert_eq!(ideal.positions(), bvh.positions(), "step {k}");
        assert_eq!(ideal.positions(), sensors.positions(), "step {k}");
    }
    assert!(
        seen_hits > 0 && !a.neighbours.indices.is_empty(),
        "the test exercises both sets"
    );
}

/// A 30 x 30 lattice whose edges contract under the links while it tracks a far
/// target, with obstacles beside its top row: the robots' displacements soon
/// differ by more than the candidates' margin across the swarm, but little
/// between neighbours. The rapier backend keeps its wide robot pairs through
/// such steps (its local test), refilters its near pairs from them, queries its
/// obstacle pairs again as the robots move, and its sets stay exactly the ideal
/// backend's.
#[test]
fn rapier_candidate_lists_hold_through_a_converging_swarm() {
    use swarmfind::backend::Backend;
    use swarmfind::control::Sensing;
    use swarmfind::control::membership::PaperRule;
    let mut text = String::from(
        "duration = 10.0\ndt = 0.1\n[target]\nkind = \"linear\"\np0 = [290.0, 1100.0]\nvelocity = [0.0, 0.5]\n",
    );
    for k in 0..900 {
        let (x, y) = ((k % 30) as f64 * 20.0, (k / 30) as f64 * 20.0);
        text.push_str(&format!("[[robots]]\nposition = [{x}, {y}]\n"));
    }
    for x in [100.0, 290.0, 480.0] {
        text.push_str(&format!(
            "[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, 600.0]\nradius = 3.0\n"
        ));
    }
    let s = scenario_text(&text);
    let mut ideal = backend::create(BackendKind::Ideal, &s).unwrap();
    let mut rapier = Rapier::new(&s);
    let (margin, _) = rapier.pair_margins();
    let (mut a, mut b) = (Sensing::default(), Sensing::default());
    let mut rule = PaperRule::default();
    let mut members = vec![false; s.robots.len()];
    let mut forces = vec![Vector2::zeros(); s.robots.len()];
    let (mut anchor, mut pair_queries) = (Vec::new(), 0);
    let (mut kept_beyond_margin, mut seen_hits, steps) = (0, 0, 100);
    for k in 0..steps {
        let t = k as f64 * s.dt;
        ideal.sense(t, &mut a);
        rapier.sense(t, &mut b);
        assert_eq!(
            a, b,
            "step {k}: the rapier backend's sets differ from the ideal backend's"
        );
        seen_hits += a.obstacles.hits.len();
        if rapier.queries().pairs > pair_queries {
            pair_queries = rapier.queries().pairs;
            anchor = rapier.positions().to_vec();
        } else {
            // Wide pairs kept although two robots' displacements differ by more than their margin.
            // (No two displacements differ by more than this: the backend's shortcut.)
            let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
            let mut far: f64 = 0.0;
            for (p, q) in rapier.positions().iter().zip(&anchor) {
                lo = lo.inf(&(p - q));
                hi = hi.sup(&(p - q));
                far = far.max((p - q).norm());
            }
            if (hi - lo).norm().min(2.0 * far) > margin {
                kept_beyond_margin += 1;
            }
        }
        controller_forces(&s, ideal.as_ref(), &a, t, &mut rule, &mut members, &mut forces);
        ideal.step(&forces, t).unwrap();
        rapier.step(&forces, t).unwrap();
        assert_eq!(ideal.positions(), rapier.positions(), "step {k}");
    }
    let q = rapier.queries();
    let top = rapier.positions().iter().map(|p| p.y).fold(f64::MIN, f64::max);
    assert!(seen_hits > 0, "the swarm passes the obstacles (top {top})");
    assert!(kept_beyond_margin > 0, "the local test kept the pairs at least once");
    assert!(q.hits > 2, "the obstacle pairs were queried again: {q:?}");
    assert!(
        q.pairs < steps / 10 && q.near > q.pairs,
        "the wide robot pairs were queried {} times and the near ones refiltered {} times in {steps} steps",
        q.pairs,
        q.near
    );
}

/// The sets a brute-force search finds at `pos`: every pair and every obstacle.
fn brute_force_sets(s: &swarmfind::scenario::Scenario, pos: &[Vector2<f64>]) -> swarmfind::control::Sensing {
    use swarmfind::backend::sensing::{neighbour_distance_sq, obstacle_hit};
    let mut out = swarmfind::control::Sensing::default();
    out.neighbours.clear();
    out.obstacles.clear();
    for (i, &p) in pos.iter().enumerate() {
        for (j, &q) in pos.iter().enumerate() {
            if let Some(d2) = neighbour_distance_sq(p, q, s.params.link.range).filter(|_| i != j) {
                out.neighbours.indices.push(j as u32);
                out.closest_pair_sq = out.closest_pair_sq.min(d2);
            }
        }
        out.neighbours.end_row();
        for (k, o) in s.obstacles.iter().enumerate() {
            out.obstacles
                .hits
                .extend(obstacle_hit(o, k, p, s.params.obstacle.range));
        }
        out.obstacles.end_row();
    }
    out
}

/// Robots pushed about by random forces (and colliding), strong and weak by
/// turns, so that their displacements differ everywhere: the rapier backend
/// rebuilds its lists often and keeps them at times, and its sets are a
/// brute-force search's at every step.
#[test]
fn rapier_candidate_lists_hold_under_random_forces() {
    use swarmfind::backend::Backend;
    use swarmfind::control::Sensing;
    let mut text = String::from("duration = 10.0\ndt = 0.1\n[target]\nkind = \"linear\"\np0 = [0.0, 0.0]\n");
    for k in 0..400 {
        let (x, y) = ((k % 20) as f64 * 12.0, (k / 20) as f64 * 12.0);
        text.push_str(&format!("[[robots]]\nposition = [{x}, {y}]\n"));
    }
    for (x, y) in [(66.0, 66.0), (174.0, 90.0), (114.0, 170.0)] {
        text.push_str(&format!(
            "[[obstacles]]\nshape = \"box\"\ncenter = [{x}, {y}]\nhalf_extents = [3.0, 1.0]\nangle = 0.4\n"
        ));
    }
    let s = scenario_text(&text);
    let mut rapier = Rapier::new(&s);
    let mut sensed = Sensing::default();
    let mut seed: u64 = 7;
    let mut uniform = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let steps = 150;
    for k in 0..steps {
        let t = k as f64 * s.dt;
        rapier.sense(t, &mut sensed);
        assert_eq!(
            sensed,
            brute_force_sets(&s, rapier.positions()),
            "step {k}: the rapier backend's sets differ from a brute-force search's"
        );
        // Stretches of strong and of weak pushes, damped: lists are rebuilt, then kept.
        let strength = if (k / 25) % 2 == 0 { 40.0 } else { 1.0 };
        let forces: Vec<_> = rapier
            .velocities()
            .iter()
            .map(|v| Vector2::new(uniform(), uniform()) * strength - v * 2.0)
            .collect();
        rapier.step(&forces, t).unwrap();
    }
    let q = rapier.queries();
    assert!(
        q.pairs > 3 && q.near > q.pairs && q.hits > 3 && q.pairs < steps as u64 / 2,
        "every list was rebuilt, and kept at times: {q:?}"
    );
}

/// The turbulent regime: a 20 x 20 lattice at 7 m spacing under Table I (r0 =
/// 20 m) at dt 0.1 s, with obstacles beside it. The links' repulsion flings the
/// robots apart in the first steps, faster than any list's margin, some of them
/// hundreds of metres in a step; they collide, and the target pulls them back.
/// The rapier backend queries its robot pairs without margins while its lists
/// cannot last a step, queries the robots that moved far on their own, and its
/// sets are a brute-force search's at every step.
#[test]
fn rapier_sets_hold_in_the_turbulent_regime() {
    use swarmfind::backend::Backend;
    use swarmfind::control::membership::PaperRule;
    let mut text = String::from(
        "duration = 30.0\ndt = 0.1\n[target]\nkind = \"linear\"\np0 = [66.5, 300.0]\nvelocity = [0.0, -0.5]\n",
    );
    for k in 0..400 {
        let (x, y) = ((k % 20) as f64 * 7.0, (k / 20) as f64 * 7.0);
        text.push_str(&format!("[[robots]]\nposition = [{x}, {y}]\n"));
    }
    for (x, y) in [(-20.0, 66.0), (160.0, 40.0), (66.0, 170.0)] {
        text.push_str(&format!(
            "[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, {y}]\nradius = 3.0\n"
        ));
    }
    let s = scenario_text(&text);
    let mut rapier = Rapier::new(&s);
    let mut sensed = swarmfind::control::Sensing::default();
    let mut rule = PaperRule::default();
    let mut members = vec![false; s.robots.len()];
    let mut forces = vec![Vector2::zeros(); s.robots.len()];
    let (steps, mut seen_hits, mut fastest) = (150, 0, 0.0f64);
    for k in 0..steps {
        let t = k as f64 * s.dt;
        rapier.sense(t, &mut sensed);
        assert_eq!(
            sensed,
            brute_force_sets(&s, rapier.positions()),
            "step {k}: the rapier backend's sets differ from a brute-force search's"
        );
        seen_hits += sensed.obstacles.hits.len();
        fastest = rapier.velocities().iter().fold(fastest, |m, v| m.max(v.norm()));
        controller_forces(&s, &rapier, &sensed, t, &mut rule, &mut members, &mut forces);
        rapier.step(&forces, t).unwrap();
    }
    let q = rapier.queries();
    assert!(
        fastest * s.dt > 100.0,
        "some robot moved {} m in a step",
        fastest * s.dt
    );
    assert!(seen_hits > 0, "robots saw the obstacles");
    assert!(!rapier.contacts().is_empty(), "robots collided");
    assert!(
        q.exact > 10 && q.exact < q.pairs && q.alone > 0,
        "the pairs were queried without margins and with margins, and robots alone: {q:?}"
    );
}
