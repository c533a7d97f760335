"""``owmr send`` against a small firmware stand-in on python-can's virtual bus.

The stand-in speaks the protocol as docs/can-protocol.md says the firmware
does (FwStatus every 10 ms, HbFw every 100 ms, ESTOP on an e-stop, OPERATIONAL
on NMT start, a latched setpoint confirmed in FwStatus); the commands run
in-process through the CLI on the same virtual channel.
"""

import itertools
import threading
import uuid

import can
import pytest

from owmr import cli, send
from owmr import protocol as p

PROTO = p.Protocol()


class FakeFirmware(threading.Thread):
    """FwStatus, TelemErr and HbFw on a virtual bus; follows NMT, ModeCmd and setpoints.
    ``latch`` False: setpoints are never confirmed; ``obey_start`` False: stays in E-STOP;
    ``pass_through``: the robot is at the target only for that many 10 ms ticks, then beyond it."""

    def __init__(self, channel, latch=True, state=p.NodeState.PRE_OPERATIONAL, obey_start=True,
                 pass_through=None):
        super().__init__(daemon=True)
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.state, self.latch, self.obey_start = state, latch, obey_start
        self.controller, self.setpoint_valid = p.CONTROLLER_BLS, 0
        self.halves = {}
        self.pass_through, self.latched_ticks = pass_through, 0
        self.received = []
        self.stop = threading.Event()
        self.tx = {n: p.E2ETx(PROTO, n) for n in (p.FW_STATUS, p.TELEM_ERR, p.HB_FW)}

    def run(self):
        for tick in itertools.count():
            if self.stop.is_set():
                return
            msg = self.bus.recv(timeout=0.01)
            while msg is not None:
                self._rx(msg)
                msg = self.bus.recv(timeout=0)
            self._send(p.FW_STATUS, {"node_state": int(self.state), "controller": self.controller,
                                     "enabled": 1, "setpoint_valid": self.setpoint_valid, "faults": 0,
                                     "overruns": 0, "tx_drops": 0, "version_minor": 0, "version_major": 1,
                                     "stopping": 0, "lockstep": 0})
            self.latched_ticks += self.setpoint_valid
            beyond = self.pass_through is not None and self.latched_ticks > self.pass_through
            dist = (0.3 if beyond else 0.005) if self.setpoint_valid else 0.0
            self._send(p.TELEM_ERR, {"dist": dist, "heading": 0.0, "sync_counter": 0})
            if tick % 10 == 0:
                self._send(p.HB_FW, {"nmt_state": 5, "node_state": int(self.state)})

    def _send(self, name, values):
        self.bus.send(self.tx[name].message(values))

    def _rx(self, msg):
        try:
            name, values = PROTO.decode(msg.arbitration_id, msg.data)
        except p.ProtocolError:
            return
        self.received.append((name, values))
        if name == p.MODE_CMD:
            if values["estop"]:
                self.state = p.NodeState.ESTOP
            else:
                self.controller = values["controller"]
                if values["reset"] and self.state in (p.NodeState.ESTOP, p.NodeState.FAULT):
                    self.state = p.NodeState.PRE_OPERATIONAL
        elif name == p.NMT and values["command"] == p.NmtCommand.START and self.obey_start \
                and self.state != p.NodeState.ESTOP:
            self.state = p.NodeState.OPERATIONAL
        elif name in (p.POSE_SP_POS, p.POSE_SP_HEAD):
            self.halves[name] = values["setpoint_id"]
            if self.latch and len(set(self.halves.values())) == 1 and len(self.halves) == 2:
                self.setpoint_valid = 1

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.join(timeout=5)
        self.bus.shutdown()


@pytest.fixture
def channel():
    return f"owmr-test-{uuid.uuid4().hex[:8]}"


def run(capsys, *argv):
    with pytest.raises(SystemExit) as done:
        cli.main(list(argv))
    out, err = capsys.readouterr()
    return done.value.code, out, err


def bus_args(channel):
    return ["--interface", "virtual", "--channel", channel]


def test_estop_is_sent_and_confirmed(capsys, channel):
    with FakeFirmware(channel) as fw:
        code, out, err = run(capsys, "send", "estop", *bus_args(channel))
    assert code == 0, err
    assert out.strip() == "sent estop: the firmware is in ESTOP, controller BLS"
    modes = [v for n, v in fw.received if n == p.MODE_CMD]
    assert modes and all(v["estop"] == 1 and v["enable"] == 0 for v in modes)


def test_reset_keeps_the_current_controller(capsys, channel):
    with FakeFirmware(channel, state=p.NodeState.ESTOP) as fw:
        fw.controller = p.CONTROLLER_PID
        code, out, err = run(capsys, "send", "reset", *bus_args(channel))
    assert code == 0, err
    assert "PRE_OPERATIONAL, controller PID" in out
    modes = [v for n, v in fw.received if n == p.MODE_CMD]
    assert modes and all(v["reset"] == 1 and v["controller"] == p.CONTROLLER_PID for v in modes)


