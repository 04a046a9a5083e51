//! Per-step measurements of one run: links, joins, spacing, obstacle passages,
//! crossings and the centroid path of the basic swarm.

use nalgebra::Vector2;

use swarmfind::Result;
use swarmfind::record::Summary;
use swarmfind::scenario::Scenario;
use swarmfind::sim::{RunBuilder, time_at};

/// A neighbour pair that separated beyond `r_alpha`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkBreak {
    /// Time of the first state with the pair apart, s.
    pub t: f64,
    /// The lower robot index.
    pub a: usize,
    /// The higher robot index.
    pub b: usize,
    /// Both robots were members just before.
    pub members: bool,
}

/// A robot's path crossing the segment between two obstacle centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Time of the first state past the segment, s.
    pub t: f64,
    /// Robot index.
    pub robot: usize,
    /// The lower obstacle index.
    pub a: usize,
    /// The higher obstacle index.
    pub b: usize,
    /// Where on the segment, from 0 (centre of `a`) to 1 (centre of `b`).
    pub fraction: f64,
}

/// A robot's closest approach to an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// Smallest centre-to-surface distance, m.
    pub distance: f64,
    /// When, s (the first time it was reached).
    pub t: f64,
}

/// Everything measured at every step of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Measures {
    /// The step, s.
    pub dt: f64,
    /// `r0`, m.
    pub r0: f64,
    /// First time any pair of robots is within `r_alpha`, s.
    pub first_link: Option<f64>,
    /// First time each robot is a member, s.
    pub first_member: Vec<Option<f64>>,
    /// First time every robot is a member, s.
    pub all_members: Option<f64>,
    /// Every member-to-free transition: (time, robot).
    pub member_losses: Vec<(f64, usize)>,
    /// Every neighbour pair that separated beyond `r_alpha`.
    pub link_breaks: Vec<LinkBreak>,
    /// Per step: the largest `|d_ij - r0|` over neighbour pairs (`None` without pairs), m.
    pub worst_deviation: Vec<Option<f64>>,
    /// Per step: the centroid of the basic swarm (the first `core` robots), m.
    pub core_centroid: Vec<Vector2<f64>>,
    /// Per robot, per obstacle: the closest approach.
    pub closest: Vec<Vec<Closest>>,
    /// Per obstacle: the first and last time any robot had it within `r_beta`, s.
    pub sensed: Vec<Option<(f64, f64)>>,
    /// Every crossing of a segment between two obstacle centres, in time order.
    pub crossings: Vec<Crossing>,
    /// Largest robot speed, m/s.
    pub peak_speed: f64,
    /// When, s (the first time it was reached).
    pub peak_speed_t: f64,
    /// At the end: mean `|d_ij - r0|` over neighbour pairs, m.
    pub final_mean_deviation: Option<f64>,
    /// At the end: the number of neighbour pairs.
    pub final_links: usize,
    /// At the end: distance from the centroid of all robots to the target, m.
    pub final_tracking_error: f64,
    /// The late phase of the run starts here (the second half), s.
    pub late_from: f64,
    /// The neighbour pairs changed during the late phase.
    pub late_links_changed: bool,
    /// The largest change of a neighbour pair's distance during the late phase, over
    /// the pairs that were neighbours when it began, m.
    pub late_max_change: Option<f64>,
}

/// Where the segments `p -> q` and `a -> b` meet: the fraction along `a -> b`, if they do.
/// The end `p` is excluded and `q` included, so a path that stops on the segment
/// counts once.
pub fn crossing(p: Vector2<f64>, q: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> Option<f64> {
    let cross = |u: Vector2<f64>, v: Vector2<f64>| u.x * v.y - u.y * v.x;
    let (r, s) = (q - p, b - a);
    let denom = cross(r, s);
    if denom == 0.0 {
        return None;
    }
    let ap = a - p;
    let along_path = cross(ap, s) / denom;
    let along_segment = cross(ap, r) / denom;
    (along_path > 0.0 && along_path <= 1.0 && (0.0..=1.0).contains(&along_segment)).then_some(along_segment)
}

/// Accumulates [`Measures`] from the states of a run, one step at a time.
pub struct Measurer<'s> {
    scenario: &'s Scenario,
    core: usize,
    step: u64,
    prev_positions: Vec<Vector2<f64>>,
    prev_links: Vec<bool>,
    prev_members: Vec<bool>,
    late_step: u64,
    /// Per pair: (min, max) distance during the late phase, for the pairs linked when it began.
    late_range: Vec<Option<(f64, f64)>>,
    m: Measures,
}

