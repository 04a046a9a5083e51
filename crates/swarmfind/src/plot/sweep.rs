//! `sweep-<key>`: for a whole sweep (`sweep.json` and `sweep.csv`, unsharded or
//! merged), every metric against one grid key, as small multiples: one panel per
//! metric, the mean over the `ok` runs with each value as a line with markers, and
//! the spread (min to max over the seeds and the other keys' values) as error bars.
//!
//! The x axis is numeric when every value of the key is a number, and otherwise puts
//! the values at evenly spaced positions labelled with their text. A metric that no
//! `ok` run with some value defines (`n = 0`: never all members, no obstacle ever in
//! range) has no marker there, the mean line is broken, and the panel and the legend
//! notes say so. A sweep without grid keys draws one figure, `sweep`, with the
//! statistics over all its runs at a single position.

use std::collections::HashSet;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::distances::wrap;
use super::style::{DrawResult, Figure, GRID, Swatch, draw_legend, font, mesh, polyline, tag_alpha, tick};
use crate::record::Metric;
use crate::sweep::Manifest;
use crate::sweep::aggregate::{Aggregate, Stats};

/// The panels of the built-in metrics, in drawing order (left to right, top to
/// bottom): every [`Metric`] once, the counts and the wall time last. The
/// registered metrics of the sweep (`Aggregate::custom`) follow, in their
/// columns' order.
pub const PANELS: [Metric; Metric::COUNT] = [
    Metric::AllMembersTime,
    Metric::MinRobotDistance,
    Metric::MinObstacleDistance,
    Metric::SpacingError,
    Metric::TrackingError,
    Metric::UnstableSince,
    Metric::Contacts,
    Metric::WallSeconds,
];

/// What one panel draws: a built-in metric, or the `k`-th registered one.
#[derive(Debug, Clone, Copy)]
enum Panel {
    Builtin(Metric),
    Registered(usize),
}

impl Panel {
    /// Its statistics at one value.
    fn of(self, a: &Aggregate) -> &Stats {
        match self {
            Panel::Builtin(m) => a.stat(m),
            Panel::Registered(k) => &a.custom[k].1,
        }
    }
}

/// At most this many x tick labels on a categorical axis.
const MAX_CATEGORY_LABELS: usize = 12;
/// The colour of the means (the first series colour), and the lighter one of the spread.
const MEAN: RGBColor = RGBColor(31, 119, 180);
const SPREAD: RGBColor = RGBColor(120, 165, 205);
const GREY: RGBColor = RGBColor(110, 110, 110);

/// Whether `dir` holds a sweep (it has a `sweep.json`; the table and the refusal of a
/// lone shard come when it is read).
pub fn is_sweep_dir(dir: &Path) -> bool {
    dir.join("sweep.json").is_file()
}

/// The file stem of the figure of grid key `key`: `sweep-` and the key with every
/// character but ASCII letters, digits and `_` made a `-` (runs of them one `-`):
/// `params.link.k3` gives `sweep-params-link-k3`, `robots[3].position` gives
/// `sweep-robots-3-position`. A sweep without grid keys (`key` empty) gives `sweep`.
pub fn file_stem(key: &str) -> String {
    let mut out = String::from("sweep");
    if key.is_empty() {
        return out;
    }
    out.push('-');
    for c in key.chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            out.push(c);
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_end_matches('-').to_string()
}

/// The defined statistics of one metric at one value: `(mean, min, max)`.
fn defined(s: &Stats) -> Option<(f64, f64, f64)> {
    match s {
        Stats {
            n,
            mean: Some(mean),
            min: Some(min),
            max: Some(max),
        } if *n > 0 => Some((*mean, *min, *max)),
        _ => None,
    }
}

