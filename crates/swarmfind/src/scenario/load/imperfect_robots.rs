//! The optional tables of imperfect robots (docs/MODEL.md, "Imperfect robots"; the keys in docs/SCENARIOS.md): `[actuation]`,
//! `[sensing]` and `[[events]]`, their defaults (the paper's perfect robots) and
//! their validation, every error located at a file, line, column and field.
//!
//! They parse into the types of [`crate::model`].

use serde::Deserialize;

use nalgebra::Vector2;

use super::apart::ApartGrid;
use crate::error::InputError;
use crate::model::actuation::Actuation;
use crate::model::{AddedRobot, Event, EventKind, Imperfections, SensingErrors};
use crate::scenario::RobotInit;
use crate::scenario::obstacle::Obstacle;
use crate::scenario::source::SourceMap;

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
    robot: Option<i64>,
    position: Option<[f64; 2]>,
    velocity: Option<[f64; 2]>,
}

impl RawEvent {
    /// A `remove` or an `add` event (it changes which robots are in the world).
    pub(super) fn changes_presence(&self) -> bool {
        matches!(self.kind.as_str(), "remove" | "add")
    }
}

/// The tables as written (absent tables are their defaults).
pub(super) struct Raw<'r> {
    pub actuation: &'r Option<RawActuation>,
    pub sensing: &'r Option<RawSensing>,
    pub events: &'r [RawEvent],
    /// `[robot] mass` and `radius`: the body of an added robot.
    pub mass: f64,
    pub radius: f64,
    /// The obstacles, which an added robot must not overlap.
    pub obstacles: &'r [Obstacle],
}

/// Is `x / dt` a whole number (to the tolerance the scenario's own step checks use)?
fn whole_steps(x: f64, dt: f64) -> Option<u64> {
    let k = x / dt;
    ((k - k.round()).abs() <= 1e-6 * k.max(1.0)).then_some(k.round() as u64)
}

/// Validates the tables against the rest of the scenario (step `dt`, `duration`,
/// the robots after generation) and builds them; errors go to `errors`. Also
/// gives, for each event in time order, the location of its `position` field
/// (for the errors only the run can find: an added robot overlapping another).
pub(super) fn build(
    raw: Raw,
    dt: f64,
    duration: f64,
    robots: &[RobotInit],
    src: &SourceMap,
    errors: &mut Vec<InputError>,
) -> (Imperfections, Vec<InputError>) {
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

    let sites = events(raw, dt, duration, robots, src, errors, &mut out);
    (out, sites)
}

/// Where each robot stands in the run's time order of events.
#[derive(Clone, Copy)]
enum Presence {
    /// In the world; `Some(k)` once it has failed at `events[k]`.
    Here(Option<usize>),
    /// Removed at `events[k]`.
    Removed(usize),
}

/// One `[[events]]` entry after the checks that do not need the others.
struct Parsed {
    k: usize,
    step: u64,
    kind: EventKind,
}

