//! Both backends integrate the same scheme: contact-free runs agree bit for bit,
//! a free body follows the substepped symplectic Euler formula, masses are exact.

mod common;

use common::{scenario, scenario_text};
use nalgebra::Vector2;
use swarmfind::BackendKind;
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
/// bit over the whole run (measured maximum deviation: 0 m, see README), so the
/// bound is 0.
#[test]
fn paper_scenarios_agree_exactly_on_both_backends() {
    for stem in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        let s = scenario(stem).with_duration(600.0);
        let dir = common::temp_dir(&format!("parity-{stem}"));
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
