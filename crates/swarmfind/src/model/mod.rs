//! The model the controllers act on, below every other layer but the error
//! type: the parameters (Table I and Olfati-Saber's), the robots (point masses
//! and unicycles), their imperfections (actuation limits, sensing errors) and
//! the fault events (docs/MODEL.md).

pub mod actuation;
mod events;
mod imperfections;
mod olfati_saber_params;
mod params;
pub mod unicycle;
pub(crate) mod value;

pub use events::{AddedRobot, Event, EventKind};
pub use imperfections::{Imperfections, SensingErrors};
pub use olfati_saber_params::OlfatiSaberParams;
pub(crate) use params::Bound;
pub use params::{FarField, LinkParams, ObstacleParams, Params, TargetParams, VapParams};
