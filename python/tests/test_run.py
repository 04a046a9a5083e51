"""swarmfind.run gives the CLI's numbers exactly, and out= writes the CLI's files."""

import json

import numpy as np
import pytest

import swarmfind
from conftest import read_columns, run_cli, scenario

CASES = [
    ("paper_fig8_9.toml", "rapier", 150.0),
    ("paper_fig10.toml", "ideal", 150.0),
    ("collide.toml", "rapier", None),  # contacts
    ("collide.toml", "ideal", None),
]

FLOATS = ["t", "x", "y", "vx", "vy"]
METRIC_FLOATS = ["t", "spacing_error", "tracking_error", "min_robot_distance", "min_obstacle_distance"]


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def as_float(cells):
    """CSV cells as f64 (Rust's shortest round-trip form parses back exactly); empty is NaN."""
    return np.array([float(c) if c != "" else np.nan for c in cells])


def cli_run(cli, tmp_path, name, backend, duration):
    out = tmp_path / f"cli-{backend}"
    args = ["run", scenario(name), "--backend", backend, "--out", str(out), "--quiet"]
    if duration is not None:
        args += ["--duration", str(duration)]
    p = run_cli(cli, *args)
    assert p.returncode == 0, p.stderr
    return out


@pytest.mark.parametrize("name,backend,duration", CASES)
def test_run_equals_the_cli_to_the_bit(tmp_path, cli, name, backend, duration):
    out = cli_run(cli, tmp_path, name, backend, duration)
    r = swarmfind.run(scenario(name), backend=backend, duration=duration)
    assert r.ok

    traj = read_columns(out / "trajectory.csv")
    assert list(r.trajectory) == ["t", "robot", "x", "y", "vx", "vy", "member"]
    assert r.trajectory.rows == len(traj["t"]) > 0
    for k in FLOATS:
        assert np.array_equal(bits(r.trajectory[k]), bits(as_float(traj[k]))), k
    assert r.trajectory["robot"].tolist() == [int(c) for c in traj["robot"]]
    assert r.trajectory["member"].tolist() == [c == "1" for c in traj["member"]]

    met = read_columns(out / "metrics.csv")
    assert r.metrics["members"].tolist() == [int(c) for c in met["members"]]
    for k in METRIC_FLOATS:
        assert np.array_equal(bits(r.metrics[k]), bits(as_float(met[k]))), k

    with open(out / "summary.json") as f:
        summary = json.load(f)
    assert set(r.summary) == set(summary)
    for k in summary:
        if k != "wall_seconds":
            assert r.summary[k] == summary[k], k

    con = read_columns(out / "contacts.csv")
    assert len(r.contacts["t_start"]) == len(con["t_start"]) == summary["contacts"]
    assert np.array_equal(bits(r.contacts["t_start"]), bits(as_float(con["t_start"])))
    assert np.array_equal(bits(r.contacts["t_end"]), bits(as_float(con["t_end"])))
    assert np.array_equal(bits(r.contacts["max_depth"]), bits(as_float(con["max_depth"])))
    assert r.contacts["a"].tolist() == con["a"] and r.contacts["b"].tolist() == con["b"]
    if name == "collide.toml":
        assert summary["contacts"] > 0


@pytest.mark.parametrize("backend", ["rapier", "ideal"])
def test_out_writes_the_clis_files_byte_for_byte(tmp_path, cli, backend):
    name, duration = "paper_fig8_9.toml", 60.0
    cli_out = cli_run(cli, tmp_path, name, backend, duration)
    py_out = tmp_path / "py"
    r = swarmfind.run(scenario(name), backend=backend, duration=duration, out=py_out)
    assert r.out == str(py_out)
    for f in ["trajectory.csv", "metrics.csv", "contacts.csv", "scenario.json"]:
        assert (py_out / f).read_bytes() == (cli_out / f).read_bytes(), f
    a, b = (json.loads((d / "summary.json").read_text()) for d in (py_out, cli_out))
    a.pop("wall_seconds"), b.pop("wall_seconds")
    assert a == b
    assert r.summary["steps"] == 6000


def test_a_failed_run_is_returned_with_its_status(tmp_path):
    r = swarmfind.run(scenario("collide.toml"), backend="ideal", require_no_contact=True)
    assert not r.ok
    assert r.summary["stop_reason"] == "forbidden_contact"
    assert r.summary["status"].startswith("simulation failed at t = ")
    assert r.failure == r.summary["status"]
    # the rows up to the failure are there, and no later ones
    assert r.trajectory["t"].max() <= r.summary["simulated_seconds"]


def test_to_pandas_gives_the_csv_columns():
    pd = pytest.importorskip("pandas")
    r = swarmfind.run(scenario("paper_fig6_7.toml"), backend="ideal", duration=10.0)
    traj, met, con = r.to_pandas()
    assert list(traj.columns) == ["t", "robot", "x", "y", "vx", "vy", "member"]
    assert len(traj) == 4 * 11
    assert list(met.columns) == ["t", "members", "spacing_error", "tracking_error",
                                 "min_robot_distance", "min_obstacle_distance"]
    assert list(con.columns) == ["t_start", "t_end", "a", "b", "max_depth"] and len(con) == 0
    assert isinstance(traj, pd.DataFrame)


def test_read_output_reads_a_run_directory(tmp_path):
    pytest.importorskip("pandas")
    r = swarmfind.run(scenario("paper_fig6_7.toml"), backend="ideal", duration=5.0, out=tmp_path / "o")
    back = swarmfind.read_output(tmp_path / "o")
    assert back["summary"]["steps"] == 500
    assert np.array_equal(back["trajectory"]["x"].to_numpy(), r.trajectory["x"])
    assert back["trajectory"]["member"].tolist() == r.trajectory["member"].tolist()


def test_unknown_backend_is_a_value_error():
    with pytest.raises(ValueError, match="unknown backend `bullet`; allowed: rapier, ideal"):
        swarmfind.run(scenario("paper_fig6_7.toml"), backend="bullet", duration=1.0)
