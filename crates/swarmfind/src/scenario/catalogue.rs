//! The controllers a scenario may name in `[controller] kind`, the force terms
//! in `[controller] terms`, the membership rules in `[membership] rule` and the
//! output formats in `record_format`, by name: the built-in ones and those a
//! binary of the user's registers (`swarmfind::registry::Registry`).
//! One list of each per process, fixed before the first scenario is read, so
//! that every entry point (the command line, sweeps, falsification, Python)
//! knows the same names.

use std::any::Any;
use std::sync::{Arc, OnceLock};

use serde::de::DeserializeOwned;
use toml::Spanned;
use toml::de::DeValue;

use super::{RecordFormat, RegisteredParams, Scenario};
use crate::control::dang_horn::DangHorn;
use crate::control::membership::{MembershipRule, PaperRule};
use crate::control::{Controller, ForceTerm, WithTerms};
use crate::model::OlfatiSaberParams;

/// Parameters as a controller's or a force term's entry parsed them, shared by
/// the clones of a scenario.
pub(crate) type Parsed = Arc<dyn Any + Send + Sync>;

/// A `[params.<name>]` table as its entry read it.
pub(crate) struct ReadTable {
    /// The parameters.
    pub parsed: Parsed,
    /// Each value that is read but not allowed: its key (relative to the
    /// table) and what is wrong.
    pub errors: Vec<(String, String)>,
    /// Each value that is allowed but probably not meant: its key and what
    /// follows it in the warning.
    pub warnings: Vec<(String, String)>,
}

/// Reads a controller's or a force term's `[params.<name>]` table.
pub(crate) type ParseParams = dyn for<'a> Fn(Spanned<DeValue<'a>>) -> Result<ReadTable, toml::de::Error> + Send + Sync;

/// What a parameter table reports of its values: each key (in the table) and a message.
pub(crate) type Report<P> = fn(&P) -> Vec<(String, String)>;

/// The reader of a `[params.<name>]` table into `P`, with `errors` and
/// `warnings` to judge what serde read.
pub(crate) fn params_reader<P: DeserializeOwned + Send + Sync + 'static>(
    errors: Report<P>,
    warnings: Report<P>,
) -> Box<ParseParams> {
    Box::new(move |value| {
        let p = P::deserialize(toml::de::ValueDeserializer::from(value))?;
        Ok(ReadTable {
            errors: errors(&p),
            warnings: warnings(&p),
            parsed: Arc::new(p) as Parsed,
        })
    })
}

/// Builds a scenario's controller (its parameters are the scenario's).
pub(crate) type Build = dyn Fn(&Scenario) -> Box<dyn Controller> + Send + Sync;

/// Makes a scenario's membership rule.
pub(crate) type BuildRule = dyn Fn(&Scenario) -> Box<dyn MembershipRule> + Send + Sync;

/// Makes a force term from the scenario and the term's parameters.
pub(crate) type BuildTerm = dyn Fn(&Scenario, &RegisteredParams) -> Box<dyn ForceTerm> + Send + Sync;

/// One controller a scenario may name.
pub(crate) struct ControllerEntry {
    /// `[controller] kind`.
    pub name: String,
    /// Reads `[params.<name>]`; `None` for `dang_horn`, whose parameters are
    /// Table I's, the scenario's own (`[params.vap]`, `[params.link]`, ...).
    pub params: Option<Box<ParseParams>>,
    /// Builds it.
    pub build: Box<Build>,
}

impl ControllerEntry {
    /// A controller whose `[params.<name>]` is read into `P` and judged by
    /// `errors` and `warnings`, built by `build` from the parameters and the
    /// scenario (the built-in `olfati_saber` and every registered controller).
    /// A scenario set up in code without parameters gets those of an empty
    /// table, as a file without the table does.
    pub(crate) fn with_params<P: DeserializeOwned + Send + Sync + 'static>(
        name: &str,
        errors: Report<P>,
        warnings: Report<P>,
        build: impl Fn(&P, &Scenario) -> Box<dyn Controller> + Send + Sync + 'static,
    ) -> Self {
        let owner = name.to_string();
        ControllerEntry {
            name: name.to_string(),
            params: Some(params_reader(errors, warnings)),
            build: Box::new(move |s: &Scenario| {
                if let Some(p) = s.controller_params.as_ref().and_then(|p| p.get::<P>()) {
                    return build(p, s);
                }
                match toml::Value::Table(toml::Table::new()).try_into::<P>() {
                    Ok(p) if s.controller_params.is_none() => build(&p, s),
                    _ => panic!(
                        "scenario `{}` names controller `{owner}` but holds no parameters of its type, \
                         and it has no defaults (a scenario read from a file always holds them)",
                        s.name
                    ),
                }
            }),
        }
    }
}

