//! The Parquet sink of [`super::table`] (cargo feature `parquet`): rows gathered,
//! handed to Arrow's column encoders a batch at a time, written a row group at
//! a time.
//!
//! The sink drives the encoders itself (Parquet's `ArrowColumnWriter`s and a
//! `SerializedFileWriter`), in the same writes as Parquet's own `ArrowWriter`
//! would make, so its files are that writer's byte for byte; what it gains is
//! what a checkpoint needs (`ParquetSink::mark`): the rows of the row group
//! in progress, which it keeps until the row group is written, and the page
//! indexes of the row groups written, which Parquet keeps to itself until the
//! footer.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ::parquet::arrow::ArrowWriter;
use ::parquet::arrow::arrow_writer::{ArrowColumnWriter, ArrowRowGroupWriterFactory, compute_leaves};
use ::parquet::basic::{Compression, Encoding};
use ::parquet::column::writer::ColumnCloseResult;
use ::parquet::file::metadata::page_index::PageIndexBuilder;
use ::parquet::file::metadata::{
    ColumnChunkMetaData, FileMetaData, PageIndexPolicy, ParquetMetaData, ParquetMetaDataBuilder,
    ParquetMetaDataOptions, ParquetMetaDataReader, ParquetMetaDataWriter,
};
use ::parquet::file::page_index::column_index::ColumnIndexMetaData;
use ::parquet::file::page_index::offset_index::OffsetIndexMetaData;
use ::parquet::file::properties::WriterProperties;
use ::parquet::file::statistics::Statistics;
use ::parquet::file::writer::SerializedFileWriter;
use ::parquet::schema::types::{ColumnPath, SchemaDescriptor};
use arrow_array::builder::{BooleanBuilder, Float64Builder, Int64Builder};
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};

use super::atomic::AtomicFile;
use super::columns::{Cell, Column, Kind, mismatch};
use super::mark::{ParquetMark, TableMark, read_tail};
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

/// One column's cells: those not yet handed to the encoder, or those of a
/// mark (the row group in progress).
enum Values {
    Float(Vec<f64>),
    /// Undefined and non-finite cells are `None` already.
    OptFloat(Vec<Option<f64>>),
    Int(Vec<i64>),
    Bool(Vec<bool>),
}

impl Values {
    fn new(kind: Kind) -> Self {
        match kind {
            Kind::Float => Values::Float(Vec::new()),
            Kind::OptFloat => Values::OptFloat(Vec::new()),
            Kind::Int => Values::Int(Vec::new()),
            Kind::Bool => Values::Bool(Vec::new()),
        }
    }

