//! A table streamed row by row into CSV or Parquet: the columns (name and type)
//! once, then rows of [`Cell`]s. `trajectory` and `metrics` are such tables
//! ([`super::trajectory`] says what their rows are); the sink decides the format.
//!
//! | [`Kind`] | CSV cell | Arrow type in Parquet | pandas dtype |
//! |---|---|---|---|
//! | `Float` | `{}` of the `f64` (Rust's shortest round trip) | `Float64`, not null | `float64` |
//! | `OptFloat` | empty when undefined or not finite | `Float64`, null when the CSV cell is empty | `float64`, NaN there |
//! | `Int` | decimal | `Int64`, not null | `int64` |
//! | `Bool` | `0` / `1` | `Boolean`, not null | `bool` |
//!
//! Parquet files are written in row groups of [`ROW_GROUP_ROWS`] rows (the sink
//! holds at most one row group, encoded, plus [`BATCH_ROWS`] rows not yet
//! encoded), compressed with Snappy (the state columns byte-stream-split:
//! [`writer_properties`]), and, like the CSV files, into a hidden
//! temporary file that is renamed into place only when the table is complete
//! ([`super::atomic`]): an error or a crash leaves no torn file.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::{BooleanBuilder, Float64Builder, Int64Builder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, Encoding};
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;

use super::atomic::AtomicFile;
use crate::error::{Error, Result};
use crate::scenario::RecordFormat;

/// Rows per Parquet row group (2^20: about 100 instants of a 10,000-robot trajectory).
pub const ROW_GROUP_ROWS: usize = 1 << 20;
/// Rows gathered before they are handed to the Parquet encoder.
pub const BATCH_ROWS: usize = 1 << 16;

/// The type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A number, always written (NaN and infinities as they are).
    Float,
    /// A number that may be undefined: an empty CSV cell, a Parquet null.
    OptFloat,
    /// An index or a count.
    Int,
    /// A flag.
    Bool,
}

/// A column: its name (the CSV header's) and type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// Type.
    pub kind: Kind,
}

impl Column {
    /// A column named `name` of type `kind`.
    pub const fn new(name: &'static str, kind: Kind) -> Self {
        Column { name, kind }
    }
}

/// One cell of a row, of its column's [`Kind`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    /// For [`Kind::Float`].
    Float(f64),
    /// For [`Kind::OptFloat`]: `None`, or a value that is not finite, is undefined.
    OptFloat(Option<f64>),
    /// For [`Kind::Int`].
    Int(i64),
    /// For [`Kind::Bool`].
    Bool(bool),
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Write {
        path: path.to_path_buf(),
        source,
    }
}

fn pq(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> Error + '_ {
    move |e| Error::Write {
        path: path.to_path_buf(),
        source: match e {
            parquet::errors::ParquetError::External(inner) => std::io::Error::other(inner),
            other => std::io::Error::other(other),
        },
    }
}

fn mismatch(path: &Path, column: &Column, cell: &Cell) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(format!(
            "column `{}` ({:?}) got the cell {cell:?}",
            column.name, column.kind
        )),
    }
}

/// A table being written, in either format; [`TableWriter::finish`] makes it visible.
pub enum TableWriter {
    /// `NAME.csv`.
    Csv(CsvSink),
    /// `NAME.parquet`.
    Parquet(Box<ParquetSink>),
}

impl TableWriter {
    /// Starts the table `path` (in `format`, whatever its extension) with these columns.
    pub fn create(path: &Path, format: RecordFormat, columns: &'static [Column]) -> Result<Self> {
        Ok(match format {
            RecordFormat::Csv => TableWriter::Csv(CsvSink::create(path, columns)?),
            RecordFormat::Parquet => TableWriter::Parquet(Box::new(ParquetSink::create(path, columns)?)),
        })
    }

    /// Starts the Parquet table `path` with other writer properties than
    /// [`writer_properties`] (to measure other codecs and encodings: benches/record_format.rs).
    pub fn create_parquet_with(path: &Path, columns: &'static [Column], props: WriterProperties) -> Result<Self> {
        Ok(TableWriter::Parquet(Box::new(ParquetSink::create_with(
            path, columns, props,
        )?)))
    }

