"""Scenario files (tools/owmr/scenario.py): the shipped ones load with their
defaults, and every kind of bad input is a ScenarioError naming the file and
the key, never another exception."""

import glob
import math
import os
import re

import pytest

from owmr import paths, scenario
from owmr.errors import ScenarioError, UsageError

MAP_BASE = "map: ../maps/warehouse.yaml\nstart: [12, 22]\ngoal: [16, 27, 0.5]\n"


def write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def error(path, **overrides):
    with pytest.raises(ScenarioError) as exc:
        scenario.load(path, **overrides)
    return exc.value


# ---- valid files --------------------------------------------------------------------------

@pytest.mark.parametrize("path", sorted(glob.glob(paths.scenario("*.yaml"))))
def test_shipped_scenarios_load(path):
    sc = scenario.load(path)
    if scenario.is_reference(sc):  # a moving reference instead of a goal (test_scenario_reference.py)
        assert len(sc["start"]) == 3 and sc[sc["reference"]]
    for robot in sc["robots"] if scenario.has_robots(sc) else [] if scenario.is_reference(sc) else [sc]:
        assert len(robot["start"]) == 3 and len(robot["goal"]) == 3
    assert sc["controller"] in ("bls", "pid") and sc["dt_s"] > 0 and sc["duration_s"] > 0


def test_point_to_point_defaults(tmp_path):
    sc = scenario.load(write(tmp_path, "goal: [12, 11, 2.0943951]\n"))
    assert sc == {**scenario.POINT_TO_POINT_DEFAULTS, "goal": [12.0, 11.0, 2.0943951]}
    assert sc["name"] == "run" and sc["start"] == [0.0, 0.0, 0.0] and sc["duration_s"] == 20.0
    assert sc["localisation_noise"] == 0.03 and sc["mode"] == "lockstep" and sc["seed"] == 1
    assert not scenario.is_map(sc)


def test_point_to_point_file_values_and_overrides(tmp_path):
    path = write(tmp_path, "name: p\ngoal: [1, 2, 3]\ncontroller: pid\nseed: 7\nplant_args: [--max-missing, 3]\n")
    sc = scenario.load(path, controller=None, seed=9, duration_s=2.5)
    assert sc["name"] == "p" and sc["controller"] == "pid"  # None: not overridden
    assert sc["seed"] == 9 and sc["duration_s"] == 2.5
    assert sc["plant_args"] == ["--max-missing", "3"]


def test_defaults_are_not_shared_between_loads(tmp_path):
    path = write(tmp_path, "goal: [1, 2, 3]\n")
    scenario.load(path)["plant_args"].append("x")
    assert scenario.load(path)["plant_args"] == []
    assert scenario.POINT_TO_POINT_DEFAULTS["plant_args"] == []


def test_map_scenario_defaults_and_paths(tmp_path):
    path = write(tmp_path, MAP_BASE + "obstacles:\n  - {shape: circle, center: [1, 2], radius: 0.5}\n",
                 name="bay.yaml")
    sc = scenario.load(path, kind="map")
    assert scenario.is_map(sc)
    assert sc["name"] == "bay"  # the file's stem
    assert sc["start"] == [12.0, 22.0, 0.0] and sc["goal"] == [16.0, 27.0, 0.5]
    assert sc["duration_s"] == 300.0 and sc["localisation_noise"] == 0.0 and sc["robot_radius"] == 0.0
    assert sc["path"] == os.path.abspath(path)
    assert sc["map_yaml"] == os.path.normpath(os.path.join(str(tmp_path), "..", "maps", "warehouse.yaml"))
    assert sc["obstacles"] == [{"shape": "circle", "center": [1, 2], "radius": 0.5, "velocity": [0.0, 0.0],
                                "appear": 0.0, "vanish": math.inf}]


def test_numbers_the_c_loader_reads(tmp_path):
    # PyYAML reads 1e3 as a string; libyaml + strtod as a number. 5.0 is an integer.
    sc = scenario.load(write(tmp_path, MAP_BASE + "max_time: 1e3\nplanner: {scale: 5.0}\n"))
    assert sc["max_time"] == 1000.0 and sc["planner"]["scale"] == 5


