//! Reading a scenario file: TOML and serde for the shape, then validation with
//! every error located at a file, line, column and field.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Vector2;
use rand::Rng;
use serde::Deserialize;

use super::generators::{self, Region};
use super::obstacle::{Obstacle, ObstacleShape, is_convex_ccw, signed_area};
use super::source::SourceMap;
use super::spec::{RobotInit, Scenario};
use super::target::Target;
use crate::control::membership::MembershipKind;
use crate::control::params::{Bound, Params};
use crate::error::{Error, InputError, InputErrors, Result};

/// The most robots one scenario may hold (about 1 KiB each while running).
pub const MAX_ROBOTS: usize = 4_000_000;

type P2 = [f64; 2];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    duration: f64,
    #[serde(default = "default_dt")]
    dt: f64,
    #[serde(default = "default_substeps")]
    substeps: i64,
    #[serde(default = "default_record_every")]
    record_every: f64,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    initial_jitter: f64,
    #[serde(default)]
    require_no_contact: bool,
    #[serde(default)]
    robot: RawRobotDefaults,
    #[serde(default)]
    robots: Vec<RawRobot>,
    #[serde(default)]
    robot_groups: Vec<RawGroup>,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
    target: RawTarget,
    #[serde(default)]
    params: Params,
    #[serde(default)]
    membership: RawMembership,
}

