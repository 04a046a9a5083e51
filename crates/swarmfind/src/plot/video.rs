//! A run as an animation (`swarmfind video DIR --out run.gif`): its recorded
//! frames drawn by [`super::frame`] in one fixed view, as an animated GIF (the
//! `gif` crate), or as raw RGB frames for an encoder such as ffmpeg.

use std::path::Path;

use nalgebra::Vector2;

use super::frame::{self, Frame, View};
use crate::error::{Error, Result};
use crate::geometry::{bounds, pairs_within};
use crate::record::RunOutput;
use crate::record::atomic;
use crate::scenario::Obstacle;

/// How an animation is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VideoOptions {
    /// Pixels (default 640 x 480).
    pub size: (u32, u32),
    /// Frames per second of the animation (default 20).
    pub fps: u32,
    /// The most frames drawn (default 600): the recorded instants are thinned
    /// evenly to at most this many, the first and the last kept.
    pub max_frames: usize,
}

impl Default for VideoOptions {
    fn default() -> Self {
        VideoOptions {
            size: (640, 480),
            fps: 20,
            max_frames: 600,
        }
    }
}

/// The most links drawn in one frame.
const MAX_LINKS: usize = 200_000;

/// The recorded instants drawn: at most `max`, evenly spread, the first and last kept.
fn chosen(frames: usize, max: usize) -> Vec<usize> {
    if frames <= max || max < 2 {
        return (0..frames.min(max.max(1))).collect();
    }
    (0..max)
        .map(|k| ((k as f64) * (frames - 1) as f64 / (max - 1) as f64).round() as usize)
        .collect()
}

/// Calls `each` with every chosen frame of `run`, as RGB pixels, in order; all
/// in one view that holds every robot position recorded, the target's path and
/// the obstacles. Returns how many frames were drawn.
pub fn draw_frames(run: &RunOutput, opts: VideoOptions, mut each: impl FnMut(&[u8]) -> Result<()>) -> Result<usize> {
    let traj = &run.trajectory;
    let n = traj.robots;
    let frames = traj.times.len();
    if frames == 0 || n == 0 {
        return Err(Error::bad_output(&run.dir, "the trajectory has no frame to draw"));
    }
    let obstacles: Vec<Obstacle> = run
        .scenario
        .obstacles
        .iter()
        .cloned()
        .filter_map(Obstacle::new)
        .collect();
    let radii: Vec<f64> = run.scenario.robots.iter().map(|r| r.radius).collect();
    let targets: Vec<Vector2<f64>> = traj
        .times
        .iter()
        .map(|&t| run.scenario.target.state(t).position)
        .collect();
    // One view for every frame: every recorded position, the target's path and the obstacles.
    let mut extent: Vec<[f64; 2]> = targets.iter().map(|p| [p.x, p.y]).collect();
    extent.extend(bounds(&traj.positions).into_iter().flat_map(|(lo, hi)| [lo, hi]));
    let view = View::around(extent, &obstacles);
    let r_alpha = run.r_alpha();
    let mut positions = Vec::with_capacity(n);
    let indices = chosen(frames, opts.max_frames);
    for &k in &indices {
        let rows = &traj.positions[k * n..(k + 1) * n];
        positions.clear();
        positions.extend(rows.iter().map(|p| Vector2::new(p[0], p[1])));
        let (links, _) = pairs_within(rows, r_alpha, MAX_LINKS);
        let f = Frame {
            positions: &positions,
            radii: &radii,
            members: &traj.members[k * n..(k + 1) * n],
            present: None,
            links: &links,
            target: targets[k],
            obstacles: &obstacles,
        };
        let rgb = frame::draw(&f, view, opts.size.0, opts.size.1)?;
        each(&rgb)?;
    }
    Ok(indices.len())
}

/// Writes `run` as an animated GIF at `path` (atomically), looping forever.
/// Returns the number of frames.
pub fn write_gif(run: &RunOutput, path: &Path, opts: VideoOptions) -> Result<usize> {
    let (w, h) = opts.size;
    let (gw, gh) = match (u16::try_from(w), u16::try_from(h)) {
        (Ok(a), Ok(b)) => (a, b),
        _ => {
            return Err(Error::plot(
                path,
                format!("a GIF is at most 65535 pixels a side, not {w} x {h}"),
            ));
        }
    };
    let gif_err = |e: gif::EncodingError| Error::plot(path, e.to_string());
    let mut file = atomic::AtomicFile::create(path)?;
    let count = {
        let mut encoder = gif::Encoder::new(&mut file, gw, gh, &[]).map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        // GIF delays are in hundredths of a second.
        let delay = (100 / opts.fps.clamp(1, 100)) as u16;
        draw_frames(run, opts, |rgb| {
            let mut f = gif::Frame::from_rgb_speed(gw, gh, rgb, 10);
            f.delay = delay;
            encoder.write_frame(&f).map_err(gif_err)
        })?
    };
    file.commit()?;
    Ok(count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_thinned_evenly_keeping_the_first_and_the_last() {
        assert_eq!(chosen(5, 600), vec![0, 1, 2, 3, 4]);
        assert_eq!(chosen(11, 3), vec![0, 5, 10]);
        assert_eq!(chosen(101, 5), vec![0, 25, 50, 75, 100]);
        assert_eq!(chosen(7, 1), vec![0]);
    }
}
