//! `sweep.csv`: one row per run, in run id order.
//!
//! Header: `run_id,seed,<grid keys...>,status`, then one column per [`Metric`] in the
//! order of [`Metric::ALL`] (`all_members_time,min_robot_distance,min_obstacle_distance,
//! contacts,spacing_error,tracking_error,wall_seconds`).
//! Then one column per registered metric of the user's
//! ([`registered_metrics`](crate::record::registered_metrics)), in registration
//! order. A metric that is not defined (null in `summary.json`, or a run that
//! never started) is an empty cell.

use std::path::Path;

use std::io::Write;

use super::manifest::Manifest;
use crate::error::{Error, Result};
use crate::record::atomic::AtomicFile;
use crate::record::{Metric, PerMetric, Summary};

/// One run's row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Run id, from 0.
    pub run_id: usize,
    /// The scenario's seed.
    pub seed: u64,
    /// One cell per grid key, in the table's key order.
    pub values: Vec<String>,
    /// `ok`, or what went wrong (an invalid scenario, a simulation failure).
    pub status: String,
    /// The run's metrics (`None`: not defined, or the run never started).
    pub metrics: PerMetric<Option<f64>>,
    /// The registered metrics' values, in the order of [`Table::custom_metrics`].
    pub custom: Vec<Option<f64>>,
}

/// Error messages may run over lines; a row keeps to one.
fn one_line(s: &str) -> String {
    s.lines().map(str::trim).collect::<Vec<_>>().join("; ")
}

impl Row {
    /// The row of a run that produced `summary`.
    pub fn from_summary(run_id: usize, seed: u64, values: Vec<String>, summary: &Summary) -> Row {
        Row {
            run_id,
            seed,
            values,
            status: one_line(&summary.status),
            metrics: PerMetric::from_fn(|m| m.of(summary)),
            custom: crate::record::registered_metrics()
                .into_iter()
                .map(|name| summary.metrics.get(name).copied().flatten())
                .collect(),
        }
    }

    /// The row of a run that could not start (its scenario is invalid, ...): only its status.
    pub fn failed(run_id: usize, seed: u64, values: Vec<String>, status: &str) -> Row {
        Row {
            run_id,
            seed,
            values,
            status: one_line(status),
            metrics: PerMetric::from_fn(|_| None),
            custom: vec![None; crate::record::registered_metrics().len()],
        }
    }

    /// Whether the run completed without failure.
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }

    /// The value of `metric`, if defined.
    pub fn metric(&self, metric: Metric) -> Option<f64> {
        self.metrics[metric]
    }
}

/// The whole `sweep.csv`: the grid keys (its value columns) and the rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The grid keys, in file order.
    pub keys: Vec<String>,
    /// The rows, in run id order.
    pub rows: Vec<Row>,
    /// The registered metrics' names: the last columns.
    pub custom_metrics: Vec<String>,
}

fn cell(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite()).map(|v| v.to_string()).unwrap_or_default()
}

