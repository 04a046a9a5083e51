//! Where a table of the output files stood at a checkpoint: what a resumed
//! run needs to take it up byte for byte (`record::table::TableWriter::resume`).
//! Apart from the table writer, so that its sinks (CSV there, Parquet in
//! `record::parquet`) both read it without importing each other.

use std::path::Path;

use crate::error::{Error, Result};

/// Where a table stood at a checkpoint ([`TableWriter::mark`](super::table::TableWriter::mark)).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TableMark {
    /// The name of the temporary file being written then, in the table's directory.
    pub tmp: String,
    /// Its length then, in bytes (the header included).
    pub len: u64,
    /// Its last bytes before `len` (up to [`TAIL_BYTES`]): a resumed run checks
    /// that the file it takes up ends so there.
    pub tail: Vec<u8>,
    /// A Parquet table's: what its file does not hold yet.
    pub parquet: Option<ParquetMark>,
}

/// What a Parquet table's [`TableMark`] holds beyond the length of its file,
/// whose first `len` bytes are the magic and the row groups written so far.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ParquetMark {
    /// The footer those row groups would have if the file ended there (their
    /// page indexes and metadata, its offsets counted from the footer's own
    /// start), empty before the first row group.
    pub footer: Vec<u8>,
    /// How many rows the row group in progress has.
    pub rows: u64,
    /// Their cells, column by column: 8 little-endian bytes a number (an `f64`
    /// by its bits), a 0 or 1 byte before each optional one, a byte a flag.
    pub cells: Vec<Vec<u8>>,
    /// How many of those rows the encoder had been handed, write by write: a
    /// resumed run hands them over in the same writes, which makes the same pages.
    pub written: Vec<u64>,
}

/// How many bytes before a [`TableMark`]'s length it keeps.
pub const TAIL_BYTES: u64 = 64;

/// The bytes of `path` just before `len`, up to [`TAIL_BYTES`].
pub(super) fn read_tail(path: &Path, len: u64) -> Result<Vec<u8>> {
    use std::io::{Read, Seek, SeekFrom};
    let start = len.saturating_sub(TAIL_BYTES);
    let mut f = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    f.seek(SeekFrom::Start(start)).map_err(|e| Error::read(path, e))?;
    let mut tail = vec![0; (len - start) as usize];
    f.read_exact(&mut tail).map_err(|e| Error::read(path, e))?;
    Ok(tail)
}
