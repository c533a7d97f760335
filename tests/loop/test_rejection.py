"""Frames with a corrupted CRC, a repeated or jumping counter or a wrong DLC are
rejected and counted, and what they carry does not take effect: each rejected
frame asks for something visible (another controller, disable, e-stop, a setpoint
far away) while the robot keeps going to the one in force."""

import math
import time

import can
import pytest

from owmr import protocol as p

from . import handmade
from .conftest import FAR_GOAL, BusReader, cansend, realtime_verdict
from .test_watchdogs import max_speed, start_loop, wait_moving

pytestmark = pytest.mark.bus

# What the rejected frames ask for, were any applied.
FAR_AWAY = (-200.0, -200.0, -2.0)
BAD_SID = 77


def diag(reader):
    got = reader.collect([p.FW_DIAG], 0.5)
    assert got[p.FW_DIAG], "no FwDiag frame from the firmware"
    return got[p.FW_DIAG][-1]


def raw(bus, frame_id, data):
    bus.send(can.Message(arbitration_id=frame_id, data=bytes(data), is_extended_id=False))


def corrupt(data):
    return data[:-1] + bytes([data[-1] ^ 0x5A])


def test_bad_frames_are_rejected_counted_and_not_applied(procs, channel, bus, proto, commander):
    # A long resynchronisation window: the verdicts below must not depend on how
    # long each cansend takes to start.
    start_loop(procs, channel, commander, e2e_resync_ms=600_000)
    reader = BusReader(bus, proto, watch=[p.FW_DIAG, p.FW_STATUS, p.TELEM_ERR, p.POSE_FB_POS, *p.WHEEL_CMD])
    wait_moving(reader, procs)
    before = diag(reader)
    t0 = time.time()
    # ModeCmd with can-utils' cansend. The commander sent counters 0 and 1; 2 is next.
    # Every rejected one asks for PID, disabled; those with a bad CRC or DLC also
    # for an e-stop (one with a good CRC is honoured whatever its counter: fail-safe,
    # docs/firmware-node.md).
    fid, good = handmade.mode_cmd(controller=p.CONTROLLER_BLS, enable=1, counter=2)
    bad = dict(controller=p.CONTROLLER_PID, enable=0)
    cansend(channel, fid, good)                                         # accepted
    cansend(channel, fid, handmade.mode_cmd(**bad, counter=2)[1])       # same counter again: repeated
    cansend(channel, fid, handmade.mode_cmd(**bad, counter=9)[1])       # delta 7 > 2: jump (resynchronises on 9)
    _, nxt = handmade.mode_cmd(**bad, estop=1, counter=10)
    cansend(channel, fid, corrupt(nxt))                                 # corrupted CRC
    cansend(channel, fid, nxt[:3])                                      # wrong DLC (3 instead of 4)
    cansend(channel, fid, handmade.mode_cmd(controller=p.CONTROLLER_BLS, enable=1, counter=10)[1])  # accepted
    # Setpoint halves far away, from python-can. The commander sent counters 0 and 1 of each.
    x, y, theta = FAR_AWAY
    pos = lambda c: handmade.pose_sp_pos(x, y, sid=BAD_SID, counter=c)   # noqa: E731
    head = lambda c: handmade.pose_sp_head(theta, sid=BAD_SID, counter=c)  # noqa: E731
    raw(bus, *pos(1))                                                   # repeated
    raw(bus, *head(1))                                                  # repeated
    raw(bus, *pos(9))                                                   # jump
    fid_pos, p10 = pos(10)
    raw(bus, fid_pos, corrupt(p10))                                     # corrupted CRC
    raw(bus, fid_pos, p10[:5])                                          # wrong DLC (5 instead of 8)
    fid_head, h2 = head(2)
    raw(bus, fid_head, corrupt(h2))                                     # corrupted CRC
    # Everything since the first bad frame (one read: reading again would drop what is queued).
    got = reader.collect([p.FW_DIAG, p.FW_STATUS, p.TELEM_ERR, p.POSE_FB_POS] + list(p.WHEEL_CMD), 0.6, since=t0)
    assert got[p.FW_DIAG], "no FwDiag frame from the firmware"
    after = got[p.FW_DIAG][-1]
    expected = {"rej_repeat": 3, "rej_jump": 2, "rej_crc": 3, "rej_dlc": 2}
    for key, n in expected.items():
        assert after[key] == before[key] + n, f"{key}: {before[key]} -> {after[key]}, expected +{n}"
    assert after["rej_invalid"] == before["rej_invalid"]
    # None of it took effect, from the first bad frame to now, and the robot keeps going.
    status = got[p.FW_STATUS]
    with realtime_verdict(lambda: status):
        assert status, "no FwStatus while the bad frames were sent"
        for s in status:
            assert s["node_state"] == p.NodeState.OPERATIONAL, f"a rejected frame changed the state: {s}"
            assert s["controller"] == p.CONTROLLER_BLS, f"a rejected frame changed the controller: {s}"
            assert s["enabled"] == 1 and s["setpoint_valid"] == 1, s
            assert not int(s["faults"]) & p.FAULT_ESTOP, s
        # The setpoint in force is still FAR_GOAL: the distance to it is continuous and
        # agrees with the plant's pose (FAR_AWAY is some 70 m further from here).
        dist = [e["dist"] for e in got[p.TELEM_ERR]]
        assert len(dist) > 10, "no TelemErr from the firmware"
        assert max(abs(a - b) for a, b in zip(dist, dist[1:])) < 0.1, "the distance to the setpoint jumped"
        pose = got[p.POSE_FB_POS][-1]
        assert dist[-1] == pytest.approx(math.hypot(FAR_GOAL[0] - pose["x"], FAR_GOAL[1] - pose["y"]), abs=0.5)
        assert max(max_speed(got[name]) for name in p.WHEEL_CMD) > 0.5
