//! `trajectories`: every robot's path in its own colour, the target's path, the
//! obstacles with their `r_beta` rings, the final formation's links, and where each
//! robot became a member (the paper's Figs. 7, 9 and 10).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::distances::run_notes;
use super::style::{
    DrawResult, Figure, Swatch, build_chart, colour, count, draw_legend, font, layout, mesh, polyline, robot_legend,
    robot_name, tag_alpha, tick,
};
use crate::geometry::{bounds, outline, pairs_within, range_ring, spread};
use crate::record::RunOutput;

/// At most this many robot paths are drawn.
pub const MAX_PATHS: usize = 50;
/// At most this many points per path.
pub const MAX_POINTS: usize = 2000;
/// At most this many links of the final formation are drawn.
pub const MAX_LINKS: usize = 20_000;

const OBSTACLE: RGBColor = RGBColor(90, 90, 90);
const RING: RGBColor = RGBColor(150, 150, 150);
const TARGET: RGBColor = RGBColor(200, 0, 0);
const LINK: RGBColor = RGBColor(60, 60, 60);

/// The trajectories figure of one run.
pub struct Trajectories<'a> {
    run: &'a RunOutput,
    /// The robots whose paths are drawn.
    pub robots: Vec<usize>,
    frames: Vec<usize>,
    links: Vec<(u32, u32)>,
    links_cut: bool,
    target: Vec<(f64, f64)>,
}

impl<'a> Trajectories<'a> {
    /// Chooses what to draw: at most `MAX_PATHS` robots spread over the index range,
    /// at most `MAX_POINTS` instants, at most `MAX_LINKS` final links.
    pub fn new(run: &'a RunOutput) -> Self {
        let tr = &run.trajectory;
        let last = tr.frame(tr.frames() - 1);
        let (links, links_cut) = pairs_within(last, run.r_alpha(), MAX_LINKS);
        let (t0, t1) = (tr.times[0], tr.times[tr.frames() - 1]);
        let target = (0..=400)
            .map(|k| {
                let p = run.scenario.target.state(t0 + (t1 - t0) * k as f64 / 400.0).position;
                (p.x, p.y)
            })
            .collect();
        Trajectories {
            run,
            robots: spread(tr.robots, MAX_PATHS),
            frames: spread(tr.frames(), MAX_POINTS),
            links,
            links_cut,
            target,
        }
    }

    /// Plot range with equal scales on both axes for a plotting area of `w` x `h` pixels.
    fn ranges(&self, w: u32, h: u32) -> ((f64, f64), (f64, f64)) {
        let tr = &self.run.trajectory;
        let rb = self.run.r_beta();
        let rings: Vec<[f64; 2]> = self
            .run
            .scenario
            .obstacles
            .iter()
            .flat_map(|o| range_ring(o, rb))
            .collect();
        let target: Vec<[f64; 2]> = self.target.iter().map(|&(x, y)| [x, y]).collect();
        let (lo, hi) = bounds(tr.positions.iter().chain(&target).chain(&rings)).unwrap_or(([0.0, 0.0], [1.0, 1.0]));
        let (mut sx, mut sy) = ((hi[0] - lo[0]).max(1.0), (hi[1] - lo[1]).max(1.0));
        let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
        let (w, h) = (w.max(1) as f64, h.max(1) as f64);
        if sx / sy > w / h {
            sy = sx * h / w;
        } else {
            sx = sy * w / h;
        }
        let pad = 1.04;
        (
            (cx - sx * pad / 2.0, cx + sx * pad / 2.0),
            (cy - sy * pad / 2.0, cy + sy * pad / 2.0),
        )
    }
}

fn closed(ring: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = ring.iter().map(|p| (p[0], p[1])).collect();
    if let Some(&first) = v.first() {
        v.push(first);
    }
    v
}

