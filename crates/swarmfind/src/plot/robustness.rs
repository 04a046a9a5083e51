//! The robustness report's figure of one imperfection (`swarmfind robustness`,
//! docs/robustness/): for each series (a set of scenarios under one controller), the
//! fraction of runs holding each of the paper's claims and the closest approach
//! against the imperfection's level, one panel each.
//!
//! The levels sit at evenly spaced positions labelled with their text (they run from
//! generous to tight and need not be numbers: `none` for no force limit). The series'
//! markers are set slightly apart along x, so that equal fractions stay visible.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::distances::wrap;
use super::style::{DrawResult, Figure, GRID, Swatch, build_chart, colour, draw_legend, font, mesh, polyline, tick};
use super::sweep::{Ticked, shorten, y_tick};

/// The distance at which two robots of radius 1 m touch, m.
const TOUCH: f64 = 2.0;
const GREY: RGBColor = RGBColor(110, 110, 110);

/// One series of a [`RobustnessFigure`]: a set of scenarios under one controller.
#[derive(Debug, Clone)]
pub struct RobustnessSeries {
    /// The legend's text.
    pub label: String,
    /// Per claim, per level: the fraction of the runs holding it (`NAN`: no runs).
    pub holds: [Vec<f64>; 4],
    /// Per level: the smallest centre-to-centre distance over the runs, m (not finite: none).
    pub closest: Vec<f64>,
}

/// The figure of one imperfection.
#[derive(Debug, Clone)]
pub struct RobustnessFigure {
    name: String,
    title: String,
    key: String,
    labels: Vec<String>,
    claims: [&'static str; 4],
    series: Vec<RobustnessSeries>,
    about: String,
}

impl RobustnessFigure {
    /// A figure `name` (the file stem) titled `title`, over the levels `labels` of `key`,
    /// with a panel per claim (`claims`, the names of the series' `holds`) and one of the
    /// closest approach; `about` (what the runs are) goes below the legend.
    pub fn new(
        name: &str,
        title: String,
        key: String,
        labels: Vec<String>,
        claims: [&'static str; 4],
        series: Vec<RobustnessSeries>,
        about: String,
    ) -> Self {
        RobustnessFigure {
            name: name.to_string(),
            title,
            key,
            labels,
            claims,
            series,
            about,
        }
    }

    /// The x position of series `k` at level `i`.
    fn x(&self, k: usize, i: usize) -> f64 {
        let n = self.series.len().max(1) as f64;
        i as f64 + 0.05 * (k as f64 - (n - 1.0) / 2.0)
    }

    /// One panel: `values(k)` of every series `k`, over `y`, captioned `caption`.
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        y: (f64, f64),
        values: impl Fn(&RobustnessSeries) -> &[f64],
        touch: bool,
        raster: bool,
    ) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let n = self.labels.len().max(1);
        let x = Ticked {
            range: (-0.5..n as f64 - 0.5).into(),
            ticks: (0..n).map(|i| i as f64).collect(),
        };
        let area = area.titled(caption, font(16))?;
        let mut chart = build_chart(&area, (46, 58), x, y.0..y.1)?;
        let labels = &self.labels;
        let x_label = |v: &f64| -> String {
            let i = v.round();
            if (v - i).abs() > 1e-6 || i < 0.0 || i as usize >= labels.len() {
                return String::new();
            }
            shorten(&labels[i as usize], 10)
        };
        mesh(&mut chart, (13, 14), GRID)
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_tick)
            .y_labels(6)
            .x_desc(shorten(&self.key, 60))
            .draw()?;
        if touch {
            chart.draw_series(DashedLineSeries::new(
                [(-0.5, TOUCH), (n as f64 - 0.5, TOUCH)],
                6,
                4,
                GREY.stroke_width(1),
            ))?;
        }
        for (k, s) in self.series.iter().enumerate() {
            let c = colour(k);
            let points: Vec<(f64, f64)> = values(s)
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(i, &v)| (self.x(k, i), v))
                .collect();
            polyline(&mut chart, points.iter().copied(), c.stroke_width(2), raster)?;
            for &p in &points {
                chart.draw_series(std::iter::once(Circle::new(p, 4, c.filled())))?;
                chart.draw_series(std::iter::once(Circle::new(p, 4, BLACK.stroke_width(1))))?;
            }
        }
        Ok(())
    }
}

