//! The library's layers, read from its sources: no module imports a module of
//! a higher layer, no files import each other in a circle, and every public
//! item has one path (no glob re-export; a `pub use` re-exports only from a
//! private module of the same file).
//!
//! The order, bottom-up (the crate-level docs of `src/lib.rs` say what each
//! layer is); modules of one layer do not import each other:
//!
//! | layer | modules |
//! |---|---|
//! | 0 | `error` |
//! | 1 | `model`, `threads` |
//! | 2 | `control` |
//! | 3 | `scenario` |
//! | 4 | `backend` |
//! | 5 | `record` |
//! | 6 | `sim`, `registry` |
//! | 7 | `compare`, `sweep`, `geometry` |
//! | 8 | `falsify` |
//! | 9 | `plot`, `replay`, `testing` |
//!
//! What counts as an import: every `crate::…`, `super::…` and `self::…` path in
//! the code of a file (comments and `#[cfg(test)] mod tests` left out: a test
//! may use the whole crate), followed through the `pub use` of `mod.rs` files
//! to the file that defines the item.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The layers, bottom-up.
const LAYERS: &[&[&str]] = &[
    &["error"],
    &["model", "threads"],
    &["control"],
    &["scenario"],
    &["backend"],
    &["record"],
    &["sim", "registry"],
    &["compare", "sweep", "geometry"],
    &["falsify"],
    &["plot", "replay", "testing"],
];

/// A module path inside the crate (`[]` is the crate root).
type ModPath = Vec<String>;

/// The library's sources: module path -> code (comments and tests removed).
struct Sources {
    files: BTreeMap<ModPath, String>,
    /// Per module, its re-exports: name -> the child module it comes from.
    reexports: BTreeMap<ModPath, BTreeMap<String, ModPath>>,
}

/// The module path of a source file, relative to `src/`.
fn module_of(rel: &str) -> ModPath {
    let stem = rel.strip_suffix(".rs").expect("a .rs file");
    let mut parts: Vec<String> = stem.split('/').map(str::to_string).collect();
    if parts.last().is_some_and(|p| p == "mod") || parts == ["lib"] {
        parts.pop();
    }
    parts
}

/// The code of a file: line comments and the test module left out.
fn code(text: &str) -> String {
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]")
            && lines.peek().is_some_and(|next| {
                next.trim_start()
                    .trim_start_matches("pub(crate) ")
                    .starts_with("mod tests")
            })
        {
            break;
        }
        out.push_str(match line.find("//") {
            Some(k) => &line[..k],
            None => line,
        });
        out.push('\n');
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Every path that starts with `crate::`, `super::` or `self::`, as its
/// segments; `a::{b, c::d}` gives `a::b` and `a::c::d`.
fn paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < bytes.len() {
        let starts = ["crate::", "super::", "self::"]
            .iter()
            .find(|p| bytes[i..].iter().take(p.len()).copied().eq(p.chars()));
        match starts {
            Some(p) if i == 0 || !is_ident(bytes[i - 1]) => {
                let (found, end) = tree(&bytes, i, Vec::new());
                out.extend(found);
                i = end.max(i + p.len());
            }
            _ => i += 1,
        }
    }
    out
}

/// The paths of the use tree at `bytes[i..]`, under `prefix`; and where it ends.
fn tree(bytes: &[char], mut i: usize, prefix: Vec<String>) -> (Vec<Vec<String>>, usize) {
    let mut segs = prefix;
    loop {
        let start = i;
        while i < bytes.len() && is_ident(bytes[i]) {
            i += 1;
        }
        if i > start {
            segs.push(bytes[start..i].iter().collect());
        }
        if bytes[i..].starts_with(&[':', ':']) {
            i += 2;
            if bytes.get(i) == Some(&'{') {
                let mut out = Vec::new();
                i += 1;
                loop {
                    while bytes.get(i).is_some_and(|c| c.is_whitespace() || *c == ',') {
                        i += 1;
                    }
                    if i >= bytes.len() || bytes[i] == '}' {
                        return (out, i + 1);
                    }
                    let (found, end) = tree(bytes, i, segs.clone());
                    out.extend(found);
                    i = end;
                    // `x as y`, `self`: skip to the next item.
                    while i < bytes.len() && bytes[i] != ',' && bytes[i] != '}' {
                        i += 1;
                    }
                }
            }
            continue;
        }
        return (vec![segs], i);
    }
}

/// The bodies of the statements of `code` that begin a line with `keyword`
/// (`"pub use "`): the text after it, up to the `;`.
fn statements<'a>(code: &'a str, keyword: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    let mut at = 0;
    for line in code.split_inclusive('\n') {
        let t = line.trim_start();
        if let Some(body) = t.strip_prefix(keyword) {
            let start = at + (line.len() - body.len());
            let end = code[start..].find(';').map_or(code.len(), |k| start + k);
            out.push(code[start..end].trim());
        }
        at += line.len();
    }
    out
}

