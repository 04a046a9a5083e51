"""swarmfind.load: paths, TOML strings, and the CLI's located error messages."""

import pathlib

import pytest

import swarmfind
from conftest import REPO, run_cli, scenario

GOOD = """
name = "two"
duration = 2.0
[[robots]]
position = [0.0, 0.0]
[[robots]]
position = [15.0, 0.0]
[target]
kind = "linear"
p0 = [100.0, 0.0]
"""


def test_loads_a_path_a_pathlike_and_a_toml_string():
    a = swarmfind.load(scenario("paper_fig8_9.toml"))
    b = swarmfind.load(pathlib.Path(scenario("paper_fig8_9.toml")))
    assert a.name == b.name == "Swarm-finding of a free robot (paper Figs. 8-9)"
    assert (a.n_robots, a.n_obstacles, a.duration, a.dt, a.steps) == (4, 2, 1500.0, 0.01, 150000)
    s = swarmfind.load(GOOD)
    assert (s.name, s.n_robots, s.steps, s.source) == ("two", 2, 200, None)
    assert s.initial_positions.tolist() == [[0.0, 0.0], [15.0, 0.0]]
    assert swarmfind.load(s) is s


def test_with_duration_rounds_to_whole_steps_and_rejects_nonsense():
    s = swarmfind.load(GOOD).with_duration(1.234)
    assert s.steps == 123
    with pytest.raises(ValueError):
        swarmfind.load(GOOD).with_duration(-1.0)


BAD = {
    "unknown_key.toml": GOOD + "[params.link]\nk9 = 1.0\n",
    "overlap.toml": GOOD.replace("[15.0, 0.0]", "[1.5, 0.0]"),
    "r0.toml": GOOD + "[params.link]\ndesired_distance = 40.0\n",
    "syntax.toml": GOOD + "duration = = 3\n",
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_errors_carry_the_clis_message(tmp_path, cli, name):
    path = tmp_path / name
    path.write_text(BAD[name])
    with pytest.raises(swarmfind.ScenarioError) as e:
        swarmfind.load(str(path))
    p = run_cli(cli, "check", str(path))
    assert p.returncode == 2
    assert p.stderr.startswith("error: ")
    assert str(e.value) == p.stderr[len("error: ") :].rstrip("\n")
    # file:line:column: field `...`: message
    first = str(e.value).splitlines()[0]
    assert first.startswith(f"{path}:")
    line, column = first[len(str(path)) + 1 :].split(":")[:2]
    assert int(line) >= 1 and int(column) >= 1
    assert "field `" in first


def test_a_toml_string_is_named_string_in_errors():
    with pytest.raises(swarmfind.ScenarioError, match=r"^<string>:12:1: field `params.link.k9`"):
        swarmfind.load(BAD["unknown_key.toml"])


def test_a_missing_file_is_a_scenario_error():
    with pytest.raises(swarmfind.ScenarioError, match="cannot read"):
        swarmfind.load(str(REPO / "scenarios" / "no_such_file.toml"))


def test_scenario_error_is_a_value_error():
    assert issubclass(swarmfind.ScenarioError, ValueError)


def test_scenario_warnings_are_python_warnings():
    with pytest.warns(UserWarning, match=r"collide.toml: params.link.k1 = 0 switches that force term off"):
        s = swarmfind.load(scenario("collide.toml"))
    assert any("params.obstacle.gain = 0" in w for w in s.warnings)
