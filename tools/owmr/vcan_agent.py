"""The exec agent of a bus session (``owmr vcan up``): runs commands inside the guest.

A session's guest runs this file as its command, with the host's Python
(the guest's root is the host's, over 9p). It speaks on one virtio-serial
port to the session's daemon on the host, which multiplexes every
``owmr vcan exec``/``shell`` client onto that port: each client is a
channel number, and each frame carries one. A channel starts with OPEN (the
command line, environment, working directory, and whether it wants a
terminal); the agent forks the command in a session of its own, with pipes
or a pseudo-terminal, and relays its output back until it exits.

This file is also the wire protocol's one definition: the daemon and the
client import the frame types and helpers below. It uses the standard
library only, imports nothing of owmr, and runs without site packages, so
it starts quickly in the emulated guest.
"""

import errno
import fcntl
import json
import os
import selectors
import signal
import struct
import sys
import time

# Frame types. Client -> agent: OPEN, STDIN, EOF, SIGNAL, WINCH; the daemon
# adds CLOSE when a client goes away. Agent -> client: OUT, ERR, EXIT; READY
# (channel 0) once the agent listens.
OPEN, STDIN, EOF, SIGNAL, WINCH, OUT, ERR, EXIT, CLOSE, READY = range(1, 11)
# Between a client and the daemon: type and length. Between the daemon and
# the agent: channel, type and length.
CLIENT_HEADER = struct.Struct(">BI")
AGENT_HEADER = struct.Struct(">IBI")
CHUNK = 32768
# After the command exits, how long its output may still come from
# background processes holding the same pipes before the exit is reported
# (the rest goes nowhere: those processes live on, like after an ssh
# session's command).
DRAIN_S = 0.2
# How long the commands get between SIGTERM and SIGKILL when the session stops.
STOP_GRACE_S = 3.0
PR_SET_CHILD_SUBREAPER = 36
TIOCSCTTY = 0x540E
TIOCSWINSZ = 0x5414


def winsize_bytes(rows, cols):
    return struct.pack("HHHH", rows, cols, 0, 0)


def status_of(wait_status):
    """An exit status as a shell gives it: 128+n after signal n."""
    code = os.waitstatus_to_exitcode(wait_status)
    return 128 - code if code < 0 else code


def write_all(fd, data):
    """Writes all of DATA to the blocking descriptor FD."""
    while data:
        data = data[os.write(fd, data):]


class Channel:
    """One command and the descriptors it talks through."""

    def __init__(self, pid, stdin_fd, out_fds, tty):
        self.pid = pid
        self.stdin_fd = stdin_fd
        self.out_fds = out_fds  # fd -> OUT or ERR
        self.tty = tty
        self.status = None
        self.exited_at = None
        self.orphaned = False  # its client went away
        self.pending = b""  # input the command has not read yet
        self.eof_pending = False  # the client's stdin ended after PENDING


def _child(req, stdin_r, out_w, err_w, slave):
    """In the forked child: becomes the command or exits 126/127."""
    try:
        os.setsid()
        if slave is not None:
            fcntl.ioctl(slave, TIOCSCTTY, 0)
            for fd in (0, 1, 2):
                os.dup2(slave, fd)
        else:
            os.dup2(stdin_r, 0)
            os.dup2(out_w, 1)
            os.dup2(err_w, 2)
        os.closerange(3, 65536)
        for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGCHLD, signal.SIGPIPE):
            signal.signal(s, signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_SETMASK, [])
        os.umask(req.get("umask", 0o022))
        argv = req["argv"]
        try:
            os.chdir(req["cwd"])
        except OSError as exc:
            os.write(2, f"owmr vcan: cannot enter {req['cwd']}: {exc.strerror}\n".encode())
            os._exit(126)
        try:
            os.execvpe(argv[0], argv, req["env"])
        except OSError as exc:
            code = 127 if exc.errno == errno.ENOENT else 126
            what = "command not found" if code == 127 else exc.strerror
            os.write(2, f"owmr vcan: {argv[0]}: {what}\n".encode())
            os._exit(code)
    finally:
        os._exit(126)


