//! Backends: the rapier2d physics world and the idealised integrator.

mod api;
pub mod grid;
pub mod ideal;
pub mod rapier;
pub mod sensing;

pub use api::{Backend, BackendKind};

use crate::error::Result;
use crate::scenario::Scenario;

/// Builds the backend `kind` for `scenario`, at its initial state.
pub fn create(kind: BackendKind, scenario: &Scenario) -> Result<Box<dyn Backend>> {
    match kind {
        BackendKind::Ideal => Ok(Box::new(ideal::Ideal::new(scenario))),
        BackendKind::Rapier => Ok(Box::new(rapier::Rapier::new(scenario))),
    }
}
