//! A binary's own names: the controllers a scenario may name in
//! `[controller] kind`, the force terms it may add to any controller in
//! `[controller] terms`, the membership rules in `[membership] rule`, the
//! output sinks in `record_format`, and the metrics every run adds to
//! `summary.json` and every sweep to `sweep.csv` and `aggregate.csv`.
//!
//! The built-in controllers, rule and sinks are entries of the same lists
//! ([`Registry::new`] starts with them). A binary builds one registry and installs it once, before
//! it reads its first scenario; `swarmfind_cli::main_with(registry)` does that
//! and runs the `swarmfind` command line, whose `run`, `compare`, `check`,
//! `sweep`, `falsify`, `plot` and `replay` then take the binary's names.
//! `examples/my-swarmfind` is such a binary; docs/EXTENDING.md is the guide.
//!
//! ```
//! use nalgebra::Vector2;
//! use serde::Deserialize;
//! use swarmfind::control::dang_horn::DangHorn;
//! use swarmfind::control::{Controller, Snapshot};
//! use swarmfind::registry::{ParamTable, Registry};
//!
//! /// `[params.draggy]`: the paper's controller plus a drag `-drag * v` on each robot.
//! #[derive(Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct Draggy {
//!     drag: f64,
//! }
//!
//! impl ParamTable for Draggy {
//!     fn check(&self) -> Vec<(String, String)> {
//!         match self.drag >= 0.0 {
//!             true => vec![],
//!             false => vec![("drag".into(), format!("must be zero or positive, got {}", self.drag))],
//!         }
//!     }
//! }
//!
//! # fn main() -> swarmfind::Result<()> {
//! let registry = Registry::new().controller("draggy", |p: &Draggy, s| {
//!     let drag = p.drag;
//!     let term = move |snap: &Snapshot, out: &mut [Vector2<f64>]| {
//!         for (f, v) in out.iter_mut().zip(snap.velocities) {
//!             *f -= drag * v;
//!         }
//!     };
//!     Box::new(DangHorn::new(s.params.clone()).with_term(term))
//! })?;
//! assert_eq!(registry.controllers(), ["dang_horn", "olfati_saber", "draggy"]);
//! // registry.install()?; once, before the first scenario is read.
//! # Ok(())
//! # }
//! ```

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::control::membership::MembershipRule;
use crate::control::{Controller, ForceTerm};
use crate::error::{Error, Result};
use crate::record::{MetricEntry, MetricObserver, Observer, Recording, SUMMARY_FIELDS, SinkEntry};
use crate::scenario::{Catalogue, ControllerEntry, FormatEntry, RuleEntry, Scenario, TermEntry};

/// The parameter table of a registered controller, `[params.<name>]`, read
/// with serde: a missing table reads as an empty one (give defaults with
/// `#[serde(default)]`), and serde's errors come back located at their key.
pub trait ParamTable: DeserializeOwned + Send + Sync + 'static {
    /// The values that are read but not allowed: each key (in the table) and
    /// what is wrong, reported located as the built-in tables' errors are. The
    /// default allows everything serde reads.
    fn check(&self) -> Vec<(String, String)> {
        Vec::new()
    }

    /// The values that are allowed but probably not meant (a gain of zero,
    /// ...): each key and what follows it in the warning, which the command
    /// line prints as `params.<name>.<key> <what>` (`check` and `run`). The
    /// default has none.
    fn warnings(&self) -> Vec<(String, String)> {
        Vec::new()
    }
}

/// No parameters: a controller without `[params.<name>]` (an empty table is allowed).
impl ParamTable for () {}

/// The controllers, force terms, membership rules, output sinks and metrics
/// of a binary, by name (see the module docs).
pub struct Registry {
    catalogue: Catalogue,
    sinks: Vec<SinkEntry>,
    metrics: Vec<MetricEntry>,
}

impl Default for Registry {
    fn default() -> Self {
        Registry::new()
    }
}

/// The `[params]` tables of the built-in controllers: no registered
/// controller may take one's name, since its own table is `[params.<name>]`.
const PARAM_TABLES: [&str; 4] = ["vap", "link", "obstacle", "target"];

