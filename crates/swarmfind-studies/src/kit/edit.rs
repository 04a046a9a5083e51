//! A scenario as a study reads it ([`Source`]) and a named edit of it ([`Edit`]),
//! with the edits several reports share: the controllers and the unicycles.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use swarmfind::control::{Controller, ControllerKind};
use swarmfind::model::OlfatiSaberParams;
use swarmfind::scenario::{RegisteredParams, Scenario};
use swarmfind::{Error, Result};

/// A scenario before it is parsed: the name a report gives it, its TOML text,
/// and the file it was read from, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The name a report gives it (a file's stem, `paper_fig6_7`, or a
    /// generator's name, `regime seed 3`); a study's sources have distinct names.
    pub name: String,
    /// The TOML text.
    pub text: String,
    /// The file it was read from.
    pub path: Option<PathBuf>,
}

impl Source {
    /// The scenario file `dir/<stem>.toml`, named `stem`.
    pub fn file(dir: &Path, stem: &str) -> Result<Source> {
        let path = dir.join(format!("{stem}.toml"));
        let text = std::fs::read_to_string(&path).map_err(|source| Error::read(&path, source))?;
        Ok(Source {
            name: stem.to_string(),
            text,
            path: Some(path),
        })
    }

    /// Scenario text a generator made, named `name`.
    pub fn text(name: impl Into<String>, text: impl Into<String>) -> Source {
        Source {
            name: name.into(),
            text: text.into(),
            path: None,
        }
    }

    /// The scenario as written, parsed and validated (a file as
    /// `Scenario::from_file` reads it).
    pub fn scenario(&self) -> Result<Scenario> {
        self.parse(&self.text, &self.file_name())
    }

    /// How errors name the text: the file's path, or the source's name.
    fn file_name(&self) -> String {
        self.path
            .as_ref()
            .map_or_else(|| self.name.clone(), |p| p.display().to_string())
    }

    /// `text` (this source's, perhaps edited) parsed as if it were this source:
    /// from a file, the scenario names the file, and is named by its stem if
    /// it has no name.
    fn parse(&self, text: &str, file: &str) -> Result<Scenario> {
        let mut s = Scenario::from_toml(text, file)?;
        if self.path.is_some() {
            s.source.clone_from(&self.path);
            if s.name.is_empty() {
                s.name.clone_from(&self.name);
            }
        }
        Ok(s)
    }
}

/// A scenario key an edit sets in the text before it is parsed.
#[derive(Debug, Clone, PartialEq)]
enum Key {
    /// Sets the key at this dotted path to the value.
    Set(Vec<String>, toml::Value),
    /// Appends the table to the array of tables at this dotted path.
    Push(Vec<String>, toml::Table),
}

type Change = Arc<dyn Fn(&mut Scenario) + Send + Sync>;
type MakeController = Arc<dyn Fn(&Scenario) -> Box<dyn Controller> + Send + Sync>;

/// A named edit of a scenario: one of the controllers, robot models,
/// interpretation choices, readings or imperfections a report compares.
///
/// An edit sets scenario keys in the text before it is parsed (dotted paths, as
/// a sweep's `[grid]` names them, so the real parser and validator read the
/// result), then changes the parsed scenario, and may run another controller
/// than the scenario's own. [`Edit::then`] composes two.
#[derive(Clone, Default)]
pub struct Edit {
    /// What the edit changes, as a key: two edits of the same name make the same
    /// change, and a runner runs a scenario once per name (empty: no change).
    pub name: String,
    /// How a report writes it, e.g. `olfati_saber, d = 20 m`.
    pub label: String,
    keys: Vec<Key>,
    changes: Vec<Change>,
    controller: Option<MakeController>,
}

impl fmt::Debug for Edit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Edit")
            .field("name", &self.name)
            .field("label", &self.label)
            .field("keys", &self.keys)
            .field("changes", &self.changes.len())
            .field("controller", &self.controller.is_some())
            .finish()
    }
}

