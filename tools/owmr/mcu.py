"""The firmware image on an emulated STM32F405: its boot configuration and its qemu command line.

The image (``build/target/owmr-fw-slcan.elf``, docs/firmware-image.md) reads
the node's options at boot from a blob in flash sector 11 (``CONFIG_ADDR``).
``config_blob()`` turns owmr-fw's own command-line options into that blob, so
a scenario configures the emulated MCU with the same words as the Linux
node, checked against the same ranges; ``qemu_argv()`` is the
``qemu-system-arm`` command that boots the image on the ``netduinoplus2``
machine with the blob loaded where the image looks for it and USART1 (the
machine's first serial port) on a chardev the caller chooses.

Blob layout (little-endian; the C side is firmware/port/cortex-m/boot_config.h):
magic u32 0x434D574F ("OWMC"), layout version u16 1, payload length u16 30,
payload (node id u8, mode u8 0 realtime / 1 lockstep, rate u16 Hz, controller
u8 0 bls / 1 pid, autostart u8, cmd-timeout u32 ms, fb-timeout u32 ms,
heartbeat u32 ms, e2e-resync u32 ms, stop-decel i32 Q16.16 rad/s^2,
telemetry-every i16 (-1 = default), status-every i16 (-1 = default)), then
CRC-32 (IEEE) over everything before it.
"""

import os
import re
import shutil
import struct
import zlib

from .errors import OwmrError, UsageError

CONFIG_ADDR = 0x080E0000
CONFIG_MAGIC = 0x434D574F
CONFIG_VERSION = 1
PAYLOAD_FORMAT = "<BBHBBIIIIihh"
PAYLOAD_LEN = struct.calcsize(PAYLOAD_FORMAT)
QEMU = "qemu-system-arm"
MACHINE = "netduinoplus2"

# owmr-fw's defaults (firmware/node node_default_options, docs/firmware-node.md).
DEFAULTS = {
    "node-id": 1,
    "mode": "realtime",
    "rate": 100,
    "controller": "bls",
    "autostart": False,
    "cmd-timeout": 500,
    "fb-timeout": 200,
    "heartbeat": 100,
    "e2e-resync": 1000,
    "stop-decel": 40 * 65536,
    "telemetry-every": -1,
    "status-every": -1,
}

# Integer options: (low, high, owmr-fw's message).
_INT_RANGES = {
    "node-id": (1, 15, "--node-id must be 1..15"),
    "rate": (1, 1000, "--rate must be 1..1000 Hz"),
    "cmd-timeout": (1, 3600000, "--cmd-timeout must be 1..3600000 ms"),
    "fb-timeout": (1, 3600000, "--fb-timeout must be 1..3600000 ms"),
    "heartbeat": (1, 65535, "--heartbeat must be 1..65535 ms"),
    "e2e-resync": (0, 3600000, "--e2e-resync must be 0..3600000 ms"),
    "telemetry-every": (0, 1000, "--telemetry-every must be 0..1000"),
    "status-every": (1, 1000, "--status-every must be 1..1000"),
}
_CHOICES = {
    "mode": ("lockstep", "realtime"),
    "controller": ("bls", "pid"),
}
_SHORT = {"-n": "node-id", "-m": "mode", "-r": "rate", "-a": "autostart", "-c": "channel", "-v": "verbose"}
_IGNORED = ("channel", "verbose")
_FLAGS = ("autostart", "verbose")
_INT_RE = re.compile(r"^\s*[+-]?\d+$")
_Q16_RE = re.compile(r"^(\d+)(?:\.(\d{0,4}))?$")


def _parse_int(name, text):
    lo, hi, message = _INT_RANGES[name]
    if not _INT_RE.match(text) or not lo <= int(text) <= hi:
        raise UsageError(f"{message} (got '{text}')")
    return int(text)


