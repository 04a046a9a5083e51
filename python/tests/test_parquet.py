"""Parquet output (record_format = "parquet"), read with pandas (pyarrow):
the same rows, values and dtypes as the CSV files and as Result."""

import json

import numpy as np
import pytest

import swarmfind
from conftest import SCENARIOS, run_cli, scenario

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def test_run_out_writes_parquet_that_pandas_reads_as_the_result(tmp_path):
    out = tmp_path / "pq"
    r = swarmfind.run(scenario("paper_fig10.toml"), backend="ideal", duration=60.0, out=out, record_format="parquet")
    assert (out / "trajectory.parquet").is_file() and (out / "metrics.parquet").is_file()
    assert not (out / "trajectory.csv").exists() and not (out / "metrics.csv").exists()
    traj = pd.read_parquet(out / "trajectory.parquet")
    assert list(traj.columns) == ["t", "robot", "x", "y", "vx", "vy", "member"]
    assert [str(d) for d in traj.dtypes] == ["float64", "int64", "float64", "float64", "float64", "float64", "bool"]
    assert len(traj) == r.trajectory.rows == 7 * 61
    for k in ["t", "x", "y", "vx", "vy"]:
        assert np.array_equal(bits(traj[k].to_numpy()), bits(r.trajectory[k])), k
    assert traj["robot"].tolist() == r.trajectory["robot"].tolist()
    assert traj["member"].tolist() == r.trajectory["member"].tolist()
    met = pd.read_parquet(out / "metrics.parquet")
    assert list(met.columns) == list(r.metrics)
    assert str(met["members"].dtype) == "int64"
    for k in ["t", "spacing_error", "tracking_error", "min_robot_distance", "min_obstacle_distance"]:
        assert str(met[k].dtype) == "float64", k
        assert np.array_equal(bits(met[k].to_numpy()), bits(r.metrics[k])), k
    with open(out / "scenario.json") as f:
        assert json.load(f)["record_format"] == "parquet"


APART = """
duration = 20.0
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [100.0, 0.0]
[[robots]]
position = [400.0, 0.0]
[target]
kind = "linear"
p0 = [200.0, 300.0]
velocity = [0.2, 0.0]
"""


@pytest.mark.parametrize("name", ["paper_fig8_9.toml", "apart"])
def test_parquet_and_csv_outputs_are_the_same_frames(tmp_path, cli, name):
    # "apart": no obstacle and, for a while, no neighbour pair: empty
    # min_obstacle_distance and spacing_error cells in the CSV, nulls in Parquet,
    # NaN in pandas either way.
    if name == "apart":
        path = tmp_path / "apart.toml"
        path.write_text(APART)
        path = str(path)
    else:
        path = scenario(name)
    dirs = {}
    for fmt in ["csv", "parquet"]:
        dirs[fmt] = tmp_path / fmt
        p = run_cli(
            cli,
            "run",
            path,
            "--backend",
            "ideal",
            "--duration",
            "60",
            "--quiet",
            "--record-format",
            fmt,
            "--out",
            str(dirs[fmt]),
        )
        assert p.returncode == 0, p.stderr
    a, b = swarmfind.read_output(dirs["csv"]), swarmfind.read_output(dirs["parquet"])
    assert str(a["trajectory"]["t"].dtype) == "float64" and str(a["trajectory"]["member"].dtype) == "bool"
    for k in ["trajectory", "metrics"]:
        pd.testing.assert_frame_equal(a[k], b[k], check_exact=True)
    raw = pd.read_parquet(dirs["parquet"] / "metrics.parquet")
    nulls = raw.isna().sum()
    assert (nulls == a["metrics"].isna().sum()).all()
    if name == "apart":
        assert nulls["min_obstacle_distance"] == len(raw) == 61 and nulls["spacing_error"] > 0
    pd.testing.assert_frame_equal(a["contacts"], b["contacts"])


def test_the_scenario_key_sets_the_format(tmp_path):
    path = tmp_path / "pq.toml"
    path.write_text('record_format = "parquet"\n' + (SCENARIOS / "paper_fig8_9.toml").read_text())
    s = swarmfind.load(str(path))
    assert s.record_format == "parquet"
    assert s.with_record_format("csv").record_format == "csv"
    with pytest.raises(ValueError, match="allowed: csv, parquet"):
        s.with_record_format("feather")
    out = tmp_path / "o"
    swarmfind.run(s, backend="ideal", duration=10.0, out=out)
    assert (out / "trajectory.parquet").is_file()
    assert len(swarmfind.read_output(out)["trajectory"]) == 11 * s.n_robots
    bad = tmp_path / "bad.toml"
    bad.write_text('record_format = "xlsx"\n' + (SCENARIOS / "paper_fig8_9.toml").read_text())
    with pytest.raises(swarmfind.ScenarioError, match=r"bad.toml:1:17: field `record_format`: no output sink is registered as `xlsx`; registered: csv, parquet, mcap"):
        swarmfind.load(str(bad))
