//! The sweep file: a base scenario, seeds, and a grid of scenario keys, each with its values.
//!
//! ```toml
//! base = "paper_fig8_9.toml"        # relative to the sweep file
//! seeds = [1, 2, 3]                 # each sets the scenario's `seed`
//! backend = "ideal"                 # optional
//! [grid]                            # any scenario key, by dotted path
//! "params.link.k3" = [1.2, 1.8]
//! duration = [300.0]
//! ```
//!
//! Runs are the cross product of the grid and the seeds. Run ids count from 0
//! with the grid keys in file order, the first key varying slowest and the
//! seeds fastest (like nested loops written in the order of the file, the seed
//! loop innermost).

//!
//! This file holds the checked sweep and its runs; `parse.rs` reads and checks the file.

use std::ops::Range;
use std::path::PathBuf;

use serde::Serialize;
use toml::Value;

use super::dotted::{Seg, path_string, set_path};
use crate::backend::BackendKind;
use crate::error::Result;
use crate::scenario::Scenario;

/// The most runs one sweep may have.
pub const MAX_RUNS: usize = 1_000_000_000;

/// One grid key and its values.
#[derive(Debug, Clone)]
pub struct GridKey {
    /// The key as written in the sweep file (nested tables joined by dots); the `sweep.csv` header.
    pub key: String,
    pub(super) path: Vec<Seg>,
    pub(super) span: Range<usize>,
    /// The values, in file order.
    pub values: Vec<Value>,
    /// The values as `sweep.csv` cells.
    pub cells: Vec<String>,
}

/// One run of a sweep: its id, seed and the index of its value of each grid key.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunPoint {
    /// Run id, from 0.
    pub id: usize,
    /// The scenario's seed.
    pub seed: u64,
    /// For each grid key (in file order), the index of this run's value.
    pub values: Vec<usize>,
}

/// A parsed and checked sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file, as named.
    pub file: PathBuf,
    /// The base scenario file, resolved against the sweep file's directory.
    pub base: PathBuf,
    /// The base as the sweep file writes it (run labels use it, so that they do not
    /// depend on the directory the sweep was started from).
    pub base_name: String,
    pub(super) base_table: toml::Table,
    /// The seeds, in file order (the base scenario's seed if the file lists none).
    pub seeds: Vec<u64>,
    /// The backend the sweep file asks for, if any.
    pub backend: Option<BackendKind>,
    /// The grid keys, in file order.
    pub grid: Vec<GridKey>,
}

impl Sweep {
    /// Number of runs: the product of the grid's value counts, times the seeds.
    pub fn len(&self) -> usize {
        self.grid.iter().map(|g| g.values.len()).product::<usize>() * self.seeds.len()
    }

    /// Whether the sweep has no run (never: every key and `seeds` hold at least one value).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid keys as `sweep.csv` headers, in file order.
    pub fn keys(&self) -> Vec<String> {
        self.grid.iter().map(|g| g.key.clone()).collect()
    }

    /// Run `id`'s seed and values (`id < len()`): seeds vary fastest, the first grid key slowest.
    pub fn point(&self, id: usize) -> RunPoint {
        let mut rest = id;
        let seed = self.seeds[rest % self.seeds.len()];
        rest /= self.seeds.len();
        let mut values = vec![0; self.grid.len()];
        for (k, g) in self.grid.iter().enumerate().rev() {
            values[k] = rest % g.values.len();
            rest /= g.values.len();
        }
        RunPoint { id, seed, values }
    }

    /// The `sweep.csv` cells of run `id`'s grid values.
    pub fn cells(&self, point: &RunPoint) -> Vec<String> {
        self.grid
            .iter()
            .zip(&point.values)
            .map(|(g, &v)| g.cells[v].clone())
            .collect()
    }

    /// How run `point` is named: `base.toml [run 3: params.link.k3 = 1.8, seed = 2]`.
    pub fn label(&self, point: &RunPoint) -> String {
        let mut parts: Vec<String> = self
            .grid
            .iter()
            .zip(&point.values)
            .map(|(g, &v)| format!("{} = {}", g.key, g.values[v]))
            .collect();
        parts.push(format!("seed = {}", point.seed));
        format!("{} [run {}: {}]", self.base_name, point.id, parts.join(", "))
    }