impl<'s> Measurer<'s> {
    /// An observer of `scenario` whose basic swarm is its first `core` robots; the late
    /// phase is the second half of the scenario's steps.
    pub fn new(scenario: &'s Scenario, core: usize) -> Self {
        let (n, k) = (scenario.robots.len(), scenario.obstacles.len());
        let late_step = scenario.steps() / 2;
        let pairs = n * n.saturating_sub(1) / 2;
        let far = Closest {
            distance: f64::INFINITY,
            t: 0.0,
        };
        Measurer {
            scenario,
            core: core.clamp(1, n.max(1)),
            step: 0,
            prev_positions: Vec::new(),
            prev_links: vec![false; pairs],
            prev_members: vec![false; n],
            late_step,
            late_range: vec![None; pairs],
            m: Measures {
                dt: scenario.dt,
                r0: scenario.params.link.desired_distance,
                first_link: None,
                first_member: vec![None; n],
                all_members: None,
                member_losses: Vec::new(),
                link_breaks: Vec::new(),
                worst_deviation: Vec::new(),
                core_centroid: Vec::new(),
                closest: vec![vec![far; k]; n],
                sensed: vec![None; k],
                crossings: Vec::new(),
                peak_speed: 0.0,
                peak_speed_t: 0.0,
                final_mean_deviation: None,
                final_links: 0,
                final_tracking_error: f64::NAN,
                late_from: time_at(late_step, scenario.dt),
                late_links_changed: false,
                late_max_change: None,
            },
        }
    }

    /// Takes in the state of the next step: positions, velocities and the membership
    /// classified from that same state.
    pub fn observe(&mut self, positions: &[Vector2<f64>], velocities: &[Vector2<f64>], members: &[bool]) {
        let s = self.scenario;
        let t = time_at(self.step, s.dt);
        let (r0, r_alpha, r_beta) = (
            s.params.link.desired_distance,
            s.params.link.range,
            s.params.obstacle.range,
        );
        let m = &mut self.m;
        let n = positions.len();
        let first = self.step == 0;

        let mut pair = 0;
        let (mut worst, mut sum, mut count) = (None::<f64>, 0.0, 0usize);
        for i in 0..n {
            for j in i + 1..n {
                let d = (positions[i] - positions[j]).norm();
                let linked = d <= r_alpha;
                if linked {
                    let dev = (d - r0).abs();
                    worst = Some(worst.map_or(dev, |w| w.max(dev)));
                    sum += dev;
                    count += 1;
                    m.first_link.get_or_insert(t);
                } else if !first && self.prev_links[pair] {
                    m.link_breaks.push(LinkBreak {
                        t,
                        a: i,
                        b: j,
                        members: self.prev_members[i] && self.prev_members[j],
                    });
                }
                if self.step == self.late_step && linked {
                    self.late_range[pair] = Some((d, d));
                } else if self.step > self.late_step {
                    if linked != self.prev_links[pair] {
                        m.late_links_changed = true;
                    }
                    if let Some((lo, hi)) = &mut self.late_range[pair] {
                        *lo = lo.min(d);
                        *hi = hi.max(d);
                    }
                }
                self.prev_links[pair] = linked;
                pair += 1;
            }
        }
        m.worst_deviation.push(worst);
        m.final_mean_deviation = (count > 0).then(|| sum / count as f64);
        m.final_links = count;

        for (i, &member) in members.iter().enumerate() {
            if member {
                m.first_member[i].get_or_insert(t);
            } else if !first && self.prev_members[i] {
                m.member_losses.push((t, i));
            }
        }
        if members.iter().all(|&x| x) {
            m.all_members.get_or_insert(t);
        }
        self.prev_members.copy_from_slice(members);

        let core = &positions[..self.core.min(n)];
        m.core_centroid
            .push(core.iter().sum::<Vector2<f64>>() / core.len().max(1) as f64);

        for (o, obstacle) in s.obstacles.iter().enumerate() {
            for (i, p) in positions.iter().enumerate() {
                let d = obstacle.surface(*p).distance;
                let c = &mut m.closest[i][o];
                if d < c.distance {
                    *c = Closest { distance: d, t };
                }
                if d <= r_beta {
                    let span = m.sensed[o].get_or_insert((t, t));
                    span.1 = t;
                }
            }
        }
        if !first {
            for (i, (p, q)) in self.prev_positions.iter().zip(positions).enumerate() {
                for a in 0..s.obstacles.len() {
                    for b in a + 1..s.obstacles.len() {
                        let (ca, cb) = (s.obstacles[a].center(), s.obstacles[b].center());
                        if let Some(fraction) = crossing(*p, *q, ca, cb) {
                            m.crossings.push(Crossing {
                                t,
                                robot: i,
                                a,
                                b,
                                fraction,
                            });
                        }
                    }
                }
            }
        }
        self.prev_positions.clear();
        self.prev_positions.extend_from_slice(positions);

        for v in velocities {
            if v.norm() > m.peak_speed {
                m.peak_speed = v.norm();
                m.peak_speed_t = t;
            }
        }
        let centroid = positions.iter().sum::<Vector2<f64>>() / n.max(1) as f64;
        m.final_tracking_error = (centroid - s.target.state(t).position).norm();
        self.step += 1;
    }

