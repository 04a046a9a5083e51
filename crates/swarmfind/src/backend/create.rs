//! Building a backend for a scenario, with the ranges its controller senses
//! with and the robots its `add` events put into the world later.

use std::sync::Arc;

use super::{Backend, BackendKind, ideal, rapier};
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
/// [`Scenario::widen_for_sensing`]).
pub fn create_with_ranges(kind: BackendKind, scenario: &Scenario, ranges: SensingRanges) -> Result<Box<dyn Backend>> {
    create_with_pool(kind, scenario, ranges, None)
}

/// Like [`create_with_ranges`], with threads for the backend's own work (the
/// ideal backend's sensing and integration, the rapier backend's filtering of
/// its candidate lists; rapier's step stays on one thread):
/// the same results to the last bit for any number of threads.
pub fn create_with_pool(
    kind: BackendKind,
    scenario: &Scenario,
    ranges: SensingRanges,
    pool: Option<Arc<rayon::ThreadPool>>,
) -> Result<Box<dyn Backend>> {
    // Imperfect sensing: a margin, so that the sensing layer can cut the sensed sets.
    let ranges = scenario.widen_for_sensing(ranges);
    // Unicycles: a margin, so that the hand points' sets can be cut (`sim::unicycle_hands`).
    let ranges = scenario.widen_for_hands(ranges);
    let mut backend: Box<dyn Backend> = match kind {
        BackendKind::Ideal => Box::new(ideal::Ideal::with_ranges(scenario, ranges, pool)),
        BackendKind::Rapier => {
            let mut r = rapier::Rapier::with_ranges(scenario, ranges, rapier::RapierSensing::default());
            r.set_threads(pool);
            Box::new(r)
        }
    };
    add_absent_robots(backend.as_mut(), scenario)?;
    Ok(backend)
}

/// Appends the robots of the scenario's `add` events to `backend`, absent until
/// their events ([`Backend::add_absent`]), unless it has them already.
pub fn add_absent_robots(backend: &mut dyn Backend, scenario: &Scenario) -> Result<()> {
    let have = backend.positions().len();
    for (k, (_, body)) in scenario.imperfect.added().enumerate() {
        if scenario.robots.len() + k < have {
            continue;
        }
        backend.add_absent(&crate::scenario::RobotInit {
            position: body.position,
            velocity: body.velocity,
            mass: body.mass,
            radius: body.radius,
            unicycle: None,
        })?;
    }
    Ok(())
}
