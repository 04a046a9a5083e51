//! Per grid key and value, the mean, min and max of each metric over the runs
//! that share that value (over the seeds and the other keys' values): what a
//! plot of a metric against a grid key draws. Written as `DIR/aggregate.csv`.
//!
//! Only runs whose status is `ok` enter the statistics; `runs` and `ok` count
//! the rows with the value and those of them that are `ok`. A metric that is
//! null in some runs (`all_members_time` when the robots never all joined) is
//! averaged over the runs where it is defined, and `n` says how many those are.
//! A sweep without grid keys gives one aggregate over all runs, with key and value empty.

use std::path::Path;

use super::manifest::Manifest;
use super::table::{Table, write_csv};
use crate::error::{Error, Result};
use crate::record::{Metric, PerMetric};

/// Mean, min and max of one metric over a set of runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Runs where the metric is defined.
    pub n: usize,
    /// Mean (`None` when `n` is 0).
    pub mean: Option<f64>,
    /// Minimum.
    pub min: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
}

impl Stats {
    fn of(xs: impl Iterator<Item = f64>) -> Stats {
        let (mut n, mut sum, mut min, mut max) = (0usize, 0.0, f64::INFINITY, f64::NEG_INFINITY);
        for x in xs.filter(|x| x.is_finite()) {
            n += 1;
            sum += x;
            min = min.min(x);
            max = max.max(x);
        }
        let some = |x: f64| (n > 0).then_some(x);
        Stats {
            n,
            mean: some(sum / n.max(1) as f64),
            min: some(min),
            max: some(max),
        }
    }
}

/// The statistics of the runs with one value of one grid key.
#[derive(Debug, Clone, PartialEq)]
pub struct Aggregate {
    /// The grid key (empty for a sweep without grid keys).
    pub key: String,
    /// The value, as a `sweep.csv` cell.
    pub value: String,
    /// Runs with this value.
    pub runs: usize,
    /// Of them, runs whose status is `ok`.
    pub ok: usize,
    /// The statistics of each metric.
    pub stats: PerMetric<Stats>,
    /// The statistics of each registered metric, with its name, in the order
    /// of the table's [`custom_metrics`](Table::custom_metrics).
    pub custom: Vec<(String, Stats)>,
}

impl Aggregate {
    /// The statistics of `metric`.
    pub fn stat(&self, metric: Metric) -> &Stats {
        &self.stats[metric]
    }
}

/// The aggregates of `table`, a whole sweep described by `manifest`: the keys in
/// file order, the values of each in file order.
pub(crate) fn compute(manifest: &Manifest, table: &Table) -> Vec<Aggregate> {
    let group = |key: String, value: String, rows: Vec<&super::table::Row>| {
        let ok: Vec<_> = rows.iter().filter(|r| r.is_ok()).collect();
        Aggregate {
            key,
            value,
            runs: rows.len(),
            ok: ok.len(),
            stats: PerMetric::from_fn(|m| Stats::of(ok.iter().filter_map(|r| r.metric(m)))),
            custom: (table.custom_metrics.iter().enumerate())
                .map(|(k, name)| {
                    let values = ok.iter().filter_map(|r| r.custom.get(k).copied().flatten());
                    (name.clone(), Stats::of(values))
                })
                .collect(),
        }
    };
    if manifest.grid.is_empty() {
        return vec![group(String::new(), String::new(), table.rows.iter().collect())];
    }
    let mut out = Vec::new();
    for (k, g) in manifest.grid.iter().enumerate() {
        for v in &g.values {
            let rows = table.rows.iter().filter(|r| r.values.get(k) == Some(v)).collect();
            out.push(group(g.key.clone(), v.clone(), rows));
        }
    }
    out
}

/// Writes `aggregate.csv`: `key,value,runs,ok`, then `<metric>_n,<metric>_mean,<metric>_min,<metric>_max` per metric.
pub(crate) fn write(path: &Path, table: &Table, aggregates: &[Aggregate]) -> Result<()> {
    let mut header = vec!["key".to_string(), "value".into(), "runs".into(), "ok".into()];
    let names = Metric::ALL
        .iter()
        .map(|m| m.name())
        .chain(table.custom_metrics.iter().map(String::as_str));
    for name in names {
        for s in ["n", "mean", "min", "max"] {
            header.push(format!("{name}_{s}"));
        }
    }
    let cell = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
    let mut records = vec![header];
    for a in aggregates {
        let mut r = vec![a.key.clone(), a.value.clone(), a.runs.to_string(), a.ok.to_string()];
        for s in a.stats.values().chain(a.custom.iter().map(|(_, s)| s)) {
            r.extend([s.n.to_string(), cell(s.mean), cell(s.min), cell(s.max)]);
        }
        records.push(r);
    }
    write_csv(path, &records)
}

