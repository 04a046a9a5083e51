"""Step-wise control, Python controllers, and DangHorn.forces to the bit."""

import numpy as np
import pytest

import swarmfind
from conftest import scenario

BACKENDS = ["rapier", "ideal"]


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("backend", BACKENDS)
def test_stepping_reaches_the_runs_recorded_states(backend):
    name = "paper_fig10.toml"  # 7 robots, 3 obstacles: every force term acts
    r = swarmfind.run(scenario(name), backend=backend, duration=30.0)
    sim = swarmfind.Simulation(scenario(name), backend=backend)
    assert sim.time == 0.0 and sim.steps_done == 0
    tr = r.trajectory
    for k in range(31):
        rows = tr["t"] == float(k)
        assert sim.time == float(k)
        assert np.array_equal(bits(sim.positions), bits(np.column_stack([tr["x"][rows], tr["y"][rows]])))
        assert np.array_equal(bits(sim.velocities), bits(np.column_stack([tr["vx"][rows], tr["vy"][rows]])))
        assert sim.members.tolist() == tr["member"][rows].tolist()
        if k < 30:
            sim.step(100)
    assert sim.steps_done == 3000
    assert sim.positions.shape == (7, 2) and sim.positions.dtype == np.float64
    assert sim.members.dtype == np.bool_


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_python_controller_returning_danghorn_forces_reproduces_the_builtin_run(backend):
    name = "paper_fig10.toml"
    dh = swarmfind.DangHorn(scenario(name))
    calls = []

    def controller(state):
        calls.append(state.t)
        return dh.forces(state)

    a = swarmfind.run(scenario(name), backend=backend, duration=200.0)
    b = swarmfind.run(scenario(name), backend=backend, duration=200.0, controller=controller)
    assert len(calls) == 20000 and calls[:2] == [0.0, 0.01]
    for k in a.trajectory:
        if a.trajectory[k].dtype == np.float64:
            assert np.array_equal(bits(a.trajectory[k]), bits(b.trajectory[k])), k
        else:
            assert np.array_equal(a.trajectory[k], b.trajectory[k]), k
    for k in a.metrics:
        assert np.array_equal(bits(a.metrics[k]), bits(b.metrics[k])), k
    assert b.summary["controller"] == "python" and a.summary["controller"] == "dang_horn"
    for k in a.summary:
        if k not in ("wall_seconds", "controller"):
            assert a.summary[k] == b.summary[k], k
    assert a.summary["all_members_time"] is not None


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_python_controller_in_a_simulation_matches_the_builtin_step_by_step(backend):
    name = "paper_fig8_9.toml"
    dh = swarmfind.DangHorn(scenario(name))
    builtin = swarmfind.Simulation(scenario(name), backend=backend)
    python = swarmfind.Simulation(scenario(name), backend=backend, controller=dh.forces)
    assert python.controller == "python" and builtin.controller == "dang_horn"
    for _ in range(20):
        builtin.step(50)
        python.step(50)
        assert np.array_equal(bits(builtin.positions), bits(python.positions))
        assert np.array_equal(bits(builtin.velocities), bits(python.velocities))
        assert np.array_equal(bits(builtin.forces), bits(python.forces))


def test_the_state_carries_the_sensed_sets():
    # Robots 0 and 1 are 15 m apart (within r_alpha = 30 m), robot 2 is 100 m away;
    # a circle of radius 2 at (0, 20) is 18 m from robot 0's centre (within r_beta).
    text = """
duration = 1.0
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [15.0, 0.0]
velocity = [1.0, -2.0]
[[robots]]
position = [115.0, 0.0]
[[obstacles]]
shape = "circle"
center = [0.0, 20.0]
radius = 2.0
[target]
kind = "linear"
p0 = [50.0, 50.0]
velocity = [0.5, 0.0]
"""
    sim = swarmfind.Simulation(text, backend="ideal")
    s = sim.state()
    assert s.t == 0.0 and s.n_robots == 3
    assert s.neighbour_offsets.tolist() == [0, 1, 2, 2]
    assert s.neighbour_indices.tolist() == [1, 0]
    # robot 1 at (15, 0) is sqrt(15^2 + 20^2) - 2 = 23 m from the circle's surface
    assert s.obstacle_offsets.tolist() == [0, 1, 2, 2]
    assert s.obstacle_index.tolist() == [0, 0]
    assert s.obstacle_distance[0] == pytest.approx(18.0)
    assert s.obstacle_distance[1] == pytest.approx(23.0)
    assert s.obstacle_normal[0] == pytest.approx([0.0, -1.0])
    assert s.obstacle_normal[1] == pytest.approx([0.6, -0.8])
    assert s.target_position.tolist() == [50.0, 50.0]
    assert s.target_velocity.tolist() == [0.5, 0.0]
    assert s.velocities.tolist() == [[0.0, 0.0], [1.0, -2.0], [0.0, 0.0]]
    # 3 robots: a member iff it has >= 1 neighbour (paper section IV.A)
    assert s.members.tolist() == [True, True, False]
    assert sim.members.tolist() == [True, True, False]


