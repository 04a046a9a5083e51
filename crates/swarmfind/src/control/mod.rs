//! Controllers: the seam ([`Controller`], [`ForceTerm`], [`SensingRanges`]), the
//! controller of Dang & Horn (2014), section IV, with one module per force term,
//! Olfati-Saber's (2006) flocking Algorithm 3 ([`OlfatiSaber`]), and membership.

pub mod controller;
pub mod dang_horn;
pub mod link;
pub mod membership;
pub mod obstacle;
pub mod olfati_saber;
pub mod snapshot;
pub mod target;
pub mod vap;

pub use controller::{Controller, ControllerKind, ForceTerm, SensingRanges};
pub use dang_horn::DangHorn;
pub use membership::{MembershipKind, MembershipRule, PaperRule};
pub use olfati_saber::{BetaObstacle, OlfatiSaber};
pub use snapshot::{Neighbours, Observation, ObstacleHit, ObstacleHits, Sensing, Snapshot};
pub use target::TargetState;
