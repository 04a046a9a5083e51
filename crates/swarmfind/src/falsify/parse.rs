//! Reading and checking a falsification file: the base scenario, the budget, the
//! seed, the backend, the objective and the `[vary]` keys, with located errors.

use std::collections::HashSet;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::Deserialize;
use toml::Value;
use toml::de::DeValue;

use super::objective::Objective;
use super::spec::{Dimension, Domain, Falsification, MAX_BUDGET, first_population};
use crate::backend::BackendKind;
use crate::error::{Error, InputError, InputErrors, Result};
use crate::scenario::Scenario;
use crate::scenario::source::SourceMap;
use crate::sweep::{Seg, get_path, parse_key, path_string, read_base, set_path};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFalsification {
    base: String,
    budget: i64,
    seed: Option<i64>,
    backend: Option<String>,
    objective: Option<String>,
    /// Read from the located document, in file order; only its presence is checked here.
    #[allow(dead_code)]
    vary: Option<toml::Table>,
}

/// A leaf of `[vary]`: the key's parts as written, the span of the key and of the value.
struct Leaf {
    parts: Vec<String>,
    key_span: Range<usize>,
    value_span: Range<usize>,
    /// The leaf's words, each with the span of its value and of its array's entries.
    words: Vec<(String, Range<usize>, Vec<Range<usize>>)>,
}

impl Leaf {
    /// Where the word's value (or its `index`-th entry) is; the leaf's value if it is not there.
    fn span(&self, word: &str, index: Option<usize>) -> Range<usize> {
        let Some((_, span, entries)) = self.words.iter().find(|(w, _, _)| w == word) else {
            return self.value_span.clone();
        };
        index.and_then(|i| entries.get(i)).unwrap_or(span).clone()
    }
}

/// The words a leaf of `[vary]` may hold.
const LEAF_WORDS: [&str; 3] = ["min", "max", "values"];

fn vary_leaves(
    table: &toml::de::DeTable<'_>,
    prefix: &[String],
    src: &SourceMap,
    out: &mut Vec<Leaf>,
    errors: &mut Vec<InputError>,
) {
    for (k, v) in table.iter() {
        let mut parts = prefix.to_vec();
        parts.push(k.get_ref().to_string());
        match v.get_ref() {
            DeValue::Table(t) if t.iter().any(|(w, _)| LEAF_WORDS.contains(&w.get_ref().as_ref())) => out.push(Leaf {
                parts,
                key_span: k.span(),
                value_span: v.span(),
                words: t
                    .iter()
                    .map(|(w, x)| {
                        let entries = match x.get_ref() {
                            DeValue::Array(a) => a.iter().map(|e| e.span()).collect(),
                            _ => Vec::new(),
                        };
                        let span = if LEAF_WORDS.contains(&w.get_ref().as_ref()) {
                            x.span()
                        } else {
                            w.span()
                        };
                        (w.get_ref().to_string(), span, entries)
                    })
                    .collect(),
            }),
            DeValue::Table(t) => vary_leaves(t, &parts, src, out, errors),
            _ => errors.push(src.error_span(
                v.span(),
                &format!("vary.{}", parts.join(".")),
                "must be `{ min = ..., max = ... }` (a real or whole-number range, or vectors of them) \
                 or `{ values = [...] }` (a discrete choice)",
            )),
        }
    }
}

/// The value at `parts` (as written) in `table`.
fn value_of<'t>(table: &'t toml::Table, parts: &[String]) -> Option<&'t Value> {
    let (first, rest) = parts.split_first()?;
    let mut cur = table.get(first)?;
    for p in rest {
        cur = cur.as_table()?.get(p)?;
    }
    Some(cur)
}

