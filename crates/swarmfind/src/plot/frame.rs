//! One instant of a run drawn as RGB pixels: the frames of a learning
//! environment's `render()` and of an animation. Robots are discs at their true
//! size (at least [`MIN_ROBOT_PX`] pixels), coloured by membership; links join
//! neighbours; obstacles are grey; the target is a red ring.

use nalgebra::Vector2;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::geometry::{bounds, outline};
use crate::scenario::Obstacle;

/// A member robot.
pub const MEMBER: RGBColor = RGBColor(31, 119, 180);
/// A free robot.
pub const FREE: RGBColor = RGBColor(255, 127, 14);
/// The target.
pub const TARGET: RGBColor = RGBColor(214, 39, 40);
/// A link between neighbours.
pub const LINK: RGBColor = RGBColor(190, 190, 190);
/// An obstacle.
pub const OBSTACLE: RGBColor = RGBColor(120, 120, 120);
/// The background.
pub const BACKGROUND: RGBColor = WHITE;
/// The smallest robot radius drawn, pixels, so that a large swarm stays visible.
pub const MIN_ROBOT_PX: f64 = 1.5;

/// What a frame shows.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Robot centres, m.
    pub positions: &'a [Vector2<f64>],
    /// Robot radii, m (one per robot).
    pub radii: &'a [f64],
    /// Membership flags.
    pub members: &'a [bool],
    /// Which robots are in the world (none: all of them).
    pub present: Option<&'a [bool]>,
    /// Neighbour pairs to join with a line.
    pub links: &'a [(u32, u32)],
    /// The target's position, m.
    pub target: Vector2<f64>,
    /// The obstacles.
    pub obstacles: &'a [Obstacle],
}

/// The rectangle of the world a frame shows, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Lower-left corner.
    pub min: Vector2<f64>,
    /// Upper-right corner.
    pub max: Vector2<f64>,
}

impl View {
    /// The smallest rectangle that holds the frame's robots, target and
    /// obstacles, with a margin of 5% of its size (at least 5 m) on every side.
    pub fn fit(frame: &Frame) -> View {
        let mut points: Vec<[f64; 2]> = frame.positions.iter().map(|p| [p.x, p.y]).collect();
        points.push([frame.target.x, frame.target.y]);
        View::around(points, frame.obstacles)
    }

    /// The smallest rectangle that holds `points` and `obstacles`, with the
    /// margin of [`View::fit`].
    pub fn around(mut points: Vec<[f64; 2]>, obstacles: &[Obstacle]) -> View {
        for o in obstacles {
            let (lo, hi) = o.aabb();
            points.extend([[lo.x, lo.y], [hi.x, hi.y]]);
        }
        let (lo, hi) = bounds(&points).unwrap_or(([0.0, 0.0], [1.0, 1.0]));
        let margin = (0.05 * (hi[0] - lo[0]).max(hi[1] - lo[1])).max(5.0);
        View {
            min: Vector2::new(lo[0] - margin, lo[1] - margin),
            max: Vector2::new(hi[0] + margin, hi[1] + margin),
        }
    }
}

/// World to pixel: the view scaled to fit the image, centred, y up.
#[derive(Debug, Clone, Copy)]
pub struct Pixels {
    scale: f64,
    origin: Vector2<f64>,
    offset: (f64, f64),
    height: f64,
}

impl Pixels {
    /// The mapping of `view` onto an image `width` x `height` pixels.
    pub fn new(view: View, width: u32, height: u32) -> Self {
        let size = view.max - view.min;
        let (w, h) = (f64::from(width), f64::from(height));
        let scale = (w / size.x.max(f64::MIN_POSITIVE)).min(h / size.y.max(f64::MIN_POSITIVE));
        Pixels {
            scale,
            origin: view.min,
            offset: ((w - size.x * scale) / 2.0, (h - size.y * scale) / 2.0),
            height: h,
        }
    }

    /// The pixel (column, row) of a point, with row 0 at the top.
    pub fn of(&self, p: Vector2<f64>) -> (f64, f64) {
        let d = (p - self.origin) * self.scale;
        (self.offset.0 + d.x, self.height - (self.offset.1 + d.y))
    }

    fn at(&self, p: Vector2<f64>) -> (i32, i32) {
        let (x, y) = self.of(p);
        (clamp_px(x), clamp_px(y))
    }

    /// A length, m, in pixels.
    pub fn length(&self, m: f64) -> f64 {
        m * self.scale
    }
}

/// A pixel coordinate that stays in i32 however far off the image it is.
fn clamp_px(x: f64) -> i32 {
    x.round().clamp(-1e6, 1e6) as i32
}

/// Draws `frame` within `view` as `width` x `height` RGB pixels, row by row from
/// the top (`3 * width * height` bytes).
pub fn draw(frame: &Frame, view: View, width: u32, height: u32) -> Result<Vec<u8>> {
    if width == 0 || height == 0 || u64::from(width) * u64::from(height) > 1 << 28 {
        return Err(Error::plot(
            "frame",
            format!("a frame of {width} x {height} pixels: each side must be 1 or more, the whole at most 2^28 pixels"),
        ));
    }
    let mut rgb = vec![0u8; 3 * width as usize * height as usize];
    paint(frame, view, width, height, &mut rgb).map_err(|e| Error::plot("frame", e.to_string()))?;
    Ok(rgb)
}

