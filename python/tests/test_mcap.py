"""`--record-format mcap`: run.mcap read with the reference reader (PyPI `mcap`),
every message validated against its JSON schema (`/scene` against the schema
that Foxglove publishes in npm's @foxglove/schemas, the others against the
file's own Schema records), and the robots' state equal to trajectory.csv's to
the bit."""

import collections
import csv
import json
import os
import pathlib
import shutil
import struct
import subprocess

import pytest

from conftest import run_cli, scenario

mcap_reader = pytest.importorskip("mcap.reader", reason="needs the `mcap` package (pip install mcap)")
jsonschema = pytest.importorskip("jsonschema", reason="needs the `jsonschema` package (pip install jsonschema)")

# Scenario file and duration (s): 10 robots and no obstacle; 40 robots past a
# circle, a box and a polygon; 3 robots that collide (with each other and a box)
# between recorded instants; and, written below, "events" (robots removed and
# added) and "unicycles" (the 10 robots as unicycles: headings and turn rates).
SCENARIOS = {
    "plain": (scenario("learn_swarm10.toml"), "6"),
    "obstacles": (scenario("olfati_saber_flock.toml"), "6"),
    "contacts": (scenario("collide.toml"), "10"),
    "events": (None, "8"),
    "unicycles": (None, "6"),
}
EVENTS = """
[[events]]
t = 2.0
kind = "remove"
robot = 1
[[events]]
t = 4.5
kind = "add"
position = [150.0, 40.0]
velocity = [0.0, 0.0]
"""
TOPICS = {"/scene", "/positions", "/velocities", "/membership", "/metrics", "/contacts"}
METRICS = ["spacing_error", "tracking_error", "min_robot_distance", "min_obstacle_distance"]


def bits(x: float) -> bytes:
    """The f64's bytes: equal floats to the bit (-0.0 is not 0.0, as == would say)."""
    return struct.pack("<d", x)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def runs(cli, tmp_path_factory):
    """Each scenario run on ideal for its duration twice: as mcap and as csv."""
    base = tmp_path_factory.mktemp("mcap")
    text = pathlib.Path(scenario("learn_swarm10.toml")).read_text()
    written = {"events": text + EVENTS, "unicycles": text + '\n[robot]\nmodel = "unicycle"\n'}
    for key, t in written.items():
        (base / f"{key}.toml").write_text(t)
    out = {}
    for key, (path, duration) in SCENARIOS.items():
        path = path or str(base / f"{key}.toml")
        dirs = {}
        for fmt in ("mcap", "csv"):
            d = base / f"{key}-{fmt}"
            r = run_cli(
                cli, "run", path, "--backend", "ideal", "--duration", duration,
                "--record-format", fmt, "--quiet", "--out", str(d),
            )
            assert r.returncode == 0, r.stderr
            dirs[fmt] = d
        out[key] = dirs
    return out


def messages(path):
    """(schema, channel, message, decoded JSON) of every message, in log-time order."""
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        return [(s, c, m, json.loads(m.data)) for s, c, m in reader.iter_messages(log_time_order=True)]


def by_topic(path):
    out = collections.defaultdict(list)
    for s, c, m, d in messages(path):
        out[c.topic].append((m, d))
    return out


@pytest.fixture(scope="module")
def foxglove_scene_schema():
    """foxglove.SceneUpdate's JSON schema from npm's @foxglove/schemas, whose
    directory (node_modules/@foxglove/schemas) is $FOXGLOVE_SCHEMAS_DIR; the
    package ships its schemas as a JS module, which node reads."""
    d = os.environ.get("FOXGLOVE_SCHEMAS_DIR")
    if not d:
        pytest.skip(
            "FOXGLOVE_SCHEMAS_DIR is unset: point it at node_modules/@foxglove/schemas "
            "(npm install @foxglove/schemas; .ci/python.sh does) to validate /scene"
        )
    node = shutil.which("node")
    assert node, "FOXGLOVE_SCHEMAS_DIR is set, but there is no node to read the package with"
    module = str(pathlib.Path(d).resolve() / "jsonschema")
    text = subprocess.run(
        [node, "-e", "process.stdout.write(JSON.stringify(require(process.argv[1]).SceneUpdate))", module],
        capture_output=True, text=True, check=True,
    ).stdout
    schema = json.loads(text)
    assert schema["title"] == "foxglove.SceneUpdate"
    return schema


