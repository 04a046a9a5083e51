//! `my-swarmfind`: the `swarmfind` command line with a controller, a force
//! term, a membership rule, a metric and an output sink of this crate's own,
//! registered by name.
//!
//! - the controller `spring_flock`: each robot is held to the target by a
//!   damped spring and to its neighbours by springs of rest length `spacing`,
//!   and pushed off obstacles closer than `clearance`; its parameters are
//!   `[params.spring_flock]`;
//! - the force term `wind`: a uniform force on every robot, `[params.wind]
//!   force = [fx, fy]`, which any scenario adds to its controller (the paper's
//!   too) with `[controller] terms = ["wind"]`;
//! - the membership rule `linked`: a robot is a member when it has a neighbour;
//! - the metric `spread`: the RMS distance of the robots from their centroid
//!   at the last state, m; a field of `summary.json` and a column of `sweep.csv`;
//! - the output sink `xyz`: `record_format = "xyz"` (or `--record-format xyz`)
//!   writes the trajectory as one extended-XYZ file, `run.xyz`, which OVITO,
//!   VMD and ASE open: a frame per recorded instant, a line per robot, members
//!   as species `M` and free robots as `F`.
//!
//! ```sh
//! cargo run --release -p my-swarmfind --example my-swarmfind -- run examples/my-swarmfind/scenarios/flock.toml --backend ideal
//! cargo run --release -p my-swarmfind --example my-swarmfind -- sweep examples/my-swarmfind/scenarios/sweep.toml --backend ideal --out out/my-sweep
//! ```

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use nalgebra::Vector2;
use serde::Deserialize;
use swarmfind::control::membership::MembershipRule;
use swarmfind::control::{Controller, ForceTerm, Neighbours, SensingRanges, Snapshot};
use swarmfind::record::atomic::AtomicFile;
use swarmfind::record::{End, MetricObserver, Observer, View};
use swarmfind::registry::{ParamTable, Registry};
use swarmfind::scenario::Scenario;

/// `[params.spring_flock]`, every key with its default.
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct SpringFlock {
    /// Spring to the target, N/m.
    target_gain: f64,
    /// Damping against the velocity relative to the target's, N s/m.
    damping: f64,
    /// Spring between neighbours, N/m.
    spring: f64,
    /// The neighbours' rest distance, m.
    spacing: f64,
    /// How far a robot senses neighbours, m.
    range: f64,
    /// Obstacles closer than this push a robot off, m.
    clearance: f64,
    /// The push's gain, N/m.
    obstacle_gain: f64,
}

impl Default for SpringFlock {
    fn default() -> Self {
        SpringFlock {
            target_gain: 0.01,
            damping: 0.5,
            spring: 0.2,
            spacing: 15.0,
            range: 25.0,
            clearance: 10.0,
            obstacle_gain: 2.0,
        }
    }
}

impl ParamTable for SpringFlock {
    fn check(&self) -> Vec<(String, String)> {
        let mut bad = Vec::new();
        for (key, x) in [
            ("target_gain", self.target_gain),
            ("damping", self.damping),
            ("spring", self.spring),
            ("obstacle_gain", self.obstacle_gain),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                bad.push((key.to_string(), format!("must be zero or positive, got {x}")));
            }
        }
        for (key, x) in [
            ("spacing", self.spacing),
            ("range", self.range),
            ("clearance", self.clearance),
        ] {
            if !(x.is_finite() && x > 0.0) {
                bad.push((key.to_string(), format!("must be positive, got {x}")));
            }
        }
        if self.spacing >= self.range {
            bad.push((
                "spacing".into(),
                format!("spacing {} must be below the range {}", self.spacing, self.range),
            ));
        }
        bad
    }

    fn warnings(&self) -> Vec<(String, String)> {
        match self.target_gain == 0.0 {
            true => vec![("target_gain".into(), "= 0: the flock does not follow the target".into())],
            false => Vec::new(),
        }
    }
}

impl Controller for SpringFlock {
    fn name(&self) -> &str {
        "spring_flock"
    }

    fn ranges(&self) -> SensingRanges {
        SensingRanges {
            robots: self.range,
            obstacles: self.clearance,
        }
    }

