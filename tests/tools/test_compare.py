"""owmr compare (tools/owmr/compare.py) and what it stands on: the scenario keys gains: and plant:
(tools/owmr/scenario.py), their way into the firmware (ConfigCmd before the setpoint) and into
both plant programs' command lines, the tuning cost's terms (owmr.metrics) and the confidence
intervals, checked against independent computations; then a small whole run."""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
import scipy.stats
from test_scenario import error, write  # the scenario tests' file and error helpers

from owmr import compare, metrics, paths, procs
from owmr import protocol as p
from owmr import scenario
from owmr.lcmlog import read_states
from owmr.run_sil import START, commander_frames, run_scenario_sil, sil_command

GOAL = "goal: [12.0, 11.0, 2.0943951]\n"


def owmr(*args):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True, timeout=300)


# ---- gains: ----------------------------------------------------------------------------------

def test_gains_load_in_order_as_numbers(tmp_path):
    sc = scenario.load(write(tmp_path, GOAL + "gains:\n  pid_trans_kp: 0.5\n  bls_rot_err_norm: 2\n"
                                             "  v_max: 1e0\n"))
    assert list(sc["gains"].items()) == [("pid_trans_kp", 0.5), ("bls_rot_err_norm", 2.0), ("v_max", 1.0)]
    ref = scenario.load(write(tmp_path, "reference: circle\ngains:\n  bls_trans_alpha: 0.02\n", "c.yaml"))
    assert ref["gains"] == {"bls_trans_alpha": 0.02}
    assert "gains" not in scenario.load(write(tmp_path, GOAL, "plain.yaml"))


@pytest.mark.parametrize("text, line, key, message", [
    ("gains:\n  pid_trans_kq: 1\n", 3, "gains.pid_trans_kq", "unknown ConfigParam (known: pid_trans_kp,"),
    ("gains:\n  pid_trans_kp: 40000\n", 3, "gains.pid_trans_kp", "<= 32768"),
    ("gains:\n  pid_trans_kp: -40000\n", 3, "gains.pid_trans_kp", ">= -32768"),
    ("gains:\n  pid_trans_kp: fast\n", 3, "gains.pid_trans_kp", "must be a number"),
    ("gains:\n  pid_trans_kp: .nan\n", 3, "gains.pid_trans_kp", "must be a number"),
    ("gains: [1, 2]\n", 2, "gains", "must be a mapping of ConfigParam names"),
    ("plant:\n  wheel_radius: 0\n", 3, "plant.wheel_radius", "must be a number > 0"),
    ("plant:\n  tau: -0.01\n", 3, "plant.tau", "must be a number >= 0"),
    ("plant:\n  cpr: 1.5\n", 3, "plant.cpr", "must be an integer >= 0"),
    ("plant:\n  friction: 1\n", 3, "plant.friction", "unknown key (known: wheel_radius,"),
])
def test_bad_gains_and_plant_keys_name_the_line_and_key(tmp_path, text, line, key, message):
    path = write(tmp_path, GOAL + text)
    exc = error(path)
    assert str(exc).startswith(f"{path}:{line}: {key}: "), str(exc)
    assert message in str(exc), str(exc)


def test_every_config_param_of_the_dbc_is_a_gain(tmp_path):
    names = [c.name.lower() for c in p.ConfigParam]
    assert "bls_trans_err_norm" in names and "wheel_max" in names
    text = GOAL + "gains:\n" + "".join(f"  {n}: 1.5\n" for n in names)
    assert list(scenario.load(write(tmp_path, text))["gains"]) == names


def _config_frames(frames):
    proto = p.Protocol()
    cid = proto.frame_id(p.CONFIG_CMD)
    return [(step, proto.decode(fid, data)[1]) for step, fid, data in frames if fid == cid]


def test_the_commander_sends_each_gain_before_the_setpoint(tmp_path):
    sc = scenario.load(write(tmp_path, GOAL + "controller: pid\ngains:\n  pid_trans_kp: 0.75\n"
                                             "  pid_rot_kd: 0.3\n"))
    frames = commander_frames(sc)
    config = _config_frames(frames)
    # Each event twice, in the file's order, all before the first SYNC.
    assert [(s, c["param"]) for s, c in config] == [(START, p.ConfigParam.PID_TRANS_KP)] * 2 + \
        [(START, p.ConfigParam.PID_ROT_KD)] * 2
    assert config[0][1]["value"] == pytest.approx(0.75, abs=2**-16)
    assert config[2][1]["value"] == pytest.approx(0.3, abs=2**-16)
    proto = p.Protocol()
    order = [fid for _, fid, _ in frames]
    cid, mode, pos = (proto.frame_id(n) for n in (p.CONFIG_CMD, p.MODE_CMD, p.POSE_SP_POS))
    assert order.index(mode) < order.index(cid) < order.index(pos)
    assert not _config_frames(commander_frames(scenario.load(write(tmp_path, GOAL, "plain.yaml"))))