class Agent:
    def __init__(self, port_path):
        self.port = os.open(port_path, os.O_RDWR)
        self.sel = selectors.DefaultSelector()
        self.channels = {}
        self.by_fd = {}  # output fd -> channel number
        self.by_pid = {}
        self.by_in = {}  # stdin fd with pending input -> channel number
        self.buf = b""
        self.stopping = False

    def send(self, chan, kind, payload=b""):
        write_all(self.port, AGENT_HEADER.pack(chan, kind, len(payload)) + payload)

    def open(self, chan, req):
        slave = stdin_r = out_w = err_w = None
        if req.get("tty"):
            master, slave = os.openpty()
            rows, cols = req.get("winsize") or (24, 80)
            fcntl.ioctl(master, TIOCSWINSZ, winsize_bytes(rows, cols))
            stdin_fd, outs = master, {master: OUT}
        else:
            stdin_r, stdin_fd = os.pipe()
            out_r, out_w = os.pipe()
            err_r, err_w = os.pipe()
            outs = {out_r: OUT, err_r: ERR}
        pid = os.fork()
        if pid == 0:
            _child(req, stdin_r, out_w, err_w, slave)
        for fd in (slave, stdin_r, out_w, err_w):
            if fd is not None:
                os.close(fd)
        ch = Channel(pid, stdin_fd, outs, bool(req.get("tty")))
        self.channels[chan] = ch
        self.by_pid[pid] = chan
        os.set_blocking(stdin_fd, False)
        for fd in outs:
            os.set_blocking(fd, False)
            self.by_fd[fd] = chan
            self._update(fd)

    def _update(self, fd):
        """(Re)registers FD for what it is waiting for: output to read, input to write."""
        events = (selectors.EVENT_READ if fd in self.by_fd else 0) | (selectors.EVENT_WRITE if fd in self.by_in else 0)
        try:
            key = self.sel.get_key(fd)
        except KeyError:
            key = None
        if key is None and events:
            self.sel.register(fd, events)
        elif key is not None and not events:
            self.sel.unregister(fd)
        elif key is not None and key.events != events:
            self.sel.modify(fd, events)

    def write_input(self, chan):
        ch = self.channels[chan]
        fd = ch.stdin_fd
        try:
            while ch.pending:
                ch.pending = ch.pending[os.write(fd, ch.pending):]
        except BlockingIOError:
            self.by_in[fd] = chan
        except OSError:
            ch.pending = b""
            self._close_stdin(ch)
            return
        else:
            self.by_in.pop(fd, None)
            if ch.eof_pending:
                ch.eof_pending = False
                self._eof(ch)
        self._update(fd)

    def on_frame(self, chan, kind, payload):
        if kind == OPEN:
            try:
                self.open(chan, json.loads(payload))
            except (OSError, ValueError, KeyError, TypeError) as exc:
                # The command cannot start (no descriptors, no memory, a bad request): its client hears why.
                self.send(chan, ERR, f"owmr vcan: cannot start the command: {exc}\n".encode())
                self.send(chan, EXIT, b"126")
            return
        ch = self.channels.get(chan)
        if ch is None:
            return
        if kind == STDIN and ch.stdin_fd is not None:
            ch.pending += payload
            self.write_input(chan)
        elif kind == EOF and ch.stdin_fd is not None:
            if ch.pending:
                ch.eof_pending = True
            else:
                self._eof(ch)
        elif kind == SIGNAL:
            with _suppress():
                os.killpg(ch.pid, int(payload))
        elif kind == WINCH and ch.tty:
            rows, cols = (int(v) for v in payload.split())
            with _suppress():
                fcntl.ioctl(ch.stdin_fd, TIOCSWINSZ, winsize_bytes(rows, cols))
        elif kind == CLOSE:
            ch.orphaned = True
            if ch.status is None:
                with _suppress():
                    os.killpg(ch.pid, signal.SIGHUP)
            else:
                self._finish(chan)

    def _eof(self, ch):
        if ch.tty:  # a terminal's end of input: ^D at the start of a line
            with _suppress():
                os.write(ch.stdin_fd, b"\x04")
        else:
            self._close_stdin(ch)

    def _close_stdin(self, ch):
        if ch.stdin_fd is not None and not ch.tty:
            self.by_in.pop(ch.stdin_fd, None)
            self._update(ch.stdin_fd)
            with _suppress():
                os.close(ch.stdin_fd)
            ch.stdin_fd = None

    def read_output(self, fd):
        chan = self.by_fd[fd]
        ch = self.channels[chan]
        try:
            data = os.read(fd, CHUNK)
        except BlockingIOError:
            return
        except OSError:  # EIO: a pty whose last user closed it
            data = b""
        if not data:
            self._drop_fd(fd)
        elif not ch.orphaned:
            self.send(chan, ch.out_fds[fd], data)

    def _drop_fd(self, fd):
        chan = self.by_fd.pop(fd)
        ch = self.channels[chan]
        del ch.out_fds[fd]
        if ch.tty:
            self.by_in.pop(fd, None)
            ch.stdin_fd = None
        self._update(fd)
        os.close(fd)

    def reap(self):
        while True:
            try:
                pid, wstatus = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                return
            if pid == 0:
                return
            chan = self.by_pid.pop(pid, None)
            if chan is not None:
                ch = self.channels[chan]
                ch.status = status_of(wstatus)
                ch.exited_at = time.monotonic()

    def _finish(self, chan):
        ch = self.channels.pop(chan)
        for fd in list(ch.out_fds):
            self.by_fd.pop(fd, None)
            self.by_in.pop(fd, None)
            self._update(fd)
            os.close(fd)
        if ch.stdin_fd is not None and not ch.tty:
            self.by_in.pop(ch.stdin_fd, None)
            self._update(ch.stdin_fd)
            with _suppress():
                os.close(ch.stdin_fd)
        if not ch.orphaned:
            self.send(chan, EXIT, str(ch.status).encode())

    def finish_exited(self):
        now = time.monotonic()
        for chan, ch in list(self.channels.items()):
            if ch.status is not None and (not ch.out_fds or now - ch.exited_at >= DRAIN_S):
                for fd in list(ch.out_fds):
                    self.read_output(fd)
                self._finish(chan)

    def stop_all(self):
        """Ends every command: SIGTERM to their process groups, SIGKILL after a grace."""
        pids = list(self.by_pid)
        for sig, wait in ((signal.SIGTERM, STOP_GRACE_S), (signal.SIGKILL, 1.0)):
            for pid in pids:
                with _suppress():
                    os.killpg(pid, sig)
            end = time.monotonic() + wait
            while self.by_pid and time.monotonic() < end:
                time.sleep(0.05)
                self.reap()
            pids = list(self.by_pid)
            if not pids:
                return

    def run(self):
        wake_r, wake_w = os.pipe()
        for fd in (wake_r, wake_w):
            os.set_blocking(fd, False)
        signal.set_wakeup_fd(wake_w)
        signal.signal(signal.SIGCHLD, lambda *_: None)
        for s in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(s, self._stop)
        with _suppress():
            import ctypes
            ctypes.CDLL(None).prctl(PR_SET_CHILD_SUBREAPER, 1)
        self.sel.register(wake_r, selectors.EVENT_READ)
        self.sel.register(self.port, selectors.EVENT_READ)
        self.send(0, READY)
        while not self.stopping:
            timeout = DRAIN_S / 2 if any(c.status is not None for c in self.channels.values()) else None
            for key, events in self.sel.select(timeout):
                fd = key.fd
                if fd == wake_r:
                    with _suppress():
                        os.read(wake_r, 512)
                elif fd == self.port:
                    data = os.read(self.port, 65536)
                    if not data:
                        time.sleep(0.05)  # the host side is not (or no longer) connected
                        continue
                    self._frames(data)
                else:
                    if events & selectors.EVENT_WRITE and fd in self.by_in:
                        self.write_input(self.by_in[fd])
                    if events & selectors.EVENT_READ and fd in self.by_fd:
                        self.read_output(fd)
            self.reap()
            self.finish_exited()
        self.stop_all()

    def _frames(self, data):
        self.buf += data
        size = AGENT_HEADER.size
        while len(self.buf) >= size:
            chan, kind, n = AGENT_HEADER.unpack_from(self.buf)
            if len(self.buf) < size + n:
                return
            payload = self.buf[size:size + n]
            self.buf = self.buf[size + n:]
            self.on_frame(chan, kind, payload)

    def _stop(self, *_):
        self.stopping = True


class _suppress:
    """contextlib.suppress(OSError) without importing contextlib."""

    def __enter__(self):
        return self

    def __exit__(self, kind, _value, _tb):
        return kind is not None and issubclass(kind, OSError)


def main(argv):
    if len(argv) != 2:
        print("usage: vcan_agent.py PORT_DEVICE", file=sys.stderr)
        return 2
    Agent(argv[1]).run()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