impl Table {
    /// The header row.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["run_id".to_string(), "seed".to_string()];
        h.extend(self.keys.iter().cloned());
        h.push("status".into());
        h.extend(Metric::ALL.iter().map(|m| m.name().to_string()));
        h.extend(self.custom_metrics.iter().cloned());
        h
    }

    /// A table of `rows` under the grid `keys`, with a column per registered metric.
    pub fn new(keys: Vec<String>, rows: Vec<Row>) -> Table {
        Table {
            keys,
            rows,
            custom_metrics: crate::record::registered_metrics()
                .into_iter()
                .map(str::to_string)
                .collect(),
        }
    }

    /// Writes the table to `path`, atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut records = Vec::with_capacity(self.rows.len() + 1);
        records.push(self.header());
        for r in &self.rows {
            let mut rec = vec![r.run_id.to_string(), r.seed.to_string()];
            rec.extend(r.values.iter().cloned());
            rec.push(r.status.clone());
            rec.extend(r.metrics.values().map(|&x| cell(x)));
            rec.extend(r.custom.iter().map(|&x| cell(x)));
            records.push(rec);
        }
        write_csv(path, &records)
    }

    /// Reads a `sweep.csv`.
    pub fn read(path: &Path) -> Result<Table> {
        let bad = |message: String| Error::bad_output(path, message);
        let bytes = std::fs::read(path).map_err(|source| Error::read(path, source))?;
        let mut reader = csv::ReaderBuilder::new().has_headers(false).from_reader(&bytes[..]);
        let mut records = reader.records();
        let header = match records.next() {
            Some(h) => h.map_err(|source| Error::csv(path, source))?,
            None => return Err(bad("empty: no header".into())),
        };
        let header: Vec<String> = header.iter().map(str::to_string).collect();
        let tail: Vec<&str> = std::iter::once("status").chain(Metric::ALL.map(Metric::name)).collect();
        let n = header.len();
        // The built-in metrics end at `end`; the registered metrics' columns follow.
        let end = (2..=n.saturating_sub(tail.len()))
            .find(|&p| {
                header[p..p + tail.len()]
                    .iter()
                    .map(String::as_str)
                    .eq(tail.iter().copied())
            })
            .map(|p| p + tail.len());
        let (Some(end), true) = (end, n >= 2 + tail.len() && header[0] == "run_id" && header[1] == "seed") else {
            return Err(bad(format!(
                "not a sweep table: the header must be run_id,seed,<grid keys>,{},<registered metrics>; got {}",
                tail.join(","),
                header.join(",")
            )));
        };
        let keys = header[2..end - tail.len()].to_vec();
        let custom_metrics = header[end..].to_vec();
        let mut rows = Vec::new();
        for (line, rec) in records.enumerate() {
            let line = line + 2;
            let rec = rec.map_err(|source| Error::csv(path, source))?;
            if rec.len() != n {
                return Err(bad(format!("line {line}: {} cells, expected {n}", rec.len())));
            }
            let int = |i: usize| -> Result<u64> {
                rec[i].parse().map_err(|_| {
                    bad(format!(
                        "line {line}: `{}` = `{}` is not a whole number",
                        header[i], &rec[i]
                    ))
                })
            };
            let num = |i: usize| -> Result<Option<f64>> {
                if rec[i].is_empty() {
                    return Ok(None);
                }
                rec[i]
                    .parse()
                    .map(Some)
                    .map_err(|_| bad(format!("line {line}: `{}` = `{}` is not a number", header[i], &rec[i])))
            };
            let first = end - Metric::COUNT;
            let mut metrics = PerMetric::from_fn(|_| None);
            for (k, m) in Metric::ALL.into_iter().enumerate() {
                let i = first + k;
                metrics[m] = if m.is_count() && !rec[i].is_empty() {
                    Some(int(i)? as f64)
                } else {
                    num(i)?
                };
            }
            rows.push(Row {
                run_id: int(0)? as usize,
                seed: int(1)?,
                values: (2..2 + keys.len()).map(|i| rec[i].to_string()).collect(),
                status: rec[first - 1].to_string(),
                metrics,
                custom: (end..n).map(num).collect::<Result<_>>()?,
            });
        }
        Ok(Table {
            keys,
            rows,
            custom_metrics,
        })
    }
}

impl Table {
    /// Reads the `sweep.csv` at `path` of the sweep `manifest` describes: its grid
    /// columns must be the manifest's keys (`manifest_name` names the manifest in the error).
    pub(crate) fn read_of(path: &Path, manifest: &Manifest, manifest_name: &str) -> Result<Table> {
        let table = Table::read(path)?;
        if table.keys != manifest.keys() {
            return Err(Error::bad_output(
                path,
                format!(
                    "its grid columns ({}) are not the grid keys of {manifest_name} ({})",
                    table.keys.join(", "),
                    manifest.keys().join(", ")
                ),
            ));
        }
        Ok(table)
    }
}

