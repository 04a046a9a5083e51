//! The standard output directory as an observer: `scenario.json` at the start,
//! the recording of the scenario's `record_format` streamed by its sink
//! (`trajectory.csv` and `metrics.csv`, or `.parquet`, or one `run.mcap`, or a
//! registered sink's files), `contacts.csv` and `summary.json` at the end.
//! Every file is atomic.

use std::path::{Path, PathBuf};

use super::observer::{End, Observer, View};
use super::{atomic, contacts, sink};
use crate::error::{Error, Result};
use crate::scenario::{RecordFormat, Scenario};

/// Writes a run's output files into one directory: the scenario's sink
/// (`record_format`, made by the sink registered under its name) between `scenario.json` and the
/// end's `contacts.csv` and `summary.json`.
pub struct OutputFiles {
    dir: PathBuf,
    sink: Option<Box<dyn Observer + Send>>,
    format: RecordFormat,
}

impl OutputFiles {
    /// The output files of a run, in `dir` (created when the run starts).
    pub fn new(dir: &Path) -> Self {
        OutputFiles {
            dir: dir.to_path_buf(),
            sink: None,
            format: RecordFormat::Csv,
        }
    }
}

impl Observer for OutputFiles {
    fn start(&mut self, scenario: &Scenario) -> Result<()> {
        let dir = &self.dir;
        let format = scenario.record_format.clone();
        // Before anything is written: a sink that cannot be made (a build
        // without the format's feature) leaves the directory as it was.
        let mut sink = sink::make(&format, dir, scenario)?;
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
        sink.start(scenario)?;
        self.sink = Some(sink);
        self.format = format;
        Ok(())
    }

    fn step(&mut self, v: &View) -> Result<()> {
        match self.sink.as_mut() {
            Some(sink) => sink.step(v),
            None => Ok(()),
        }
    }

    fn finish(&mut self, end: &End) -> Result<()> {
        if let Some(mut sink) = self.sink.take() {
            sink.finish(end)?;
            remove_other_format(&self.dir, &self.format)?;
            contacts::write_csv(&self.dir.join("contacts.csv"), end.contacts)?;
            end.summary.write(&self.dir.join("summary.json"))?;
        }
        Ok(())
    }
}

/// Removes the files of the other formats (`trajectory` and `metrics` in CSV or
/// Parquet, `run.mcap`, a registered sink's) that an earlier run left in `dir`,
/// once this run's are in place: the directory then holds one run, and readers
/// cannot pick up a stale file. A file this run's format writes stays.
fn remove_other_format(dir: &Path, format: &RecordFormat) -> Result<()> {
    let own = format.files();
    for other in RecordFormat::all().into_iter().filter(|f| f != format) {
        for name in other.files().iter().filter(|f| !own.contains(f)) {
            let path = dir.join(name);
            if path.is_file() {
                std::fs::remove_file(&path).map_err(|source| Error::write(&path, source))?;
            }
        }
    }
    Ok(())
}
