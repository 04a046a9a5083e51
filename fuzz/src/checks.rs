//! What the fuzz targets assert, shared with the regression tests
//! (`tests/fuzz_regressions.rs` replays `tests/fuzz_corpus/` through these).
//!
//! - [`scenario`]: `Scenario::from_toml` on arbitrary bytes (as UTF-8) never
//!   panics; it accepts a valid scenario or returns located input errors.
//! - [`controller`]: `swarmfind::control::forces` on an arbitrary finite
//!   snapshot within the bounds below returns finite forces.
//!
//! Bounds of the controller input: up to 32 robots; positions within 1e6 m and
//! velocities within 1e4 m/s of the origin (coincident robots and distances of
//! exactly r0, r_alpha and r_beta included); ranges and offsets from 1e-3 to 1e4
//! m (r0 < r_alpha); gains and dampings 0 or from 1e-3 to 1e4; any neighbour
//! sets (not necessarily symmetric), any membership flags, up to 3 obstacle hits
//! per robot at surface distances from -10 m (inside) to 2 r_beta.
#![allow(dead_code)]

use nalgebra::Vector2;
use swarmfind::Error;
use swarmfind::control::TargetState;
use swarmfind::control::dang_horn::forces;
use swarmfind::control::{Neighbours, ObstacleHit, ObstacleHits, Sensing, Snapshot};
use swarmfind::model::{FarField, LinkParams, ObstacleParams, Params, TargetParams, VapParams};
use swarmfind::scenario::Scenario;

/// Parses and validates `data` as a scenario; panics if anything is amiss.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Scenario::from_toml(text, "fuzz.toml") {
        Ok(s) => {
            assert!((2..=swarmfind::scenario::MAX_ROBOTS).contains(&s.robots.len()));
            assert!(s.dt.is_finite() && s.dt > 0.0 && s.steps() >= 1);
            assert!(s.substeps >= 1 && s.record_stride() >= 1);
            for r in &s.robots {
                assert!(r.position.iter().chain(r.velocity.iter()).all(|x| x.is_finite()));
                assert!(r.mass > 0.0 && r.radius > 0.0);
            }
            let _ = swarmfind::scenario::stability_bound::analyse(&s);
        }
        Err(Error::Input(errors)) => {
            assert!(!errors.0.is_empty());
            let lines = text.lines().count() + 1;
            for e in &errors.0 {
                assert!(e.line >= 1 && e.line <= lines, "line {} of {lines}: {e}", e.line);
                assert!(e.column >= 1, "{e}");
                assert!(!e.field.is_empty() && !e.message.is_empty(), "{e}");
                assert_eq!(e.file, "fuzz.toml");
            }
            assert_eq!(Error::Input(errors).exit_code(), 2);
        }
        Err(other) => panic!("from_toml returned a non-input error: {other}"),
    }
}

/// Reads numbers out of the fuzzer's bytes (zeros once they run out).
struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }

    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    fn unit(&mut self) -> f64 {
        self.u32() as f64 / u32::MAX as f64
    }

    /// Log-uniform in `[lo, hi]`.
    fn scale(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp().clamp(lo, hi)
    }

    /// 0, or log-uniform in `[1e-3, 1e4]`.
    fn gain(&mut self) -> f64 {
        if self.u8().is_multiple_of(4) {
            0.0
        } else {
            self.scale(1e-3, 1e4)
        }
    }

    /// In `[-max, max]`, with the ends and 0 often.
    fn signed(&mut self, max: f64) -> f64 {
        match self.u8() % 8 {
            0 => 0.0,
            1 => max,
            2 => -max,
            _ => max * (2.0 * self.unit() - 1.0),
        }
    }

    fn vec(&mut self, max: f64) -> Vector2<f64> {
        Vector2::new(self.signed(max), self.signed(max))
    }
}

