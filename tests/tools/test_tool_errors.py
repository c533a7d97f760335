"""owmr's commands give a clear error and a non-zero exit for a user's mistake."""

import subprocess
import sys

import pytest


def owmr(*args, env=None):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True,
                          env=env, timeout=60)


@pytest.fixture
def no_channel_env(monkeypatch):
    import os

    env = dict(os.environ)
    env.pop("OWMR_CAN_CHANNEL", None)
    return env


def test_send_without_channel(no_channel_env):
    r = owmr("send", "goto", "1", "2", "0", env=no_channel_env)
    assert r.returncode == 2
    assert "error: no CAN channel" in r.stderr and "Traceback" not in r.stderr


def test_send_on_missing_interface():
    r = owmr("send", "estop", "--channel", "owmrnosuch0")
    assert r.returncode == 1
    assert "error: cannot open CAN bus" in r.stderr and "owmrnosuch0" in r.stderr


@pytest.mark.parametrize("args", [["send", "goto", "1", "x", "0"], ["send", "mode", "lqr"],
                                  ["send", "goto", "1", "2", "3", "--timeout", "-1"], ["send"]])
def test_send_bad_arguments(args):
    r = owmr(*args)
    assert r.returncode == 2
    assert "usage:" in r.stderr


@pytest.mark.parametrize("content, message", [
    ("goal: [1, 2]\n", "goal: must be [x, y, theta]"),
    ("start: [0, 0, 0]\n", "goal: is required"),
    ("goal: [1, 2, 3]\nspeed: 3\n", "speed: unknown key"),
    ("goal: [1, 2, 3]\ncontroller: lqr\n", "controller: must be bls or pid"),
    ("goal: [400, 2, 3]\n", "goal: x and y must be within the protocol's"),
    ("goal: [1, 2, 3\n", "not valid YAML"),
    ("- 1\n- 2\n", "expected a mapping"),
    ("goal: [1, 2, 3]\nduration_s: 0\n", "duration_s: must be a number > 0"),
    ("goal: [1, 2, 3]\nseed: abc\n", "seed: must be an integer"),
    ("goal: [1, 2, 3]\ndt_s: .nan\n", "dt_s: must be a number >= 1e-05"),
    ("map: m.yaml\nstart: [0, 0]\ngoal: [1, 1]\nsensor: {range: -1}\n", "sensor.range: must be a number > 0"),
])
def test_run_bad_scenarios(tmp_path, content, message):
    f = tmp_path / "s.yaml"
    f.write_text(content)
    r = owmr("run", str(f), "--channel", "vcan0")
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith(f"error: {f}:") and message in r.stderr and "Traceback" not in r.stderr


def test_run_bad_override(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("goal: [1, 2, 3]\n")
    r = owmr("run", str(f), "--channel", "vcan0", "--noise", "-0.5")
    assert r.returncode == 2
    assert "error: command line: localisation_noise: must be a number >= 0" in r.stderr


def test_run_missing_scenario(tmp_path):
    r = owmr("run", str(tmp_path / "nope.yaml"), "--channel", "vcan0")
    assert r.returncode == 2
    assert "cannot read scenario" in r.stderr


def test_plan_needs_a_map_scenario(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("goal: [1, 2, 3]\n")
    r = owmr("plan", "m.yaml", "--start", "0,0", "--goal", "1,1", "--scenario", str(f))
    assert r.returncode == 2
    assert f"error: {f}: map: is required" in r.stderr and "Traceback" not in r.stderr


def test_plot_missing_and_bad_logs(tmp_path):
    r = owmr("plot", str(tmp_path / "nope.lcmlog"))
    assert r.returncode == 1 and "no such log file" in r.stderr
    bad = tmp_path / "bad.lcmlog"
    bad.write_bytes(b"this is not an LCM log")
    r = owmr("plot", str(bad))
    assert r.returncode == 1 and "error:" in r.stderr and "Traceback" not in r.stderr
