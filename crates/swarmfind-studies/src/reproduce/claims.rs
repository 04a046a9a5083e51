//! The claims of the paper's section V, one row each, measured on one run.

use super::measure::{Measures, path_gap, path_gap_after};
use super::paper::PaperRun;
use crate::kit::Number;
use crate::kit::table::yes_no;
use swarmfind::record::Summary;
use swarmfind::scenario::Scenario;

/// Tolerance on `|d_ij - r0|` for a formation to count as settled, m (5 % of r0 = 20 m).
pub const SETTLE_TOLERANCE: f64 = 1.0;
/// The obstacle window reaches this far before the first and after the last moment a
/// robot has the obstacle within `r_beta`, s.
pub const OBSTACLE_MARGIN: f64 = 50.0;

/// A measured value, formatted with fixed precision.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A time, s (`None`: never).
    Time(Option<f64>),
    /// One time per robot, s.
    Times(Vec<Option<f64>>),
    /// A distance, m (`None`: not defined).
    Metres(Option<f64>),
    /// A speed, m/s.
    Speed(f64),
    /// A count.
    Count(usize),
    /// Yes or no.
    Flag(bool),
    /// Anything else.
    Text(String),
}

/// Times: 2 decimals (the step is 0.01 s).
const SECONDS: Number = Number::new(2).unit("s").none("never");
/// Distances: 2 decimals.
const METRES: Number = Number::new(2).unit("m");
/// Speeds: 2 decimals.
const SPEED: Number = Number::new(2).unit("m/s");

impl Value {
    /// The cell text: times and distances with 2 decimals.
    pub fn cell(&self) -> String {
        match self {
            Value::Time(t) => SECONDS.of(*t),
            Value::Times(ts) => {
                let times: Vec<String> = ts.iter().map(|t| Number::new(2).none("never").of(*t)).collect();
                format!("{} s", times.join(", "))
            }
            Value::Metres(d) => METRES.of(*d),
            Value::Speed(v) => SPEED.of(*v),
            Value::Count(n) => n.to_string(),
            Value::Flag(b) => yes_no(*b).into(),
            Value::Text(s) => s.clone(),
        }
    }

    /// The latest of the times (the moment all of them have happened), if any never did: `None`.
    pub fn latest(&self) -> Option<f64> {
        match self {
            Value::Time(t) => *t,
            Value::Times(ts) => ts
                .iter()
                .copied()
                .collect::<Option<Vec<f64>>>()?
                .into_iter()
                .reduce(f64::max),
            _ => None,
        }
    }
}

/// What the paper says, where it says something checkable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Claim {
    /// A time, s.
    Time(f64),
    /// Yes or no.
    Flag(bool),
    /// A description only.
    Said,
}

/// One row: a claim of the paper and swarmfind's measured value.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// A stable identifier of the row within its table.
    pub key: &'static str,
    /// What is measured.
    pub claim: String,
    /// The paper's figure or value, as text.
    pub paper: String,
    /// The paper's value, where checkable.
    pub paper_value: Claim,
    /// swarmfind's value.
    pub value: Value,
    /// The time of an event of the run (a link, a join, settling, meeting an obstacle),
    /// compared across the interpretation choices.
    pub event: bool,
}

impl Row {
    fn new(
        key: &'static str,
        claim: impl Into<String>,
        paper: impl Into<String>,
        paper_value: Claim,
        value: Value,
    ) -> Self {
        Row {
            key,
            claim: claim.into(),
            paper: paper.into(),
            paper_value,
            value,
            event: false,
        }
    }

    fn event(mut self) -> Self {
        self.event = true;
        self
    }

    /// How swarmfind's value compares with the paper's: a time ratio, agrees/differs, or `-`.
    pub fn verdict(&self) -> String {
        match (self.paper_value, &self.value) {
            (Claim::Time(p), v) => match v.latest() {
                Some(t) if t > 0.0 && t < p => format!("{:.1}x sooner", p / t),
                Some(t) if t > p => format!("{:.1}x later", t / p),
                Some(_) => "same".into(),
                None => "differs (never)".into(),
            },
            (Claim::Flag(p), Value::Flag(b)) => if p == *b { "agrees" } else { "differs" }.into(),
            _ => "-".into(),
        }
    }
}

/// The runs one table is measured on: the scenario, and its run without the free robots.
pub struct Runs<'a> {
    /// The scenario as run.
    pub scenario: &'a Scenario,
    /// Every step of the run.
    pub full: &'a Measures,
    /// Its summary.
    pub summary: &'a Summary,
    /// Every step of the run without the free robots (robots after the basic swarm).
    pub without: Option<&'a Measures>,
}

