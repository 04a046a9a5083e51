//! The report's markdown, from the measured runs. Every number in it comes from the
//! runs or the scenarios, with fixed precision; nothing depends on the machine or the clock.

use std::fmt::Write;

use super::claims::{Claim, OBSTACLE_MARGIN, Row, SETTLE_TOLERANCE, Value, find};
use super::paper::PaperRun;
use super::runs::{CHOICES, Choice, PaperRuns, RunGrid};
use crate::kit::{Number, Table};
use swarmfind::backend::BackendKind::{Ideal, Rapier};
use swarmfind::model::Params;
use swarmfind::scenario::{ObstacleShape, Scenario, Target};

/// The rows of one paper scenario's table, per choice and backend.
type Tables = RunGrid<Vec<Row>>;

/// The base run on rapier: the report's main column, verdicts and summaries.
const BASE: (Choice, swarmfind::backend::BackendKind) = (Choice::Base, Rapier);

/// The rows of one paper scenario, per choice and backend.
fn tables(p: &PaperRuns) -> Tables {
    p.runs.map(|m| m.rows(p.paper))
}

/// The value of row `key`, as a cell.
fn get(rows: &[Row], key: &str) -> String {
    find(rows, key).map_or("-".into(), |r| r.value.cell())
}

/// The value of row `key`.
fn value<'a>(rows: &'a [Row], key: &str) -> Option<&'a Value> {
    find(rows, key).map(|r| &r.value)
}

fn flag(rows: &[Row], key: &str) -> bool {
    matches!(value(rows, key), Some(Value::Flag(true)))
}

fn metres(rows: &[Row], key: &str) -> Option<f64> {
    match value(rows, key) {
        Some(Value::Metres(d)) => *d,
        _ => None,
    }
}

/// The ideal and rapier cells of a row of `choice`: one value if they agree, both otherwise.
fn both(t: &Tables, choice: Choice, key: &str) -> String {
    let (i, r) = (get(&t[(choice, Ideal)], key), get(&t[(choice, Rapier)], key));
    if i == r {
        i
    } else {
        format!("{i} (ideal) / {r} (rapier)")
    }
}

fn describe_target(t: &Target) -> String {
    match t {
        Target::Linear { p0, velocity } => {
            let term = |a: f64, v: f64| {
                let sign = if v < 0.0 { '-' } else { '+' };
                format!("{a:.0} {sign} {:.2} t", v.abs())
            };
            format!("p_t = ({}, {})", term(p0.x, velocity.x), term(p0.y, velocity.y))
        }
        _ => "see the scenario file".into(),
    }
}

fn describe_obstacle(o: &ObstacleShape) -> String {
    match o {
        ObstacleShape::Circle { center, radius } => {
            format!("a circle of radius {radius:.0} m at ({:.0}, {:.0})", center.x, center.y)
        }
        ObstacleShape::Box { center, .. } => format!("a box at ({:.0}, {:.0})", center.x, center.y),
        ObstacleShape::Polygon { .. } => "a polygon".into(),
    }
}

fn setup(paper: PaperRun, s: &Scenario) -> String {
    let obstacles: Vec<String> = s.obstacles.iter().map(|o| describe_obstacle(&o.shape)).collect();
    let masses: Vec<f64> = s.robots.iter().map(|r| r.mass).collect();
    let mass = if masses.iter().all(|&m| m == masses[0]) {
        format!("{:.0} kg each", masses[0])
    } else {
        "several masses".into()
    };
    format!(
        "`scenarios/{}`: {} robots ({mass}, collision radius {:.0} m), {} obstacle{} ({}), \
         target {}, {:.0} s in steps of {} s ({} substeps), Table I parameters, VAP far field `{}`.",
        paper.scenario_file(),
        s.robots.len(),
        s.robots[0].radius,
        s.obstacles.len(),
        if s.obstacles.len() == 1 { "" } else { "s" },
        obstacles.join("; "),
        describe_target(&s.target),
        s.duration,
        s.dt,
        s.substeps,
        match s.params.vap.far_field {
            swarmfind::model::FarField::Continuous => "continuous",
            swarmfind::model::FarField::Printed => "printed",
        }
    )
}