/// The figure of one grid key of a sweep.
pub struct SweepFigure {
    name: String,
    /// The grid key (empty for a sweep without grid keys).
    pub key: String,
    /// One aggregate per value of the key, in the sweep file's order.
    pub points: Vec<Aggregate>,
    /// The x position of each value: the value itself when every value is a number,
    /// otherwise its index (see [`SweepFigure::numeric`]).
    pub xs: Vec<f64>,
    /// Whether the x axis is numeric.
    pub numeric: bool,
    /// What the legend says about the sweep as a whole.
    about: Vec<String>,
}

impl SweepFigure {
    /// One figure per grid key of the sweep described by `manifest` (in file order),
    /// or the single figure `sweep` when it has no grid keys. `aggregates` are those
    /// of [`crate::sweep::aggregate::aggregate()`].
    pub fn all(manifest: &Manifest, aggregates: &[Aggregate]) -> Vec<SweepFigure> {
        let file = Path::new(&manifest.sweep_file)
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| manifest.sweep_file.clone());
        let seeds = manifest.seeds.len().max(1);
        let mut about = vec![
            format!("sweep {file}, backend {}", manifest.backend),
            format!(
                "{} runs: {} grid point{} x {seeds} seed{}",
                manifest.runs,
                manifest.runs / seeds,
                if manifest.runs / seeds == 1 { "" } else { "s" },
                if seeds == 1 { "" } else { "s" }
            ),
        ];
        if manifest.grid.is_empty() {
            about.push("mean and min to max over all ok runs".into());
            let points = aggregates.to_vec();
            let xs = (0..points.len()).map(|i| i as f64).collect();
            return vec![SweepFigure {
                name: file_stem(""),
                key: String::new(),
                points,
                xs,
                numeric: false,
                about,
            }];
        }
        let mut names = HashSet::new();
        let mut figures = Vec::new();
        for (k, g) in manifest.grid.iter().enumerate() {
            let mut about = about.clone();
            about.push(if manifest.grid.len() > 1 {
                "mean and min to max over the ok runs with the value (all seeds and values of the other keys)".into()
            } else {
                "mean and min to max over the ok runs with the value (all seeds)".into()
            });
            let points: Vec<Aggregate> = g
                .values
                .iter()
                .filter_map(|v| aggregates.iter().find(|a| a.key == g.key && a.value == *v).cloned())
                .collect();
            let numbers: Option<Vec<f64>> = points
                .iter()
                .map(|a| a.value.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
                .collect();
            let (xs, numeric) = match numbers {
                Some(xs) if distinct(&xs) => (xs, true),
                _ => ((0..points.len()).map(|i| i as f64).collect(), false),
            };
            let mut name = file_stem(&g.key);
            if !names.insert(name.clone()) {
                name = format!("{name}-{}", k + 1);
                names.insert(name.clone());
            }
            figures.push(SweepFigure {
                name,
                key: g.key.clone(),
                points,
                xs,
                numeric,
                about,
            });
        }
        figures
    }

    /// The label of each value: the value's text (`all runs` without grid keys).
    pub fn labels(&self) -> Vec<String> {
        if self.key.is_empty() {
            return vec!["all runs".into(); self.points.len()];
        }
        self.points.iter().map(|a| a.value.clone()).collect()
    }

