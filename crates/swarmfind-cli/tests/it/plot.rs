//! `swarmfind plot` on real run outputs: every figure is written, as SVG that parses and
//! holds one tagged series per robot (or pair), and as PNG that decodes and is not blank.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_swarmfind");
const FIGURES: [&str; 3] = ["distances", "trajectories", "membership"];

fn scenario(name: &str) -> PathBuf {
    crate::common::root().join("scenarios").join(name)
}

fn swarmfind(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = swarmfind(args);
    assert!(
        out.status.success(),
        "swarmfind {args:?} failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn run(scenario: &Path, out: &Path, duration: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "run",
        scenario.to_str().unwrap(),
        "--backend",
        "ideal",
        "--duration",
        duration,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

/// Number of elements with `class` in an SVG file, which must parse as XML.
fn count_class(svg: &Path, class: &str) -> usize {
    let text = std::fs::read_to_string(svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: not XML: {e}", svg.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.attribute("class") == Some(class))
        .count()
}

fn figure_size(name: &str) -> (u32, u32) {
    match name {
        "trajectories" => (1000, 820),
        "membership" => (1000, 720),
        _ => (1000, 640),
    }
}

fn check_figures(dir: &Path, robots: usize) {
    let fig = dir.join("figures");
    for name in FIGURES {
        crate::common::check_png(&fig.join(format!("{name}.png")), figure_size(name));
    }
    let pairs = robots * (robots - 1) / 2;
    assert_eq!(count_class(&fig.join("trajectories.svg"), "robot-path"), robots);
    assert_eq!(count_class(&fig.join("trajectories.svg"), "final-position"), robots);
    assert_eq!(count_class(&fig.join("distances.svg"), "pair-distance"), pairs);
    assert_eq!(count_class(&fig.join("distances.svg"), "robot-path"), 0);
    assert!(count_class(&fig.join("membership.svg"), "member-span") >= robots);
}

#[test]
fn paper_scenarios_plot_every_figure() {
    for (file, robots) in [
        ("paper_fig6_7.toml", 4),
        ("paper_fig8_9.toml", 4),
        ("paper_fig10.toml", 7),
    ] {
        let dir = crate::common::temp_dir(file.trim_end_matches(".toml"));
        let out = dir.join("run");
        let printed = run(&scenario(file), &out, "300", &["--plot"]);
        for name in FIGURES {
            for ext in ["svg", "png"] {
                let f = out.join("figures").join(format!("{name}.{ext}"));
                assert!(printed.contains(&f.display().to_string()), "run --plot reports {f:?}");
            }
        }
        check_figures(&out, robots);
        // `plot` alone remakes them from the files
        std::fs::remove_dir_all(out.join("figures")).unwrap();
        let printed = ok(&["plot", out.to_str().unwrap()]);
        assert_eq!(printed.lines().filter(|l| l.starts_with("wrote ")).count(), 6);
        check_figures(&out, robots);
        // the legend names the robots as the paper does
        let svg = std::fs::read_to_string(out.join("figures/trajectories.svg")).unwrap();
        for i in 1..=robots {
            assert!(
                svg.contains(&format!(">R{i}<")) || svg.contains(&format!(">\nR{i}\n<")),
                "R{i}"
            );
        }
        assert!(svg.contains("x (m)") && svg.contains("y (m)"));
        let svg = std::fs::read_to_string(out.join("figures/distances.svg")).unwrap();
        assert!(svg.contains("time t (s)") && svg.contains("r0 = 20 m") && svg.contains("r_alpha = 30 m"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn compare_directory_gets_the_deviation_figure() {
    let dir = crate::common::temp_dir("compare");
    let base = scenario("paper_fig8_9.toml");
    let text = std::fs::read_to_string(&base).unwrap();
    assert!(text.contains("seed = 0\n"));
    let nudged = dir.join("nudged.toml");
    std::fs::write(&nudged, text.replace("seed = 0\n", "seed = 0\ninitial_jitter = 0.5\n")).unwrap();
    let cmp = dir.join("cmp");
    run(&base, &cmp.join("rapier"), "120", &[]);
    run(&nudged, &cmp.join("ideal"), "120", &[]);
    let printed = ok(&["plot", cmp.to_str().unwrap()]);
    assert!(printed.contains("compare.svg") && printed.contains("compare.png"));
    crate::common::check_png(&cmp.join("figures/compare.png"), (1000, 640));
    assert_eq!(count_class(&cmp.join("figures/compare.svg"), "robot-deviation"), 4);
    for sub in ["rapier", "ideal"] {
        check_figures(&cmp.join(sub), 4);
    }

    // the numbers: the jitter moves every robot by at most 0.5 m per axis at t = 0
    let a = swarmfind::record::RunOutput::read(&cmp.join("rapier")).unwrap();
    let b = swarmfind::record::RunOutput::read(&cmp.join("ideal")).unwrap();
    let dev = swarmfind::plot::Deviation::between(["rapier", "ideal"], &a, &b).unwrap();
    assert_eq!(dev.times.len(), a.trajectory.frames());
    assert_eq!(dev.robots, 4);
    let d0: Vec<f64> = (0..4).map(|i| dev.at(0, i)).collect();
    assert!(d0.iter().all(|&d| d <= 0.5 * 2f64.sqrt() + 1e-12), "{d0:?}");
    assert!(d0.iter().any(|&d| d > 0.0), "{d0:?}");
    let same = swarmfind::plot::Deviation::between(["a", "b"], &a, &a).unwrap();
    assert!(same.deviation.iter().all(|&d| d == 0.0));

    // two runs of different scenarios are refused
    let other = dir.join("other");
    run(&scenario("paper_fig10.toml"), &other, "10", &[]);
    let c = swarmfind::record::RunOutput::read(&other).unwrap();
    let e = swarmfind::plot::Deviation::between(["a", "c"], &a, &c).unwrap_err();
    assert!(e.to_string().contains("robots"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn thousands_of_robots_are_thinned() {
    let dir = crate::common::temp_dir("big");
    let file = dir.join("big.toml");
    std::fs::write(
        &file,
        r#"name = "Three thousand robots on a grid"
duration = 3.0
dt = 0.05
record_every = 1.0
[[robot_groups]]
kind = "grid"
origin = [0.0, 0.0]
spacing = 20.0
rows = 50
cols = 60
[[obstacles]]
shape = "box"
center = [600.0, -100.0]
half_extents = [40.0, 10.0]
angle = 0.5
[[obstacles]]
shape = "polygon"
points = [[-100.0, 500.0], [-60.0, 480.0], [-80.0, 540.0]]
[target]
kind = "linear"
p0 = [600.0, 1200.0]
velocity = [0.3, -0.2]
"#,
    )
    .unwrap();
    let out = dir.join("run");
    let started = std::time::Instant::now();
    run(&file, &out, "3", &["--plot"]);
    let fig = out.join("figures");
    assert_eq!(count_class(&fig.join("trajectories.svg"), "robot-path"), 50);
    assert_eq!(count_class(&fig.join("trajectories.svg"), "final-position"), 50);
    assert_eq!(count_class(&fig.join("distances.svg"), "pair-distance"), 45);
    let svg = std::fs::read_to_string(fig.join("trajectories.svg")).unwrap();
    assert!(svg.contains("50 of 3,000 robot paths"), "the figure says it is thinned");
    let svg = std::fs::read_to_string(fig.join("distances.svg")).unwrap();
    assert!(svg.contains("45 of 4,498,500 pairs"), "the figure says it is thinned");
    for name in FIGURES {
        crate::common::check_png(&fig.join(format!("{name}.png")), figure_size(name));
    }
    assert!(started.elapsed().as_secs() < 120, "took {:?}", started.elapsed());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_or_malformed_outputs_are_named() {
    let dir = crate::common::temp_dir("bad");
    let out = swarmfind(&["plot", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scenario.json"), "{err}");

    let run_dir = dir.join("run");
    run(&scenario("paper_fig6_7.toml"), &run_dir, "5", &[]);
    let traj = run_dir.join("trajectory.csv");
    let text = std::fs::read_to_string(&traj).unwrap();
    let cut = &text[..text.len() - text.lines().last().unwrap().len() - 1];
    std::fs::write(&traj, cut).unwrap();
    let out = swarmfind(&["plot", run_dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("trajectory.csv") && err.contains("cut short"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_olfati_saber_run_is_drawn_with_its_own_ranges() {
    let dir = crate::common::temp_dir("plot-olfati");
    let out = dir.join("run");
    run(&scenario("olfati_saber_flock.toml"), &out, "20", &["--plot"]);
    let fig = out.join("figures");
    // [params.olfati_saber] defaults: d = 7 m, r = 1.2 d = 8.4 m, r' = 1.2 * 0.6 d = 5.04 m;
    // not Table I's r0 = 20 m, r_alpha = 30 m, r_beta = 30 m.
    let traj = std::fs::read_to_string(fig.join("trajectories.svg")).unwrap();
    assert!(traj.contains("final links (d &lt;= r)"), "{traj:.0}");
    assert!(traj.contains("r&apos; = 5.04 m range") && traj.contains("d = 7 m"));
    assert!(!traj.contains("r_beta") && !traj.contains("r0 ="));
    let dist = std::fs::read_to_string(fig.join("distances.svg")).unwrap();
    assert!(dist.contains("d = 7 m") && dist.contains("r = 8.4 m"));
    assert!(!dist.contains("r_alpha") && !dist.contains("r0 ="));
    std::fs::remove_dir_all(&dir).unwrap();
}