    fn desired_distance(&self) -> Option<f64> {
        Some(self.spacing)
    }

    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        let (q, p, t) = (snap.positions, snap.velocities, snap.target);
        for (i, f) in out.iter_mut().enumerate() {
            let mut u = self.target_gain * (t.position - q[i]) + self.damping * (t.velocity - p[i]);
            for &j in snap.sensing.neighbours.of(i) {
                let d = q[j as usize] - q[i];
                let dist = d.norm();
                if dist > 0.0 {
                    u += self.spring * (dist - self.spacing) * d / dist;
                }
            }
            for hit in snap.sensing.obstacles.of(i) {
                u += self.obstacle_gain * (self.clearance - hit.distance).max(0.0) * hit.normal;
            }
            *f = u;
        }
    }
}

/// `[params.wind]`: a uniform force, N.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Wind {
    force: [f64; 2],
}

impl ParamTable for Wind {
    fn check(&self) -> Vec<(String, String)> {
        match self.force.iter().all(|x| x.is_finite()) {
            true => Vec::new(),
            false => vec![("force".into(), format!("must be finite, got {:?}", self.force))],
        }
    }
}

impl ForceTerm for Wind {
    fn add(&mut self, _snap: &Snapshot, out: &mut [Vector2<f64>]) {
        let f = Vector2::new(self.force[0], self.force[1]);
        out.iter_mut().for_each(|u| *u += f);
    }
}

/// A robot is a member when it senses at least one neighbour.
struct Linked;

impl MembershipRule for Linked {
    fn classify(&mut self, neighbours: &Neighbours, members: &mut [bool]) {
        for (i, m) in members.iter_mut().enumerate() {
            *m = neighbours.count(i) > 0;
        }
    }
}

/// The RMS distance of the robots from their centroid at the last state seen, m.
#[derive(Default)]
struct Spread(Option<f64>);

impl Observer for Spread {
    fn step(&mut self, v: &View) -> swarmfind::Result<()> {
        let n = v.positions.len() as f64;
        let c = v.positions.iter().sum::<Vector2<f64>>() / n;
        let ms = v.positions.iter().map(|q| (q - c).norm_squared()).sum::<f64>() / n;
        self.0 = Some(ms.sqrt());
        Ok(())
    }
}

impl MetricObserver for Spread {
    fn value(&self) -> Option<f64> {
        self.0
    }
}

/// `run.xyz`: the robots at every recorded instant, as extended XYZ. The file
/// is atomic: written to a temporary name, renamed when the run finishes.
struct Xyz {
    path: std::path::PathBuf,
    file: Option<AtomicFile>,
}

impl Observer for Xyz {
    fn start(&mut self, _: &Scenario) -> swarmfind::Result<()> {
        self.file = Some(AtomicFile::create(&self.path)?);
        Ok(())
    }

    fn step(&mut self, v: &View) -> swarmfind::Result<()> {
        let (Some(file), Some(_)) = (self.file.as_mut(), v.instant) else {
            return Ok(());
        };
        let write = |file: &mut AtomicFile| -> std::io::Result<()> {
            let here = |i: usize| v.present.is_none_or(|p| p[i]);
            let n = (0..v.positions.len()).filter(|&i| here(i)).count();
            writeln!(file, "{n}")?;
            writeln!(file, "Properties=species:S:1:pos:R:3:velo:R:3 Time={}", v.t)?;
            for (i, (p, u)) in v.positions.iter().zip(v.velocities).enumerate() {
                if here(i) {
                    let species = if v.members[i] { 'M' } else { 'F' };
                    writeln!(file, "{species} {} {} 0 {} {} 0", p.x, p.y, u.x, u.y)?;
                }
            }
            Ok(())
        };
        let path = file.path().to_path_buf();
        write(file).map_err(|e| swarmfind::Error::write(&path, e))
    }

    fn finish(&mut self, _: &End) -> swarmfind::Result<()> {
        match self.file.take() {
            Some(file) => file.commit(),
            None => Ok(()),
        }
    }
}

/// The registry of this binary: the built-ins, and this crate's controller,
/// force term, membership rule, metric and output sink.
fn registry() -> swarmfind::Result<Registry> {
    Registry::new()
        .controller("spring_flock", |p: &SpringFlock, _scenario| Box::new(p.clone()))?
        .term("wind", |p: &Wind, _scenario| Box::new(p.clone()))?
        .membership("linked", |_scenario| Box::new(Linked))?
        .metric("spread", |_scenario| Box::new(Spread::default()))?
        .sink("xyz", &["run.xyz"], |dir: &Path, _scenario| {
            Ok(Box::new(Xyz {
                path: dir.join("run.xyz"),
                file: None,
            }))
        })
}

fn main() -> ExitCode {
    match registry() {
        Ok(r) => swarmfind_cli::main_with(r),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