    /// The scenario text of run `point`: the base with the run's grid values and seed set.
    pub fn scenario_text(&self, point: &RunPoint) -> String {
        let mut table = self.base_table.clone();
        for (g, &v) in self.grid.iter().zip(&point.values) {
            // Checked in `from_toml`: the path exists or can be made.
            let _ = set_path(&mut table, &g.path, g.values[v].clone());
        }
        table.insert("seed".into(), Value::Integer(point.seed as i64));
        toml::to_string(&table).expect("a TOML table always serializes")
    }

    /// The validated scenario of run `point`. An error names the run (see [`Sweep::label`]);
    /// its line and column are those of [`Sweep::scenario_text`], which a sweep saves as
    /// `runs/<id>/scenario.toml`.
    pub fn scenario(&self, point: &RunPoint) -> Result<Scenario> {
        let label = format!("{} (as runs/{}/scenario.toml)", self.label(point), point.id);
        Scenario::from_toml_of(&self.scenario_text(point), &label, &self.base)
    }

    /// A fingerprint of the resolved sweep on `backend`: the base scenario's content
    /// (parsed, so comments and layout do not count), the seeds, the grid and the backend.
    pub fn fingerprint(&self, backend: BackendKind) -> String {
        #[derive(Serialize)]
        struct Canonical<'a> {
            format: u32,
            base: String,
            seeds: &'a [u64],
            grid: Vec<(String, Vec<String>)>,
            backend: &'a str,
        }
        let c = Canonical {
            format: 1,
            base: toml::to_string(&self.base_table).unwrap_or_default(),
            seeds: &self.seeds,
            grid: self
                .grid
                .iter()
                .map(|g| (path_string(&g.path), g.values.iter().map(Value::to_string).collect()))
                .collect(),
            backend: backend.name(),
        };
        let json = serde_json::to_string(&c).expect("plain data always serializes");
        format!("{:016x}", fnv1a64(json.as_bytes()))
    }
}

/// 64-bit FNV-1a: small, stable across platforms and Rust versions (unlike `DefaultHasher`).
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_keys_in_file_order_and_run_points() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("b.toml"),
            "duration = 1.0\n[[robots]]\nposition = [0.0, 0.0]\n[target]\nkind = \"linear\"\n",
        )
        .unwrap();
        let text = "base = \"b.toml\"\nseeds = [7, 8]\n[grid]\nparams.link.k3 = [1.0, 2.0, 3.0]\n\
                    duration = [5.0, 6.0]\nparams.vap.gain = [2.4]\n";
        let s = Sweep::from_toml(text, "s.toml", dir.path()).unwrap();
        assert_eq!(s.keys(), ["params.link.k3", "duration", "params.vap.gain"]);
        assert_eq!(s.len(), 12);
        let p = s.point(7);
        // 7 = ((k3 1 * 2 + duration 1) * 1 + gain 0) * 2 + seed 1
        assert_eq!((p.seed, p.values.clone()), (8, vec![1, 1, 0]));
        assert_eq!(s.cells(&p), ["2.0", "6.0", "2.4"]);
        assert_eq!(
            s.label(&p),
            "b.toml [run 7: params.link.k3 = 2.0, duration = 6.0, params.vap.gain = 2.4, seed = 8]"
        );
        let t: toml::Table = s.scenario_text(&p).parse().unwrap();
        assert_eq!((t["duration"].as_float(), t["seed"].as_integer()), (Some(6.0), Some(8)));
        assert_eq!(t["params"]["link"]["k3"].as_float(), Some(2.0));
        assert_eq!(s.point(0).values, vec![0, 0, 0]);
        assert_eq!(s.point(11).values, vec![2, 1, 0]);
        // Without seeds, the base scenario's own seed (0 here) is the one seed.
        let s = Sweep::from_toml("base = \"b.toml\"\n", "s.toml", dir.path()).unwrap();
        assert_eq!((s.seeds.clone(), s.len()), (vec![0], 1));
    }

    #[test]
    fn fnv_reference_values() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
    }
}
