//! Every class of bad scenario input: a message naming file, line, column and
//! field, exit code 2, and no output written.

use crate::bin;
use crate::common::temp_dir;
use crate::rejects;

const GOOD: &str = r#"duration = 10.0
dt = 0.01
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [10.0, 0.0]
[target]
kind = "linear"
p0 = [0.0, 50.0]
"#;

#[test]
fn the_good_scenario_is_good() {
    let dir = temp_dir("good");
    let file = dir.join("good.toml");
    std::fs::write(&file, GOOD).unwrap();
    let out = bin().arg("check").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn toml_syntax_error() {
    rejects(
        "syntax",
        &GOOD.replace("dt = 0.01", "dt = = 0.01"),
        2,
        6,
        "(syntax)",
        "TOML syntax error",
    );
}

#[test]
fn unknown_keys() {
    rejects(
        "unknown-top",
        &format!("speed_of_light = 3.0\n{GOOD}"),
        1,
        1,
        "speed_of_light",
        "unknown field",
    );
    rejects(
        "unknown-target",
        &format!("{GOOD}colour = 3.0\n"),
        10,
        1,
        "target.colour",
        "unknown field",
    );
    let t = GOOD.replace("[target]", "[params.link]\nk4 = 1.0\n[target]");
    rejects("unknown-param", &t, 8, 1, "params.link.k4", "unknown field");
    let t = GOOD.replace("position = [10.0, 0.0]", "position = [10.0, 0.0]\ncolour = \"red\"");
    rejects("unknown-robot", &t, 7, 1, "robots[1].colour", "unknown field");
    // a key that exists, but not for this kind
    rejects(
        "kind-key",
        &format!("{GOOD}speed = 2.0\n"),
        10,
        1,
        "target.speed",
        "not a key of a `linear` target",
    );
}

#[test]
fn wrong_types() {
    rejects(
        "type-dt",
        &GOOD.replace("dt = 0.01", "dt = \"fast\""),
        2,
        6,
        "dt",
        "invalid type",
    );
    let t = GOOD.replace("position = [10.0, 0.0]", "position = [10.0]");
    rejects("type-position", &t, 6, 12, "robots[1].position", "invalid length");
    let t = GOOD.replace("[target]", "[params.vap]\nfar_field = \"smooth\"\n[target]");
    rejects("type-variant", &t, 8, 13, "params.vap.far_field", "unknown variant");
}

#[test]
fn missing_required_keys() {
    rejects(
        "missing-duration",
        &GOOD.replace("duration = 10.0\n", ""),
        1,
        1,
        "duration",
        "missing field",
    );
    rejects(
        "missing-p0",
        &GOOD.replace("p0 = [0.0, 50.0]\n", ""),
        7,
        1,
        "target",
        "needs the key `p0`",
    );
}

#[test]
fn non_positive_values() {
    rejects(
        "zero-dt",
        &GOOD.replace("dt = 0.01", "dt = 0.0"),
        2,
        6,
        "dt",
        "must be positive",
    );
    rejects(
        "negative-duration",
        &GOOD.replace("duration = 10.0", "duration = -10.0"),
        1,
        12,
        "duration",
        "must be positive",
    );
    rejects(
        "zero-mass",
        &format!("{GOOD}[robot]\nmass = 0.0\n"),
        11,
        8,
        "robot.mass",
        "must be positive",
    );
    let t = format!("{GOOD}[params.obstacle]\nrange = -30.0\n");
    rejects("negative-range", &t, 11, 9, "params.obstacle.range", "must be positive");
    let t = format!("{GOOD}[params.target]\ngain = -1.6\n");
    rejects(
        "negative-gain",
        &t,
        11,
        8,
        "params.target.gain",
        "must be zero or positive",
    );
}

#[test]
fn non_finite_numbers() {
    rejects("nan", &GOOD.replace("dt = 0.01", "dt = nan"), 2, 6, "dt", "finite");
    let t = GOOD.replace("position = [10.0, 0.0]", "position = [10.0, inf]");
    rejects("inf", &t, 6, 12, "robots[1].position", "finite");
    let t = format!("{GOOD}[params.link]\nk1 = -inf\n");
    rejects("inf-gain", &t, 11, 6, "params.link.k1", "finite");
}

#[test]
fn r0_not_below_r_alpha() {
    let t = format!("{GOOD}[params.link]\ndesired_distance = 30.0\n");
    rejects(
        "r0",
        &t,
        11,
        20,
        "params.link.desired_distance",
        "must be smaller than the neighbourhood radius",
    );
}

#[test]
fn too_few_robots() {
    let t = GOOD.replace("[[robots]]\nposition = [10.0, 0.0]\n", "");
    rejects("one-robot", &t, 3, 1, "robots", "at least 2 robots");
    let t = "duration = 10.0\n[target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n";
    rejects("zero-robots", t, 1, 1, "robots", "has 0");
}

#[test]
fn overlapping_robots() {
    let t = GOOD.replace("position = [10.0, 0.0]", "position = [1.5, 0.0]");
    rejects("overlap", &t, 6, 12, "robots[1].position", "overlaps robot 0");
}

/// 20,000 robots on one spot, placed or added: the check is linear (it took
/// minutes when it compared every pair) and lists the first errors and a count.
#[test]
fn a_flood_of_overlaps_is_cut_to_the_first_and_a_count() {
    let n = 20_000;
    let added: String = (0..n)
        .map(|_| "[[events]]\nt = 1.0\nkind = \"add\"\nposition = [50.0, 50.0]\n")
        .collect();
    let placed: String = (0..n).map(|_| "[[robots]]\nposition = [0.0, 0.0]\n").collect();
    // GOOD has 9 lines. events[k].position is on line 13 + 4k; events[0] adds
    // robot 2, events[1] to [5] overlap it, and the count stands at events[6].
    // The placed robot 2 + i has its position on line 11 + 2i.
    for (name, text, field, line, phrase) in [
        (
            "added",
            format!("{GOOD}{added}"),
            "events",
            13 + 4 * 6,
            "would overlap robot 2",
        ),
        (
            "placed",
            format!("{GOOD}{placed}"),
            "robots",
            11 + 2 * 5,
            "overlaps robot 0",
        ),
    ] {
        let dir = temp_dir(&format!("flood-{name}"));
        let file = dir.join("flood.toml");
        std::fs::write(&file, &text).unwrap();
        let out = bin().arg("check").arg(&file).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        let lines: Vec<&str> = stderr.lines().filter(|l| l.contains("field `")).collect();
        assert_eq!(lines.len(), 6, "{name}: five errors and a count:\n{stderr}");
        assert!(lines[..5].iter().all(|l| l.contains(phrase)), "{name}:\n{stderr}");
        let more = n - 5 - usize::from(name == "added");
        let count = format!(
            "{}:{line}:12: field `{field}[*].position`: {more} more errors of this field",
            file.display()
        );
        assert!(lines[5].contains(&count), "{name}: expected `{count}` in\n{stderr}");
    }
}

#[test]
fn robot_inside_an_obstacle() {
    let t = format!("{GOOD}[[obstacles]]\nshape = \"circle\"\ncenter = [10.0, 0.5]\nradius = 2.0\n");
    rejects("inside", &t, 6, 12, "robots[1].position", "starts inside obstacles[0]");
    let t = format!("{GOOD}[[obstacles]]\nshape = \"box\"\ncenter = [10.0, 2.5]\nhalf_extents = [3.0, 2.0]\n");
    rejects(
        "touching",
        &t,
        6,
        12,
        "robots[1].position",
        "starts touching obstacles[0]",
    );
}

#[test]
fn concave_polygon() {
    let t = format!(
        "{GOOD}[[obstacles]]\nshape = \"polygon\"\npoints = [[50.0, 0.0], [60.0, 0.0], [52.0, 2.0], [50.0, 10.0]]\n"
    );
    rejects("concave", &t, 12, 10, "obstacles[0].points", "not convex");
}

#[test]
fn robot_group_too_large() {
    let t = format!(
        "{GOOD}[[robot_groups]]\nkind = \"grid\"\norigin = [100.0, 100.0]\nspacing = 20.0\nrows = 100000\ncols = 100000\n"
    );
    rejects("huge-group", &t, 14, 8, "robot_groups[0].rows", "at most 4000000");
    let t = format!(
        "{GOOD}[[robot_groups]]\nkind = \"random_disc\"\ncenter = [100.0, 100.0]\nradius = 10.0\ncount = 500\n"
    );
    rejects(
        "dense-group",
        &t,
        14,
        9,
        "robot_groups[0].count",
        "it holds at most 58 (a packing bound)",
    );
    // Below the packing bound, but more than dart throwing can place.
    let t =
        format!("{GOOD}[[robot_groups]]\nkind = \"random_disc\"\ncenter = [100.0, 100.0]\nradius = 10.0\ncount = 50\n");
    rejects(
        "dense-group-2",
        &t,
        14,
        9,
        "robot_groups[0].count",
        "could not place 50 robots",
    );
}

#[test]
fn missing_or_unreadable_file() {
    let out = bin().args(["check", "no/such/scenario.toml"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no/such/scenario.toml: cannot read"), "{stderr}");
    // The cause is told once (the error holds it as its source too).
    let line = stderr.lines().find(|l| l.starts_with("error: ")).unwrap();
    let cause = line.rsplit(": ").next().unwrap();
    assert_eq!(line.matches(cause).count(), 1, "{stderr}");
}

#[test]
fn output_directory_that_cannot_be_written() {
    let dir = temp_dir("unwritable");
    let file = dir.join("good.toml");
    std::fs::write(&file, GOOD).unwrap();
    // a regular file where the output directory should be
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, "not a directory").unwrap();
    let out = bin()
        .arg("run")
        .arg(&file)
        .args(["--backend", "ideal", "--quiet", "--out"])
        .arg(blocker.join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("blocker/out") && stderr.contains("cannot write"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(&blocker).unwrap(),
        "not a directory",
        "left alone"
    );
    // A read-only output directory is not tested: tests run as root, whom
    // permissions do not stop; a path through a regular file fails for root too.
}

#[test]
fn r0_above_r_alpha() {
    let t = format!("{GOOD}[params.link]\ndesired_distance = 45.0\nrange = 40.0\n");
    rejects(
        "r0-above",
        &t,
        11,
        20,
        "params.link.desired_distance",
        "r0 = 45 must be smaller than the neighbourhood radius r_alpha = params.link.range = 40",
    );
}

/// Runs `swarmfind check` and `run` on `path`; both must exit 2 naming the file,
/// and `run` must write nothing.
fn unreadable(name: &str, path: &std::path::Path, phrase: &str) {
    let out_dir = temp_dir(&format!("unreadable-{name}")).join("out");
    for cmd in ["check", "run"] {
        let mut c = bin();
        c.arg(cmd).arg(path);
        if cmd == "run" {
            c.args(["--backend", "ideal", "--quiet", "--out"]).arg(&out_dir);
        }
        let out = c.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name} ({cmd}): {stderr}");
        let at = format!("{}: cannot read", path.display());
        assert!(stderr.contains(&at), "{name} ({cmd}): expected `{at}` in {stderr}");
        assert!(
            stderr.contains(phrase),
            "{name} ({cmd}): expected `{phrase}` in {stderr}"
        );
    }
    assert!(!out_dir.exists(), "{name}: nothing may be written");
}

#[test]
fn a_directory_instead_of_a_scenario_file() {
    // Tests run as root, where `chmod 000` does not stop reading; a directory is a
    // path that exists and cannot be read as a file, for root too.
    let dir = temp_dir("dir-as-scenario").join("scenario.toml");
    std::fs::create_dir_all(&dir).unwrap();
    unreadable("directory", &dir, "Is a directory");
}

#[test]
fn a_scenario_file_that_is_not_utf8() {
    let dir = temp_dir("not-utf8");
    let file = dir.join("binary.toml");
    std::fs::write(&file, b"duration = 10.0\n\xff\xfe\x00name = 3\n").unwrap();
    unreadable("not-utf8", &file, "valid UTF-8");
}

#[test]
fn a_missing_scenario_writes_nothing() {
    let dir = temp_dir("missing");
    let file = dir.join("nope.toml");
    unreadable("missing", &file, "No such file or directory");
}

#[test]
fn an_output_path_that_is_a_file() {
    let dir = temp_dir("out-is-file");
    let file = dir.join("good.toml");
    std::fs::write(&file, GOOD).unwrap();
    let blocker = dir.join("results");
    std::fs::write(&blocker, "precious").unwrap();
    let out = bin()
        .arg("run")
        .arg(&file)
        .args(["--backend", "ideal", "--quiet", "--out"])
        .arg(&blocker)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("{}: cannot write", blocker.display())),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&blocker).unwrap(), "precious", "left alone");
    // nothing else appeared beside it
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["good.toml", "results"]);
}

