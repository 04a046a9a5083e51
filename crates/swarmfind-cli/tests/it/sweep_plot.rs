//! `swarmfind plot` on sweep directories: one figure per grid key, as SVG that parses
//! and holds a panel per metric with one tagged mean marker and spread per defined
//! value, and as PNG that decodes and is not blank; numeric and categorical axes;
//! metrics undefined at a value; a sweep without grid keys; a lone shard refused.

use std::path::Path;
use std::process::Command;

use swarmfind::plot::PANELS;
use swarmfind::record::Metric;
use swarmfind::sweep::aggregate::Aggregate;
use swarmfind::sweep::{self, Shard};

use crate::sweeps::setup;

/// Runs the sweep (or a shard) on the ideal backend; every run must be ok.
fn run(file: &Path, out: &Path, shard: Option<Shard>) {
    assert_eq!(crate::sweeps::run(file, out, shard).failed, 0, "every run is ok");
}

const SIZE: (u32, u32) = (1000, 960);

fn swarmfind(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_swarmfind"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `swarmfind plot DIR`, which must succeed; the files it reports.
fn plot(dir: &Path) -> Vec<String> {
    let out = swarmfind(&["plot", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "plot failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.strip_prefix("wrote "))
        .map(str::to_string)
        .collect()
}

/// A parsed SVG figure.
struct Svg {
    text: String,
}

impl Svg {
    fn read(path: &Path) -> Svg {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: not XML: {e}", path.display()));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        Svg { text }
    }

    fn doc(&self) -> roxmltree::Document<'_> {
        roxmltree::Document::parse(&self.text).unwrap()
    }

    fn count(&self, class: &str) -> usize {
        self.doc()
            .descendants()
            .filter(|n| n.attribute("class") == Some(class))
            .count()
    }

    /// The centres' x of the mean markers, in drawing order (panel by panel, value by value).
    fn mean_xs(&self) -> Vec<f64> {
        self.doc()
            .descendants()
            .filter(|n| n.attribute("class") == Some("sweep-mean"))
            .map(|n| {
                assert_eq!(n.tag_name().name(), "circle");
                n.attribute("cx").unwrap().parse().unwrap()
            })
            .collect()
    }

    /// Every text, trimmed.
    fn texts(&self) -> Vec<String> {
        self.doc()
            .descendants()
            .filter(|n| n.tag_name().name() == "text")
            .map(|n| n.text().unwrap_or("").trim().to_string())
            .collect()
    }
}

/// Checks that a PNG decodes, has the figure's size, is a picture rather than a
/// blank, and shows the means.
fn check_png(path: &Path) {
    // the means' blue (31, 119, 180), as drawn at their marking opacity
    let blue = crate::common::check_png(path, SIZE)
        .iter()
        .filter(|p| {
            let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
            b - r > 100 && b - g > 30
        })
        .count();
    assert!(blue > 300, "{}: the means are drawn ({blue} pixels)", path.display());
}

/// The defined means of `metric` at each value, in value order.
fn defined(points: &[&Aggregate], metric: Metric) -> Vec<bool> {
    points.iter().map(|a| a.stat(metric).n > 0).collect()
}

/// The x of each value's mean marker in the panel of `metric` (`None` where undefined).
fn panel_xs(svg: &Svg, points: &[&Aggregate], metric: Metric) -> Vec<Option<f64>> {
    let before: usize = PANELS
        .iter()
        .take_while(|&&m| m != metric)
        .map(|&m| defined(points, m).iter().filter(|&&d| d).count())
        .sum();
    let mut xs = svg.mean_xs().into_iter().skip(before);
    defined(points, metric)
        .into_iter()
        .map(|d| if d { xs.next() } else { None })
        .collect()
}

/// Line pieces: maximal runs of at least two neighbouring defined values.
fn pieces(defined: &[bool]) -> usize {
    defined.split(|d| !d).filter(|run| run.len() >= 2).count()
}

/// Checks the figure of `key` (values given in ascending x order) against the aggregates:
/// a panel per metric, a marker and a spread per defined value, the line pieces, the
/// captions, the value labels and the ok counts. Returns the SVG.
fn check_figure(dir: &Path, key: &str, stem: &str, aggregates: &[Aggregate], labels: &[&str]) -> Svg {
    let fig = dir.join("figures");
    check_png(&fig.join(format!("{stem}.png")));
    let svg = Svg::read(&fig.join(format!("{stem}.svg")));
    let points: Vec<&Aggregate> = aggregates.iter().filter(|a| a.key == key).collect();
    assert_eq!(points.len(), labels.len(), "{key}");
    let (mut markers, mut lines) = (0, 0);
    for metric in PANELS {
        let d = defined(&points, metric);
        markers += d.iter().filter(|&&x| x).count();
        lines += pieces(&d);
    }
    assert!(markers > 0);
    assert_eq!(svg.count("sweep-panel"), PANELS.len(), "{stem}: a panel per metric");
    assert_eq!(svg.count("sweep-mean"), markers, "{stem}: a mean per defined value");
    assert_eq!(svg.count("sweep-spread"), markers, "{stem}: a spread per defined value");
    assert_eq!(svg.count("sweep-mean-line"), lines, "{stem}: mean lines");
    let texts = svg.texts();
    let has = |t: &str| texts.iter().any(|x| x == t);
    for metric in PANELS {
        assert!(
            has(&format!("{} ({})", metric.name(), metric.unit())),
            "{stem}: caption of {metric}"
        );
    }
    for l in labels {
        assert!(has(l), "{stem}: the value {l} labels the axis: {texts:?}");
    }
    if !key.is_empty() {
        assert_eq!(
            texts.iter().filter(|t| *t == key).count(),
            PANELS.len(),
            "{stem}: x axis named"
        );
    }
    let (ok, runs) = (points[0].ok, points[0].runs);
    assert!(points.iter().all(|a| (a.ok, a.runs) == (ok, runs)));
    let at = if key.is_empty() { "" } else { " at each value" };
    assert!(
        has(&format!("n = {ok} of {runs} ok{at}")),
        "{stem}: ok counts: {texts:?}"
    );
    svg
}

#[test]
fn numeric_keys_get_a_figure_each_on_a_numeric_axis() {
    let (dir, file) = setup(
        r#"
base = "base.toml"
seeds = [1, 2]
backend = "ideal"
[grid]
"params.link.k3" = [1.2, 1.8]
"params.target.gain" = [1.6, 2.0, 3.0]
"#,
    );
    let out = dir.path().join("out");
    run(&file, &out, None);
    let written = plot(&out);
    let stems = ["sweep-params-link-k3", "sweep-params-target-gain"];
    let expected: Vec<String> = stems
        .iter()
        .flat_map(|s| ["svg", "png"].map(|e| out.join("figures").join(format!("{s}.{e}")).display().to_string()))
        .collect();
    assert_eq!(written, expected);

    let (_, ag) = sweep::aggregate::load(&out).unwrap();
    assert!(
        ag.iter()
            .all(|a| (a.runs, a.ok) == (if a.key.ends_with("k3") { 6 } else { 4 }, a.runs))
    );
    check_figure(&out, "params.link.k3", stems[0], &ag, &["1.2", "1.8"]);
    let svg = check_figure(&out, "params.target.gain", stems[1], &ag, &["1.6", "2.0", "3.0"]);
    let texts = svg.texts();
    assert!(texts.iter().any(|t| t == "n = 4 of 4 ok at each value"));

    // Numeric: the markers sit at the values' positions (1.6, 2.0, 3.0: gaps of 0.4 and 1.0).
    let gain: Vec<&Aggregate> = ag.iter().filter(|a| a.key == "params.target.gain").collect();
    for metric in [Metric::MinRobotDistance, Metric::TrackingError] {
        let x: Vec<f64> = panel_xs(&svg, &gain, metric).into_iter().map(Option::unwrap).collect();
        let ratio = (x[1] - x[0]) / (x[2] - x[1]);
        assert!(x[0] < x[1] && x[1] < x[2], "{x:?}");
        assert!((ratio - 0.4).abs() < 0.05, "numeric spacing: {x:?}, ratio {ratio}");
    }
}

#[test]
fn string_and_array_values_get_labelled_positions() {
    // An empty obstacle list leaves min_obstacle_distance undefined in those runs.
    let (dir, file) = setup(
        r#"
base = "base.toml"
seeds = [1, 2]
backend = "ideal"
[grid]
"params.vap.far_field" = ["continuous", "printed"]
obstacles = [[{ shape = "circle", center = [40.0, 40.0], radius = 2.0 }], []]
"#,
    );
    let out = dir.path().join("out");
    run(&file, &out, None);
    let written = plot(&out);
    assert_eq!(written.len(), 4, "{written:?}");
    let (_, ag) = sweep::aggregate::load(&out).unwrap();

    let svg = check_figure(
        &out,
        "params.vap.far_field",
        "sweep-params-vap-far_field",
        &ag,
        &["continuous", "printed"],
    );
    // Categorical: the values in file order.
    let far: Vec<&Aggregate> = ag.iter().filter(|a| a.key == "params.vap.far_field").collect();
    let x = panel_xs(&svg, &far, Metric::TrackingError);
    assert!(x[0].unwrap() < x[1].unwrap(), "{x:?}");
    // Half the runs have no obstacle, so its distance is defined in 2 of the 4 ok runs of each value.
    assert!(far.iter().all(|a| a.stat(Metric::MinObstacleDistance).n == 2));
    let notes = svg.texts().join(" ");
    assert!(
        notes.contains("min_obstacle_distance defined in n = 2 of 4 at continuous, n = 2 of 4 at printed"),
        "{notes}"
    );

    // The obstacle lists: the one with an obstacle is cut short on the axis, the empty one
    // has no obstacle distance at all: no marker there, and the panel and the notes say so.
    let obstacles: Vec<&Aggregate> = ag.iter().filter(|a| a.key == "obstacles").collect();
    let long = &obstacles[0].value;
    assert!(long.starts_with("[{") && long.chars().count() > 20, "{long}");
    let short: String = long.chars().take(19).chain(std::iter::once('…')).collect();
    assert_eq!(obstacles[1].value, "[]");
    assert_eq!(defined(&obstacles, Metric::MinObstacleDistance), [true, false]);
    let svg = check_figure(&out, "obstacles", "sweep-obstacles", &ag, &[&short, "[]"]);
    let texts = svg.texts();
    // One for the obstacle distance at `[]`, two for unstable_since (never set in a stable run).
    assert_eq!(texts.iter().filter(|t| *t == "n = 0").count(), 3, "{texts:?}");
    let notes = texts.join(" ");
    assert!(
        notes.contains("min_obstacle_distance defined in n = 0 of 4 at []"),
        "{notes}"
    );
    assert!(notes.contains("(n = 0: absent)"), "{notes}");
    // No marker where undefined.
    let x = panel_xs(&svg, &obstacles, Metric::MinObstacleDistance);
    assert!(x[0].is_some() && x[1].is_none());
    let both = panel_xs(&svg, &obstacles, Metric::TrackingError);
    assert!(both[0].unwrap() < both[1].unwrap());
}

#[test]
fn a_sweep_without_grid_keys_gets_one_figure() {
    let (dir, file) = setup("base = \"base.toml\"\nseeds = [1, 2, 3]\nbackend = \"ideal\"\n");
    let out = dir.path().join("out");
    run(&file, &out, None);
    let written = plot(&out);
    assert_eq!(written.len(), 2, "{written:?}");
    assert!(written[0].ends_with("sweep.svg") && written[1].ends_with("sweep.png"));
    let (_, ag) = sweep::aggregate::load(&out).unwrap();
    assert_eq!(ag.len(), 1);
    let svg = check_figure(&out, "", "sweep", &ag, &["all runs"]);
    assert!(svg.texts().iter().any(|t| t == "n = 3 of 3 ok"));
    assert_eq!(svg.count("sweep-mean-line"), 0);
}

#[test]
fn a_lone_shard_is_refused_and_a_merge_is_plotted() {
    let (dir, file) = setup(
        r#"
base = "base.toml"
seeds = [1, 2]
backend = "ideal"
[grid]
"params.target.gain" = [1.6, 3.0]
"#,
    );
    let (s1, s2) = (dir.path().join("s1"), dir.path().join("s2"));
    run(&file, &s1, Some(Shard { k: 1, n: 2 }));
    let o = swarmfind(&["plot", s1.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("shard 1/2") && err.contains("merge the shards first"),
        "{err}"
    );
    assert!(!s1.join("figures").exists(), "nothing drawn for a shard");

    run(&file, &s2, Some(Shard { k: 2, n: 2 }));
    let merged = dir.path().join("merged");
    sweep::merge(&merged, &[s1, s2]).unwrap();
    assert_eq!(plot(&merged).len(), 2);
    let (_, ag) = sweep::aggregate::load(&merged).unwrap();
    check_figure(
        &merged,
        "params.target.gain",
        "sweep-params-target-gain",
        &ag,
        &["1.6", "3.0"],
    );
}
