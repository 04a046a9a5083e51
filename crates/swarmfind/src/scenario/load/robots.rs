//! `[robot]`, `[[robots]]` and `[[robot_groups]]` (one table per kind of
//! group), and no two robots overlapping at t = 0.

use nalgebra::Vector2;
use serde::Deserialize;

use super::apart::ApartGrid;
use super::check::Check;
use super::raw::{P2, RawScenario, v};
use crate::model::unicycle::{self, Unicycle};
use crate::scenario::generators::{self, Region};
use crate::scenario::spec::RobotInit;

/// The most robots one scenario may hold (about 1 KiB each while running).
pub const MAX_ROBOTS: usize = 4_000_000;

/// The tag of a group table.
#[derive(Deserialize)]
#[serde(rename = "RawGroup")]
struct Tag {
    kind: String,
}

/// `kind = "grid"`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridTable {
    origin: P2,
    spacing: f64,
    rows: i64,
    cols: i64,
    velocity: Option<P2>,
}

/// `kind = "random_disc"`: `count` robots placed at random in a disc.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DiscTable {
    count: i64,
    center: P2,
    radius: f64,
    seed: Option<u64>,
    min_spacing: Option<f64>,
    velocity: Option<P2>,
}

/// `kind = "random_box"`: `count` robots placed at random in a box.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxTable {
    count: i64,
    min: P2,
    max: P2,
    seed: Option<u64>,
    min_spacing: Option<f64>,
    velocity: Option<P2>,
}

/// What the random groups share.
struct Random {
    count: i64,
    seed: Option<u64>,
    min_spacing: Option<f64>,
}

/// The keys of every kind.
const KEYS: &[&str] = &[
    "origin",
    "spacing",
    "rows",
    "cols",
    "center",
    "radius",
    "min",
    "max",
    "count",
    "seed",
    "min_spacing",
    "velocity",
];

/// The robots listed one by one, then those of the groups, each with the field it
/// came from (for the overlap errors).
pub(super) fn robots(raw: &RawScenario, c: &mut Check) -> (Vec<RobotInit>, Vec<String>) {
    let mut robots = Vec::new();
    let mut origin_of: Vec<String> = Vec::new();
    for (i, r) in raw.robots.iter().enumerate() {
        let path = format!("robots[{i}]");
        c.point(&format!("{path}.position"), r.position);
        if let Some(vel) = r.velocity {
            c.point(&format!("{path}.velocity"), vel);
        }
        if let Some(m) = r.mass {
            c.positive(&format!("{path}.mass"), m);
        }
        if let Some(rad) = r.radius {
            c.positive(&format!("{path}.radius"), rad);
        }
        let keys = ModelKeys {
            model: r.model.as_deref(),
            heading: r.heading,
            inertia: r.inertia,
            handle: r.handle,
        };
        let mut robot = RobotInit {
            position: v(r.position),
            velocity: r.velocity.map(v).unwrap_or_else(Vector2::zeros),
            mass: r.mass.unwrap_or(raw.robot.mass),
            radius: r.radius.unwrap_or(raw.robot.radius),
            unicycle: None,
        };
        robot.unicycle = model(&path, &keys, raw, &robot, c);
        robots.push(robot);
        origin_of.push(format!("{path}.position"));
    }
    for g in 0..raw.robot_groups.len() {
        let path = format!("robot_groups[{g}]");
        let Some((points, velocity)) = group(&path, raw.seed, g as u64, raw.robot.radius, robots.len(), c) else {
            continue;
        };
        let vel = velocity.map(v).unwrap_or_else(Vector2::zeros);
        if let Some(gv) = velocity {
            c.point(&format!("{path}.velocity"), gv);
        }
        let mut first = true;
        for p in points {
            let mut robot = RobotInit {
                position: p,
                velocity: vel,
                mass: raw.robot.mass,
                radius: raw.robot.radius,
                unicycle: None,
            };
            // The group's robots share the defaults: check them once.
            robot.unicycle = if first {
                model(&path, &ModelKeys::default(), raw, &robot, c)
            } else {
                robots.last().and_then(|r: &RobotInit| r.unicycle)
            };
            first = false;
            robots.push(robot);
            origin_of.push(path.clone());
        }
    }
    unused_defaults(raw, &robots, c);
    (robots, origin_of)
}

/// A robot's own model keys (none for a group's robots).
#[derive(Default)]
struct ModelKeys<'r> {
    model: Option<&'r str>,
    heading: Option<f64>,
    inertia: Option<f64>,
    handle: Option<f64>,
}

