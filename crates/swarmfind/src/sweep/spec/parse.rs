//! Reading and checking a sweep file: the base scenario, the seeds, the backend and the
//! grid keys (each a scenario key, each swept once), with located errors.

use std::collections::HashSet;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::Deserialize;
use toml::Value;
use toml::de::DeValue;

use super::dotted::{Seg, lookup, parse_key, path_string, set_path};
use super::sweep_file::{GridKey, MAX_RUNS, Sweep};
use crate::backend::BackendKind;
use crate::error::{Error, InputError, InputErrors, Result};
use crate::scenario::Scenario;
use crate::scenario::source::SourceMap;

/// A grid value as a `sweep.csv` cell: strings bare, everything else as TOML writes it.
fn cell_of(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    base: String,
    seeds: Option<Vec<i64>>,
    backend: Option<String>,
    /// Only checked here (a table); the grid is read from the located document, in file order.
    #[allow(dead_code)]
    grid: Option<toml::Table>,
}

/// A leaf of the `[grid]` table: key segments as written, the span of the key, the array.
struct Leaf<'d, 'a> {
    name: String,
    key_span: Range<usize>,
    values: &'d [toml::Spanned<DeValue<'a>>],
}

fn grid_leaves<'d, 'a>(
    table: &'d toml::de::DeTable<'a>,
    prefix: &str,
    src: &SourceMap,
    out: &mut Vec<Leaf<'d, 'a>>,
    errors: &mut Vec<InputError>,
) {
    let mut entries: Vec<_> = table.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    for (k, v) in entries {
        let name = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        match v.get_ref() {
            DeValue::Array(a) => out.push(Leaf {
                name,
                key_span: k.span(),
                values: &a[..],
            }),
            DeValue::Table(t) => grid_leaves(t, &name, src, out, errors),
            _ => errors.push(src.error_span(
                v.span(),
                &format!("grid.{name}"),
                format!("must be an array of the values to sweep, e.g. `\"{name}\" = [1.0, 2.0]`"),
            )),
        }
    }
}

/// The base scenario of a sweep (or falsification) file `what`, at `base`, as a
/// TOML table: an error at the file's `base` key when it cannot be read, or the
/// base's own located syntax error. Its keys are checked later, by loading it.
pub(crate) fn read_base(src: &SourceMap, base: &Path, what: &str, errors: &mut Vec<InputError>) -> Option<toml::Table> {
    match std::fs::read_to_string(base) {
        Err(e) => {
            errors.push(src.error_at(
                "base",
                format!(
                    "cannot read the base scenario {}: {e} (the path is relative to the {what})",
                    base.display()
                ),
            ));
            None
        }
        Ok(text) => match SourceMap::parse(&base.display().to_string(), &text) {
            Err(e) => {
                errors.push(e);
                None
            }
            Ok(_) => text.parse::<toml::Table>().ok(),
        },
    }
}

