//! The rapier backend's alternative sensing: sensor colliders (a ball of radius
//! `r_alpha/2 + margin` per robot, each obstacle grown by `r_beta + margin`) in
//! their own collision groups, whose intersection pairs in the narrow phase are
//! the candidates (measured slower than the BVH lists: docs/PERFORMANCE.md).

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use super::convert::body_of;
use crate::backend::Body;
use crate::backend::sensing::{fill_obstacle_rows, neighbour_distance_sq};
use crate::control::Sensing;
use crate::scenario::Obstacle;

/// Extra reach of the sensor colliders, m: the intersection graph is one step
/// old, so it holds every neighbour while no robot moves further than this in a step.
pub(super) const SENSOR_MARGIN: f64 = 1.0;

/// Reused space of the sensor sensing.
#[derive(Debug, Default)]
pub(super) struct SensorScratch {
    pairs: Vec<(u32, u32)>,
    hit_pairs: Vec<(u32, u32)>,
    cursor: Vec<u32>,
}

/// The neighbour and obstacle sets from the intersection pairs of the sensor
/// colliders of `world`, filtered by the exact tests at the positions `pos`.
pub(super) fn sense(
    world: &PhysicsWorld,
    pos: &[Vector2<f64>],
    obstacles: &[Obstacle],
    (r_alpha, r_beta): (f64, f64),
    scratch: &mut SensorScratch,
    out: &mut Sensing,
) {
    scratch.pairs.clear();
    scratch.hit_pairs.clear();
    let colliders = &world.colliders;
    let mut closest = f64::INFINITY;
    for (a, b, intersecting) in world.narrow_phase.intersection_pairs() {
        if !intersecting {
            continue;
        }
        let (Some(a), Some(b)) = (colliders.get(a), colliders.get(b)) else {
            continue;
        };
        match (body_of(a.user_data), body_of(b.user_data)) {
            (Body::Robot(i), Body::Robot(j)) => {
                if let Some(d2) = neighbour_distance_sq(pos[i as usize], pos[j as usize], r_alpha) {
                    scratch.pairs.push((i, j));
                    closest = closest.min(d2);
                }
            }
            (Body::Robot(i), Body::Obstacle(k)) | (Body::Obstacle(k), Body::Robot(i)) => {
                scratch.hit_pairs.push((i, k));
            }
            _ => {}
        }
    }
    out.closest_pair_sq = closest;
    out.neighbours
        .fill_from_pairs(pos.len(), &scratch.pairs, &mut scratch.cursor);
    scratch.hit_pairs.sort_unstable();
    fill_obstacle_rows(obstacles, pos, &scratch.hit_pairs, r_beta, &mut out.obstacles);
}
