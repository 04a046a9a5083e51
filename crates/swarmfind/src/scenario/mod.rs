//! Scenario files: the TOML schema, validation with located errors, generators,
//! and the stability bound of a scenario's step.

pub mod generators;
mod load;
mod obstacle;
pub mod source;
mod spec;
pub mod stability_bound;
mod target;

pub use load::MAX_ROBOTS;
pub(crate) use obstacle::signed_area;
pub use obstacle::{Obstacle, ObstacleShape, SurfaceHit};
pub use spec::{RecordFormat, RobotInit, Scenario, ScenarioRecord};
pub use target::Target;
