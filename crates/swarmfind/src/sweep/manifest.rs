//! `sweep.json`: which sweep a directory holds (its fingerprint), and which shard of it.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::spec::{Shard, Sweep};
use crate::backend::BackendKind;
use crate::error::Result;

/// One grid key and its values, as `sweep.csv` writes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestKey {
    /// The dotted key (the `sweep.csv` header).
    pub key: String,
    /// The values, in file order, as `sweep.csv` cells.
    pub values: Vec<String>,
}

/// The contents of `DIR/sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format of this file (1).
    pub format: u32,
    /// [`Sweep::fingerprint`] of the resolved sweep on its backend.
    pub fingerprint: String,
    /// The sweep file, as named when the directory was (last) written.
    pub sweep_file: String,
    /// The base scenario file.
    pub base: String,
    /// The backend that runs every scenario.
    pub backend: String,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// The grid, in file order.
    pub grid: Vec<ManifestKey>,
    /// Runs in the whole sweep (all shards).
    pub runs: usize,
    /// The shard this directory holds; `null` for the whole sweep (run unsharded, or merged).
    pub shard: Option<Shard>,
    /// For a merged table: the shard directories it came from.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<String>,
    /// swarmfind's version.
    pub version: String,
}

impl Manifest {
    /// The manifest of `sweep` on `backend`, shard `shard`.
    pub(crate) fn new(sweep: &Sweep, backend: BackendKind, shard: Option<Shard>) -> Manifest {
        Manifest {
            format: 1,
            fingerprint: sweep.fingerprint(backend),
            sweep_file: sweep.file.display().to_string(),
            base: sweep.base.display().to_string(),
            backend: backend.name().to_string(),
            seeds: sweep.seeds.clone(),
            grid: sweep
                .grid
                .iter()
                .map(|g| ManifestKey {
                    key: g.key.clone(),
                    values: g.cells.clone(),
                })
                .collect(),
            runs: sweep.len(),
            shard,
            merged_from: Vec::new(),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    /// The grid keys.
    pub fn keys(&self) -> Vec<String> {
        self.grid.iter().map(|g| g.key.clone()).collect()
    }

    /// `shard K/N` or `the whole sweep`, for messages.
    pub fn describe_shard(&self) -> String {
        match self.shard {
            Some(s) => format!("shard {s}"),
            None => "the whole sweep".into(),
        }
    }

    /// Writes `sweep.json`, atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::record::json::write(path, self)
    }

    /// Reads `sweep.json`.
    pub fn read(path: &Path) -> Result<Manifest> {
        crate::record::json::read(path, Some("not a sweep manifest"))
    }
}
