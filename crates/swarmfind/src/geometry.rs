//! Geometry shared by the figures and the replay: obstacle outlines and range rings,
//! neighbour pairs of one frame, and the thinning of robots and frames.

use std::collections::HashMap;

use crate::scenario::ObstacleShape;
use crate::scenario::signed_area;

/// Segments of a full circle in an outline.
const CIRCLE_SEGMENTS: usize = 96;

fn circle(center: [f64; 2], r: f64) -> Vec<[f64; 2]> {
    (0..CIRCLE_SEGMENTS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CIRCLE_SEGMENTS as f64;
            [center[0] + r * a.cos(), center[1] + r * a.sin()]
        })
        .collect()
}

/// The corners (or vertices) of a box or polygon, counter-clockwise; `None` for a circle.
pub fn vertices(shape: &ObstacleShape) -> Option<Vec<[f64; 2]>> {
    match shape {
        ObstacleShape::Circle { .. } => None,
        ObstacleShape::Box {
            center,
            half_extents,
            angle,
        } => {
            let (s, c) = angle.sin_cos();
            let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
            Some(
                corners
                    .iter()
                    .map(|(sx, sy)| {
                        let (x, y) = (sx * half_extents.x, sy * half_extents.y);
                        [center.x + c * x - s * y, center.y + s * x + c * y]
                    })
                    .collect(),
            )
        }
        ObstacleShape::Polygon { points } => {
            let mut pts: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
            if signed_area(points) < 0.0 {
                pts.reverse();
            }
            Some(pts)
        }
    }
}

/// The obstacle's boundary as a closed polygon (a circle as a 96-gon), counter-clockwise.
pub fn outline(shape: &ObstacleShape) -> Vec<[f64; 2]> {
    match shape {
        ObstacleShape::Circle { center, radius } => circle([center.x, center.y], *radius),
        _ => vertices(shape).unwrap_or_default(),
    }
}

/// The curve at distance `r` outside the obstacle's surface (the edge of its `r_beta`
/// range: robot centres on it are exactly `r` from the surface), as a closed polygon.
pub fn range_ring(shape: &ObstacleShape, r: f64) -> Vec<[f64; 2]> {
    match shape {
        ObstacleShape::Circle { center, radius } => circle([center.x, center.y], radius + r),
        _ => offset_convex(&vertices(shape).unwrap_or_default(), r),
    }
}

/// The outer offset of a convex counter-clockwise polygon by `r`: each edge pushed out
/// along its normal, joined by circular arcs around the vertices.
pub fn offset_convex(ccw: &[[f64; 2]], r: f64) -> Vec<[f64; 2]> {
    let n = ccw.len();
    let mut out = Vec::new();
    let normal = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy).max(f64::MIN_POSITIVE);
        [dy / len, -dx / len] // outward for a counter-clockwise polygon
    };
    for i in 0..n {
        let (prev, v, next) = (ccw[(i + n - 1) % n], ccw[i], ccw[(i + 1) % n]);
        let (n_in, n_out) = (normal(prev, v), normal(v, next));
        let a0 = n_in[1].atan2(n_in[0]);
        let mut a1 = n_out[1].atan2(n_out[0]);
        while a1 < a0 {
            a1 += std::f64::consts::TAU;
        }
        let steps = (((a1 - a0) / std::f64::consts::TAU) * CIRCLE_SEGMENTS as f64)
            .ceil()
            .max(1.0) as usize;
        for k in 0..=steps {
            let a = a0 + (a1 - a0) * k as f64 / steps as f64;
            out.push([v[0] + r * a.cos(), v[1] + r * a.sin()]);
        }
    }
    out
}

