//! `distances`: the distance between pairs of robots over time, with lines at `r0` and
//! `r_alpha` (the paper's Figs. 6 and 8).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{
    DrawResult, Figure, GRID, Swatch, build_chart, colour, count, draw_legend, font, layout, mesh, polyline,
    robot_name, tag_alpha, tick,
};
use crate::geometry::{pairs_within, spread};
use crate::record::RunOutput;

/// At most this many pair curves are drawn (all pairs up to 10 robots).
pub const MAX_PAIRS: usize = 45;
/// At most this many points per curve.
pub const MAX_POINTS: usize = 2000;
/// Legend entries named one by one; the rest are counted.
const LEGEND_PAIRS: usize = 16;

/// The distances figure of one run.
pub struct Distances<'a> {
    run: &'a RunOutput,
    /// The pairs drawn.
    pub pairs: Vec<(usize, usize)>,
    /// How they were chosen, when not all pairs are drawn.
    pub thinned: Option<String>,
    frames: Vec<usize>,
}

impl<'a> Distances<'a> {
    /// Chooses what to draw: every pair up to `MAX_PAIRS`; beyond, pairs that are
    /// neighbours at the last record (spread over the swarm), then pairs of robots
    /// spread over the index range.
    pub fn new(run: &'a RunOutput) -> Self {
        let tr = &run.trajectory;
        let n = tr.robots;
        let all = n * n.saturating_sub(1) / 2;
        let (pairs, thinned) = if all <= MAX_PAIRS {
            let pairs = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).collect();
            (pairs, None)
        } else {
            let last = tr.frame(tr.frames() - 1);
            let (links, _) = pairs_within(last, run.r_alpha(), 1_000_000);
            let mut pairs: Vec<(usize, usize)> = spread(links.len(), MAX_PAIRS)
                .into_iter()
                .map(|k| (links[k].0 as usize, links[k].1 as usize))
                .collect();
            let from_links = pairs.len();
            let sample = spread(n, MAX_PAIRS + 1);
            for w in sample.windows(2) {
                if pairs.len() >= MAX_PAIRS {
                    break;
                }
                if !pairs.contains(&(w[0], w[1])) {
                    pairs.push((w[0], w[1]));
                }
            }
            let note = format!(
                "{} of {} pairs drawn ({from_links} of them neighbours at the end)",
                pairs.len(),
                count(all)
            );
            (pairs, Some(note))
        };
        Distances {
            run,
            pairs,
            thinned,
            frames: spread(tr.frames(), MAX_POINTS),
        }
    }

    fn distance(&self, k: usize, (i, j): (usize, usize)) -> f64 {
        let (a, b) = (self.run.trajectory.position(k, i), self.run.trajectory.position(k, j));
        (a[0] - b[0]).hypot(a[1] - b[1])
    }
}

/// Breaks a note into lines of at most `width` characters.
pub(crate) fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for word in text.split_whitespace() {
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(word);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// The notes under a legend: the scenario, the backend and span, and any thinning.
pub(crate) fn run_notes(run: &RunOutput, extra: &[&str]) -> Vec<String> {
    let tr = &run.trajectory;
    let mut notes = wrap(&run.scenario.name, 26);
    notes.push(format!("backend: {}", run.summary.backend));
    notes.push(format!(
        "t = {} to {} s, {} robots",
        tr.times[0],
        tr.times[tr.frames() - 1],
        count(tr.robots)
    ));
    for e in extra {
        notes.extend(wrap(e, 26));
    }
    notes
}

impl Figure for Distances<'_> {
    fn name(&self) -> &str {
        "distances"
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let tr = &self.run.trajectory;
        let (r0, ra) = (self.run.r0(), self.run.r_alpha());
        let (ra_name, _, r0_name) = self.run.range_names();
        let (t0, t1) = (tr.times[0], tr.times[tr.frames() - 1]);
        let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
        let mut y_max = ra;
        for &k in &self.frames {
            for &p in &self.pairs {
                y_max = y_max.max(self.distance(k, p));
            }
        }
        let (chart_area, legend) = layout(root, "Distance between robots at time t", 240)?;
        let mut chart = build_chart(&chart_area, (52, 72), t0..t1, 0.0..y_max * 1.05)?;
        mesh(&mut chart, (16, 18), GRID)
            .x_desc("time t (s)")
            .y_desc("distance d_ij (m)")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        for (k, &p) in self.pairs.iter().enumerate() {
            let style = colour(k).mix(tag_alpha("pair-distance")).stroke_width(2);
            polyline(
                &mut chart,
                self.frames.iter().map(|&f| (tr.times[f], self.distance(f, p))),
                style,
                raster,
            )?;
        }
        use plotters::style::text_anchor::{HPos, Pos, VPos};
        let lines = [
            (r0, r0_name, BLACK, VPos::Top, -1.0),
            (ra, ra_name, RGBColor(120, 120, 120), VPos::Bottom, 1.0),
        ];
        for (r, label, c, v, side) in lines {
            chart.draw_series(DashedLineSeries::new(vec![(t0, r), (t1, r)], 10, 6, c.stroke_width(2)))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{label} = {r} m"),
                (t1 - (t1 - t0) * 0.01, r + side * y_max * 0.008),
                font(16).color(&c).pos(Pos::new(HPos::Right, v)),
            )))?;
        }
        let mut entries: Vec<(String, Swatch)> = self
            .pairs
            .iter()
            .take(LEGEND_PAIRS)
            .enumerate()
            .map(|(k, &(i, j))| {
                (
                    format!("{}-{}", robot_name(i), robot_name(j)),
                    Swatch::Line(colour(k), 3),
                )
            })
            .collect();
        if self.pairs.len() > LEGEND_PAIRS {
            entries.push((
                format!("... {} more pairs", self.pairs.len() - LEGEND_PAIRS),
                Swatch::Line(RGBColor(200, 200, 200), 3),
            ));
        }
        entries.push((format!("{r0_name} = {r0} m"), Swatch::Dashed(BLACK)));
        entries.push((format!("{ra_name} = {ra} m"), Swatch::Dashed(RGBColor(120, 120, 120))));
        let extra: Vec<&str> = self.thinned.iter().map(String::as_str).collect();
        draw_legend(&legend, &entries, &run_notes(self.run, &extra))?;
        Ok(())
    }
}
