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
//! | 24.. | the body: [`CheckpointInfo`], then the state, in postcard; a simulation's checkpoint ([`Checkpoint::of_simulation`]) then its setup |
//!
//! So a truncated or corrupted file, or one of another format version, is
//! refused before anything in it is decoded; the body's info then says which
//! swarmfind wrote it and for which scenario ([`scenario_hash`]).
//!
//! A [`crate::sim::Run`]'s checkpoint ends with the state. One of a bare
//! [`Simulation`], stepped by its caller (the Python bindings' `Simulation`),
//! goes on with how it was set up: the scenario's record (as `scenario.json`,
//! so that it can be set up again without the scenario file) and the controller
//! it ran under. A run's checkpoint has nothing after its state: a run is set
//! up again from its scenario file and output directory.

use std::path::{Path, PathBuf};

use super::simulation::{SimState, Simulation};
use super::stability_monitor::Departure;
use crate::control::SensingRanges;
use crate::error::{Error, Result};
use crate::record::{Metrics, OutputsMark};
use crate::scenario::{RecordFormat, Scenario, ScenarioRecord};

/// The first bytes of every checkpoint file.
pub const MAGIC: &[u8; 8] = b"SWARMCKP";

/// The version of the checkpoint format this build writes and reads; a file of
/// another is refused.
pub const FORMAT_VERSION: u32 = 2;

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

