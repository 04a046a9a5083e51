//! `events.csv`: the fault events of a run (`[[events]]`; docs/OUTPUTS.md),
//! `t,kind,robot`, one row per event the run reached, in time order.
//!
//! An [`Observer`]: an event at step s happened once the run takes in the state of
//! step s (the forces computed from it on are affected). Written atomically when
//! the run finishes; the run adds it to the output directory only for a scenario
//! with events.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::atomic::AtomicFile;
use super::observer::{End, Observer, View};
use crate::error::{Error, Result};
use crate::model::Event;

/// Writes `events.csv` into a run's output directory.
pub struct EventsFile {
    path: PathBuf,
    happened: Vec<Event>,
    next: usize,
}

impl EventsFile {
    /// The events file of a run whose outputs go to `dir`.
    pub fn new(dir: &Path) -> Self {
        EventsFile {
            path: dir.join("events.csv"),
            happened: Vec::new(),
            next: 0,
        }
    }

    /// How many of the scenario's events the run has reached, for a checkpoint.
    pub fn reached(&self) -> usize {
        self.next
    }

    /// Starts the file of a run resumed from a checkpoint, in place of
    /// [`Observer::start`]: the first `reached` of the scenario's events happened
    /// before it.
    pub fn resume(&mut self, scenario: &crate::scenario::Scenario, reached: usize) -> Result<()> {
        let events = &scenario.imperfect.events;
        if reached > events.len() {
            return Err(Error::checkpoint(
                self.path.with_file_name("checkpoint"),
                format!("{reached} events reached, and the scenario has {}", events.len()),
            ));
        }
        self.happened = events[..reached].to_vec();
        self.next = reached;
        Ok(())
    }

    /// The events that have happened so far.
    pub fn happened(&self) -> &[Event] {
        &self.happened
    }
}

impl Observer for EventsFile {
    fn start(&mut self, _scenario: &crate::scenario::Scenario) -> Result<()> {
        // The output files (started before) have prepared the directory.
        self.happened.clear();
        self.next = 0;
        Ok(())
    }

    fn step(&mut self, view: &View) -> Result<()> {
        let events = &view.scenario.imperfect.events;
        while let Some(e) = events.get(self.next)
            && e.step <= view.step
        {
            self.happened.push(*e);
            self.next += 1;
        }
        Ok(())
    }

    fn finish(&mut self, _end: &End) -> Result<()> {
        write_csv(&self.path, &self.happened)
    }
}

/// Writes `events.csv`: `t,kind,robot`.
pub fn write_csv(path: &Path, events: &[Event]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    let w = f.writer();
    let io = |source| Error::Write {
        path: path.to_path_buf(),
        source,
    };
    writeln!(w, "t,kind,robot").map_err(io)?;
    for e in events {
        writeln!(w, "{},{},{}", e.t, e.kind.name(), e.robot).map_err(io)?;
    }
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::EventKind;

    #[test]
    fn csv_has_one_row_per_event() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("events.csv");
        let events = [
            Event {
                step: 20,
                t: 0.2,
                kind: EventKind::Fail,
                robot: 3,
                body: None,
            },
            Event {
                step: 150,
                t: 1.5,
                kind: EventKind::Fail,
                robot: 0,
                body: None,
            },
        ];
        write_csv(&path, &events).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "t,kind,robot\n0.2,fail,3\n1.5,fail,0\n"
        );
    }
}
