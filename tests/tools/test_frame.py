"""``owmr frame`` against the worked examples of docs/can-protocol.md "Building frames by hand".

Each row of the table is checked twice: the tool must print the documented
frame, and the documented frame must be what an independent packer makes of
the row's values (can_protocol/tools/gen_vectors.py: the DBC read with a
regular expression, bits packed by hand, the CRC from the crccheck package).
The values below are the rows' values written out by hand (PID = 1,
start = 1, signals left out = 0).
"""

import os
import re
import shlex
import subprocess
import sys

import pytest

from owmr import cli, paths

sys.path.insert(0, os.path.join(paths.ROOT, "can_protocol", "tools"))
import gen_vectors  # noqa: E402  (the independent packer)

DOC = os.path.join(paths.ROOT, "docs", "can-protocol.md")
DBC = gen_vectors.parse_dbc(os.path.join(paths.ROOT, "can_protocol", "owmr.dbc"))

# command -> (message, physical values of every payload signal, counter, node)
ROWS = {
    "owmr frame ModeCmd estop=1 --counter 0": ("ModeCmd", {"controller": 0, "enable": 0, "estop": 1, "reset": 0}, 0, 1),
    "owmr frame ModeCmd estop=1 --counter 1": ("ModeCmd", {"controller": 0, "enable": 0, "estop": 1, "reset": 0}, 1, 1),
    "owmr frame ModeCmd controller=PID enable=1 --counter 3":
        ("ModeCmd", {"controller": 1, "enable": 1, "estop": 0, "reset": 0}, 3, 1),
    "owmr frame ModeCmd reset=1 --counter 2": ("ModeCmd", {"controller": 0, "enable": 0, "estop": 0, "reset": 1}, 2, 1),
    "owmr frame ModeCmd estop=1 --node 2": ("ModeCmd", {"controller": 0, "enable": 0, "estop": 1, "reset": 0}, 0, 2),
    "owmr frame Nmt command=start node_id=1": ("Nmt", {"command": 1, "node_id": 1}, 0, None),
    "owmr frame HbCmd nmt_state=5": ("HbCmd", {"nmt_state": 5, "node_state": 0}, 0, 1),
    "owmr frame PoseSpPos x=12m y=11 setpoint_id=1": ("PoseSpPos", {"x": 12, "y": 11, "setpoint_id": 1}, 0, 1),
    "owmr frame PoseSpHead theta=2.094 setpoint_id=1": ("PoseSpHead", {"theta": 2.094, "setpoint_id": 1}, 0, 1),
    "owmr frame VelFf vx=0.5 vy=-0.25 omega=0.1": ("VelFf", {"vx": 0.5, "vy": -0.25, "omega": 0.1}, 0, 1),
    "owmr frame Sync counter=1": ("Sync", {"counter": 1}, 0, None),
}


def _doc_section():
    text = open(DOC).read()
    return text.split("## Building frames by hand", 1)[1].split("\n## ", 1)[0]


def _doc_rows():
    return dict(re.findall(r"^\| `(owmr frame [^`]+)` \| `([^`]+)` \|$", _doc_section(), re.M))


def _independent(message, values, counter, node):
    msg = DBC[message]
    if node is not None and node != 1:
        msg = gen_vectors.for_node(msg, node)
    raw = {k: gen_vectors.to_raw(msg["signals"][k], v) for k, v in values.items()}
    if msg["data_id"] is not None:
        raw.update(counter=counter, crc=0)
    data = bytearray(gen_vectors.pack(msg, raw))
    if msg["data_id"] is not None:
        data[-1] = gen_vectors.e2e_crc(msg["data_id"], data)
    return f"{msg['frame_id']:03X}#{data.hex().upper()}"


