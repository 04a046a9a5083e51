//! The examples run and write what they say. They are compiled in as modules,
//! so this test runs the very code `cargo run --example NAME` runs.

#[allow(dead_code)]
#[path = "../../../../examples/custom_controller.rs"]
mod custom_controller;

#[allow(dead_code)]
#[path = "../../../../examples/observer.rs"]
mod observer;

#[test]
fn custom_controller_writes_the_standard_outputs_and_the_wind_moves_the_swarm() {
    let dir = crate::common::temp_dir("example-custom-controller");
    custom_controller::run(&dir).expect("the example runs");
    for f in [
        "scenario.json",
        "trajectory.csv",
        "metrics.csv",
        "contacts.csv",
        "summary.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let windy = swarmfind::record::Summary::read(&dir.join("summary.json")).unwrap();
    assert_eq!(windy.stop_reason, swarmfind::StopReason::Completed);
    assert_eq!(windy.controller, "dang_horn");
    // The same scenario without the wind ends elsewhere: the term acted.
    let scenario = swarmfind::scenario::Scenario::from_file(&crate::common::root().join("scenarios/paper_fig8_9.toml"))
        .unwrap()
        .with_duration(300.0);
    let calm = swarmfind::sim::Run::builder(&scenario)
        .backend_kind(swarmfind::backend::BackendKind::Rapier)
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert_eq!(windy.steps, calm.summary.steps);
    assert_ne!(windy.tracking_error, calm.summary.tracking_error);
}

#[test]
fn observer_example_records_its_own_metric() {
    let dir = crate::common::temp_dir("example-observer");
    observer::run(&dir).expect("the example runs");
    let text = std::fs::read_to_string(dir.join("mean_speed.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,mean_speed,max_neighbours"));
    let rows: Vec<&str> = lines.collect();
    // 600 s recorded every second, t = 0 included.
    assert_eq!(rows.len(), 601);
    let last: Vec<f64> = rows[600].split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(last[0], 600.0);
    assert!(last[1].is_finite() && last[1] >= 0.0);
    assert!(last[2] >= 1.0, "a settled swarm has neighbours: {}", rows[600]);
}
