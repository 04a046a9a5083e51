"""OlfatiSaber(...).forces and DangHorn(...).forces under imperfect sensing: a
Python controller that returns them reproduces the built-in run to the bit, and
the State it gets carries the sensed sets and observations."""

import numpy as np
import pytest

import swarmfind
from conftest import SCENARIOS, scenario

BACKENDS = ["rapier", "ideal"]

NOISY = "[sensing]\nposition_noise = 0.5\nvelocity_noise = 0.1\ndelay = 0.2\ndrop_probability = 0.1\n"


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def same_runs(a, b):
    for k in a.trajectory:
        if a.trajectory[k].dtype == np.float64:
            assert np.array_equal(bits(a.trajectory[k]), bits(b.trajectory[k])), k
        else:
            assert np.array_equal(a.trajectory[k], b.trajectory[k]), k
    for k in a.metrics:
        assert np.array_equal(bits(a.metrics[k]), bits(b.metrics[k])), k
    for k in a.summary:
        if k not in ("wall_seconds", "controller"):
            assert a.summary[k] == b.summary[k], k
    assert b.summary["controller"] == "python"


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_python_controller_returning_olfati_saber_forces_reproduces_the_builtin_run(backend):
    name = "olfati_saber_flock.toml"  # 40 robots past a circle, a box and a polygon
    os_ = swarmfind.OlfatiSaber(scenario(name))
    assert os_.ranges == (pytest.approx(8.4), pytest.approx(5.04)) and os_.desired_distance == 7.0
    assert os_.params["d"] == 7.0
    hits = []

    def controller(state):
        hits.append(len(state.obstacle_index))
        return os_.forces(state)

    a = swarmfind.run(scenario(name), backend=backend, duration=120.0)
    b = swarmfind.run(scenario(name), backend=backend, duration=120.0, controller=controller)
    assert a.summary["controller"] == "olfati_saber"
    assert len(hits) == 12000 and sum(hits) > 0, "the β-agents (obstacle terms) act"
    same_runs(a, b)


def test_olfati_saber_forces_of_two_robots_by_hand():
    # Two robots 7 m apart (= d: the gradient term vanishes), at rest, the target
    # at the first robot, at rest: u_1 = -c1γ σ1(q_1 - q_r) = -1.2 (7, 0) / sqrt(50).
    text = """
duration = 1.0
[controller]
kind = "olfati_saber"
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [7.0, 0.0]
[target]
kind = "linear"
p0 = [0.0, 0.0]
velocity = [0.0, 0.0]
"""
    sim = swarmfind.Simulation(text, backend="ideal")
    u = swarmfind.OlfatiSaber(text).forces(sim.state())
    assert u[0] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert u[1] == pytest.approx([-1.2 * 7.0 / np.sqrt(50.0), 0.0], rel=1e-12)


def noisy(name, tmp_path):
    text = (SCENARIOS / name).read_text() + "\n" + NOISY
    path = tmp_path / ("noisy_" + name)
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("backend", BACKENDS)
def test_danghorn_forces_reproduce_the_builtin_run_under_imperfect_sensing(backend, tmp_path):
    path = noisy("paper_fig8_9.toml", tmp_path)
    dh = swarmfind.DangHorn(path)
    seen = {"sensed": 0, "differs": 0, "lost": 0}

    def controller(state):
        assert state.sensed
        off, idx = state.neighbour_offsets, state.neighbour_indices
        sp = state.neighbour_positions
        assert sp.shape == (len(idx), 2)
        if len(idx):
            seen["sensed"] += 1
            # noisy, delayed observations, not the true centres
            seen["differs"] += int(not np.array_equal(sp, state.positions[idx]))
        # sets that are not symmetric: some observation was lost
        pairs = {(i, int(j)) for i in range(state.n_robots) for j in idx[off[i] : off[i + 1]]}
        seen["lost"] += int(any((j, i) not in pairs for i, j in pairs))
        return dh.forces(state)

    a = swarmfind.run(path, backend=backend, duration=150.0)
    b = swarmfind.run(path, backend=backend, duration=150.0, controller=controller)
    same_runs(a, b)
    assert seen["sensed"] > 1000 and seen["differs"] == seen["sensed"] and seen["lost"] > 0, seen


@pytest.mark.parametrize("backend", BACKENDS)
def test_simulation_state_is_what_the_controller_senses(backend, tmp_path):
    path = noisy("paper_fig10.toml", tmp_path)
    dh = swarmfind.DangHorn(path)
    got = []

    def controller(state):
        got.append(state)
        return dh.forces(state)

    builtin = swarmfind.Simulation(path, backend=backend)
    python = swarmfind.Simulation(path, backend=backend, controller=controller)
    for _ in range(40):
        python.step(25)
        # The controller's state at the last of those steps, against the built-in
        # simulation's state() at that step, and the force it then applied.
        builtin.step(24)
        s = builtin.state()
        builtin.step(1)
        c = got[-1]
        assert s.sensed and c.sensed and s.t == c.t
        for k in ["neighbour_offsets", "neighbour_indices", "obstacle_offsets", "obstacle_index"]:
            assert getattr(s, k).tolist() == getattr(c, k).tolist(), k
        for k in [
            "positions",
            "velocities",
            "neighbour_positions",
            "neighbour_velocities",
            "obstacle_distance",
            "obstacle_normal",
        ]:
            assert np.array_equal(bits(getattr(s, k)), bits(getattr(c, k))), k
        assert np.array_equal(bits(dh.forces(s)), bits(builtin.forces))
        assert np.array_equal(bits(builtin.positions), bits(python.positions))


def test_without_sensing_errors_the_observations_are_the_true_states():
    sim = swarmfind.Simulation(scenario("paper_fig10.toml"), backend="ideal")
    sim.step(500)
    s = sim.state()
    assert not s.sensed
    idx = s.neighbour_indices
    assert len(idx) > 0
    assert np.array_equal(bits(s.neighbour_positions), bits(s.positions[idx]))
    assert np.array_equal(bits(s.neighbour_velocities), bits(s.velocities[idx]))
