//! The report's rows of robots that join or fail in the swarm's way
//! (`remove`/`add`/`fail` events, docs/MODEL.md, "Events"), on both backends:
//!
//! - **a free robot added late**, the paper's swarm-finding on demand: a robot
//!   appears at rest mid-run, 150 m from the target (and the swarm tracking it),
//!   in `paper_fig8_9.toml` and `paper_fig10.toml`: does the VAP pull it in,
//!   when, and does anything touch;
//! - **a failed robot left in the swarm's path**: a swarm of four members at
//!   rest in formation, the front one failing at t = 0 (so it stays where it
//!   is), the target starting at the swarm's centre and moving through the
//!   failed robot's place at the speed of the paper's Figs. 6-7: how close do
//!   the others come to it, and does anything touch.

use nalgebra::Vector2;

use crate::kit::edit::{event, table};
use crate::kit::{self, Case, Edit, Number, Source, Table};
use swarmfind::Result;
use swarmfind::backend::BackendKind;
use swarmfind::record::{Observer, View};
use swarmfind::scenario::Scenario;

/// When the late robot is added, as a fraction of the run.
const LATE: f64 = 0.5;
/// How far from the target the late robot appears, m (to the target's -x side).
const LATE_OFFSET: f64 = 150.0;
/// The path scenario's duration, s.
const PATH_DURATION: f64 = 300.0;

/// One row's run: its label, its scenario and edit, and the robot the row is about.
struct Row<'a> {
    label: String,
    source: &'a Source,
    edit: Edit,
    robot: usize,
    /// For an added robot, when it appears, s.
    added_at: Option<f64>,
}

/// What a run showed of the robot the row is about.
#[derive(Debug, Clone, Copy)]
struct Seen {
    /// Closest centre-to-centre distance between that robot and any other, m.
    closest_to: f64,
    /// At the end, the other robots' centroid's distance to that robot and to the target, m.
    end: (f64, f64),
    /// Closest between any two robots, m.
    closest: f64,
    contacts: usize,
    joined: Option<f64>,
    members_at_end: usize,
    robots: usize,
    spacing: Option<f64>,
    tracking: f64,
    ok: bool,
}

/// The closest approach of any robot to robot `robot` while it is in the world,
/// and at the last state, how far the others' centroid is from it and from the target.
struct Closest {
    robot: usize,
    d: f64,
    end: (f64, f64),
}

impl Observer for Closest {
    fn step(&mut self, v: &View) -> Result<()> {
        let here = |i: usize| v.present.is_none_or(|p| p[i]);
        if !here(self.robot) {
            return Ok(());
        }
        let p = v.positions[self.robot];
        let (mut sum, mut n) = (Vector2::zeros(), 0.0);
        for (j, q) in v.positions.iter().enumerate() {
            if j != self.robot && here(j) {
                self.d = self.d.min((p - q).norm());
                sum += q;
                n += 1.0;
            }
        }
        let others = sum / f64::max(n, 1.0);
        self.end = ((others - p).norm(), (others - v.target.position).norm());
        Ok(())
    }
}

/// Runs one case: what it showed of robot `robot`.
fn measure(case: &Case<usize>, s: &Scenario, robot: usize) -> Result<Seen> {
    let mut closest = Closest {
        robot,
        d: f64::INFINITY,
        end: (f64::NAN, f64::NAN),
    };
    let mut run = case.builder(s).observer(Box::new(&mut closest)).start()?;
    while run.tick()? {}
    let last = run.metrics().last;
    let out = run.finish()?;
    Ok(Seen {
        closest_to: closest.d,
        end: closest.end,
        closest: out.summary.min_robot_distance.unwrap_or(f64::INFINITY),
        contacts: out.summary.contacts,
        joined: out.summary.first_member_time.get(robot).copied().flatten(),
        members_at_end: last.map_or(0, |l| l.members),
        robots: out.summary.robots,
        spacing: last.and_then(|l| l.spacing_error),
        tracking: last.map_or(f64::INFINITY, |l| l.tracking_error),
        ok: out.failure.is_none(),
    })
}

const METRES: Number = Number::new(2);

/// The headings of [`cells`].
fn headings(joined: bool) -> Vec<&'static str> {
    let mut headings = vec!["run", "backend"];
    if joined {
        headings.push("joins after (s)");
    }
    headings.extend([
        "members at end",
        "no contact",
        "closest to it (m)",
        "closest (m)",
        "spacing (m)",
        "tracking (m)",
    ]);
    if !joined {
        headings.extend(["others from it (m)", "others from target (m)"]);
    }
    headings
}

/// A table row; `joined` adds the column of the time to join, else the two
/// columns of where the others end up.
fn cells(row: &Row, kind: BackendKind, s: &Seen, joined: bool) -> Vec<String> {
    let mut cells = vec![row.label.clone(), kind.to_string()];
    if joined {
        cells.push(match (s.joined, row.added_at) {
            (Some(j), Some(t)) => METRES.of(j - t),
            _ => "never".to_string(),
        });
    }
    cells.extend([
        format!("{}/{}", s.members_at_end, s.robots),
        if s.ok && s.contacts == 0 {
            "yes".to_string()
        } else {
            format!("no ({} contacts)", s.contacts)
        },
        METRES.of(s.closest_to),
        METRES.of(s.closest),
        METRES.of(s.spacing),
        METRES.of(s.tracking),
    ]);
    if !joined {
        cells.extend([METRES.of(s.end.0), METRES.of(s.end.1)]);
    }
    cells
}

