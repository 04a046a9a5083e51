//! The standard output directory as an observer: `scenario.json` at the start,
//! `trajectory.csv` and `metrics.csv` (or `.parquet`, by the scenario's
//! `record_format`) streamed at every recorded instant, `contacts.csv` and
//! `summary.json` at the end. Every file is atomic.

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
    format: RecordFormat,
}

impl OutputFiles {
    /// The output files of a run, in `dir` (created when the run starts).
    pub fn new(dir: &Path) -> Self {
        OutputFiles {
            dir: dir.to_path_buf(),
            files: None,
            format: RecordFormat::Csv,
        }
    }
}

impl Observer for OutputFiles {
    fn start(&mut self, scenario: &Scenario) -> Result<()> {
        let dir = &self.dir;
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
        let format = scenario.record_format;
        self.format = format;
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
        Ok(())
    }

    fn finish(&mut self, end: &End) -> Result<()> {
        if let Some((traj, met)) = self.files.take() {
            traj.finish()?;
            met.finish()?;
            remove_other_format(&self.dir, self.format)?;
            contacts::write_csv(&self.dir.join("contacts.csv"), end.contacts)?;
            end.summary.write(&self.dir.join("summary.json"))?;
        }
        Ok(())
    }
}

/// Removes `trajectory` and `metrics` files of the other format that an earlier
/// run left in `dir`, once this run's are in place: the directory then holds one
/// run, and readers cannot pick up a stale file.
fn remove_other_format(dir: &Path, format: RecordFormat) -> Result<()> {
    let other = match format {
        RecordFormat::Csv => RecordFormat::Parquet,
        RecordFormat::Parquet => RecordFormat::Csv,
    };
    for stem in ["trajectory", "metrics"] {
        let path = dir.join(other.file(stem));
        if path.is_file() {
            std::fs::remove_file(&path).map_err(|source| Error::write(&path, source))?;
        }
    }
    Ok(())
}
