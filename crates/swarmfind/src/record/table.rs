//! A table streamed row by row into CSV or Parquet: the columns (name and type,
//! [`super::columns`]) once, then rows of [`Cell`]s. `trajectory` and `metrics` are such tables
//! ([`super::trajectory`] says what their rows are); the sink decides the format.
//!
//! | [`Kind`](super::columns::Kind) | CSV cell | Arrow type in Parquet | pandas dtype |
//! |---|---|---|---|
//! | `Float` | `{}` of the `f64` (Rust's shortest round trip) | `Float64`, not null | `float64` |
//! | `OptFloat` | empty when undefined or not finite | `Float64`, null when the CSV cell is empty | `float64`, NaN there |
//! | `Int` | decimal | `Int64`, not null | `int64` |
//! | `Bool` | `0` / `1` | `Boolean`, not null | `bool` |
//!
//! Parquet files are written in row groups of `record::parquet::ROW_GROUP_ROWS`
//! rows (the sink holds the rows of the row group in progress, for a
//! checkpoint, and the row group encoded, handed to the encoder
//! `record::parquet::BATCH_ROWS` rows at a time), compressed with Snappy (the state columns byte-stream-split:
//! `record::parquet::writer_properties`), and, like the CSV files, into a hidden
//! temporary file that is renamed into place only when the table is complete
//! ([`super::atomic`]): an error or a crash leaves no torn file.

use std::io::Write;
use std::path::Path;

use super::atomic::AtomicFile;
use super::columns::{Cell, Column};
use super::mark::{TableMark, read_tail};
#[cfg(feature = "parquet")]
use super::parquet::ParquetSink;
use crate::error::{Error, Result};
use crate::scenario::RecordFormat;
#[cfg(feature = "parquet")]
use ::parquet::file::properties::WriterProperties;

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// A table being written, in either format; [`TableWriter::finish`] makes it visible.
pub enum TableWriter {
    /// `NAME.csv`.
    Csv(CsvSink),
    /// `NAME.parquet` (cargo feature `parquet`).
    #[cfg(feature = "parquet")]
    Parquet(Box<ParquetSink>),
}

impl TableWriter {
    /// Starts the table `path` (in `format`, whatever its extension) with these columns.
    pub fn create(path: &Path, format: &RecordFormat, columns: &'static [Column]) -> Result<Self> {
        Ok(match format {
            RecordFormat::Csv => TableWriter::Csv(CsvSink::create(path, columns)?),
            #[cfg(feature = "parquet")]
            RecordFormat::Parquet => TableWriter::Parquet(Box::new(ParquetSink::create(path, columns)?)),
            #[cfg(not(feature = "parquet"))]
            RecordFormat::Parquet => {
                return Err(Error::MissingFeature {
                    feature: "parquet",
                    what: format!("{}: record_format = \"parquet\"", path.display()),
                });
            }
            // MCAP (one file of messages) and the registered sinks are not tables.
            RecordFormat::Mcap | RecordFormat::Custom(_) => {
                return Err(Error::write(
                    path,
                    std::io::Error::other(format!(
                        "record_format = \"{format}\" writes {}, not tables",
                        format.files().join(", ")
                    )),
                ));
            }
        })
    }

    /// Starts the Parquet table `path` with other writer properties than
    /// [`writer_properties`](super::parquet::writer_properties) (to measure other codecs and encodings: benches/record_format.rs).
    #[cfg(feature = "parquet")]
    pub fn create_parquet_with(path: &Path, columns: &'static [Column], props: WriterProperties) -> Result<Self> {
        Ok(TableWriter::Parquet(Box::new(ParquetSink::create_with(
            path, columns, props,
        )?)))
    }

