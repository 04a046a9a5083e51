//! The stability monitor on live runs (issue 14): a lattice that collapses at a
//! coarse dt is flagged well before its first contact; the paper's runs are not.
//! (The 1000-seed no-contact regime stays unflagged too: tests/no_contact_seeds.rs.)

use std::fmt::Write as _;

use swarmfind::sim::stability_monitor::{Approach, Cause};

/// The stress layout of scenarios/stress_*.toml (benches/common): a `side` x `side`
/// grid at spacing r0 = 20 m, 36 obstacles in a ring 35 m outside it, a linear
/// target 500 m above, Table I gains.
fn lattice(side: usize, dt: f64, duration: f64) -> String {
    let w = (side - 1) as f64 * 20.0;
    let mut t = String::new();
    writeln!(
        t,
        "name = \"collapsing lattice\"\nduration = {duration}\ndt = {dt}\nrecord_every = 1.0\n\
         [[robot_groups]]\nkind = \"grid\"\norigin = [0.0, 0.0]\nspacing = 20.0\nrows = {side}\ncols = {side}\n\
         [target]\nkind = \"linear\"\np0 = [{}, {}]\nvelocity = [0.3, -0.2]",
        w / 2.0,
        w + 500.0
    )
    .unwrap();
    for k in 0..36 {
        let f = (k % 9) as f64 / 9.0 + 0.5 / 9.0;
        let (x, y) = match k / 9 {
            0 => (f * w, -35.0),
            1 => (w + 35.0, f * w),
            2 => (w - f * w, w + 35.0),
            _ => (-35.0, w - f * w),
        };
        match k % 3 {
            0 => writeln!(
                t,
                "[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, {y}]\nradius = 3.0"
            ),
            1 => writeln!(
                t,
                "[[obstacles]]\nshape = \"box\"\ncenter = [{x}, {y}]\nhalf_extents = [4.0, 2.0]\nangle = 0.5"
            ),
            _ => writeln!(
                t,
                "[[obstacles]]\nshape = \"polygon\"\npoints = [[{}, {}], [{}, {}], [{x}, {}]]",
                x - 4.0,
                y - 3.0,
                x + 4.0,
                y - 3.0,
                y + 4.0
            ),
        }
        .unwrap();
    }
    t
}

both_backends!(
    the_collapsing_lattice_is_flagged_well_before_its_first_contact,
    |kind| {
        let s = crate::common::scenario_text(&lattice(40, 0.1, 100.0));
        assert_eq!(s.robots.len(), 1600);
        // `check` sees nothing wrong at the start: the grid is at the formation distance.
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        let dir = crate::common::temp_dir(&format!("lattice-{kind}"));
        let o = crate::common::run_into(&s, kind, &dir);
        let contacts = std::fs::read_to_string(dir.join("contacts.csv")).unwrap();
        let first_contact: f64 = contacts
            .lines()
            .nth(1)
            .expect("the lattice collapses into contacts by 100 s")
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let d = o.unstable.expect("flagged");
        assert_eq!(o.summary.unstable_since, Some(d.t));
        assert!(
            d.t + 5.0 < first_contact,
            "flagged at {} s, first contact at {first_contact} s",
            d.t
        );
        // Flagged while the closest pair is still far from touching (2 radii), by the held force's growth.
        assert!(d.distance > 5.0, "{d:?}");
        assert!(matches!(d.cause, Cause::Growth(g) if g >= 10.0), "{d:?}");
        assert!(
            matches!(d.approach, Approach::Robots { a, b } if a < b && b < 1600),
            "{d:?}"
        );
        assert!(d.dt_allowed < 0.1 && d.dt == 0.1, "{d:?}");
        let json = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        assert!(json.contains(&format!("\"unstable_since\": {}", d.t)), "{json}");
        std::fs::remove_dir_all(&dir).ok();
    }
);

#[test]
fn the_same_lattice_at_dt_0_01_is_not_flagged_and_does_not_touch() {
    let s = crate::common::scenario_text(&lattice(40, 0.01, 100.0));
    let o = crate::common::run(&s, swarmfind::backend::BackendKind::Ideal);
    assert_eq!(o.unstable, None);
    assert_eq!(o.summary.unstable_since, None);
    assert_eq!(o.summary.contacts, 0);
    assert!(o.summary.min_robot_distance.unwrap() > 10.0, "{:?}", o.summary);
}

both_backends!(the_paper_runs_are_never_flagged, |kind| {
    for stem in ["paper_fig6_7", "paper_fig8_9", "paper_fig10"] {
        let o = crate::common::run(&crate::common::scenario(stem), kind);
        assert_eq!(o.summary.status, "ok", "{stem}");
        assert_eq!(o.unstable, None, "{stem}");
        assert_eq!(o.summary.unstable_since, None, "{stem}");
    }
});

#[test]
fn the_cli_warns_on_stderr_and_goes_on() {
    let dir = crate::common::temp_dir("lattice-cli");
    let file = dir.join("lattice.toml");
    std::fs::write(&file, lattice(40, 0.1, 90.0)).unwrap();
    let out = crate::bin()
        .args(["run", file.to_str().unwrap(), "--backend", "ideal", "--quiet", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let line = stderr
        .lines()
        .find(|l| l.starts_with("warning: ideal: at t = "))
        .unwrap_or_else(|| panic!("no warning: {stderr}"));
    for part in [
        "s the run left the stability bound: robots ",
        " m apart, ",
        "allows dt < ",
        "dt = 0.1 s",
    ] {
        assert!(line.contains(part), "{part}: {line}");
    }
    // It ran to the end all the same.
    let json = std::fs::read_to_string(dir.join("out/summary.json")).unwrap();
    assert!(json.contains("\"steps\": 900"), "{json}");
    // A safe run says nothing.
    let quiet = crate::bin()
        .args([
            "run",
            "scenarios/paper_fig8_9.toml",
            "--backend",
            "ideal",
            "--quiet",
            "--duration",
            "100",
        ])
        .arg("--out")
        .arg(dir.join("quiet"))
        .current_dir(crate::common::root())
        .output()
        .unwrap();
    assert!(quiet.status.success());
    assert!(
        !String::from_utf8_lossy(&quiet.stderr).contains("stability bound"),
        "{}",
        String::from_utf8_lossy(&quiet.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sweep_run_carries_the_flag_in_its_summary_and_row() {
    let dir = crate::common::temp_dir("lattice-sweep");
    std::fs::write(dir.join("lattice.toml"), lattice(40, 0.1, 90.0)).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "base = \"lattice.toml\"\nseeds = [0]\nbackend = \"ideal\"\n[grid]\ndt = [0.1]\n",
    )
    .unwrap();
    let out = crate::bin()
        .arg("sweep")
        .arg(dir.join("sweep.toml"))
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--quiet")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        !stderr.contains("stability bound"),
        "sweeps do not warn on stderr: {stderr}"
    );
    let table = swarmfind::sweep::Table::read(&dir.join("out/sweep.csv")).unwrap();
    assert_eq!(table.rows.len(), 1);
    let csv = std::fs::read_to_string(dir.join("out/sweep.csv")).unwrap();
    assert!(
        csv.lines().next().unwrap().ends_with(",unstable_since,wall_seconds"),
        "{csv}"
    );
    let summary = swarmfind::record::Summary::read(&dir.join("out/runs/0/summary.json")).unwrap();
    assert_eq!(summary.unstable_since, Some(85.8));
    assert_eq!(
        table.rows[0].metrics[swarmfind::record::Metric::UnstableSince],
        Some(85.8)
    );
    std::fs::remove_dir_all(&dir).ok();
}