/// Eq. 19's magnitude at surface distance `d`, N.
fn obstacle_force(p: &Params, d: f64) -> f64 {
    let o = &p.obstacle;
    if d >= o.range {
        return 0.0;
    }
    let q = (o.range + o.offset) / (d + o.offset);
    o.gain * (q - 1.0) * q * q
}

/// The range `lo-hi` of ratios, or `-`.
fn span(ratios: &[f64]) -> String {
    let lo = ratios.iter().copied().reduce(f64::min);
    let hi = ratios.iter().copied().reduce(f64::max);
    match (lo, hi) {
        (Some(lo), Some(hi)) if format!("{lo:.2}") == format!("{hi:.2}") => format!("x{lo:.2}"),
        (Some(lo), Some(hi)) => format!("x{lo:.2} to x{hi:.2}"),
        _ => "-".into(),
    }
}

/// The times of an event row, robot by robot.
fn times(v: &Value) -> Vec<Option<f64>> {
    match v {
        Value::Time(t) => vec![*t],
        Value::Times(ts) => ts.clone(),
        _ => Vec::new(),
    }
}

/// Ratios choice/base of the event times of two tables, where both happen; only the
/// events the paper gives a time for if `paper_timed`.
fn event_ratios(base: &[Row], other: &[Row], paper_timed: bool) -> Vec<f64> {
    let mut out = Vec::new();
    let timed = |r: &&Row| !paper_timed || matches!(r.paper_value, Claim::Time(_));
    for r in base.iter().filter(|r| r.event).filter(timed) {
        let Some(o) = find(other, r.key) else { continue };
        for (a, b) in times(&r.value).into_iter().zip(times(&o.value)) {
            if let (Some(a), Some(b)) = (a, b)
                && a > 0.0
            {
                out.push(b / a);
            }
        }
    }
    out
}

/// The events that happen in one table and never in the other.
fn event_nevers(figures: &str, base: &[Row], other: &[Row]) -> Vec<String> {
    let mut out = Vec::new();
    for r in base.iter().filter(|r| r.event) {
        let Some(o) = find(other, r.key) else { continue };
        let (a, b) = (times(&r.value), times(&o.value));
        if a.iter().zip(&b).any(|(x, y)| x.is_some() != y.is_some()) {
            out.push(format!(
                "{figures}: {} ({} -> {})",
                r.claim,
                r.value.cell(),
                o.value.cell()
            ));
        }
    }
    out
}

/// The report, figures linked under `figures_link` (relative to the report).
pub fn render(papers: &[PaperRuns], figures_link: &str) -> String {
    let all: Vec<Tables> = papers.iter().map(tables).collect();
    let mut out = String::new();
    let w = &mut out;
    header(w, papers, &all);
    for (p, t) in papers.iter().zip(&all) {
        paper_section(w, p, t, figures_link);
    }
    choices(w, papers, &all);
    differences(w, papers, &all);
    out
}

