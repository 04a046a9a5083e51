//! The sensing semantics both backends share: who is a neighbour, which obstacle
//! is seen, who touches whom. Backends differ only in how they find candidates.

use nalgebra::Vector2;

use crate::control::ObstacleHit;
use crate::record::contacts::Body;
use crate::scenario::Obstacle;

/// Eq. 2: robot j is a neighbour of robot i when their centres are at most `r_alpha` apart.
#[inline]
pub fn is_neighbour(p_i: Vector2<f64>, p_j: Vector2<f64>, r_alpha: f64) -> bool {
    (p_i - p_j).norm_squared() <= r_alpha * r_alpha
}

/// Eq. 17: obstacle `k` is seen from `p` when its surface is at most `r_beta` away.
#[inline]
pub fn obstacle_hit(obstacle: &Obstacle, k: usize, p: Vector2<f64>, r_beta: f64) -> Option<ObstacleHit> {
    let s = obstacle.surface(p);
    (s.distance <= r_beta).then_some(ObstacleHit {
        obstacle: k as u32,
        distance: s.distance,
        normal: s.normal,
    })
}

/// Bodies that overlap geometrically (the ideal backend's contacts): robot pairs
/// among neighbours closer than their radii sum, and robots closer to an
/// obstacle's surface than their radius. Appends `(a, b, depth)`.
pub fn overlaps(
    positions: &[Vector2<f64>],
    radii: &[f64],
    neighbours: &crate::control::Neighbours,
    obstacles: &crate::control::ObstacleHits,
    out: &mut Vec<(Body, Body, f64)>,
) {
    for i in 0..positions.len() {
        for &j in neighbours.of(i) {
            let j = j as usize;
            if j <= i {
                continue;
            }
            let depth = radii[i] + radii[j] - (positions[i] - positions[j]).norm();
            if depth > 0.0 {
                out.push((Body::Robot(i as u32), Body::Robot(j as u32), depth));
            }
        }
        for h in obstacles.of(i) {
            let depth = radii[i] - h.distance;
            if depth > 0.0 {
                out.push((Body::Robot(i as u32), Body::Obstacle(h.obstacle), depth));
            }
        }
    }
}