/// Pairs `(i, j)`, `i < j`, of points at most `r` apart, found with a uniform grid of
/// cell `r`, in ascending order; at most `limit` pairs (the second value says whether
/// more were left out).
#[cfg_attr(not(feature = "figures"), allow(dead_code))] // the figures draw it; the replay does not
pub fn pairs_within(points: &[[f64; 2]], r: f64, limit: usize) -> (Vec<(u32, u32)>, bool) {
    let mut out = Vec::new();
    if r.is_nan() || r <= 0.0 || points.len() < 2 {
        return (out, false);
    }
    let cell = |p: [f64; 2]| ((p[0] / r).floor() as i64, (p[1] / r).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<u32>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        grid.entry(cell(*p)).or_default().push(i as u32);
    }
    let r2 = r * r;
    for (i, p) in points.iter().enumerate() {
        let (cx, cy) = cell(*p);
        let mut mine = Vec::new();
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(bucket) = grid.get(&(cx + dx, cy + dy)) {
                    for &j in bucket {
                        if j as usize > i {
                            let q = points[j as usize];
                            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                            if d2 <= r2 {
                                mine.push(j);
                            }
                        }
                    }
                }
            }
        }
        mine.sort_unstable();
        for j in mine {
            if out.len() == limit {
                return (out, true);
            }
            out.push((i as u32, j));
        }
    }
    (out, false)
}

/// At most `k` of `0..n`, evenly spread, always with the first and the last.
pub fn spread(n: usize, k: usize) -> Vec<usize> {
    if n <= k {
        return (0..n).collect();
    }
    if k <= 1 {
        return vec![0; k.min(n)];
    }
    let mut out: Vec<usize> = (0..k)
        .map(|i| ((i as f64) * (n - 1) as f64 / (k - 1) as f64).round() as usize)
        .collect();
    out.dedup();
    out
}

/// Bounds `(min, max)` of points, or `None` for none.
pub fn bounds<'a>(points: impl IntoIterator<Item = &'a [f64; 2]>) -> Option<([f64; 2], [f64; 2])> {
    let mut it = points.into_iter().filter(|p| p[0].is_finite() && p[1].is_finite());
    let first = *it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn rings_are_at_the_range() {
        let b = ObstacleShape::Box {
            center: Vector2::new(10.0, 5.0),
            half_extents: Vector2::new(4.0, 2.0),
            angle: 0.7,
        };
        let o = crate::scenario::Obstacle::new(b.clone()).unwrap();
        for p in range_ring(&b, 30.0) {
            let d = o.surface(Vector2::new(p[0], p[1])).distance;
            assert!((d - 30.0).abs() < 1e-9, "ring point {p:?} at {d}");
        }
        // clockwise polygons are turned around
        let cw = ObstacleShape::Polygon {
            points: vec![Vector2::new(0.0, 0.0), Vector2::new(0.0, 4.0), Vector2::new(4.0, 0.0)],
        };
        let o = crate::scenario::Obstacle::new(cw.clone());
        let ring = range_ring(&cw, 5.0);
        assert!(ring.len() > 3);
        if let Some(o) = o {
            for p in ring {
                assert!((o.surface(Vector2::new(p[0], p[1])).distance - 5.0).abs() < 1e-9);
            }
        }
        let c = ObstacleShape::Circle {
            center: Vector2::new(1.0, 1.0),
            radius: 2.0,
        };
        for p in range_ring(&c, 3.0) {
            assert!(((p[0] - 1.0).hypot(p[1] - 1.0) - 5.0).abs() < 1e-12);
        }
    }

    #[test]
    fn grid_pairs_match_brute_force() {
        let pts: Vec<[f64; 2]> = (0..300)
            .map(|i| {
                let f = i as f64;
                [(f * 37.1) % 200.0 - 50.0, (f * 91.7) % 150.0]
            })
            .collect();
        let (got, cut) = pairs_within(&pts, 12.0, usize::MAX);
        assert!(!cut);
        let mut want = Vec::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                if (pts[i][0] - pts[j][0]).hypot(pts[i][1] - pts[j][1]) <= 12.0 {
                    want.push((i as u32, j as u32));
                }
            }
        }
        assert!(!want.is_empty());
        assert_eq!(got, want);
        let (few, cut) = pairs_within(&pts, 12.0, 3);
        assert!(cut && few.len() == 3);
    }

    #[test]
    fn spread_keeps_ends() {
        assert_eq!(spread(4, 50), vec![0, 1, 2, 3]);
        let s = spread(10_000, 50);
        assert_eq!(s.len(), 50);
        assert_eq!((s[0], s[49]), (0, 9_999));
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }
}
