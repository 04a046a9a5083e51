//! Output sinks: what records a run into its output directory, by the name a
//! scenario gives in `record_format`.
//!
//! A sink is an [`Observer`] made for one run from the output directory and
//! the scenario. The built-in ones are entries of the same list as a user's
//! (`swarmfind::registry::Registry::sink`): `csv` and `parquet` write the two
//! tables, `trajectory` and `metrics`, at every recorded instant; `mcap` writes
//! one `run.mcap`. Whichever it is, [`OutputFiles`](super::OutputFiles) writes
//! `scenario.json` before it starts and `contacts.csv` and `summary.json`
//! after it finishes.

use std::path::{Path, PathBuf};
use std::sync::{LazyLock, OnceLock};

use super::mark::TableMark;
use super::observer::{End, Observer, View};
use super::trajectory::{MetricsWriter, TrajectoryWriter};
use crate::error::{Error, Result};
use crate::scenario::{RecordFormat, Scenario};

/// Where the streamed output files stood at a checkpoint
/// ([`OutputFiles::mark`](super::OutputFiles::mark)): the two tables of the
/// built-in sinks, the only recording a checkpoint takes up again.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OutputsMark {
    /// `trajectory.csv`.
    pub trajectory: TableMark,
    /// `metrics.csv`.
    pub metrics: TableMark,
}

/// Makes a run's sink from the output directory (created by the time the sink
/// starts) and the scenario. An error here ends the run before any file is written.
pub(crate) type MakeSink = dyn Fn(&Path, &Scenario) -> Result<Recording> + Send + Sync;

/// A run's recording, as its sink made it: the built-in tables, which a
/// checkpoint can take up again (`OutputFiles::mark` and `resume`), or any
/// other sink, an observer whose state is its own.
pub(crate) enum Recording {
    /// `csv` and `parquet`.
    Tables(Box<Tables>),
    /// `mcap`, and every registered sink.
    Sink(Box<dyn Observer + Send>),
}

impl Recording {
    /// The recording as the observer of the run.
    pub(crate) fn observer(&mut self) -> &mut dyn Observer {
        match self {
            Recording::Tables(t) => t.as_mut(),
            Recording::Sink(s) => s.as_mut(),
        }
    }
}

/// One sink, by its `record_format` name (its files are the scenario
/// catalogue's, under the same name).
pub(crate) struct SinkEntry {
    /// `record_format`.
    pub name: String,
    /// Makes the sink of one run.
    pub make: Box<MakeSink>,
}

static INSTALLED: OnceLock<Vec<SinkEntry>> = OnceLock::new();

/// The built-in sinks: what a process without a registry of its own has.
static BUILTIN: LazyLock<Vec<SinkEntry>> = LazyLock::new(builtin);

/// The built-in sinks, registered as a user's are.
pub(crate) fn builtin() -> Vec<SinkEntry> {
    let entry = |name: &str, make: Box<MakeSink>| SinkEntry {
        name: name.to_string(),
        make,
    };
    vec![
        entry(
            "csv",
            Box::new(|dir, s| Ok(Recording::Tables(Box::new(Tables::new(dir, RecordFormat::Csv, s))))),
        ),
        entry("parquet", Box::new(parquet)),
        entry("mcap", Box::new(mcap)),
    ]
}

fn parquet(dir: &Path, s: &Scenario) -> Result<Recording> {
    if cfg!(feature = "parquet") {
        Ok(Recording::Tables(Box::new(Tables::new(dir, RecordFormat::Parquet, s))))
    } else {
        Err(Error::MissingFeature {
            feature: "parquet",
            what: format!(
                "{}: record_format = \"parquet\"",
                dir.join("trajectory.parquet").display()
            ),
        })
    }
}

#[cfg(feature = "mcap")]
fn mcap(dir: &Path, _: &Scenario) -> Result<Recording> {
    Ok(Recording::Sink(Box::new(super::mcap::McapWriter::new(
        &dir.join("run.mcap"),
    ))))
}