def _run(tmp_path, name, text):
    sc = scenario.load(write(tmp_path, text, f"{name}.yaml"))
    log = run_scenario_sil(sc, str(tmp_path / name))
    with open(log, "rb") as f:
        return read_states(log), f.read()


def test_the_firmware_applies_a_gain(tmp_path):
    base = GOAL + "controller: pid\nlocalisation_noise: 0\n"
    nominal, nominal_bytes = _run(tmp_path, "nominal", base)
    soft, soft_bytes = _run(tmp_path, "soft", base + "gains:\n  pid_trans_kp: 0.4\n")
    assert soft_bytes != nominal_bytes
    assert int(np.max(soft["fw_rejected"])) == 0
    # Cruise is the output bound either way; a smaller kp brakes earlier, so it settles later.
    assert metrics.settling_time(soft) > metrics.settling_time(nominal) + 1.0
    # A gain below the default's also lowers the speed the approach ends with: at 8 s, further away.
    k = int(round(8.0 / 0.01))
    assert metrics.distance_error(soft)[k] > metrics.distance_error(nominal)[k]


def test_a_gain_the_firmware_refuses_fails_the_run(tmp_path):
    path = write(tmp_path, GOAL + "duration_s: 1\ngains:\n  bls_trans_alpha: 0.5\n")  # alpha >= beta
    proc = owmr("run", path, "--transport", "sil", "--out", str(tmp_path / "run"))
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith("error:") and "rejected 2 frame(s)" in proc.stderr, proc.stderr


# ---- plant: ----------------------------------------------------------------------------------

def test_plant_keys_reach_both_command_lines(tmp_path):
    sc = scenario.load(write(tmp_path, GOAL + "plant:\n  wheel_radius: 0.0475\n  tau: 0.04\n  cpr: 0\n"))
    for argv in (procs.plant_command(sc, "vcan0", "run.lcmlog"), sil_command(sc, "s.script", "run.lcmlog")):
        line = " ".join(argv)
        assert "--wheel-radius 0.0475" in line and "--tau 0.04" in line and "--cpr 0" in line, line
    plain = scenario.load(write(tmp_path, GOAL, "plain.yaml"))
    for argv in (procs.plant_command(plain, "vcan0", "x"), sil_command(plain, "s", "x")):
        assert not {"--wheel-radius", "--tau", "--cpr"} & set(argv)