impl Sources {
    /// Reads `files` (path relative to `src/` -> text).
    fn new(files: &BTreeMap<String, String>) -> Sources {
        let files: BTreeMap<ModPath, String> = files.iter().map(|(rel, text)| (module_of(rel), code(text))).collect();
        let mut reexports = BTreeMap::new();
        for (module, code) in &files {
            let mut map = BTreeMap::new();
            for rest in statements(code, "pub use ")
                .into_iter()
                .chain(statements(code, "pub(crate) use "))
            {
                for p in paths(&format!("self::{rest}")) {
                    if p.len() >= 3 {
                        let child: ModPath = module.iter().cloned().chain([p[1].clone()]).collect();
                        map.insert(p.last().unwrap().clone(), child);
                    }
                }
            }
            reexports.insert(module.clone(), map);
        }
        Sources { files, reexports }
    }

    /// The file module that a path used in `from` names (`None`: outside the crate's files).
    fn resolve(&self, from: &ModPath, path: &[String]) -> Option<ModPath> {
        let mut full: ModPath = match path[0].as_str() {
            "crate" => Vec::new(),
            "self" => from.clone(),
            _ => from.clone(),
        };
        let mut rest = &path[1..];
        if path[0] == "super" {
            full.pop();
            while rest.first().is_some_and(|s| s == "super") {
                full.pop();
                rest = &rest[1..];
            }
        }
        full.extend(rest.iter().cloned());
        // The longest prefix that is a file, then through its re-exports.
        let mut k = full.len();
        while k > 0 && !self.files.contains_key(&full[..k]) {
            k -= 1;
        }
        let mut module = full[..k].to_vec();
        if let Some(name) = full.get(k) {
            while let Some(child) = self.reexports.get(&module).and_then(|m| m.get(name)) {
                if !self.files.contains_key(child) || child == &module {
                    break;
                }
                module = child.clone();
            }
        }
        Some(module)
    }

    /// Every import, as (file module, the file module it imports).
    fn imports(&self) -> BTreeSet<(ModPath, ModPath)> {
        let mut out = BTreeSet::new();
        for (module, code) in &self.files {
            for p in paths(code) {
                if let Some(target) = self.resolve(module, &p)
                    && &target != module
                    && !module.starts_with(&target)
                {
                    out.insert((module.clone(), target));
                }
            }
        }
        out
    }
}

fn layer_of(top: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&top))
}

fn name(m: &ModPath) -> String {
    if m.is_empty() { "crate".into() } else { m.join("::") }
}

/// The imports of a lower layer's file from a higher (or the same) layer's.
fn upward(s: &Sources) -> Vec<String> {
    let mut out = Vec::new();
    for (from, to) in s.imports() {
        let (Some(a), Some(b)) = (from.first(), to.first()) else {
            continue; // the crate root declares everything
        };
        if a == b {
            continue;
        }
        match (layer_of(a), layer_of(b)) {
            (Some(la), Some(lb)) if lb < la => {}
            (Some(la), Some(lb)) => out.push(format!(
                "{} (layer {la}) imports {} (layer {lb})",
                name(&from),
                name(&to)
            )),
            _ => out.push(format!("{} or {} is in no layer of LAYERS", name(&from), name(&to))),
        }
    }
    out
}

/// The circles among the files' imports (each as its files, sorted).
fn circles(s: &Sources) -> Vec<Vec<String>> {
    let imports = s.imports();
    let reach = |from: &ModPath| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.clone()];
        while let Some(m) = todo.pop() {
            for (a, b) in &imports {
                if a == &m && seen.insert(b.clone()) {
                    todo.push(b.clone());
                }
            }
        }
        seen
    };
    let mut out: BTreeSet<Vec<String>> = BTreeSet::new();
    let reached: BTreeMap<&ModPath, BTreeSet<ModPath>> = s.files.keys().map(|m| (m, reach(m))).collect();
    for (m, r) in &reached {
        if r.contains(*m) {
            let circle: Vec<String> = reached
                .iter()
                .filter(|(o, ro)| r.contains(**o) && ro.contains(*m))
                .map(|(o, _)| name(o))
                .collect();
            out.insert(circle);
        }
    }
    out.into_iter().collect()
}

/// Glob re-exports, and re-exports of an item that has a public path already.
fn second_paths(files: &BTreeMap<String, String>) -> Vec<String> {
    let mut out = Vec::new();
    for (rel, text) in files {
        let code = code(text);
        let private: BTreeSet<&str> = code
            .lines()
            .filter_map(|l| l.trim().strip_prefix("mod "))
            .map(|l| l.trim_end_matches(';').trim())
            .collect();
        for rest in statements(&code, "pub use ") {
            if rest.contains('*') {
                out.push(format!("{rel}: glob re-export `pub use {rest}`"));
            }
            let first = rest.split("::").next().unwrap_or_default().trim();
            if !private.contains(first) {
                out.push(format!(
                    "{rel}: `pub use {rest}` re-exports from `{first}`, which is not a private module of this file"
                ));
            }
        }
    }
    out
}

