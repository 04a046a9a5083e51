//! `summary.json`: what a run did, in one small file.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Result, StopReason};

/// The contents of `summary.json` (docs/OUTPUTS.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// The scenario file, if any.
    pub scenario_file: Option<String>,
    /// `"rapier"` or `"ideal"`.
    pub backend: String,
    /// Steps simulated.
    pub steps: u64,
    /// s.
    pub dt: f64,
    /// Integration substeps per step.
    pub substeps: u32,
    /// Number of robots.
    pub robots: usize,
    /// Number of obstacles.
    pub obstacles: usize,
    /// The scenario's seed.
    pub seed: u64,
    /// Simulated time reached, s.
    pub simulated_seconds: f64,
    /// Wall-clock time of the simulation loop, s.
    pub wall_seconds: f64,
    /// First time each robot is a member, s (null where never).
    pub first_member_time: Vec<Option<f64>>,
    /// First time every robot is a member, s (null if never).
    pub all_members_time: Option<f64>,
    /// Smallest centre-to-centre distance, m.
    pub min_robot_distance: Option<f64>,
    /// Smallest centre-to-surface distance, m (negative: a centre inside an obstacle).
    pub min_obstacle_distance: Option<f64>,
    /// At the end: mean `|d_ij - r0|` over neighbour pairs, m.
    pub spacing_error: Option<f64>,
    /// At the end: distance from the centroid to the target, m.
    pub tracking_error: Option<f64>,
    /// Number of contacts.
    pub contacts: usize,
    /// The first time the run left the stability bound at its closest robot pair or
    /// obstacle approach, s (null if never; see docs/RELIABILITY.md).
    #[serde(default)]
    pub unstable_since: Option<f64>,
    /// `"ok"`, or what went wrong.
    pub status: String,
    /// swarmfind's version.
    pub version: String,
    /// The controller that ran (`"dang_horn"`, `"olfati_saber"`, or a custom one's name).
    #[serde(default = "dang_horn")]
    pub controller: String,
    /// Why the run stopped.
    #[serde(default)]
    pub stop_reason: StopReason,
    /// The registered metrics of the user's ([`super::MetricObserver`]), by
    /// name: each a field of `summary.json` of its own (none by default).
    #[serde(flatten)]
    pub metrics: BTreeMap<String, Option<f64>>,
}

/// The fields of `summary.json` before the registered metrics: no metric may take one's name.
pub const SUMMARY_FIELDS: [&str; 23] = [
    "scenario",
    "scenario_file",
    "backend",
    "steps",
    "dt",
    "substeps",
    "robots",
    "obstacles",
    "seed",
    "simulated_seconds",
    "wall_seconds",
    "first_member_time",
    "all_members_time",
    "min_robot_distance",
    "min_obstacle_distance",
    "spacing_error",
    "tracking_error",
    "contacts",
    "unstable_since",
    "status",
    "version",
    "controller",
    "stop_reason",
];

fn dang_horn() -> String {
    "dang_horn".to_string()
}

impl Summary {
    /// Writes the summary as pretty JSON, atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        super::json::write(path, self)
    }

    /// Reads a `summary.json`.
    pub fn read(path: &Path) -> Result<Self> {
        super::json::read(path, None)
    }
}
