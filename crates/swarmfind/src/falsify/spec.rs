//! The checked falsification file: a base scenario, the keys to vary over a box,
//! and how each coordinate of the unit box `[0, 1]^d` becomes a scenario value.
//!
//! ```toml
//! base = "ring.toml"           # relative to this file
//! budget = 300                 # runs of the search
//! seed = 1                     # the search's own seed
//! backend = "ideal"            # optional (default rapier)
//! objective = "clearance"      # optional (the default)
//! [vary]
//! "robots[0].velocity" = { min = [-12.0, -1.0], max = [0.0, 1.0] }   # one dimension per component
//! "params.link.k3" = { min = 1.2, max = 2.4 }
//! seed = { values = [0, 1, 2] }                                       # a discrete choice
//! ```

use std::path::PathBuf;

use toml::Value;

use super::objective::Objective;
use crate::backend::BackendKind;
use crate::error::Result;
use crate::scenario::Scenario;
use crate::sweep::{Seg, set_path};

/// The most runs one falsification may have.
pub const MAX_BUDGET: usize = 1_000_000;

/// Where one dimension's values lie.
#[derive(Debug, Clone, PartialEq)]
pub enum Domain {
    /// A real value from `min` to `max`.
    Real {
        /// The smallest value.
        min: f64,
        /// The largest value.
        max: f64,
    },
    /// A whole number from `min` to `max`, each equally wide in the unit box.
    Integer {
        /// The smallest value.
        min: i64,
        /// The largest value.
        max: i64,
    },
    /// One of the listed values, each equally wide in the unit box.
    Choice(Vec<Value>),
}

impl Domain {
    /// The value at `u` in `[0, 1]` (clamped): `min + u (max - min)` for a real
    /// value (exactly `min` and `max` at the ends), the `floor(u n)`-th of `n`
    /// whole numbers or choices.
    pub fn value_at(&self, u: f64) -> Value {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        let pick = |n: usize| ((u * n as f64).floor() as usize).min(n - 1);
        match self {
            Domain::Real { min, max } => Value::Float(if u >= 1.0 {
                *max
            } else if u <= 0.0 {
                *min
            } else {
                (min + u * (max - min)).clamp(*min, *max)
            }),
            Domain::Integer { min, max } => {
                let n = (max - min) as u64 + 1;
                Value::Integer(min + pick(n as usize) as i64)
            }
            Domain::Choice(values) => values[pick(values.len())].clone(),
        }
    }

    /// Where `value` lies in the unit box (clamped into it), the middle of its
    /// cell for whole numbers and choices; `None` for a value of another kind or
    /// a choice not listed.
    pub fn normalise(&self, value: &Value) -> Option<f64> {
        let number = |v: &Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        match self {
            Domain::Real { min, max } => Some(((number(value)? - min) / (max - min)).clamp(0.0, 1.0)),
            Domain::Integer { min, max } => {
                let v = value.as_integer()?.clamp(*min, *max);
                Some(((v - min) as f64 + 0.5) / ((max - min) as f64 + 1.0))
            }
            Domain::Choice(values) => {
                let k = values.iter().position(|c| c == value)?;
                Some((k as f64 + 0.5) / values.len() as f64)
            }
        }
    }
}

/// One coordinate of the search: a scenario key (a component of a vector key
/// counts as its own) and its domain.
#[derive(Debug, Clone)]
pub struct Dimension {
    /// The key as the outputs name it: `robots[0].velocity[1]`, `seed`.
    pub key: String,
    pub(crate) path: Vec<Seg>,
    /// Its values.
    pub domain: Domain,
    /// Its value in the base scenario (the seed's default 0 if the base has none),
    /// where the shrink moves it back to; `None` when the base does not set it.
    pub base: Option<Value>,
}

/// A parsed and checked falsification file.
#[derive(Debug, Clone)]
pub struct Falsification {
    /// The falsification file, as named.
    pub file: PathBuf,
    /// The base scenario file, resolved against the falsification file's directory.
    pub base: PathBuf,
    /// The base as the file writes it.
    pub base_name: String,
    pub(crate) base_table: toml::Table,
    /// Runs of the search.
    pub budget: usize,
    /// The search's seed.
    pub seed: u64,
    /// The backend the file asks for, if any.
    pub backend: Option<BackendKind>,
    /// What the search minimises.
    pub objective: Objective,
    /// The coordinates, in file order (a vector key's components in order).
    pub dimensions: Vec<Dimension>,
}

