//! The whole scenario file: [`Scenario::from_file`] and [`Scenario::from_toml`],
//! the timing keys, and the top level that calls each table's reader.

use std::path::Path;

use nalgebra::Vector2;
use rand::Rng;
use serde::Deserialize;

use super::check::Check;
use super::raw::RawScenario;
use super::robots::MAX_ROBOTS;
use super::{controller, imperfect_robots, obstacles, params, robots, target};
use crate::control::ControllerKind;
use crate::error::{Error, InputErrors, Result};
use crate::scenario::Scenario;
use crate::scenario::generators;
use crate::scenario::source::SourceMap;
use toml::de::DeValue;

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Scenario::from_toml_of(&text, &path.display().to_string(), path)
    }

    /// Parses and validates scenario text that stands for the file `source` (the
    /// file itself, or a sweep's or falsification's edit of it); `label` names it in
    /// error messages. The scenario's `source` is that file, and its name, when the
    /// text gives none, the file's stem.
    pub fn from_toml_of(text: &str, label: &str, source: &Path) -> Result<Scenario> {
        let mut s = Scenario::from_toml(text, label)?;
        s.source = Some(source.to_path_buf());
        if s.name.is_empty() {
            s.name = source
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        Ok(s)
    }

    /// Parses and validates scenario text; `file` names it in error messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Scenario> {
        let src = SourceMap::parse(file, text).map_err(Error::input)?;
        // A registered controller's `[params.<name>]` is read by its entry, after the rest.
        let mut document = src.document();
        if let Some(DeValue::Table(params)) = document.get_mut().get_mut("params").map(|v| v.get_mut()) {
            for name in controller::registered_tables(&src) {
                params.remove(name.as_str());
            }
        }
        let raw = RawScenario::deserialize(toml::de::Deserializer::from(document))
            .map_err(|e| Error::input(src.serde_error(&e)))?;
        let mut check = Check::new(&src);
        let scenario = build(raw, &mut check);
        let Check { errors, mut fatal, .. } = check;
        if !fatal.is_empty() {
            // What serde could not read is reported alone, the first in the file.
            fatal.sort_by_key(|e| (e.line, e.column));
            fatal.truncate(1);
            return Err(Error::Input(InputErrors(fatal)));
        }
        if errors.is_empty()
            && let Some(s) = scenario
        {
            return Ok(s);
        }
        Err(Error::Input(InputErrors::in_file_order(errors)))
    }
}

/// The step, its count and the recording interval.
fn timing(raw: &RawScenario, c: &mut Check) {
    let mut ok = c.positive("duration", raw.duration);
    ok &= c.positive("dt", raw.dt);
    if ok {
        if raw.dt > raw.duration {
            c.err(
                "dt",
                format!("dt = {} is longer than the duration {}", raw.dt, raw.duration),
            );
        }
        let steps = raw.duration / raw.dt;
        if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) {
            c.err(
                "duration",
                format!(
                    "must be a whole number of steps of dt = {}; {} / {} = {steps}",
                    raw.dt, raw.duration, raw.dt
                ),
            );
        }
        if raw.duration / raw.dt > 1e12 {
            c.err("duration", "more than 10^12 steps".to_string());
        }
    }
    if !(1..=1000).contains(&raw.substeps) {
        c.err(
            "substeps",
            format!("must be a whole number from 1 to 1000, got {}", raw.substeps),
        );
    }
    if c.positive("record_every", raw.record_every) && raw.dt > 0.0 {
        let k = raw.record_every / raw.dt;
        if k.round() < 1.0 || (k - k.round()).abs() > 1e-6 * k.max(1.0) {
            c.err(
                "record_every",
                format!("must be a whole multiple of dt = {}, got {}", raw.dt, raw.record_every),
            );
        }
    }
}

