"""Type stubs of the extension module (python/src/lib.rs)."""

from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class ScenarioError(ValueError): ...
class SimulationError(RuntimeError): ...

F64 = npt.NDArray[np.float64]

class Scenario:
    @staticmethod
    def from_file(path: str) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, file: str = "<string>") -> Scenario: ...
    name: str
    source: Optional[str]
    duration: float
    dt: float
    steps: int
    substeps: int
    record_every: float
    seed: int
    n_robots: int
    n_obstacles: int
    desired_distance: float
    sensing_ranges: Tuple[float, float]
    initial_positions: F64
    initial_velocities: F64
    masses: F64
    warnings: List[str]
    record_format: str
    def with_record_format(self, format: str) -> Scenario: ...
    def with_duration(self, duration: float) -> Scenario: ...
    def with_seed(self, seed: int) -> Scenario: ...
    def with_initial_state(self, positions: npt.ArrayLike, velocities: Optional[npt.ArrayLike] = None) -> Scenario: ...
    def to_json(self) -> str: ...

class State:
    t: float
    n_robots: int
    positions: F64
    velocities: F64
    members: npt.NDArray[np.bool_]
    target_position: F64
    target_velocity: F64
    neighbour_offsets: npt.NDArray[np.int64]
    neighbour_indices: npt.NDArray[np.int64]
    neighbour_positions: F64
    neighbour_velocities: F64
    sensed: bool
    obstacle_offsets: npt.NDArray[np.int64]
    obstacle_index: npt.NDArray[np.int64]
    obstacle_distance: F64
    obstacle_normal: F64

class DangHorn:
    def __init__(self, scenario: Scenario) -> None: ...
    def forces(self, state: State) -> F64: ...
    ranges: Tuple[float, float]
    def params_json(self) -> str: ...

class OlfatiSaber:
    def __init__(self, scenario: Scenario) -> None: ...
    def forces(self, state: State) -> F64: ...
    ranges: Tuple[float, float]
    desired_distance: float
    def params_json(self) -> str: ...

Controller = Union[None, str, Callable[[State], Any]]

class Simulation:
    def __new__(
        cls,
        scenario: Optional[Scenario] = None,
        backend: Optional[str] = None,
        controller: Controller = None,
        require_no_contact: bool = False,
        sensing_ranges: Optional[Tuple[float, float]] = None,
        threads: int = 1,
        checkpoint: Optional[bytes] = None,
        checkpoint_name: Optional[str] = None,
    ) -> Simulation: ...
    def step(self, n: int = 1, extra_force: Optional[npt.ArrayLike] = None) -> None: ...
    def to_bytes(self) -> bytes: ...
    def save(self, path: str) -> None: ...
    threads: int
    def observations(self, k_neighbours: int = 4) -> npt.NDArray[np.float32]: ...
    def rewards(
        self,
        r0: float,
        spacing_weight: float = 1.0,
        tracking_weight: float = 1.0,
        contact_penalty: float = 100.0,
        since: int = 0,
    ) -> F64: ...
    def render(
        self, width: int = 640, height: int = 480, view: Optional[Tuple[float, float, float, float]] = None
    ) -> npt.NDArray[np.uint8]: ...
    time: float
    steps_done: int
    scenario: Scenario
    backend: str
    controller: str
    positions: F64
    velocities: F64
    members: npt.NDArray[np.bool_]
    forces: F64
    contacts: Dict[str, Any]
    n_contacts: int
    def state(self) -> State: ...
    min_distances: Tuple[float, float]
    first_member_time: List[Optional[float]]

def run(
    scenario: Scenario,
    backend: str = "rapier",
    out: Optional[str] = None,
    controller: Controller = None,
    require_no_contact: bool = False,
    sensing_ranges: Optional[Tuple[float, float]] = None,
) -> Dict[str, Any]: ...

def falsify(
    file: str,
    out: Optional[str] = None,
    jobs: Optional[int] = None,
    backend: Optional[str] = None,
    full: bool = False,
    compare_random: bool = False,
    shrink: bool = True,
) -> str: ...

class EnvBatch:
    def __init__(
        self,
        num_envs: int,
        agents: int,
        backend: str,
        force_mode: bool,
        k: int,
        steps_per_action: int,
        r0: float,
        spacing_weight: float,
        tracking_weight: float,
        contact_penalty: float,
        require_no_contact: bool,
        threads: int,
    ) -> None: ...
    def reset_env(self, i: int, scenario: Scenario, obs: npt.NDArray[np.float32]) -> None: ...
    def save_env(self, i: int) -> Tuple[bytes, int]: ...
    def restore_env(self, i: int, bytes: bytes, contacts_seen: int, obs: npt.NDArray[np.float32]) -> None: ...
    def step(self, actions: F64, obs: npt.NDArray[np.float32], rewards: F64) -> List[Tuple[int, str]]: ...
    def positions(self, i: int) -> F64: ...
    def velocities(self, i: int) -> F64: ...
    def members(self, i: int) -> npt.NDArray[np.bool_]: ...
    def time(self, i: int) -> float: ...
    def render(
        self, i: int, width: int = 640, height: int = 480, view: Optional[Tuple[float, float, float, float]] = None
    ) -> npt.NDArray[np.uint8]: ...

def sweep_runs(
    path: Optional[str] = None, json: Optional[str] = None, dir: Optional[str] = None
) -> Tuple[List[str], List[str], Optional[str], List[Tuple[int, int, List[str], Union[Scenario, str]]]]: ...
