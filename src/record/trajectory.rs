//! `trajectory` and `metrics`, streamed while the run goes on and renamed into
//! place when it ends, as CSV (`trajectory.csv`, `metrics.csv`) or Parquet
//! (`trajectory.parquet`, `metrics.parquet`) with the same columns: each writer
//! turns what it records into rows of cells ([`super::table`]), and the table
//! writes them in the scenario's `record_format`.

use std::path::Path;

use nalgebra::Vector2;

use super::metrics::Instant;
use super::table::{Cell, Column, Kind, TableWriter};
use crate::error::Result;
use crate::scenario::RecordFormat;

/// The columns of `trajectory`: `t,robot,x,y,vx,vy,member`.
pub const TRAJECTORY_COLUMNS: [Column; 7] = [
    Column::new("t", Kind::Float),
    Column::new("robot", Kind::Int),
    Column::new("x", Kind::Float),
    Column::new("y", Kind::Float),
    Column::new("vx", Kind::Float),
    Column::new("vy", Kind::Float),
    Column::new("member", Kind::Bool),
];

/// The columns of `metrics`: `t,members,spacing_error,tracking_error,min_robot_distance,min_obstacle_distance`.
pub const METRICS_COLUMNS: [Column; 6] = [
    Column::new("t", Kind::Float),
    Column::new("members", Kind::Int),
    Column::new("spacing_error", Kind::OptFloat),
    Column::new("tracking_error", Kind::Float),
    Column::new("min_robot_distance", Kind::OptFloat),
    Column::new("min_obstacle_distance", Kind::OptFloat),
];

/// Streams `trajectory.csv` (or `.parquet`): `t,robot,x,y,vx,vy,member`.
pub struct TrajectoryWriter {
    table: TableWriter,
}

impl TrajectoryWriter {
    /// Starts `path` as CSV and writes its header.
    pub fn create(path: &Path) -> Result<Self> {
        Self::create_as(path, RecordFormat::Csv)
    }

    /// Starts `path` in `format`.
    pub fn create_as(path: &Path, format: RecordFormat) -> Result<Self> {
        Ok(TrajectoryWriter {
            table: TableWriter::create(path, format, &TRAJECTORY_COLUMNS)?,
        })
    }

    /// Writes into `table`, started with [`TRAJECTORY_COLUMNS`] (e.g. with other
    /// Parquet settings: [`TableWriter::create_parquet_with`]).
    pub fn with_table(table: TableWriter) -> Self {
        TrajectoryWriter { table }
    }

    /// One row per robot at time `t`.
    pub fn record(&mut self, t: f64, pos: &[Vector2<f64>], vel: &[Vector2<f64>], members: &[bool]) -> Result<()> {
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            self.table.row(&[
                Cell::Float(t),
                Cell::Int(i as i64),
                Cell::Float(p.x),
                Cell::Float(p.y),
                Cell::Float(v.x),
                Cell::Float(v.y),
                Cell::Bool(members[i]),
            ])?;
        }
        Ok(())
    }

    /// Makes the file visible.
    pub fn finish(self) -> Result<()> {
        self.table.finish()
    }
}

/// Streams `metrics.csv` (or `.parquet`): `t,members,spacing_error,tracking_error,min_robot_distance,min_obstacle_distance`
/// (empty cells, Parquet nulls, where a value is not defined).
pub struct MetricsWriter {
    table: TableWriter,
}

impl MetricsWriter {
    /// Starts `path` as CSV and writes its header.
    pub fn create(path: &Path) -> Result<Self> {
        Self::create_as(path, RecordFormat::Csv)
    }

    /// Starts `path` in `format`.
    pub fn create_as(path: &Path, format: RecordFormat) -> Result<Self> {
        Ok(MetricsWriter {
            table: TableWriter::create(path, format, &METRICS_COLUMNS)?,
        })
    }

    /// One row.
    pub fn record(&mut self, m: &Instant) -> Result<()> {
        self.table.row(&[
            Cell::Float(m.t),
            Cell::Int(m.members as i64),
            Cell::OptFloat(m.spacing_error),
            Cell::Float(m.tracking_error),
            Cell::OptFloat(Some(m.min_robot_distance)),
            Cell::OptFloat(Some(m.min_obstacle_distance)),
        ])
    }

    /// Makes the file visible.
    pub fn finish(self) -> Result<()> {
        self.table.finish()
    }
}
