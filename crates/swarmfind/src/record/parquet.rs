//! The Parquet sink of [`super::table`] (cargo feature `parquet`): rows gathered
//! into Arrow arrays, encoded a batch at a time, written a row group at a time.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ::parquet::arrow::ArrowWriter;
use ::parquet::basic::{Compression, Encoding};
use ::parquet::file::properties::WriterProperties;
use ::parquet::schema::types::ColumnPath;
use arrow_array::builder::{BooleanBuilder, Float64Builder, Int64Builder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};

use super::atomic::AtomicFile;
use super::columns::{Cell, Column, Kind, mismatch};
use crate::error::{Error, Result};

/// Rows per Parquet row group (2^20: about 100 instants of a 10,000-robot trajectory).
pub const ROW_GROUP_ROWS: usize = 1 << 20;
/// Rows gathered before they are handed to the Parquet encoder.
pub const BATCH_ROWS: usize = 1 << 16;

fn pq(path: &Path) -> impl Fn(::parquet::errors::ParquetError) -> Error + '_ {
    move |e| Error::Write {
        path: path.to_path_buf(),
        source: match e {
            ::parquet::errors::ParquetError::External(inner) => std::io::Error::other(inner),
            other => std::io::Error::other(other),
        },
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

impl ParquetSink {
    /// The table's file.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }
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
/// against other settings in benches/record_format.rs (docs/PERFORMANCE.md).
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
    pub(super) fn create(path: &Path, columns: &'static [Column]) -> Result<Self> {
        Self::create_with(path, columns, writer_properties())
    }

    pub(super) fn create_with(path: &Path, columns: &'static [Column], props: WriterProperties) -> Result<Self> {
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

    pub(super) fn row(&mut self, cells: &[Cell]) -> Result<()> {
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

    pub(super) fn finish(mut self) -> Result<()> {
        self.flush()?;
        let path = self.path.clone();
        // The footer, then the temporary file is synced and renamed.
        self.writer.into_inner().map_err(pq(&path))?.commit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::table::TableWriter;
    use crate::scenario::RecordFormat;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

    use crate::record::table::tests::{COLS, dir, rows};

    #[test]
    fn parquet_types_values_and_nulls() {
        use arrow_array::Array;
        use arrow_array::cast::AsArray;
        use arrow_array::types::{Float64Type, Int64Type};
        let d = dir("pq");
        let path = d.join("x.parquet");
        let mut w = TableWriter::create(&path, &RecordFormat::Parquet, &COLS).unwrap();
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
}