#[test]
fn a_bad_duration_on_the_command_line() {
    let dir = temp_dir("bad-duration");
    let file = dir.join("good.toml");
    std::fs::write(&file, GOOD).unwrap();
    for bad in ["-5", "0", "nan", "inf"] {
        let out_dir = dir.join(format!("out{bad}"));
        let out = bin()
            .arg("run")
            .arg(&file)
            .args(["--backend", "ideal", "--quiet", &format!("--duration={bad}"), "--out"])
            .arg(&out_dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--duration {bad}: {stderr}");
        assert!(stderr.contains("--duration must be a positive number"), "{stderr}");
        assert!(!out_dir.exists(), "--duration {bad}: nothing written");
    }
}

#[test]
fn parameters_whose_forces_overflow() {
    // finite and positive, but k1 (r0/k2)^3 at d = 0 is about 1e306 * 1e6: inf
    let t = format!("{GOOD}[params.link]\nk1 = 1e306\nk2 = 0.01\n");
    rejects(
        "overflow-link",
        &t,
        12,
        6,
        "params.link.k2",
        "the d = 0 limit of eq. 15",
    );
    let t = format!("{GOOD}[params.target]\nrange = 1e-300\n");
    rejects("overflow-target", &t, 11, 9, "params.target.range", "the target slope");
}
