"""owmr.mcu: the boot configuration blob, the qemu command line, and the serial-line image booted with them.

Expected blob bytes are written out from the layout in
firmware/port/cortex-m/boot_config.h (the same bytes as the C test's blob in
tests/firmware/port/cortex-m/test_boot_config.c). The CRC is checked by the
CRC-32 residue: the CRC of a message followed by its own CRC (little-endian)
is the constant 0x2144DF1C, whatever computed it. The option ranges are
checked against owmr-fw itself: it parses its options before it opens a CAN
socket, so a bad option is its exit status 2 and an accepted one is not.
The last tests boot build/target/owmr-fw-slcan.elf on qemu with a blob and
check on the serial line that the image took the options.
"""

import os
import struct
import subprocess
import zlib

import pytest

from owmr import mcu, paths, protocol
from owmr.errors import OwmrError, UsageError

CRC32_RESIDUE = 0x2144DF1C

# node 3, lockstep, 250 Hz, pid, autostart, cmd 300 ms, fb 50 ms, heartbeat 20 ms,
# resync 0, stop-decel 2.5 rad/s^2 (0x00028000), telemetry every 1, status default.
C_TEST_ARGS = ["--node-id", "3", "--mode", "lockstep", "--rate", "250", "--controller", "pid", "--autostart",
               "--cmd-timeout", "300", "--fb-timeout", "50", "--heartbeat", "20", "--e2e-resync", "0",
               "--stop-decel", "2.5", "--telemetry-every", "1"]
C_TEST_BODY = bytes([
    0x4F, 0x57, 0x4D, 0x43, 0x01, 0x00, 0x1E, 0x00,
    0x03, 0x01, 0xFA, 0x00, 0x01, 0x01,
    0x2C, 0x01, 0x00, 0x00, 0x32, 0x00, 0x00, 0x00, 0x14, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x80, 0x02, 0x00, 0x01, 0x00, 0xFF, 0xFF,
])


def test_blob_of_every_option_is_the_documented_layout():
    blob = mcu.config_blob(C_TEST_ARGS)
    assert len(blob) == 42
    assert blob[:-4] == C_TEST_BODY
    assert zlib.crc32(blob) == CRC32_RESIDUE


def test_defaults_blob():
    blob = mcu.config_blob([])
    magic, version, length = struct.unpack_from("<IHH", blob)
    assert (magic, version, length) == (0x434D574F, 1, 30)
    node, mode, rate, ctrl, auto, cmd, fb, hb, resync, decel, telem, status = struct.unpack_from(
        "<BBHBBIIIIihh", blob, 8)
    # docs/firmware-node.md's defaults; -1 leaves the per-rate decimation to the firmware
    assert (node, mode, rate, ctrl, auto) == (1, 0, 100, 0, 0)
    assert (cmd, fb, hb, resync, decel, telem, status) == (500, 200, 100, 1000, 40 << 16, -1, -1)
    assert zlib.crc32(blob) == CRC32_RESIDUE


def test_equals_form_short_options_and_ignored_ones():
    long_form = mcu.config_blob(["--node-id=3", "--mode=lockstep", "--rate=250", "--controller=pid", "--autostart",
                                 "--cmd-timeout=300", "--fb-timeout=50", "--heartbeat=20", "--e2e-resync=0",
                                 "--stop-decel=2.5", "--telemetry-every=1"])
    short_form = mcu.config_blob(["-n", "3", "-m", "lockstep", "-r", "250", "--controller", "pid", "-a",
                                  "--cmd-timeout", "300", "--fb-timeout", "50", "--heartbeat", "20",
                                  "--e2e-resync", "0", "--stop-decel", "2.5", "--telemetry-every", "1",
                                  "-c", "vcan0", "--channel", "can1", "-v", "--verbose"])
    assert long_form == short_form == mcu.config_blob(C_TEST_ARGS)


@pytest.mark.parametrize("text, raw", [("40", 40 << 16), ("2.5", 0x28000), ("0.0001", 7), ("1000", 1000 << 16),
                                       ("1.", 1 << 16), ("0.5000", 1 << 15), ("3.1416", 205888)])
def test_stop_decel_rounds_like_owmr_fw(text, raw):
    # raw = int * 65536 + round(frac * 65536 / 10^digits), as host_runtime's cli_parse_q16
    blob = mcu.config_blob(["--stop-decel", text])
    assert struct.unpack_from("<i", blob, 8 + 22)[0] == raw


BAD_OPTIONS = [
    ["--node-id", "0"], ["--node-id", "16"], ["-n", "x"], ["--mode", "fast"], ["--rate", "0"],
    ["--rate", "1001"], ["--rate", "1.5"], ["--controller", "lqr"], ["--cmd-timeout", "0"],
    ["--cmd-timeout", "3600001"], ["--fb-timeout", "0"], ["--heartbeat", "65536"], ["--e2e-resync", "-1"],
    ["--stop-decel", "0"], ["--stop-decel", "1000.0001"], ["--stop-decel", "1.00001"], ["--stop-decel", "-1"],
    ["--stop-decel", "1e2"], ["--telemetry-every", "-1"], ["--telemetry-every", "1001"],
    ["--status-every", "0"], ["--status-every", "1001"], ["--bogus", "1"], ["--rate"], ["stray"],
    ["--help"], ["-x"],
]
GOOD_OPTIONS = [
    ["--node-id", "15"], ["--rate", "1"], ["--rate", "1000"], ["--cmd-timeout", "3600000"],
    ["--heartbeat", "65535"], ["--e2e-resync", "0"], ["--stop-decel", "1000"], ["--stop-decel", "0.0001"],
    ["--telemetry-every", "0"], ["--status-every", "1000"], ["--rate", " 7"], ["--rate", "+7"],
]