#[cfg(not(feature = "mcap"))]
fn mcap(dir: &Path, _: &Scenario) -> Result<Recording> {
    Err(Error::MissingFeature {
        feature: "mcap",
        what: format!("{}: record_format = \"mcap\"", dir.join("run.mcap").display()),
    })
}

/// Makes `entries` the process's sinks; `false` if they were installed already.
pub(crate) fn install(entries: Vec<SinkEntry>) -> bool {
    INSTALLED.set(entries).is_ok()
}

/// The sink of `format` for a run of `scenario` into `dir`.
pub(crate) fn make(format: &RecordFormat, dir: &Path, scenario: &Scenario) -> Result<Recording> {
    let entries = INSTALLED.get().unwrap_or(&BUILTIN);
    match entries.iter().find(|e| e.name == format.name()) {
        Some(e) => (e.make)(dir, scenario),
        // The loader checks the name against the catalogue, which the registry
        // fills with the sinks: only a scenario edited in code gets here.
        None => Err(Error::Registry {
            message: format!(
                "no output sink is registered as `{format}` in this process (registered: {})",
                entries.iter().map(|e| e.name.as_str()).collect::<Vec<_>>().join(", ")
            ),
        }),
    }
}

/// The built-in `csv` and `parquet` sinks: `trajectory` and `metrics` as two
/// tables, a row per robot and a row per recorded instant.
pub(crate) struct Tables {
    dir: PathBuf,
    format: RecordFormat,
    unicycles: bool,
    files: Option<(TrajectoryWriter, MetricsWriter)>,
}

impl Tables {
    fn new(dir: &Path, format: RecordFormat, scenario: &Scenario) -> Self {
        Tables {
            dir: dir.to_path_buf(),
            format,
            unicycles: scenario.has_unicycles(),
            files: None,
        }
    }
}

impl Tables {
    /// Where the two tables stand (flushed and synced), for a checkpoint.
    pub(crate) fn mark(&mut self) -> Result<OutputsMark> {
        match self.files.as_mut() {
            Some((traj, met)) => Ok(OutputsMark {
                trajectory: traj.mark()?,
                metrics: met.mark()?,
            }),
            None => Err(Error::checkpoint(
                self.dir.join("checkpoint"),
                "the output files are not started",
            )),
        }
    }

    /// Takes the two tables up where `mark` left them, in place of [`Observer::start`].
    pub(crate) fn resume(&mut self, mark: &OutputsMark) -> Result<()> {
        let (dir, format) = (&self.dir, &self.format);
        self.files = Some((
            TrajectoryWriter::resume_in(
                &dir.join(format.file("trajectory")),
                format,
                self.unicycles,
                &mark.trajectory,
            )?,
            MetricsWriter::resume_as(&dir.join(format.file("metrics")), format, &mark.metrics)?,
        ));
        Ok(())
    }
}

impl Observer for Tables {
    fn start(&mut self, _: &Scenario) -> Result<()> {
        let (dir, format) = (&self.dir, &self.format);
        self.files = Some((
            TrajectoryWriter::create_in(&dir.join(format.file("trajectory")), format, self.unicycles)?,
            MetricsWriter::create_as(&dir.join(format.file("metrics")), format)?,
        ));
        Ok(())
    }

    fn step(&mut self, v: &View) -> Result<()> {
        if let (Some(instant), Some((traj, met))) = (v.instant, self.files.as_mut()) {
            // (`remove`/`add` events are refused in scenarios with unicycles.)
            match v.present {
                Some(present) => traj.record_present(v.t, v.positions, v.velocities, v.members, present)?,
                None => traj.record_with(v.t, v.positions, v.velocities, v.members, v.headings, v.turn_rates)?,
            }
            met.record(instant)?;
        }
        Ok(())
    }

    fn finish(&mut self, _: &End) -> Result<()> {
        if let Some((traj, met)) = self.files.take() {
            traj.finish()?;
            met.finish()?;
        }
        Ok(())
    }
}
