"""owmr monitor without a bus: candump -L lines, values, gap and reject accounting, the plain log.

The frames are built with owmr.protocol's encoder (whose CRC the shared vectors
check against the C codec); the expected texts are written from the DBC and
docs/can-protocol.md, not taken from the monitor.
"""

import os
import re
import subprocess
import sys
import threading
import time

import can
import pytest

from owmr import monitor as m
from owmr import paths
from owmr import protocol as p
from owmr.cli import main

DBC = os.path.join(paths.ROOT, "can_protocol", "owmr.dbc")
CANDUMP_L = re.compile(r"^\(\d{10}\.\d{6}\) \S+ ([0-9A-F]{3}|[0-9A-F]{8})#([0-9A-F]*|R)$")


@pytest.fixture(scope="module")
def proto():
    return p.Protocol()


def wheel_frames(proto, n, name="WheelCmd4", start=0):
    """n consecutive frames of ``name`` (counter 0, 1, ...) as (frame_id, data)."""
    tx = p.E2ETx(proto, name, counter=start)
    return [tx.encode({"speed": 1.5, "sync_counter": k % 240 + 1, "node_state": 2}) for k in range(n)]


# ---- candump -L lines ----


def test_candump_line_is_candumps_log_format():
    assert m.candump_line(1699999999, 123456, "vcan0", 0x101, bytes.fromhex("0002005a")) == \
        "(1699999999.123456) vcan0 101#0002005A"
    assert m.candump_line(12, 5, "can1", 0x80, b"\x07") == "(0000000012.000005) can1 080#07"
    assert m.candump_line(1, 0, "vcan0", 0x12345678 | m.CAN_EFF_FLAG, b"") == "(0000000001.000000) vcan0 12345678#"
    assert m.candump_line(1, 0, "vcan0", 0x123 | m.CAN_RTR_FLAG, b"") == "(0000000001.000000) vcan0 123#R"
    assert m.candump_line(1, 0, "vcan0", 0x20 | m.CAN_ERR_FLAG, bytes(8)) == \
        "(0000000001.000000) vcan0 20000020#0000000000000000"


def test_candump_lines_decode_with_cantools_and_read_back_with_python_can(proto, tmp_path):
    mode = proto.encode(p.MODE_CMD, {"controller": 1, "enable": 1, "estop": 0, "reset": 0}, counter=3)
    emcy = proto.encode(p.EMCY_FW, {"error_code": 0x8140, "error_register": 0x11, "faults": 0x10,
                                    "node_state": 4}, counter=0)
    frames = [(0x101, mode), (0x081, emcy)] + wheel_frames(proto, 3)
    lines = [m.candump_line(1700000000, 1000 * i, "vcan0", fid, data) for i, (fid, data) in enumerate(frames)]
    log = tmp_path / "run.log"
    log.write_text("\n".join(lines) + "\n")
    out = subprocess.run([sys.executable, "-m", "cantools", "decode", DBC], input=log.read_text(),
                         capture_output=True, text=True, check=True).stdout
    assert "ModeCmd(" in out and "controller: PID" in out and "enable: 1" in out
    assert "EmcyFw(" in out and "error_code: bus_off_recovered" in out and "node_state: FAULT" in out
    assert out.count("WheelCmd4(") == 3 and "speed: 1.5 rad/s" in out
    # python-can's reader of candump logs (what `python -m can.player` replays) gives the frames back.
    back = list(can.CanutilsLogReader(str(log)))
    assert [(msg.arbitration_id, bytes(msg.data)) for msg in back] == frames
    assert [round(msg.timestamp, 6) for msg in back] == [1700000000 + 0.001 * i for i in range(len(frames))]
    assert all(msg.channel == "vcan0" for msg in back)


# ---- values ----


def test_values_have_units_and_enumerations_have_names(proto):
    emcy = proto.encode(p.EMCY_FW, {"error_code": 0x8140, "error_register": 0x11, "faults": 0x18,
                                    "node_state": 4}, counter=0)
    assert m.values_text(p.EMCY_FW, emcy) == ("error_code=0x8140 bus_off_recovered, "
                                              "error_register=generic|communication, "
                                              "faults=estop|can_error, node_state=FAULT")
    reset = proto.encode(p.EMCY_FW, {"error_code": 0, "error_register": 0, "faults": 0, "node_state": 2})
    assert m.values_text(p.EMCY_FW, reset).startswith("error_code=0x0000 error_reset, error_register=0, faults=0, ")
    wheel = proto.encode("WheelCmd1", {"speed": -2.5, "sync_counter": 7, "node_state": 5})
    assert m.values_text("WheelCmd1", wheel) == "speed=-2.500 rad/s, sync_counter=7, node_state=ESTOP"
    pose = proto.encode(p.POSE_SP_POS, {"x": 1.5, "y": -0.8, "setpoint_id": 42})
    assert m.values_text(p.POSE_SP_POS, pose) == "x=1.500 m, y=-0.800 m, setpoint_id=42"


