//! A validated scenario, ready to simulate.

use std::path::PathBuf;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::obstacle::Obstacle;
use super::obstacle::ObstacleShape;
use super::target::Target;
use crate::control::imperfect::Imperfections;
use crate::control::membership::MembershipKind;
use crate::control::{
    BetaObstacle, Controller, ControllerKind, DangHorn, OlfatiSaber, OlfatiSaberParams, Params, SensingRanges,
};

/// A robot's initial state and body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotInit {
    /// m.
    pub position: Vector2<f64>,
    /// m/s.
    pub velocity: Vector2<f64>,
    /// kg.
    pub mass: f64,
    /// Collision radius, m (only the physics and the contact checks use it).
    pub radius: f64,
}

/// A scenario after parsing, generation and validation.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Human-readable name.
    pub name: String,
    /// The file it came from, if any.
    pub source: Option<PathBuf>,
    /// Simulated time, s.
    pub duration: f64,
    /// Control and physics step, s.
    pub dt: f64,
    /// Integration substeps per step (both backends).
    pub substeps: u32,
    /// Trajectory sampling interval, s (a whole number of steps).
    pub record_every: f64,
    /// Seed of every generator and of the jitter.
    pub seed: u64,
    /// Uniform noise added to each initial coordinate, m.
    pub initial_jitter: f64,
    /// End the run at the first contact (rapier backend).
    pub require_no_contact: bool,
    /// Robots, in index order.
    pub robots: Vec<RobotInit>,
    /// Obstacles, in index order.
    pub obstacles: Vec<Obstacle>,
    /// The target's trajectory.
    pub target: Target,
    /// Controller parameters.
    pub params: Params,
    /// Membership rule.
    pub membership: MembershipKind,
    /// The built-in controller the scenario runs (`[controller] kind`).
    pub controller: ControllerKind,
    /// The parameters of the `olfati_saber` controller (`[params.olfati_saber]`).
    pub olfati_saber: OlfatiSaberParams,
    /// Imperfect robots: actuation limits, sensing errors, fault events (DESIGN.md section 8).
    pub imperfect: Imperfections,
    /// The format of `trajectory` and `metrics` in the output directory (`record_format`).
    pub record_format: RecordFormat,
    /// Things that are allowed but probably not meant (zero gains, ...).
    pub warnings: Vec<String>,
}

impl Scenario {
    /// Number of steps of the whole run.
    pub fn steps(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }

    /// Steps between two trajectory records.
    pub fn record_stride(&self) -> u64 {
        ((self.record_every / self.dt).round() as u64).max(1)
    }

    /// The scenario's own controller (`[controller] kind`, with its parameters).
    pub fn controller(&self) -> Box<dyn Controller> {
        match self.controller {
            ControllerKind::DangHorn => Box::new(DangHorn::new(self.params.clone())),
            ControllerKind::OlfatiSaber => Box::new(self.olfati_saber_with(self.olfati_saber)),
        }
    }

    /// The Olfati-Saber controller with parameters `params`, given this scenario's
    /// obstacle shapes for its β-agents (whatever the scenario's own `[controller]`).
    pub fn olfati_saber_with(&self, params: OlfatiSaberParams) -> OlfatiSaber {
        let shapes = self
            .obstacles
            .iter()
            .map(|o| match o.shape {
                ObstacleShape::Circle { radius, .. } => BetaObstacle::Circle { radius },
                ObstacleShape::Box { .. } | ObstacleShape::Polygon { .. } => BetaObstacle::Wall,
            })
            .collect();
        OlfatiSaber::new(params, shapes)
    }

    /// The sensing ranges of the scenario's own controller.
    pub fn sensing_ranges(&self) -> SensingRanges {
        match self.controller {
            ControllerKind::DangHorn => crate::control::dang_horn::ranges(&self.params),
            ControllerKind::OlfatiSaber => SensingRanges {
                robots: self.olfati_saber.r,
                obstacles: self.olfati_saber.r_obstacle,
            },
        }
    }

    /// The same scenario cut (or stretched) to `duration` seconds, rounded to whole steps.
    pub fn with_duration(mut self, duration: f64) -> Self {
        self.duration = (duration / self.dt).round().max(1.0) * self.dt;
        self
    }

