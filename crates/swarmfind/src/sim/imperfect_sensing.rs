//! The imperfect-sensing layer (`[sensing]`; docs/MODEL.md, "Imperfect robots"), a stage
//! between the backend's sensing and membership + controller.
//!
//! The backend senses with the controller's ranges widened by
//! [`SensingErrors::margin`]. From those sets and the true state, the layer makes
//! two: the **true** sets at the controller's ranges (what the metrics and the
//! observers see, as without the layer) and the **sensed** sets (what membership
//! and the controller see). Robot i's observation of neighbour j at step s is
//! j's state `delay` steps ago (a ring buffer of past states, allocated once;
//! t = 0's state before that), plus Gaussian noise on each coordinate of the
//! position (`position_noise`) and the velocity (`velocity_noise`); it is kept
//! if its sensed distance to i's true position now is within range, and then
//! lost with probability `drop_probability`. So a robot can miss a neighbour or
//! see one slightly out of range, and the sets are not symmetric. An obstacle's
//! closest point gets the same position noise, and its distance and normal are
//! recomputed from the noisy point (static obstacles: no delay, no loss).
//!
//! The noise of each observation comes from its own generator, keyed by the
//! scenario's seed, the step, the observer, the observed robot (or obstacle)
//! and a stream tag, and drawn in a fixed order (loss, then position x, y, then
//! velocity x, y). It therefore does not depend on the backend, on the order
//! in which anything is visited, or on which other candidates the backend
//! returned: both backends see the same noise, and reruns are bit-identical.

use nalgebra::Vector2;
use rand::Rng;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;

use crate::control::{Observation, ObstacleHit, Sensing, SensingRanges};
use crate::model::SensingErrors;

/// Stream tags: neighbours and obstacles draw from unrelated generators.
const NEIGHBOUR: u64 = 0x6e65_6967_6862_6f72;
const OBSTACLE: u64 = 0x6f62_7374_6163_6c65;

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of one observation: a hash of (seed, step, observer, observed, tag).
fn observation_rng(seed: u64, step: u64, i: u32, j: u32, tag: u64) -> Pcg64Mcg {
    let a = splitmix(seed ^ splitmix(tag));
    let b = splitmix(a ^ step);
    let c = splitmix(b ^ ((i as u64) << 32 | j as u64));
    let d = splitmix(c ^ 0xD1B5_4A32_D192_ED03);
    Pcg64Mcg::new(((c as u128) << 64 | d as u128) | 1)
}

/// The imperfect-sensing layer of one run.
#[derive(Debug, Clone)]
pub struct SensingLayer {
    errors: SensingErrors,
    ranges: SensingRanges,
    seed: u64,
    slots: usize,
    n: usize,
    ring_pos: Vec<Vector2<f64>>,
    ring_vel: Vec<Vector2<f64>>,
    /// What the backend sensed, at the widened ranges.
    pub raw: Sensing,
}

impl SensingLayer {
    /// The layer for `n` robots with these errors, cutting the sensed sets at the
    /// controller's `ranges`; `seed` is the scenario's.
    pub fn new(errors: SensingErrors, ranges: SensingRanges, seed: u64, n: usize) -> Self {
        let slots = errors.delay_steps as usize + 1;
        SensingLayer {
            errors,
            ranges,
            seed: splitmix(seed ^ 0x5345_4e53_494e_4721), // the sensing stream of the seed
            slots,
            n,
            ring_pos: vec![Vector2::zeros(); slots * n],
            ring_vel: vec![Vector2::zeros(); slots * n],
            raw: Sensing::default(),
        }
    }

    /// The delay buffers (past positions and velocities), for a checkpoint:
    /// the only state the layer keeps from step to step (its noise is keyed by
    /// the step, not drawn from a running stream).
    pub fn ring(&self) -> (&[Vector2<f64>], &[Vector2<f64>]) {
        (&self.ring_pos, &self.ring_vel)
    }

    /// Puts back the delay buffers that [`SensingLayer::ring`] gave; `false` if
    /// they are not of this layer's size.
    pub fn set_ring(&mut self, pos: Vec<Vector2<f64>>, vel: Vec<Vector2<f64>>) -> bool {
        if pos.len() != self.ring_pos.len() || vel.len() != self.ring_vel.len() {
            return false;
        }
        self.ring_pos = pos;
        self.ring_vel = vel;
        true
    }

    /// Stores the state of step `step` in the ring buffer (at step 0, in every slot).
    fn remember(&mut self, step: u64, pos: &[Vector2<f64>], vel: &[Vector2<f64>]) {
        let n = self.n;
        if step == 0 {
            for s in 0..self.slots {
                self.ring_pos[s * n..(s + 1) * n].copy_from_slice(pos);
                self.ring_vel[s * n..(s + 1) * n].copy_from_slice(vel);
            }
        } else {
            let s = (step % self.slots as u64) as usize;
            self.ring_pos[s * n..(s + 1) * n].copy_from_slice(pos);
            self.ring_vel[s * n..(s + 1) * n].copy_from_slice(vel);
        }
    }