/// CMA-ES's first population for `d` dimensions, the usual `4 + floor(3 ln d)`: the
/// smallest budget a falsification of `d` dimensions can spend.
pub fn first_population(d: usize) -> usize {
    4 + (3.0 * (d.max(1) as f64).ln()).floor() as usize
}

impl Falsification {
    /// The dimensions' keys, in order.
    pub fn keys(&self) -> Vec<String> {
        self.dimensions.iter().map(|d| d.key.clone()).collect()
    }

    /// The scenario values at the point `u` of the unit box.
    pub fn values_at(&self, u: &[f64]) -> Vec<Value> {
        self.dimensions
            .iter()
            .zip(u)
            .map(|(d, &x)| d.domain.value_at(x))
            .collect()
    }

    /// The base scenario's values in the unit box (clamped into the box); a key
    /// the base does not set stays at `fallback`'s coordinate.
    pub fn base_point(&self, fallback: &[f64]) -> Vec<f64> {
        self.dimensions
            .iter()
            .zip(fallback)
            .map(|(d, &f)| d.base.as_ref().and_then(|v| d.domain.normalise(v)).unwrap_or(f))
            .collect()
    }

    /// The scenario text with `values` (one per dimension) written into the base.
    pub fn scenario_text(&self, values: &[Value]) -> String {
        let mut table = self.base_table.clone();
        for (d, v) in self.dimensions.iter().zip(values) {
            // Checked when the file was read: the path exists or can be made.
            let _ = set_path(&mut table, &d.path, v.clone());
        }
        toml::to_string(&table).expect("a TOML table always serializes")
    }

    /// The validated scenario with `values`; `label` names it in errors.
    pub fn scenario(&self, values: &[Value], label: &str) -> Result<Scenario> {
        Scenario::from_toml_of(&self.scenario_text(values), label, &self.base)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_values_span_the_box_and_normalise_back() {
        let d = Domain::Real { min: -12.0, max: 0.1 };
        assert_eq!(d.value_at(0.0), Value::Float(-12.0));
        assert_eq!(d.value_at(1.0), Value::Float(0.1));
        assert_eq!(d.value_at(7.0), Value::Float(0.1));
        assert_eq!(d.value_at(-1.0), Value::Float(-12.0));
        assert_eq!(d.value_at(f64::NAN), Value::Float(-12.0));
        assert_eq!(d.value_at(0.5), Value::Float(-12.0 + 0.5 * 12.1));
        let u = d.normalise(&Value::Float(-3.0)).unwrap();
        assert!((u - 9.0 / 12.1).abs() < 1e-15, "{u}");
        assert_eq!(d.normalise(&Value::Integer(5)), Some(1.0));
        assert_eq!(d.normalise(&Value::String("x".into())), None);
    }

    #[test]
    fn whole_numbers_and_choices_have_equal_cells() {
        let d = Domain::Integer { min: 2, max: 4 };
        let picks: Vec<Value> = [0.0, 0.33, 0.34, 0.66, 0.67, 1.0]
            .iter()
            .map(|&u| d.value_at(u))
            .collect();
        let ints: Vec<i64> = picks.iter().map(|v| v.as_integer().unwrap()).collect();
        assert_eq!(ints, [2, 2, 3, 3, 4, 4]);
        assert_eq!(d.normalise(&Value::Integer(3)), Some(0.5));
        assert_eq!(d.value_at(d.normalise(&Value::Integer(4)).unwrap()), Value::Integer(4));
        let c = Domain::Choice(vec![Value::String("a".into()), Value::String("b".into())]);
        assert_eq!(c.value_at(0.49), Value::String("a".into()));
        assert_eq!(c.value_at(0.5), Value::String("b".into()));
        assert_eq!(c.normalise(&Value::String("b".into())), Some(0.75));
        assert_eq!(c.normalise(&Value::String("z".into())), None);
    }
}