    /// The same scenario writing its trajectory and metrics as `format` (the CLI's `--record-format`).
    pub fn with_record_format(mut self, format: RecordFormat) -> Self {
        self.record_format = format;
        self
    }
}

/// The format of a run's `trajectory` and `metrics` files (the scenario's top-level
/// `record_format`, the CLI's `--record-format`): `trajectory.csv` and `metrics.csv`,
/// or `trajectory.parquet` and `metrics.parquet` with the same columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordFormat {
    /// Comma-separated text (the default).
    #[default]
    Csv,
    /// Apache Parquet, one row group per 2^20 rows (README, "Parquet output").
    Parquet,
}

impl RecordFormat {
    /// `"csv"` or `"parquet"`: the key's value, and the files' extension.
    pub fn name(self) -> &'static str {
        match self {
            RecordFormat::Csv => "csv",
            RecordFormat::Parquet => "parquet",
        }
    }

    /// Is this the default, CSV? (`scenario.json` leaves the default out.)
    pub fn is_csv(&self) -> bool {
        *self == RecordFormat::Csv
    }

    /// The file `stem` (`"trajectory"`, `"metrics"`) in this format: `trajectory.csv`, ...
    pub fn file(self, stem: &str) -> String {
        format!("{stem}.{}", self.name())
    }
}

impl std::fmt::Display for RecordFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for RecordFormat {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "csv" => Ok(RecordFormat::Csv),
            "parquet" => Ok(RecordFormat::Parquet),
            other => Err(format!("unknown record format `{other}`; allowed: csv, parquet")),
        }
    }
}

/// The resolved scenario as `scenario.json` in every output directory, so that
/// plots and replays need nothing but the output files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioRecord {
    /// Human-readable name.
    pub name: String,
    /// The file it came from, if any.
    pub source: Option<String>,
    /// s.
    pub duration: f64,
    /// s.
    pub dt: f64,
    /// Substeps per step.
    pub substeps: u32,
    /// s.
    pub record_every: f64,
    /// Seed.
    pub seed: u64,
    /// Robots at t = 0 (after generation and jitter).
    pub robots: Vec<RobotInit>,
    /// Obstacle shapes.
    pub obstacles: Vec<super::ObstacleShape>,
    /// The target's trajectory; evaluate it with [`Target::state`].
    pub target: Target,
    /// Controller parameters.
    pub params: Params,
    /// Membership rule.
    pub membership: MembershipKind,
    /// The controller, left out for the default `dang_horn`.
    #[serde(default, skip_serializing_if = "ControllerKind::is_default")]
    pub controller: ControllerKind,
    /// `[params.olfati_saber]`, written when the controller is `olfati_saber`
    /// or the parameters are not the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub olfati_saber: Option<OlfatiSaberParams>,
    /// Imperfect robots (left out when the robots are perfect).
    #[serde(default, skip_serializing_if = "Imperfections::is_none")]
    pub imperfect: Imperfections,
    /// The format of `trajectory` and `metrics` (left out for the default, `csv`).
    #[serde(default, skip_serializing_if = "RecordFormat::is_csv")]
    pub record_format: RecordFormat,
}

impl ScenarioRecord {
    /// Reads `scenario.json`.
    pub fn read(path: &std::path::Path) -> crate::Result<Self> {
        crate::record::json::read(path, None)
    }
}

impl Scenario {
    /// The record written as `scenario.json`.
    pub fn record(&self) -> ScenarioRecord {
        ScenarioRecord {
            name: self.name.clone(),
            source: self.source.as_ref().map(|p| p.display().to_string()),
            duration: self.duration,
            dt: self.dt,
            substeps: self.substeps,
            record_every: self.record_every,
            seed: self.seed,
            robots: self.robots.clone(),
            obstacles: self.obstacles.iter().map(|o| o.shape.clone()).collect(),
            target: self.target.clone(),
            params: self.params.clone(),
            membership: self.membership,
            controller: self.controller,
            olfati_saber: (self.controller == ControllerKind::OlfatiSaber
                || self.olfati_saber != OlfatiSaberParams::default())
            .then_some(self.olfati_saber),
            imperfect: self.imperfect.clone(),
            record_format: self.record_format,
        }
    }
}
