"""swarmfind from Python: the Dang & Horn (2014) swarm-finding formation
controller on rapier2d physics or the idealised integrator, with numpy arrays.

- ``load(path_or_toml)`` -> :class:`Scenario` (errors: :class:`ScenarioError`,
  with the CLI's ``file:line:column: field ...`` messages);
- ``run(scenario_or_path, backend="rapier", duration=None, out=None)`` ->
  :class:`Result` (trajectory, metrics, summary, contacts), the CLI's numbers;
- ``Simulation(scenario_or_path, backend="rapier", controller=None)``: step by
  step, with a Python controller ``f(state) -> (N, 2) forces`` if wanted;
- ``DangHorn(scenario_or_path).forces(state)``: the paper's controller;
  ``OlfatiSaber(scenario_or_path).forces(state)``: Olfati-Saber's flocking;
- ``sweep(file_or_dict, controller=None, metrics=None, jobs=1)`` -> DataFrame:
  ``swarmfind sweep``'s table, with Python controllers and metrics;
- ``falsify(path, out=None, ...)`` -> dict: ``swarmfind falsify``'s search for a
  contact, its ``falsify.json`` as a dict;
- ``swarmfind.env.parallel_env(...)``: a PettingZoo ParallelEnv;
- ``VecEnv(scenario_or_path, num_envs, ...)``: E copies of that env stepped
  together in Rust, batch-first numpy arrays.
"""

from __future__ import annotations

import copy
import json
import os
import warnings as _warnings
from typing import Any, Callable, Dict, Optional, Union

import numpy as np

from . import _swarmfind
from ._swarmfind import ScenarioError, SimulationError, Scenario, State

__version__ = _swarmfind.__version__

__all__ = [
    "load",
    "run",
    "Result",
    "Simulation",
    "DangHorn",
    "OlfatiSaber",
    "Scenario",
    "State",
    "ScenarioError",
    "SimulationError",
    "read_output",
    "falsify",
    "sweep",
    "VecEnv",
]

PathLike = Union[str, "os.PathLike[str]"]


def _looks_like_toml(text: str) -> bool:
    return "\n" in text or "=" in text


def load(path_or_toml: Union[PathLike, Scenario], *, warn: bool = True) -> Scenario:
    """Reads and validates a scenario.

    ``path_or_toml`` is a path to a scenario file (str or ``os.PathLike``) or the
    TOML text itself (a str that holds a newline or an ``=``). Invalid input raises
    :class:`ScenarioError` with the CLI's message (every error of the file, one a
    line, each ``file:line:column: field `...`: what is wrong``); a TOML string is
    named ``<string>`` in those messages. Scenario warnings (zero gains, a step
    above the stability bound) are issued as Python warnings unless ``warn=False``.
    """
    if isinstance(path_or_toml, Scenario):
        return path_or_toml
    if isinstance(path_or_toml, os.PathLike):
        s = Scenario.from_file(os.fspath(path_or_toml))
    elif isinstance(path_or_toml, str):
        if _looks_like_toml(path_or_toml) and not os.path.isfile(path_or_toml):
            s = Scenario.from_toml(path_or_toml, "<string>")
        else:
            s = Scenario.from_file(path_or_toml)
    else:
        raise TypeError(
            f"expected a scenario path, TOML text or a Scenario, got {type(path_or_toml).__name__}"
        )
    if warn:
        for w in s.warnings:
            _warnings.warn(f"{s.source or '<string>'}: {w}", stacklevel=2)
    return s


def _scenario(x: Union[PathLike, Scenario], duration: Optional[float] = None) -> Scenario:
    s = load(x)
    if duration is not None:
        s = s.with_duration(float(duration))
    return s


def _wrap_controller(controller: Any) -> Any:
    """A Python controller's return value as a C-contiguous float64 array."""
    if controller is None or isinstance(controller, str):
        return controller
    if not callable(controller):
        raise TypeError("controller must be a callable f(state) -> (N, 2) forces, None or 'none'")

    def call(state: State) -> np.ndarray:
        return np.ascontiguousarray(controller(state), dtype=np.float64)

    return call


