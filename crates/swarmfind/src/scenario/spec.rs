//! A validated scenario, ready to simulate.

use std::path::PathBuf;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::obstacle::Obstacle;
use super::obstacle::ObstacleShape;
use super::target::Target;
use crate::control::membership::MembershipKind;
use crate::control::olfati_saber::{BetaObstacle, OlfatiSaber};
use crate::control::{ControllerKind, SensingRanges};
use crate::model::unicycle::Unicycle;
use crate::model::{Imperfections, OlfatiSaberParams, Params, SensingErrors};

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
    /// A unicycle robot's model (`model = "unicycle"`); `None` for a point mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unicycle: Option<Unicycle>,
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
    /// The controller the scenario runs (`[controller] kind`).
    pub controller: ControllerKind,
    /// The controller's parameters (`[params.<name>]`), read by its entry:
    /// `olfati_saber`'s ([`OlfatiSaberParams`]) and a registered controller's;
    /// `None` for `dang_horn`, whose parameters are `params`.
    pub controller_params: Option<RegisteredParams>,
    /// Registered force terms added to the controller's forces, in order
    /// (`[controller] terms`), each with its `[params.<name>]`.
    pub terms: Vec<(String, RegisteredParams)>,
    /// Imperfect robots: actuation limits, sensing errors, fault events (docs/MODEL.md, "Imperfect robots").
    pub imperfect: Imperfections,
    /// For each of `imperfect.events`, where its `position` field is in the file
    /// (an error with an empty message): the run locates with it the errors only
    /// it can find, an added robot overlapping another robot.
    pub event_sites: Vec<crate::error::InputError>,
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

    /// Robots in all: those at t = 0 and those `add` events put into the world
    /// later (robots `robots.len()` on, in time order).
    pub fn total_robots(&self) -> usize {
        self.robots.len() + self.imperfect.added().count()
    }

    /// Steps between two trajectory records.
    pub fn record_stride(&self) -> u64 {
        ((self.record_every / self.dt).round() as u64).max(1)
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

    /// The parameters of its `olfati_saber` controller (`None` when it runs another).
    pub fn olfati_saber_params(&self) -> Option<&OlfatiSaberParams> {
        let runs = self.controller == ControllerKind::OlfatiSaber;
        self.controller_params
            .as_ref()
            .filter(|_| runs)
            .and_then(|p| p.get::<OlfatiSaberParams>())
    }

    /// The sensing ranges of the scenario's own controller.
    pub fn sensing_ranges(&self) -> SensingRanges {
        match self.controller {
            ControllerKind::DangHorn => crate::control::dang_horn::ranges(&self.params),
            ControllerKind::OlfatiSaber | ControllerKind::Custom(_) => self.controller().ranges(),
        }
    }

    /// Whether any robot is a unicycle (`model = "unicycle"`).
    pub fn has_unicycles(&self) -> bool {
        self.robots.iter().any(|r| r.unicycle.is_some())
    }

    /// The largest hand distance of its unicycles, m (0 without any): the
    /// backends sense this much farther, so that the hand points' sets can be cut
    /// from the centres'.
    pub fn max_handle(&self) -> f64 {
        self.robots
            .iter()
            .filter_map(|r| r.unicycle.map(|u| u.handle))
            .fold(0.0, f64::max)
    }

    /// The same scenario with every robot a unicycle (as `[robot] model =
    /// "unicycle"` makes them): heading along its initial velocity (0 at rest),
    /// the inertia of a uniform disc `m r²/2`, and the hand at `handle` m
    /// ahead (`None`: at its radius).
    pub fn with_unicycles(mut self, handle: Option<f64>) -> Self {
        for r in &mut self.robots {
            let heading = if r.velocity == Vector2::zeros() {
                0.0
            } else {
                r.velocity.y.atan2(r.velocity.x)
            };
            r.unicycle = Some(Unicycle {
                heading,
                inertia: r.mass * r.radius * r.radius / 2.0,
                handle: handle.unwrap_or(r.radius),
            });
            // Along the heading, to the bit.
            r.velocity = crate::model::unicycle::no_slip(
                r.velocity,
                Unicycle::initial_direction(r.unicycle.as_ref().expect("just set")),
            );
        }
        self
    }

    /// The ranges a backend must sense with so that the imperfect-sensing layer
    /// can cut the sensed sets from its sets: `ranges` widened under imperfect
    /// sensing by [`SensingErrors::margin`] (robots) and by
    /// [`SensingErrors::NOISE_SIGMAS`] position noises (obstacles), unchanged otherwise.
    pub fn widen_for_sensing(&self, ranges: SensingRanges) -> SensingRanges {
        let sensing = &self.imperfect.sensing;
        if sensing.is_perfect() {
            return ranges;
        }
        SensingRanges {
            robots: ranges.robots + sensing.margin(self.dt, self.imperfect.actuation.max_speed),
            obstacles: ranges.obstacles + SensingErrors::NOISE_SIGMAS * sensing.position_noise,
        }
    }

    /// `ranges` widened for the hand points of its unicycles: by `2 L_max` for
    /// robots and `L_max` for obstacles (unchanged without unicycles). Two hand
    /// points within `r` have centres within `r + 2 L_max`; an obstacle within
    /// `r'` of a hand point is within `r' + L_max` of its centre.
    pub fn widen_for_hands(&self, ranges: SensingRanges) -> SensingRanges {
        if !self.has_unicycles() {
            return ranges;
        }
        let l = self.max_handle();
        SensingRanges {
            robots: ranges.robots + 2.0 * l,
            obstacles: ranges.obstacles + l,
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

/// The format of a run's recording (the scenario's top-level `record_format`,
/// the CLI's `--record-format`), by the name of the output sink that writes it:
/// `trajectory.csv` and `metrics.csv`, `trajectory.parquet` and
/// `metrics.parquet` with the same columns, one `run.mcap` for Foxglove, or
/// the files of a sink registered by a binary of the user's
/// (`swarmfind::registry::Registry::sink`). Written and read as its name.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(from = "String", into = "String")]
pub enum RecordFormat {
    /// Comma-separated text (the default).
    #[default]
    Csv,
    /// Apache Parquet, one row group per 2^20 rows (docs/OUTPUTS.md).
    Parquet,
    /// One MCAP file, `run.mcap`, of JSON messages (Foxglove's scene and the
    /// robots' state) in place of trajectory and metrics (docs/OUTPUTS.md).
    Mcap,
    /// A sink of the user's, by the name it was registered under.
    Custom(String),
}

impl RecordFormat {
    /// `"csv"`, `"parquet"`, `"mcap"` or the sink's name: the key's value (and,
    /// for the tables, the files' extension).
    pub fn name(&self) -> &str {
        match self {
            RecordFormat::Csv => "csv",
            RecordFormat::Parquet => "parquet",
            RecordFormat::Mcap => "mcap",
            RecordFormat::Custom(name) => name,
        }
    }

    /// Is this the default, CSV? (`scenario.json` leaves the default out.)
    pub fn is_csv(&self) -> bool {
        *self == RecordFormat::Csv
    }

    /// Are these the two tables, `trajectory` and `metrics` (CSV or Parquet),
    /// which the figures and the replay read?
    pub fn is_tables(&self) -> bool {
        matches!(self, RecordFormat::Csv | RecordFormat::Parquet)
    }

    /// The file `stem` (`"trajectory"`, `"metrics"`) in this format: `trajectory.csv`, ...
    /// (Only the two tables have them: [`RecordFormat::files`] names what a format writes.)
    pub fn file(&self, stem: &str) -> String {
        format!("{stem}.{}", self.name())
    }
}

impl From<String> for RecordFormat {
    fn from(name: String) -> Self {
        match name.as_str() {
            "csv" => RecordFormat::Csv,
            "parquet" => RecordFormat::Parquet,
            "mcap" => RecordFormat::Mcap,
            _ => RecordFormat::Custom(name),
        }
    }
}

impl From<RecordFormat> for String {
    fn from(format: RecordFormat) -> Self {
        format.name().to_string()
    }
}

impl std::fmt::Display for RecordFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The parameters of a registered controller or force term (`[params.<name>]`),
/// as its entry read them; cloning a scenario shares them.
#[derive(Clone)]
pub struct RegisteredParams {
    parsed: std::sync::Arc<dyn std::any::Any + Send + Sync>,
    table: serde_json::Value,
}

impl RegisteredParams {
    /// Parameters given in code rather than read from a file (to set a
    /// scenario's controller in code): the table recorded is their JSON.
    pub fn of<P: Serialize + Send + Sync + 'static>(params: P) -> Self {
        // Only a map with keys that are not strings fails to serialize.
        let table = serde_json::to_value(&params).unwrap_or(serde_json::Value::Null);
        RegisteredParams::new(std::sync::Arc::new(params), table)
    }

    pub(crate) fn new(parsed: std::sync::Arc<dyn std::any::Any + Send + Sync>, table: serde_json::Value) -> Self {
        RegisteredParams { parsed, table }
    }

    /// The parameters as the type they were registered with (`None` for another type).
    pub fn get<P: 'static>(&self) -> Option<&P> {
        self.parsed.downcast_ref::<P>()
    }

    /// The table as the file gave it (`scenario.json` records it).
    pub fn table(&self) -> &serde_json::Value {
        &self.table
    }
}

impl std::fmt::Debug for RegisteredParams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("RegisteredParams").field(&self.table).finish()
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
    /// `[params.olfati_saber]` with every default filled in, written when the
    /// controller is `olfati_saber`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub olfati_saber: Option<OlfatiSaberParams>,
    /// A registered controller's `[params.<name>]` (left out for the built-ins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_params: Option<serde_json::Value>,
    /// A registered controller's sensing ranges, m (left out for the built-ins,
    /// whose ranges are their parameters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_ranges: Option<SensingRanges>,
    /// A registered controller's desired distance, m, if it has one (left out
    /// for the built-ins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_desired_distance: Option<f64>,
    /// The registered force terms added to the controller, in order, with
    /// their `[params.<name>]` (left out when there are none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub controller_terms: Vec<TermRecord>,
    /// Imperfect robots (left out when the robots are perfect).
    #[serde(default, skip_serializing_if = "Imperfections::is_none")]
    pub imperfect: Imperfections,
    /// The format of `trajectory` and `metrics` (left out for the default, `csv`).
    #[serde(default, skip_serializing_if = "RecordFormat::is_csv")]
    pub record_format: RecordFormat,
}

