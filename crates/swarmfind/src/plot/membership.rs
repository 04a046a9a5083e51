//! `membership`: how many robots are members over time, and a free/member timeline per robot.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::distances::run_notes;
use super::style::{
    DrawResult, Figure, GRID, Swatch, build_chart, colour, count, draw_legend, layout, mesh, polyline, robot_name,
    tag_alpha, tick,
};
use crate::geometry::spread;
use crate::record::RunOutput;

/// At most this many robot rows.
pub const MAX_ROWS: usize = 50;
/// At most this many instants on the timeline.
pub const MAX_COLUMNS: usize = 1000;

const FREE: RGBColor = RGBColor(225, 225, 225);

/// The membership figure of one run.
pub struct Membership<'a> {
    run: &'a RunOutput,
    /// The robots with a timeline row, top to bottom.
    pub robots: Vec<usize>,
    columns: Vec<usize>,
}

impl<'a> Membership<'a> {
    /// Chooses the rows (at most `MAX_ROWS` robots spread over the index range).
    pub fn new(run: &'a RunOutput) -> Self {
        let tr = &run.trajectory;
        Membership {
            run,
            robots: spread(tr.robots, MAX_ROWS),
            columns: spread(tr.frames(), MAX_COLUMNS),
        }
    }

    /// The runs of equal state of robot `i`: `(t_start, t_end, member)`, over the columns.
    pub fn spans(&self, i: usize) -> Vec<(f64, f64, bool)> {
        let tr = &self.run.trajectory;
        let mut out: Vec<(f64, f64, bool)> = Vec::new();
        for (c, &k) in self.columns.iter().enumerate() {
            let end = self.columns.get(c + 1).map(|&k1| tr.times[k1]).unwrap_or(tr.times[k]);
            let m = tr.member(k, i);
            match out.last_mut() {
                Some(last) if last.2 == m => last.1 = end,
                _ => out.push((tr.times[k], end, m)),
            }
        }
        out
    }
}

impl Figure for Membership<'_> {
    fn name(&self) -> &str {
        "membership"
    }

    fn size(&self) -> (u32, u32) {
        (1000, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let tr = &self.run.trajectory;
        let n = tr.robots;
        let (t0, t1) = (tr.times[0], tr.times[tr.frames() - 1]);
        let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
        let (area, legend) = layout(root, "Membership: free and member robots over time", 240)?;
        let (_, h) = area.dim_in_pixel();
        let (top, bottom) = area.split_vertically(h * 30 / 100);

        let mut chart = build_chart(&top, (30, 72), t0..t1, 0.0..(n as f64) * 1.05)?;
        mesh(&mut chart, (16, 18), GRID)
            .y_desc("members")
            .y_labels((n + 1).min(6))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        let members = (0..tr.frames()).map(|k| tr.frame_members(k).iter().filter(|&&m| m).count());
        let counts: Vec<(f64, f64)> = tr.times.iter().copied().zip(members.map(|m| m as f64)).collect();
        let shown = spread(counts.len(), 4000);
        // a step: the count holds from one record to the next
        let steps = shown
            .windows(2)
            .flat_map(|w| [counts[w[0]], (counts[w[1]].0, counts[w[0]].1)]);
        let last = counts[counts.len() - 1];
        polyline(
            &mut chart,
            steps.chain(std::iter::once(last)),
            RGBColor(31, 119, 180).stroke_width(2),
            raster,
        )?;
        chart.draw_series(DashedLineSeries::new(
            vec![(t0, n as f64), (t1, n as f64)],
            8,
            6,
            BLACK.stroke_width(1),
        ))?;

        let rows = self.robots.len() as i32;
        let robots = self.robots.clone();
        let mut chart = build_chart(&bottom, (52, 72), t0..t1, (0..rows - 1).into_segmented())?; // `a..b` holds b here
        mesh(&mut chart, (if rows > 25 { 12 } else { 16 }, 18), GRID)
            .disable_y_mesh()
            .x_desc("time t (s)")
            .x_label_formatter(&tick)
            .y_labels(rows.min(25) as usize)
            .y_label_formatter(&|v: &SegmentValue<i32>| match v {
                SegmentValue::CenterOf(r) if (0..rows).contains(r) => robot_name(robots[(rows - 1 - r) as usize]),
                _ => String::new(),
            })
            .draw()?;
        for (r, &i) in self.robots.iter().enumerate() {
            let y = rows - 1 - r as i32;
            chart.draw_series(self.spans(i).into_iter().map(|(a, b, m)| {
                let style = if m {
                    colour(i).mix(tag_alpha("member-span")).filled()
                } else {
                    FREE.filled()
                };
                Rectangle::new([(a, SegmentValue::Exact(y)), (b, SegmentValue::Exact(y + 1))], style)
            }))?;
            if let Some(k) = tr.first_member_frame(i) {
                let t = tr.times[k];
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(t, SegmentValue::Exact(y)), (t, SegmentValue::Exact(y + 1))],
                    BLACK.stroke_width(2),
                )))?;
            }
        }
        for y in 1..rows {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(t0, SegmentValue::Exact(y)), (t1, SegmentValue::Exact(y))],
                WHITE.stroke_width(if rows > 25 { 1 } else { 3 }),
            )))?;
        }

        let entries = vec![
            (
                format!("members (of {})", count(n)),
                Swatch::Line(RGBColor(31, 119, 180), 3),
            ),
            ("member (robot colour)".to_string(), Swatch::Square(colour(0))),
            ("free".to_string(), Swatch::Square(FREE)),
            ("became a member".to_string(), Swatch::Line(BLACK, 2)),
        ];
        let mut extra = Vec::new();
        if self.robots.len() < n {
            extra.push(format!("{} of {} robots have a row", self.robots.len(), count(n)));
        }
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        draw_legend(&legend, &entries, &run_notes(self.run, &extra))?;
        Ok(())
    }
}
