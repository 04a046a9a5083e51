//! The sweep file: a base scenario, seeds, and a grid of scenario keys, each with its values.
//!
//! ```toml
//! base = "paper_fig8_9.toml"        # relative to the sweep file
//! seeds = [1, 2, 3]                 # each sets the scenario's `seed`
//! backend = "ideal"                 # optional
//! [grid]                            # any scenario key, by dotted path
//! "params.link.k3" = [1.2, 1.8]
//! duration = [300.0]
//! ```
//!
//! Runs are the cross product of the grid and the seeds. Run ids count from 0
//! with the grid keys in file order, the first key varying slowest and the
//! seeds fastest (like nested loops written in the order of the file, the seed
//! loop innermost).

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use toml::Value;
use toml::de::DeValue;

use crate::backend::BackendKind;
use crate::error::{Error, InputError, InputErrors, Result};
use crate::scenario::Scenario;
use crate::scenario::source::SourceMap;

/// The most runs one sweep may have.
pub const MAX_RUNS: usize = 1_000_000_000;

/// One step of a grid key's path into the scenario.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Seg {
    /// A table key.
    Key(String),
    /// An index into an array (`robots[2]`).
    Index(usize),
}

/// Splits `params.link.k3` or `robots[2].position` into segments.
fn parse_key(key: &str) -> std::result::Result<Vec<Seg>, String> {
    let mut segs = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() {
            return Err(format!(
                "`{key}` is not a dotted path of scenario keys (an empty name), e.g. `params.link.k3` or `robots[0].position`"
            ));
        }
        segs.push(Seg::Key(name.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']').filter(|_| rest.starts_with('['));
            let index = close.and_then(|c| rest[1..c].parse::<usize>().ok());
            match (close, index) {
                (Some(c), Some(i)) => {
                    segs.push(Seg::Index(i));
                    rest = &rest[c + 1..];
                }
                _ => {
                    return Err(format!(
                        "`{key}`: `{part}` is not `name` or `name[index]` (index a whole number from 0)"
                    ));
                }
            }
        }
    }
    Ok(segs)
}

