//! The rapier2d backend: robots as dynamic rigid bodies, obstacles as fixed
//! colliders, real collisions.
//!
//! - `world`: building the world from a scenario, forces, stepping, state and contacts;
//! - `bvh`: the default sensing, candidate lists from the broad phase's BVH;
//! - `sensors`: the alternative sensing, through sensor colliders.

mod bvh;
mod sensors;
mod world;

pub use bvh::QueryCounts;
pub use world::{Rapier, RapierSensing};
