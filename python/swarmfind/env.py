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
The other options: ``backend`` ("rapier"), ``require_no_contact`` (False),
``threads`` (1: each simulation step on that many threads, the same numbers).

Saving: ``save_state()`` is the env's state now (a dict of plain values:
the simulation's checkpoint bytes, the env step count, the episode's generator
and sensing seed, the contacts counted), ``save(path)`` pickles it to a file;
``reset(options={"state": state_or_path})`` puts the env back in it: the
observations are those at the save, and the same actions give the same
observations and rewards as the env saved would have. The state carries its
scenario (the episode's, jittered and seeded), so it loads in another process
without the scenario file; it must be of an env of the same ``backend``,
``action_mode`` and number of robots (``ValueError`` otherwise). With a
``seed`` too, the seed seeds the action spaces only: the generator and the
sensing streams are the state's. ``swarmfind.VecEnv.reset_at(i, state=...)``
takes the same states. A file of ``save`` is a pickle: load only your own.

Observations and rewards are computed in Rust (``Simulation.observations`` and
``Simulation.rewards``), by the code that ``swarmfind.VecEnv`` runs too.
"""

from __future__ import annotations

import copy
import functools
import os
import pickle
from typing import Any, Dict, Optional, Union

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
from ._episodes import Options, episode_scenario

class SwarmEnv(ParallelEnv):
    """See the module's documentation."""

    metadata = {"name": "swarmfind_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, scenario_or_path, *, threads: int = 1, **options):
        # The options (their defaults in _episodes.Options and the module's docs) are
        # the VecEnv's too; an unknown one is a TypeError.
        self.scenario = _scenario(scenario_or_path)
        if int(threads) < 1:
            raise ValueError(f"threads must be 1 or more, got {threads}")
        self.threads = int(threads)
        self.options = o = Options(self.scenario, **options)
        for name in Options.SHARED:
            setattr(self, name, getattr(o, name))
        n = self.scenario.n_robots
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._obs_space = spaces.Box(-np.inf, np.inf, (o.width,), np.float32)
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
        state = (options or {}).get("state")
        if state is not None:
            return self._reset_to(state)
        scenario = episode_scenario(self.scenario, self.np_random, self.reset_jitter, self._sensing_base, self._episode)
        self._episode += 1
        controller = "none" if self.action_mode == "force" else None
        self.sim = Simulation(
            scenario,
            backend=self.backend,
            controller=controller,
            require_no_contact=self.require_no_contact,
            threads=self.threads,
        )
        self.agents = list(self.possible_agents)
        self._cycles = 0
        self._contacts_seen = 0
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions: Dict[str, Any]):
        if self.sim is None or not self.agents:
            raise RuntimeError("step() after the episode ended: call reset()")
        failed = None
        force = self._forces(actions)
        try:
            self.sim.step(self.steps_per_action, extra_force=force)
        except SimulationError as e:
            failed = str(e)
        self._cycles += 1
        obs = self._observations()
        rewards = self._rewards()
        done_trunc = self._cycles >= self.max_cycles
        terminations = dict.fromkeys(self.agents, failed is not None)
        truncations = dict.fromkeys(self.agents, done_trunc and failed is None)
        infos = {a: ({"failure": failed} if failed else {}) for a in self.agents}
        if failed is not None or done_trunc:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def save_state(self) -> Dict[str, Any]:
        """The env's state now, for ``reset(options={"state": ...})`` (see the
        module's documentation); ``SimulationError`` if its simulation failed."""
        if self.sim is None:
            raise RuntimeError("save_state() before reset()")
        return {
            "simulation": self.sim.to_bytes(),
            "cycles": self._cycles,
            "contacts_seen": self._contacts_seen,
            "agents": list(self.agents),
            "np_random": copy.deepcopy(self.np_random),
            "sensing_base": self._sensing_base,
            "episode": self._episode,
        }

    def save(self, path) -> None:
        """Pickles :meth:`save_state` to ``path`` (atomically: a temporary file
        beside it, then renamed)."""
        p = os.fspath(path)
        tmp = os.path.join(os.path.dirname(os.path.abspath(p)), f".{os.path.basename(p)}.tmp")
        with open(tmp, "wb") as f:
            pickle.dump(self.save_state(), f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, p)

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

    def _reset_to(self, state: Union[Dict[str, Any], str, "os.PathLike[str]"]):
        """reset() to a state of :meth:`save_state` (or the file of :meth:`save`)."""
        state, name = _read_state(state)
        sim = Simulation.from_bytes(state["simulation"], threads=self.threads, name=name)
        check_state_fits(sim, self.backend, self.action_mode, self.scenario.n_robots, name)
        self.sim = sim
        self.agents = [a for a in state["agents"] if a in self._index]
        self._cycles = int(state["cycles"])
        self._contacts_seen = int(state["contacts_seen"])
        self.np_random = copy.deepcopy(state["np_random"])
        self._sensing_base = state["sensing_base"]
        self._episode = int(state["episode"])
        return self._observations(), {a: {} for a in self.agents}

    def _forces(self, actions: Dict[str, Any]) -> np.ndarray:
        """The (N, 2) extra forces of an env step: each agent's action, clipped
        (clip is per element, so one clip of all is the same as one each)."""
        n = self.scenario.n_robots
        values = list(actions.values())
        if list(actions) == self.possible_agents and not any(u is None for u in values):
            # Every agent, in order: one array of all the actions at once.
            try:
                all_actions = np.asarray(values, dtype=np.float64)
            except ValueError:  # ragged actions: the general path below
                all_actions = None
            if all_actions is not None and all_actions.shape == (n, 2):
                return np.clip(all_actions, -self.max_force, self.max_force)
        force = np.zeros((n, 2))
        for a, u in actions.items():
            if u is not None and a in self._index:
                force[self._index[a]] = np.clip(np.asarray(u, dtype=np.float64), -self.max_force, self.max_force)
        return force

    def _observations(self) -> Dict[str, np.ndarray]:
        # Computed in Rust (Simulation.observations), as the VecEnv's are.
        o = self.sim.observations(self.k)
        if len(self.agents) == len(o):  # every agent alive: rows in agent order
            return dict(zip(self.agents, o))
        return {a: o[self._index[a]] for a in self.agents}

    def _rewards(self) -> Dict[str, float]:
        r = self.sim.rewards(
            self.r0, self.spacing_weight, self.tracking_weight, self.contact_penalty, since=self._contacts_seen
        )
        self._contacts_seen = self.sim.n_contacts
        if len(self.agents) == len(r):
            return dict(zip(self.agents, r.tolist()))
        return {a: float(r[self._index[a]]) for a in self.agents}


_STATE_KEYS = ("simulation", "cycles", "contacts_seen", "agents", "np_random", "sensing_base", "episode")


def _read_state(state: Any) -> "tuple[Dict[str, Any], str]":
    """A state of ``save_state``, or the file of ``save`` read, with the name
    its errors give it; ValueError naming what it lacks."""
    name = "(state)"
    if isinstance(state, (str, os.PathLike)):
        name = os.fspath(state)
        with open(name, "rb") as f:
            state = pickle.load(f)
    return _checked_state(state, name), name


def _checked_state(state: Any, name: str) -> Dict[str, Any]:
    """A state of ``save_state``, or ValueError naming what it lacks."""
    if not isinstance(state, dict) or any(k not in state for k in _STATE_KEYS):
        missing = [k for k in _STATE_KEYS if not isinstance(state, dict) or k not in state]
        raise ValueError(f"{name}: not an env state of save_state(): it lacks {missing}")
    return state


def check_state_fits(sim, backend: str, action_mode: str, n_robots: int, name: str) -> None:
    """ValueError unless ``sim`` (of a saved state) is of an env of this kind."""
    if sim.backend != backend:
        raise ValueError(f"{name}: saved from an env on {sim.backend}, and this one is on {backend}")
    force = sim.controller == "none"
    if force != (action_mode == "force"):
        saved = "force" if force else "extra"
        raise ValueError(f"{name}: saved from an env of action_mode={saved!r}, and this one is {action_mode!r}")
    if sim.scenario.n_robots != n_robots:
        raise ValueError(f"{name}: saved from an env of {sim.scenario.n_robots} robots, and this one has {n_robots}")


def parallel_env(scenario_or_path, **options) -> SwarmEnv:
    """A PettingZoo ParallelEnv over a scenario (a path, TOML text or a Scenario);
    ``options`` are :class:`SwarmEnv`'s keyword arguments (see the module's
    documentation for the observation, action and reward)."""
    return SwarmEnv(scenario_or_path, **options)


def raw_env(scenario_or_path, **options):
    """The env of :func:`parallel_env` as a PettingZoo AEC env (agents act in turn)."""
    return parallel_to_aec(parallel_env(scenario_or_path, **options))


def vector_env(scenario_or_path, num_envs: int, **options):
    """:class:`swarmfind.VecEnv`: ``num_envs`` copies of the env stepped together in Rust."""
    from .vector import VecEnv

    return VecEnv(scenario_or_path, num_envs, **options)


def env(scenario_or_path, **options):
    """:func:`raw_env` inside PettingZoo's ``OrderEnforcingWrapper``, PettingZoo's
    usual ``env()``."""
    return wrappers.OrderEnforcingWrapper(raw_env(scenario_or_path, **options))
