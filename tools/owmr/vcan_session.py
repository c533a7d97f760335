"""``owmr vcan up/exec/shell/down/status``: a bus session you come back to.

``owmr vcan -- CMD`` makes a bus for one command. A session makes one that
stays: ``up`` starts it and returns, then any terminal runs commands on it
with ``exec`` (several at once) or opens a ``shell``, and ``down`` ends it.

Natively (a kernel with SocketCAN where we may create interfaces) a session
is just its vcan interfaces and a record of them; ``exec`` runs the command
right here with the channel variables set. Elsewhere it is a QEMU guest kept
up by a daemon (owmr.vcan_session_daemon) that survives the terminal: the
guest runs the exec agent (owmr.vcan_agent), and the daemon relays each
client's frames to it over a Unix socket that only the session's owner can
open. The guest's root is the host's, read-only, with the project folder,
the --writable folders and the host's /tmp writable and uncached, so a file
edited on the host is what the guest reads.

Each session is a folder under $OWMR_VCAN_SESSIONS, else
$XDG_RUNTIME_DIR/owmr/vcan, else the cache folder: ``session.json`` (name,
path, channels, daemon pid, start time, state), ``sock`` and ``daemon.log``.
This module is the client and stays light (no subprocess for ``exec``'s
guest path, nothing beyond the standard library), because ``exec`` is on
the command path of every tool run on the bus.
"""

import argparse
import json
import os
import re
import selectors
import signal
import socket
import sys
import time

from . import vcan_agent as wire
from .errors import OwmrError, UsageError

DEFAULT_NAME = "default"
# How long `up` waits for a guest to boot (it is usually ready in 10-20 s).
BOOT_LIMIT_S = float(os.environ.get("OWMR_VCAN_BOOT_LIMIT", "300"))
# How long `down` waits for the guest to stop its commands and power off.
DOWN_LIMIT_S = 40.0
# A client that loses its session ends with this status, as ssh does.
LOST_STATUS = 255


class SessionLost(OwmrError):
    exit_code = LOST_STATUS


def sessions_dir():
    if os.environ.get("OWMR_VCAN_SESSIONS"):
        return os.path.abspath(os.environ["OWMR_VCAN_SESSIONS"])
    if os.environ.get("XDG_RUNTIME_DIR"):
        return os.path.join(os.environ["XDG_RUNTIME_DIR"], "owmr", "vcan")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "owmr", "vcan-sessions")


def session_dir(name):
    return os.path.join(sessions_dir(), name)


def _name(text):
    if not re.fullmatch(r"[A-Za-z0-9_.-]{1,32}", text) or text in (".", ".."):
        raise argparse.ArgumentTypeError(f"not a usable session name (letters, digits, _ . -): {text!r}")
    return text


# ---- the record -----------------------------------------------------------------


