//! Olfati-Saber (2006) flocking, Algorithm 3: α-agents (the robots), β-agents
//! (their projections on the obstacles) and a γ-agent (the target), as
//! docs/MODEL.md, "Olfati-Saber", gives them.
//!
//! R. Olfati-Saber, "Flocking for multi-agent dynamic systems: algorithms and
//! theory", IEEE Transactions on Automatic Control 51(3), 2006.
//!
//! This controller is written only against the public extension points
//! ([`Controller`](crate::control::Controller), [`Snapshot`](crate::control::Snapshot), [`Sensing`](crate::control::Sensing),
//! [`ObstacleHit`](crate::control::ObstacleHit), [`SensingRanges`](crate::control::SensingRanges)), as a controller in a user's own crate
//! would be. For each robot i, with `q` positions and `p` velocities:
//!
//! ```text
//! u_i = c1α Σ_{j ∈ N_i} φα(‖q_j − q_i‖σ) n_ij + c2α Σ_{j ∈ N_i} a_ij (p_j − p_i)
//!     + c1β Σ_{k ∈ N_i^β} φβ(‖q̂_ik − q_i‖σ) n̂_ik + c2β Σ_{k ∈ N_i^β} b_ik (p̂_ik − p_i)
//!     − c1γ σ1(q_i − q_r) − c2γ (p_i − p_r)
//! ```
//!
//! - `N_i = { j ≠ i : ‖q_j − q_i‖ < r }`, `n_ij = σε(q_j − q_i)`,
//!   `a_ij = ρh_α(‖q_j − q_i‖σ / rα)`;
//! - the β-agent of obstacle k is at `q̂_ik`, the closest point of its surface,
//!   `q̂_ik = q_i − distance · normal` from the sensed [`ObstacleHit`](crate::control::ObstacleHit) (its normal
//!   points from the surface to the robot); `n̂_ik = σε(q̂_ik − q_i)`,
//!   `b_ik = ρh_β(‖q̂_ik − q_i‖σ / dβ)`, `N_i^β = { k : ‖q̂_ik − q_i‖ < r' }`;
//! - its velocity: for a circle of radius R, `p̂ = μ P p_i` with `P = I − a aᵀ`,
//!   `a` the hit's normal (`(q_i − y)/‖q_i − y‖`) and `μ = R/‖q_i − y‖ = R/(R + distance)`;
//!   for a box or a polygon, the wall at the closest point: `p̂ = P p_i`;
//! - `(q_r, p_r)` is the target's position and velocity.
//!
//! `u_i` is a force (acceleration `u_i / m`, as for the paper's controller).
//! The membership flags are not used. Coincident robots and a centre on a
//! surface give finite forces (`σε(0) = 0`). A centre inside an obstacle (never
//! in a contact-free run) gets the formulas as they are, with `‖q̂ − q_i‖ =
//! |distance|`; at the exact centre of a circle, where `μ` divides by zero,
//! `μ = 1`.

mod controller;
mod functions;

pub use controller::{BetaObstacle, OlfatiSaber, beta_agent};
pub use functions::{bump, phi, phi_alpha, phi_beta, sigma_1, sigma_1_vec, sigma_epsilon, sigma_norm, sigma_norm_of};
