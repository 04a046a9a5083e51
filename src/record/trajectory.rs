//! `trajectory.csv` and `metrics.csv`, streamed while the run goes on and
//! renamed into place when it ends.

use std::io::Write;
use std::path::Path;

use nalgebra::Vector2;

use super::atomic::AtomicFile;
use super::metrics::Instant;
use crate::error::{Error, Result};

/// Streams `trajectory.csv`: `t,robot,x,y,vx,vy,member`, and `heading,omega`
/// after `member` in a scenario with unicycle robots.
pub struct TrajectoryWriter {
    file: AtomicFile,
    wheeled: bool,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Write {
        path: path.to_path_buf(),
        source,
    }
}

impl TrajectoryWriter {
    /// Starts the file and writes its header.
    pub fn create(path: &Path) -> Result<Self> {
        let mut file = AtomicFile::create(path)?;
        writeln!(file.writer(), "t,robot,x,y,vx,vy,member").map_err(io(path))?;
        Ok(TrajectoryWriter { file, wheeled: false })
    }

    /// Like [`TrajectoryWriter::create`]; with `wheeled` (a scenario with unicycle
    /// robots) the header and the rows gain `heading` (rad, in (−π, π]) and
    /// `omega` (rad/s) after `member`.
    pub fn create_with(path: &Path, wheeled: bool) -> Result<Self> {
        if !wheeled {
            return Self::create(path);
        }
        let mut file = AtomicFile::create(path)?;
        writeln!(file.writer(), "t,robot,x,y,vx,vy,member,heading,omega").map_err(io(path))?;
        Ok(TrajectoryWriter { file, wheeled })
    }

    /// One row per robot at time `t`, with the headings (unit vectors) and turn
    /// rates of a wheeled file (ignored otherwise).
    pub fn record_with(
        &mut self,
        t: f64,
        pos: &[Vector2<f64>],
        vel: &[Vector2<f64>],
        members: &[bool],
        headings: &[Vector2<f64>],
        omega: &[f64],
    ) -> Result<()> {
        if !self.wheeled {
            return self.record(t, pos, vel, members);
        }
        let path = self.file.path().to_path_buf();
        let w = self.file.writer();
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            let (th, om) = (crate::control::unicycle::angle(headings[i]), omega[i]);
            writeln!(
                w,
                "{t},{i},{},{},{},{},{},{th},{om}",
                p.x, p.y, v.x, v.y, members[i] as u8
            )
            .map_err(io(&path))?;
        }
        Ok(())
    }

    /// One row per robot at time `t`.
    pub fn record(&mut self, t: f64, pos: &[Vector2<f64>], vel: &[Vector2<f64>], members: &[bool]) -> Result<()> {
        let path = self.file.path().to_path_buf();
        let w = self.file.writer();
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            writeln!(w, "{t},{i},{},{},{},{},{}", p.x, p.y, v.x, v.y, members[i] as u8).map_err(io(&path))?;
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
        let path = self.file.path().to_path_buf();
        let w = self.file.writer();
        for (i, (p, v)) in pos.iter().zip(vel).enumerate() {
            if present[i] {
                writeln!(w, "{t},{i},{},{},{},{},{}", p.x, p.y, v.x, v.y, members[i] as u8).map_err(io(&path))?;
            }
        }
        Ok(())
    }

    /// Makes the file visible.
    pub fn finish(self) -> Result<()> {
        self.file.commit()
    }
}

/// Streams `metrics.csv`: `t,members,spacing_error,tracking_error,min_robot_distance,min_obstacle_distance`
/// (empty cells where a value is not defined).
pub struct MetricsWriter {
    file: AtomicFile,
}

fn cell(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite()).map(|v| v.to_string()).unwrap_or_default()
}

impl MetricsWriter {
    /// Starts the file and writes its header.
    pub fn create(path: &Path) -> Result<Self> {
        let mut file = AtomicFile::create(path)?;
        writeln!(
            file.writer(),
            "t,members,spacing_error,tracking_error,min_robot_distance,min_obstacle_distance"
        )
        .map_err(io(path))?;
        Ok(MetricsWriter { file })
    }

    /// One row.
    pub fn record(&mut self, m: &Instant) -> Result<()> {
        let path = self.file.path().to_path_buf();
        writeln!(
            self.file.writer(),
            "{},{},{},{},{},{}",
            m.t,
            m.members,
            cell(m.spacing_error),
            m.tracking_error,
            cell(Some(m.min_robot_distance)),
            cell(Some(m.min_obstacle_distance))
        )
        .map_err(io(&path))
    }

    /// Makes the file visible.
    pub fn finish(self) -> Result<()> {
        self.file.commit()
    }
}
