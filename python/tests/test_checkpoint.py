"""Saving a Simulation (docs/CHECKPOINTS.md, "Python"): save/load, to_bytes,
pickle and deepcopy set up a simulation that goes on bit for bit as the
original (positions, velocities, members, sensed state, contacts, metrics), on
both backends, under [sensing] noise, delay and loss, with [[events]] and with
unicycles; damaged, foreign and other-scenario checkpoints are refused; the
PettingZoo env and the VecEnv reset to a saved state."""

import copy
import os
import pathlib
import pickle
import struct
import subprocess
import sys
import zlib

import numpy as np
import pytest

import swarmfind
from conftest import scenario

BACKENDS = ["ideal", "rapier"]

FIG8_9 = pathlib.Path(scenario("paper_fig8_9.toml")).read_text()
SWARM10 = pathlib.Path(scenario("learn_swarm10.toml")).read_text()
# Noise on positions and velocities, a delay of 3 steps, a fifth of the observations lost.
NOISY = FIG8_9 + "\n[sensing]\nposition_noise = 0.5\nvelocity_noise = 0.1\ndelay = 0.03\ndrop_probability = 0.2\n"
# A robot fails, one leaves, one joins, around the save at t = 0.8 s.
EVENTS = (
    SWARM10
    + """
[[events]]
t = 0.5
kind = "fail"
robot = 3
[[events]]
t = 1.0
kind = "remove"
robot = 1
[[events]]
t = 1.5
kind = "add"
position = [150.0, 40.0]
velocity = [0.0, 0.0]
"""
)
UNICYCLES = SWARM10 + '\n[robot]\nmodel = "unicycle"\n'
KINDS = {"plain": FIG8_9, "noisy": NOISY, "events": EVENTS, "unicycles": UNICYCLES}


def load(text: str, duration: float = 3.0) -> swarmfind.Scenario:
    return swarmfind.load(text, warn=False).with_duration(duration)


def look(sim) -> dict:
    """Everything a caller can read of a simulation, as exact values."""
    st = sim.state()
    return {
        "t": sim.time,
        "steps": sim.steps_done,
        "positions": sim.positions.tobytes(),
        "velocities": sim.velocities.tobytes(),
        "members": sim.members.tobytes(),
        "forces": sim.forces.tobytes(),
        "neighbour_indices": st.neighbour_indices.tobytes(),
        "neighbour_positions": st.neighbour_positions.tobytes(),
        "obstacle_distance": st.obstacle_distance.tobytes(),
        "observations": sim.observations(4).tobytes(),
        "contacts": {k: np.asarray(v).tobytes() for k, v in sim.contacts.items()},
        "first_member_time": sim.first_member_time,
        "min_distances": sim.min_distances,
    }


def assert_same(a, b):
    la, lb = look(a), look(b)
    for k in la:
        if k == "forces":
            continue  # forces are those of the last step, which a loaded simulation has not taken
        assert la[k] == lb[k], k


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", list(KINDS))
def test_save_and_load_go_on_bit_for_bit(tmp_path, backend, kind):
    s = load(KINDS[kind])
    reference = swarmfind.Simulation(s, backend=backend)
    reference.step(80)
    sim = swarmfind.Simulation(s, backend=backend)
    sim.step(80)
    saved_at = sim.positions.copy()
    path = tmp_path / "sim.ckpt"
    sim.save(path)
    assert path.read_bytes()[:8] == b"SWARMCKP"
    del sim
    loaded = swarmfind.Simulation.load(path)
    assert isinstance(loaded, swarmfind.Simulation)
    assert (loaded.backend, loaded.steps_done, loaded.time) == (backend, 80, 0.8)
    assert loaded.scenario.name == s.name and loaded.scenario.duration == s.duration
    # At the save: what the caller reads is the same, the sensed sets included.
    assert_same(loaded, reference)
    for x in (loaded, reference):
        x.step(120)
    assert_same(loaded, reference)
    assert loaded.forces.tobytes() == reference.forces.tobytes()
    assert not np.array_equal(loaded.positions[: len(saved_at)], saved_at), "the robots moved on"
    if kind == "noisy":
        st = loaded.state()
        assert st.sensed
        # The noise acts: what is sensed of the neighbours is not their true centres.
        true = loaded.positions[st.neighbour_indices]
        assert len(true) > 0 and not np.array_equal(st.neighbour_positions, true)
    if kind == "events":
        # Robot 1 left at t = 1.0 s, robot 10 joined at 1.5 s: after the save.
        assert loaded.positions.shape == (11, 2)
        assert not loaded.members[1]
        assert np.isfinite(loaded.positions[10]).all()
    if kind == "plain":
        # The metrics carried over hold real separations.
        assert 0.0 < loaded.min_distances[0] < 30.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_contact_open_at_the_save_goes_on(backend):
    # collide.toml: robot 2 touches the box from t = 4.08 s; saved at 4.2 s, in the contact.
    s = load(pathlib.Path(scenario("collide.toml")).read_text(), 8.0)
    sim = swarmfind.Simulation(s, backend=backend)
    sim.step(420)
    assert sim.n_contacts == 1 and np.isnan(sim.contacts["t_end"][0])
    back = pickle.loads(pickle.dumps(sim))
    assert_same(back, sim)
    for x in (sim, back):
        x.step(300)
    assert_same(back, sim)
    assert sim.n_contacts >= 1 and sim.contacts["max_depth"][0] > 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_pickle_and_deepcopy_branch_and_each_equals_an_uncopied_run(backend):
    s = load(NOISY)
    extra = np.tile([0.5, -0.25], (s.n_robots, 1))
    reference = swarmfind.Simulation(s, backend=backend)
    reference.step(50)
    reference.step(60, extra_force=extra)
    sim = swarmfind.Simulation(s, backend=backend)
    sim.step(50)
    copied = copy.deepcopy(sim)
    shallow = copy.copy(sim)
    pickled = pickle.loads(pickle.dumps(sim))
    # The copies step on their own: the original has not moved.
    copied.step(60, extra_force=extra)
    assert sim.steps_done == 50 and copied.steps_done == 110
    for x in (sim, shallow, pickled):
        x.step(60, extra_force=extra)
    for x in (sim, copied, shallow, pickled):
        assert_same(x, reference)
        assert x.forces.tobytes() == reference.forces.tobytes()
    assert sim.positions.tobytes() != swarmfind.Simulation(s, backend=backend).positions.tobytes()


