//! `swarmfind wheeled`: the paper's three runs on unicycle robots
//! (`[robot] model = "unicycle"`), under both built-in controllers and several
//! hand distances, beside the paper's point masses: the generated section of
//! `docs/WHEELED.md`.
//!
//! Every run is on the ideal backend (contact-free the rapier backend gives the
//! same runs to the bit: `tests/wheeled.rs`), and the section is a
//! deterministic function of the runs (fixed precision, no wall times or
//! paths), so a test checks that the committed section is what the command
//! writes. Only the text between [`BEGIN`] and [`END`] is rewritten.

use std::fmt::Write as _;
use std::path::Path;

use rayon::prelude::*;

use swarmfind::backend::BackendKind;
use swarmfind::control::ControllerKind;
use swarmfind::record::Summary;
use swarmfind::scenario::Scenario;
use swarmfind::{Error, Result};

/// The scenarios of the section, by file stem.
pub const SCENARIOS: [&str; 3] = ["paper_fig6_7", "paper_fig8_9", "paper_fig10"];

/// The hand distances of the unicycle runs, m (the robots' radius is 1 m).
pub const HANDLES: [f64; 3] = [0.5, 1.0, 2.0];

/// The controllers of the section.
pub const CONTROLLERS: [ControllerKind; 2] = [ControllerKind::DangHorn, ControllerKind::OlfatiSaber];

/// The line that opens the generated section.
pub const BEGIN: &str = "<!-- swarmfind wheeled: generated from here; do not edit by hand -->";
/// The line that closes it.
pub const END: &str = "<!-- swarmfind wheeled: generated up to here -->";

/// A robot model as the section runs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Model {
    /// The paper's point masses.
    Point,
    /// Unicycles with the hand this many metres ahead.
    Unicycle(f64),
}

impl Model {
    /// Every model of the section, in its order.
    pub fn all() -> Vec<Model> {
        std::iter::once(Model::Point)
            .chain(HANDLES.iter().map(|&l| Model::Unicycle(l)))
            .collect()
    }

    /// The section's name for it.
    pub fn label(self) -> String {
        match self {
            Model::Point => "point".to_string(),
            Model::Unicycle(l) => format!("unicycle, L = {l} m"),
        }
    }
}

/// One run of the section.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The scenario's file stem.
    pub stem: &'static str,
    /// The controller.
    pub controller: ControllerKind,
    /// The robots.
    pub model: Model,
    /// The run's summary.
    pub summary: Summary,
}

/// Runs `scenario` (`stem`) under `controller` with robots of `model`.
pub fn measure(scenario: &Scenario, stem: &'static str, controller: ControllerKind, model: Model) -> Result<Measured> {
    let mut s = scenario.clone();
    if let Model::Unicycle(l) = model {
        s = s.with_unicycles(Some(l));
    }
    s.controller = controller;
    s.require_no_contact = false;
    let outcome = swarmfind::sim::run(&s, BackendKind::Ideal, swarmfind::sim::RunOptions::default())?;
    Ok(Measured {
        stem,
        controller,
        model,
        summary: outcome.summary,
    })
}