    /// Appends one row: one cell per column, in order, each of its column's kind.
    /// After an error the table is unusable: drop it (nothing becomes visible).
    pub fn row(&mut self, cells: &[Cell]) -> Result<()> {
        match self {
            TableWriter::Csv(s) => s.row(cells),
            TableWriter::Parquet(s) => s.row(cells),
        }
    }

    /// Completes the file and renames it into place.
    pub fn finish(self) -> Result<()> {
        match self {
            TableWriter::Csv(s) => s.finish(),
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

enum Builder {
    Float(Float64Builder),
    Int(Int64Builder),
    Bool(BooleanBuilder),
}

/// A Parquet table: rows gathered into Arrow arrays, handed to the encoder
/// [`BATCH_ROWS`] at a time, written out a row group at a time.
pub struct ParquetSink {
    path: PathBuf,
    columns: &'static [Column],
    schema: SchemaRef,
    builders: Vec<Builder>,
    pending: usize,
    writer: ArrowWriter<AtomicFile>,
}

/// The Arrow schema of these columns (see the module's table).
pub fn arrow_schema(columns: &[Column]) -> Schema {
    Schema::new(
        columns
            .iter()
            .map(|c| {
                let (ty, nullable) = match c.kind {
                    Kind::Float => (DataType::Float64, false),
                    Kind::OptFloat => (DataType::Float64, true),
                    Kind::Int => (DataType::Int64, false),
                    Kind::Bool => (DataType::Boolean, false),
                };
                Field::new(c.name, ty, nullable)
            })
            .collect::<Vec<_>>(),
    )
}

/// The columns that hold a robot's state: stored with `BYTE_STREAM_SPLIT` and no
/// dictionary (their values rarely repeat), which makes them compress.
pub const STATE_COLUMNS: [&str; 4] = ["x", "y", "vx", "vy"];

/// The writer's properties: Snappy, row groups of [`ROW_GROUP_ROWS`] rows,
/// [`STATE_COLUMNS`] byte-stream-split; the other columns (`t`, `robot`, ...,
/// whose values repeat) keep Parquet's default dictionary encoding. Measured
/// against other settings in benches/record_format.rs (README, "Parquet output").
pub fn writer_properties() -> WriterProperties {
    let mut b = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS));
    for c in STATE_COLUMNS {
        b = b
            .set_column_dictionary_enabled(ColumnPath::from(c), false)
            .set_column_encoding(ColumnPath::from(c), Encoding::BYTE_STREAM_SPLIT);
    }
    b.build()
}

impl ParquetSink {
    fn create(path: &Path, columns: &'static [Column]) -> Result<Self> {
        Self::create_with(path, columns, writer_properties())
    }

    fn create_with(path: &Path, columns: &'static [Column], props: WriterProperties) -> Result<Self> {
        let file = AtomicFile::create(path)?;
        let schema = Arc::new(arrow_schema(columns));
        let writer = ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(pq(path))?;
        let mut sink = ParquetSink {
            path: path.to_path_buf(),
            columns,
            schema,
            builders: Vec::new(),
            pending: 0,
            writer,
        };
        sink.builders = sink.new_builders();
        Ok(sink)
    }

    fn new_builders(&self) -> Vec<Builder> {
        self.columns
            .iter()
            .map(|c| match c.kind {
                Kind::Float | Kind::OptFloat => Builder::Float(Float64Builder::with_capacity(BATCH_ROWS)),
                Kind::Int => Builder::Int(Int64Builder::with_capacity(BATCH_ROWS)),
                Kind::Bool => Builder::Bool(BooleanBuilder::with_capacity(BATCH_ROWS)),
            })
            .collect()
    }

