//! The standard output directory as an observer: `scenario.json` at the start,
//! `trajectory.csv` and `metrics.csv` (or `.parquet`, or one `run.mcap`, by the
//! scenario's `record_format`) streamed at every recorded instant, `contacts.csv`
//! and `summary.json` at the end. Every file is atomic.

use std::path::{Path, PathBuf};

use super::observer::{End, Observer, View};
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
}

impl OutputFiles {
    /// The output files of a run, in `dir` (created when the run starts).
    pub fn new(dir: &Path) -> Self {
        OutputFiles {
            dir: dir.to_path_buf(),
            files: None,
            recorder: None,
            format: RecordFormat::Csv,
        }
    }
}

impl Observer for OutputFiles {
    fn start(&mut self, scenario: &Scenario) -> Result<()> {
        let dir = &self.dir;
        let format = scenario.record_format;
        // Before anything is written: a build without the format's feature writes nothing.
        let mut recorder = recorder(dir, format)?;
        atomic::prepare_dir(dir)?;
        let record = scenario.record();
        // Pretty for people; compact for large swarms, where it would run to megabytes.
        let mut json = if record.robots.len() <= 1000 {
            serde_json::to_string_pretty(&record)
        } else {
            serde_json::to_string(&record)
        }
        .expect("a scenario always serializes");
        json.push('\n');
        atomic::write(&dir.join("scenario.json"), json.as_bytes())?;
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
