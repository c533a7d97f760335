"""can-utils and cantools interoperate with the firmware and the DBC."""

import math
import os
import subprocess
import sys
import time

import pytest

from owmr import paths
from owmr import protocol as p
from owmr.commander import Commander
from owmr.run import DEFAULTS, run_scenario

from . import handmade
from .conftest import BusReader, cansend, firmware_cmd, plant_cmd

pytestmark = pytest.mark.bus

DBC = os.path.join(paths.ROOT, "can_protocol", "owmr.dbc")


def test_candump_log_decodes_with_cantools(channel, tmp_path):
    dump = tmp_path / "run.candump"
    with open(dump, "w") as f:
        cd = subprocess.Popen(["candump", "-L", channel], stdout=f)
        try:
            time.sleep(0.3)
            run_scenario({**DEFAULTS, "goal": [1.0, 0.5, 0.3], "duration_s": 2.0}, channel,
                         str(tmp_path / "run"), quiet=True)
        finally:
            cd.terminate()
            cd.wait()
    text = dump.read_text()
    ids = {line.split()[2].split("#")[0] for line in text.splitlines() if len(line.split()) >= 3}
    # Robot 1's identifiers as docs/can-protocol.md lists them, typed here so
    # that a wrong rule in the generator would not pass unseen: Sync, the four
    # wheel commands, wheel and pose feedback, status, the commander heartbeat.
    for ident in ("080", "111", "121", "131", "141", "151", "191", "1A1", "201", "711"):
        assert ident in ids, f"candump saw no {ident}# frame"
    out = subprocess.run([sys.executable, "-m", "cantools", "decode", DBC], input=text,
                         capture_output=True, text=True, check=True).stdout
    assert "WheelCmd1(" in out and "speed:" in out and "PoseFbPos(" in out
    assert out.count("Sync(") >= 200


def test_handmade_cansend_frames_command_the_firmware(procs, channel, bus, proto, tmp_path):
    procs.start("firmware", firmware_cmd(channel, "--mode", "realtime", "--rate", "100",
                                         "--cmd-timeout", "1500", "--fb-timeout", "1000"))
    procs.start("plant", plant_cmd(channel, "--mode", "realtime", "--dt", "0.01", "--steps", "0",
                                   "--noise", "0", "--wait", "none"))
    reader = BusReader(bus, proto)
    with Commander(bus, proto) as hb:     # only the consumer heartbeat comes from python-can
        hb.heartbeat(0.1)
        time.sleep(1.5)
        procs.check_alive()
        for counter in (0, 1):
            cansend(channel, *handmade.nmt_start(node=1, counter=counter))
        for counter in (0, 1):
            cansend(channel, *handmade.mode_cmd(controller=1, enable=1, counter=counter))
        # The two halves of a setpoint pair only within one control period (10 ms here,
        # docs/firmware-node.md), closer than two cansend processes follow each other:
        # canplayer sends the hand-made frames of one candump-format file back to back.
        halves = tmp_path / "setpoint.log"
        with open(halves, "w") as f:
            for counter in (0, 1):
                for frame_id, data in (handmade.pose_sp_pos(1.5, -0.8, sid=42, counter=counter),
                                       handmade.pose_sp_head(0.5, sid=42, counter=counter)):
                    f.write(f"(0.000000) {channel} {frame_id:03X}#{bytes(data).hex().upper()}\n")
        subprocess.run(["canplayer", "-t", "-g", "0", "-I", str(halves)], check=True, timeout=30)
        got = reader.collect([p.FW_STATUS, p.TELEM_ERR], 1.0)
        assert got[p.FW_STATUS][-1]["setpoint_valid"] == 1, got[p.FW_STATUS][-1]
        assert got[p.FW_STATUS][-1]["node_state"] == p.NodeState.OPERATIONAL
        assert got[p.FW_STATUS][-1]["controller"] == p.CONTROLLER_PID
        # The robot drives to the hand-made setpoint: the plant's pose feedback ends there.
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            got = reader.collect([p.POSE_FB_POS, p.POSE_FB_HEAD], 1.0)
            procs.check_alive()
            if got[p.POSE_FB_POS] and got[p.POSE_FB_HEAD] \
                    and math.hypot(got[p.POSE_FB_POS][-1]["x"] - 1.5, got[p.POSE_FB_POS][-1]["y"] + 0.8) < 0.02 \
                    and abs(got[p.POSE_FB_HEAD][-1]["theta"] - 0.5) < 0.02:
                break
        pos, head = got[p.POSE_FB_POS][-1], got[p.POSE_FB_HEAD][-1]
        assert pos["x"] == pytest.approx(1.5, abs=0.02) and pos["y"] == pytest.approx(-0.8, abs=0.02), pos
        assert head["theta"] == pytest.approx(0.5, abs=0.02), head