fn robots(range: std::ops::Range<usize>) -> String {
    let (a, b) = (range.start + 1, range.end);
    match b - a {
        0 => format!("R{a}"),
        1 => format!("R{a} and R{b}"),
        _ => format!("R{a}-R{b}"),
    }
}

/// r_alpha, r_beta and r0 of a scenario, as text.
fn ranges(s: &Scenario) -> (String, String, String) {
    let p = &s.params;
    let m = |x: f64| format!("{x:.0} m");
    (m(p.link.range), m(p.obstacle.range), m(p.link.desired_distance))
}

fn obstacle_name(s: &Scenario, o: usize) -> String {
    let c = s.obstacles[o].center();
    format!("O{} ({:.0}, {:.0})", o + 1, c.x, c.y)
}

/// The rows of `paper`'s table, measured on `runs`. The rows (their keys and order)
/// depend on the paper scenario only, not on what the run did.
pub fn rows(paper: PaperRun, runs: &Runs) -> Vec<Row> {
    let mut rows = match paper {
        PaperRun::Fig6_7 => connection(runs),
        PaperRun::Fig8_9 | PaperRun::Fig10 => swarm_finding(paper, runs),
    };
    rows.extend(common(runs));
    rows
}

/// Figs. 6-7: linking up, spacing while tracking, the obstacle passage.
fn connection(r: &Runs) -> Vec<Row> {
    let (m, s) = (r.full, r.scenario);
    let tol = SETTLE_TOLERANCE;
    let passage = m.sensed.first().copied().flatten();
    let meets = passage.map(|p| p.0);
    let settled = m
        .all_members
        .and_then(|t| m.settled(t, meets.unwrap_or(m.end()).max(t), tol));
    let kept = match (m.all_members, meets) {
        (Some(t), Some(t_in)) => m.breaks_in(t, t_in).count() == 0 && m.losses_in(t, t_in).count() == 0,
        (Some(t), None) => m.breaks_in(t, m.end()).count() == 0 && m.losses_in(t, m.end()).count() == 0,
        (None, _) => false,
    };
    let window = passage.map(|(t_in, t_out)| {
        (
            (t_in - OBSTACLE_MARGIN).max(0.0),
            (t_out + OBSTACLE_MARGIN).min(m.end()),
        )
    });
    let closest = m
        .closest
        .iter()
        .filter_map(|c| c.first().map(|c| c.distance))
        .reduce(f64::min);
    let window_worst = window.and_then(|(w0, w1)| m.max_deviation(w0, w1));
    let (breaks, losses) = window.map_or((0, 0), |(w0, w1)| {
        (m.breaks_in(w0, w1).count(), m.losses_in(w0, w1).count())
    });
    let (r_alpha, r_beta, r0) = ranges(s);
    let reformed = match (meets, window_worst) {
        (Some(t_in), Some(d)) if d > tol => Value::Time(m.settled(t_in, m.end(), tol)),
        (Some(_), Some(_)) => Value::Text(format!("never left {tol:.0} m")),
        _ => Value::Text("-".into()),
    };
    vec![
        Row::new(
            "first_link",
            format!("First two robots link (a pair within r_alpha = {r_alpha})"),
            "about 200 s (Fig. 6)",
            Claim::Time(200.0),
            Value::Time(m.first_link),
        )
        .event(),
        Row::new(
            "all_members",
            "All four robots are members",
            "about 200 s (Fig. 6)",
            Claim::Time(200.0),
            Value::Time(m.all_members),
        )
        .event(),
        Row::new(
            "settled",
            format!(
                "Formation settled: every neighbour pair within {tol:.0} m of r0 = {r0} from then until the obstacle"
            ),
            "about 200 s, \"stable positions\" (Fig. 6)",
            Claim::Time(200.0),
            Value::Time(settled),
        )
        .event(),
        Row::new(
            "kept",
            "No link breaks and no robot turns free from all-members until the swarm meets the obstacle",
            "yes, \"always kept until the swarm meets the obstacle\"",
            Claim::Flag(true),
            Value::Flag(kept),
        ),
        Row::new(
            "meets",
            format!("The swarm meets the obstacle (a robot within r_beta = {r_beta} of its surface)"),
            "at t = 800 s",
            Claim::Time(800.0),
            Value::Time(meets),
        )
        .event(),
        Row::new(
            "leaves",
            "... and leaves it (no robot within r_beta from then on)",
            "-",
            Claim::Said,
            Value::Time(passage.map(|p| p.1)),
        )
        .event(),
        Row::new(
            "closest",
            format!(
                "Closest approach of a robot to {} (centre to surface)",
                obstacle_name(s, 0)
            ),
            "-",
            Claim::Said,
            Value::Metres(closest),
        ),
        Row::new(
            "window_worst",
            format!(
                "Worst |d_ij - r0| over neighbour pairs in the obstacle window ({OBSTACLE_MARGIN:.0} s either side)"
            ),
            "connection broken (Fig. 6)",
            Claim::Said,
            Value::Metres(window_worst),
        ),
        Row::new(
            "window_break",
            "A link breaks in the obstacle window (a neighbour pair drifts beyond r_alpha)",
            "yes, \"the connection of the swarm is broken\"",
            Claim::Flag(true),
            Value::Flag(breaks > 0),
        ),
        Row::new(
            "window_counts",
            "Links broken / memberships lost in the obstacle window",
            "-",
            Claim::Said,
            Value::Text(format!("{breaks} / {losses}")),
        ),
        Row::new(
            "reformed",
            format!("Re-formed after the obstacle: every neighbour pair within {tol:.0} m of r0 from then to the end"),
            "\"quickly redesigned\"",
            Claim::Said,
            reformed,
        ),
    ]
}

