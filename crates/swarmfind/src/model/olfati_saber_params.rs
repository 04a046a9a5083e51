//! The parameters of Olfati-Saber's Algorithm 3 (`[params.olfati_saber]`).

use serde::{Deserialize, Serialize};

use super::value;

/// The parameters of [`OlfatiSaber`](crate::control::olfati_saber::OlfatiSaber); `Default` gives
/// the values of docs/MODEL.md, "Olfati-Saber" (Olfati-Saber 2006, section VIII, with gains
/// that keep his ordering `c1_alpha < c1_gamma < c1_beta` and `c2 = 2 sqrt(c1)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OlfatiSaberParams {
    /// ε of the σ-norm, > 0. Default 0.1.
    pub epsilon: f64,
    /// `a` of the action function φ, 0 < a <= b. Default 5.
    pub a: f64,
    /// `b` of the action function φ. Default 5.
    pub b: f64,
    /// `h` of the bump ρh of the α-agents (robots), in (0, 1). Default 0.2.
    pub h_alpha: f64,
    /// `h` of the bump ρh of the β-agents (obstacles), in (0, 1). Default 0.9.
    pub h_beta: f64,
    /// `d`, the desired distance between neighbours, m. Default 7 m.
    pub d: f64,
    /// `r`, the interaction range between robots, m (> d). Default 8.4 m (1.2 d).
    pub r: f64,
    /// `d'`, the desired distance to an obstacle's surface, m. Default 4.2 m (0.6 d).
    pub d_obstacle: f64,
    /// `r'`, the range within which obstacles are seen, m (> d'). Default 5.04 m (1.2 d').
    pub r_obstacle: f64,
    /// `c1α`, the gain of the α (lattice) gradient term. Default 1.
    pub c1_alpha: f64,
    /// `c2α`, the gain of the α velocity-consensus term. Default 2.
    pub c2_alpha: f64,
    /// `c1β`, the gain of the β (obstacle) gradient term. Default 4.5.
    pub c1_beta: f64,
    /// `c2β`, the gain of the β velocity term. Default 2 sqrt(4.5) = 4.2426...
    pub c2_beta: f64,
    /// `c1γ`, the gain of the γ (navigation) position term. Default 1.2.
    pub c1_gamma: f64,
    /// `c2γ`, the gain of the γ velocity term. Default 2 sqrt(1.2) = 2.1908...
    pub c2_gamma: f64,
}

impl Default for OlfatiSaberParams {
    fn default() -> Self {
        OlfatiSaberParams {
            epsilon: 0.1,
            a: 5.0,
            b: 5.0,
            h_alpha: 0.2,
            h_beta: 0.9,
            d: 7.0,
            r: 1.2 * 7.0,
            d_obstacle: 0.6 * 7.0,
            r_obstacle: 1.2 * 0.6 * 7.0,
            c1_alpha: 1.0,
            c2_alpha: 2.0,
            c1_beta: 4.5,
            c2_beta: 2.0 * 4.5f64.sqrt(),
            c1_gamma: 1.2,
            c2_gamma: 2.0 * 1.2f64.sqrt(),
        }
    }
}

impl OlfatiSaberParams {
    /// The same parameters with every distance (`d`, `r`, `d_obstacle`,
    /// `r_obstacle`) multiplied by `factor`; gains, ε and the bumps unchanged.
    pub fn scaled(self, factor: f64) -> Self {
        OlfatiSaberParams {
            d: self.d * factor,
            r: self.r * factor,
            d_obstacle: self.d_obstacle * factor,
            r_obstacle: self.r_obstacle * factor,
            ..self
        }
    }

