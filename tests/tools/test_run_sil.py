"""`owmr run --transport sil`: the run in one process (owmr-sil), without a CAN bus.

The log's own figures against what owmr.metrics computes from it, the commander's script
against the scenario's reference computed here from its formula, determinism, the ASan
build against the release build, and the refusals. That the SIL's log is the bus's, byte
for byte, is tests/loop/test_sil_loop.py.
"""

import json
import math
import re
import subprocess
import sys

import lcm
import numpy as np
import pytest

from owmr import paths
from owmr import protocol as p
from owmr.lcmlog import read_states
from owmr.metrics import summary, tracking_summary
from owmr.run_sil import SCRIPT_NAME, run_scenario_sil, sil_command

P2P = paths.scenario("point_to_point.yaml")
CIRCLE = paths.scenario("circle.yaml")
DT = 0.01


def owmr(*args):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True, timeout=300)


def log_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def test_p2p_line_and_log_agree_with_the_metrics(tmp_path):
    proc = owmr("run", P2P, "--transport", "sil", "--out", str(tmp_path), "-q")
    assert proc.returncode == 0, proc.stderr
    log = tmp_path / "run.lcmlog"
    s = read_states(str(log))
    m = summary(s)
    assert len(s["t"]) == 2000 == m["steps"]
    # Step k is logged at t = k dt, with the event time of its step in simulated microseconds.
    assert np.array_equal(s["step"], np.arange(2000))
    assert np.allclose(s["t"], np.arange(2000) * DT, atol=1e-9)
    assert list(s["utime"]) == [k * 10000 for k in range(2000)]
    # The firmware ran (wheel commands answered every SYNC, its controller BLS reported) and
    # the setpoint is the goal from the first step.
    assert (s["cmd_missing"] == 0).all() and s["setpoint_valid"].all()
    assert (s["fw_controller"] == p.CONTROLLERS["bls"]).all()
    assert np.allclose(s["target_x"], 12.0) and np.allclose(s["target_y"], 11.0)
    assert math.hypot(s["x"][-1] - 12.0, s["y"][-1] - 11.0) < 0.1
    rms = re.search(r"RMS distance error ([0-9.]+) m, settling ([0-9.]+) s", proc.stdout)
    assert rms, proc.stdout
    assert float(rms.group(1)) == pytest.approx(m["rms_distance_error_m"], abs=5e-4)
    assert float(rms.group(2)) == pytest.approx(m["settling_time_s"], abs=5e-3)
    # The SIL's own line: the steps it ran and its speed.
    sil = (tmp_path / "sil.log").read_text()
    assert re.search(r"owmr-sil: 2000 steps, 20\.000 s simulated in [0-9.]+ s wall", sil), sil


def test_circle_summary_is_the_logs(tmp_path):
    proc = owmr("run", CIRCLE, "--transport", "sil", "--out", str(tmp_path), "-q")
    assert proc.returncode == 0, proc.stderr
    s = read_states(str(tmp_path / "run.lcmlog"))
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc == {**doc, **tracking_summary(s)}
    # RMS by its definition, from the log.
    rms = math.sqrt(np.mean((s["x"] - s["target_x"]) ** 2 + (s["y"] - s["target_y"]) ** 2))
    assert doc["rms_tracking_error_m"] == pytest.approx(rms, rel=1e-12)
    assert 0.0 < rms < 0.1


def _frames(script):
    out = []
    for line in script.read_text().splitlines()[1:]:
        if line.startswith("#"):
            continue
        step, frame = line.split()
        fid, data = frame.split("#")
        out.append((int(step), int(fid, 16), bytes.fromhex(data)))
    return out


def test_the_script_streams_the_circle_a_step_ahead(tmp_path):
    """On SYNC k: the heartbeat every 10 SYNCs, VelFf and both setpoint halves of step k + 1
    (the circle's formula, here), then CmdAck with SYNC k's counter; before the first SYNC:
    the controller (and gains) while the firmware is PRE-OPERATIONAL, NMT start, then step
    0's VelFf and setpoint, which the firmware takes only in OPERATIONAL."""
    run_scenario_sil({**_circle(), "duration_s": 3.0}, str(tmp_path))
    proto = p.Protocol()
    frames = _frames(tmp_path / SCRIPT_NAME)
    # Each frame's DLC and CRC (over its Data ID and payload) checked in decoding.
    decoded = [(k, *proto.decode(fid, data)) for k, fid, data in frames]
    # Each message's alive counter goes up by one a frame, so the firmware accepts every one.
    counters = {}
    for _, n, v in decoded:
        counters.setdefault(n, []).append(v["counter"])
    for n, c in counters.items():
        assert c == [i % 16 for i in range(len(c))], n

    start = [n for k, n, _ in decoded if k == -1]
    assert start == [p.HB_CMD, p.MODE_CMD, p.MODE_CMD, p.NMT, p.NMT, p.VEL_FF, p.VEL_FF,
                     p.POSE_SP_POS, p.POSE_SP_HEAD, p.POSE_SP_POS, p.POSE_SP_HEAD]
    steps = 300
    radius, speed, lsb = 2.0, 0.5, 0.0005 + 1e-9
    for k in range(steps):
        mine = [(n, v) for j, n, v in decoded if j == k]
        want = ([p.HB_CMD] if k % 10 == 0 else []) + [p.VEL_FF, p.POSE_SP_POS, p.POSE_SP_HEAD, p.CMD_ACK]
        assert [n for n, _ in mine] == want, k
        v = dict(mine)
        phi = speed * DT * (k + 1) / radius
        assert abs(v[p.POSE_SP_POS]["x"] - radius * math.cos(phi)) <= lsb
        assert abs(v[p.POSE_SP_POS]["y"] - radius * math.sin(phi)) <= lsb
        assert abs(v[p.VEL_FF]["vx"] + speed * math.sin(phi)) <= lsb
        assert abs(v[p.VEL_FF]["vy"] - speed * math.cos(phi)) <= lsb
        assert v[p.POSE_SP_POS]["setpoint_id"] == v[p.POSE_SP_HEAD]["setpoint_id"]
        assert v[p.CMD_ACK]["sync_counter"] == k % 240 + 1 and v[p.CMD_ACK]["finish"] == 0
    assert max(k for k, _, _ in decoded) == steps - 1


