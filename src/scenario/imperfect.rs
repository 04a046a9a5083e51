//! The optional tables of imperfect robots (DESIGN.md section 8): `[actuation]`,
//! `[sensing]` and `[[events]]`, their defaults (the paper's perfect robots) and
//! their validation, every error located at a file, line, column and field.
//!
//! They parse into the types of [`crate::control::imperfect`].

use serde::Deserialize;

use super::source::SourceMap;
use super::spec::RobotInit;
use crate::control::imperfect::{Actuation, Event, EventKind, Imperfections, SensingErrors};
use crate::error::InputError;

/// `[actuation]` as written.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawActuation {
    max_force: Option<f64>,
    max_speed: Option<f64>,
    max_angular_speed: Option<f64>,
    max_torque: Option<f64>,
}

/// `[sensing]` as written.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensing {
    #[serde(default)]
    position_noise: f64,
    #[serde(default)]
    velocity_noise: f64,
    #[serde(default)]
    delay: f64,
    #[serde(default)]
    drop_probability: f64,
}

/// One `[[events]]` entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEvent {
    t: f64,
    kind: String,
    robot: i64,
}

/// The tables as written (absent tables are their defaults).
pub(super) struct Raw<'r> {
    pub actuation: &'r Option<RawActuation>,
    pub sensing: &'r Option<RawSensing>,
    pub events: &'r [RawEvent],
}

/// Is `x / dt` a whole number (to the tolerance the scenario's own step checks use)?
fn whole_steps(x: f64, dt: f64) -> Option<u64> {
    let k = x / dt;
    ((k - k.round()).abs() <= 1e-6 * k.max(1.0)).then_some(k.round() as u64)
}