impl Figure for RobustnessFigure {
    fn name(&self) -> &str {
        &self.name
    }

    fn size(&self) -> (u32, u32) {
        (1200, 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let body = root.titled(&self.title, font(22))?;
        let cells = body.split_evenly((2, 3));
        let fractions = (-0.04, 1.04);
        for (c, cell) in cells.iter().take(4).enumerate() {
            self.panel(
                cell,
                &format!("{}: fraction of runs holding it", self.claims[c]),
                fractions,
                |s| &s.holds[c],
                false,
                raster,
            )?;
        }
        let top = self
            .series
            .iter()
            .flat_map(|s| s.closest.iter().copied())
            .filter(|v| v.is_finite())
            .fold(TOUCH, f64::max);
        self.panel(
            &cells[4],
            "closest approach over the runs (m)",
            (0.0, top * 1.08),
            |s| &s.closest,
            true,
            raster,
        )?;
        let mut entries: Vec<(String, Swatch)> = self
            .series
            .iter()
            .enumerate()
            .map(|(k, s)| (s.label.clone(), Swatch::Dot(colour(k))))
            .collect();
        entries.push((format!("robots touch ({} m)", tick(&TOUCH)), Swatch::Dashed(GREY)));
        let mut notes = Vec::new();
        for line in [
            self.about.clone(),
            format!("x: {}, from generous to tight", self.key),
            "markers of equal values are set slightly apart".to_string(),
        ] {
            notes.extend(wrap(&line, 44));
        }
        draw_legend(&cells[5], &entries, &notes)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure() -> RobustnessFigure {
        let series = (0..4)
            .map(|k| RobustnessSeries {
                label: format!("series {k}"),
                holds: [
                    vec![1.0, 0.5, f64::NAN],
                    vec![1.0; 3],
                    vec![0.0; 3],
                    vec![1.0, 1.0, 0.0],
                ],
                closest: vec![17.0, 3.0 - k as f64, f64::INFINITY],
            })
            .collect();
        RobustnessFigure::new(
            "delay",
            "Robustness: delay".into(),
            "sensing.delay".into(),
            vec!["0 s".into(), "0.5 s".into(), "1 s".into()],
            ["no contact", "members", "spacing", "tracking"],
            series,
            "about the runs".into(),
        )
    }

    #[test]
    fn series_are_set_apart_around_each_level() {
        let f = figure();
        // four series: offsets -0.075, -0.025, 0.025, 0.075 around the level's index
        assert!((f.x(0, 1) - 0.925).abs() < 1e-12);
        assert!((f.x(3, 1) - 1.075).abs() < 1e-12);
        assert!((f.x(1, 0) + f.x(2, 0)).abs() < 1e-12);
    }

    #[test]
    fn draws_every_panel() {
        let dir = tempfile::tempdir().unwrap();
        let files = crate::plot::render(&figure(), dir.path()).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        for caption in [
            "no contact: fraction of runs holding it",
            "tracking: fraction of runs holding it",
            "closest approach over the runs (m)",
            "series 3",
            "about the runs",
        ] {
            assert!(svg.contains(caption), "{caption}");
        }
        // 4 series x (3 + 3 + 3 + 3 + 2) finite values, each a filled circle and its outline,
        // plus the legend's 4 dots (each two circles)
        assert_eq!(svg.matches("<circle").count(), 4 * 13 * 2 + 4 * 2);
    }
}