def _parse_q16(text, hi=1000):
    """owmr-fw's fixed-point reading (host_runtime cli_parse_q16): up to 4 decimals, rounded to Q16.16."""
    message = f"--stop-decel must be a number in (0, {hi}] rad/s^2 (got '{text}')"
    m = _Q16_RE.match(text)
    if not m or int(m.group(1)) > hi:
        raise UsageError(message)
    frac = m.group(2) or ""
    scale = 10 ** len(frac)
    raw = int(m.group(1)) * 65536 + (int(frac or 0) * 65536 + scale // 2) // scale
    if raw <= 0 or raw > hi * 65536:
        raise UsageError(message)
    return raw


def parse_options(argv):
    """owmr-fw's options (long, ``--name=value`` or short) -> {name: value}, defaults filled in.
    --channel/-c and -v are accepted and ignored: the MCU's bus is its serial line."""
    opts = dict(DEFAULTS)
    args = list(argv)
    i = 0
    while i < len(args):
        arg = args[i]
        if not isinstance(arg, str):
            raise UsageError(f"owmr-fw options must be strings (got {arg!r})")
        value = None
        if arg.startswith("--"):
            name, eq, inline = arg[2:].partition("=")
            value = inline if eq else None
        elif arg in _SHORT:
            name = _SHORT[arg]
        else:
            raise UsageError(f"unknown owmr-fw option '{arg}' for the MCU's configuration")
        known = name in DEFAULTS or name in _IGNORED
        if not known:
            raise UsageError(f"unknown owmr-fw option '{arg}' for the MCU's configuration")
        if name in _FLAGS:
            if value is not None:
                raise UsageError(f"option '--{name}' takes no value")
            if name == "autostart":
                opts["autostart"] = True
            i += 1
            continue
        if value is None:
            if i + 1 >= len(args):
                raise UsageError(f"option '{arg}' needs a value")
            value = args[i + 1]
            i += 1
        i += 1
        if name in _IGNORED:
            continue
        if name in _CHOICES:
            if value not in _CHOICES[name]:
                raise UsageError(f"--{name} must be {' or '.join(_CHOICES[name])} (got '{value}')")
            opts[name] = value
        elif name == "stop-decel":
            opts[name] = _parse_q16(value)
        else:
            opts[name] = _parse_int(name, value)
    return opts


def config_blob(argv):
    """The boot configuration blob for owmr-fw's options ARGV (a list of strings)."""
    o = parse_options(argv)
    payload = struct.pack(
        PAYLOAD_FORMAT, o["node-id"], 1 if o["mode"] == "lockstep" else 0, o["rate"],
        1 if o["controller"] == "pid" else 0, 1 if o["autostart"] else 0, o["cmd-timeout"],
        o["fb-timeout"], o["heartbeat"], o["e2e-resync"], o["stop-decel"], o["telemetry-every"],
        o["status-every"])
    body = struct.pack("<IHH", CONFIG_MAGIC, CONFIG_VERSION, len(payload)) + payload
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def require_qemu():
    """The path of qemu-system-arm, or a clear error."""
    path = shutil.which(QEMU)
    if not path:
        raise OwmrError(f"{QEMU} is not installed (Debian package qemu-system-arm): "
                        "it emulates the STM32F405 the firmware image runs on")
    return path


def require_elf(elf):
    """A readable firmware ELF, or a clear error."""
    if not elf or not os.path.isfile(elf):
        raise OwmrError(f"no firmware image at '{elf}': run make firmware")
    with open(elf, "rb") as f:
        if f.read(4) != b"\x7fELF":
            raise OwmrError(f"'{elf}' is not an ELF file")
    return elf


def qemu_argv(elf, config_path, chardev):
    """qemu-system-arm's argv: ELF on netduinoplus2, the blob at CONFIG_PATH loaded at CONFIG_ADDR,
    USART1 on a chardev whose backend spec is CHARDEV (e.g. "socket,path=X" or "pty")."""
    require_elf(elf)
    if not config_path or not os.path.isfile(config_path):
        raise OwmrError(f"no MCU configuration blob at '{config_path}'")
    if not chardev or "id=" in chardev:
        raise UsageError(f"chardev must be a backend spec without an id, e.g. 'pty' (got '{chardev}')")
    return [
        QEMU, "-M", MACHINE, "-nographic", "-monitor", "none",
        "-kernel", elf,
        "-device", f"loader,file={config_path},addr={CONFIG_ADDR:#x},force-raw=on",
        # The machine's first serial port is USART1 (0x40011000); the others get nothing.
        "-chardev", f"{chardev},id=usart1", "-serial", "chardev:usart1",
    ]


def slcan_line(frame_id, data):
    """The serial-line CAN line of a standard data frame: ``tIIIL<data>\\r``."""
    if not 0 <= frame_id <= 0x7FF or len(data) > 8:
        raise UsageError(f"not a classic 11-bit CAN frame: id 0x{frame_id:X}, {len(data)} bytes")
    return f"t{frame_id:03X}{len(data)}{bytes(data).hex().upper()}\r".encode()


def parse_slcan_line(line):
    """(frame_id, data) of a ``tIIIL<data>`` line (without its '\\r'), or None for anything else."""
    m = re.fullmatch(rb"t([0-9A-Fa-f]{3})([0-8])([0-9A-Fa-f]*)", line)
    if not m or len(m.group(3)) != 2 * int(m.group(2)):
        return None
    return int(m.group(1), 16), bytes.fromhex(m.group(3).decode())


class SerialLink:
    """The host end of the MCU's USART1 on a unix socket: qemu connects to it
    (``qemu_argv(..., f"socket,path={link.path}")``), frames and replies come
    back as lines. Used by the image's smoke test and the tests of this module."""

    def __init__(self, path):
        import socket

        self.path = path
        if os.path.exists(path):
            os.remove(path)
        self.server = socket.socket(socket.AF_UNIX)
        self.server.bind(path)
        self.server.listen(1)
        self.conn = None
        self.buf = b""

    def accept(self, timeout):
        self.server.settimeout(timeout)
        try:
            self.conn, _ = self.server.accept()
        except OSError as exc:
            raise OwmrError(f"the emulator did not connect to {self.path} within {timeout:.0f} s") from exc
        return self

    def send(self, data):
        self.conn.sendall(data)

    def lines(self, seconds):
        """(arrival time, line) of every line ('\\r' or '\\a' ended, terminator kept) that arrives
        within SECONDS; times are time.monotonic() when the line's last byte was read."""
        import time

        out = []
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                break
            self.conn.settimeout(left)
            try:
                chunk = self.conn.recv(65536)
            except TimeoutError:
                break
            if not chunk:
                break
            self.buf += chunk
            now = time.monotonic()
            while True:
                cut = [i for i in (self.buf.find(b"\r"), self.buf.find(b"\a")) if i >= 0]
                if not cut:
                    break
                i = min(cut) + 1
                out.append((now, self.buf[:i]))
                self.buf = self.buf[i:]
        return out

    def reading(self):
        """A context manager that keeps reading in a thread (qemu's USART writes block the whole
        emulator, its monitor and gdb stub too, once a few hundred bytes wait unread, since each
        byte is a socket write of its own); yields the list the (time, line) pairs go to."""
        import contextlib
        import threading

        @contextlib.contextmanager
        def run():
            got, stop = [], threading.Event()

            def loop():
                while not stop.is_set():
                    got.extend(self.lines(0.02))

            thread = threading.Thread(target=loop, daemon=True)
            thread.start()
            try:
                yield got
            finally:
                stop.set()
                thread.join()

        return run()

    def close(self):
        for s in (self.conn, self.server):
            if s is not None:
                s.close()
        if os.path.exists(self.path):
            os.remove(self.path)
