//! What every figure shares: the bundled font, the robot colours, the legend panel,
//! and rendering one drawing to both SVG and PNG.
//!
//! Text is drawn with DejaVu Sans (Bitstream Vera licence, `assets/fonts/`), compiled
//! in, so figures need no system fonts.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};
use crate::record::atomic;

/// The font every figure uses, registered as `sans-serif`.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name figures ask for.
pub(crate) const FAMILY: &str = "sans-serif";

/// What a figure's drawing returns.
pub type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            // The bundled font is a valid TrueType file; if parsing ever failed, text would
            // be missing and drawing would report it.
            let _ = plotters::style::register_font(FAMILY, style, FONT);
        }
    });
}

/// Something drawn on any plotters backend (SVG and bitmap alike).
pub trait Figure {
    /// The file stem, e.g. `distances`.
    fn name(&self) -> &str;
    /// Pixel size.
    fn size(&self) -> (u32, u32) {
        (1000, 640)
    }
    /// Draws the figure; `raster` is true for the PNG (see `polyline`).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static;
}

/// Classes that `tag_svg` gives the SVG elements of tagged series, and the opacity
/// that marks them while plotters draws (no other element is drawn with it).
pub const TAGS: [(&str, f64); 9] = [
    ("robot-path", 0.901),
    ("pair-distance", 0.902),
    ("robot-deviation", 0.903),
    ("member-span", 0.904),
    ("final-position", 0.905),
    ("sweep-panel", 0.906),
    ("sweep-mean", 0.907),
    ("sweep-mean-line", 0.908),
    ("sweep-spread", 0.909),
];

/// The marking opacity of a tag of [`TAGS`].
pub(crate) fn tag_alpha(class: &str) -> f64 {
    TAGS.iter().find(|(c, _)| *c == class).map(|(_, a)| *a).unwrap_or(1.0)
}

/// Adds `class="..."` to every element drawn with a marking opacity of [`TAGS`], so
/// that a robot's path can be found (styled, counted) in the SVG.
pub(crate) fn tag_svg(svg: &str) -> String {
    let mut out = String::with_capacity(svg.len() + svg.len() / 16);
    for line in svg.split_inclusive('\n') {
        let tag = TAGS
            .iter()
            .find(|(_, a)| line.contains(&format!(" opacity=\"{a}\"")))
            .map(|(c, _)| *c);
        match (tag, line.find(' ')) {
            (Some(class), Some(space)) if line.starts_with('<') => {
                out.push_str(&line[..space]);
                out.push_str(&format!(" class=\"{class}\""));
                out.push_str(&line[space..]);
            }
            _ => out.push_str(line),
        }
    }
    out
}

fn draw_err(path: &Path) -> impl Fn(Box<dyn std::error::Error>) -> Error + '_ {
    move |e| Error::plot(path, e.to_string())
}

/// Draws `fig` as `dir/NAME.svg` and `dir/NAME.png` (written atomically) and returns both paths.
pub fn render<F: Figure>(fig: &F, dir: &Path) -> Result<Vec<PathBuf>> {
    register_font();
    let (w, h) = fig.size();
    let svg_path = dir.join(format!("{}.svg", fig.name()));
    let png_path = dir.join(format!("{}.png", fig.name()));

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        fig.draw(&root, false).map_err(draw_err(&svg_path))?;
        root.present().map_err(|e| draw_err(&svg_path)(Box::new(e)))?;
    }
    atomic::write(&svg_path, tag_svg(&svg).as_bytes())?;

    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        fig.draw(&root, true).map_err(draw_err(&png_path))?;
        root.present().map_err(|e| draw_err(&png_path)(Box::new(e)))?;
    }
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let png_err = |e: png::EncodingError| Error::plot(&png_path, e.to_string());
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(&rgb).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
    }
    atomic::write(&png_path, &bytes)?;
    Ok(vec![svg_path, png_path])
}

/// Draws a line through `points`.
///
/// In a vector file it is one polyline. In a bitmap it is cut at sharp turns (more than
/// about 110 degrees, in pixels) and at repeated pixels: plotters' bitmap backend joins
/// thick segments with unbounded miters on the inner side, and a near-reversal of a
/// curve (common in time series with more points than pixels) would draw a long spike.
///
/// Any chart whose axes both take `f64` values will do (plain, or with
/// chosen key points as the sweep figures' x axes have).
pub(crate) fn polyline<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    points: impl IntoIterator<Item = (f64, f64)>,
    style: ShapeStyle,
    raster: bool,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    if !raster {
        chart.draw_series(LineSeries::new(points, style))?;
        return Ok(());
    }
    let mut piece: Vec<(f64, f64)> = Vec::new();
    let mut px: Vec<(i32, i32)> = Vec::new();
    let mut pieces = Vec::new();
    for p in points {
        let q = chart.backend_coord(&p);
        if px.last() == Some(&q) {
            continue;
        }
        if px.len() >= 2 {
            let (a, b) = (px[px.len() - 2], px[px.len() - 1]);
            let (u, v) = ((b.0 - a.0, b.1 - a.1), (q.0 - b.0, q.1 - b.1));
            let dot = (u.0 * v.0 + u.1 * v.1) as f64;
            let norm = ((u.0 * u.0 + u.1 * u.1) as f64).sqrt() * ((v.0 * v.0 + v.1 * v.1) as f64).sqrt();
            if dot < -0.35 * norm {
                let last = *piece.last().unwrap_or(&p);
                pieces.push(std::mem::replace(&mut piece, vec![last]));
                px = vec![b];
            }
        }
        piece.push(p);
        px.push(q);
    }
    pieces.push(piece);
    for piece in pieces {
        if piece.len() >= 2 {
            chart.draw_series(LineSeries::new(piece, style))?;
        }
    }
    Ok(())
}

