//! Checkpoints: a run's whole state between two steps, in one file that a run
//! resumed from it continues bit for bit (docs/CHECKPOINTS.md).
//!
//! The file is a fixed header and a body:
//!
//! | bytes | what |
//! |---|---|
//! | 0..8 | the magic, `SWARMCKP` |
//! | 8..12 | the format version ([`FORMAT_VERSION`]), u32 little-endian |
//! | 12..20 | the body's length in bytes, u64 little-endian |
//! | 20..24 | the body's CRC-32, u32 little-endian |
//! | 24.. | the body: [`CheckpointInfo`], then the state, in postcard |
//!
//! So a truncated or corrupted file, or one of another format version, is
//! refused before anything in it is decoded; the body's info then says which
//! swarmfind wrote it and for which scenario ([`scenario_hash`]).

use std::path::{Path, PathBuf};

use super::simulation::SimState;
use super::stability_monitor::Departure;
use crate::error::{Error, Result};
use crate::record::{Metrics, OutputsMark};
use crate::scenario::{RecordFormat, Scenario};

/// The first bytes of every checkpoint file.
pub const MAGIC: &[u8; 8] = b"SWARMCKP";

/// The version of the checkpoint format this build writes and reads; a file of
/// another is refused.
pub const FORMAT_VERSION: u32 = 1;

/// The header's length in bytes: the magic, the format version, the body's
/// length and its checksum.
const HEADER: usize = 24;

/// What a checkpoint says about itself, before its state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckpointInfo {
    /// The version of swarmfind that wrote it (`CARGO_PKG_VERSION`); another
    /// version refuses it.
    pub swarmfind_version: String,
    /// The scenario's hash ([`scenario_hash`]).
    pub scenario_hash: u64,
    /// The scenario's name.
    pub scenario_name: String,
    /// The scenario's file, as the run named it (`None` for a scenario from a string).
    pub scenario_file: Option<PathBuf>,
    /// The format of its trajectory and metrics.
    pub record_format: RecordFormat,
    /// The backend's name (`rapier`, `ideal`).
    pub backend: String,
    /// The step the run resumes at: every step before it is done, and the
    /// state of this one is not yet observed.
    pub step: u64,
    /// The simulated time of that step, s.
    pub t: f64,
    /// The duration of the run that wrote it, s.
    pub duration: f64,
    /// Whether that run ended at the first contact.
    pub require_no_contact: bool,
    /// How often that run wrote checkpoints, simulated s.
    pub checkpoint_every: Option<f64>,
}

/// What a checkpoint holds of a run besides its info.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct RunState {
    pub sim: SimState,
    pub metrics: Metrics,
    /// The stability monitor's growth and departure.
    pub monitor: Option<(f64, Option<Departure>)>,
    /// The streamed output files' positions (none for a run without an output directory).
    pub outputs: Option<OutputsMark>,
    /// How many events `events.csv` had reached (none without `[[events]]` or outputs).
    pub events_reached: Option<usize>,
    /// Wall-clock time of the simulation loop so far, s.
    pub wall_seconds: f64,
}

/// A run's whole state between two steps: from [`crate::sim::Run::checkpoint`],
/// or read from a file ([`Checkpoint::read`]); a run resumes from it through
/// [`crate::sim::RunBuilder::resume_from`].
pub struct Checkpoint {
    /// The file it was read from or last written to.
    pub(crate) path: Option<PathBuf>,
    /// What it says about itself.
    pub info: CheckpointInfo,
    pub(crate) state: RunState,
}

impl std::fmt::Debug for Checkpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Checkpoint")
            .field("path", &self.path)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

/// The hash of a scenario that a checkpoint carries: of its canonical record
/// (what `scenario.json` holds), as JSON with sorted keys, leaving out its
/// `duration` (a resumed run may go on for longer) and its `source` (a resumed
/// run may read the same file by another path). The CRC-32 of those bytes in
/// the high 32 bits and their length in the low: a check that a run resumes
/// the scenario it was saved from, not a defence against forgery.
pub fn scenario_hash(scenario: &Scenario) -> u64 {
    let value = serde_json::to_value(scenario.record()).expect("a scenario always serializes");
    hash_record(value)
}

/// [`scenario_hash`] of the text of a `scenario.json`; `None` if it is not JSON.
pub fn scenario_json_hash(text: &str) -> Option<u64> {
    serde_json::from_str(text).ok().map(hash_record)
}

fn hash_record(mut value: serde_json::Value) -> u64 {
    if let Some(map) = value.as_object_mut() {
        map.remove("duration");
        map.remove("source");
    }
    let bytes = serde_json::to_vec(&value).expect("a JSON value always serializes");
    (u64::from(crc32fast::hash(&bytes)) << 32) | (bytes.len() as u64 & 0xffff_ffff)
}

