"""Child processes that end with their parent: no orphans, whatever happens.

Every child gets PR_SET_PDEATHSIG=SIGTERM, so it is signalled even if the
parent is killed outright, and ProcessGroup.close() (also on an exception or
Ctrl-C) sends SIGTERM, waits, then SIGKILL.
"""

import ctypes
import os
import signal
import subprocess
import time

from .errors import OwmrError

_PR_SET_PDEATHSIG = 1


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

    def check_alive(self, *names):
        """Raises OwmrError naming a listed process that has exited, with its log tail."""
        for name in names or self.procs:
            proc, _ = self.procs[name]
            status = proc.poll()
            if status is not None:
                raise OwmrError(f"{name} exited with status {status}:\n{self.tail(name)}")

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