    /// Where the table stands, for a checkpoint: what was written so far is
    /// flushed and synced, and its length noted, so that a resumed run can take
    /// it back ([`TableWriter::resume`]). A Parquet table's mark also holds
    /// what is not yet in its file: the footer of the row groups written and
    /// the rows of the row group in progress, which a mark does not write out
    /// (the file stays that of a run never stopped).
    pub fn mark(&mut self) -> Result<TableMark> {
        match self {
            TableWriter::Csv(s) => {
                let (tmp, len) = s.file.mark()?;
                let tail = read_tail(s.file.tmp_path(), len)?;
                Ok(TableMark {
                    tmp,
                    len,
                    tail,
                    parquet: None,
                })
            }
            #[cfg(feature = "parquet")]
            TableWriter::Parquet(s) => s.mark(),
        }
    }

    /// Takes up the table `path` where `mark` left it, for a run resumed from a
    /// checkpoint: its first `mark.len` bytes, from the temporary file of the
    /// checkpointed run if it is still there (a killed run leaves it) and
    /// otherwise from `path` as committed, go into a new temporary file, and the
    /// rows that follow are appended (for Parquet, after the rows of the row
    /// group in progress that the mark holds). Refused if neither file holds
    /// those bytes ending with `mark.tail`.
    pub fn resume(path: &Path, format: &RecordFormat, columns: &'static [Column], mark: &TableMark) -> Result<Self> {
        if !matches!(format, RecordFormat::Csv | RecordFormat::Parquet) {
            return Err(Error::checkpoint(
                path,
                format!("a {} table cannot be resumed", format.name()),
            ));
        }
        if mark.parquet.is_some() != (*format == RecordFormat::Parquet) {
            return Err(Error::checkpoint(
                path,
                format!("the checkpoint's table is not of the run's record_format ({format})"),
            ));
        }
        let tmp = path.with_file_name(&mark.tmp);
        let holds = |p: &Path| {
            std::fs::metadata(p).is_ok_and(|m| m.len() >= mark.len)
                && read_tail(p, mark.len).is_ok_and(|t| t == mark.tail)
        };
        let source = if !mark.tmp.is_empty() && !mark.tmp.contains(['/', '\\']) && holds(&tmp) {
            tmp
        } else if holds(path) {
            path.to_path_buf()
        } else {
            return Err(Error::bad_output(
                path,
                format!(
                    "does not hold the {} bytes that the checkpoint recorded (nor does {}): \
                     the directory's files are not those of the checkpointed run",
                    mark.len,
                    tmp.display()
                ),
            ));
        };
        match format {
            #[cfg(feature = "parquet")]
            RecordFormat::Parquet => Ok(TableWriter::Parquet(Box::new(ParquetSink::resume(
                path,
                &source,
                columns,
                mark,
                super::parquet::writer_properties(),
            )?))),
            #[cfg(not(feature = "parquet"))]
            RecordFormat::Parquet => Err(Error::MissingFeature {
                feature: "parquet",
                what: format!("{}: record_format = \"parquet\"", path.display()),
            }),
            _ => {
                let file = AtomicFile::resume(path, &source, mark.len)?;
                Ok(TableWriter::Csv(CsvSink { file, columns }))
            }
        }
    }

    /// Appends one row: one cell per column, in order, each of its column's kind.
    /// After an error the table is unusable: drop it (nothing becomes visible).
    pub fn row(&mut self, cells: &[Cell]) -> Result<()> {
        match self {
            TableWriter::Csv(s) => s.row(cells),
            #[cfg(feature = "parquet")]
            TableWriter::Parquet(s) => s.row(cells),
        }
    }

    /// Completes the file and renames it into place.
    pub fn finish(self) -> Result<()> {
        match self {
            TableWriter::Csv(s) => s.finish(),
            #[cfg(feature = "parquet")]
            TableWriter::Parquet(s) => s.finish(),
        }
    }
}

/// A CSV table: the header line, then one line per row.
pub struct CsvSink {
    file: AtomicFile,
    columns: &'static [Column],
}