    /// The values' indices in x order.
    fn order(&self) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.xs.len()).collect();
        idx.sort_by(|&a, &b| self.xs[a].total_cmp(&self.xs[b]));
        idx
    }

    /// The x range drawn.
    fn x_range(&self) -> (f64, f64) {
        if !self.numeric || self.xs.is_empty() {
            return (-0.5, self.xs.len().max(1) as f64 - 0.5);
        }
        let lo = self.xs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = if hi > lo {
            0.08 * (hi - lo)
        } else {
            (hi.abs() * 0.1).max(0.5)
        };
        (lo - pad, hi + pad)
    }

    /// Where the x axis has ticks: at the values, those too close to the previous one
    /// left out (numeric), or at most [`MAX_CATEGORY_LABELS`] positions (categorical).
    fn ticks(&self) -> Vec<f64> {
        if !self.numeric {
            let k = self.xs.len();
            let step = k.div_ceil(MAX_CATEGORY_LABELS).max(1);
            return (0..k).step_by(step).map(|i| i as f64).collect();
        }
        let (x0, x1) = self.x_range();
        let mut out: Vec<f64> = Vec::new();
        for i in self.order() {
            let x = self.xs[i];
            if out.last().is_none_or(|&last| x - last >= 0.07 * (x1 - x0)) {
                out.push(x);
            }
        }
        out
    }

    /// The notes below the legend: the sweep, the ok runs per value, and where a
    /// metric is defined in fewer of them (absent where in none).
    fn notes(&self) -> Vec<String> {
        let labels = self.labels();
        let mut notes = Vec::new();
        for line in &self.about {
            notes.extend(wrap(line, 70));
        }
        let first = self.points.first().map(|a| (a.ok, a.runs));
        if self.points.iter().all(|a| Some((a.ok, a.runs)) == first) {
            if let Some((ok, runs)) = first {
                let at = if self.key.is_empty() { "" } else { " at each value" };
                notes.push(format!("n = {ok} of {runs} ok{at}"));
            }
        } else {
            let each: Vec<String> = self
                .points
                .iter()
                .zip(&labels)
                .map(|(a, l)| format!("{l}: n = {} of {} ok", a.ok, a.runs))
                .collect();
            notes.extend(wrap(&each.join(", "), 70));
        }
        for (metric, panel) in self
            .panels()
            .into_iter()
            .enumerate()
            .map(|(k, p)| (self.panel_name(k), p))
        {
            let fewer: Vec<String> = self
                .points
                .iter()
                .zip(&labels)
                .filter_map(|(a, l)| {
                    let n = panel.of(a).n;
                    (n < a.ok).then(|| {
                        if self.key.is_empty() {
                            format!("n = {n} of {}", a.ok)
                        } else {
                            format!("n = {n} of {} at {l}", a.ok)
                        }
                    })
                })
                .collect();
            if !fewer.is_empty() {
                let absent = if fewer.iter().any(|f| f.starts_with("n = 0")) {
                    " (n = 0: absent)"
                } else {
                    ""
                };
                notes.extend(wrap(&format!("{metric} defined in {}{absent}", fewer.join(", ")), 70));
            }
        }
        notes
    }

    /// Every panel, in drawing order: the built-in metrics ([`PANELS`]), then
    /// the registered ones.
    fn panels(&self) -> Vec<Panel> {
        let registered = self.points.first().map_or(0, |a| a.custom.len());
        PANELS
            .into_iter()
            .map(Panel::Builtin)
            .chain((0..registered).map(Panel::Registered))
            .collect()
    }

    /// The rows of cells: one for each three of the panels and the legend.
    fn rows(&self) -> usize {
        (self.panels().len() + 1).div_ceil(3)
    }

    /// The name of the `k`-th panel's metric.
    fn panel_name(&self, k: usize) -> String {
        match self.panels()[k] {
            Panel::Builtin(m) => m.name().to_string(),
            Panel::Registered(i) => self.points.first().map(|a| a.custom[i].0.clone()).unwrap_or_default(),
        }
    }

    /// Draws the panel of `metric`, captioned `label`.
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        metric: Panel,
        label: &str,
        raster: bool,
    ) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let stats: Vec<Option<(f64, f64, f64)>> = self.points.iter().map(|a| defined(metric.of(a))).collect();
        let (x0, x1) = self.x_range();
        let (y0, y1) = y_range(stats.iter().flatten());
        let labels = self.labels();
        let max_chars = (40 / self.xs.len().max(1)).clamp(4, 24);
        let numeric = self.numeric;
        let xs = &self.xs;
        let x_label = |v: &f64| -> String {
            if numeric {
                // the ticks are the values: label them as sweep.csv writes them
                return match xs.iter().position(|x| x == v) {
                    Some(i) => shorten(&labels[i], max_chars),
                    None => tick(v),
                };
            }
            let i = v.round();
            if (v - i).abs() > 1e-6 || i < 0.0 || i as usize >= labels.len() {
                return String::new();
            }
            shorten(&labels[i as usize], max_chars)
        };
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .caption(label, font(16))
            .x_label_area_size(if self.key.is_empty() { 28 } else { 46 })
            .y_label_area_size(58)
            .build_cartesian_2d(
                Ticked {
                    range: (x0..x1).into(),
                    ticks: self.ticks(),
                },
                y0..y1,
            )?;
        chart.plotting_area().fill(&WHITE.mix(tag_alpha("sweep-panel")))?;
        let mut mesh = mesh(&mut chart, (13, 14), GRID);
        mesh.x_label_formatter(&x_label).y_label_formatter(&y_tick).y_labels(5);
        if !self.key.is_empty() {
            mesh.x_desc(self.key.as_str());
        }
        mesh.draw()?;

        for (i, s) in stats.iter().enumerate() {
            let x = self.xs[i];
            match *s {
                Some((_, lo, hi)) => {
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(x, lo), (x, hi)],
                        SPREAD.mix(tag_alpha("sweep-spread")).stroke_width(2),
                    )))?;
                    for y in [lo, hi] {
                        chart.draw_series(std::iter::once(
                            EmptyElement::at((x, y)) + PathElement::new(vec![(-6, 0), (6, 0)], SPREAD.stroke_width(2)),
                        ))?;
                    }
                }
                None => {
                    chart.draw_series(std::iter::once(Text::new(
                        "n = 0",
                        (x, y0 + 0.03 * (y1 - y0)),
                        font(13).color(&GREY).pos(Pos::new(HPos::Center, VPos::Bottom)),
                    )))?;
                }
            }
        }
        // the mean: a line through neighbouring values (broken where one is undefined)
        let mut piece: Vec<(f64, f64)> = Vec::new();
        let mut pieces = Vec::new();
        for i in self.order() {
            match stats[i] {
                Some((mean, _, _)) => piece.push((self.xs[i], mean)),
                None => pieces.push(std::mem::take(&mut piece)),
            }
        }
        pieces.push(piece);
        for piece in pieces.into_iter().filter(|p| p.len() >= 2) {
            polyline(
                &mut chart,
                piece,
                MEAN.mix(tag_alpha("sweep-mean-line")).stroke_width(2),
                raster,
            )?;
        }
        for (i, s) in stats.iter().enumerate() {
            if let Some((mean, _, _)) = *s {
                let at = (self.xs[i], mean);
                chart.draw_series(std::iter::once(Circle::new(
                    at,
                    5,
                    MEAN.mix(tag_alpha("sweep-mean")).filled(),
                )))?;
                chart.draw_series(std::iter::once(Circle::new(at, 5, BLACK.stroke_width(1))))?;
            }
        }
        if stats.iter().all(Option::is_none) {
            chart.draw_series(std::iter::once(Text::new(
                "no ok run defines it",
                ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
                font(14).color(&GREY).pos(Pos::new(HPos::Center, VPos::Center)),
            )))?;
        }
        Ok(())
    }
}