/// `a, b`, leaving out empty parts.
fn joined(a: &str, b: &str) -> String {
    match (a.is_empty(), b.is_empty()) {
        (true, _) => b.to_string(),
        (_, true) => a.to_string(),
        _ => format!("{a}, {b}"),
    }
}

impl Edit {
    /// An edit named `name`, written `label`, that changes nothing yet.
    pub fn new(name: impl Into<String>, label: impl Into<String>) -> Edit {
        Edit {
            name: name.into(),
            label: label.into(),
            ..Edit::default()
        }
    }

    /// The edit that changes nothing, written `label` (its name is empty).
    pub fn none(label: impl Into<String>) -> Edit {
        Edit::new("", label)
    }

    /// The same change, written `label`.
    pub fn labelled(mut self, label: impl Into<String>) -> Edit {
        self.label = label.into();
        self
    }

    /// Also sets scenario key `key` (a dotted path: `sensing.delay`) to `value`,
    /// before the text is parsed.
    pub fn set(mut self, key: &str, value: impl Into<toml::Value>) -> Edit {
        self.keys.push(Key::Set(path(key), value.into()));
        self
    }

    /// Also appends `entry` to the array of tables `key` (`events`), before the
    /// text is parsed.
    pub fn push(mut self, key: &str, entry: toml::Table) -> Edit {
        self.keys.push(Key::Push(path(key), entry));
        self
    }

    /// Also changes the parsed scenario with `f` (after the keys and the changes before).
    pub fn change(mut self, f: impl Fn(&mut Scenario) + Send + Sync + 'static) -> Edit {
        self.changes.push(Arc::new(f));
        self
    }

    /// Runs the controller `make` builds for the edited scenario instead of the scenario's own.
    pub fn controller(mut self, make: impl Fn(&Scenario) -> Box<dyn Controller> + Send + Sync + 'static) -> Edit {
        self.controller = Some(Arc::new(make));
        self
    }

    /// This edit, then `other`: both sets of keys and changes, in that order, and
    /// `other`'s controller if it has one; named and written `this, other`.
    pub fn then(&self, other: &Edit) -> Edit {
        Edit {
            name: joined(&self.name, &other.name),
            label: joined(&self.label, &other.label),
            keys: self.keys.iter().chain(&other.keys).cloned().collect(),
            changes: self.changes.iter().chain(&other.changes).cloned().collect(),
            controller: other.controller.clone().or_else(|| self.controller.clone()),
        }
    }

    /// `source` under this edit: its text with the keys set, parsed and
    /// validated, then changed.
    pub fn scenario(&self, source: &Source) -> Result<Scenario> {
        let mut s = if self.keys.is_empty() {
            source.scenario()?
        } else {
            let Ok(mut table) = source.text.parse::<toml::Table>() else {
                // Not TOML: the parser says where.
                return source.scenario();
            };
            for key in &self.keys {
                key.apply(&mut table);
            }
            let text = toml::to_string(&table).expect("a TOML table always serializes");
            source.parse(&text, &format!("{} + {}", source.file_name(), self.label))?
        };
        self.apply(&mut s);
        Ok(s)
    }

    /// Changes a parsed scenario as this edit does after parsing (its keys, if
    /// any, are not set: see [`Edit::scenario`]).
    pub fn apply(&self, scenario: &mut Scenario) {
        for change in &self.changes {
            change(scenario);
        }
    }

    /// The controller that runs `scenario` (edited) under this edit.
    pub fn controller_of(&self, scenario: &Scenario) -> Box<dyn Controller> {
        match &self.controller {
            Some(make) => make(scenario),
            None => scenario.controller(),
        }
    }
}

/// `sensing.delay` as its segments.
fn path(key: &str) -> Vec<String> {
    key.split('.').map(str::to_string).collect()
}