    /// From [`SensingLayer::raw`] and the true state of step `step`, writes the
    /// true sets at the controller's ranges into `truth` and the sensed sets,
    /// with their observations, into `sensed`. Allocates nothing once the
    /// buffers have grown to the swarm's size.
    pub fn perceive(
        &mut self,
        step: u64,
        pos: &[Vector2<f64>],
        vel: &[Vector2<f64>],
        truth: &mut Sensing,
        sensed: &mut Sensing,
    ) {
        self.remember(step, pos, vel);
        // Step s - D is in slot (s - D) mod (D + 1) = (s + 1) mod (D + 1).
        let old = ((step + 1) % self.slots as u64) as usize * self.n;
        let (old_pos, old_vel) = (&self.ring_pos[old..old + self.n], &self.ring_vel[old..old + self.n]);
        let e = self.errors;
        let (r2, rb) = (self.ranges.robots * self.ranges.robots, self.ranges.obstacles);
        truth.neighbours.clear();
        truth.obstacles.clear();
        sensed.neighbours.clear();
        sensed.obstacles.clear();
        sensed.observed.clear();
        truth.observed.clear();
        // Every set is a subset of the backend's: room for that many, so that the
        // buffers stop growing as soon as the backend's do.
        let (pairs, hits) = (self.raw.neighbours.indices.len(), self.raw.obstacles.hits.len());
        for s in [&mut *truth, &mut *sensed] {
            s.neighbours.indices.reserve(pairs);
            s.obstacles.hits.reserve(hits);
        }
        sensed.observed.reserve(pairs);
        let (mut closest, mut closest_sensed) = (f64::INFINITY, f64::INFINITY);
        for (i, &p_i) in pos.iter().enumerate() {
            for &j in self.raw.neighbours.of(i) {
                let ju = j as usize;
                let d2 = (p_i - pos[ju]).norm_squared();
                if d2 <= r2 {
                    truth.neighbours.indices.push(j);
                    if ju > i {
                        closest = closest.min(d2);
                    }
                }
                let mut rng = observation_rng(self.seed, step, i as u32, j, NEIGHBOUR);
                let lost = e.drop_probability > 0.0 && rng.random::<f64>() < e.drop_probability;
                let mut q = old_pos[ju];
                if e.position_noise > 0.0 {
                    q += gaussian(&mut rng) * e.position_noise;
                }
                let mut w = old_vel[ju];
                if e.velocity_noise > 0.0 {
                    w += gaussian(&mut rng) * e.velocity_noise;
                }
                let s2 = (p_i - q).norm_squared();
                if s2 <= r2 && !lost {
                    sensed.neighbours.indices.push(j);
                    sensed.observed.push(Observation {
                        position: q,
                        velocity: w,
                    });
                    closest_sensed = closest_sensed.min(s2);
                }
            }
            truth.neighbours.end_row();
            sensed.neighbours.end_row();
            for h in self.raw.obstacles.of(i) {
                if h.distance <= rb {
                    truth.obstacles.hits.push(*h);
                }
                let noisy = if e.position_noise > 0.0 {
                    let mut rng = observation_rng(self.seed, step, i as u32, h.obstacle, OBSTACLE);
                    noisy_hit(p_i, h, gaussian(&mut rng) * e.position_noise)
                } else {
                    *h
                };
                if noisy.distance <= rb {
                    sensed.obstacles.hits.push(noisy);
                }
            }
            truth.obstacles.end_row();
            sensed.obstacles.end_row();
        }
        truth.closest_pair_sq = closest;
        sensed.closest_pair_sq = closest_sensed;
    }
}

/// Two independent standard normal draws (x, then y).
fn gaussian(rng: &mut Pcg64Mcg) -> Vector2<f64> {
    let x: f64 = rng.sample(StandardNormal);
    let y: f64 = rng.sample(StandardNormal);
    Vector2::new(x, y)
}

