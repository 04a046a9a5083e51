//! The file's shape for serde: the top level and the tables without kinds. The
//! tables of a kind (robot groups, obstacles, the target) are read afterwards,
//! each into its own kind's type (robots.rs, obstacles.rs, target.rs).

use nalgebra::Vector2;
use serde::Deserialize;
use serde::de::IgnoredAny;

use crate::control::ControllerKind;
use crate::control::membership::MembershipKind;
use crate::model::Params;

pub(super) type P2 = [f64; 2];

pub(super) fn v(p: P2) -> Vector2<f64> {
    Vector2::new(p[0], p[1])
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub name: Option<String>,
    pub duration: f64,
    #[serde(default = "default_dt")]
    pub dt: f64,
    #[serde(default = "default_substeps")]
    pub substeps: i64,
    #[serde(default = "default_record_every")]
    pub record_every: f64,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub initial_jitter: f64,
    #[serde(default)]
    pub require_no_contact: bool,
    #[serde(default)]
    pub robot: RawRobotDefaults,
    #[serde(default)]
    pub robots: Vec<RawRobot>,
    /// Read by kind in robots.rs.
    #[serde(default)]
    pub robot_groups: Vec<IgnoredAny>,
    /// Read by shape in obstacles.rs.
    #[serde(default)]
    pub obstacles: Vec<IgnoredAny>,
    /// Read by kind in target.rs.
    #[serde(rename = "target")]
    _target: IgnoredAny,
    #[serde(default)]
    pub params: Params,
    #[serde(default)]
    pub membership: RawMembership,
    #[serde(default)]
    pub controller: RawController,
    pub actuation: Option<super::imperfect_robots::RawActuation>,
    pub sensing: Option<super::imperfect_robots::RawSensing>,
    #[serde(default)]
    pub events: Vec<super::imperfect_robots::RawEvent>,
    /// `"csv"` (default) or `"parquet"`; serde rejects anything else, located.
    #[serde(default)]
    pub record_format: crate::scenario::RecordFormat,
}

fn default_dt() -> f64 {
    0.01
}
fn default_substeps() -> i64 {
    4
}
fn default_record_every() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobotDefaults {
    #[serde(default = "one")]
    pub mass: f64,
    #[serde(default = "one")]
    pub radius: f64,
    /// `"point"` (default) or `"unicycle"`.
    pub model: Option<String>,
    pub heading: Option<f64>,
    pub inertia: Option<f64>,
    pub handle: Option<f64>,
}

fn one() -> f64 {
    1.0
}

impl Default for RawRobotDefaults {
    fn default() -> Self {
        RawRobotDefaults {
            mass: 1.0,
            radius: 1.0,
            model: None,
            heading: None,
            inertia: None,
            handle: None,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRobot {
    pub position: P2,
    pub velocity: Option<P2>,
    pub mass: Option<f64>,
    pub radius: Option<f64>,
    pub model: Option<String>,
    pub heading: Option<f64>,
    pub inertia: Option<f64>,
    pub handle: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMembership {
    #[serde(default)]
    pub rule: MembershipKind,
}

/// `[controller]`.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawController {
    #[serde(default)]
    pub kind: ControllerKind,
    /// Registered force terms added to the controller, each read from its `[params.<name>]`.
    #[serde(default)]
    pub terms: Vec<String>,
}
