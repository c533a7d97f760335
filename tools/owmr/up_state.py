"""The state of a bring-up: what ``owmr up`` started, and how ``owmr ps`` and ``owmr down`` find it.

Everything lives in one folder (default out/up/ of the project, ``--dir`` or
``OWMR_UP_DIR`` elsewhere): state.json, one log per process (NAME.log), the
plant's LCM log, the supervisor's own log (up.log) and, for each process that
has ended, NAME.exit with its exit status.

The processes are not children of the command that asks about them, so a
pid alone says little: a pid is taken to be the recorded process only while
/proc/PID/stat has the start time (clock ticks since boot) noted when it was
started, so a pid the kernel reused is never signalled. The state also
records the kernel's boot id: a state written on another kernel (the guest of
a bus session that is gone, the host seen from a guest, a reboot) names no
process of this one and counts as stale.
"""

import json
import os
import signal
import time

from . import paths
from .errors import OwmrError

STATE = "state.json"
SUPERVISOR_LOG = "up.log"
# How long `owmr down` waits after SIGTERM before it sends SIGKILL.
GRACE_S = 5.0
# How long the supervisor has to write the exit statuses once its nodes have ended.
SUPERVISOR_GRACE_S = 3.0


def default_dir():
    """out/up/ of the project (where every `owmr up`, `ps` and `down` of a checkout meet), or
    $OWMR_UP_DIR."""
    return os.environ.get("OWMR_UP_DIR") or os.path.join(paths.ROOT, "out", "up")


def add_dir_argument(parser):
    """The --dir option of owmr up, ps and down."""
    parser.add_argument("--dir", default=None, metavar="DIR",
                        help="the bring-up's folder: state, logs (default out/up/ of the project, or $OWMR_UP_DIR)")


def boot_id():
    """This kernel's boot id: differs between the host, each guest and each boot."""
    try:
        with open("/proc/sys/kernel/random/boot_id") as f:
            return f.read().strip()
    except OSError:
        return ""


def start_ticks(pid):
    """The start time of process pid (clock ticks after boot, /proc/PID/stat field 22), or None
    when no such process runs (a zombie counts as ended)."""
    try:
        with open(f"/proc/{int(pid)}/stat") as f:
            stat = f.read()
    except (OSError, ValueError):
        return None
    fields = stat[stat.rfind(")") + 2:].split()  # fields from 3 (state) on; comm may hold spaces
    if len(fields) < 20 or fields[0] in ("Z", "X"):
        return None
    return int(fields[19])


def describe_status(status):
    """An exit status as words: returncode semantics (negative: killed by that signal)."""
    if status is None:
        return "exit status unknown"
    if status < 0:
        try:
            return f"killed by {signal.Signals(-status).name}"
        except ValueError:
            return f"killed by signal {-status}"
    return f"exited with status {status}"


class State:
    """One bring-up's state folder."""

    def __init__(self, folder):
        self.dir = folder
        self.path = os.path.join(folder, STATE)

    # ---- the record ----
    def load(self):
        """The recorded state (a dict), or None if nothing was brought up here."""
        try:
            with open(self.path) as f:
                doc = json.load(f)
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as exc:
            raise OwmrError(f"{self.path}: unreadable bring-up state ({exc}); remove it if nothing runs") from exc
        if not isinstance(doc, dict) or not isinstance(doc.get("processes"), list):
            raise OwmrError(f"{self.path}: not a bring-up state; remove it if nothing runs")
        return doc

    def save(self, doc):
        tmp = self.path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=2)
        os.replace(tmp, self.path)

    def claim(self, doc):
        """Writes a new state only if there is none (O_EXCL): two `owmr up` at once cannot both
        start; False if a state exists."""
        os.makedirs(self.dir, exist_ok=True)
        try:
            fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            return False
        with os.fdopen(fd, "w") as f:
            json.dump(doc, f, indent=2)
        return True

    def remove(self):
        """Removes the state and the exit files (the logs stay for reading)."""
        for name in os.listdir(self.dir) if os.path.isdir(self.dir) else ():
            if name == STATE or name.endswith(".exit") or name == STATE + ".tmp":
                os.remove(os.path.join(self.dir, name))

    def remove_files(self, names):
        """Removes files of an earlier bring-up from the folder (logs a new one rewrites)."""
        for name in names:
            try:
                os.remove(os.path.join(self.dir, name))
            except FileNotFoundError:
                pass

    # ---- the processes ----
    @staticmethod
    def foreign(doc):
        """True when doc was written on another kernel: none of its pids is one of ours."""
        return doc.get("boot_id") != boot_id()

    @staticmethod
    def alive(entry):
        """Whether the recorded process (a dict with pid and start_ticks) still runs."""
        ticks = start_ticks(entry["pid"]) if entry.get("pid") is not None else None
        return ticks is not None and ticks == entry.get("start_ticks")

    def exit_status(self, name):
        """(status, time) from NAME.exit, written by the supervisor when the process ended, or
        (None, None)."""
        try:
            with open(os.path.join(self.dir, f"{name}.exit")) as f:
                doc = json.load(f)
            return doc["status"], doc["t"]
        except (OSError, ValueError, KeyError, TypeError):
            return None, None

    def write_exit(self, name, status):
        with open(os.path.join(self.dir, f"{name}.exit"), "w") as f:
            json.dump({"status": status, "t": time.time()}, f)

    def log_path(self, name):
        return os.path.join(self.dir, f"{name}.log")

    def tail(self, name, lines=8):
        try:
            with open(self.log_path(name), errors="replace") as f:
                return "".join(f.readlines()[-lines:]).rstrip("\n")
        except OSError:
            return ""

    def running(self, doc):
        """The recorded entries (supervisor last) whose process still runs."""
        if self.foreign(doc):
            return []
        entries = list(doc["processes"]) + ([doc["supervisor"]] if doc.get("supervisor") else [])
        return [e for e in entries if self.alive(e)]

    def stop(self, doc, grace=GRACE_S):
        """Stops the recorded processes still running: SIGTERM to the nodes, SIGKILL to those
        still running after grace s; then their supervisor, which ends by itself once it has
        written their exit statuses (SIGTERM, then SIGKILL, if it does not). Returns the names
        of the nodes that needed SIGKILL."""
        live = self.running(doc)
        nodes = [e for e in live if e["name"] != "supervisor"]
        killed = _terminate(nodes, grace)
        _terminate([e for e in live if e["name"] == "supervisor"], SUPERVISOR_GRACE_S, first=None)
        return killed


def _wait_gone(entries, timeout):
    deadline = time.monotonic() + timeout
    while any(State.alive(e) for e in entries) and time.monotonic() < deadline:
        time.sleep(0.05)


def _terminate(entries, grace, first=signal.SIGTERM):
    """first (None: no signal, the processes end by themselves) to entries, SIGKILL to those
    still running after grace s; the names of those killed."""
    for e in entries:
        if first is not None:
            _signal(e, first)
    _wait_gone(entries, grace)
    killed = [e["name"] for e in entries if State.alive(e)]
    for e in entries:
        if State.alive(e):
            _signal(e, signal.SIGKILL)
    _wait_gone(entries, 2.0)
    return killed


def _signal(entry, sig):
    try:
        os.kill(entry["pid"], sig)
    except ProcessLookupError:
        pass
