//! The example binary as a user runs it: its controller and its metric reach
//! `run`, `check`, `sweep` (a column of `sweep.csv` and `aggregate.csv`),
//! `compare`, `plot` and `replay`, and its sink records a run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The example binary, which `cargo test` builds beside this test
/// (`target/<profile>/examples/`; an example target has no `CARGO_BIN_EXE_`).
fn bin() -> Command {
    let exe = std::env::current_exe().expect("the test's own path");
    let profile = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/<test>");
    let path = profile
        .join("examples")
        .join(format!("my-swarmfind{}", std::env::consts::EXE_SUFFIX));
    assert!(
        path.is_file(),
        "{} is not built: run the tests with `cargo test`",
        path.display()
    );
    Command::new(path)
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(name)
}

fn ran(out: Output) -> Output {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn a_sweep_of_its_own_controller_has_its_own_metric_as_a_column() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    ran(bin()
        .args(["sweep", "--backend", "ideal", "--quiet", "--out"])
        .arg(&out)
        .arg(scenario("sweep.toml"))
        .output()
        .unwrap());
    let mut table = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let header: Vec<String> = table.headers().unwrap().iter().map(str::to_string).collect();
    assert_eq!(header.last().map(String::as_str), Some("spread"), "{header:?}");
    assert_eq!(
        &header[2..4],
        ["params.spring_flock.spring", "params.spring_flock.spacing"]
    );
    let rows: Vec<csv::StringRecord> = table.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 8, "2 springs x 2 spacings x 2 seeds");
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut spread_by_spacing = [Vec::new(), Vec::new()];
    for r in &rows {
        assert_eq!(&r[col("status")], "ok");
        let spread: f64 = r[col("spread")].parse().expect("a number in every row");
        assert!(spread.is_finite() && spread > 0.0, "{spread}");
        let wide = &r[col("params.spring_flock.spacing")] == "18.0";
        spread_by_spacing[wide as usize].push(spread);
    }
    // A longer rest length spreads the swarm: the metric sees the grid key.
    let max_narrow = spread_by_spacing[0].iter().cloned().fold(f64::MIN, f64::max);
    let min_wide = spread_by_spacing[1].iter().cloned().fold(f64::MAX, f64::min);
    assert!(max_narrow < min_wide, "{spread_by_spacing:?}");
    let aggregate = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
    let head = aggregate.lines().next().unwrap();
    assert!(head.ends_with(",spread_n,spread_mean,spread_min,spread_max"), "{head}");
    assert_eq!(aggregate.lines().count(), 1 + 2 + 2 + 1, "one row per key and value");
    // The sweep's figures draw it too: a panel after the eight built-in ones.
    ran(bin().arg("plot").arg(&out).output().unwrap());
    let svg = std::fs::read_to_string(out.join("figures/sweep-params-spring_flock-spacing.svg")).unwrap();
    assert_eq!(svg.matches("class=\"sweep-panel\"").count(), 9);
    assert!(
        svg.contains(">spread<") || svg.contains(">\nspread\n<"),
        "the panel's caption"
    );
}

#[test]
fn a_run_records_the_controller_its_parameters_and_the_metric() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    ran(bin()
        .args(["run", "--backend", "ideal", "--quiet", "--out"])
        .arg(&out)
        .arg(scenario("flock.toml"))
        .output()
        .unwrap());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["controller"], "spring_flock");
    assert_eq!(summary["status"], "ok");
    assert!(summary["spread"].as_f64().is_some_and(|x| x > 0.0), "{summary}");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("scenario.json")).unwrap()).unwrap();
    assert_eq!(record["controller"], "spring_flock");
    assert_eq!(record["controller_params"]["spacing"], 15.0);
    assert_eq!(record["controller_ranges"]["robots"], 25.0, "the default range");
    assert_eq!(record["controller_desired_distance"], 15.0);
    // The figures and the replay read the run back.
    ran(bin().arg("plot").arg(&out).output().unwrap());
    assert!(out.join("figures/distances.png").is_file());
    ran(bin().arg("replay").arg(&out).output().unwrap());
    assert!(out.join("replay.html").is_file());
}

