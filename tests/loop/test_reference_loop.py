"""The circle of the paper's section 5.1.2 over the bus: `owmr run` with the streaming
commander, BLS, 3 % localisation noise, seed 1 (host_sim/scenarios/circle.yaml), twice."""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from owmr import paths
from owmr.lcmlog import read_states, state_payloads

pytestmark = pytest.mark.bus

CIRCLE = paths.scenario("circle.yaml")
CENTRE, RADIUS, SPEED = (0.0, 0.0), 2.0, 0.5   # the scenario's circle
DT = 0.01
# Bound on the RMS tracking error (m). With the feed-forward the steady lag is zero; the
# start from rest costs at most v^2 / (2 a_max) = 0.5^2 / 4 = 6.3 cm of lag for well under
# a second of the 25 s lap (about 1.3 cm RMS); the 3 % noise on the measured pose, at most
# 0.03 * 2 R = 12 cm per axis, reaches the true position only through the closed loop's
# smoothing. 0.1 m, about half the paper's 0.1886 m for BLS, leaves room for other seeds
# and fails a commander whose setpoints lag one step or more (0.5 cm a step, 25 steps
# already 12.5 cm) or a run without the feed-forward.
RMS_BOUND = 0.10


def owmr_run(channel, out):
    proc = subprocess.run([sys.executable, "-m", "owmr.cli", "run", CIRCLE, "--out", str(out), "-q",
                           "--interface", "socketcan", "--channel", channel],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_circle_tracking_rms_from_the_log(channel, tmp_path):
    out = tmp_path / "circle"
    proc = owmr_run(channel, out)
    s = read_states(str(out / "run.lcmlog"))
    n = math.ceil(2 * math.pi * RADIUS / SPEED / DT - 1e-9)   # one lap in whole steps
    assert len(s["t"]) == n and int(s["cmd_missing"][-1]) == 0 and s["setpoint_valid"].all()

    # The setpoint logged in step k is the reference of step k (PoseSpPos' 1 mm and VelFf's
    # 1 mm/s), computed here from the circle's formula.
    phi = SPEED * DT * np.arange(n) / RADIUS
    half_lsb = 0.0005 + 1e-9
    assert np.abs(s["target_x"] - (CENTRE[0] + RADIUS * np.cos(phi))).max() <= half_lsb
    assert np.abs(s["target_y"] - (CENTRE[1] + RADIUS * np.sin(phi))).max() <= half_lsb
    assert np.abs(s["target_vx"] + SPEED * np.sin(phi)).max() <= half_lsb
    assert np.abs(s["target_vy"] - SPEED * np.cos(phi)).max() <= half_lsb

    # The robot went round: its angle about the centre covers the lap.
    turned = np.unwrap(np.arctan2(s["y"] - CENTRE[1], s["x"] - CENTRE[0]))
    assert turned[-1] - turned[0] > 2 * math.pi * 0.98

    # The RMS recomputed from the log, by its definition, is the one reported.
    rms = math.sqrt(sum((x - xr) ** 2 + (y - yr) ** 2 for x, y, xr, yr in
                        zip(s["x"], s["y"], s["target_x"], s["target_y"])) / n)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == n
    assert summary["rms_tracking_error_m"] == pytest.approx(rms, rel=1e-12)
    printed = re.search(r"RMS tracking error ([0-9.]+) m", proc.stdout)
    assert printed and float(printed.group(1)) == pytest.approx(rms, abs=5e-5)
    assert 0.0 < rms < RMS_BOUND, rms

    # A streamed reference keeps lockstep runs deterministic: the same states, byte for byte.
    owmr_run(channel, tmp_path / "again")
    assert state_payloads(str(tmp_path / "again" / "run.lcmlog")) == state_payloads(str(out / "run.lcmlog"))
