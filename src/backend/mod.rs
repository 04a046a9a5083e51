//! Backends: the rapier2d physics world and the idealised integrator.

mod api;
pub mod contacts;
pub mod grid;
pub mod ideal;
pub mod rapier;
pub mod sensing;

pub use api::{Backend, BackendKind};

use crate::control::SensingRanges;
use crate::error::Result;
use crate::scenario::Scenario;

/// Builds the backend `kind` for `scenario`, at its initial state, sensing with
/// the ranges of the scenario's controller.
pub fn create(kind: BackendKind, scenario: &Scenario) -> Result<Box<dyn Backend>> {
    create_with_ranges(kind, scenario, scenario.sensing_ranges())
}

/// Builds the backend `kind` for `scenario`, sensing with `ranges` (widened by
/// the margin of the scenario's imperfect sensing, if any:
/// [`Imperfections::widen`](crate::control::imperfect::Imperfections::widen)).
pub fn create_with_ranges(kind: BackendKind, scenario: &Scenario, ranges: SensingRanges) -> Result<Box<dyn Backend>> {
    // Imperfect sensing: a margin, so that the sensing layer can cut the sensed sets.
    let ranges = scenario.imperfect.widen(ranges, scenario.dt);
    match kind {
        BackendKind::Ideal => Ok(Box::new(ideal::Ideal::with_ranges(scenario, ranges))),
        BackendKind::Rapier => Ok(Box::new(rapier::Rapier::with_ranges(
            scenario,
            ranges,
            rapier::RapierSensing::default(),
        ))),
    }
}