class Columns(dict):
    """A dict of equally long numpy arrays (one entry per row of a CSV), with
    :meth:`to_pandas`."""

    def to_pandas(self):
        """The columns as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.items()})

    @property
    def rows(self) -> int:
        """Number of rows."""
        return len(next(iter(self.values()))) if self else 0


class Result:
    """What :func:`run` returns.

    - ``trajectory``: columns ``t, robot, x, y, vx, vy, member`` of trajectory.csv
      (float64, robot int64, member bool), one entry per recorded row;
    - ``metrics``: columns of metrics.csv (``t, members, spacing_error,
      tracking_error, min_robot_distance, min_obstacle_distance``; NaN where the
      CSV has an empty cell);
    - ``summary``: a dict equal to summary.json;
    - ``contacts``: columns of contacts.csv (``t_start, t_end`` (NaN while still
      touching), ``a, b`` (``robot:I`` / ``obstacle:J``), ``max_depth``);
    - ``out``: the output directory written, if any; ``ok``: did the run complete
      (``summary["status"] == "ok"``); ``failure``: the error of a failed run.
    """

    def __init__(self, raw: Dict[str, Any], out: Optional[str]):
        self.trajectory = Columns(raw["trajectory"])
        self.metrics = Columns(raw["metrics"])
        c = dict(raw["contacts"])
        c["a"] = np.array(c["a"], dtype=object)
        c["b"] = np.array(c["b"], dtype=object)
        self.contacts = Columns(c)
        self.summary: Dict[str, Any] = json.loads(raw["summary_json"])
        self.failure: Optional[str] = raw["failure"]
        self.out = out

    @property
    def ok(self) -> bool:
        return self.failure is None

    def to_pandas(self):
        """``(trajectory, metrics, contacts)`` as pandas DataFrames."""
        return self.trajectory.to_pandas(), self.metrics.to_pandas(), self.contacts.to_pandas()

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"Result({s['scenario']!r} on {s['backend']}: {s['steps']} steps, "
            f"{self.trajectory.rows} trajectory rows, {s['contacts']} contacts, status {s['status']!r})"
        )


def run(
    scenario_or_path: Union[PathLike, Scenario],
    backend: str = "rapier",
    duration: Optional[float] = None,
    out: Optional[PathLike] = None,
    *,
    controller: Optional[Callable[[State], Any]] = None,
    require_no_contact: bool = False,
    sensing_ranges: Optional[tuple] = None,
    record_format: Optional[str] = None,
) -> Result:
    """Runs a scenario to its end, exactly as ``swarmfind run`` does.

    ``backend`` is ``"rapier"`` or ``"ideal"``; ``duration`` (s) overrides the
    scenario's, rounded to whole steps, like ``--duration``; ``out`` writes the usual
    output directory (trajectory.csv, metrics.csv, contacts.csv, summary.json,
    scenario.json), with trajectory.parquet and metrics.parquet instead of the two
    CSVs when the scenario's ``record_format`` is ``"parquet"`` or
    ``record_format="parquet"`` is given (like ``--record-format``), or one run.mcap
    in their place with ``"mcap"`` (docs/OUTPUTS.md); the Result is
    the same either way (:func:`read_output` reads the files back). A run that fails (a non-finite state, a forbidden contact) is
    still returned, with ``ok`` False and its ``summary["status"]``; an exception
    raised by a Python ``controller`` is re-raised. The GIL is released while Rust
    runs, unless a Python controller must be called.
    """
    s = _scenario(scenario_or_path, duration)
    if record_format is not None:
        s = s.with_record_format(record_format)
    out_s = os.fspath(out) if out is not None else None
    raw = _swarmfind.run(
        s,
        backend,
        out_s,
        _wrap_controller(controller),
        require_no_contact,
        sensing_ranges,
    )
    return Result(raw, out_s)


def falsify(
    path: PathLike,
    out: Optional[PathLike] = None,
    *,
    jobs: Optional[int] = None,
    backend: Optional[str] = None,
    full: bool = False,
    compare_random: bool = False,
    shrink: bool = True,
) -> Dict[str, Any]:
    """Searches a falsification file's box for a contact, as ``swarmfind falsify`` does.

    ``path`` is a falsification file (docs/FALSIFY.md); the result is its
    ``falsify.json`` as a dict (``contact``, ``worst``, ``shrunk``, ``random``,
    ``runs``, ...), equal to the command's but for ``seconds``. ``out`` writes the
    command's files there too (worst.toml, shrunk.toml, history.csv, falsify.json,
    figures/convergence.*). ``jobs``, ``backend``, ``full`` and ``compare_random`` are
    the command's options; ``shrink=False`` is ``--no-shrink``. A bad file raises
    :class:`ScenarioError` with the command's located message. The GIL is released
    while the search runs.
    """
    out_s = os.fspath(out) if out is not None else None
    text = _swarmfind.falsify(os.fspath(path), out_s, jobs, backend, full, compare_random, shrink)
    return json.loads(text)


def _number(cell: str) -> Any:
    """A sweep.csv cell as pandas.read_csv reads it: a number where it is one."""
    try:
        return int(cell)
    except ValueError:
        try:
            return float(cell)
        except ValueError:
            return cell


def _one_line(status: str) -> str:
    """A status as sweep.csv holds it: its lines joined by "; " (Row's one_line)."""
    return "; ".join(line.strip() for line in status.splitlines())


def _finite(x: Any) -> Any:
    """A metric as sweep.csv holds it: NaN (an empty cell) where undefined or not finite."""
    return float("nan") if x is None or (isinstance(x, float) and not np.isfinite(x)) else x


# What the worker processes of a sweep with a Python controller run: set before
# the pool forks, inherited by the children (so the callables need not pickle).
_SWEEP_TASK: Optional[Callable[[int], Dict[str, Any]]] = None


def _sweep_task(i: int) -> Dict[str, Any]:
    assert _SWEEP_TASK is not None
    return _SWEEP_TASK(i)


def sweep(
    sweep_file_or_dict: Union[PathLike, Dict[str, Any]],
    *,
    backend: Optional[str] = None,
    controller: Optional[Callable[[State], Any]] = None,
    metrics: Optional[Dict[str, Callable[["Result"], Any]]] = None,
    jobs: int = 1,
    base_dir: Optional[PathLike] = None,
):
    """Runs every run of a sweep, as ``swarmfind sweep`` does, and returns its table.

    ``sweep_file_or_dict`` is a sweep file (docs/SWEEPS.md) or the same as a dict
    (``{"base": ..., "seeds": [...], "grid": {...}}``, ``base`` relative to
    ``base_dir``, default the current directory). The result is a pandas
    DataFrame with sweep.csv's columns (``run_id``, ``seed``, the grid keys,
    ``status``, then the metrics) and the same values (``wall_seconds`` aside),
    plus one column per entry of ``metrics``: ``name -> f(result)``, called with
    each run's :class:`Result` (None for a run that could not start).

    ``controller`` is a Python controller ``f(state) -> (N, 2)`` for every run
    (as in :func:`run`); ``backend`` overrides the sweep file's (default rapier).
    ``jobs`` runs that many at once: on threads when no Python controller is
    given (the runs release the GIL), else on forked worker processes (Linux and
    macOS), each run whole in one of them.
    """
    if int(jobs) < 1:
        raise ValueError(f"jobs must be 1 or more, got {jobs}")
    if isinstance(sweep_file_or_dict, dict):
        d = os.fspath(base_dir) if base_dir is not None else os.getcwd()
        keys, names, file_backend, runs = _swarmfind.sweep_runs(None, json.dumps(sweep_file_or_dict), d)
    else:
        keys, names, file_backend, runs = _swarmfind.sweep_runs(os.fspath(sweep_file_or_dict), None, None)
    backend = backend or file_backend or "rapier"
    extra = dict(metrics or {})
    clash = [k for k in extra if k in ("run_id", "seed", "status", *keys, *names)]
    if clash:
        raise ValueError(f"metrics: {clash} would overwrite sweep.csv columns")

    def one(i: int) -> Dict[str, Any]:
        run_id, seed, cells, scenario = runs[i]
        row: Dict[str, Any] = {"run_id": run_id, "seed": seed}
        row.update({k: _number(c) for k, c in zip(keys, cells)})
        result = None
        if isinstance(scenario, str):
            row["status"] = _one_line(scenario)
            row.update({n: float("nan") for n in names})
        else:
            result = run(scenario, backend, controller=controller)
            summary = result.summary
            row["status"] = _one_line(summary["status"])
            row.update({n: _finite(summary.get(n)) for n in names})
        for name, f in extra.items():
            row[name] = f(result)
        return row

    if jobs == 1 or len(runs) <= 1:
        rows = [one(i) for i in range(len(runs))]
    elif controller is None:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=int(jobs)) as pool:
            rows = list(pool.map(one, range(len(runs))))
    else:
        import multiprocessing

        global _SWEEP_TASK
        _SWEEP_TASK = one
        try:
            with multiprocessing.get_context("fork").Pool(int(jobs)) as pool:
                rows = pool.map(_sweep_task, range(len(runs)), chunksize=1)
        finally:
            _SWEEP_TASK = None
    import pandas as pd

    columns = ["run_id", "seed", *keys, "status", *names, *extra]
    return pd.DataFrame(rows, columns=columns)