def test_bytes_round_trip_on_threads_and_with_the_scenario_given():
    s = load(FIG8_9)
    sim = swarmfind.Simulation(s, backend="rapier")
    sim.step(40)
    data = sim.to_bytes()
    assert isinstance(data, bytes) and data[:8] == b"SWARMCKP"
    # Another number of threads, and the scenario given (another duration is the same scenario).
    two = swarmfind.Simulation.from_bytes(data, s.with_duration(10.0), threads=2)
    assert two.threads == 2 and two.scenario.duration == 10.0
    one = swarmfind.Simulation.from_bytes(data)
    for x in (sim, two, one):
        x.step(30)
    assert_same(two, sim)
    assert_same(one, sim)
    # Saved and loaded again: the same bytes.
    assert swarmfind.Simulation.from_bytes(sim.to_bytes()).to_bytes() == sim.to_bytes()


def test_unpickled_in_a_fresh_process_without_the_scenario_file(tmp_path):
    # A scenario of TOML text with other initial positions: no file stands for it.
    s = load(FIG8_9).with_initial_state(swarmfind.load(FIG8_9, warn=False).initial_positions + 3.0)
    sim = swarmfind.Simulation(s, backend="ideal", require_no_contact=True)
    sim.step(25)
    (tmp_path / "sim.pickle").write_bytes(pickle.dumps(sim))
    sim.step(40)
    code = (
        "import pickle, sys\n"
        "sim = pickle.load(open('sim.pickle', 'rb'))\n"
        "sim.step(40)\n"
        "sys.stdout.write(sim.positions.tobytes().hex() + ' ' + sim.scenario.to_json().replace(' ', '').replace('\\n', ''))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    positions, record = out.stdout.split(" ", 1)
    assert positions == sim.positions.tobytes().hex()
    assert record == s.to_json().replace(" ", "").replace("\n", "")


class Spring:
    """A picklable Python controller with a state of its own (its calls)."""

    def __init__(self, k: float):
        self.k, self.calls = k, 0

    def __call__(self, state):
        self.calls += 1
        return -self.k * (state.positions - state.target_position) - 0.5 * state.velocities


def test_a_python_controller_goes_along_with_pickle_and_is_given_again_to_load(tmp_path):
    s = load(FIG8_9)
    sim = swarmfind.Simulation(s, backend="ideal", controller=Spring(0.01))
    sim.step(30)
    assert sim.controller == "python"
    pickled = pickle.loads(pickle.dumps(sim))
    assert pickled._controller.calls == 30 and pickled._controller is not sim._controller
    sim.save(tmp_path / "sim.ckpt")
    with pytest.raises(TypeError, match="Python controller.*controller=f"):
        swarmfind.Simulation.load(tmp_path / "sim.ckpt")
    loaded = swarmfind.Simulation.load(tmp_path / "sim.ckpt", controller=Spring(0.01))
    for x in (sim, pickled, loaded):
        x.step(30)
    assert_same(pickled, sim)
    assert_same(loaded, sim)
    assert pickled._controller.calls == 60
    # A controller that does not pickle: a clear TypeError, and deepcopy shares it.
    lam = swarmfind.Simulation(s, backend="ideal", controller=lambda st: -0.01 * st.velocities)
    lam.step(5)
    with pytest.raises(TypeError, match="does not pickle"):
        pickle.dumps(lam)
    twin = copy.deepcopy(lam)
    twin.step(5)
    lam.step(5)
    assert_same(twin, lam)
    # A built-in controller refuses one given on loading.
    plain = swarmfind.Simulation(s, backend="ideal")
    with pytest.raises(TypeError, match="not a Python one"):
        swarmfind.Simulation.from_bytes(plain.to_bytes(), controller=Spring(1.0))


def test_the_action_modes_controller_none_is_kept():
    s = load(SWARM10)
    sim = swarmfind.Simulation(s, backend="rapier", controller="none")
    f = np.tile([1.0, 0.0], (s.n_robots, 1))
    sim.step(20, extra_force=f)
    back = pickle.loads(pickle.dumps(sim))
    assert back.controller == "none"
    for x in (sim, back):
        x.step(20, extra_force=f)
    assert_same(back, sim)


def test_a_failed_simulation_has_no_state_to_save():
    s = load(FIG8_9)
    sim = swarmfind.Simulation(s, backend="ideal", controller=lambda st: np.full((st.n_robots, 2), np.nan))
    with pytest.raises(swarmfind.SimulationError):
        sim.step(1)
    with pytest.raises(swarmfind.SimulationError, match="no state to save"):
        sim.to_bytes()


def damaged(data: bytes):
    """The ways a checkpoint is refused, with the message's words."""
    body = bytearray(data)
    body[len(body) // 2] ^= 0xFF
    foreign_version = data[:8] + struct.pack("<I", 7) + data[12:]
    # Another swarmfind version, with a checksum that fits: the body starts
    # with the version as a postcard string (its length, then its bytes).
    version = swarmfind.__version__.encode()
    assert data[24] == len(version) and data[25 : 25 + len(version)] == version
    other = b"9" * len(version)
    forged = data[25 + len(version) :]
    new_body = bytes([len(other)]) + other + forged
    other_version = data[:20] + struct.pack("<I", zlib.crc32(new_body)) + new_body
    return {
        "corrupted": (bytes(body), "corrupted"),
        "truncated": (data[:-10], "truncated"),
        "header only": (data[:12], "truncated"),
        "longer": (data + b"\0", "more than"),
        "not a checkpoint": (b"# a scenario?\nname = 'x'\n" * 3, "not a swarmfind checkpoint"),
        "format version": (foreign_version, "format version 7"),
        "swarmfind version": (other_version, "written by swarmfind " + other.decode()),
    }


@pytest.mark.parametrize("how", ["corrupted", "truncated", "header only", "longer", "not a checkpoint", "format version", "swarmfind version"])
def test_damaged_or_foreign_checkpoints_are_refused(tmp_path, how):
    sim = swarmfind.Simulation(load(FIG8_9), backend="rapier")
    sim.step(10)
    data, words = damaged(sim.to_bytes())[how]
    path = tmp_path / "bad.ckpt"
    path.write_bytes(data)
    with pytest.raises(ValueError, match=words) as e:
        swarmfind.Simulation.load(path)
    assert str(path) in str(e.value) and "checkpoint" in str(e.value)
    # What unpickling calls (Simulation.__reduce__), on the damaged bytes.
    restore, (cls, good, controller, threads) = sim.__reduce__()
    assert good == sim.to_bytes()
    with pytest.raises(ValueError, match=words) as e:
        restore(cls, data, controller, threads)
    assert "(pickle)" in str(e.value)


def test_another_scenario_is_refused():
    s = load(FIG8_9)
    sim = swarmfind.Simulation(s, backend="ideal")
    sim.step(10)
    data = sim.to_bytes()
    for other in (load(SWARM10), s.with_seed(5), s.with_initial_state(s.initial_positions + 1.0)):
        with pytest.raises(ValueError, match="another scenario"):
            swarmfind.Simulation.from_bytes(data, other)
    # The same scenario read anew, another duration: accepted.
    assert swarmfind.Simulation.from_bytes(data, load(FIG8_9, 7.0)).steps_done == 10


def test_a_checkpoint_shorter_than_its_step_is_refused():
    s = load(FIG8_9)
    sim = swarmfind.Simulation(s, backend="ideal")
    sim.step(200)
    with pytest.raises(ValueError, match="beyond the run's duration"):
        swarmfind.Simulation.from_bytes(sim.to_bytes(), s.with_duration(1.0))


# ---------------------------------------------------------------- envs

pettingzoo = pytest.importorskip("pettingzoo")


def episode(env, actions):
    return [env.step(a)[:2] for a in actions]


def test_the_env_resets_to_a_saved_state_and_steps_on_the_same(tmp_path):
    from swarmfind.env import parallel_env

    options = dict(backend="rapier", reset_jitter=0.5, max_cycles=30, steps_per_action=5)
    env = parallel_env(NOISY, **options)
    env.reset(seed=7)
    rng = np.random.default_rng(0)
    actions = [{a: rng.uniform(-2, 2, 2).astype(np.float32) for a in env.possible_agents} for _ in range(15)]
    episode(env, actions[:5])
    state = env.save_state()
    env.save(tmp_path / "env.state")
    now = env._observations()
    later = episode(env, actions[5:])
    # The next episode's jittered start comes from the generator saved too.
    next_start = env.reset()[0]
    assert len(later) == 10 and any(r != 0.0 for r in later[-1][1].values())

    for given in (pickle.loads(pickle.dumps(state)), tmp_path / "env.state", str(tmp_path / "env.state")):
        fresh = parallel_env(NOISY, **options)
        obs, infos = fresh.reset(seed=123, options={"state": given})
        assert list(obs) == fresh.agents == env.possible_agents
        assert all(np.array_equal(obs[a], now[a]) for a in obs)
        again = episode(fresh, actions[5:])
        for (o1, r1), (o2, r2) in zip(later, again):
            assert all(np.array_equal(o1[a], o2[a]) for a in o1)
            assert r1 == r2
        assert all(np.array_equal(next_start[a], o) for a, o in fresh.reset()[0].items())


def test_the_env_refuses_a_state_of_another_kind():
    from swarmfind.env import parallel_env

    env = parallel_env(SWARM10, backend="ideal")
    env.reset(seed=0)
    state = env.save_state()
    with pytest.raises(ValueError, match="on ideal, and this one is on rapier"):
        parallel_env(SWARM10, backend="rapier").reset(options={"state": state})
    with pytest.raises(ValueError, match="action_mode"):
        parallel_env(SWARM10, backend="ideal", action_mode="force").reset(options={"state": state})
    with pytest.raises(ValueError, match="not an env state"):
        parallel_env(SWARM10, backend="ideal").reset(options={"state": {"simulation": b""}})


def test_one_env_of_a_vecenv_resets_to_a_saved_state():
    from swarmfind.env import parallel_env

    options = dict(backend="ideal", reset_jitter=0.5, max_cycles=30)
    env = parallel_env(NOISY, **options)
    env.reset(seed=3)
    rng = np.random.default_rng(1)
    agents = env.possible_agents
    actions = rng.uniform(-2, 2, (12, len(agents), 2))
    as_dict = [dict(zip(agents, a)) for a in actions]
    episode(env, as_dict[:4])
    state = env.save_state()
    now = np.stack([env._observations()[a] for a in agents])
    later = episode(env, as_dict[4:])

    vec = swarmfind.VecEnv(NOISY, 2, threads=1, **options)
    vec.reset(seed=0)
    untouched = vec._batch.positions(0)
    first = vec.reset_at(1, state=state)
    assert np.array_equal(first, now)
    assert np.array_equal(vec._batch.positions(0), untouched)
    for t, (o, r) in enumerate(later):
        obs, rewards, *_ = vec.step(np.stack([actions[4 + t], actions[4 + t]]))
        assert np.array_equal(obs[1], np.stack([o[a] for a in agents])), t
        assert np.array_equal(rewards[1], [r[a] for a in agents]), t
    # Its own states go back into it, and into the PettingZoo env.
    saved = vec.save_state(1)
    at_save = vec._obs[1].copy()
    step = np.stack([actions[0], actions[0]])
    after = vec.step(step)[0][1]
    assert np.array_equal(vec.reset_at(1, state=saved), at_save)
    assert np.array_equal(vec.step(step)[0][1], after)
    back = parallel_env(NOISY, **options)
    obs, _ = back.reset(options={"state": saved})
    assert np.array_equal(np.stack([obs[a] for a in agents]), at_save)
    # A state of another backend: refused, and env 1 is as it was.
    other = parallel_env(NOISY, **dict(options, backend="rapier"))
    other.reset(seed=0)
    before = vec._batch.positions(1)
    with pytest.raises(ValueError, match="rapier"):
        vec.reset_at(1, state=other.save_state())
    assert np.array_equal(vec._batch.positions(1), before)
