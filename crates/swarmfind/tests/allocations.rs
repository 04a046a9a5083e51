//! No allocation in the hot loop: after warm-up, a step of the ideal backend
//! (sense, classify, control, integrate) allocates nothing, and neither does
//! the rapier backend's sensing in a step that keeps its candidate lists, nor
//! the controller, nor the ideal backend with imperfect robots (the sensing
//! layer, actuation limits, a failed robot). (rapier's own `step` is rapier's business.)
//!
//! One test in this file: the counting allocator counts every thread's calls.

#[path = "it/common.rs"]
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use common::scenario_text;
use nalgebra::Vector2;
use swarmfind::backend::BackendKind;
use swarmfind::backend::rapier::Rapier;
use swarmfind::backend::{self, Backend};
use swarmfind::control::membership::{MembershipRule, PaperRule};
use swarmfind::control::{self, Sensing, Snapshot};
use swarmfind::sim::Simulation;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.load(Ordering::Relaxed)
}

/// A 40 x 40 lattice at spacing r0 tracking a far target, with obstacles beside it.
fn lattice() -> swarmfind::scenario::Scenario {
    scenario_text(&lattice_text())
}

fn lattice_text() -> String {
    let mut text = String::from(
        "duration = 100.0\ndt = 0.1\n[target]\nkind = \"linear\"\np0 = [390.0, 1300.0]\nvelocity = [0.3, -0.2]\n",
    );
    for k in 0..1600 {
        text.push_str(&format!(
            "[[robots]]\nposition = [{}, {}]\n",
            (k % 40) as f64 * 20.0,
            (k / 40) as f64 * 20.0
        ));
    }
    for x in [100.0, 400.0, 700.0] {
        text.push_str(&format!(
            "[[obstacles]]\nshape = \"circle\"\ncenter = [{x}, 815.0]\nradius = 3.0\n"
        ));
    }
    text
}

#[test]
fn hot_loops_do_not_allocate() {
    let s = lattice();

    // The ideal backend: whole steps.
    let mut sim = Simulation::new(&s, backend::create(BackendKind::Ideal, &s).unwrap());
    for _ in 0..20 {
        sim.observe();
        sim.advance().unwrap();
    }
    let before = allocations();
    for _ in 0..100 {
        sim.observe();
        sim.advance().unwrap();
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations in 100 steps of the ideal backend"
    );

    // The ideal backend with every imperfection: the sensing layer (noise, a delay's
    // ring buffer, loss), the actuation limits and a failed robot.
    let text = "[actuation]\nmax_force = 5.0\nmax_speed = 2.0\n[sensing]\nposition_noise = 0.5\n\
                velocity_noise = 0.1\ndelay = 0.5\ndrop_probability = 0.2\n[[events]]\nt = 1.0\nkind = \"fail\"\nrobot = 7\n";
    let noisy =
        swarmfind::scenario::Scenario::from_toml(&format!("{}\n{text}", lattice_text()), "noisy-lattice.toml").unwrap();
    let mut sim = Simulation::new(&noisy, backend::create(BackendKind::Ideal, &noisy).unwrap());
    // A longer warm-up: the buffers grow until the (wider) sets stop growing.
    for _ in 0..60 {
        sim.observe();
        sim.advance().unwrap();
    }
    let before = allocations();
    for _ in 0..100 {
        sim.observe();
        sim.advance().unwrap();
    }
    assert!(sim.failed()[7] && !sim.perceived().observed.is_empty());
    assert_eq!(
        allocations() - before,
        0,
        "allocations in 100 steps of the ideal backend with imperfect robots"
    );

    // The rapier backend: sensing in the steps that keep the lists, and the controller.
    let mut r = Rapier::new(&s);
    let mut sensed = Sensing::default();
    let mut rule = PaperRule::default();
    let mut members = vec![false; s.robots.len()];
    let mut forces = vec![Vector2::zeros(); s.robots.len()];
    let (mut kept, mut sensing_allocs, mut control_allocs) = (0, 0, 0);
    for k in 0..120 {
        let t = k as f64 * s.dt;
        let (queries, before) = (r.queries(), allocations());
        r.sense(t, &mut sensed);
        if k >= 20 && r.queries() == queries {
            kept += 1;
            sensing_allocs += allocations() - before;
        }
        let before = allocations();
        rule.classify(&sensed.neighbours, &mut members);
        let snap = Snapshot {
            t,
            positions: r.positions(),
            velocities: r.velocities(),
            target: s.target.state(t),
            sensing: &sensed,
            members: &members,
        };
        control::dang_horn::forces(&s.params, &snap, &mut forces);
        if k >= 20 {
            control_allocs += allocations() - before;
        }
        r.step(&forces, t).unwrap();
    }
    assert!(kept > 50, "the lists were kept in {kept} of 100 steps");
    assert_eq!(
        sensing_allocs, 0,
        "allocations in the rapier backend's sensing over {kept} steps"
    );
    assert_eq!(control_allocs, 0, "allocations in classifying and the controller");
}
