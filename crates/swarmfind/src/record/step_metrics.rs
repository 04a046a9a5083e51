//! The run's metrics: join times, separations, spacing and tracking errors.

use nalgebra::Vector2;

use crate::control::Sensing;
use crate::scenario::Obstacle;

/// Metrics of one instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Instant {
    /// Time, s.
    pub t: f64,
    /// Number of member robots.
    pub members: usize,
    /// Mean `|d_ij - r0|` over neighbour pairs, m; `None` without pairs.
    pub spacing_error: Option<f64>,
    /// Distance from the robots' centroid to the target, m.
    pub tracking_error: f64,
    /// Smallest centre-to-centre distance, m (`INFINITY` when not known: see [`Metrics`]).
    pub min_robot_distance: f64,
    /// Smallest centre-to-surface distance, m (`INFINITY` without obstacles in range).
    pub min_obstacle_distance: f64,
}

/// Largest swarm for which a robot distance beyond `r_alpha` is found by brute force.
const BRUTE_FORCE_ROBOTS: usize = 4096;
/// Largest robots x obstacles product for the exact obstacle distance beyond `r_beta`.
const BRUTE_FORCE_PAIRS: usize = 1 << 16;

/// Accumulates metrics over a run.
///
/// Separations are exact whenever the closest pair is within sensing range (every
/// step). Beyond the ranges, the distance is computed at recorded instants only,
/// and for robots only up to 4096 robots. Spacing and tracking errors are those
/// of the recorded instants (the last one is the final state).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Metrics {
    r0: Option<f64>,
    /// First time each robot is a member, s.
    pub first_member_time: Vec<Option<f64>>,
    /// First time every robot is a member, s.
    pub all_members_time: Option<f64>,
    /// Smallest centre-to-centre distance over the run, m.
    pub min_robot_distance: f64,
    /// Smallest centre-to-surface distance over the run, m.
    pub min_obstacle_distance: f64,
    /// The latest instant.
    pub last: Option<Instant>,
    /// Under `remove`/`add` events, the robots in the world ([`Metrics::set_present`]).
    present: Option<Vec<bool>>,
}

impl Metrics {
    /// Metrics for `n` robots with desired spacing `r0` (none: no spacing error).
    pub fn new(n: usize, r0: Option<f64>) -> Self {
        Metrics {
            r0,
            first_member_time: vec![None; n],
            all_members_time: None,
            min_robot_distance: f64::INFINITY,
            min_obstacle_distance: f64::INFINITY,
            last: None,
            present: None,
        }
    }

    /// Under `remove`/`add` events: only the robots with `present[i]` count from
    /// the next [`Metrics::observe`] on (members, "every robot a member", the
    /// separations and the centroid); absent robots are never members and have
    /// no neighbours or obstacle hits in the sensing.
    pub fn set_present(&mut self, present: &[bool]) {
        let mask = self.present.get_or_insert_with(Vec::new);
        mask.clear();
        mask.extend_from_slice(present);
    }

