//! `trajectory` and `metrics`, streamed while the run goes on and renamed into
//! place when it ends, as CSV (`trajectory.csv`, `metrics.csv`) or Parquet
//! (`trajectory.parquet`, `metrics.parquet`) with the same columns: each writer
//! turns what it records into rows of cells ([`super::table`]), and the table
//! writes them in the scenario's `record_format`.

use std::path::Path;

use nalgebra::Vector2;

use super::columns::{Cell, Column, Kind};
use super::mark::TableMark;
use super::step_metrics::Instant;
use super::table::TableWriter;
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

/// The columns of `trajectory` in a scenario with unicycle robots:
/// [`TRAJECTORY_COLUMNS`], then `heading` (rad, in (−π, π]) and `omega` (rad/s).
pub const UNICYCLE_TRAJECTORY_COLUMNS: [Column; 9] = [
    Column::new("t", Kind::Float),
    Column::new("robot", Kind::Int),
    Column::new("x", Kind::Float),
    Column::new("y", Kind::Float),
    Column::new("vx", Kind::Float),
    Column::new("vy", Kind::Float),
    Column::new("member", Kind::Bool),
    Column::new("heading", Kind::Float),
    Column::new("omega", Kind::Float),
];

/// Streams `trajectory.csv` (or `.parquet`): `t,robot,x,y,vx,vy,member`, and
/// `heading,omega` after `member` in a scenario with unicycle robots.
pub struct TrajectoryWriter {
    table: TableWriter,
    unicycles: bool,
}

impl TrajectoryWriter {
    /// Starts `path` as CSV and writes its header.
    pub fn create(path: &Path) -> Result<Self> {
        Self::create_as(path, &RecordFormat::Csv)
    }

    /// Starts `path` in `format`.
    pub fn create_as(path: &Path, format: &RecordFormat) -> Result<Self> {
        Self::create_in(path, format, false)
    }

    /// Like [`TrajectoryWriter::create`]; with `unicycles` (a scenario with unicycle
    /// robots) the columns are [`UNICYCLE_TRAJECTORY_COLUMNS`].
    pub fn create_with(path: &Path, unicycles: bool) -> Result<Self> {
        Self::create_in(path, &RecordFormat::Csv, unicycles)
    }

    /// Starts `path` in `format`, with the unicycle columns or not.
    pub fn create_in(path: &Path, format: &RecordFormat, unicycles: bool) -> Result<Self> {
        let columns: &'static [Column] = if unicycles {
            &UNICYCLE_TRAJECTORY_COLUMNS
        } else {
            &TRAJECTORY_COLUMNS
        };
        Ok(TrajectoryWriter {
            table: TableWriter::create(path, format, columns)?,
            unicycles,
        })
    }

    /// Takes up the trajectory `path` where a checkpoint's `mark` left it
    /// ([`TableWriter::resume`]).
    pub fn resume_in(path: &Path, format: &RecordFormat, unicycles: bool, mark: &TableMark) -> Result<Self> {
        let columns: &'static [Column] = if unicycles {
            &UNICYCLE_TRAJECTORY_COLUMNS
        } else {
            &TRAJECTORY_COLUMNS
        };
        Ok(TrajectoryWriter {
            table: TableWriter::resume(path, format, columns, mark)?,
            unicycles,
        })
    }

    /// Where the file stands, for a checkpoint ([`TableWriter::mark`]).
    pub fn mark(&mut self) -> Result<TableMark> {
        self.table.mark()
    }

    /// Writes into `table`, started with [`TRAJECTORY_COLUMNS`] (e.g. with other
    /// Parquet settings: `TableWriter::create_parquet_with`, cargo feature `parquet`).
    pub fn with_table(table: TableWriter) -> Self {
        TrajectoryWriter {
            table,
            unicycles: false,
        }
    }

    /// One row per robot at time `t`, with the headings (unit vectors) and turn
    /// rates of a unicycle file (ignored otherwise).
    pub fn record_with(
        &mut self,
        t: f64,
        pos: &[Vector2<f64>],
        vel: &[Vector2<f64>],
        members: &[bool],
        headings: &[Vector2<f64>],
        omega: &[f64],
    ) -> Result<()> {
        if !self.unicycles {
            return self.record(t, pos, vel, members);
        }
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            let [t, robot, x, y, vx, vy, member] = state_cells(t, i, p, v, members[i]);
            let heading = Cell::Float(crate::model::unicycle::angle(headings[i]));
            self.table
                .row(&[t, robot, x, y, vx, vy, member, heading, Cell::Float(omega[i])])?;
        }
        Ok(())
    }

    /// One row per robot in the world (`present[i]`) at time `t`: under
    /// `remove`/`add` events, a robot has rows only while it is in the world.
    pub fn record_present(
        &mut self,
        t: f64,
        pos: &[Vector2<f64>],
        vel: &[Vector2<f64>],
        members: &[bool],
        present: &[bool],
    ) -> Result<()> {
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            if present[i] {
                self.table.row(&state_cells(t, i, p, v, members[i]))?;
            }
        }
        Ok(())
    }

    /// One row per robot at time `t`.
    pub fn record(&mut self, t: f64, pos: &[Vector2<f64>], vel: &[Vector2<f64>], members: &[bool]) -> Result<()> {
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            self.table.row(&state_cells(t, i, p, v, members[i]))?;
        }
        Ok(())
    }

    /// Makes the file visible.
    pub fn finish(self) -> Result<()> {
        self.table.finish()
    }
}

/// The cells of [`TRAJECTORY_COLUMNS`] for robot `i` at time `t`.
fn state_cells(t: f64, i: usize, p: &Vector2<f64>, v: &Vector2<f64>, member: bool) -> [Cell; 7] {
    [
        Cell::Float(t),
        Cell::Int(i as i64),
        Cell::Float(p.x),
        Cell::Float(p.y),
        Cell::Float(v.x),
        Cell::Float(v.y),
        Cell::Bool(member),
    ]
}

/// Streams `metrics.csv` (or `.parquet`): `t,members,spacing_error,tracking_error,min_robot_distance,min_obstacle_distance`
/// (empty cells, Parquet nulls, where a value is not defined).
pub struct MetricsWriter {
    table: TableWriter,
}

impl MetricsWriter {
    /// Starts `path` as CSV and writes its header.
    pub fn create(path: &Path) -> Result<Self> {
        Self::create_as(path, &RecordFormat::Csv)
    }

    /// Starts `path` in `format`.
    pub fn create_as(path: &Path, format: &RecordFormat) -> Result<Self> {
        Ok(MetricsWriter {
            table: TableWriter::create(path, format, &METRICS_COLUMNS)?,
        })
    }

    /// Takes up the metrics `path` where a checkpoint's `mark` left it
    /// ([`TableWriter::resume`]).
    pub fn resume_as(path: &Path, format: &RecordFormat, mark: &TableMark) -> Result<Self> {
        Ok(MetricsWriter {
            table: TableWriter::resume(path, format, &METRICS_COLUMNS, mark)?,
        })
    }

    /// Where the file stands, for a checkpoint ([`TableWriter::mark`]).
    pub fn mark(&mut self) -> Result<TableMark> {
        self.table.mark()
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
