//! Threads within one run: the outputs are the same to the byte for 1, 2 and 3
//! threads, on both backends.

use crate::common::{scenario_text, temp_dir};
use swarmfind::backend::BackendKind;
use swarmfind::sim::Run;

/// A `side` x `side` lattice at 7 m spacing under Table I at dt 0.1 s for
/// `duration` s: the links fling the robots apart and they collide, beside
/// circles at `obstacles`.
fn turbulent_lattice(side: usize, duration: f64, obstacles: &[(f64, f64)]) -> swarmfind::scenario::Scenario {
    let mut text = format!(
        "duration = {duration:?}\ndt = 0.1\nrecord_every = 0.5\n[target]\nkind = \"linear\"\np0 = [160.0, 600.0]\nvelocity = [0.0, -0.5]\n",
    );
    text.push_str(&format!(
        "[[robot_groups]]\nkind = \"grid\"\norigin = [0.0, 0.0]\nspacing = 7.0\nrows = {side}\ncols = {side}\n"
    ));
    for (x, y) in obstacles {
        text.push_str(&format!(
            "[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, {y}]\nradius = 3.0\n"
        ));
    }
    scenario_text(&text)
}

/// Every output file of a run, the summary without its wall-clock field.
fn outputs(dir: &std::path::Path) -> Vec<(String, String)> {
    let mut files = Vec::new();
    for name in ["trajectory.csv", "metrics.csv", "contacts.csv", "summary.json"] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let text = if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
            v.as_object_mut().unwrap().remove("wall_seconds");
            v.to_string()
        } else {
            text
        };
        files.push((name.to_string(), text));
    }
    files
}

/// A 48 x 48 lattice (2,304 robots, more than one chunk of the controller's
/// threads) for 8 s.
fn turbulent() -> swarmfind::scenario::Scenario {
    turbulent_lattice(48, 8.0, &[(-20.0, 160.0), (350.0, 100.0), (160.0, 350.0)])
}

#[test]
fn outputs_are_byte_identical_on_1_2_and_3_threads() {
    same_outputs_on_1_2_and_3_threads(&turbulent(), "small");
}

/// A 72 x 72 lattice (5,184 robots: enough for the threaded cell grid, the
/// threaded membership components and checks) for 3 s, in which the lattice
/// breaks up (membership changes) and robots collide.
#[test]
fn outputs_of_a_large_swarm_are_byte_identical_on_1_2_and_3_threads() {
    let s = turbulent_lattice(72, 3.0, &[(-20.0, 250.0), (530.0, 150.0), (250.0, 530.0)]);
    same_outputs_on_1_2_and_3_threads(&s, "large");
}

