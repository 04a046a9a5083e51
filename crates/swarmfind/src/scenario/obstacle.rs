//! Obstacles: shapes, and the distance from a robot's centre to their surface (parry queries).
//!
//! This is the only place where obstacle geometry is computed; both backends call
//! [`Obstacle::surface`], so they see the same distances and normals.

use nalgebra::Vector2;
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::{Ball, ConvexPolygon, Cuboid, SharedShape};
use serde::{Deserialize, Serialize};

/// An obstacle's shape, in world coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum ObstacleShape {
    /// A disc.
    Circle {
        /// m.
        center: Vector2<f64>,
        /// m.
        radius: f64,
    },
    /// A rectangle, rotated by `angle` (rad) about its centre.
    Box {
        /// m.
        center: Vector2<f64>,
        /// Half width and half height, m.
        half_extents: Vector2<f64>,
        /// rad.
        angle: f64,
    },
    /// A convex polygon, counter-clockwise.
    Polygon {
        /// Vertices, m.
        points: Vec<Vector2<f64>>,
    },
}

/// The closest point of an obstacle's surface, seen from a robot's centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    /// Distance from the centre to the surface, m; negative when the centre is inside.
    pub distance: f64,
    /// Unit vector from the closest surface point towards the outside (the paper's `n_i^o`,
    /// "from the obstacle to robot i").
    pub normal: Vector2<f64>,
}

/// An obstacle with its parry shape, ready for queries.
#[derive(Clone)]
pub struct Obstacle {
    /// The shape as the scenario gave it.
    pub shape: ObstacleShape,
    parry: SharedShape,
    pose: Pose,
    center: Vector2<f64>,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle").field("shape", &self.shape).finish()
    }
}

fn dv(v: Vector2<f64>) -> Vector {
    Vector::new(v.x, v.y)
}

fn nv(v: Vector) -> Vector2<f64> {
    Vector2::new(v.x, v.y)
}

impl Obstacle {
    /// Builds the parry shape. A polygon must be convex with at least three
    /// non-collinear points, counter-clockwise (see [`ObstacleShape::Polygon`]);
    /// returns `None` if parry rejects it.
    pub fn new(shape: ObstacleShape) -> Option<Self> {
        let (parry, pose, center) = match &shape {
            ObstacleShape::Circle { center, radius } => (
                SharedShape::new(Ball::new(*radius)),
                Pose::from_translation(dv(*center)),
                *center,
            ),
            ObstacleShape::Box {
                center,
                half_extents,
                angle,
            } => (
                SharedShape::new(Cuboid::new(dv(*half_extents))),
                Pose::new(dv(*center), *angle),
                *center,
            ),
            ObstacleShape::Polygon { points } => {
                let c = points.iter().sum::<Vector2<f64>>() / points.len() as f64;
                let local: Vec<Vector> = points.iter().map(|p| dv(p - c)).collect();
                let poly = ConvexPolygon::from_convex_polyline(local)?;
                (SharedShape::new(poly), Pose::from_translation(dv(c)), c)
            }
        };
        Some(Obstacle {
            shape,
            parry,
            pose,
            center,
        })
    }

    /// The parry shape, in the obstacle's local frame.
    pub fn parry_shape(&self) -> &SharedShape {
        &self.parry
    }

    /// The shape grown by `margin` on every side (a disc, a rounded box or a
    /// rounded polygon), in the same local frame as [`Obstacle::parry_shape`]:
    /// it holds exactly the points at most `margin` from the obstacle.
    pub fn dilated(&self, margin: f64) -> SharedShape {
        match &self.shape {
            ObstacleShape::Circle { radius, .. } => SharedShape::ball(radius + margin),
            ObstacleShape::Box { half_extents, .. } => {
                SharedShape::round_cuboid(half_extents.x, half_extents.y, margin)
            }
            ObstacleShape::Polygon { points } => {
                let local = points.iter().map(|p| dv(p - self.center)).collect();
                SharedShape::round_convex_polyline(local, margin).unwrap_or_else(|| self.parry.clone())
            }
        }
    }

    /// The shape's pose in the world.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// A point inside the shape (its centre or vertex centroid).
    pub fn center(&self) -> Vector2<f64> {
        self.center
    }

