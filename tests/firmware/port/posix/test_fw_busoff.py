"""owmr-fw on a CAN interface that goes down (`ip link set down`, as bus-off looks to a
socket): the process does not end, the node hears bus-off and latches FAULT with zero
wheels, and when the link comes back the first frame out reports the restart (EMCY
0x8140) while FAULT stays latched until a ModeCmd reset, which goes to PRE-OPERATIONAL
(docs/firmware-node.md "Bus faults"). Needs root on a vcan: run under `owmr vcan`."""

import os
import subprocess
import time

import can
import pytest

from owmr import paths
from owmr import protocol as p
from owmr.commander import Commander

FW = paths.firmware_bin()

pytestmark = [pytest.mark.bus,
              pytest.mark.skipif(not os.access(FW, os.X_OK), reason=f"{FW} is not built (make owmr-fw-posix)")]


def _link(channel, state):
    subprocess.run(["ip", "link", "set", channel, state], check=True, timeout=10)


def _collect(bus, proto, names, duration):
    """Decoded frames of ``names`` received for ``duration`` s."""
    ids = {proto.frame_id(n): n for n in names}
    out = {n: [] for n in names}
    end = time.monotonic() + duration
    while time.monotonic() < end:
        try:
            msg = bus.recv(timeout=0.05)
        except can.CanOperationError:  # the socket's report that the link was down
            continue
        if msg is None or msg.is_error_frame or msg.arbitration_id not in ids:
            continue
        out[ids[msg.arbitration_id]].append(proto.decode(msg.arbitration_id, msg.data)[1])
    return out


def test_link_down_is_bus_off_and_the_process_lives_on(tmp_path):
    channel = os.environ.get("OWMR_CAN_CHANNEL")
    if not channel:
        pytest.skip("needs a vcan interface (run under owmr vcan)")
    proto = p.Protocol()
    log = open(tmp_path / "owmr-fw.log", "w+")
    fw = subprocess.Popen([FW, "--channel", channel, "--mode", "realtime", "--rate", "100", "-a", "-v"],
                          stderr=log, stdout=subprocess.DEVNULL)
    try:
        bus = can.Bus(interface="socketcan", channel=channel)
        try:
            got = _collect(bus, proto, [p.HB_FW], 1.0)
            assert got[p.HB_FW] and got[p.HB_FW][-1]["node_state"] == p.NodeState.OPERATIONAL
        finally:
            bus.shutdown()
        _link(channel, "down")
        try:
            time.sleep(1.0)  # 100 control periods with every write failing
            assert fw.poll() is None, "owmr-fw ended when its interface went down"
            # Bound before the link comes back, to hear the first frames after it.
            bus = can.Bus(interface="socketcan", channel=channel)
        finally:
            _link(channel, "up")
        try:
            got = _collect(bus, proto, [p.HB_FW, p.EMCY_FW, p.FW_STATUS, *p.WHEEL_CMD], 1.5)
            assert fw.poll() is None
            assert got[p.HB_FW] and all(h["node_state"] == p.NodeState.FAULT for h in got[p.HB_FW]), \
                "FAULT is not latched after the link came back"
            assert any(e["error_code"] == 0x8140 for e in got[p.EMCY_FW]), "no EMCY 0x8140 after the restart"
            assert got[p.FW_STATUS] and all(s["faults"] & p.FAULT_CAN_ERROR for s in got[p.FW_STATUS])
            for name in p.WHEEL_CMD:
                assert got[name] and all(c["speed"] == 0.0 for c in got[name]), f"{name} not 0 in FAULT"
            cmd = Commander(bus, proto)
            cmd.reset()
            assert cmd.wait_for(lambda c: c.status is not None
                                and c.status["node_state"] == p.NodeState.PRE_OPERATIONAL, 5.0), \
                f"the reset did not go to PRE-OPERATIONAL: {cmd.status}"
        finally:
            bus.shutdown()
    finally:
        fw.terminate()
        rc = fw.wait(timeout=20)
    log.seek(0)
    text = log.read()
    assert rc == 0, text
    assert f"CAN interface '{channel}' is down" in text and f"CAN interface '{channel}' is up again" in text, text
    assert "-> FAULT" in text, text