def read_record(name):
    try:
        with open(os.path.join(session_dir(name), "session.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def write_record(directory, record):
    tmp = os.path.join(directory, f"session.json.{os.getpid()}")
    with open(tmp, "w") as f:
        json.dump(record, f, indent=1)
    os.replace(tmp, os.path.join(directory, "session.json"))


def process_start(pid):
    """The start time of process PID in clock ticks (/proc), or None when it does not run."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rpartition(")")[2].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def liveness(record):
    """(alive, why not) for a session record."""
    if record["path"] == "native":
        gone = [c for c in record["channels"] if not os.path.exists(f"/sys/class/net/{c}")]
        return (False, f"interface {gone[0]} is gone") if gone else (True, "")
    if record.get("state") == "dead":
        return False, (record.get("reason") or "the guest stopped").splitlines()[0]
    start = process_start(record["pid"])
    if start is None or start != record.get("pid_start"):
        return False, "its daemon is not running (killed?)"
    return True, ""


def all_records():
    try:
        names = sorted(os.listdir(sessions_dir()))
    except OSError:
        return []
    return [r for r in (read_record(n) for n in names) if r]


def require(name):
    """The live session NAME's record, or a clear error."""
    record = read_record(name)
    if record is None:
        raise OwmrError(f"no bus session '{name}' (start one with `owmr vcan up`)")
    deadline = time.monotonic() + BOOT_LIMIT_S
    while True:
        alive, why = liveness(record)
        if not alive:
            raise OwmrError(f"the bus session '{name}' is dead: {why}; `owmr vcan down --name {name}` cleans it up")
        if record.get("state") == "ready":
            return record
        if time.monotonic() > deadline:
            raise OwmrError(f"the bus session '{name}' is still starting after {BOOT_LIMIT_S:g} s")
        # Another terminal's `owmr vcan up` is still booting it.
        time.sleep(0.1)
        record = read_record(name) or record


def channel_env(record):
    channels = record["channels"]
    return dict(os.environ, OWMR_CAN_CHANNELS=",".join(channels), OWMR_CAN_CHANNEL=channels[0],
                OWMR_VCAN=record["path"])


# ---- exec and shell: the client ---------------------------------------------------


def _read_frames(buf):
    """Splits BUF into complete client frames; returns (frames, rest)."""
    frames = []
    size = wire.CLIENT_HEADER.size
    while len(buf) >= size:
        kind, n = wire.CLIENT_HEADER.unpack_from(buf)
        if len(buf) < size + n:
            break
        frames.append((kind, buf[size:size + n]))
        buf = buf[size + n:]
    return frames, buf


def _frame(kind, payload=b""):
    return wire.CLIENT_HEADER.pack(kind, len(payload)) + payload


def _winsize():
    try:
        size = os.get_terminal_size(0 if os.isatty(0) else 1)
        return [size.lines, size.columns]
    except OSError:
        return None


def _stdin_usable(no_stdin):
    """Whether to forward our stdin: not when asked not to, nor from a terminal
    that belongs to another process group (a background job would be stopped)."""
    if no_stdin:
        return False
    try:
        os.fstat(0)
    except OSError:
        return False
    if os.isatty(0):
        try:
            return os.tcgetpgrp(0) == os.getpgrp()
        except OSError:
            return False
    return True


def remote(record, argv, tty, no_stdin=False):
    """Runs ARGV in the session's guest; returns its exit status."""
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.connect(os.path.join(session_dir(record["name"]), "sock"))
    except OSError as exc:
        raise OwmrError(f"cannot reach the bus session '{record['name']}': {exc.strerror}")
    umask = os.umask(0)
    os.umask(umask)
    request = {"argv": argv, "env": channel_env(record), "cwd": os.getcwd(), "tty": tty,
               "winsize": _winsize(), "umask": umask}
    sock.sendall(_frame(wire.OPEN, json.dumps(request).encode()))
    saved_tty = None
    if tty and os.isatty(0):
        import termios
        import tty as ttymod
        saved_tty = termios.tcgetattr(0)
        ttymod.setraw(0)
    try:
        return _relay(sock, _stdin_usable(no_stdin), record["name"])
    finally:
        if saved_tty is not None:
            import termios
            termios.tcsetattr(0, termios.TCSADRAIN, saved_tty)
        sock.close()


def _relay(sock, use_stdin, name):
    sel = selectors.DefaultSelector()
    sel.register(sock, selectors.EVENT_READ)
    if use_stdin:
        try:
            sel.register(0, selectors.EVENT_READ)
        except PermissionError:
            # A regular file (or /dev/null) cannot be polled, and never blocks: send it all now.
            while data := os.read(0, wire.CHUNK):
                sock.sendall(_frame(wire.STDIN, data))
            use_stdin = False
    if not use_stdin:
        sock.sendall(_frame(wire.EOF))
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_w, False)
    sel.register(wake_r, selectors.EVENT_READ)
    caught = []
    relayed = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT, signal.SIGWINCH)
    old_wakeup = signal.set_wakeup_fd(wake_w)
    old = {s: signal.signal(s, lambda n, _f: caught.append(n)) for s in relayed}
    buf = b""
    try:
        while True:
            for key, _ in sel.select():
                if key.fd == wake_r:
                    os.read(wake_r, 512)
                elif key.fd == 0:
                    data = os.read(0, wire.CHUNK)
                    sock.sendall(_frame(wire.STDIN, data) if data else _frame(wire.EOF))
                    if not data:
                        sel.unregister(0)
                else:
                    data = sock.recv(65536)
                    if not data:
                        raise SessionLost(f"the bus session '{name}' ended while the command ran")
                    frames, buf = _read_frames(buf + data)
                    for kind, payload in frames:
                        if kind == wire.EXIT:
                            return int(payload)
                        _write_all(1 if kind == wire.OUT else 2, payload)
            while caught:
                n = caught.pop(0)
                if n == signal.SIGWINCH:
                    size = _winsize()
                    if size:
                        sock.sendall(_frame(wire.WINCH, f"{size[0]} {size[1]}".encode()))
                else:
                    sock.sendall(_frame(wire.SIGNAL, str(int(n)).encode()))
    except BrokenPipeError:
        raise SessionLost(f"the bus session '{name}' ended while the command ran")
    finally:
        signal.set_wakeup_fd(old_wakeup)
        for s, h in old.items():
            signal.signal(s, h)
        os.close(wake_r)
        os.close(wake_w)
        sel.close()


def _write_all(fd, data):
    while data:
        try:
            data = data[os.write(fd, data):]
        except BrokenPipeError:
            return