/// Validates the tables against the rest of the scenario (step `dt`, `duration`,
/// the robots after generation) and builds them; errors go to `errors`.
pub(super) fn build(
    raw: Raw,
    dt: f64,
    duration: f64,
    robots: &[RobotInit],
    src: &SourceMap,
    errors: &mut Vec<InputError>,
) -> Imperfections {
    let mut err = |path: &str, msg: String| errors.push(src.error_at(path, msg));
    let mut out = Imperfections::default();
    let step_ok = dt.is_finite() && dt > 0.0 && duration.is_finite();

    if let Some(a) = raw.actuation {
        for (key, x) in [
            ("max_force", a.max_force),
            ("max_speed", a.max_speed),
            ("max_angular_speed", a.max_angular_speed),
            ("max_torque", a.max_torque),
        ] {
            if let Some(x) = x
                && !(x.is_finite() && x > 0.0)
            {
                err(
                    &format!("actuation.{key}"),
                    format!("must be a positive finite number, got {x}"),
                );
            }
        }
        out.actuation = Actuation {
            max_force: a.max_force,
            max_speed: a.max_speed,
            max_angular_speed: a.max_angular_speed,
            max_torque: a.max_torque,
        };
        if let Some(cap) = a.max_speed.filter(|c| c.is_finite() && *c > 0.0) {
            for (i, r) in robots.iter().enumerate().take(10) {
                let speed = r.velocity.norm();
                if speed > cap {
                    err(
                        "actuation.max_speed",
                        format!("robot {i} starts at {speed} m/s, above max_speed = {cap} m/s"),
                    );
                }
            }
        }
    }

    if let Some(s) = raw.sensing {
        for (key, x) in [
            ("position_noise", s.position_noise),
            ("velocity_noise", s.velocity_noise),
            ("delay", s.delay),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                err(
                    &format!("sensing.{key}"),
                    format!("must be zero or a positive finite number, got {x}"),
                );
            }
        }
        if !(0.0..=1.0).contains(&s.drop_probability) {
            err(
                "sensing.drop_probability",
                format!("must be a probability from 0 to 1, got {}", s.drop_probability),
            );
        }
        let mut delay_steps = 0;
        if s.delay.is_finite() && s.delay > 0.0 && step_ok {
            match whole_steps(s.delay, dt) {
                Some(k) if k <= 1_000_000 && (k as f64) * dt <= duration => delay_steps = k as u32,
                Some(_) => err(
                    "sensing.delay",
                    format!(
                        "delay = {} s is longer than the run ({duration} s) or a million steps",
                        s.delay
                    ),
                ),
                None => err(
                    "sensing.delay",
                    format!("must be a whole number of steps of dt = {dt}, got {} s", s.delay),
                ),
            }
        }
        out.sensing = SensingErrors {
            position_noise: s.position_noise,
            velocity_noise: s.velocity_noise,
            delay_steps,
            drop_probability: s.drop_probability,
        };
    }

    let mut failed_at: Vec<Option<usize>> = vec![None; robots.len()];
    for (k, e) in raw.events.iter().enumerate() {
        let path = format!("events[{k}]");
        let kind = match e.kind.as_str() {
            "fail" => Some(EventKind::Fail),
            "remove" | "add" => {
                err(
                    &format!("{path}.kind"),
                    format!("event kind `{}` is not implemented yet; allowed: fail", e.kind),
                );
                None
            }
            other => {
                err(
                    &format!("{path}.kind"),
                    format!("unknown event kind `{other}`; allowed: fail"),
                );
                None
            }
        };
        let step = if !(e.t.is_finite() && e.t >= 0.0) {
            err(
                &format!("{path}.t"),
                format!("must be zero or a positive finite time, got {}", e.t),
            );
            None
        } else if step_ok && e.t > duration {
            err(
                &format!("{path}.t"),
                format!("t = {} s is after the end of the run ({duration} s)", e.t),
            );
            None
        } else if step_ok {
            let s = whole_steps(e.t, dt);
            if s.is_none() {
                err(
                    &format!("{path}.t"),
                    format!("must be a whole number of steps of dt = {dt}, got {} s", e.t),
                );
            }
            s
        } else {
            None
        };
        let robot = if e.robot < 0 || e.robot as u128 >= robots.len() as u128 {
            err(
                &format!("{path}.robot"),
                format!(
                    "no robot {}: the scenario has robots 0 to {}",
                    e.robot,
                    robots.len().saturating_sub(1)
                ),
            );
            None
        } else {
            Some(e.robot as usize)
        };
        if let (Some(EventKind::Fail), Some(r)) = (kind, robot) {
            if let Some(first) = failed_at[r] {
                err(
                    &format!("{path}.robot"),
                    format!("robot {r} already fails at events[{first}]; a robot fails once"),
                );
            } else {
                failed_at[r] = Some(k);
            }
        }
        if let (Some(kind), Some(step), Some(robot)) = (kind, step, robot) {
            out.events.push(Event {
                step,
                t: (step as f64 * dt * 1e9).round() / 1e9, // as crate::sim::time_at
                kind,
                robot: robot as u32,
            });
        }
    }
    // Time order; the sort is stable, so file order among events of one step.
    out.events.sort_by_key(|e| e.step);
    out
}

#[cfg(test)]
mod tests {
    use crate::Scenario;
    use crate::control::imperfect::{EventKind, SensingErrors};

    const BASE: &str = r#"
duration = 10.0
dt = 0.01
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [20.0, 0.0]
velocity = [1.0, 0.0]
[target]
kind = "linear"
p0 = [0.0, 100.0]
"#;

    fn parse(extra: &str) -> crate::Result<Scenario> {
        Scenario::from_toml(&format!("{BASE}{extra}"), "t.toml")
    }

    fn error(extra: &str) -> String {
        parse(extra).expect_err("must be refused").to_string()
    }

    #[test]
    fn absent_tables_are_the_perfect_robots() {
        let s = parse("").unwrap();
        assert!(s.imperfect.is_none());
    }

