"""The guest's emulated microcontrollers: serial ports whose far end is a
``qemu-system-arm`` process on the host, started when the guest asks.

Processor-in-the-loop (docs/pil.md) puts the firmware image on qemu's
STM32F405 machine and carries its CAN frames over a USART in the serial-line
CAN protocol. Emulating that machine inside the guest would run one emulator
inside another, so the ARM emulator runs on the host beside the guest's, and
the two meet in a Unix socket: the guest's serial port ``/dev/ttySN`` is the
socket's server end, the MCU's USART the client end.

The guest cannot start host processes, and it may not name any command: it
only names the image and its boot configuration. In the run share (the
guest's /run/owmr/mcu) it writes, for port K:

  K.cfg       the configuration blob (owmr.mcu.config_blob)
  K.req       {"elf": PATH, "config": "K.cfg"}: boot the image on port K

and the runner answers with ``K.started`` (the emulator's pid) or
``K.failed`` (why not), writes the emulator's output to ``K.log``, stops it on
``K.stop`` (answering ``K.stopped`` with its exit status) and when the guest
ends. Every file appears by an atomic rename, so neither side reads half a
file. owmr.pil is the guest's side.
"""

import contextlib
import json
import os
import signal
import subprocess

from .errors import OwmrError

# Serial ports for MCUs; the guest's console is ttyS0, so port K is ttyS(K+1).
PORTS = 1
# The guest's run share, where the requests are written.
GUEST_DIR = "/run/owmr/mcu"


def guest_tty(port):
    return f"/dev/ttyS{port + 1}"


def socket_path(rundir, port):
    return os.path.join(rundir, f"mcu{port}.sock")


def qemu_args(rundir, ports=PORTS):
    """The guest emulator's options for the MCU ports: one 16550 UART each, on a listening
    Unix socket that an MCU's emulator connects to (and may leave and rejoin)."""
    args = []
    for k in range(ports):
        args += ["-chardev", f"socket,id=mcu{k},path={socket_path(rundir, k)},server=on,wait=off",
                 "-device", f"isa-serial,chardev=mcu{k},index={k + 1}"]
    return args


def publish(path, data):
    """Writes DATA (bytes) to PATH by an atomic rename."""
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


class Service:
    """The runner's side: polls the run share for requests, runs the emulators."""

    def __init__(self, rundir, ports=PORTS):
        self.rundir = rundir
        self.dir = os.path.join(rundir, "mcu")
        self.ports = ports
        self.procs = {}
        os.makedirs(self.dir, exist_ok=True)

    def _file(self, port, ext):
        return os.path.join(self.dir, f"{port}.{ext}")

    def poll(self):
        for k in range(self.ports):
            proc = self.procs.get(k)
            if os.path.exists(self._file(k, "stop")):
                os.remove(self._file(k, "stop"))
                self._stop(k)
            elif proc is not None and proc.poll() is not None:
                self._ended(k)
            if os.path.exists(self._file(k, "req")):
                self._start(k)

    def _start(self, k):
        req = self._file(k, "req")
        try:
            with open(req) as f:
                doc = json.load(f)
            os.remove(req)
            if k in self.procs:
                raise OwmrError(f"an MCU already runs on {guest_tty(k)}")
            argv = self._argv(k, doc)
            with open(self._file(k, "log"), "wb") as log:
                proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                                        start_new_session=True)
        except Exception as exc:  # noqa: BLE001 - every request gets an answer; the runner goes on
            with contextlib.suppress(OSError):
                os.remove(req)
            publish(self._file(k, "failed"), str(exc).encode())
            return
        self.procs[k] = proc
        publish(self._file(k, "started"), f"{proc.pid}\n".encode())

    def _argv(self, k, doc):
        from . import mcu

        elf = doc["elf"]
        config = os.path.join(self.dir, os.path.basename(doc["config"]))
        if not os.path.isabs(elf):
            raise OwmrError(f"the image path must be absolute, not {elf!r}")
        mcu.require_qemu()
        mcu.require_elf(elf)
        return mcu.qemu_argv(elf, config, f"socket,path={socket_path(self.rundir, k)}")

    def _ended(self, k):
        proc = self.procs.pop(k)
        publish(self._file(k, "stopped"), f"{proc.returncode}\n".encode())

    def _stop(self, k):
        proc = self.procs.get(k)
        if proc is None:
            return
        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        self._ended(k)

    def close(self):
        for k in list(self.procs):
            self._stop(k)