/// The hit as sensed when the obstacle's closest point `p - d n` is seen displaced
/// by `noise`: distance and normal from the noisy point, the sign (inside or
/// outside) kept; a noisy point on the centre keeps the true normal.
fn noisy_hit(p: Vector2<f64>, h: &ObstacleHit, noise: Vector2<f64>) -> ObstacleHit {
    let q = p - h.normal * h.distance + noise;
    let rel = p - q;
    let d = rel.norm();
    let sign = if h.distance < 0.0 { -1.0 } else { 1.0 };
    ObstacleHit {
        obstacle: h.obstacle,
        distance: sign * d,
        normal: if d > 0.0 { rel * (sign / d) } else { h.normal },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Neighbours;

    fn layer(errors: SensingErrors, n: usize) -> SensingLayer {
        SensingLayer::new(
            errors,
            SensingRanges {
                robots: 10.0,
                obstacles: 5.0,
            },
            7,
            n,
        )
    }

    #[test]
    fn perfect_settings_cut_the_widened_sets_at_the_ranges() {
        // 0 and 1 are 9 m apart (in range), 0 and 2 are 11 m (only in the widened set).
        let pos = [Vector2::new(0.0, 0.0), Vector2::new(9.0, 0.0), Vector2::new(0.0, 11.0)];
        let vel = [Vector2::new(1.0, 0.0), Vector2::new(0.0, 2.0), Vector2::zeros()];
        let mut l = layer(SensingErrors::default(), 3);
        l.raw.neighbours = Neighbours::from_rows(&[vec![1, 2], vec![0], vec![0]]);
        l.raw.obstacles.clear();
        for d in [4.0, 6.0, 1.0] {
            l.raw.obstacles.hits.push(ObstacleHit {
                obstacle: 0,
                distance: d,
                normal: Vector2::y(),
            });
            l.raw.obstacles.end_row();
        }
        let (mut t, mut s) = (Sensing::default(), Sensing::default());
        l.perceive(0, &pos, &vel, &mut t, &mut s);
        assert_eq!(t.neighbours, Neighbours::from_rows(&[vec![1], vec![0], vec![]]));
        assert_eq!(s.neighbours, t.neighbours);
        assert_eq!(t.closest_pair_sq, 81.0);
        // observations are the true states
        assert_eq!(
            s.observed,
            vec![
                Observation {
                    position: pos[1],
                    velocity: vel[1]
                },
                Observation {
                    position: pos[0],
                    velocity: vel[0]
                }
            ]
        );
        assert!(t.observed.is_empty());
        // obstacle hits at 4 and 1 m kept, 6 m cut
        assert_eq!(t.obstacles.hits.len(), 2);
        assert_eq!(s.obstacles, t.obstacles);
    }

    #[test]
    fn delay_shows_others_as_they_were_and_at_t0_before_that() {
        let e = SensingErrors {
            delay_steps: 2,
            ..Default::default()
        };
        let mut l = layer(e, 2);
        l.raw.neighbours = Neighbours::from_rows(&[vec![1], vec![0]]);
        l.raw.obstacles.clear();
        l.raw.obstacles.end_row();
        l.raw.obstacles.end_row();
        let (mut t, mut s) = (Sensing::default(), Sensing::default());
        let at = |k: f64| [Vector2::new(0.0, 0.0), Vector2::new(1.0 + k, 0.0)];
        let vel = [Vector2::zeros(); 2];
        let mut seen = Vec::new();
        for step in 0..5u64 {
            l.perceive(step, &at(step as f64), &vel, &mut t, &mut s);
            seen.push(s.observed[0].position.x);
            // robot 1 sees robot 0 (which does not move); its own position is now's
            assert_eq!(s.observed[1].position, Vector2::zeros());
        }
        // steps 0, 1, 2: t = 0's state; then step 1's, step 2's
        assert_eq!(seen, vec![1.0, 1.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn noisy_obstacle_point_gives_distance_and_normal_from_it() {
        let p = Vector2::new(0.0, 5.0);
        let h = ObstacleHit {
            obstacle: 3,
            distance: 5.0,
            normal: Vector2::y(),
        };
        // closest point (0, 0), seen at (3, 1): rel (-3, 4), distance 5, normal (-0.6, 0.8)
        let n = noisy_hit(p, &h, Vector2::new(3.0, 1.0));
        assert_eq!(n.obstacle, 3);
        assert!((n.distance - 5.0).abs() < 1e-12);
        assert!((n.normal - Vector2::new(-0.6, 0.8)).norm() < 1e-12);
        // inside (d = -1, normal +y): the point is at (0, 6); seen at (0, 6.5): still inside, 1.5 deep
        let inside = ObstacleHit {
            obstacle: 0,
            distance: -1.0,
            normal: Vector2::y(),
        };
        let n = noisy_hit(p, &inside, Vector2::new(0.0, 0.5));
        assert!((n.distance + 1.5).abs() < 1e-12);
        assert!((n.normal - Vector2::y()).norm() < 1e-12);
    }

    #[test]
    fn observation_generators_are_keyed_and_independent() {
        let mut a = observation_rng(1, 10, 2, 3, NEIGHBOUR);
        let mut b = observation_rng(1, 10, 2, 3, NEIGHBOUR);
        let x: u64 = a.random();
        assert_eq!(x, b.random::<u64>());
        for (s, st, i, j, tag) in [
            (2, 10, 2, 3, NEIGHBOUR),
            (1, 11, 2, 3, NEIGHBOUR),
            (1, 10, 3, 2, NEIGHBOUR),
            (1, 10, 2, 3, OBSTACLE),
        ] {
            assert_ne!(x, observation_rng(s, st, i, j, tag).random::<u64>());
        }
    }
}