fn header(w: &mut String, papers: &[PaperRuns], all: &[Tables]) {
    let runs: usize = papers
        .iter()
        .map(|p| p.runs.values().map(|m| 1 + m.without.is_some() as usize).sum::<usize>())
        .sum();
    let seconds: f64 = papers
        .iter()
        .flat_map(|p| p.runs.values())
        .map(|m| m.full.end() * (1 + m.without.is_some() as usize) as f64)
        .sum();
    let identical = papers.iter().all(|p| {
        CHOICES.iter().all(|&v| {
            let (i, r) = (&p.runs[(v, Ideal)], &p.runs[(v, Rapier)]);
            i.full == r.full && i.without == r.without && i.summary.contacts == r.summary.contacts
        })
    });
    let _ = writeln!(w, "# Reproducing Dang & Horn (2014), section V\n");
    let _ = writeln!(
        w,
        "This file is written by `swarmfind reproduce` (`cargo run --release -- reproduce`), \
         which runs the paper's three simulations and writes this report and the figures in \
         `docs/reports/reproduction/`. `crates/swarmfind-studies/tests/it/reproduce.rs` runs the command again and fails if its report \
         differs from this file, so every number below is what the current code computes. \
         Do not edit it by hand; change `crates/swarmfind-studies/src/reproduce/` and rerun the command.\n"
    );
    let _ = writeln!(
        w,
        "{runs} runs, {seconds:.0} simulated seconds in all: each scenario on both backends, \
         as shipped (the *base*: Table I, continuous VAP far field, 1 kg) and in {} variants of the \
         interpretation choices, and each of these runs of Figs. 8-9 and Fig. 10 again without its free \
         robots.\n",
        CHOICES.len() - 1
    );
    let _ = writeln!(w, "## In short\n");
    // Qualitative claims with a yes/no answer in the paper, on the base runs.
    let mut flags = (0, Vec::new());
    let mut ratios = Vec::new();
    for (p, t) in papers.iter().zip(all) {
        for r in &t[BASE] {
            match (r.paper_value, &r.value) {
                (Claim::Flag(expected), Value::Flag(got)) => {
                    flags.0 += 1;
                    if expected != *got {
                        flags.1.push(format!("{}: {}", p.paper.figures(), r.claim));
                    }
                }
                (Claim::Time(paper), v) => {
                    if let Some(t) = v.latest() {
                        ratios.push(paper / t);
                    }
                }
                _ => {}
            }
        }
    }
    let agree = flags.0 - flags.1.len();
    let _ = writeln!(
        w,
        "- Yes/no claims of the paper: {agree} of {} agree on the base runs.{}",
        flags.0,
        if flags.1.is_empty() {
            String::new()
        } else {
            format!(" Not reproduced: {}.", flags.1.join("; "))
        }
    );
    let (lo, hi) = (
        ratios.iter().copied().reduce(f64::min).unwrap_or(f64::NAN),
        ratios.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
    );
    let order = all
        .iter()
        .flat_map(|t| find(&t[BASE], "order"))
        .all(|r| r.value == Value::Flag(true));
    let _ = writeln!(
        w,
        "- Time axis: the {} events the paper gives a time for happen {lo:.1} to {hi:.1} times sooner \
         in swarmfind (see [Where swarmfind differs](#where-swarmfind-differs-from-the-paper-and-why)). \
         {}",
        ratios.len(),
        if order {
            "The free robots join after the basic swarm, as in the paper."
        } else {
            "The order of the joins differs from the paper's (see the tables)."
        }
    );
    let _ = writeln!(
        w,
        "- {}",
        if identical {
            format!(
                "Backends: in all {runs} runs the ideal and rapier measurements are identical to the last bit \
                 (every step's distances, joins, centroids and obstacle distances), so the two columns agree \
                 everywhere. Both are computed; neither is copied from the other."
            )
        } else {
            "Backends: the ideal and rapier measurements differ in some runs; where a cell differs the \
             tables show both values."
                .to_string()
        }
    );
    let _ = writeln!(w);
    let base = &papers[0].runs[BASE].scenario;
    let (dt, p) = (base.dt, &base.params);
    let (r_alpha, r_beta, r0) = (p.link.range, p.obstacle.range, p.link.desired_distance);
    let _ = writeln!(w, "## How it is measured\n");
    let _ = writeln!(
        w,
        "Every quantity is measured at every step (dt = {dt} s in the base runs) from the states \
         the controller sees, by `crates/swarmfind-studies/src/reproduce/measure.rs`:\n\n\
         - a *link* is a pair of robots within r_alpha = {r_alpha:.0} m of each other (the neighbour set of eq. 2); \
         a link *breaks* when the pair drifts beyond r_alpha. *Members* are classified as the controller \
         classifies them (section IV.A; for seven robots, swarmfind's `majority` reading of the \
         illegible Fig. 4);\n\
         - *|d_ij - r0|* is taken over the neighbour pairs of the step; the formation is *settled* from \
         the first moment after which every neighbour pair stays within {SETTLE_TOLERANCE:.0} m of r0 = {r0:.0} m;\n\
         - the swarm *meets* an obstacle when a robot's centre comes within r_beta = {r_beta:.0} m of its surface \
         (the obstacle force acts from then on); the *obstacle window* reaches {OBSTACLE_MARGIN:.0} s \
         before the first and after the last such moment;\n\
         - a robot passes *between* two obstacles if its path crosses the segment joining their centres;\n\
         - the *run without the free robots* is the same scenario with the robots after the basic swarm \
         removed (Figs. 8-9: without R4; Fig. 10: without R6 and R7). The distance between the basic \
         swarm's centroids in the two runs is taken step by step. Note that the membership rule depends \
         on the number of robots N (section IV.A), so removing robots also changes when the basic \
         swarm's robots count as members;\n\
         - the *second half* of a run is the late phase in which the paper's claims of constant \
         spacing are checked; the neighbour pairs at the end give the shape of the final formation.\n"
    );
}

