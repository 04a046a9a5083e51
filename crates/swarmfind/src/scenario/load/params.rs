//! `[params.vap]`, `[params.link]`, `[params.obstacle]`, `[params.target]`:
//! the paper's controller's parameters (Table I).

use super::check::Check;
use crate::model::{Bound, Params};

/// Checks Table I's parameters; warns of gains that switch a term off.
pub(super) fn table_i(params: &Params, c: &mut Check, warnings: &mut Vec<String>) {
    for (path, x, bound) in params.numeric() {
        let good = match bound {
            Bound::Positive => c.positive(path, x),
            Bound::NonNegative => c.non_negative(path, x),
        };
        if good && x == 0.0 && (path.ends_with("gain") || path.ends_with(".k1") || path.ends_with(".k3")) {
            warnings.push(format!("{path} = 0 switches that force term off"));
        }
    }
    let link = &params.link;
    if link.desired_distance >= link.range && link.range.is_finite() {
        c.err(
            "params.link.desired_distance",
            format!(
                "r0 = {} must be smaller than the neighbourhood radius r_alpha = params.link.range = {}",
                link.desired_distance, link.range
            ),
        );
    }
}

/// The strongest value of each field must be a number: the d = 0 limits of eqs. 15
/// and 19 and the slopes of eqs. 10 and 21 (finite gains can still overflow f64 there).
/// Only meaningful once every parameter is valid.
pub(super) fn strongest_fields(p: &Params, c: &mut Check) {
    let link0 = crate::control::link::magnitude(0.0, &p.link);
    let obst0 = crate::control::obstacle::magnitude(0.0, &p.obstacle);
    let checks = [
        (
            "params.link.k2",
            link0,
            "the d = 0 limit of eq. 15, k1 ((r0+k2)/k2 - 1) ((r0+k2)/k2)^2",
        ),
        (
            "params.obstacle.offset",
            obst0,
            "the d = 0 value of eq. 19, k_o ((r_beta+k_delta)/k_delta - 1) ((r_beta+k_delta)/k_delta)^2",
        ),
        (
            "params.vap.range",
            2.0 * p.vap.gain / p.vap.range,
            "the VAP slope 2 k_vap / r_delta",
        ),
        (
            "params.target.range",
            p.target.gain / p.target.range,
            "the target slope k_t / r_tau",
        ),
    ];
    for (path, x, what) in checks {
        if !(x.is_finite() && x < 1e150) {
            c.err(
                path,
                format!(
                    "{what} is {x:e}, beyond what a simulation can hold (at most 1e150); choose gentler parameters"
                ),
            );
        }
    }
}
