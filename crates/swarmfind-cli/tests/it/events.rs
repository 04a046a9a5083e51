//! `remove` and `add` events (DESIGN.md section 8) on both backends: a removed
//! robot leaves the world (no body, not sensed, no rows, no part in the
//! metrics); an added robot appears with the next index and the paper's VAP
//! pulls it into the swarm (swarm-finding on demand); membership sees the
//! robots present; bad events are located scenario errors, also the overlap of
//! an added robot that only the run can find.

use nalgebra::Vector2;
use swarmfind::backend::BackendKind;
use swarmfind::record::{Observer, View};
use swarmfind::scenario::Scenario;
use swarmfind::sim::{Outcome, Run};

/// Four robots that link up while a far target pulls them along; robot 3 is
/// removed at t = 10 s, robot 4 is added at t = 5 s 120 m from the swarm, at rest.
const SWARM: &str = r#"
name = "events test"
duration = 60.0
dt = 0.05
record_every = 0.5
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [18.0, 0.0]
[[robots]]
position = [0.0, 18.0]
[[robots]]
position = [20.0, 22.0]
[target]
kind = "linear"
p0 = [300.0, 300.0]
velocity = [0.3, -0.2]
[[events]]
t = 10.0
kind = "remove"
robot = 3
[[events]]
t = 5.0
kind = "add"
position = [-100.0, -60.0]
"#;

fn swarm() -> Scenario {
    Scenario::from_toml(SWARM, "events.toml").unwrap()
}

/// An observer that calls its closure on every state the run takes in.
struct Each<F: FnMut(&View)>(F);

impl<F: FnMut(&View)> Observer for Each<F> {
    fn step(&mut self, view: &View) -> swarmfind::Result<()> {
        (self.0)(view);
        Ok(())
    }
}

/// Runs `s` to its end on `kind`, calling `each` on every state it takes in.
fn run_with(s: &Scenario, kind: BackendKind, each: impl FnMut(&View)) -> Outcome {
    let mut each = Each(each);
    let out = Run::builder(s)
        .backend_kind(kind)
        .observer(Box::new(&mut each))
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    out
}

both_backends!(a_removed_robot_leaves_and_an_added_one_appears, |kind| {
    let s = swarm();
    assert_eq!(s.total_robots(), 5);
    let (mut before, mut after, mut added_seen) = (0, 0, 0);
    let out = run_with(&s, kind, |v| {
        let t = v.t;
        let present = v.present.expect("a scenario with remove/add events has a mask");
        let nb = &v.sensing.neighbours;
        assert_eq!(present[3], t < 10.0 - 1e-9, "robot 3 at t = {t}");
        assert_eq!(present[4], t >= 5.0 - 1e-9, "robot 4 at t = {t}");
        for (i, _) in present.iter().enumerate().filter(|(_, here)| !**here) {
            // No neighbours, in no one's set, no obstacle hits, never a member.
            assert!(nb.of(i).is_empty(), "robot {i} at t = {t}");
            assert!((0..5).all(|j| !nb.of(j).contains(&(i as u32))), "robot {i} at t = {t}");
            assert!(!v.members[i]);
            assert!(v.sensing.obstacles.of(i).is_empty());
        }
        if t < 10.0 - 1e-9 {
            before += 1;
        } else {
            after += 1;
        }
        if present[4] {
            added_seen += 1;
        }
    });
    assert!(before > 100 && after > 100 && added_seen > 100);
    // The added robot is counted (5 robots in all) and joins: swarm-finding on demand.
    assert_eq!(out.summary.robots, 5);
    let joined = out.summary.first_member_time[4].expect("the added robot becomes a member");
    assert!(joined > 5.0, "{joined}");
    assert_eq!(out.summary.contacts, 0);
});