    /// The measures so far.
    pub fn finish(mut self) -> Measures {
        self.m.late_max_change = self
            .late_range
            .iter()
            .flatten()
            .map(|(lo, hi)| hi - lo)
            .reduce(f64::max);
        self.m
    }
}

impl swarmfind::record::Observer for Measurer<'_> {
    fn step(&mut self, v: &swarmfind::record::View) -> Result<()> {
        self.observe(v.positions, v.velocities, v.members);
        Ok(())
    }
}

/// Runs `scenario` as `run` (a run of it) says, measuring every step; writes the
/// usual output files into `out_dir` if given. The basic swarm is the first `core` robots.
pub fn measure(
    run: RunBuilder<'_>,
    scenario: &Scenario,
    core: usize,
    out_dir: Option<&std::path::Path>,
) -> Result<(Measures, Summary)> {
    let mut measurer = Measurer::new(scenario, core);
    let mut run = run.observer(Box::new(&mut measurer));
    if let Some(dir) = out_dir {
        run = run.out_dir(dir);
    }
    let outcome = run.start()?.run_to_end()?;
    Ok((measurer.finish(), outcome.summary))
}

impl Measures {
    /// The step index of time `t` (clamped to the run).
    pub fn index(&self, t: f64) -> usize {
        ((t / self.dt).round().max(0.0) as usize).min(self.worst_deviation.len().saturating_sub(1))
    }

    /// The time of step `k`, s.
    pub fn time(&self, k: usize) -> f64 {
        time_at(k as u64, self.dt)
    }

    /// The end of the run, s.
    pub fn end(&self) -> f64 {
        self.time(self.worst_deviation.len().saturating_sub(1))
    }

    /// The largest `|d_ij - r0|` over neighbour pairs at any step in `[from, to]`, m.
    pub fn max_deviation(&self, from: f64, to: f64) -> Option<f64> {
        let (a, b) = (self.index(from), self.index(to));
        self.worst_deviation
            .get(a..=b)?
            .iter()
            .flatten()
            .copied()
            .reduce(f64::max)
    }

    /// The first time in `[from, to]` from which every neighbour pair stays within `tol`
    /// of `r0` up to `to` (and there is at least one pair), s; `None` if not even at `to`.
    pub fn settled(&self, from: f64, to: f64, tol: f64) -> Option<f64> {
        let (a, b) = (self.index(from), self.index(to));
        if a > b {
            return None;
        }
        let ok = |k: usize| self.worst_deviation[k].is_some_and(|w| w <= tol);
        let mut k = b;
        if !ok(k) {
            return None;
        }
        while k > a && ok(k - 1) {
            k -= 1;
        }
        Some(self.time(k))
    }

    /// The neighbour-pair breaks in `[from, to]`.
    pub fn breaks_in(&self, from: f64, to: f64) -> impl Iterator<Item = &LinkBreak> {
        self.link_breaks.iter().filter(move |b| b.t >= from && b.t <= to)
    }

    /// The member-to-free transitions in `[from, to]`.
    pub fn losses_in(&self, from: f64, to: f64) -> impl Iterator<Item = &(f64, usize)> {
        self.member_losses.iter().filter(move |l| l.0 >= from && l.0 <= to)
    }
}

