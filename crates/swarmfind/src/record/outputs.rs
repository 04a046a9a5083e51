//! The standard output directory as an observer: `scenario.json` at the start,
//! the recording of the scenario's `record_format` streamed by its sink
//! (`trajectory.csv` and `metrics.csv`, or `.parquet`, or one `run.mcap`, or a
//! registered sink's files), `contacts.csv` and `summary.json` at the end.
//! Every file is atomic.

use std::path::{Path, PathBuf};

use super::observer::{End, Observer, View};
use super::sink::{OutputsMark, Recording};
use super::{atomic, contacts, sink};
use crate::error::{Error, Result};
use crate::scenario::{RecordFormat, Scenario};

/// Writes a run's output files into one directory: the scenario's sink
/// (`record_format`, made by the sink registered under its name) between
/// `scenario.json` and the end's `contacts.csv` and `summary.json`.
pub struct OutputFiles {
    dir: PathBuf,
    recording: Option<Recording>,
    format: RecordFormat,
    /// Started from a checkpoint ([`OutputFiles::resume`]).
    resumed: bool,
}

impl OutputFiles {
    /// The output files of a run, in `dir` (created when the run starts).
    pub fn new(dir: &Path) -> Self {
        OutputFiles {
            dir: dir.to_path_buf(),
            recording: None,
            format: RecordFormat::Csv,
            resumed: false,
        }
    }
}

impl OutputFiles {
    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Whether a run recorded as `format` can be checkpointed: CSV and Parquet
    /// (`run.mcap` is complete only with its summary section, and a registered
    /// sink's state is its own, so neither can be taken up again half-written).
    pub fn check_resumable(dir: &Path, format: &RecordFormat) -> Result<()> {
        match format {
            RecordFormat::Csv | RecordFormat::Parquet => Ok(()),
            other => Err(Error::checkpoint(
                dir.join("checkpoint"),
                format!(
                    "record_format = \"{}\": checkpoints are not supported for this format yet; record the run as CSV or Parquet",
                    other.name()
                ),
            )),
        }
    }

    /// Where the streamed files stand (flushed and synced), for a checkpoint.
    pub fn mark(&mut self) -> Result<OutputsMark> {
        match self.recording.as_mut() {
            Some(Recording::Tables(tables)) => tables.mark(),
            _ => Err(OutputFiles::check_resumable(&self.dir, &self.format)
                .err()
                .unwrap_or_else(|| Error::checkpoint(self.dir.join("checkpoint"), "the output files are not started"))),
        }
    }

    /// Starts the output files of a run resumed from a checkpoint, in place of
    /// [`Observer::start`]: `scenario.json` is written anew (the resumed run's
    /// duration may differ) and the streamed files are taken up where `mark`
    /// left them. The directory is not cleared of temporary files: a killed
    /// run's are what it takes up.
    pub fn resume(&mut self, scenario: &Scenario, mark: &OutputsMark) -> Result<()> {
        let dir = &self.dir;
        let format = scenario.record_format.clone();
        OutputFiles::check_resumable(dir, &format)?;
        let mut recording = sink::make(&format, dir, scenario)?;
        write_scenario_json(dir, scenario)?;
        match &mut recording {
            Recording::Tables(tables) => tables.resume(mark)?,
            Recording::Sink(_) => unreachable!("check_resumable lets only the tables through"),
        }
        self.recording = Some(recording);
        self.format = format;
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
        let format = scenario.record_format.clone();
        // Before anything is written: a sink that cannot be made (a build
        // without the format's feature) leaves the directory as it was.
        let mut recording = sink::make(&format, dir, scenario)?;
        atomic::prepare_dir(dir)?;
        write_scenario_json(dir, scenario)?;
        recording.observer().start(scenario)?;
        self.recording = Some(recording);
        self.format = format;
        Ok(())
    }

    fn step(&mut self, v: &View) -> Result<()> {
        match self.recording.as_mut() {
            Some(recording) => recording.observer().step(v),
            None => Ok(()),
        }
    }

    fn finish(&mut self, end: &End) -> Result<()> {
        if let Some(mut recording) = self.recording.take() {
            recording.observer().finish(end)?;
            remove_other_format(&self.dir, &self.format)?;
            if self.resumed {
                remove_stopped_temporaries(&self.dir, &self.format);
            }
            contacts::write_csv(&self.dir.join("contacts.csv"), end.contacts)?;
            end.summary.write(&self.dir.join("summary.json"))?;
        }
        Ok(())
    }
}

/// Removes the hidden temporary tables that a killed run left in `dir` and a
/// resumed run took up: once the resumed run's tables are in place, a resume
/// from any of its checkpoints takes them up from those instead. Best effort: a
/// file left behind is only litter, which the next run into `dir` clears.
fn remove_stopped_temporaries(dir: &Path, format: &RecordFormat) {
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
