//! The scalar and vector functions of Olfati-Saber (2006), section II and
//! Algorithm 3, as docs/MODEL.md, "Olfati-Saber", gives them.

use nalgebra::Vector2;

/// The σ-norm `‖z‖σ = (sqrt(1 + ε‖z‖²) − 1)/ε`, differentiable everywhere
/// (unlike `‖z‖` at 0).
pub fn sigma_norm(z: Vector2<f64>, epsilon: f64) -> f64 {
    sigma_norm_of(z.norm_squared(), epsilon)
}

/// The σ-norm of a vector whose squared Euclidean norm is `norm_sq` (also of a
/// scalar distance `s`: `norm_sq = s²`).
pub fn sigma_norm_of(norm_sq: f64, epsilon: f64) -> f64 {
    ((1.0 + epsilon * norm_sq).sqrt() - 1.0) / epsilon
}

/// `σε(z) = z / sqrt(1 + ε‖z‖²)`, the gradient of the σ-norm: a vector along
/// `z`, 0 at `z = 0`.
pub fn sigma_epsilon(z: Vector2<f64>, epsilon: f64) -> Vector2<f64> {
    z / (1.0 + epsilon * z.norm_squared()).sqrt()
}

/// `σ1(s) = s / sqrt(1 + s²)`, in (−1, 1).
pub fn sigma_1(s: f64) -> f64 {
    s / (1.0 + s * s).sqrt()
}

/// `σ1(z) = z / sqrt(1 + ‖z‖²)`, of norm below 1.
pub fn sigma_1_vec(z: Vector2<f64>) -> Vector2<f64> {
    z / (1.0 + z.norm_squared()).sqrt()
}

/// The bump `ρh(s)`: 1 for `s < h`, `(1 + cos(π (s − h)/(1 − h)))/2` on
/// `[h, 1]`, 0 beyond 1 (`0 < h < 1`).
pub fn bump(s: f64, h: f64) -> f64 {
    if s < h {
        1.0
    } else if s <= 1.0 {
        0.5 * (1.0 + (std::f64::consts::PI * (s - h) / (1.0 - h)).cos())
    } else {
        0.0
    }
}

/// The action function `φ(s) = ((a + b) σ1(s + c) + (a − b))/2` with
/// `c = |a − b| / sqrt(4ab)` (so that `φ(0) = 0`), rising from `−b` to `a`.
pub fn phi(s: f64, a: f64, b: f64) -> f64 {
    let c = (a - b).abs() / (4.0 * a * b).sqrt();
    0.5 * ((a + b) * sigma_1(s + c) + (a - b))
}

/// The α action `φα(s) = ρh(s/rα) φ(s − dα)`: repulsive below `dα`, attractive
/// above, zero from `rα` on (`s`, `rα` and `dα` are σ-norms).
pub fn phi_alpha(s: f64, r_alpha: f64, d_alpha: f64, h: f64, a: f64, b: f64) -> f64 {
    bump(s / r_alpha, h) * phi(s - d_alpha, a, b)
}