fn number(v: &Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// The domains of one leaf: one for a scalar range or a choice, one per component
/// for a range of vectors (with the component's index).
fn domains(
    leaf: &toml::Table,
    spans: &Leaf,
    field: &str,
    src: &SourceMap,
) -> std::result::Result<Vec<(Option<usize>, Domain)>, InputError> {
    let err = |word: &str, m: String| src.error_span(spans.span(word, None), &format!("{field}.{word}"), m);
    let err_at =
        |word: &str, i: usize, m: String| src.error_span(spans.span(word, Some(i)), &format!("{field}.{word}[{i}]"), m);
    if let Some(word) = leaf.keys().find(|k| !LEAF_WORDS.contains(&k.as_str())) {
        return Err(err(
            word,
            format!(
                "unknown word `{word}`; a key is varied over `{{ min = ..., max = ... }}` or `{{ values = [...] }}`"
            ),
        ));
    }
    match (leaf.get("min"), leaf.get("max"), leaf.get("values")) {
        (Some(_), _, Some(_)) | (_, Some(_), Some(_)) => Err(err(
            "values",
            "give either `values` (a discrete choice) or `min` and `max` (a range), not both".to_string(),
        )),
        (None, None, Some(values)) => {
            let Some(list) = values.as_array() else {
                return Err(err(
                    "values",
                    format!("must be an array of the values to choose from, got {values}"),
                ));
            };
            if list.is_empty() {
                return Err(err("values", "lists no value; give at least one".into()));
            }
            let mut seen = HashSet::new();
            for (i, v) in list.iter().enumerate() {
                if !seen.insert(v.to_string()) {
                    return Err(err_at("values", i, format!("the value {v} is listed twice")));
                }
            }
            Ok(vec![(None, Domain::Choice(list.clone()))])
        }
        (Some(min), Some(max), None) => match (min, max) {
            (Value::Array(lo), Value::Array(hi)) => {
                if lo.len() != hi.len() || lo.is_empty() {
                    return Err(err(
                        "max",
                        format!(
                            "has {} components and `min` has {}: give both the same number, at least one",
                            hi.len(),
                            lo.len()
                        ),
                    ));
                }
                let mut out = Vec::new();
                for (i, (a, b)) in lo.iter().zip(hi).enumerate() {
                    let d = range(a, b).map_err(|m| err_at("max", i, m))?;
                    out.push((Some(i), d));
                }
                Ok(out)
            }
            (Value::Array(_), _) | (_, Value::Array(_)) => Err(err(
                "max",
                "`min` and `max` must both be numbers, or both vectors of numbers".to_string(),
            )),
            (a, b) => Ok(vec![(None, range(a, b).map_err(|m| err("max", m))?)]),
        },
        (None, _, None) => Err(err("min", "is missing: a range needs `min` and `max`".into())),
        (_, None, None) => Err(err("max", "is missing: a range needs `min` and `max`".into())),
    }
}

/// A range from `min` to `max`: whole numbers if both are integers.
fn range(min: &Value, max: &Value) -> std::result::Result<Domain, String> {
    if let (Value::Integer(a), Value::Integer(b)) = (min, max) {
        return if a < b {
            Ok(Domain::Integer { min: *a, max: *b })
        } else {
            Err(format!("must be greater than `min` ({a}), got {b}"))
        };
    }
    match (number(min), number(max)) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() && a < b => Ok(Domain::Real { min: a, max: b }),
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() => {
            Err(format!("must be greater than `min` ({min}), got {max}"))
        }
        _ => Err(format!("`min` and `max` must be finite numbers, got {min} and {max}")),
    }
}

