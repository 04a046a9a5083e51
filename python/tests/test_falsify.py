"""swarmfind.falsify: the same search and the same falsify.json as `swarmfind falsify`."""

import json
import os

import pytest

import swarmfind
from conftest import REPO, run_cli, scenario


def _without_time(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "seconds"}


def test_falsify_returns_what_the_command_writes(tmp_path, cli):
    out = tmp_path / "cli"
    p = run_cli(cli, "falsify", "scenarios/falsify_ring.toml", "--out", str(out), "--quiet", "--jobs", "2")
    assert p.returncode == 1, p.stderr
    from_cli = json.loads((out / "falsify.json").read_text())
    # The command names the file as given, relative to the repository: so here.
    py_out = tmp_path / "py"
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        r = swarmfind.falsify("scenarios/falsify_ring.toml", py_out, jobs=1)
    finally:
        os.chdir(cwd)
    assert _without_time(r) == _without_time(from_cli)
    assert r["contact"] is True and r["worst"]["objective"] < 0
    assert _without_time(json.loads((py_out / "falsify.json").read_text())) == _without_time(from_cli)
    assert (py_out / "history.csv").read_bytes() == (out / "history.csv").read_bytes()
    assert (py_out / "worst.toml").read_bytes() == (out / "worst.toml").read_bytes()
    assert (py_out / "figures" / "convergence.png").is_file()


def test_a_bad_file_raises_the_commands_located_error(tmp_path):
    (tmp_path / "base.toml").write_text(open(scenario("falsify_ring_base.toml")).read())
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "base.toml"\nbudget = 10\n[vary]\nduration = { min = 5.0, max = 2.0 }\n')
    with pytest.raises(swarmfind.ScenarioError, match=r"bad.toml:4:\d+: field `vary.duration.max`"):
        swarmfind.falsify(bad)
