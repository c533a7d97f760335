"""Scenarios with a moving reference (reference: circle | random_target, tools/owmr/scenario.py):
their defaults, and each bad value an error naming the file, its line and the key."""

import math

import pytest
from test_scenario import error, write  # the scenario tests' file and error helpers

from owmr import paths, scenario


def test_circle_defaults_duration_and_start(tmp_path):
    sc = scenario.load(write(tmp_path, "reference: circle\ncircle:\n  centre: [1, 2]\n  radius: 3\n"))
    assert scenario.is_reference(sc) and not scenario.is_map(sc)
    assert sc["circle"] == {**scenario.CIRCLE_DEFAULTS, "centre": [1, 2], "radius": 3}
    # One lap of 2 pi 3 m at the default 0.5 m/s: 37.699 s, whole steps of 10 ms up.
    assert scenario.steps(sc) == math.ceil(2 * math.pi * 3 / 0.5 / 0.01)
    assert sc["start"] == [4.0, 2.0, 0.0]          # centre + (R, 0), the reference's first pose
    assert sc["localisation_noise"] == 0.03 and sc["controller"] == "bls"
    # A loaded scenario is a valid scenario again (owmr run checks it once more).
    assert scenario.from_dict(sc, "scenario") == sc


def test_random_target_defaults_and_overrides(tmp_path):
    sc = scenario.load(write(tmp_path, "reference: random_target\nstart: [0, 0, 0.5]\nduration_s: 50\n"),
                       controller="pid", seed=4)
    assert sc["random_target"] == scenario.RANDOM_TARGET_DEFAULTS and sc["random_target"]["length"] == 30.0
    assert sc["start"] == [0.0, 0.0, 0.5] and sc["duration_s"] == 50 and sc["controller"] == "pid"
    assert sc["seed"] == 4


@pytest.mark.parametrize("name", ["circle.yaml", "random_target.yaml"])
def test_shipped_reference_scenarios(name):
    sc = scenario.load(paths.scenario(name))
    assert sc["localisation_noise"] == 0.03 and sc["controller"] == "bls" and sc["mode"] == "lockstep"
    assert scenario.load(paths.scenario(name), controller="pid")["controller"] == "pid"


BAD = [
    ("reference: square\n", 1, "reference", "must be circle or random_target"),
    ("reference: circle\ncircle:\n  radius: 0\n", 3, "circle.radius", "must be a number > 0"),
    ("reference: circle\ncircle:\n  radius: 1\n  speed: -0.5\n", 4, "circle.speed", "must be a number > 0"),
    ("reference: circle\ncircle:\n  speed: 40\n", 3, "circle.speed", "must be at most VelFf's 32.767 m/s"),
    ("reference: circle\ncircle:\n  laps: 0\n", 3, "circle.laps", "must be a number > 0"),
    ("reference: circle\ncircle:\n  centre: [299, 0]\n  radius: 2\n", 4, "circle.radius",
     "the circle (centre [299, 0], radius 2 m) must lie within the protocol's -300 .. 300 m"),
    ("reference: circle\ncircle:\n  centre: [1]\n", 3, "circle.centre", "must be a list of 2 numbers"),
    ("reference: circle\ncircle:\n  size: 1\n", 3, "circle.size", "unknown key"),
    ("reference: circle\ncircle:\n  heading: 4\n", 3, "circle.heading", "must be a number >= -3.14159"),
    ("reference: circle\nrandom_target:\n  length: 3\n", 2, "random_target",
     "is the block of reference: random_target, but this scenario has reference: circle"),
    ("reference: circle\ngoal: [1, 2, 0]\n", 2, "goal", "unknown key"),
    ("reference: circle\nmode: realtime\n", 2, "mode", "a reference scenario runs in lockstep only"),
    ("reference: random_target\nrandom_target:\n  length: -30\n", 3, "random_target.length",
     "must be a number > 0"),
    ("reference: random_target\nrandom_target:\n  speed_min: 0.8\n  speed_max: 0.5\n", 3,
     "random_target.speed_min", "must be at most speed_max (0.5)"),
    ("reference: random_target\nrandom_target:\n  speed_max: 50\n", 3, "random_target.speed_max",
     "must be at most VelFf's"),
    ("reference: random_target\nrandom_target:\n  turn_rate_max: -1\n", 3, "random_target.turn_rate_max",
     "must be a number >= 0"),
    ("reference: random_target\nrandom_target:\n  segment_s: 0\n", 3, "random_target.segment_s",
     "must be a number > 0"),
    ("reference: random_target\nrandom_target:\n  seed: 1.5\n", 3, "random_target.seed", "must be an integer"),
    ("reference: random_target\nrandom_target:\n  start: [290, 0]\n", 3, "random_target.start",
     "a walk of 30 m from [290, 0] may leave the protocol's"),
]


@pytest.mark.parametrize("text, line, key, problem", BAD)
def test_bad_values_name_file_line_and_key(tmp_path, text, line, key, problem):
    path = write(tmp_path, text)
    e = error(path)
    assert (e.key, e.line) == (key, line), str(e)
    assert str(e).startswith(f"{path}:{line}: {key}: {problem}"), str(e)


def test_bad_override_is_blamed_on_the_command_line(tmp_path):
    e = error(write(tmp_path, "reference: circle\n"), mode="realtime")
    assert str(e).startswith("command line: mode: a reference scenario runs in lockstep only")
