"""``swarmfind.VecEnv``: E copies of a scenario's env, stepped together in Rust.

``VecEnv(scenario_or_path, num_envs, *, threads=None, autoreset=True, copy=True,
**options)``; ``options`` are those of ``swarmfind.env.parallel_env`` (action
mode, ``k_neighbours``, reward weights, ``reset_jitter``, ``backend``, ...), and
each env is that env, with the same observations, rewards and episodes to the bit.
Needs only numpy (gymnasium for the ``*_space`` attributes).

The form is multi-agent and batch first, as VMAS's: every array has the env
axis first and the agent axis second, so ``obs[:, j]`` is agent ``j``'s batch
(VMAS's ``obs[j]``). For E envs of N robots with W = 5 + 5 k:

- ``reset(seed=None)`` -> ``(obs, infos)``, ``obs`` (E, N, W) float32;
- ``step(actions)`` with ``actions`` (E, N, 2), any float dtype or array-like
  (clipped to ``max_force``) -> ``(obs, rewards, terminations, truncations,
  infos)``: ``rewards`` (E, N) float64, ``terminations`` and ``truncations``
  (E, N) bool.

It is not a ``gymnasium.vector.VectorEnv``: that API has one reward per env, so
the N robots' rewards would have to be summed into one, and a robot's own
credit lost.

The E simulations step on a pool of ``threads`` workers (default: every core)
with the GIL released; the observations and rewards are computed in Rust and
written in place into arrays allocated once. With ``copy=True`` (the default)
``step`` and ``reset`` return copies of them; with ``copy=False`` the arrays
themselves, which the next call overwrites.

Seeding: ``reset(seed=s)`` seeds env i with ``s + i`` (or ``seed`` may be a list
of E seeds), as ``parallel_env(...).reset(seed=s + i)`` would: its ``reset_jitter``
noise and its ``[sensing]`` noise and loss streams; ``action_space`` is seeded
with ``s``. An env never seeded draws its own streams at random (E unseeded
parallel_envs would all replay the scenario's seed instead).
``reset_at(i, seed=None)`` resets one env.

Saving: ``save_state(i)`` is env i's state now, as ``parallel_env``'s
``save_state()`` (the same dict, interchangeable with it), and
``reset_at(i, state=...)`` puts env i back in such a state (or the file of
``parallel_env(...).save(path)``): the same observations then, and the same
ones and rewards after the same actions. The batch keeps no metrics: a
``Simulation`` loaded from its states' bytes starts its metrics afresh.

Episodes end as in ``parallel_env``: terminated when the simulation fails,
truncated after ``max_cycles`` steps. With ``autoreset=True`` an env that ended
is reset within the same ``step``: the returned ``obs`` is the new episode's
first, and ``infos["final_observation"]`` ((E, N, W), valid where
``infos["_final_observation"]`` is True) holds the last of the one that ended;
``infos["failure"]`` maps an env that failed to its error message. If the
auto-reset itself fails (a jittered start that touches under
``require_no_contact``, say), the env stays ended and ``infos["reset_failure"]``
maps it to the message. With ``autoreset=False``, or after such a failure,
stepping an env that ended raises ``RuntimeError`` until it is reset.

The arrays are written with the GIL released: with ``copy=False`` another
Python thread must not touch them during ``step``. A VecEnv is used from the
thread that made it.
"""

from __future__ import annotations

import copy
import os
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _scenario
from ._episodes import Options, episode_scenario, np_random
from ._swarmfind import EnvBatch, ScenarioError, SimulationError