fn same_outputs_on_1_2_and_3_threads(s: &swarmfind::scenario::Scenario, tag: &str) {
    let s = s.clone();
    for kind in [BackendKind::Ideal, BackendKind::Rapier] {
        let mut first: Option<Vec<(String, String)>> = None;
        for threads in [1, 2, 3] {
            let dir = temp_dir(&format!("threads-{tag}-{kind}-{threads}"));
            let o = Run::builder(&s)
                .backend_kind(kind)
                .out_dir(&dir)
                .threads(threads)
                .run()
                .unwrap();
            assert!(o.failure.is_none(), "{kind}: {:?}", o.failure);
            assert!(o.summary.contacts > 0, "{kind}: the robots collide");
            let files = outputs(&dir);
            match &first {
                None => first = Some(files),
                Some(one) => {
                    for ((name, a), (_, b)) in one.iter().zip(&files) {
                        assert!(a == b, "{kind}: {name} differs between 1 and {threads} threads");
                    }
                }
            }
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}

/// Step by step, the sensed sets (neighbours, obstacles, closest pair) and the
/// membership flags of both backends are the same on 1 and 2 threads, on the
/// large swarm of the test above.
#[test]
fn sensed_sets_are_the_same_on_1_and_2_threads_step_by_step() {
    use swarmfind::backend;
    use swarmfind::sim::Simulation;
    let s = turbulent_lattice(72, 2.0, &[(-20.0, 250.0), (530.0, 150.0), (250.0, 530.0)]);
    let make = |kind, threads| {
        let pool = swarmfind::threads::run_pool(threads).unwrap();
        let b = backend::create_with_pool(kind, &s, s.sensing_ranges(), pool.clone()).unwrap();
        let mut sim = Simulation::new(&s, b);
        sim.set_threads(pool);
        sim
    };
    for kind in [BackendKind::Ideal, BackendKind::Rapier] {
        let (mut one, mut two) = (make(kind, 1), make(kind, 2));
        let (mut members, mut free) = (0, 0);
        for step in 0..s.steps() {
            one.observe();
            two.observe();
            assert!(
                one.sensing() == two.sensing(),
                "{kind}: step {step}: the sensed sets differ"
            );
            assert_eq!(one.members(), two.members(), "{kind}: step {step}");
            members += one.members().iter().filter(|&&m| m).count();
            free += one.members().iter().filter(|&&m| !m).count();
            one.advance().unwrap();
            two.advance().unwrap();
        }
        assert!(members > 0 && free > 0, "{kind}: membership changes");
        assert!(!one.backend().contacts().is_empty(), "{kind}: robots collide");
    }
}

/// The rapier backend's BVH queries on 2 threads find the sets of 1 thread,
/// step by step, through the turbulent regime: queries without margins, and
/// robots flung far enough to be queried from their group's box (outliers).
#[test]
fn rapier_bvh_queries_on_threads_find_the_serial_sets_through_turbulence() {
    use nalgebra::Vector2;
    use swarmfind::backend::Backend;
    use swarmfind::backend::rapier::Rapier;
    use swarmfind::control::{self, Sensing, Snapshot};
    let s = turbulent_lattice(72, 6.0, &[(-20.0, 250.0), (530.0, 150.0), (250.0, 530.0)]);
    let (mut one, mut two) = (Rapier::new(&s), Rapier::new(&s));
    two.set_threads(swarmfind::threads::run_pool(2).unwrap());
    let n = s.robots.len();
    let mut rule = s.membership_rule();
    let (mut a, mut b) = (Sensing::default(), Sensing::default());
    let (mut members, mut forces) = (vec![false; n], vec![Vector2::zeros(); n]);
    for step in 0..s.steps() {
        let t = swarmfind::sim::time_at(step, s.dt);
        one.sense(t, &mut a);
        two.sense(t, &mut b);
        assert!(a == b, "step {step}: the sensed sets differ");
        assert_eq!(one.positions(), two.positions(), "step {step}");
        rule.classify(&a.neighbours, &mut members);
        let snap = Snapshot {
            t,
            positions: one.positions(),
            velocities: one.velocities(),
            target: s.target.state(t),
            sensing: &a,
            members: &members,
        };
        control::dang_horn::forces(&s.params, &snap, &mut forces);
        one.step(&forces, t).unwrap();
        two.step(&forces, t).unwrap();
    }
    let q = two.queries();
    assert_eq!(q, one.queries(), "the same queries");
    assert!(q.exact > 0, "queries without margins: {q:?}");
    assert!(q.alone > 0, "robots queried from their group's box: {q:?}");
}

/// `compare` on 2 and 3 threads runs its two backends at once, the rapier run
/// handing its states to the ideal run's comparison in batches: the report and
/// both runs' outputs are those of lockstep on 1 thread, to the byte. Under
/// `require_no_contact` the runs stop at their first contacts, so fewer steps
/// are compared.
#[test]
fn compare_is_byte_identical_on_1_2_and_3_threads() {
    let s = turbulent_lattice(24, 8.0, &[(-20.0, 80.0), (170.0, 50.0)]);
    for forbid in [false, true] {
        let mut seen: Option<(String, Vec<(String, String)>)> = None;
        for threads in [1, 2, 3] {
            let dir = temp_dir(&format!("compare-threads-{threads}-{forbid}"));
            let (report, _, _) = swarmfind::compare::compare_threaded(&s, &dir, forbid, None, threads).unwrap();
            if forbid {
                assert!(
                    report.rapier.status.contains("requires none"),
                    "{}",
                    report.rapier.status
                );
                assert!(report.steps_compared < s.steps(), "{}", report.steps_compared);
            } else {
                assert_eq!(report.steps_compared, s.steps());
                assert!(report.max_deviation > 1.0, "the backends part ways in turbulence");
            }
            let mut json: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
            for side in ["rapier", "ideal"] {
                json[side].as_object_mut().unwrap().remove("wall_seconds");
            }
            let mut files = outputs(&dir.join("rapier"));
            files.extend(outputs(&dir.join("ideal")));
            let got = (json.to_string(), files);
            match &seen {
                None => seen = Some(got),
                Some(first) => assert!(*first == got, "threads {threads}, require_no_contact {forbid}"),
            }
        }
    }
}

/// A run-time input error (a robot added on top of one already in the world)
/// ends `compare` with that error on any number of threads, without waiting
/// for the other run to end.
#[test]
fn compare_ends_with_a_run_time_input_error_on_1_and_2_threads() {
    let s = scenario_text(
        "duration = 100.0\ndt = 0.01\n[[robots]]\nposition = [0.0, 0.0]\n[[robots]]\nposition = [10.0, 0.0]\n\
         [target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n\
         [[events]]\nt = 0.01\nkind = \"add\"\nposition = [10.0, 0.5]\n",
    );
    for threads in [1, 2] {
        let dir = temp_dir(&format!("compare-bad-event-{threads}"));
        let e = swarmfind::compare::compare_threaded(&s, &dir, false, None, threads).unwrap_err();
        assert!(matches!(e, swarmfind::Error::Input(_)), "threads {threads}: {e}");
        assert!(e.to_string().contains("overlap"), "threads {threads}: {e}");
        assert!(!dir.join("compare.json").exists());
    }
}
