//! Loading a run's output directory (and a `compare` directory) for figures and replay.
//!
//! Nothing here re-runs the simulation: everything comes from the files a run wrote.

use std::path::{Path, PathBuf};

use super::Summary;
use crate::error::{Error, Result};
use crate::scenario::ScenarioRecord;

/// The columns `trajectory.csv` starts with.
const TRAJECTORY_HEADER: [&str; 7] = ["t", "robot", "x", "y", "vx", "vy", "member"];

/// `trajectory.csv`, frame by frame: every robot at every recorded instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Recorded instants, s, ascending.
    pub times: Vec<f64>,
    /// Number of robots.
    pub robots: usize,
    /// Positions `[x, y]` (m), frame-major: robot `i` of frame `k` at `k * robots + i`.
    pub positions: Vec<[f64; 2]>,
    /// Member flags, laid out as `positions`.
    pub members: Vec<bool>,
    /// Headings, rad, laid out as `positions`, from the `heading` column of a
    /// scenario with unicycle robots; empty for a file without it.
    pub headings: Vec<f64>,
}

impl Trajectory {
    /// Reads and checks `trajectory.csv`: the header, one row per robot per instant
    /// with robots numbered from 0 in order, the same instant within a frame, and
    /// instants strictly ascending.
    pub fn read(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|source| Error::read(path, source))?;
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(std::io::BufReader::with_capacity(1 << 16, file));
        let csv_err = |source| Error::csv(path, source);
        let header = rdr.byte_headers().map_err(csv_err)?.clone();
        let names: Vec<&[u8]> = header.iter().collect();
        if names.len() < TRAJECTORY_HEADER.len()
            || TRAJECTORY_HEADER
                .iter()
                .zip(&names)
                .any(|(want, got)| want.as_bytes() != *got)
        {
            return Err(Error::bad_output(
                path,
                format!(
                    "the header is `{}`, expected `{}`",
                    String::from_utf8_lossy(header.as_slice()),
                    TRAJECTORY_HEADER.join(",")
                ),
            ));
        }
        let mut t = Trajectory {
            times: Vec::new(),
            robots: 0,
            positions: Vec::new(),
            members: Vec::new(),
            headings: Vec::new(),
        };
        // `heading,omega` after `member` (scenarios with unicycle robots).
        let wheeled = names.get(7) == Some(&&b"heading"[..]);
        let mut in_frame = 0usize; // rows of the current frame so far
        let mut row = csv::ByteRecord::new();
        while rdr.read_byte_record(&mut row).map_err(csv_err)? {
            let line = row.position().map(|p| p.line()).unwrap_or(0);
            let field = |k: usize| -> Result<f64> {
                let raw = row.get(k).unwrap_or_default();
                std::str::from_utf8(raw)
                    .ok()
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        Error::bad_output(
                            path,
                            format!(
                                "line {line}: column `{}` is `{}`, not a finite number",
                                TRAJECTORY_HEADER[k],
                                String::from_utf8_lossy(raw)
                            ),
                        )
                    })
            };
            let time = field(0)?;
            let robot = field(1)?;
            let (x, y) = (field(2)?, field(3)?);
            let member = field(6)?;
            if robot < 0.0 || robot.fract() != 0.0 {
                return Err(Error::bad_output(
                    path,
                    format!("line {line}: robot `{robot}` is not an index"),
                ));
            }
            let robot = robot as usize;
            if robot == 0 {
                if t.times.is_empty() {
                    // the first frame starts
                } else if t.robots == 0 {
                    t.robots = in_frame; // the first frame ended
                } else if in_frame != t.robots {
                    return Err(Error::bad_output(
                        path,
                        format!(
                            "line {line}: the frame at t = {} has {in_frame} robots, the first had {}",
                            t.times.last().copied().unwrap_or_default(),
                            t.robots
                        ),
                    ));
                }
                if let Some(&last) = t.times.last()
                    && time <= last
                {
                    return Err(Error::bad_output(
                        path,
                        format!("line {line}: t = {time} after t = {last}; instants must ascend"),
                    ));
                }
                t.times.push(time);
                in_frame = 0;
            } else if t.times.is_empty() {
                return Err(Error::bad_output(
                    path,
                    format!("line {line}: the first row must be robot 0"),
                ));
            }
            if robot != in_frame || (t.robots > 0 && robot >= t.robots) {
                return Err(Error::bad_output(
                    path,
                    format!("line {line}: robot {robot} where robot {in_frame} was expected"),
                ));
            }
            if let Some(&frame_t) = t.times.last()
                && time != frame_t
            {
                return Err(Error::bad_output(
                    path,
                    format!("line {line}: t = {time} inside the frame at t = {frame_t}"),
                ));
            }
            if member != 0.0 && member != 1.0 {
                return Err(Error::bad_output(
                    path,
                    format!("line {line}: member is `{member}`, not 0 or 1"),
                ));
            }
            t.positions.push([x, y]);
            t.members.push(member == 1.0);
            if wheeled {
                let raw = row.get(7).unwrap_or_default();
                let heading = std::str::from_utf8(raw)
                    .ok()
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        Error::bad_output(
                            path,
                            format!(
                                "line {line}: column `heading` is `{}`, not a finite number",
                                String::from_utf8_lossy(raw)
                            ),
                        )
                    })?;
                t.headings.push(heading);
            }
            in_frame += 1;
        }
        if t.times.is_empty() {
            return Err(Error::bad_output(path, "no rows"));
        }
        if t.robots == 0 {
            t.robots = in_frame;
        } else if in_frame != t.robots {
            return Err(Error::bad_output(
                path,
                format!(
                    "the last frame (t = {}) has {in_frame} robots, not {}: the file is cut short",
                    t.times.last().copied().unwrap_or_default(),
                    t.robots
                ),
            ));
        }
        Ok(t)
    }

    /// Number of recorded instants.
    pub fn frames(&self) -> usize {
        self.times.len()
    }

    /// All robots at frame `k`.
    pub fn frame(&self, k: usize) -> &[[f64; 2]] {
        &self.positions[k * self.robots..(k + 1) * self.robots]
    }

    /// Member flags at frame `k`.
    pub fn frame_members(&self, k: usize) -> &[bool] {
        &self.members[k * self.robots..(k + 1) * self.robots]
    }

    /// Position of robot `i` at frame `k`.
    pub fn position(&self, k: usize, i: usize) -> [f64; 2] {
        self.positions[k * self.robots + i]
    }

    /// Whether robot `i` is a member at frame `k`.
    pub fn member(&self, k: usize, i: usize) -> bool {
        self.members[k * self.robots + i]
    }

    /// The first frame at which robot `i` is a member.
    pub fn first_member_frame(&self, i: usize) -> Option<usize> {
        (0..self.frames()).find(|&k| self.member(k, i))
    }
}

