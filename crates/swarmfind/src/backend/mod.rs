//! Backends: the rapier2d physics world ([`rapier`]) and the idealised
//! integrator ([`ideal`]), behind one trait ([`Backend`]).

mod api;
mod contacts;
mod create;
mod grid;
pub mod ideal;
pub mod rapier;
pub mod sensing;

pub use api::{Backend, BackendKind};
pub use contacts::{Body, Contact, ContactTracker};
pub use create::{add_absent_robots, create, create_with_pool, create_with_ranges};
pub use grid::CellGrid;
