//! [`OlfatiSaber`], the controller, and the β-agents of the obstacles.

use nalgebra::Vector2;

use super::functions::{bump, phi_alpha, phi_beta, sigma_1_vec, sigma_norm_of};
use crate::control::{Controller, ObstacleHit, SensingRanges, Snapshot};
use crate::model::OlfatiSaberParams;

/// What the β-agent of an obstacle needs to know of the obstacle's shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BetaObstacle {
    /// A disc of this radius, m: `p̂ = μ P p_i`, `μ = R/‖q_i − y‖`.
    Circle {
        /// m.
        radius: f64,
    },
    /// A box or a convex polygon: the wall (half-plane) at the closest surface
    /// point, `p̂ = P p_i`.
    Wall,
}

/// The β-agent of one obstacle seen from a robot at `q` moving at `p`:
/// its position `q̂` (the closest surface point) and velocity `p̂`.
pub fn beta_agent(
    q: Vector2<f64>,
    p: Vector2<f64>,
    hit: &ObstacleHit,
    shape: BetaObstacle,
) -> (Vector2<f64>, Vector2<f64>) {
    let a = hit.normal;
    let q_hat = q - a * hit.distance;
    let projected = p - a * a.dot(&p);
    let p_hat = match shape {
        BetaObstacle::Circle { radius } => {
            let centre_distance = radius + hit.distance;
            let mu = if centre_distance > 0.0 {
                radius / centre_distance
            } else {
                1.0
            };
            projected * mu
        }
        BetaObstacle::Wall => projected,
    };
    (q_hat, p_hat)
}

/// Olfati-Saber's Algorithm 3 as a [`Controller`] (`[controller] kind = "olfati_saber"`).
#[derive(Debug, Clone)]
pub struct OlfatiSaber {
    params: OlfatiSaberParams,
    obstacles: Vec<BetaObstacle>,
    r_alpha: f64,
    d_alpha: f64,
    d_beta: f64,
}