fn paper_section(w: &mut String, p: &PaperRuns, t: &Tables, figures_link: &str) {
    let base = &p.runs[BASE];
    let s = &base.scenario;
    let _ = writeln!(w, "## {}\n", s.name);
    let _ = writeln!(w, "{}\n", setup(p.paper, s));
    let mut table = Table::new(["claim", "paper", "ideal", "rapier", "rapier vs paper"]);
    for r in &t[BASE] {
        table.row([
            r.claim.clone(),
            r.paper.clone(),
            get(&t[(Choice::Base, Ideal)], r.key),
            r.value.cell(),
            r.verdict(),
        ]);
    }
    let _ = writeln!(w, "{table}");
    for (name, caption) in p.paper.plots() {
        let _ = writeln!(
            w,
            "![{}, {caption}]({figures_link}/{})\n",
            p.paper.figures(),
            p.paper.figure_file(name)
        );
    }
    let _ = writeln!(w, "The figures are `swarmfind plot` of the base rapier run.\n");
    let rows = &t[BASE];
    let m = &base.full;
    match p.paper {
        PaperRun::Fig6_7 => {
            let (Some(meets), Some(closest)) = (m.sensed[0].map(|x| x.0), metres(rows, "closest")) else {
                let _ = writeln!(w, "The swarm never comes within r_beta of the obstacle.\n");
                return;
            };
            let tp = s.target.state(meets).position;
            let t800 = s.target.state(800.0).position;
            let _ = writeln!(
                w,
                "The swarm meets the obstacle at {meets:.2} s, when the target is at ({:.0}, {:.0}); in the \
                 paper at 800 s, when the target is at ({:.0}, {:.0}). Its closest robot passes {closest:.2} m \
                 from the obstacle's surface, where eq. 19 pushes with at most {:.2} N, and the spacing strays \
                 at most {} from r0: {}.\n",
                tp.x,
                tp.y,
                t800.x,
                t800.y,
                obstacle_force(&s.params, closest),
                get(rows, "window_worst"),
                if flag(rows, "window_break") {
                    "a link breaks, as in the paper"
                } else {
                    "no link breaks, so the paper's broken and re-formed connection is not reproduced"
                }
            );
        }
        PaperRun::Fig8_9 | PaperRun::Fig10 => {
            let name = format!("R{}", s.robots.len());
            let _ = writeln!(
                w,
                "{name} {} between the obstacles; its closest approaches to their surfaces are {} and {}. \
                 The basic swarm's centroid lies up to {} from its path in the run without the free robots \
                 ({} until the basic swarm is complete, {} after all robots are members, {} at the end). \
                 Until a basic-swarm robot is a member it is a free robot, and the VAP (eq. 12, the centroid \
                 of all N robots, free ones included) pulls it toward the far free robots; without them the \
                 basic swarm's robots are members at {} (the rule for N = {} robots). Once every robot \
                 is a member the centroid of all robots tracks the target, so the basic swarm's centroid \
                 sits off the target by the free robots' share.\n",
                if flag(rows, "between") {
                    "passes"
                } else {
                    "does not pass"
                },
                get(rows, "closest_1"),
                get(rows, "closest_2"),
                get(rows, "gap_max"),
                get(rows, "gap_until"),
                get(rows, "gap_after"),
                get(rows, "gap_end"),
                get(rows, "without_joins"),
                p.paper.core(),
            );
        }
    }
}