fn build(raw: RawScenario, c: &mut Check) -> Option<Scenario> {
    let mut warnings = Vec::new();
    timing(&raw, c);
    c.non_negative("initial_jitter", raw.initial_jitter);

    // Parameters.
    let params = raw.params.clone();
    let kind = raw.controller.kind.clone();
    params::table_i(&params, c, &mut warnings);
    if c.errors.is_empty() {
        params::strongest_fields(&params, c);
    }
    let controller_params = controller::registered(&kind, c, &mut warnings);
    let terms = controller::terms(&raw.controller.terms, c, &mut warnings);
    controller::rule(&raw.membership.rule, c);
    controller::record_format(&raw.record_format, c);

    // Robots.
    let mass_ok = c.positive("robot.mass", raw.robot.mass);
    let radius_ok = c.positive("robot.radius", raw.robot.radius);
    let (mut robots, origin_of) = robots::robots(&raw, c);
    if robots.len() < 2 && c.errors.is_empty() {
        c.err(
            "robots",
            format!("a swarm needs at least 2 robots, this scenario has {}", robots.len()),
        );
    }
    if robots.len() > MAX_ROBOTS {
        c.err(
            "robot_groups",
            format!("{} robots in all; swarmfind holds at most {MAX_ROBOTS}", robots.len()),
        );
        return None;
    }
    if raw.initial_jitter > 0.0 && raw.initial_jitter.is_finite() {
        let mut rng = generators::rng(raw.seed, u64::MAX);
        for r in &mut robots {
            let j = raw.initial_jitter;
            r.position += Vector2::new(rng.random_range(-j..=j), rng.random_range(-j..=j));
        }
    }

    // Obstacles.
    let mut obstacles = Vec::new();
    for k in 0..raw.obstacles.len() {
        if let Some(ob) = obstacles::obstacle(&format!("obstacles[{k}]"), c) {
            obstacles.push(ob);
        }
    }

    let target = target::target(c);
    let imperfect_raw = imperfect_robots::Raw {
        actuation: &raw.actuation,
        sensing: &raw.sensing,
        events: &raw.events[..],
        mass: raw.robot.mass,
        radius: raw.robot.radius,
        obstacles: &obstacles,
    };
    let (imperfect, event_sites) =
        imperfect_robots::build(imperfect_raw, raw.dt, raw.duration, &robots, c.src, &mut c.errors);
    // The unicycle model and `remove`/`add` events are not combined (yet): both
    // backends would need a unicycle body that comes and goes.
    if robots.iter().any(|r| r.unicycle.is_some()) {
        for (k, e) in raw.events.iter().enumerate() {
            if e.changes_presence() {
                c.errors.push(c.src.error_at(
                    &format!("events[{k}].kind"),
                    "`remove` and `add` events are not supported in a scenario with unicycle robots \
                     (`model = \"unicycle\"`); use `fail`, or point-mass robots",
                ));
            }
        }
    }

    if !c.errors.is_empty() || !c.fatal.is_empty() || !mass_ok || !radius_ok {
        return None;
    }
    robots::overlaps(&robots, &origin_of, c);
    obstacles::inside_obstacles(&robots, &origin_of, &obstacles, c);
    // The list lives as long as the run: give back what growing it left over.
    robots.shrink_to_fit();

    let mut s = Scenario {
        name: raw.name.unwrap_or_default(),
        source: None,
        duration: raw.duration,
        dt: raw.dt,
        substeps: raw.substeps as u32,
        record_every: raw.record_every,
        seed: raw.seed,
        initial_jitter: raw.initial_jitter,
        require_no_contact: raw.require_no_contact,
        robots,
        obstacles,
        target: target?,
        params,
        membership: raw.membership.rule.clone(),
        controller: kind.clone(),
        controller_params,
        terms,
        imperfect,
        event_sites,
        record_format: raw.record_format.clone(),
        warnings,
    };
    // The step-size bound is that of the paper's force laws.
    if c.errors.is_empty()
        && kind == ControllerKind::DangHorn
        && let Some(w) = crate::scenario::stability_bound::analyse(&s).warning()
    {
        s.warnings.push(w);
    }
    Some(s)
}