/// An `f64` axis with its ticks (and grid lines) at chosen values: the sweep's values.
pub(crate) struct Ticked {
    pub(crate) range: RangedCoordf64,
    pub(crate) ticks: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.range.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.range()
    }
}

/// Whether no two of `xs` are equal.
fn distinct(xs: &[f64]) -> bool {
    let mut s = xs.to_vec();
    s.sort_by(f64::total_cmp);
    s.windows(2).all(|w| w[0] != w[1])
}

/// A y tick label: as [`tick`], but small numbers (wall seconds) in exponent form, `2.35e-4`.
pub(crate) fn y_tick(v: &f64) -> String {
    if *v == 0.0 || v.abs() >= 0.01 {
        return tick(v);
    }
    let s = format!("{v:.2e}");
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
        _ => s,
    }
}

/// At most `n` characters of `s`, an ellipsis marking a cut.
pub(crate) fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        return s.to_string();
    }
    let mut out: String = s.chars().take(n.saturating_sub(1)).collect();
    out.push('…');
    out
}

/// The y range of a panel: the spread of every value with a margin, 0 to 1 when
/// nothing is defined. When nothing is below 0 (all the metrics are >= 0) the margin
/// below stops just under 0, so that markers at 0 are not cut by the axis.
fn y_range<'a>(stats: impl Iterator<Item = &'a (f64, f64, f64)>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, min, max) in stats {
        lo = lo.min(min);
        hi = hi.max(max);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else if hi != 0.0 {
        0.1 * hi.abs()
    } else {
        1.0
    };
    let y1 = hi + pad;
    let y0 = if lo >= 0.0 && lo - pad < 0.0 {
        -0.03 * y1
    } else {
        lo - pad
    };
    (y0, y1)
}