/// Ten well-separated colours (Tableau 10), then golden-angle hues.
const TAB10: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// The colour of series `k` (robot `k`, pair `k`).
pub(crate) fn colour(k: usize) -> RGBColor {
    if k < TAB10.len() {
        let (r, g, b) = TAB10[k];
        return RGBColor(r, g, b);
    }
    let hue = ((k as f64) * 0.618_033_988_75).fract();
    let lightness = if k.is_multiple_of(2) { 0.42 } else { 0.55 };
    hsl_to_rgb(hue, 0.7, lightness)
}

fn hsl_to_rgb(h: f64, s: f64, l: f64) -> RGBColor {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h * 6.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let to = |v: f64| ((v + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    RGBColor(to(r), to(g), to(b))
}

/// The robot's name as the paper writes it: R1 for robot 0.
pub(crate) fn robot_name(i: usize) -> String {
    format!("R{}", i + 1)
}

/// Legend entries named one by one before the rest are summed up.
const LEGEND_ROBOTS: usize = 12;

/// Legend entries for `robots`, one line each in its colour, the first
/// [`LEGEND_ROBOTS`] by name and the rest as "... N more `what`".
pub(crate) fn robot_legend(robots: &[usize], what: &str) -> Vec<(String, Swatch)> {
    let mut entries: Vec<(String, Swatch)> = robots
        .iter()
        .take(LEGEND_ROBOTS)
        .map(|&i| (robot_name(i), Swatch::Line(colour(i), 3)))
        .collect();
    if robots.len() > LEGEND_ROBOTS {
        entries.push((
            format!("... {} more {what}", robots.len() - LEGEND_ROBOTS),
            Swatch::Line(RGBColor(200, 200, 200), 3),
        ));
    }
    entries
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    /// A line.
    Line(RGBColor, u32),
    /// A dashed line.
    Dashed(RGBColor),
    /// A filled square.
    Square(RGBColor),
    /// A filled circle with a black outline.
    Dot(RGBColor),
    /// A filled triangle with a black outline.
    Triangle(RGBColor),
    /// An outlined ring.
    Ring(RGBColor),
}

/// Font of the given pixel size.
pub(crate) fn font(px: u32) -> TextStyle<'static> {
    (FAMILY, px).into_font().color(&BLACK)
}

/// Draws `entries` top to bottom in `area` (the panel beside a chart), with `note`
/// lines (e.g. what was thinned) below them.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Swatch)],
    note: &[String],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let line_h = 24;
    let mut y = 30;
    for (label, swatch) in entries {
        let (x0, x1, yc) = (8, 38, y + 8);
        match *swatch {
            Swatch::Line(c, w) => {
                area.draw(&PathElement::new(vec![(x0, yc), (x1, yc)], c.stroke_width(w)))?;
            }
            Swatch::Dashed(c) => {
                for k in 0..3 {
                    let a = x0 + k * 11;
                    area.draw(&PathElement::new(vec![(a, yc), (a + 7, yc)], c.stroke_width(2)))?;
                }
            }
            Swatch::Square(c) => {
                area.draw(&Rectangle::new([(x0 + 5, yc - 8), (x1 - 5, yc + 8)], c.filled()))?;
            }
            Swatch::Dot(c) => {
                area.draw(&Circle::new((23, yc), 6, c.filled()))?;
                area.draw(&Circle::new((23, yc), 6, BLACK.stroke_width(1)))?;
            }
            Swatch::Triangle(c) => {
                let tri = vec![(23, yc - 8), (16, yc + 6), (30, yc + 6)];
                area.draw(&Polygon::new(tri.clone(), c.filled()))?;
                let mut closed = tri;
                closed.push((23, yc - 8));
                area.draw(&PathElement::new(closed, BLACK.stroke_width(1)))?;
            }
            Swatch::Ring(c) => {
                area.draw(&Circle::new((23, yc), 7, c.stroke_width(2)))?;
            }
        }
        area.draw(&Text::new(label.clone(), (46, y), font(17)))?;
        y += line_h;
    }
    y += 8;
    for line in note {
        area.draw(&Text::new(line.clone(), (8, y), font(14).color(&RGBColor(90, 90, 90))))?;
        y += 18;
    }
    Ok(())
}

