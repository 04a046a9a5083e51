//! The stress scenarios stay physical over their whole duration: on the ideal
//! backend no two robots touch and no robot touches an obstacle (issue 13; their
//! dt of 0.1 s is outside the stable regime only for much longer runs, see their
//! headers and `scenarios/bench_e_turbulent_*.toml`).

use swarmfind::backend::BackendKind;

use swarmfind::sim::Run;

#[test]
fn stress_scenarios_are_contact_free_over_their_duration() {
    for stem in ["stress_1k", "stress_10k", "stress_100k"] {
        let s = crate::common::scenario(stem);
        let o = Run::builder(&s)
            .backend_kind(BackendKind::Ideal)
            .require_no_contact(true)
            .run()
            .unwrap();
        assert!(o.failure.is_none(), "{stem}: {:?}", o.failure);
        assert_eq!(o.summary.contacts, 0, "{stem}");
        assert_eq!(o.summary.steps, s.steps(), "{stem} ran to its end");
        let closest = o.summary.min_robot_distance.unwrap();
        assert!(closest > 2.0 * s.robots[0].radius, "{stem}: closest pair {closest} m");
    }
}