def test_an_emcy_code_outside_the_table_is_shown_in_hex():
    signal = {"name": "error_code", "start": 0, "length": 16, "signed": False, "scale": 1.0,
              "offset": 0.0, "unit": "", "table": "EmcyCode"}
    assert m.format_value(signal, 0x1234) == "0x1234"
    assert m.format_value(signal, 0xFF20) == "0xFF20 estop"


def test_the_fwstatus_row_is_not_cut(proto):
    stats = m.Stats(proto)
    data = proto.encode(p.FW_STATUS, {"node_state": 2, "controller": 1, "enabled": 1, "setpoint_valid": 1,
                                      "faults": 0, "overruns": 65535, "tx_drops": 255, "version_minor": 3,
                                      "version_major": 1, "stopping": 0, "lockstep": 1})
    stats.add(1.0, proto.frame_id(p.FW_STATUS), data)
    wanted = ["node_state=OPERATIONAL", "controller=PID", "enabled=1", "setpoint_valid=1", "faults=0",
              "overruns=65535", "tx_drops=255", "version_minor=3", "version_major=1", "stopping=0", "lockstep=1"]
    one_line = "\n".join(stats.table())
    assert all(w in one_line for w in wanted)
    wrapped = stats.table(width=80)
    assert len(wrapped) > 2 and all(len(line) <= 80 for line in wrapped)
    text = " ".join(wrapped)
    assert all(w in text for w in wanted)


# ---- gaps and rejects ----


def feed(stats, frames, t0=100.0, dt=0.01):
    return [stats.add(t0 + i * dt, fid, data) for i, (fid, data) in enumerate(frames)]


def test_a_gap_is_not_seen_and_not_rejected(proto):
    stats = m.Stats(proto)
    frames = wheel_frames(proto, 40)
    kept = [f for k, f in enumerate(frames) if k not in (5, 20, 21, 22)]
    # keep each frame's own time: the missing ones leave a hole in time too
    for k, (fid, data) in enumerate(frames):
        if k not in (5, 20, 21, 22):
            stats.add(100.0 + 0.01 * k, fid, data)
    assert stats.frames == len(kept) == 36
    assert stats.not_seen == 4 and stats.rejected == 0
    events = [text for _, text in stats.take_events()]
    assert "0x141 WheelCmd4 1 not seen (counter 4 -> 6), 1 in all" in events
    assert "0x141 WheelCmd4 3 not seen (counter 3 -> 7), 4 in all" in events  # counters 19 -> 23 mod 16


def test_a_long_gap_within_the_counter_period_is_not_seen(proto):
    stats = m.Stats(proto)
    frames = wheel_frames(proto, 30)
    for k in list(range(10)) + list(range(21, 30)):  # 11 frames missed: the counter jumps by 12
        stats.add(100.0 + 0.01 * k, *frames[k])
    assert stats.not_seen == 11 and stats.rejected == 0


def test_crc_dlc_repeated_and_replayed_frames_are_rejected(proto):
    stats = m.Stats(proto)
    frames = wheel_frames(proto, 10)
    fid = frames[0][0]
    statuses = feed(stats, frames[:6])
    assert statuses == [m.INITIAL] + [m.OK] * 5
    bad_crc = bytearray(frames[6][1])
    bad_crc[-1] ^= 0x01
    assert stats.add(100.061, fid, bytes(bad_crc)) == "crc"
    assert stats.add(100.062, fid, frames[6][1][:-1]) == "dlc"
    assert stats.add(100.063, fid, frames[5][1]) == "repeated"   # the last one again
    assert stats.add(100.064, fid, frames[2][1]) == "replayed"   # three steps behind, at once
    assert stats.add(100.065, fid, frames[6][1]) == m.OK          # the live sequence goes on
    row = stats.rows[fid]
    assert dict(row.rejected) == {"crc": 1, "dlc": 1, "repeated": 1, "replayed": 1}
    assert stats.rejected == 4 and stats.not_seen == 0


def test_a_sender_that_restarts_after_silence_starts_a_new_sequence(proto):
    stats = m.Stats(proto)
    first, second = wheel_frames(proto, 7), wheel_frames(proto, 5)
    feed(stats, first, t0=100.0)
    statuses = feed(stats, second, t0=100.06 + p.RESYNC_S + 0.5)  # counter back to 0 after silence
    assert statuses[0] == m.INITIAL
    assert stats.not_seen == 0 and stats.rejected == 0