@pytest.mark.parametrize("argv", BAD_OPTIONS, ids=lambda a: " ".join(a))
def test_bad_option_is_a_usage_error(argv):
    with pytest.raises(UsageError) as exc:
        mcu.config_blob(argv)
    assert str(exc.value)


def owmr_fw_status(argv):
    binary = paths.firmware_bin()
    assert os.path.exists(binary), f"{binary} missing: make owmr-fw-posix"
    env = dict(os.environ, OWMR_CAN_CHANNEL="owmrnosuch0")
    done = subprocess.run([binary, "-c", "owmrnosuch0", *argv], capture_output=True, text=True, timeout=30,
                          env=env)
    return done.returncode


@pytest.mark.parametrize("argv", [a for a in BAD_OPTIONS if a != ["--help"]], ids=lambda a: " ".join(a))
def test_owmr_fw_refuses_the_same_options(argv):
    assert owmr_fw_status(argv) == 2


@pytest.mark.parametrize("argv", GOOD_OPTIONS, ids=lambda a: " ".join(a))
def test_good_option_accepted_by_both(argv):
    assert len(mcu.config_blob(argv)) == 42
    assert owmr_fw_status(argv) != 2  # past the options: it fails later, on the missing interface


def test_missing_qemu_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(OwmrError, match="qemu-system-arm is not installed"):
        mcu.require_qemu()


def test_missing_or_bad_elf_is_a_clear_error(tmp_path):
    cfg = tmp_path / "c.bin"
    cfg.write_bytes(mcu.config_blob([]))
    with pytest.raises(OwmrError, match="no firmware image"):
        mcu.qemu_argv(str(tmp_path / "nope.elf"), str(cfg), "pty")
    text = tmp_path / "text.elf"
    text.write_text("not an ELF")
    with pytest.raises(OwmrError, match="not an ELF"):
        mcu.require_elf(str(text))


def fake_elf(tmp_path):
    elf = tmp_path / "fw.elf"
    elf.write_bytes(b"\x7fELF" + bytes(60))
    return str(elf)


def test_qemu_argv(tmp_path):
    elf = fake_elf(tmp_path)
    cfg = tmp_path / "c.bin"
    cfg.write_bytes(mcu.config_blob([]))
    argv = mcu.qemu_argv(elf, str(cfg), "socket,path=/x/y.sock")
    assert argv[0] == "qemu-system-arm"
    assert argv[argv.index("-M") + 1] == "netduinoplus2"
    assert argv[argv.index("-kernel") + 1] == elf
    assert f"loader,file={cfg},addr=0x80e0000,force-raw=on" in argv
    assert "-nographic" in argv and argv[argv.index("-monitor") + 1] == "none"
    chardev = argv[argv.index("-chardev") + 1]
    assert chardev == "socket,path=/x/y.sock,id=usart1"
    # the first (and only) -serial is the machine's USART1
    assert argv.count("-serial") == 1 and argv[argv.index("-serial") + 1] == "chardev:usart1"
    assert mcu.CONFIG_ADDR == 0x080E0000


def test_qemu_argv_bad_arguments(tmp_path):
    elf = fake_elf(tmp_path)
    cfg = tmp_path / "c.bin"
    cfg.write_bytes(mcu.config_blob([]))
    with pytest.raises(OwmrError, match="configuration blob"):
        mcu.qemu_argv(elf, str(tmp_path / "none.bin"), "pty")
    with pytest.raises(UsageError, match="without an id"):
        mcu.qemu_argv(elf, str(cfg), "pty,id=other")


def test_slcan_lines():
    assert mcu.slcan_line(0x123, b"") == b"t1230\r"
    assert mcu.slcan_line(0x7FF, bytes(range(0xF8, 0x100))) == b"t7FF8F8F9FAFBFCFDFEFF\r"
    assert mcu.parse_slcan_line(b"t7011AB") == (0x701, b"\xab")
    assert mcu.parse_slcan_line(b"t70128") is None     # DLC 2, one byte
    assert mcu.parse_slcan_line(b"T000007011AB") is None
    with pytest.raises(UsageError):
        mcu.slcan_line(0x800, b"")
    with pytest.raises(UsageError):
        mcu.slcan_line(0x1, bytes(9))


# ---- the image booted with a blob --------------------------------------------------------------