/// A paper scenario with one robot added, at rest, `LATE_OFFSET` m to the -x
/// side of the target, at `LATE` of the run.
fn late_row(source: &Source) -> Result<Row<'_>> {
    let base = source.scenario()?;
    let t = (base.duration * LATE / base.dt).round() * base.dt;
    let p = base.target.state(t).position - Vector2::new(LATE_OFFSET, 0.0);
    let added = table([
        ("t", t.into()),
        ("kind", "add".into()),
        ("position", vec![p.x, p.y].into()),
    ]);
    Ok(Row {
        label: format!("{}.toml + a robot added at t = {t} s", source.name),
        source,
        edit: Edit::new(format!("add a robot at t = {t} s"), "a robot added late").push("events", added),
        robot: base.robots.len(),
        added_at: Some(t),
    })
}

/// Four robots at rest, a rhombus of side r0 = 20 m (every robot a member at
/// t = 0) whose long diagonal lies along the target's velocity, the paper's
/// (0.3, -0.2) m/s; the target starts at the centre.
fn path_scenario() -> Source {
    let c = Vector2::new(100.0, 100.0);
    let v = Vector2::new(0.3, -0.2);
    let d = v.normalize();
    let n = Vector2::new(-d.y, d.x);
    let half = 20.0 * 3f64.sqrt() / 2.0;
    let robots: Vec<toml::Value> = [c + d * half, c + n * 10.0, c - n * 10.0, c - d * half]
        .into_iter()
        .map(|p| table([("position", vec![p.x, p.y].into())]).into())
        .collect();
    let target = table([
        ("kind", "linear".into()),
        ("p0", vec![c.x, c.y].into()),
        ("velocity", vec![v.x, v.y].into()),
    ]);
    let scenario = table([
        ("name", "A failed robot left in the swarm's path".into()),
        ("duration", PATH_DURATION.into()),
        ("dt", 0.01.into()),
        ("substeps", 4.into()),
        ("robots", robots.into()),
        ("target", target.into()),
    ]);
    Source::text(
        "the swarm's path",
        toml::to_string(&scenario).expect("a TOML table always serializes"),
    )
}

/// Runs the rows on both backends and writes their section of the report.
/// `papers` are the paper's runs.
pub(super) fn section(papers: &[Source]) -> Result<String> {
    let mut rows: Vec<Row> = papers
        .iter()
        .filter(|p| p.name != "paper_fig6_7")
        .map(late_row)
        .collect::<Result<_>>()?;
    let path = path_scenario();
    rows.push(Row {
        label: "a failed robot left in the swarm's path".into(),
        source: &path,
        // R1, the front robot, fails at t = 0.
        edit: Edit::new("fail R1 at 0 s", "R1 failing at once").push("events", event(0.0, "fail", 0)),
        robot: 0,
        added_at: None,
    });
    let mut cases = Vec::new();
    for (at, row) in rows.iter().enumerate() {
        for backend in [BackendKind::Ideal, BackendKind::Rapier] {
            cases.push(Case {
                at,
                source: row.source,
                edit: row.edit.clone(),
                backend,
                seed: None,
            });
        }
    }
    let seen = kit::run(&cases, &kit::Options::default(), |case, s| {
        measure(case, s, rows[case.at].robot)
    })?;
    let mut results = cases.iter().zip(&seen).map(|(case, s)| (&rows[case.at], (case, s)));
    let mut md = String::new();
    md.push_str(
        "\n## A free robot added late: swarm-finding on demand\n\n\
         `[[events]] kind = \"add\"`: a new robot appears at rest, 150 m to the -x side of the target, \
         half-way through the paper's run (the swarm tracks the target by then; docs/MODEL.md, \"Imperfect \
         robots\"). The membership rule sees the robots present (N grows by one); the VAP, the centroid \
         of the robots present, pulls the newcomer in. On both backends (contacts on rapier are real \
         collisions). `joins after` is the time from its appearance to its first instant as a member; \
         `closest to it` the smallest distance between it and any other robot.\n\n",
    );
    let mut table = Table::new(headings(true));
    for (row, (case, s)) in results.by_ref().take(2 * (rows.len() - 1)) {
        table.row(cells(row, case.backend, s, true));
    }
    md.push_str(&table.to_string());
    md.push_str(
        "\n## A failed robot left in the swarm's path\n\n\
         Not one of the paper's runs: four robots at rest in formation, a rhombus of side r0 = 20 m (every \
         robot a member at t = 0), its long diagonal along the target's velocity, (0.3, -0.2) m/s as in \
         Figs. 6-7; the target starts at the rhombus's centre. The front robot, R1, fails at t = 0, so it \
         stays where it is, 17.3 m ahead, and the target passes over its place at t = 48 s; the three others, \
         tracking the target, must get past it: it is still a neighbour they sense and keep r0 from, and a \
         body they can hit. Run for 300 s, in which the target moves 108 m. `members at end` counts the \
         failed robot too; `tracking` is the centroid of all four, the failed one included; `closest to it` \
         is the smallest distance between the failed robot and any other (the bodies touch at 2 m); \
         `others from it` and `others from target` are the distances of the other three's centroid, at the \
         end, from the failed robot and from the target.\n\n",
    );
    let mut table = Table::new(headings(false));
    for (row, (case, s)) in results {
        table.row(cells(row, case.backend, s, false));
    }
    md.push_str(&table.to_string());
    Ok(md)
}
