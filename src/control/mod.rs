//! The controller of Dang & Horn (2014), section IV: one module per force term.

pub mod controller;
pub mod link;
pub mod membership;
pub mod obstacle;
pub mod params;
pub mod snapshot;
pub mod stability;
pub mod target;
pub mod vap;

pub use controller::{forces, forces_par};
pub use membership::{MembershipKind, MembershipRule, PaperRule};
pub use params::{FarField, LinkParams, ObstacleParams, Params, TargetParams, VapParams};
pub use snapshot::{Neighbours, ObstacleHit, ObstacleHits, Sensing, Snapshot};
pub use target::TargetState;