both_backends!(no_rows_after_removal_and_none_before_the_add, |kind| {
    let dir = tempfile::tempdir().unwrap();
    Run::builder(&swarm())
        .backend_kind(kind)
        .out_dir(dir.path())
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    let rows = crate::common::trajectory(dir.path());
    let of = |i: usize| rows.iter().filter(move |r| r.robot == i);
    assert!(of(3).all(|r| r.t < 10.0));
    assert_eq!(of(3).map(|r| r.t).fold(0.0, f64::max), 9.5);
    assert!(of(4).all(|r| r.t >= 5.0));
    // It appears where and when the event says.
    let first = of(4).next().unwrap();
    assert_eq!((first.t, first.x, first.y), (5.0, -100.0, -60.0));
    // 121 instants; robot 3 has 20 rows (t = 0 to 9.5), robot 4 has 111 (t = 5 to 60).
    assert_eq!(rows.len(), 3 * 121 + 20 + 111);
    assert_eq!(
        std::fs::read_to_string(dir.path().join("events.csv")).unwrap(),
        "t,kind,robot\n5,add,4\n10,remove,3\n"
    );
});

#[test]
fn both_backends_agree_contact_free_with_remove_and_add() {
    let s = swarm();
    let end = |kind| {
        let mut run = Run::builder(&s).backend_kind(kind).start().unwrap();
        while run.tick().unwrap() {}
        let pos = run.sim().backend().positions().to_vec();
        let present = run.sim().present().unwrap().to_vec();
        let out = run.finish().unwrap();
        (pos, present, out)
    };
    let (a, pa, oa) = end(BackendKind::Ideal);
    let (b, pb, ob) = end(BackendKind::Rapier);
    assert_eq!(pa, pb);
    assert_eq!((oa.summary.contacts, ob.summary.contacts), (0, 0));
    for (i, (p, q)) in a.iter().zip(&b).enumerate() {
        assert!((p - q).norm() < 1e-9, "robot {i}: {p} vs {q}");
    }
    assert_eq!(oa.summary.first_member_time, ob.summary.first_member_time);
}

#[test]
fn reruns_are_byte_identical() {
    let files = |kind| {
        let dir = tempfile::tempdir().unwrap();
        Run::builder(&swarm())
            .backend_kind(kind)
            .out_dir(dir.path())
            .start()
            .unwrap()
            .run_to_end()
            .unwrap();
        ["trajectory.csv", "metrics.csv", "events.csv", "contacts.csv"]
            .map(|f| std::fs::read(dir.path().join(f)).unwrap())
    };
    for kind in [BackendKind::Ideal, BackendKind::Rapier] {
        assert_eq!(files(kind), files(kind), "{kind}");
    }
}

#[test]
fn plot_and_replay_refuse_a_run_with_remove_and_add_events_by_name() {
    let dir = tempfile::tempdir().unwrap();
    Run::builder(&swarm())
        .backend_kind(BackendKind::Ideal)
        .out_dir(dir.path())
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    for cmd in ["plot", "replay"] {
        let out = crate::bin().arg(cmd).arg(dir.path()).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {stderr}");
        assert!(
            stderr.contains("scenario.json") && stderr.contains("`remove`/`add` events"),
            "{cmd}: {stderr}"
        );
    }
    assert!(!dir.path().join("figures").exists() && !dir.path().join("replay.html").exists());
}

/// Six robots: a triangle of three (two neighbours each) and three far apart.
/// With N = 6 the majority rule needs a component of more than 3: nobody is a
/// member. Removing two of the lone robots at t = 1 s leaves N = 4, where two
/// neighbours are enough: the triangle's robots become members.
const SIX: &str = r#"
duration = 3.0
dt = 0.05
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [20.0, 0.0]
[[robots]]
position = [10.0, 17.0]
[[robots]]
position = [500.0, 0.0]
[[robots]]
position = [0.0, 500.0]
[[robots]]
position = [-500.0, 0.0]
[target]
kind = "linear"
p0 = [10.0, 8.0]
[[events]]
t = 1.0
kind = "remove"
robot = 4
[[events]]
t = 1.0
kind = "remove"
robot = 5
"#;

both_backends!(membership_sees_the_robots_present, |kind| {
    let s = Scenario::from_toml(SIX, "six.toml").unwrap();
    let mut flips = 0;
    run_with(&s, kind, |v| {
        let (t, m) = (v.t, v.members);
        let triangle = t >= 1.0 - 1e-9;
        assert_eq!(&m[..3], &[triangle; 3], "t = {t}");
        assert!(!m[3] && !m[4] && !m[5]);
        flips += usize::from(triangle);
    });
    assert!(flips > 30);
});

