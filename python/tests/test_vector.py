"""swarmfind.VecEnv: the batch equals E separate parallel_envs to the bit; the
observations and rewards computed in Rust equal their definition in numpy."""

import numpy as np
import pytest

import swarmfind
from conftest import scenario

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from swarmfind.env import parallel_env, vector_env  # noqa: E402


def noisy(name: str) -> str:
    """A scenario with imperfect sensing: noise, delay and loss."""
    text = open(scenario(name)).read()
    return text + "\n[sensing]\nposition_noise = 0.3\nvelocity_noise = 0.1\ndelay = 0.2\ndrop_probability = 0.1\n"


def agent_actions(a, i, n):
    return {f"robot_{j}": a[i, j] for j in range(n)}


@pytest.mark.parametrize("backend", ["ideal", "rapier"])
def test_the_batch_is_e_parallel_envs_to_the_bit(backend):
    e, options = 3, dict(backend=backend, reset_jitter=0.5, max_cycles=6, steps_per_action=5, k_neighbours=3)
    text = noisy("paper_fig10.toml")
    v = swarmfind.VecEnv(text, e, threads=2, **options)
    n = v.n_agents
    envs = [parallel_env(text, **options) for _ in range(e)]
    obs, _ = v.reset(seed=7)
    singles = [env.reset(seed=7 + i)[0] for i, env in enumerate(envs)]
    assert obs.shape == (e, n, 5 + 5 * 3) and obs.dtype == np.float32
    for i in range(e):
        assert np.array_equal(obs[i], np.stack([singles[i][f"robot_{j}"] for j in range(n)]))
    rng = np.random.default_rng(1)
    ends = 0
    # 15 steps: two episode ends (after 6 and 12 steps), each auto-reset in the batch.
    for _ in range(15):
        a = rng.uniform(-12.0, 12.0, (e, n, 2)).astype(np.float32)
        obs, rew, term, trunc, info = v.step(a)
        assert rew.shape == term.shape == trunc.shape == (e, n)
        for i, env in enumerate(envs):
            o, r, te, tr, _ = env.step(agent_actions(a, i, n))
            assert np.array_equal(rew[i], [r[f"robot_{j}"] for j in range(n)])
            assert np.array_equal(term[i], [te[f"robot_{j}"] for j in range(n)])
            assert np.array_equal(trunc[i], [tr[f"robot_{j}"] for j in range(n)])
            if not env.agents:
                ends += 1
                assert info["_final_observation"][i]
                final = info["final_observation"][i]
                assert np.array_equal(final, np.stack([o[f"robot_{j}"] for j in range(n)]))
                o, _ = env.reset()
            assert np.array_equal(obs[i], np.stack([o[f"robot_{j}"] for j in range(n)]))
    assert ends == 2 * e


def test_failures_end_and_restart_episodes_as_in_parallel_env():
    # collide.toml's robots touch at t = 4.2 s: a failure under require_no_contact.
    options = dict(backend="rapier", require_no_contact=True, steps_per_action=50)
    v = swarmfind.VecEnv(scenario("collide.toml"), 2, **options)
    envs = [parallel_env(scenario("collide.toml"), **options) for _ in range(2)]
    obs, _ = v.reset(seed=5)
    for i, env in enumerate(envs):
        env.reset(seed=5 + i)
    n, failures = v.n_agents, 0
    zero = np.zeros((2, n, 2))
    for _ in range(20):
        obs, rew, term, trunc, info = v.step(zero)
        for i, env in enumerate(envs):
            o, r, te, tr, inf = env.step({})
            assert np.array_equal(rew[i], [r[f"robot_{j}"] for j in range(n)])
            assert np.array_equal(term[i], [te[f"robot_{j}"] for j in range(n)])
            assert np.array_equal(trunc[i], [tr[f"robot_{j}"] for j in range(n)])
            if term[i].any():
                failures += 1
                assert info["failure"][i] == inf["robot_0"]["failure"]
                assert np.array_equal(info["final_observation"][i], np.stack([o[f"robot_{j}"] for j in range(n)]))
                o, _ = env.reset()
            assert np.array_equal(obs[i], np.stack([o[f"robot_{j}"] for j in range(n)]))
    assert failures >= 2


def test_simulation_threads_change_nothing():
    for backend in ("ideal", "rapier"):
        one = swarmfind.Simulation(noisy("paper_fig10.toml"), backend=backend)
        two = swarmfind.Simulation(noisy("paper_fig10.toml"), backend=backend, threads=2)
        one.step(300)
        two.step(300)
        assert np.array_equal(one.positions, two.positions)
        assert np.array_equal(one.observations(4), two.observations(4))
    with pytest.raises(ValueError, match="threads"):
        swarmfind.Simulation(scenario("paper_fig10.toml"), controller=lambda s: np.zeros((7, 2)), threads=2)