impl Checkpoint {
    pub(crate) fn new(info: CheckpointInfo, state: RunState) -> Self {
        Checkpoint {
            path: None,
            info,
            state,
        }
    }

    /// The file it was read from or last written to.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// An [`Error::Checkpoint`] naming its file.
    pub(crate) fn error(&self, message: impl Into<String>) -> Error {
        Error::checkpoint(self.path.as_deref().unwrap_or(Path::new("(checkpoint)")), message)
    }

    /// The file's bytes: the header, then the body.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let here = self.path.as_deref().unwrap_or(Path::new("(checkpoint)"));
        let body = postcard::to_stdvec(&(&self.info, &self.state))
            .map_err(|e| Error::checkpoint(here, format!("cannot encode: {e}")))?;
        let mut bytes = Vec::with_capacity(HEADER + body.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
        bytes.extend_from_slice(&body);
        Ok(bytes)
    }

    /// Writes it to `path` atomically (a hidden temporary file, synced and
    /// renamed): a crash leaves the previous checkpoint or the new one whole.
    pub fn write(&mut self, path: &Path) -> Result<()> {
        self.path = Some(path.to_path_buf());
        let bytes = self.to_bytes()?;
        crate::record::atomic::write(path, &bytes)
    }

    /// Reads the checkpoint `path`, refusing ([`Error::Checkpoint`], exit code
    /// 2) one that is truncated, corrupted, of another format version, or
    /// written by another version of swarmfind.
    pub fn read(path: &Path) -> Result<Checkpoint> {
        let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
        Checkpoint::from_bytes(&bytes, path)
    }

    /// [`Checkpoint::read`] of bytes in memory; `path` names them in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Checkpoint> {
        let refuse = |m: String| Error::checkpoint(path, m);
        if bytes.len() < HEADER || &bytes[..8] != MAGIC {
            let what = if MAGIC.starts_with(&bytes[..bytes.len().min(8)]) {
                format!("truncated: {} bytes, fewer than its {HEADER}-byte header", bytes.len())
            } else {
                "not a swarmfind checkpoint (no SWARMCKP at its start)".to_string()
            };
            return Err(refuse(what));
        }
        let word = |a: usize, b: usize| -> [u8; 8] {
            let mut w = [0; 8];
            w[..b - a].copy_from_slice(&bytes[a..b]);
            w
        };
        let format = u64::from_le_bytes(word(8, 12)) as u32;
        if format != FORMAT_VERSION {
            return Err(refuse(format!(
                "of format version {format}, and this swarmfind ({}) reads version {FORMAT_VERSION} only",
                env!("CARGO_PKG_VERSION")
            )));
        }
        let len = u64::from_le_bytes(word(12, 20));
        let crc = u64::from_le_bytes(word(20, 24)) as u32;
        let body = &bytes[HEADER..];
        if (body.len() as u64) < len {
            return Err(refuse(format!(
                "truncated: {} bytes, and its header says {}",
                bytes.len(),
                HEADER as u64 + len
            )));
        }
        if body.len() as u64 > len {
            return Err(refuse(format!(
                "{} bytes, more than the {} its header says: not one checkpoint",
                bytes.len(),
                HEADER as u64 + len
            )));
        }
        let actual = crc32fast::hash(body);
        if actual != crc {
            return Err(refuse(format!(
                "corrupted: its checksum is {actual:08x}, and its header says {crc:08x}"
            )));
        }
        let (info, state): (CheckpointInfo, RunState) =
            postcard::from_bytes(body).map_err(|e| refuse(format!("does not decode: {e}")))?;
        if info.swarmfind_version != env!("CARGO_PKG_VERSION") {
            return Err(refuse(format!(
                "written by swarmfind {}, and this is swarmfind {}: resume it with the version that wrote it",
                info.swarmfind_version,
                env!("CARGO_PKG_VERSION")
            )));
        }
        Ok(Checkpoint {
            path: Some(path.to_path_buf()),
            info,
            state,
        })
    }

    /// Refuses ([`Error::Checkpoint`]) a scenario other than the one the
    /// checkpoint was saved from ([`scenario_hash`]; the duration may differ),
    /// or one too short to reach the checkpoint's step.
    pub fn check_scenario(&self, scenario: &Scenario) -> Result<()> {
        let hash = scenario_hash(scenario);
        if hash != self.info.scenario_hash {
            return Err(self.error(format!(
                "saved from another scenario (\"{}\", hash {:016x}) than this one (\"{}\"{}, hash {hash:016x})",
                self.info.scenario_name,
                self.info.scenario_hash,
                scenario.name,
                scenario
                    .source
                    .as_ref()
                    .map(|p| format!(" from {}", p.display()))
                    .unwrap_or_default()
            )));
        }
        if self.info.step > scenario.steps() {
            return Err(self.error(format!(
                "at t = {} s, beyond the run's duration of {} s",
                self.info.t, scenario.duration
            )));
        }
        Ok(())
    }
}
