//! Property tests of the force terms (proptest): finite for finite inputs
//! (d = 0 included), zero beyond their ranges, the link force antisymmetric,
//! repulsive below r0 and attractive up to r_alpha, the target field never
//! stronger than its gain, the obstacle force zero at and beyond r_beta, the VAP
//! field bounded.

use nalgebra::Vector2;
use proptest::prelude::*;
use swarmfind::control::{link, obstacle, target, vap};
use swarmfind::model::{FarField, LinkParams, ObstacleParams, TargetParams, VapParams};

fn link_params() -> impl Strategy<Value = LinkParams> {
    (
        1e-3..1e3f64,
        1e-3..1e3f64,
        0.0..1e4f64,
        1e-3..1e3f64,
        0.0..1e3f64,
        0.0..1e3f64,
    )
        .prop_map(|(r0, extra, k1, k2, k3, damping)| LinkParams {
            desired_distance: r0,
            range: r0 + extra,
            k1,
            k2,
            k3,
            damping,
        })
}

fn obstacle_params() -> impl Strategy<Value = ObstacleParams> {
    (1e-3..1e3f64, 0.0..1e4f64, 1e-3..1e3f64, 0.0..1e3f64).prop_map(|(range, gain, offset, damping)| ObstacleParams {
        range,
        gain,
        offset,
        damping,
    })
}

fn vec2(limit: f64) -> impl Strategy<Value = Vector2<f64>> {
    (-limit..limit, -limit..limit).prop_map(|(x, y)| Vector2::new(x, y))
}

fn finite(v: Vector2<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn link_magnitude_is_finite_and_zero_beyond_r_alpha(p in link_params(), d in 0.0..1e4f64) {
        let m = link::magnitude(d, &p);
        prop_assert!(m.is_finite());
        prop_assert!(link::magnitude(0.0, &p).is_finite());
        if d > p.range {
            prop_assert_eq!(m, 0.0);
        }
        prop_assert_eq!(link::magnitude(p.desired_distance, &p), 0.0);
    }

    #[test]
    fn link_repels_below_r0_and_attracts_up_to_r_alpha(p in link_params(), u in 0.0..1.0f64) {
        let below = p.desired_distance * u; // in [0, r0)
        if below < p.desired_distance && p.k1 > 0.0 {
            prop_assert!(link::magnitude(below, &p) > 0.0, "d = {} < r0 = {}", below, p.desired_distance);
        }
        let above = p.desired_distance + (p.range - p.desired_distance) * (1.0 - u); // in (r0, r_alpha]
        if above > p.desired_distance && above <= p.range && p.k3 > 0.0 {
            prop_assert!(link::magnitude(above, &p) < 0.0, "d = {} in (r0, r_alpha]", above);
        }
    }

    #[test]
    fn link_force_is_antisymmetric_and_finite(
        p in link_params(),
        a in vec2(1e4),
        offset in vec2(50.0),
        va in vec2(1e3),
        vb in vec2(1e3),
        coincide in proptest::bool::weighted(0.1),
    ) {
        let b = if coincide { a } else { a + offset };
        let pos = [a, b];
        let vel = [va, vb];
        let fa = link::force(0, &[1], &pos, &vel, &p);
        let fb = link::force(1, &[0], &pos, &vel, &p);
        prop_assert!(finite(fa) && finite(fb));
        prop_assert_eq!(fa, -fb);
    }

    #[test]
    fn target_field_never_exceeds_its_gain(
        range in 1e-3..1e4f64,
        gain in 0.0..1e4f64,
        rel in vec2(1e6),
        small in vec2(1e-6),
    ) {
        let p = TargetParams { range, gain, damping: 0.9 };
        for r in [rel, small, Vector2::zeros()] {
            let f = target::field(r, &p);
            prop_assert!(finite(f));
            prop_assert!(f.norm() <= gain * (1.0 + 1e-12), "|F| = {} > k_t = {}", f.norm(), gain);
        }
    }

    #[test]
    fn obstacle_force_is_finite_and_zero_at_and_beyond_r_beta(
        p in obstacle_params(),
        d in -10.0..1e4f64,
        beyond in 0.0..1e4f64,
    ) {
        let m = obstacle::magnitude(d, &p);
        prop_assert!(m.is_finite() && m >= 0.0);
        prop_assert!(obstacle::magnitude(0.0, &p).is_finite());
        prop_assert_eq!(obstacle::magnitude(p.range, &p), 0.0);
        prop_assert_eq!(obstacle::magnitude(p.range + beyond, &p), 0.0);
        if d < p.range && p.gain > 0.0 {
            prop_assert!(m > 0.0, "repulsive below r_beta: d = {}", d);
        }
    }

    #[test]
    fn vap_field_is_bounded(
        range in 1e-3..1e3f64,
        gain in 0.0..1e3f64,
        printed in proptest::bool::ANY,
        rel in vec2(1e6),
    ) {
        let far_field = if printed { FarField::Printed } else { FarField::Continuous };
        let p = VapParams { range, gain, damping: 0.9, far_field };
        // continuous: |F| <= 2 k_vap everywhere; printed: 2 k_vap inside, r_delta outside
        let bound = if printed { (2.0 * gain).max(range) } else { 2.0 * gain };
        for r in [rel, Vector2::zeros()] {
            let f = vap::field(r, &p);
            prop_assert!(finite(f));
            prop_assert!(f.norm() <= bound * (1.0 + 1e-12), "|F| = {} > {}", f.norm(), bound);
        }
    }
}
