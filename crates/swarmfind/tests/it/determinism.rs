//! Determinism: the same scenario run twice gives byte-identical outputs on each
//! backend (runs are single-threaded; see docs/RELIABILITY.md, "Determinism").

use crate::common::{run_into, scenario, temp_dir};
use swarmfind::backend::BackendKind;

fn outputs(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    ["trajectory.csv", "metrics.csv", "contacts.csv", "scenario.json"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read(dir.join(f)).unwrap()))
        .collect()
}

both_backends!(reruns_are_byte_identical, |kind: BackendKind| {
    // a paper run (seven robots, obstacles) and a run full of contacts (rapier's solver at work)
    for (stem, seconds) in [("paper_fig10", 300.0), ("collide", 60.0)] {
        let s = scenario(stem).with_duration(seconds);
        let (a, b) = (
            temp_dir(&format!("det-{stem}-{kind}-a")),
            temp_dir(&format!("det-{stem}-{kind}-b")),
        );
        let oa = run_into(&s, kind, &a);
        let ob = run_into(&s, kind, &b);
        assert!(oa.failure.is_none() && ob.failure.is_none());
        let (fa, fb) = (outputs(&a), outputs(&b));
        for ((name, x), (_, y)) in fa.iter().zip(&fb) {
            assert!(!x.is_empty(), "{stem} {kind}: {name} has content");
            assert!(x == y, "{stem} on {kind}: {name} differs between two runs");
        }
        if stem == "collide" {
            assert!(oa.summary.contacts > 0, "the second scenario does exercise contacts");
        }
        // the summaries agree on everything but the wall time
        let (mut sa, mut sb) = (oa.summary.clone(), ob.summary.clone());
        sa.wall_seconds = 0.0;
        sb.wall_seconds = 0.0;
        assert_eq!(sa, sb);
    }
});

#[test]
fn a_generated_swarm_is_identical_for_the_same_seed_and_not_for_another() {
    let text = |seed: u64| {
        format!(
            "duration = 20.0\nseed = {seed}\n[[robot_groups]]\nkind = \"random_disc\"\ncenter = [0.0, 0.0]\nradius = 60.0\ncount = 20\n[target]\nkind = \"linear\"\np0 = [100.0, 100.0]\n"
        )
    };
    let run = |seed: u64, tag: &str| {
        let s = crate::common::scenario_text(&text(seed));
        let dir = temp_dir(&format!("det-gen-{tag}"));
        run_into(&s, BackendKind::Rapier, &dir);
        std::fs::read(dir.join("trajectory.csv")).unwrap()
    };
    let (a, b, c) = (run(7, "a"), run(7, "b"), run(8, "c"));
    assert!(a == b, "same seed, same bytes");
    assert!(a != c, "another seed, another swarm");
}