fn choices(w: &mut String, papers: &[PaperRuns], all: &[Tables]) {
    let base = &papers[0].runs[BASE].scenario;
    let _ = writeln!(w, "## Interpretation choices\n");
    let _ = writeln!(
        w,
        "The same rows, with one choice changed at a time (the variants are built by editing the parsed \
         scenario; the files are not changed):\n"
    );
    for v in &CHOICES[1..] {
        let text = match v {
            Choice::Base => String::new(),
            Choice::PrintedFarField => "eq. 10's far field as printed, `-(r_delta/d)(p - p_vap)` of magnitude \
                 r_delta = 10 N outside r_delta, instead of the continuous `-2 k_vap (p - p_vap)/d` of magnitude \
                 2 k_vap = 4.8 N (docs/MODEL.md, interpretation note 1);"
                .into(),
            Choice::Heavy => format!(
                "every robot {m:.0} kg instead of {:.0} kg: the paper gives no mass (docs/MODEL.md, interpretation \
                 note 3), and {m:.0} kg is a plausible small ground robot;",
                base.robots[0].mass,
                m = Choice::HEAVY_MASS
            ),
            Choice::CoarseStep => format!(
                "a step of {dt} s with {substeps} substep{} ({}) instead of {} s with {}: the paper gives \
                 neither its integrator nor its step.",
                if Choice::COARSE_SUBSTEPS == 1 { "" } else { "s" },
                if Choice::COARSE_SUBSTEPS == 1 {
                    "the textbook symplectic Euler scheme"
                } else {
                    "substepped symplectic Euler"
                },
                base.dt,
                base.substeps,
                dt = Choice::COARSE_DT,
                substeps = Choice::COARSE_SUBSTEPS
            ),
        };
        let _ = writeln!(w, "- **{}**: {text}", v.label());
    }
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "No variant is tuned to the paper: each changes one reading and keeps Table I. A cell shows one \
         value when the two backends agree and `ideal / rapier` when they do not.\n"
    );
    for (p, t) in papers.iter().zip(all) {
        let _ = writeln!(w, "### {}\n", p.paper.figures());
        let heads = CHOICES.iter().map(|v| v.label());
        let mut table = Table::new(["claim".to_string(), "paper".to_string()].into_iter().chain(heads));
        for r in &t[BASE] {
            let cells = CHOICES.iter().map(|&v| both(t, v, r.key));
            table.row([r.claim.clone(), r.paper.clone()].into_iter().chain(cells));
        }
        let _ = writeln!(w, "{table}");
    }
    let _ = writeln!(w, "### What the choices change\n");
    for &choice in &CHOICES[1..] {
        let mut ratios = Vec::new();
        let mut nevers = Vec::new();
        let mut flips = Vec::new();
        let mut moved = Vec::new();
        let mut shapes = Vec::new();
        for (p, t) in papers.iter().zip(all) {
            let (base, other) = (&t[BASE], &t[(choice, Rapier)]);
            ratios.extend(event_ratios(base, other, false));
            nevers.extend(event_nevers(p.paper.figures(), base, other));
            let (a, b) = (get(base, "end_links"), get(other, "end_links"));
            if a != b {
                shapes.push(format!("{}: {a} -> {b}", p.paper.figures()));
            }
            for r in base {
                let Some(o) = find(other, r.key) else { continue };
                match (&r.value, &o.value) {
                    (Value::Flag(a), Value::Flag(b)) if a != b => flips.push(format!(
                        "{}: {} ({} -> {})",
                        p.paper.figures(),
                        r.claim,
                        r.value.cell(),
                        o.value.cell()
                    )),
                    (Value::Metres(Some(a)), Value::Metres(Some(b))) if (a - b).abs() >= 1.0 => moved.push(format!(
                        "{}: {} ({} -> {})",
                        p.paper.figures(),
                        r.claim,
                        r.value.cell(),
                        o.value.cell()
                    )),
                    _ => {}
                }
            }
        }
        let _ = writeln!(w, "**{}** (against the base, rapier):\n", choice.label());
        let _ = writeln!(
            w,
            "- event times (links, joins, settling, obstacle passages), where both happen: {} of the base's;",
            span(&ratios)
        );
        let list = |items: &[String]| {
            if items.is_empty() {
                "none".to_string()
            } else {
                items.join("; ")
            }
        };
        let _ = writeln!(
            w,
            "- events that happen in one and never in the other: {};",
            list(&nevers)
        );
        let _ = writeln!(w, "- neighbour pairs of the final formation: {};", list(&shapes));
        let _ = writeln!(
            w,
            "- yes/no results that change: {}",
            if flips.is_empty() {
                "none;".to_string()
            } else {
                format!("{};", flips.join("; "))
            }
        );
        let _ = writeln!(
            w,
            "- distances that change by 1 m or more: {}\n",
            if moved.is_empty() {
                "none.".to_string()
            } else {
                format!("{}.", moved.join("; "))
            }
        );
    }
}