/// The library's own sources.
fn library() -> BTreeMap<String, String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = BTreeMap::new();
    let mut todo = vec![src.clone()];
    while let Some(dir) = todo.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                todo.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
                out.insert(rel, std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    out
}

#[test]
fn no_module_imports_a_higher_layer() {
    let s = Sources::new(&library());
    for top in s.files.keys().filter_map(|m| m.first()) {
        assert!(layer_of(top).is_some(), "module `{top}` is in no layer of LAYERS");
    }
    let up = upward(&s);
    assert!(up.is_empty(), "upward imports:\n{}", up.join("\n"));
}

#[test]
fn no_files_import_each_other_in_a_circle() {
    let s = Sources::new(&library());
    let c = circles(&s);
    assert!(c.is_empty(), "import circles: {c:?}");
    // The check sees the rapier backend's files and their imports.
    let imports = s.imports();
    let world = module_of("backend/rapier/world.rs");
    assert!(imports.contains(&(world.clone(), module_of("backend/rapier/bvh.rs"))));
    assert!(imports.contains(&(world, module_of("backend/rapier/convert.rs"))));
}

#[test]
fn every_public_item_has_one_path() {
    let errors = second_paths(&library());
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// The checks fail on planted violations.
mod the_checks_can_fail {
    use super::*;

    /// The library with `line` put at the top of each file `rel`.
    fn planted(edits: &[(&str, &str)]) -> BTreeMap<String, String> {
        let mut files = library();
        for (rel, line) in edits {
            let text = files.get_mut(*rel).unwrap();
            *text = format!("{line}\n{text}");
        }
        files
    }

    #[test]
    fn an_upward_import_is_found() {
        let files = planted(&[("scenario/spec.rs", "use crate::record::json;")]);
        let up = upward(&Sources::new(&files));
        assert_eq!(up, ["scenario::spec (layer 3) imports record::json (layer 5)"]);
        // through a re-export of a mod.rs, to the file that defines the item
        let files = planted(&[("model/events.rs", "fn f(_: crate::control::Snapshot) {}")]);
        let up = upward(&Sources::new(&files));
        assert_eq!(up, ["model::events (layer 1) imports control::snapshot (layer 2)"]);
        // the falsification layer sits above the sweeps and below the figures and the test helper
        let files = planted(&[
            ("sweep/run.rs", "use crate::falsify::Objective;"),
            ("falsify/search.rs", "use crate::testing::Vary;"),
        ]);
        assert_eq!(
            upward(&Sources::new(&files)),
            [
                "falsify::search (layer 8) imports testing (layer 9)",
                "sweep::run (layer 7) imports falsify::objective (layer 8)"
            ]
        );
        // a module of the same layer
        let files = planted(&[("sweep/run.rs", "use crate::compare;")]);
        assert_eq!(
            upward(&Sources::new(&files)),
            ["sweep::run (layer 7) imports compare (layer 7)"]
        );
    }

    #[test]
    fn a_circle_among_the_rapier_files_is_found() {
        let files = planted(&[("backend/rapier/bvh.rs", "use super::world::Rapier;")]);
        assert_eq!(
            circles(&Sources::new(&files)),
            [["backend::rapier::bvh", "backend::rapier::world"]]
        );
        let files = planted(&[("backend/rapier/convert.rs", "use super::{bvh::View, sensors};")]);
        assert_eq!(
            circles(&Sources::new(&files)),
            [[
                "backend::rapier::bvh",
                "backend::rapier::convert",
                "backend::rapier::sensors"
            ]]
        );
    }

    #[test]
    fn comments_and_tests_are_not_imports() {
        let mut files = planted(&[("model/events.rs", "// crate::sim::Run")]);
        files
            .get_mut("model/events.rs")
            .unwrap()
            .push_str("\n#[cfg(test)]\nmod tests {\n    use crate::sim::Run;\n}\n");
        assert!(upward(&Sources::new(&files)).is_empty());
    }

    #[test]
    fn a_glob_or_a_second_path_is_found() {
        let files = planted(&[
            ("scenario/mod.rs", "pub use generators::*;"),
            ("sim/mod.rs", "pub use crate::record::Summary;"),
        ]);
        let errors = second_paths(&files);
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(errors[0].starts_with("scenario/mod.rs: glob re-export"), "{errors:?}");
        assert!(
            errors[1].contains("from `generators`, which is not a private module"),
            "{errors:?}"
        );
        assert!(
            errors[2].starts_with("sim/mod.rs: `pub use crate::record::Summary`"),
            "{errors:?}"
        );
    }
}
