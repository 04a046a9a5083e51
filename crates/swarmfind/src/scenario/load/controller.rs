//! `[controller]`, the `[params.<name>]` of the controllers that read one
//! (`olfati_saber` and those of a binary of the user's) and of the force
//! terms, `[membership] rule`, and the `record_format`'s sink.

use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

use serde::Deserialize;

use super::check::Check;
use crate::control::ControllerKind;
use crate::control::membership::MembershipKind;
use crate::scenario::catalogue::{self, ParseParams};
use crate::scenario::source::SourceMap;
use crate::scenario::{RecordFormat, RegisteredParams};

/// The `[params.<name>]` tables that registered entries read, not `[params]`'s
/// own reader: those of the controllers that read one, that of a `[controller]
/// kind` which no controller is registered as (its error is the kind's), and
/// those of the `[controller] terms`.
pub(super) fn registered_tables(src: &SourceMap) -> Vec<String> {
    let mut names: Vec<String> = catalogue::with_tables().map(|e| e.name.clone()).collect();
    if let Some(DeValue::String(name)) = src.spanned_at("controller.kind").map(|v| v.get_ref())
        && let ControllerKind::Custom(name) = ControllerKind::from(name.to_string())
        && !names.contains(&name)
    {
        names.push(name);
    }
    if let Some(DeValue::Array(terms)) = src.spanned_at("controller.terms").map(|v| v.get_ref()) {
        for t in terms.iter() {
            if let DeValue::String(name) = t.get_ref() {
                names.push(name.to_string());
            }
        }
    }
    names
}

/// Checks that the membership rule is registered.
pub(super) fn rule(kind: &MembershipKind, c: &mut Check) {
    if catalogue::find_rule(kind.name()).is_none() {
        c.err(
            "membership.rule",
            format!(
                "no membership rule is registered as `{}`; registered: {} (a binary of your own registers more: docs/EXTENDING.md)",
                kind.name(),
                catalogue::rule_names().join(", ")
            ),
        );
    }
}

/// Checks that a sink is registered for the output format.
pub(super) fn record_format(format: &RecordFormat, c: &mut Check) {
    if catalogue::format_files(format.name()).is_none() {
        c.err(
            "record_format",
            format!(
                "no output sink is registered as `{}`; registered: {} (a binary of your own registers more: docs/EXTENDING.md)",
                format.name(),
                catalogue::format_names().join(", ")
            ),
        );
    }
}

/// Reads `[params.<name>]` with a registered entry's reader; a missing table
/// reads as an empty one, and the errors of a missing key then stand at `named_at`.
/// Its warnings go to `warnings`, as `params.<name>.<key> <what>`.
fn read_params(
    name: &str,
    parse: &ParseParams,
    named_at: &str,
    c: &mut Check,
    warnings: &mut Vec<String>,
) -> Option<RegisteredParams> {
    let at = format!("params.{name}");
    let given = c.src.spanned_at(&at).cloned();
    let value = given
        .clone()
        .unwrap_or_else(|| Spanned::new(0..0, DeValue::Table(DeTable::new())));
    let table = match serde_json::Value::deserialize(ValueDeserializer::from(value.clone())) {
        Ok(t) => t,
        Err(e) => {
            c.fatal.push(c.src.serde_error(&e));
            return None;
        }
    };
    match parse(value) {
        Ok(read) => {
            let ok = read.errors.is_empty();
            for (key, message) in read.errors {
                c.err(&format!("{at}.{key}"), message);
            }
            warnings.extend(
                read.warnings
                    .into_iter()
                    .map(|(key, what)| format!("{at}.{key} {what}")),
            );
            ok.then(|| RegisteredParams::new(read.parsed, table))
        }
        Err(e) => {
            let mut error = c.src.serde_error(&e);
            if given.is_none() {
                error = c
                    .src
                    .error_at(named_at, format!("`{name}` reads [{at}]: {}", error.message));
            }
            c.fatal.push(error);
            None
        }
    }
}

/// Checks that the controller is registered, and reads its `[params.<name>]`
/// with its entry (`None` for `dang_horn`, which reads none, and after an
/// error). The tables of the other controllers that read one are checked too
/// (a scenario holds no invalid value), and a warning says they are not read.
pub(super) fn registered(kind: &ControllerKind, c: &mut Check, warnings: &mut Vec<String>) -> Option<RegisteredParams> {
    let name = kind.name();
    let Some(entry) = catalogue::find(name) else {
        c.err(
            "controller.kind",
            format!(
                "no controller is registered as `{name}`; registered: {} (a binary of your own registers more: docs/EXTENDING.md)",
                catalogue::names().join(", ")
            ),
        );
        return None;
    };
    for other in catalogue::with_tables().filter(|e| e.name != name) {
        let at = format!("params.{}", other.name);
        if c.src.spanned_at(&at).is_some()
            && let Some(parse) = &other.params
        {
            read_params(&other.name, parse, &at, c, &mut Vec::new());
            warnings.push(format!(
                "[{at}] is not read: the scenario runs `{name}` ([controller] kind)"
            ));
        }
    }
    read_params(name, entry.params.as_ref()?, "controller.kind", c, warnings)
}