def test_from_dict_checks_scenarios_built_in_code():
    sc = scenario.from_dict({**scenario.POINT_TO_POINT_DEFAULTS, "goal": [1, 0.5, 0.3]}, "test")
    assert sc["goal"] == [1.0, 0.5, 0.3]
    with pytest.raises(ScenarioError, match=r"^test: goal: is required$"):
        scenario.from_dict(dict(scenario.POINT_TO_POINT_DEFAULTS), "test")


# ---- bad input ----------------------------------------------------------------------------

@pytest.mark.parametrize("text, key, problem", [
    # wrong types
    ("goal: [1, 2, 3]\nseed: abc\n", "seed", "must be an integer >= 0 and <= 9223372036854775807, got 'abc'"),
    ("goal: [1, 2, 3]\nseed: 1.5\n", "seed", "must be an integer"),
    ("goal: [1, 2, 3]\nseed: true\n", "seed", "must be an integer"),
    ("goal: [1, 2, 3]\nduration_s: ten\n", "duration_s", "must be a number > 0 and <= 1e+07, got 'ten'"),
    ("goal: [1, 2]\n", "goal", "must be [x, y, theta], got [1, 2]"),
    ("goal: [1, two, 3]\n", "goal", "must be [x, y, theta] of finite numbers"),
    ("goal: here\n", "goal", "must be [x, y, theta]"),
    ("goal: [1, 2, 3]\nname: [a]\n", "name", "must be a non-empty string"),
    ("goal: [1, 2, 3]\nplant_args: --fast\n", "plant_args", "must be a list of command-line arguments"),
    ("goal: [1, 2, 3]\ncontroller: lqr\n", "controller", "must be bls or pid, got 'lqr'"),
    ("goal: [1, 2, 3]\nmode: fast\n", "mode", "must be lockstep or realtime, got 'fast'"),
    (MAP_BASE + "sensor: 3\n", "sensor", "must be a mapping of keys"),
    (MAP_BASE + "obstacles: 3\n", "obstacles", "must be a list"),
    (MAP_BASE + "planner: {search: bfs}\n", "planner.search", "must be astar or jps, got 'bfs'"),
    (MAP_BASE + "planner: {scale: 2.5}\n", "planner.scale", "must be an integer >= 1 and <= 1000"),
    (MAP_BASE + "obstacles:\n  - {shape: star, center: [1, 1]}\n", "obstacles[0].shape", "must be circle or rect"),
    (MAP_BASE + "obstacles:\n  - {shape: rect, center: [1], size: [1, 1]}\n", "obstacles[0].center",
     "must be a list of 2 numbers"),
    # unknown keys
    ("goal: [1, 2, 3]\nspeed: 3\n", "speed", "unknown key (known: name, controller"),
    (MAP_BASE + "speeed: 2\n", "speeed", "unknown key"),
    (MAP_BASE + "sensor: {range: 2, fov: 90}\n", "sensor.fov", "unknown key (known: range, resolution_deg"),
    (MAP_BASE + "obstacles:\n  - {shape: circle, center: [1, 1], radius: 1, colour: red}\n",
     "obstacles[0].colour", "unknown key"),
    # missing required keys
    ("start: [0, 0, 0]\n", "goal", "is required"),
    ("map: m.yaml\ngoal: [1, 1]\n", "start", "is required"),
    ("map: m.yaml\nstart: [1, 1]\n", "goal", "is required"),
    (MAP_BASE + "obstacles:\n  - {shape: circle, radius: 1}\n", "obstacles[0].center", "is required"),
    (MAP_BASE + "obstacles:\n  - {shape: circle, center: [1, 1]}\n", "obstacles[0]", "needs a radius"),
    (MAP_BASE + "obstacles:\n  - {shape: rect, center: [1, 1]}\n", "obstacles[0]", "needs size"),
    # NaN and infinity
    ("goal: [1, 2, 3]\ndt_s: .nan\n", "dt_s", "must be a number >= 1e-05 and <= 1, got nan"),
    ("goal: [1, .nan, 3]\n", "goal", "of finite numbers"),
    ("goal: [1, 2, 3]\nduration_s: .inf\n", "duration_s", "must be a number > 0 and <= 1e+07, got inf"),
    (MAP_BASE + "robot_radius: .nan\n", "robot_radius", "must be a number >= 0 and <= 100"),
    # negative (or zero) where a positive number is needed
    ("goal: [1, 2, 3]\nduration_s: -1\n", "duration_s", "must be a number > 0 and <= 1e+07, got -1"),
    ("goal: [1, 2, 3]\ndt_s: 0\n", "dt_s", "must be a number >= 1e-05 and <= 1, got 0"),
    ("goal: [1, 2, 3]\nlocalisation_noise: -0.1\n", "localisation_noise", "must be a number >= 0 and <= 1"),
    ("goal: [1, 2, 3]\nseed: -1\n", "seed", "must be an integer >= 0 and <= 9223372036854775807, got -1"),
    (MAP_BASE + "robot_radius: -0.3\n", "robot_radius", "must be a number >= 0"),
    (MAP_BASE + "sensor: {range: 0}\n", "sensor.range", "must be a number > 0 and <= 1000, got 0"),
    (MAP_BASE + "obstacles:\n  - {shape: rect, center: [1, 1], size: [1, -2]}\n", "obstacles[0].size[1]",
     "must be a number > 0"),
    # out of range, and the checks across keys
    ("goal: [400, 2, 3]\n", "goal", "x and y must be within the protocol's -300 .. 300 m"),
    (MAP_BASE + "mode: realtime\n", "mode", "a map scenario runs in lockstep only"),
    (MAP_BASE + "sensor: {range: 2, lidar_range: 1}\n", "sensor.lidar_range", "must be at least sensor.range"),
    (MAP_BASE + "obstacles:\n  - {shape: circle, center: [1, 1], radius: 1, appear: 5, vanish: 2}\n",
     "obstacles[0].vanish", "must be later than appear (5)"),
])
def test_bad_values_name_the_file_the_line_and_the_key(tmp_path, text, key, problem):
    path = write(tmp_path, text)
    e = error(path)
    assert (e.source, e.key) == (path, key)
    assert problem in e.problem
    line = expected_line(text, key)
    assert e.line == line
    assert str(e).startswith(f"{path}:{line}: {key}: " if line else f"{path}: {key}: ")


