//! `swarmfind replay DIR`: one self-contained HTML page, `DIR/replay.html`, that animates
//! a run on a canvas (no network: the page's script and the run's data are embedded).
//!
//! The data are thinned, not changed: at most [`MAX_FRAMES`] recorded instants, and at
//! most [`MAX_POSITIONS`] robot positions in all, always with the first and the last
//! instant (so the last frame shows exactly the final positions of `trajectory.csv`,
//! in `f32`). Positions are embedded as base64 little-endian `Float32Array`s, member
//! flags as bytes. The page interpolates linearly between embedded instants.
//!
//! For tests and scripts the page exposes `window.swarmfindReplay` with `robots`,
//! `drawnRobots`, `frames`, `time`, `seek(t)`, `play()`, `pause()`, `positions()`,
//! `members()`, `draws` (frames drawn so far), `setSpeed(s)` and `benchmark(n)`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::geometry::{bounds, outline, range_ring, spread};
use crate::record::{RunOutput, atomic, is_compare_dir};
use crate::scenario::ObstacleShape;

/// At most this many recorded instants are embedded.
pub const MAX_FRAMES: usize = 2000;
/// At most this many robot positions (robots x instants) are embedded.
pub const MAX_POSITIONS: usize = 3_000_000;
/// At most this many robots get a trail.
pub const MAX_TRAILS: usize = 200;
/// Points on the drawn target path.
const TARGET_PATH_POINTS: usize = 400;

/// The page: HTML, CSS and the player's script; `/*SWARMFIND_DATA*/` is replaced by the run.
const TEMPLATE: &str = include_str!("replay/replay.html");
const PLACEHOLDER: &str = "/*SWARMFIND_DATA*/";

#[derive(Serialize)]
struct Obstacle {
    /// `circle` or `polygon`.
    kind: &'static str,
    /// Circle: centre and radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    circle: Option<[f64; 3]>,
    /// The outline (boxes and polygons; circles too, for convenience).
    outline: Vec<[f32; 2]>,
    /// The `r_beta` range ring.
    ring: Vec<[f32; 2]>,
}

#[derive(Serialize)]
struct Data {
    name: String,
    backend: String,
    robots: usize,
    frames: usize,
    source_frames: usize,
    times: Vec<f64>,
    /// Frame-major `[x, y]` as little-endian f32, base64.
    pos: String,
    /// Frame-major member flags (0/1 bytes), base64.
    member: String,
    target: Vec<[f32; 2]>,
    target_path: Vec<[f32; 2]>,
    obstacles: Vec<Obstacle>,
    r0: f64,
    r_alpha: f64,
    r_beta: f64,
    radius: f64,
    trail_robots: Vec<usize>,
    bounds: [f64; 4],
    /// The unicycle robots (drawn with a heading mark); left out without any.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    unicycles: Vec<usize>,
    /// Frame-major headings (rad) as little-endian f32, base64; left out without unicycles.
    #[serde(skip_serializing_if = "String::is_empty")]
    heading: String,
}

/// Standard base64 (RFC 4648, with padding).
pub(crate) fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn f32s(points: &[[f64; 2]]) -> Vec<[f32; 2]> {
    points.iter().map(|p| [p[0] as f32, p[1] as f32]).collect()
}

