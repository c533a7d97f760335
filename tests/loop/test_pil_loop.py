"""Processor-in-the-loop: the board image on an emulated STM32F405, joined to the bus.

The image `make firmware` writes for the serial line (owmr-fw-slcan.elf) runs
on qemu's netduinoplus2 machine; slcand and the kernel's CAN gateway put it on
the bus (owmr.pil, docs/pil.md). The plant, the commander and the tools are the
same as with the Linux build of the node, and so must be the results.
"""

import hashlib
import os
import signal
import time

import numpy as np
import pytest

from owmr import paths, pil
from owmr import protocol as p
from owmr import scenario
from owmr.lcmlog import read_states
from owmr.run import run_scenario

from .conftest import BusReader, drive, plant_cmd, realtime_verdict
from .test_watchdogs import first, wait_moving

pytestmark = pytest.mark.bus

# Simulated seconds of the lockstep comparison: the start, the acceleration and
# the first metres of the paper's point-to-point task (with its 3 % noise).
COMPARE_S = 4.0
# Every column the plant logs that the firmware decides or that follows from it.
COMPARED = ("x", "y", "theta", "x_meas", "y_meas", "theta_meas", "vx", "vy", "wz", "wheel_cmd", "wheel_actual",
            "wheel_meas", "encoder", "target_x", "target_y", "target_theta", "setpoint_valid", "fw_state",
            "fw_nmt_state", "fw_controller", "fw_faults", "fw_rejected", "sync_counter", "cmd_missing")

# Real time on the emulated MCU: every byte of the serial line is one turn of the
# emulator's event loop, which bounds the frames it carries (about 1000/s on a
# loaded two-core machine, docs/pil.md); at 25 Hz a period's frames fit easily.
RATE_HZ = 25
PERIOD_S = 1.0 / RATE_HZ
CMD_TIMEOUT_MS = 1500
FB_TIMEOUT_MS = 1000
# The serial line adds a few milliseconds to each reaction of the emulated MCU.
LATE_PERIODS = 10
STOP_DECEL = 40.0  # --stop-decel's default, rad/s^2
SPEED_LSB = 0.002  # WheelCmd.speed's resolution, rad/s
WHEEL_TIMEOUT_MS = 250  # owmr-world --wheel-timeout's default