fn check_name(what: &str, name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.starts_with(|c: char| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(Error::Registry {
            message: format!("{what} name `{name}`: use lower-case letters, digits and `_`, starting with a letter"),
        })
    }
}

/// The reader of a `[params.<name>]` table into `P`.
fn parse_params<P: ParamTable>() -> Box<crate::scenario::ParseParams> {
    crate::scenario::params_reader::<P>(P::check, P::warnings)
}

impl Registry {
    /// The built-in controllers (`dang_horn`, `olfati_saber`), membership rule
    /// (`paper`), output sinks (`csv`, `parquet`, `mcap`) and metrics (the
    /// columns of `sweep.csv`: `all_members_time`, `min_robot_distance`,
    /// `min_obstacle_distance`, `contacts`, `spacing_error`, `tracking_error`,
    /// `unstable_since`, `wall_seconds`).
    pub fn new() -> Self {
        Registry {
            catalogue: crate::scenario::builtin_catalogue(),
            sinks: crate::record::builtin_sinks(),
            metrics: crate::record::builtin_metrics(),
        }
    }

    /// Registers a controller that scenarios name with `[controller] kind = "<name>"`,
    /// its parameters read from `[params.<name>]` into `P`, and built by `build`
    /// for each run (from the parameters and the scenario). Refused: a name taken
    /// (by a built-in too) or one that is a table of `[params]`.
    pub fn controller<P: ParamTable>(
        mut self,
        name: &str,
        build: impl Fn(&P, &Scenario) -> Box<dyn Controller> + Send + Sync + 'static,
    ) -> Result<Self> {
        self.check_params_name("controller", name)?;
        let entry = ControllerEntry::with_params(name, P::check, P::warnings, build);
        self.catalogue.controllers.push(entry);
        Ok(self)
    }

    /// Registers a force term that scenarios add to their controller, whichever
    /// it is, with `[controller] terms = ["<name>", ...]`: its parameters read
    /// from `[params.<name>]` into `P`, and `build` makes each run's term, whose
    /// force is added after the controller's own (and the terms listed before).
    /// Refused: a name taken by a controller or a term, or a table of `[params]`.
    pub fn term<P: ParamTable>(
        mut self,
        name: &str,
        build: impl Fn(&P, &Scenario) -> Box<dyn ForceTerm> + Send + Sync + 'static,
    ) -> Result<Self> {
        self.check_params_name("force term", name)?;
        let owner = name.to_string();
        self.catalogue.terms.push(TermEntry {
            name: name.to_string(),
            params: parse_params::<P>(),
            build: Box::new(move |s, params| match params.get::<P>() {
                Some(p) => build(p, s),
                None => panic!("force term `{owner}` was given parameters of another type"),
            }),
        });
        Ok(self)
    }

    /// A controller's or a term's name must be free, since its table is `[params.<name>]`.
    fn check_params_name(&self, what: &str, name: &str) -> Result<()> {
        check_name(what, name)?;
        let taken = self.catalogue.controllers.iter().any(|e| e.name == name)
            || self.catalogue.terms.iter().any(|e| e.name == name)
            || PARAM_TABLES.contains(&name);
        if taken {
            return Err(Error::Registry {
                message: format!(
                    "{what} name `{name}` is taken (by a controller, a force term, or the table [params.{name}])"
                ),
            });
        }
        Ok(())
    }

    /// Registers a membership rule that scenarios name with `[membership] rule =
    /// "<name>"`; `build` makes each run's rule. Refused: a name taken.
    pub fn membership(
        mut self,
        name: &str,
        build: impl Fn(&Scenario) -> Box<dyn MembershipRule> + Send + Sync + 'static,
    ) -> Result<Self> {
        check_name("membership rule", name)?;
        if self.catalogue.rules.iter().any(|e| e.name == name) {
            return Err(Error::Registry {
                message: format!("membership rule name `{name}` is taken"),
            });
        }
        self.catalogue.rules.push(RuleEntry {
            name: name.to_string(),
            build: Box::new(build),
        });
        Ok(self)
    }

