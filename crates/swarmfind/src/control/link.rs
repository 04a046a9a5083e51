//! Swarm connection: attraction/repulsion between neighbours, eqs. 13-15.
//!
//! Eq. 15 is implemented as printed, with the squared factor `(r0+k2)^2/(d+k2)^2`;
//! it is not the exact gradient of eq. 14 (docs/MODEL.md, "How the paper's print is read", note 2).

use nalgebra::Vector2;
use rayon::prelude::*;

use super::snapshot::{Neighbours, Observation};
use crate::model::LinkParams;

/// The magnitude of `F_i^j` along `n_i^j = (p_i - p_j)/d` (eq. 15): positive
/// repels, negative attracts, zero at `d = r0` and beyond `r_alpha`.
///
/// At `d = 0` it is the limit value `k1 ((r0+k2)/k2 - 1)(r0+k2)^2/k2^2`, finite.
pub fn magnitude(d: f64, p: &LinkParams) -> f64 {
    let r0 = p.desired_distance;
    if d < r0 {
        let q = (r0 + p.k2) / (d.max(0.0) + p.k2);
        p.k1 * (q - 1.0) * q * q
    } else if d > r0 && d <= p.range {
        -2.0 * p.k3 * (d - r0)
    } else {
        0.0
    }
}

/// The unit vector `n_i^j` from `p_j` to `p_i`. Coincident robots get `+x` for
/// `i < j` and `-x` otherwise, so the pair force stays antisymmetric.
pub fn direction(i: usize, j: usize, rel: Vector2<f64>, d: f64) -> Vector2<f64> {
    if d > 0.0 {
        rel / d
    } else if i < j {
        Vector2::x()
    } else {
        -Vector2::x()
    }
}

/// The term of neighbour j in robot i's sum (eq. 13): `F_i^j` along `rel = p_i - p_j`
/// (at distance `d`) and the damping on `dv = v_i - v_j`.
#[inline]
fn pair_term(i: usize, j: usize, rel: Vector2<f64>, d: f64, dv: Vector2<f64>, p: &LinkParams) -> Vector2<f64> {
    let spring = if d > 0.0 {
        rel * (magnitude(d, p) / d)
    } else {
        direction(i, j, rel, d) * magnitude(d, p)
    };
    spring - dv * p.damping
}

/// `f_i^j` of eq. 13: the sum over robot i's neighbours of `F_i^j` and of the
/// damping `-k_iv^j (v_i - v_j)`.
pub fn force(
    i: usize,
    neighbours: &[u32],
    positions: &[Vector2<f64>],
    velocities: &[Vector2<f64>],
    p: &LinkParams,
) -> Vector2<f64> {
    let (pi, vi) = (positions[i], velocities[i]);
    let mut f = Vector2::zeros();
    for &j in neighbours {
        let j = j as usize;
        let rel = pi - positions[j];
        let d = rel.norm();
        f += pair_term(i, j, rel, d, vi - velocities[j], p);
    }
    f
}

/// `f_i^j` of eq. 13 from robot i's own observations (imperfect sensing): the sum,
/// in the order given, over its neighbours `row` and what it sensed of them,
/// `observed` (parallel to `row`), with its own true state `p_i`, `v_i`.
pub fn observed_force(
    i: usize,
    p_i: Vector2<f64>,
    v_i: Vector2<f64>,
    row: &[u32],
    observed: &[Observation],
    p: &LinkParams,
) -> Vector2<f64> {
    let mut f = Vector2::zeros();
    for (&j, o) in row.iter().zip(observed) {
        let rel = p_i - o.position;
        let d = rel.norm();
        f += pair_term(i, j as usize, rel, d, v_i - o.velocity, p);
    }
    f
}

/// `f_i^j` of eq. 13 for every robot at once, into `out` (overwritten).
///
/// Each pair is evaluated once: the pair term of j on i is exactly minus that of
/// i on j (the direction, the relative velocity and the magnitude all flip sign
/// exactly in floating point), and the contributions reach each robot in
/// ascending neighbour order, so the result equals [`force`] for every robot to
/// the last bit. `neighbours` must be symmetric, as eq. 2 is.
pub fn accumulate(
    neighbours: &Neighbours,
    positions: &[Vector2<f64>],
    velocities: &[Vector2<f64>],
    p: &LinkParams,
    out: &mut [Vector2<f64>],
) {
    out.iter_mut().for_each(|f| *f = Vector2::zeros());
    for i in 0..out.len() {
        let (pi, vi) = (positions[i], velocities[i]);
        for &j in neighbours.of(i) {
            let j = j as usize;
            if j <= i {
                continue;
            }
            let rel = pi - positions[j];
            let d = rel.norm();
            let term = pair_term(i, j, rel, d, vi - velocities[j], p);
            out[i] += term;
            out[j] -= term;
        }
    }
}

