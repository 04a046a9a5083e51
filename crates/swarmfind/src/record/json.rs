//! The JSON files of an output directory: written pretty and atomically, read
//! with errors that name the file.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

/// Writes `value` to `path` as pretty JSON with a final newline, atomically.
pub fn write<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).expect("swarmfind's records always serialize");
    text.push('\n');
    super::atomic::write(path, text.as_bytes())
}

/// Reads a JSON file; a malformed one is [`Error::BadOutput`], its message
/// prefixed by `what` when given (e.g. "not a sweep manifest").
pub fn read<T: DeserializeOwned>(path: &Path, what: Option<&str>) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| Error::BadOutput {
        path: path.to_path_buf(),
        message: match what {
            Some(w) => format!("{w}: {e}"),
            None => e.to_string(),
        },
    })
}
