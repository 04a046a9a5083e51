//! `record_format = "parquet"` (and `--record-format`): trajectory.parquet and
//! metrics.parquet hold the CSV's rows value for value, with nulls where the CSV
//! has empty cells; they are atomic; plot and replay read them; a bad value is a
//! located error.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use swarmfind::Error;
use swarmfind::backend::BackendKind;
use swarmfind::record::{Observer, RunOutput, View};
use swarmfind::scenario::RecordFormat;
use swarmfind::sim::Run;

use crate::bin;
use crate::common::{root, scenario_text, temp_dir};
use crate::rejects;

/// One cell as read back from either format: a number (bits compared), an
/// integer, a flag, or nothing (an empty CSV cell, a Parquet null).
#[derive(Debug, Clone, Copy, PartialEq)]
enum V {
    F(u64),
    I(i64),
    B(bool),
    Null,
}

fn f(x: f64) -> V {
    V::F(x.to_bits())
}

/// A CSV as a header and rows of cells, typed by the column names of the two tables.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<V>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .zip(&header)
                .map(|(cell, name)| match name.as_str() {
                    _ if cell.is_empty() => V::Null,
                    "robot" | "members" => V::I(cell.parse().unwrap()),
                    "member" => V::B(match cell {
                        "0" => false,
                        "1" => true,
                        other => panic!("member {other}"),
                    }),
                    _ => f(cell.parse().unwrap()),
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// A Parquet file as a header, its Arrow types, and rows of cells.
fn read_parquet(path: &Path) -> (Vec<String>, Vec<DataType>, Vec<Vec<V>>, usize) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let groups = builder.metadata().num_row_groups();
    let schema = builder.schema().clone();
    let header = schema.fields().iter().map(|f| f.name().clone()).collect();
    let types = schema.fields().iter().map(|f| f.data_type().clone()).collect();
    let mut rows = Vec::new();
    for batch in builder.build().unwrap() {
        let b: RecordBatch = batch.unwrap();
        for r in 0..b.num_rows() {
            rows.push(
                b.columns()
                    .iter()
                    .map(|c| {
                        if c.is_null(r) {
                            return V::Null;
                        }
                        match c.data_type() {
                            DataType::Float64 => f(c.as_primitive::<Float64Type>().value(r)),
                            DataType::Int64 => V::I(c.as_primitive::<Int64Type>().value(r)),
                            DataType::Boolean => V::B(c.as_boolean().value(r)),
                            other => panic!("unexpected type {other}"),
                        }
                    })
                    .collect(),
            );
        }
    }
    (header, types, rows, groups)
}

fn cli_run(scenario: &Path, backend: &str, out: &Path, extra: &[&str]) {
    let o = bin()
        .arg("run")
        .arg(scenario)
        .args(["--backend", backend, "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Runs `scenario` as CSV and as Parquet and checks both tables row for row and
/// value for value; returns the number of nulls seen in metrics.
fn same_rows(name: &str, scenario: &Path, backend: &str, extra: &[&str]) -> usize {
    let dir = temp_dir(name);
    let (csv, pq) = (dir.join("csv"), dir.join("parquet"));
    cli_run(scenario, backend, &csv, extra);
    let mut args = extra.to_vec();
    args.extend(["--record-format", "parquet"]);
    cli_run(scenario, backend, &pq, &args);
    assert!(!pq.join("trajectory.csv").exists() && !pq.join("metrics.csv").exists());
    assert!(!csv.join("trajectory.parquet").exists());
    let mut nulls = 0;
    for (stem, types) in [
        (
            "trajectory",
            vec![
                DataType::Float64,
                DataType::Int64,
                DataType::Float64,
                DataType::Float64,
                DataType::Float64,
                DataType::Float64,
                DataType::Boolean,
            ],
        ),
        (
            "metrics",
            vec![
                DataType::Float64,
                DataType::Int64,
                DataType::Float64,
                DataType::Float64,
                DataType::Float64,
                DataType::Float64,
            ],
        ),
    ] {
        let (h1, r1) = read_csv(&csv.join(format!("{stem}.csv")));
        let (h2, t2, r2, _) = read_parquet(&pq.join(format!("{stem}.parquet")));
        let mut types = types;
        if stem == "trajectory" && h1.len() == 9 {
            // a scenario with unicycle robots: heading, omega
            assert_eq!(h1[7..], ["heading", "omega"]);
            types.extend([DataType::Float64, DataType::Float64]);
        }
        assert_eq!(h1, h2, "{name}: {stem}: the same columns");
        assert_eq!(t2, types, "{name}: {stem}: the documented Arrow types");
        assert_eq!(r1.len(), r2.len(), "{name}: {stem}: the same number of rows");
        assert!(!r1.is_empty());
        for (k, (a, b)) in r1.iter().zip(&r2).enumerate() {
            assert_eq!(a, b, "{name}: {stem}: row {k}");
        }
        if stem == "metrics" {
            nulls = r2.iter().flatten().filter(|v| **v == V::Null).count();
        }
    }
    // The other files are the same, but for the wall clock and the record format.
    assert_eq!(
        std::fs::read(csv.join("contacts.csv")).unwrap(),
        std::fs::read(pq.join("contacts.csv")).unwrap()
    );
    let json = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("scenario.json")).unwrap()).unwrap()
    };
    let (mut a, b) = (json(&csv), json(&pq));
    assert!(a.get("record_format").is_none(), "csv is the default, left out");
    assert_eq!(b["record_format"], "parquet");
    a["record_format"] = "parquet".into();
    assert_eq!(a, b);
    // plot and replay read the Parquet run as they read the CSV one.
    let (ra, rb) = (RunOutput::read(&csv).unwrap(), RunOutput::read(&pq).unwrap());
    assert_eq!(ra.trajectory, rb.trajectory);
    for cmd in ["plot", "replay"] {
        let o = bin().arg(cmd).arg(&pq).output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{cmd}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert!(pq.join("replay.html").is_file() && pq.join("figures").is_dir());
    std::fs::remove_dir_all(&dir).unwrap();
    nulls
}

#[test]
fn a_parquet_run_holds_the_csv_runs_rows_value_for_value() {
    let paper = root().join("scenarios/paper_fig8_9.toml");
    same_rows("pq-fig8-9-ideal", &paper, "ideal", &["--duration", "120"]);
    // Contacts, and a box obstacle, on rapier.
    same_rows(
        "pq-collide-rapier",
        &root().join("scenarios/collide.toml"),
        "rapier",
        &[],
    );
}

#[test]
fn a_wheeled_parquet_run_has_the_heading_and_omega_columns() {
    let dir = temp_dir("pq-wheeled-src");
    let text = std::fs::read_to_string(root().join("scenarios/paper_fig8_9.toml")).unwrap();
    assert!(text.contains("\n[robot]\n"));
    let file = dir.join("wheeled.toml");
    std::fs::write(&file, text.replace("\n[robot]\n", "\n[robot]\nmodel = \"unicycle\"\n")).unwrap();
    same_rows("pq-wheeled", &file, "rapier", &["--duration", "60"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_csv_cells_are_parquet_nulls() {
    // Two robots out of each other's range and no obstacle: no spacing error and
    // no obstacle distance at any instant.
    let dir = temp_dir("pq-nulls");
    let file = dir.join("apart.toml");
    std::fs::write(
        &file,
        "duration = 3.0\nrecord_every = 1.0\n[[robots]]\nposition = [0.0, 0.0]\n[[robots]]\nposition = [500.0, 0.0]\n\
         [target]\nkind = \"linear\"\np0 = [250.0, 300.0]\nvelocity = [0.0, 0.0]\n",
    )
    .unwrap();
    let nulls = same_rows("pq-nulls-run", &file, "ideal", &[]);
    assert_eq!(
        nulls,
        4 * 2,
        "spacing_error and min_obstacle_distance at t = 0, 1, 2, 3"
    );
}

#[test]
fn the_scenario_key_and_the_flag_that_overrides_it() {
    let dir = temp_dir("pq-key");
    let text = std::fs::read_to_string(root().join("scenarios/paper_fig8_9.toml")).unwrap();
    let file = dir.join("pq.toml");
    std::fs::write(&file, format!("record_format = \"parquet\"\n{text}")).unwrap();
    let s = swarmfind::scenario::Scenario::from_file(&file).unwrap();
    assert_eq!(s.record_format, RecordFormat::Parquet);
    assert_eq!(crate::common::scenario("paper_fig8_9").record_format, RecordFormat::Csv);
    let out = dir.join("out");
    cli_run(&file, "ideal", &out, &["--duration", "5"]);
    assert!(out.join("trajectory.parquet").is_file() && out.join("metrics.parquet").is_file());
    // The flag wins, and the run replaces the other format's files: one run per directory.
    cli_run(&file, "ideal", &out, &["--duration", "5", "--record-format", "csv"]);
    assert!(out.join("trajectory.csv").is_file() && out.join("metrics.csv").is_file());
    assert!(!out.join("trajectory.parquet").exists() && !out.join("metrics.parquet").exists());
    // compare takes the flag too: both runs in Parquet.
    let cmp = dir.join("cmp");
    let o = bin()
        .arg("compare")
        .arg(root().join("scenarios/paper_fig8_9.toml"))
        .args(["--duration", "5", "--quiet", "--record-format", "parquet", "--out"])
        .arg(&cmp)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    for side in ["rapier", "ideal"] {
        assert!(cmp.join(side).join("trajectory.parquet").is_file(), "{side}");
        assert!(!cmp.join(side).join("trajectory.csv").exists(), "{side}");
    }
    let o = bin().arg("plot").arg(&cmp).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn row_groups_stream_and_every_row_is_kept() {
    // 2^20 rows per row group: 1100 robots x 1001 instants = 1,101,100 rows make two groups.
    let mut text = String::from(
        "duration = 100.0\ndt = 0.1\nrecord_every = 0.1\nrecord_format = \"parquet\"\n\
         [target]\nkind = \"linear\"\np0 = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n",
    );
    // 25 m apart: neighbours, so no brute-force separation search at every instant.
    for k in 0..1100 {
        text.push_str(&format!(
            "[[robots]]\nposition = [{}, {}]\n",
            (k % 40) as f64 * 25.0,
            (k / 40) as f64 * 25.0
        ));
    }
    let s = scenario_text(&text);
    let dir = temp_dir("pq-groups");
    let out = Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .out_dir(&dir)
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert!(out.failure.is_none());
    let (_, _, rows, groups) = read_parquet(&dir.join("trajectory.parquet"));
    assert_eq!(rows.len(), 1100 * 1001);
    assert_eq!(groups, 2, "row groups of 2^20 rows");
    assert_eq!(rows[1100 * 1000 + 1099][1], V::I(1099));
    assert_eq!(rows[1100 * 1000][0], f(100.0));
    let t = RunOutput::read(&dir).unwrap().trajectory;
    assert_eq!((t.frames(), t.robots), (1001, 1100));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Fails the run at step `at`.
struct FailAt(u64);

impl Observer for FailAt {
    fn step(&mut self, v: &View) -> swarmfind::Result<()> {
        if v.step == self.0 {
            return Err(Error::bad_output("observer", "stop here"));
        }
        Ok(())
    }
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn an_error_mid_run_leaves_no_parquet_file() {
    let s = crate::common::scenario("paper_fig8_9")
        .with_duration(200.0)
        .with_record_format(RecordFormat::Parquet);
    let dir = temp_dir("pq-error");
    let r = Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .out_dir(&dir)
        .observer(Box::new(FailAt(15_000)))
        .start()
        .unwrap()
        .run_to_end();
    assert!(matches!(r, Err(Error::BadOutput { .. })), "{r:?}");
    // Only scenario.json, written before the first step: no Parquet file, no temporary.
    assert_eq!(listing(&dir), vec!["scenario.json".to_string()]);
    // The same run without the failure writes both.
    let r = Run::builder(&s)
        .backend_kind(BackendKind::Ideal)
        .out_dir(&dir)
        .start()
        .unwrap()
        .run_to_end()
        .unwrap();
    assert!(r.failure.is_none());
    assert_eq!(
        listing(&dir),
        [
            "contacts.csv",
            "metrics.parquet",
            "scenario.json",
            "summary.json",
            "trajectory.parquet"
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigkill_mid_run_leaves_no_torn_parquet_file() {
    let dir = temp_dir("pq-kill");
    let mut child = bin()
        .arg("run")
        .arg(root().join("scenarios/stress_10k.toml"))
        .args([
            "--backend",
            "ideal",
            "--quiet",
            "--duration",
            "100000",
            "--record-format",
            "parquet",
        ])
        .arg("--out")
        .arg(&dir)
        .spawn()
        .unwrap();
    let tmp: PathBuf = dir.join(format!(".trajectory.parquet.tmp.{}", child.id()));
    let start = Instant::now();
    // Part-way: the temporary file is there, and a few instants have been recorded.
    while !tmp.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(120), "no temporary file");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before it could be killed"
    );
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success());
    assert!(!dir.join("trajectory.parquet").exists() && !dir.join("metrics.parquet").exists());
    assert!(tmp.exists(), "the killed run's temporary file is hidden, not renamed");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_record_format_is_a_located_error() {
    let text = std::fs::read_to_string(root().join("scenarios/paper_fig8_9.toml")).unwrap();
    rejects(
        "record-format",
        &format!("record_format = \"feather\"\n{text}"),
        1,
        17,
        "record_format",
        "no output sink is registered as `feather`; registered: csv, parquet, mcap",
    );
    let o = bin()
        .arg("run")
        .arg(root().join("scenarios/paper_fig8_9.toml"))
        .args(["--record-format", "feather"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("allowed: csv, parquet, mcap"));
}

#[test]
fn a_torn_or_foreign_parquet_trajectory_is_refused() {
    let dir = temp_dir("pq-torn");
    let s = crate::common::scenario("paper_fig8_9")
        .with_duration(20.0)
        .with_record_format(RecordFormat::Parquet);
    crate::common::run_into(&s, BackendKind::Ideal, &dir);
    let path = dir.join("trajectory.parquet");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let e = RunOutput::read(&dir).unwrap_err().to_string();
    assert!(
        e.contains("trajectory.parquet") && e.contains("not a readable Parquet file"),
        "{e}"
    );
    // metrics.parquet is a Parquet file, but not a trajectory.
    std::fs::copy(dir.join("metrics.parquet"), &path).unwrap();
    let e = RunOutput::read(&dir).unwrap_err().to_string();
    assert!(e.contains("no column `robot`"), "{e}");
    std::fs::remove_file(&path).unwrap();
    assert!(matches!(RunOutput::read(&dir), Err(Error::Read { .. })));
    std::fs::remove_dir_all(&dir).unwrap();
}