impl Falsification {
    /// Reads and checks a falsification file; `base` is resolved against its directory.
    pub fn from_file(path: &Path) -> Result<Falsification> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::read(path, source))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let mut f = Falsification::from_toml(&text, &path.display().to_string(), dir)?;
        f.file = path.to_path_buf();
        Ok(f)
    }

    /// Parses and checks falsification text; `file` names it in messages, `dir` is where `base` is looked for.
    pub fn from_toml(text: &str, file: &str, dir: &Path) -> Result<Falsification> {
        let src = SourceMap::parse(file, text).map_err(Error::input)?;
        let raw = RawFalsification::deserialize(toml::de::Deserializer::from(src.document()))
            .map_err(|e| Error::input(src.serde_error(&e)))?;
        let mut errors = Vec::new();

        let base = dir.join(&raw.base);
        let base_table = read_base(&src, &base, "falsification file", &mut errors);

        if raw.budget < 1 || raw.budget as u64 > MAX_BUDGET as u64 {
            errors.push(src.error_at(
                "budget",
                format!(
                    "the number of runs of the search, from 1 to {MAX_BUDGET}; got {}",
                    raw.budget
                ),
            ));
        }
        let seed = match raw.seed {
            Some(s) if s < 0 => {
                errors.push(src.error_at("seed", format!("a seed is a whole number >= 0, got {s}")));
                0
            }
            Some(s) => s as u64,
            None => 0,
        };
        let backend = match raw.backend.as_deref().map(BackendKind::from_str) {
            None => None,
            Some(Ok(b)) => Some(b),
            Some(Err(message)) => {
                errors.push(src.error_at("backend", message));
                None
            }
        };
        let objective = match raw.objective.as_deref().map(Objective::from_str) {
            None => Objective::default(),
            Some(Ok(o)) => o,
            Some(Err(message)) => {
                errors.push(src.error_at("objective", message));
                Objective::default()
            }
        };

        // The [vary] keys, in file order.
        let doc = src.document();
        let mut leaves = Vec::new();
        match doc.get_ref().iter().find(|(k, _)| k.get_ref() == "vary") {
            Some((_, v)) => match v.get_ref() {
                DeValue::Table(t) => vary_leaves(t, &[], &src, &mut leaves, &mut errors),
                _ => errors.push(src.error_at("vary", "must be a table of the scenario keys to vary")),
            },
            None => errors.push(src.error_span(
                0..0,
                "vary",
                "is missing: list the scenario keys to vary, e.g. `[vary]` then `\"params.link.k3\" = { min = 1.2, max = 2.4 }`",
            )),
        }
        leaves.sort_by_key(|l| l.key_span.start);
        if errors.is_empty() && leaves.is_empty() {
            errors.push(src.error_at("vary", "lists no key; vary at least one"));
        }
        let values_table: toml::Table = text.parse().unwrap_or_default();
        let mut dimensions: Vec<Dimension> = Vec::new();
        let mut taken: Vec<(Vec<Seg>, String)> = Vec::new();
        for leaf in &leaves {
            let name = leaf.parts.join(".");
            let field = format!("vary.{name}");
            let path = match parse_key(&name) {
                Ok(p) => p,
                Err(m) => {
                    errors.push(src.error_span(leaf.key_span.clone(), &field, m));
                    continue;
                }
            };
            if let Some((_, other)) = taken.iter().find(|(p, _)| p.starts_with(&path) || path.starts_with(p)) {
                errors.push(src.error_span(
                    leaf.key_span.clone(),
                    &field,
                    format!("overlaps the key `{other}`: each scenario key may be varied once"),
                ));
                continue;
            }
            taken.push((path.clone(), name.clone()));
            let vary = values_table.get("vary").and_then(Value::as_table);
            let Some(table) = vary.and_then(|v| value_of(v, &leaf.parts)).and_then(Value::as_table) else {
                continue;
            };
            let domains = match domains(table, leaf, &field, &src) {
                Ok(d) => d,
                Err(e) => {
                    errors.push(e);
                    continue;
                }
            };
            let is_seed = path == [Seg::Key("seed".into())];
            for (component, domain) in domains {
                let mut path = path.clone();
                if let Some(i) = component {
                    path.push(Seg::Index(i));
                }
                let key = path_string(&path);
                if is_seed {
                    let ok = match &domain {
                        Domain::Integer { min, .. } => *min >= 0,
                        Domain::Choice(v) => v.iter().all(|x| x.as_integer().is_some_and(|s| s >= 0)),
                        Domain::Real { .. } => false,
                    };
                    if !ok {
                        errors.push(src.error_span(
                            leaf.key_span.clone(),
                            &field,
                            "the seed takes whole numbers >= 0: `{ min = 0, max = 999 }` or `{ values = [0, 1, 2] }`",
                        ));
                        continue;
                    }
                }
                let mut base_value = base_table.as_ref().and_then(|t| get_path(t, &path)).cloned();
                if is_seed && base_value.is_none() {
                    base_value = Some(Value::Integer(0));
                }
                if let Some(t) = &base_table {
                    // Vector components must exist in the base; any other key can be made.
                    if component.is_some() && base_value.is_none() {
                        errors.push(src.error_span(
                            leaf.key_span.clone(),
                            &field,
                            format!(
                                "the base scenario has no `{key}`: write the vector `{name}` in the base (e.g. `[0.0, 0.0]`) so that its components can be varied"
                            ),
                        ));
                        continue;
                    }
                    if let Err(m) = set_path(&mut t.clone(), &path, domain.value_at(0.0)) {
                        errors.push(src.error_span(leaf.key_span.clone(), &field, m));
                        continue;
                    }
                }
                dimensions.push(Dimension {
                    key,
                    path,
                    domain,
                    base: base_value,
                });
            }
        }

        let population = first_population(dimensions.len());
        if errors.is_empty() && (raw.budget as u64) < population as u64 {
            errors.push(src.error_at(
                "budget",
                format!(
                    "is smaller than CMA-ES's first population, {population} runs for {} {}; give at least {population}",
                    dimensions.len(),
                    if dimensions.len() == 1 { "dimension" } else { "dimensions" }
                ),
            ));
        }
        if let Some(base_table) = base_table
            && errors.is_empty()
        {
            let f = Falsification {
                file: PathBuf::from(file),
                base,
                base_name: raw.base.clone(),
                base_table,
                budget: raw.budget as usize,
                seed,
                backend,
                objective,
                dimensions,
            };
            f.probe(&src, &leaves, &mut errors);
            if errors.is_empty() {
                return Ok(f);
            }
        }
        errors.sort_by_key(|e| (e.line, e.column));
        Err(Error::Input(InputErrors(errors)))
    }

    /// The base must be a valid scenario with every dimension at its smallest and at
    /// its largest value (and at each choice): an error there is the vary key's.
    fn probe(&self, src: &SourceMap, leaves: &[Leaf], errors: &mut Vec<InputError>) {
        let low: Vec<Value> = self.dimensions.iter().map(|d| d.domain.value_at(0.0)).collect();
        for (k, d) in self.dimensions.iter().enumerate() {
            let mut tries: Vec<Value> = match &d.domain {
                Domain::Choice(v) => v.clone(),
                other => vec![other.value_at(0.0), other.value_at(1.0)],
            };
            tries.dedup();
            for v in tries {
                let mut values = low.clone();
                values[k] = v.clone();
                if let Err(e) = Scenario::from_toml(&self.scenario_text(&values), "probe") {
                    let message = match &e {
                        Error::Input(InputErrors(found)) => found
                            .iter()
                            .map(|x| format!("at `{}`: {}", x.field, x.message))
                            .collect::<Vec<_>>()
                            .join("; "),
                        other => other.to_string(),
                    };
                    let span = leaves
                        .iter()
                        .find(|l| parse_key(&l.parts.join(".")).is_ok_and(|p| d.path.starts_with(&p)))
                        .map(|l| l.key_span.clone())
                        .unwrap_or(0..0);
                    errors.push(src.error_span(
                        span,
                        &format!("vary.{}", d.key),
                        format!(
                            "the base scenario with `{} = {v}` (the others at their `min`) is not valid: {message}",
                            d.key
                        ),
                    ));
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "duration = 1.0\n[[robots]]\nposition = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
                        [[robots]]\nposition = [30.0, 0.0]\n[target]\nkind = \"linear\"\np0 = [0.0, 0.0]\n";

    fn dir() -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("b.toml"), BASE).unwrap();
        d
    }

    fn error(text: &str) -> InputError {
        let d = dir();
        match Falsification::from_toml(text, "f.toml", d.path()) {
            Err(Error::Input(InputErrors(e))) => e[0].clone(),
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn a_file_becomes_dimensions_in_file_order() {
        let d = dir();
        let text = "base = \"b.toml\"\nbudget = 40\nseed = 3\nbackend = \"ideal\"\nobjective = \"closest_pair\"\n\
                    [vary]\n\"robots[0].velocity\" = { min = [-5.0, -1.0], max = [0.0, 1.0] }\n\
                    params.link.k3 = { min = 1, max = 3 }\nseed = { values = [4, 5] }\n";
        let f = Falsification::from_toml(text, "f.toml", d.path()).unwrap();
        assert_eq!(
            f.keys(),
            [
                "robots[0].velocity[0]",
                "robots[0].velocity[1]",
                "params.link.k3",
                "seed"
            ]
        );
        assert_eq!(
            (f.budget, f.seed, f.backend, f.objective),
            (40, 3, Some(BackendKind::Ideal), Objective::ClosestPair)
        );
        assert_eq!(f.dimensions[2].domain, Domain::Integer { min: 1, max: 3 });
        assert_eq!(f.dimensions[0].base, Some(Value::Float(0.0)));
        assert_eq!(f.dimensions[2].base, None);
        assert_eq!(f.dimensions[3].base, Some(Value::Integer(0)));
        let values = f.values_at(&[0.0, 1.0, 0.5, 1.0]);
        let t: toml::Table = f.scenario_text(&values).parse().unwrap();
        assert_eq!(t["robots"][0]["velocity"][0].as_float(), Some(-5.0));
        assert_eq!(t["robots"][0]["velocity"][1].as_float(), Some(1.0));
        assert_eq!(t["params"]["link"]["k3"].as_integer(), Some(2));
        assert_eq!(t["seed"].as_integer(), Some(5));
        // The base point: velocity 0 is at the top of [-5, 0] and the middle of [-1, 1];
        // k3 is not in the base, and its seed 0 is not among the choices: both stay.
        assert_eq!(f.base_point(&[0.1, 0.1, 0.1, 0.1]), [1.0, 0.5, 0.1, 0.1]);
    }

    #[test]
    fn errors_are_located() {
        let head = "base = \"b.toml\"\nbudget = 10\n";
        let e = error(&format!("{head}[vary]\nduration = {{ min = 2.0, max = 1.0 }}\n"));
        assert_eq!((e.line, e.field.as_str()), (4, "vary.duration.max"), "{e}");
        assert!(e.message.contains("greater than `min`"), "{e}");
        let e = error(&format!("{head}[vary]\nduration = {{ min = 1.0 }}\n"));
        assert!(e.message.contains("needs `min` and `max`"), "{e}");
        let e = error(&format!(
            "{head}[vary]\nduration = {{ min = 1.0, max = 2.0, step = 1 }}\n"
        ));
        assert_eq!(e.field, "vary.duration.step", "{e}");
        let e = error(&format!("{head}[vary]\nduration = 3.0\n"));
        assert_eq!((e.line, e.field.as_str()), (4, "vary.duration"), "{e}");
        let e = error(&format!("{head}[vary]\nseed = {{ values = [1, 1] }}\n"));
        assert!(e.message.contains("listed twice"), "{e}");
        let e = error(&format!("{head}[vary]\nseed = {{ min = 0.5, max = 2.0 }}\n"));
        assert!(e.message.contains("whole numbers"), "{e}");
        let e = error(&format!(
            "{head}[vary]\n\"robots[1].velocity\" = {{ min = [0.0, 0.0], max = [1.0, 1.0] }}\n"
        ));
        assert!(e.message.contains("has no `robots[1].velocity[0]`"), "{e}");
        let e = error(&format!(
            "{head}[vary]\n\"robots[0].velocity\" = {{ min = [0.0], max = [1.0, 1.0] }}\n"
        ));
        assert!(e.message.contains("same number"), "{e}");
        let e = error(&format!(
            "{head}[vary]\n\"params.link.kk\" = {{ min = 0.0, max = 1.0 }}\n"
        ));
        assert_eq!((e.line, e.column), (4, 1), "{e}");
        assert!(
            e.message.contains("is not valid") && e.message.contains("unknown field"),
            "{e}"
        );
        let e = error(&format!("{head}[vary]\nduration = {{ min = -1.0, max = 1.0 }}\n"));
        assert!(e.message.contains("`duration = -1.0`"), "{e}");
        let e = error("base = \"b.toml\"\nbudget = 0\n[vary]\nduration = { min = 1.0, max = 2.0 }\n");
        assert_eq!((e.line, e.field.as_str()), (2, "budget"), "{e}");
        let e =
            error("base = \"b.toml\"\nbudget = 5\nobjective = \"gap\"\n[vary]\nduration = { min = 1.0, max = 2.0 }\n");
        assert_eq!((e.line, e.field.as_str()), (3, "objective"), "{e}");
        let e = error("base = \"b.toml\"\nbudget = 3\n[vary]\nduration = { min = 1.0, max = 2.0 }\n");
        assert_eq!((e.line, e.field.as_str()), (2, "budget"), "{e}");
        assert!(e.message.contains("first population, 4 runs for 1 dimension;"), "{e}");
        let e = error("base = \"b.toml\"\nbudget = 5\n");
        assert_eq!(e.field, "vary", "{e}");
        let e = error("base = \"nope.toml\"\nbudget = 5\n[vary]\nduration = { min = 1.0, max = 2.0 }\n");
        assert_eq!((e.line, e.field.as_str()), (1, "base"), "{e}");
        let e = error("base = \"b.toml\"\nbudget = 5\nbudgets = 3\n");
        assert_eq!(e.line, 3, "{e}");
        let e = error(&format!(
            "{head}[vary]\nseed = {{ values = [1] }}\n\"seed\" = {{ values = [2] }}\n"
        ));
        assert_eq!(e.field, "(syntax)", "{e}");
        let e = error(&format!(
            "{head}[vary]\nrobots = {{ values = [1] }}\n\"robots[0].position\" = {{ values = [[1.0, 2.0]] }}\n"
        ));
        assert!(e.message.contains("overlaps the key `robots`"), "{e}");
    }
}