/// No forces at all. Robot 0 coasts at 5 m/s along the x axis; robot 1, at
/// (15, 0), is removed at t = 2 s, before robot 0 would hit it (t = 2.6 s);
/// robot 2 waits at (20, 0), in robot 0's path at t = 3.6 to 4.4 s, and is added
/// only at t = 5 s, when robot 0 is 5 m past.
const PATH: &str = r#"
duration = 6.0
dt = 0.01
[[robots]]
position = [0.0, 0.0]
velocity = [5.0, 0.0]
[[robots]]
position = [15.0, 0.0]
[target]
kind = "linear"
p0 = [0.0, 0.0]
[params.link]
k1 = 0.0
k3 = 0.0
damping = 0.0
[params.vap]
gain = 0.0
damping = 0.0
[params.target]
gain = 0.0
damping = 0.0
[[events]]
t = 2.0
kind = "remove"
robot = 1
[[events]]
t = 5.0
kind = "add"
position = [20.0, 0.0]
"#;

both_backends!(absent_robots_have_no_body, |kind| {
    let s = Scenario::from_toml(PATH, "path.toml").unwrap();
    let mut seen = 0;
    let out = run_with(&s, kind, |v| {
        assert_eq!(v.velocities[0], Vector2::new(5.0, 0.0), "nothing stops robot 0");
        // Robot 2 is sensed from the state it appears in on.
        let nb = &v.sensing.neighbours;
        if v.step >= 500 {
            assert_eq!((nb.of(0), nb.of(2)), (&[2][..], &[0][..]), "t = {}", v.t);
            seen += 1;
        } else {
            assert!(nb.of(0).iter().all(|&j| j == 1) && nb.of(2).is_empty(), "t = {}", v.t);
        }
    });
    assert_eq!(seen, 101);
    assert_eq!(out.summary.contacts, 0);
    assert_eq!(out.summary.robots, 3);
    // Closest: 5 m, to robot 1 as it leaves (t = 2 s) and to robot 2 as it comes (t = 5 s);
    // the 0 m of t = 4 s, while robot 2 was absent, does not count.
    let d = out.summary.min_robot_distance.unwrap();
    assert!((d - 5.0).abs() < 1e-9, "{d}");
});

/// `SWARM` with the add placed where robot 0 is at t = 5 s (found by a run of
/// `SWARM` without the add): only the run can see the overlap.
fn overlapping() -> String {
    let probe = SWARM.replace("kind = \"add\"\nposition", "kind = \"fail\"\nrobot = 1\n#position");
    let s = Scenario::from_toml(&probe, "probe.toml").unwrap();
    let mut at = Vector2::zeros();
    run_with(&s, BackendKind::Ideal, |v| {
        if v.step == 100 {
            at = v.positions[0];
        }
    });
    SWARM.replace(
        "position = [-100.0, -60.0]",
        &format!("position = [{:?}, {:?}]", at.x + 0.5, at.y),
    )
}

#[test]
fn an_added_robot_overlapping_another_stops_the_run_with_its_location() {
    let text = overlapping();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("overlap.toml");
    std::fs::write(&file, &text).unwrap();
    // `check` cannot know where robot 0 will be.
    let out = crate::bin().arg("check").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    for kind in ["ideal", "rapier"] {
        let out_dir = dir.path().join(kind);
        let out = crate::bin()
            .args(["run", "--quiet", "--backend", kind, "--out"])
            .arg(&out_dir)
            .arg(&file)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{kind}: {err}");
        // The add is events[1]; its position is on line 25.
        let at = format!("{}:25:12: field `events[1].position`:", file.display());
        assert!(err.contains(&at), "{kind}: expected `{at}` in\n{err}");
        assert!(
            err.contains("robot 4 added at t = 5 s") && err.contains("would overlap robot 0"),
            "{kind}: {err}"
        );
        // No torn file: only scenario.json (written whole at the start); no trajectory, no temporaries.
        let mut names: Vec<String> = std::fs::read_dir(&out_dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["scenario.json"], "{kind}");
    }
}

