//! `run.mcap` (cargo feature `mcap`, `record_format = "mcap"`): the run as an
//! [MCAP](https://mcap.dev) file, the log format of ROS 2 and Foxglove, for
//! viewing in Foxglove. One message per topic at every recorded instant (the
//! instants of `trajectory.csv`), its log and publish time the simulated time in
//! nanoseconds, every message JSON with a JSON schema in the file:
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/scene` | `foxglove.SceneUpdate` | robots, target, obstacles and neighbour links, for Foxglove's 3D panel |
//! | `/positions` | `swarmfind.Positions` | `t`, then `robots: [{robot, x, y}]`, m (and `heading`, rad, for unicycles) |
//! | `/velocities` | `swarmfind.Velocities` | `t`, then `robots: [{robot, vx, vy}]`, m/s (and `omega`, rad/s, for unicycles) |
//! | `/membership` | `swarmfind.Membership` | `t`, `members`, then `robots: [{robot, member}]` |
//! | `/metrics` | `swarmfind.Metrics` | a row of `metrics.csv` (null where its cell is empty) |
//! | `/contacts` | `swarmfind.Contacts` | `t`, `total`, then the contacts begun since the previous instant |
//!
//! Robots out of the world under `remove`/`add` events are left out of every
//! topic. Numbers are serde_json's shortest round-trip form, so positions and
//! velocities read back to the bits of `trajectory.csv`'s.
//!
//! `foxglove.SceneUpdate`'s schema is the one Foxglove publishes
//! (`mcap/foxglove.SceneUpdate.json`: `SceneUpdate` of npm's `@foxglove/schemas`
//! 2.1.0, `dist/jsonschema`, MIT, by Foxglove, as `JSON.stringify` writes it); the
//! `swarmfind.*` schemas are this crate's (`mcap/swarmfind.*.json`).
//!
//! [`McapWriter`] is an [`Observer`] of its own: [`OutputFiles`](super::OutputFiles)
//! hands it the run when the format is mcap, and it needs nothing but the file's path.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ::mcap::write::NoSeek;
use ::mcap::{Channel, Message, Schema, WriteOptions, Writer};
use nalgebra::Vector2;
use serde::Serialize;

use super::atomic::AtomicFile;
use super::observer::{End, Observer, View};
use super::step_metrics::Instant;
use crate::backend::Contact;
use crate::error::{Error, Result};
use crate::scenario::{ObstacleShape, Scenario};

/// The published JSON schema of `foxglove.SceneUpdate` (see the module's doc).
pub const SCENE_UPDATE_SCHEMA: &str = include_str!("mcap/foxglove.SceneUpdate.json");
/// The JSON schema of `/positions`.
pub const POSITIONS_SCHEMA: &str = include_str!("mcap/swarmfind.Positions.json");
/// The JSON schema of `/velocities`.
pub const VELOCITIES_SCHEMA: &str = include_str!("mcap/swarmfind.Velocities.json");
/// The JSON schema of `/membership`.
pub const MEMBERSHIP_SCHEMA: &str = include_str!("mcap/swarmfind.Membership.json");
/// The JSON schema of `/metrics`.
pub const METRICS_SCHEMA: &str = include_str!("mcap/swarmfind.Metrics.json");
/// The JSON schema of `/contacts`.
pub const CONTACTS_SCHEMA: &str = include_str!("mcap/swarmfind.Contacts.json");

/// The topics, their schema names and schemas, in the order they are written.
pub const TOPICS: [(&str, &str, &str); 6] = [
    ("/scene", "foxglove.SceneUpdate", SCENE_UPDATE_SCHEMA),
    ("/positions", "swarmfind.Positions", POSITIONS_SCHEMA),
    ("/velocities", "swarmfind.Velocities", VELOCITIES_SCHEMA),
    ("/membership", "swarmfind.Membership", MEMBERSHIP_SCHEMA),
    ("/metrics", "swarmfind.Metrics", METRICS_SCHEMA),
    ("/contacts", "swarmfind.Contacts", CONTACTS_SCHEMA),
];

/// The frame every scene entity is in: the simulation's plane, z up.
pub const FRAME_ID: &str = "world";

// Colours of the scene (RGBA in 0..1).
const MEMBER: Color = Color::rgba(0.18, 0.65, 0.30, 1.0);
const NON_MEMBER: Color = Color::rgba(0.55, 0.55, 0.58, 1.0);
const TARGET: Color = Color::rgba(0.90, 0.20, 0.15, 1.0);
const OBSTACLE: Color = Color::rgba(0.35, 0.30, 0.25, 0.85);
const OUTLINE: Color = Color::rgba(0.15, 0.12, 0.10, 1.0);
const LINK: Color = Color::rgba(0.20, 0.45, 0.85, 0.8);

/// Writes `run.mcap` as a run goes on; the file appears (atomically) when the run ends.
pub struct McapWriter {
    path: PathBuf,
    open: Option<Open>,
}

/// The file while the run goes on.
struct Open {
    out: Out,
    /// The robots' radii, m, added robots included (by index).
    radii: Vec<f64>,
    /// The target's drawn size, m (it has none of its own): a robot's diameter.
    target_size: f64,
    obstacles: Obstacles,
    /// Contacts already written to `/contacts`.
    contacts_written: usize,
}

/// The writer and its channels (apart from what the messages are made of, which
/// they borrow while being written).
struct Out {
    writer: Writer<NoSeek<AtomicFile>>,
    /// Channel of each of [`TOPICS`], in order.
    channels: [Arc<Channel<'static>>; TOPICS.len()],
    sequence: u32,
    buf: Vec<u8>,
}

impl McapWriter {
    /// The MCAP file of a run, at `path` (written from the run's start to its end).
    pub fn new(path: &Path) -> Self {
        McapWriter {
            path: path.to_path_buf(),
            open: None,
        }
    }

    fn err(&self) -> impl Fn(::mcap::McapError) -> Error + '_ {
        move |e| Error::write(&self.path, std::io::Error::other(e))
    }
}

impl Observer for McapWriter {
    fn start(&mut self, scenario: &Scenario) -> Result<()> {
        let file = AtomicFile::create(&self.path)?;
        // With seeking the writer streams a chunk to the file and seeks back to
        // fill in its header; without (NoSeek) it builds each chunk in memory
        // (of about 1 MiB), and the file can stay an AtomicFile, which appears only
        // once complete. No compression: the crate's zstd and lz4 build C libraries.
        let options = WriteOptions::new()
            .compression(None)
            .library(format!("swarmfind {}", env!("CARGO_PKG_VERSION")))
            .disable_seeking(true);
        let mut writer = options.create(NoSeek::new(file)).map_err(self.err())?;
        let metadata = BTreeMap::from([
            ("scenario".to_string(), scenario.name.clone()),
            ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("frame_id".to_string(), FRAME_ID.to_string()),
        ]);
        writer
            .write_metadata(&::mcap::records::Metadata {
                name: "swarmfind".to_string(),
                metadata,
            })
            .map_err(self.err())?;
        let mut channels = Vec::with_capacity(TOPICS.len());
        for (id, (topic, name, schema)) in (1u16..).zip(TOPICS) {
            let schema = Arc::new(Schema {
                id,
                name: name.to_string(),
                encoding: "jsonschema".to_string(),
                data: schema.as_bytes().into(),
            });
            channels.push(Arc::new(Channel {
                id,
                topic: topic.to_string(),
                schema: Some(schema),
                message_encoding: "json".to_string(),
                metadata: BTreeMap::new(),
            }));
        }
        let channels: [Arc<Channel<'static>>; TOPICS.len()] = channels.try_into().expect("one channel per topic");
        let radii: Vec<f64> = scenario
            .robots
            .iter()
            .map(|r| r.radius)
            .chain(scenario.imperfect.added().map(|(_, b)| b.radius))
            .collect();
        let target_size = 2.0 * radii.first().copied().unwrap_or(0.5);
        self.open = Some(Open {
            out: Out {
                writer,
                channels,
                sequence: 0,
                buf: Vec::with_capacity(1 << 16),
            },
            obstacles: Obstacles::new(scenario, target_size),
            radii,
            target_size,
            contacts_written: 0,
        });
        Ok(())
    }

    fn step(&mut self, v: &View) -> Result<()> {
        match (self.open.as_mut(), v.instant) {
            (Some(open), Some(instant)) => open.record(v, instant).map_err(|e| Error::write(&self.path, e)),
            _ => Ok(()),
        }
    }

    fn finish(&mut self, _end: &End) -> Result<()> {
        let Some(mut open) = self.open.take() else {
            return Ok(());
        };
        open.out.writer.finish().map_err(self.err())?;
        open.out.writer.into_inner().into_inner().commit()
    }
}

impl Open {
    /// The messages of one recorded instant.
    fn record(&mut self, v: &View, instant: &Instant) -> std::io::Result<()> {
        let ns = log_time(v.t);
        let stamp = Time::from_ns(ns);
        let present = |i: usize| v.present.is_none_or(|p| p.get(i).copied().unwrap_or(false));
        let n = v.positions.len();

        // /scene
        let spheres: Vec<Shape> = (0..n)
            .filter(|&i| present(i))
            .map(|i| {
                let d = 2.0 * self.radii.get(i).copied().unwrap_or(self.target_size / 2.0);
                Shape {
                    pose: Pose::at(v.positions[i], 0.0),
                    size: Vec3::new(d, d, d),
                    color: if v.members.get(i).copied().unwrap_or(false) {
                        MEMBER
                    } else {
                        NON_MEMBER
                    },
                }
            })
            .collect();
        let links = links(v, &present);
        let s = self.target_size;
        let target = [Shape {
            pose: Pose::at(v.target.position, 0.0),
            size: Vec3::new(s, s, s),
            color: TARGET,
        }];
        let link_lines = [Line {
            kind: LINE_LIST,
            pose: Pose::origin(),
            // Thin in world units, a fifth of a robot's diameter.
            thickness: 0.2 * s,
            scale_invariant: false,
            points: links,
            color: LINK,
            colors: [],
            indices: [],
        }];
        let o = &self.obstacles;
        let entities = [
            Entity::new(stamp, "robots").spheres(&spheres),
            Entity::new(stamp, "target").cubes(&target),
            Entity {
                cubes: &o.cubes,
                cylinders: &o.cylinders,
                lines: &o.lines,
                triangles: &o.triangles,
                ..Entity::new(stamp, "obstacles")
            },
            Entity::new(stamp, "links").lines(&link_lines),
        ];
        let scene = SceneUpdate {
            deletions: [],
            entities: &entities,
        };
        self.out.write(0, ns, &scene)?;

        // /positions, /velocities, /membership
        let ids = || (0..n).filter(|&i| present(i));
        let positions = Robots {
            t: v.t,
            members: None,
            robots: ids()
                .map(|i| Pos {
                    robot: i,
                    x: v.positions[i].x,
                    y: v.positions[i].y,
                    heading: v.headings.get(i).map(|&e| crate::model::unicycle::angle(e)),
                })
                .collect::<Vec<_>>(),
        };
        self.out.write(1, ns, &positions)?;
        let velocities = Robots {
            t: v.t,
            members: None,
            robots: ids()
                .map(|i| Vel {
                    robot: i,
                    vx: v.velocities[i].x,
                    vy: v.velocities[i].y,
                    omega: v.turn_rates.get(i).copied(),
                })
                .collect::<Vec<_>>(),
        };
        self.out.write(2, ns, &velocities)?;
        let flags: Vec<Member> = ids()
            .map(|i| Member {
                robot: i,
                member: v.members.get(i).copied().unwrap_or(false),
            })
            .collect();
        let membership = Robots {
            t: v.t,
            members: Some(flags.iter().filter(|m| m.member).count()),
            robots: flags,
        };
        self.out.write(3, ns, &membership)?;

        // /metrics: as metrics.csv, whose cell is empty where a value is not finite.
        let finite = |x: f64| Some(x).filter(|x| x.is_finite());
        let metrics = MetricsMsg {
            t: instant.t,
            members: instant.members,
            spacing_error: instant.spacing_error.and_then(finite),
            tracking_error: instant.tracking_error,
            min_robot_distance: finite(instant.min_robot_distance),
            min_obstacle_distance: finite(instant.min_obstacle_distance),
        };
        self.out.write(4, ns, &metrics)?;

        // /contacts: those begun since the last instant, as they stand now.
        let new = v.contacts.get(self.contacts_written..).unwrap_or(&[]);
        self.contacts_written = v.contacts.len();
        let contacts = Contacts {
            t: v.t,
            total: v.contacts.len(),
            contacts: new.iter().map(ContactMsg::from).collect(),
        };
        self.out.write(5, ns, &contacts)
    }
}

impl Out {
    /// One message on topic `topic` (an index into [`TOPICS`]) at log time `ns`.
    fn write(&mut self, topic: usize, ns: u64, msg: &impl Serialize) -> std::io::Result<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg)?;
        self.writer
            .write(&Message {
                channel: self.channels[topic].clone(),
                sequence: self.sequence,
                log_time: ns,
                publish_time: ns,
                data: self.buf.as_slice().into(),
            })
            .map_err(std::io::Error::other)?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }
}

/// Simulated time `t` (s) as MCAP's log time, ns (t is never negative; rounded
/// so that `k * dt` lands on its nanosecond).
fn log_time(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// The neighbour links as line-list points: every pair once (a pair that only
/// one robot senses, under imperfect sensing, too).
fn links(v: &View, present: &impl Fn(usize) -> bool) -> Vec<Vec3> {
    let nb = &v.sensing.neighbours;
    let mut points = Vec::new();
    for i in 0..nb.len().min(v.positions.len()) {
        if !present(i) {
            continue;
        }
        for &j in nb.of(i) {
            let j = j as usize;
            let once = i < j || (j < nb.len() && !nb.of(j).contains(&(i as u32)));
            if once && j < v.positions.len() && present(j) {
                points.push(Vec3::flat(v.positions[i]));
                points.push(Vec3::flat(v.positions[j]));
            }
        }
    }
    points
}

/// The obstacles' primitives: the same at every instant, built once.
struct Obstacles {
    cubes: Vec<Shape>,
    cylinders: Vec<Cylinder>,
    lines: Vec<Line>,
    triangles: Vec<Triangles>,
}

impl Obstacles {
    /// Flat prisms of height `height` (m) on the plane: circles as cylinders, boxes
    /// as cubes, polygons as triangle fans with their outline.
    fn new(scenario: &Scenario, height: f64) -> Self {
        let mut o = Obstacles {
            cubes: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
        };
        for ob in &scenario.obstacles {
            match &ob.shape {
                ObstacleShape::Circle { center, radius } => o.cylinders.push(Cylinder {
                    pose: Pose::at(*center, 0.0),
                    size: Vec3::new(2.0 * radius, 2.0 * radius, height),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: OBSTACLE,
                }),
                ObstacleShape::Box {
                    center,
                    half_extents,
                    angle,
                } => o.cubes.push(Shape {
                    pose: Pose::at(*center, *angle),
                    size: Vec3::new(2.0 * half_extents.x, 2.0 * half_extents.y, height),
                    color: OBSTACLE,
                }),
                ObstacleShape::Polygon { points } => {
                    // A convex polygon (the loader checks it) is a fan from its first vertex.
                    let mut fan = Vec::with_capacity(3 * points.len().saturating_sub(2));
                    for k in 1..points.len().saturating_sub(1) {
                        fan.extend([points[0], points[k], points[k + 1]].map(Vec3::flat));
                    }
                    o.triangles.push(Triangles {
                        pose: Pose::origin(),
                        points: fan,
                        color: OBSTACLE,
                        colors: [],
                        indices: [],
                    });
                    o.lines.push(Line {
                        kind: LINE_LOOP,
                        pose: Pose::origin(),
                        thickness: 2.0,
                        scale_invariant: true,
                        points: points.iter().copied().map(Vec3::flat).collect(),
                        color: OUTLINE,
                        colors: [],
                        indices: [],
                    });
                }
            }
        }
        o
    }
}

// The messages, as serde writes them. The foxglove.* types follow the published
// schema field for field (every field is required there, empty lists included).

/// `foxglove.SceneUpdate`.
#[derive(Serialize)]
struct SceneUpdate<'a> {
    deletions: [(); 0],
    entities: &'a [Entity<'a>],
}

/// `foxglove.SceneEntity`.
#[derive(Serialize)]
struct Entity<'a> {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    /// Zero: shown until the next update replaces it (same id).
    lifetime: Time,
    frame_locked: bool,
    metadata: [(); 0],
    arrows: [(); 0],
    cubes: &'a [Shape],
    spheres: &'a [Shape],
    cylinders: &'a [Cylinder],
    lines: &'a [Line],
    triangles: &'a [Triangles],
    texts: [(); 0],
    models: [(); 0],
}

impl<'a> Entity<'a> {
    fn new(timestamp: Time, id: &'static str) -> Self {
        Entity {
            timestamp,
            frame_id: FRAME_ID,
            id,
            lifetime: Time { sec: 0, nsec: 0 },
            frame_locked: false,
            metadata: [],
            arrows: [],
            cubes: &[],
            spheres: &[],
            cylinders: &[],
            lines: &[],
            triangles: &[],
            texts: [],
            models: [],
        }
    }

    fn spheres(self, spheres: &'a [Shape]) -> Self {
        Entity { spheres, ..self }
    }

    fn cubes(self, cubes: &'a [Shape]) -> Self {
        Entity { cubes, ..self }
    }

    fn lines(self, lines: &'a [Line]) -> Self {
        Entity { lines, ..self }
    }
}

/// `time` / `duration`: seconds and nanoseconds.
#[derive(Serialize, Clone, Copy)]
struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    fn from_ns(ns: u64) -> Self {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

impl Vec3 {
    fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3 { x, y, z }
    }

    fn flat(p: Vector2<f64>) -> Self {
        Vec3::new(p.x, p.y, 0.0)
    }
}

#[derive(Serialize, Clone, Copy)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize, Clone, Copy)]
struct Pose {
    position: Vec3,
    orientation: Quaternion,
}

impl Pose {
    /// At `p` on the plane, turned by `angle` (rad) about z.
    fn at(p: Vector2<f64>, angle: f64) -> Self {
        let (s, c) = (angle / 2.0).sin_cos();
        Pose {
            position: Vec3::flat(p),
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: s,
                w: c,
            },
        }
    }

    fn origin() -> Self {
        Pose::at(Vector2::zeros(), 0.0)
    }
}

#[derive(Serialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

impl Color {
    const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Self {
        Color { r, g, b, a }
    }
}

/// `foxglove.SpherePrimitive` and `foxglove.CubePrimitive` (the same fields).
#[derive(Serialize)]
struct Shape {
    pose: Pose,
    size: Vec3,
    color: Color,
}

/// `foxglove.CylinderPrimitive`.
#[derive(Serialize)]
struct Cylinder {
    pose: Pose,
    size: Vec3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

/// `foxglove.LineType`.
const LINE_LOOP: u8 = 1;
const LINE_LIST: u8 = 2;

/// `foxglove.LinePrimitive` (one colour, no indices).
#[derive(Serialize)]
struct Line {
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vec3>,
    color: Color,
    colors: [(); 0],
    indices: [(); 0],
}

/// `foxglove.TriangleListPrimitive` (one colour, no indices).
#[derive(Serialize)]
struct Triangles {
    pose: Pose,
    points: Vec<Vec3>,
    color: Color,
    colors: [(); 0],
    indices: [(); 0],
}

/// `swarmfind.Positions`, `swarmfind.Velocities` and `swarmfind.Membership`.
#[derive(Serialize)]
struct Robots<R> {
    t: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    members: Option<usize>,
    robots: Vec<R>,
}

/// (`heading` only in a scenario with unicycle robots, as trajectory.csv's column.)
#[derive(Serialize)]
struct Pos {
    robot: usize,
    x: f64,
    y: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    heading: Option<f64>,
}

/// (`omega` only in a scenario with unicycle robots, as trajectory.csv's column.)
#[derive(Serialize)]
struct Vel {
    robot: usize,
    vx: f64,
    vy: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    omega: Option<f64>,
}

#[derive(Serialize)]
struct Member {
    robot: usize,
    member: bool,
}

/// `swarmfind.Metrics`.
#[derive(Serialize)]
struct MetricsMsg {
    t: f64,
    members: usize,
    spacing_error: Option<f64>,
    tracking_error: f64,
    min_robot_distance: Option<f64>,
    min_obstacle_distance: Option<f64>,
}

/// `swarmfind.Contacts`.
#[derive(Serialize)]
struct Contacts {
    t: f64,
    total: usize,
    contacts: Vec<ContactMsg>,
}

#[derive(Serialize)]
struct ContactMsg {
    a: String,
    b: String,
    t_start: f64,
    t_end: Option<f64>,
    max_depth: f64,
}

impl From<&Contact> for ContactMsg {
    fn from(c: &Contact) -> Self {
        ContactMsg {
            a: c.a.to_string(),
            b: c.b.to_string(),
            t_start: c.t_start,
            t_end: c.t_end,
            max_depth: c.max_depth,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schemas_are_json_and_name_their_types() {
        for (_, name, schema) in TOPICS {
            let v: serde_json::Value = serde_json::from_str(schema).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(v["title"], name, "{name}");
        }
    }

    #[test]
    fn log_time_is_nanoseconds_and_the_timestamp_splits_it() {
        assert_eq!(log_time(0.0), 0);
        assert_eq!(log_time(0.1 * 3.0), 300_000_000);
        let t = Time::from_ns(log_time(12.5));
        assert_eq!((t.sec, t.nsec), (12, 500_000_000));
    }
}
