"""A PettingZoo ParallelEnv over a swarmfind scenario: one agent per robot.

``parallel_env(scenario_or_path, **options)`` -> :class:`SwarmEnv`. Needs
``pettingzoo`` and ``gymnasium`` (``pip install 'swarmfind[env]'``).

Agents ``robot_0 ... robot_{N-1}``. Each env step holds the agents' actions for
``steps_per_action`` simulation steps (default 10, i.e. 0.1 s at dt = 0.01 s).

Action (``Box(-max_force, max_force, (2,), float32)``, N): with
``action_mode="extra"`` (the default) a force added to the built-in controller's
(the scenario's, the paper's by default); with ``action_mode="force"`` the whole
force on the robot (no built-in controller).

Observation (``Box(-inf, inf, (5 + 5 k,), float32)``, ``k = k_neighbours``,
default 4): the robot's own position and velocity relative to the target's
``(x - x_t, y - y_t, vx - vx_t, vy - vy_t)`` and its membership flag (1 member,
0 free); then, for its k nearest sensed neighbours (within the controller's
range, nearest first), ``(x_j - x_i, y_j - y_i, vx_j - vx_i, vy_j - vy_i, 1)``;
rows for missing neighbours are zeros (the last entry says which rows are real).
Under imperfect sensing (a ``[sensing]`` table) the neighbours and their states
are the sensed ones (``State.neighbour_positions`` / ``neighbour_velocities``:
noise, delay, loss), as the built-in controller sees them.

Reward of robot i, after each env step (defaults in brackets):

    r_i = - spacing_weight [1] * e_i
          - tracking_weight [1] * |centroid - target|
          - contact_penalty [100] * (new contacts of robot i during the env step)

with ``e_i`` the mean of ``|d_ij - r0|`` over i's sensed neighbours (``r0`` when it
has none) and the centroid that of all robots, as in metrics.csv.

Episodes: truncated for every agent after ``max_cycles`` env steps (default: the
scenario's duration); terminated for every agent if the simulation fails (a
non-finite state; with ``require_no_contact=True`` also the first contact).

Seeding: ``reset(seed=s)`` seeds the env's ``np_random`` (Gymnasium's
``seeding.np_random``), every action space, and the scenario's ``[sensing]``
noise and loss streams (a seed drawn from ``s`` and the episode number, so the
resets after it differ and replay the same); ``reset_jitter`` (m, default 0:
the scenario's own start, deterministic) adds uniform noise in
``[-reset_jitter, reset_jitter]`` from ``np_random`` to every initial coordinate.
An env never seeded runs its first episode on the scenario's own seed.

Rendering: ``render_mode="rgb_array"`` makes ``render()`` return the current
state as an (H, W, 3) uint8 frame of ``render_size`` (default (640, 480)):
robots (members blue, free orange), links, obstacles and the target, drawn in
Rust (``Simulation.render``).

``state()`` (``state_space``, ``Box(-inf, inf, (4 N,), float64)``): every
robot's ``(x, y, vx, vy)``, true, flattened. ``env()`` and ``raw_env()`` give the
same env in PettingZoo's AEC form (``raw_env``: ``parallel_to_aec``; ``env``:
with PettingZoo's order-enforcing wrapper), as PettingZoo's own envs do.
The other options: ``backend`` ("rapier"), ``require_no_contact`` (False).
"""

from __future__ import annotations

import functools
from typing import Any, Dict, Optional, Tuple

import numpy as np

try:
    from gymnasium import spaces
    from gymnasium.utils import seeding
    from pettingzoo import ParallelEnv
    from pettingzoo.utils import wrappers
    from pettingzoo.utils.conversions import parallel_to_aec
except ImportError as e:  # pragma: no cover - exercised only without the extras
    raise ImportError(
        "swarmfind.env needs pettingzoo and gymnasium: pip install 'swarmfind[env]'"
    ) from e

from . import Simulation, SimulationError, _scenario

OBS_OWN = 5
OBS_PER_NEIGHBOUR = 5


