//! What the benches share: the stress layout and bare rapier's step.

use swarmfind::backend::rapier::Rapier;
use swarmfind::scenario::Scenario;

/// The layout of scenarios/stress_*.toml: a grid at spacing r0 = 20 m, 36 obstacles
/// of mixed shapes in a ring 35 m outside it, a linear target, dt 0.1 s.
pub fn stress(n: usize) -> Scenario {
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let (w, h) = ((cols - 1) as f64 * 20.0, (rows - 1) as f64 * 20.0);
    let mut text = format!(
        "duration = 1000.0\ndt = 0.1\nrecord_every = 10.0\n[target]\nkind = \"linear\"\np0 = [{}, {}]\nvelocity = [0.3, -0.2]\n",
        w / 2.0,
        h + 500.0
    );
    for k in 0..n {
        let (x, y) = ((k % cols) as f64 * 20.0, (k / cols) as f64 * 20.0);
        text.push_str(&format!("[[robots]]\nposition = [{x}, {y}]\n"));
    }
    for k in 0..36 {
        let f = (k % 9) as f64 / 9.0 + 0.5 / 9.0;
        let (x, y) = match k / 9 {
            0 => (f * w, -35.0),
            1 => (w + 35.0, f * h),
            2 => (w - f * w, h + 35.0),
            _ => (-35.0, h - f * h),
        };
        text.push_str(&match k % 3 {
            0 => format!("[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, {y}]\nradius = 3.0\n"),
            1 => {
                format!("[[obstacles]]\nshape = \"box\"\ncenter = [{x}, {y}]\nhalf_extents = [4.0, 2.0]\nangle = 0.5\n")
            }
            _ => format!(
                "[[obstacles]]\nshape = \"polygon\"\npoints = [[{}, {}], [{}, {}], [{x}, {}]]\n",
                x - 4.0,
                y - 3.0,
                x + 4.0,
                y - 3.0,
                y + 4.0
            ),
        });
    }
    Scenario::from_toml(&text, "bench").expect("a valid stress scenario")
}

/// The target's far-field pull on the first robot (1.6 N toward the target): the
/// constant force that bare rapier's bodies get so that they move as in a run.
pub fn pull(s: &Scenario) -> rapier2d_f64::math::Vector {
    let p = &s.robots[0].position;
    let d = s.target.state(0.0).position - p;
    rapier2d_f64::math::Vector::new(d.x, d.y) * (s.params.target.gain / d.norm())
}

/// One step of bare rapier: every body's force reset and set to `pull` (walking
/// the arena, as the backend does), then rapier's `step`.
pub fn bare_step(r: &mut Rapier, pull: rapier2d_f64::math::Vector) {
    let world = r.world_mut();
    for (_, body) in world.bodies.iter_mut() {
        body.reset_forces(false);
        body.add_force(pull, false);
    }
    world.step();
}