fn paint(frame: &Frame, view: View, width: u32, height: u32, rgb: &mut [u8]) -> super::style::DrawResult {
    let px = Pixels::new(view, width, height);
    let root = BitMapBackend::with_buffer(rgb, (width, height)).into_drawing_area();
    root.fill(&BACKGROUND)?;
    for o in frame.obstacles {
        let ring: Vec<(i32, i32)> = outline(&o.shape)
            .iter()
            .map(|p| px.at(Vector2::new(p[0], p[1])))
            .collect();
        root.draw(&Polygon::new(ring, OBSTACLE.filled()))?;
    }
    let here = |i: usize| frame.present.is_none_or(|p| p.get(i).copied().unwrap_or(false));
    for &(a, b) in frame.links {
        let (a, b) = (a as usize, b as usize);
        if a < frame.positions.len() && b < frame.positions.len() && here(a) && here(b) {
            let ends = vec![px.at(frame.positions[a]), px.at(frame.positions[b])];
            root.draw(&PathElement::new(ends, LINK.stroke_width(1)))?;
        }
    }
    for (i, p) in frame.positions.iter().enumerate() {
        if !(here(i) && p.x.is_finite() && p.y.is_finite()) {
            continue;
        }
        let r = px.length(frame.radii.get(i).copied().unwrap_or(1.0)).max(MIN_ROBOT_PX);
        let colour = if frame.members.get(i).copied().unwrap_or(false) {
            MEMBER
        } else {
            FREE
        };
        root.draw(&Circle::new(px.at(*p), clamp_px(r), colour.filled()))?;
    }
    let t = px.at(frame.target);
    let tr = clamp_px(px.length(2.0).max(4.0));
    root.draw(&Circle::new(t, tr, TARGET.stroke_width(2)))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ObstacleShape;

    fn pixel(rgb: &[u8], width: u32, (x, y): (f64, f64)) -> RGBColor {
        let k = 3 * (y.round() as usize * width as usize + x.round() as usize);
        RGBColor(rgb[k], rgb[k + 1], rgb[k + 2])
    }

    #[test]
    fn robots_are_drawn_where_the_mapping_puts_them_in_their_colours() {
        let positions = [
            Vector2::new(0.0, 0.0),
            Vector2::new(40.0, 10.0),
            Vector2::new(-30.0, 25.0),
        ];
        let obstacle = Obstacle::new(ObstacleShape::Circle {
            center: Vector2::new(10.0, 40.0),
            radius: 5.0,
        })
        .unwrap();
        let frame = Frame {
            positions: &positions,
            radii: &[1.0; 3],
            members: &[true, false, true],
            present: None,
            links: &[(0, 1)],
            target: Vector2::new(0.0, -30.0),
            obstacles: std::slice::from_ref(&obstacle),
        };
        let view = View::fit(&frame);
        // the margin is 5 m: 70 x 75 m of robots, target and obstacle, plus 10 m.
        assert_eq!(view.min, Vector2::new(-35.0, -35.0));
        assert_eq!(view.max, Vector2::new(45.0, 50.0));
        let (w, h) = (320, 240);
        let rgb = draw(&frame, view, w, h).unwrap();
        assert_eq!(rgb.len(), 3 * 320 * 240);
        let px = Pixels::new(view, w, h);
        // scale = min(320 / 80, 240 / 85) px/m; robot 0 sits at the view's (35, 35) m.
        let s = 240.0 / 85.0;
        let (x0, y0) = px.of(positions[0]);
        assert!((x0 - ((320.0 - 80.0 * s) / 2.0 + 35.0 * s)).abs() < 1e-9);
        assert!((y0 - (240.0 - 35.0 * s)).abs() < 1e-9);
        for (i, colour) in [(0, MEMBER), (1, FREE), (2, MEMBER)] {
            assert_eq!(pixel(&rgb, w, px.of(positions[i])), colour, "robot {i}");
        }
        assert_eq!(pixel(&rgb, w, px.of(Vector2::new(10.0, 40.0))), OBSTACLE);
        // halfway along the link (drawn anti-aliased: a grey), and far from everything
        let RGBColor(r, g, b) = pixel(&rgb, w, px.of(Vector2::new(20.0, 5.0)));
        assert!(r == g && g == b && (LINK.0..255).contains(&r), "{r} {g} {b}");
        assert_eq!(pixel(&rgb, w, px.of(Vector2::new(-30.0, -25.0))), BACKGROUND);
        assert_eq!(pixel(&rgb, w, (1.0, 1.0)), BACKGROUND);
        // a robot that left the world is not drawn
        let gone = Frame {
            present: Some(&[true, false, true]),
            ..frame
        };
        let rgb = draw(&gone, view, w, h).unwrap();
        assert_eq!(pixel(&rgb, w, px.of(positions[1])), BACKGROUND);
        assert!(draw(&frame, view, 0, 10).is_err());
    }
}
