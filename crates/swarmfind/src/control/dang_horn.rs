//! The paper's controller, eq. 8: `u_i = f_vap + f_link + f_obstacle + f_target`,
//! to which any extra [`ForceTerm`](super::ForceTerm) of the user's own adds through
//! [`Controller::with_term`].
//!
//! [`forces`] is a pure function of a [`Snapshot`] and the parameters; it knows
//! nothing of the backends. [`DangHorn`] wraps it as a [`Controller`].

use nalgebra::Vector2;

use super::controller::{Controller, SensingRanges};
use super::snapshot::Snapshot;
use super::{link, obstacle, target, vap};
use crate::model::Params;

/// Writes the control input `u_i` of every robot into `out` (eq. 8).
///
/// `snap.members[i]` says whether robot i is a member (no VAP term) or free.
///
/// `out` first receives the link term of every robot (eq. 13, each pair once),
/// then the full sum. Under imperfect sensing (`snap.sensing.observed` not
/// empty) the link term of robot i is the sum over its own observations of its
/// neighbours, in ascending neighbour order ([`link::observed_force`]).
pub fn forces(params: &Params, snap: &Snapshot, out: &mut [Vector2<f64>]) {
    forces_with_vap(params, snap, vap::vap(snap.positions, snap.velocities), out)
}

/// [`forces`] with the VAP and its velocity given (under `remove`/`add` events,
/// that of the present robots: [`vap::vap_present`]).
fn forces_with_vap(
    params: &Params,
    snap: &Snapshot,
    (p_vap, v_vap): (Vector2<f64>, Vector2<f64>),
    out: &mut [Vector2<f64>],
) {
    let (pos, vel, members) = (snap.positions, snap.velocities, snap.members);
    let sensing = snap.sensing;
    let observed = !sensing.observed.is_empty();
    if observed {
        // Imperfect sensing: each robot sums its own observations (not symmetric).
        let nb = &sensing.neighbours;
        for (i, u) in out.iter_mut().enumerate() {
            let (a, b) = (nb.offsets[i] as usize, nb.offsets[i + 1] as usize);
            *u = link::observed_force(i, pos[i], vel[i], nb.of(i), &sensing.observed[a..b], &params.link);
        }
    } else {
        link::accumulate(&sensing.neighbours, pos, vel, &params.link, out);
    }
    for (i, u) in out.iter_mut().enumerate() {
        *u = robot_force(params, snap, members, (p_vap, v_vap), i, *u);
    }
}

/// `u_i` from robot i's link term `f_link` (eq. 8).
#[inline]
fn robot_force(
    params: &Params,
    snap: &Snapshot,
    members: &[bool],
    (p_vap, v_vap): (Vector2<f64>, Vector2<f64>),
    i: usize,
    f_link: Vector2<f64>,
) -> Vector2<f64> {
    let (pos, vel) = (snap.positions, snap.velocities);
    let f_vap = if members[i] {
        Vector2::zeros()
    } else {
        vap::force(pos[i], vel[i], p_vap, v_vap, &params.vap)
    };
    let f_obstacle = obstacle::force(vel[i], snap.sensing.obstacles.of(i), &params.obstacle);
    let f_target = target::force(pos[i], vel[i], &snap.target, &params.target);
    f_vap + f_link + f_obstacle + f_target
}

/// [`forces`] with the robots split over the threads of `pool`: the same forces
/// to the last bit for any number of threads ([`link::accumulate_par`]; the VAP,
/// a mean over all robots, is summed in robot order first, as in [`forces`]).
/// Under imperfect sensing it is [`forces`] (on the calling thread).
pub fn forces_par(params: &Params, snap: &Snapshot, out: &mut [Vector2<f64>], pool: &rayon::ThreadPool) {
    forces_par_with_vap(params, snap, vap::vap(snap.positions, snap.velocities), out, pool)
}

/// [`forces_par`] with the VAP and its velocity given.
fn forces_par_with_vap(
    params: &Params,
    snap: &Snapshot,
    vap: (Vector2<f64>, Vector2<f64>),
    out: &mut [Vector2<f64>],
    pool: &rayon::ThreadPool,
) {
    use rayon::prelude::*;
    if !snap.sensing.observed.is_empty() {
        return forces_with_vap(params, snap, vap, out);
    }
    let (pos, vel, members) = (snap.positions, snap.velocities, snap.members);
    link::accumulate_par(&snap.sensing.neighbours, pos, vel, &params.link, out, pool);
    pool.install(|| {
        out.par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, u)| *u = robot_force(params, snap, members, vap, i, *u));
    });
}

/// The sensing ranges the paper's controller needs: `r_alpha` and `r_beta`.
pub fn ranges(params: &Params) -> SensingRanges {
    SensingRanges {
        robots: params.link.range,
        obstacles: params.obstacle.range,
    }
}