impl Key {
    /// Sets this key in `table`, making the tables on its way.
    fn apply(&self, table: &mut toml::Table) {
        let (segments, last) = match self {
            Key::Set(p, _) | Key::Push(p, _) => (&p[..p.len() - 1], &p[p.len() - 1]),
        };
        let mut t = table;
        for s in segments {
            let slot = t
                .entry(s.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if !slot.is_table() {
                *slot = toml::Value::Table(toml::Table::new());
            }
            t = slot.as_table_mut().expect("just made a table");
        }
        match self {
            Key::Set(_, value) => {
                t.insert(last.clone(), value.clone());
            }
            Key::Push(_, entry) => {
                let slot = t.entry(last.clone()).or_insert_with(|| toml::Value::Array(Vec::new()));
                if !slot.is_array() {
                    *slot = toml::Value::Array(Vec::new());
                }
                let array = slot.as_array_mut().expect("just made an array");
                array.push(toml::Value::Table(entry.clone()));
            }
        }
    }
}

/// A TOML table of `entries`, for [`Edit::push`]: `table([("t", 100.0.into()), ...])`.
pub fn table<const N: usize>(entries: [(&str, toml::Value); N]) -> toml::Table {
    entries.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// An `[[events]]` entry: at `t` s, `kind` (`fail`, `remove`) for robot `robot`.
pub fn event(t: f64, kind: &str, robot: usize) -> toml::Table {
    table([("t", t.into()), ("kind", kind.into()), ("robot", (robot as i64).into())])
}

/// Every run counts its contacts and goes on (`require_no_contact = false`),
/// so that the controllers compare on the same runs.
fn counting_contacts(s: &mut Scenario) {
    s.require_no_contact = false;
}

/// The paper's controller with the scenario's Table I parameters (contacts
/// counted, never fatal).
pub fn dang_horn() -> Edit {
    Edit::new("dang_horn", "dang_horn").change(|s| {
        counting_contacts(s);
        s.controller = ControllerKind::DangHorn;
        s.controller_params = None;
    })
}

/// Olfati-Saber's Algorithm 3 at its own defaults (d = 7 m; contacts counted,
/// never fatal).
pub fn olfati_saber() -> Edit {
    let d = OlfatiSaberParams::default().d;
    Edit::new("olfati_saber", format!("olfati_saber, d = {d} m")).change(|s| {
        counting_contacts(s);
        s.controller = ControllerKind::OlfatiSaber;
        s.controller_params = Some(RegisteredParams::of(OlfatiSaberParams::default()));
    })
}

/// Olfati-Saber's Algorithm 3 with every distance of its defaults scaled to the
/// desired distance `d`, m (ε, a, b, the bumps and the gains unchanged; contacts
/// counted, never fatal).
pub fn olfati_saber_at(d: f64) -> Edit {
    Edit::new(format!("olfati_saber at d = {d}"), format!("olfati_saber, d = {d} m")).change(move |s| {
        counting_contacts(s);
        let defaults = OlfatiSaberParams::default();
        s.controller = ControllerKind::OlfatiSaber;
        s.controller_params = Some(RegisteredParams::of(defaults.scaled(d / defaults.d)));
    })
}

/// Every robot a unicycle with its hand `handle` m ahead ([`Scenario::with_unicycles`]).
pub fn unicycles(handle: f64) -> Edit {
    Edit::new(format!("unicycles, L = {handle}"), format!("unicycle, L = {handle} m"))
        .change(move |s| *s = s.clone().with_unicycles(Some(handle)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "duration = 1.0\nrequire_no_contact = true\n[[robots]]\nposition = [0.0, 0.0]\n\
                        [[robots]]\nposition = [5.0, 0.0]\n[target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n";

    #[test]
    fn the_controllers_set_the_controller_and_its_scale() {
        let source = Source::text("s", TEXT);
        let a = olfati_saber_at(20.0).scenario(&source).unwrap();
        assert_eq!(a.controller, ControllerKind::OlfatiSaber);
        assert!(!a.require_no_contact);
        // 7 * 20/7 = 20, 8.4 * 20/7 = 24, 4.2 * 20/7 = 12, 5.04 * 20/7 = 14.4
        let p = a.olfati_saber_params().unwrap();
        assert!((p.d - 20.0).abs() < 1e-12 && (p.r - 24.0).abs() < 1e-12);
        assert!((p.d_obstacle - 12.0).abs() < 1e-12 && (p.r_obstacle - 14.4).abs() < 1e-12);
        assert_eq!(
            olfati_saber().scenario(&source).unwrap().olfati_saber_params(),
            Some(&OlfatiSaberParams::default())
        );
        let mut back = a.clone();
        dang_horn().apply(&mut back);
        assert_eq!(back.controller, ControllerKind::DangHorn);
        assert!(back.controller_params.is_none());
        let labels: Vec<String> = [dang_horn(), olfati_saber(), olfati_saber_at(20.0)]
            .into_iter()
            .map(|e| e.label)
            .collect();
        assert_eq!(labels, ["dang_horn", "olfati_saber, d = 7 m", "olfati_saber, d = 20 m"]);
    }

    #[test]
    fn keys_are_set_before_parsing_and_changes_after() {
        let source = Source::text("s", TEXT);
        let e = Edit::new("delay", "delay 0.5 s")
            .set("sensing.delay", 0.5)
            .push("events", event(0.5, "fail", 1))
            .change(|s| s.duration = 0.5);
        let s = e.scenario(&source).unwrap();
        assert_eq!(s.duration, 0.5);
        assert_eq!(s.imperfect.events.len(), 1);
        assert_ne!(
            format!("{:?}", s.imperfect),
            format!("{:?}", source.scenario().unwrap().imperfect)
        );
        // The same as writing the tables into the file.
        let by_hand = format!("{TEXT}[sensing]\ndelay = 0.5\n[[events]]\nt = 0.5\nkind = \"fail\"\nrobot = 1\n");
        let by_hand = Source::text("s", by_hand).scenario().unwrap();
        assert_eq!(format!("{:?}", s.imperfect), format!("{:?}", by_hand.imperfect));
        // A bad value is the parser's error, naming the edit.
        let bad = Edit::new("bad", "a negative delay").set("sensing.delay", -1.0);
        let err = bad.scenario(&source).unwrap_err().to_string();
        assert!(err.contains("s + a negative delay"), "{err}");
    }

    #[test]
    fn edits_compose_in_order() {
        let source = Source::text("s", TEXT);
        let a = Edit::new("a", "A").change(|s| s.duration = 0.5);
        let b = Edit::none("B").change(|s| s.duration *= 3.0);
        let ab = a.then(&b);
        assert_eq!((ab.name.as_str(), ab.label.as_str()), ("a", "A, B"));
        assert_eq!(ab.scenario(&source).unwrap().duration, 1.5);
        let u = dang_horn().then(&unicycles(0.5));
        assert_eq!(u.label, "dang_horn, unicycle, L = 0.5 m");
        let s = u.scenario(&source).unwrap();
        assert!(s.robots.iter().all(|r| r.unicycle.is_some_and(|u| u.handle == 0.5)));
        assert_eq!(u.controller_of(&s).name(), "dang_horn");
    }

    #[test]
    fn a_file_source_reads_as_from_file() {
        let dir = std::env::temp_dir().join(format!("swarmfind-kit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("x.toml"), TEXT).unwrap();
        let source = Source::file(&dir, "x").unwrap();
        let a = source.scenario().unwrap();
        let b = Scenario::from_file(&dir.join("x.toml")).unwrap();
        assert_eq!((a.name.as_str(), &a.source), (b.name.as_str(), &b.source));
        assert_eq!(a.name, "x");
        assert!(Source::file(&dir, "missing").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