FREE = """
duration = 10.0
dt = 0.01
substeps = 4
[[robots]]
position = [0.0, 0.0]
mass = 2.0
[[robots]]
position = [500.0, 0.0]
[target]
kind = "linear"
p0 = [1000.0, 1000.0]
"""


@pytest.mark.parametrize("backend", BACKENDS)
def test_extra_force_alone_moves_a_free_body_by_the_schemes_formula(backend):
    # controller "none": only the extra force. From rest under F held over one step
    # of K substeps (h = dt / K, v += h F/m, p += h v): v = dt F/m,
    # p = h^2 F/m (1 + 2 + ... + K) = dt^2 F/m (K + 1) / (2K).
    sim = swarmfind.Simulation(FREE, backend=backend, controller="none")
    f = np.array([[3.0, -1.0], [0.0, 0.0]])
    sim.step(1, extra_force=f)
    dt, k, m = 0.01, 4, 2.0
    assert sim.velocities[0] == pytest.approx(dt * f[0] / m, rel=1e-12)
    assert sim.positions[0] == pytest.approx(dt**2 * f[0] / m * (k + 1) / (2 * k), rel=1e-12)
    assert sim.positions[1].tolist() == [500.0, 0.0]
    # the extra force is held for the call only
    v = sim.velocities.copy()
    sim.step(5)
    assert np.array_equal(sim.velocities, v)


def test_extra_force_adds_to_the_builtin_controller():
    a = swarmfind.Simulation(scenario("paper_fig6_7.toml"), backend="ideal")
    b = swarmfind.Simulation(scenario("paper_fig6_7.toml"), backend="ideal")
    a.step(1)
    extra = np.tile([1.0, 2.0], (4, 1))
    b.step(1, extra_force=extra)
    assert b.forces == pytest.approx(a.forces + extra, abs=1e-12)


def test_extra_force_takes_any_float_dtype_and_array_likes():
    # float32 (what a Box action space gives), float16, ints and nested lists
    # all give the float64 run, to the bit, where the value is exact in them.
    f64 = np.array([[3.0, -1.0], [0.5, 0.25]])
    runs = {}
    for name, f in {
        "float64": f64,
        "float32": f64.astype(np.float32),
        "float16": f64.astype(np.float16),
        "list": f64.tolist(),
        "tuple": tuple(map(tuple, f64.tolist())),
        "fortran": np.asfortranarray(f64),
    }.items():
        sim = swarmfind.Simulation(FREE, backend="ideal", controller="none")
        sim.step(3, extra_force=f)
        runs[name] = sim.positions
    for name, p in runs.items():
        assert np.array_equal(p, runs["float64"]), name
    ints = swarmfind.Simulation(FREE, backend="ideal", controller="none")
    ints.step(1, extra_force=np.array([[3, -1], [0, 0]], dtype=np.int32))
    assert ints.velocities[0].tolist() == [0.01 * 3.0 / 2.0, 0.01 * -1.0 / 2.0]