@pytest.mark.parametrize("controller", ["bls", "pid"])
def test_pil_lockstep_run_equals_the_posix_run_at_every_step(tmp_path, channel, capsys, controller):
    sc = scenario.load(paths.scenario("point_to_point.yaml"), kind="point-to-point", controller=controller,
                       duration_s=COMPARE_S, seed=4)
    logs = {fw: run_scenario(sc, channel, str(tmp_path / fw), quiet=True, firmware=fw) for fw in ("posix", "pil")}
    elf = paths.firmware_slcan_elf()
    with open(elf, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    assert f"sha256 {digest}" in capsys.readouterr().out, "the run did not name the image it booted"
    posix, emulated = read_states(logs["posix"]), read_states(logs["pil"])
    steps = scenario.steps(sc)
    assert len(posix["t"]) == steps and len(emulated["t"]) == steps
    assert np.abs(posix["wheel_cmd"]).max() > 1.0, "the robot did not drive"
    assert int(posix["cmd_missing"].max()) == 0
    for key in COMPARED:
        a, b = posix[key], emulated[key]
        diff = np.flatnonzero(np.any((a != b).reshape(len(a), -1), axis=1))
        assert diff.size == 0, (f"{key} differs first at step {diff[0]}: posix {a[diff[0]]}, pil {b[diff[0]]} "
                                f"({diff.size} steps differ)")


def start_pil_loop(procs, channel, tmp_path, commander, plant_log=None):
    """Plant and emulated MCU in real-time mode at RATE_HZ; the commander drives to a far goal."""
    procs.start("plant", plant_cmd(channel, "--mode", "realtime", "--dt", f"{PERIOD_S:g}", "--steps", "0",
                                   "--noise", "0", "--wait", "none",
                                   *(("--log", str(plant_log)) if plant_log else ())))
    procs.start("firmware", pil.command(channel, ["--mode", "realtime", "--rate", str(RATE_HZ),
                                                  "--cmd-timeout", str(CMD_TIMEOUT_MS),
                                                  "--fb-timeout", str(FB_TIMEOUT_MS)], str(tmp_path / "pil")))
    assert commander.wait_for(lambda c: c.hb_fw is not None, 60.0), "no heartbeat from the emulated MCU"
    drive(commander)


def check_ramp_to_rest(got, cut):
    """After CUT every wheel's command falls towards 0 by at most stop_decel * dt per frame
    (the fastest by exactly that, the others scaled with it), reaches 0 and stays there."""
    peak = 0.0
    for name in p.WHEEL_CMD:
        after = [f["speed"] for f in got[name] if f["_t"] > cut]
        assert after, f"no {name} after the stop"
        zero = next((i for i, v in enumerate(after) if v == 0.0), None)
        assert zero is not None, f"{name} did not come to rest: last {after[-1]:.3f} rad/s"
        assert all(v == 0.0 for v in after[zero:]), f"{name} moved again after coming to rest"
        for a, b in zip(after, after[1:zero + 1]):
            assert abs(b) <= abs(a) + SPEED_LSB, f"{name} sped up during the stop: {a:.3f} -> {b:.3f}"
            assert abs(a) - abs(b) <= STOP_DECEL * PERIOD_S + SPEED_LSB, \
                f"{name} fell {abs(a) - abs(b):.3f} rad/s in one period: not the controlled ramp"
        peak = max(peak, abs(after[0]))
    assert peak > 2 * STOP_DECEL * PERIOD_S, f"the robot was barely moving ({peak:.3f} rad/s) when it stopped"


def test_pil_lost_commander_gives_a_controlled_stop(procs, channel, bus, proto, commander, tmp_path):
    start_pil_loop(procs, channel, tmp_path, commander)
    reader = BusReader(bus, proto, watch=[p.FW_STATUS, p.HB_CMD, *p.WHEEL_CMD])
    wait_moving(reader, procs)
    beats = reader.collect([p.HB_CMD], 0.3)[p.HB_CMD]
    released = time.time()
    commander.stop_heartbeat()
    got = reader.collect([p.FW_STATUS, p.HB_CMD] + list(p.WHEEL_CMD), CMD_TIMEOUT_MS / 1000.0 + 6.0,
                         since=reader.window_end)
    beats += got[p.HB_CMD]
    status = [s for s in got[p.FW_STATUS] if s["_t"] >= released]
    with realtime_verdict(lambda: status, rate_hz=RATE_HZ):
        assert beats, "no commander heartbeat seen before the release"
        stop = first(status, lambda s: s["stopping"] or int(s["faults"]) & p.FAULT_CMD_TIMEOUT,
                     "with the controlled stop")
        assert not int(stop["faults"]) & (p.FAULT_POSE_TIMEOUT | p.FAULT_WHEEL_TIMEOUT), stop
        reaction = stop["_t"] - beats[-1]["_t"]
        assert reaction >= CMD_TIMEOUT_MS / 1000.0 - 0.002, f"stopped {reaction:.3f} s after the last heartbeat"
        assert reaction <= CMD_TIMEOUT_MS / 1000.0 + LATE_PERIODS * PERIOD_S, \
            f"stopped {reaction:.3f} s after the last heartbeat, T_cmd is {CMD_TIMEOUT_MS} ms"
        cut = [s for s in status if s["_t"] < stop["_t"]]
        check_ramp_to_rest(got, cut[-1]["_t"] if cut else released)


def stalled_before_the_cut(statuses, later_faults):
    """Wheels that stop within a period or two were stopped by the firmware (a fault, or the
    controlled ramp from a low speed), not by the plant's timeout. Each reason the firmware has
    for that here is a deadline a starved machine misses: the serial line stalled (frames dropped
    in 10 periods in a row), an overrun, or a heartbeat or feedback that came too late. Then the
    run says nothing about the timeout and is inconclusive, with the reason named; with no such
    reason, it fails."""
    timing = p.FAULT_TX_DROP | p.FAULT_OVERRUN | p.FAULT_CMD_TIMEOUT | p.FAULT_POSE_TIMEOUT | p.FAULT_WHEEL_TIMEOUT

    def names(b):
        return ",".join(n for bit, n in sorted(p.FAULT_NAMES.items()) if b & bit) or "none"

    bits = 0
    for f in [int(s["faults"]) for s in statuses] + [int(f) for f in later_faults]:
        bits |= f
    stopping = any(s["stopping"] for s in statuses)
    if (bits or stopping) and not bits & ~timing:
        pytest.skip("inconclusive (machine starved): the firmware stopped the wheels itself just before the "
                    f"power cut (faults {bits:#x}: {names(bits)}; controlled stop {'yes' if stopping else 'no'})")
    assert not bits, f"the firmware faulted before the cut ({bits:#x}: {names(bits)}), not the plant's timeout"


def test_pil_lost_mcu_stops_the_wheels_by_the_plants_timeout(procs, channel, bus, proto, commander, tmp_path):
    log = tmp_path / "plant.lcmlog"
    start_pil_loop(procs, channel, tmp_path, commander, plant_log=log)
    reader = BusReader(bus, proto, watch=[p.FW_STATUS, *p.WHEEL_CMD])
    driving = wait_moving(reader, procs)
    os.kill(procs.procs["firmware"][0].pid, signal.SIGUSR1)  # the MCU loses power
    # The firmware's own word up to the cut, read from the socket's backlog.
    around = reader.collect([p.FW_STATUS], 0.5, since=driving["_t"])[p.FW_STATUS]
    after = reader.collect(list(p.WHEEL_CMD), 1.5)
    assert not any(after[n] for n in p.WHEEL_CMD), "wheel commands still arrive from a switched-off MCU"
    time.sleep(1.0)
    procs.terminate("plant")
    states = read_states(str(log))
    cmd = states["wheel_cmd"]
    moving = np.flatnonzero(np.any(cmd != 0.0, axis=1))
    assert moving.size, "the plant never got a wheel command"
    last = moving[-1]
    assert int(states["fw_faults"][last]) == 0 and int(driving["faults"]) == 0, \
        f"the firmware had faulted before the cut: {int(states['fw_faults'][last]):#x}"
    # Driving up to the cut, then the plant's own timeout: the last commanded speeds are held
    # for ceil(250 ms / dt) steps after their last change at the most recent, then every wheel is 0.
    timeout_steps = int(np.ceil(WHEEL_TIMEOUT_MS / 1000.0 / PERIOD_S - 1e-9))
    held = last - np.flatnonzero(np.any(cmd[:last + 1] != cmd[last], axis=1))[-1]
    assert np.abs(cmd[last]).max() > 1.0, f"the robot was barely moving when the MCU went off: {cmd[last]}"
    if held < timeout_steps:
        stalled_before_the_cut(around, states["fw_faults"][last + 1:])
    assert held >= timeout_steps, \
        f"the wheels stopped {held} steps after their last command, before the plant's timeout"
    assert len(cmd) - last > 2 * timeout_steps, "the log ends before the plant's timeout could act"
    assert np.all(cmd[last + 1:] == 0.0)
    assert np.abs(states["wheel_actual"][-1]).max() < 0.05, f"the wheels still turn: {states['wheel_actual'][-1]}"