/// One membership rule a scenario may name.
pub(crate) struct RuleEntry {
    /// `[membership] rule`.
    pub name: String,
    /// Makes a run's rule.
    pub build: Box<BuildRule>,
}

/// One force term a scenario may add to its controller (`[controller] terms`).
pub(crate) struct TermEntry {
    /// Its name in `[controller] terms`.
    pub name: String,
    /// Reads `[params.<name>]`.
    pub params: Box<ParseParams>,
    /// Makes a run's term from the scenario and the term's parameters.
    pub build: Box<BuildTerm>,
}

/// One output format a scenario may name in `record_format`. (The sink that
/// writes it is an observer, a layer up: `record::sink` keeps the makers by
/// the same names, and the registry adds to both lists at once.)
pub(crate) struct FormatEntry {
    /// `record_format`.
    pub name: String,
    /// The files it writes in the output directory.
    pub files: Vec<String>,
}

/// Everything a scenario may name.
pub(crate) struct Catalogue {
    /// The controllers.
    pub controllers: Vec<ControllerEntry>,
    /// The membership rules.
    pub rules: Vec<RuleEntry>,
    /// The force terms (none built in).
    pub terms: Vec<TermEntry>,
    /// The output formats.
    pub formats: Vec<FormatEntry>,
}

static INSTALLED: OnceLock<Catalogue> = OnceLock::new();

/// The built-in controllers and rules, registered as a user's are.
pub(crate) fn builtin() -> Catalogue {
    Catalogue {
        controllers: builtin_controllers(),
        rules: vec![RuleEntry {
            name: "paper".into(),
            build: Box::new(|_: &Scenario| Box::new(PaperRule::default()) as Box<dyn MembershipRule>),
        }],
        terms: Vec::new(),
        formats: builtin_formats(),
    }
}

/// The built-in formats and their files (their sinks: `record::sink`).
fn builtin_formats() -> Vec<FormatEntry> {
    let format = |name: &str, files: &[&str]| FormatEntry {
        name: name.into(),
        files: files.iter().map(|f| f.to_string()).collect(),
    };
    vec![
        format("csv", &["trajectory.csv", "metrics.csv"]),
        format("parquet", &["trajectory.parquet", "metrics.parquet"]),
        format("mcap", &["run.mcap"]),
    ]
}

fn builtin_controllers() -> Vec<ControllerEntry> {
    vec![
        ControllerEntry {
            name: "dang_horn".into(),
            params: None,
            build: Box::new(|s: &Scenario| Box::new(DangHorn::new(s.params.clone())) as Box<dyn Controller>),
        },
        ControllerEntry::with_params(
            "olfati_saber",
            OlfatiSaberParams::errors,
            OlfatiSaberParams::warnings,
            |p: &OlfatiSaberParams, s| Box::new(s.olfati_saber_with(*p)),
        ),
    ]
}

/// Makes `catalogue` the process's; `false` if it was fixed already
/// (installed, or read by a scenario).
pub(crate) fn install(catalogue: Catalogue) -> bool {
    INSTALLED.set(catalogue).is_ok()
}

/// The process's catalogue (the built-ins if none was installed).
fn catalogue() -> &'static Catalogue {
    INSTALLED.get_or_init(builtin)
}

/// The controller named `name`, if any.
pub(crate) fn find(name: &str) -> Option<&'static ControllerEntry> {
    catalogue().controllers.iter().find(|e| e.name == name)
}

/// The controllers that read a `[params.<name>]` table of their own.
pub(crate) fn with_tables() -> impl Iterator<Item = &'static ControllerEntry> {
    catalogue().controllers.iter().filter(|e| e.params.is_some())
}

/// The registered controllers' names, in registration order (built-ins first), for messages.
pub(crate) fn names() -> Vec<&'static str> {
    catalogue().controllers.iter().map(|e| e.name.as_str()).collect()
}