    /// Takes in the state at time `t`. Join times and separations are updated
    /// at every call; at recorded instants (`record`) the spacing and tracking
    /// errors are computed too, separations beyond the sensing ranges are
    /// searched for, and the instant's metrics come back.
    #[allow(clippy::too_many_arguments)]
    pub fn observe(
        &mut self,
        t: f64,
        positions: &[Vector2<f64>],
        sensing: &Sensing,
        members: &[bool],
        target: Vector2<f64>,
        obstacles: &[Obstacle],
        record: bool,
    ) -> Option<Instant> {
        let mut count = 0;
        for (i, &m) in members.iter().enumerate() {
            if m {
                count += 1;
                self.first_member_time[i].get_or_insert(t);
            }
        }
        let here = |i: usize| self.present.as_ref().is_none_or(|p| p[i]);
        let n = match &self.present {
            Some(p) => p.iter().filter(|&&x| x).count(),
            None => members.len(),
        };
        if count == n {
            self.all_members_time.get_or_insert(t);
        }
        let mut min_r = sensing.closest_pair_sq.sqrt();
        let mut min_o = sensing
            .obstacles
            .hits
            .iter()
            .map(|h| h.distance)
            .fold(f64::INFINITY, f64::min);
        if record {
            if min_r.is_infinite() && positions.len() <= BRUTE_FORCE_ROBOTS {
                for (i, a) in positions.iter().enumerate() {
                    for (j, b) in positions.iter().enumerate().skip(i + 1) {
                        if here(i) && here(j) {
                            min_r = min_r.min((a - b).norm());
                        }
                    }
                }
            }
            if min_o.is_infinite() && positions.len() * obstacles.len() <= BRUTE_FORCE_PAIRS {
                for o in obstacles {
                    for (i, p) in positions.iter().enumerate() {
                        if here(i) {
                            min_o = min_o.min(o.surface(*p).distance);
                        }
                    }
                }
            }
        }
        self.min_robot_distance = self.min_robot_distance.min(min_r);
        self.min_obstacle_distance = self.min_obstacle_distance.min(min_o);
        if !record {
            return None;
        }
        let (mut sum, mut pairs) = (0.0, 0usize);
        if let Some(r0) = self.r0 {
            for i in 0..positions.len() {
                for &j in sensing.neighbours.of(i) {
                    if (j as usize) > i {
                        sum += ((positions[i] - positions[j as usize]).norm() - r0).abs();
                        pairs += 1;
                    }
                }
            }
        }
        let centroid = match &self.present {
            Some(p) => {
                let here = positions.iter().zip(p).filter(|(_, on)| **on);
                here.map(|(x, _)| x).sum::<Vector2<f64>>() / n.max(1) as f64
            }
            None => positions.iter().sum::<Vector2<f64>>() / positions.len().max(1) as f64,
        };
        let instant = Instant {
            t,
            members: count,
            spacing_error: (pairs > 0).then(|| sum / pairs as f64),
            tracking_error: (centroid - target).norm(),
            min_robot_distance: min_r,
            min_obstacle_distance: min_o,
        };
        self.last = Some(instant);
        Some(instant)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Neighbours;

    #[test]
    fn absent_robots_do_not_count() {
        // Robots 0 and 2 present, 10 m apart, both members; robot 1 absent at (1000, 0).
        let pos = [
            Vector2::new(0.0, 0.0),
            Vector2::new(1000.0, 0.0),
            Vector2::new(10.0, 0.0),
        ];
        let mut sensing = Sensing {
            neighbours: Neighbours::from_rows(&[vec![2], vec![], vec![0]]),
            closest_pair_sq: 100.0,
            ..Sensing::default()
        };
        sensing.obstacles.clear();
        for _ in 0..3 {
            sensing.obstacles.end_row();
        }
        let members = [true, false, true];
        let target = Vector2::new(5.0, 20.0);
        let mut m = Metrics::new(3, Some(20.0));
        // Without the mask: robot 1 is a free robot and in the centroid.
        let i = m.observe(0.0, &pos, &sensing, &members, target, &[], true).unwrap();
        assert_eq!((i.members, m.all_members_time), (2, None));
        assert!((i.tracking_error - (Vector2::new(1010.0 / 3.0, 0.0) - target).norm()).abs() < 1e-9);
        m.set_present(&[true, false, true]);
        let i = m.observe(1.0, &pos, &sensing, &members, target, &[], true).unwrap();
        // Every present robot a member; centroid (5, 0), 20 m below the target;
        // one pair at 10 m, |10 - 20| = 10 m of spacing error.
        assert_eq!((i.members, m.all_members_time), (2, Some(1.0)));
        assert_eq!(i.tracking_error, 20.0);
        assert_eq!(i.spacing_error, Some(10.0));
        assert_eq!(i.min_robot_distance, 10.0);
        // Out of sensing range, the brute-force separation skips robot 1 too: robots
        // 0 and 2 are 100 m apart; absent robot 1 between them (40 m from 0) does not count.
        sensing.closest_pair_sq = f64::INFINITY;
        sensing.neighbours = Neighbours::from_rows(&[vec![], vec![], vec![]]);
        let far = [
            Vector2::new(0.0, 0.0),
            Vector2::new(40.0, 0.0),
            Vector2::new(100.0, 0.0),
        ];
        let i = m.observe(2.0, &far, &sensing, &members, target, &[], true).unwrap();
        assert_eq!(i.min_robot_distance, 100.0);
    }
}