impl CheckpointInfo {
    /// The info of `sim`'s state now, written by this version of swarmfind.
    pub(crate) fn of(sim: &Simulation, require_no_contact: bool, checkpoint_every: Option<f64>) -> Self {
        let s = sim.scenario();
        CheckpointInfo {
            swarmfind_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario_hash: scenario_hash(s),
            scenario_name: s.name.clone(),
            scenario_file: s.source.clone(),
            record_format: s.record_format.clone(),
            backend: sim.backend().name().to_string(),
            step: sim.steps_done(),
            t: sim.time(),
            duration: s.duration,
            require_no_contact,
            checkpoint_every,
        }
    }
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

/// How a bare simulation was set up, which its checkpoint carries after the
/// state (none for a run's).
#[derive(serde::Serialize, serde::Deserialize)]
struct Setup {
    /// The scenario's record, as JSON (serde_json's `float_roundtrip`: every
    /// number to the bit).
    record: String,
    /// What the record does not hold of the scenario.
    require_no_contact: bool,
    initial_jitter: f64,
    warnings: Vec<String>,
    /// The controller's name ([`crate::control::Controller::name`]).
    controller: String,
    /// The ranges it sensed with, m.
    ranges: (f64, f64),
}

/// A run's whole state between two steps: from [`crate::sim::Run::checkpoint`],
/// or read from a file ([`Checkpoint::read`]); a run resumes from it through
/// [`crate::sim::RunBuilder::resume_from`]. Or a bare simulation's, from
/// [`Checkpoint::of_simulation`], which [`Checkpoint::restore_simulation`]
/// puts back.
pub struct Checkpoint {
    /// The file it was read from or last written to.
    pub(crate) path: Option<PathBuf>,
    /// What it says about itself.
    pub info: CheckpointInfo,
    pub(crate) state: RunState,
    /// A bare simulation's setup (none for a run's).
    setup: Option<Setup>,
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
            setup: None,
        }
    }

    /// The checkpoint of a simulation stepped by its caller rather than by a
    /// [`crate::sim::Run`], between two steps: its state (as
    /// [`crate::sim::Run::checkpoint`] saves a run's simulation), `metrics` (the
    /// caller's accumulator) and how it was set up: the scenario's record and
    /// the controller's name and ranges. `require_no_contact` is what the
    /// caller checks after each step; it is kept in [`CheckpointInfo`].
    ///
    /// The simulation is taken as its caller holds it between two steps: its
    /// state observed ([`Simulation::observe`]) and `metrics` having taken it
    /// in; [`Checkpoint::restore_simulation`] gives it back so. Refused: a
    /// scenario that [`Scenario::from_record`] cannot set up again.
    pub fn of_simulation(sim: &Simulation, metrics: &Metrics, require_no_contact: bool) -> Result<Checkpoint> {
        let s = sim.scenario();
        let here = Path::new("(checkpoint)");
        let record = s.record();
        // Refused now rather than when it is read back.
        Scenario::from_record(&record).map_err(|e| Error::checkpoint(here, format!("cannot be saved: {e}")))?;
        let record =
            serde_json::to_string(&record).map_err(|e| Error::checkpoint(here, format!("cannot encode: {e}")))?;
        let ranges = sim.controller().ranges();
        let info = CheckpointInfo::of(sim, require_no_contact, None);
        let state = RunState {
            sim: sim.save()?,
            metrics: metrics.clone(),
            monitor: None,
            outputs: None,
            events_reached: None,
            wall_seconds: 0.0,
        };
        Ok(Checkpoint {
            path: None,
            info,
            state,
            setup: Some(Setup {
                record,
                require_no_contact: s.require_no_contact,
                initial_jitter: s.initial_jitter,
                warnings: s.warnings.clone(),
                controller: sim.controller().name().to_string(),
                ranges: (ranges.robots, ranges.obstacles),
            }),
        })
    }

    /// Whether it is a bare simulation's ([`Checkpoint::of_simulation`]) rather than a run's.
    pub fn is_simulation(&self) -> bool {
        self.setup.is_some()
    }

    /// The scenario a simulation's checkpoint was saved from, set up again from
    /// the record it carries ([`Scenario::from_record`], with its
    /// `require_no_contact`, `initial_jitter` and warnings); `None` for a
    /// run's. Refused ([`Error::Checkpoint`]): a record that does not read or
    /// whose hash is not the checkpoint's.
    pub fn scenario(&self) -> Result<Option<Scenario>> {
        let Some(setup) = &self.setup else { return Ok(None) };
        let record: ScenarioRecord =
            serde_json::from_str(&setup.record).map_err(|e| self.error(format!("its scenario does not read: {e}")))?;
        let mut s = Scenario::from_record(&record).map_err(|e| self.error(e.to_string()))?;
        if scenario_hash(&s) != self.info.scenario_hash {
            return Err(self.error("its scenario is not the one its hash names"));
        }
        s.require_no_contact = setup.require_no_contact;
        s.initial_jitter = setup.initial_jitter;
        s.warnings = setup.warnings.clone();
        Ok(Some(s))
    }

    /// The name of the controller a simulation's checkpoint was saved under and
    /// the ranges it sensed with; `None` for a run's.
    pub fn controller(&self) -> Option<(&str, SensingRanges)> {
        self.setup.as_ref().map(|s| {
            let ranges = SensingRanges {
                robots: s.ranges.0,
                obstacles: s.ranges.1,
            };
            (s.controller.as_str(), ranges)
        })
    }

    /// Puts a simulation's checkpoint ([`Checkpoint::of_simulation`]) back into
    /// `sim`, just set up at t = 0 for its scenario (the same one, its duration
    /// aside: [`Checkpoint::check_scenario`]) on the same backend under a
    /// controller of the same name and ranges; then observes the state
    /// ([`Simulation::observe`]), as it was when saved, and returns the
    /// metrics. From there `sim` steps on bit for bit as the saved one would.
    ///
    /// Refused ([`Error::Checkpoint`], and `sim` then is to be dropped): a run's
    /// checkpoint (`swarmfind resume` resumes it), a simulation already
    /// stepped, another scenario, backend or controller, a state that does not
    /// fit.
    pub fn restore_simulation(self, sim: &mut Simulation) -> Result<Metrics> {
        let Some((name, ranges)) = self.controller() else {
            return Err(self.error("a run's checkpoint, not a simulation's: resume it with `swarmfind resume`"));
        };
        if sim.steps_done() != 0 {
            return Err(self.error(format!(
                "restored into a simulation already stepped {} times; it needs one just set up",
                sim.steps_done()
            )));
        }
        self.check_scenario(sim.scenario())?;
        if sim.backend().name() != self.info.backend {
            return Err(self.error(format!(
                "saved from a simulation on {}, and this one is on {}",
                self.info.backend,
                sim.backend().name()
            )));
        }
        let c = sim.controller();
        if c.name() != name || c.ranges() != ranges {
            let r = c.ranges();
            return Err(self.error(format!(
                "saved under the controller `{name}` sensing to ({}, {}) m, and this simulation's is `{}` sensing to ({}, {}) m",
                ranges.robots,
                ranges.obstacles,
                c.name(),
                r.robots,
                r.obstacles
            )));
        }
        if self.state.metrics.first_member_time.len() != sim.scenario().total_robots() {
            return Err(self.error("its metrics are of another number of robots"));
        }
        let here = self.path.clone().unwrap_or_else(|| PathBuf::from("(checkpoint)"));
        let RunState {
            sim: saved, metrics, ..
        } = self.state;
        sim.restore(saved)
            .map_err(|m| Error::checkpoint(&here, format!("does not fit this simulation: {m}")))?;
        // Sensing is a function of the saved state (its noise keyed by the step,
        // the delay buffer written at the same slot again), so observing it anew
        // gives the sets and membership the saved simulation had.
        sim.observe();
        Ok(metrics)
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
        let mut body = postcard::to_stdvec(&(&self.info, &self.state))
            .map_err(|e| Error::checkpoint(here, format!("cannot encode: {e}")))?;
        if let Some(setup) = &self.setup {
            // After the state: a run's checkpoint, without it, ends there.
            body =
                postcard::to_extend(setup, body).map_err(|e| Error::checkpoint(here, format!("cannot encode: {e}")))?;
        }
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
        let ((info, state), rest): ((CheckpointInfo, RunState), &[u8]) =
            postcard::take_from_bytes(body).map_err(|e| refuse(format!("does not decode: {e}")))?;
        let setup = if rest.is_empty() {
            None
        } else {
            let (setup, rest): (Setup, &[u8]) =
                postcard::take_from_bytes(rest).map_err(|e| refuse(format!("does not decode: {e}")))?;
            if !rest.is_empty() {
                return Err(refuse(format!("does not decode: {} bytes after its end", rest.len())));
            }
            Some(setup)
        };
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
            setup,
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