def test_sync_gaps_are_not_seen_and_the_wrap_is_no_gap(proto):
    stats = m.Stats(proto)
    counters = [238, 239, 240, 1, 2, 5, 6]  # 240 -> 1 is the wrap; 3 and 4 are missing
    statuses = [stats.add(100.0 + 0.01 * i, p.SYNC_ID, bytes([c])) for i, c in enumerate(counters)]
    assert statuses == [m.INITIAL, m.OK, m.OK, m.OK, m.OK, m.GAP, m.OK]
    assert stats.not_seen == 2 and stats.rejected == 0


def test_unknown_identifiers_and_error_frames_are_counted_apart(proto):
    stats = m.Stats(proto)
    assert stats.add(1.0, 0x7FE, b"\x01\x02") == m.UNKNOWN
    assert stats.add(1.1, 0x004 | m.CAN_ERR_FLAG, bytes(8)) == m.ERROR_FRAME
    assert stats.frames == 2 and stats.error_frames == 1 and stats.rejected == 0
    assert any("0x7FE ?" in line and "0102" in line for line in stats.table())


# ---- the command, on python-can's virtual bus ----


def send_for(channel, frames, seconds, period=0.002, once=()):
    """Sends ``once``, then ``frames`` in a loop for ``seconds``, on a virtual bus (16 frames of
    one message per pass: the counter goes on from pass to pass)."""
    def go():
        with can.Bus(interface="virtual", channel=channel) as bus:
            end = time.monotonic() + seconds
            time.sleep(0.3)  # the monitor's bus is open by then
            for fid, data in once:
                bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))
            while time.monotonic() < end:
                for fid, data in frames:
                    bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))
                    time.sleep(period)
    thread = threading.Thread(target=go, daemon=True)
    thread.start()
    return thread


def run_monitor(*args, status=0):
    """``owmr monitor ARGS`` in this process; its exit status (asserted to be ``status`` if given)."""
    with pytest.raises(SystemExit) as done:
        main(["monitor", *args])
    if status is not None:
        assert done.value.code == status
    return done.value.code


def test_off_a_terminal_the_monitor_prints_a_plain_log(proto, capsys):
    emcy = proto.encode(p.EMCY_FW, {"error_code": 0xFF20, "error_register": 1, "faults": 8, "node_state": 5})
    sender = send_for("monitor-log", wheel_frames(proto, 16), 2.5, once=[(0x081, emcy)])
    run_monitor("-i", "virtual", "-c", "monitor-log", "--duration", "1.6", "--interval", "0.5")
    sender.join()
    out = capsys.readouterr().out
    assert "\033" not in out and "\r" not in out
    lines = out.splitlines()
    assert lines[0].startswith("monitor: monitor-log, read through python-can")
    periods = [line for line in lines if "frames/s" in line]
    assert 2 <= len(periods) <= 4, out
    assert any("0x141 WheelCmd4 first seen" in line for line in lines)
    assert any("0x081 EmcyFw error_code=0xFF20 estop" in line and "node_state=ESTOP" in line for line in lines)
    summary = next(line for line in lines if " frames in " in line)
    assert "not seen 0, rejected 0" in summary
    assert lines[lines.index(summary) + 1].split()[:3] == ["ID", "message", "count"]


def test_frames_go_to_stdout_as_candump_lines_and_the_summary_to_stderr(proto, capsys):
    frames = wheel_frames(proto, 16)
    sender = send_for("monitor-frames", frames, 2.0)
    run_monitor("-i", "virtual", "-c", "monitor-frames", "--frames", "--count", "40")
    sender.join()
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert len(lines) == 40
    assert all(CANDUMP_L.match(line) and " monitor-frames 141#" in line for line in lines)
    assert "40 frames in" in captured.err


def test_bad_arguments_are_clear_errors(capsys, tmp_path):
    assert run_monitor("-i", "virtual", "-c", "x", "--count", "0", status=None) == 2
    assert "error: --count must be >= 1" in capsys.readouterr().err
    assert run_monitor("-i", "virtual", "-c", "x", "--frames", str(tmp_path / "no" / "such.log"),
                       "--duration", "0.1", status=None) == 1
    assert "error: cannot write" in capsys.readouterr().err


def test_the_monitor_loads_no_heavy_library():
    code = ("import sys; from owmr.cli import build_parser; build_parser(['monitor']); "
            "print(' '.join(m for m in ('cantools', 'numpy', 'matplotlib', 'lcm') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == ""