/// A chart area and the legend panel beside it.
pub(crate) type Panels<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// Splits off a title line at the top and a legend panel of `legend_w` pixels on the right.
pub(crate) fn layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend_w: u32,
) -> std::result::Result<Panels<DB>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let body = root.titled(title, font(22))?;
    let (w, _) = body.dim_in_pixel();
    let (chart, legend) = body.split_horizontally(w.saturating_sub(legend_w));
    Ok((chart, legend))
}

/// The light grid lines of the charts.
pub(crate) const GRID: RGBColor = RGBColor(235, 235, 235);

/// A chart over `f64`-or-other ranges `X` and `Y`, as [`build_chart`] makes it.
pub(crate) type Chart<'a, DB, X, Y> =
    ChartContext<'a, DB, Cartesian2d<<X as AsRangedCoord>::CoordDescType, <Y as AsRangedCoord>::CoordDescType>>;

/// A chart filling `area` with the figures' 16 px margin, `x_area` px for the x axis
/// below and `y_area` px for the y axis on the left, over the ranges `x` and `y`.
pub(crate) fn build_chart<'a, DB, X, Y>(
    area: &'a DrawingArea<DB, Shift>,
    (x_area, y_area): (u32, u32),
    x: X,
    y: Y,
) -> std::result::Result<Chart<'a, DB, X, Y>, Box<dyn std::error::Error>>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: AsRangedCoord,
    Y: AsRangedCoord,
{
    Ok(ChartBuilder::on(area)
        .margin(16)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x, y)?)
}

/// The mesh of `chart` styled as the figures style it: tick labels of `label_px`, axis
/// names of `desc_px`, light grid lines in `grid`. The caller adds names and formatters,
/// then draws it.
pub(crate) fn mesh<'a, 'b, DB, X, Y, XT, YT>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    (label_px, desc_px): (u32, u32),
    grid: RGBColor,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = XT> + ValueFormatter<XT>,
    Y: Ranged<ValueType = YT> + ValueFormatter<YT>,
{
    let mut mesh = chart.configure_mesh();
    mesh.label_style(font(label_px))
        .axis_desc_style(font(desc_px))
        .light_line_style(grid);
    mesh
}

/// An axis tick label: `450` rather than `450.0`.
pub(crate) fn tick(v: &f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Thousands separators, for figure captions.
pub(crate) fn count(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_only_marked_elements() {
        let svg = "<svg>\n<polyline fill=\"none\" opacity=\"0.901\" stroke=\"#000000\"/>\n\
                   <polyline fill=\"none\" opacity=\"1\" stroke=\"#000000\"/>\n</svg>\n";
        let out = tag_svg(svg);
        assert_eq!(out.matches("class=\"robot-path\"").count(), 1);
        assert!(out.contains("<polyline class=\"robot-path\" fill=\"none\" opacity=\"0.901\""));
        assert_eq!(tag_alpha("pair-distance"), 0.902);
    }

    #[test]
    fn sharp_reversals_draw_no_spikes_in_bitmaps() {
        let (w, h) = (300u32, 300u32);
        let red = RGBColor(255, 0, 0);
        // a curve that shoots up to 9 and straight back within a hair of x
        let pts = vec![(0.0, 1.0), (5.0, 9.0), (5.001, 1.0), (5.002, 9.0), (10.0, 1.0)];
        let mut top_row = [0i32; 2];
        for (k, raster) in [false, true].into_iter().enumerate() {
            let mut rgb = vec![255u8; (w * h * 3) as usize];
            let peak;
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                let mut chart = ChartBuilder::on(&root)
                    .margin(20)
                    .build_cartesian_2d(0.0..10.0, 0.0..10.0)
                    .unwrap();
                peak = chart.backend_coord(&(5.0, 9.0)).1;
                polyline(&mut chart, pts.clone(), red.stroke_width(3), raster).unwrap();
                root.present().unwrap();
            }
            let first = rgb.chunks_exact(3).position(|p| p == [255, 0, 0]).unwrap() as u32;
            top_row[k] = (first / w) as i32 - peak;
        }
        assert!(
            top_row[1] >= -3,
            "cut at reversals: ink at most a stroke above the peak, got {}",
            top_row[1]
        );
        assert!(
            top_row[0] < -3,
            "plotters' own join spikes (if this fails, plotters fixed it): {}",
            top_row[0]
        );
    }

    #[test]
    fn colours_differ() {
        let cs: Vec<RGBColor> = (0..50).map(colour).collect();
        for i in 0..cs.len() {
            for j in i + 1..cs.len() {
                assert_ne!(cs[i], cs[j], "{i} and {j}");
            }
        }
        assert_eq!(count(4_998_000), "4,998,000");
        assert_eq!(count(12), "12");
        assert_eq!(tick(&450.0), "450");
        assert_eq!(tick(&-12.5), "-12.5");
        assert_eq!(tick(&0.25), "0.25");
    }
}