    /// Registers an output sink that scenarios name with `record_format =
    /// "<name>"` (and the command line with `--record-format <name>`): `make`
    /// gives each run its own [`Observer`], from the output directory and the
    /// scenario, in place of the trajectory and metrics tables. It writes
    /// `files` (plain names, in the output directory), and should write each
    /// atomically, as the built-in sinks do (`swarmfind::record::atomic`): a
    /// run writes `scenario.json` before the sink starts and `contacts.csv`
    /// and `summary.json` after it finishes, and removes the files of the
    /// other formats that an earlier run left. Refused: a name taken, or a
    /// file that is not a plain name or is one of those three.
    pub fn sink(
        mut self,
        name: &str,
        files: &[&str],
        make: impl Fn(&Path, &Scenario) -> Result<Box<dyn Observer + Send>> + Send + Sync + 'static,
    ) -> Result<Self> {
        check_name("output sink", name)?;
        if self.catalogue.formats.iter().any(|e| e.name == name) {
            return Err(Error::Registry {
                message: format!("output sink name `{name}` is taken"),
            });
        }
        for file in files {
            let plain = !file.is_empty()
                && Path::new(file).file_name().is_some_and(|f| f == *file)
                && !["scenario.json", "contacts.csv", "summary.json"].contains(file);
            if !plain {
                return Err(Error::Registry {
                    message: format!(
                        "output sink `{name}`: file `{file}` must be a plain file name other than \
                         scenario.json, contacts.csv and summary.json"
                    ),
                });
            }
        }
        if files.is_empty() {
            return Err(Error::Registry {
                message: format!("output sink `{name}`: name the files it writes"),
            });
        }
        self.catalogue.formats.push(FormatEntry {
            name: name.to_string(),
            files: files.iter().map(|f| f.to_string()).collect(),
        });
        self.sinks.push(SinkEntry {
            name: name.to_string(),
            make: Box::new(move |dir, s| make(dir, s).map(Recording::Sink)),
        });
        Ok(self)
    }

    /// Registers a metric: `make` gives each run its own [`MetricObserver`],
    /// whose value is the field `<name>` of `summary.json` and the column
    /// `<name>` of `sweep.csv`. Refused: a name taken by a metric or by a
    /// field of `summary.json`.
    pub fn metric(
        mut self,
        name: &str,
        make: impl Fn(&Scenario) -> Box<dyn MetricObserver> + Send + Sync + 'static,
    ) -> Result<Self> {
        check_name("metric", name)?;
        if self.metrics.iter().any(|e| e.name == name) || SUMMARY_FIELDS.contains(&name) {
            return Err(Error::Registry {
                message: format!("metric name `{name}` is taken (by a metric, or by a field of summary.json)"),
            });
        }
        self.metrics.push(MetricEntry {
            name: name.to_string(),
            make: Box::new(make),
            builtin: false,
        });
        Ok(self)
    }

    /// The controllers' names, built-ins first, in registration order.
    pub fn controllers(&self) -> Vec<&str> {
        self.catalogue.controllers.iter().map(|e| e.name.as_str()).collect()
    }

    /// The force terms' names, in registration order.
    pub fn terms(&self) -> Vec<&str> {
        self.catalogue.terms.iter().map(|e| e.name.as_str()).collect()
    }

    /// The membership rules' names, the built-in first, in registration order.
    pub fn membership_rules(&self) -> Vec<&str> {
        self.catalogue.rules.iter().map(|e| e.name.as_str()).collect()
    }

    /// The output sinks' names, the built-ins first, in registration order.
    pub fn sinks(&self) -> Vec<&str> {
        self.sinks.iter().map(|e| e.name.as_str()).collect()
    }

    /// The metrics' names, the built-ins first, in registration order (that of
    /// the registered ones' `sweep.csv` columns, after the built-in columns).
    pub fn metrics(&self) -> Vec<&str> {
        self.metrics.iter().map(|e| e.name.as_str()).collect()
    }

