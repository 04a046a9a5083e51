//! The documents hold no dead reference: every relative link in README.md,
//! CONTRIBUTING.md, CHANGELOG.md, python/README.md and docs/ resolves to a file
//! or folder of the repository (and a `#fragment` to one of its headings), and
//! every path in backticks that starts at one of the repository's own folders
//! exists. No document cites a file the repository does not hold.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::common::root;

/// The folders at the repository's root that a path in backticks may start with.
/// (`tests/` and `src/` are the layout before the workspace: a path there is stale.)
const ROOTS: [&str; 12] = [
    "crates/",
    "docs/",
    "scenarios/",
    "examples/",
    "benches/",
    "scripts/",
    "deploy/",
    "python/",
    "fuzz/",
    ".ci/",
    "tests/",
    "src/",
];

/// Every markdown file that is checked, relative to the root.
fn documents() -> Vec<PathBuf> {
    let root = root();
    let mut out: Vec<PathBuf> = ["README.md", "CONTRIBUTING.md", "CHANGELOG.md", "python/README.md"]
        .iter()
        .map(PathBuf::from)
        .filter(|p| root.join(p).is_file())
        .collect();
    let mut stack = vec![root.join("docs")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "md") {
                out.push(path.strip_prefix(&root).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// The targets of the inline links `[text](target)` and images `![alt](target)`,
/// outside code blocks, with their line numbers.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            let tail = &rest[at + 2..];
            let Some(end) = tail.find(')') else { break };
            let target = tail[..end].split_whitespace().next().unwrap_or("");
            out.push((n + 1, target.to_string()));
            rest = &tail[end..];
        }
    }
    out
}

/// The paths in backticks (outside code blocks) that start at a root folder.
fn code_paths(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        for (k, span) in line.split('`').enumerate() {
            // odd pieces are inside backticks; a path has no space and no wildcard
            let is_path = k % 2 == 1
                && ROOTS.iter().any(|r| span.starts_with(r))
                && !span.contains(char::is_whitespace)
                && !span.contains(['*', '{', '<', '$']);
            if is_path {
                let path = span.split(['#', ':']).next().unwrap_or(span);
                out.push((n + 1, path.to_string()));
            }
        }
    }
    out
}

/// GitHub's anchor of a heading: lower case, spaces to `-`, punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

fn anchors(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with('#') {
            let heading = line.trim_start_matches('#');
            let base = anchor(heading);
            // a repeated heading gets -1, -2, ...
            let mut a = base.clone();
            let mut k = 1;
            while out.contains(&a) {
                a = format!("{base}-{k}");
                k += 1;
            }
            out.insert(a);
        }
    }
    out
}

fn check_target(root: &Path, doc: &Path, target: &str) -> Option<String> {
    if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
        return None;
    }
    let (file, fragment) = match target.split_once('#') {
        Some((f, frag)) => (f, Some(frag)),
        None => (target, None),
    };
    let path = if file.is_empty() {
        root.join(doc)
    } else {
        root.join(doc).parent().unwrap().join(file)
    };
    if !path.exists() {
        return Some(format!("`{target}`: no such file"));
    }
    if let Some(fragment) = fragment.filter(|_| path.extension().is_some_and(|e| e == "md")) {
        let text = std::fs::read_to_string(&path).unwrap();
        if !anchors(&text).contains(fragment) {
            return Some(format!("`{target}`: no heading #{fragment}"));
        }
    }
    None
}

#[test]
fn every_relative_link_and_file_reference_resolves() {
    let root = root();
    let docs = documents();
    assert!(docs.len() >= 8, "the documents: {docs:?}");
    let mut dead = Vec::new();
    let mut checked = 0;
    for doc in &docs {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        for (line, target) in links(&text) {
            checked += 1;
            if let Some(why) = check_target(&root, doc, &target) {
                dead.push(format!("{}:{line}: link {why}", doc.display()));
            }
        }
        for (line, path) in code_paths(&text) {
            checked += 1;
            if !root.join(&path).exists() {
                dead.push(format!("{}:{line}: `{path}` does not exist", doc.display()));
            }
        }
        for (n, l) in text.lines().enumerate() {
            if l.contains("DESIGN.md") {
                dead.push(format!(
                    "{}:{}: cites DESIGN.md, which the repository does not hold",
                    doc.display(),
                    n + 1
                ));
            }
        }
    }
    assert!(
        checked > 100,
        "only {checked} references found: the parser reads nothing"
    );
    assert!(dead.is_empty(), "{} dead references:\n{}", dead.len(), dead.join("\n"));
}

#[test]
fn the_checker_finds_dead_links_anchors_and_paths() {
    let text = "see [a](nowhere.md), [b](#no-such-heading), `crates/none.rs`\n# A heading\n```\n[c](ignored.md)\n```\n";
    assert_eq!(links(text).len(), 2);
    assert_eq!(code_paths(text), [(1, "crates/none.rs".to_string())]);
    let root = root();
    let doc = Path::new("README.md");
    assert!(check_target(&root, doc, "nowhere.md").is_some());
    assert!(check_target(&root, doc, "scenarios/paper_fig8_9.toml").is_none());
    assert!(check_target(&root, doc, "#no-such-heading").is_some());
    assert_eq!(
        anchor(" The model, and how (it) is read"),
        "the-model-and-how-it-is-read"
    );
}