def _circle():
    from owmr import scenario

    return scenario.load(CIRCLE)


def test_same_seed_same_bytes_other_seed_differs(tmp_path):
    from owmr import scenario

    sc = scenario.load(P2P, duration_s=5.0)
    a = run_scenario_sil(sc, str(tmp_path / "a"))
    b = run_scenario_sil(sc, str(tmp_path / "b"))
    c = run_scenario_sil({**sc, "seed": 2}, str(tmp_path / "c"))
    assert log_bytes(a) == log_bytes(b)
    assert log_bytes(a) != log_bytes(c)
    assert len(list(lcm.EventLog(a, "r"))) == 500


def test_the_sanitized_build_gives_the_same_bytes(tmp_path):
    """ASan + UBSan against -O2: a read of memory never written, or undefined behaviour,
    would show as a difference or an abort."""
    from owmr import scenario

    sc = scenario.load(CIRCLE, duration_s=4.0)
    a = run_scenario_sil(sc, str(tmp_path / "release"))
    b = run_scenario_sil(sc, str(tmp_path / "asan"), binary=paths.sil_asan_bin())
    assert log_bytes(a) == log_bytes(b)


@pytest.mark.parametrize("extra, message", [
    (["--mode", "realtime"], "lockstep only"),
    (["--duration", "0"], "duration_s"),
])
def test_refused_runs(tmp_path, extra, message):
    proc = owmr("run", P2P, "--transport", "sil", "--out", str(tmp_path), *extra)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_map_scenario_stays_on_the_bus(tmp_path):
    proc = owmr("run", paths.scenario("warehouse_bus.yaml"), "--transport", "sil", "--out", str(tmp_path))
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and "runs on the bus" in proc.stderr, proc.stderr


def test_scenario_process_arguments_are_refused(tmp_path):
    sc = tmp_path / "p2p.yaml"
    sc.write_text(open(P2P).read() + "plant_args: [--tau, '0.05']\n")
    proc = owmr("run", str(sc), "--transport", "sil", "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and "plant_args" in proc.stderr, proc.stderr


def _sil(*args):
    return subprocess.run([paths.sil_bin(), *args], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("args, message", [
    ([], "--script is required"),
    (["--script", "x"], "--steps is required"),
    (["--script", "x", "--steps", "0"], "--steps"),
    (["--script", "x", "--steps", "10", "--dt", "0.003"], "--dt"),
    (["--script", "x", "--steps", "10", "--controller", "lqr"], "--controller"),
    (["--script", "x", "--steps", "10", "--ack-window", "121"], "--ack-window"),
    (["--script", "x", "--steps", "10", "--bogus"], "unknown option"),
])
def test_sil_bad_arguments(args, message):
    proc = _sil(*args)
    assert proc.returncode == 2, proc.stderr
    assert "error:" in proc.stderr and message in proc.stderr, proc.stderr


def test_sil_bad_script_names_file_and_line(tmp_path):
    script = tmp_path / "s.script"
    script.write_text("owmr-sil-script 1\n-1 711#050000CC\n0 9999#00\n")
    proc = _sil("--script", str(script), "--steps", "10")
    assert proc.returncode == 4
    assert f"error: {script}:3:" in proc.stderr, proc.stderr


def test_sil_a_script_that_stops_acknowledging_ends_the_run(tmp_path):
    """The script acknowledges 5 SYNCs of 10: the run ends at the first SYNC without an ack
    (nothing else will come on an in-memory bus), naming it, exit 3."""
    from owmr import scenario
    from owmr.run_sil import commander_frames, write_script

    sc = scenario.load(P2P, duration_s=0.05)   # 5 steps
    script = tmp_path / SCRIPT_NAME
    write_script(commander_frames(sc), str(script))
    argv = sil_command(sc, str(script), str(tmp_path / "run.lcmlog"))
    i = argv.index("--steps")
    argv[i + 1] = "10"
    argv[argv.index("--ack-window") + 1] = "1"
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert "step 5: no commander acknowledgement (CmdAck) of SYNC 6" in proc.stderr, proc.stderr
    assert len(list(lcm.EventLog(str(tmp_path / "run.lcmlog"), "r"))) == 5
