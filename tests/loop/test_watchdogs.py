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
FB_TIMEOUT_MS = 200
PERIOD_S = 0.01  # --rate 100

# How late a real-time reaction may be, in control periods. The firmware checks
# T_cmd and T_fb every period, so on an idle machine it reacts within 1 period;
# the guest's scheduler may hold the firmware's timer back by a few more. A run
# that misses more than STARVED_SHARE of its periods is inconclusive anyway.
LATE_PERIODS = 25

# --stop-decel's default (docs/firmware-node.md): the fastest wheel falls by
# 40 rad/s^2 * 10 ms = 0.4 rad/s per period. WheelCmd.speed is sent in steps of
# 0.002 rad/s, so a decrease read from two frames is off by at most 0.002.
STOP_DECEL = 40.0
RAMP_STEP = STOP_DECEL * PERIOD_S
SPEED_LSB = 0.002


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
    last, speed = None, 0.0
    while time.monotonic() < end:
        got = reader.collect(list(p.WHEEL_CMD) + [p.FW_STATUS], 0.3)
        procs.check_alive()
        st = got[p.FW_STATUS]
        speed = max(max_speed(got[name][-3:]) for name in p.WHEEL_CMD)
        last = st[-1] if st else last
        if st and st[-1]["node_state"] == p.NodeState.OPERATIONAL and speed > 1.0:
            return st[-1]
    pytest.fail(f"the robot did not start moving within {timeout} s: last FwStatus {last}, "
                f"fastest wheel {speed:.3f} rad/s")


def first(frames, pred, what):
    for f in frames:
        if pred(f):
            return f
    raise AssertionError(f"no frame {what}")


def fastest_wheel(got, since):
    """The wheel command frames of the wheel that was fastest at ``since``."""
    def speed_at(name):
        before = [f for f in got[name] if f["_t"] < since]
        return abs(before[-1]["speed"]) if before else 0.0
    return got[max(p.WHEEL_CMD, key=speed_at)]


def consecutive(a, b):
    """b is the frame right after a (the 4-bit alive counter steps by one)."""
    return (int(a["counter"]) + 1) % 16 == int(b["counter"])


def test_lost_commander_heartbeat_gives_controlled_stop(procs, channel, bus, proto, commander):
    start_loop(procs, channel, commander)
    reader = BusReader(bus, proto, watch=[p.FW_STATUS, p.HB_CMD, *p.WHEEL_CMD])
    wait_moving(reader, procs)
    beats = reader.collect([p.HB_CMD], 0.3)[p.HB_CMD]  # the heartbeats up to the release
    released = time.time()  # frames from here on, even if this process is scheduled late
    commander.stop_heartbeat()  # the dead-man's handle is released
    got = reader.collect([p.FW_STATUS, p.HB_CMD] + list(p.WHEEL_CMD), CMD_TIMEOUT_MS / 1000.0 + 6.0,
                         since=reader.window_end)
    beats += got[p.HB_CMD]
    status = [s for s in got[p.FW_STATUS] if s["_t"] >= released]
    gap = commander.hb_gap_max

    def starved():
        # A heartbeat thread starved for T_cmd let the firmware stop before the test released it.
        if gap >= CMD_TIMEOUT_MS / 1000.0:
            return f"the commander's heartbeats had a gap of {gap:.2f} s, T_cmd is {CMD_TIMEOUT_MS / 1000:.1f} s"
        return None

    with realtime_verdict(lambda: status, starved=starved):
        assert beats, "no commander heartbeat seen before the release"
        last_hb = beats[-1]["_t"]
        stop = first(status, lambda s: s["stopping"] or int(s["faults"]) & p.FAULT_CMD_TIMEOUT,
                     "with the controlled stop")
        reaction = stop["_t"] - last_hb
        # Not before T_cmd (1 ms of the firmware's clock resolution), and within the bound.
        assert reaction >= CMD_TIMEOUT_MS / 1000.0 - 0.001, f"stopped {reaction:.3f} s after the last heartbeat"
        assert reaction <= CMD_TIMEOUT_MS / 1000.0 + LATE_PERIODS * PERIOD_S, \
            f"stopped {reaction:.3f} s after the last heartbeat, T_cmd is {CMD_TIMEOUT_MS} ms"
        check_ramp(got, status, stop)


