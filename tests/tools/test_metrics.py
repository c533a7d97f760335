"""The demo's RMS error and settling time on runs whose answers are known."""

import math

import numpy as np
import pytest

from owmr.bus import frame_bits
from owmr.metrics import rms_distance_error, rms_tracking_error, settling_time, summary, tracking_summary


def run(dist, heading, dt=0.01):
    n = len(dist)
    return {"t": np.arange(n) * dt, "x": np.zeros(n), "y": np.zeros(n), "theta": -np.asarray(heading),
            "target_x": np.asarray(dist, dtype=float), "target_y": np.zeros(n),
            "target_theta": np.zeros(n)}


def test_rms_of_constant_and_ramp():
    assert rms_distance_error(run([3.0] * 100, [0.0] * 100)) == pytest.approx(3.0)
    # A linear ramp from a to 0 sampled densely: RMS -> a / sqrt(3).
    d = np.linspace(6.0, 0.0, 100001)
    assert rms_distance_error(run(d, np.zeros_like(d))) == pytest.approx(6.0 / math.sqrt(3), rel=1e-4)


def test_settling_time_is_the_last_entry_into_the_band():
    dist = np.concatenate([np.linspace(10, 0.1, 500), [0.15] * 100, [0.5] * 10, [0.1] * 390])
    head = np.concatenate([np.linspace(1.0, 0.0, 500), np.zeros(500)])
    # The band is 2 % of 10 m = 0.2 m: the excursion to 0.5 m at step 600..609 resets it.
    assert settling_time(run(dist, head)) == pytest.approx(6.10)
    # The heading does not count.
    assert settling_time(run(dist, np.full(1000, 0.5))) == pytest.approx(6.10)
    # Never inside at the end: None.
    assert settling_time(run(np.linspace(10, 1, 100), np.zeros(100))) is None


def test_heading_error_wraps():
    s = run([1.0, 0.0], [0.0, 0.0])
    s["theta"] = np.array([0.0, 2 * math.pi])    # a full turn is no error
    assert summary(s)["final_heading_error_deg"] == pytest.approx(0.0, abs=1e-9)


def test_frame_bits_formula():
    # SOF1 ID11 RTR1 IDE1 r0 1 DLC4 data CRC15 CRCdel1 ACK2 EOF7 IFS3 = 47 + 8n
    assert frame_bits(0) == 47 and frame_bits(8) == 111
    assert frame_bits(8, stuffing=True) == 111 + (34 + 64 - 1) // 4


def test_rms_tracking_error_by_hand():
    # Three steps: true positions (0, 0), (1, 0), (0, 2) against the logged setpoints
    # (3, 4), (1, 1), (0, 0): distances 5, 1 and 2, RMS sqrt((25 + 1 + 4) / 3) = sqrt(10).
    s = {"t": np.array([0.0, 0.01, 0.02]), "x": np.array([0.0, 1.0, 0.0]), "y": np.array([0.0, 0.0, 2.0]),
         "target_x": np.array([3.0, 1.0, 0.0]), "target_y": np.array([4.0, 1.0, 0.0])}
    assert rms_tracking_error(s) == pytest.approx(math.sqrt(10.0), rel=1e-15)
    t = tracking_summary(s)
    assert t["rms_tracking_error_m"] == pytest.approx(math.sqrt(10.0), rel=1e-15)
    assert t["max_tracking_error_m"] == 5.0 and t["final_tracking_error_m"] == 2.0
    assert t["steps"] == 3 and t["duration_s"] == pytest.approx(0.02)