    fn len(&self) -> usize {
        match self {
            Values::Float(v) => v.len(),
            Values::OptFloat(v) => v.len(),
            Values::Int(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }

    /// The Arrow array of rows `rows`, built as the encoder has always been
    /// handed them (through Arrow's builders).
    fn array(&self, rows: Range<usize>) -> ArrayRef {
        match self {
            Values::Float(v) => {
                let mut b = Float64Builder::with_capacity(rows.len());
                b.append_slice(&v[rows]);
                Arc::new(b.finish())
            }
            Values::OptFloat(v) => {
                let mut b = Float64Builder::with_capacity(rows.len());
                for x in &v[rows] {
                    b.append_option(*x);
                }
                Arc::new(b.finish())
            }
            Values::Int(v) => {
                let mut b = Int64Builder::with_capacity(rows.len());
                b.append_slice(&v[rows]);
                Arc::new(b.finish())
            }
            Values::Bool(v) => {
                let mut b = BooleanBuilder::with_capacity(rows.len());
                b.append_slice(&v[rows]);
                Arc::new(b.finish())
            }
        }
    }

    /// Forgets the cells, keeping the memory.
    fn clear(&mut self) {
        match self {
            Values::Float(v) => v.clear(),
            Values::OptFloat(v) => v.clear(),
            Values::Int(v) => v.clear(),
            Values::Bool(v) => v.clear(),
        }
    }

    /// Appends the cells of `array`, an array of [`Values::array`] (or a slice of one).
    fn extend_from(&mut self, array: &ArrayRef) {
        match self {
            Values::Float(v) => v.extend_from_slice(array.as_primitive::<Float64Type>().values()),
            Values::OptFloat(v) => v.extend(array.as_primitive::<Float64Type>().iter()),
            Values::Int(v) => v.extend_from_slice(array.as_primitive::<Int64Type>().values()),
            Values::Bool(v) => v.extend(array.as_boolean().values().iter()),
        }
    }

    /// Appends the cells of `other`, of the same kind.
    fn extend_with(&mut self, other: &Values) {
        match (self, other) {
            (Values::Float(v), Values::Float(o)) => v.extend_from_slice(o),
            (Values::OptFloat(v), Values::OptFloat(o)) => v.extend_from_slice(o),
            (Values::Int(v), Values::Int(o)) => v.extend_from_slice(o),
            (Values::Bool(v), Values::Bool(o)) => v.extend_from_slice(o),
            _ => unreachable!("one column's cells are of one kind"),
        }
    }

    /// The cells from row `at` on, taken out.
    fn split_off(&mut self, at: usize) -> Values {
        match self {
            Values::Float(v) => Values::Float(v.split_off(at)),
            Values::OptFloat(v) => Values::OptFloat(v.split_off(at)),
            Values::Int(v) => Values::Int(v.split_off(at)),
            Values::Bool(v) => Values::Bool(v.split_off(at)),
        }
    }

    /// The cells as bytes, for a checkpoint: 8 little-endian bytes a number (an
    /// `f64` by its bits), a leading 0 or 1 before each optional one, a byte a flag.
    fn to_bytes(&self) -> Vec<u8> {
        match self {
            Values::Float(v) => v.iter().flat_map(|x| x.to_bits().to_le_bytes()).collect(),
            Values::OptFloat(v) => v
                .iter()
                .flat_map(|x| {
                    let mut cell = [0u8; 9];
                    if let Some(x) = x {
                        cell[0] = 1;
                        cell[1..].copy_from_slice(&x.to_bits().to_le_bytes());
                    }
                    cell
                })
                .collect(),
            Values::Int(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::Bool(v) => v.iter().map(|&b| u8::from(b)).collect(),
        }
    }

    /// The cells of [`Values::to_bytes`] back, `rows` of them; `None` if the bytes are not so many.
    fn from_bytes(kind: Kind, bytes: &[u8], rows: usize) -> Option<Self> {
        let word = |c: &[u8]| -> [u8; 8] { c.try_into().unwrap_or_default() };
        let width = match kind {
            Kind::Float | Kind::Int => 8,
            Kind::OptFloat => 9,
            Kind::Bool => 1,
        };
        if bytes.len() != rows.checked_mul(width)? {
            return None;
        }
        Some(match kind {
            Kind::Float => Values::Float(
                bytes
                    .chunks(8)
                    .map(|c| f64::from_bits(u64::from_le_bytes(word(c))))
                    .collect(),
            ),
            Kind::OptFloat => Values::OptFloat(
                bytes
                    .chunks(9)
                    .map(|c| (c[0] == 1).then(|| f64::from_bits(u64::from_le_bytes(word(&c[1..])))))
                    .collect(),
            ),
            Kind::Int => Values::Int(bytes.chunks(8).map(|c| i64::from_le_bytes(word(c))).collect()),
            Kind::Bool => Values::Bool(bytes.iter().map(|&b| b == 1).collect()),
        })
    }
}

/// The page indexes of one written column chunk.
type ChunkIndexes = (Option<ColumnIndexMetaData>, Option<OffsetIndexMetaData>);

/// A Parquet table: rows gathered, handed to the encoder [`BATCH_ROWS`] at a
/// time, written out a row group at a time.
pub struct ParquetSink {
    path: PathBuf,
    columns: &'static [Column],
    schema: SchemaRef,
    /// The rows not yet handed to the encoder, column by column.
    pending: Vec<Values>,
    /// The rows of the row group in progress that the encoder has, in the
    /// writes it had them in: kept (the arrays it was handed, not a copy)
    /// for a checkpoint, whose mark holds them.
    handed: Vec<RecordBatch>,
    /// The row group's size (`None`: one row group).
    max_rows: Option<usize>,
    file: SerializedFileWriter<AtomicFile>,
    factory: ArrowRowGroupWriterFactory,
    /// The encoders of the row group in progress, once it has rows.
    encoders: Option<Vec<ArrowColumnWriter>>,
    /// The page indexes of the row groups written, as the footer will hold them.
    indexes: Vec<Vec<ChunkIndexes>>,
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
        Self::start(path, AtomicFile::create(path)?, columns, props)
    }

    /// A sink writing into `file`, which is empty.
    fn start(path: &Path, file: AtomicFile, columns: &'static [Column], props: WriterProperties) -> Result<Self> {
        // Row groups cut by their size in bytes, or content-defined pages,
        // depend on more than the rows that a checkpoint keeps.
        if props.max_row_group_bytes().is_some() || props.content_defined_chunking().is_some() {
            return Err(Error::write(
                path,
                std::io::Error::other("row groups limited in bytes and content-defined chunking are not supported"),
            ));
        }
        let schema = Arc::new(arrow_schema(columns));
        let max_rows = props.max_row_group_row_count();
        // Parquet's own writer sets the file up (the Parquet schema, the Arrow
        // schema in the metadata, the magic), before any row.
        let (file, factory) = ArrowWriter::try_new(file, schema.clone(), Some(props))
            .and_then(ArrowWriter::into_serialized_writer)
            .map_err(pq(path))?;
        Ok(ParquetSink {
            path: path.to_path_buf(),
            columns,
            schema,
            pending: columns.iter().map(|c| Values::new(c.kind)).collect(),
            handed: Vec::new(),
            max_rows,
            file,
            factory,
            encoders: None,
            indexes: Vec::new(),
        })
    }

    /// Rows of the row group in progress, handed to the encoder or not.
    fn len(&self) -> usize {
        self.encoded() + self.pending_len()
    }

    fn pending_len(&self) -> usize {
        self.pending.first().map_or(0, Values::len)
    }

    fn encoded(&self) -> usize {
        self.handed.iter().map(RecordBatch::num_rows).sum()
    }

    pub(super) fn row(&mut self, cells: &[Cell]) -> Result<()> {
        if cells.len() != self.columns.len() {
            return Err(Error::Write {
                path: self.path.clone(),
                source: std::io::Error::other(format!("{} cells for {} columns", cells.len(), self.columns.len())),
            });
        }
        // Checked whole before any is kept, so the columns stay of one length.
        if let Some((col, cell)) = self.columns.iter().zip(cells).find(|(col, cell)| {
            !matches!(
                (col.kind, cell),
                (Kind::Float, Cell::Float(_))
                    | (Kind::OptFloat, Cell::OptFloat(_))
                    | (Kind::Int, Cell::Int(_))
                    | (Kind::Bool, Cell::Bool(_))
            )
        }) {
            return Err(mismatch(&self.path, col, cell));
        }
        for (values, cell) in self.pending.iter_mut().zip(cells) {
            match (values, *cell) {
                (Values::Float(v), Cell::Float(x)) => v.push(x),
                (Values::OptFloat(v), Cell::OptFloat(x)) => v.push(x.filter(|v| v.is_finite())),
                (Values::Int(v), Cell::Int(i)) => v.push(i),
                (Values::Bool(v), Cell::Bool(b)) => v.push(b),
                _ => unreachable!("the kinds were checked above"),
            }
        }
        if self.pending_len() >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    /// Hands the rows not yet encoded to the encoder as one batch, cut where a
    /// row group ends (as Parquet's `ArrowWriter::write` cuts it), and writes
    /// out every row group that it fills.
    fn flush(&mut self) -> Result<()> {
        let n = self.pending_len();
        if n == 0 {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self.pending.iter().map(|v| v.array(0..n)).collect();
        for v in &mut self.pending {
            v.clear();
        }
        let mut batch = RecordBatch::try_new(self.schema.clone(), arrays).map_err(|e| Error::Write {
            path: self.path.clone(),
            source: std::io::Error::other(e),
        })?;
        loop {
            let buffered = self.encoded();
            let take = match self.max_rows {
                Some(max) if buffered + batch.num_rows() > max => max - buffered,
                _ => batch.num_rows(),
            };
            self.encode(batch.slice(0, take))?;
            if self.max_rows.is_some_and(|max| self.encoded() >= max) {
                self.close_row_group()?;
            }
            if take == batch.num_rows() {
                return Ok(());
            }
            batch = batch.slice(take, batch.num_rows() - take);
        }
    }

    /// One write of rows to the encoders of the row group in progress.
    fn encode(&mut self, batch: RecordBatch) -> Result<()> {
        let path = &self.path;
        let encoders = match &mut self.encoders {
            Some(e) => e,
            slot => slot.insert(
                self.factory
                    .create_column_writers(self.file.flushed_row_groups().len())
                    .map_err(pq(path))?,
            ),
        };
        for ((field, array), encoder) in self
            .schema
            .fields()
            .iter()
            .zip(batch.columns())
            .zip(encoders.iter_mut())
        {
            // One leaf per column: the columns are flat.
            for leaf in compute_leaves(field, array).map_err(pq(path))? {
                encoder.write(&leaf).map_err(pq(path))?;
            }
        }
        self.handed.push(batch);
        Ok(())
    }

    /// Writes out the row group in progress, and keeps its page indexes.
    fn close_row_group(&mut self) -> Result<()> {
        let Some(encoders) = self.encoders.take() else {
            return Ok(());
        };
        let path = &self.path;
        let mut group = self.file.next_row_group().map_err(pq(path))?;
        let mut indexes = Vec::with_capacity(encoders.len());
        for encoder in encoders {
            let chunk = encoder.close().map_err(pq(path))?;
            let closed = chunk.close();
            indexes.push((closed.column_index.clone(), closed.offset_index.clone()));
            chunk.append_to_row_group(&mut group).map_err(pq(path))?;
        }
        let written = group.close().map_err(pq(path))?;
        // The offset index as the file holds it: a chunk's pages follow one
        // another from its first data page (the dictionary page before them).
        for ((_, offsets), chunk) in indexes.iter_mut().zip(written.columns()) {
            if let Some(offsets) = offsets {
                let mut at = chunk.data_page_offset();
                for page in &mut offsets.page_locations {
                    page.offset = at;
                    at += i64::from(page.compressed_page_size);
                }
            }
        }
        self.indexes.push(indexes);
        self.handed.clear();
        Ok(())
    }

    /// Where the table stands, for a checkpoint, without changing what it will
    /// write: the row groups written so far are flushed and synced, and their
    /// length noted; the footer that they would have, and the rows of the row
    /// group in progress, go into the mark.
    pub(super) fn mark(&mut self) -> Result<TableMark> {
        let path = self.path.clone();
        self.file.flush().map_err(|e| Error::write(&path, e))?;
        let (tmp, len) = self.file.inner_mut().mark()?;
        if len != self.file.bytes_written() as u64 {
            return Err(Error::write(
                &path,
                std::io::Error::other(format!("{len} bytes on disk for {} written", self.file.bytes_written())),
            ));
        }
        let tail = read_tail(self.file.inner().tmp_path(), len)?;
        Ok(TableMark {
            tmp,
            len,
            tail,
            parquet: Some(ParquetMark {
                footer: self.footer()?,
                rows: self.len() as u64,
                cells: self.cells().iter().map(Values::to_bytes).collect(),
                written: self.handed.iter().map(|b| b.num_rows() as u64).collect(),
            }),
        })
    }

    /// Every row of the row group in progress, column by column: those handed
    /// to the encoder, then the rest.
    fn cells(&self) -> Vec<Values> {
        let mut cells: Vec<Values> = self.columns.iter().map(|c| Values::new(c.kind)).collect();
        for (k, column) in cells.iter_mut().enumerate() {
            for batch in &self.handed {
                column.extend_from(batch.column(k));
            }
            column.extend_with(&self.pending[k]);
        }
        cells
    }

    /// The footer of the row groups written so far, page indexes first, as a
    /// file of its own would end (its offsets count from its own start); empty
    /// before the first row group.
    fn footer(&self) -> Result<Vec<u8>> {
        let groups = self.file.flushed_row_groups();
        if groups.is_empty() {
            return Ok(Vec::new());
        }
        let path = &self.path;
        let schema = Arc::new(SchemaDescriptor::new(self.file.schema_descr().root_schema_ptr()));
        let num_rows = groups.iter().map(|g| g.num_rows()).sum();
        let mut index = PageIndexBuilder::try_new(groups.len(), self.columns.len()).map_err(pq(path))?;
        for (g, chunks) in self.indexes.iter().enumerate() {
            for (c, (column, offsets)) in chunks.iter().enumerate() {
                if let Some(column) = column {
                    index.try_put_column_index(column.clone(), g, c).map_err(pq(path))?;
                }
                if let Some(offsets) = offsets {
                    index.try_put_offset_index(offsets.clone(), g, c).map_err(pq(path))?;
                }
            }
        }
        let metadata = ParquetMetaDataBuilder::new(FileMetaData::new(1, num_rows, None, None, schema, None))
            .set_row_groups(groups.to_vec())
            .set_page_index(Some(Arc::new(index.try_build().map_err(pq(path))?)))
            .build();
        let mut footer = Vec::new();
        ParquetMetaDataWriter::new(&mut footer, &metadata)
            .finish()
            .map_err(pq(path))?;
        Ok(footer)
    }

    /// Takes the table up where `mark` left it: the row groups written then are
    /// copied from `source` (the first `mark.len` bytes of the checkpointed
    /// run's file), column chunk by column chunk, with the metadata of the
    /// mark's footer; the rows of the row group in progress are handed to the
    /// encoder again in the writes they were handed in, and the rest kept.
    pub(super) fn resume(
        path: &Path,
        source: &Path,
        columns: &'static [Column],
        mark: &TableMark,
        props: WriterProperties,
    ) -> Result<Self> {
        let bad = |why: String| Error::checkpoint(path, why);
        let Some(part) = &mark.parquet else {
            return Err(bad("the checkpoint holds no Parquet state for this table".into()));
        };
        let mut sink = Self::start(path, AtomicFile::create_resumed(path)?, columns, props)?;
        if !part.footer.is_empty() {
            let metadata = read_footer(&part.footer).map_err(|e| bad(format!("its footer does not read: {e}")))?;
            let from = std::fs::File::open(source).map_err(|e| Error::read(source, e))?;
            sink.append_row_groups(&metadata, &from, source)?;
        }
        if sink.file.bytes_written() as u64 != mark.len {
            return Err(Error::bad_output(
                source,
                format!(
                    "its row groups end at byte {}, and the checkpoint recorded {}",
                    sink.file.bytes_written(),
                    mark.len
                ),
            ));
        }
        let rows = usize::try_from(part.rows).map_err(|_| bad("too many rows".into()))?;
        if part.cells.len() != columns.len() {
            return Err(bad(format!("{} columns saved for {}", part.cells.len(), columns.len())));
        }
        let mut saved = Vec::with_capacity(columns.len());
        for (col, bytes) in columns.iter().zip(&part.cells) {
            saved.push(
                Values::from_bytes(col.kind, bytes, rows)
                    .ok_or_else(|| bad(format!("the saved cells of column `{}` are not {rows} rows", col.name)))?,
            );
        }
        let mut at: usize = 0;
        for &n in &part.written {
            let n = usize::try_from(n).map_err(|_| bad("too many rows".into()))?;
            // Fewer than a row group: a full one would have been written out.
            at.checked_add(n)
                .filter(|&end| end <= rows && sink.max_rows.is_none_or(|max| end < max))
                .ok_or_else(|| bad("its rows handed to the encoder are not among its rows".into()))?;
            let arrays: Vec<ArrayRef> = saved.iter().map(|v| v.array(at..at + n)).collect();
            let batch = RecordBatch::try_new(sink.schema.clone(), arrays)
                .map_err(|e| Error::write(path, std::io::Error::other(e)))?;
            sink.encode(batch)?;
            at += n;
        }
        sink.pending = saved.iter_mut().map(|v| v.split_off(at)).collect();
        Ok(sink)
    }

    /// Copies the row groups that `metadata` describes from `from` (the file `source`).
    fn append_row_groups(&mut self, metadata: &ParquetMetaData, from: &std::fs::File, source: &Path) -> Result<()> {
        let path = self.path.clone();
        for (g, group) in metadata.row_groups().iter().enumerate() {
            let page_index = metadata.page_index_for_row_group(g);
            let mut writer = self.file.next_row_group().map_err(pq(&path))?;
            let mut indexes = Vec::with_capacity(group.num_columns());
            for (c, chunk) in group.columns().iter().enumerate() {
                let index = (page_index.column_index(c).cloned(), page_index.offset_index(c).cloned());
                let close = ColumnCloseResult {
                    bytes_written: chunk.compressed_size() as u64,
                    rows_written: group.num_rows() as u64,
                    metadata: as_written(chunk).map_err(pq(&path))?,
                    bloom_filter: None,
                    column_index: index.0.clone(),
                    offset_index: index.1.clone(),
                };
                writer.append_column(from, close).map_err(|e| {
                    Error::bad_output(
                        source,
                        format!("does not hold the row groups that the checkpoint recorded: {e}"),
                    )
                })?;
                indexes.push(index);
            }
            writer.close().map_err(pq(&path))?;
            self.indexes.push(indexes);
        }
        Ok(())
    }

    pub(super) fn finish(mut self) -> Result<()> {
        self.flush()?;
        self.close_row_group()?;
        let path = self.path.clone();
        // The footer, then the temporary file is synced and renamed.
        self.file.into_inner().map_err(pq(&path))?.commit()
    }
}

/// A column chunk's metadata as read back, with what reading it loses put
/// back as the column writer sets it: whether the statistics also go into the
/// deprecated `min` and `max` fields (for a signed sort order).
fn as_written(chunk: &ColumnChunkMetaData) -> ::parquet::errors::Result<ColumnChunkMetaData> {
    let Some(stats) = chunk.statistics() else {
        return Ok(chunk.clone());
    };
    let compat = chunk.column_descr().sort_order().is_signed();
    let stats = match stats.clone() {
        Statistics::Boolean(s) => Statistics::Boolean(s.with_backwards_compatible_min_max(compat)),
        Statistics::Int32(s) => Statistics::Int32(s.with_backwards_compatible_min_max(compat)),
        Statistics::Int64(s) => Statistics::Int64(s.with_backwards_compatible_min_max(compat)),
        Statistics::Int96(s) => Statistics::Int96(s.with_backwards_compatible_min_max(compat)),
        Statistics::Float(s) => Statistics::Float(s.with_backwards_compatible_min_max(compat)),
        Statistics::Double(s) => Statistics::Double(s.with_backwards_compatible_min_max(compat)),
        Statistics::ByteArray(s) => Statistics::ByteArray(s.with_backwards_compatible_min_max(compat)),
        Statistics::FixedLenByteArray(s) => Statistics::FixedLenByteArray(s.with_backwards_compatible_min_max(compat)),
    };
    chunk.clone().into_builder().set_statistics(stats).build()
}

/// The metadata of a mark's footer ([`ParquetSink::footer`]), every statistic as written.
fn read_footer(footer: &[u8]) -> ::parquet::errors::Result<ParquetMetaData> {
    ParquetMetaDataReader::new()
        .with_page_index_policy(PageIndexPolicy::Required)
        .with_metadata_options(Some(ParquetMetaDataOptions::new().with_encoding_stats_as_mask(false)))
        .parse_and_finish(&bytes::Bytes::copy_from_slice(footer))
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

    /// A trajectory-like table: a dictionary-encoded time, byte-stream-split
    /// state, a nullable column, an index and a flag.
    const WIDE: [Column; 5] = [
        Column::new("t", Kind::Float),
        Column::new("x", Kind::Float),
        Column::new("e", Kind::OptFloat),
        Column::new("robot", Kind::Int),
        Column::new("member", Kind::Bool),
    ];

    fn wide_row(k: usize) -> [Cell; 5] {
        let robot = (k % 1000) as i64;
        let t = (k / 1000) as f64 * 0.1;
        let x = (k as f64 * 0.37).sin() * 1e3;
        let e = match k % 7 {
            0 => None,
            3 => Some(f64::INFINITY),
            _ => Some((k as f64).sqrt()),
        };
        [
            Cell::Float(t),
            Cell::Float(x),
            Cell::OptFloat(e),
            Cell::Int(robot),
            Cell::Bool(k.is_multiple_of(3)),
        ]
    }

    /// Row groups of 100,000 rows (not a multiple of [`BATCH_ROWS`], so that
    /// batches are cut at row groups) in the shipped properties otherwise.
    fn small_groups() -> WriterProperties {
        let mut b = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_max_row_group_row_count(Some(100_000));
        for c in STATE_COLUMNS {
            b = b
                .set_column_dictionary_enabled(ColumnPath::from(c), false)
                .set_column_encoding(ColumnPath::from(c), Encoding::BYTE_STREAM_SPLIT);
        }
        b.build()
    }

    const N: usize = 350_000;

    /// The table of `WIDE` rows `0..N` written by the sink, uninterrupted.
    fn uninterrupted(d: &Path, props: WriterProperties) -> Vec<u8> {
        let path = d.join("whole.parquet");
        let mut s = ParquetSink::create_with(&path, &WIDE, props).unwrap();
        for k in 0..N {
            s.row(&wide_row(k)).unwrap();
        }
        s.finish().unwrap();
        std::fs::read(&path).unwrap()
    }

    #[test]
    fn the_sink_writes_what_parquets_arrow_writer_writes() {
        // The files the sink wrote when it handed Parquet's `ArrowWriter` a
        // batch of `BATCH_ROWS` rows at a time: its files must stay those.
        let d = dir("pq-same");
        for props in [small_groups(), writer_properties()] {
            let ours = uninterrupted(&d, props.clone());
            let mut theirs = Vec::new();
            let schema = Arc::new(arrow_schema(&WIDE));
            let mut w = ArrowWriter::try_new(&mut theirs, schema.clone(), Some(props)).unwrap();
            for start in (0..N).step_by(BATCH_ROWS) {
                let mut values: Vec<Values> = WIDE.iter().map(|c| Values::new(c.kind)).collect();
                for k in start..(start + BATCH_ROWS).min(N) {
                    for (v, cell) in values.iter_mut().zip(wide_row(k)) {
                        match (v, cell) {
                            (Values::Float(v), Cell::Float(x)) => v.push(x),
                            (Values::OptFloat(v), Cell::OptFloat(x)) => v.push(x.filter(|x| x.is_finite())),
                            (Values::Int(v), Cell::Int(x)) => v.push(x),
                            (Values::Bool(v), Cell::Bool(x)) => v.push(x),
                            _ => unreachable!(),
                        }
                    }
                }
                let arrays = values.iter().map(|v| v.array(0..v.len())).collect();
                w.write(&RecordBatch::try_new(schema.clone(), arrays).unwrap()).unwrap();
            }
            w.close().unwrap();
            assert!(ours == theirs, "{} and {} bytes", ours.len(), theirs.len());
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_mark_resumes_into_the_uninterrupted_file() {
        let d = dir("pq-mark");
        // Before any row, inside the first batch, at a batch's end, at a row
        // group's end, inside row groups after one and after three are
        // written, at the last row; and in the shipped properties' one row group.
        let small = vec![0, 5, BATCH_ROWS, 100_000, 150_001, 312_345, N];
        let shipped = vec![3 * BATCH_ROWS + 17, N];
        for (props, groups, stops) in [(small_groups(), 4, small), (writer_properties(), 1, shipped)] {
            let whole = uninterrupted(&d, props.clone());
            let meta = ParquetMetaDataReader::new()
                .parse_and_finish(&bytes::Bytes::from(whole.clone()))
                .unwrap();
            assert_eq!(meta.num_row_groups(), groups);
            for stop in stops {
                let path = d.join(format!("stopped-{stop}.parquet"));
                let mut s = ParquetSink::create_with(&path, &WIDE, props.clone()).unwrap();
                for k in 0..stop {
                    s.row(&wide_row(k)).unwrap();
                }
                let mark = s.mark().unwrap();
                // Through the checkpoint's encoding.
                let mark: TableMark = postcard::from_bytes(&postcard::to_stdvec(&mark).unwrap()).unwrap();
                assert_eq!(
                    whole[..mark.len as usize],
                    std::fs::read(d.join(&mark.tmp)).unwrap()[..]
                );
                // The stopped run goes on a little (its temporary file grows) and dies.
                for k in stop..(stop + 70_000).min(N) {
                    s.row(&wide_row(k)).unwrap();
                }
                drop(s);
                let source = d.join(&mark.tmp);
                let mut s = ParquetSink::resume(&path, &source, &WIDE, &mark, props.clone()).unwrap();
                for k in stop..N {
                    s.row(&wide_row(k)).unwrap();
                }
                s.finish().unwrap();
                assert!(std::fs::read(&path).unwrap() == whole, "resumed at row {stop}");
                std::fs::remove_file(&source).unwrap();
                std::fs::remove_file(&path).unwrap();
            }
        }
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_table_that_does_not_hold_the_marks_row_groups_is_refused() {
        let d = dir("pq-short");
        let path = d.join("x.parquet");
        let mut s = ParquetSink::create_with(&path, &WIDE, small_groups()).unwrap();
        for k in 0..250_000 {
            s.row(&wide_row(k)).unwrap();
        }
        let mark = s.mark().unwrap();
        drop(s);
        let source = d.join(&mark.tmp);
        let bytes = std::fs::read(&source).unwrap();
        std::fs::write(&source, &bytes[..mark.len as usize - 1]).unwrap();
        let e = TableWriter::resume(&path, &RecordFormat::Parquet, &WIDE, &mark)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("does not hold the"), "{e}");
        // The right length but other bytes: the tail tells.
        let mut other = bytes.clone();
        other[mark.len as usize - 3] ^= 1;
        std::fs::write(&source, &other).unwrap();
        assert!(TableWriter::resume(&path, &RecordFormat::Parquet, &WIDE, &mark).is_err());
        // A CSV mark is not a Parquet one.
        let csv = TableMark {
            parquet: None,
            ..mark.clone()
        };
        assert!(TableWriter::resume(&path, &RecordFormat::Parquet, &WIDE, &csv).is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
