"""Hostile input to owmr's Python tools: every scenario value of the wrong type
is a ScenarioError at its file and line, NaN and infinity are refused in every
number on a command line, a run's name cannot leave the output folder, a FIFO
or a folder is refused as a scenario or map without blocking, and the
obstacle and ray counts are bounded."""

import argparse
import math
import os
import re
import subprocess
import sys

import can
import pytest

from owmr import argtypes, cli, scenario
from owmr import protocol as p
from owmr.commander import Commander
from owmr.errors import OwmrError, ScenarioError

HERE = os.path.dirname(os.path.abspath(__file__))
MAPS = os.path.normpath(os.path.join(HERE, "..", "..", "host_sim", "maps"))
WAREHOUSE = os.path.join(MAPS, "warehouse.yaml")


def owmr(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def load_error(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        scenario.load(str(path))
    return str(path), exc.value


# ---- every key type-checked, with its line ------------------------------------------------

P2P = "goal: [1, 0, 0]\n"
MAP = f"map: {WAREHOUSE}\nstart: [12, 22]\ngoal: [16, 27]\n"
REF = "reference: circle\n"
FLEET = f"map: {WAREHOUSE}\nrobots:\n  - {{name: a, start: [12, 22], goal: [16, 27]}}\n"

# (the file before the bad line, the bad line, the key the error names)
WRONG_TYPES = [
    (P2P, "name: [a]", "name"),
    (P2P, "controller: 3", "controller"),
    (P2P, "duration_s: long", "duration_s"),
    (P2P, "dt_s: {a: 1}", "dt_s"),
    (P2P, "mode: [lockstep]", "mode"),
    (P2P, "seed: abc", "seed"),
    (P2P, "seed: 1.5", "seed"),
    (P2P, "seed: true", "seed"),
    (P2P, "localisation_noise: high", "localisation_noise"),
    (P2P, "plant_args: --tau", "plant_args"),
    (P2P, "firmware_args: [[x]]", "firmware_args"),
    (P2P, "start: [0, zero, 0]", "start"),
    (P2P, "gains: 3", "gains"),
    (P2P, "gains: {pid_trans_kp: abc}", "gains.pid_trans_kp"),
    (P2P, "plant: {tau: slow}", "plant.tau"),
    (P2P, "plant: {cpr: 2.5}", "plant.cpr"),
    (P2P, "plant: [1]", "plant"),
    (MAP, "robot_radius: big", "robot_radius"),
    (MAP, "sensor: {range: far}", "sensor.range"),
    (MAP, "sensor: {lidar_rays: many}", "sensor.lidar_rays"),
    (MAP, "sensor: 5", "sensor"),
    (MAP, "fahp: {a: two}", "fahp.a"),
    (MAP, "fahp: {method: [chang]}", "fahp.method"),
    (MAP, "planner: {scale: x}", "planner.scale"),
    (MAP, "planner: {goal_tolerance: [1]}", "planner.goal_tolerance"),
    (MAP, "speed: fast", "speed"),
    (MAP, "time_step: null", "time_step"),
    (MAP, "max_time: {}", "max_time"),
    (MAP, "obstacles: {shape: circle}", "obstacles"),
    (MAP, "obstacles: [{shape: circle, center: [a, 1], radius: 1}]", "obstacles[0].center[0]"),
    (MAP, "obstacles: [{shape: rect, center: [1, 1], size: [1, x]}]", "obstacles[0].size[1]"),
    (MAP, "obstacles: [{shape: circle, center: [1, 1], radius: 1, appear: soon}]", "obstacles[0].appear"),
    (MAP, "obstacles: [{shape: circle, center: [1, 1], radius: 1, velocity: 3}]", "obstacles[0].velocity"),
    (REF, "circle: {radius: wide}", "circle.radius"),
    (REF, "circle: {centre: 0}", "circle.centre"),
    (REF.replace("circle", "random_target"), "random_target: {seed: x}", "random_target.seed"),
    (FLEET, "buses: two", "buses"),
    (FLEET, "interaction: 1", "interaction"),
]


@pytest.mark.parametrize("head, bad, key", WRONG_TYPES, ids=[w[1] for w in WRONG_TYPES])
def test_a_value_of_the_wrong_type_names_its_file_line_and_key(tmp_path, head, bad, key):
    path, exc = load_error(tmp_path, head + bad + "\n")
    line = head.count("\n") + 1
    assert str(exc).startswith(f"{path}:{line}: {key}: "), str(exc)


def test_a_nested_robot_key_names_the_robot_line(tmp_path):
    text = f"map: {WAREHOUSE}\nrobots:\n  - name: a\n    start: [12, 22]\n    goal: [16, 27]\n    radius: wide\n"
    path, exc = load_error(tmp_path, text)
    assert str(exc).startswith(f"{path}:6: robots[0].radius: "), str(exc)


def test_seed_abc_on_the_command_line_is_an_error_not_a_traceback(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("goal: [1, 0, 0]\nseed: abc\n")
    r = owmr("run", str(f), "--channel", "vcan0")
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: {f}:2: seed: must be an integer") and "Traceback" not in r.stderr


@pytest.mark.parametrize("text, key", [
    ("goal: [1, 0, 0]\nseed: 1" + "0" * 400 + "\n", "seed"),       # too large for a float
    ("goal: [1, 0, 0]\nseed: 9223372036854775808\n", "seed"),      # above owmr-world's --seed
    ("goal: [1, 0, 0]\nduration_s: 1e308\n", "duration_s"),        # steps would overflow
    ("goal: [1, 0, 0]\ndt_s: 1e-300\n", "dt_s"),
    ("goal: [1, 0, .nan]\n", "goal"),                               # NaN heading
    ("goal: [1, 0, 0]\nstart: [0, 0, .inf]\n", "start"),
    ("goal: [1, 0, 0]\nplant: {omega_max: .inf}\n", "plant.omega_max"),
    ("reference: circle\ncircle: {heading: .nan}\n", "circle.heading"),
])
def test_out_of_range_and_non_finite_values(tmp_path, text, key):
    _, exc = load_error(tmp_path, text)
    assert exc.key == key and exc.line is not None, str(exc)


def test_the_largest_seed_the_plant_takes_passes(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(f"goal: [1, 0, 0]\nseed: {2**63 - 1}\n")
    assert scenario.load(str(path))["seed"] == 2**63 - 1


@pytest.mark.parametrize("text", [
    "goal: " + "[" * 3000 + "]" * 3000 + "\n",   # nested past Python's recursion limit
    "goal: &g [1, 2, *g]\n",                      # a list that contains itself
    "a: &a [*a]\n",
])
def test_deep_and_recursive_yaml_is_an_error(tmp_path, text):
    path, exc = load_error(tmp_path, text)
    assert str(exc).startswith(path)


def test_a_file_that_is_not_utf8_is_an_error(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"goal: [1, 0, 0]\nname: \xff\xfe\n")
    with pytest.raises(ScenarioError, match="not UTF-8"):
        scenario.load(str(path))


def test_an_unhashable_key_is_an_error_naming_the_file(tmp_path):
    path, exc = load_error(tmp_path, "goal: [1, 0, 0]\n? []\n: 3\n")
    assert "not valid YAML" in str(exc) and f'in "{path}", line 2' in str(exc)


# ---- output names confined to the output folder --------------------------------------------

@pytest.mark.parametrize("name", ["../escape", "../../tmp/x", "/tmp/abs", "a/b", "a\\\\b", "..", ".", "a\\0b"])
def test_a_name_that_would_leave_the_output_folder_is_refused(tmp_path, name):
    path, exc = load_error(tmp_path, f'goal: [1, 0, 0]\nname: "{name}"\n')
    assert str(exc).startswith(f"{path}:2: name: must be a file name inside the output folder"), str(exc)


@pytest.mark.parametrize("name", ["run", "p2p-bls.2", "..hidden", "a..b"])
def test_a_plain_name_passes(tmp_path, name):
    path = tmp_path / "s.yaml"
    path.write_text(f'goal: [1, 0, 0]\nname: "{name}"\n')
    assert scenario.load(str(path))["name"] == name


def test_owmr_run_writes_nothing_outside_out_for_a_hostile_name(tmp_path):
    victim = tmp_path / "escape-bls"
    f = tmp_path / "deep" / "s.yaml"
    f.parent.mkdir()
    f.write_text("goal: [1, 0, 0]\nname: ../../../../../../../../..%s\n" % os.path.join(str(tmp_path), "escape"))
    r = owmr("run", str(f), "--transport", "sil")
    assert r.returncode == 2 and "name: must be a file name inside the output folder" in r.stderr, r.stderr
    assert not victim.exists()


def test_the_default_name_of_a_map_scenario_is_checked_too(tmp_path):
    f = tmp_path / "a\\b.yaml"  # the stem a\b would be a folder and a name on Windows
    f.write_text(MAP)
    with pytest.raises(ScenarioError, match="name: .*file name inside the output folder"):
        scenario.load(str(f))


def test_a_name_override_from_the_command_line_is_checked():
    with pytest.raises(ScenarioError, match="command line: name: must be a file name"):
        scenario.from_dict({"goal": [1, 0, 0]}, "test", name="../x")


# ---- regular files only ---------------------------------------------------------------------

@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "fifo.yaml"
    os.mkfifo(path)
    return str(path)


def test_a_fifo_scenario_is_refused_without_blocking(fifo):
    r = owmr("run", fifo, "--channel", "vcan0", timeout=30)
    assert r.returncode == 2 and "is a FIFO, not a regular file" in r.stderr, r.stderr


def test_a_folder_scenario_is_refused(tmp_path):
    with pytest.raises(ScenarioError, match="is a folder, not a regular file"):
        scenario.load(str(tmp_path))


def test_a_fifo_map_is_refused_at_the_map_line(tmp_path, fifo):
    path, exc = load_error(tmp_path, f"start: [1, 1]\ngoal: [2, 2]\nmap: {fifo}\n")
    assert str(exc).startswith(f"{path}:3: map: ") and "is a FIFO" in str(exc)


def test_owmr_plan_refuses_a_fifo_map(fifo):
    r = owmr("plan", fifo, "--start", "1,1", "--goal", "2,2", timeout=30)
    assert r.returncode == 2 and "is a FIFO, not a regular file" in r.stderr, r.stderr


def test_the_map_loader_refuses_a_folder(tmp_path):
    from owmr.plan import GridPlanner

    planner = GridPlanner()
    try:
        with pytest.raises(OwmrError, match="is a folder"):
            planner.load_map(str(tmp_path))
    finally:
        planner.close()


# ---- bounds on obstacles and rays -------------------------------------------------------------

def map_dict(**more):
    return {"map": "m.yaml", "start": [1, 1], "goal": [2, 2], **more}


def _c_bound(name):
    """A #define of the C scenario loader's header: the Python check must use the same budget."""
    header = os.path.join(HERE, "..", "..", "host_sim", "planner", "include", "owmr_input", "scenario.h")
    with open(header) as f:
        m = re.search(rf"^#define {name} (\d+)", f.read(), re.M)
    assert m, name
    return int(m.group(1))


def test_obstacles_are_bounded_as_in_the_c_loader():
    most = _c_bound("SCN_OBSTACLES_MAX")
    assert scenario.MAX_OBSTACLES == most
    one = {"shape": "circle", "center": [5.0, 5.0], "radius": 0.5}
    sc = scenario.from_dict(map_dict(obstacles=[one] * most), "test")
    assert len(sc["obstacles"]) == most
    with pytest.raises(ScenarioError, match=rf"obstacles: must have at most {most} entries, got {most + 1}"):
        scenario.from_dict(map_dict(obstacles=[one] * (most + 1)), "test")


def test_rays_per_scan_are_bounded_as_in_the_c_loader():
    most = _c_bound("SCN_RAYS_MAX")
    assert scenario.MAX_RAYS == most
    sc = scenario.from_dict(map_dict(sensor={"lidar_rays": most}), "test")
    assert sc["sensor"]["lidar_rays"] == most
    with pytest.raises(ScenarioError, match=rf"sensor.lidar_rays: must be an integer >= {_c_bound('SCN_RAYS_MIN')} "
                                            rf"and <= {most}"):
        scenario.from_dict(map_dict(sensor={"lidar_rays": most + 1}), "test")


# ---- NaN and infinity on every command line ---------------------------------------------------

@pytest.mark.parametrize("text", ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e999", "-1e999"])
def test_the_shared_types_refuse_nan_and_infinity(text):
    for kind in (argtypes.finite_float, argtypes.positive_float):
        with pytest.raises(argparse.ArgumentTypeError, match="finite"):
            kind(text)


def test_the_shared_types_take_finite_numbers():
    assert argtypes.finite_float("-1.5e3") == -1500.0
    assert argtypes.positive_float("0.25") == 0.25
    for text in ("0", "-1", "-0.0"):
        with pytest.raises(argparse.ArgumentTypeError, match="> 0"):
            argtypes.positive_float(text)
    with pytest.raises(argparse.ArgumentTypeError, match="not a number"):
        argtypes.finite_float("1,5")


def _actions(parser, where=()):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _actions(sub, (*where, name))
        else:
            yield where, action


def test_no_command_line_number_is_a_bare_float():
    """float() takes 'nan' and 'inf': every float option uses the shared finite types."""
    bare = [f"owmr {' '.join(w)} {a.option_strings or a.dest}" for w, a in _actions(cli.build_parser())
            if a.type is float]
    assert not bare, "float options without a finite check:\n" + "\n".join(bare)


@pytest.mark.parametrize("args", [
    ["send", "goto", "1", "2", "nan"],
    ["send", "goto", "inf", "2", "0"],
    ["send", "goto", "1", "2", "0", "--tolerance", "nan"],
    ["send", "goto", "1", "2", "0", "--timeout", "inf"],
    ["run", "s.yaml", "--duration", "inf"],
    ["run", "s.yaml", "--noise", "nan"],
    ["demo", "--duration", "nan"],
    ["busload", "--rate", "inf"],
    ["monitor", "--interval", "nan"],
    ["vcan", "--timeout", "inf", "--", "true"],
    ["plot", "x.lcm", "--fps", "inf"],
    ["fahp", "--a", "nan"],
    ["fahp", "--cr-max", "inf"],
])
def test_nan_and_infinity_are_usage_errors(args):
    r = owmr(*args)
    assert r.returncode == 2 and "must be a finite number" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_owmr_plan_refuses_a_nan_point():
    r = owmr("plan", WAREHOUSE, "--start", "nan,1", "--goal", "2,2")
    assert r.returncode == 2 and "two finite numbers" in r.stderr, r.stderr


def test_the_commander_refuses_a_nan_heading_instead_of_sending_pi():
    """atan2 of NaN is NaN, and min/max clamp it to a bound: the heading would go out as pi."""
    with can.Bus(interface="virtual", channel="owmr-hostile", receive_own_messages=False) as bus, \
            can.Bus(interface="virtual", channel="owmr-hostile") as peer:
        cmd = Commander(bus)
        for bad in (dict(x=1.0, y=2.0, theta=math.nan), dict(x=math.inf, y=2.0, theta=0.0)):
            with pytest.raises(OwmrError, match="not a finite number"):
                cmd.goto(**bad)
        with pytest.raises(OwmrError, match="omega nan is not a finite number"):
            cmd.vel_ff(0.0, 0.0, math.nan)
        assert peer.recv(timeout=0.2) is None  # nothing went out
        cmd.goto(1.0, 2.0, 3.0)  # a finite heading still goes out as given
        frames = [peer.recv(timeout=1.0) for _ in range(4)]
        decoded = [cmd.proto.decode(m.arbitration_id, m.data) for m in frames if m is not None]
        heads = [v["theta"] for name, v in decoded if name == p.POSE_SP_HEAD]
        assert heads and all(abs(t - 3.0) < 1e-3 for t in heads), decoded