/// Validates `[[events]]` (each entry, then all of them in time order: who is in
/// the world when) and pushes the events, in time order, onto `out.events`.
fn events(
    raw: Raw,
    dt: f64,
    duration: f64,
    robots: &[RobotInit],
    src: &SourceMap,
    errors: &mut Vec<InputError>,
    out: &mut Imperfections,
) -> Vec<InputError> {
    let mut err = |path: &str, msg: String| errors.push(src.error_at(path, msg));
    let step_ok = dt.is_finite() && dt > 0.0 && duration.is_finite();
    const KINDS: &str = "allowed: fail, remove, add";
    let mut parsed = Vec::new();
    for (k, e) in raw.events.iter().enumerate() {
        let path = format!("events[{k}]");
        let kind = match e.kind.as_str() {
            "fail" => Some(EventKind::Fail),
            "remove" => Some(EventKind::Remove),
            "add" => Some(EventKind::Add),
            other => {
                err(
                    &format!("{path}.kind"),
                    format!("unknown event kind `{other}`; {KINDS}"),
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
        let mut ok = kind.is_some() && step.is_some();
        match kind {
            Some(EventKind::Add) => {
                if step == Some(0) {
                    err(
                        &format!("{path}.t"),
                        "a robot added at t = 0 is a robot of the scenario: list it in [[robots]]".into(),
                    );
                    ok = false;
                }
                match e.position {
                    None => {
                        err(&path, "an `add` event needs the new robot's `position` = [x, y]".into());
                        ok = false;
                    }
                    Some(p) if !p.iter().all(|x| x.is_finite()) => {
                        err(&format!("{path}.position"), format!("must be finite, got {p:?}"));
                        ok = false;
                    }
                    Some(_) => {}
                }
                if let Some(v) = e.velocity
                    && !v.iter().all(|x| x.is_finite())
                {
                    err(&format!("{path}.velocity"), format!("must be finite, got {v:?}"));
                    ok = false;
                }
            }
            Some(other) => {
                for (key, given) in [("position", e.position.is_some()), ("velocity", e.velocity.is_some())] {
                    if given {
                        err(
                            &format!("{path}.{key}"),
                            format!("only an `add` event has a {key}; this one is `{}`", other.name()),
                        );
                        ok = false;
                    }
                }
                if e.robot.is_none() {
                    err(
                        &path,
                        format!("a `{}` event needs `robot`, the robot's index", other.name()),
                    );
                    ok = false;
                }
                if other == EventKind::Remove && step == Some(0) {
                    err(
                        &format!("{path}.t"),
                        "a robot removed at t = 0 was never in the world: leave it out of [[robots]]".into(),
                    );
                    ok = false;
                }
            }
            None => {}
        }
        if let Some(r) = e.robot
            && r < 0
        {
            err(
                &format!("{path}.robot"),
                format!("must be a robot index (0 or more), got {r}"),
            );
            ok = false;
        }
        if let (true, Some(step), Some(kind)) = (ok, step, kind) {
            parsed.push(Parsed { k, step, kind });
        }
    }
    // Time order; the sort is stable, so file order among events of one step.
    parsed.sort_by_key(|p| p.step);
    let n0 = robots.len();
    let total = n0 + parsed.iter().filter(|p| p.kind == EventKind::Add).count();
    // The `add` event (index into `parsed`) of each robot added, by its index - n0.
    let added_by: Vec<usize> = (0..parsed.len())
        .filter(|&q| parsed[q].kind == EventKind::Add)
        .collect();
    let mut state: Vec<Presence> = vec![Presence::Here(None); n0];
    let mut sites = Vec::new();
    let mut same_step = AddedAtStep {
        step: 0,
        grid: ApartGrid::new(2.0 * raw.radius),
    };
    for p in &parsed {
        let (k, e) = (p.k, &raw.events[p.k]);
        let path = format!("events[{k}]");
        let at = |step: u64| (step as f64 * dt * 1e9).round() / 1e9; // as crate::sim::time_at
        let robot = if p.kind == EventKind::Add {
            let next = state.len();
            if let Some(r) = e.robot
                && r as u128 != next as u128
            {
                err(
                    &format!("{path}.robot"),
                    format!("the robot this event adds is robot {next} (the next index in time order), not {r}"),
                );
                continue;
            }
            state.push(Presence::Here(None));
            next
        } else {
            let Some(r) = e.robot else { continue };
            let r = r as u128;
            if r >= total as u128 {
                err(
                    &format!("{path}.robot"),
                    format!("no robot {r}: the scenario has robots 0 to {}", total.saturating_sub(1)),
                );
                continue;
            }
            let r = r as usize;
            if r >= state.len() {
                let add = &parsed[added_by[r - n0]];
                err(
                    &format!("{path}.robot"),
                    format!(
                        "robot {r} is not in the world yet at t = {} s: it is added at events[{}] (t = {} s)",
                        at(p.step),
                        add.k,
                        at(add.step)
                    ),
                );
                continue;
            }
            match (state[r], p.kind) {
                (Presence::Removed(first), _) => {
                    err(
                        &format!("{path}.robot"),
                        format!("robot {r} was removed at events[{first}]; an event on a removed robot is not allowed"),
                    );
                    continue;
                }
                (Presence::Here(Some(first)), EventKind::Fail) => {
                    err(
                        &format!("{path}.robot"),
                        format!("robot {r} already fails at events[{first}]; a robot fails once"),
                    );
                    continue;
                }
                (Presence::Here(_), EventKind::Fail) => state[r] = Presence::Here(Some(k)),
                (Presence::Here(_), _) => state[r] = Presence::Removed(k),
            }
            r
        };
        let body = (p.kind == EventKind::Add).then(|| {
            let pos = e.position.unwrap_or_default();
            AddedRobot {
                position: Vector2::new(pos[0], pos[1]),
                velocity: e
                    .velocity
                    .map(|v| Vector2::new(v[0], v[1]))
                    .unwrap_or_else(Vector2::zeros),
                mass: raw.mass,
                radius: raw.radius,
            }
        });
        if let Some(b) = &body {
            same_step.clear_unless(p.step);
            // A robot that overlaps one of its step stays out of the grid (ApartGrid).
            if !added_overlaps(robot, b, k, &same_step, &out.events, raw.obstacles, &mut err) {
                same_step.grid.insert(b.position, out.events.len());
            }
        }
        out.events.push(Event {
            step: p.step,
            t: at(p.step),
            kind: p.kind,
            robot: robot as u32,
            body,
        });
        sites.push(src.error_at(&format!("{path}.position"), String::new()));
    }
    sites
}

/// The robots added at one step, kept apart ([`ApartGrid`]), and that step.
struct AddedAtStep {
    step: u64,
    /// Indices into the events built so far.
    grid: ApartGrid,
}

impl AddedAtStep {
    /// Forgets the robots of an earlier step.
    fn clear_unless(&mut self, step: u64) {
        if step != self.step {
            self.grid.clear();
            self.step = step;
        }
    }

    /// The events that add a robot near `p`, latest first.
    fn near(&self, p: Vector2<f64>) -> Vec<usize> {
        let mut found: Vec<usize> = self.grid.near(p).collect();
        found.sort_unstable_by(|a, b| b.cmp(a));
        found
    }
}

/// The overlaps of the robot `robot` that `events[k]` adds which can be decided
/// before the run: with an obstacle (they stand still), or with a robot added
/// at the same step before it (`same_step`, indices into `before`). Whether it
/// overlaps such a robot.
fn added_overlaps(
    robot: usize,
    b: &AddedRobot,
    k: usize,
    same_step: &AddedAtStep,
    before: &[Event],
    obstacles: &[Obstacle],
    err: &mut impl FnMut(&str, String),
) -> bool {
    let path = format!("events[{k}].position");
    let p = b.position;
    for (o, ob) in obstacles.iter().enumerate() {
        let d = ob.surface(p).distance;
        if d < b.radius {
            err(
                &path,
                format!(
                    "robot {robot} added at ({}, {}) would overlap obstacles[{o}] (surface distance {d:.3} m, radius {})",
                    p.x, p.y, b.radius
                ),
            );
        }
    }
    let mut overlaps = false;
    for e in same_step.near(p).into_iter().map(|i| &before[i]) {
        if let Some(other) = &e.body {
            let d = (other.position - p).norm();
            if d < other.radius + b.radius {
                overlaps = true;
                err(
                    &path,
                    format!(
                        "robot {robot} added at ({}, {}) would overlap robot {}, added at the same time at ({}, {}): centres {d:.3} m apart, radii sum {}",
                        p.x,
                        p.y,
                        e.robot,
                        other.position.x,
                        other.position.y,
                        other.radius + b.radius
                    ),
                );
            }
        }
    }
    overlaps
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector2;

    use crate::model::{EventKind, SensingErrors};
    use crate::scenario::Scenario;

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
        // unknown kind
        let e = error("[[events]]\nt = 1.0\nkind = \"explode\"\nrobot = 1\n");
        assert!(
            e.contains("events[0].kind") && e.contains("allowed: fail, remove, add"),
            "{e}"
        );
    }

    /// `[[events]]` tables from (t, kind, extra lines).
    fn events(list: &[(f64, &str, &str)]) -> String {
        list.iter()
            .map(|(t, kind, extra)| format!("[[events]]\nt = {t:?}\nkind = \"{kind}\"\n{extra}"))
            .collect()
    }

    #[test]
    fn remove_and_add_parse_in_time_order_with_the_next_index() {
        // Two robots at t = 0: the adds are robots 2 (t = 1) and 3 (t = 3), numbered in
        // time order, not file order; robot 3 is removed at t = 4, robot 0 at t = 2.
        let s = parse(&events(&[
            (3.0, "add", "position = [50.0, 50.0]\nvelocity = [1.0, -1.0]\n"),
            (4.0, "remove", "robot = 3\n"),
            (1.0, "add", "position = [-50.0, 0.0]\nrobot = 2\n"),
            (2.0, "remove", "robot = 0\n"),
        ]))
        .unwrap();
        let ev = &s.imperfect.events;
        let got: Vec<(u64, EventKind, u32)> = ev.iter().map(|e| (e.step, e.kind, e.robot)).collect();
        assert_eq!(
            got,
            [
                (100, EventKind::Add, 2),
                (200, EventKind::Remove, 0),
                (300, EventKind::Add, 3),
                (400, EventKind::Remove, 3)
            ]
        );
        let b = ev[2].body.unwrap();
        assert_eq!(
            (b.position, b.velocity),
            (Vector2::new(50.0, 50.0), Vector2::new(1.0, -1.0))
        );
        assert_eq!((b.mass, b.radius), (1.0, 1.0));
        assert_eq!(ev[0].body.unwrap().velocity, Vector2::zeros());
        assert!(ev[1].body.is_none());
        assert_eq!(s.total_robots(), 4);
        assert!(s.imperfect.changes_presence());
        // Each event's `position` field, located for the run's own errors (the add at
        // t = 3 is events[0], its `position` on line 15 of the file).
        assert_eq!(s.event_sites.len(), 4);
        assert_eq!(
            (s.event_sites[2].line, s.event_sites[2].field.as_str()),
            (15, "events[0].position")
        );
    }

    #[test]
    fn bad_remove_and_add_events_are_located() {
        let bad = |list: &[(f64, &str, &str)]| error(&events(list));
        // add without a position: the event's table
        let e = bad(&[(1.0, "add", "")]);
        assert!(
            e.contains("t.toml:12:1")
                && e.contains("field `events[0]`")
                && e.contains("needs the new robot's `position`"),
            "{e}"
        );
        // a position on a remove
        let e = bad(&[(1.0, "remove", "robot = 0\nposition = [1.0, 1.0]\n")]);
        assert!(
            e.contains("events[0].position") && e.contains("only an `add` event"),
            "{e}"
        );
        // remove without a robot
        let e = bad(&[(1.0, "remove", "")]);
        assert!(e.contains("field `events[0]`") && e.contains("needs `robot`"), "{e}");
        // at t = 0
        let e = bad(&[(0.0, "add", "position = [100.0, 0.0]\n")]);
        assert!(e.contains("events[0].t") && e.contains("list it in [[robots]]"), "{e}");
        let e = bad(&[(0.0, "remove", "robot = 1\n")]);
        assert!(e.contains("events[0].t") && e.contains("never in the world"), "{e}");
        // off the step grid
        let e = bad(&[(1.005, "add", "position = [100.0, 0.0]\n")]);
        assert!(e.contains("events[0].t") && e.contains("whole number"), "{e}");
        // removed twice: the second (in time order) is located
        let e = bad(&[(2.0, "remove", "robot = 1\n"), (1.0, "remove", "robot = 1\n")]);
        assert!(
            e.contains("t.toml:15:9") && e.contains("events[0].robot") && e.contains("removed at events[1]"),
            "{e}"
        );
        // an event on a removed robot
        let e = bad(&[(1.0, "remove", "robot = 1\n"), (2.0, "fail", "robot = 1\n")]);
        assert!(
            e.contains("events[1].robot") && e.contains("event on a removed robot"),
            "{e}"
        );
        // removed (or failed) before it was added
        let e = bad(&[
            (1.0, "remove", "robot = 2\n"),
            (2.0, "add", "position = [100.0, 0.0]\n"),
        ]);
        assert!(
            e.contains("events[0].robot")
                && e.contains("not in the world yet at t = 1 s: it is added at events[1] (t = 2 s)"),
            "{e}"
        );
        let e = bad(&[(2.0, "fail", "robot = 2\n"), (2.0, "add", "position = [100.0, 0.0]\n")]);
        assert!(
            e.contains("events[0].robot") && e.contains("not in the world yet"),
            "{e}"
        );
        // an unknown robot: 2 robots and one add make robots 0 to 2
        let e = bad(&[
            (1.0, "add", "position = [100.0, 0.0]\n"),
            (2.0, "remove", "robot = 3\n"),
        ]);
        assert!(
            e.contains("events[1].robot") && e.contains("no robot 3: the scenario has robots 0 to 2"),
            "{e}"
        );
        // an add that names another index than the next
        let e = bad(&[(1.0, "add", "position = [100.0, 0.0]\nrobot = 5\n")]);
        assert!(
            e.contains("events[0].robot") && e.contains("is robot 2 (the next index"),
            "{e}"
        );
        // two adds of one step that overlap each other
        let e = bad(&[
            (1.0, "add", "position = [100.0, 0.0]\n"),
            (1.0, "add", "position = [101.5, 0.0]\n"),
        ]);
        assert!(
            e.contains("events[1].position") && e.contains("robot 3 added at (101.5, 0) would overlap robot 2"),
            "{e}"
        );
        // a non-finite position
        let e = bad(&[(1.0, "add", "position = [nan, 0.0]\n")]);
        assert!(e.contains("events[0].position") && e.contains("finite"), "{e}");
    }

    #[test]
    fn an_added_robot_overlapping_an_obstacle_is_refused_before_the_run() {
        let obstacle = "[[obstacles]]\nshape = \"circle\"\ncenter = [100.0, 0.0]\nradius = 2.0\n";
        let e = error(&format!(
            "{obstacle}{}",
            events(&[(1.0, "add", "position = [102.5, 0.0]\n")])
        ));
        assert!(
            e.contains("events[0].position")
                && e.contains(
                    "robot 2 added at (102.5, 0) would overlap obstacles[0] (surface distance 0.500 m, radius 1)"
                ),
            "{e}"
        );
        // 3.5 m from the centre: clear
        parse(&format!(
            "{obstacle}{}",
            events(&[(1.0, "add", "position = [103.5, 0.0]\n")])
        ))
        .unwrap();
    }
}
