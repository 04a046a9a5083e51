//! A scenario from its record (`scenario.json`): [`Scenario::from_record`].

use std::path::PathBuf;

use crate::control::ControllerKind;
use crate::error::{Error, Result};
use crate::scenario::catalogue;
use crate::scenario::{Obstacle, RegisteredParams, Scenario, ScenarioRecord};

impl Scenario {
    /// The scenario that `record` ([`Scenario::record`], what `scenario.json`
    /// holds) stands for: the same robots (generated and jittered as they
    /// were: `initial_jitter` is 0, the jitter being in the positions), obstacles,
    /// target, parameters, controller, membership rule, imperfections and
    /// record format, so that it simulates as the scenario recorded did and
    /// `Scenario::from_record(&s.record())?.record() == s.record()`.
    ///
    /// A record holds no more than that: `require_no_contact` is false, there
    /// are no warnings, and an error an `add` event finds during the run is
    /// located at `(scenario)` rather than at the file's line. Refused
    /// ([`Error::ScenarioRecord`]): a registered controller or force term
    /// (their parameters are read by their entry, from TOML), a membership
    /// rule or output sink not registered in this process, an obstacle polygon
    /// that is not convex.
    pub fn from_record(record: &ScenarioRecord) -> Result<Scenario> {
        let refuse = |message: String| Error::ScenarioRecord {
            name: record.name.clone(),
            message,
        };
        if let ControllerKind::Custom(name) = &record.controller {
            return Err(refuse(format!(
                "its controller `{name}` is a registered one, whose parameters only a scenario file gives"
            )));
        }
        if let Some(term) = record.controller_terms.first() {
            return Err(refuse(format!(
                "its force term `{}` is a registered one, whose parameters only a scenario file gives",
                term.name
            )));
        }
        if catalogue::find_rule(record.membership.name()).is_none() {
            return Err(refuse(format!(
                "its membership rule `{}` is not registered in this process",
                record.membership.name()
            )));
        }
        if catalogue::format_files(record.record_format.name()).is_none() {
            return Err(refuse(format!(
                "its output sink `{}` is not registered in this process",
                record.record_format.name()
            )));
        }
        let obstacles = record
            .obstacles
            .iter()
            .enumerate()
            .map(|(k, shape)| {
                Obstacle::new(shape.clone()).ok_or_else(|| refuse(format!("obstacle {k} is not a convex shape")))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Scenario {
            name: record.name.clone(),
            source: record.source.as_ref().map(PathBuf::from),
            duration: record.duration,
            dt: record.dt,
            substeps: record.substeps,
            record_every: record.record_every,
            seed: record.seed,
            initial_jitter: 0.0,
            require_no_contact: false,
            robots: record.robots.clone(),
            obstacles,
            target: record.target.clone(),
            params: record.params.clone(),
            membership: record.membership.clone(),
            controller: record.controller.clone(),
            controller_params: (record.controller == ControllerKind::OlfatiSaber)
                .then(|| RegisteredParams::of(record.olfati_saber.unwrap_or_default())),
            terms: Vec::new(),
            imperfect: record.imperfect.clone(),
            event_sites: Vec::new(),
            record_format: record.record_format.clone(),
            warnings: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;

    #[test]
    fn every_scenario_of_the_repository_comes_back_from_its_record() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
        let mut seen = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            // The sweep and falsification files are not scenarios; the large
            // stress scenarios would only take long.
            if !name.ends_with(".toml") || name.starts_with("sweep_") || name.starts_with("falsify_ring.") {
                continue;
            }
            if name.starts_with("stress_100k") || name.contains("_10k") {
                continue;
            }
            let s = Scenario::from_file(&path).unwrap();
            let back = Scenario::from_record(&s.record()).unwrap();
            assert_eq!(back.record(), s.record(), "{name}");
            let json = |s: &Scenario| serde_json::to_string(&s.record()).unwrap();
            // Through JSON, as a checkpoint carries it: the same to the bit.
            let through: crate::scenario::ScenarioRecord = serde_json::from_str(&json(&s)).unwrap();
            assert_eq!(json(&Scenario::from_record(&through).unwrap()), json(&s), "{name}");
            assert_eq!(back.imperfect, s.imperfect, "{name}");
            seen += 1;
        }
        assert!(seen >= 10, "only {seen} scenarios read");
    }

    #[test]
    fn a_registered_controller_is_refused() {
        let text = include_str!("../../../../../scenarios/paper_fig8_9.toml");
        let mut record = Scenario::from_toml(text, "fig8_9.toml").unwrap().record();
        record.controller = crate::control::ControllerKind::Custom("mine".into());
        let e = Scenario::from_record(&record).unwrap_err();
        assert!(e.to_string().contains("registered"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }
}