    #[test]
    fn tables_parse_into_the_layer_types() {
        let s = parse(
            "[actuation]\nmax_force = 10.0\nmax_speed = 3.0\n[sensing]\nposition_noise = 0.2\nvelocity_noise = 0.05\ndelay = 0.1\ndrop_probability = 0.1\n[[events]]\nt = 5.0\nkind = \"fail\"\nrobot = 1\n[[events]]\nt = 2.0\nkind = \"fail\"\nrobot = 0\n",
        )
        .unwrap();
        let i = &s.imperfect;
        assert_eq!(i.actuation.max_force, Some(10.0));
        assert_eq!(i.actuation.max_speed, Some(3.0));
        assert_eq!(
            i.sensing,
            SensingErrors {
                position_noise: 0.2,
                velocity_noise: 0.05,
                delay_steps: 10,
                drop_probability: 0.1
            }
        );
        // sorted by time
        assert_eq!(i.events.len(), 2);
        assert_eq!((i.events[0].step, i.events[0].robot), (200, 0));
        assert_eq!((i.events[1].step, i.events[1].robot, i.events[1].t), (500, 1, 5.0));
        assert_eq!(i.events[1].kind, EventKind::Fail);
    }

    #[test]
    fn bad_values_are_located() {
        let e = error("[actuation]\nmax_force = -1.0\n");
        assert!(e.contains("t.toml:13:13") && e.contains("actuation.max_force"), "{e}");
        let e = error("[actuation]\nmax_speed = 0.5\n");
        assert!(
            e.contains("actuation.max_speed") && e.contains("robot 1 starts at 1 m/s"),
            "{e}"
        );
        let e = error("[sensing]\ndelay = 0.015\n");
        assert!(
            e.contains("t.toml:13:9") && e.contains("sensing.delay") && e.contains("whole number"),
            "{e}"
        );
        let e = error("[sensing]\ndrop_probability = 1.5\n");
        assert!(e.contains("sensing.drop_probability"), "{e}");
        let e = error("[sensing]\nposition_noise = -0.1\n");
        assert!(e.contains("sensing.position_noise"), "{e}");
        let e = error("[sensing]\nnoise = 0.1\n");
        assert!(e.contains("noise"), "{e}");
    }

    #[test]
    fn bad_events_are_located() {
        // off the step grid
        let e = error("[[events]]\nt = 1.005\nkind = \"fail\"\nrobot = 0\n");
        assert!(
            e.contains("t.toml:13:5") && e.contains("events[0].t") && e.contains("whole number"),
            "{e}"
        );
        // after the end
        let e = error("[[events]]\nt = 11.0\nkind = \"fail\"\nrobot = 0\n");
        assert!(e.contains("events[0].t") && e.contains("after the end"), "{e}");
        // unknown robot
        let e = error("[[events]]\nt = 1.0\nkind = \"fail\"\nrobot = 2\n");
        assert!(
            e.contains("t.toml:15:9") && e.contains("events[0].robot") && e.contains("no robot 2"),
            "{e}"
        );
        let e = error("[[events]]\nt = 1.0\nkind = \"fail\"\nrobot = -1\n");
        assert!(e.contains("events[0].robot"), "{e}");
        // failed twice: the second is located
        let e =
            error("[[events]]\nt = 1.0\nkind = \"fail\"\nrobot = 1\n[[events]]\nt = 2.0\nkind = \"fail\"\nrobot = 1\n");
        assert!(
            e.contains("t.toml:19:9") && e.contains("events[1].robot") && e.contains("already fails at events[0]"),
            "{e}"
        );
        // unknown kind, and the kinds not built yet
        let e = error("[[events]]\nt = 1.0\nkind = \"explode\"\nrobot = 1\n");
        assert!(e.contains("events[0].kind") && e.contains("allowed: fail"), "{e}");
        let e = error("[[events]]\nt = 1.0\nkind = \"remove\"\nrobot = 1\n");
        assert!(e.contains("events[0].kind") && e.contains("not implemented"), "{e}");
    }
}
