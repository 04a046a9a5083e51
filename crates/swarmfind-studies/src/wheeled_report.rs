//! `swarmfind wheeled`: the paper's three runs on unicycle robots
//! (`[robot] model = "unicycle"`), under both built-in controllers and several
//! hand distances, beside the paper's point masses: the generated section of
//! `docs/reports/WHEELED.md`.
//!
//! Every run is on the ideal backend (contact-free the rapier backend gives the
//! same runs to the bit: the library's `wheeled` tests), and the section is a
//! deterministic function of the runs (fixed precision, no wall times or
//! paths), so a test checks that the committed section is what the command
//! writes. Only the text between [`BEGIN`] and [`END`] is rewritten.

use std::fmt::Write as _;
use std::path::Path;

use crate::kit::{self, Case, Column, Edit, Number, Source, Table, edit};
use swarmfind::backend::BackendKind;
use swarmfind::record::Summary;
use swarmfind::{Error, Result};

/// The scenarios of the section, by file stem.
pub const SCENARIOS: [&str; 3] = ["paper_fig6_7", "paper_fig8_9", "paper_fig10"];

/// The hand distances of the unicycle runs, m (the robots' radius is 1 m).
pub const HANDLES: [f64; 3] = [0.5, 1.0, 2.0];

/// The line that opens the generated section.
pub const BEGIN: &str = "<!-- swarmfind wheeled: generated from here; do not edit by hand -->";
/// The line that closes it.
pub const END: &str = "<!-- swarmfind wheeled: generated up to here -->";

/// The controllers of the section, as it names them: the paper's, and
/// Olfati-Saber's at its defaults.
pub fn controllers() -> [Edit; 2] {
    [edit::dang_horn(), edit::olfati_saber().labelled("olfati_saber")]
}

/// The robots of the section, in its order: the paper's point masses, then
/// unicycles with each hand of [`HANDLES`].
pub fn robots() -> Vec<Edit> {
    std::iter::once(Edit::none("point"))
        .chain(HANDLES.map(edit::unicycles))
        .collect()
}

/// Where a run is in the section: indices into the sources, [`controllers`] and [`robots`].
pub type At = (usize, usize, usize);

/// Every run of the section: each scenario under each controller with each
/// kind of robot, on the ideal backend.
pub fn cases(sources: &[Source]) -> Vec<Case<'_, At>> {
    let mut cases = Vec::new();
    for (s, source) in sources.iter().enumerate() {
        for (c, controller) in controllers().iter().enumerate() {
            for (r, robots) in robots().iter().enumerate() {
                cases.push(Case {
                    at: (s, c, r),
                    source,
                    edit: controller.then(robots),
                    backend: BackendKind::Ideal,
                    seed: None,
                });
            }
        }
    }
    cases
}

/// Runs one case of the section: its summary.
pub fn measure(case: &Case<At>, scenario: &swarmfind::scenario::Scenario) -> Result<Summary> {
    Ok(case.builder(scenario).start()?.run_to_end()?.summary)
}

const METRES: Number = Number::new(2);
const SECONDS: Number = Number::new(1).none("never");

/// The table's columns after the controller and the robots.
const COLUMNS: [Column<Summary>; 7] = [
    ("joins (s)", |s| {
        let joins: Vec<String> = s.first_member_time.iter().map(|t| SECONDS.of(*t)).collect();
        joins.join(", ")
    }),
    ("all (s)", |s| SECONDS.of(s.all_members_time)),
    ("final spacing error (m)", |s| METRES.of(s.spacing_error)),
    ("contacts", |s| s.contacts.to_string()),
    ("closest pair (m)", |s| METRES.of(s.min_robot_distance)),
    ("closest obstacle (m)", |s| METRES.of(s.min_obstacle_distance)),
    ("final tracking error (m)", |s| METRES.of(s.tracking_error)),
];

/// The generated section (from [`BEGIN`] to [`END`], both lines included), from
/// the runs of [`cases`] of `sources`.
pub fn render(sources: &[Source], cases: &[Case<At>], runs: &[Summary]) -> String {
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
    let (controllers, robots) = (controllers(), robots());
    for (k, source) in sources.iter().enumerate() {
        writeln!(md).unwrap();
        writeln!(md, "### `scenarios/{}.toml`", source.name).unwrap();
        writeln!(md).unwrap();
        let mut table = Table::new(
            ["controller", "robots"]
                .into_iter()
                .chain(COLUMNS.map(|(heading, _)| heading)),
        );
        for (case, summary) in cases.iter().zip(runs).filter(|(c, _)| c.at.0 == k) {
            let (_, c, r) = case.at;
            table.row(
                [controllers[c].label.clone(), robots[r].label.clone()]
                    .into_iter()
                    .chain(COLUMNS.iter().map(|(_, cell)| cell(summary))),
            );
        }
        write!(md, "{table}").unwrap();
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

/// Options of [`write()`].
pub struct Options<'a> {
    /// Where the scenario files are.
    pub scenarios: &'a Path,
    /// The document whose generated section is rewritten (created if missing).
    pub doc: &'a Path,
    /// Runs at once.
    pub jobs: usize,
    /// Called with a line per finished run.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
}

/// Runs everything and rewrites the document's generated section atomically.
pub fn write(opts: &Options) -> Result<()> {
    let sources = SCENARIOS
        .iter()
        .map(|stem| Source::file(opts.scenarios, stem))
        .collect::<Result<Vec<_>>>()?;
    let cases = cases(&sources);
    let run = kit::Options {
        jobs: Some(opts.jobs),
        progress: opts.progress,
    };
    let runs = kit::run(&cases, &run, measure)?;
    let old = match std::fs::read_to_string(opts.doc) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(source) => return Err(Error::read(opts.doc, source)),
    };
    let md = splice(&old, &render(&sources, &cases, &runs));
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
    fn robots_in_order() {
        let labels: Vec<String> = robots().into_iter().map(|e| e.label).collect();
        assert_eq!(
            labels,
            ["point", "unicycle, L = 0.5 m", "unicycle, L = 1 m", "unicycle, L = 2 m"]
        );
    }
}