def check_ramp(got, status, stop):
    """From the step that stopped, the fastest wheel falls by stop_decel * dt per period to 0,
    the others with it (scaled together), and stays at 0."""
    # The step that reports stopping sent its wheel commands just before that
    # FwStatus; the previous FwStatus closes the last driving step.
    prev = [s for s in status if s["_t"] < stop["_t"]]
    assert prev, "no FwStatus before the stop"
    cut = prev[-1]["_t"]
    wheel = fastest_wheel(got, cut)
    driving = [f for f in wheel if f["_t"] < cut]
    after = [f for f in wheel if f["_t"] > cut]
    assert driving and after, "no wheel commands around the stop"
    zero = next((i for i, f in enumerate(after) if f["speed"] == 0.0), None)
    assert zero is not None, f"the wheels did not come to rest: last {after[-1]['speed']:.3f} rad/s"
    assert all(f["speed"] == 0.0 for f in after[zero:]), "a wheel moved again after coming to rest"
    chain = [driving[-1]] + after[:zero + 1]
    peak = abs(chain[0]["speed"])
    assert peak > 10 * RAMP_STEP, f"the robot was barely moving ({peak:.3f} rad/s) when it stopped"
    assert zero >= peak / RAMP_STEP - 2, f"{peak:.2f} rad/s came to rest in {zero + 1} periods: not a ramp"
    checked = 0
    for a, b in zip(chain, chain[1:]):
        if not consecutive(a, b):
            continue  # a frame the reader lost: no pair to compare
        drop = abs(a["speed"]) - abs(b["speed"])
        if b["speed"] == 0.0:
            assert drop <= RAMP_STEP + SPEED_LSB, f"last ramp step {drop:.4f} rad/s"
        else:
            assert abs(drop - RAMP_STEP) <= SPEED_LSB + 1e-9, \
                f"ramp step {drop:.4f} rad/s at {abs(a['speed']):.3f} rad/s, stop_decel * dt is {RAMP_STEP}"
        checked += 1
    assert checked >= 0.8 * (len(chain) - 1), f"only {checked} of {len(chain) - 1} ramp steps seen"
    # Scaled together: each wheel keeps its share of the fastest one while the
    # ramp is well above the LSB. A step's four commands carry the same alive
    # counter and leave within a fraction of a period.
    paired = 0
    for name in p.WHEEL_CMD:
        base = [g for g in got[name] if g["_t"] < cut]
        if not base or got[name] is wheel or abs(base[-1]["speed"]) < 1.0:
            continue
        share0 = base[-1]["speed"] / chain[0]["speed"]
        pairs = [(f, g) for g in got[name] if g["_t"] > cut for f in after[:zero]
                 if f["counter"] == g["counter"] and abs(f["_t"] - g["_t"]) < 3 * PERIOD_S and abs(f["speed"]) >= 1.0]
        for f, g in pairs:
            share = g["speed"] / f["speed"]
            assert abs(share - share0) <= 2 * SPEED_LSB / abs(f["speed"]) + 2 * SPEED_LSB / peak + 1e-6, \
                f"{name}: share {share:.4f} of the fastest wheel during the ramp, {share0:.4f} before"
        paired += len(pairs) >= 5
    assert paired >= 1, "no other wheel's ramp could be compared with the fastest one's"


def test_feedback_timeout_gives_fault_with_zero_wheels(procs, channel, bus, proto, commander):
    start_loop(procs, channel, commander, fb_timeout_ms=FB_TIMEOUT_MS)
    reader = BusReader(bus, proto, watch=[p.FW_STATUS, p.POSE_FB_POS, *p.WHEEL_FB, *p.WHEEL_CMD])
    wait_moving(reader, procs)
    plant = procs.procs["plant"][0]
    names = [p.FW_STATUS, p.POSE_FB_POS] + list(p.WHEEL_FB) + list(p.WHEEL_CMD)
    # The feedback up to the silence (a read drops the frames of other messages it passes).
    heard = reader.collect([p.POSE_FB_POS] + list(p.WHEEL_FB), 0.1)
    silent = time.time()
    os.kill(plant.pid, signal.SIGSTOP)  # the plant falls silent: no pose or wheel feedback
    try:
        got = reader.collect(names, 3.0, since=reader.window_end)
    finally:
        os.kill(plant.pid, signal.SIGCONT)
    resumed = time.time()
    status = [s for s in got[p.FW_STATUS] if s["_t"] >= silent]
    with realtime_verdict(lambda: status):
        fault = first(status, lambda s: s["node_state"] == p.NodeState.FAULT, "in FAULT after the feedback stopped")
        assert int(fault["faults"]) & (p.FAULT_POSE_TIMEOUT | p.FAULT_WHEEL_TIMEOUT), fault
        feedback = [f["_t"] for n in [p.POSE_FB_POS] + list(p.WHEEL_FB) for f in heard[n] + got[n]
                    if f["_t"] < fault["_t"]]
        assert feedback, "no feedback frame seen before the silence"
        reaction = fault["_t"] - max(feedback)
        # T_fb counts periods: FAULT in the step that finds fb_timeout's worth of them without a frame.
        assert reaction >= FB_TIMEOUT_MS / 1000.0 - 2 * PERIOD_S, f"FAULT {reaction:.3f} s after the last feedback"
        assert reaction <= FB_TIMEOUT_MS / 1000.0 + LATE_PERIODS * PERIOD_S, \
            f"FAULT {reaction:.3f} s after the last feedback, T_fb is {FB_TIMEOUT_MS} ms"
        # Wheels 0 in that same step: every wheel command after the last non-FAULT status is exactly 0.
        cut = [s for s in status if s["_t"] < fault["_t"]][-1]["_t"]
        for name in p.WHEEL_CMD:
            cmds = [c for c in got[name] if c["_t"] > cut]
            assert cmds, f"no {name} after the FAULT"
            assert all(c["speed"] == 0.0 for c in cmds), f"{name} not zero from the FAULT's step on: {cmds[0]}"
            assert all(c["node_state"] == p.NodeState.FAULT for c in cmds), f"{name} does not report FAULT"
    # The plant is back: its feedback flows again, and the FAULT stays latched.
    got = reader.collect([p.FW_STATUS, p.POSE_FB_POS] + list(p.WHEEL_CMD), 1.0, since=resumed)
    assert len(got[p.POSE_FB_POS]) > 20, "the plant did not resume its feedback"
    assert got[p.FW_STATUS] and all(s["node_state"] == p.NodeState.FAULT for s in got[p.FW_STATUS]), \
        "FAULT did not stay latched after the feedback came back"
    for name in p.WHEEL_CMD:
        assert got[name] and all(c["speed"] == 0.0 for c in got[name]), f"{name} moved after the plant resumed"