/// Reads the whole sweep in `dir` (`sweep.json` and `sweep.csv`, from an
/// unsharded sweep or a merge), computes its aggregates and writes `dir/aggregate.csv`.
pub fn aggregate(dir: &Path) -> Result<Vec<Aggregate>> {
    let (_, table, aggregates) = load_table(dir)?;
    write(&dir.join("aggregate.csv"), &table, &aggregates)?;
    Ok(aggregates)
}

/// Reads the whole sweep in `dir` as [`aggregate()`] does and returns its manifest
/// and aggregates, writing nothing. A shard alone is refused (merge first).
pub fn load(dir: &Path) -> Result<(Manifest, Vec<Aggregate>)> {
    let (manifest, _, aggregates) = load_table(dir)?;
    Ok((manifest, aggregates))
}

fn load_table(dir: &Path) -> Result<(Manifest, Table, Vec<Aggregate>)> {
    let manifest = Manifest::read(&dir.join("sweep.json"))?;
    if let Some(s) = manifest.shard {
        return Err(Error::bad_output(
            dir,
            format!("holds only shard {s} of its sweep; merge the shards first (`swarmfind merge OUT DIR...`)"),
        ));
    }
    let path = dir.join("sweep.csv");
    let table = Table::read_of(&path, &manifest, "sweep.json")?;
    let aggregates = compute(&manifest, &table);
    Ok((manifest, table, aggregates))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::manifest::ManifestKey;
    use crate::sweep::table::Row;

    fn row(id: usize, values: [&str; 2], status: &str, t: Option<f64>, contacts: usize) -> Row {
        let mut r = Row::failed(id, 0, values.iter().map(|v| v.to_string()).collect(), status);
        r.metrics[Metric::AllMembersTime] = t;
        r.metrics[Metric::Contacts] = Some(contacts as f64);
        r
    }

    #[test]
    fn stats_per_key_and_value() {
        let manifest = Manifest {
            format: 1,
            fingerprint: "f".into(),
            sweep_file: "s.toml".into(),
            base: "b.toml".into(),
            backend: "ideal".into(),
            seeds: vec![0],
            grid: vec![
                ManifestKey {
                    key: "a".into(),
                    values: vec!["1".into(), "2".into()],
                },
                ManifestKey {
                    key: "b".into(),
                    values: vec!["x".into(), "y".into()],
                },
            ],
            runs: 4,
            shard: None,
            merged_from: vec![],
            version: "0".into(),
        };
        let table = Table::new(
            vec!["a".into(), "b".into()],
            vec![
                row(0, ["1", "x"], "ok", Some(10.0), 0),
                row(1, ["1", "y"], "ok", None, 2),
                row(2, ["2", "x"], "ok", Some(30.0), 1),
                row(3, ["2", "y"], "simulation failed", Some(1.0), 9),
            ],
        );
        let ag = compute(&manifest, &table);
        assert_eq!(ag.len(), 4);
        let a1 = &ag[0];
        assert_eq!((a1.key.as_str(), a1.value.as_str(), a1.runs, a1.ok), ("a", "1", 2, 2));
        let t = a1.stat(Metric::AllMembersTime);
        assert_eq!((t.n, t.mean, t.min, t.max), (1, Some(10.0), Some(10.0), Some(10.0)));
        let c = a1.stat(Metric::Contacts);
        assert_eq!((c.n, c.mean, c.min, c.max), (2, Some(1.0), Some(0.0), Some(2.0)));
        // The failed run does not count.
        let a2 = &ag[1];
        assert_eq!((a2.runs, a2.ok), (2, 1));
        assert_eq!(a2.stat(Metric::Contacts).max, Some(1.0));
        let by = &ag[3];
        assert_eq!((by.key.as_str(), by.value.as_str()), ("b", "y"));
        let t = by.stat(Metric::AllMembersTime);
        assert_eq!((t.n, t.mean), (0, None));
    }
}