#[test]
fn bad_remove_and_add_events_exit_2_located() {
    let robots = "duration = 10.0\ndt = 0.01\n[[robots]]\nposition = [0.0, 0.0]\n[[robots]]\nposition = [20.0, 0.0]\n[target]\nkind = \"linear\"\np0 = [0.0, 100.0]\n";
    let ev = |t: &str, kind: &str, extra: &str| format!("[[events]]\nt = {t}\nkind = \"{kind}\"\n{extra}");
    let cases: [(&str, String, usize, usize, &str, &str); 8] = [
        (
            "off-grid",
            ev("1.005", "remove", "robot = 0\n"),
            11,
            5,
            "events[0].t",
            "whole number of steps",
        ),
        (
            "unknown-robot",
            ev("1.0", "remove", "robot = 7\n"),
            13,
            9,
            "events[0].robot",
            "no robot 7",
        ),
        (
            "failed-twice",
            ev("1.0", "fail", "robot = 1\n") + &ev("2.0", "fail", "robot = 1\n"),
            17,
            9,
            "events[1].robot",
            "a robot fails once",
        ),
        (
            "removed-twice",
            ev("1.0", "remove", "robot = 1\n") + &ev("2.0", "remove", "robot = 1\n"),
            17,
            9,
            "events[1].robot",
            "was removed at events[0]",
        ),
        (
            "removed-before-added",
            ev("3.0", "add", "position = [0.0, 50.0]\n") + &ev("2.0", "remove", "robot = 2\n"),
            17,
            9,
            "events[1].robot",
            "not in the world yet at t = 2 s: it is added at events[0] (t = 3 s)",
        ),
        (
            "event-on-removed",
            ev("1.0", "remove", "robot = 0\n") + &ev("2.0", "fail", "robot = 0\n"),
            17,
            9,
            "events[1].robot",
            "an event on a removed robot",
        ),
        (
            "add-without-position",
            ev("1.0", "add", ""),
            10,
            1,
            "events[0]",
            "needs the new robot's `position`",
        ),
        (
            "add-into-obstacle",
            "[[obstacles]]\nshape = \"circle\"\ncenter = [0.0, 50.0]\nradius = 2.0\n".to_string()
                + &ev("1.0", "add", "position = [0.0, 51.0]\n"),
            17,
            12,
            "events[0].position",
            "would overlap obstacles[0]",
        ),
    ];
    for (name, extra, line, column, field, phrase) in cases {
        crate::rejects(name, &format!("{robots}{extra}"), line, column, field, phrase);
    }
}

#[test]
fn a_backend_given_to_the_run_gets_the_added_robots_too() {
    // The rapier backend with sensor colliders, built by hand: the run appends the
    // robot to be added; the result is the default sensing's.
    use swarmfind::backend::rapier::{Rapier, RapierSensing};
    let s = swarm();
    let given = Box::new(Rapier::with_sensing(&s, RapierSensing::Sensors));
    let end = |run: Run| {
        let mut run = run;
        while run.tick().unwrap() {}
        run.sim().backend().positions().to_vec()
    };
    let a = end(Run::builder(&s).backend(given).start().unwrap());
    let b = end(Run::builder(&s).backend_kind(BackendKind::Rapier).start().unwrap());
    assert_eq!(a.len(), 5);
    assert_eq!(a, b);
}

#[test]
fn a_backend_without_events_support_is_refused_at_the_start() {
    struct Still(Vec<Vector2<f64>>);
    impl swarmfind::backend::Backend for Still {
        fn name(&self) -> &str {
            "still"
        }
        fn positions(&self) -> &[Vector2<f64>] {
            &self.0
        }
        fn velocities(&self) -> &[Vector2<f64>] {
            &self.0
        }
        fn sense(&mut self, _t: f64, _out: &mut swarmfind::control::Sensing) {}
        fn step(&mut self, _f: &[Vector2<f64>], _t: f64) -> swarmfind::Result<()> {
            Ok(())
        }
        fn contacts(&self) -> &[swarmfind::backend::Contact] {
            &[]
        }
    }
    let s = swarm();
    let b = Box::new(Still(s.robots.iter().map(|r| r.position).collect()));
    let e = Run::builder(&s).backend(b).start().err().expect("refused");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("backend `still`: cannot add robots"), "{e}");
}