#[test]
fn compare_runs_its_controller_on_both_backends_in_lockstep() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("compare");
    ran(bin()
        .args(["compare", "--duration", "60", "--quiet", "--out"])
        .arg(&out)
        .arg(scenario("flock.toml"))
        .output()
        .unwrap());
    for backend in ["rapier", "ideal"] {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(backend).join("summary.json")).unwrap()).unwrap();
        assert_eq!(
            (s["controller"].as_str(), s["status"].as_str()),
            (Some("spring_flock"), Some("ok"))
        );
        assert!(s["spread"].as_f64().is_some(), "{s}");
    }
}

/// Writes `text` to `path` and runs `check` on it: it exits with `code` and
/// its stderr holds each of `phrases`.
fn checks(path: &Path, text: &str, code: i32, phrases: &[&str]) {
    std::fs::write(path, text).unwrap();
    let out = bin().arg("check").arg(path).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    for phrase in phrases {
        assert!(err.contains(phrase), "`{phrase}` in\n{err}");
    }
}

#[test]
fn bad_parameters_are_located_errors_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let good = std::fs::read_to_string(scenario("flock.toml")).unwrap();
    let (head, params) = good.split_at(good.find("[params.spring_flock]").unwrap());
    let text = format!(
        "{head}{}",
        params
            .replace("spring = 0.2", "spring = -1.0")
            .replace("spacing = 15.0", "spacing = 30.0")
    );
    let lines: Vec<&str> = text.lines().collect();
    let line_of = |needle: &str| 1 + lines.iter().rposition(|l| l.starts_with(needle)).unwrap();
    let spring = format!(
        ":{}:10: field `params.spring_flock.spring`: must be zero or positive, got -1",
        line_of("spring =")
    );
    let spacing = format!(
        ":{}:11: field `params.spring_flock.spacing`: spacing 30 must be below the range 25",
        line_of("spacing =")
    );
    checks(&path, &text, 2, &[&spring, &spacing]);
    // A key the table does not have: serde's error, at the key.
    checks(
        &path,
        &text.replace("spring = -1.0", "sprung = 1.0"),
        2,
        &["field `params.spring_flock.sprung`: unknown field `sprung`"],
    );
    // Under another controller the table is still checked, and warns that it is not read.
    let other = |t: &str| t.replace("kind = \"spring_flock\"", "kind = \"dang_horn\"");
    checks(&path, &other(&text), 2, &[&spring]);
    checks(
        &path,
        &other(&good),
        0,
        &["[params.spring_flock] is not read: the scenario runs `dang_horn` ([controller] kind)"],
    );
    // ParamTable::warnings: allowed, said, exit code 0.
    checks(
        &path,
        &good.replace("spring = 0.2", "spring = 0.2\ntarget_gain = 0.0"),
        0,
        &["params.spring_flock.target_gain = 0: the flock does not follow the target"],
    );
}

#[test]
fn a_registered_term_and_rule_reach_the_papers_controller_from_toml() {
    let dir = tempfile::tempdir().unwrap();
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_fig8_9.toml");
    let base = std::fs::read_to_string(&paper).unwrap();
    let windy = dir.path().join("windy.toml");
    std::fs::write(
        &windy,
        format!("{base}\n[controller]\nterms = [\"wind\"]\n[params.wind]\nforce = [2.0, 0.0]\n[membership]\nrule = \"linked\"\n"),
    )
    .unwrap();
    let mean_x = |scenario: &Path, name: &str| -> (f64, serde_json::Value) {
        let out = dir.path().join(name);
        ran(bin()
            .args(["run", "--backend", "ideal", "--duration", "100", "--quiet", "--out"])
            .arg(&out)
            .arg(scenario)
            .output()
            .unwrap());
        let mut t = csv::Reader::from_path(out.join("trajectory.csv")).unwrap();
        let header = t.headers().unwrap().clone();
        let (ti, xi) = (
            header.iter().position(|h| h == "t").unwrap(),
            header.iter().position(|h| h == "x").unwrap(),
        );
        let rows: Vec<csv::StringRecord> = t.records().map(Result::unwrap).collect();
        let last_t = rows.last().unwrap()[ti].to_string();
        let xs: Vec<f64> = rows
            .iter()
            .filter(|r| r[ti] == last_t)
            .map(|r| r[xi].parse().unwrap())
            .collect();
        let record = serde_json::from_str(&std::fs::read_to_string(out.join("scenario.json")).unwrap()).unwrap();
        (xs.iter().sum::<f64>() / xs.len() as f64, record)
    };
    let (calm, _) = mean_x(&paper, "calm");
    let (blown, record) = mean_x(&windy, "windy");
    assert!(
        blown > calm + 1.0,
        "the wind pushes the swarm along +x: {calm} -> {blown}"
    );
    assert_eq!(record["controller_terms"][0]["name"], "wind");
    assert_eq!(record["controller_terms"][0]["params"]["force"][0], 2.0);
    assert_eq!(record["membership"], "linked");
    // A term that is not registered is refused where it is named.
    std::fs::write(&windy, format!("{base}\n[controller]\nterms = [\"gust\"]\n")).unwrap();
    let out = bin().arg("check").arg(&windy).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("field `controller.terms[0]`: no force term is registered as `gust`; registered: wind"),
        "{err}"
    );
}