fn default_dt() -> f64 {
    0.01
}
fn default_substeps() -> i64 {
    4
}
fn default_record_every() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobotDefaults {
    #[serde(default = "one")]
    mass: f64,
    #[serde(default = "one")]
    radius: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for RawRobotDefaults {
    fn default() -> Self {
        RawRobotDefaults { mass: 1.0, radius: 1.0 }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    position: P2,
    velocity: Option<P2>,
    mass: Option<f64>,
    radius: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawGroup {
    kind: String,
    origin: Option<P2>,
    spacing: Option<f64>,
    rows: Option<i64>,
    cols: Option<i64>,
    center: Option<P2>,
    radius: Option<f64>,
    min: Option<P2>,
    max: Option<P2>,
    count: Option<i64>,
    seed: Option<u64>,
    min_spacing: Option<f64>,
    velocity: Option<P2>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    shape: String,
    center: Option<P2>,
    radius: Option<f64>,
    half_extents: Option<P2>,
    angle: Option<f64>,
    points: Option<Vec<P2>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    kind: String,
    p0: Option<P2>,
    velocity: Option<P2>,
    points: Option<Vec<P2>>,
    speed: Option<f64>,
    #[serde(rename = "loop")]
    looped: Option<bool>,
    center: Option<P2>,
    radius: Option<f64>,
    angular_speed: Option<f64>,
    phase: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMembership {
    #[serde(default)]
    rule: MembershipKind,
}

fn v(p: P2) -> Vector2<f64> {
    Vector2::new(p[0], p[1])
}

/// Collects located errors while validating.
struct Check<'s, 'a> {
    src: &'s SourceMap<'a>,
    errors: Vec<InputError>,
}

impl Check<'_, '_> {
    fn err(&mut self, path: &str, message: impl Into<String>) {
        let e = self.src.error_at(path, message);
        self.errors.push(e);
    }

    fn finite(&mut self, path: &str, x: f64) -> bool {
        if x.is_finite() {
            true
        } else {
            self.err(path, format!("must be a finite number, got {x}"));
            false
        }
    }

    fn positive(&mut self, path: &str, x: f64) -> bool {
        if !self.finite(path, x) {
            return false;
        }
        if x > 0.0 {
            true
        } else {
            self.err(path, format!("must be positive (> 0), got {x}"));
            false
        }
    }

    fn non_negative(&mut self, path: &str, x: f64) -> bool {
        if !self.finite(path, x) {
            return false;
        }
        if x >= 0.0 {
            true
        } else {
            self.err(path, format!("must be zero or positive, got {x}"));
            false
        }
    }

    fn point(&mut self, path: &str, p: P2) -> bool {
        self.finite(path, p[0]) && self.finite(path, p[1])
    }

    fn need<T: Copy>(&mut self, table: &str, key: &str, kind: &str, x: Option<T>) -> Option<T> {
        if x.is_none() {
            self.err(table, format!("{kind} needs the key `{key}`"));
        }
        x
    }

    /// Rejects keys that belong to another kind of the same table.
    fn only(&mut self, table: &str, kind: &str, present: &[(&str, bool)], allowed: &[&str]) {
        for (key, there) in present {
            if *there && !allowed.contains(key) {
                let span = self.src.key_span(table, key).unwrap_or_else(|| self.src.span_of(table));
                let e = self.src.error_span(
                    span,
                    &format!("{table}.{key}"),
                    format!("`{key}` is not a key of {kind}; allowed: {}", allowed.join(", ")),
                );
                self.errors.push(e);
            }
        }
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let mut s = Scenario::from_toml(&text, &path.display().to_string())?;
        s.source = Some(path.to_path_buf());
        if s.name.is_empty() {
            s.name = path
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        Ok(s)
    }

    /// Parses and validates scenario text; `file` names it in error messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Scenario> {
        let src = SourceMap::parse(file, text).map_err(Error::input)?;
        let raw = RawScenario::deserialize(toml::de::Deserializer::from(src.document()))
            .map_err(|e| Error::input(src.serde_error(&e)))?;
        let mut check = Check {
            src: &src,
            errors: Vec::new(),
        };
        let scenario = build(raw, &mut check);
        let mut errors = check.errors;
        if errors.is_empty()
            && let Some(s) = scenario
        {
            return Ok(s);
        }
        errors.sort_by_key(|e| (e.line, e.column));
        errors.dedup();
        Err(Error::Input(InputErrors(errors)))
    }
}

fn build(raw: RawScenario, c: &mut Check) -> Option<Scenario> {
    let mut warnings = Vec::new();
    let mut ok = c.positive("duration", raw.duration);
    ok &= c.positive("dt", raw.dt);
    if ok {
        if raw.dt > raw.duration {
            c.err(
                "dt",
                format!("dt = {} is longer than the duration {}", raw.dt, raw.duration),
            );
        }
        let steps = raw.duration / raw.dt;
        if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) {
            c.err(
                "duration",
                format!(
                    "must be a whole number of steps of dt = {}; {} / {} = {steps}",
                    raw.dt, raw.duration, raw.dt
                ),
            );
        }
        if raw.duration / raw.dt > 1e12 {
            c.err("duration", "more than 10^12 steps".to_string());
        }
    }
    if !(1..=1000).contains(&raw.substeps) {
        c.err(
            "substeps",
            format!("must be a whole number from 1 to 1000, got {}", raw.substeps),
        );
    }
    if c.positive("record_every", raw.record_every) && raw.dt > 0.0 {
        let k = raw.record_every / raw.dt;
        if k.round() < 1.0 || (k - k.round()).abs() > 1e-6 * k.max(1.0) {
            c.err(
                "record_every",
                format!("must be a whole multiple of dt = {}, got {}", raw.dt, raw.record_every),
            );
        }
    }
    c.non_negative("initial_jitter", raw.initial_jitter);

    // Parameters.
    for (path, x, bound) in raw.params.numeric() {
        let good = match bound {
            Bound::Positive => c.positive(path, x),
            Bound::NonNegative => c.non_negative(path, x),
        };
        if good && x == 0.0 && (path.ends_with("gain") || path.ends_with(".k1") || path.ends_with(".k3")) {
            warnings.push(format!("{path} = 0 switches that force term off"));
        }
    }
    let link = &raw.params.link;
    if link.desired_distance >= link.range && link.range.is_finite() {
        c.err(
            "params.link.desired_distance",
            format!(
                "r0 = {} must be smaller than the neighbourhood radius r_alpha = params.link.range = {}",
                link.desired_distance, link.range
            ),
        );
    }

    // The strongest value of each field must be a number: the d = 0 limits of eqs. 15
    // and 19 and the slopes of eqs. 10 and 21 (finite gains can still overflow f64 there).
    if c.errors.is_empty() {
        let p = &raw.params;
        let link0 = crate::control::link::magnitude(0.0, &p.link);
        let obst0 = crate::control::obstacle::magnitude(0.0, &p.obstacle);
        let checks = [
            (
                "params.link.k2",
                link0,
                "the d = 0 limit of eq. 15, k1 ((r0+k2)/k2 - 1) ((r0+k2)/k2)^2",
            ),
            (
                "params.obstacle.offset",
                obst0,
                "the d = 0 value of eq. 19, k_o ((r_beta+k_delta)/k_delta - 1) ((r_beta+k_delta)/k_delta)^2",
            ),
            (
                "params.vap.range",
                2.0 * p.vap.gain / p.vap.range,
                "the VAP slope 2 k_vap / r_delta",
            ),
            (
                "params.target.range",
                p.target.gain / p.target.range,
                "the target slope k_t / r_tau",
            ),
        ];
        for (path, x, what) in checks {
            if !(x.is_finite() && x < 1e150) {
                c.err(
                    path,
                    format!(
                        "{what} is {x:e}, beyond what a simulation can hold (at most 1e150); choose gentler parameters"
                    ),
                );
            }
        }
    }

    // Robots.
    let mass_ok = c.positive("robot.mass", raw.robot.mass);
    let radius_ok = c.positive("robot.radius", raw.robot.radius);
    let mut robots = Vec::new();
    let mut origin_of: Vec<String> = Vec::new(); // the field each robot came from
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
        robots.push(RobotInit {
            position: v(r.position),
            velocity: r.velocity.map(v).unwrap_or_else(Vector2::zeros),
            mass: r.mass.unwrap_or(raw.robot.mass),
            radius: r.radius.unwrap_or(raw.robot.radius),
        });
        origin_of.push(format!("{path}.position"));
    }
    for (g, group) in raw.robot_groups.iter().enumerate() {
        let path = format!("robot_groups[{g}]");
        let Some(points) = group_points(group, &path, raw.seed, g as u64, raw.robot.radius, robots.len(), c) else {
            continue;
        };
        let vel = group.velocity.map(v).unwrap_or_else(Vector2::zeros);
        if let Some(gv) = group.velocity {
            c.point(&format!("{path}.velocity"), gv);
        }
        for p in points {
            robots.push(RobotInit {
                position: p,
                velocity: vel,
                mass: raw.robot.mass,
                radius: raw.robot.radius,
            });
            origin_of.push(path.clone());
        }
    }
    if robots.len() < 2 && c.errors.is_empty() {
        c.err(
            "robots",
            format!("a swarm needs at least 2 robots, this scenario has {}", robots.len()),
        );
    }
    if robots.len() > MAX_ROBOTS {
        c.err(
            "robot_groups",
            format!("{} robots in all; swarmfind holds at most {MAX_ROBOTS}", robots.len()),
        );
        return None;
    }
    if raw.initial_jitter > 0.0 && raw.initial_jitter.is_finite() {
        let mut rng = generators::rng(raw.seed, u64::MAX);
        for r in &mut robots {
            let j = raw.initial_jitter;
            r.position += Vector2::new(rng.random_range(-j..=j), rng.random_range(-j..=j));
        }
    }

    // Obstacles.
    let mut obstacles = Vec::new();
    for (k, o) in raw.obstacles.iter().enumerate() {
        if let Some(ob) = obstacle(o, &format!("obstacles[{k}]"), c) {
            obstacles.push(ob);
        }
    }

    let target = target(&raw.target, c);

    if !c.errors.is_empty() || !mass_ok || !radius_ok {
        return None;
    }
    overlaps(&robots, &origin_of, c);
    inside_obstacles(&robots, &origin_of, &obstacles, &raw.obstacles, c);
    // The list lives as long as the run: give back what growing it left over.
    robots.shrink_to_fit();

    let mut s = Scenario {
        name: raw.name.unwrap_or_default(),
        source: None,
        duration: raw.duration,
        dt: raw.dt,
        substeps: raw.substeps as u32,
        record_every: raw.record_every,
        seed: raw.seed,
        initial_jitter: raw.initial_jitter,
        require_no_contact: raw.require_no_contact,
        robots,
        obstacles,
        target: target?,
        params: raw.params,
        membership: raw.membership.rule,
        warnings,
    };
    if c.errors.is_empty()
        && let Some(w) = super::stability::analyse(&s).warning()
    {
        s.warnings.push(w);
    }
    Some(s)
}

#[allow(clippy::too_many_arguments)]
fn group_points(
    g: &RawGroup,
    path: &str,
    seed: u64,
    index: u64,
    robot_radius: f64,
    already: usize,
    c: &mut Check,
) -> Option<Vec<Vector2<f64>>> {
    let present = [
        ("origin", g.origin.is_some()),
        ("spacing", g.spacing.is_some()),
        ("rows", g.rows.is_some()),
        ("cols", g.cols.is_some()),
        ("center", g.center.is_some()),
        ("radius", g.radius.is_some()),
        ("min", g.min.is_some()),
        ("max", g.max.is_some()),
        ("count", g.count.is_some()),
        ("seed", g.seed.is_some()),
        ("min_spacing", g.min_spacing.is_some()),
        ("velocity", g.velocity.is_some()),
    ];
    let room = MAX_ROBOTS.saturating_sub(already);
    let too_many = |c: &mut Check, field: &str, n: u128| {
        c.err(
            field,
            format!("this group would make {n} robots; swarmfind holds at most {MAX_ROBOTS} in all"),
        );
    };
    match g.kind.as_str() {
        "grid" => {
            c.only(
                path,
                "a `grid` group",
                &present,
                &["kind", "origin", "spacing", "rows", "cols", "velocity"],
            );
            let origin = c.need(path, "origin", "a `grid` group", g.origin)?;
            let spacing = c.need(path, "spacing", "a `grid` group", g.spacing)?;
            let rows = c.need(path, "rows", "a `grid` group", g.rows)?;
            let cols = c.need(path, "cols", "a `grid` group", g.cols)?;
            let ok = c.point(&format!("{path}.origin"), origin) & c.positive(&format!("{path}.spacing"), spacing);
            if rows < 1 || cols < 1 {
                c.err(
                    &format!("{path}.{}", if rows < 1 { "rows" } else { "cols" }),
                    "must be at least 1",
                );
                return None;
            }
            let n = rows as u128 * cols as u128;
            if n > room as u128 {
                too_many(c, &format!("{path}.rows"), n);
                return None;
            }
            if ok && spacing < 2.0 * robot_radius {
                c.err(
                    &format!("{path}.spacing"),
                    format!(
                        "spacing {spacing} is below two robot radii ({}): the robots would overlap",
                        2.0 * robot_radius
                    ),
                );
                return None;
            }
            ok.then(|| generators::grid(v(origin), spacing, rows as usize, cols as usize))
        }
        "random_disc" | "random_box" => {
            let disc = g.kind == "random_disc";
            let kind = if disc {
                "a `random_disc` group"
            } else {
                "a `random_box` group"
            };
            let allowed: &[&str] = if disc {
                &["kind", "center", "radius", "count", "seed", "min_spacing", "velocity"]
            } else {
                &["kind", "min", "max", "count", "seed", "min_spacing", "velocity"]
            };
            c.only(path, kind, &present, allowed);
            let count = c.need(path, "count", kind, g.count)?;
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
            let region = if disc {
                let center = c.need(path, "center", kind, g.center)?;
                let radius = c.need(path, "radius", kind, g.radius)?;
                if !(c.point(&format!("{path}.center"), center) & c.positive(&format!("{path}.radius"), radius)) {
                    return None;
                }
                Region::Disc {
                    center: v(center),
                    radius,
                }
            } else {
                let min = c.need(path, "min", kind, g.min)?;
                let max = c.need(path, "max", kind, g.max)?;
                if !(c.point(&format!("{path}.min"), min) & c.point(&format!("{path}.max"), max)) {
                    return None;
                }
                if max[0] <= min[0] || max[1] <= min[1] {
                    c.err(&format!("{path}.max"), "must be above and to the right of `min`");
                    return None;
                }
                Region::Box {
                    min: v(min),
                    max: v(max),
                }
            };
            let bound = region.packing_bound(min_spacing);
            if count as u128 > bound as u128 {
                c.err(
                    &format!("{path}.count"),
                    format!("{count} robots at least {min_spacing} m apart cannot fit in this region: it holds at most {bound} (a packing bound); refused before placing any"),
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
        other => {
            c.err(
                &format!("{path}.kind"),
                format!("unknown group kind `{other}`; allowed: grid, random_disc, random_box"),
            );
            None
        }
    }
}

fn obstacle(o: &RawObstacle, path: &str, c: &mut Check) -> Option<Obstacle> {
    let present = [
        ("center", o.center.is_some()),
        ("radius", o.radius.is_some()),
        ("half_extents", o.half_extents.is_some()),
        ("angle", o.angle.is_some()),
        ("points", o.points.is_some()),
    ];
    let shape = match o.shape.as_str() {
        "circle" => {
            c.only(path, "a circle", &present, &["center", "radius"]);
            let center = c.need(path, "center", "a circle", o.center)?;
            let radius = c.need(path, "radius", "a circle", o.radius)?;
            (c.point(&format!("{path}.center"), center) & c.positive(&format!("{path}.radius"), radius)).then(|| {
                ObstacleShape::Circle {
                    center: v(center),
                    radius,
                }
            })?
        }
        "box" => {
            c.only(path, "a box", &present, &["center", "half_extents", "angle"]);
            let center = c.need(path, "center", "a box", o.center)?;
            let he = c.need(path, "half_extents", "a box", o.half_extents)?;
            let angle = o.angle.unwrap_or(0.0);
            let hp = format!("{path}.half_extents");
            let ok = c.point(&format!("{path}.center"), center)
                & c.positive(&hp, he[0])
                & c.positive(&hp, he[1])
                & c.finite(&format!("{path}.angle"), angle);
            ok.then(|| ObstacleShape::Box {
                center: v(center),
                half_extents: v(he),
                angle,
            })?
        }
        "polygon" => {
            c.only(path, "a polygon", &present, &["points"]);
            let pts = o.points.as_ref();
            let pts = c
                .need(path, "points", "a polygon", pts.map(|_| ()))
                .and(o.points.as_ref())?;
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
            ObstacleShape::Polygon { points }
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

fn target(t: &RawTarget, c: &mut Check) -> Option<Target> {
    let present = [
        ("p0", t.p0.is_some()),
        ("velocity", t.velocity.is_some()),
        ("points", t.points.is_some()),
        ("speed", t.speed.is_some()),
        ("loop", t.looped.is_some()),
        ("center", t.center.is_some()),
        ("radius", t.radius.is_some()),
        ("angular_speed", t.angular_speed.is_some()),
        ("phase", t.phase.is_some()),
    ];
    match t.kind.as_str() {
        "linear" => {
            c.only("target", "a `linear` target", &present, &["p0", "velocity"]);
            let p0 = c.need("target", "p0", "a `linear` target", t.p0)?;
            let vel = t.velocity.unwrap_or([0.0, 0.0]);
            (c.point("target.p0", p0) & c.point("target.velocity", vel)).then(|| Target::Linear {
                p0: v(p0),
                velocity: v(vel),
            })
        }
        "waypoints" => {
            c.only("target", "a `waypoints` target", &present, &["points", "speed", "loop"]);
            let speed = c.need("target", "speed", "a `waypoints` target", t.speed)?;
            c.need(
                "target",
                "points",
                "a `waypoints` target",
                t.points.as_ref().map(|_| ()),
            )?;
            let pts = t.points.as_ref()?;
            if !c.positive("target.speed", speed) {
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
            let looped = t.looped.unwrap_or(false);
            let n = pts.len();
            let segs = if looped { n } else { n - 1 };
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
                speed,
                looped,
            })
        }
        "circle" => {
            c.only(
                "target",
                "a `circle` target",
                &present,
                &["center", "radius", "angular_speed", "phase"],
            );
            let center = c.need("target", "center", "a `circle` target", t.center)?;
            let radius = c.need("target", "radius", "a `circle` target", t.radius)?;
            let w = c.need("target", "angular_speed", "a `circle` target", t.angular_speed)?;
            let phase = t.phase.unwrap_or(0.0);
            let ok = c.point("target.center", center)
                & c.positive("target.radius", radius)
                & c.finite("target.angular_speed", w)
                & c.finite("target.phase", phase);
            ok.then(|| Target::Circle {
                center: v(center),
                radius,
                angular_speed: w,
                phase,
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

/// No two robots may overlap at t = 0 (hash grid, O(N)).
fn overlaps(robots: &[RobotInit], origin_of: &[String], c: &mut Check) {
    let rmax = robots.iter().map(|r| r.radius).fold(0.0, f64::max);
    let cell = 2.0 * rmax;
    let key = |p: Vector2<f64>| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut reported = 0;
    for (i, r) in robots.iter().enumerate() {
        let (kx, ky) = key(r.position);
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(list) = cells.get(&(kx + dx, ky + dy)) else {
                    continue;
                };
                for &j in list {
                    let d = (robots[j].position - r.position).norm();
                    if d < r.radius + robots[j].radius && reported < 10 {
                        reported += 1;
                        c.err(
                            &origin_of[i],
                            format!(
                                "robot {i} at ({}, {}) overlaps robot {j} at ({}, {}): centres {d:.3} m apart, radii sum {}",
                                r.position.x, r.position.y, robots[j].position.x, robots[j].position.y, r.radius + robots[j].radius
                            ),
                        );
                    }
                }
            }
        }
        cells.entry((kx, ky)).or_default().push(i);
    }
}

/// No robot may start inside (or touching) an obstacle.
fn inside_obstacles(
    robots: &[RobotInit],
    origin_of: &[String],
    obstacles: &[Obstacle],
    raw: &[RawObstacle],
    c: &mut Check,
) {
    let _ = raw;
    let mut reported = 0;
    for (k, o) in obstacles.iter().enumerate() {
        let (lo, hi) = o.aabb();
        for (i, r) in robots.iter().enumerate() {
            let p = r.position;
            if p.x < lo.x - r.radius || p.y < lo.y - r.radius || p.x > hi.x + r.radius || p.y > hi.y + r.radius {
                continue;
            }
            let hit = o.surface(p);
            if hit.distance < r.radius && reported < 10 {
                reported += 1;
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
