//! `[target]`: one table per kind of trajectory.

use serde::Deserialize;

use super::check::Check;
use super::raw::{P2, v};
use crate::scenario::target::Target;

/// The tag of the target table.
#[derive(Deserialize)]
#[serde(rename = "RawTarget")]
struct Tag {
    kind: String,
}

/// `kind = "linear"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinearTable {
    p0: P2,
    #[serde(default)]
    velocity: P2,
}

/// `kind = "waypoints"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointsTable {
    speed: f64,
    points: Vec<P2>,
    #[serde(default, rename = "loop")]
    looped: bool,
}

/// `kind = "circle"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CircleTable {
    center: P2,
    radius: f64,
    angular_speed: f64,
    #[serde(default)]
    phase: f64,
}

/// The keys of every kind.
const KEYS: &[&str] = &[
    "p0",
    "velocity",
    "points",
    "speed",
    "loop",
    "center",
    "radius",
    "angular_speed",
    "phase",
];

/// Reads and checks `[target]`.
pub(super) fn target(c: &mut Check) -> Option<Target> {
    let tag: Tag = c.read("target")?;
    match tag.kind.as_str() {
        "linear" => {
            let t: LinearTable = c.kinded("target", "kind", "a `linear` target", KEYS, &["p0", "velocity"])?;
            (c.point("target.p0", t.p0) & c.point("target.velocity", t.velocity)).then(|| Target::Linear {
                p0: v(t.p0),
                velocity: v(t.velocity),
            })
        }
        "waypoints" => {
            let t: WaypointsTable = c.kinded(
                "target",
                "kind",
                "a `waypoints` target",
                KEYS,
                &["points", "speed", "loop"],
            )?;
            waypoints(t, c)
        }
        "circle" => {
            let t: CircleTable = c.kinded(
                "target",
                "kind",
                "a `circle` target",
                KEYS,
                &["center", "radius", "angular_speed", "phase"],
            )?;
            let ok = c.point("target.center", t.center)
                & c.positive("target.radius", t.radius)
                & c.finite("target.angular_speed", t.angular_speed)
                & c.finite("target.phase", t.phase);
            ok.then(|| Target::Circle {
                center: v(t.center),
                radius: t.radius,
                angular_speed: t.angular_speed,
                phase: t.phase,
            })
        }
        other => {
            c.err(
                "target.kind",
                format!("unknown target kind `{other}`; allowed: linear, waypoints, circle"),
            );
            None
        }
    }
}

fn waypoints(t: WaypointsTable, c: &mut Check) -> Option<Target> {
    let pts = &t.points;
    if !c.positive("target.speed", t.speed) {
        return None;
    }
    if !pts
        .iter()
        .enumerate()
        .all(|(i, p)| c.point(&format!("target.points[{i}]"), *p))
    {
        return None;
    }
    if pts.len() < 2 {
        c.err("target.points", format!("needs at least 2 points, got {}", pts.len()));
        return None;
    }
    let n = pts.len();
    let segs = if t.looped { n } else { n - 1 };
    for k in 0..segs {
        if pts[k] == pts[(k + 1) % n] {
            c.err(
                &format!("target.points[{}]", (k + 1) % n),
                "repeats the point before it: a segment of length zero",
            );
            return None;
        }
    }
    Some(Target::Waypoints {
        points: pts.iter().map(|p| v(*p)).collect(),
        speed: t.speed,
        looped: t.looped,
    })
}