def instants(rows):
    """trajectory.csv's rows grouped by t, in order: [(t, [rows])]."""
    out = []
    for r in rows:
        if not out or out[-1][0] != r["t"]:
            out.append((r["t"], []))
        out[-1][1].append(r)
    return out


@pytest.mark.parametrize("key", SCENARIOS)
def test_run_mcap_replaces_trajectory_and_metrics(runs, key):
    d = runs[key]["mcap"]
    assert (d / "run.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    for name in ("scenario.json", "contacts.csv", "summary.json"):
        assert (d / name).is_file(), name
    for name in ("trajectory.csv", "metrics.csv", "trajectory.parquet", "metrics.parquet"):
        assert not (d / name).exists(), name
    assert json.loads((d / "scenario.json").read_text())["record_format"] == "mcap"
    # The other files are the csv run's, but for the format and the wall time.
    csv_dir = runs[key]["csv"]
    assert (d / "contacts.csv").read_text() == (csv_dir / "contacts.csv").read_text()
    sm, sc = (json.loads((x / "summary.json").read_text()) for x in (d, csv_dir))
    sm.pop("wall_seconds"), sc.pop("wall_seconds")
    assert sm == sc


@pytest.mark.parametrize("key", SCENARIOS)
def test_every_message_validates_against_its_schema(runs, key, foxglove_scene_schema):
    path = runs[key]["mcap"] / "run.mcap"
    msgs = messages(path)
    assert {c.topic for _, c, _, _ in msgs} == TOPICS
    validators = {}
    for schema, channel, message, data in msgs:
        assert channel.message_encoding == "json"
        assert schema.encoding == "jsonschema"
        if channel.topic == "/scene":
            assert schema.name == "foxglove.SceneUpdate"
            v = validators.setdefault("/scene", jsonschema.Draft202012Validator(foxglove_scene_schema))
        else:
            assert schema.name.startswith("swarmfind.")
            if channel.topic not in validators:
                own = json.loads(schema.data)
                jsonschema.Draft202012Validator.check_schema(own)
                validators[channel.topic] = jsonschema.Draft202012Validator(own)
            v = validators[channel.topic]
        errors = list(v.iter_errors(data))
        assert not errors, f"{channel.topic} at {message.log_time}: {errors[0].message}"


def test_the_embedded_scene_schema_is_foxgloves(runs, foxglove_scene_schema):
    msgs = messages(runs["plain"]["mcap"] / "run.mcap")
    embedded = next(s for s, c, _, _ in msgs if c.topic == "/scene")
    assert json.loads(embedded.data) == foxglove_scene_schema


@pytest.mark.parametrize("key", SCENARIOS)
def test_state_equals_trajectory_csv_to_the_bit(runs, key):
    topics = by_topic(runs[key]["mcap"] / "run.mcap")
    frames = instants(read_csv(runs[key]["csv"] / "trajectory.csv"))
    metrics = read_csv(runs[key]["csv"] / "metrics.csv")
    assert len(frames) > 2
    assert ("heading" in frames[0][1][0]) == (key == "unicycles")
    for topic in TOPICS:
        assert len(topics[topic]) == len(frames), topic
    for k, (t, rows) in enumerate(frames):
        t = float(t)
        ns = round(t * 1e9)
        pos, vel, mem = (topics[x][k] for x in ("/positions", "/velocities", "/membership"))
        for m, d in (pos, vel, mem):
            assert m.log_time == ns and m.publish_time == ns
            assert bits(d["t"]) == bits(t)
        assert [r["robot"] for r in pos[1]["robots"]] == [int(r["robot"]) for r in rows]
        for p, v, mb, r in zip(pos[1]["robots"], vel[1]["robots"], mem[1]["robots"], rows, strict=True):
            assert p["robot"] == v["robot"] == mb["robot"] == int(r["robot"])
            assert (bits(p["x"]), bits(p["y"])) == (bits(float(r["x"])), bits(float(r["y"]))), (t, r)
            assert (bits(v["vx"]), bits(v["vy"])) == (bits(float(r["vx"])), bits(float(r["vy"]))), (t, r)
            assert mb["member"] == (r["member"] == "1")
            if "heading" in r:
                assert (bits(p["heading"]), bits(v["omega"])) == (bits(float(r["heading"])), bits(float(r["omega"])))
            else:
                assert "heading" not in p and "omega" not in v
        assert mem[1]["members"] == int(metrics[k]["members"])
        m, met = topics["/metrics"][k]
        assert m.log_time == ns and bits(met["t"]) == bits(float(metrics[k]["t"])) == bits(t)
        assert met["members"] == int(metrics[k]["members"])
        for name in METRICS:
            cell = metrics[k][name]
            # An empty metrics.csv cell (not defined) is null.
            assert (None if met[name] is None else bits(met[name])) == (bits(float(cell)) if cell else None), name


@pytest.mark.parametrize("key", SCENARIOS)
def test_the_scene_draws_robots_target_obstacles_and_links(runs, key):
    d = runs[key]["mcap"]
    scen = json.loads((d / "scenario.json").read_text())
    shapes = collections.Counter(o["shape"] for o in scen.get("obstacles", []))
    topics = by_topic(d / "run.mcap")
    for (m, scene), (_, pos) in zip(topics["/scene"], topics["/positions"], strict=True):
        entities = {e["id"]: e for e in scene["entities"]}
        assert set(entities) == {"robots", "target", "obstacles", "links"}
        for e in scene["entities"]:
            assert e["frame_id"] == "world"
            assert e["timestamp"]["sec"] * 10**9 + e["timestamp"]["nsec"] == m.log_time
        spheres = entities["robots"]["spheres"]
        assert [(s["pose"]["position"]["x"], s["pose"]["position"]["y"]) for s in spheres] == [
            (r["x"], r["y"]) for r in pos["robots"]
        ]
        assert len(entities["target"]["cubes"]) == 1
        ob = entities["obstacles"]
        assert len(ob["cylinders"]) == shapes["circle"]
        assert len(ob["cubes"]) == shapes["box"]
        assert len(ob["triangles"]) == len(ob["lines"]) == shapes["polygon"]
        (links,) = entities["links"]["lines"]
        assert links["type"] == 2 and len(links["points"]) % 2 == 0
    if key == "obstacles":
        assert shapes["circle"] and shapes["box"] and shapes["polygon"], shapes
    # The swarm holds together: the last instant has links.
    assert topics["/scene"][-1][1]["entities"][3]["lines"][0]["points"]


@pytest.mark.parametrize("key", SCENARIOS)
def test_contacts_appear_once_each_as_in_contacts_csv(runs, key):
    d = runs[key]["mcap"]
    listed = [c for _, msg in by_topic(d / "run.mcap")["/contacts"] for c in msg["contacts"]]
    rows = read_csv(d / "contacts.csv")
    assert [(c["a"], c["b"], c["t_start"]) for c in listed] == [(r["a"], r["b"], float(r["t_start"])) for r in rows]
    if key == "contacts":
        assert len(rows) >= 2, "collide.toml collides within its first 10 s"
        assert {r["a"].split(":")[0] + "-" + r["b"].split(":")[0] for r in rows} == {"robot-robot", "robot-obstacle"}


def test_absent_robots_are_left_out(runs):
    """Robot 1 leaves at t = 2, robot 10 arrives at t = 4.5: each topic lists
    the robots in the world, as trajectory.csv has rows for them."""
    topics = by_topic(runs["events"]["mcap"] / "run.mcap")
    for (_, pos), (_, scene) in zip(topics["/positions"], topics["/scene"], strict=True):
        ids = [r["robot"] for r in pos["robots"]]
        assert (1 in ids) == (pos["t"] < 2.0), pos["t"]
        assert (10 in ids) == (pos["t"] >= 4.5), pos["t"]
        assert len(scene["entities"][0]["spheres"]) == len(ids)


def test_plot_and_replay_refuse_an_mcap_run(cli, runs):
    d = str(runs["plain"]["mcap"])
    for command in ("plot", "replay"):
        r = run_cli(cli, command, d)
        assert r.returncode == 2, (command, r.stderr)
        assert "MCAP" in r.stderr and "trajectory.csv" in r.stderr, r.stderr


def test_read_output_refuses_an_mcap_run(runs):
    swarmfind = pytest.importorskip("swarmfind")
    with pytest.raises(ValueError, match="recorded as MCAP"):
        swarmfind.read_output(runs["plain"]["mcap"])


def test_python_run_writes_mcap_too(tmp_path):
    swarmfind = pytest.importorskip("swarmfind")
    r = swarmfind.run(scenario("learn_swarm10.toml"), "ideal", 3.0, out=tmp_path, record_format="mcap")
    assert r.ok
    assert (tmp_path / "run.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert not (tmp_path / "trajectory.csv").exists()
