"""The processes of a run: how the loop's nodes are started, their logs, their end.

``owmr run`` (both kinds of scenario), ``owmr demo`` and the benchmarks start
the firmware node and the plant through here, each logging to NAME.log in
the run's folder. Every child ends with its parent, whatever happens: it gets
PR_SET_PDEATHSIG=SIGTERM, so it is signalled even if the parent is killed
outright, and ProcessGroup.close() (also on an exception or Ctrl-C) sends
SIGTERM, waits, then SIGKILL. A child that fails is reported with the tail
of its log.
"""

import ctypes
import os
import signal
import subprocess
import time

from . import paths
from .errors import OwmrError
from .scenario import PLANT_OPTIONS, steps

_PR_SET_PDEATHSIG = 1


def require_built(*programs, make):
    """OwmrError naming the first program that is not built and the make target that builds it."""
    for prog in programs:
        if not os.access(prog, os.X_OK):
            raise OwmrError(f"{prog} is not built: run `{make}` or `make test`, which build it")


# The firmware's telemetry period in a run, in control steps (owmr-fw --telemetry-every).
TELEMETRY_EVERY = 10


# What runs the firmware node: its Linux build, or its board image on an emulated MCU.
FIRMWARES = ("posix", "pil")


def firmware_options(sc):
    """owmr-fw's options for a scenario (owmr.scenario), but the channel: the Linux build takes
    them on its command line, the emulated MCU as its flash configuration (owmr.mcu)."""
    dt = float(sc["dt_s"])
    return ["--mode", sc["mode"], "--controller", sc["controller"], "--rate", f"{1.0 / dt:g}",
            "--telemetry-every", str(TELEMETRY_EVERY), *sc["firmware_args"]]


def firmware_command(sc, channel, firmware="posix", workdir=None):
    """The firmware node's command line for a scenario on channel: owmr-fw, or with
    firmware="pil" the board image on an emulated STM32F405 joined to channel (owmr.pil;
    its emulator's files go to workdir)."""
    if firmware == "pil":
        from . import pil

        return pil.command(channel, firmware_options(sc), workdir or os.path.join("out", "pil"))
    return [paths.firmware_bin(), "--channel", channel, *firmware_options(sc)]


def require_firmware(firmware):
    """OwmrError when the chosen firmware is not built."""
    if firmware == "pil":
        from . import mcu

        mcu.require_qemu()
        if not os.path.isfile(paths.firmware_slcan_elf()):
            raise OwmrError(f"{paths.firmware_slcan_elf()} is not built: run `make firmware`")
    else:
        require_built(paths.firmware_bin(), make="make demo")


def plant_model_args(sc):
    """The plant's step, steps, noise, start and the scenario's ``plant:`` model keys:
    owmr-world's options, which owmr-sil takes in the same form (one parser of the model
    options, host_sim/world/sim/plant_opts.c), so both runs get the same numbers."""
    model = [a for key, value in sc.get("plant", {}).items() for a in (PLANT_OPTIONS[key], repr(value))]
    return ["--dt", f"{float(sc['dt_s']):g}", "--steps", str(steps(sc)), "--seed", str(int(sc["seed"])),
            "--noise", f"{float(sc['localisation_noise']):g}",
            "--start", ",".join(f"{v:g}" for v in sc["start"]), *model]


def plant_command(sc, channel, log, *extra):
    """The plant's command line for a scenario on channel: it waits for a setpoint, runs the
    scenario's steps and writes its states to the LCM log ``log``; extra goes before the
    scenario's own plant_args."""
    return [paths.world_bin(), "--channel", channel, "--mode", sc["mode"], *plant_model_args(sc),
            "--wait", "setpoint", "--wait-timeout", "60", "--lcm-url", "none", "--log", log,
            # lockstep: the logged firmware state is the one of each step, not of whichever
            # FwStatus happened to arrive first
            *(("--wait-status",) if sc["mode"] == "lockstep" else ()),
            *extra, *sc["plant_args"]]


def _die_with_parent():
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


class ProcessGroup:
    """Starts named child processes, each logging to a file; stops them all on close."""

    def __init__(self, log_dir):
        self.log_dir = log_dir
        self.procs = {}
        os.makedirs(log_dir, exist_ok=True)

    def start(self, name, argv, env=None):
        if not os.path.isfile(argv[0]) and "/" in argv[0]:
            raise OwmrError(f"{name}: {argv[0]} does not exist (run `make` first)")
        log = open(os.path.join(self.log_dir, f"{name}.log"), "w")
        try:
            proc = subprocess.Popen(
                argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                env=env, preexec_fn=_die_with_parent,
            )
        except OSError as exc:
            log.close()
            raise OwmrError(f"{name}: cannot start {argv[0]}: {exc}") from exc
        self.procs[name] = (proc, log)
        return proc

    def log_path(self, name):
        return os.path.join(self.log_dir, f"{name}.log")

    def tail(self, name, lines=15):
        try:
            with open(self.log_path(name)) as f:
                return "".join(f.readlines()[-lines:])
        except OSError:
            return ""

    def failure(self, name, status, *others, why=""):
        """OwmrError: name exited with status (why), its log tail, then the tails of others."""
        msg = f"{name} exited with status {status}{f' ({why})' if why else ''}:\n{self.tail(name)}"
        for other in others:
            msg += f"\n{other} log:\n{self.tail(other)}"
        return OwmrError(msg)

    def check_alive(self, *names):
        """Raises OwmrError naming a listed process that has exited, with its log tail."""
        for name in names or self.procs:
            proc, _ = self.procs[name]
            status = proc.poll()
            if status is not None:
                raise self.failure(name, status)

    def wait_until(self, done, poll, timeout, what, alive=()):
        """Calls poll() until done() is true, while the processes alive (default: all) run;
        OwmrError saying ``no WHAT within TIMEOUT s`` if it is not in time."""
        deadline = time.monotonic() + timeout
        while not done():
            self.check_alive(*alive)
            if time.monotonic() > deadline:
                raise OwmrError(f"no {what} within {timeout:g} s")
            poll()

    def terminate(self, name, grace=10.0):
        """SIGTERM to name; its exit status, or None if it is still running after grace s."""
        proc, _ = self.procs[name]
        if proc.poll() is None:
            proc.terminate()
        return self.wait(name, grace)

    def wait(self, name, timeout):
        proc, _ = self.procs[name]
        try:
            return proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def close(self, grace=3.0):
        for proc, _ in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + grace
        for proc, log in self.procs.values():
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            log.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
