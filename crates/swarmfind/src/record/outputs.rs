//! The standard output directory as an observer: `scenario.json` at the start,
//! `trajectory.csv` and `metrics.csv` (or `.parquet`, or one `run.mcap`, by the
//! scenario's `record_format`) streamed at every recorded instant, `contacts.csv`
//! and `summary.json` at the end. Every file is atomic.

use std::path::{Path, PathBuf};

use super::observer::{End, Observer, View};
use super::table::TableMark;
use super::trajectory::{MetricsWriter, TrajectoryWriter};
use super::{atomic, contacts};
use crate::error::{Error, Result};
use crate::scenario::{RecordFormat, Scenario};

/// Writes a run's output files into one directory.
pub struct OutputFiles {
    dir: PathBuf,
    files: Option<(TrajectoryWriter, MetricsWriter)>,
    /// The recording when it is an observer of its own rather than the two
    /// tables (`recorder`: `run.mcap`).
    recorder: Option<Box<dyn Observer + Send>>,
    format: RecordFormat,
    /// Started from a checkpoint ([`OutputFiles::resume`]).
    resumed: bool,
}

impl OutputFiles {
    /// The output files of a run, in `dir` (created when the run starts).
    pub fn new(dir: &Path) -> Self {
        OutputFiles {
            dir: dir.to_path_buf(),
            files: None,
            recorder: None,
            format: RecordFormat::Csv,
            resumed: false,
        }
    }
}

/// Where the streamed output files stood at a checkpoint ([`OutputFiles::mark`]).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OutputsMark {
    /// `trajectory.csv`.
    pub trajectory: TableMark,
    /// `metrics.csv`.
    pub metrics: TableMark,
}

impl OutputFiles {
    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Whether a run recorded as `format` can be checkpointed: CSV only, so far
    /// (a Parquet file is complete only with its footer, and `run.mcap` with its
    /// summary section, so neither can be taken up again half-written).
    pub fn check_resumable(dir: &Path, format: RecordFormat) -> Result<()> {
        match format {
            RecordFormat::Csv => Ok(()),
            other => Err(Error::checkpoint(
                dir.join("checkpoint"),
                format!(
                    "record_format = \"{}\": checkpoints are not supported for this format yet; record the run as CSV",
                    other.name()
                ),
            )),
        }
    }

    /// Where the streamed files stand (flushed and synced), for a checkpoint.
    pub fn mark(&mut self) -> Result<OutputsMark> {
        match self.files.as_mut() {
            Some((traj, met)) => Ok(OutputsMark {
                trajectory: traj.mark()?,
                metrics: met.mark()?,
            }),
            None => Err(OutputFiles::check_resumable(&self.dir, self.format)
                .err()
                .unwrap_or_else(|| Error::checkpoint(self.dir.join("checkpoint"), "the output files are not started"))),
        }
    }

    /// Starts the output files of a run resumed from a checkpoint, in place of
    /// [`Observer::start`]: `scenario.json` is written anew (the resumed run's
    /// duration may differ) and the streamed files are taken up where `mark`
    /// left them ([`TrajectoryWriter::resume_in`]). The directory is not
    /// cleared of temporary files: a killed run's are what it takes up.
    pub fn resume(&mut self, scenario: &Scenario, mark: &OutputsMark) -> Result<()> {
        let dir = &self.dir;
        let format = scenario.record_format;
        OutputFiles::check_resumable(dir, format)?;
        write_scenario_json(dir, scenario)?;
        self.format = format;
        self.files = Some((
            TrajectoryWriter::resume_in(
                &dir.join(format.file("trajectory")),
                format,
                scenario.has_unicycles(),
                &mark.trajectory,
            )?,
            MetricsWriter::resume_as(&dir.join(format.file("metrics")), format, &mark.metrics)?,
        ));
        self.resumed = true;
        Ok(())
    }
}

/// `scenario.json`: the resolved scenario, pretty for people, compact for large
/// swarms, where it would run to megabytes.
fn write_scenario_json(dir: &Path, scenario: &Scenario) -> Result<()> {
    atomic::write(&dir.join("scenario.json"), scenario_json(scenario).as_bytes())
}