/// The model of the robot at `path`: its own keys, then `[robot]`'s, then the
/// defaults (a point mass; a unicycle's heading 0, the inertia of a uniform
/// disc m r²/2, the hand at its radius). `None` for a point mass.
fn model(path: &str, own: &ModelKeys, raw: &RawScenario, robot: &RobotInit, c: &mut Check) -> Option<Unicycle> {
    let d = &raw.robot;
    let (name, name_path) = match (own.model, d.model.as_deref()) {
        (Some(m), _) => (m, format!("{path}.model")),
        (None, Some(m)) => (m, "robot.model".to_string()),
        (None, None) => ("point", String::new()),
    };
    let unicycle = match name {
        "point" => false,
        "unicycle" => true,
        other => {
            c.err(
                &name_path,
                format!("unknown robot model `{other}`; allowed: point, unicycle"),
            );
            return None;
        }
    };
    if !unicycle {
        for (key, set) in [
            ("heading", own.heading.is_some()),
            ("inertia", own.inertia.is_some()),
            ("handle", own.handle.is_some()),
        ] {
            if set {
                c.err(
                    &format!("{path}.{key}"),
                    format!(
                        "`{key}` is a key of a unicycle robot, and this robot is a point mass; set model = \"unicycle\""
                    ),
                );
            }
        }
        return None;
    }
    let pick = |own: Option<f64>, default: Option<f64>, key: &str| match (own, default) {
        (Some(x), _) => Some((x, format!("{path}.{key}"))),
        (None, Some(x)) => Some((x, format!("robot.{key}"))),
        (None, None) => None,
    };
    let heading = match pick(own.heading, d.heading, "heading") {
        Some((x, at)) => c.finite(&at, x).then_some(x)?,
        None => 0.0,
    };
    let inertia = match pick(own.inertia, d.inertia, "inertia") {
        Some((x, at)) => c.positive(&at, x).then_some(x)?,
        None => robot.mass * robot.radius * robot.radius / 2.0,
    };
    let handle = match pick(own.handle, d.handle, "handle") {
        Some((x, at)) => c.positive(&at, x).then_some(x)?,
        None => robot.radius,
    };
    let u = Unicycle {
        heading,
        inertia,
        handle,
    };
    // No lateral velocity: a unicycle starts moving along its heading, if at all.
    let (vel, e) = (robot.velocity, u.initial_direction());
    let lateral = (vel - unicycle::no_slip(vel, e)).norm();
    if lateral > 1e-9 * (1.0 + vel.norm()) {
        c.err(
            &format!("{path}.velocity"),
            format!(
                "a unicycle cannot move sideways: velocity ({}, {}) is not along its heading {heading} rad (lateral part {lateral:.3e} m/s)",
                vel.x, vel.y
            ),
        );
    }
    Some(u)
}

/// `[robot]`'s unicycle keys when no robot is a unicycle.
fn unused_defaults(raw: &RawScenario, robots: &[RobotInit], c: &mut Check) {
    if robots.iter().any(|r| r.unicycle.is_some()) || raw.robot.model.as_deref() == Some("unicycle") {
        return;
    }
    let d = &raw.robot;
    for (key, set) in [
        ("heading", d.heading.is_some()),
        ("inertia", d.inertia.is_some()),
        ("handle", d.handle.is_some()),
    ] {
        if set {
            c.err(
                &format!("robot.{key}"),
                format!(
                    "`{key}` is a key of unicycle robots, and every robot is a point mass; set model = \"unicycle\""
                ),
            );
        }
    }
}

/// The robots' positions of the group at `path`, and the group's velocity.
fn group(
    path: &str,
    seed: u64,
    index: u64,
    robot_radius: f64,
    already: usize,
    c: &mut Check,
) -> Option<(Vec<Vector2<f64>>, Option<P2>)> {
    let tag: Tag = c.read(path)?;
    let room = MAX_ROBOTS.saturating_sub(already);
    match tag.kind.as_str() {
        "grid" => {
            let allowed = ["kind", "origin", "spacing", "rows", "cols", "velocity"];
            let g: GridTable = c.kinded(path, "kind", "a `grid` group", KEYS, &allowed)?;
            grid(&g, path, robot_radius, room, c).map(|p| (p, g.velocity))
        }
        "random_disc" => {
            let allowed = ["kind", "center", "radius", "count", "seed", "min_spacing", "velocity"];
            let g: DiscTable = c.kinded(path, "kind", "a `random_disc` group", KEYS, &allowed)?;
            let common = Random {
                count: g.count,
                seed: g.seed,
                min_spacing: g.min_spacing,
            };
            let region = |c: &mut Check| {
                (c.point(&format!("{path}.center"), g.center) & c.positive(&format!("{path}.radius"), g.radius)).then(
                    || Region::Disc {
                        center: v(g.center),
                        radius: g.radius,
                    },
                )
            };
            random(&common, region, path, seed, index, robot_radius, room, c).map(|p| (p, g.velocity))
        }
        "random_box" => {
            let allowed = ["kind", "min", "max", "count", "seed", "min_spacing", "velocity"];
            let g: BoxTable = c.kinded(path, "kind", "a `random_box` group", KEYS, &allowed)?;
            let common = Random {
                count: g.count,
                seed: g.seed,
                min_spacing: g.min_spacing,
            };
            let (min, max) = (g.min, g.max);
            let region = |c: &mut Check| {
                if !(c.point(&format!("{path}.min"), min) & c.point(&format!("{path}.max"), max)) {
                    return None;
                }
                if max[0] <= min[0] || max[1] <= min[1] {
                    c.err(&format!("{path}.max"), "must be above and to the right of `min`");
                    return None;
                }
                Some(Region::Box {
                    min: v(min),
                    max: v(max),
                })
            };
            random(&common, region, path, seed, index, robot_radius, room, c).map(|p| (p, g.velocity))
        }
        other => {
            c.err(
                &format!("{path}.kind"),
                format!("unknown group kind `{other}`; allowed: grid, random_disc, random_box"),
            );
            None
        }
    }
}

