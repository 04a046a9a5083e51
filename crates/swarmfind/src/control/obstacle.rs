//! Obstacle avoidance: repulsion from every obstacle within `r_beta`, eqs. 16-19.
//!
//! Eq. 19 is implemented as printed (docs/MODEL.md, "How the paper's print is read", note 2). The distance
//! is from the robot's centre to the obstacle's surface (note 4).

use nalgebra::Vector2;

use super::snapshot::ObstacleHit;
use crate::model::ObstacleParams;

/// The magnitude of `F_i^o` along `n_i^o` (eq. 19): repulsive below `r_beta`,
/// zero at and beyond it.
///
/// A centre on the surface (`d = 0`) or inside the obstacle (`d < 0`) gets the
/// `d = 0` value `k_o ((r_beta+k_delta)/k_delta - 1)(r_beta+k_delta)^2/k_delta^2`,
/// finite, pushing outward.
pub fn magnitude(d: f64, p: &ObstacleParams) -> f64 {
    if d >= p.range {
        return 0.0;
    }
    let q = (p.range + p.offset) / (d.max(0.0) + p.offset);
    p.gain * (q - 1.0) * q * q
}

/// `f_i^o` of eq. 16 for robot i with velocity `v_i`: the sum over its obstacles
/// of `F_i^o` and the damping `-k_iv^o (v_i - v_o)`, with stationary obstacles (`v_o = 0`).
pub fn force(v_i: Vector2<f64>, hits: &[ObstacleHit], p: &ObstacleParams) -> Vector2<f64> {
    let mut f = Vector2::zeros();
    for h in hits {
        f += h.normal * magnitude(h.distance, p) - v_i * p.damping;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    #[test]
    fn eq19_by_hand_around_r_beta() {
        let p = ObstacleParams::default(); // r_beta 30, k 100, k_delta 1
        // d = 10: 100 (31/11 - 1) (31/11)^2
        assert!(close(magnitude(10.0, &p), 1_444.027_047_332_832_8));
        // d = 29.9: 100 (31/30.9 - 1) (31/30.9)^2
        assert!(close(magnitude(29.9, &p), 0.325_722_642_458_669));
        assert_eq!(magnitude(30.0, &p), 0.0);
        assert_eq!(magnitude(31.0, &p), 0.0);
        // d = 0 and inside: 100 * 30 * 31^2
        assert!(close(magnitude(0.0, &p), 2_883_000.0));
        assert_eq!(magnitude(-0.5, &p), magnitude(0.0, &p));
    }

    #[test]
    fn force_sums_hits_with_damping() {
        let p = ObstacleParams {
            damping: 0.5,
            ..ObstacleParams::default()
        };
        let hits = [
            ObstacleHit {
                obstacle: 0,
                distance: 10.0,
                normal: Vector2::new(1.0, 0.0),
            },
            ObstacleHit {
                obstacle: 1,
                distance: 30.0,
                normal: Vector2::new(0.0, 1.0),
            },
        ];
        let v = Vector2::new(2.0, 0.0);
        let f = force(v, &hits, &p);
        // repulsion along +x from the first; none from the second (d = r_beta); damping twice
        let expect = Vector2::new(1_444.027_047_332_832_8 - 1.0 - 1.0, 0.0);
        assert!((f - expect).norm() < 1e-9, "{f}");
    }
}
