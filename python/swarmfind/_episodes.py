"""What the PettingZoo env (``env.py``) and the VecEnv (``vector.py``) share: their
options, checked once, and the scenario an episode starts from."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from ._swarmfind import Scenario


class Options:
    """The keyword options of both envs (see ``swarmfind.env``), validated."""

    # The attributes the PettingZoo env exposes as its own.
    SHARED = (
        "backend", "action_mode", "max_force", "k", "steps_per_action", "max_cycles", "spacing_weight",
        "tracking_weight", "contact_penalty", "reset_jitter", "require_no_contact", "render_mode",
        "render_size", "r0",
    )

    def __init__(
        self,
        scenario: Scenario,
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
        if max_cycles is not None and int(max_cycles) < 1:
            raise ValueError(f"max_cycles must be 1 or more, got {max_cycles}")
        if not (reset_jitter >= 0 and np.isfinite(reset_jitter)):
            raise ValueError(f"reset_jitter must be a distance of 0 or more, got {reset_jitter}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        width, height = render_size
        if not (int(width) >= 1 and int(height) >= 1):
            raise ValueError(f"render_size must be (width, height) of 1 pixel or more, got {render_size!r}")
        self.backend = backend
        self.action_mode = action_mode
        self.max_force = float(max_force)
        self.k = int(k_neighbours)
        self.steps_per_action = int(steps_per_action)
        self.max_cycles = int(max_cycles) if max_cycles is not None else max(1, scenario.steps // self.steps_per_action)
        self.spacing_weight = float(spacing_weight)
        self.tracking_weight = float(tracking_weight)
        self.contact_penalty = float(contact_penalty)
        self.reset_jitter = float(reset_jitter)
        self.require_no_contact = bool(require_no_contact)
        self.render_mode = render_mode
        self.render_size = (int(width), int(height))
        self.r0 = scenario.desired_distance
        self.width = 5 + 5 * self.k


def np_random(seed: Optional[int]) -> np.random.Generator:
    """Gymnasium's ``seeding.np_random(seed)``: a PCG64 generator of ``SeedSequence(seed)``."""
    if seed is not None and not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ValueError(f"seed must be None or an int of 0 or more, got {seed!r}")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(None if seed is None else int(seed))))


def episode_scenario(
    scenario: Scenario, rng: np.random.Generator, jitter: float, sensing_base: Optional[int], episode: int
) -> Scenario:
    """The scenario episode number ``episode`` starts from: its initial positions
    moved by uniform noise in ``[-jitter, jitter]`` from ``rng``, and its
    ``[sensing]`` streams seeded by ``(sensing_base, episode)``. The first
    episode of an env never seeded (``sensing_base`` None, ``episode`` 0) keeps
    the scenario's own seed; later ones take the scenario's seed as the base."""
    if jitter > 0:
        p = scenario.initial_positions
        scenario = scenario.with_initial_state(p + rng.uniform(-jitter, jitter, p.shape))
    if sensing_base is not None or episode > 0:
        base = scenario.seed if sensing_base is None else sensing_base
        entropy = [base % 2**64, episode]
        scenario = scenario.with_seed(int(np.random.SeedSequence(entropy).generate_state(1, np.uint64)[0]))
    return scenario