def test_start_refused_is_an_error(capsys, channel):
    with FakeFirmware(channel, state=p.NodeState.ESTOP):
        code, out, err = run(capsys, "send", "start", *bus_args(channel))
    assert code == 1 and out == ""
    assert err.startswith("error: sent start, but the firmware is in ESTOP")


def test_mode_confirmed_by_the_controller(capsys, channel):
    with FakeFirmware(channel):
        code, out, err = run(capsys, "send", "mode", "pid", *bus_args(channel))
    assert code == 0, err
    assert "controller PID" in out


def test_one_shot_without_firmware_says_so(capsys, channel):
    code, out, err = run(capsys, "send", "stop", *bus_args(channel))
    assert code == 0 and out == ""
    assert "no FwStatus or heartbeat seen from the firmware" in err


def test_goto_without_firmware_fails_fast(capsys, channel):
    code, out, err = run(capsys, "send", "goto", "1", "2", "0", "--timeout", "600", *bus_args(channel))
    assert code == 1
    assert err.strip().splitlines()[-1].startswith(f"error: no firmware heartbeat on {channel} within 1 s")


def test_goto_reached(capsys, channel):
    with FakeFirmware(channel) as fw:
        code, out, err = run(capsys, "send", "goto", "1", "2", "0.5", "--timeout", "30", *bus_args(channel))
    assert code == 0, err
    assert "reached (1.0, 2.0, 0.5)" in err
    pos = [v for n, v in fw.received if n == p.POSE_SP_POS]
    assert pos and pos[0]["x"] == 1.0 and pos[0]["y"] == 2.0


def test_goto_passing_through_the_target_is_not_reached(capsys, channel):
    with FakeFirmware(channel, pass_through=20):
        code, out, err = run(capsys, "send", "goto", "1", "2", "0", "--timeout", "2", *bus_args(channel))
    assert code == 1
    assert "reached" not in err.replace("not reached", "")
    assert err.strip().splitlines()[-1].startswith("error: target not reached within 2 s")
    assert "distance 0.300 m" in err


def test_goto_shows_no_distance_before_the_setpoint_is_latched(capsys, channel):
    with FakeFirmware(channel, latch=False) as fw:
        code, out, err = run(capsys, "send", "goto", "1", "2", "0", "--timeout", "1.5", *bus_args(channel))
    assert code == 1
    lines = err.strip().splitlines()
    assert lines[-1].startswith("error: target not reached within 1.5 s")
    assert "not latched yet" in lines[-1]
    assert all("distance" not in line for line in lines)
    assert any("setpoint sent, not latched yet" in line for line in lines[:-1])
    # Not latched: the setpoint went again (every SETPOINT_RESEND_S) under the same id.
    ids = {v["setpoint_id"] for n, v in fw.received if n == p.POSE_SP_POS}
    assert len([1 for n, _ in fw.received if n == p.POSE_SP_POS]) > 2 and len(ids) == 1


def test_goto_ctrl_c_says_what_it_did(capsys, channel, monkeypatch):
    polls = itertools.count()
    real_poll = send.Commander.poll

    def poll(self, timeout):
        if next(polls) == 20:
            raise KeyboardInterrupt
        return real_poll(self, timeout)

    monkeypatch.setattr(send.Commander, "poll", poll)
    with FakeFirmware(channel, latch=False) as fw:
        code, out, err = run(capsys, "send", "goto", "1", "2", "0", *bus_args(channel))
        beats = len([1 for n, _ in fw.received if n == p.HB_CMD])
    assert code == 130
    assert "heartbeat stopped, robot stopping (T_cmd" in err
    assert beats > 0


def test_report_off_a_terminal_is_a_line_per_change_or_second(capsys):
    report = send._Report(quiet=False)
    report.on = True
    for i in range(60):  # 3 s of updates every 50 ms, one state
        report.update(f"t{i}", "same", i * 0.05)
    for i, key in enumerate(["a", "b", "b", "c"]):
        report.update(f"k{key}", key, 3.0 + i * 0.01)
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["t0", "t20", "t40", "ka", "kb", "kc"]


def test_bus_errors_say_what_to_do():
    import errno

    from owmr import bus

    no_af_can = OSError(errno.EAFNOSUPPORT, "Address family not supported by protocol")
    text = bus.explain(no_af_can, "socketcan", "vcan0")
    assert "no SocketCAN" in text and "owmr vcan --" in text and "owmr vcan exec" in text
    text = bus.explain(OSError(errno.ENODEV, "No such device"), "socketcan", "vcan7")
    assert text.startswith("no CAN interface vcan7 (ip link add dev vcan7 type vcan")
    # Another interface's failure is its library's own message.
    assert bus.explain(OSError(errno.ENODEV, "No such device"), "pcan", "PCAN_USBBUS1") == "[Errno 19] No such device"