/// [`accumulate`] with the robots split into contiguous chunks over the threads
/// of `pool`, to the last bit the same for any number of threads.
///
/// Robot k of the chunk `start..end` first receives the terms of its
/// neighbours below `start` (evaluated again here from its side: exactly minus
/// the mirror term), then, as in [`accumulate`], those of its neighbours in the
/// chunk below it, then its own of the neighbours above it, so it sums them in
/// ascending neighbour order, as [`accumulate`] does.
pub fn accumulate_par(
    neighbours: &Neighbours,
    positions: &[Vector2<f64>],
    velocities: &[Vector2<f64>],
    p: &LinkParams,
    out: &mut [Vector2<f64>],
    pool: &rayon::ThreadPool,
) {
    let chunk = out.len().div_ceil(4 * pool.current_num_threads()).max(1024);
    pool.install(|| accumulate_chunks(neighbours, positions, velocities, p, out, chunk));
}

/// The chunked [`accumulate`] of [`accumulate_par`], in chunks of `chunk` robots.
fn accumulate_chunks(
    neighbours: &Neighbours,
    positions: &[Vector2<f64>],
    velocities: &[Vector2<f64>],
    p: &LinkParams,
    out: &mut [Vector2<f64>],
    chunk: usize,
) {
    out.par_chunks_mut(chunk).enumerate().for_each(|(c, mine)| {
        let start = c * chunk;
        let end = start + mine.len();
        for (k, f) in (start..end).zip(mine.iter_mut()) {
            let (pk, vk) = (positions[k], velocities[k]);
            *f = Vector2::zeros();
            for &i in neighbours.of(k).iter().take_while(|&&i| (i as usize) < start) {
                let i = i as usize;
                let rel = pk - positions[i];
                *f += pair_term(k, i, rel, rel.norm(), vk - velocities[i], p);
            }
        }
        for i in start..end {
            let (pi, vi) = (positions[i], velocities[i]);
            for &j in neighbours.of(i) {
                let j = j as usize;
                if j <= i {
                    continue;
                }
                let rel = pi - positions[j];
                let term = pair_term(i, j, rel, rel.norm(), vi - velocities[j], p);
                mine[i - start] += term;
                if j < end {
                    mine[j - start] -= term;
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    #[test]
    fn eq15_by_hand_on_both_sides_of_every_boundary() {
        let p = LinkParams::default(); // r0 20, r_alpha 30, k1 50, k2 1.2, k3 1.8
        // d = 10: 50 (21.2/11.2 - 1) (21.2/11.2)^2
        let q = 21.2 / 11.2;
        assert!(close(magnitude(10.0, &p), 50.0 * (q - 1.0) * q * q));
        assert!(close(magnitude(10.0, &p), 159.951_257_288_629_8));
        // just below r0: tiny repulsion; at r0: zero; just above: tiny attraction
        assert!(magnitude(20.0 - 1e-9, &p) > 0.0);
        assert_eq!(magnitude(20.0, &p), 0.0);
        assert!(magnitude(20.0 + 1e-9, &p) < 0.0);
        // d = 25: -2 * 1.8 * 5 = -18
        assert!(close(magnitude(25.0, &p), -18.0));
        // d = 30 (= r_alpha, included): -2 * 1.8 * 10 = -36
        assert!(close(magnitude(30.0, &p), -36.0));
        // d = 30.5: outside the neighbourhood
        assert_eq!(magnitude(30.5, &p), 0.0);
        // d = 0: the finite limit 50 (21.2/1.2 - 1) (21.2/1.2)^2
        let q0 = 21.2 / 1.2;
        assert!(close(magnitude(0.0, &p), 50.0 * (q0 - 1.0) * q0 * q0));
    }

    #[test]
    fn force_sums_neighbours_with_damping() {
        let p = LinkParams::default();
        let pos = [Vector2::new(0.0, 0.0), Vector2::new(25.0, 0.0), Vector2::new(0.0, 10.0)];
        let vel = [Vector2::new(1.0, 0.0), Vector2::new(0.0, 0.0), Vector2::new(0.0, 2.0)];
        let f = force(0, &[1, 2], &pos, &vel, &p);
        // from 1: n = (-1, 0), magnitude -18 -> (18, 0); damping -(1, 0)
        // from 2: n = (0, -1), magnitude 159.95... -> (0, -159.95); damping -((1, 0) - (0, 2)) = (-1, 2)
        let expect = Vector2::new(18.0 - 1.0 - 1.0, -159.951_257_288_629_8 + 2.0);
        assert!((f - expect).norm() < 1e-9, "{f}");
    }

    #[test]
    fn accumulate_equals_the_per_robot_sum_bit_for_bit() {
        let p = LinkParams::default();
        let mut s = 99u64;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let pos: Vec<_> = (0..60).map(|_| Vector2::new(next() * 90.0, next() * 90.0)).collect();
        let vel: Vec<_> = (0..60).map(|_| Vector2::new(next() - 0.5, next() - 0.5)).collect();
        let rows: Vec<Vec<u32>> = (0..60)
            .map(|i| {
                (0..60u32)
                    .filter(|&j| j as usize != i && (pos[i] - pos[j as usize]).norm() <= 30.0)
                    .collect()
            })
            .collect();
        let nb = Neighbours::from_rows(&rows);
        let mut all = vec![Vector2::zeros(); 60];
        accumulate(&nb, &pos, &vel, &p, &mut all);
        for (i, f) in all.iter().enumerate() {
            assert_eq!(*f, force(i, nb.of(i), &pos, &vel, &p), "robot {i}");
        }
    }

    #[test]
    fn observed_force_uses_the_observations_not_the_true_states() {
        let p = LinkParams::default();
        // Robot 0 at the origin, moving (1, 0); it senses robot 1 at (25, 0) at rest and
        // robot 2 at (0, 10) moving (0, 2), whatever their true states are.
        let obs = [
            Observation {
                position: Vector2::new(25.0, 0.0),
                velocity: Vector2::zeros(),
            },
            Observation {
                position: Vector2::new(0.0, 10.0),
                velocity: Vector2::new(0.0, 2.0),
            },
        ];
        let f = observed_force(0, Vector2::zeros(), Vector2::new(1.0, 0.0), &[1, 2], &obs, &p);
        // the same pairs as in force_sums_neighbours_with_damping
        let expect = Vector2::new(18.0 - 1.0 - 1.0, -159.951_257_288_629_8 + 2.0);
        assert!((f - expect).norm() < 1e-9, "{f}");
    }

    #[test]
    fn chunked_accumulate_equals_the_serial_one_bit_for_bit() {
        let p = LinkParams::default();
        let mut s = 5u64;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 300;
        let mut pos: Vec<_> = (0..n).map(|_| Vector2::new(next() * 120.0, next() * 120.0)).collect();
        pos[7] = pos[250]; // coincident robots, in different chunks
        let vel: Vec<_> = (0..n).map(|_| Vector2::new(next() - 0.5, next() - 0.5)).collect();
        let rows: Vec<Vec<u32>> = (0..n)
            .map(|i| {
                (0..n as u32)
                    .filter(|&j| j as usize != i && (pos[i] - pos[j as usize]).norm() <= 30.0)
                    .collect()
            })
            .collect();
        let nb = Neighbours::from_rows(&rows);
        let mut serial = vec![Vector2::zeros(); n];
        accumulate(&nb, &pos, &vel, &p, &mut serial);
        for threads in [1, 2, 3] {
            let pool = crate::threads::pool(threads).unwrap();
            for chunk in [1, 7, 64, 1000] {
                let mut par = vec![Vector2::repeat(f64::NAN); n];
                pool.install(|| accumulate_chunks(&nb, &pos, &vel, &p, &mut par, chunk));
                assert_eq!(par, serial, "{threads} threads, chunks of {chunk}");
            }
            let mut par = vec![Vector2::zeros(); n];
            accumulate_par(&nb, &pos, &vel, &p, &mut par, &pool);
            assert_eq!(par, serial, "{threads} threads");
        }
    }

    #[test]
    fn coincident_robots_get_a_finite_antisymmetric_push() {
        let p = LinkParams::default();
        let pos = [Vector2::new(3.0, 3.0), Vector2::new(3.0, 3.0)];
        let vel = [Vector2::zeros(); 2];
        let a = force(0, &[1], &pos, &vel, &p);
        let b = force(1, &[0], &pos, &vel, &p);
        assert!(a.iter().all(|x| x.is_finite()));
        assert_eq!(a, -b);
        assert!(a.x > 0.0);
    }
}
