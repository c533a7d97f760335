"""owmr.lcmlog: reading a run's LCM event log into arrays (and back errors)."""

import lcm
import numpy as np
import pytest

from owmr import lcmlog
from owmr.errors import OwmrError
from owmr.lcm_types import PLAN_CHANNEL, STATE_CHANNEL, plan_t, plant_state_t, subgoal_t


def state(k):
    m = plant_state_t()
    m.step = k
    m.dt = 0.01
    m.t = k * 0.01
    m.pose = [0.1 * k, -0.2 * k, 0.01 * k]
    m.pose_meas = [0.1 * k + 0.001, -0.2 * k, 0.01 * k]
    m.wheel_cmd = [k, k + 1, k + 2, k + 3]
    m.encoder = [10 * k, -10 * k, 0, 2**31 - 1]
    m.setpoint = [12.0, 11.0, 2.094]
    m.setpoint_valid = k > 0
    m.fw_state = 2
    m.fw_nmt_state = 5
    m.sync_counter = k % 240 + 1
    return m


def write(path, events):
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for i, (ch, data) in enumerate(events):
        log.write_event(1000 + i, ch, data)
    log.close()


def test_states_round_trip(tmp_path):
    path = tmp_path / "run.lcmlog"
    plan = plan_t()
    g = subgoal_t()
    g.x, g.y = 3.0, 4.0
    plan.subgoals = [g]
    plan.n = 1
    plan.seq = 7
    events = [(STATE_CHANNEL, state(k).encode()) for k in range(5)]
    events.insert(2, (PLAN_CHANNEL, plan.encode()))
    events.insert(3, ("OTHER", b"\x00\x01"))
    write(path, events)
    s = lcmlog.read_states(str(path))
    assert set(lcmlog.KEYS) <= set(s)
    np.testing.assert_array_equal(s["step"], np.arange(5))
    np.testing.assert_allclose(s["x"], 0.1 * np.arange(5))
    np.testing.assert_allclose(s["y"], -0.2 * np.arange(5))
    np.testing.assert_allclose(s["x_meas"] - s["x"], 0.001)
    assert s["wheel_cmd"].shape == (5, 4)
    np.testing.assert_allclose(s["wheel_cmd"][:, 3], np.arange(5) + 3)
    assert s["encoder"][0, 3] == 2**31 - 1
    np.testing.assert_allclose(s["target_theta"], 2.094)
    assert list(s["setpoint_valid"]) == [False, True, True, True, True]
    assert list(s["utime"]) == [1000, 1001, 1004, 1005, 1006]
    plans = lcmlog.read_plans(str(path))
    assert len(plans) == 1 and plans[0]["seq"] == 7
    np.testing.assert_allclose(plans[0]["subgoals"][:, :2], [[3.0, 4.0]])
    rows = lcmlog.read_states_list(str(path))
    assert rows[4]["pose"] == pytest.approx([0.4, -0.8, 0.04])
    assert lcmlog.state_payloads(str(path)) == [state(k).encode() for k in range(5)]


def test_empty_log_gives_empty_arrays(tmp_path):
    path = tmp_path / "empty.lcmlog"
    write(path, [("OTHER", b"x")])
    s = lcmlog.read_states(str(path))
    assert len(s["t"]) == 0 and s["wheel_cmd"].shape == (0, 4)


def test_bad_files_are_clear_errors(tmp_path):
    with pytest.raises(OwmrError, match="no such log file"):
        lcmlog.read_states(str(tmp_path / "missing.lcmlog"))
    junk = tmp_path / "junk.lcmlog"
    junk.write_bytes(b"this is not an LCM log" * 10)
    with pytest.raises(OwmrError):
        lcmlog.read_states(str(junk))
    wrong = tmp_path / "wrong.lcmlog"
    write(wrong, [(STATE_CHANNEL, b"\x00" * 16)])
    with pytest.raises(OwmrError, match="does not decode"):
        lcmlog.read_states(str(wrong))
