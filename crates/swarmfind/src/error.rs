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
        }
    }
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Error {
    /// The process exit code: 1 for a failed simulation, 2 for bad input.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Simulation { .. } | Error::ContactFound { .. } => 1,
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
}
