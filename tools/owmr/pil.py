"""``python -m owmr.pil``: the firmware image on an emulated STM32F405, joined to a CAN bus.

Processor-in-the-loop (docs/pil.md). qemu's ``netduinoplus2`` machine is an
STM32F405 without a CAN controller model, so the image built for emulation
(``make firmware``: owmr-fw-slcan.elf, the board image but for its transport)
carries its frames over USART1 in the serial-line CAN protocol. On the Linux
side ``slcand`` makes that serial line a CAN interface and the kernel's CAN
gateway (``cangw``) routes it to and from the bus, so the emulated MCU is one
more node on CHANNEL, beside the plant and the tools.

Where the serial line comes from:
  - in the ``owmr vcan`` guest, the ARM emulator runs on the host beside the
    guest's (one emulator inside the other would be slow) and meets the guest's
    serial port /dev/ttyS1 in a Unix socket; the guest asks the runner to start
    it (owmr.vcan_mcu);
  - natively, this process starts the emulator itself on a pseudo-terminal.

This process stays in the foreground while the MCU runs, as the Linux build of
the node does, so ``owmr run --firmware pil`` starts and stops it like
owmr-fw. On SIGTERM or Ctrl-C it removes its routes and interface and stops
the MCU; if the MCU's emulator dies it exits 1 with the emulator's log.
SIGUSR1 switches the MCU off as a power cut would, and leaves the rest.

    python -m owmr.pil --channel vcan0 -- --mode lockstep --controller bls
"""

import argparse
import contextlib
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

from . import paths, vcan_mcu
from .errors import OwmrError, UsageError

# How long the MCU, slcand and the interface may take to appear.
START_TIMEOUT_S = 20.0
# The serial line's speed: the fastest a 16550 UART takes (the emulated one
# does not pace bytes at it, but times its receive FIFO by it).
TTY_BAUD = "115200"
# slcan's interface: its transmit queue absorbs a lockstep step's burst.
TXQUEUELEN = "1000"


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 16), b""):
            h.update(block)
    return h.hexdigest()


def _tool(name, package):
    path = shutil.which(name)
    if path is None:
        raise OwmrError(f"{name} is not installed; run: apt-get install {package}")
    return path