impl Figure for Trajectories<'_> {
    fn name(&self) -> &str {
        "trajectories"
    }

    fn size(&self) -> (u32, u32) {
        (1000, 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let tr = &self.run.trajectory;
        let n = tr.robots;
        let last = tr.frames() - 1;
        // the chart's margin (see `build_chart`) and axis areas
        let (margin, xl, yl) = (16u32, 52u32, 72u32);
        let (chart_area, legend) = layout(root, "Robot trajectories, target and obstacles", 240)?;
        let (cw, ch) = chart_area.dim_in_pixel();
        let ((x0, x1), (y0, y1)) = self.ranges(cw.saturating_sub(2 * margin + yl), ch.saturating_sub(2 * margin + xl));
        let mut chart = build_chart(&chart_area, (xl, yl), x0..x1, y0..y1)?;
        mesh(&mut chart, (16, 18), RGBColor(238, 238, 238))
            .x_desc("x (m)")
            .y_desc("y (m)")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;

        // obstacles and their ranges
        let rb = self.run.r_beta();
        for o in &self.run.scenario.obstacles {
            chart.draw_series(DashedLineSeries::new(
                closed(&range_ring(o, rb)),
                8,
                6,
                RING.stroke_width(1),
            ))?;
            let shape = closed(&outline(o));
            chart.draw_series(std::iter::once(Polygon::new(shape.clone(), OBSTACLE.filled())))?;
            chart.draw_series(std::iter::once(PathElement::new(shape, BLACK.stroke_width(1))))?;
        }

        // the target's path, start and end
        chart.draw_series(DashedLineSeries::new(
            self.target.clone(),
            10,
            6,
            TARGET.stroke_width(2),
        ))?;
        if let (Some(&start), Some(&end)) = (self.target.first(), self.target.last()) {
            chart.draw_series([start, end].map(|p| Circle::new(p, 7, TARGET.stroke_width(2))))?;
            chart.draw_series(std::iter::once(Cross::new(end, 6, TARGET.stroke_width(2))))?;
        }

        // the final formation's links
        let fin = tr.frame(last);
        chart.draw_series(self.links.iter().map(|&(i, j)| {
            let (a, b) = (fin[i as usize], fin[j as usize]);
            PathElement::new(vec![(a[0], a[1]), (b[0], b[1])], LINK.mix(0.7).stroke_width(1))
        }))?;

        // robots not drawn as paths: their final positions only
        let shown: std::collections::HashSet<usize> = self.robots.iter().copied().collect();
        let dot = if n > 1000 { 2 } else { 3 };
        chart.draw_series((0..n).filter(|i| !shown.contains(i)).map(|i| {
            let p = fin[i];
            Circle::new((p[0], p[1]), dot, RGBColor(170, 170, 170).filled())
        }))?;

        // paths, start, end and join markers of the chosen robots
        for &i in &self.robots {
            let c = colour(i);
            polyline(
                &mut chart,
                self.frames.iter().map(|&k| {
                    let p = tr.position(k, i);
                    (p[0], p[1])
                }),
                c.mix(tag_alpha("robot-path")).stroke_width(2),
                raster,
            )?;
            let s = tr.position(0, i);
            chart.draw_series(std::iter::once(Circle::new((s[0], s[1]), 4, c.stroke_width(2))))?;
            if self.robots.len() <= 20 {
                chart.draw_series(std::iter::once(Text::new(
                    robot_name(i),
                    (s[0], s[1]),
                    font(16).color(&c).pos(plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Left,
                        plotters::style::text_anchor::VPos::Bottom,
                    )),
                )))?;
            }
            if let Some(k) = tr.first_member_frame(i) {
                let p = tr.position(k, i);
                let tri = vec![(0, -9), (-8, 6), (8, 6)];
                let mut outline = tri.clone();
                outline.push(tri[0]);
                chart.draw_series(std::iter::once(
                    EmptyElement::at((p[0], p[1]))
                        + Polygon::new(tri, c.filled())
                        + PathElement::new(outline, BLACK.stroke_width(1)),
                ))?;
            }
        }
        chart.draw_series(self.robots.iter().map(|&i| {
            let p = fin[i];
            Circle::new((p[0], p[1]), 5, colour(i).mix(tag_alpha("final-position")).filled())
        }))?;
        chart.draw_series(self.robots.iter().map(|&i| {
            let p = fin[i];
            Circle::new((p[0], p[1]), 5, BLACK.stroke_width(1))
        }))?;

        // legend
        let mut entries = robot_legend(&self.robots, "paths");
        entries.extend([
            ("start (t = 0)".to_string(), Swatch::Ring(BLACK)),
            (
                format!("end (t = {} s)", tr.times[last]),
                Swatch::Dot(RGBColor(200, 200, 200)),
            ),
            ("became a member".to_string(), Swatch::Triangle(RGBColor(200, 200, 200))),
            (
                format!("final links (d <= {})", self.run.range_names().0),
                Swatch::Line(LINK, 1),
            ),
            ("target path".to_string(), Swatch::Dashed(TARGET)),
            ("obstacle".to_string(), Swatch::Square(OBSTACLE)),
            (
                format!("{} = {rb} m range", self.run.range_names().1),
                Swatch::Dashed(RING),
            ),
        ]);
        let mut extra = Vec::new();
        if self.robots.len() < n {
            extra.push(format!(
                "{} of {} robot paths drawn; other robots as grey dots at the end",
                self.robots.len(),
                count(n)
            ));
        }
        if self.links_cut {
            extra.push(format!("only the first {} final links drawn", count(MAX_LINKS)));
        }
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        draw_legend(&legend, &entries, &run_notes(self.run, &extra))?;
        if n <= INSET_ROBOTS {
            self.draw_inset(&legend)?;
        }
        Ok(())
    }
}

