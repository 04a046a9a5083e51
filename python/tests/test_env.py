"""swarmfind.env.parallel_env: the PettingZoo API test, seeding, observations and rewards."""

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import swarmfind  # noqa: E402
from swarmfind.env import parallel_env  # noqa: E402
from conftest import scenario  # noqa: E402


@pytest.mark.parametrize("mode,backend", [("extra", "rapier"), ("force", "ideal")])
def test_parallel_api(mode, backend):
    env = parallel_env(scenario("paper_fig10.toml"), action_mode=mode, backend=backend)
    parallel_api_test(env, num_cycles=30)


def test_seeded_resets_are_reproducible():
    parallel_seed_test(lambda: parallel_env(scenario("paper_fig8_9.toml"), max_cycles=10, reset_jitter=0.5))
    env = parallel_env(scenario("paper_fig8_9.toml"), reset_jitter=0.5)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not all(np.array_equal(a[k], c[k]) for k in a)


def noisy_fig8_9() -> str:
    text = open(scenario("paper_fig8_9.toml")).read()
    return text + "\n[sensing]\nposition_noise = 0.5\ndrop_probability = 0.2\n"


def test_the_reset_seed_seeds_the_sensing_noise_and_loss():
    env = parallel_env(noisy_fig8_9(), backend="ideal")
    zero = {a: np.zeros(2, dtype=np.float32) for a in env.possible_agents}

    def episode(seed):
        env.reset(seed=seed)
        return [env.step(zero)[0] for _ in range(5)]

    def same(a, b):
        return all(np.array_equal(x[k], y[k]) for x, y in zip(a, b) for k in x)

    s0, s0_again, s1 = episode(0), episode(0), episode(1)
    assert same(s0, s0_again)
    assert not same(s0, s1), "seeds 0 and 1 must sense differently"
    # The resets after a seeded one go on with new streams, the same each time.
    env.reset(seed=0)
    env.reset()
    second = [env.step(zero)[0] for _ in range(5)]
    env.reset(seed=0)
    env.reset()
    assert same(second, [env.step(zero)[0] for _ in range(5)])
    assert not same(second, s0)
    # Never seeded: the first episode senses as a plain Simulation of the scenario.
    fresh = parallel_env(noisy_fig8_9(), backend="ideal", steps_per_action=1)
    fresh.reset()
    sim = swarmfind.Simulation(noisy_fig8_9(), backend="ideal")
    fresh.step({a: np.zeros(2, dtype=np.float32) for a in fresh.agents})
    sim.step(1)
    assert np.array_equal(fresh.sim.state().neighbour_positions, sim.state().neighbour_positions)


def test_state_space_and_the_aec_constructors():
    from pettingzoo.test import api_test

    from swarmfind.env import env as aec_env
    from swarmfind.env import raw_env

    e = parallel_env(scenario("paper_fig10.toml"), backend="ideal")
    e.reset(seed=0)
    st = e.state()
    assert st.shape == e.state_space.shape == (4 * e.scenario.n_robots,)
    assert e.state_space.contains(st)
    assert np.array_equal(st[:2], e.sim.positions[0]) and np.array_equal(st[2:4], e.sim.velocities[0])
    api_test(aec_env(scenario("paper_fig10.toml"), backend="ideal", max_cycles=5), num_cycles=20)
    raw = raw_env(scenario("paper_fig10.toml"), backend="ideal")
    raw.reset(seed=1)
    assert raw.agents == e.possible_agents


def test_zero_extra_actions_follow_the_builtin_controller():
    env = parallel_env(scenario("paper_fig8_9.toml"), steps_per_action=10, backend="ideal")
    env.reset(seed=0)
    zero = {a: np.zeros(2, dtype=np.float32) for a in env.agents}
    for _ in range(20):
        env.step(zero)
    sim = swarmfind.Simulation(scenario("paper_fig8_9.toml"), backend="ideal")
    sim.step(200)
    assert np.array_equal(env.sim.positions, sim.positions)