/// Figs. 8-9 and Fig. 10: the basic swarm forms, the free robots find it past the obstacles,
/// and the basic swarm's path is (or is not) changed by them.
fn swarm_finding(paper: PaperRun, r: &Runs) -> Vec<Row> {
    let (m, s) = (r.full, r.scenario);
    let n = s.robots.len();
    let core = paper.core().min(n);
    let tol = SETTLE_TOLERANCE;
    let fig10 = paper == PaperRun::Fig10;
    let figs = paper.figures();
    let (basic, free) = (robots(0..core), robots(core..n));
    let core_joins = m.first_member[..core].to_vec();
    let basic_done = Value::Times(core_joins.clone()).latest();
    let mut rows = vec![
        if fig10 {
            Row::new(
                "basic_joins",
                format!("{basic} become members (the basic swarm)"),
                "\"quickly\", no time given (Fig. 10)",
                Claim::Said,
                Value::Times(core_joins),
            )
        } else {
            Row::new(
                "basic_joins",
                format!("{basic} become members"),
                "about 200 s (Fig. 8)",
                Claim::Time(200.0),
                Value::Times(core_joins),
            )
        }
        .event(),
    ];
    const FREE_KEYS: [&str; 2] = ["free_join_1", "free_join_2"];
    for (i, key) in (core..n).zip(FREE_KEYS) {
        let (paper_text, claim) = match (fig10, i - core) {
            (false, _) => ("about 650 s (Fig. 8)", Claim::Time(650.0)),
            (true, 0) => ("no time given, \"not difficult\"", Claim::Said),
            (true, _) => ("no time given, \"hindered by some obstacles\"", Claim::Said),
        };
        rows.push(
            Row::new(
                key,
                format!("R{} becomes a member", i + 1),
                paper_text,
                claim,
                Value::Time(m.first_member[i]),
            )
            .event(),
        );
    }
    let free_joins: Option<Vec<f64>> = m.first_member[core..].iter().copied().collect();
    rows.push(Row::new(
        "order",
        format!("{free} {} after {basic}", if n - core > 1 { "join" } else { "joins" }),
        format!("yes ({})", if fig10 { "Fig. 10" } else { "Fig. 8" }),
        Claim::Flag(true),
        Value::Flag(match (basic_done, &free_joins) {
            (Some(b), Some(f)) => f.iter().all(|&t| t > b),
            _ => false,
        }),
    ));
    // The free robot the paper says passes (Figs. 8-9) or is hindered by (Fig. 10) the obstacles.
    let hindered = n - 1;
    let name = format!("R{}", hindered + 1);
    let said = if fig10 {
        "\"hindered by some obstacles\" (Fig. 10)"
    } else {
        "\"passes through obstacles\" (Fig. 9)"
    };
    const CLOSEST_KEYS: [&str; 2] = ["closest_1", "closest_2"];
    for (o, key) in (0..s.obstacles.len()).zip(CLOSEST_KEYS) {
        rows.push(Row::new(
            key,
            format!(
                "{name}'s closest approach to {} (centre to surface)",
                obstacle_name(s, o)
            ),
            if o == 0 { said } else { "-" },
            Claim::Said,
            Value::Metres(Some(m.closest[hindered][o].distance)),
        ));
    }
    let (_, r_beta, r0) = ranges(s);
    let near = m.closest[hindered]
        .iter()
        .any(|c| c.distance <= s.params.obstacle.range);
    rows.push(Row::new(
        "near",
        format!("{name} comes within r_beta = {r_beta} of an obstacle (its repulsion acts)"),
        format!("yes, {said}"),
        Claim::Flag(true),
        Value::Flag(near),
    ));
    let first = m.crossings.iter().find(|c| c.robot == hindered && c.a == 0 && c.b == 1);
    rows.push(Row::new(
        "between",
        format!("{name} passes between O1 and O2 (its path crosses the segment joining their centres)"),
        if fig10 {
            "-"
        } else {
            "yes, \"passes through obstacles\" (Fig. 9)"
        },
        if fig10 { Claim::Said } else { Claim::Flag(true) },
        Value::Flag(first.is_some()),
    ));
    rows.push(Row::new(
        "where",
        "... where it first crosses: time, and fraction of the way from O1 to O2",
        "-",
        Claim::Said,
        Value::Text(first.map_or("-".into(), |c| format!("{:.2} s, {:.2}", c.t, c.fraction))),
    ));
    let all = m.all_members;
    if let Some(w) = r.without {
        rows.push(Row::new(
            "without_joins",
            format!("{basic} become members in the run without {free}"),
            "-",
            Claim::Said,
            Value::Times(w.first_member[..core.min(w.first_member.len())].to_vec()),
        ));
        let g = path_gap(m, w, basic_done.unwrap_or(m.end()));
        let after = all.map(|t| path_gap_after(m, w, t));
        let claim = if fig10 {
            "\"does not change the general trajectory of swarm\" (Fig. 10)"
        } else {
            "\"not affected by the attractive force of the VAP\" (Figs. 8-9)"
        };
        let what = format!("{basic} centroid, with vs without {free}");
        rows.extend([
            Row::new(
                "gap_max",
                format!("{what}: largest distance"),
                claim,
                Claim::Said,
                Value::Metres(Some(g.max)),
            ),
            Row::new(
                "gap_max_t",
                format!("{what}: ... at"),
                "-",
                Claim::Said,
                Value::Time(Some(g.max_t)),
            ),
            Row::new(
                "gap_rms",
                format!("{what}: RMS over the run"),
                "-",
                Claim::Said,
                Value::Metres(Some(g.rms)),
            ),
            Row::new(
                "gap_until",
                format!("{what}: largest until {basic} are all members"),
                "-",
                Claim::Said,
                Value::Metres(Some(g.max_until)),
            ),
            Row::new(
                "gap_after",
                format!("{what}: largest after all robots are members"),
                "-",
                Claim::Said,
                Value::Metres(after),
            ),
            Row::new(
                "gap_end",
                format!("{what}: at the end"),
                "-",
                Claim::Said,
                Value::Metres(Some(g.end)),
            ),
        ]);
    }
    rows.push(
        Row::new(
            "settled",
            format!(
                "Formation of all {n} settled: every neighbour pair within {tol:.0} m of r0 = {r0} from then to the end"
            ),
            format!("\"linked with other members in the stability of swarm\" ({figs})"),
            Claim::Said,
            Value::Time(all.and_then(|t| m.settled(t, m.end(), tol))),
        )
        .event(),
    );
    let (breaks, losses) = all.map_or((0, 0), |t| {
        (
            m.breaks_in(t, m.end()).filter(|b| b.members).count(),
            m.losses_in(t, m.end()).count(),
        )
    });
    rows.push(Row::new(
        "after_counts",
        "Member links broken / memberships lost after all robots are members",
        "none implied",
        Claim::Said,
        Value::Text(format!("{breaks} / {losses}")),
    ));
    rows
}