/// A registered force term in `scenario.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermRecord {
    /// Its name (`[controller] terms`).
    pub name: String,
    /// Its `[params.<name>]`.
    pub params: serde_json::Value,
}

impl ScenarioRecord {
    /// The ranges the run's controller sensed with: Table I's `r_alpha` and
    /// `r_beta` for `dang_horn`, `r` and `r'` of `[params.olfati_saber]` for
    /// `olfati_saber`.
    pub fn sensing_ranges(&self) -> SensingRanges {
        match self.controller {
            ControllerKind::DangHorn => crate::control::dang_horn::ranges(&self.params),
            ControllerKind::OlfatiSaber => {
                let p = self.olfati_saber.unwrap_or_default();
                SensingRanges {
                    robots: p.r,
                    obstacles: p.r_obstacle,
                }
            }
            ControllerKind::Custom(_) => self.controller_ranges.unwrap_or_default(),
        }
    }

    /// The spacing the run's controller aims for, m: `r0` for `dang_horn`, `d`
    /// for `olfati_saber`, and what a registered controller declared (NaN if it
    /// declared none).
    pub fn desired_distance(&self) -> f64 {
        match self.controller {
            ControllerKind::DangHorn => self.params.link.desired_distance,
            ControllerKind::OlfatiSaber => self.olfati_saber.unwrap_or_default().d,
            ControllerKind::Custom(_) => self.controller_desired_distance.unwrap_or(f64::NAN),
        }
    }
}