impl Figure for SweepFigure {
    fn name(&self) -> &str {
        &self.name
    }

    fn size(&self) -> (u32, u32) {
        // Three rows of three cells, the legend in the last; a row more per three
        // registered metrics.
        (1000, 320 * self.rows() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let title = if self.key.is_empty() {
            "Sweep: the metrics over all runs (mean, min to max)".to_string()
        } else {
            format!("Sweep: the metrics against {} (mean, min to max)", self.key)
        };
        let body = root.titled(&title, font(22))?;
        let (_, h) = body.dim_in_pixel();
        let rows = self.rows();
        let (top, bottom) = body.split_vertically(h * (rows as u32 - 1) / rows as u32);
        let mut cells = top.split_evenly((rows - 1, 3));
        // The last panels beside the legend, a third of the width each.
        let mut low = bottom.split_evenly((1, 3));
        let legend = low.pop().expect("three cells");
        cells.extend(low);
        for (k, (cell, metric)) in cells.iter().zip(self.panels()).enumerate() {
            let label = match metric {
                Panel::Builtin(m) => m.label(),
                Panel::Registered(_) => self.panel_name(k),
            };
            self.panel(cell, metric, &label, raster)?;
        }

        let entries = vec![
            ("mean over the ok runs".to_string(), Swatch::Dot(MEAN)),
            ("min to max over the ok runs".to_string(), Swatch::Line(SPREAD, 2)),
        ];
        let mut notes = self.notes();
        let (_, legend_h) = legend.dim_in_pixel();
        let room = (legend_h.saturating_sub(30 + 24 * entries.len() as u32 + 8) / 18).max(1) as usize;
        if notes.len() > room {
            notes.truncate(room - 1);
            notes.push("... (all counts in aggregate.csv)".into());
        }
        draw_legend(&legend, &entries, &notes)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::PerMetric;
    use crate::sweep::ManifestKey;

    #[test]
    fn a_panel_per_metric() {
        let mut panels = PANELS.to_vec();
        panels.sort();
        assert_eq!(panels, Metric::ALL);
    }

    #[test]
    fn file_stems_are_file_safe() {
        assert_eq!(file_stem(""), "sweep");
        assert_eq!(file_stem("params.link.k3"), "sweep-params-link-k3");
        assert_eq!(file_stem("robots[3].position"), "sweep-robots-3-position");
        assert_eq!(file_stem("duration"), "sweep-duration");
        assert_eq!(file_stem("a/b\\c:d"), "sweep-a-b-c-d");
    }

    fn manifest(grid: Vec<ManifestKey>) -> Manifest {
        Manifest {
            format: 1,
            fingerprint: "f".into(),
            sweep_file: "dir/s.toml".into(),
            base: "b.toml".into(),
            backend: "ideal".into(),
            seeds: vec![1, 2],
            grid,
            runs: 6,
            shard: None,
            merged_from: vec![],
            version: "0".into(),
        }
    }

    fn point(value: &str, joined: usize) -> Aggregate {
        let x: f64 = value.parse().unwrap_or(1.0);
        let stats = PerMetric::from_fn(|m| {
            let n = if m == Metric::AllMembersTime { joined } else { 2 };
            let some = |v: f64| (n > 0).then_some(v);
            Stats {
                n,
                mean: some(x),
                min: some(x - 0.5),
                max: some(x + 0.5),
            }
        });
        Aggregate {
            key: "k".into(),
            value: value.into(),
            runs: 2,
            ok: 2,
            stats,
            custom: Vec::new(),
        }
    }

    #[test]
    fn an_undefined_value_breaks_the_line() {
        let grid = vec![ManifestKey {
            key: "k".into(),
            values: vec!["3.0".into(), "1.0".into(), "2.0".into()],
        }];
        // all_members_time: defined at 3.0 and 1.0 only
        let ag = vec![point("3.0", 2), point("1.0", 1), point("2.0", 0)];
        let figs = SweepFigure::all(&manifest(grid), &ag);
        assert_eq!(figs.len(), 1);
        let fig = &figs[0];
        assert_eq!((fig.name(), fig.numeric), ("sweep-k", true));
        assert_eq!(fig.xs, [3.0, 1.0, 2.0]);
        assert_eq!(fig.order(), [1, 2, 0]);
        assert_eq!(fig.ticks(), [1.0, 2.0, 3.0]);
        let notes = fig.notes().join(" ");
        assert!(notes.contains("sweep s.toml, backend ideal"), "{notes}");
        assert!(notes.contains("6 runs: 3 grid points x 2 seeds"), "{notes}");
        assert!(notes.contains("n = 2 of 2 ok at each value"), "{notes}");
        assert!(
            notes.contains("all_members_time defined in n = 1 of 2 at 1.0, n = 0 of 2 at 2.0 (n = 0: absent)"),
            "{notes}"
        );
        let dir = tempfile::tempdir().unwrap();
        let files = crate::plot::render(fig, dir.path()).unwrap();
        assert_eq!(files.len(), 2);
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        let count = |class: &str| svg.matches(&format!("class=\"{class}\"")).count();
        assert_eq!(count("sweep-panel"), PANELS.len());
        // one marker short, and the x order 1, 2, 3 with 2 undefined leaves no line
        assert_eq!(count("sweep-mean"), 3 * PANELS.len() - 1);
        assert_eq!(count("sweep-spread"), 3 * PANELS.len() - 1);
        assert_eq!(count("sweep-mean-line"), PANELS.len() - 1);
        assert_eq!(svg.matches(">n = 0<").count() + svg.matches(">\nn = 0\n<").count(), 1);
    }

    #[test]
    fn registered_metrics_get_panels_after_the_built_in_ones() {
        let grid = vec![ManifestKey {
            key: "k".into(),
            values: vec!["1.0".into(), "2.0".into()],
        }];
        let mut ag = vec![point("1.0", 2), point("2.0", 2)];
        for (a, n) in ag.iter_mut().zip([2, 0]) {
            let some = |v: f64| (n > 0).then_some(v);
            for name in ["spread", "score"] {
                let stats = Stats {
                    n,
                    mean: some(4.0),
                    min: some(3.0),
                    max: some(5.0),
                };
                a.custom.push((name.to_string(), stats));
            }
        }
        let figs = SweepFigure::all(&manifest(grid), &ag);
        let fig = &figs[0];
        // 10 panels and the legend: four rows of three cells.
        assert_eq!((fig.panels().len(), fig.rows(), fig.size()), (10, 4, (1000, 1280)));
        assert_eq!(
            (fig.panel_name(8).as_str(), fig.panel_name(9).as_str()),
            ("spread", "score")
        );
        let notes = fig.notes().join(" ");
        assert!(
            notes.contains("spread defined in n = 0 of 2 at 2.0 (n = 0: absent)"),
            "{notes}"
        );
        let dir = tempfile::tempdir().unwrap();
        let files = crate::plot::render(fig, dir.path()).unwrap();
        let svg = std::fs::read_to_string(&files[0]).unwrap();
        let count = |class: &str| svg.matches(&format!("class=\"{class}\"")).count();
        assert_eq!(count("sweep-panel"), 10);
        // Each registered panel has one marker (at 1.0; none at 2.0, where n = 0).
        assert_eq!(count("sweep-mean"), 2 * PANELS.len() + 2);
        let caption = |t: &str| svg.contains(&format!(">{t}<")) || svg.contains(&format!(">\n{t}\n<"));
        assert!(caption("spread") && caption("score"), "the panels' captions");
    }

    #[test]
    fn mixed_values_are_categories() {
        let grid = vec![ManifestKey {
            key: "robots[1].position".into(),
            values: vec!["1.0".into(), "x".into()],
        }];
        let mut ag = vec![point("1.0", 2), point("x", 2)];
        for a in &mut ag {
            a.key = "robots[1].position".into();
        }
        ag[1].ok = 1;
        let figs = SweepFigure::all(&manifest(grid), &ag);
        assert_eq!((figs[0].name(), figs[0].numeric), ("sweep-robots-1-position", false));
        assert_eq!(figs[0].xs, [0.0, 1.0]);
        assert_eq!(figs[0].x_range(), (-0.5, 1.5));
        let notes = figs[0].notes().join(" ");
        assert!(notes.contains("1.0: n = 2 of 2 ok, x: n = 1 of 2 ok"), "{notes}");
        // without grid keys: one figure at one position
        let mut one = point("", 2);
        one.key = String::new();
        let mut m = manifest(vec![]);
        m.runs = 2;
        let figs = SweepFigure::all(&m, &[one]);
        assert_eq!(figs.len(), 1);
        assert!(figs[0].notes().iter().any(|n| n == "2 runs: 1 grid point x 2 seeds"));
        assert_eq!(
            (figs[0].name(), figs[0].labels()),
            ("sweep", vec!["all runs".to_string()])
        );
        assert!(figs[0].notes().iter().any(|n| n == "n = 2 of 2 ok"));
    }

    #[test]
    fn ranges_and_labels() {
        assert_eq!(y_range([(0.0, 0.0, 0.0)].iter()), (-0.03, 1.0));
        assert_eq!(y_range(std::iter::empty()), (0.0, 1.0));
        let (lo, hi) = y_range([(2.0, 1.0, 3.0), (5.0, 4.0, 11.0)].iter());
        assert!((lo - 0.2).abs() < 1e-12 && (hi - 11.8).abs() < 1e-12, "{lo} {hi}");
        let (lo, hi) = y_range([(0.5, 0.1, 1.0)].iter());
        assert!((hi - 1.072).abs() < 1e-12 && (lo - 0.028).abs() < 1e-12, "{lo} {hi}");
        let (lo, hi) = y_range([(0.5, 0.0, 1.0)].iter());
        assert!(
            (hi - 1.08).abs() < 1e-12 && (lo + 0.03 * 1.08).abs() < 1e-12,
            "{lo} {hi}"
        );
        let (lo, hi) = y_range([(-1.0, -2.0, 0.0)].iter());
        assert!((lo + 2.16).abs() < 1e-12 && (hi - 0.16).abs() < 1e-12, "{lo} {hi}");
        assert_eq!(y_tick(&0.000235), "2.35e-4");
        assert_eq!(y_tick(&(0.00023 + 1e-19)), "2.3e-4");
        assert_eq!(y_tick(&(0.1 * 0.0023)), "2.3e-4");
        assert_eq!(y_tick(&0.002), "2e-3");
        assert_eq!(
            (y_tick(&0.0), y_tick(&0.5), y_tick(&12.0)),
            ("0".into(), "0.5".into(), "12".into())
        );
        assert_eq!(shorten("continuous", 24), "continuous");
        assert_eq!(shorten("continuous", 5), "cont…");
        assert!(distinct(&[1.0, 2.0]) && !distinct(&[1.0, 2.0, 1.0]));
    }
}