/// Rows every table has: the late phase, the final state, speeds, separations.
fn common(r: &Runs) -> Vec<Row> {
    let (m, sum) = (r.full, r.summary);
    let late = format!("in the second half (t >= {:.0} s)", m.late_from);
    vec![
        Row::new(
            "late_worst",
            format!("Worst |d_ij - r0| over neighbour pairs {late}"),
            "\"constant distances ... always maintained\"",
            Claim::Said,
            Value::Metres(m.max_deviation(m.late_from, m.end())),
        ),
        Row::new(
            "late_same",
            format!("The neighbour pairs stay the same {late}"),
            "yes",
            Claim::Flag(true),
            Value::Flag(!m.late_links_changed),
        ),
        Row::new(
            "late_change",
            format!("Largest change of a neighbour pair's distance {late}"),
            "-",
            Claim::Said,
            Value::Metres(m.late_max_change),
        ),
        Row::new(
            "end_links",
            "At the end: neighbour pairs (the shape of the final formation)",
            "-",
            Claim::Said,
            Value::Count(m.final_links),
        ),
        Row::new(
            "end_mean",
            "At the end: mean |d_ij - r0| over neighbour pairs",
            format!("desired distance r0 = {} kept", ranges(r.scenario).2),
            Claim::Said,
            Value::Metres(m.final_mean_deviation),
        ),
        Row::new(
            "end_worst",
            "At the end: worst |d_ij - r0| over neighbour pairs",
            "-",
            Claim::Said,
            Value::Metres(m.worst_deviation.last().copied().flatten()),
        ),
        Row::new(
            "end_tracking",
            "At the end: distance from the centroid of all robots to the target",
            "the swarm tracks the target",
            Claim::Said,
            Value::Metres(Some(m.final_tracking_error)),
        ),
        Row::new(
            "peak_speed",
            "Peak robot speed",
            "not given",
            Claim::Said,
            Value::Speed(m.peak_speed),
        ),
        Row::new(
            "peak_speed_t",
            "... at",
            "-",
            Claim::Said,
            Value::Time(Some(m.peak_speed_t)),
        ),
        Row::new(
            "closest_pair",
            "Closest two robots (centre to centre; the bodies touch at 2 m)",
            "no collisions implied",
            Claim::Said,
            Value::Metres(sum.min_robot_distance),
        ),
        Row::new("contacts", "Contacts", "-", Claim::Said, Value::Count(sum.contacts)),
        Row::new(
            "status",
            "Run status",
            "-",
            Claim::Said,
            Value::Text(sum.status.clone()),
        ),
    ]
}

