//! The contact check: the paper's runs never touch, and a run built to collide
//! records contacts of both kinds (and fails when contacts are forbidden).

use crate::bin;
use crate::common::{run_into, scenario, temp_dir};
use swarmfind::backend::BackendKind;

both_backends!(paper_runs_never_touch, |kind: BackendKind| {
    for stem in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        let s = scenario(stem);
        let radius = s.robots[0].radius;
        let dir = temp_dir(&format!("nocontact-{stem}-{kind}"));
        let o = swarmfind::sim::Run::builder(&s)
            .backend_kind(kind)
            .out_dir(&dir)
            .require_no_contact(true)
            .run()
            .unwrap();
        assert!(o.failure.is_none(), "{stem} on {kind}: {:?}", o.failure);
        assert_eq!(o.summary.contacts, 0, "{stem} on {kind}");
        let rr = o.summary.min_robot_distance.unwrap();
        let ro = o.summary.min_obstacle_distance.unwrap();
        assert!(rr > 2.0 * radius, "{stem} on {kind}: robot centres {rr} m apart");
        assert!(
            ro > radius,
            "{stem} on {kind}: a centre {ro} m from an obstacle surface"
        );
        let csv = std::fs::read_to_string(dir.join("contacts.csv")).unwrap();
        assert_eq!(csv, "t_start,t_end,a,b,max_depth\n");
    }
});

both_backends!(a_run_built_to_collide_records_both_kinds, |kind: BackendKind| {
    let dir = temp_dir(&format!("collide-{kind}"));
    let o = run_into(&scenario("collide"), kind, &dir);
    assert!(o.failure.is_none(), "{:?}", o.failure);
    let csv = std::fs::read_to_string(dir.join("contacts.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert!(o.summary.contacts > 0 && rows.len() == o.summary.contacts, "{csv}");
    let robot_robot = rows.iter().find(|r| r[2] == "robot:0" && r[3] == "robot:1");
    let robot_obstacle = rows.iter().find(|r| r[2] == "robot:2" && r[3] == "obstacle:0");
    assert!(robot_robot.is_some(), "R1 and R2 meet on the target: {csv}");
    assert!(robot_obstacle.is_some(), "R3 runs into the box: {csv}");
    for r in &rows {
        let (start, depth): (f64, f64) = (r[0].parse().unwrap(), r[4].parse().unwrap());
        assert!(start > 0.0 && depth >= 0.0, "{r:?}");
        if !r[1].is_empty() {
            assert!(r[1].parse::<f64>().unwrap() >= start);
        }
    }
    if kind == BackendKind::Rapier {
        // real collisions: the solver keeps the bodies from passing through each other
        assert!(
            o.summary.min_robot_distance.unwrap() > 1.5,
            "{:?}",
            o.summary.min_robot_distance
        );
        assert!(
            o.summary.min_obstacle_distance.unwrap() > 0.5,
            "{:?}",
            o.summary.min_obstacle_distance
        );
    } else {
        // point masses pass through: R1 and R2 end up on top of each other
        assert!(o.summary.min_robot_distance.unwrap() < 0.5);
    }
});

both_backends!(require_no_contact_exits_1_naming_the_pair, |kind: BackendKind| {
    let dir = temp_dir(&format!("collide-cli-{kind}"));
    let out = bin()
        .args([
            "run",
            "scenarios/collide.toml",
            "--require-no-contact",
            "--quiet",
            "--backend",
            kind.name(),
            "--out",
        ])
        .arg(&dir)
        .current_dir(crate::common::root())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("contact between") && stderr.contains("robot:"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let status = summary["status"].as_str().unwrap();
    assert!(status.contains("contact between"), "{status}");
    // outputs up to the contact are kept
    let rows = crate::common::trajectory(&dir);
    assert!(!rows.is_empty());
    let t_fail = summary["simulated_seconds"].as_f64().unwrap();
    assert!(t_fail > 0.0 && t_fail < 60.0 && rows.last().unwrap().t <= t_fail);
});