    /// Axis-aligned bounds `(min, max)` of the shape, m.
    pub fn aabb(&self) -> (Vector2<f64>, Vector2<f64>) {
        let b = self.parry.compute_aabb(&self.pose);
        (nv(b.mins), nv(b.maxs))
    }

    /// Distance and normal from the point `p` to the surface.
    ///
    /// A point exactly on the surface (or at the centre of a circle) has no
    /// direction to the surface; there the normal points from the shape's centre
    /// to `p`, and along +x if they coincide.
    pub fn surface(&self, p: Vector2<f64>) -> SurfaceHit {
        let mut proj = self.parry.project_point(&self.pose, dv(p), false);
        if !proj.point.is_finite() {
            // The centre of a disc projects nowhere in particular: nudge the query.
            proj = self
                .parry
                .project_point(&self.pose, dv(p + Vector2::new(1e-12, 0.0)), false);
        }
        let diff = p - nv(proj.point);
        let dist = diff.norm();
        let outward = if proj.is_inside { -diff } else { diff };
        let normal = if dist > 0.0 {
            outward / dist
        } else {
            let from_center = p - self.center;
            let n = from_center.norm();
            if n > 0.0 { from_center / n } else { Vector2::x() }
        };
        SurfaceHit {
            distance: if proj.is_inside { -dist } else { dist },
            normal,
        }
    }
}

/// Signed area of a closed polygon (positive when counter-clockwise).
pub(crate) fn signed_area(points: &[Vector2<f64>]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        / 2.0
}

/// True when a counter-clockwise polygon turns left (or goes straight) at every vertex.
pub(crate) fn is_convex_ccw(points: &[Vector2<f64>]) -> bool {
    let n = points.len();
    let scale = points.iter().map(|p| p.norm()).fold(1.0, f64::max);
    (0..n).all(|i| {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let (u, w) = (b - a, c - b);
        u.x * w.y - u.y * w.x >= -1e-12 * scale * scale
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_distance_and_normal() {
        let o = Obstacle::new(ObstacleShape::Circle {
            center: Vector2::new(230.0, 150.0),
            radius: 2.0,
        })
        .unwrap();
        let h = o.surface(Vector2::new(240.0, 150.0));
        assert!((h.distance - 8.0).abs() < 1e-12);
        assert!((h.normal - Vector2::new(1.0, 0.0)).norm() < 1e-12);
        let h = o.surface(Vector2::new(231.0, 150.0));
        assert!((h.distance + 1.0).abs() < 1e-12, "inside is negative: {}", h.distance);
        assert!((h.normal - Vector2::new(1.0, 0.0)).norm() < 1e-12, "normal points out");
        let h = o.surface(Vector2::new(230.0, 150.0));
        assert!(h.normal.norm() > 0.99 && h.distance.is_finite());
    }

    #[test]
    fn rotated_box() {
        let o = Obstacle::new(ObstacleShape::Box {
            center: Vector2::new(0.0, 0.0),
            half_extents: Vector2::new(2.0, 1.0),
            angle: std::f64::consts::FRAC_PI_2,
        })
        .unwrap();
        // rotated by 90 degrees: extends 1 in x and 2 in y
        let h = o.surface(Vector2::new(5.0, 0.0));
        assert!((h.distance - 4.0).abs() < 1e-9);
        let h = o.surface(Vector2::new(0.0, 5.0));
        assert!((h.distance - 3.0).abs() < 1e-9);
        assert!((h.normal - Vector2::new(0.0, 1.0)).norm() < 1e-9);
    }

    #[test]
    fn polygon_and_convexity() {
        let tri = vec![Vector2::new(0.0, 0.0), Vector2::new(4.0, 0.0), Vector2::new(0.0, 4.0)];
        assert!(signed_area(&tri) > 0.0 && is_convex_ccw(&tri));
        let o = Obstacle::new(ObstacleShape::Polygon { points: tri }).unwrap();
        let h = o.surface(Vector2::new(2.0, -3.0));
        assert!((h.distance - 3.0).abs() < 1e-9);
        assert!((h.normal - Vector2::new(0.0, -1.0)).norm() < 1e-9);
        let dart = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(4.0, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(0.0, 4.0),
        ];
        assert!(!is_convex_ccw(&dart));
    }
}
