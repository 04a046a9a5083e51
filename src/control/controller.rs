//! The control law of eq. 8: `u_i = f_vap + f_link + f_obstacle + f_target`.
//!
//! A pure function of a [`Snapshot`], the membership flags and the parameters;
//! it knows nothing of the backends.

use nalgebra::Vector2;
use rayon::prelude::*;

use super::params::Params;
use super::snapshot::Snapshot;
use super::{link, obstacle, target, vap};

/// Writes the control input `u_i` of every robot into `out` (eq. 8).
///
/// `members[i]` says whether robot i is a member (no VAP term) or free.
///
/// `out` first receives the link term of every robot (eq. 13, each pair once),
/// then the full sum.
pub fn forces(params: &Params, snap: &Snapshot, members: &[bool], out: &mut [Vector2<f64>]) {
    let (pos, vel) = (snap.positions, snap.velocities);
    let (p_vap, v_vap) = vap::vap(pos, vel);
    let sensing = snap.sensing;
    link::accumulate(&sensing.neighbours, pos, vel, &params.link, out);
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
pub fn forces_par(
    params: &Params,
    snap: &Snapshot,
    members: &[bool],
    out: &mut [Vector2<f64>],
    pool: &rayon::ThreadPool,
) {
    let (pos, vel) = (snap.positions, snap.velocities);
    let vap = vap::vap(pos, vel);
    link::accumulate_par(&snap.sensing.neighbours, pos, vel, &params.link, out, pool);
    pool.install(|| {
        out.par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, u)| *u = robot_force(params, snap, members, vap, i, *u));
    });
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
        };
        let target = TargetState {
            position: Vector2::new(0.0, 100.0),
            velocity: Vector2::zeros(),
        };
        let snap = Snapshot {
            positions: &pos,
            velocities: &vel,
            target,
            sensing: &sensing,
        };
        let members = [false, false, false];
        let mut u = [Vector2::zeros(); 3];
        forces(&params, &snap, &members, &mut u);
        // robot 0 by hand: VAP at (75, 0), v_vap (1/6, 0); d = 75 > 10, continuous far field
        let f_vap = Vector2::new(2.0 * 2.4, 0.0) - Vector2::new(0.5 - 0.5 / 3.0, 0.0) * 0.9;
        let f_link = Vector2::new(18.0, 0.0) - Vector2::new(0.5, 0.0);
        let f_obs = Vector2::new(0.0, 1_444.027_047_332_832_8);
        let f_t = Vector2::new(0.0, 1.6) - Vector2::new(0.5, 0.0) * 0.9;
        assert!((u[0] - (f_vap + f_link + f_obs + f_t)).norm() < 1e-9, "{}", u[0]);
        // a member gets no VAP term
        let mut u2 = [Vector2::zeros(); 3];
        forces(&params, &snap, &[true, false, false], &mut u2);
        assert!((u[0] - u2[0] - f_vap).norm() < 1e-9);
        // The same to the bit on threads.
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut u3 = [Vector2::repeat(f64::NAN); 3];
            forces_par(&params, &snap, &members, &mut u3, &pool);
            assert_eq!(u3, u, "{threads} threads");
        }
    }
}