impl Scenario {
    /// The record written as `scenario.json`.
    pub fn record(&self) -> ScenarioRecord {
        let custom = matches!(self.controller, ControllerKind::Custom(_)).then(|| self.controller());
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
            membership: self.membership.clone(),
            controller: self.controller.clone(),
            // The built-in's parameters are recorded whole, under their own key,
            // so that a replay, a plot and a resumed checkpoint need no entry
            // to read them; a registered controller's as its file gave them.
            olfati_saber: (self.controller == ControllerKind::OlfatiSaber)
                .then(|| self.olfati_saber_params().copied().unwrap_or_default()),
            controller_params: custom
                .as_ref()
                .and(self.controller_params.as_ref())
                .map(|p| p.table().clone()),
            controller_ranges: custom.as_ref().map(|c| c.ranges()),
            controller_desired_distance: custom.as_ref().and_then(|c| c.desired_distance()),
            controller_terms: self
                .terms
                .iter()
                .map(|(name, p)| TermRecord {
                    name: name.clone(),
                    params: p.table().clone(),
                })
                .collect(),
            imperfect: self.imperfect.clone(),
            record_format: self.record_format.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: &str = include_str!("../../../../scenarios/paper_fig8_9.toml");
    const FLOCK: &str = include_str!("../../../../scenarios/olfati_saber_flock.toml");

    #[test]
    fn the_record_gives_the_ranges_of_the_controller_that_ran() {
        // Table I: r_alpha = 30 m, r0 = 20 m, r_beta = 30 m.
        let paper = Scenario::from_toml(PAPER, "paper_fig8_9.toml").unwrap().record();
        assert_eq!(paper.sensing_ranges().robots, 30.0);
        assert_eq!(paper.sensing_ranges().obstacles, 30.0);
        assert_eq!(paper.desired_distance(), 20.0);
        // [params.olfati_saber] defaults: d = 7 m, r = 1.2 d = 8.4 m, r' = 1.2 d' = 1.2 * 0.6 d = 5.04 m.
        let flock = Scenario::from_toml(FLOCK, "olfati_saber_flock.toml").unwrap();
        let record = flock.record();
        assert_eq!(record.desired_distance(), 7.0);
        assert_eq!(record.sensing_ranges(), flock.sensing_ranges());
        assert_eq!(record.sensing_ranges().robots, 8.4);
        assert!((record.sensing_ranges().obstacles - 5.04).abs() < 1e-12);
        // Read back from JSON, the record still knows its controller.
        let back: ScenarioRecord = serde_json::from_str(&serde_json::to_string(&record).unwrap()).unwrap();
        assert_eq!(back.sensing_ranges(), record.sensing_ranges());
    }

    #[test]
    fn olfati_saber_set_in_code_runs_with_the_parameters_given_or_its_defaults() {
        let mut s = Scenario::from_toml(PAPER, "paper_fig8_9.toml").unwrap();
        assert_eq!(s.record().olfati_saber, None);
        // Without parameters: those of an empty [params.olfati_saber].
        s.controller = ControllerKind::OlfatiSaber;
        assert_eq!(s.controller().desired_distance(), Some(7.0));
        assert_eq!(s.record().olfati_saber, Some(OlfatiSaberParams::default()));
        // With them: d = 20 m, r = 24 m.
        let p = OlfatiSaberParams::default().scaled(20.0 / 7.0);
        s.controller_params = Some(RegisteredParams::of(p));
        assert_eq!(s.olfati_saber_params(), Some(&p));
        assert!((s.sensing_ranges().robots - 24.0).abs() < 1e-12);
        assert_eq!(s.record().olfati_saber, Some(p));
        // Parameters that another controller left are not olfati_saber's.
        s.controller = ControllerKind::DangHorn;
        assert_eq!((s.olfati_saber_params(), s.record().olfati_saber), (None, None));
    }

    #[test]
    fn imperfect_sensing_widens_the_ranges_by_its_margin() {
        let mut s = Scenario::from_toml(PAPER, "paper_fig8_9.toml").unwrap();
        s.dt = 0.01;
        let r = SensingRanges {
            robots: 30.0,
            obstacles: 20.0,
        };
        assert_eq!(s.widen_for_sensing(r), r);
        s.imperfect.sensing = SensingErrors {
            position_noise: 0.5,
            delay_steps: 10,
            ..Default::default()
        };
        s.imperfect.actuation.max_speed = Some(3.0);
        // robots: 6 * 0.5 + 10 * 0.01 * 3 = 3.3; obstacles: 6 * 0.5 = 3
        let w = s.widen_for_sensing(r);
        assert!(
            (w.robots - 33.3).abs() < 1e-12 && (w.obstacles - 23.0).abs() < 1e-12,
            "{w:?}"
        );
    }
}
