//! `swarmfind::testing::no_contact`: passes where nothing touches, and fails with
//! the counterexample as a scenario file that reproduces the contact.

use swarmfind::Error;
use swarmfind::backend::BackendKind;
use swarmfind::scenario::Scenario;
use swarmfind::testing::{Vary, no_contact};

use crate::common::root;

fn ring() -> Scenario {
    Scenario::from_file(&root().join("scenarios/falsify_ring_base.toml")).unwrap()
}

/// Each robot's velocity in the box of `scenarios/falsify_ring.toml`, scaled by `scale`.
fn toward_centre(scale: f64) -> Vary {
    let mut vary = Vary::new();
    for (k, r) in ring().robots.iter().enumerate() {
        let far = -r.position.normalize() * 18.6 * scale;
        let lo = [far.x.min(0.0), far.y.min(0.0)];
        let hi = [far.x.max(0.0), far.y.max(0.0)];
        vary = vary.vector(&format!("robots[{k}].velocity"), &lo, &hi);
    }
    vary
}

#[test]
fn a_gentle_box_passes() {
    let report = no_contact(&ring())
        .backend(BackendKind::Ideal)
        .seeds(0..4)
        .falsify(toward_centre(0.25), 22)
        .run()
        .unwrap();
    assert!(
        report.seeds_min > 0.0 && report.seeds_min.is_finite(),
        "{}",
        report.seeds_min
    );
    let f = report.falsified.unwrap();
    assert!(!f.contact() && f.worst.objective > 0.0);
    assert_eq!(f.history.len(), 22, "two generations of 11 for 12 dimensions");
}

#[test]
fn the_ring_fails_with_a_counterexample_that_touches() {
    let check = no_contact(&ring())
        .backend(BackendKind::Ideal)
        .falsify(toward_centre(1.0), 300);
    let err = check.run().unwrap_err();
    let Error::ContactFound { value, scenario, .. } = &err else {
        panic!("expected a contact, got {err}");
    };
    assert!(*value < 0.0);
    let message = err.to_string();
    assert!(
        message.contains("[[robots]]") && message.contains(scenario.as_str()),
        "{message}"
    );
    assert_eq!(err.exit_code(), 1);
    // The counterexample, run as it stands, touches with the reported clearance.
    let s = Scenario::from_toml(scenario, "counterexample").unwrap();
    let o = crate::common::run(&s, BackendKind::Ideal);
    let d = o.summary.min_robot_distance.unwrap();
    assert_eq!((d - 2.0).to_bits(), value.to_bits());
    // `check` panics with the same message.
    let panic = std::panic::catch_unwind(|| check.check()).unwrap_err();
    let text = panic.downcast_ref::<String>().unwrap();
    assert_eq!(text, &message);
}

#[test]
fn a_scenario_without_a_file_is_refused() {
    let s = Scenario::from_toml(
        &std::fs::read_to_string(root().join("scenarios/falsify_ring_base.toml")).unwrap(),
        "t",
    )
    .unwrap();
    let e = no_contact(&s).seeds(0..2).run().unwrap_err();
    assert!(matches!(e, Error::NoScenarioFile { .. }), "{e}");
    assert!(e.to_string().contains("Scenario::from_file"), "{e}");
    assert_eq!(e.exit_code(), 2);
}