/// The path as the scenario loader names fields: `a.b[2].c`.
fn path_string(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Sets the value at `path` in `table`, creating missing intermediate tables.
fn set_path(table: &mut toml::Table, path: &[Seg], value: Value) -> std::result::Result<(), String> {
    let Some((Seg::Key(first), rest)) = path.split_first() else {
        return Err("a grid key must start with a name".into());
    };
    if rest.is_empty() {
        table.insert(first.clone(), value);
        return Ok(());
    }
    let next = table
        .entry(first.clone())
        .or_insert_with(|| Value::Table(toml::Table::new()));
    set_in_value(next, first, rest, value)
}

fn set_in_value(cur: &mut Value, at: &str, path: &[Seg], value: Value) -> std::result::Result<(), String> {
    match (&path[0], cur) {
        (Seg::Key(_), Value::Table(t)) => set_path(t, path, value),
        (Seg::Index(i), Value::Array(a)) => {
            let len = a.len();
            let here = format!("{at}[{i}]");
            let slot = a
                .get_mut(*i)
                .ok_or_else(|| format!("`{at}` has {len} entries in the base scenario; there is no `{here}`"))?;
            if path.len() == 1 {
                *slot = value;
                Ok(())
            } else {
                set_in_value(slot, &here, &path[1..], value)
            }
        }
        (Seg::Key(k), other) => Err(format!(
            "`{at}` is {} in the base scenario, not a table, so it has no key `{k}`",
            kind_of(other)
        )),
        (Seg::Index(i), other) => Err(format!(
            "`{at}` is {} in the base scenario, not an array, so it has no entry [{i}]",
            kind_of(other)
        )),
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// A grid value as a `sweep.csv` cell: strings bare, everything else as TOML writes it.
fn cell_of(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// One grid key and its values.
#[derive(Debug, Clone)]
pub struct GridKey {
    /// The key as written in the sweep file (nested tables joined by dots); the `sweep.csv` header.
    pub key: String,
    path: Vec<Seg>,
    span: Range<usize>,
    /// The values, in file order.
    pub values: Vec<Value>,
    /// The values as `sweep.csv` cells.
    pub cells: Vec<String>,
}

/// Shard `k` of `n` (1-based): the runs whose `id % n == k - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, from 1 to `n`.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// Whether run `id` belongs to this shard.
    pub fn holds(self, id: usize) -> bool {
        id % self.n == self.k - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = || format!("expected K/N with 1 <= K <= N (shard K of N), e.g. 2/8; got `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if n == 0 {
            return Err(format!("the number of shards N must be at least 1; got `{s}`"));
        }
        if k == 0 || k > n {
            return Err(format!("the shard K must be from 1 to N = {n}; got `{s}`"));
        }
        Ok(Shard { k, n })
    }
}

/// One run of a sweep: its id, seed and the index of its value of each grid key.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunPoint {
    /// Run id, from 0.
    pub id: usize,
    /// The scenario's seed.
    pub seed: u64,
    /// For each grid key (in file order), the index of this run's value.
    pub values: Vec<usize>,
}

/// A parsed and checked sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file, as named.
    pub file: PathBuf,
    /// The base scenario file, resolved against the sweep file's directory.
    pub base: PathBuf,
    /// The base as the sweep file writes it (run labels use it, so that they do not
    /// depend on the directory the sweep was started from).
    pub base_name: String,
    base_table: toml::Table,
    /// The seeds, in file order (the base scenario's seed if the file lists none).
    pub seeds: Vec<u64>,
    /// The backend the sweep file asks for, if any.
    pub backend: Option<BackendKind>,
    /// The grid keys, in file order.
    pub grid: Vec<GridKey>,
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

impl Sweep {
    /// Reads and checks a sweep file; `base` is resolved against its directory.
    pub fn from_file(path: &Path) -> Result<Sweep> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })?;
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
        let base_table = match std::fs::read_to_string(&base) {
            Err(e) => {
                errors.push(src.error_at(
                    "base",
                    format!(
                        "cannot read the base scenario {}: {e} (the path is relative to the sweep file)",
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
        };

        // Seeds.
        let mut seeds = Vec::new();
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
                    } else if seeds.contains(&(s as u64)) {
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
            let mut keyed: Vec<String> = Vec::new();
            for (i, v) in values.iter().enumerate() {
                let canonical = v.to_string();
                if keyed.contains(&canonical) {
                    errors.push(src.error_span(
                        leaf.values[i].span(),
                        &format!("{field}[{i}]"),
                        format!("the value {canonical} is listed twice"),
                    ));
                }
                keyed.push(canonical);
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
        errors.sort_by_key(|e| (e.line, e.column));
        Err(Error::Input(InputErrors(errors)))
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

    /// Number of runs: the product of the grid's value counts, times the seeds.
    pub fn len(&self) -> usize {
        self.grid.iter().map(|g| g.values.len()).product::<usize>() * self.seeds.len()
    }

    /// Whether the sweep has no run (never: every key and `seeds` hold at least one value).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The grid keys as `sweep.csv` headers, in file order.
    pub fn keys(&self) -> Vec<String> {
        self.grid.iter().map(|g| g.key.clone()).collect()
    }

    /// Run `id`'s seed and values (`id < len()`): seeds vary fastest, the first grid key slowest.
    pub fn point(&self, id: usize) -> RunPoint {
        let mut rest = id;
        let seed = self.seeds[rest % self.seeds.len()];
        rest /= self.seeds.len();
        let mut values = vec![0; self.grid.len()];
        for (k, g) in self.grid.iter().enumerate().rev() {
            values[k] = rest % g.values.len();
            rest /= g.values.len();
        }
        RunPoint { id, seed, values }
    }

    /// The `sweep.csv` cells of run `id`'s grid values.
    pub fn cells(&self, point: &RunPoint) -> Vec<String> {
        self.grid
            .iter()
            .zip(&point.values)
            .map(|(g, &v)| g.cells[v].clone())
            .collect()
    }

    /// How run `point` is named: `base.toml [run 3: params.link.k3 = 1.8, seed = 2]`.
    pub fn label(&self, point: &RunPoint) -> String {
        let mut parts: Vec<String> = self
            .grid
            .iter()
            .zip(&point.values)
            .map(|(g, &v)| format!("{} = {}", g.key, g.values[v]))
            .collect();
        parts.push(format!("seed = {}", point.seed));
        format!("{} [run {}: {}]", self.base_name, point.id, parts.join(", "))
    }

    /// The scenario text of run `point`: the base with the run's grid values and seed set.
    pub fn scenario_text(&self, point: &RunPoint) -> String {
        let mut table = self.base_table.clone();
        for (g, &v) in self.grid.iter().zip(&point.values) {
            // Checked in `from_toml`: the path exists or can be made.
            let _ = set_path(&mut table, &g.path, g.values[v].clone());
        }
        table.insert("seed".into(), Value::Integer(point.seed as i64));
        toml::to_string(&table).expect("a TOML table always serializes")
    }

    /// The validated scenario of run `point`. An error names the run (see [`Sweep::label`]);
    /// its line and column are those of [`Sweep::scenario_text`], which a sweep saves as
    /// `runs/<id>/scenario.toml`.
    pub fn scenario(&self, point: &RunPoint) -> Result<Scenario> {
        let label = format!("{} (as runs/{}/scenario.toml)", self.label(point), point.id);
        let mut s = Scenario::from_toml(&self.scenario_text(point), &label)?;
        s.source = Some(self.base.clone());
        if s.name.is_empty() {
            s.name = self
                .base
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        Ok(s)
    }

    /// A fingerprint of the resolved sweep on `backend`: the base scenario's content
    /// (parsed, so comments and layout do not count), the seeds, the grid and the backend.
    pub fn fingerprint(&self, backend: BackendKind) -> String {
        #[derive(Serialize)]
        struct Canonical<'a> {
            format: u32,
            base: String,
            seeds: &'a [u64],
            grid: Vec<(String, Vec<String>)>,
            backend: &'a str,
        }
        let c = Canonical {
            format: 1,
            base: toml::to_string(&self.base_table).unwrap_or_default(),
            seeds: &self.seeds,
            grid: self
                .grid
                .iter()
                .map(|g| (path_string(&g.path), g.values.iter().map(Value::to_string).collect()))
                .collect(),
            backend: backend.name(),
        };
        let json = serde_json::to_string(&c).expect("plain data always serializes");
        format!("{:016x}", fnv1a64(json.as_bytes()))
    }
}

/// The value at a dotted key of the sweep file's `[grid]`, following nested tables
/// and quoted keys alike (`"a.b" = [...]` or `a.b = [...]`).
fn lookup<'t>(root: &'t toml::Table, name: &str) -> Option<&'t Vec<Value>> {
    fn walk<'t>(t: &'t toml::Table, name: &str) -> Option<&'t Vec<Value>> {
        if let Some(Value::Array(a)) = t.get(name) {
            return Some(a);
        }
        for (k, v) in t {
            if let Value::Table(sub) = v
                && let Some(rest) = name.strip_prefix(k.as_str()).and_then(|r| r.strip_prefix('.'))
                && let Some(a) = walk(sub, rest)
            {
                return Some(a);
            }
        }
        None
    }
    walk(root.get("grid")?.as_table()?, name)
}

/// 64-bit FNV-1a: small, stable across platforms and Rust versions (unlike `DefaultHasher`).
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_into_paths() {
        assert_eq!(
            parse_key("robots[2].position").unwrap(),
            vec![Seg::Key("robots".into()), Seg::Index(2), Seg::Key("position".into())]
        );
        assert_eq!(path_string(&parse_key("params.link.k3").unwrap()), "params.link.k3");
        assert!(parse_key("params..k3").is_err());
        assert!(parse_key("robots[x]").is_err());
        assert!(parse_key("robots[1").is_err());
    }

    #[test]
    fn set_path_creates_tables_and_refuses_non_tables() {
        let mut t: toml::Table = "duration = 10.0\n[[robots]]\nposition = [1.0, 2.0]\n".parse().unwrap();
        set_path(&mut t, &parse_key("params.link.k3").unwrap(), Value::Float(1.8)).unwrap();
        assert_eq!(t["params"]["link"]["k3"].as_float(), Some(1.8));
        set_path(
            &mut t,
            &parse_key("robots[0].position").unwrap(),
            Value::Array(vec![Value::Float(5.0), Value::Float(6.0)]),
        )
        .unwrap();
        assert_eq!(t["robots"][0]["position"][0].as_float(), Some(5.0));
        let e = set_path(&mut t, &parse_key("duration.x").unwrap(), Value::Float(1.0)).unwrap_err();
        assert!(e.contains("`duration` is a float"), "{e}");
        let e = set_path(&mut t, &parse_key("robots[3].position").unwrap(), Value::Float(1.0)).unwrap_err();
        assert!(e.contains("has 1 entries"), "{e}");
    }

    #[test]
    fn shards_parse() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { k: 2, n: 3 }));
        for bad in ["0/3", "4/3", "x", "1/0", "1", "/3", "1/3/4", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let s = Shard { k: 2, n: 3 };
        assert_eq!((0..9).filter(|&i| s.holds(i)).collect::<Vec<_>>(), vec![1, 4, 7]);
    }

    #[test]
    fn grid_keys_in_file_order_and_run_points() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("b.toml"),
            "duration = 1.0\n[[robots]]\nposition = [0.0, 0.0]\n[target]\nkind = \"linear\"\n",
        )
        .unwrap();
        let text = "base = \"b.toml\"\nseeds = [7, 8]\n[grid]\nparams.link.k3 = [1.0, 2.0, 3.0]\n\
                    duration = [5.0, 6.0]\nparams.vap.gain = [2.4]\n";
        let s = Sweep::from_toml(text, "s.toml", dir.path()).unwrap();
        assert_eq!(s.keys(), ["params.link.k3", "duration", "params.vap.gain"]);
        assert_eq!(s.len(), 12);
        let p = s.point(7);
        // 7 = ((k3 1 * 2 + duration 1) * 1 + gain 0) * 2 + seed 1
        assert_eq!((p.seed, p.values.clone()), (8, vec![1, 1, 0]));
        assert_eq!(s.cells(&p), ["2.0", "6.0", "2.4"]);
        assert_eq!(
            s.label(&p),
            "b.toml [run 7: params.link.k3 = 2.0, duration = 6.0, params.vap.gain = 2.4, seed = 8]"
        );
        let t: toml::Table = s.scenario_text(&p).parse().unwrap();
        assert_eq!((t["duration"].as_float(), t["seed"].as_integer()), (Some(6.0), Some(8)));
        assert_eq!(t["params"]["link"]["k3"].as_float(), Some(2.0));
        assert_eq!(s.point(0).values, vec![0, 0, 0]);
        assert_eq!(s.point(11).values, vec![2, 1, 0]);
        // Without seeds, the base scenario's own seed (0 here) is the one seed.
        let s = Sweep::from_toml("base = \"b.toml\"\n", "s.toml", dir.path()).unwrap();
        assert_eq!((s.seeds.clone(), s.len()), (vec![0], 1));
    }

    #[test]
    fn fnv_reference_values() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
    }
}
