//! The convergence figure of a falsification (`swarmfind falsify`): the smallest
//! objective so far against the runs, for the optimiser and, with
//! `--compare-random`, for random sampling at the same budget; drawn from
//! `history.csv` alone.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::render;
use super::style::{DrawResult, Figure, GRID, Swatch, build_chart, colour, draw_legend, layout, mesh, polyline, tick};
use crate::error::{Error, Result};
use crate::record::atomic;

const GREY: RGBColor = RGBColor(110, 110, 110);

/// The smallest objective so far of each phase, from a falsification's `history.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Convergence {
    /// `(phase, best so far after each of its runs)`, the optimiser's first.
    pub series: Vec<(String, Vec<f64>)>,
    /// The objective's name, for the y axis.
    pub objective: String,
}

impl Convergence {
    /// Reads `dir/history.csv` (and the objective's name from `dir/falsify.json`).
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join("history.csv");
        let mut r = csv::Reader::from_path(&path).map_err(|e| Error::csv(&path, e))?;
        let header = r.headers().map_err(|e| Error::csv(&path, e))?.clone();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| Error::bad_output(&path, format!("has no column `{name}`")))
        };
        let (phase, objective) = (col("phase")?, col("objective")?);
        let mut series: Vec<(String, Vec<f64>)> = Vec::new();
        for row in r.records() {
            let row = row.map_err(|e| Error::csv(&path, e))?;
            let name = row.get(phase).unwrap_or_default();
            if name == "shrink" {
                continue;
            }
            let value: f64 = row
                .get(objective)
                .unwrap_or_default()
                .parse()
                .map_err(|_| Error::bad_output(&path, format!("an objective that is not a number: {row:?}")))?;
            let k = match series.iter().position(|(n, _)| n == name) {
                Some(k) => k,
                None => {
                    series.push((name.to_string(), Vec::new()));
                    series.len() - 1
                }
            };
            let best = series[k].1.last().map_or(value, |b| b.min(value));
            series[k].1.push(best);
        }
        series.sort_by_key(|(n, _)| n != "optimiser");
        let objective = crate::falsify::FalsifyRecord::read(&dir.join("falsify.json"))
            .map(|r| r.objective)
            .unwrap_or_else(|_| "objective".into());
        Ok(Convergence { series, objective })
    }
}

impl Figure for Convergence {
    fn name(&self) -> &str {
        "convergence"
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let (chart_area, legend): (DrawingArea<DB, Shift>, _) =
            layout(root, "Falsification: the smallest objective so far", 260)?;
        let n = self.series.iter().map(|(_, v)| v.len()).max().unwrap_or(1).max(1);
        let finite: Vec<f64> = self
            .series
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|v| v.is_finite())
            .collect();
        let lo = finite.iter().copied().fold(0.0_f64, f64::min);
        let hi = finite.iter().copied().fold(0.0_f64, f64::max);
        let pad = ((hi - lo) * 0.06).max(0.1);
        let mut chart = build_chart(&chart_area, (46, 70), 0.0..n as f64 + 1.0, (lo - pad)..(hi + pad))?;
        mesh(&mut chart, (14, 16), GRID)
            .x_desc("runs")
            .y_desc(format!("smallest {} so far (m)", self.objective))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        chart.draw_series(DashedLineSeries::new(
            [(0.0, 0.0), (n as f64 + 1.0, 0.0)],
            6,
            4,
            GREY.stroke_width(1),
        ))?;
        let mut entries = Vec::new();
        for (k, (name, best)) in self.series.iter().enumerate() {
            let c = colour(k);
            let points = best
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(i, &v)| ((i + 1) as f64, v));
            polyline(&mut chart, points, c.stroke_width(2), raster)?;
            let label = match name.as_str() {
                "optimiser" => "optimiser (CMA-ES)".to_string(),
                "random" => "random sampling".to_string(),
                other => other.to_string(),
            };
            entries.push((label, Swatch::Line(c, 3)));
        }
        entries.push(("0: contact below".to_string(), Swatch::Dashed(GREY)));
        draw_legend(&legend, &entries, &[])
    }
}

/// Draws `dir/figures/convergence.{svg,png}` of the falsification output in `dir`.
pub fn plot_falsify(dir: &Path) -> Result<Vec<PathBuf>> {
    let fig = Convergence::read(dir)?;
    let out = dir.join("figures");
    atomic::prepare_dir(&out)?;
    render(&fig, &out)
}
