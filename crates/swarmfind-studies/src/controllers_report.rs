//! `swarmfind controllers`: the paper's three runs and the flocking scenario,
//! each under both built-in controllers side by side, written as
//! `docs/reports/CONTROLLERS.md`.
//!
//! Each scenario runs under the paper's controller (`dang_horn`), under
//! Olfati-Saber's Algorithm 3 at its own default scale (`d` = 7 m) and under
//! Olfati-Saber scaled to the paper's desired distance (`d` = r0 = 20 m: every
//! distance of `[params.olfati_saber]` times 20/7, gains unchanged), on both
//! backends. Like `docs/reports/REPRODUCTION.md`, the report is a deterministic
//! function of the simulations (no wall times or paths; fixed precision), so a
//! test checks that the committed file is what the command writes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::kit::table::yes_no;
use crate::kit::{self, Case, Column, Edit, Number, Point, Source, Table, edit};
use swarmfind::Result;
use swarmfind::StopReason;
use swarmfind::backend::BackendKind;
use swarmfind::control::Neighbours;
use swarmfind::record::Summary;
use swarmfind::record::{Observer, View};
use swarmfind::scenario::Scenario;

/// The scenarios of the report, by file stem.
pub const SCENARIOS: [&str; 4] = ["paper_fig6_7", "paper_fig8_9", "paper_fig10", "olfati_saber_flock"];

/// The paper's desired distance r0, m, to which the third controller scales Olfati-Saber's `d`.
pub const PAPER_SCALE: f64 = 20.0;

/// The controllers, in the report's order: the paper's with the scenario's
/// Table I parameters, Olfati-Saber's Algorithm 3 at its defaults (d = 7 m), and
/// at the paper's scale (d = 20 m: r = 24 m, d' = 12 m, r' = 14.4 m).
pub fn controllers() -> [Edit; 3] {
    [
        edit::dang_horn(),
        edit::olfati_saber(),
        edit::olfati_saber_at(PAPER_SCALE),
    ]
}

/// The backends: rapier for the table, ideal for its `ideal` column.
pub const BACKENDS: [BackendKind; 2] = [BackendKind::Rapier, BackendKind::Ideal];

/// An observer: the first time the neighbour graph (as sensed, with the
/// controller's robot range) is connected, i.e. one component holds every robot,
/// and whether it is connected at the last state.
#[derive(Debug, Clone, Default)]
pub struct Connectivity {
    /// First time the graph is connected, s.
    pub first: Option<f64>,
    /// Whether the graph is connected at the last state seen.
    pub at_end: bool,
    seen: Vec<bool>,
    stack: Vec<u32>,
}

impl Connectivity {
    /// Is the graph of these neighbour sets connected (one component holds all robots)?
    pub fn connected(&mut self, neighbours: &Neighbours) -> bool {
        let n = neighbours.len();
        if n == 0 {
            return true;
        }
        self.seen.clear();
        self.seen.resize(n, false);
        self.stack.clear();
        self.stack.push(0);
        self.seen[0] = true;
        let mut reached = 1;
        while let Some(i) = self.stack.pop() {
            for &j in neighbours.of(i as usize) {
                if !self.seen[j as usize] {
                    self.seen[j as usize] = true;
                    reached += 1;
                    self.stack.push(j);
                }
            }
        }
        reached == n
    }
}

impl Observer for Connectivity {
    fn step(&mut self, view: &View) -> Result<()> {
        self.at_end = self.connected(&view.sensing.neighbours);
        if self.at_end && self.first.is_none() {
            self.first = Some(view.t);
        }
        Ok(())
    }
}

/// What the report measures of one run.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The controller's desired distance, m.
    pub desired_distance: Option<f64>,
    /// The run's summary.
    pub summary: Summary,
    /// Why it stopped.
    pub stop: StopReason,
    /// When the neighbour graph was first connected, s.
    pub first_connected: Option<f64>,
    /// Whether it is connected at the end.
    pub connected_at_end: bool,
}

/// Runs one case of the report, watching the neighbour graph.
pub fn measure(case: &Case<Point>, scenario: &Scenario) -> Result<Measured> {
    let mut connectivity = Connectivity::default();
    let desired_distance = case.controller(scenario).desired_distance();
    let outcome = case
        .builder(scenario)
        .observer(Box::new(&mut connectivity))
        .start()?
        .run_to_end()?;
    Ok(Measured {
        desired_distance,
        summary: outcome.summary,
        stop: outcome.stop,
        first_connected: connectivity.first,
        connected_at_end: connectivity.at_end,
    })
}