def test_estop_latches_until_reset(procs, channel, bus, proto, commander):
    start_loop(procs, channel, commander)
    reader = BusReader(bus, proto, watch=[p.FW_STATUS, p.MODE_CMD, *p.WHEEL_CMD])
    wait_moving(reader, procs)
    t0 = time.time()
    send = subprocess.Popen(owmr_cmd("send", "estop", "--channel", channel))
    try:
        got = reader.collect([p.FW_STATUS, p.MODE_CMD] + list(p.WHEEL_CMD), 0.5, since=t0,
                             running=lambda: send.poll() is None)
    finally:
        send.wait(timeout=180)
    assert send.returncode == 0
    status = [s for s in got[p.FW_STATUS] if s["_t"] >= t0]
    with realtime_verdict(lambda: status):
        estops = [m for m in got[p.MODE_CMD] if m["estop"]]
        assert estops, "no e-stop frame seen from `owmr send estop`"
        t_e = estops[-1]["_t"]
        assert status[-1]["node_state"] == p.NodeState.ESTOP
        for name in p.WHEEL_CMD:
            cmds = [c for c in got[name] if c["_t"] > t_e]
            # The firmware may have had one period's commands on their way when the
            # e-stop arrived; every command it computed after the e-stop is exactly 0.
            late = [c for c in cmds if c["node_state"] != p.NodeState.ESTOP]
            assert len(late) <= 1 and cmds[:len(late)] == late, f"{name}: {len(late)} commands after the e-stop"
            assert len(cmds) > len(late), f"{name}: no command computed after the e-stop"
            assert all(c["speed"] == 0.0 for c in cmds[len(late):]), \
                f"{name} not zero in the first command after the e-stop: {cmds[len(late)]}"
            assert cmds[len(late)]["_t"] - t_e <= LATE_PERIODS * PERIOD_S
    # Latched: another mode command does not release it.
    t1 = time.time()
    commander.mode(controller=p.CONTROLLER_PID)
    got = reader.collect([p.FW_STATUS] + list(p.WHEEL_CMD), 1.0, since=t1)
    assert all(s["node_state"] == p.NodeState.ESTOP for s in got[p.FW_STATUS])
    assert all(got[name] and max_speed(got[name]) == 0.0 for name in p.WHEEL_CMD)
    commander.reset()
    got = reader.collect([p.FW_STATUS, *p.WHEEL_CMD], 0.5)
    # The reset never goes straight back to driving: PRE-OPERATIONAL, wheels still 0.
    assert got[p.FW_STATUS][-1]["node_state"] == p.NodeState.PRE_OPERATIONAL
    assert all(max_speed(got[name]) == 0.0 for name in p.WHEEL_CMD if got[name])
    commander.start_node()
    # NMT start and a setpoint after the reset drive again. The firmware pairs the two halves
    # only within one control period: on a starved guest a pair can come too far apart, so
    # the setpoint goes again until FwStatus confirms it, as `owmr send goto` does.
    sid = commander.goto(*FAR_GOAL)
    for _ in range(10):
        if commander.wait_for(lambda c: c.status is not None and c.status["setpoint_valid"], 1.0):
            break
        commander.goto(*FAR_GOAL, setpoint_id=sid)
    st = wait_moving(reader, procs, timeout=60.0)
    assert not int(st["faults"]) & p.FAULT_ESTOP