def run_here(record, argv):
    """Native: the command runs right here, with the channel variables set; returns its status."""
    try:
        os.execvpe(argv[0], argv, channel_env(record))
    except FileNotFoundError:
        print(f"owmr vcan: {argv[0]}: command not found", file=sys.stderr)
        return 127
    except PermissionError:
        print(f"owmr vcan: {argv[0]}: permission denied", file=sys.stderr)
        return 126


def cmd_exec(args):
    argv = list(args.command)
    if argv and argv[0] == "--":
        argv = argv[1:]
    if not argv:
        raise UsageError("missing COMMAND: owmr vcan exec [--name NAME] -- COMMAND [ARGS...]")
    record = require(args.name)
    if record["path"] == "native":
        return run_here(record, argv)
    return remote(record, argv, tty=False, no_stdin=args.no_stdin)


def cmd_shell(args):
    record = require(args.name)
    argv = list(args.command)
    if argv and argv[0] == "--":
        argv = argv[1:]
    argv = argv or [os.environ.get("SHELL") or "/bin/sh", "-i"]
    if record["path"] == "native":
        return run_here(record, argv)
    return remote(record, argv, tty=True)


# ---- up, down, status -----------------------------------------------------------


def log(message):
    print(message, file=sys.stderr, flush=True)


def usage_lines(record):
    name = record["name"]
    opt = "" if name == DEFAULT_NAME else f" --name {name}"
    chans = ",".join(record["channels"])
    uses = [(f"owmr vcan exec{opt} -- candump {record['channels'][0]}", "run a command on the bus"),
            (f"owmr vcan shell{opt}", "an interactive shell on the bus"),
            ("owmr vcan status", "list the sessions"),
            (f"owmr vcan down{opt}", "stop it")]
    width = max(len(cmd) for cmd, _ in uses)
    return [f"bus session '{name}' up ({record['path']}): channels {chans}"] + [
        f"  {cmd.ljust(width)}   {what}" for cmd, what in uses]


def cmd_up(args):
    from . import vcan

    name = args.name
    old = read_record(name)
    if old is not None:
        alive, why = liveness(old)
        if alive:
            raise OwmrError(f"the bus session '{name}' already runs ({old['path']}, channels "
                            f"{','.join(old['channels'])}); stop it with `owmr vcan down --name {name}`")
        log(f"owmr vcan: cleaning up the dead session '{name}' ({why})")
        stop(old)
    path, reason = vcan.choose_path(args.mode, [], args.buses)
    cwd = os.getcwd()
    directory = session_dir(name)
    os.makedirs(sessions_dir(), exist_ok=True)
    try:
        os.mkdir(directory, 0o700)
    except FileExistsError:
        raise OwmrError(f"the bus session '{name}' is being started by another `owmr vcan up`")
    try:
        if path == "native":
            record = _up_native(name, args.buses, directory)
        else:
            writable = vcan.merge_writable([vcan.project_folder(cwd), "/tmp"] + args.writable)
            record = _up_guest(name, args.buses, writable, directory)
    except BaseException:
        import shutil
        shutil.rmtree(directory, ignore_errors=True)
        raise
    log(f"owmr vcan: {reason}")
    print("\n".join(usage_lines(record)))
    return 0


def _up_native(name, buses, directory):
    from . import vcan_native

    for _attempt in range(8):
        channels = [vcan_native.unique_name(i) for i in range(buses)]
        try:
            vcan_native.create_interfaces(channels)
            break
        except FileExistsError:
            continue
    else:
        raise OwmrError("cannot find free interface names")
    record = {"name": name, "path": "native", "channels": channels, "pid": None, "started": time.time(),
              "state": "ready"}
    write_record(directory, record)
    return record


def _up_guest(name, buses, writable, directory):
    import subprocess

    from . import vcan, vcan_guest

    for d in writable:
        if not os.path.isdir(d):
            raise UsageError(f"--writable {d}: no such directory")
    vcan_guest.prepare(log)
    record = {"name": name, "path": "guest", "channels": vcan.guest_channels([], buses), "pid": None,
              "started": time.time(), "state": "starting", "writable": writable}
    write_record(directory, record)
    package_root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [package_root, os.environ.get("PYTHONPATH")])))
    with open(os.path.join(directory, "daemon.log"), "wb") as out:
        daemon = subprocess.Popen([sys.executable, "-m", "owmr.vcan_session_daemon", directory],
                                  stdin=subprocess.DEVNULL, stdout=out, stderr=out, cwd="/", env=env,
                                  start_new_session=True)
    log(f"owmr vcan: booting the session's guest (daemon pid {daemon.pid}); log in {directory}/daemon.log")
    deadline = time.monotonic() + BOOT_LIMIT_S
    while True:
        record = read_record(name) or record
        if record.get("state") == "ready":
            return record
        if record.get("state") == "dead" or daemon.poll() is not None:
            daemon.wait()
            raise OwmrError(f"the session's guest did not come up: {record.get('reason') or _tail(directory)}")
        if time.monotonic() > deadline:
            daemon.terminate()
            raise OwmrError(f"the session's guest was not ready within {BOOT_LIMIT_S:g} s; stopped it\n"
                            + _tail(directory))
        time.sleep(0.1)