/// Reads the `[controller] terms`: each a registered force term, listed once,
/// with its `[params.<name>]`.
pub(super) fn terms(names: &[String], c: &mut Check, warnings: &mut Vec<String>) -> Vec<(String, RegisteredParams)> {
    let mut out = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let at = format!("controller.terms[{k}]");
        if names[..k].contains(name) {
            c.err(&at, format!("force term `{name}` is listed twice"));
            continue;
        }
        let Some(entry) = catalogue::find_term(name) else {
            let known = catalogue::term_names();
            c.err(
                &at,
                format!(
                    "no force term is registered as `{name}`; registered: {} (a binary of your own registers them: docs/EXTENDING.md)",
                    if known.is_empty() { "none".to_string() } else { known.join(", ") }
                ),
            );
            continue;
        };
        if let Some(p) = read_params(name, &entry.params, &at, c, warnings) {
            out.push((name.clone(), p));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::control::ControllerKind;
    use crate::error::Error;
    use crate::model::OlfatiSaberParams;
    use crate::scenario::Scenario;

    const BASE: &str = "duration = 1.0\n[[robots]]\nposition = [0.0, 0.0]\n[[robots]]\nposition = [5.0, 0.0]\n[target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n";

    /// The one error of `extra` appended to BASE (from line 9 on): (line, column, field, message).
    fn error(extra: &str) -> (usize, usize, String, String) {
        match Scenario::from_toml(&format!("{BASE}{extra}"), "s.toml") {
            Err(Error::Input(e)) => {
                assert_eq!(e.0.len(), 1, "{e}");
                let e = &e.0[0];
                (e.line, e.column, e.field.clone(), e.message.clone())
            }
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("{extra:?} must be rejected"),
        }
    }

    #[test]
    fn the_controller_kind_and_its_parameters_are_read() {
        let s = Scenario::from_toml(BASE, "s.toml").unwrap();
        assert_eq!(s.controller, ControllerKind::DangHorn);
        assert_eq!(s.controller().name(), "dang_horn");
        assert_eq!(s.sensing_ranges().robots, 30.0);
        let s = Scenario::from_toml(
            &format!("{BASE}[controller]\nkind = \"olfati_saber\"\n[params.olfati_saber]\nd = 20.0\nr = 24.0\n"),
            "s.toml",
        )
        .unwrap();
        assert_eq!(s.controller, ControllerKind::OlfatiSaber);
        let c = s.controller();
        assert_eq!(c.name(), "olfati_saber");
        assert_eq!(c.desired_distance(), Some(20.0));
        assert_eq!((c.ranges().robots, c.ranges().obstacles), (24.0, 5.04));
        assert_eq!(s.sensing_ranges(), c.ranges());
        assert_eq!(
            s.olfati_saber_params(),
            Some(&OlfatiSaberParams {
                d: 20.0,
                r: 24.0,
                ..Default::default()
            })
        );
    }

    #[test]
    fn bad_values_are_located() {
        let os = "[params.olfati_saber]\n"; // line 9; the key is on line 10
        let cases: &[(&str, usize, usize, &str, &str)] = &[
            ("epsilon = nan", 10, 11, "params.olfati_saber.epsilon", "finite"),
            ("r = 0.0", 10, 5, "params.olfati_saber.r", "must be positive"),
            (
                "d_obstacle = -1.0",
                10,
                14,
                "params.olfati_saber.d_obstacle",
                "must be positive",
            ),
            (
                "d = 9.0",
                10,
                5,
                "params.olfati_saber.d",
                "d = 9 must be smaller than the interaction range r = params.olfati_saber.r = 8.4",
            ),
            (
                "h_alpha = 1.0",
                10,
                11,
                "params.olfati_saber.h_alpha",
                "between 0 and 1",
            ),
            ("h_beta = 0.0", 10, 10, "params.olfati_saber.h_beta", "between 0 and 1"),
            ("a = 6.0", 10, 5, "params.olfati_saber.a", "a = 6 must not exceed b = 5"),
            // d_obstacle is not in the file: the error stands at its table's header
            (
                "r_obstacle = 4.0",
                9,
                1,
                "params.olfati_saber.d_obstacle",
                "d_obstacle = 4.2 must be smaller than the obstacle range",
            ),
            (
                "c2_gamma = -1.0",
                10,
                12,
                "params.olfati_saber.c2_gamma",
                "must be zero or positive",
            ),
            ("c3 = 1.0", 10, 1, "params.olfati_saber.c3", "unknown field `c3`"),
        ];
        for &(line, at_line, at_col, field, phrase) in cases {
            let (l, col, f, m) = error(&format!("{os}{line}\n"));
            assert_eq!((l, col, f.as_str()), (at_line, at_col, field), "{line}: {m}");
            assert!(m.contains(phrase), "{line}: {m}");
        }
        let (l, col, f, m) = error("[controller]\nkind = \"boids\"\n");
        assert_eq!((l, col, f.as_str()), (10, 8, "controller.kind"), "{m}");
        assert!(
            m.contains("no controller is registered as `boids`") && m.contains("dang_horn, olfati_saber"),
            "{m}"
        );
        let (_, _, f, m) = error("[controller]\nrule = 1\n");
        assert_eq!(f, "controller.rule", "{m}");
    }

    #[test]
    fn zero_gains_warn_only_when_the_controller_runs() {
        let text = format!("{BASE}[params.olfati_saber]\nc1_beta = 0.0\n");
        let w = Scenario::from_toml(&text, "s.toml").unwrap().warnings;
        assert_eq!(
            w,
            ["[params.olfati_saber] is not read: the scenario runs `dang_horn` ([controller] kind)"]
        );
        let text = format!("{text}[controller]\nkind = \"olfati_saber\"\n");
        let w = Scenario::from_toml(&text, "s.toml").unwrap().warnings;
        assert_eq!(w, ["params.olfati_saber.c1_beta = 0 switches that force term off"]);
    }
}
