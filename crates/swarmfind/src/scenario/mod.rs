//! Scenario files: the TOML schema, validation with located errors, generators,
//! and the stability bound of a scenario's step.

mod catalogue;
pub mod generators;
mod load;
mod obstacle;
pub mod source;
mod spec;
pub mod stability_bound;
mod target;

pub(crate) use catalogue::{
    Catalogue, ControllerEntry, FormatEntry, ParseParams, RuleEntry, TermEntry, builtin as builtin_catalogue,
    install as install_catalogue, params_reader,
};
pub use load::MAX_ROBOTS;
pub(crate) use obstacle::signed_area;
pub use obstacle::{Obstacle, ObstacleShape, SurfaceHit};
pub use spec::{RecordFormat, RegisteredParams, RobotInit, Scenario, ScenarioRecord, TermRecord};
pub use target::Target;