const METRES: Number = Number::new(2);
const SECONDS: Number = Number::new(2).unit("s").none("never");

/// The table's columns after the controller's: heading, and the cell of a run.
const COLUMNS: [Column<Measured>; 8] = [
    ("d (m)", |m| METRES.of(m.desired_distance)),
    ("closest pair (m)", |m| METRES.of(m.summary.min_robot_distance)),
    ("closest obstacle (m)", |m| METRES.of(m.summary.min_obstacle_distance)),
    ("contacts", |m| m.summary.contacts.to_string()),
    ("final spacing error (m)", |m| METRES.of(m.summary.spacing_error)),
    ("final tracking error (m)", |m| METRES.of(m.summary.tracking_error)),
    ("graph first connected", |m| SECONDS.of(m.first_connected)),
    ("connected at the end", |m| yes_no(m.connected_at_end).to_string()),
];

/// The cells of a run, in the table's order.
fn cells(m: &Measured) -> Vec<String> {
    COLUMNS.iter().map(|(_, cell)| cell(m)).collect()
}

/// The report, from the runs of `cases` ([`kit::grid`] of `sources`,
/// [`controllers`] and [`BACKENDS`]).
pub fn render(sources: &[Source], cases: &[Case<Point>], runs: &[Measured]) -> Result<String> {
    let find = |at: Point| cases.iter().zip(runs).find(|(c, _)| c.at == at).map(|(_, m)| m);
    let rapier_and_ideal = |source: usize, edit: usize| {
        let at = |backend| Point { source, edit, backend };
        Some((find(at(BackendKind::Rapier))?, find(at(BackendKind::Ideal))?))
    };
    let mut md = String::new();
    let w = &mut md;
    let _ = writeln!(w, "# Controllers side by side\n");
    let _ = writeln!(
        w,
        "Written by `swarmfind controllers` (`cargo run --release -- controllers`); \
         `crates/swarmfind-studies/tests/it/controllers.rs` fails when this file is not what the command writes. \
         Do not edit it by hand.\n"
    );
    let _ = writeln!(
        w,
        "The paper's three runs and the flocking scenario `scenarios/olfati_saber_flock.toml`, \
         each under both built-in controllers (docs/MODEL.md), on the rapier backend; \
         the ideal backend runs too, and its column says whether its numbers are the same.\n"
    );
    let _ = writeln!(
        w,
        "- **dang_horn**: the paper's controller with the scenario's Table I parameters (r0 = 20 m, r_alpha = r_beta = 30 m)."
    );
    let _ = writeln!(
        w,
        "- **olfati_saber, d = 7 m**: Olfati-Saber (2006), Algorithm 3, with the defaults of docs/SCENARIOS.md \
         (d = 7 m, r = 8.4 m, d' = 4.2 m, r' = 5.04 m)."
    );
    let _ = writeln!(
        w,
        "- **olfati_saber, d = 20 m**: the same with every distance scaled by 20/7 to the paper's r0: \
         d = 20 m, r = 24 m, d' = 12 m, r' = 14.4 m (ε, a, b, the bumps and the gains unchanged). \
         Olfati-Saber's default scale is not the paper's, so both are shown.\n"
    );
    let _ = writeln!(w, "What the columns mean:\n");
    let _ = writeln!(
        w,
        "- *d*: the controller's own desired distance (r0 for dang_horn, d for olfati_saber)."
    );
    let _ = writeln!(
        w,
        "- *closest pair*: the smallest centre-to-centre distance over the run (robots have radius 1 m: below 2 m they touch)."
    );
    let _ = writeln!(
        w,
        "- *closest obstacle*: the smallest centre-to-surface distance over the run (below 1 m a robot touches)."
    );
    let _ = writeln!(
        w,
        "- *contacts*: contacts rapier recorded (robot-robot and robot-obstacle)."
    );
    let _ = writeln!(
        w,
        "- *final spacing error*: at the end, the mean |d_ij - d| over the pairs of neighbours, against \
         each controller's own d and within each controller's own robot range (30 m, 8.4 m or 24 m), \
         so the columns measure different pair sets."
    );
    let _ = writeln!(
        w,
        "- *final tracking error*: at the end, the distance from the robots' centroid to the target."
    );
    let _ = writeln!(
        w,
        "- *graph first connected*: the first time the neighbour graph, sensed with the controller's \
         robot range, has one component holding every robot; *connected at the end*: whether it \
         has at the last state."
    );
    let _ = writeln!(
        w,
        "- *ideal*: `same` when the ideal backend's numbers are those of rapier, else the ideal numbers that differ.\n"
    );
    let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    for (k, source) in sources.iter().enumerate() {
        let s = source.scenario()?;
        let _ = writeln!(w, "## {} (`scenarios/{}.toml`)\n", s.name, source.name);
        let _ = writeln!(
            w,
            "{}, {}, {} s of {} s steps.\n",
            plural(s.robots.len(), "robot"),
            plural(s.obstacles.len(), "obstacle"),
            s.duration,
            s.dt
        );
        let mut table = Table::new(
            ["controller"]
                .into_iter()
                .chain(COLUMNS.map(|(heading, _)| heading))
                .chain(["status", "ideal"]),
        );
        for (e, controller) in controllers().iter().enumerate() {
            let Some((r, i)) = rapier_and_ideal(k, e) else {
                continue;
            };
            let (rc, ic) = (cells(r), cells(i));
            let differ: Vec<String> = COLUMNS
                .iter()
                .zip(rc.iter().zip(&ic))
                .filter(|(_, (a, b))| a != b)
                .map(|((h, _), (_, b))| format!("{h}: {b}"))
                .collect();
            let ideal = if differ.is_empty() && r.stop == i.stop {
                "same".to_string()
            } else {
                differ.join("; ")
            };
            let status = match r.stop {
                StopReason::Completed => "ok".to_string(),
                other => format!("{other:?}"),
            };
            table.row([controller.label.clone()].into_iter().chain(rc).chain([status, ideal]));
        }
        let _ = writeln!(w, "{table}");
    }
    let contacts: usize = runs.iter().map(|m| m.summary.contacts).sum();
    let early = runs.iter().filter(|m| m.stop != StopReason::Completed).count();
    let same = (0..sources.len())
        .flat_map(|k| (0..controllers().len()).filter_map(move |e| rapier_and_ideal(k, e)))
        .filter(|(r, i)| cells(r) == cells(i) && r.stop == i.stop)
        .count();
    let _ = writeln!(
        w,
        "In all, {} runs: {contacts} contacts, {early} stopped before their end; \
         the ideal backend gives the same numbers as rapier in {same} of the {} pairs of runs.",
        runs.len(),
        runs.len() / 2
    );
    Ok(md)
}