fn data(run: &RunOutput) -> Data {
    let tr = &run.trajectory;
    let n = tr.robots;
    let budget = (MAX_POSITIONS / n.max(1)).clamp(2, MAX_FRAMES);
    let frames = spread(tr.frames(), budget);
    let mut pos = Vec::with_capacity(frames.len() * n * 8);
    let mut member = Vec::with_capacity(frames.len() * n);
    for &k in &frames {
        for (p, &m) in tr.frame(k).iter().zip(tr.frame_members(k)) {
            pos.extend_from_slice(&(p[0] as f32).to_le_bytes());
            pos.extend_from_slice(&(p[1] as f32).to_le_bytes());
            member.push(m as u8);
        }
    }
    let unicycles: Vec<usize> = if tr.headings.is_empty() {
        Vec::new()
    } else {
        (0..n)
            .filter(|&i| run.scenario.robots.get(i).is_some_and(|r| r.unicycle.is_some()))
            .collect()
    };
    let mut heading = Vec::new();
    if !unicycles.is_empty() {
        for &k in &frames {
            for h in &tr.headings[k * n..(k + 1) * n] {
                heading.extend_from_slice(&(*h as f32).to_le_bytes());
            }
        }
    }
    let times: Vec<f64> = frames.iter().map(|&k| tr.times[k]).collect();
    let target = |t: f64| {
        let p = run.scenario.target.state(t).position;
        [p.x, p.y]
    };
    let (t0, t1) = (tr.times[0], tr.times[tr.frames() - 1]);
    let target_path: Vec<[f64; 2]> = (0..=TARGET_PATH_POINTS)
        .map(|k| target(t0 + (t1 - t0) * k as f64 / TARGET_PATH_POINTS as f64))
        .collect();
    let rb = run.r_beta();
    let obstacles: Vec<Obstacle> = run
        .scenario
        .obstacles
        .iter()
        .map(|o| Obstacle {
            kind: if matches!(o, ObstacleShape::Circle { .. }) {
                "circle"
            } else {
                "polygon"
            },
            circle: match o {
                ObstacleShape::Circle { center, radius } => Some([center.x, center.y, *radius]),
                _ => None,
            },
            outline: f32s(&outline(o)),
            ring: f32s(&range_ring(o, rb)),
        })
        .collect();
    let rings: Vec<[f64; 2]> = run.scenario.obstacles.iter().flat_map(|o| range_ring(o, rb)).collect();
    let embedded = frames.iter().flat_map(|&k| tr.frame(k).iter());
    let (lo, hi) = bounds(embedded.chain(&target_path).chain(&rings)).unwrap_or(([0.0, 0.0], [1.0, 1.0]));
    let radius = if n > 0 {
        run.scenario.robots.iter().map(|r| r.radius).sum::<f64>() / n as f64
    } else {
        1.0
    };
    Data {
        name: run.scenario.name.clone(),
        backend: run.summary.backend.clone(),
        robots: n,
        frames: frames.len(),
        source_frames: tr.frames(),
        target: f32s(&times.iter().map(|&t| target(t)).collect::<Vec<_>>()),
        times,
        pos: base64(&pos),
        member: base64(&member),
        target_path: f32s(&target_path),
        obstacles,
        r0: run.r0(),
        r_alpha: run.r_alpha(),
        r_beta: rb,
        radius,
        trail_robots: spread(n, MAX_TRAILS),
        bounds: [lo[0], lo[1], hi[0], hi[1]],
        unicycles,
        heading: if heading.is_empty() {
            String::new()
        } else {
            base64(&heading)
        },
    }
}

/// The page for a loaded run.
pub fn page(run: &RunOutput) -> String {
    let json = serde_json::to_string(&data(run)).unwrap_or_default();
    // Inside <script>, `</script>` or `<!--` would end or confuse the element: JSON
    // allows `<` to be written as \u003c, so no `<` reaches the page.
    let json = json.replace('<', "\\u003c");
    let title = run
        .scenario
        .name
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    // The data first: the title may hold any text, the JSON holds no `<`.
    TEMPLATE
        .replacen(PLACEHOLDER, &json, 1)
        .replacen("<!--SWARMFIND_TITLE-->", &title, 1)
}

/// Writes `dir/replay.html` for the run output in `dir` and returns its path.
pub fn write_replay(dir: &Path) -> Result<PathBuf> {
    if is_compare_dir(dir) && !dir.join("trajectory.csv").exists() && !dir.join("trajectory.parquet").exists() {
        return Err(Error::bad_output(
            dir,
            "a `compare` directory holds two runs: replay one of them, e.g. DIR/rapier or DIR/ideal",
        ));
    }
    let run = RunOutput::read(dir)?;
    let path = dir.join("replay.html");
    atomic::write(&path, page(&run).as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(raw.as_bytes()), enc);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
    }

    #[test]
    fn template_has_one_slot() {
        assert_eq!(TEMPLATE.matches(PLACEHOLDER).count(), 1);
        assert_eq!(TEMPLATE.matches("<!--SWARMFIND_TITLE-->").count(), 1);
        assert!(
            !TEMPLATE.contains("http://") && !TEMPLATE.contains("https://"),
            "no network"
        );
    }
}
