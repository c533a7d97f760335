"""Frames with a corrupted CRC, a repeated or jumping counter or a wrong DLC,
sent with can-utils' cansend, are rejected and counted; the robot keeps going."""

import pytest

from owmr import protocol as p

from . import handmade
from .conftest import BusReader, cansend, realtime_verdict
from .test_watchdogs import max_speed, start_loop, wait_moving

pytestmark = pytest.mark.bus


def diag(reader):
    got = reader.collect([p.FW_DIAG], 0.5)
    assert got[p.FW_DIAG], "no FwDiag frame from the firmware"
    return got[p.FW_DIAG][-1]


def test_bad_frames_are_rejected_and_counted(procs, channel, bus, proto, commander):
    # A long resynchronisation window: the verdicts below must not depend on how
    # long each cansend takes to start.
    start_loop(procs, channel, commander, e2e_resync_ms=600_000)
    reader = BusReader(bus, proto)
    wait_moving(reader, procs)
    before = diag(reader)
    # The commander sent ModeCmd with counters 0 and 1; counter 2 is next.
    fid, good = handmade.mode_cmd(controller=0, enable=1, counter=2)
    cansend(channel, fid, good)                      # accepted
    cansend(channel, fid, good)                      # same counter again: repeated
    _, jump = handmade.mode_cmd(controller=0, enable=1, counter=9)
    cansend(channel, fid, jump)                      # delta 7 > 2: jump (resynchronises on 9)
    _, nxt = handmade.mode_cmd(controller=0, enable=1, counter=10)
    cansend(channel, fid, nxt[:-1] + bytes([nxt[-1] ^ 0x5A]))   # corrupted CRC
    cansend(channel, fid, nxt[:3])                   # wrong DLC (3 instead of 4)
    cansend(channel, fid, nxt)                       # the good one is still accepted
    after = diag(reader)
    for key in ("rej_repeat", "rej_jump", "rej_crc", "rej_dlc"):
        assert after[key] == before[key] + 1, f"{key}: {before[key]} -> {after[key]}"
    # The robot keeps going.
    got = reader.collect([p.FW_STATUS] + list(p.WHEEL_CMD), 0.5)
    with realtime_verdict(lambda: got[p.FW_STATUS]):
        assert got[p.FW_STATUS][-1]["node_state"] == p.NodeState.OPERATIONAL
        assert max(max_speed(got[name]) for name in p.WHEEL_CMD) > 0.5