/// The force term named `name`, if any.
pub(crate) fn find_term(name: &str) -> Option<&'static TermEntry> {
    catalogue().terms.iter().find(|e| e.name == name)
}

/// The registered force terms' names, in registration order, for messages.
pub(crate) fn term_names() -> Vec<&'static str> {
    catalogue().terms.iter().map(|e| e.name.as_str()).collect()
}

/// The rule named `name`, if any.
pub(crate) fn find_rule(name: &str) -> Option<&'static RuleEntry> {
    catalogue().rules.iter().find(|e| e.name == name)
}

/// The registered rules' names, in registration order (built-ins first), for messages.
pub(crate) fn rule_names() -> Vec<&'static str> {
    catalogue().rules.iter().map(|e| e.name.as_str()).collect()
}

/// The files of the format named `name`; `None` if no sink has that name.
pub(crate) fn format_files(name: &str) -> Option<&'static [String]> {
    catalogue()
        .formats
        .iter()
        .find(|e| e.name == name)
        .map(|e| e.files.as_slice())
}

/// The formats' names, in registration order (built-ins first), for messages.
pub(crate) fn format_names() -> Vec<&'static str> {
    catalogue().formats.iter().map(|e| e.name.as_str()).collect()
}

/// What the process's sinks know of a format (the methods that need the
/// catalogue: a sink is registered by a binary of the user's).
impl RecordFormat {
    /// Every format of this process: the built-ins, then the registered sinks.
    pub fn all() -> Vec<RecordFormat> {
        format_names()
            .into_iter()
            .map(|name| RecordFormat::from(name.to_string()))
            .collect()
    }

    /// The files that this format records a run into (beside `scenario.json`,
    /// `contacts.csv` and `summary.json`, which every format writes); none for
    /// a name that no sink of this process has.
    pub fn files(&self) -> &'static [String] {
        format_files(self.name()).unwrap_or(&[])
    }

    /// The file that holds a run's trajectory in this format: `trajectory.csv`
    /// or `.parquet` for the tables, else the format's first file (`run.mcap`,
    /// which holds it among other topics); `None` for a name no sink has.
    pub fn trajectory_file(&self) -> Option<String> {
        match self {
            RecordFormat::Csv | RecordFormat::Parquet => Some(self.file("trajectory")),
            _ => self.files().first().cloned(),
        }
    }
}

/// A format of this process's sinks (the CLI's `--record-format`).
impl std::str::FromStr for RecordFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match format_files(s) {
            Some(_) => Ok(RecordFormat::from(s.to_string())),
            None => Err(format!(
                "unknown record format `{s}`; allowed: {}",
                format_names().join(", ")
            )),
        }
    }
}

impl Scenario {
    /// The scenario's own controller (`[controller] kind`, with its parameters),
    /// built by the entry registered under its name (the built-ins are entries
    /// too), with the force terms of `[controller] terms` added after its forces.
    ///
    /// # Panics
    /// If no controller of that name is registered in this process. A scenario
    /// read from a file always names one (the name is checked as it is read); a
    /// scenario edited in code may not.
    pub fn controller(&self) -> Box<dyn Controller> {
        let name = self.controller.name();
        let controller = match find(name) {
            Some(entry) => (entry.build)(self),
            None => panic!(
                "controller `{name}` is not registered in this process (registered: {})",
                names().join(", ")
            ),
        };
        if self.terms.is_empty() {
            return controller;
        }
        let mut with = WithTerms::new(controller);
        for (term, params) in &self.terms {
            match find_term(term) {
                Some(entry) => with = with.with_boxed_term((entry.build)(self, params)),
                None => panic!("force term `{term}` is not registered in this process"),
            }
        }
        Box::new(with)
    }

    /// The scenario's own membership rule (`[membership] rule`), made by the
    /// entry registered under its name (the paper's is an entry too).
    ///
    /// # Panics
    /// If no rule of that name is registered in this process (as for
    /// [`Scenario::controller`]).
    pub fn membership_rule(&self) -> Box<dyn MembershipRule> {
        let name = self.membership.name();
        match find_rule(name) {
            Some(entry) => (entry.build)(self),
            None => panic!(
                "membership rule `{name}` is not registered in this process (registered: {})",
                rule_names().join(", ")
            ),
        }
    }
}