class Simulation(_swarmfind.Simulation):
    """One scenario on one backend, stepped from Python.

    ``Simulation(scenario_or_path, backend="rapier", controller=None, threads=1)``:
    ``controller`` is None (the scenario's built-in controller), a callable
    ``f(state) -> (N, 2)`` array of forces (N) called every step with a
    :class:`State`, or ``"none"`` (no force but ``extra_force``). ``step(n=1,
    extra_force=None)`` advances n steps (the GIL is released unless a Python
    controller is called); ``extra_force`` ((N, 2)) is added to every robot's force
    during them. ``time``, ``positions``, ``velocities`` ((N, 2) float64),
    ``members`` (bool, classified from the current state), ``contacts``,
    ``state()`` (the current sensed state) and ``forces`` (of the last step).
    ``threads`` > 1 runs each step on that many threads, as ``swarmfind run
    --threads`` (the same numbers; not with a Python controller).
    ``observations(k)`` and ``rewards(r0, ...)`` are the learning envs' (``swarmfind.env``).

    Saving (docs/CHECKPOINTS.md): ``save(path)`` / ``Simulation.load(path)``,
    ``to_bytes()`` / ``Simulation.from_bytes(data)``, ``pickle`` and
    ``copy.deepcopy``: the simulation set up again goes on bit for bit as the
    original would. The bytes are a checkpoint (header, CRC-32, swarmfind
    version, scenario hash) that carries the scenario's record, so no scenario
    file is needed to load it; a damaged or foreign one raises ``ValueError``.
    A Python controller is not in the bytes: ``load``/``from_bytes`` take it
    again as ``controller=``, and pickling takes it along (it must pickle).
    """

    def __new__(
        cls,
        scenario_or_path: Union[PathLike, Scenario],
        backend: str = "rapier",
        controller: Any = None,
        require_no_contact: bool = False,
        sensing_ranges: Optional[tuple] = None,
        threads: int = 1,
    ):
        obj = super().__new__(
            cls,
            _scenario(scenario_or_path),
            backend,
            _wrap_controller(controller),
            require_no_contact,
            sensing_ranges,
            threads,
        )
        obj._controller = controller
        return obj

    def __init__(self, *args, **kwargs):  # everything happens in __new__
        pass

    @classmethod
    def from_bytes(
        cls,
        data: bytes,
        scenario: Union[None, PathLike, Scenario] = None,
        *,
        controller: Any = None,
        threads: int = 1,
        name: str = "(bytes)",
    ) -> "Simulation":
        """The simulation saved by :meth:`to_bytes`, set up again on its
        backend, controller, sensing ranges and ``require_no_contact``, at the
        step it was saved, with its metrics.

        ``scenario`` is by default the one the bytes carry (its record, as in
        scenario.json: no file is read); one given must be the same scenario
        (its duration may differ), else ``ValueError``. ``controller`` is the
        Python controller it ran under, if it did (required then, refused
        otherwise: ``TypeError``); ``threads`` may differ from the saved
        simulation's (the same numbers). Bytes that are truncated, corrupted,
        not a checkpoint, of another swarmfind version or a run's checkpoint
        raise ``ValueError`` naming ``name``; nothing is half loaded.
        """
        obj = super().__new__(
            cls,
            None if scenario is None else _scenario(scenario),
            None,
            _wrap_controller(controller),
            False,
            None,
            int(threads),
            bytes(data),
            name,
        )
        obj._controller = controller
        return obj

    @classmethod
    def load(
        cls,
        path: PathLike,
        scenario: Union[None, PathLike, Scenario] = None,
        *,
        controller: Any = None,
        threads: int = 1,
    ) -> "Simulation":
        """The simulation saved by :meth:`save` to ``path``; as :meth:`from_bytes`."""
        p = os.fspath(path)
        with open(p, "rb") as f:
            data = f.read()
        return cls.from_bytes(data, scenario, controller=controller, threads=threads, name=p)

    def __reduce__(self):
        # The state as a checkpoint's bytes, and beside it the Python controller
        # (None for a built-in one), pickled as Python pickles it.
        controller = getattr(self, "_controller", None)
        if callable(controller):
            import pickle

            try:
                pickle.dumps(controller)
            except Exception as e:
                raise TypeError(
                    f"cannot pickle this Simulation: its Python controller {controller!r} does not pickle ({e}); "
                    "give a module-level function or a picklable object, or save() it and "
                    "load(path, controller=...) with the controller given again"
                ) from e
        else:
            controller = None
        return (_restore_simulation, (type(self), self.to_bytes(), controller, self.threads))

    def __deepcopy__(self, memo):
        controller = getattr(self, "_controller", None)
        controller = copy.deepcopy(controller, memo) if callable(controller) else None
        return type(self).from_bytes(self.to_bytes(), controller=controller, threads=self.threads)

    def __copy__(self):
        # A simulation shares nothing with its copy (its state is Rust's): the
        # same as deepcopy, but for the Python controller, which it shares.
        controller = getattr(self, "_controller", None)
        controller = controller if callable(controller) else None
        return type(self).from_bytes(self.to_bytes(), controller=controller, threads=self.threads)

    def __repr__(self) -> str:
        return f"Simulation({self.scenario.name!r} on {self.backend}, t = {self.time} s, controller {self.controller})"


