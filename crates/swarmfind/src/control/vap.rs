//! Swarm-finding: the pull of free robots toward the virtual attraction point, eqs. 9-12.

use nalgebra::Vector2;

use crate::model::{FarField, VapParams};

/// The VAP (eq. 12) and its velocity: centroid and mean velocity of all N robots.
pub fn vap(positions: &[Vector2<f64>], velocities: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    let n = positions.len().max(1) as f64;
    let mut p = Vector2::zeros();
    let mut v = Vector2::zeros();
    for (pi, vi) in positions.iter().zip(velocities) {
        p += pi;
        v += vi;
    }
    (p / n, v / n)
}

/// [`vap`] over the robots with `present[i]` only (those in the world, under
/// `remove`/`add` events), summed in robot order.
pub fn vap_present(
    positions: &[Vector2<f64>],
    velocities: &[Vector2<f64>],
    present: &[bool],
) -> (Vector2<f64>, Vector2<f64>) {
    let mut n = 0usize;
    let mut p = Vector2::zeros();
    let mut v = Vector2::zeros();
    for ((pi, vi), _) in positions.iter().zip(velocities).zip(present).filter(|(_, on)| **on) {
        p += pi;
        v += vi;
        n += 1;
    }
    let n = n.max(1) as f64;
    (p / n, v / n)
}

/// The gradient field `F_i^vap` of eq. 10 at the offset `rel = p_i - p_vap`.
///
/// Inside `r_delta`: `-2 k / r_delta * rel`. Outside: `-2 k rel / d` (continuous,
/// the default) or `-(r_delta / d) rel` (as printed).
pub fn field(rel: Vector2<f64>, p: &VapParams) -> Vector2<f64> {
    let d = rel.norm();
    if d <= p.range {
        rel * (-2.0 * p.gain / p.range)
    } else {
        match p.far_field {
            FarField::Continuous => rel * (-2.0 * p.gain / d),
            FarField::Printed => rel * (-p.range / d),
        }
    }
}

/// `f_i^vap` of eq. 9 for a free robot: the field plus damping on `v_i - v_vap`.
pub fn force(
    p_i: Vector2<f64>,
    v_i: Vector2<f64>,
    p_vap: Vector2<f64>,
    v_vap: Vector2<f64>,
    params: &VapParams,
) -> Vector2<f64> {
    field(p_i - p_vap, params) - (v_i - v_vap) * params.damping
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(far_field: FarField) -> VapParams {
        VapParams {
            far_field,
            ..VapParams::default()
        }
    }

    #[test]
    fn vap_of_the_present_robots_by_hand() {
        let pos = [Vector2::new(0.0, 0.0), Vector2::new(100.0, 0.0), Vector2::new(4.0, 6.0)];
        let vel = [Vector2::new(1.0, 0.0), Vector2::new(9.0, 9.0), Vector2::new(0.0, 2.0)];
        // Robot 1 absent: the mean of robots 0 and 2.
        let (p, v) = vap_present(&pos, &vel, &[true, false, true]);
        assert_eq!((p, v), (Vector2::new(2.0, 3.0), Vector2::new(0.5, 1.0)));
        // All present: the VAP of eq. 12, to the bit.
        assert_eq!(vap_present(&pos, &vel, &[true; 3]), vap(&pos, &vel));
        // Nobody present: the origin, not NaN.
        assert_eq!(vap_present(&pos, &vel, &[false; 3]).0, Vector2::zeros());
    }

    #[test]
    fn near_field_by_hand() {
        // d = 5 < r_delta = 10: -2 * 2.4 / 10 * (3, 4) = (-1.44, -1.92)
        let f = field(Vector2::new(3.0, 4.0), &params(FarField::Continuous));
        assert!((f - Vector2::new(-1.44, -1.92)).norm() < 1e-12);
        assert_eq!(f, field(Vector2::new(3.0, 4.0), &params(FarField::Printed)));
    }

    #[test]
    fn far_field_both_variants_by_hand() {
        // d = 50: continuous -2 * 2.4 * (30, 40) / 50 = (-2.88, -3.84), magnitude 4.8
        let rel = Vector2::new(30.0, 40.0);
        let f = field(rel, &params(FarField::Continuous));
        assert!((f - Vector2::new(-2.88, -3.84)).norm() < 1e-12);
        // printed: -(10 / 50) * (30, 40) = (-6, -8), magnitude r_delta = 10
        let f = field(rel, &params(FarField::Printed));
        assert!((f - Vector2::new(-6.0, -8.0)).norm() < 1e-12);
    }

    #[test]
    fn continuous_at_r_delta_and_printed_is_not() {
        let p = params(FarField::Continuous);
        let inside = field(Vector2::new(10.0, 0.0), &p);
        let outside = field(Vector2::new(10.0 + 1e-9, 0.0), &p);
        assert!((inside - outside).norm() < 1e-8, "{inside} vs {outside}");
        assert!((inside.norm() - 4.8).abs() < 1e-12);
        let p = params(FarField::Printed);
        let jump = field(Vector2::new(10.0 + 1e-9, 0.0), &p).norm() - field(Vector2::new(10.0, 0.0), &p).norm();
        assert!((jump - 5.2).abs() < 1e-6, "printed jumps from 4.8 to 10: {jump}");
    }

    #[test]
    fn damping_and_centroid() {
        let (pv, vv) = vap(
            &[Vector2::new(0.0, 0.0), Vector2::new(4.0, 0.0), Vector2::new(2.0, 6.0)],
            &[Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0), Vector2::new(2.0, 2.0)],
        );
        assert!((pv - Vector2::new(2.0, 2.0)).norm() < 1e-12);
        assert!((vv - Vector2::new(1.0, 1.0)).norm() < 1e-12);
        // p - p_vap = (0, -2) inside: field (0, 0.96); damping -0.9 * ((1, 0) - (1, 1)) = (0, 0.9)
        let f = force(
            Vector2::new(2.0, 0.0),
            Vector2::new(1.0, 0.0),
            pv,
            vv,
            &VapParams::default(),
        );
        assert!((f - Vector2::new(0.0, 0.96 + 0.9)).norm() < 1e-12);
    }
}