fn params(b: &mut Bytes) -> Params {
    let r0 = b.scale(1e-3, 1e4);
    Params {
        vap: VapParams {
            range: b.scale(1e-3, 1e4),
            gain: b.gain(),
            damping: b.gain(),
            far_field: if b.u8().is_multiple_of(2) {
                FarField::Continuous
            } else {
                FarField::Printed
            },
        },
        link: LinkParams {
            desired_distance: r0,
            range: r0 + b.scale(1e-3, 1e4),
            k1: b.gain(),
            k2: b.scale(1e-3, 1e4),
            k3: b.gain(),
            damping: b.gain(),
        },
        obstacle: ObstacleParams {
            range: b.scale(1e-3, 1e4),
            gain: b.gain(),
            offset: b.scale(1e-3, 1e4),
            damping: b.gain(),
        },
        target: TargetParams {
            range: b.scale(1e-3, 1e4),
            gain: b.gain(),
            damping: b.gain(),
        },
    }
}

/// Builds a snapshot and parameters from `data`, runs the controller, and
/// panics unless every force is finite.
pub fn controller(data: &[u8]) {
    let mut b = Bytes { data, at: 0 };
    let p = params(&mut b);
    let n = 1 + (b.u8() % 32) as usize;
    let mut pos: Vec<Vector2<f64>> = Vec::with_capacity(n);
    for i in 0..n {
        let sel = b.u8();
        let p_i = match (sel % 6, i) {
            (0, 1..) => pos[b.u8() as usize % i], // coincident with an earlier robot
            (1, 1..) => pos[b.u8() as usize % i] + Vector2::new(p.link.desired_distance, 0.0),
            (2, 1..) => pos[b.u8() as usize % i] + Vector2::new(0.0, p.link.range),
            _ => b.vec(1e6),
        };
        pos.push(p_i);
    }
    let vel: Vec<Vector2<f64>> = (0..n).map(|_| b.vec(1e4)).collect();
    let mut neighbours = Neighbours::default();
    neighbours.clear();
    for i in 0..n {
        let mask = b.u32();
        for j in 0..n {
            if j != i && (mask >> j) & 1 == 1 {
                neighbours.indices.push(j as u32);
            }
        }
        neighbours.end_row();
    }
    let mut obstacles = ObstacleHits::default();
    obstacles.clear();
    for _ in 0..n {
        let count = b.u8() % 4;
        let start = obstacles.hits.len();
        for _ in 0..count {
            let obstacle = b.u8() as u32;
            let r_beta = p.obstacle.range;
            let distance = match b.u8() % 5 {
                0 => 0.0,
                1 => r_beta,
                2 => -10.0 * b.unit(),
                _ => 2.0 * r_beta * b.unit(),
            };
            let a = b.unit() * std::f64::consts::TAU;
            obstacles.hits.push(ObstacleHit {
                obstacle,
                distance,
                normal: Vector2::new(a.cos(), a.sin()),
            });
        }
        obstacles.hits[start..].sort_by_key(|h| h.obstacle);
        obstacles.end_row();
    }
    let member_bits = b.u32();
    let members: Vec<bool> = (0..n).map(|i| (member_bits >> i) & 1 == 1).collect();
    let target = TargetState {
        position: b.vec(1e6),
        velocity: b.vec(1e4),
    };
    let sensing = Sensing {
        neighbours,
        obstacles,
        closest_pair_sq: f64::INFINITY,
        observed: Vec::new(),
    };
    let snap = Snapshot {
        t: 0.0,
        positions: &pos,
        velocities: &vel,
        target,
        sensing: &sensing,
        members: &members,
    };
    let mut out = vec![Vector2::zeros(); n];
    forces(&p, &snap, &mut out);
    for (i, u) in out.iter().enumerate() {
        assert!(
            u.iter().all(|c| c.is_finite()),
            "robot {i}: non-finite force {u} at p = {}, v = {}, params {p:?}",
            pos[i],
            vel[i]
        );
    }
}
