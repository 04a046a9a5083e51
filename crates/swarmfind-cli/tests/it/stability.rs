//! The stability guard and the step-size bound: a run whose dt is far above the
//! bound blows up, stops with exit code 1 naming the robot, the quantity and the
//! time, and keeps a finite trajectory; `check` and `run` warn beforehand; and the
//! bound of `swarmfind::scenario::stability_bound` is where the real integrators turn
//! unstable.

use crate::bin;
use crate::common::{scenario_text, temp_dir, trajectory};
use swarmfind::backend::BackendKind;
use swarmfind::scenario::stability_bound;

/// Two free robots, the target between them; dt = 10 s is far above the bound of
/// the damping (VAP 0.9 + target 0.9 per kg: dt < 2 / 1.8 = 1.1 s), so each step
/// multiplies the velocity by about 1 - 18 = -17 until it overflows.
const BLOW_UP: &str = r#"name = "dt far too large"
duration = 20000.0
dt = 10.0
record_every = 10.0
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [100.0, 0.0]
[target]
kind = "linear"
p0 = [50.0, 40.0]
"#;

both_backends!(
    a_blow_up_stops_with_exit_1_and_a_finite_trajectory,
    |kind: BackendKind| {
        let dir = temp_dir(&format!("blowup-{kind}"));
        let file = dir.join("blowup.toml");
        std::fs::write(&file, BLOW_UP).unwrap();
        let out_dir = dir.join("out");
        let out = bin()
            .arg("run")
            .arg(&file)
            .args(["--quiet", "--backend", kind.name(), "--out"])
            .arg(&out_dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{kind}: {stderr}");
        assert!(
            stderr.contains("above the stability bound"),
            "{kind}: warned beforehand: {stderr}"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
        let status = summary["status"].as_str().unwrap();
        // "simulation failed at t = T s: robot I: non-finite position|velocity|force (x, y)"
        assert!(status.starts_with("simulation failed at t = "), "{status}");
        assert!(status.contains(": robot "), "names the robot: {status}");
        assert!(
            ["non-finite position", "non-finite velocity", "non-finite force"]
                .iter()
                .any(|q| status.contains(q)),
            "names the quantity: {status}"
        );
        assert!(stderr.contains(status), "{kind}: the same message on stderr: {stderr}");
        let t_fail: f64 = status["simulation failed at t = ".len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            t_fail > 100.0 && t_fail < 20_000.0,
            "blew up after a while, not at once: {t_fail}"
        );
        // Every kept row is finite, and the rows go up to the last finite state.
        let text = std::fs::read_to_string(out_dir.join("trajectory.csv")).unwrap();
        for line in text.lines().skip(1) {
            for cell in line.split(',') {
                let x: f64 = cell.parse().unwrap();
                assert!(x.is_finite(), "{kind}: {line}");
            }
        }
        let rows = trajectory(&out_dir);
        let last = rows.last().unwrap().t;
        assert!(
            last <= t_fail && last >= t_fail - 10.0,
            "{kind}: last row at {last}, failure at {t_fail}"
        );
        // The speeds had grown to the edge of f64 before the guard fired.
        let vmax = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(4).unwrap().parse::<f64>().unwrap().abs())
            .fold(0.0, f64::max);
        assert!(vmax > 1e100, "{kind}: {vmax}");
        assert_eq!(summary["simulated_seconds"].as_f64(), Some(t_fail));
    }
);

#[test]
fn check_warns_about_dt_and_says_nothing_for_a_safe_one() {
    let dir = temp_dir("check-warns");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, BLOW_UP).unwrap();
    let out = bin().arg("check").arg(&bad).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "a warning, not an error: {stderr}");
    assert!(
        stderr.contains("warning: ") && stderr.contains("dt = 10 s is above the stability bound"),
        "{stderr}"
    );
    let good = dir.join("good.toml");
    std::fs::write(&good, BLOW_UP.replace("dt = 10.0", "dt = 0.01")).unwrap();
    let out = bin().arg("check").arg(&good).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("stability bound"), "{stderr}");
}

#[test]
fn robots_close_together_make_the_link_repulsion_the_limit() {
    // robots 2.5 m apart (radius 1): link repulsion at d = 2.5 is the stiffest term
    let text = BLOW_UP
        .replace("dt = 10.0", "dt = 0.05")
        .replace("record_every = 10.0", "record_every = 0.05")
        .replace("position = [100.0, 0.0]", "position = [2.5, 0.0]");
    let s = scenario_text(&text);
    let a = stability_bound::analyse(&s);
    assert_eq!(a.closest_robots, Some(2.5));
    let m = a.limiting().unwrap();
    assert!(m.term.starts_with("link repulsion"), "{}", m.term);
    assert!(m.dt_max < 0.05, "{}", m.dt_max);
    assert!(
        s.warnings.iter().any(|w| w.contains("link repulsion")),
        "{:?}",
        s.warnings
    );
}

/// A robot with its link and VAP terms off (and a second one, 1e12 kg and far
/// away, that barely moves): only the target's spring (linear inside r_tau) and
/// damping act on it, so the backends integrate exactly the oscillator of the
/// stability module. Just below the bound it settles, just above it diverges.
fn oscillator(dt: f64, substeps: u32) -> String {
    // w2 = gain / range = 100 per kg, damping g = 30: dt_max (K=4) = 4 / (30 + sqrt(900 + 100))
    format!(
        r#"duration = {duration}
dt = {dt}
substeps = {substeps}
record_every = {dt}
[[robots]]
position = [10.0, 0.0]
[[robots]]
position = [500.0, 0.0]
mass = 1e12
[target]
kind = "linear"
p0 = [0.0, 0.0]
[params.link]
k1 = 0.0
k3 = 0.0
damping = 0.0
[params.target]
range = 1000.0
gain = 100000.0
damping = 30.0
[params.vap]
gain = 0.0
damping = 0.0
"#,
        duration = dt * 400.0
    )
}

both_backends!(the_bound_is_where_the_integrator_turns_unstable, |kind: BackendKind| {
    let b = stability_bound::dt_max(100.0, 30.0, 4);
    assert!((b - 4.0 / (30.0 + 1000f64.sqrt())).abs() < 1e-15);
    for (factor, stable) in [(0.98, true), (1.02, false)] {
        let dt = b * factor;
        let s = scenario_text(&oscillator(dt, 4));
        let warned = s.warnings.iter().any(|w| w.contains("stability bound"));
        assert_eq!(warned, !stable, "{factor}: {:?}", s.warnings);
        let dir = temp_dir(&format!("osc-{kind}-{factor}"));
        let o = crate::common::run_into(&s, kind, &dir);
        assert!(o.failure.is_none(), "{kind} {factor}: {:?}", o.failure);
        let rows = trajectory(&dir);
        let x: Vec<f64> = rows.iter().filter(|r| r.robot == 0).map(|r| r.x.abs()).collect();
        let early = x[1..20].iter().cloned().fold(0.0, f64::max);
        let late = x[380..].iter().cloned().fold(0.0, f64::max);
        let rho = stability_bound::spectral_radius(100.0, 30.0, dt, 4);
        if stable {
            assert!(
                rho < 1.0 && late < early * 1e-3,
                "{kind} {factor}: {early} -> {late}, rho {rho}"
            );
        } else {
            assert!(
                rho > 1.0 && late > early * 10.0,
                "{kind} {factor}: {early} -> {late}, rho {rho}"
            );
        }
    }
});