/// Writes CSV `records` (the first one the header) to `path`, atomically.
pub(crate) fn write_csv(path: &Path, records: &[Vec<String>]) -> Result<()> {
    let csv_err = |source| Error::csv(path, source);
    let mut file = AtomicFile::create(path)?;
    {
        let mut w = csv::Writer::from_writer(file.writer());
        for r in records {
            w.write_record(r).map_err(csv_err)?;
        }
        w.flush().map_err(|source| Error::write(path, source))?;
    }
    file.writer().flush().map_err(|source| Error::write(path, source))?;
    file.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.csv");
        let mut ok = Row::failed(0, 7, vec!["1.2".into(), "[1.0, 2.0]".into()], "ok");
        ok.metrics[Metric::AllMembersTime] = Some(12.34);
        ok.metrics[Metric::Contacts] = Some(3.0);
        ok.metrics[Metric::WallSeconds] = Some(0.1);
        ok.metrics[Metric::SpacingError] = Some(1e-12);
        let bad = Row::failed(1, 8, vec!["1.8".into(), "x, \"y\"".into()], "line one\nline two");
        let t = Table::new(
            vec!["params.link.k3".into(), "robots[0].position".into()],
            vec![ok, bad],
        );
        t.write(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("run_id,seed,params.link.k3,robots[0].position,status,all_members_time,"));
        assert!(text.contains("line one; line two"));
        assert!(text.contains(",ok,12.34,,,3,0.000000000001,,,0.1\n"), "{text}");
        let back = Table::read(&path).unwrap();
        assert_eq!(back.keys, t.keys);
        assert_eq!(back.rows[0], t.rows[0]);
        assert_eq!(back.rows[1].status, "line one; line two");
        assert_eq!(back.rows[1].values[1], "x, \"y\"");
        assert_eq!(back.rows[1].metric(Metric::Contacts), None);
    }

    #[test]
    fn registered_metrics_are_the_last_columns_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.csv");
        let mut row = Row::failed(0, 7, vec!["1.2".into()], "ok");
        row.custom = vec![Some(2.5), None];
        let t = Table {
            keys: vec!["status_of".into()],
            rows: vec![row],
            custom_metrics: vec!["spread".into(), "never".into()],
        };
        t.write(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("run_id,seed,status_of,status,all_members_time,"),
            "{text}"
        );
        assert!(
            text.lines().next().unwrap().ends_with(",wall_seconds,spread,never"),
            "{text}"
        );
        assert!(text.ends_with(",ok,,,,,,,,,2.5,\n"), "{text}");
        assert_eq!(Table::read(&path).unwrap(), t);
    }

    #[test]
    fn the_grid_columns_must_be_the_manifests_keys() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.csv");
        let t = Table::new(vec!["a".into()], vec![Row::failed(0, 1, vec!["1".into()], "ok")]);
        t.write(&path).unwrap();
        let manifest = |key: &str| Manifest {
            format: 1,
            fingerprint: "f".into(),
            sweep_file: "s.toml".into(),
            base: "b.toml".into(),
            backend: "ideal".into(),
            seeds: vec![1],
            grid: vec![crate::sweep::ManifestKey {
                key: key.into(),
                values: vec!["1".into()],
            }],
            runs: 1,
            shard: None,
            merged_from: vec![],
            version: "0".into(),
        };
        assert_eq!(Table::read_of(&path, &manifest("a"), "sweep.json").unwrap(), t);
        let e = Table::read_of(&path, &manifest("b"), "its sweep.json").unwrap_err();
        assert!(matches!(&e, Error::BadOutput { path: p, .. } if *p == path));
        assert!(
            e.to_string()
                .ends_with("its grid columns (a) are not the grid keys of its sweep.json (b)"),
            "{e}"
        );
    }

    #[test]
    fn rejects_other_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.csv");
        std::fs::write(&path, "t,robot,x,y\n0,0,1,2\n").unwrap();
        let e = Table::read(&path).unwrap_err();
        assert!(e.to_string().contains("not a sweep table"), "{e}");
    }
}
