//! Target tracking: the pull toward the moving target, eqs. 20-21.

use nalgebra::Vector2;

use super::snapshot::TargetState;
use crate::model::TargetParams;

/// `F_i^t` of eq. 21: linear inside `r_tau`, of constant magnitude `k_t` outside.
pub fn field(rel: Vector2<f64>, p: &TargetParams) -> Vector2<f64> {
    let d = rel.norm();
    if d < p.range {
        rel * (-p.gain / p.range)
    } else {
        rel * (-p.gain / d)
    }
}

/// `f_i^t` of eq. 20: the field plus damping on `v_i - v_t`.
pub fn force(p_i: Vector2<f64>, v_i: Vector2<f64>, t: &TargetState, p: &TargetParams) -> Vector2<f64> {
    field(p_i - t.position, p) - (v_i - t.velocity) * p.damping
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq21_inside_and_outside_by_hand() {
        let p = TargetParams::default(); // r_tau 50, k 1.6
        // d = 25 inside: -(1.6/50) (15, 20) = (-0.48, -0.64)
        let f = field(Vector2::new(15.0, 20.0), &p);
        assert!((f - Vector2::new(-0.48, -0.64)).norm() < 1e-12);
        // d = 100 outside: -1.6 (60, 80)/100 = (-0.96, -1.28), magnitude 1.6
        let f = field(Vector2::new(60.0, 80.0), &p);
        assert!((f - Vector2::new(-0.96, -1.28)).norm() < 1e-12);
        // continuous at r_tau, magnitude k_t there
        let a = field(Vector2::new(50.0 - 1e-9, 0.0), &p);
        let b = field(Vector2::new(50.0, 0.0), &p);
        assert!((a - b).norm() < 1e-9 && (b.norm() - 1.6).abs() < 1e-12);
    }

    #[test]
    fn damping_on_relative_velocity() {
        let p = TargetParams::default();
        let t = TargetState {
            position: Vector2::new(0.0, 0.0),
            velocity: Vector2::new(0.3, -0.2),
        };
        let f = force(Vector2::new(0.0, 0.0), Vector2::new(1.3, 0.8), &t, &p);
        assert!((f - Vector2::new(-0.9, -0.9)).norm() < 1e-12);
    }
}
