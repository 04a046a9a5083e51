//! The rapier2d backend: robots as dynamic rigid bodies, obstacles as fixed
//! colliders, real collisions.
//!
//! - `world`: building the world from a scenario, forces, stepping, state and contacts;
//! - `bvh`: the default sensing, candidate lists from the broad phase's BVH;
//! - `sensors`: the alternative sensing, through sensor colliders;
//! - `convert`: what they share (nalgebra to glam and back, the bodies in a
//!   collider's user data).
//!
//! `world` uses `bvh` and `sensors`, and all three use `convert`; none of them
//! imports one above it (the layer test, `tests/it/layers.rs`, checks it).

mod bvh;
mod convert;
mod sensors;
mod world;

pub use bvh::QueryCounts;
pub use world::{Rapier, RapierSensing};