impl OlfatiSaber {
    /// The controller with these parameters; `obstacles[k]` is the shape of
    /// obstacle k as the sensing numbers them (an obstacle beyond the list is
    /// taken as a wall).
    pub fn new(params: OlfatiSaberParams, obstacles: Vec<BetaObstacle>) -> Self {
        let e = params.epsilon;
        OlfatiSaber {
            params,
            obstacles,
            r_alpha: sigma_norm_of(params.r * params.r, e),
            d_alpha: sigma_norm_of(params.d * params.d, e),
            d_beta: sigma_norm_of(params.d_obstacle * params.d_obstacle, e),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &OlfatiSaberParams {
        &self.params
    }

    /// `rα = ‖r‖σ`, `dα = ‖d‖σ` and `dβ = ‖d'‖σ`.
    pub fn sigma_ranges(&self) -> (f64, f64, f64) {
        (self.r_alpha, self.d_alpha, self.d_beta)
    }

    /// `u_i` of robot `i`.
    pub fn force(&self, snap: &Snapshot, i: usize) -> Vector2<f64> {
        let p = &self.params;
        let e = p.epsilon;
        let (q_i, p_i) = (snap.positions[i], snap.velocities[i]);
        let mut gradient = Vector2::zeros();
        let mut consensus = Vector2::zeros();
        let r_sq = p.r * p.r;
        // What robot i senses of its neighbours: their true states, or its own
        // (noisy, delayed) observations when sensing is imperfect.
        let observed = &snap.sensing.observed;
        let start = snap.sensing.neighbours.offsets[i] as usize;
        for (k, &j) in snap.sensing.neighbours.of(i).iter().enumerate() {
            let j = j as usize;
            let (q_j, p_j) = match observed.get(start + k) {
                Some(o) => (o.position, o.velocity),
                None => (snap.positions[j], snap.velocities[j]),
            };
            let z = q_j - q_i;
            let norm_sq = z.norm_squared();
            if j == i || norm_sq >= r_sq {
                continue;
            }
            let k = (1.0 + e * norm_sq).sqrt();
            let s = (k - 1.0) / e;
            gradient += z / k * phi_alpha(s, self.r_alpha, self.d_alpha, p.h_alpha, p.a, p.b);
            consensus += (p_j - p_i) * bump(s / self.r_alpha, p.h_alpha);
        }
        let mut beta_gradient = Vector2::zeros();
        let mut beta_consensus = Vector2::zeros();
        let r_obstacle_sq = p.r_obstacle * p.r_obstacle;
        for hit in snap.sensing.obstacles.of(i) {
            let shape = self
                .obstacles
                .get(hit.obstacle as usize)
                .copied()
                .unwrap_or(BetaObstacle::Wall);
            let (q_hat, p_hat) = beta_agent(q_i, p_i, hit, shape);
            let z = q_hat - q_i;
            let norm_sq = z.norm_squared();
            if norm_sq >= r_obstacle_sq {
                continue;
            }
            let k = (1.0 + e * norm_sq).sqrt();
            let s = (k - 1.0) / e;
            beta_gradient += z / k * phi_beta(s, self.d_beta, p.h_beta);
            beta_consensus += (p_hat - p_i) * bump(s / self.d_beta, p.h_beta);
        }
        let target = &snap.target;
        gradient * p.c1_alpha + consensus * p.c2_alpha + beta_gradient * p.c1_beta + beta_consensus * p.c2_beta
            - sigma_1_vec(q_i - target.position) * p.c1_gamma
            - (p_i - target.velocity) * p.c2_gamma
    }
}

impl Controller for OlfatiSaber {
    fn name(&self) -> &str {
        "olfati_saber"
    }

    /// `(r, r')`.
    fn ranges(&self) -> SensingRanges {
        SensingRanges {
            robots: self.params.r,
            obstacles: self.params.r_obstacle,
        }
    }

    /// `d`.
    fn desired_distance(&self) -> Option<f64> {
        Some(self.params.d)
    }

    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        for (i, u) in out.iter_mut().enumerate() {
            *u = self.force(snap, i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{Neighbours, ObstacleHits, Sensing, TargetState};

    fn hit(obstacle: u32, distance: f64, normal: Vector2<f64>) -> ObstacleHit {
        ObstacleHit {
            obstacle,
            distance,
            normal,
        }
    }

    #[test]
    fn beta_agent_of_a_circle_by_hand() {
        // centre y = (0, 0), R = 2, robot at q = (3, 4): ‖q − y‖ = 5, distance 3, a = (0.6, 0.8)
        // μ = 2/5 = 0.4; q̂ = 0.4 (3, 4) + 0.6 (0, 0) = (1.2, 1.6)
        // p = (1, 0): a·p = 0.6, P p = (1, 0) − 0.6 (0.6, 0.8) = (0.64, −0.48), p̂ = 0.4 P p = (0.256, −0.192)
        let h = hit(0, 3.0, Vector2::new(0.6, 0.8));
        let (q_hat, p_hat) = beta_agent(
            Vector2::new(3.0, 4.0),
            Vector2::new(1.0, 0.0),
            &h,
            BetaObstacle::Circle { radius: 2.0 },
        );
        assert!((q_hat - Vector2::new(1.2, 1.6)).norm() < 1e-12, "{q_hat}");
        assert!((p_hat - Vector2::new(0.256, -0.192)).norm() < 1e-12, "{p_hat}");
        // p̂ is tangential: p̂ · a = 0
        assert!(p_hat.dot(&h.normal).abs() < 1e-15);
        // at the centre (distance = −R) μ would divide by zero: μ = 1
        let (_, p_hat) = beta_agent(
            Vector2::zeros(),
            Vector2::new(1.0, 0.0),
            &hit(0, -2.0, Vector2::new(0.0, 1.0)),
            BetaObstacle::Circle { radius: 2.0 },
        );
        assert_eq!(p_hat, Vector2::new(1.0, 0.0));
    }

    #[test]
    fn beta_agent_of_a_box_by_hand() {
        // box centred at the origin, half extents (2, 1); robot at q = (1, 4): closest point (1, 1),
        // distance 3, outward normal a = (0, 1); p = (0.5, −2): P p = (0.5, 0), no μ for a wall
        let (q_hat, p_hat) = beta_agent(
            Vector2::new(1.0, 4.0),
            Vector2::new(0.5, -2.0),
            &hit(0, 3.0, Vector2::new(0.0, 1.0)),
            BetaObstacle::Wall,
        );
        assert!((q_hat - Vector2::new(1.0, 1.0)).norm() < 1e-12);
        assert!((p_hat - Vector2::new(0.5, 0.0)).norm() < 1e-12);
        // a slanted wall, a = (0.6, 0.8), p = (1, 0): P p = (0.64, −0.48) (not scaled)
        let (_, p_hat) = beta_agent(
            Vector2::new(3.0, 4.0),
            Vector2::new(1.0, 0.0),
            &hit(0, 3.0, Vector2::new(0.6, 0.8)),
            BetaObstacle::Wall,
        );
        assert!((p_hat - Vector2::new(0.64, -0.48)).norm() < 1e-12);
    }

    /// Parameters whose σ-norms come out round: ε = 0.1, d = d' = sqrt(80)
    /// (‖d‖σ = (sqrt(1 + 8) − 1)/0.1 = 20), r = sqrt(150) (rα = (sqrt(16) − 1)/0.1 = 30),
    /// a = 1, b = 4 (c = 0.75).
    fn round_params() -> OlfatiSaberParams {
        OlfatiSaberParams {
            epsilon: 0.1,
            a: 1.0,
            b: 4.0,
            h_alpha: 0.9,
            h_beta: 0.9,
            d: 80f64.sqrt(),
            r: 150f64.sqrt(),
            d_obstacle: 80f64.sqrt(),
            r_obstacle: 10.0,
            c1_alpha: 1.0,
            c2_alpha: 2.0,
            c1_beta: 3.0,
            c2_beta: 0.5,
            c1_gamma: 1.5,
            c2_gamma: 0.25,
        }
    }

    #[test]
    fn sigma_ranges_of_the_round_parameters() {
        let c = OlfatiSaber::new(round_params(), vec![]);
        let (ra, da, db) = c.sigma_ranges();
        assert!((ra - 30.0).abs() < 1e-12 && (da - 20.0).abs() < 1e-12 && (db - 20.0).abs() < 1e-12);
        assert_eq!(
            c.ranges(),
            SensingRanges {
                robots: 150f64.sqrt(),
                obstacles: 10.0
            }
        );
        assert_eq!(c.desired_distance(), Some(80f64.sqrt()));
        assert_eq!(c.name(), "olfati_saber");
    }

    #[test]
    fn u_i_of_a_small_configuration_by_hand() {
        // Robot 0 at q0 = (0, 0), p0 = (1, 0). Robot 1 at q1 = (4, 16/3), p1 = (0, 1):
        // ‖z‖ = 20/3, ‖z‖² = 400/9, k = sqrt(1 + 40/9) = 7/3, s = (7/3 − 1)/0.1 = 40/3,
        // n01 = z/k = (12/7, 16/7); s/rα = 4/9 < 0.9: a01 = 1;
        // φα(40/3) = φ(40/3 − 20 = −20/3) = (5 σ1(−20/3 + 0.75) − 3)/2, σ1(−71/12) = −71/sqrt(5185).
        // Robot 2 at (13, 0) is listed (as a wider sensing would) but 13 > r = 12.25: not in N_0.
        // Obstacle 0, a circle of R = 2 centred at (0, −26/3): distance 20/3, normal (0, 1);
        // q̂ = (0, −20/3), z = (0, −20/3): s = 40/3, n̂ = (0, −20/7); s/dβ = 2/3 < 0.9: b = 1;
        // φβ(40/3) = σ1(−20/3) − 1 = −20/sqrt(409) − 1;
        // μ = 2/(2 + 20/3) = 3/13, P p0 = (1, 0) (p0 ⟂ a), p̂ = (3/13, 0).
        // Obstacle 1 (a wall) at distance 11 > r' = 10: not seen.
        // Target at q_r = (−2.4, 0), p_r = (0.5, 0.5): q0 − q_r = (2.4, 0), σ1 = (2.4/2.6, 0) = (12/13, 0).
        let pos = [
            Vector2::new(0.0, 0.0),
            Vector2::new(4.0, 16.0 / 3.0),
            Vector2::new(13.0, 0.0),
        ];
        let vel = [Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0), Vector2::zeros()];
        let mut obstacles = ObstacleHits::default();
        obstacles.clear();
        obstacles.hits.push(hit(0, 20.0 / 3.0, Vector2::new(0.0, 1.0)));
        obstacles.hits.push(hit(1, 11.0, Vector2::new(1.0, 0.0)));
        obstacles.end_row();
        obstacles.end_row();
        obstacles.end_row();
        let sensing = Sensing {
            neighbours: Neighbours::from_rows(&[vec![1, 2], vec![0], vec![0]]),
            obstacles,
            closest_pair_sq: 400.0 / 9.0,
            observed: Vec::new(),
        };
        let snap = Snapshot {
            t: 0.0,
            positions: &pos,
            velocities: &vel,
            target: TargetState {
                position: Vector2::new(-2.4, 0.0),
                velocity: Vector2::new(0.5, 0.5),
            },
            sensing: &sensing,
            members: &[false; 3],
        };
        let mut c = OlfatiSaber::new(
            round_params(),
            vec![BetaObstacle::Circle { radius: 2.0 }, BetaObstacle::Wall],
        );
        let mut u = [Vector2::zeros(); 3];
        c.forces(&snap, &mut u);

        let phi_a = (5.0 * (-71.0 / 5185f64.sqrt()) - 3.0) / 2.0; // −3.965040...
        let phi_b = -20.0 / 409f64.sqrt() - 1.0; // −1.988936...
        let alpha = Vector2::new(12.0 / 7.0, 16.0 / 7.0) * (1.0 * phi_a) + (vel[1] - vel[0]) * 2.0;
        let beta = Vector2::new(0.0, -20.0 / 7.0) * (3.0 * phi_b) + (Vector2::new(3.0 / 13.0, 0.0) - vel[0]) * 0.5;
        let gamma = -Vector2::new(12.0 / 13.0, 0.0) * 1.5 - (vel[0] - Vector2::new(0.5, 0.5)) * 0.25;
        let expect = alpha + beta + gamma;
        // = (−6.797211 − 2 − 0.384615 − 1.384615 − 0.125, −9.062949 + 2 + 17.048026 + 0.125)
        assert!((u[0] - expect).norm() < 1e-12, "u0 = {}, by hand {expect}", u[0]);
        assert!((u[0] - Vector2::new(-10.691_442, 10.110_077)).norm() < 1e-5, "{}", u[0]);
        // robot 1 sees robot 0 only: the opposite gradient, the opposite consensus
        let gamma_1 = -sigma_1_vec(pos[1] - Vector2::new(-2.4, 0.0)) * 1.5 - (vel[1] - Vector2::new(0.5, 0.5)) * 0.25;
        let expect_1 = -Vector2::new(12.0 / 7.0, 16.0 / 7.0) * phi_a + (vel[0] - vel[1]) * 2.0 + gamma_1;
        assert!((u[1] - expect_1).norm() < 1e-12, "u1 = {}, by hand {expect_1}", u[1]);
        // robot 2 has robot 0 listed but beyond r: only the γ term
        let gamma_2 = -sigma_1_vec(pos[2] - Vector2::new(-2.4, 0.0)) * 1.5 - (vel[2] - Vector2::new(0.5, 0.5)) * 0.25;
        assert_eq!(u[2], gamma_2);
    }
}