/// The row with `key`, if any.
pub fn find<'a>(rows: &'a [Row], key: &str) -> Option<&'a Row> {
    rows.iter().find(|r| r.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_have_fixed_precision() {
        assert_eq!(Value::Time(Some(22.17)).cell(), "22.17 s");
        assert_eq!(Value::Time(Some(102.0)).cell(), "102.00 s");
        assert_eq!(Value::Time(None).cell(), "never");
        assert_eq!(Value::Times(vec![Some(4.5), None]).cell(), "4.50, never s");
        assert_eq!(Value::Metres(Some(0.105_820)).cell(), "0.11 m");
        assert_eq!(Value::Metres(None).cell(), "-");
        assert_eq!(Value::Speed(3.0).cell(), "3.00 m/s");
        assert_eq!(Value::Flag(true).cell(), "yes");
        assert_eq!(Value::Times(vec![Some(4.5), Some(25.6)]).latest(), Some(25.6));
        assert_eq!(Value::Times(vec![Some(4.5), None]).latest(), None);
    }

    #[test]
    fn verdicts_compare_with_the_paper() {
        let row = |paper, value| Row::new("k", "c", "p", paper, value);
        assert_eq!(
            row(Claim::Time(200.0), Value::Time(Some(25.0))).verdict(),
            "8.0x sooner"
        );
        assert_eq!(
            row(Claim::Time(200.0), Value::Time(Some(400.0))).verdict(),
            "2.0x later"
        );
        assert_eq!(
            row(Claim::Time(200.0), Value::Times(vec![Some(4.0), Some(50.0)])).verdict(),
            "4.0x sooner"
        );
        assert_eq!(row(Claim::Time(200.0), Value::Time(None)).verdict(), "differs (never)");
        assert_eq!(row(Claim::Flag(true), Value::Flag(true)).verdict(), "agrees");
        assert_eq!(row(Claim::Flag(true), Value::Flag(false)).verdict(), "differs");
        assert_eq!(row(Claim::Said, Value::Metres(Some(1.0))).verdict(), "-");
    }

    #[test]
    fn robot_ranges_read_as_the_paper_names_them() {
        assert_eq!(robots(0..3), "R1-R3");
        assert_eq!(robots(5..7), "R6 and R7");
        assert_eq!(robots(3..4), "R4");
    }
}