    /// Makes this the process's registry. Once per process, before the first
    /// scenario is read (reading one fixes the built-ins); refused after.
    pub fn install(self) -> Result<()> {
        let late = || Error::Registry {
            message: "a registry is installed once per process, before the first scenario is read; \
                      this process has one already"
                .into(),
        };
        // The catalogue is the list that reading a scenario fixes; the sinks and
        // the metrics are fixed only here, so they take once it did.
        if !crate::scenario::install_catalogue(self.catalogue) {
            return Err(late());
        }
        if !crate::record::install_sinks(self.sinks) || !crate::record::install_metrics(self.metrics) {
            return Err(late());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Zero;
    impl Observer for Zero {}
    struct NoFiles;
    impl Observer for NoFiles {}
    impl MetricObserver for Zero {
        fn value(&self) -> Option<f64> {
            Some(0.0)
        }
    }

    fn message(r: Result<Registry>) -> String {
        match r {
            Err(Error::Registry { message }) => message,
            Err(e) => panic!("another error: {e}"),
            Ok(_) => panic!("accepted"),
        }
    }

    fn paper(_: &(), s: &Scenario) -> Box<dyn Controller> {
        Box::new(crate::control::dang_horn::DangHorn::new(s.params.clone()))
    }

    #[test]
    fn names_are_checked_and_never_taken_twice() {
        let r = Registry::new().controller("mine", paper).unwrap();
        assert_eq!(r.controllers(), ["dang_horn", "olfati_saber", "mine"]);
        assert_eq!(r.membership_rules(), ["paper"]);
        let taken = message(Registry::new().controller("dang_horn", paper));
        assert!(taken.contains("controller name `dang_horn` is taken"), "{taken}");
        // A controller's table would be [params.link], which is Table I's.
        assert!(message(Registry::new().controller("link", paper)).contains("[params.link]"));
        // Controllers and terms share [params.<name>].
        let clash = message(
            Registry::new()
                .controller("mine", paper)
                .unwrap()
                .term("mine", |_: &(), _| {
                    Box::new(|_: &crate::control::Snapshot, _: &mut [nalgebra::Vector2<f64>]| {})
                }),
        );
        assert!(clash.contains("force term name `mine` is taken"), "{clash}");
        for bad in ["", "Mine", "9lives", "my-controller", "mé"] {
            assert!(
                message(Registry::new().controller(bad, paper)).contains("lower-case"),
                "{bad}"
            );
        }
        let r = Registry::new().metric("score", |_| Box::new(Zero)).unwrap();
        assert_eq!(
            r.metrics(),
            [
                "all_members_time",
                "min_robot_distance",
                "min_obstacle_distance",
                "contacts",
                "spacing_error",
                "tracking_error",
                "unstable_since",
                "wall_seconds",
                "score"
            ]
        );
        assert!(message(r.metric("score", |_| Box::new(Zero))).contains("metric name `score` is taken"));
        // A metric cannot hide a field of summary.json.
        assert!(message(Registry::new().metric("robots", |_| Box::new(Zero))).contains("summary.json"));
        let sink = |_: &Path, _: &Scenario| Ok(Box::new(NoFiles) as Box<dyn Observer + Send>);
        let r = Registry::new().sink("xyz", &["run.xyz"], sink).unwrap();
        assert_eq!(r.sinks(), ["csv", "parquet", "mcap", "xyz"]);
        assert!(message(r.sink("xyz", &["b.xyz"], sink)).contains("output sink name `xyz` is taken"));
        assert!(message(Registry::new().sink("csv", &["a.csv"], sink)).contains("`csv` is taken"));
        for bad in ["", "out/run.xyz", "../run.xyz", "summary.json", "scenario.json"] {
            assert!(
                message(Registry::new().sink("xyz", &[bad], sink)).contains("plain file name"),
                "{bad}"
            );
        }
        assert!(message(Registry::new().sink("xyz", &[], sink)).contains("name the files"));
        let rule = |_: &Scenario| Box::new(crate::control::membership::PaperRule::default()) as Box<dyn MembershipRule>;
        assert!(message(Registry::new().membership("paper", rule)).contains("`paper` is taken"));
    }

    #[test]
    fn a_registry_comes_too_late_once_a_scenario_was_read() {
        let text = include_str!("../../../scenarios/paper_fig8_9.toml");
        crate::scenario::Scenario::from_toml(text, "paper_fig8_9.toml").unwrap();
        match Registry::new().install() {
            Err(Error::Registry { message }) => assert!(message.contains("once per process"), "{message}"),
            other => panic!("{other:?}"),
        }
    }
}