    fn row(&mut self, cells: &[Cell]) -> Result<()> {
        if cells.len() != self.columns.len() {
            return Err(Error::Write {
                path: self.path.clone(),
                source: std::io::Error::other(format!("{} cells for {} columns", cells.len(), self.columns.len())),
            });
        }
        for ((b, cell), col) in self.builders.iter_mut().zip(cells).zip(self.columns) {
            match (b, *cell, col.kind) {
                (Builder::Float(b), Cell::Float(x), Kind::Float) => b.append_value(x),
                (Builder::Float(b), Cell::OptFloat(x), Kind::OptFloat) => b.append_option(x.filter(|v| v.is_finite())),
                (Builder::Int(b), Cell::Int(i), Kind::Int) => b.append_value(i),
                (Builder::Bool(b), Cell::Bool(v), Kind::Bool) => b.append_value(v),
                _ => return Err(mismatch(&self.path, col, cell)),
            }
        }
        self.pending += 1;
        if self.pending >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    /// Hands the gathered rows to the encoder (which writes out every full row group).
    fn flush(&mut self) -> Result<()> {
        if self.pending == 0 {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .builders
            .iter_mut()
            .map(|b| -> ArrayRef {
                match b {
                    Builder::Float(b) => Arc::new(b.finish()),
                    Builder::Int(b) => Arc::new(b.finish()),
                    Builder::Bool(b) => Arc::new(b.finish()),
                }
            })
            .collect();
        self.pending = 0;
        let batch = RecordBatch::try_new(self.schema.clone(), arrays).map_err(|e| Error::Write {
            path: self.path.clone(),
            source: std::io::Error::other(e),
        })?;
        self.writer.write(&batch).map_err(pq(&self.path))
    }

    fn finish(mut self) -> Result<()> {
        self.flush()?;
        let path = self.path.clone();
        // The footer, then the temporary file is synced and renamed.
        self.writer.into_inner().map_err(pq(&path))?.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    const COLS: [Column; 4] = [
        Column::new("t", Kind::Float),
        Column::new("e", Kind::OptFloat),
        Column::new("i", Kind::Int),
        Column::new("b", Kind::Bool),
    ];

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("swarmfind-table-{}-{name}", std::process::id()));
        super::super::atomic::prepare_dir(&d).unwrap();
        d
    }

    fn rows() -> Vec<[Cell; 4]> {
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
        let mut w = TableWriter::create(&path, RecordFormat::Csv, &COLS).unwrap();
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
    fn parquet_types_values_and_nulls() {
        use arrow_array::Array;
        use arrow_array::cast::AsArray;
        use arrow_array::types::{Float64Type, Int64Type};
        let d = dir("pq");
        let path = d.join("x.parquet");
        let mut w = TableWriter::create(&path, RecordFormat::Parquet, &COLS).unwrap();
        for r in rows() {
            w.row(&r).unwrap();
        }
        assert!(!path.exists(), "nothing visible before finish");
        w.finish().unwrap();
        let file = std::fs::File::open(&path).unwrap();
        let reader = ParquetRecordBatchReaderBuilder::try_new(file).unwrap().build().unwrap();
        let batches: Vec<RecordBatch> = reader.map(|b| b.unwrap()).collect();
        assert_eq!(batches.len(), 1);
        let b = &batches[0];
        assert_eq!(b.schema().as_ref(), &arrow_schema(&COLS));
        let t = b.column(0).as_primitive::<Float64Type>();
        assert_eq!(t.value(0), 0.5);
        assert_eq!(t.value(1), -1e-7);
        assert!(t.value(2).is_nan() && t.null_count() == 0);
        let e = b.column(1).as_primitive::<Float64Type>();
        assert!(e.is_null(0) && e.is_null(2), "undefined and infinite are nulls");
        assert_eq!(e.value(1), 2.25);
        let i = b.column(2).as_primitive::<Int64Type>();
        assert_eq!(i.values().to_vec(), vec![3, 0, -4]);
        let f = b.column(3).as_boolean();
        assert_eq!((f.value(0), f.value(1), f.value(2)), (true, false, true));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_wrong_cell_is_an_error_and_an_abandoned_table_leaves_nothing() {
        let d = dir("bad");
        for format in [RecordFormat::Csv, RecordFormat::Parquet] {
            let path = d.join(format.file("x"));
            let mut w = TableWriter::create(&path, format, &COLS).unwrap();
            w.row(&rows()[0]).unwrap();
            let wrong = [Cell::Int(1), Cell::OptFloat(None), Cell::Int(3), Cell::Bool(true)];
            if format == RecordFormat::Parquet {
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