class SwarmEnv(ParallelEnv):
    """See the module's documentation."""

    metadata = {"name": "swarmfind_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(
        self,
        scenario_or_path,
        *,
        backend: str = "rapier",
        action_mode: str = "extra",
        max_force: float = 10.0,
        k_neighbours: int = 4,
        steps_per_action: int = 10,
        max_cycles: Optional[int] = None,
        spacing_weight: float = 1.0,
        tracking_weight: float = 1.0,
        contact_penalty: float = 100.0,
        reset_jitter: float = 0.0,
        require_no_contact: bool = False,
        render_mode: Optional[str] = None,
        render_size: Tuple[int, int] = (640, 480),
    ):
        if action_mode not in ("extra", "force"):
            raise ValueError(f"action_mode must be 'extra' or 'force', got {action_mode!r}")
        if not (max_force > 0 and np.isfinite(max_force)):
            raise ValueError(f"max_force must be a positive number, got {max_force}")
        if k_neighbours < 0 or steps_per_action < 1:
            raise ValueError("k_neighbours must be >= 0 and steps_per_action >= 1")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        width, height = render_size
        if not (int(width) >= 1 and int(height) >= 1):
            raise ValueError(f"render_size must be (width, height) of 1 pixel or more, got {render_size!r}")
        self.scenario = _scenario(scenario_or_path)
        self.backend = backend
        self.action_mode = action_mode
        self.max_force = float(max_force)
        self.k = int(k_neighbours)
        self.steps_per_action = int(steps_per_action)
        self.max_cycles = (
            int(max_cycles) if max_cycles is not None else max(1, self.scenario.steps // self.steps_per_action)
        )
        self.spacing_weight = float(spacing_weight)
        self.tracking_weight = float(tracking_weight)
        self.contact_penalty = float(contact_penalty)
        self.reset_jitter = float(reset_jitter)
        self.require_no_contact = bool(require_no_contact)
        self.render_mode = render_mode
        self.render_size = (int(width), int(height))
        self.r0 = self.scenario.desired_distance
        n = self.scenario.n_robots
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._obs_space = spaces.Box(-np.inf, np.inf, (OBS_OWN + OBS_PER_NEIGHBOUR * self.k,), np.float32)
        self._act_spaces = {
            a: spaces.Box(-self.max_force, self.max_force, (2,), np.float32) for a in self.possible_agents
        }
        self.state_space = spaces.Box(-np.inf, np.inf, (4 * n,), np.float64)
        self.np_random, _ = seeding.np_random(None)
        self.sim: Optional[Simulation] = None
        self._cycles = 0
        # The seed of the [sensing] noise and loss streams: (base, episode).
        self._sensing_base: Optional[int] = None
        self._episode = 0

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_spaces[agent]

    # ------------------------------------------------------------------ API

    def reset(self, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        if seed is not None:
            self.np_random, _ = seeding.np_random(seed)
            for k, a in enumerate(self.possible_agents):
                self._act_spaces[a].seed(seed + 1 + k)
            self._sensing_base, self._episode = int(seed), 0
        scenario = self.scenario
        if self.reset_jitter > 0:
            p = scenario.initial_positions
            p = p + self.np_random.uniform(-self.reset_jitter, self.reset_jitter, p.shape)
            scenario = scenario.with_initial_state(p)
        if self._sensing_base is not None or self._episode > 0:
            # Every episode its own sensing streams, a function of the reset seed
            # (or of the scenario's seed before any) and the episode number; the
            # first episode of an env never seeded keeps the scenario's own.
            base = self.scenario.seed if self._sensing_base is None else self._sensing_base
            entropy = [base % 2**64, self._episode]
            scenario = scenario.with_seed(int(np.random.SeedSequence(entropy).generate_state(1, np.uint64)[0]))
        self._episode += 1
        controller = "none" if self.action_mode == "force" else None
        self.sim = Simulation(
            scenario,
            backend=self.backend,
            controller=controller,
            require_no_contact=self.require_no_contact,
        )
        self.agents = list(self.possible_agents)
        self._cycles = 0
        self._contacts_seen = 0
        state = self.sim.state()
        obs = self._observations(state)
        return obs, {a: {} for a in self.agents}

    def step(self, actions: Dict[str, Any]):
        if self.sim is None or not self.agents:
            raise RuntimeError("step() after the episode ended: call reset()")
        n = self.scenario.n_robots
        force = np.zeros((n, 2))
        for a, u in actions.items():
            if a in self._index and u is not None:
                force[self._index[a]] = np.clip(np.asarray(u, dtype=np.float64), -self.max_force, self.max_force)
        failed = None
        try:
            self.sim.step(self.steps_per_action, extra_force=force)
        except SimulationError as e:
            failed = str(e)
        self._cycles += 1
        state = self.sim.state()
        obs = self._observations(state)
        rewards = self._rewards(state)
        done_trunc = self._cycles >= self.max_cycles
        terminations = {a: failed is not None for a in self.agents}
        truncations = {a: done_trunc and failed is None for a in self.agents}
        infos = {a: ({"failure": failed} if failed else {}) for a in self.agents}
        if failed is not None or done_trunc:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def render(self):
        """With ``render_mode="rgb_array"``, the current state as an (H, W, 3)
        uint8 frame (``Simulation.render``); otherwise None."""
        if self.render_mode != "rgb_array":
            return None
        if self.sim is None:
            raise RuntimeError("render() before reset()")
        width, height = self.render_size
        return self.sim.render(width, height)

    def close(self):
        self.sim = None

    def state(self) -> np.ndarray:
        """The global state: every robot's (x, y, vx, vy), flattened."""
        if self.sim is None:
            raise RuntimeError("state() before reset()")
        return np.concatenate([self.sim.positions, self.sim.velocities], axis=1).ravel()

    # ------------------------------------------------------------------ parts

    def _observations(self, state) -> Dict[str, np.ndarray]:
        p, v = state.positions, state.velocities
        pt, vt = state.target_position, state.target_velocity
        members = state.members
        off = state.neighbour_offsets
        # What each robot senses of its neighbours (noisy, delayed under [sensing]).
        sp, sv = state.neighbour_positions, state.neighbour_velocities
        out = {}
        for a in self.agents:
            i = self._index[a]
            o = np.zeros(OBS_OWN + OBS_PER_NEIGHBOUR * self.k, dtype=np.float32)
            o[0:2] = p[i] - pt
            o[2:4] = v[i] - vt
            o[4] = 1.0 if members[i] else 0.0
            row = slice(off[i], off[i + 1])
            if self.k and off[i + 1] > off[i]:
                d = np.linalg.norm(sp[row] - p[i], axis=1)
                nearest = np.argsort(d, kind="stable")[: self.k]
                rows = np.zeros((len(nearest), OBS_PER_NEIGHBOUR))
                rows[:, 0:2] = sp[row][nearest] - p[i]
                rows[:, 2:4] = sv[row][nearest] - v[i]
                rows[:, 4] = 1.0
                o[OBS_OWN : OBS_OWN + rows.size] = rows.ravel()
            out[a] = o
        return out

    def _rewards(self, state) -> Dict[str, float]:
        p = state.positions
        off, idx = state.neighbour_offsets, state.neighbour_indices
        tracking = float(np.linalg.norm(p.mean(axis=0) - state.target_position))
        contacts = self.sim.contacts
        new = slice(self._contacts_seen, len(contacts["t_start"]))
        per_robot = np.zeros(len(p))
        for body in list(contacts["a"][new]) + list(contacts["b"][new]):
            if body.startswith("robot:"):
                per_robot[int(body.split(":")[1])] += 1
        self._contacts_seen = len(contacts["t_start"])
        rewards = {}
        for a in self.agents:
            i = self._index[a]
            nb = idx[off[i] : off[i + 1]]
            spacing = float(np.mean(np.abs(np.linalg.norm(p[nb] - p[i], axis=1) - self.r0))) if len(nb) else self.r0
            rewards[a] = -float(
                self.spacing_weight * spacing + self.tracking_weight * tracking + self.contact_penalty * per_robot[i]
            )
        return rewards


def parallel_env(scenario_or_path, **options) -> SwarmEnv:
    """A PettingZoo ParallelEnv over a scenario (a path, TOML text or a Scenario);
    ``options`` are :class:`SwarmEnv`'s keyword arguments (see the module's
    documentation for the observation, action and reward)."""
    return SwarmEnv(scenario_or_path, **options)


def raw_env(scenario_or_path, **options):
    """The env of :func:`parallel_env` as a PettingZoo AEC env (agents act in turn)."""
    return parallel_to_aec(parallel_env(scenario_or_path, **options))


def env(scenario_or_path, **options):
    """:func:`raw_env` inside PettingZoo's ``OrderEnforcingWrapper``, PettingZoo's
    usual ``env()``."""
    return wrappers.OrderEnforcingWrapper(raw_env(scenario_or_path, **options))