/// The text of `scenario.json` for `scenario`.
pub fn scenario_json(scenario: &Scenario) -> String {
    let record = scenario.record();
    let mut json = if record.robots.len() <= 1000 {
        serde_json::to_string_pretty(&record)
    } else {
        serde_json::to_string(&record)
    }
    .expect("a scenario always serializes");
    json.push('\n');
    json
}

impl Observer for OutputFiles {
    fn start(&mut self, scenario: &Scenario) -> Result<()> {
        let dir = &self.dir;
        let format = scenario.record_format;
        // Before anything is written: a build without the format's feature writes nothing.
        let mut recorder = recorder(dir, format)?;
        atomic::prepare_dir(dir)?;
        write_scenario_json(dir, scenario)?;
        self.format = format;
        if let Some(r) = recorder.as_mut() {
            r.start(scenario)?;
            self.recorder = recorder;
            return Ok(());
        }
        self.files = Some((
            TrajectoryWriter::create_in(&dir.join(format.file("trajectory")), format, scenario.has_unicycles())?,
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
        if let Some(r) = self.recorder.as_mut() {
            r.step(v)?;
        }
        Ok(())
    }

    fn finish(&mut self, end: &End) -> Result<()> {
        let recorded = if let Some((traj, met)) = self.files.take() {
            traj.finish()?;
            met.finish()?;
            true
        } else if let Some(mut r) = self.recorder.take() {
            r.finish(end)?;
            true
        } else {
            false
        };
        if recorded {
            remove_other_format(&self.dir, self.format)?;
            if self.resumed {
                remove_stopped_temporaries(&self.dir, self.format);
            }
            contacts::write_csv(&self.dir.join("contacts.csv"), end.contacts)?;
            end.summary.write(&self.dir.join("summary.json"))?;
        }
        Ok(())
    }
}

/// The recorder of a format that is not the two tables (MCAP: `run.mcap`, by
/// `record::mcap::McapWriter`); `None` for CSV and Parquet. The one place that
/// maps a format to such an observer: each is self-contained, made from a path.
fn recorder(dir: &Path, format: RecordFormat) -> Result<Option<Box<dyn Observer + Send>>> {
    match format {
        RecordFormat::Csv | RecordFormat::Parquet => Ok(None),
        #[cfg(feature = "mcap")]
        RecordFormat::Mcap => Ok(Some(Box::new(super::mcap::McapWriter::new(&dir.join("run.mcap"))))),
        #[cfg(not(feature = "mcap"))]
        RecordFormat::Mcap => Err(Error::MissingFeature {
            feature: "mcap",
            what: format!("{}: record_format = \"mcap\"", dir.join("run.mcap").display()),
        }),
    }
}

/// Removes the hidden temporary tables that a killed run left in `dir` and a
/// resumed run took up: once the resumed run's tables are in place, a resume
/// from any of its checkpoints takes them up from those instead. Best effort: a
/// file left behind is only litter, which the next run into `dir` clears.
fn remove_stopped_temporaries(dir: &Path, format: RecordFormat) {
    let prefixes = [
        format!(".{}.tmp.", format.file("trajectory")),
        format!(".{}.tmp.", format.file("metrics")),
    ];
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if prefixes.iter().any(|p| name.starts_with(p.as_str())) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Removes the files of the other formats (`trajectory` and `metrics` in CSV or
/// Parquet, `run.mcap`) that an earlier run left in `dir`, once this run's are in
/// place: the directory then holds one run, and readers cannot pick up a stale file.
fn remove_other_format(dir: &Path, format: RecordFormat) -> Result<()> {
    for other in RecordFormat::ALL.into_iter().filter(|&f| f != format) {
        for name in other.files() {
            let path = dir.join(name);
            if path.is_file() {
                std::fs::remove_file(&path).map_err(|source| Error::write(&path, source))?;
            }
        }
    }
    Ok(())
}
