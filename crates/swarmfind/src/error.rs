//! The library's error type.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem in a scenario (or sweep) file, located at a line, a column and a field.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// The file as the user named it.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// Dotted path of the field, e.g. `params.link.k1` or `robots[2].position`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: field `{}`: {}",
            self.file, self.line, self.column, self.field, self.message
        )
    }
}

/// One or more located input errors, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct InputErrors(pub Vec<InputError>);

impl InputErrors {
    /// How many errors of one kind (one field, whatever its indices) are listed
    /// before the rest of that kind are only counted.
    pub const SHOWN_PER_KIND: usize = 5;

    /// The errors in file order, without repeats, each kind cut to its first
    /// [`InputErrors::SHOWN_PER_KIND`] and then one error that counts the rest: a
    /// file with 100,000 robots on one spot gets a message a reader can read.
    pub fn in_file_order(mut errors: Vec<InputError>) -> Self {
        errors.sort_by_key(|e| (e.line, e.column));
        errors.dedup();
        let mut shown: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
        // Per kind, in order of first appearance: (the kind, the first error left out, how many).
        let mut cut: Vec<(String, usize, usize)> = Vec::new();
        let mut kept = Vec::with_capacity(errors.len().min(64));
        for (i, e) in errors.iter().enumerate() {
            if e.field.contains("[*") {
                // A count made by an earlier cut: it stays, and counts as none.
                kept.push(e.clone());
                continue;
            }
            let kind = field_kind(&e.field);
            let n = shown.entry(kind.clone()).or_insert(0);
            *n += 1;
            if *n <= Self::SHOWN_PER_KIND {
                kept.push(e.clone());
            } else if *n == Self::SHOWN_PER_KIND + 1 {
                cut.push((kind, i, 1));
            } else if let Some(c) = cut.iter_mut().find(|c| c.0 == kind) {
                c.2 += 1;
            }
        }
        for (kind, first, more) in cut {
            let e = &errors[first];
            kept.push(InputError {
                file: e.file.clone(),
                line: e.line,
                column: e.column,
                field: kind,
                message: format!(
                    "{more} more error{} of this field, from here on, not listed (the first {} are above)",
                    if more == 1 { "" } else { "s" },
                    Self::SHOWN_PER_KIND
                ),
            });
        }
        InputErrors(kept)
    }
}

/// `events[12].position` -> `events[*].position`: one kind for every index.
fn field_kind(field: &str) -> String {
    let mut kind = String::with_capacity(field.len());
    let mut in_index = false;
    for ch in field.chars() {
        match ch {
            '[' => {
                in_index = true;
                kind.push_str("[*");
            }
            ']' => {
                in_index = false;
                kind.push(']');
            }
            _ if in_index => {}
            _ => kind.push(ch),
        }
    }
    kind
}

impl fmt::Display for InputErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in self.0.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