    /// The values that are not allowed, each with its key in
    /// `[params.olfati_saber]` and what is wrong: the distances and ε must be
    /// positive, the bumps' `h` in (0, 1), the gains zero or positive, and
    /// `a <= b`, `d < r`, `d_obstacle < r_obstacle`.
    pub fn errors(&self) -> Vec<(String, String)> {
        let mut bad = Vec::new();
        let mut err = |key: &str, message: String| bad.push((key.to_string(), message));
        let mut distances_ok = true;
        for (key, x) in [
            ("epsilon", self.epsilon),
            ("a", self.a),
            ("b", self.b),
            ("d", self.d),
            ("r", self.r),
            ("d_obstacle", self.d_obstacle),
            ("r_obstacle", self.r_obstacle),
        ] {
            if let Err(why) = value::positive(x) {
                err(key, why);
                distances_ok = false;
            }
        }
        for (key, h) in [("h_alpha", self.h_alpha), ("h_beta", self.h_beta)] {
            let why = value::finite(h).and_then(|()| match h > 0.0 && h < 1.0 {
                true => Ok(()),
                false => Err(format!("must be between 0 and 1 (both excluded), got {h}")),
            });
            if let Err(why) = why {
                err(key, why);
            }
        }
        for (key, x) in self.gains() {
            if let Err(why) = value::non_negative(x) {
                err(key, why);
            }
        }
        // The relations, once every one of their values is valid.
        if !distances_ok {
            return bad;
        }
        const AT: &str = "params.olfati_saber";
        if self.a > self.b {
            err(
                "a",
                format!(
                    "a = {} must not exceed b = {} (the action function φ rises from -b to a; Olfati-Saber takes 0 < a <= b)",
                    self.a, self.b
                ),
            );
        }
        if self.d >= self.r {
            err(
                "d",
                format!(
                    "d = {} must be smaller than the interaction range r = {AT}.r = {}",
                    self.d, self.r
                ),
            );
        }
        if self.d_obstacle >= self.r_obstacle {
            err(
                "d_obstacle",
                format!(
                    "d_obstacle = {} must be smaller than the obstacle range r_obstacle = {AT}.r_obstacle = {}",
                    self.d_obstacle, self.r_obstacle
                ),
            );
        }
        bad
    }

    /// The values that are allowed but probably not meant: a gain of zero,
    /// which switches its force term off (each key, and what follows it in
    /// the warning).
    pub fn warnings(&self) -> Vec<(String, String)> {
        self.gains()
            .into_iter()
            .filter(|&(_, x)| x == 0.0)
            .map(|(key, _)| (key.to_string(), "= 0 switches that force term off".to_string()))
            .collect()
    }

    /// The six gains, by key.
    fn gains(&self) -> [(&'static str, f64); 6] {
        [
            ("c1_alpha", self.c1_alpha),
            ("c2_alpha", self.c2_alpha),
            ("c1_beta", self.c1_beta),
            ("c2_beta", self.c2_beta),
            ("c1_gamma", self.c1_gamma),
            ("c2_gamma", self.c2_gamma),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_design_7() {
        let p = OlfatiSaberParams::default();
        assert_eq!((p.epsilon, p.a, p.b, p.h_alpha, p.h_beta), (0.1, 5.0, 5.0, 0.2, 0.9));
        // r = 1.2 * 7 = 8.4, d' = 0.6 * 7 = 4.2, r' = 1.2 * 4.2 = 5.04 (to rounding)
        assert!((p.r - 8.4).abs() < 1e-12 && (p.d_obstacle - 4.2).abs() < 1e-12);
        assert!((p.r_obstacle - 5.04).abs() < 1e-12);
        // c2 = 2 sqrt(c1): 2 sqrt(4.5) = 4.242640687, 2 sqrt(1.2) = 2.190890230
        assert!((p.c2_beta - 4.242_640_687_119_285).abs() < 1e-12);
        assert!((p.c2_gamma - 2.190_890_230_020_664).abs() < 1e-12);
        assert!(p.c1_alpha < p.c1_gamma && p.c1_gamma < p.c1_beta);
        // d = 20 m scale: r = 24, d' = 12, r' = 14.4
        let s = p.scaled(20.0 / 7.0);
        assert!((s.d - 20.0).abs() < 1e-12 && (s.r - 24.0).abs() < 1e-12);
        assert!((s.d_obstacle - 12.0).abs() < 1e-12 && (s.r_obstacle - 14.4).abs() < 1e-12);
        assert_eq!(s.c1_beta, p.c1_beta);
    }
}
