//! Scenario files: the TOML schema, validation with located errors, generators.

pub mod generators;
mod load;
pub mod obstacle;
pub mod source;
mod spec;
pub mod stability_bound;
pub mod target;

pub use load::MAX_ROBOTS;
pub use obstacle::{Obstacle, ObstacleShape, SurfaceHit};
pub use spec::{RecordFormat, RobotInit, Scenario, ScenarioRecord};
pub use target::{Target, TargetState};