class VecEnv:
    """See the module's documentation."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        scenario_or_path,
        num_envs: int,
        *,
        threads: Optional[int] = None,
        autoreset: bool = True,
        copy: bool = True,
        **options,
    ):
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be 1 or more, got {num_envs}")
        if threads is not None and int(threads) < 1:
            raise ValueError(f"threads must be 1 or more, got {threads}")
        self.scenario = _scenario(scenario_or_path)
        self.options = o = Options(self.scenario, **options)
        self.num_envs = int(num_envs)
        self.n_agents = self.scenario.n_robots
        self.threads = int(threads) if threads is not None else (os.cpu_count() or 1)
        self.autoreset = bool(autoreset)
        self.copy = bool(copy)
        self.render_mode = o.render_mode
        e, n = self.num_envs, self.n_agents
        self._batch = EnvBatch(
            e,
            n,
            o.backend,
            o.action_mode == "force",
            o.k,
            o.steps_per_action,
            o.r0,
            o.spacing_weight,
            o.tracking_weight,
            o.contact_penalty,
            o.require_no_contact,
            self.threads,
        )
        self._obs = np.zeros((e, n, o.width), np.float32)
        self._rewards = np.zeros((e, n), np.float64)
        self._actions = np.zeros((e, n, 2), np.float64)
        self._terminated = np.zeros((e, n), bool)
        self._truncated = np.zeros((e, n), bool)
        self._cycles = np.zeros(e, np.int64)
        self._ended = np.ones(e, bool)
        self._rngs = [np_random(None) for _ in range(e)]
        # Never seeded: each env its own random sensing base (see the module's docs).
        self._sensing_base: List[Optional[int]] = [int(r.integers(2**63)) for r in self._rngs]
        self._episode = [0] * e
        self._spaces: Dict[str, Any] = {}
        self._action_seed: Optional[int] = None

    # ------------------------------------------------------------------ spaces

    def _space(self, name: str, low: float, high: float, shape) -> Any:
        # Made once, so that seeding one sticks.
        if name not in self._spaces:
            from gymnasium import spaces

            self._spaces[name] = spaces.Box(low, high, shape, np.float32)
            if name == "act" and self._action_seed is not None:
                self._spaces[name].seed(self._action_seed)
        return self._spaces[name]

    @property
    def single_observation_space(self):
        """One env's observations: ``Box(-inf, inf, (N, W), float32)``."""
        return self._space("single_obs", -np.inf, np.inf, self._obs.shape[1:])

    @property
    def single_action_space(self):
        """One env's actions: ``Box(-max_force, max_force, (N, 2), float32)``."""
        m = self.options.max_force
        return self._space("single_act", -m, m, self._actions.shape[1:])

    @property
    def observation_space(self):
        """The batch's observations: ``Box(-inf, inf, (E, N, W), float32)``."""
        return self._space("obs", -np.inf, np.inf, self._obs.shape)

    @property
    def action_space(self):
        """The batch's actions: ``Box(-max_force, max_force, (E, N, 2), float32)``;
        ``reset(seed=s)`` seeds it with ``s``."""
        m = self.options.max_force
        return self._space("act", -m, m, self._actions.shape)

    # ------------------------------------------------------------------ API

    def reset(self, seed: Union[None, int, Sequence[Optional[int]]] = None, options: Optional[Dict[str, Any]] = None):
        """Resets every env (env i seeded with ``seed + i``, or ``seed[i]``)."""
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
        if seeds[0] is not None:
            self._action_seed = seeds[0]
            if "act" in self._spaces:
                self._spaces["act"].seed(seeds[0])
        for i, s in enumerate(seeds):
            self._reset_one(i, s)
        return self._out(self._obs), {}

    def reset_at(self, i: int, seed: Optional[int] = None, state: Any = None):
        """Resets env ``i`` alone (seeded with ``seed`` if given), or to ``state``
        (of :meth:`save_state` or ``parallel_env``'s, or the file of its ``save``);
        returns its observations, (N, W)."""
        if not 0 <= i < self.num_envs:
            raise IndexError(f"env {i} of {self.num_envs}")
        if state is not None:
            self._restore_one(i, state)
        else:
            self._reset_one(i, seed)
        return self._obs[i].copy() if self.copy else self._obs[i]

    def save_state(self, i: int) -> Dict[str, Any]:
        """Env ``i``'s state now, for ``reset_at(i, state=...)``; RuntimeError
        for an env that has ended."""
        if not 0 <= i < self.num_envs:
            raise IndexError(f"env {i} of {self.num_envs}")
        if self._ended[i]:
            raise RuntimeError(f"env {i} has ended (or was never reset): there is no state to save")
        data, contacts_seen = self._batch.save_env(i)
        return {
            "simulation": data,
            "cycles": int(self._cycles[i]),
            "contacts_seen": int(contacts_seen),
            "agents": [f"robot_{j}" for j in range(self.n_agents)],
            "np_random": copy.deepcopy(self._rngs[i]),
            "sensing_base": self._sensing_base[i],
            "episode": self._episode[i],
        }

    def step(self, actions):
        """One step of every env; see the module's documentation."""
        if self._ended.any():
            i = int(np.flatnonzero(self._ended)[0])
            raise RuntimeError(f"env {i} has ended (or was never reset): call reset() or reset_at({i})")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self._actions.shape:
            raise ValueError(f"actions: expected shape {self._actions.shape}, got {a.shape}")
        m = self.options.max_force
        np.clip(a, -m, m, out=self._actions)
        failures = self._batch.step(self._actions, self._obs, self._rewards)
        self._cycles += 1
        failed = np.zeros(self.num_envs, bool)
        infos: Dict[str, Any] = {}
        if failures:
            failed[[i for i, _ in failures]] = True
            infos["failure"] = dict(failures)
        truncated = (self._cycles >= self.options.max_cycles) & ~failed
        self._terminated[:] = failed[:, None]
        self._truncated[:] = truncated[:, None]
        done = failed | truncated
        if done.any():
            if self.autoreset:
                infos["final_observation"] = self._obs.copy()
                infos["_final_observation"] = done
                for i in np.flatnonzero(done):
                    try:
                        self._reset_one(int(i), None)
                    except (ScenarioError, SimulationError) as e:
                        self._ended[i] = True
                        infos.setdefault("reset_failure", {})[int(i)] = str(e)
            else:
                self._ended |= done
        return (
            self._out(self._obs),
            self._out(self._rewards),
            self._out(self._terminated),
            self._out(self._truncated),
            infos,
        )

    def render(self, index: int = 0):
        """With ``render_mode="rgb_array"``, env ``index``'s state as an (H, W, 3)
        uint8 frame; otherwise None."""
        if self.render_mode != "rgb_array":
            return None
        width, height = self.options.render_size
        return self._batch.render(index, width, height)

    def positions(self, i: int) -> np.ndarray:
        """Env ``i``'s robot centres now, (N, 2), m."""
        return self._batch.positions(i)

    def velocities(self, i: int) -> np.ndarray:
        """Env ``i``'s robot velocities now, (N, 2), m/s."""
        return self._batch.velocities(i)

    def close(self):
        pass

    # ------------------------------------------------------------------ parts

    def _reset_one(self, i: int, seed: Optional[int]) -> None:
        # As SwarmEnv.reset: a seed starts the env's generator and sensing base afresh.
        if seed is not None:
            self._rngs[i] = np_random(seed)
            self._sensing_base[i], self._episode[i] = int(seed), 0
        o = self.options
        scenario = episode_scenario(self.scenario, self._rngs[i], o.reset_jitter, self._sensing_base[i], self._episode[i])
        # An episode that fails to start still counts: the next reset starts the next one.
        self._episode[i] += 1
        self._ended[i] = True
        self._batch.reset_env(i, scenario, self._obs)
        self._cycles[i] = 0
        self._ended[i] = False

    def _restore_one(self, i: int, state: Any) -> None:
        from .env import _read_state

        state, name = _read_state(state)
        if len(state["agents"]) != self.n_agents:
            raise ValueError(f"{name}: an env state with agents gone (its episode ended): the batch steps whole envs only")
        # A refused state leaves env i as it was: restore_env changes nothing before it succeeds.
        self._batch.restore_env(i, bytes(state["simulation"]), int(state["contacts_seen"]), self._obs)
        self._cycles[i] = int(state["cycles"])
        self._rngs[i] = copy.deepcopy(state["np_random"])
        self._sensing_base[i] = state["sensing_base"]
        self._episode[i] = int(state["episode"])
        self._ended[i] = False

    def _out(self, a: np.ndarray) -> np.ndarray:
        return a.copy() if self.copy else a