@pytest.mark.parametrize(
    "bad, phrase",
    [
        (np.zeros((3, 2)), "expected an array of shape (2, 2) of numbers, got shape (3, 2)"),
        (np.zeros(4), "got shape (4,)"),
        ([["a", "b"], ["c", "d"]], "expected an array of shape (2, 2) of numbers"),
    ],
)
def test_a_bad_extra_force_says_what_is_expected(bad, phrase):
    sim = swarmfind.Simulation(FREE, backend="ideal", controller="none")
    with pytest.raises(ValueError) as e:
        sim.step(1, extra_force=bad)
    assert phrase in str(e.value)
    assert sim.steps_done == 0


@pytest.mark.parametrize(
    "n, phrase",
    [
        (-1, "n must be 0 or more, got -1"),
        (10**30, "n must be at most"),
        (2**53 + 1, "n must be at most 9007199254740992 more steps"),
        (1.5, "n must be a whole number of steps (an int), got 1.5"),
        ("3", "n must be a whole number of steps (an int)"),
        (True, "n must be a whole number of steps (an int), got True"),
    ],
)
def test_a_bad_step_count_raises_value_error(n, phrase):
    sim = swarmfind.Simulation(FREE, backend="ideal", controller="none")
    with pytest.raises(ValueError) as e:
        sim.step(n)
    assert phrase in str(e.value)
    assert sim.steps_done == 0
    sim.step(np.int64(2))
    sim.step(0)
    sim.step()
    assert sim.steps_done == 3


def test_controller_errors_propagate():
    def boom(state):
        raise KeyError("from the controller")

    sim = swarmfind.Simulation(scenario("paper_fig6_7.toml"), backend="ideal", controller=boom)
    with pytest.raises(KeyError, match="from the controller"):
        sim.step(3)
    with pytest.raises(swarmfind.SimulationError, match="failed earlier"):
        sim.step()
    wrong = swarmfind.Simulation(scenario("paper_fig6_7.toml"), controller=lambda s: np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"expected an array of shape \(4, 2\) of numbers, got shape \(3, 2\)"):
        wrong.step()
    with pytest.raises(KeyError):
        swarmfind.run(scenario("paper_fig6_7.toml"), duration=1.0, controller=boom)


def test_a_controller_may_return_lists_and_other_dtypes():
    z = swarmfind.Simulation(scenario("paper_fig6_7.toml"), backend="ideal", controller=lambda s: [[0, 0]] * 4)
    z.step(10)
    assert np.array_equal(z.velocities, np.zeros((4, 2)))


def test_a_non_finite_force_raises_a_simulation_error():
    sim = swarmfind.Simulation(
        scenario("paper_fig6_7.toml"), backend="ideal", controller=lambda s: np.full((4, 2), np.inf)
    )
    with pytest.raises(swarmfind.SimulationError, match="non-finite force"):
        sim.step()


def test_contacts_are_seen_step_by_step():
    sim = swarmfind.Simulation(scenario("collide.toml"), backend="rapier")
    sim.step(6000)
    r = swarmfind.run(scenario("collide.toml"), backend="rapier")
    c = sim.contacts
    assert sim.n_contacts == len(c["t_start"]) == r.summary["contacts"] > 0
    assert c["a"] == r.contacts["a"].tolist()
    assert np.array_equal(c["t_start"], r.contacts["t_start"])


def test_require_no_contact_stops_at_the_first_contact():
    sim = swarmfind.Simulation(scenario("collide.toml"), backend="ideal", require_no_contact=True)
    with pytest.raises(swarmfind.SimulationError, match="requires none"):
        sim.step(6000)
    assert 0 < sim.time < 60.0


@pytest.mark.parametrize("how", ["run", "step"])
def test_ctrl_c_interrupts_a_long_run(tmp_path, how):
    import _thread
    import signal
    import threading

    s = swarmfind.load(scenario("stress_1k.toml")).with_duration(1e5)  # 10^6 steps
    # A process started in the background of a non-interactive shell ignores
    # SIGINT, and then `interrupt_main` does nothing and this would run all 10^6
    # steps: the test installs Python's own handler for its duration.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            if how == "run":
                swarmfind.run(s, backend="ideal", out=tmp_path / "o")
            else:
                swarmfind.Simulation(s, backend="ideal").step(10**6)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    if how == "run":
        # the streamed files were not made visible, and no temporary is left
        assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["scenario.json"]
