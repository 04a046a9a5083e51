//! The controller's parameters (paper Table I), every one overridable per scenario.

use serde::{Deserialize, Serialize};

/// How the VAP field continues outside `r_delta` (docs/MODEL.md, "How the paper's print is read", note 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FarField {
    /// `-2 k_vap (p - p_vap) / d`: continuous at `d = r_delta` (the default).
    #[default]
    Continuous,
    /// `-(r_delta / d)(p - p_vap)`: eq. 10 exactly as printed, discontinuous at `r_delta`.
    Printed,
}

/// The swarm-finding (VAP) term, eqs. 9-12.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VapParams {
    /// `r_delta`, m.
    pub range: f64,
    /// `k_ip^vap`.
    pub gain: f64,
    /// `k_iv^vap`.
    pub damping: f64,
    /// Far-field variant of eq. 10.
    pub far_field: FarField,
}

impl Default for VapParams {
    fn default() -> Self {
        VapParams {
            range: 10.0,
            gain: 2.4,
            damping: 0.9,
            far_field: FarField::Continuous,
        }
    }
}

/// The neighbour link term, eqs. 13-15.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkParams {
    /// `r0`, the desired distance, m.
    pub desired_distance: f64,
    /// `r_alpha`, the neighbourhood radius, m.
    pub range: f64,
    /// `k_ip^1j`, repulsion gain.
    pub k1: f64,
    /// `k_ip^2j`, repulsion offset, m.
    pub k2: f64,
    /// `k_ip^3j`, attraction gain.
    pub k3: f64,
    /// `k_iv^j`.
    pub damping: f64,
}

impl Default for LinkParams {
    fn default() -> Self {
        LinkParams {
            desired_distance: 20.0,
            range: 30.0,
            k1: 50.0,
            k2: 1.2,
            k3: 1.8,
            damping: 1.0,
        }
    }
}

/// The obstacle term, eqs. 16-19.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObstacleParams {
    /// `r_beta`, the detection range, m.
    pub range: f64,
    /// `k_ip^o`.
    pub gain: f64,
    /// `k_ip^delta`, m.
    pub offset: f64,
    /// `k_iv^o` (not in Table I; default 0).
    pub damping: f64,
}

impl Default for ObstacleParams {
    fn default() -> Self {
        ObstacleParams {
            range: 30.0,
            gain: 100.0,
            offset: 1.0,
            damping: 0.0,
        }
    }
}

/// The target term, eqs. 20-21.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetParams {
    /// `r_tau`, m.
    pub range: f64,
    /// `k_ip^t`.
    pub gain: f64,
    /// `k_iv^t`.
    pub damping: f64,
}

impl Default for TargetParams {
    fn default() -> Self {
        TargetParams {
            range: 50.0,
            gain: 1.6,
            damping: 0.9,
        }
    }
}

/// All controller parameters; `Params::default()` is Table I.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Eqs. 9-12.
    pub vap: VapParams,
    /// Eqs. 13-15.
    pub link: LinkParams,
    /// Eqs. 16-19.
    pub obstacle: ObstacleParams,
    /// Eqs. 20-21.
    pub target: TargetParams,
}

/// What a parameter must be.
#[derive(Clone, Copy)]
pub(crate) enum Bound {
    Positive,
    NonNegative,
}

impl Params {
    /// Every numeric parameter with its dotted path and bound, for validation.
    pub(crate) fn numeric(&self) -> Vec<(&'static str, f64, Bound)> {
        use Bound::*;
        vec![
            ("params.vap.range", self.vap.range, Positive),
            ("params.vap.gain", self.vap.gain, NonNegative),
            ("params.vap.damping", self.vap.damping, NonNegative),
            ("params.link.desired_distance", self.link.desired_distance, Positive),
            ("params.link.range", self.link.range, Positive),
            ("params.link.k1", self.link.k1, NonNegative),
            ("params.link.k2", self.link.k2, Positive),
            ("params.link.k3", self.link.k3, NonNegative),
            ("params.link.damping", self.link.damping, NonNegative),
            ("params.obstacle.range", self.obstacle.range, Positive),
            ("params.obstacle.gain", self.obstacle.gain, NonNegative),
            ("params.obstacle.offset", self.obstacle.offset, Positive),
            ("params.obstacle.damping", self.obstacle.damping, NonNegative),
            ("params.target.range", self.target.range, Positive),
            ("params.target.gain", self.target.gain, NonNegative),
            ("params.target.damping", self.target.damping, NonNegative),
        ]
    }
}