/// Everything that can go wrong in swarmfind.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scenario or sweep file is invalid (exit code 2).
    #[error("{0}")]
    Input(InputErrors),
    /// An input file cannot be read (exit code 2).
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An output file or directory cannot be written (exit code 2).
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A CSV file cannot be written or read.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
    /// An output of an earlier run is missing or malformed (exit code 2).
    #[error("{}: {message}", path.display())]
    BadOutput {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A figure cannot be drawn (exit code 2).
    #[error("{}: cannot draw: {message}", path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The simulation itself failed: a non-finite value, or a forbidden contact (exit code 1).
    #[error("simulation failed at t = {t} s: {reason}")]
    Simulation {
        /// Simulated time of the failure, s.
        t: f64,
        /// Which kind of failure ended the run.
        stop: StopReason,
        /// What happened.
        reason: String,
    },
    /// This build of the library lacks the cargo feature that a file asks for (exit code 2).
    #[error("{what}: this build of swarmfind has no cargo feature `{feature}`")]
    MissingFeature {
        /// The cargo feature.
        feature: &'static str,
        /// What asked for it.
        what: String,
    },
    /// A pool of worker threads cannot be started (exit code 2).
    #[error("cannot start {}: {source}", thread_count(*threads))]
    Threads {
        /// How many threads were asked for (0: rayon's default, one per core).
        threads: usize,
        /// The cause.
        source: rayon::ThreadPoolBuildError,
    },
    /// The optimiser of a falsification cannot run as asked (exit code 2).
    #[error("falsification: {message}")]
    Optimiser {
        /// What is wrong.
        message: String,
    },
    /// A check writes values into a scenario's TOML, and the scenario was not read
    /// from a file (exit code 2).
    #[error("{what} needs a scenario read from a file (Scenario::from_file), whose TOML it writes values into")]
    NoScenarioFile {
        /// What needs it.
        what: String,
    },
    /// A no-contact check found a contact (exit code 1); the message holds the
    /// counterexample as a scenario file.
    #[error("{what}: a contact ({objective} = {value} m); the counterexample:\n{scenario}")]
    ContactFound {
        /// What found it: a seed, or the falsification.
        what: String,
        /// The objective's name.
        objective: String,
        /// Its value, m (negative).
        value: f64,
        /// The counterexample, as a scenario file.
        scenario: String,
    },
    /// A registry of controllers and metrics is built or installed wrongly (exit code 2).
    #[error("registry: {message}")]
    Registry {
        /// What is wrong.
        message: String,
    },
    /// A checkpoint cannot be written, or is refused on resume: truncated,
    /// corrupted, of another format version or swarmfind version, of another
    /// scenario, or not resumable into this run (exit code 2).
    #[error("{}: checkpoint: {message}", path.display())]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The run's interrupt flag was raised ([`crate::sim::RunBuilder::interrupt`],
    /// set by SIGTERM or SIGINT on the command line) and a sweep stopped before
    /// its end (exit code [`EXIT_INTERRUPTED`]): every run in flight finished its
    /// step and wrote its checkpoint, and the same sweep resumes them.
    #[error("interrupted: {message}")]
    Interrupted {
        /// What was done and how to go on.
        message: String,
    },
    /// A scenario record (what `scenario.json` holds) stands for no scenario
    /// this process can run: a registered controller or force term (whose
    /// parameters only their entry reads), an unregistered membership rule or
    /// output sink, an obstacle that is not a shape (exit code 2).
    #[error("scenario record \"{name}\": {message}")]
    ScenarioRecord {
        /// The scenario's name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A backend is not available or cannot run this scenario (exit code 2).
    #[error("backend `{backend}`: {message}")]
    Backend {
        /// The backend's name.
        backend: String,
        /// What is wrong.
        message: String,
    },
}

/// "3 threads", or "the worker threads" for rayon's default number.
fn thread_count(threads: usize) -> String {
    match threads {
        0 => "the worker threads".to_string(),
        1 => "1 thread".to_string(),
        n => format!("{n} threads"),
    }
}

/// Why a run stopped; `summary.json` writes it as `stop_reason`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// It ran its whole duration.
    #[default]
    Completed,
    /// A robot's position or velocity was not finite, or a controller's force was not.
    NonFiniteState,
    /// The coming step would have carried a robot's state beyond `f64::MAX / 4`.
    OverflowAhead,
    /// Two bodies touched and the run forbids contacts (`require_no_contact`).
    ForbiddenContact,
    /// rapier quarantined a body whose state went non-finite.
    QuarantinedBody,
    /// Its interrupt flag was raised (SIGTERM or SIGINT on the command line):
    /// it stopped between two steps, after writing a checkpoint if it could.
    Interrupted,
}

impl StopReason {
    /// `"completed"`, `"non_finite_state"`, ... as in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Completed => "completed",
            StopReason::NonFiniteState => "non_finite_state",
            StopReason::OverflowAhead => "overflow_ahead",
            StopReason::ForbiddenContact => "forbidden_contact",
            StopReason::QuarantinedBody => "quarantined_body",
            StopReason::Interrupted => "interrupted",
        }
    }
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The exit code of a run or sweep that a signal interrupted and that resumes
/// from its checkpoints: 75, `EX_TEMPFAIL` of BSD's sysexits.h ("try again
/// later"), which no other outcome uses.
pub const EXIT_INTERRUPTED: i32 = 75;

