"""Watchdogs and e-stop, in real-time mode with the real plant and tools."""

import os
import signal
import subprocess
import time

import pytest

from owmr import protocol as p

from .conftest import FAR_GOAL, BusReader, drive, firmware_cmd, owmr_cmd, plant_cmd, realtime_verdict

pytestmark = pytest.mark.bus

# T_cmd of the firmware in these tests: long enough that a commander starved
# for a moment on a loaded machine does not trip it, short enough to wait for.
CMD_TIMEOUT_MS = 1500


def start_loop(procs, channel, commander=None, fb_timeout_ms=1000, e2e_resync_ms=1000):
    """Firmware and plant in real-time mode; the commander (if given) drives to a far goal."""
    procs.start("plant", plant_cmd(channel, "--mode", "realtime", "--dt", "0.01", "--steps", "0",
                                   "--noise", "0", "--wait", "none"))
    procs.start("firmware", firmware_cmd(channel, "--mode", "realtime", "--rate", "100",
                                         "--cmd-timeout", str(CMD_TIMEOUT_MS),
                                         "--fb-timeout", str(fb_timeout_ms),
                                         "--e2e-resync", str(e2e_resync_ms)))
    if commander is not None:
        assert commander.wait_for(lambda c: c.hb_fw is not None, 60.0), "no firmware heartbeat"
        drive(commander)


def max_speed(cmds):
    return max((abs(c["speed"]) for c in cmds), default=0.0)


def wait_moving(reader, procs, timeout=120.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        got = reader.collect(list(p.WHEEL_CMD) + [p.FW_STATUS], 0.3)
        procs.check_alive()
        st = got[p.FW_STATUS]
        if st and st[-1]["node_state"] == p.NodeState.OPERATIONAL \
                and max(max_speed(got[name][-3:]) for name in p.WHEEL_CMD) > 1.0:
            return st[-1]
    pytest.fail(f"the robot did not start moving within {timeout} s")


def test_lost_commander_heartbeat_gives_controlled_stop(procs, channel, bus, proto, commander):
    start_loop(procs, channel, commander)
    reader = BusReader(bus, proto)
    wait_moving(reader, procs)
    released = time.time()  # frames from here on, even if this process is scheduled late
    commander.stop_heartbeat()  # the dead-man's handle is released
    got = reader.collect([p.FW_STATUS] + list(p.WHEEL_CMD), CMD_TIMEOUT_MS / 1000.0 + 6.0, since=released)
    status = got[p.FW_STATUS]
    gap = commander.hb_gap_max

    def starved():
        # A heartbeat thread starved for T_cmd let the firmware stop before the test released it.
        if gap >= CMD_TIMEOUT_MS / 1000.0:
            return f"the commander's heartbeats had a gap of {gap:.2f} s, T_cmd is {CMD_TIMEOUT_MS / 1000:.1f} s"
        return None

    with realtime_verdict(lambda: status, starved=starved):
        check_controlled_stop(got, status)


def check_controlled_stop(got, status):
    assert any(s["stopping"] or int(s["faults"]) & p.FAULT_CMD_TIMEOUT for s in status), status[-1]
    # Ramped, not cut: the wheel speed falls through intermediate values to 0 and stays there.
    # Look at the fastest wheel (one wheel may stand still for some directions of travel).
    wheels = [[abs(c["speed"]) for c in got[name]] for name in p.WHEEL_CMD]
    speeds = max(wheels, key=lambda w: max(w, default=0.0))
    assert speeds and speeds[-1] == 0.0, "the wheels did not come to rest"
    z = max(i for i, v in enumerate(speeds) if v > 0.0) + 1 if any(speeds) else 0
    assert z > 0, "the wheels were at rest before the heartbeat stopped"
    r = z - 1
    while r > 0 and speeds[r - 1] >= speeds[r] - 1e-9:
        r -= 1
    ramp = speeds[r:z]
    driving = max(speeds[:z])
    assert len(ramp) >= 5, f"wheel speeds jumped to 0 without a ramp: {speeds[max(0, z - 10):z + 2]}"
    assert ramp[0] >= 0.5 * driving, f"the ramp starts at {ramp[0]:.3f}, driving at {driving:.3f} rad/s"


def test_feedback_timeout_gives_fault_with_zero_wheels(procs, channel, bus, proto, commander):
    start_loop(procs, channel, commander, fb_timeout_ms=200)
    reader = BusReader(bus, proto)
    wait_moving(reader, procs)
    plant = procs.procs["plant"][0]
    os.kill(plant.pid, signal.SIGSTOP)  # the plant falls silent: no pose or wheel feedback
    try:
        got = reader.collect([p.FW_STATUS] + list(p.WHEEL_CMD), 4.0)
    finally:
        os.kill(plant.pid, signal.SIGCONT)
    status = got[p.FW_STATUS]
    with realtime_verdict(lambda: status):
        faulted = [i for i, s in enumerate(status) if s["node_state"] == p.NodeState.FAULT]
        assert faulted, f"no FAULT after the feedback stopped; last status {status[-1]}"
        assert int(status[faulted[0]]["faults"]) & (p.FAULT_POSE_TIMEOUT | p.FAULT_WHEEL_TIMEOUT)
        # Every wheel command after the first few periods of silence is exactly zero.
        for name in p.WHEEL_CMD:
            cmds = got[name]
            assert cmds and all(c["speed"] == 0.0 for c in cmds[-20:]), f"{name} not zero in FAULT"


def test_estop_latches_until_reset(procs, channel, bus, proto, commander):
    start_loop(procs, channel, commander)
    reader = BusReader(bus, proto)
    wait_moving(reader, procs)
    subprocess.run(owmr_cmd("send", "estop", "--channel", channel), check=True, timeout=180)
    got = reader.collect([p.FW_STATUS] + list(p.WHEEL_CMD), 0.5)
    with realtime_verdict(lambda: got[p.FW_STATUS]):
        assert got[p.FW_STATUS][-1]["node_state"] == p.NodeState.ESTOP
        for name in p.WHEEL_CMD:
            assert all(c["speed"] == 0.0 for c in got[name][-10:]), f"{name} not zero after e-stop"
    # Latched: another mode command does not release it.
    subprocess.run(owmr_cmd("send", "mode", "pid", "--channel", channel), check=True, timeout=180)
    got = reader.collect([p.FW_STATUS] + list(p.WHEEL_CMD), 1.0)
    with realtime_verdict(lambda: got[p.FW_STATUS]):
        assert got[p.FW_STATUS][-1]["node_state"] == p.NodeState.ESTOP
        assert all(got[name] and max_speed(got[name]) == 0.0 for name in p.WHEEL_CMD)
    subprocess.run(owmr_cmd("send", "reset", "--channel", channel), check=True, timeout=180)
    got = reader.collect([p.FW_STATUS], 0.5)
    assert got[p.FW_STATUS][-1]["node_state"] == p.NodeState.OPERATIONAL
    commander.goto(*FAR_GOAL)  # a setpoint after the reset drives again
    st = wait_moving(reader, procs, timeout=60.0)
    assert not int(st["faults"]) & p.FAULT_ESTOP
