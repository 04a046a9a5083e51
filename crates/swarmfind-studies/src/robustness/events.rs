//! The report's rows of robots that join or fail in the swarm's way
//! (`remove`/`add`/`fail` events, DESIGN.md section 8), on both backends:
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

use std::fmt::Write as _;

use nalgebra::Vector2;
use rayon::prelude::*;

use swarmfind::Result;
use swarmfind::backend::BackendKind;
use swarmfind::record::{Observer, View};
use swarmfind::scenario::Scenario;
use swarmfind::sim::Run;

/// When the late robot is added, as a fraction of the run.
const LATE: f64 = 0.5;
/// How far from the target the late robot appears, m (to the target's -x side).
const LATE_OFFSET: f64 = 150.0;
/// The path scenario's duration, s.
const PATH_DURATION: f64 = 300.0;

/// One row's run: its label, its scenario text, and the robot the row is about.
struct Job {
    label: String,
    text: String,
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

fn run_job(job: &Job, kind: BackendKind) -> Result<Seen> {
    let s = Scenario::from_toml(&job.text, &job.label)?;
    let mut closest = Closest {
        robot: job.robot,
        d: f64::INFINITY,
        end: (f64::NAN, f64::NAN),
    };
    let mut run = Run::builder(&s)
        .backend_kind(kind)
        .observer(Box::new(&mut closest))
        .start()?;
    while run.tick()? {}
    let last = run.metrics().last;
    let out = run.finish()?;
    Ok(Seen {
        closest_to: closest.d,
        end: closest.end,
        closest: out.summary.min_robot_distance.unwrap_or(f64::INFINITY),
        contacts: out.summary.contacts,
        joined: out.summary.first_member_time.get(job.robot).copied().flatten(),
        members_at_end: last.map_or(0, |l| l.members),
        robots: out.summary.robots,
        spacing: last.and_then(|l| l.spacing_error),
        tracking: last.map_or(f64::INFINITY, |l| l.tracking_error),
        ok: out.failure.is_none(),
    })
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2}")
    } else {
        "-".to_string()
    }
}

/// A table row; `joined` adds the column of the time to join, else the two
/// columns of where the others end up.
fn row(job: &Job, kind: BackendKind, s: &Seen, joined: bool) -> String {
    let mut cells = vec![job.label.clone(), kind.to_string()];
    if joined {
        cells.push(match (s.joined, job.added_at) {
            (Some(j), Some(t)) => num(j - t),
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
        num(s.closest_to),
        num(s.closest),
        s.spacing.map_or("-".to_string(), num),
        num(s.tracking),
    ]);
    if !joined {
        cells.extend([num(s.end.0), num(s.end.1)]);
    }
    format!("| {} |\n", cells.join(" | "))
}

/// A paper scenario with one robot added, at rest, `LATE_OFFSET` m to the -x
/// side of the target, at `LATE` of the run.
fn late_job(stem: &str, text: &str, base: &Scenario) -> Job {
    let t = (base.duration * LATE / base.dt).round() * base.dt;
    let p = base.target.state(t).position - Vector2::new(LATE_OFFSET, 0.0);
    Job {
        label: format!("{stem}.toml + a robot added at t = {t} s"),
        text: format!(
            "{text}\n[[events]]\nt = {t:?}\nkind = \"add\"\nposition = [{:?}, {:?}]\n",
            p.x, p.y
        ),
        robot: base.robots.len(),
        added_at: Some(t),
    }
}

/// Four robots at rest, a rhombus of side r0 = 20 m (every robot a member at
/// t = 0) whose long diagonal lies along the target's velocity, the paper's
/// (0.3, -0.2) m/s; the target starts at the centre; the front robot, R1,
/// fails at t = 0.
fn path_job() -> Job {
    let c = Vector2::new(100.0, 100.0);
    let v = Vector2::new(0.3, -0.2);
    let d = v.normalize();
    let n = Vector2::new(-d.y, d.x);
    let half = 20.0 * 3f64.sqrt() / 2.0;
    let robots = [c + d * half, c + n * 10.0, c - n * 10.0, c - d * half];
    let mut text = format!(
        "name = \"A failed robot left in the swarm's path\"\nduration = {PATH_DURATION:?}\ndt = 0.01\nsubsteps = 4\n"
    );
    for p in robots {
        let _ = write!(text, "[[robots]]\nposition = [{:?}, {:?}]\n", p.x, p.y);
    }
    let _ = write!(
        text,
        "[target]\nkind = \"linear\"\np0 = [{:?}, {:?}]\nvelocity = [{:?}, {:?}]\n\
         [[events]]\nt = 0.0\nkind = \"fail\"\nrobot = 0\n",
        c.x, c.y, v.x, v.y
    );
    Job {
        label: "a failed robot left in the swarm's path".into(),
        text,
        robot: 0,
        added_at: None,
    }
}

/// Runs the rows on both backends and writes their section of the report.
/// `papers` are the paper's runs: (file stem, text, scenario).
pub(super) fn section(papers: &[(&str, String, Scenario)]) -> Result<String> {
    let mut jobs: Vec<Job> = papers
        .iter()
        .filter(|(stem, _, _)| *stem != "paper_fig6_7")
        .map(|(stem, text, base)| late_job(stem, text, base))
        .collect();
    jobs.push(path_job());
    let kinds = [BackendKind::Ideal, BackendKind::Rapier];
    let work: Vec<(usize, BackendKind)> = (0..jobs.len()).flat_map(|j| kinds.map(|k| (j, k))).collect();
    let seen: Vec<Result<Seen>> = work.par_iter().map(|&(j, k)| run_job(&jobs[j], k)).collect();
    let mut md = String::new();
    md.push_str(
        "\n## A free robot added late: swarm-finding on demand\n\n\
         `[[events]] kind = \"add\"`: a new robot appears at rest, 150 m to the -x side of the target, \
         half-way through the paper's run (the swarm tracks the target by then; README, \"Imperfect \
         robots\"). The membership rule sees the robots present (N grows by one); the VAP, the centroid \
         of the robots present, pulls the newcomer in. On both backends (contacts on rapier are real \
         collisions). `joins after` is the time from its appearance to its first instant as a member; \
         `closest to it` the smallest distance between it and any other robot.\n\n\
         | run | backend | joins after (s) | members at end | no contact | closest to it (m) | closest (m) | spacing (m) | tracking (m) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let mut results = work.iter().zip(seen);
    for ((j, k), s) in results.by_ref().take(2 * (jobs.len() - 1)) {
        md.push_str(&row(&jobs[*j], *k, &s?, true));
    }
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
         end, from the failed robot and from the target.\n\n\
         | run | backend | members at end | no contact | closest to it (m) | closest (m) | spacing (m) | tracking (m) | others from it (m) | others from target (m) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for ((j, k), s) in results {
        md.push_str(&row(&jobs[*j], *k, &s?, false));
    }
    Ok(md)
}