impl Error {
    /// The process exit code: 1 for a failed simulation, 2 for bad input,
    /// [`EXIT_INTERRUPTED`] for an interrupted sweep.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Simulation { .. } | Error::ContactFound { .. } => 1,
            Error::Interrupted { .. } => EXIT_INTERRUPTED,
            _ => 2,
        }
    }

    /// A single located input error.
    pub fn input(e: InputError) -> Self {
        Error::Input(InputErrors(vec![e]))
    }

    /// [`Error::Read`]: `path` cannot be read.
    pub fn read(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Read {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// [`Error::Write`]: `path` cannot be written.
    pub fn write(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Write {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// [`Error::Csv`]: the CSV file `path` cannot be read or written.
    pub fn csv(path: impl AsRef<Path>, source: csv::Error) -> Self {
        Error::Csv {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// [`Error::BadOutput`]: the output file `path` of an earlier run is missing or malformed.
    pub fn bad_output(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error::BadOutput {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }

    /// [`Error::Checkpoint`]: the checkpoint `path` cannot be written or is refused.
    pub fn checkpoint(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error::Checkpoint {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }

    /// [`Error::Plot`]: the figure `path` cannot be drawn.
    pub fn plot(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Error::Plot {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructors_name_the_file() {
        let io = || std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = Error::read(Path::new("a/b.csv"), io());
        assert!(matches!(&e, Error::Read { path, .. } if path == Path::new("a/b.csv")));
        assert_eq!(e.to_string(), "a/b.csv: cannot read: gone");
        assert_eq!(
            Error::write(PathBuf::from("o"), io()).to_string(),
            "o: cannot write: gone"
        );
        let e = Error::bad_output("x/summary.json", "no rows");
        assert!(matches!(&e, Error::BadOutput { message, .. } if message == "no rows"));
        assert_eq!(e.to_string(), "x/summary.json: no rows");
        assert_eq!(Error::plot("f.svg", "boom").to_string(), "f.svg: cannot draw: boom");
        assert_eq!(e.exit_code(), 2);
    }

    fn at(line: usize, field: &str) -> InputError {
        InputError {
            file: "s.toml".into(),
            line,
            column: 1,
            field: field.into(),
            message: format!("bad {field}"),
        }
    }

    #[test]
    fn a_flood_of_one_kind_is_cut_to_the_first_and_a_count() {
        // 12 errors of events[*].position, given out of order and one twice, and two others.
        let mut errors: Vec<InputError> = (0..12)
            .rev()
            .map(|k| at(10 + k, &format!("events[{k}].position")))
            .collect();
        errors.push(at(10, "events[0].position"));
        errors.push(at(1, "dt"));
        errors.push(at(30, "robots[3].radius"));
        let cut = InputErrors::in_file_order(errors).0;
        let fields: Vec<&str> = cut.iter().map(|e| e.field.as_str()).collect();
        assert_eq!(
            fields,
            [
                "dt",
                "events[0].position",
                "events[1].position",
                "events[2].position",
                "events[3].position",
                "events[4].position",
                "robots[3].radius",
                "events[*].position",
            ]
        );
        let count = &cut[7];
        assert_eq!((count.line, count.column), (15, 1), "at the first left out, events[5]");
        assert_eq!(
            count.message,
            "7 more errors of this field, from here on, not listed (the first 5 are above)"
        );
        // Cutting again changes nothing: the count is kept and counts as none.
        assert_eq!(InputErrors::in_file_order(cut.clone()).0.len(), cut.len());
    }

    #[test]
    fn a_field_kind_forgets_its_indices() {
        assert_eq!(field_kind("robots[12].position[0]"), "robots[*].position[*]");
        assert_eq!(field_kind("params.link.k1"), "params.link.k1");
    }
}