def test_observation_and_reward_by_hand():
    # Robots 0 and 1 are 15 m apart; robot 2 is 100 m from robot 1 (no neighbour).
    text = """
duration = 1.0
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [15.0, 0.0]
[[robots]]
position = [115.0, 0.0]
[target]
kind = "linear"
p0 = [10.0, 30.0]
velocity = [1.0, 0.0]
"""
    env = parallel_env(text, k_neighbours=2, backend="ideal", contact_penalty=100.0)
    obs, infos = env.reset()
    assert env.observation_space("robot_0").shape == (15,)
    o = obs["robot_0"]
    assert o.dtype == np.float32
    # own: p - p_t, v - v_t, member (3 robots: >= 1 neighbour)
    assert o[:5].tolist() == [-10.0, -30.0, -1.0, 0.0, 1.0]
    # nearest neighbour: robot 1, at (+15, 0), same velocity; the second row padded
    assert o[5:10].tolist() == [15.0, 0.0, 0.0, 0.0, 1.0]
    assert o[10:15].tolist() == [0.0] * 5
    assert obs["robot_2"][4:].tolist() == [0.0] * 11
    # reward with the sim's state after a step: spacing | |p0 - p1| - r0 | and r0 for a
    # robot without neighbours, tracking |centroid - target|
    _, rew, term, trunc, _ = env.step({})
    s = env.sim.state()
    p, pt = s.positions, s.target_position
    tracking = np.linalg.norm(p.mean(axis=0) - pt)
    d01 = np.linalg.norm(p[0] - p[1])
    assert rew["robot_0"] == pytest.approx(-(abs(d01 - 20.0) + tracking))
    assert rew["robot_2"] == pytest.approx(-(20.0 + tracking))
    assert not any(term.values()) and not any(trunc.values())


def test_contacts_are_penalised():
    env = parallel_env(scenario("collide.toml"), backend="rapier", contact_penalty=1000.0, spacing_weight=0.0,
                       tracking_weight=0.0)
    env.reset()
    worst = 0.0
    while env.agents:
        _, rew, _, _, _ = env.step({})
        worst = min(worst, min(rew.values()))
    assert env.sim.n_contacts > 0
    assert worst <= -1000.0


def test_bad_options_are_rejected():
    with pytest.raises(ValueError, match="action_mode"):
        parallel_env(scenario("paper_fig8_9.toml"), action_mode="torque")
    with pytest.raises(TypeError):
        parallel_env(scenario("paper_fig8_9.toml"), no_such_option=1)


def test_rgb_array_frames_show_the_robots_where_they_are():
    env = parallel_env(scenario("paper_fig10.toml"), backend="ideal", render_mode="rgb_array", render_size=(400, 300))
    env.reset(seed=0)
    zero = {a: np.zeros(2, dtype=np.float32) for a in env.agents}
    for _ in range(30):
        env.step(zero)
    frame = env.render()
    assert frame.shape == (300, 400, 3) and frame.dtype == np.uint8
    # Drawn in a view of our own: the robots and the target, 50 m around,
    # fitted and centred, y up.
    p, target = env.sim.positions, env.sim.state().target_position
    pts = np.vstack([p, target[None, :]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    view = (*(lo - 50.0), *(hi + 50.0))
    frame = env.sim.render(400, 300, view=view)
    size = np.array([view[2] - view[0], view[3] - view[1]])
    scale = min(400 / size[0], 300 / size[1])
    offset = (np.array([400, 300]) - size * scale) / 2
    member, free = np.array([31, 119, 180]), np.array([255, 127, 14])
    for i, pos in enumerate(p):
        col, row = offset[0] + (pos[0] - view[0]) * scale, 300 - (offset[1] + (pos[1] - view[1]) * scale)
        colour = frame[int(round(row)), int(round(col))]
        expected = member if env.sim.members[i] else free
        assert np.array_equal(colour, expected), (i, colour)
    # a corner of the view is background
    assert frame[0, 0].tolist() == [255, 255, 255]
    plain = parallel_env(scenario("paper_fig10.toml"), backend="ideal")
    plain.reset(seed=0)
    assert plain.render() is None
    with pytest.raises(ValueError, match="render_mode"):
        parallel_env(scenario("paper_fig10.toml"), render_mode="human")
    with pytest.raises(ValueError, match="view"):
        env.sim.render(10, 10, view=(1.0, 0.0, 0.0, 1.0))