/// Every run of the section, `jobs` at a time, in a fixed order.
pub fn measure_all(
    scenarios: &Path,
    jobs: usize,
    progress: Option<&(dyn Fn(&Measured) + Sync)>,
) -> Result<Vec<Measured>> {
    let loaded: Vec<(&'static str, Scenario)> = SCENARIOS
        .iter()
        .map(|stem| Ok((*stem, Scenario::from_file(&scenarios.join(format!("{stem}.toml")))?)))
        .collect::<Result<_>>()?;
    let mut work = Vec::new();
    for (stem, s) in &loaded {
        for controller in CONTROLLERS {
            for model in Model::all() {
                work.push((*stem, s, controller, model));
            }
        }
    }
    let pool = swarmfind::threads::pool(jobs.max(1))?;
    pool.install(|| {
        work.par_iter()
            .map(|&(stem, s, controller, model)| {
                let m = measure(s, stem, controller, model)?;
                if let Some(p) = progress {
                    p(&m);
                }
                Ok(m)
            })
            .collect()
    })
}

fn metres(x: Option<f64>) -> String {
    x.map_or("-".to_string(), |x| format!("{x:.2}"))
}

fn seconds(x: Option<f64>) -> String {
    x.map_or("never".to_string(), |x| format!("{x:.1}"))
}

/// The generated section (from [`BEGIN`] to [`END`], both lines included).
pub fn render(runs: &[Measured]) -> String {
    let mut md = String::new();
    writeln!(md, "{BEGIN}").unwrap();
    writeln!(md).unwrap();
    writeln!(
        md,
        "Each paper scenario with its robots as point masses and as unicycles (heading 0 at rest, \
         inertia m r²/2, hand L ahead), under each controller, on the ideal backend for the scenario's \
         whole duration. *Joins* are the first times each robot is a member (R1, R2, ...), *all* the first \
         time every robot is; the closest pair is centre to centre and the closest obstacle centre to \
         surface, over every step; the spacing error (against the controller's own desired distance: \
         r0 = 20 m, Olfati-Saber's d = 7 m) and the tracking error (centroid of the centres to the target) \
         are those of the final state. A contact is an overlap of the bodies."
    )
    .unwrap();
    for stem in SCENARIOS {
        writeln!(md).unwrap();
        writeln!(md, "### `scenarios/{stem}.toml`").unwrap();
        writeln!(md).unwrap();
        writeln!(
            md,
            "| controller | robots | joins (s) | all (s) | final spacing error (m) | contacts | closest pair (m) | closest obstacle (m) | final tracking error (m) |"
        )
        .unwrap();
        writeln!(md, "|---|---|---|---|---|---|---|---|---|").unwrap();
        for m in runs.iter().filter(|m| m.stem == stem) {
            let s = &m.summary;
            let joins: Vec<String> = s.first_member_time.iter().map(|t| seconds(*t)).collect();
            writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                match m.controller {
                    ControllerKind::DangHorn => "dang_horn",
                    ControllerKind::OlfatiSaber => "olfati_saber",
                },
                m.model.label(),
                joins.join(", "),
                seconds(s.all_members_time),
                metres(s.spacing_error),
                s.contacts,
                metres(s.min_robot_distance),
                metres(s.min_obstacle_distance),
                metres(s.tracking_error),
            )
            .unwrap();
        }
    }
    writeln!(md).unwrap();
    writeln!(md, "{END}").unwrap();
    md
}

/// `doc` with its generated section replaced by `section` (appended if it has none).
pub fn splice(doc: &str, section: &str) -> String {
    match (doc.find(BEGIN), doc.find(END)) {
        (Some(a), Some(b)) if b > a => {
            let end = b + END.len();
            let end = if doc[end..].starts_with('\n') { end + 1 } else { end };
            format!("{}{section}{}", &doc[..a], &doc[end..])
        }
        _ => format!("{doc}{section}"),
    }
}

/// Options of [`write`].
pub struct Options<'a> {
    /// Where the scenario files are.
    pub scenarios: &'a Path,
    /// The document whose generated section is rewritten (created if missing).
    pub doc: &'a Path,
    /// Runs at once.
    pub jobs: usize,
    /// Called with each run as it finishes.
    pub progress: Option<&'a (dyn Fn(&Measured) + Sync)>,
}

/// Runs everything and rewrites the document's generated section atomically.
pub fn write(opts: &Options) -> Result<()> {
    let runs = measure_all(opts.scenarios, opts.jobs, opts.progress)?;
    let old = match std::fs::read_to_string(opts.doc) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(source) => return Err(Error::read(opts.doc, source)),
    };
    let md = splice(&old, &render(&runs));
    if let Some(dir) = opts.doc.parent().filter(|d| !d.as_os_str().is_empty()) {
        swarmfind::record::atomic::prepare_dir(dir)?;
    }
    swarmfind::record::atomic::write(opts.doc, md.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splice_replaces_only_the_section() {
        let doc = format!("# Title\n\nhand-written\n\n{BEGIN}\nold\n{END}\n\nafter\n");
        let new = format!("{BEGIN}\nnew\n{END}\n");
        assert_eq!(
            splice(&doc, &new),
            format!("# Title\n\nhand-written\n\n{BEGIN}\nnew\n{END}\n\nafter\n")
        );
        assert_eq!(splice("# T\n", &new), format!("# T\n{BEGIN}\nnew\n{END}\n"));
    }

    #[test]
    fn models_in_order() {
        let labels: Vec<String> = Model::all().into_iter().map(Model::label).collect();
        assert_eq!(
            labels,
            ["point", "unicycle, L = 0.5 m", "unicycle, L = 1 m", "unicycle, L = 2 m"]
        );
    }
}
