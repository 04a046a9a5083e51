//! Unicycle robots in the loop (`[robot] model = "unicycle"`; docs/MODEL.md, "Wheeled robots"):
//! what the controller sees of them, their hand points, and how its forces
//! become their forward forces and torques.
//!
//! The backends simulate bodies: their positions are the robots' centres, which
//! collide, and the metrics and output files use them. The controller and the
//! membership rule see the **hand points** instead, `p + L e` with velocity
//! `ṗ + L ω e⊥` (a point mass has `L = 0`: its hand point is its centre). So
//! that the hand points' sets can be cut from the backend's, the backend senses
//! with its ranges widened by `2 L_max` (robots) and `L_max` (obstacles): two
//! hand points within `r` have centres within `r + 2 L_max`, and an obstacle
//! within `r'` of a hand point is within `r' + L_max` of its centre. From those
//! sets the layer makes
//! - the **true** sets at the controller's ranges, from the centres (what the
//!   metrics and the observers see, as for point masses), and
//! - the **hand** sets: neighbours whose hand points are within range of each
//!   other's, and the obstacles seen from each hand point (distance and normal
//!   recomputed at the hand point), which membership and the controller act on
//!   (through the imperfect-sensing layer first, if the scenario has one).

use nalgebra::Vector2;

use crate::backend::Backend;
use crate::backend::sensing::obstacle_hit;
use crate::control::{Sensing, SensingRanges};
use crate::model::actuation::Actuation;
use crate::model::unicycle::{self, Unicycle};
use crate::scenario::{Obstacle, Scenario};

/// The hand-point layer of a run with unicycle robots.
#[derive(Debug, Clone)]
pub struct HandLayer {
    /// Each robot's model (`None`: a point mass).
    models: Vec<Option<Unicycle>>,
    mass: Vec<f64>,
    /// The ranges of the hand sets (the controller's, widened for imperfect sensing).
    ranges: SensingRanges,
    /// The controller's ranges (the true sets).
    truth: SensingRanges,
    /// Hand points and their velocities now.
    pub pos: Vec<Vector2<f64>>,
    /// The hand points' velocities now.
    pub vel: Vec<Vector2<f64>>,
    /// What the backend sensed, at the widened ranges.
    pub raw: Sensing,
    /// Torques of the last [`HandLayer::command`], N m.
    pub torques: Vec<f64>,
}

impl HandLayer {
    /// The layer of `scenario` (`None` without unicycles), for a controller that
    /// senses with `ranges`.
    pub fn new(scenario: &Scenario, ranges: SensingRanges) -> Option<Self> {
        if !scenario.has_unicycles() {
            return None;
        }
        let n = scenario.robots.len();
        Some(HandLayer {
            models: scenario.robots.iter().map(|r| r.unicycle).collect(),
            mass: scenario.robots.iter().map(|r| r.mass).collect(),
            ranges: scenario.widen_for_sensing(ranges),
            truth: ranges,
            pos: vec![Vector2::zeros(); n],
            vel: vec![Vector2::zeros(); n],
            raw: Sensing::default(),
            torques: vec![0.0; n],
        })
    }

    /// From [`HandLayer::raw`] and the bodies' state, computes the hand points and
    /// writes the true sets (centres, controller's ranges) into `truth` and the
    /// hand sets into `hand`.
    pub fn perceive(&mut self, b: &dyn Backend, obstacles: &[Obstacle], truth: &mut Sensing, hand: &mut Sensing) {
        let (pos, vel, dir, omega) = (b.positions(), b.velocities(), b.headings(), b.turn_rates());
        for i in 0..pos.len() {
            (self.pos[i], self.vel[i]) = match self.models[i] {
                Some(u) => (
                    unicycle::hand_point(pos[i], dir[i], u.handle),
                    unicycle::hand_velocity(vel[i], dir[i], omega[i], u.handle),
                ),
                None => (pos[i], vel[i]),
            };
        }
        let (rt2, rtb) = (self.truth.robots * self.truth.robots, self.truth.obstacles);
        let (rh2, rhb) = (self.ranges.robots * self.ranges.robots, self.ranges.obstacles);
        for s in [&mut *truth, &mut *hand] {
            s.neighbours.clear();
            s.obstacles.clear();
            s.observed.clear();
        }
        let (mut closest, mut closest_hand) = (f64::INFINITY, f64::INFINITY);
        for i in 0..pos.len() {
            for &j in self.raw.neighbours.of(i) {
                let ju = j as usize;
                let d2 = (pos[i] - pos[ju]).norm_squared();
                if d2 <= rt2 {
                    truth.neighbours.indices.push(j);
                    if ju > i {
                        closest = closest.min(d2);
                    }
                }
                let h2 = (self.pos[i] - self.pos[ju]).norm_squared();
                if h2 <= rh2 {
                    hand.neighbours.indices.push(j);
                    if ju > i {
                        closest_hand = closest_hand.min(h2);
                    }
                }
            }
            truth.neighbours.end_row();
            hand.neighbours.end_row();
            for h in self.raw.obstacles.of(i) {
                if h.distance <= rtb {
                    truth.obstacles.hits.push(*h);
                }
                let k = h.obstacle as usize;
                if self.models[i].is_none() {
                    if h.distance <= rhb {
                        hand.obstacles.hits.push(*h);
                    }
                } else if let Some(hit) = obstacle_hit(&obstacles[k], k, self.pos[i], rhb) {
                    hand.obstacles.hits.push(hit);
                }
            }
            truth.obstacles.end_row();
            hand.obstacles.end_row();
        }
        truth.closest_pair_sq = closest;
        hand.closest_pair_sq = closest_hand;
    }

    /// Turns the controller's forces on the hand points into what the bodies
    /// apply: for a unicycle, the forward force `F` along its heading `e` (written
    /// back into `forces` as the world-frame force `F e`) and the torque `τ`
    /// ([`unicycle::command`], with the actuator limits); a failed unicycle
    /// applies neither. Point masses keep their forces (already limited) and no torque.
    pub fn command(
        &mut self,
        forces: &mut [Vector2<f64>],
        b: &dyn Backend,
        failed: &[bool],
        actuation: &Actuation,
        dt: f64,
    ) {
        let (vel, dir, omega) = (b.velocities(), b.headings(), b.turn_rates());
        let limits = actuation.unicycle_limits();
        for (i, f) in forces.iter_mut().enumerate() {
            let Some(u) = self.models[i] else {
                self.torques[i] = 0.0;
                continue;
            };
            if failed[i] {
                *f = Vector2::zeros();
                self.torques[i] = 0.0;
                continue;
            }
            let e = dir[i];
            let v = vel[i].x * e.x + vel[i].y * e.y;
            let (force, torque) = unicycle::command(*f, e, v, omega[i], &u, self.mass[i], &limits, dt);
            *f = e * force;
            self.torques[i] = torque;
        }
    }

    /// Whether robot `i` is a unicycle.
    pub fn is_unicycle(&self, i: usize) -> bool {
        self.models[i].is_some()
    }
}
