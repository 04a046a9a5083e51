//! What the rapier backend's files share, below all of them: the conversions
//! between nalgebra and glam at the backend's boundary, and the bodies that a
//! collider's user data names.

use nalgebra::Vector2;
use rapier2d_f64::prelude::Vector;

use crate::backend::Body;

/// The user-data bit of an obstacle's colliders (the low bits: its index).
pub(super) const OBSTACLE_TAG: u128 = 1 << 64;
/// The user-data bit of a sensor collider.
pub(super) const SENSOR_TAG: u128 = 1 << 65;

/// nalgebra to glam, at the backend's boundary.
pub(super) fn to_glam(v: Vector2<f64>) -> Vector {
    Vector::new(v.x, v.y)
}

/// glam to nalgebra, at the backend's boundary.
pub(super) fn from_glam(v: Vector) -> Vector2<f64> {
    Vector2::new(v.x, v.y)
}

/// The body a collider's user data names.
pub(super) fn body_of(user_data: u128) -> Body {
    if user_data & OBSTACLE_TAG != 0 {
        Body::Obstacle(user_data as u32)
    } else {
        Body::Robot(user_data as u32)
    }
}
