//! `[[obstacles]]`: one table per shape, the shapes built and checked, and no
//! robot starting inside one.

use nalgebra::Vector2;
use serde::Deserialize;

use super::check::Check;
use super::raw::{P2, v};
use crate::scenario::obstacle::{Obstacle, ObstacleShape, is_convex_ccw, signed_area};
use crate::scenario::spec::RobotInit;

/// The tag of an obstacle table.
#[derive(Deserialize)]
#[serde(rename = "RawObstacle")]
struct Tag {
    shape: String,
}

/// `shape = "circle"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CircleTable {
    center: P2,
    radius: f64,
}

/// `shape = "box"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxTable {
    center: P2,
    half_extents: P2,
    #[serde(default)]
    angle: f64,
}

/// `shape = "polygon"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PolygonTable {
    points: Vec<P2>,
}

/// The keys of every shape.
const KEYS: &[&str] = &["center", "radius", "half_extents", "angle", "points"];

/// Reads and builds the obstacle at `path` (`obstacles[k]`).
pub(super) fn obstacle(path: &str, c: &mut Check) -> Option<Obstacle> {
    let tag: Tag = c.read(path)?;
    let shape = match tag.shape.as_str() {
        "circle" => {
            let t: CircleTable = c.kinded(path, "shape", "a circle", KEYS, &["center", "radius"])?;
            (c.point(&format!("{path}.center"), t.center) & c.positive(&format!("{path}.radius"), t.radius)).then(
                || ObstacleShape::Circle {
                    center: v(t.center),
                    radius: t.radius,
                },
            )?
        }
        "box" => {
            let t: BoxTable = c.kinded(path, "shape", "a box", KEYS, &["center", "half_extents", "angle"])?;
            let hp = format!("{path}.half_extents");
            let ok = c.point(&format!("{path}.center"), t.center)
                & c.positive(&hp, t.half_extents[0])
                & c.positive(&hp, t.half_extents[1])
                & c.finite(&format!("{path}.angle"), t.angle);
            ok.then(|| ObstacleShape::Box {
                center: v(t.center),
                half_extents: v(t.half_extents),
                angle: t.angle,
            })?
        }
        "polygon" => {
            let t: PolygonTable = c.kinded(path, "shape", "a polygon", KEYS, &["points"])?;
            polygon(&t.points, path, c)?
        }
        other => {
            c.err(
                &format!("{path}.shape"),
                format!("unknown obstacle shape `{other}`; allowed: circle, box, polygon"),
            );
            return None;
        }
    };
    let ob = Obstacle::new(shape);
    if ob.is_none() {
        c.err(path, "parry could not build this shape");
    }
    ob
}

/// A convex polygon, counter-clockwise, from points in either winding.
fn polygon(pts: &[P2], path: &str, c: &mut Check) -> Option<ObstacleShape> {
    let pp = format!("{path}.points");
    if !pts.iter().enumerate().all(|(i, p)| c.point(&format!("{pp}[{i}]"), *p)) {
        return None;
    }
    if pts.len() < 3 {
        c.err(&pp, format!("a polygon needs at least 3 points, got {}", pts.len()));
        return None;
    }
    let mut points: Vec<Vector2<f64>> = pts.iter().map(|p| v(*p)).collect();
    let area = signed_area(&points);
    let scale = points.iter().map(|p| p.norm_squared()).fold(1.0, f64::max);
    if area.abs() <= 1e-12 * scale {
        c.err(&pp, "the polygon has no area (its points are collinear)");
        return None;
    }
    if area < 0.0 {
        points.reverse();
    }
    if !is_convex_ccw(&points) {
        c.err(
            &pp,
            "the polygon is not convex (or its points are not in order around it); split it into convex pieces",
        );
        return None;
    }
    Some(ObstacleShape::Polygon { points })
}

/// No robot may start inside (or touching) an obstacle.
pub(super) fn inside_obstacles(robots: &[RobotInit], origin_of: &[String], obstacles: &[Obstacle], c: &mut Check) {
    // Every robot that overlaps is reported; a flood of them is cut to the
    // first few and a count where the errors are gathered (InputErrors::in_file_order).
    for (k, o) in obstacles.iter().enumerate() {
        let (lo, hi) = o.aabb();
        for (i, r) in robots.iter().enumerate() {
            let p = r.position;
            if p.x < lo.x - r.radius || p.y < lo.y - r.radius || p.x > hi.x + r.radius || p.y > hi.y + r.radius {
                continue;
            }
            let hit = o.surface(p);
            if hit.distance < r.radius {
                let how = if hit.distance < 0.0 {
                    "starts inside"
                } else {
                    "starts touching"
                };
                c.err(
                    &origin_of[i],
                    format!(
                        "robot {i} at ({}, {}) {how} obstacles[{k}] (surface distance {:.3} m, radius {})",
                        p.x, p.y, hit.distance, r.radius
                    ),
                );
            }
        }
    }
}