/// A run's output directory, loaded.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The directory.
    pub dir: PathBuf,
    /// `scenario.json`.
    pub scenario: ScenarioRecord,
    /// `summary.json`.
    pub summary: Summary,
    /// `trajectory.csv`.
    pub trajectory: Trajectory,
}

impl RunOutput {
    /// Reads `scenario.json`, `summary.json` and `trajectory.csv` from `dir` and checks
    /// that they describe the same robots.
    pub fn read(dir: &Path) -> Result<Self> {
        let scenario = ScenarioRecord::read(&dir.join("scenario.json"))?;
        let summary = Summary::read(&dir.join("summary.json"))?;
        let trajectory_path = dir.join("trajectory.csv");
        let trajectory = Trajectory::read(&trajectory_path)?;
        if trajectory.robots != scenario.robots.len() {
            return Err(Error::bad_output(
                &trajectory_path,
                format!(
                    "{} robots per instant, but scenario.json lists {}",
                    trajectory.robots,
                    scenario.robots.len()
                ),
            ));
        }
        Ok(RunOutput {
            dir: dir.to_path_buf(),
            scenario,
            summary,
            trajectory,
        })
    }

    /// The neighbour range, m: `r_alpha` (or Olfati-Saber's `r`, for such a run).
    pub fn r_alpha(&self) -> f64 {
        self.scenario.sensing_ranges().robots
    }