def test_unseeded_envs_differ_and_seeded_ones_replay():
    v = swarmfind.VecEnv(noisy("paper_fig8_9.toml"), 3, backend="ideal")
    obs, _ = v.reset()
    obs, *_ = v.step(np.zeros((3, v.n_agents, 2)))
    assert not np.array_equal(obs[0], obs[1]) and not np.array_equal(obs[1], obs[2])
    v.reset(seed=9)
    a, *_ = v.step(np.zeros((3, v.n_agents, 2)))
    v.reset(seed=9)
    b, *_ = v.step(np.zeros((3, v.n_agents, 2)))
    assert np.array_equal(a, b)
    # The seeded action space samples the same actions again.
    v.reset(seed=4)
    x = v.action_space.sample()
    v.reset(seed=4)
    assert np.array_equal(x, v.action_space.sample())


def test_threads_change_nothing():
    def rollout(threads):
        v = swarmfind.VecEnv(noisy("paper_fig8_9.toml"), 5, backend="ideal", threads=threads, reset_jitter=1.0)
        v.reset(seed=0)
        rng = np.random.default_rng(2)
        out = []
        for _ in range(8):
            obs, rew, _, _, _ = v.step(rng.normal(0.0, 5.0, (5, v.n_agents, 2)))
            out.append((obs, rew))
        return out

    one, two = rollout(1), rollout(2)
    assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in zip(one, two))


def reference_observations(sim, k):
    """The observation as env.py defines it, in numpy (its former Python code)."""
    state = sim.state()
    p, v = state.positions, state.velocities
    pt, vt = state.target_position, state.target_velocity
    off = state.neighbour_offsets
    sp, sv = state.neighbour_positions, state.neighbour_velocities
    out = np.zeros((len(p), 5 + 5 * k), np.float32)
    for i in range(len(p)):
        o = out[i]
        o[0:2] = p[i] - pt
        o[2:4] = v[i] - vt
        o[4] = 1.0 if state.members[i] else 0.0
        row = slice(off[i], off[i + 1])
        if k and off[i + 1] > off[i]:
            d = np.linalg.norm(sp[row] - p[i], axis=1)
            nearest = np.argsort(d, kind="stable")[:k]
            rows = np.zeros((len(nearest), 5))
            rows[:, 0:2] = sp[row][nearest] - p[i]
            rows[:, 2:4] = sv[row][nearest] - v[i]
            rows[:, 4] = 1.0
            o[5 : 5 + rows.size] = rows.ravel()
    return out


def reference_rewards(sim, r0, since):
    state = sim.state()
    p = state.positions
    off, idx = state.neighbour_offsets, state.neighbour_indices
    tracking = np.linalg.norm(p.mean(axis=0) - state.target_position)
    c = sim.contacts
    hits = np.zeros(len(p))
    for body in list(c["a"][since:]) + list(c["b"][since:]):
        if body.startswith("robot:"):
            hits[int(body.split(":")[1])] += 1
    out = np.zeros(len(p))
    for i in range(len(p)):
        nb = idx[off[i] : off[i + 1]]
        spacing = np.mean(np.abs(np.linalg.norm(p[nb] - p[i], axis=1) - r0)) if len(nb) else r0
        out[i] = -(2.0 * spacing + 0.5 * tracking + 10.0 * hits[i])
    return out


@pytest.mark.parametrize("name", ["paper_fig10.toml", "collide.toml", "stress_1k.toml"])
def test_rust_observations_and_rewards_match_their_definition(name):
    text = noisy(name) if name != "collide.toml" else scenario(name)
    sim = swarmfind.Simulation(text, backend="rapier" if name == "collide.toml" else "ideal")
    r0 = sim.scenario.desired_distance
    since = 0
    # collide.toml's robots touch from t = 4.2 s.
    for _ in range(6 if name != "collide.toml" else 25):
        sim.step(20)
        assert np.array_equal(sim.observations(4), reference_observations(sim, 4))
        want = reference_rewards(sim, r0, since)
        got = sim.rewards(r0, 2.0, 0.5, 10.0, since=since)
        # numpy sums in its own (pairwise) order: equal to rounding.
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=0)
        since = sim.n_contacts
    if name == "collide.toml":
        assert sim.n_contacts > 0


