//! The regime of the no-contact test (the studies' no_contact_seeds test, docs/RELIABILITY.md):
//! seeded random scenarios of 4-30 robots in one or two groups (swarm-finding), 0-6
//! obstacles on the way, linear and waypoint targets, Table I gains. The generator
//! lives here so that the test and the robustness report draw the same scenarios.

use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// What varies between the guarantee test, its sweeps and the robustness report.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    /// Time step, s.
    pub dt: f64,
    /// Smallest initial centre-to-centre distance between robots, and from a robot's
    /// centre to an obstacle's surface, m (robot radius 1).
    pub spacing: f64,
    /// Multiplies `k1` (link repulsion).
    pub k1: f64,
    /// Multiplies the obstacle gain.
    pub obstacle: f64,
    /// Multiplies the target gain.
    pub target: f64,
    /// Simulated time, s.
    pub duration: f64,
}

/// The regime the paper's gains are meant for, as the no-contact test runs it.
pub const PAPER: Config = Config {
    dt: 0.01,
    spacing: 3.0,
    k1: 1.0,
    obstacle: 1.0,
    target: 1.0,
    duration: 120.0,
};

/// A point at a uniform radius in `lo..hi` and a uniform angle.
fn polar(rng: &mut Pcg64, lo: f64, hi: f64) -> (f64, f64) {
    let (r, a) = (rng.random_range(lo..hi), rng.random_range(0.0..TAU));
    (r * a.cos(), r * a.sin())
}

/// One random scenario as TOML text.
pub fn scenario_toml(seed: u64, c: &Config) -> String {
    let mut rng = Pcg64::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED);
    let n: usize = rng.random_range(4..=30);
    let mut t = String::new();
    let steps = (c.duration / c.dt).round();
    let _ = writeln!(t, "name = \"no-contact seed {seed}\"");
    let _ = writeln!(
        t,
        "duration = {}\ndt = {}\nrecord_every = {}",
        steps * c.dt,
        c.dt,
        steps * c.dt
    );
    let _ = writeln!(t, "seed = {seed}");
    // Robot groups: one, or two some way apart (swarm-finding).
    let groups = if n >= 8 && rng.random_bool(0.5) { 2 } else { 1 };
    let mut regions: Vec<((f64, f64), f64)> = Vec::new(); // (centre, bounding radius)
    let mut left = n;
    for g in 0..groups {
        let count = if g + 1 == groups {
            left
        } else {
            rng.random_range(3..=left - 3)
        };
        left -= count;
        let centre = if g == 0 {
            (0.0, 0.0)
        } else {
            polar(&mut rng, 60.0, 200.0)
        };
        // room for the robots at `spacing` with plenty of slack, so dart throwing succeeds
        let area = count as f64 * c.spacing * c.spacing * rng.random_range(3.0..12.0);
        let _ = writeln!(t, "[[robot_groups]]");
        if rng.random_bool(0.5) {
            let r = (area / PI).sqrt();
            let _ = writeln!(
                t,
                "kind = \"random_disc\"\ncenter = [{}, {}]\nradius = {r}\ncount = {count}",
                centre.0, centre.1
            );
            regions.push((centre, r));
        } else {
            let aspect: f64 = rng.random_range(0.5..2.0);
            let (hx, hy) = ((area * aspect).sqrt() / 2.0, (area / aspect).sqrt() / 2.0);
            let _ = writeln!(
                t,
                "kind = \"random_box\"\nmin = [{}, {}]\nmax = [{}, {}]\ncount = {count}",
                centre.0 - hx,
                centre.1 - hy,
                centre.0 + hx,
                centre.1 + hy
            );
            regions.push((centre, hx.hypot(hy)));
        }
        let _ = writeln!(t, "min_spacing = {}\nseed = {}", c.spacing, rng.random::<u32>());
    }
    // The target, 100-400 m away.
    let p0 = polar(&mut rng, 100.0, 400.0);
    let linear = rng.random_bool(0.5);
    // Obstacles on the way to the target, none within `spacing` of any robot's region.
    let m = rng.random_range(0..=6);
    let mut placed = 0;
    for _ in 0..200 {
        if placed == m {
            break;
        }
        let f: f64 = rng.random_range(0.15..0.85);
        let (lat, ang) = (rng.random_range(-40.0..40.0), p0.1.atan2(p0.0) + PI / 2.0);
        let centre = (f * p0.0 + lat * ang.cos(), f * p0.1 + lat * ang.sin());
        let (shape, bound) = match rng.random_range(0..3) {
            0 => {
                let r: f64 = rng.random_range(1.0..6.0);
                (
                    format!(
                        "shape = \"circle\"\ncenter = [{}, {}]\nradius = {r}",
                        centre.0, centre.1
                    ),
                    r,
                )
            }
            1 => {
                let (hx, hy): (f64, f64) = (rng.random_range(1.0..6.0), rng.random_range(1.0..6.0));
                let angle = rng.random_range(0.0..PI);
                (
                    format!(
                        "shape = \"box\"\ncenter = [{}, {}]\nhalf_extents = [{hx}, {hy}]\nangle = {angle}",
                        centre.0, centre.1
                    ),
                    hx.hypot(hy),
                )
            }
            _ => {
                // vertices on a circle at increasing angles: convex
                let k = rng.random_range(3..=6);
                let r: f64 = rng.random_range(2.0..6.0);
                let step = TAU / k as f64;
                let pts: Vec<String> = (0..k)
                    .map(|i| {
                        let a = i as f64 * step + rng.random_range(-0.25..0.25) * step;
                        format!("[{}, {}]", centre.0 + r * a.cos(), centre.1 + r * a.sin())
                    })
                    .collect();
                (format!("shape = \"polygon\"\npoints = [{}]", pts.join(", ")), r)
            }
        };
        let clear = regions
            .iter()
            .all(|&((x, y), rr)| (centre.0 - x).hypot(centre.1 - y) >= rr + bound + c.spacing);
        if clear {
            let _ = writeln!(t, "[[obstacles]]\n{shape}");
            placed += 1;
        }
    }
    let _ = writeln!(t, "[target]");
    if linear {
        let (vx, vy) = polar(&mut rng, 0.0, 0.5);
        let _ = writeln!(
            t,
            "kind = \"linear\"\np0 = [{}, {}]\nvelocity = [{vx}, {vy}]",
            p0.0, p0.1
        );
    } else {
        let mut pts = vec![p0];
        for _ in 0..rng.random_range(1..=3) {
            let last = pts[pts.len() - 1];
            let d = polar(&mut rng, 50.0, 200.0);
            pts.push((last.0 + d.0, last.1 + d.1));
        }
        let pts: Vec<String> = pts.iter().map(|p| format!("[{}, {}]", p.0, p.1)).collect();
        let _ = writeln!(
            t,
            "kind = \"waypoints\"\npoints = [{}]\nspeed = {}\nloop = {}",
            pts.join(", "),
            rng.random_range(0.2..1.0),
            rng.random_bool(0.5)
        );
    }
    let _ = writeln!(
        t,
        "[params.link]\nk1 = {}\n[params.obstacle]\ngain = {}\n[params.target]\ngain = {}",
        50.0 * c.k1,
        100.0 * c.obstacle,
        1.6 * c.target
    );
    t
}