fn too_many(c: &mut Check, field: &str, n: u128) {
    c.err(
        field,
        format!("this group would make {n} robots; swarmfind holds at most {MAX_ROBOTS} in all"),
    );
}

fn grid(g: &GridTable, path: &str, robot_radius: f64, room: usize, c: &mut Check) -> Option<Vec<Vector2<f64>>> {
    let ok = c.point(&format!("{path}.origin"), g.origin) & c.positive(&format!("{path}.spacing"), g.spacing);
    if g.rows < 1 || g.cols < 1 {
        c.err(
            &format!("{path}.{}", if g.rows < 1 { "rows" } else { "cols" }),
            "must be at least 1",
        );
        return None;
    }
    let n = g.rows as u128 * g.cols as u128;
    if n > room as u128 {
        too_many(c, &format!("{path}.rows"), n);
        return None;
    }
    if ok && g.spacing < 2.0 * robot_radius {
        c.err(
            &format!("{path}.spacing"),
            format!(
                "spacing {} is below two robot radii ({}): the robots would overlap",
                g.spacing,
                2.0 * robot_radius
            ),
        );
        return None;
    }
    ok.then(|| generators::grid(v(g.origin), g.spacing, g.rows as usize, g.cols as usize))
}

/// The points of a random group in the region that `region` checks and builds
/// (`None`: not valid, already reported), checked after the count and spacing.
#[allow(clippy::too_many_arguments)]
fn random(
    g: &Random,
    region: impl FnOnce(&mut Check) -> Option<Region>,
    path: &str,
    seed: u64,
    index: u64,
    robot_radius: f64,
    room: usize,
    c: &mut Check,
) -> Option<Vec<Vector2<f64>>> {
    let count = g.count;
    if count < 1 {
        c.err(&format!("{path}.count"), format!("must be at least 1, got {count}"));
        return None;
    }
    if count as u128 > room as u128 {
        too_many(c, &format!("{path}.count"), count as u128);
        return None;
    }
    let min_spacing = g.min_spacing.unwrap_or(3.0 * robot_radius);
    let ms_path = format!("{path}.min_spacing");
    if !c.positive(&ms_path, min_spacing) {
        return None;
    }
    if min_spacing < 2.0 * robot_radius {
        c.err(
            &ms_path,
            format!(
                "min_spacing {min_spacing} is below two robot radii ({}): robots could overlap",
                2.0 * robot_radius
            ),
        );
        return None;
    }
    let region = region(c)?;
    let bound = region.packing_bound(min_spacing);
    if count as u128 > bound as u128 {
        c.err(
            &format!("{path}.count"),
            format!(
                "{count} robots at least {min_spacing} m apart cannot fit in this region: it holds at most {bound} (a packing bound); refused before placing any"
            ),
        );
        return None;
    }
    let mut rng = generators::rng(seed, g.seed.unwrap_or(index));
    let pts = generators::random(region, count as usize, min_spacing, &mut rng);
    if pts.is_none() {
        let fits = region.area() / (min_spacing * min_spacing);
        c.err(
            &format!("{path}.count"),
            format!("could not place {count} robots at least {min_spacing} m apart in this region (it holds roughly {fits:.0} at that spacing)"),
        );
    }
    pts
}

/// No two robots may overlap at t = 0 ([`ApartGrid`], O(N)).
pub(super) fn overlaps(robots: &[RobotInit], origin_of: &[String], c: &mut Check) {
    let rmax = robots.iter().map(|r| r.radius).fold(0.0, f64::max);
    let mut grid = ApartGrid::new(2.0 * rmax);
    for (i, r) in robots.iter().enumerate() {
        let mut apart = true;
        for j in grid.near(r.position) {
            let d = (robots[j].position - r.position).norm();
            if d < r.radius + robots[j].radius {
                apart = false;
                c.err(
                    &origin_of[i],
                    format!(
                        "robot {i} at ({}, {}) overlaps robot {j} at ({}, {}): centres {d:.3} m apart, radii sum {}",
                        r.position.x,
                        r.position.y,
                        robots[j].position.x,
                        robots[j].position.y,
                        r.radius + robots[j].radius
                    ),
                );
            }
        }
        if apart {
            grid.insert(r.position, i);
        }
    }
}
