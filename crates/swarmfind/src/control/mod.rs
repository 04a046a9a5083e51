//! Controllers. The root holds the seam every controller is written against
//! ([`Controller`], [`ForceTerm`], [`SensingRanges`], [`Snapshot`] and what it
//! senses, [`WithTerms`]: extra terms on any controller); each controller, each
//! force term and the membership rules are a
//! module of their own: [`dang_horn`], the controller of Dang & Horn (2014),
//! section IV, with one module per force term ([`vap`], [`link`], [`obstacle`],
//! [`target`]); [`olfati_saber`], Olfati-Saber's (2006) flocking Algorithm 3;
//! [`membership`], free robots and members.

mod controller;
pub mod dang_horn;
pub mod link;
pub mod membership;
pub mod obstacle;
pub mod olfati_saber;
mod snapshot;
pub mod target;
pub mod vap;

pub use controller::{Controller, ControllerKind, ForceTerm, SensingRanges, WithTerms};
pub use snapshot::{Neighbours, Observation, ObstacleHit, ObstacleHits, Sensing, Snapshot, TargetState};
