//! The moving target: where it is and how fast it moves at time t.

use nalgebra::Vector2;

use crate::control::TargetState;
use serde::{Deserialize, Serialize};

/// A target trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Target {
    /// `p_t = p0 + velocity * t` (the paper's runs).
    Linear {
        /// Position at t = 0, m.
        p0: Vector2<f64>,
        /// Constant velocity, m/s.
        velocity: Vector2<f64>,
    },
    /// Straight segments through `points` at constant `speed`.
    Waypoints {
        /// At least two points, no two consecutive equal.
        points: Vec<Vector2<f64>>,
        /// m/s.
        speed: f64,
        /// After the last point, go back to the first and round again (else stop there).
        #[serde(rename = "loop")]
        looped: bool,
    },
    /// Uniform motion on a circle, counter-clockwise for a positive `angular_speed`.
    Circle {
        /// m.
        center: Vector2<f64>,
        /// m.
        radius: f64,
        /// rad/s.
        angular_speed: f64,
        /// Angle at t = 0, rad.
        phase: f64,
    },
}

impl Target {
    /// The target's state at time `t` (s).
    pub fn state(&self, t: f64) -> TargetState {
        match self {
            Target::Linear { p0, velocity } => TargetState {
                position: p0 + velocity * t,
                velocity: *velocity,
            },
            Target::Circle {
                center,
                radius,
                angular_speed,
                phase,
            } => {
                let a = phase + angular_speed * t;
                let (s, c) = a.sin_cos();
                TargetState {
                    position: center + Vector2::new(c, s) * *radius,
                    velocity: Vector2::new(-s, c) * (*radius * *angular_speed),
                }
            }
            Target::Waypoints { points, speed, looped } => waypoint_state(points, *speed, *looped, t),
        }
    }
}

fn waypoint_state(points: &[Vector2<f64>], speed: f64, looped: bool, t: f64) -> TargetState {
    let n = points.len();
    let segments = if looped { n } else { n - 1 };
    let seg = |k: usize| (points[k], points[(k + 1) % n]);
    let total: f64 = (0..segments).map(|k| (seg(k).1 - seg(k).0).norm()).sum();
    let mut s = speed * t.max(0.0);
    if looped {
        s %= total;
    } else if s >= total {
        return TargetState {
            position: points[n - 1],
            velocity: Vector2::zeros(),
        };
    }
    for k in 0..segments {
        let (a, b) = seg(k);
        let len = (b - a).norm();
        if s <= len || k == segments - 1 {
            let dir = (b - a) / len;
            return TargetState {
                position: a + dir * s.min(len),
                velocity: dir * speed,
            };
        }
        s -= len;
    }
    unreachable!("a validated waypoint path has at least one segment")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_matches_the_paper() {
        let t = Target::Linear {
            p0: Vector2::new(200.0, 480.0),
            velocity: Vector2::new(0.3, -0.2),
        };
        let s = t.state(100.0);
        assert!((s.position - Vector2::new(230.0, 460.0)).norm() < 1e-12);
        assert_eq!(s.velocity, Vector2::new(0.3, -0.2));
    }

    #[test]
    fn waypoints_stop_and_loop() {
        let pts = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(10.0, 0.0),
            Vector2::new(10.0, 10.0),
        ];
        let stop = Target::Waypoints {
            points: pts.clone(),
            speed: 2.0,
            looped: false,
        };
        let s = stop.state(7.5); // 15 m along: 5 m up the second leg
        assert!((s.position - Vector2::new(10.0, 5.0)).norm() < 1e-12);
        assert!((s.velocity - Vector2::new(0.0, 2.0)).norm() < 1e-12);
        let s = stop.state(100.0);
        assert_eq!(s.position, Vector2::new(10.0, 10.0));
        assert_eq!(s.velocity, Vector2::zeros());
        let looped = Target::Waypoints {
            points: pts,
            speed: 2.0,
            looped: true,
        };
        // loop length 10 + 10 + sqrt(200); one full lap later we are back at 15 m
        let lap = (20.0 + 200f64.sqrt()) / 2.0;
        let s = looped.state(7.5 + lap);
        assert!((s.position - Vector2::new(10.0, 5.0)).norm() < 1e-9);
    }

    #[test]
    fn circle_velocity_is_tangent() {
        let t = Target::Circle {
            center: Vector2::new(1.0, 2.0),
            radius: 3.0,
            angular_speed: 0.5,
            phase: 0.0,
        };
        let s = t.state(0.0);
        assert!((s.position - Vector2::new(4.0, 2.0)).norm() < 1e-12);
        assert!((s.velocity - Vector2::new(0.0, 1.5)).norm() < 1e-12);
    }
}