#[test]
fn its_sink_records_the_run_that_trajectory_csv_records() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, args: &[&str]| {
        let out = dir.path().join(name);
        ran(bin()
            .args(["run", "--backend", "ideal", "--quiet", "--out"])
            .arg(&out)
            .args(args)
            .arg(scenario("flock.toml"))
            .output()
            .unwrap());
        out
    };
    let csv_run = run("csv", &[]);
    let xyz_run = run("xyz", &["--record-format", "xyz"]);
    assert!(!xyz_run.join("trajectory.csv").exists() && !xyz_run.join("metrics.csv").exists());
    for f in ["scenario.json", "summary.json", "contacts.csv"] {
        assert!(xyz_run.join(f).is_file(), "{f}: every format writes it");
    }
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(xyz_run.join("scenario.json")).unwrap()).unwrap();
    assert_eq!(record["record_format"], "xyz");

    // trajectory.csv, frame by frame: (t, [(x, y, vx, vy, member)]).
    let mut t = csv::Reader::from_path(csv_run.join("trajectory.csv")).unwrap();
    let header = t.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (ti, xi, yi, vxi, vyi, mi) = (col("t"), col("x"), col("y"), col("vx"), col("vy"), col("member"));
    let mut frames: Vec<(f64, Vec<[f64; 4]>, Vec<bool>)> = Vec::new();
    for r in t.records().map(Result::unwrap) {
        let time: f64 = r[ti].parse().unwrap();
        if frames.last().is_none_or(|f| f.0 != time) {
            frames.push((time, Vec::new(), Vec::new()));
        }
        let f = frames.last_mut().unwrap();
        let num = |k: usize| r[k].parse::<f64>().unwrap();
        f.1.push([num(xi), num(yi), num(vxi), num(vyi)]);
        f.2.push(matches!(&r[mi], "1" | "true"));
    }
    assert_eq!(frames.len(), 61, "300 s recorded every 5 s, and the start");

    // run.xyz: the same frames, the same numbers to the bit.
    let text = std::fs::read_to_string(xyz_run.join("run.xyz")).unwrap();
    let mut lines = text.lines();
    for (time, rows, members) in &frames {
        assert_eq!(lines.next().unwrap(), rows.len().to_string());
        let comment = lines.next().unwrap();
        assert_eq!(comment, format!("Properties=species:S:1:pos:R:3:velo:R:3 Time={time}"));
        for (row, member) in rows.iter().zip(members) {
            let fields: Vec<&str> = lines.next().unwrap().split(' ').collect();
            assert_eq!(fields[0], if *member { "M" } else { "F" });
            let num = |k: usize| fields[k].parse::<f64>().unwrap();
            assert_eq!([num(1), num(2), num(4), num(5)], *row, "t = {time}");
            assert_eq!((fields[3], fields[6]), ("0", "0"));
        }
    }
    assert_eq!(lines.next(), None);

    // The figures read the tables, and say so for this run.
    let out = bin().arg("plot").arg(&xyz_run).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("recorded by the sink `xyz`"), "{err}");

    // A format that no sink has: a located error in the file, a clear one on the command line.
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(scenario("flock.toml")).unwrap();
    std::fs::write(&bad, format!("record_format = \"xyzz\"\n{text}")).unwrap();
    let out = bin().arg("check").arg(&bad).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            ":1:17: field `record_format`: no output sink is registered as `xyzz`; registered: csv, parquet, mcap, xyz"
        ),
        "{err}"
    );
    let out = bin()
        .args(["run", "--record-format", "xyzz"])
        .arg(scenario("flock.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("allowed: csv, parquet, mcap, xyz"), "{err}");
}