def _tail(directory, lines=20):
    try:
        with open(os.path.join(directory, "daemon.log"), errors="replace") as f:
            return "".join(f.readlines()[-lines:]).rstrip()
    except OSError:
        return ""


def stop(record):
    """Stops the session of RECORD (alive or not) and removes its folder."""
    import shutil

    directory = session_dir(record["name"])
    if record["path"] == "native":
        from . import vcan_native
        vcan_native.delete_interfaces([c for c in record["channels"] if os.path.exists(f"/sys/class/net/{c}")])
    elif process_start(record["pid"]) == record.get("pid_start") and record.get("pid"):
        with open(os.path.join(directory, "stop"), "w"):
            pass
        os.kill(record["pid"], signal.SIGTERM)
        deadline = time.monotonic() + DOWN_LIMIT_S
        while process_start(record["pid"]) == record["pid_start"] and time.monotonic() < deadline:
            time.sleep(0.1)
        if process_start(record["pid"]) == record["pid_start"]:
            # Its QEMU dies with it (PR_SET_PDEATHSIG).
            os.kill(record["pid"], signal.SIGKILL)
    shutil.rmtree(directory, ignore_errors=True)


def cmd_down(args):
    records = all_records() if args.all else [read_record(args.name)]
    if not args.all and records[0] is None:
        raise OwmrError(f"no bus session '{args.name}' (start one with `owmr vcan up`)")
    if not records:
        print("no bus sessions")
    for record in records:
        alive, why = liveness(record)
        stop(record)
        print(f"bus session '{record['name']}' " + ("stopped" if alive else f"was dead ({why}); cleaned up"))
    return 0


def _uptime(seconds):
    seconds = int(seconds)
    h, rest = divmod(seconds, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}"


def cmd_status(args):
    records = all_records()
    if not records:
        print("no bus sessions (start one with `owmr vcan up`)")
        return 0
    rows = [("NAME", "PATH", "CHANNELS", "PID", "UPTIME", "STATE")]
    for r in records:
        alive, why = liveness(r)
        state = r.get("state", "?") if alive else f"dead: {why}"
        rows.append((r["name"], r["path"], ",".join(r["channels"]), str(r.get("pid") or "-"),
                     _uptime(time.time() - r["started"]), state))
    widths = [max(len(row[i]) for row in rows) for i in range(5)]
    for row in rows:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)) + "  " + row[5])
    return 0


# ---- the command line -------------------------------------------------------------


def build_parser(verb):
    from . import vcan

    parser = argparse.ArgumentParser(prog=f"owmr vcan {verb}", description=DESCRIPTIONS[verb])
    if verb != "status":
        parser.add_argument("--name", type=_name, default=DEFAULT_NAME, help="the session (default: default)")
    if verb == "up":
        parser.add_argument("--buses", type=vcan._bus_count, default=1, metavar="N",
                            help=f"number of CAN interfaces, 1..{vcan.MAX_BUSES} (default 1)")
        parser.add_argument("--writable", action="append", default=[], metavar="DIR",
                            help="guest only: another folder mounted read-write at its own path, besides "
                                 "the project folder and /tmp; repeatable")
        vcan.add_mode_argument(parser)
    if verb == "down":
        parser.add_argument("--all", action="store_true", help="stop every session")
    if verb == "exec":
        parser.add_argument("-n", "--no-stdin", action="store_true",
                            help="give the command no input (end of file at once)")
    if verb in ("exec", "shell"):
        parser.add_argument("command", nargs=argparse.REMAINDER, metavar="-- COMMAND [ARGS...]",
                            help="the command (shell: default $SHELL -i)")
    return parser


DESCRIPTIONS = {
    "up": "Start a bus session and return: vcan interfaces natively, else a QEMU guest that stays up.",
    "exec": "Run COMMAND on a bus session, from any terminal; exits with its status.",
    "shell": "An interactive shell (or COMMAND) with a terminal on a bus session.",
    "down": "Stop a bus session (also one whose guest died).",
    "status": "List the bus sessions: name, path, channels, daemon pid, uptime, state.",
}
HANDLERS = {"up": cmd_up, "exec": cmd_exec, "shell": cmd_shell, "down": cmd_down, "status": cmd_status}


def main(verb, argv):
    args = build_parser(verb).parse_args(argv)
    return HANDLERS[verb](args)