/// How far one centroid path lies from another, step by step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathGap {
    /// Largest distance, m.
    pub max: f64,
    /// When, s.
    pub max_t: f64,
    /// Root mean square over every step, m.
    pub rms: f64,
    /// At the last step, m.
    pub end: f64,
    /// Largest distance up to `until` (see [`path_gap`]), m.
    pub max_until: f64,
}

/// The distance between the basic-swarm centroids of two runs of the same length,
/// at every step; `until` bounds [`PathGap::max_until`], s.
pub fn path_gap(a: &Measures, b: &Measures, until: f64) -> PathGap {
    let n = a.core_centroid.len().min(b.core_centroid.len());
    let k_until = a.index(until);
    let mut g = PathGap {
        max: 0.0,
        max_t: 0.0,
        rms: 0.0,
        end: 0.0,
        max_until: 0.0,
    };
    let mut sq = 0.0;
    for k in 0..n {
        let d = (a.core_centroid[k] - b.core_centroid[k]).norm();
        sq += d * d;
        if d > g.max {
            g.max = d;
            g.max_t = a.time(k);
        }
        if k <= k_until {
            g.max_until = g.max_until.max(d);
        }
        g.end = d;
    }
    g.rms = (sq / n.max(1) as f64).sqrt();
    g
}