def test_reset_at_seeds_and_failures():
    v = swarmfind.VecEnv(scenario("collide.toml"), 2, backend="rapier", require_no_contact=True, autoreset=False)
    v.reset(seed=3)
    zero = np.zeros((2, v.n_agents, 2))
    failed = None
    for _ in range(200):
        _, _, term, trunc, info = v.step(zero)
        if term.any():
            failed = info["failure"]
            break
    assert failed is not None and set(failed) == {0, 1}
    assert all("contact" in m for m in failed.values())
    with pytest.raises(RuntimeError, match="reset"):
        v.step(zero)
    # reset_at(i, seed) starts as env i of a batch reset with that seed - i.
    noisy_v = swarmfind.VecEnv(noisy("paper_fig8_9.toml"), 2, backend="ideal", reset_jitter=1.0)
    noisy_v.reset(seed=3)
    want, *_ = noisy_v.step(np.zeros((2, noisy_v.n_agents, 2)))
    noisy_v.reset_at(1, seed=11)
    noisy_v.reset_at(1, seed=4)
    got, *_ = noisy_v.step(np.zeros((2, noisy_v.n_agents, 2)))
    assert np.array_equal(got[1], want[1])
    v.reset_at(1, seed=4)
    with pytest.raises(RuntimeError, match="env 0"):
        v.step(zero)
    v.reset_at(0)
    v.step(zero)
    with pytest.raises(IndexError):
        v.reset_at(2)


def test_spaces_copies_and_bad_input():
    v = vector_env(scenario("paper_fig8_9.toml"), 4, backend="ideal", k_neighbours=2, copy=False)
    obs, _ = v.reset(seed=0)
    assert v.single_observation_space.shape == (v.n_agents, 15)
    assert v.observation_space.shape == (4, v.n_agents, 15) and v.observation_space.contains(obs)
    assert v.action_space.shape == (4, v.n_agents, 2)
    before = obs.copy()
    again, *_ = v.step(v.action_space.sample())
    assert again is obs and not np.array_equal(before, obs)  # copy=False: the one buffer
    # Any float dtype and array-likes; a wrong shape is a ValueError.
    v.step(np.zeros((4, v.n_agents, 2), np.float16))
    v.step(np.zeros((4, v.n_agents, 2), np.int32).tolist())
    with pytest.raises(ValueError, match="shape"):
        v.step(np.zeros((4, v.n_agents)))
    with pytest.raises(ValueError, match="num_envs"):
        swarmfind.VecEnv(scenario("paper_fig8_9.toml"), 0)
    with pytest.raises(ValueError, match="action_mode"):
        swarmfind.VecEnv(scenario("paper_fig8_9.toml"), 2, action_mode="torque")
    with pytest.raises(ValueError, match="seed"):
        v.reset(seed=[1, 2])
    with pytest.raises(RuntimeError, match="never reset"):
        swarmfind.VecEnv(scenario("paper_fig8_9.toml"), 2).step(np.zeros((2, 4, 2)))
    # The engine refuses buffers of the wrong shape or that it may not write.
    batch, n = v._batch, v.n_agents
    actions = np.zeros((4, n, 2))
    with pytest.raises(ValueError, match="shape"):
        batch.step(actions, np.zeros((4, 15, n), np.float32), np.zeros((4, n)))
    with pytest.raises((ValueError, TypeError)):  # a 1-D array is not even a 2-D one
        batch.step(actions, np.zeros((4, n, 15), np.float32), np.zeros(4 * n))
    with pytest.raises(ValueError, match="shape"):
        batch.step(actions, np.zeros((4, n, 15), np.float32), np.zeros((4, n + 1)))
    frozen = np.zeros((4, n, 15), np.float32)
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="writ"):
        batch.step(actions, frozen, np.zeros((4, n)))
    with pytest.raises(ValueError, match="k_neighbours"):
        v.sim_observations = swarmfind.Simulation(scenario("paper_fig8_9.toml")).observations(10**9)


def test_force_mode_and_frames():
    v = swarmfind.VecEnv(
        scenario("paper_fig10.toml"), 2, backend="ideal", action_mode="force", render_mode="rgb_array",
        render_size=(160, 120),
    )
    v.reset(seed=0)
    start = v.positions(0)
    push = np.zeros((2, v.n_agents, 2))
    push[0, :, 0] = 10.0
    for _ in range(3):
        v.step(push)
    # No built-in controller: env 1 (no force) does not move; env 0 drifts in +x.
    assert np.all(v.positions(0)[:, 0] > start[:, 0])
    assert np.array_equal(v.velocities(1), np.zeros((v.n_agents, 2)))
    frame = v.render(1)
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
