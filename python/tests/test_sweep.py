"""swarmfind.sweep: the command line's sweep.csv from Python, with Python
controllers and metrics, on threads and processes."""

import os
import subprocess

import numpy as np
import pytest

import swarmfind
from conftest import REPO, SCENARIOS, scenario

pd = pytest.importorskip("pandas")

SWEEP = str(SCENARIOS / "sweep_fig8_9.toml")


def cli_table(cli, tmp_path, *args):
    out = tmp_path / "cli"
    subprocess.run([cli, "sweep", SWEEP, "--backend", "ideal", "--out", str(out), "-q", *args], check=True)
    return pd.read_csv(out / "sweep.csv")


def test_the_table_is_the_command_lines(cli, tmp_path):
    df = swarmfind.sweep(SWEEP, backend="ideal")
    want = cli_table(cli, tmp_path)
    assert list(df.columns) == list(want.columns)
    pd.testing.assert_frame_equal(df.drop(columns="wall_seconds"), want.drop(columns="wall_seconds"))
    # On two jobs, with a Python metric: the same table, and the metric's column after it.
    two = swarmfind.sweep(SWEEP, backend="ideal", jobs=2, metrics={"spread": final_spread})
    assert list(two.columns) == list(want.columns) + ["spread"]
    assert np.isfinite(two["spread"]).all()
    pd.testing.assert_frame_equal(
        two.drop(columns=["wall_seconds", "spread"]), want.drop(columns="wall_seconds")
    )


def final_spread(result):
    """A metric of our own: the largest distance of a robot from the centroid at the end, m."""
    t = result.trajectory
    last = t["t"] == t["t"].max()
    p = np.stack([t["x"][last], t["y"][last]], axis=1)
    return float(np.linalg.norm(p - p.mean(axis=0), axis=1).max())


def test_python_metrics_and_a_python_controller_on_processes():
    dh = swarmfind.DangHorn(scenario("paper_fig8_9.toml"))
    small = {
        "base": "scenarios/paper_fig8_9.toml",
        "seeds": [1, 2],
        "grid": {"initial_jitter": [0.5, 2.0], "duration": [20.0]},
    }
    builtin = swarmfind.sweep(small, backend="ideal", metrics={"spread": final_spread}, base_dir=REPO)
    assert list(builtin.columns)[-1] == "spread" and len(builtin) == 4
    assert (builtin["status"] == "ok").all() and np.isfinite(builtin["spread"]).all()
    # The paper's controller through Python (the grid leaves its parameters alone):
    # the same numbers, on 1 and on 2 processes.
    for jobs in (1, 2):
        py = swarmfind.sweep(
            small,
            backend="ideal",
            controller=lambda state: dh.forces(state),
            metrics={"spread": final_spread},
            jobs=jobs,
            base_dir=REPO,
        )
        pd.testing.assert_frame_equal(py.drop(columns="wall_seconds"), builtin.drop(columns="wall_seconds"))


def test_bad_runs_and_bad_arguments(tmp_path):
    # One grid value makes an invalid scenario: its row says why, with empty metrics.
    bad = {
        "base": str(SCENARIOS / "paper_fig8_9.toml"),
        "grid": {"dt": [0.01, -1.0], "duration": [1.0]},
    }
    df = swarmfind.sweep(bad, backend="ideal")
    assert df["status"][0] == "ok" and df["contacts"][0] == 0
    assert "field `dt`: must be positive" in df["status"][1] and "run 1" in df["status"][1]
    assert df.drop(columns=["run_id", "seed", "dt", "duration", "status"]).iloc[1].isna().all()
    with pytest.raises(swarmfind.ScenarioError, match="base"):
        swarmfind.sweep({"base": "no_such.toml", "grid": {"duration": [1.0]}}, base_dir=tmp_path)
    with pytest.raises(ValueError, match="overwrite"):
        swarmfind.sweep(SWEEP, backend="ideal", metrics={"contacts": len})
    with pytest.raises(ValueError, match="jobs"):
        swarmfind.sweep(SWEEP, jobs=0)
    assert os.path.isfile(SWEEP)
