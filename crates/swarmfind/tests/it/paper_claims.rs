//! The paper's qualitative claims (section V), on both backends.

use crate::common::{run_into, scenario, temp_dir, trajectory};
use swarmfind::backend::BackendKind;

/// Every pair of robots at the last record of a run.
fn final_pairs(rows: &[crate::common::Row]) -> Vec<(usize, usize, f64)> {
    let t_end = rows.last().unwrap().t;
    let last: Vec<_> = rows.iter().filter(|r| r.t == t_end).collect();
    let mut pairs = Vec::new();
    for (a, ra) in last.iter().enumerate() {
        for rb in &last[a + 1..] {
            pairs.push((
                ra.robot,
                rb.robot,
                ((ra.x - rb.x).powi(2) + (ra.y - rb.y).powi(2)).sqrt(),
            ));
        }
    }
    pairs
}

/// No two robot centres ever closer than two radii, at every step.
fn assert_never_touching(o: &swarmfind::sim::Outcome) {
    let d = o.summary.min_robot_distance.expect("a robot distance");
    assert!(d > 2.0, "robots came {d} m close (2 radii = 2 m)");
}

both_backends!(figs_6_7_four_members_hold_r0, |kind: BackendKind| {
    let dir = temp_dir(&format!("fig6_7-{kind}"));
    let o = run_into(&scenario("paper_fig6_7"), kind, &dir);
    assert!(o.failure.is_none(), "{:?}", o.failure);
    assert_never_touching(&o);
    let rows = trajectory(&dir);
    let t_end = rows.last().unwrap().t;
    assert_eq!(t_end, 1500.0);
    assert!(
        rows.iter().filter(|r| r.t == t_end).all(|r| r.member),
        "all four members at the end"
    );
    let neighbours: Vec<_> = final_pairs(&rows).into_iter().filter(|p| p.2 <= 30.0).collect();
    assert!(neighbours.len() >= 3, "a linked formation: {neighbours:?}");
    for (a, b, d) in neighbours {
        assert!(
            (d - 20.0).abs() < 1.0,
            "R{} - R{} at {d} m, not within 1 m of r0 = 20 m",
            a + 1,
            b + 1
        );
    }
});

both_backends!(figs_8_9_r4_finds_the_swarm_last, |kind: BackendKind| {
    let o = crate::common::run(&scenario("paper_fig8_9"), kind);
    assert!(o.failure.is_none(), "{:?}", o.failure);
    assert_never_touching(&o);
    let join = &o.summary.first_member_time;
    let r4 = join[3].expect("R4 becomes a member");
    for (i, t) in join[..3].iter().enumerate() {
        let t = t.unwrap_or_else(|| panic!("R{} never joins", i + 1));
        assert!(t < r4, "R{} joins at {t} s, not before R4 at {r4} s", i + 1);
    }
    assert!(o.summary.all_members_time.is_some());
});

both_backends!(fig_10_seven_members_r6_r7_last, |kind: BackendKind| {
    let dir = temp_dir(&format!("fig10-{kind}"));
    let o = run_into(&scenario("paper_fig10"), kind, &dir);
    assert!(o.failure.is_none(), "{:?}", o.failure);
    assert_never_touching(&o);
    let rows = trajectory(&dir);
    let t_end = rows.last().unwrap().t;
    assert!(
        rows.iter().filter(|r| r.t == t_end).all(|r| r.member),
        "all seven members at the end"
    );
    let join: Vec<f64> = o
        .summary
        .first_member_time
        .iter()
        .map(|t| t.expect("every robot joins"))
        .collect();
    let basic = join[..5].iter().copied().fold(0.0, f64::max);
    assert!(
        join[5] > basic && join[6] > basic,
        "R6 ({}) and R7 ({}) join after R1-R5 ({basic})",
        join[5],
        join[6]
    );
});
