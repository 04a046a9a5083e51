//! The output directory of a falsification: `worst.toml` (and `shrunk.toml`),
//! `falsify.json` and `history.csv`, each written atomically.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Value;

use super::search::{Evaluation, Falsified, Phase};
use super::spec::Falsification;
use crate::error::{Error, Result};
use crate::record::{atomic, json};

/// One point of `falsify.json`: a run's values and what it measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    /// The scenario file that holds it, beside `falsify.json` (none for a random run).
    pub file: Option<String>,
    /// Its number within its phase, from 1 (as in `history.csv`).
    pub run: usize,
    /// The objective, m (null when the scenario was not valid).
    pub objective: Option<f64>,
    /// Whether it is a contact (a negative objective).
    pub contact: bool,
    /// The varied keys and their values.
    pub values: serde_json::Map<String, serde_json::Value>,
    /// `summary.json`'s `min_robot_distance` of the run.
    pub min_robot_distance: Option<f64>,
    /// `summary.json`'s `min_obstacle_distance` of the run.
    pub min_obstacle_distance: Option<f64>,
    /// `summary.json`'s `status`.
    pub status: String,
}

/// The runs of each phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunCounts {
    /// The optimiser's runs.
    pub optimiser: usize,
    /// The random runs (`--compare-random`).
    pub random: usize,
    /// The shrink's runs.
    pub shrink: usize,
}

/// `falsify.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FalsifyRecord {
    /// The falsification file, as named.
    pub falsification: String,
    /// The base scenario, as the file names it.
    pub base: String,
    /// The backend of every run.
    pub backend: String,
    /// The objective's name.
    pub objective: String,
    /// The search's seed.
    pub seed: u64,
    /// The budget of the search.
    pub budget: usize,
    /// Whether the optimiser found a contact.
    pub contact: bool,
    /// The optimiser's run with the smallest objective (`worst.toml`).
    pub worst: PointRecord,
    /// The contact moved toward the base values (`shrunk.toml`), when a contact was found.
    pub shrunk: Option<PointRecord>,
    /// The random run with the smallest objective, with `--compare-random`.
    pub random: Option<PointRecord>,
    /// The runs of each phase.
    pub runs: RunCounts,
    /// Wall-clock time, s (the one field that differs between reruns).
    pub seconds: f64,
    /// swarmfind's version.
    pub version: String,
}

impl FalsifyRecord {
    /// Reads a `falsify.json`.
    pub fn read(path: &Path) -> Result<Self> {
        json::read(path, Some("falsify.json"))
    }
}

fn json_value(v: &Value) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

fn point(f: &Falsification, e: &Evaluation, file: Option<&str>) -> PointRecord {
    PointRecord {
        file: file.map(str::to_string),
        run: e.run,
        objective: e.objective.is_finite().then_some(e.objective),
        contact: e.contact(),
        values: f
            .keys()
            .into_iter()
            .zip(&e.values)
            .map(|(k, v)| (k, json_value(v)))
            .collect(),
        min_robot_distance: e.min_robot_distance,
        min_obstacle_distance: e.min_obstacle_distance,
        status: e.status.clone(),
    }
}

/// `falsify.json`'s contents for `found`.
pub fn record(f: &Falsification, found: &Falsified) -> FalsifyRecord {
    FalsifyRecord {
        falsification: f.file.display().to_string(),
        base: f.base_name.clone(),
        backend: found.backend.name().to_string(),
        objective: f.objective.name().to_string(),
        seed: f.seed,
        budget: f.budget,
        contact: found.contact(),
        worst: point(f, &found.worst, Some("worst.toml")),
        shrunk: found.shrunk.as_ref().map(|e| point(f, e, Some("shrunk.toml"))),
        random: found.random_worst.as_ref().map(|e| point(f, e, None)),
        runs: RunCounts {
            optimiser: found.runs(Phase::Optimiser),
            random: found.runs(Phase::Random),
            shrink: found.runs(Phase::Shrink),
        },
        seconds: found.seconds,
        version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// A value as a `history.csv` cell: strings bare, everything else as TOML writes it.
fn cell(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A number as a cell: the shortest text that reads back to the same f64 (`inf` for none).
fn number(x: f64) -> String {
    format!("{x}")
}

/// `history.csv`: `phase,run,<keys>,objective,contact,status`, one row per run in order.
pub fn history_csv(f: &Falsification, found: &Falsified, path: &Path) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["phase".to_string(), "run".to_string()];
    header.extend(f.keys());
    header.extend(["objective", "contact", "status"].map(String::from));
    w.write_record(&header).map_err(|e| Error::csv(path, e))?;
    for e in &found.history {
        let mut row = vec![e.phase.name().to_string(), e.run.to_string()];
        row.extend(e.values.iter().map(cell));
        row.push(number(e.objective));
        row.push(u8::from(e.contact()).to_string());
        row.push(e.status.clone());
        w.write_record(&row).map_err(|e| Error::csv(path, e))?;
    }
    w.into_inner().map_err(|e| Error::write(path, e.into_error()))
}

/// The scenario file of `e`: the base with its values written in, after a comment
/// that says where it came from.
pub fn scenario_file(f: &Falsification, found: &Falsified, e: &Evaluation, what: &str) -> String {
    let values: Vec<String> = f
        .keys()
        .iter()
        .zip(&e.values)
        .map(|(k, v)| format!("#   {k} = {v}\n"))
        .collect();
    format!(
        "# {what} of the falsification {} on {}: {} = {} (run {} of the {}).\n\
         # Reproduce it with `swarmfind run FILE --backend {}`. The values written into {}:\n{}\n{}",
        f.file.display(),
        found.backend,
        f.objective,
        number(e.objective),
        e.run,
        e.phase.name(),
        found.backend,
        f.base_name,
        values.concat(),
        f.scenario_text(&e.values)
    )
}

/// Writes `worst.toml`, `shrunk.toml` (after a contact), `falsify.json` and
/// `history.csv` into `out`; the files written come back.
pub fn write(f: &Falsification, found: &Falsified, out: &Path) -> Result<Vec<PathBuf>> {
    atomic::prepare_dir(out)?;
    let mut written = Vec::new();
    let stale = out.join("shrunk.toml");
    if found.shrunk.is_none() && stale.exists() {
        std::fs::remove_file(&stale).map_err(|source| Error::write(&stale, source))?;
    }
    let mut files = vec![("worst.toml", scenario_file(f, found, &found.worst, "The worst run"))];
    if let Some(s) = &found.shrunk {
        files.push((
            "shrunk.toml",
            scenario_file(f, found, s, "The contact shrunk toward the base values"),
        ));
    }
    for (name, text) in files {
        let path = out.join(name);
        atomic::write(&path, text.as_bytes())?;
        written.push(path);
    }
    let path = out.join("history.csv");
    atomic::write(&path, &history_csv(f, found, &path)?)?;
    written.push(path);
    let path = out.join("falsify.json");
    json::write(&path, &record(f, found))?;
    written.push(path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_to_the_bit() {
        for x in [0.1 + 0.2, -1.234_567_890_123_456_7e-7, 1e300, -0.0] {
            assert_eq!(number(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
        assert_eq!(number(f64::INFINITY), "inf");
        assert_eq!(cell(&Value::String("ideal".into())), "ideal");
        assert_eq!(cell(&Value::Float(2.0)), "2.0");
    }
}
