//! `compare`: how far apart the two backends put each robot over time (`swarmfind compare` output).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::distances::wrap;
use super::style::{
    DrawResult, Figure, GRID, Swatch, build_chart, colour, count, draw_legend, layout, mesh, polyline, robot_legend,
    tag_alpha, tick,
};
use crate::error::{Error, Result};
use crate::geometry::spread;
use crate::record::RunOutput;

/// At most this many robot curves.
pub const MAX_ROBOTS: usize = 50;
/// At most this many points per curve.
pub const MAX_POINTS: usize = 2000;
const MAX_BAND: RGBColor = RGBColor(190, 190, 190);

/// Per-robot position deviation between two runs of the same scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Deviation {
    /// Names of the two runs, e.g. `rapier` and `ideal`.
    pub names: [String; 2],
    /// The instants both runs recorded, s.
    pub times: Vec<f64>,
    /// Number of robots.
    pub robots: usize,
    /// `|p_a - p_b|`, m, frame-major as [`crate::record::Trajectory::positions`].
    pub deviation: Vec<f64>,
    /// The scenario's name.
    pub scenario: String,
    /// Frames recorded by each run (they differ if one run stopped early).
    pub frames: [usize; 2],
}

impl Deviation {
    /// Compares the common instants of two runs: same robot count, same `t` rows.
    pub fn between(names: [&str; 2], a: &RunOutput, b: &RunOutput) -> Result<Self> {
        let (ta, tb) = (&a.trajectory, &b.trajectory);
        let path_b = RunOutput::trajectory_path(&b.dir, &b.scenario);
        if ta.robots != tb.robots {
            return Err(Error::bad_output(
                &path_b,
                format!(
                    "{} robots, but {} has {}: not two runs of one scenario",
                    tb.robots,
                    a.dir.display(),
                    ta.robots
                ),
            ));
        }
        let frames = ta.frames().min(tb.frames());
        for k in 0..frames {
            let (x, y) = (ta.times[k], tb.times[k]);
            if (x - y).abs() > 1e-9 * x.abs().max(1.0) {
                return Err(Error::bad_output(
                    &path_b,
                    format!(
                        "record {k} is at t = {y} s, but at t = {x} s in {}: the runs record different instants",
                        a.dir.display()
                    ),
                ));
            }
        }
        let n = ta.robots;
        let deviation = (0..frames * n)
            .map(|k| {
                let (p, q) = (ta.positions[k], tb.positions[k]);
                (p[0] - q[0]).hypot(p[1] - q[1])
            })
            .collect();
        Ok(Deviation {
            names: names.map(str::to_string),
            times: ta.times[..frames].to_vec(),
            robots: n,
            deviation,
            scenario: a.scenario.name.clone(),
            frames: [ta.frames(), tb.frames()],
        })
    }

    /// Deviation of robot `i` at common frame `k`, m.
    pub fn at(&self, k: usize, i: usize) -> f64 {
        self.deviation[k * self.robots + i]
    }

    /// Largest deviation over all robots at frame `k`, m.
    pub fn max_at(&self, k: usize) -> f64 {
        self.deviation[k * self.robots..(k + 1) * self.robots]
            .iter()
            .fold(0.0, |m, &d| f64::max(m, d))
    }
}

/// The compare figure.
pub struct Compare<'a> {
    dev: &'a Deviation,
    /// The robots with a curve.
    pub robots: Vec<usize>,
    frames: Vec<usize>,
}

impl<'a> Compare<'a> {
    /// At most `MAX_ROBOTS` (50) curves, spread over the index range, plus the maximum over all.
    pub fn new(dev: &'a Deviation) -> Self {
        Compare {
            dev,
            robots: spread(dev.robots, MAX_ROBOTS),
            frames: spread(dev.times.len(), MAX_POINTS),
        }
    }
}

impl Figure for Compare<'_> {
    fn name(&self) -> &str {
        "compare"
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let d = self.dev;
        let [a, b] = &d.names;
        let title = format!("Position deviation between backends: |p({a}) - p({b})|");
        let (area, legend) = layout(root, &title, 240)?;
        let (t0, t1) = (d.times[0], *d.times.last().unwrap_or(&d.times[0]));
        let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
        let y_max = (0..d.times.len()).map(|k| d.max_at(k)).fold(0.0, f64::max);
        let y_top = if y_max > 0.0 { y_max * 1.08 } else { 1e-9 };
        let scientific = y_top < 1e-2;
        let mut chart = build_chart(&area, (52, if scientific { 96 } else { 72 }), t0..t1, 0.0..y_top)?;
        mesh(&mut chart, (16, 18), GRID)
            .x_desc("time t (s)")
            .y_desc("position deviation (m)")
            .x_label_formatter(&tick)
            .y_label_formatter(&|v: &f64| {
                if scientific && *v != 0.0 {
                    format!("{v:.1e}")
                } else {
                    tick(v)
                }
            })
            .draw()?;
        polyline(
            &mut chart,
            self.frames.iter().map(|&k| (d.times[k], d.max_at(k))),
            MAX_BAND.stroke_width(6),
            raster,
        )?;
        for &i in &self.robots {
            polyline(
                &mut chart,
                self.frames.iter().map(|&k| (d.times[k], d.at(k, i))),
                colour(i).mix(tag_alpha("robot-deviation")).stroke_width(2),
                raster,
            )?;
        }
        let mut entries = robot_legend(&self.robots, "robots");
        entries.push((
            format!("max over {} robots", count(d.robots)),
            Swatch::Line(MAX_BAND, 6),
        ));
        let mut notes = wrap(&d.scenario, 26);
        notes.push(if y_max >= 0.01 || y_max == 0.0 {
            format!("largest: {y_max:.3} m")
        } else {
            format!("largest: {y_max:.3e} m")
        });
        if self.robots.len() < d.robots {
            notes.extend(wrap(
                &format!("{} of {} robots drawn", self.robots.len(), count(d.robots)),
                26,
            ));
        }
        if d.frames[0] != d.frames[1] {
            notes.extend(wrap(
                &format!(
                    "{a} recorded {} instants, {b} {}: the common ones are compared",
                    d.frames[0], d.frames[1]
                ),
                26,
            ));
        }
        draw_legend(&legend, &entries, &notes)?;
        Ok(())
    }
}