    /// The desired spacing, m: `r0` (or Olfati-Saber's `d`).
    pub fn r0(&self) -> f64 {
        self.scenario.desired_distance()
    }

    /// The obstacle range, m: `r_beta` (or Olfati-Saber's `r'`).
    pub fn r_beta(&self) -> f64 {
        self.scenario.sensing_ranges().obstacles
    }

    /// The names of [`RunOutput::r_alpha`], [`RunOutput::r_beta`] and
    /// [`RunOutput::r0`] in the run's controller, for figure labels.
    pub fn range_names(&self) -> (&'static str, &'static str, &'static str) {
        match self.scenario.controller {
            crate::control::ControllerKind::DangHorn => ("r_alpha", "r_beta", "r0"),
            crate::control::ControllerKind::OlfatiSaber => ("r", "r'", "d"),
        }
    }
}

/// The two runs of a `compare` output directory, `DIR/rapier` and `DIR/ideal`.
pub const COMPARE_RUNS: [&str; 2] = ["rapier", "ideal"];

/// Whether `dir` is a `compare` output: it has both `rapier/` and `ideal/` subdirectories.
pub fn is_compare_dir(dir: &Path) -> bool {
    COMPARE_RUNS.iter().all(|name| dir.join(name).is_dir())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("swarmfind-read-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("trajectory.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    const HEAD: &str = "t,robot,x,y,vx,vy,member\n";

    #[test]
    fn frames_and_flags() {
        let p = write(
            "ok",
            &format!("{HEAD}0,0,1,2,0,0,0\n0,1,3,4,0,0,0\n1,0,1.5,2,0,0,1\n1,1,3,4.5,0,0,0\n"),
        );
        let t = Trajectory::read(&p).unwrap();
        assert_eq!(t.robots, 2);
        assert_eq!(t.times, vec![0.0, 1.0]);
        assert_eq!(t.position(1, 1), [3.0, 4.5]);
        assert!(t.member(1, 0) && !t.member(1, 1));
        assert_eq!(t.first_member_frame(0), Some(1));
        assert_eq!(t.first_member_frame(1), None);
        assert_eq!(t.frame(0), &[[1.0, 2.0], [3.0, 4.0]]);
    }

    #[test]
    fn malformed_files_name_the_line() {
        let cases = [
            ("header", "t,robot,x\n0,0,1\n".to_string(), "header"),
            ("nan", format!("{HEAD}0,0,x,2,0,0,0\n"), "line 2"),
            (
                "short",
                format!("{HEAD}0,0,1,2,0,0,0\n0,1,1,2,0,0,0\n1,0,1,2,0,0,0\n"),
                "cut short",
            ),
            ("order", format!("{HEAD}0,0,1,2,0,0,0\n0,2,1,2,0,0,0\n"), "line 3"),
            ("time", format!("{HEAD}0,0,1,2,0,0,0\n0,0,1,2,0,0,0\n"), "ascend"),
            ("empty", HEAD.to_string(), "no rows"),
        ];
        for (name, text, want) in cases {
            let p = write(name, &text);
            let e = Trajectory::read(&p).unwrap_err().to_string();
            assert!(e.contains(want), "{name}: {e}");
            assert!(e.contains("trajectory.csv"), "{name}: names the file: {e}");
        }
        let missing = std::env::temp_dir().join("swarmfind-read-none/trajectory.csv");
        assert!(matches!(Trajectory::read(&missing), Err(Error::Read { .. })));
    }
}