def _run(argv, what):
    r = subprocess.run(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        raise OwmrError(f"{what}: `{' '.join(argv)}` failed: {r.stdout.strip()}")


def _require_modules():
    """slcan and can-gw: loaded already (the guest's /init does), else by modprobe."""
    missing = [m for m in ("slcan", "can_gw") if not os.path.isdir(f"/sys/module/{m}")]
    if missing and shutil.which("modprobe"):
        subprocess.run(["modprobe", "-a", *missing], stdin=subprocess.DEVNULL,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        missing = [m for m in missing if not os.path.isdir(f"/sys/module/{m}")]
    if missing:
        raise OwmrError(f"the kernel modules {', '.join(missing)} are not loaded; as root: modprobe -a slcan can-gw")


def _wait(done, timeout, what, alive):
    deadline = time.monotonic() + timeout
    while True:
        result = done()
        if result:
            return result
        alive()
        if time.monotonic() > deadline:
            raise OwmrError(f"no {what} within {timeout:g} s")
        time.sleep(0.02)


class GuestMcu:
    """An MCU the ``owmr vcan`` runner emulates on the host, on the guest's serial port."""

    def __init__(self, elf, config, port=0):
        self.port = port
        self.dir = vcan_mcu.GUEST_DIR
        if not os.path.isdir(self.dir):
            raise OwmrError("this owmr vcan guest offers no MCU serial port (an older runner?)")
        for ext in ("started", "failed", "stopped", "log"):
            with contextlib.suppress(FileNotFoundError):
                os.remove(self._file(ext))
        vcan_mcu.publish(self._file("cfg"), config)
        vcan_mcu.publish(self._file("req"), json.dumps({"elf": os.path.abspath(elf),
                                                          "config": f"{port}.cfg"}).encode())
        self.tty = vcan_mcu.guest_tty(port)
        _wait(lambda: os.path.exists(self._file("started")), START_TIMEOUT_S,
              "answer from the owmr vcan runner to the MCU request", self.check)

    def _file(self, ext):
        return os.path.join(self.dir, f"{self.port}.{ext}")

    def log_tail(self):
        with contextlib.suppress(OSError), open(self._file("log"), errors="replace") as f:
            return "".join(f.readlines()[-15:])
        return ""

    def check(self):
        with contextlib.suppress(FileNotFoundError), open(self._file("failed")) as f:
            raise OwmrError(f"the MCU did not start: {f.read().strip()}")
        with contextlib.suppress(FileNotFoundError), open(self._file("stopped")) as f:
            raise OwmrError(f"the MCU's emulator exited with status {f.read().strip()}:\n{self.log_tail()}")

    def close(self):
        if os.path.exists(self._file("started")) and not os.path.exists(self._file("stopped")):
            vcan_mcu.publish(self._file("stop"), b"")
            deadline = time.monotonic() + 2.0
            while not os.path.exists(self._file("stopped")) and time.monotonic() < deadline:
                time.sleep(0.02)


class NativeMcu:
    """An MCU whose emulator this process runs, its USART on a pseudo-terminal."""

    def __init__(self, elf, config, workdir):
        from . import mcu

        mcu.require_qemu()
        os.makedirs(workdir, exist_ok=True)
        cfg = os.path.join(workdir, "mcu-config.bin")
        with open(cfg, "wb") as f:
            f.write(config)
        self.log = os.path.join(workdir, "mcu.log")
        with open(self.log, "wb") as log:
            self.proc = subprocess.Popen(mcu.qemu_argv(elf, cfg, "pty"), stdin=subprocess.DEVNULL,
                                         stdout=log, stderr=log, start_new_session=True)
        self.tty = _wait(self._pty, START_TIMEOUT_S, "pseudo-terminal from qemu-system-arm", self.check)

    def _pty(self):
        with open(self.log, errors="replace") as f:
            m = re.search(r"char device redirected to (/dev/\S+)", f.read())
        return m.group(1) if m else None

    def log_tail(self):
        with contextlib.suppress(OSError), open(self.log, errors="replace") as f:
            return "".join(f.readlines()[-15:])
        return ""

    def check(self):
        if self.proc.poll() is not None:
            raise OwmrError(f"the MCU's emulator exited with status {self.proc.returncode}:\n{self.log_tail()}")

    def close(self):
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(2.0)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()


def handshake(tty, timeout, check):
    """Waits until the MCU listens on TTY: sends the serial-line "close" command (which a
    LAWICEL device answers with a CR, open or not) until a CR comes back. Bytes that reach
    the MCU before its USART is enabled, or the serial port before the emulator has
    connected to it, are lost; slcand's set-up (close, bit rate, open) must not be."""
    import termios
    import tty as ttymod

    fd = os.open(tty, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        ttymod.setraw(fd)
        attrs = termios.tcgetattr(fd)
        attrs[4] = attrs[5] = getattr(termios, f"B{TTY_BAUD}")
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
        deadline = time.monotonic() + timeout
        while True:
            with contextlib.suppress(BlockingIOError):
                os.write(fd, b"C\r")
            end = time.monotonic() + 0.1
            while time.monotonic() < end:
                try:
                    if b"\r" in os.read(fd, 256):
                        time.sleep(0.05)  # the answers to earlier tries
                        termios.tcflush(fd, termios.TCIOFLUSH)
                        return
                except BlockingIOError:
                    time.sleep(0.01)
            check()
            if time.monotonic() > deadline:
                raise OwmrError(f"the MCU does not answer on {tty} within {timeout:g} s")
    finally:
        os.close(fd)


class Link:
    """The MCU's serial line as a CAN interface (slcand), routed both ways to the bus (cangw)."""

    def __init__(self, tty, channel, check):
        self.channel = channel
        self.routes = []
        self.slcand = None
        _require_modules()
        slcand = _tool("slcand", "can-utils")
        self.cangw = _tool("cangw", "can-utils")
        if not os.path.isdir(f"/sys/class/net/{channel}"):
            raise OwmrError(f"no CAN interface {channel!r} here (run under `owmr vcan --`)")
        handshake(tty, START_TIMEOUT_S, check)
        self.name = f"owmrsl{os.urandom(3).hex()}"
        # -o open the channel, -c close it first, -s8 1 Mbit/s (the DBC's), -F in the foreground.
        self.slcand = subprocess.Popen([slcand, "-o", "-c", "-s8", "-S", TTY_BAUD, "-F", tty, self.name],
                                       stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

        def alive():
            check()
            if self.slcand.poll() is not None:
                raise OwmrError(f"slcand on {tty} exited: {self.slcand.stderr.read().decode().strip()}")

        self.check = alive
        _wait(lambda: os.path.isdir(f"/sys/class/net/{self.name}"), START_TIMEOUT_S, f"interface from slcand on {tty}",
              alive)
        _run(["ip", "link", "set", self.name, "txqueuelen", TXQUEUELEN, "up"], f"bringing {self.name} up")
        self.steered = {}
        for iface in (self.name, channel):
            self._steer(iface)
        for src, dst in ((channel, self.name), (self.name, channel)):
            _run([self.cangw, "-A", "-s", src, "-d", dst, "-e"], f"routing {src} to {dst}")
            self.routes.append((src, dst))
        self.opened = time.monotonic()

    def _steer(self, iface):
        """Every frame IFACE receives is handled by CPU 0 (receive packet steering), in the
        order it arrived. Without it a frame handled on one CPU could overtake one the
        other CPU still holds: the serial line's bytes come from a work queue that runs
        on either CPU, and a loaded CPU leaves its received frames to a thread for later.
        A lockstep plant needs a step's FwStatus after its wheel commands (docs/pil.md)."""
        path = f"/sys/class/net/{iface}/queues/rx-0/rps_cpus"
        try:
            with open(path) as f:
                old = f.read().strip()
            with open(path, "w") as f:
                f.write("1")
        except OSError as exc:
            raise OwmrError(f"cannot steer {iface}'s frames to one CPU ({path}: {exc.strerror})")
        self.steered[path] = old

    def counters(self):
        """Frames the serial line carried so far: (to the MCU, from it, dropped on the way to it)."""
        def read(what):
            with contextlib.suppress(OSError, ValueError), open(f"/sys/class/net/{self.name}/statistics/{what}") as f:
                return int(f.read())
            return 0
        return read("tx_packets"), read("rx_packets"), read("tx_dropped")

    def report(self):
        """One line: what the serial line carried, per second of its life."""
        to_mcu, from_mcu, dropped = self.counters()
        wall = max(time.monotonic() - self.opened, 1e-9)
        return (f"pil: the serial line carried {to_mcu} frames to the MCU and {from_mcu} from it in {wall:.1f} s "
                f"({(to_mcu + from_mcu) / wall:.0f} frames/s); {dropped} dropped on the way to it")

    def close(self):
        for path, old in getattr(self, "steered", {}).items():
            with contextlib.suppress(OSError), open(path, "w") as f:
                f.write(old)
        for src, dst in self.routes:
            subprocess.run([self.cangw, "-D", "-s", src, "-d", dst, "-e"], stdin=subprocess.DEVNULL,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if self.slcand is not None and self.slcand.poll() is None:
            self.slcand.terminate()
            try:
                self.slcand.wait(2.0)
            except subprocess.TimeoutExpired:
                self.slcand.kill()
                self.slcand.wait()


def boot(elf, fw_args, channel, workdir):
    """Boots ELF with owmr-fw's options FW_ARGS (as its flash configuration) and joins it to
    CHANNEL. Returns (mcu, link); close both (link first) when done."""
    from . import mcu as mcu_image

    mcu_image.require_elf(elf)
    config = mcu_image.config_blob(list(fw_args))
    if os.environ.get("OWMR_VCAN") == "guest":
        m = GuestMcu(elf, config)
    else:
        m = NativeMcu(elf, config, workdir)
    try:
        return m, Link(m.tty, channel, m.check)
    except BaseException:
        m.close()
        raise


def command(channel, fw_args, workdir, elf=None):
    """The argv of this module for owmr.procs.ProcessGroup: the MCU as the "firmware" process."""
    return [sys.executable, "-m", "owmr.pil", "--channel", channel, "--workdir", workdir,
            "--elf", elf or paths.firmware_slcan_elf(), "--", *fw_args]


class Stopped(Exception):
    """A signal asked this process to stop."""


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m owmr.pil", description=__doc__.split("\n\n")[1])
    parser.add_argument("--channel", "-c", default=os.environ.get("OWMR_CAN_CHANNEL", "vcan0").split(",")[0])
    parser.add_argument("--elf", default=None, help="the serial-line image (default: the one `make firmware` writes)")
    parser.add_argument("--workdir", default=os.path.join("out", "pil"), help="for the native emulator's log")
    parser.add_argument("fw_args", nargs=argparse.REMAINDER, help="-- owmr-fw's options, as the image's configuration")
    args = parser.parse_args(argv)
    fw_args = args.fw_args[1:] if args.fw_args[:1] == ["--"] else args.fw_args
    elf = args.elf or paths.firmware_slcan_elf()
    signals = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)

    def stop(n, _frame):
        raise Stopped(n)

    for s in signals:
        signal.signal(s, stop)
    power_cut = []
    signal.signal(signal.SIGUSR1, lambda n, _f: power_cut.append(n))
    m = link = None
    try:
        m, link = boot(elf, fw_args, args.channel, args.workdir)
        print(f"pil: {os.path.basename(elf)} sha256 {sha256(elf)} on {m.tty} as {link.name}, routed to {args.channel}",
              flush=True)
        while not power_cut:
            link.check()
            time.sleep(0.05)
        # SIGUSR1: the MCU loses power; its serial line and interface stay, as a board's
        # adapter stays on the bus, until this process is stopped.
        m.close()
        print("pil: the MCU is switched off (SIGUSR1)", flush=True)
        while True:
            time.sleep(0.05)
    except Stopped:
        return 0
    except (OwmrError, UsageError) as exc:
        print(f"pil: error: {exc}", file=sys.stderr, flush=True)
        return exc.exit_code
    finally:
        for s in signals:
            signal.signal(s, signal.SIG_IGN)
        if link is not None:
            print(link.report(), flush=True)
            link.close()
        if m is not None:
            m.close()


if __name__ == "__main__":
    sys.exit(main())
