//! `swarmfind merge OUT DIR...`: the shards of one sweep joined into the table an unsharded run writes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::aggregate;
use super::manifest::Manifest;
use super::table::{Row, Table};
use crate::error::{Error, Result};
use crate::record::atomic;

/// What a merge did.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// The sweep's fingerprint.
    pub fingerprint: String,
    /// Number of shard directories merged.
    pub shards: usize,
    /// The merged table, written to `OUT/sweep.csv`.
    pub table: Table,
}

/// Up to ten ids, then how many more.
fn some_ids(ids: &[usize]) -> String {
    let shown: Vec<String> = ids.iter().take(10).map(usize::to_string).collect();
    if ids.len() > 10 {
        format!("{} and {} more", shown.join(", "), ids.len() - 10)
    } else {
        shown.join(", ")
    }
}

/// Merges the shard directories `dirs` (each written by `swarmfind sweep --shard K/N`)
/// into `out`: `sweep.csv` (every run, in run id order), `sweep.json` (the whole
/// sweep) and `aggregate.csv`. Refuses shards of different sweeps, a run held by
/// two shards, a shard without all its runs, and runs that no shard holds.
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<MergeReport> {
    let Some(first) = dirs.first() else {
        return Err(Error::bad_output(out, "no shard directory to merge"));
    };
    let mut shards: Vec<(PathBuf, Manifest, Table)> = Vec::new();
    for dir in dirs {
        let mpath = dir.join("sweep.json");
        if !mpath.is_file() {
            return Err(Error::bad_output(dir, "not a sweep directory: it has no sweep.json"));
        }
        let manifest = Manifest::read(&mpath)?;
        let tpath = dir.join("sweep.csv");
        if !tpath.is_file() {
            return Err(Error::bad_output(
                dir,
                format!(
                    "{} has not finished: it has no sweep.csv (run `swarmfind sweep` on it again to complete it)",
                    manifest.describe_shard()
                ),
            ));
        }
        let table = Table::read_of(&tpath, &manifest, "its sweep.json")?;
        if let Some((other, _, _)) = shards.iter().find(|(d, _, _)| same_dir(d, dir)) {
            return Err(Error::bad_output(
                dir,
                format!("is given twice (also as {})", other.display()),
            ));
        }
        shards.push((dir.clone(), manifest, table));
    }

    let reference = &shards[0].1;
    for (dir, m, _) in &shards[1..] {
        if m.fingerprint != reference.fingerprint {
            return Err(Error::bad_output(
                dir,
                format!(
                    "holds another sweep than {}: fingerprint {} (sweep file {}, backend {}) against {} (sweep file {}, backend {})",
                    first.display(),
                    m.fingerprint,
                    m.sweep_file,
                    m.backend,
                    reference.fingerprint,
                    reference.sweep_file,
                    reference.backend
                ),
            ));
        }
    }

    // The shards ran with the same registered metrics (the same binary).
    let (first_dir, _, first_table) = &shards[0];
    for (dir, _, table) in &shards[1..] {
        if table.custom_metrics != first_table.custom_metrics {
            return Err(Error::bad_output(
                dir.join("sweep.csv"),
                format!(
                    "its registered metric columns ({}) are not those of {} ({}): merge shards of one binary",
                    table.custom_metrics.join(", "),
                    first_dir.display(),
                    first_table.custom_metrics.join(", ")
                ),
            ));
        }
    }

    // Every shard holds exactly its runs, and no run is in two shards.
    let runs = reference.runs;
    let mut by_id: BTreeMap<usize, (&Path, &Manifest, &Row)> = BTreeMap::new();
    for (dir, m, table) in &shards {
        let expected: Vec<usize> = (0..runs).filter(|&id| m.shard.is_none_or(|s| s.holds(id))).collect();
        let got: Vec<usize> = table.rows.iter().map(|r| r.run_id).collect();
        if got != expected {
            let missing: Vec<usize> = expected.iter().copied().filter(|id| !got.contains(id)).collect();
            let extra: Vec<usize> = got.iter().copied().filter(|id| !expected.contains(id)).collect();
            return Err(Error::bad_output(
                dir.join("sweep.csv"),
                format!(
                    "does not hold exactly the runs of {} ({} of them, in order){}{}",
                    m.describe_shard(),
                    expected.len(),
                    if missing.is_empty() {
                        String::new()
                    } else {
                        format!("; missing runs {}", some_ids(&missing))
                    },
                    if extra.is_empty() {
                        String::new()
                    } else {
                        format!("; unexpected runs {}", some_ids(&extra))
                    }
                ),
            ));
        }
        for row in &table.rows {
            if let Some((other, om, _)) = by_id.get(&row.run_id) {
                return Err(Error::bad_output(
                    dir,
                    format!(
                        "{} overlaps {} of {}: both hold run {}",
                        m.describe_shard(),
                        om.describe_shard(),
                        other.display(),
                        row.run_id
                    ),
                ));
            }
            by_id.insert(row.run_id, (dir, m, row));
        }
    }
    let missing: Vec<usize> = (0..runs).filter(|id| !by_id.contains_key(id)).collect();
    if !missing.is_empty() {
        let n = reference.shard.map(|s| s.n);
        let hint = match n {
            Some(n) if shards.iter().all(|(_, m, _)| m.shard.map(|s| s.n) == Some(n)) => {
                let have: Vec<usize> = shards.iter().filter_map(|(_, m, _)| m.shard.map(|s| s.k)).collect();
                let lacking: Vec<String> = (1..=n)
                    .filter(|k| !have.contains(k))
                    .map(|k| format!("{k}/{n}"))
                    .collect();
                format!(" (no directory for shard {})", lacking.join(", "))
            }
            _ => String::new(),
        };
        return Err(Error::bad_output(
            out,
            format!(
                "the shards do not cover the sweep: {} of its {runs} runs are missing: {}{hint}",
                missing.len(),
                some_ids(&missing)
            ),
        ));
    }

    // The output directory: new, or an earlier merge of this same sweep.
    let opath = out.join("sweep.json");
    if opath.exists() {
        let old = Manifest::read(&opath)?;
        if old.fingerprint != reference.fingerprint || old.shard.is_some() {
            return Err(Error::bad_output(
                &opath,
                format!(
                    "the output directory already holds {} of a sweep with fingerprint {}; give another OUT",
                    old.describe_shard(),
                    old.fingerprint
                ),
            ));
        }
    }
    let table = Table {
        keys: reference.keys(),
        rows: by_id.into_values().map(|(_, _, r)| r.clone()).collect(),
        custom_metrics: first_table.custom_metrics.clone(),
    };
    let mut manifest = reference.clone();
    manifest.shard = None;
    manifest.merged_from = shards.iter().map(|(d, _, _)| d.display().to_string()).collect();
    atomic::prepare_dir(out)?;
    table.write(&out.join("sweep.csv"))?;
    manifest.write(&opath)?;
    aggregate::write(
        &out.join("aggregate.csv"),
        &table,
        &aggregate::compute(&manifest, &table),
    )?;
    Ok(MergeReport {
        fingerprint: manifest.fingerprint,
        shards: shards.len(),
        table,
    })
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