def target_tool():
    """firmware/port/cortex-m/target_tool.py, for its gdb stub client."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "target_tool", os.path.join(paths.ROOT, "firmware", "port", "cortex-m", "target_tool.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def symbol(elf, name):
    out = subprocess.run(["arm-none-eabi-nm", elf], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        fields = line.split()
        if len(fields) == 3 and fields[2] == name:
            return int(fields[0], 16)
    raise AssertionError(f"no symbol {name} in {elf}")


class Booted:
    """The serial-line image on qemu with BLOB as its boot configuration, its channel opened;
    its gdb stub on a socket beside it."""

    def __init__(self, folder, blob):
        mcu.require_qemu()
        elf = self.elf = paths.firmware_slcan_elf()
        assert os.path.exists(elf), f"{elf} missing: make firmware"
        cfg = folder / "cfg.bin"
        cfg.write_bytes(blob)
        self.link = mcu.SerialLink(str(folder / "usart1.sock"))
        self.gdb_path = str(folder / "gdb.sock")
        self.proc = subprocess.Popen(mcu.qemu_argv(elf, str(cfg), f"socket,path={self.link.path}")
                                     + ["-gdb", f"unix:{self.gdb_path},server=on,wait=off"],
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, start_new_session=True)
        self.link.accept(20)
        self.proto = protocol.Protocol()
        self.link.lines(0.3)  # until the USART is up: bytes sent before that are lost
        self.link.send(b"O\r")

    def frames(self, seconds):
        out = []
        for _, line in self.link.lines(seconds):
            parsed = mcu.parse_slcan_line(line[:-1])
            if parsed:
                out.append(parsed)
        return out

    def boot_config_status(self):
        """The image's owmr_boot_config (boot_config_status_t), read through the gdb stub."""
        with self.link.reading():
            gdb = target_tool().GdbStub(self.gdb_path)
            try:
                return gdb.read_word(symbol(self.elf, "owmr_boot_config")) & 0xFF
            finally:
                gdb.resume()
                gdb.close()

    def close(self):
        self.proc.kill()
        self.proc.wait()
        self.link.close()


# boot_config.h's boot_config_status_t
BOOT_CONFIG_OK, BOOT_CONFIG_NONE, BOOT_CONFIG_BAD_LAYOUT, BOOT_CONFIG_CRC, BOOT_CONFIG_RANGE = range(5)


def test_image_takes_its_options_from_the_blob(tmp_path):
    m = Booted(tmp_path, mcu.config_blob(["--node-id", "2", "--mode", "lockstep", "--autostart",
                                          "--heartbeat", "50"]))
    try:
        frames = m.frames(1.0)
        ids = [f for f, _ in frames]
        hb = [m.proto.decode(f, d)[1] for f, d in frames if f == 0x702]
        # node 2's heartbeat, every 50 ms, OPERATIONAL (autostart); lockstep: no Sync of its own
        assert len(hb) >= 12 and all(v["nmt_state"] == 5 for v in hb)
        assert 0x701 not in ids and protocol.SYNC_ID not in ids
        m.link.send(mcu.slcan_line(protocol.SYNC_ID, b"\x01"))
        answer = [m.proto.decode(f, d) for f, d in m.frames(0.3) if f != 0x702]
        names = [n for n, _ in answer]
        assert names[:4] == ["WheelCmd1", "WheelCmd2", "WheelCmd3", "WheelCmd4"]
        status = dict(answer)["FwStatus"]
        assert status["lockstep"] == 1 and status["node_state"] == 2
        assert all(v["sync_counter"] == 1 for n, v in answer if n.startswith("WheelCmd"))
        assert m.boot_config_status() == BOOT_CONFIG_OK
    finally:
        m.close()


def bad_blobs():
    good = mcu.config_blob(["--node-id", "2", "--mode", "lockstep", "--autostart"])
    crc = bytearray(good)
    crc[9] ^= 0x01  # lockstep -> realtime: the CRC no longer matches
    layout = bytearray(good)
    layout[4] = 2  # version 2, CRC made right again
    layout[-4:] = (zlib.crc32(bytes(layout[:-4])) & 0xFFFFFFFF).to_bytes(4, "little")
    rng = bytearray(good)
    rng[8] = 16  # node 16
    rng[-4:] = (zlib.crc32(bytes(rng[:-4])) & 0xFFFFFFFF).to_bytes(4, "little")
    return [("crc", bytes(crc), BOOT_CONFIG_CRC), ("layout", bytes(layout), BOOT_CONFIG_BAD_LAYOUT),
            ("range", bytes(rng), BOOT_CONFIG_RANGE), ("erased", b"\xff" * 42, BOOT_CONFIG_NONE)]


@pytest.mark.parametrize("blob, status", [b[1:] for b in bad_blobs()], ids=[b[0] for b in bad_blobs()])
def test_image_with_a_bad_blob_boots_with_the_defaults_and_says_why(tmp_path, blob, status):
    m = Booted(tmp_path, blob)
    try:
        ids = [f for f, _ in m.frames(1.0)]
        # the defaults: node 1, realtime (it sends its own Sync)
        assert 0x701 in ids and 0x702 not in ids and protocol.SYNC_ID in ids
        assert m.boot_config_status() == status
    finally:
        m.close()