@pytest.mark.parametrize("binary", [paths.world_bin, paths.sil_bin])
@pytest.mark.parametrize("option", ["--wheel-radius", "--tau", "--mount-radius"])
def test_both_programs_share_the_model_options(binary, option):
    help_text = subprocess.run([binary(), "--help"], capture_output=True, text=True, timeout=60).stdout
    assert f"{option} " in help_text
    proc = subprocess.run([binary(), option, "-1"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and f"invalid value for {option}: '-1'" in proc.stderr, proc.stderr


def test_the_plant_runs_its_true_wheel_radius(tmp_path):
    # Far from a goal of the start's heading both runs command the same wheel speeds (the output
    # bound, no rotation), so the true wheel radius scales the distance covered: 5 % smaller
    # wheels, 5 % less ground.
    base = "goal: [12.0, 11.0, 0.0]\nlocalisation_noise: 0\nduration_s: 2\nplant:\n  cpr: 0\n"
    nominal, _ = _run(tmp_path, "nominal", base)
    small, _ = _run(tmp_path, "small", base + "  wheel_radius: 0.0475\n")
    lagged, _ = _run(tmp_path, "lagged", base + "  tau: 0.2\n")
    assert np.allclose(small["wheel_cmd"][:150], nominal["wheel_cmd"][:150], atol=0.01)  # a WheelCmd LSB or two
    moved = [math.hypot(s["x"][150], s["y"][150]) for s in (nominal, small, lagged)]
    assert moved[1] / moved[0] == pytest.approx(0.95, abs=2e-3)
    assert moved[2] < moved[0] - 0.05  # a slower motor lags its command


# ---- the cost and the statistics ---------------------------------------------------------------

def _states(err, wheel, dt=0.01):
    n = len(err)
    return {"t": np.arange(n) * dt, "dt": np.full(n, dt), "x": np.zeros(n), "y": np.zeros(n),
            "target_x": np.asarray(err, dtype=float), "target_y": np.zeros(n),
            "wheel_cmd": np.asarray(wheel, dtype=float)}


def test_itae_and_effort_by_hand():
    # A constant error of 2 m over 4 steps of 0.5 s: 2 * (0 + 0.5 + 1 + 1.5) * 0.5 = 3 m s^2.
    s = _states([2.0, 2.0, -2.0, 2.0], np.zeros((4, 4)), dt=0.5)
    assert metrics.itae(s) == pytest.approx(3.0)
    # One wheel steps to 3 rad/s at step 1 and back at step 3: two jumps of (3 / 0.5)^2 * 0.5.
    w = np.zeros((4, 4))
    w[1:3, 2] = 3.0
    s = _states([0.0] * 4, w, dt=0.5)
    assert metrics.control_effort(s) == pytest.approx(2 * 36 * 0.5)
    assert metrics.tuning_cost(3.0, 10.0, 1.5, 20.0, weight=0.5) == pytest.approx(2.25)


def test_mean_ci_is_student_t():
    x = np.random.default_rng(7).normal(0.3, 0.1, 17)
    got = compare.mean_ci(x)
    lo, hi = scipy.stats.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=scipy.stats.sem(x))
    assert got["n"] == 17 and got["mean"] == pytest.approx(np.mean(x))
    assert got["sd"] == pytest.approx(np.std(x, ddof=1))
    assert got["ci"] == pytest.approx([lo, hi], rel=1e-9)
    assert compare.mean_ci([1.0])["n"] == 1 and math.isnan(compare.mean_ci([1.0])["ci"][0])


def test_paired_ci_is_the_paired_t_test():
    rng = np.random.default_rng(3)
    a = rng.normal(1.0, 0.2, 20)
    b = a + rng.normal(0.05, 0.03, 20)
    got = compare.paired(dict(enumerate(a)), dict(enumerate(b)))
    ci = scipy.stats.ttest_rel(a, b).confidence_interval(0.95)
    assert got["ci"] == pytest.approx([ci.low, ci.high], rel=1e-9)
    assert compare.better(got) == "bls"  # a (BLS) lower than b on every pair
    # Unpaired seeds and missing values are left out of the pairs.
    partial = compare.paired({1: 1.0, 2: 2.0, 3: None, 4: 4.0}, {1: 0.5, 2: 1.0, 3: 1.0, 5: 9.0})
    assert partial["n"] == 2 and partial["mean"] == pytest.approx(0.75)
    assert compare.better({"ci": [-0.1, 0.2]}) == "neither" and compare.better({"ci": [0.1, 0.2]}) == "pid"


# ---- a whole run, small ------------------------------------------------------------------------

def _documented_keys():
    doc = compare.__doc__.split("compare.json's top-level keys:")[1]
    return set(re.findall(r"^- ``(\w+)``", doc, re.M))


def test_a_small_compare_writes_the_documented_report(tmp_path, monkeypatch):
    monkeypatch.setattr(compare, "TRAIN_TASKS", {"p2p-paper": ("point_to_point.yaml", {"duration_s": 14})})
    monkeypatch.setattr(compare, "TEST_TASKS", {
        "p2p-south": ("point_to_point.yaml", {"goal": [8.0, -10.0, -0.8], "duration_s": 14}),
        "circle-small": ("circle.yaml", {"circle.radius": 0.5, "circle.speed": 1.0})})
    monkeypatch.setattr(compare, "ROBUST_TASKS", ("p2p-south",))
    from owmr import cli

    with pytest.raises(SystemExit) as done:
        cli.main(["compare", "--budget", "3", "--train-seeds", "1", "--seeds", "101-103", "--robust-seeds", "101",
                  "--out", str(tmp_path), "-q"])
    assert done.value.code == 0
    doc = json.loads((tmp_path / "compare.json").read_text())
    keys = _documented_keys()
    assert {"config", "tuning", "held_out", "robustness", "not_run", "runs", "wall_s"} <= keys
    assert set(doc) == keys
    for c in ("bls", "pid"):
        t = doc["tuning"][c]
        assert t["evaluations"] == 3 == len(t["history"])  # the same budget, all used
        assert t["cost_default"] == t["history"][0] and t["cost_tuned"] == min(t["history"])
        assert set(t["tuned"]) == set(compare.PARAMS[c]) and t["default"] == compare.DEFAULTS[c]
        for n, (lo, hi) in compare.PARAMS[c].items():
            assert lo <= t["tuned"][n] <= hi
    rows = {(r["task"], r["gains"], r["metric"]): r for r in doc["held_out"]}
    assert {("circle-small", g, "rms_m") for g in ("default", "tuned")} <= set(rows)
    r = rows[("p2p-south", "default", "rms_m")]
    assert r["diff"]["n"] == 3 and r["bls"]["ci"][0] <= r["bls"]["mean"] <= r["bls"]["ci"][1]
    assert r["diff"]["mean"] == pytest.approx(r["bls"]["mean"] - r["pid"]["mean"])
    conditions = [x["condition"] for x in doc["robustness"] if x["metric"] == "rms_m"]
    assert conditions == list(compare.CONDITIONS)
    assert {x["metric"] for x in doc["robustness"]} == {"rms_m", "settling_s"}
    assert doc["not_run"][0]["condition"] == "frame loss 20 %" and "gateway" in doc["not_run"][0]["reason"]
    md = (tmp_path / "compare.md").read_text()
    assert "motor lag x2" in md and "frame loss 20 %" in md and "| pid | pid_trans_kp |" in md
    assert (tmp_path / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_refuses_bad_options(tmp_path):
    for args, message in ((["--budget", "0"], "--budget"), (["--train-seeds", "1-3", "--seeds", "3-5"], "differ"),
                          (["--seeds", "x"], "--seeds")):
        proc = owmr("compare", "--out", str(tmp_path), *args)
        assert proc.returncode == 2 and proc.stderr.startswith("error:") and message in proc.stderr, proc.stderr