def _run(argv, capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(argv)
    out, err = capsys.readouterr()
    return done.value.code, out, err


def test_the_documented_table_is_the_checked_one():
    assert set(_doc_rows()) == set(ROWS)


@pytest.mark.parametrize("command", sorted(ROWS))
def test_documented_frame_is_the_independent_packing(command):
    assert _doc_rows()[command] == _independent(*ROWS[command])


@pytest.mark.parametrize("command", sorted(ROWS))
def test_tool_prints_the_documented_frame(command, capsys):
    code, out, _ = _run(shlex.split(command)[1:], capsys)
    assert code == 0
    assert out.strip() == _doc_rows()[command]


def test_documented_decode_example(capsys):
    block = re.search(r"^    \$ (owmr frame --decode \S+)\n((?:    .*\n?)+)", _doc_section(), re.M)
    code, out, _ = _run(shlex.split(block[1])[1:], capsys)
    assert code == 0
    assert out.splitlines() == [line[4:] for line in block[2].rstrip("\n").split("\n")]


def test_decode_round_trip_names_units_and_verdict(capsys):
    frame = _independent("PoseSpPos", {"x": -1.5, "y": 0.25, "setpoint_id": 9}, 7, 3)
    code, out, _ = _run(["frame", "--decode", frame], capsys)
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("PoseSpPos  0x1C3 (robot 3)")
    assert re.search(r"^  x +-1\.500  m$", out, re.M) and re.search(r"^  y +0\.250  m$", out, re.M)
    assert re.search(r"^  counter +7$", out, re.M)
    assert lines[-1].startswith("E2E: CRC ok") and lines[-1].endswith("counter 7")
    code, out, _ = _run(["frame", "--decode", "101#01010326"], capsys)
    assert re.search(r"^  controller +1  PID$", out, re.M)


def test_decode_names_fault_bits_and_shows_emcy_codes_in_hex(capsys):
    # FwStatus with faults = estop (8) | overrun (32); an EMCY with code 0xFF20 (e-stop), as the node sends.
    status = {"node_state": 5, "controller": 0, "enabled": 0, "setpoint_valid": 0, "faults": 8 | 32,
              "overruns": 0, "tx_drops": 0, "version_minor": 0, "version_major": 1, "stopping": 0, "lockstep": 0}
    code, out, _ = _run(["frame", "--decode", _independent("FwStatus", status, 2, 1)], capsys)
    assert code == 0
    assert re.search(r"^  faults +40  estop\|overrun$", out, re.M), out
    emcy = {"error_code": 0xFF20, "error_register": 0, "faults": 0, "node_state": 5}
    code, out, _ = _run(["frame", "--decode", _independent("EmcyFw", emcy, 0, 1)], capsys)
    assert code == 0
    assert re.search(r"^  error_code +0xFF20  estop$", out, re.M), out
    assert re.search(r"^  faults +0$", out, re.M), out


def test_decode_reports_a_bad_crc_and_a_bad_dlc(capsys):
    good = _independent("ModeCmd", {"controller": 0, "enable": 0, "estop": 1, "reset": 0}, 0, 1)
    bad = good[:-2] + f"{int(good[-2:], 16) ^ 0x01:02X}"
    code, out, _ = _run(["frame", "--decode", bad], capsys)
    assert code == 1
    assert f"CRC bad (0x{bad[-2:]}, expected 0x{good[-2:]}" in out.splitlines()[-1]
    code, out, _ = _run(["frame", "--decode", good[:-2]], capsys)
    assert code == 1 and "bad DLC 3, ModeCmd has 4" in out


@pytest.mark.parametrize("argv, words", [
    (["frame", "Foo"], ["no message 'Foo'", "ModeCmd", "PoseSpPos"]),
    (["frame", "ModeCmd", "foo=1"], ["no signal 'foo'", "controller, enable, estop, reset"]),
    (["frame", "ModeCmd", "controller=LQR"], ["BLS=0, PID=1"]),
    (["frame", "ModeCmd", "estop=2"], ["outside its range", "0..1"]),
    (["frame", "PoseSpPos", "x=301", "setpoint_id=1"], ["range -300..300 m"]),
    (["frame", "PoseSpPos", "x=1s", "setpoint_id=1"], ["not a number"]),
    (["frame", "PoseSpPos", "x=nan", "setpoint_id=1"], ["outside its range"]),
    (["frame", "Nmt"], ["give command=VALUE", "start=1"]),
    (["frame", "ModeCmd", "--counter", "16"], ["0..15"]),
    (["frame", "Nmt", "command=start", "--node", "2"], ["fixed identifier"]),
    (["frame", "ModeCmd", "--node", "16"], ["--node must be 1..15"]),
    (["frame", "Sync", "counter=1", "--counter", "2"], ["no E2E counter"]),
    (["frame", "--decode", "1x1#00"], ["cansend's form ID#DATA"]),
    (["frame", "--decode", "7FF#00"], ["no identifier of the owmr protocol"]),
    (["frame"], ["give a MESSAGE"]),
])
def test_bad_input_is_a_clear_error(argv, words, capsys):
    code, out, err = _run(argv, capsys)
    assert code != 0 and out == ""
    assert err.startswith("error: ")
    for word in words:
        assert word in err


def test_frame_runs_as_a_command():
    done = subprocess.run([sys.executable, "-m", "owmr.cli", "frame", "ModeCmd", "estop=1"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and re.fullmatch(r"[0-9A-F]{3}#([0-9A-F]{2})+\n", done.stdout)