def _restore_simulation(cls, data: bytes, controller: Any, threads: int) -> Simulation:
    """Unpickles a :class:`Simulation` (its ``__reduce__``)."""
    return cls.from_bytes(data, controller=controller, threads=threads, name="(pickle)")


class DangHorn:
    """The paper's controller (eq. 8) with a scenario's parameters:
    ``DangHorn(scenario_or_path).forces(state)`` -> (N, 2) float64 forces, the
    built-in controller's to the bit."""

    def __init__(self, scenario_or_path: Union[PathLike, Scenario]):
        self._inner = _swarmfind.DangHorn(_scenario(scenario_or_path))

    def forces(self, state: State) -> np.ndarray:
        return self._inner.forces(state)

    def __call__(self, state: State) -> np.ndarray:
        return self._inner.forces(state)

    @property
    def ranges(self) -> tuple:
        """(r_alpha, r_beta), m."""
        return self._inner.ranges

    @property
    def params(self) -> Dict[str, Any]:
        """Table I and the interpretation choices, as in scenario.json."""
        return json.loads(self._inner.params_json())


class OlfatiSaber:
    """Olfati-Saber's (2006) flocking Algorithm 3 with a scenario's obstacle
    shapes and, when it runs ``olfati_saber``, its ``[params.olfati_saber]`` (the
    defaults when it runs another controller, which leaves that table unread):
    ``OlfatiSaber(scenario_or_path).forces(state)`` -> (N, 2) float64 forces, the
    built-in ``olfati_saber`` controller's to the bit. Give it the state of a
    simulation that senses with its ranges (a scenario with ``[controller] kind =
    "olfati_saber"``, or ``sensing_ranges=OlfatiSaber(...).ranges``)."""

    def __init__(self, scenario_or_path: Union[PathLike, Scenario]):
        self._inner = _swarmfind.OlfatiSaber(_scenario(scenario_or_path))

    def forces(self, state: State) -> np.ndarray:
        return self._inner.forces(state)

    def __call__(self, state: State) -> np.ndarray:
        return self._inner.forces(state)

    @property
    def ranges(self) -> tuple:
        """(r, r_obstacle), m: the robot and obstacle sensing ranges it needs."""
        return self._inner.ranges

    @property
    def desired_distance(self) -> float:
        """d, m."""
        return self._inner.desired_distance

    @property
    def params(self) -> Dict[str, Any]:
        """``[params.olfati_saber]``, as in scenario.json."""
        return json.loads(self._inner.params_json())