/// Largest swarm whose final formation gets a close-up.
const INSET_ROBOTS: usize = 200;

impl Trajectories<'_> {
    /// A close-up of the final formation and its links, at the bottom of the legend panel.
    fn draw_inset<DB: DrawingBackend>(&self, legend: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let tr = &self.run.trajectory;
        let fin = tr.frame(tr.frames() - 1);
        let (w, h) = legend.dim_in_pixel();
        let side = w.saturating_sub(16).min(h / 3);
        let area = legend.clone().shrink((8, h.saturating_sub(side + 8)), (side, side));
        area.fill(&WHITE)?;
        let (lo, hi) = bounds(fin).unwrap_or(([0.0, 0.0], [1.0, 1.0]));
        let half = ((hi[0] - lo[0]).max(hi[1] - lo[1]) / 2.0).max(self.run.r0()) * 1.25;
        let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
        let mut chart = ChartBuilder::on(&area)
            .margin(6)
            .caption(
                format!("final formation, t = {} s", tr.times[tr.frames() - 1]),
                font(14),
            )
            .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)?;
        chart.configure_mesh().disable_mesh().disable_axes().draw()?;
        chart.plotting_area().fill(&RGBColor(250, 250, 250))?;
        chart.draw_series(self.links.iter().map(|&(i, j)| {
            let (a, b) = (fin[i as usize], fin[j as usize]);
            PathElement::new(vec![(a[0], a[1]), (b[0], b[1])], LINK.stroke_width(1))
        }))?;
        chart.draw_series((0..tr.robots).map(|i| {
            let p = fin[i];
            EmptyElement::at((p[0], p[1])) + Circle::new((0, 0), 4, colour(i).filled()) + Circle::new((0, 0), 4, BLACK)
        }))?;
        if tr.robots <= 20 {
            chart.draw_series((0..tr.robots).map(|i| {
                let p = fin[i];
                EmptyElement::at((p[0], p[1])) + Text::new(robot_name(i), (6, -16), font(12))
            }))?;
        }
        // scale: r0
        let r0 = self.run.r0();
        let (x0, y0) = (cx - half * 0.9, cy - half * 0.9);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x0, y0), (x0 + r0, y0)],
            BLACK.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(
            EmptyElement::at((x0, y0))
                + Text::new(format!("{} = {r0} m", self.run.range_names().2), (0, -18), font(12)),
        ))?;
        Ok(())
    }
}