impl CsvSink {
    fn create(path: &Path, columns: &'static [Column]) -> Result<Self> {
        let mut file = AtomicFile::create(path)?;
        let header: Vec<&str> = columns.iter().map(|c| c.name).collect();
        writeln!(file.writer(), "{}", header.join(",")).map_err(io(path))?;
        Ok(CsvSink { file, columns })
    }

    fn row(&mut self, cells: &[Cell]) -> Result<()> {
        if cells.len() != self.columns.len() {
            return Err(Error::Write {
                path: self.file.path().to_path_buf(),
                source: std::io::Error::other(format!("{} cells for {} columns", cells.len(), self.columns.len())),
            });
        }
        let w = self.file.writer();
        let mut line = || -> std::io::Result<()> {
            for (k, cell) in cells.iter().enumerate() {
                if k > 0 {
                    w.write_all(b",")?;
                }
                match *cell {
                    Cell::Float(x) => write!(w, "{x}")?,
                    Cell::OptFloat(x) => {
                        if let Some(x) = x.filter(|v| v.is_finite()) {
                            write!(w, "{x}")?
                        }
                    }
                    Cell::Int(i) => write!(w, "{i}")?,
                    Cell::Bool(b) => w.write_all(if b { b"1" } else { b"0" })?,
                }
            }
            w.write_all(b"\n")
        };
        let result = line();
        result.map_err(io(self.file.path()))
    }

    fn finish(self) -> Result<()> {
        self.file.commit()
    }
}
#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::record::columns::Kind;
    use std::path::PathBuf;

    pub(crate) const COLS: [Column; 4] = [
        Column::new("t", Kind::Float),
        Column::new("e", Kind::OptFloat),
        Column::new("i", Kind::Int),
        Column::new("b", Kind::Bool),
    ];

    pub(crate) fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("swarmfind-table-{}-{name}", std::process::id()));
        super::super::atomic::prepare_dir(&d).unwrap();
        d
    }

    pub(crate) fn rows() -> Vec<[Cell; 4]> {
        vec![
            [Cell::Float(0.5), Cell::OptFloat(None), Cell::Int(3), Cell::Bool(true)],
            [
                Cell::Float(-1e-7),
                Cell::OptFloat(Some(2.25)),
                Cell::Int(0),
                Cell::Bool(false),
            ],
            [
                Cell::Float(f64::NAN),
                Cell::OptFloat(Some(f64::INFINITY)),
                Cell::Int(-4),
                Cell::Bool(true),
            ],
        ]
    }

    #[test]
    fn csv_cells_by_hand() {
        let d = dir("csv");
        let path = d.join("x.csv");
        let mut w = TableWriter::create(&path, &RecordFormat::Csv, &COLS).unwrap();
        for r in rows() {
            w.row(&r).unwrap();
        }
        assert!(!path.exists(), "nothing visible before finish");
        w.finish().unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "t,e,i,b\n0.5,,3,1\n-0.0000001,2.25,0,0\nNaN,,-4,1\n"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_wrong_cell_is_an_error_and_an_abandoned_table_leaves_nothing() {
        let d = dir("bad");
        let formats: &[RecordFormat] = if cfg!(feature = "parquet") {
            &[RecordFormat::Csv, RecordFormat::Parquet]
        } else {
            &[RecordFormat::Csv]
        };
        for format in formats {
            let path = d.join(format.file("x"));
            let mut w = TableWriter::create(&path, format, &COLS).unwrap();
            w.row(&rows()[0]).unwrap();
            let wrong = [Cell::Int(1), Cell::OptFloat(None), Cell::Int(3), Cell::Bool(true)];
            if *format == RecordFormat::Parquet {
                let e = w.row(&wrong).unwrap_err().to_string();
                assert!(e.contains("column `t`"), "{e}");
            }
            assert!(w.row(&wrong[..2]).is_err(), "too few cells");
            drop(w);
            assert!(!path.exists());
        }
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "no temporary file left");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