def _record_format(d: str) -> str:
    """The record_format of the run in ``d``, from its scenario.json (csv when left out)."""
    try:
        with open(os.path.join(d, "scenario.json")) as f:
            return json.load(f).get("record_format", "csv")
    except FileNotFoundError:
        return "parquet" if os.path.exists(os.path.join(d, "trajectory.parquet")) else "csv"


_TRAJECTORY_DTYPES = {"t": "float64", "robot": "int64", "x": "float64", "y": "float64", "vx": "float64", "vy": "float64"}
_METRICS_DTYPES = {
    "t": "float64",
    "members": "int64",
    "spacing_error": "float64",
    "tracking_error": "float64",
    "min_robot_distance": "float64",
    "min_obstacle_distance": "float64",
}


def read_output(directory: PathLike) -> Dict[str, Any]:
    """Reads an output directory written by the CLI or by ``run(out=...)`` into a
    dict of ``trajectory``, ``metrics``, ``contacts`` (pandas DataFrames) and
    ``summary`` (dict). Needs pandas; a Parquet run's (``record_format =
    "parquet"``: trajectory.parquet, metrics.parquet) also needs pyarrow. Either
    way the columns and dtypes are the same: floats float64 (NaN where the CSV cell
    is empty, a Parquet null), ``robot`` and ``members`` int64, ``member`` bool."""
    import pandas as pd

    d = os.fspath(directory)
    fmt = _record_format(d)
    if fmt == "mcap":
        raise ValueError(
            f"{d}: the run was recorded as MCAP (record_format = \"mcap\"), and read_output "
            "reads trajectory and metrics as CSV or Parquet: read run.mcap with the `mcap` "
            "package, or run again with record_format=\"csv\""
        )
    if fmt == "parquet":
        traj = pd.read_parquet(os.path.join(d, "trajectory.parquet"))
        metrics = pd.read_parquet(os.path.join(d, "metrics.parquet"))
    else:
        # pandas infers int64 for a column of whole numbers (t = 0, 1, 2 ... is written
        # "0", "1", "2"): the dtypes are given, as the Parquet file has them.
        traj = pd.read_csv(os.path.join(d, "trajectory.csv"), dtype=_TRAJECTORY_DTYPES)
        traj["member"] = traj["member"].astype(bool)
        metrics = pd.read_csv(os.path.join(d, "metrics.csv"), dtype=_METRICS_DTYPES)
    with open(os.path.join(d, "summary.json")) as f:
        summary = json.load(f)
    contacts_path = os.path.join(d, "contacts.csv")
    return {
        "trajectory": traj,
        "metrics": metrics,
        "contacts": pd.read_csv(contacts_path) if os.path.exists(contacts_path) else None,
        "summary": summary,
    }


# Last: it imports names defined above.
from .vector import VecEnv  # noqa: E402