fn differences(w: &mut String, papers: &[PaperRuns], all: &[Tables]) {
    let _ = writeln!(w, "## Where swarmfind differs from the paper, and why\n");
    let _ = writeln!(
        w,
        "**The time axis.** Every event the paper times happens sooner in swarmfind (base, rapier):\n"
    );
    let mut table = Table::new(["run", "event", "paper", "swarmfind", "paper / swarmfind"]);
    for (p, t) in papers.iter().zip(all) {
        for r in &t[BASE] {
            if let (Claim::Time(paper), Some(got)) = (r.paper_value, r.value.latest()) {
                table.row([
                    p.paper.figures().to_string(),
                    r.claim.clone(),
                    Number::new(0).unit("s").of(paper),
                    Number::new(2).unit("s").of(got),
                    Number::new(1).of(paper / got),
                ]);
            }
        }
    }
    let _ = writeln!(w, "{table}");
    let params = &papers[0].runs[BASE].scenario.params;
    let (t, vap) = (&params.target, &params.vap);
    let member = t.gain / t.damping;
    let free = |far: f64| (t.gain + far) / (t.damping + vap.damping);
    let ratio_of = |choice: Choice| {
        let mut r = Vec::new();
        for t in all {
            r.extend(event_ratios(&t[BASE], &t[(choice, Rapier)], true));
        }
        r
    };
    let printed = span(&ratio_of(Choice::PrintedFarField));
    let faster = ratio_of(Choice::PrintedFarField).iter().all(|&r| r <= 1.0);
    let mass = span(&ratio_of(Choice::Heavy));
    let step = span(&ratio_of(Choice::CoarseStep));
    let step_label = Choice::CoarseStep.label();
    let base_mass = papers[0].runs[BASE].scenario.robots[0].mass;
    let _ = writeln!(
        w,
        "Likely reasons, measured where swarmfind can measure them:\n\n\
         - **The mass** is not in the paper. With 10 kg the events the paper times move by {mass}, \
         far from the factors above. Far from their goals the target and VAP forces have constant \
         magnitudes (eqs. 10 and 21) and every force has a velocity damping, so a robot approaches at \
         a terminal speed of force over damping, which does not depend on the mass: {member:.2} m/s \
         relative to the target for a robot that only tracks it (k_t / k_tv = {} / {}), and {:.2} m/s \
         relative to the target and the swarm for a free robot whose VAP pull points the same way \
         ((k_t + 2 k_vap) / (k_tv + k_vapv)). The mass sets how fast such a speed is reached \
         (m / (k_tv + k_vapv): about {:.1} s at {base_mass:.0} kg), so it matters in the first seconds and in \
         the transients, where it can change which formation the robots settle in (see what the \
         choices change). The peak speeds in the tables are brief transients at the moments robots \
         link up (compare their times with the joins), when eq. 15 pulls with up to \
         2 k3 (r_alpha - r0) = {:.0} N.\n\
         - **The VAP far field** (eq. 10 as printed, magnitude r_delta = {} N, against 2 k_vap = {:.1} N \
         in the continuous reading) raises the free robots' terminal speed to {:.2} m/s: the events the \
         paper times move by {printed}{}.\n\
         - **The integrator and the step** are not in the paper: {step_label} instead of the base's \
         step moves the events the paper times by {step}.\n\
         - What remains is not in the text. The paper's times would need robots several times slower \
         than Table I gives (speed limits, other gains or dampings, or another time unit in the figures \
         would do it); swarmfind does not tune for it, and no row above is a tuned run.\n",
        t.gain,
        t.damping,
        free(2.0 * vap.gain),
        base_mass / (t.damping + vap.damping),
        2.0 * params.link.k3 * (params.link.range - params.link.desired_distance),
        vap.range,
        2.0 * vap.gain,
        free(vap.range),
        if faster {
            ", sooner still, the wrong way to explain the paper's slower time axis"
        } else {
            ""
        },
    );
    let fig = |paper: PaperRun| papers.iter().position(|p| p.paper == paper);
    if let Some(k) = fig(PaperRun::Fig6_7) {
        let rows = &all[k][BASE];
        let _ = writeln!(
            w,
            "**The obstacle in Figs. 6-7.** The paper's swarm meets its obstacle at t = 800 s and its \
             connection breaks. swarmfind's swarm meets it at {}, and its closest robot passes {} from the surface (r_beta = {:.0} m), so the spacing strays by at \
             most {} and {}. The geometry of the passage depends on where the target is when the swarm \
             gets there, so this difference likely follows from the time axis.\n",
            get(rows, "meets"),
            get(rows, "closest"),
            params.obstacle.range,
            get(rows, "window_worst"),
            if flag(rows, "window_break") {
                "a link breaks"
            } else {
                "no link breaks"
            }
        );
    }
    if let Some(k) = fig(PaperRun::Fig8_9) {
        let between = CHOICES
            .iter()
            .filter(|&&v| flag(&all[k][(v, Rapier)], "between"))
            .count();
        let rows = &all[k][BASE];
        let _ = writeln!(
            w,
            "**R4 between the obstacles (Figs. 8-9).** The paper says R4 \"passes through obstacles\" \
             (Fig. 9). swarmfind's R4 passes {} and {} from the obstacles' surfaces and crosses the gap \
             between them in {between} of the {} readings (the base and the variants). Its path bends toward the VAP, which moves as \
             the basic swarm moves toward the target, so this too likely depends on the time axis.\n",
            get(rows, "closest_1"),
            get(rows, "closest_2"),
            CHOICES.len()
        );
    }
    let _ = writeln!(
        w,
        "**The swarm's path (Figs. 9 and 10).** \"Swarm-finding does not change the swarm's path\": the VAP \
         acts on free robots only (eq. 9), so it never pulls a member, but the basic swarm's \
         robots are free robots too until they join, and the VAP they follow is the centroid of all N \
         robots, free ones included; so the free robots do bend the basic swarm's early path, by the \
         distances in the tables. The paper does not say what its figures would show without the free \
         robots.\n"
    );
    let _ = writeln!(
        w,
        "**Fig. 4 is illegible**, so membership in the seven-robot run (Fig. 10) follows swarmfind's \
         `majority` reconstruction (docs/MODEL.md). The runs without the free robots have N = 3 and N = 5 and \
         use the printed rules.\n"
    );
}