impl Sweep {
    /// Reads and checks a sweep file; `base` is resolved against its directory.
    pub fn from_file(path: &Path) -> Result<Sweep> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::read(path, source))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let mut s = Sweep::from_toml(&text, &path.display().to_string(), dir)?;
        s.file = path.to_path_buf();
        Ok(s)
    }

    /// Parses and checks sweep text; `file` names it in messages, `dir` is where `base` is looked for.
    pub fn from_toml(text: &str, file: &str, dir: &Path) -> Result<Sweep> {
        let src = SourceMap::parse(file, text).map_err(Error::input)?;
        let raw = RawSweep::deserialize(toml::de::Deserializer::from(src.document()))
            .map_err(|e| Error::input(src.serde_error(&e)))?;
        let mut errors = Vec::new();

        // The base scenario: readable, and TOML.
        let base = dir.join(&raw.base);
        let base_table = read_base(&src, &base, "sweep file", &mut errors);

        // Seeds.
        let mut seeds = Vec::new();
        let mut seen_seeds = HashSet::new();
        match &raw.seeds {
            Some(list) if list.is_empty() => errors.push(src.error_at(
                "seeds",
                "lists no seed; give at least one, e.g. `seeds = [1, 2, 3]`, or leave `seeds` out to use the base scenario's seed",
            )),
            Some(list) => {
                for (i, &s) in list.iter().enumerate() {
                    let at = format!("seeds[{i}]");
                    if s < 0 {
                        errors.push(src.error_at(&at, format!("a seed is a whole number >= 0, got {s}")));
                    } else if !seen_seeds.insert(s) {
                        errors.push(src.error_at(&at, format!("seed {s} is listed twice")));
                    } else {
                        seeds.push(s as u64);
                    }
                }
            }
            None => {
                let seed = base_table
                    .as_ref()
                    .and_then(|t| t.get("seed"))
                    .and_then(Value::as_integer)
                    .filter(|&s| s >= 0)
                    .unwrap_or(0);
                seeds.push(seed as u64);
            }
        }

        // Backend.
        let backend = match raw.backend.as_deref().map(BackendKind::from_str) {
            None => None,
            Some(Ok(b)) => Some(b),
            Some(Err(message)) => {
                errors.push(src.error_at("backend", message));
                None
            }
        };

        // The grid, in file order.
        let doc = src.document();
        let mut leaves = Vec::new();
        if let Some((_, g)) = doc.get_ref().iter().find(|(k, _)| k.get_ref() == "grid")
            && let DeValue::Table(t) = g.get_ref()
        {
            grid_leaves(t, "", &src, &mut leaves, &mut errors);
        }
        // File order, also when dotted keys interleave (`a.x = [..]`, `b = [..]`, `a.y = [..]`).
        leaves.sort_by_key(|l| l.key_span.start);
        let values_table: toml::Table = text.parse().unwrap_or_default();
        let mut grid: Vec<GridKey> = Vec::new();
        for leaf in leaves {
            let field = format!("grid.{}", leaf.name);
            let path = match parse_key(&leaf.name) {
                Ok(p) => p,
                Err(m) => {
                    errors.push(src.error_span(leaf.key_span, &field, m));
                    continue;
                }
            };
            if path == [Seg::Key("seed".into())] {
                errors.push(src.error_span(
                    leaf.key_span,
                    &field,
                    "sweep the seed with the top-level `seeds = [...]`, not in [grid]",
                ));
                continue;
            }
            if let Some(other) = grid
                .iter()
                .find(|g| g.path.starts_with(&path) || path.starts_with(&g.path))
            {
                errors.push(src.error_span(
                    leaf.key_span,
                    &field,
                    format!(
                        "overlaps the grid key `{}`: each scenario key may be swept once",
                        other.key
                    ),
                ));
                continue;
            }
            if leaf.values.is_empty() {
                errors.push(src.error_span(leaf.key_span, &field, "lists no value; give at least one"));
                continue;
            }
            let values = lookup(&values_table, &leaf.name).cloned().unwrap_or_default();
            let mut cells: Vec<String> = Vec::new();
            let mut keyed: HashSet<String> = HashSet::with_capacity(values.len());
            for (i, v) in values.iter().enumerate() {
                let canonical = v.to_string();
                if !keyed.insert(canonical.clone()) {
                    errors.push(src.error_span(
                        leaf.values[i].span(),
                        &format!("{field}[{i}]"),
                        format!("the value {canonical} is listed twice"),
                    ));
                }
                cells.push(cell_of(v));
            }
            if let Some(t) = &base_table {
                let mut probe = t.clone();
                if let Err(m) = set_path(&mut probe, &path, values[0].clone()) {
                    errors.push(src.error_span(leaf.key_span, &field, m));
                    continue;
                }
            }
            grid.push(GridKey {
                key: leaf.name,
                path,
                span: leaf.key_span,
                values,
                cells,
            });
        }

        let runs = grid
            .iter()
            .try_fold(seeds.len(), |n, g| n.checked_mul(g.values.len()))
            .filter(|&n| n <= MAX_RUNS);
        if runs.is_none() {
            errors.push(src.error_at(
                "grid",
                format!("the grid and the seeds make more than {MAX_RUNS} runs; split the sweep"),
            ));
        }
        if let Some(base_table) = base_table
            && errors.is_empty()
        {
            let sweep = Sweep {
                file: PathBuf::from(file),
                base,
                base_name: raw.base.clone(),
                base_table,
                seeds,
                backend,
                grid,
            };
            sweep.check_keys(&src, &mut errors);
            if errors.is_empty() {
                return Ok(sweep);
            }
        }
        Err(Error::Input(InputErrors::in_file_order(errors)))
    }

    /// Each grid key must name a scenario key: the base scenario with the key's
    /// first value must not fail with "unknown field" at that key.
    fn check_keys(&self, src: &SourceMap, errors: &mut Vec<InputError>) {
        for g in &self.grid {
            let mut table = self.base_table.clone();
            if set_path(&mut table, &g.path, g.values[0].clone()).is_err() {
                continue;
            }
            let Ok(probe) = toml::to_string(&table) else { continue };
            let Err(Error::Input(InputErrors(found))) = Scenario::from_toml(&probe, "probe") else {
                continue;
            };
            let full = path_string(&g.path);
            let unknown = found.iter().find_map(|e| {
                let name = e.message.strip_prefix("unknown field `")?.split('`').next()?;
                // The field is `parent.name` (`parent.name.name` from an older loader).
                let doubled = format!("{name}.{name}");
                let field = if e.field == doubled {
                    name.to_string()
                } else {
                    match e.field.strip_suffix(&format!(".{doubled}")) {
                        Some(parent) => format!("{parent}.{name}"),
                        None => e.field.clone(),
                    }
                };
                let within =
                    full == field || full.starts_with(&format!("{field}.")) || full.starts_with(&format!("{field}["));
                within.then_some((field, &e.message))
            });
            if let Some((field, message)) = unknown {
                errors.push(src.error_span(
                    g.span.clone(),
                    &format!("grid.{}", g.key),
                    format!("`{}` is not a scenario key: at `{field}`: {message}", g.key),
                ));
            }
        }
    }
}