/// The controller of Dang & Horn (2014), the default: eq. 8. Extra terms go on
/// with [`Controller::with_term`] (summed after the paper's four, in the order
/// they were added).
pub struct DangHorn {
    /// Table I and the interpretation choices.
    pub params: Params,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// Which robots are in the world, once a `remove`/`add` event has said so.
    present: Option<Vec<bool>>,
}

impl DangHorn {
    /// The paper's controller with these parameters and no extra term.
    pub fn new(params: Params) -> Self {
        DangHorn {
            params,
            pool: None,
            present: None,
        }
    }
}

impl std::fmt::Debug for DangHorn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DangHorn").field("params", &self.params).finish()
    }
}

impl Controller for DangHorn {
    fn name(&self) -> &str {
        "dang_horn"
    }

    fn has_paper_stability_bound(&self) -> bool {
        true
    }

    fn ranges(&self) -> SensingRanges {
        ranges(&self.params)
    }

    fn desired_distance(&self) -> Option<f64> {
        Some(self.params.link.desired_distance)
    }

    fn set_threads(&mut self, pool: Option<std::sync::Arc<rayon::ThreadPool>>) {
        self.pool = pool;
    }

    fn set_present(&mut self, present: &[bool]) {
        let mask = self.present.get_or_insert_with(Vec::new);
        mask.clear();
        mask.extend_from_slice(present);
    }

    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        let vap = match &self.present {
            Some(present) => vap::vap_present(snap.positions, snap.velocities, present),
            None => vap::vap(snap.positions, snap.velocities),
        };
        match &self.pool {
            Some(pool) => forces_par_with_vap(&self.params, snap, vap, out, pool),
            None => forces_with_vap(&self.params, snap, vap, out),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::TargetState;
    use crate::control::snapshot::{Neighbours, ObstacleHit, ObstacleHits, Sensing};

    #[test]
    fn eq8_is_the_sum_of_the_four_terms() {
        let params = Params::default();
        let pos = [
            Vector2::new(0.0, 0.0),
            Vector2::new(25.0, 0.0),
            Vector2::new(200.0, 0.0),
        ];
        let vel = [Vector2::new(0.5, 0.0), Vector2::zeros(), Vector2::zeros()];
        let mut obstacles = ObstacleHits::default();
        obstacles.clear();
        obstacles.hits.push(ObstacleHit {
            obstacle: 0,
            distance: 10.0,
            normal: Vector2::new(0.0, 1.0),
        });
        obstacles.end_row();
        obstacles.end_row();
        obstacles.end_row();
        let sensing = Sensing {
            neighbours: Neighbours::from_rows(&[vec![1], vec![0], vec![]]),
            obstacles,
            closest_pair_sq: 625.0,
            observed: Vec::new(),
        };
        let target = TargetState {
            position: Vector2::new(0.0, 100.0),
            velocity: Vector2::zeros(),
        };
        let members = [false, false, false];
        let snap = Snapshot {
            t: 0.0,
            positions: &pos,
            velocities: &vel,
            target,
            sensing: &sensing,
            members: &members,
        };
        let mut u = [Vector2::zeros(); 3];
        forces(&params, &snap, &mut u);
        // robot 0 by hand: VAP at (75, 0), v_vap (1/6, 0); d = 75 > 10, continuous far field
        let f_vap = Vector2::new(2.0 * 2.4, 0.0) - Vector2::new(0.5 - 0.5 / 3.0, 0.0) * 0.9;
        let f_link = Vector2::new(18.0, 0.0) - Vector2::new(0.5, 0.0);
        let f_obs = Vector2::new(0.0, 1_444.027_047_332_832_8);
        let f_t = Vector2::new(0.0, 1.6) - Vector2::new(0.5, 0.0) * 0.9;
        assert!((u[0] - (f_vap + f_link + f_obs + f_t)).norm() < 1e-9, "{}", u[0]);
        // a member gets no VAP term
        let mut u2 = [Vector2::zeros(); 3];
        let members = [true, false, false];
        forces(
            &params,
            &Snapshot {
                members: &members,
                ..snap
            },
            &mut u2,
        );
        assert!((u[0] - u2[0] - f_vap).norm() < 1e-9);
        // an extra term is added after the paper's four, on every robot
        let mut c = DangHorn::new(params.clone()).with_term(|_: &Snapshot, out: &mut [Vector2<f64>]| {
            for f in out.iter_mut() {
                f.x += 0.25;
            }
        });
        let mut u3 = [Vector2::zeros(); 3];
        c.forces(&snap, &mut u3);
        for k in 0..3 {
            assert_eq!(u3[k], u[k] + Vector2::new(0.25, 0.0));
        }
        // With a term it is still the paper's controller, watched by the monitor.
        assert!(c.has_paper_stability_bound());
        assert_eq!((c.name(), c.desired_distance()), ("dang_horn", Some(20.0)));
        assert_eq!(
            c.ranges(),
            SensingRanges {
                robots: 30.0,
                obstacles: 30.0
            }
        );
    }
}