/// Options of [`write()`].
pub struct Options<'a> {
    /// Where the scenario files are.
    pub scenarios: &'a Path,
    /// The report's path.
    pub report: &'a Path,
    /// Runs at once.
    pub jobs: usize,
    /// Called with a line per finished run.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
}

/// Runs every scenario under every controller on both backends and writes the
/// report atomically; returns its path.
pub fn write(opts: &Options) -> Result<PathBuf> {
    let sources = SCENARIOS
        .iter()
        .map(|stem| Source::file(opts.scenarios, stem))
        .collect::<Result<Vec<_>>>()?;
    let cases = kit::grid(&sources, &controllers(), &BACKENDS);
    let run = kit::Options {
        jobs: Some(opts.jobs),
        progress: opts.progress,
    };
    let runs = kit::run(&cases, &run, measure)?;
    let md = render(&sources, &cases, &runs)?;
    if let Some(dir) = opts.report.parent().filter(|d| !d.as_os_str().is_empty()) {
        swarmfind::record::atomic::prepare_dir(dir)?;
    }
    swarmfind::record::atomic::write(opts.report, md.as_bytes())?;
    Ok(opts.report.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connectivity_of_small_graphs() {
        let mut c = Connectivity::default();
        // 0-1-2 a path: connected; 0-1, 2-3: two components
        assert!(c.connected(&Neighbours::from_rows(&[vec![1], vec![0, 2], vec![1]])));
        assert!(!c.connected(&Neighbours::from_rows(&[vec![1], vec![0], vec![3], vec![2]])));
        // a lone robot is connected; two without links are not
        assert!(c.connected(&Neighbours::from_rows(&[vec![]])));
        assert!(!c.connected(&Neighbours::from_rows(&[vec![], vec![]])));
        // a star through the last robot
        assert!(c.connected(&Neighbours::from_rows(&[vec![3], vec![3], vec![3], vec![0, 1, 2]])));
    }
}