def expected_line(text, key):
    """The line an error about key names: the first line of text with the key's last part
    (``size:``; ``- `` for a list item), else that of the part around it; None for a missing
    top-level key."""
    parts = re.findall(r"\[\d+\]|[^.\[\]]+", key)
    while parts:
        wanted = "- " if parts[-1].startswith("[") else f"{parts[-1]}:"
        found = [n for n, line in enumerate(text.splitlines(), 1) if wanted in line]
        if found:
            return found[0]
        parts.pop()
    return None


@pytest.mark.parametrize("text, problem", [
    ("goal: [1, 2, 3\n", "not valid YAML"),
    ("- 1\n- 2\n", "expected a mapping of keys, got list"),
    ("", "expected a mapping of keys, got NoneType"),
])
def test_bad_files(tmp_path, text, problem):
    path = write(tmp_path, text)
    e = error(path)
    assert e.key is None and problem in str(e) and str(e).startswith(f"{path}: ")


def test_missing_file(tmp_path):
    path = str(tmp_path / "nope.yaml")
    assert str(error(path)) == f"{path}: cannot read scenario: No such file or directory"


def test_bad_overrides_are_blamed_on_the_command_line(tmp_path):
    path = write(tmp_path, "goal: [1, 2, 3]\n")
    e = error(path, localisation_noise=-1.0)
    assert str(e).startswith("command line: localisation_noise: must be a number >= 0")
    e = error(write(tmp_path, MAP_BASE, name="m.yaml"), mode="realtime")
    assert (e.source, e.key) == ("command line", "mode")


def test_kind_is_enforced(tmp_path):
    point, mapped = write(tmp_path, "goal: [1, 2, 3]\n"), write(tmp_path, MAP_BASE, name="m.yaml")
    assert str(error(point, kind="map")).startswith(f"{point}: map: is required")
    assert "not a map scenario" in str(error(mapped, kind="point-to-point"))


def test_scenario_errors_are_usage_errors():
    assert issubclass(ScenarioError, UsageError) and ScenarioError("f", "k", "p").exit_code == 2