/// The largest distance between the basic-swarm centroids of two runs from time `from` on, m.
pub fn path_gap_after(a: &Measures, b: &Measures, from: f64) -> f64 {
    let n = a.core_centroid.len().min(b.core_centroid.len());
    (a.index(from)..n)
        .map(|k| (a.core_centroid[k] - b.core_centroid[k]).norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn crossing_finds_the_point_on_the_segment() {
        let (a, b) = (v(0.0, 0.0), v(10.0, 0.0));
        assert_eq!(crossing(v(3.0, -1.0), v(3.0, 1.0), a, b), Some(0.3));
        // Beside the segment, parallel to it, or short of it: none.
        assert_eq!(crossing(v(12.0, -1.0), v(12.0, 1.0), a, b), None);
        assert_eq!(crossing(v(0.0, 1.0), v(10.0, 1.0), a, b), None);
        assert_eq!(crossing(v(3.0, -2.0), v(3.0, -1.0), a, b), None);
        // A path that stops on the segment and then leaves it crosses once.
        assert_eq!(crossing(v(5.0, -1.0), v(5.0, 0.0), a, b), Some(0.5));
        assert_eq!(crossing(v(5.0, 0.0), v(5.0, 1.0), a, b), None);
    }

    fn scenario(robots: &[[f64; 2]]) -> Scenario {
        let mut text = String::from(
            "duration = 1.0\ndt = 0.5\n[target]\nkind = \"linear\"\np0 = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n[[obstacles]]\nshape = \"circle\"\ncenter = [0.0, 100.0]\nradius = 2.0\n[[obstacles]]\nshape = \"circle\"\ncenter = [40.0, 100.0]\nradius = 2.0\n",
        );
        for p in robots {
            text.push_str(&format!("[[robots]]\nposition = [{:.1}, {:.1}]\n", p[0], p[1]));
        }
        Scenario::from_toml(&text, "test.toml").expect("a valid scenario")
    }

    #[test]
    fn observer_counts_links_breaks_losses_and_crossings() {
        let s = scenario(&[[0.0, 0.0], [25.0, 0.0], [200.0, 0.0]]);
        let mut o = Measurer::new(&s, 2);
        let zero = [Vector2::zeros(); 3];
        // Step 0: R1-R2 linked at 25 m (6 m from r0), both members.
        o.observe(&[v(0.0, 0.0), v(25.0, 0.0), v(200.0, 0.0)], &zero, &[true, true, false]);
        // Step 1: R1-R2 at 31 m: the link breaks and R1 stops being a member;
        // R3 moves from y = 90 to 110 between the two obstacles, at x = 20 (fraction 0.5).
        o.observe(
            &[v(0.0, 0.0), v(31.0, 0.0), v(20.0, 90.0)],
            &zero,
            &[false, false, false],
        );
        o.observe(
            &[v(0.0, 0.0), v(20.0, 0.0), v(20.0, 110.0)],
            &[v(3.0, 4.0), Vector2::zeros(), Vector2::zeros()],
            &[true, true, false],
        );
        let m = o.finish();
        assert_eq!(m.first_link, Some(0.0));
        assert_eq!(m.first_member, vec![Some(0.0), Some(0.0), None]);
        assert_eq!(m.all_members, None);
        assert_eq!(m.worst_deviation, vec![Some(5.0), None, Some(0.0)]);
        assert_eq!(
            m.link_breaks,
            vec![LinkBreak {
                t: 0.5,
                a: 0,
                b: 1,
                members: true
            }]
        );
        assert_eq!(m.member_losses, vec![(0.5, 0), (0.5, 1)]);
        assert_eq!(m.crossings.len(), 1);
        let c = m.crossings[0];
        assert_eq!((c.t, c.robot, c.a, c.b, c.fraction), (1.0, 2, 0, 1, 0.5));
        assert_eq!(m.core_centroid[1], v(15.5, 0.0));
        assert_eq!((m.peak_speed, m.peak_speed_t), (5.0, 1.0));
        // R3 at (20, 90): 20 m from obstacle 0's centre, so 18 m from its surface.
        assert!((m.closest[2][0].distance - (500f64.sqrt() - 2.0)).abs() < 1e-9);
        assert_eq!(m.closest[2][0].t, 0.5);
        assert_eq!(m.sensed[0], Some((0.5, 1.0)));
        assert_eq!(m.final_mean_deviation, Some(0.0));
        assert_eq!(m.final_links, 1);
        // The late phase starts at step 1 (of 2), when R1-R2 are apart; they link again at step 2.
        assert_eq!(m.late_from, 0.5);
        assert!(m.late_links_changed);
        assert_eq!(m.late_max_change, None);
    }

    #[test]
    fn late_phase_follows_the_pairs_linked_when_it_begins() {
        let s = scenario(&[[0.0, 0.0], [25.0, 0.0]]);
        let mut o = Measurer::new(&s, 2);
        let zero = [Vector2::zeros(); 2];
        for x in [40.0, 21.0, 20.5] {
            o.observe(&[v(0.0, 0.0), v(x, 0.0)], &zero, &[true, true]);
        }
        let m = o.finish();
        assert!(!m.late_links_changed);
        assert_eq!(m.late_max_change, Some(0.5));
    }

    fn series(worst: &[Option<f64>]) -> Measures {
        let s = scenario(&[[0.0, 0.0], [25.0, 0.0]]);
        let mut m = Measurer::new(&s, 2).finish();
        m.dt = 1.0;
        m.worst_deviation = worst.to_vec();
        m.core_centroid = (0..worst.len()).map(|k| v(k as f64, 0.0)).collect();
        m
    }

    #[test]
    fn settling_and_windows() {
        let m = series(&[None, Some(5.0), Some(0.5), Some(2.0), Some(0.4), Some(0.3), Some(0.2)]);
        assert_eq!(m.settled(0.0, 6.0, 1.0), Some(4.0));
        assert_eq!(m.settled(5.0, 6.0, 1.0), Some(5.0));
        assert_eq!(m.settled(0.0, 3.0, 1.0), None);
        assert_eq!(m.settled(0.0, 2.0, 1.0), Some(2.0));
        assert_eq!(m.max_deviation(0.0, 6.0), Some(5.0));
        assert_eq!(m.max_deviation(2.0, 3.0), Some(2.0));
        assert_eq!(m.max_deviation(0.0, 0.0), None);
        assert_eq!(m.end(), 6.0);
    }

    #[test]
    fn path_gap_of_two_centroid_paths() {
        let a = series(&[None; 4]);
        let mut b = a.clone();
        b.core_centroid = vec![v(0.0, 0.0), v(1.0, 3.0), v(2.0, 4.0), v(3.0, 1.0)];
        let g = path_gap(&a, &b, 1.0);
        assert_eq!((g.max, g.max_t, g.end, g.max_until), (4.0, 2.0, 1.0, 3.0));
        assert!((g.rms - (26.0f64 / 4.0).sqrt()).abs() < 1e-12);
        assert_eq!(path_gap_after(&a, &b, 3.0), 1.0);
        assert_eq!(path_gap_after(&a, &b, 1.0), 4.0);
    }
}