/// The β action `φβ(s) = ρh(s/dβ) (σ1(s − dβ) − 1)`: repulsive only, zero from `dβ` on.
pub fn phi_beta(s: f64, d_beta: f64, h: f64) -> f64 {
    bump(s / d_beta, h) * (sigma_1(s - d_beta) - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn sigma_norm_and_sigma_epsilon_by_hand() {
        // z = (4, 8), ε = 0.1: ‖z‖² = 80, sqrt(1 + 8) = 3, ‖z‖σ = (3 − 1)/0.1 = 20,
        // σε(z) = (4, 8)/3
        let z = Vector2::new(4.0, 8.0);
        assert!(close(sigma_norm(z, 0.1), 20.0));
        assert!((sigma_epsilon(z, 0.1) - Vector2::new(4.0 / 3.0, 8.0 / 3.0)).norm() < 1e-12);
        // z = (3, 4), ε = 0.12: ‖z‖² = 25, sqrt(1 + 3) = 2, ‖z‖σ = 1/0.12 = 8.333..., σε = (1.5, 2)
        let z = Vector2::new(3.0, 4.0);
        assert!(close(sigma_norm(z, 0.12), 1.0 / 0.12));
        assert!((sigma_epsilon(z, 0.12) - Vector2::new(1.5, 2.0)).norm() < 1e-12);
        // 0 at 0, and no NaN there
        assert_eq!(sigma_norm(Vector2::zeros(), 0.1), 0.0);
        assert_eq!(sigma_epsilon(Vector2::zeros(), 0.1), Vector2::zeros());
        // the scalar form: s = 20/3, s² = 400/9, sqrt(1 + 40/9) = 7/3, (7/3 − 1)/0.1 = 40/3
        assert!(close(sigma_norm_of(400.0 / 9.0, 0.1), 40.0 / 3.0));
    }

    #[test]
    fn sigma_1_by_hand() {
        // σ1(3/4) = 0.75 / sqrt(1 + 9/16) = 0.75 / 1.25 = 0.6; σ1(−4/3) = −(4/3)/(5/3) = −0.8
        assert!(close(sigma_1(0.75), 0.6));
        assert!(close(sigma_1(-4.0 / 3.0), -0.8));
        assert_eq!(sigma_1(0.0), 0.0);
        // z = (0.6, 0.45): ‖z‖ = 0.75, sqrt(1 + 0.5625) = 1.25, σ1(z) = (0.48, 0.36)
        assert!((sigma_1_vec(Vector2::new(0.6, 0.45)) - Vector2::new(0.48, 0.36)).norm() < 1e-12);
    }

    #[test]
    fn bump_on_both_sides_of_h_and_of_1() {
        // h = 0.2: 1 below h and at h (cos 0 = 1)
        assert_eq!(bump(0.0, 0.2), 1.0);
        assert_eq!(bump(0.1, 0.2), 1.0);
        assert!(close(bump(0.2, 0.2), 1.0));
        // s = 0.6: (0.6 − 0.2)/0.8 = 0.5, (1 + cos(π/2))/2 = 0.5
        assert!(close(bump(0.6, 0.2), 0.5));
        // s = 1/3: (1/3 − 0.2)/0.8 = 1/6, (1 + cos(π/6))/2 = (1 + sqrt(3)/2)/2 = 0.9330127...
        assert!(close(bump(1.0 / 3.0, 0.2), (1.0 + 3f64.sqrt() / 2.0) / 2.0));
        // at 1: (1 + cos π)/2 = 0; beyond 1: 0
        assert!(bump(1.0, 0.2).abs() < 1e-15);
        assert_eq!(bump(1.0 + 1e-12, 0.2), 0.0);
        assert_eq!(bump(1.5, 0.2), 0.0);
        // h = 0.9: s = 0.95 -> (0.05/0.1) = 0.5 -> 0.5; s = 14/15 -> 1/3 -> (1 + 0.5)/2 = 0.75
        assert_eq!(bump(0.89, 0.9), 1.0);
        assert!(close(bump(0.95, 0.9), 0.5));
        assert!(close(bump(14.0 / 15.0, 0.9), 0.75));
    }

    #[test]
    fn phi_by_hand() {
        // a = b = 5: c = 0, φ(s) = 5 σ1(s): φ(0.75) = 3, φ(0) = 0
        assert!(close(phi(0.75, 5.0, 5.0), 3.0));
        assert_eq!(phi(0.0, 5.0, 5.0), 0.0);
        // a = 1, b = 4: c = 3/sqrt(16) = 0.75; φ(0) = (5 σ1(0.75) − 3)/2 = (3 − 3)/2 = 0
        assert!(phi(0.0, 1.0, 4.0).abs() < 1e-15);
        // φ(7/12) = (5 σ1(4/3) − 3)/2 = (4 − 3)/2 = 0.5; φ(−1.5) = (5 σ1(−0.75) − 3)/2 = −3
        assert!(close(phi(7.0 / 12.0, 1.0, 4.0), 0.5));
        assert!(close(phi(-1.5, 1.0, 4.0), -3.0));
        // limits a = 1 (far above) and −b = −4 (far below)
        assert!((phi(1e9, 1.0, 4.0) - 1.0).abs() < 1e-9);
        assert!((phi(-1e9, 1.0, 4.0) + 4.0).abs() < 1e-9);
    }

    #[test]
    fn phi_alpha_by_hand() {
        // rα = 30, dα = 20, a = 1, b = 4 (c = 0.75)
        // h = 0.9: s/rα < 0.9 keeps ρ = 1: φα(20 + 7/12) = φ(7/12) = 0.5, φα(18.5) = φ(−1.5) = −3
        assert!(close(phi_alpha(20.0 + 7.0 / 12.0, 30.0, 20.0, 0.9, 1.0, 4.0), 0.5));
        assert!(close(phi_alpha(18.5, 30.0, 20.0, 0.9, 1.0, 4.0), -3.0));
        // equilibrium at dα: φ(0) = 0
        assert!(phi_alpha(20.0, 30.0, 20.0, 0.9, 1.0, 4.0).abs() < 1e-15);
        // s = 28.5: s/rα = 0.95, ρ = 0.5; φ(8.5) = (5 · 9.25/sqrt(1 + 9.25²) − 3)/2
        let phi_85 = (5.0 * 9.25 / (1.0f64 + 9.25 * 9.25).sqrt() - 3.0) / 2.0; // 0.985518...
        assert!(close(phi_alpha(28.5, 30.0, 20.0, 0.9, 1.0, 4.0), 0.5 * phi_85));
        // zero from rα on
        assert!(phi_alpha(30.0, 30.0, 20.0, 0.9, 1.0, 4.0).abs() < 1e-15);
        assert_eq!(phi_alpha(31.0, 30.0, 20.0, 0.9, 1.0, 4.0), 0.0);
    }

    #[test]
    fn phi_beta_by_hand() {
        // dβ = 20, h = 0.9
        // s = 17.6: s/dβ = 0.88 < 0.9, ρ = 1; σ1(−2.4) = −2.4/2.6 = −12/13; φβ = −25/13
        assert!(close(phi_beta(17.6, 20.0, 0.9), -25.0 / 13.0));
        // s = 56/3: s/dβ = 14/15, ρ = 0.75; σ1(−4/3) = −0.8; φβ = 0.75 · (−1.8) = −1.35
        assert!(close(phi_beta(56.0 / 3.0, 20.0, 0.9), -1.35));
        // zero at and beyond dβ
        assert!(phi_beta(20.0, 20.0, 0.9).abs() < 1e-15);
        assert_eq!(phi_beta(25.0, 20.0, 0.9), 0.0);
        // s = 0: σ1(−20) − 1 = −20/sqrt(401) − 1 = −1.998752...
        assert!(close(phi_beta(0.0, 20.0, 0.9), -20.0 / 401f64.sqrt() - 1.0));
    }
}
