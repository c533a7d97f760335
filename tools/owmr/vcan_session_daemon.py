"""The daemon of a guest bus session: keeps the guest up and relays its clients.

``owmr vcan up`` starts this in a session of its own (it survives the
terminal) with the session's folder as its argument. The main thread runs
the guest as the throwaway runner does (owmr.vcan_guest.run: the cache, the
MCU service, signals, the boot limit), with the exec agent
(owmr.vcan_agent) as its command, one more virtio-serial port for the
agent, and the host's /tmp and the writable folders shared uncached. A
second thread multiplexes the clients: each connection to the folder's
``sock`` becomes a channel on the agent's port, its frames passed on with
the channel number added, the agent's passed back with it removed.

SIGTERM (what ``owmr vcan down`` sends) reaches the agent, which stops its
commands and exits, and the guest powers off. When the guest stops for any
other reason the record says "dead" with the reason, for ``status``.
"""

import contextlib
import os
import selectors
import signal
import socket
import sys
import threading
import traceback

from . import vcan_agent as wire
from . import vcan_guest
from .errors import OwmrError
from .vcan_session import process_start, write_record

AGENT_PORT = 4
GUEST_AGENT_DEVICE = f"/dev/vport0p{AGENT_PORT}"
# The guest's folders that stay private tmpfs; /tmp is the host's.
SESSION_TMPFS = "/var/tmp /run"


def log(message):
    print(message, file=sys.stderr, flush=True)


class Peer:
    """A socket with an output buffer, written when it can take more."""

    def __init__(self, sock):
        self.sock = sock
        self.sock.setblocking(False)
        self.out = b""
        self.inbuf = b""

    def flush(self):
        while self.out:
            try:
                n = self.sock.send(self.out)
            except BlockingIOError:
                return
            self.out = self.out[n:]


class Mux:
    """Relays between the clients and the agent; runs in its own thread."""

    def __init__(self, agent_listener, client_listener, on_ready):
        self.agent_listener = agent_listener
        self.client_listener = client_listener
        self.on_ready = on_ready
        self.sel = selectors.DefaultSelector()
        self.agent = None
        self.clients = {}  # channel -> Peer
        self.next_chan = 1

    def run(self):
        conn, _ = self.agent_listener.accept()  # QEMU connects as it starts
        self.agent_listener.close()
        self.agent = Peer(conn)
        self.sel.register(conn, selectors.EVENT_READ, "agent")
        while True:
            for key, events in self.sel.select():
                peer = self._peer(key.data)
                if key.data == "listen":
                    self._accept()
                    continue
                if peer is None:
                    continue
                if events & selectors.EVENT_WRITE:
                    peer.flush()
                if events & selectors.EVENT_READ:
                    try:
                        data = peer.sock.recv(65536)
                    except ConnectionError:
                        data = b""
                    if key.data == "agent":
                        if not data:
                            self._close_all()
                            return
                        self._from_agent(data)
                    elif not data:
                        self._drop(key.data, tell_agent=True)
                    else:
                        self._from_client(key.data, data)
            self._update_all()

    def _peer(self, data):
        return self.agent if data == "agent" else self.clients.get(data)

    def _accept(self):
        conn, _ = self.client_listener.accept()
        chan = self.next_chan
        self.next_chan += 1
        self.clients[chan] = Peer(conn)
        self.sel.register(conn, selectors.EVENT_READ, chan)

    def _from_client(self, chan, data):
        peer = self.clients[chan]
        peer.inbuf += data
        size = wire.CLIENT_HEADER.size
        while len(peer.inbuf) >= size:
            kind, n = wire.CLIENT_HEADER.unpack_from(peer.inbuf)
            if len(peer.inbuf) < size + n:
                break
            self.agent.out += wire.AGENT_HEADER.pack(chan, kind, n) + peer.inbuf[size:size + n]
            peer.inbuf = peer.inbuf[size + n:]
        self.agent.flush()

    def _from_agent(self, data):
        agent = self.agent
        agent.inbuf += data
        size = wire.AGENT_HEADER.size
        while len(agent.inbuf) >= size:
            chan, kind, n = wire.AGENT_HEADER.unpack_from(agent.inbuf)
            if len(agent.inbuf) < size + n:
                break
            payload = agent.inbuf[size:size + n]
            agent.inbuf = agent.inbuf[size + n:]
            if chan == 0 and kind == wire.READY:
                self.client_listener.listen(64)
                self.sel.register(self.client_listener, selectors.EVENT_READ, "listen")
                self.on_ready()
                continue
            peer = self.clients.get(chan)
            if peer is None:
                continue
            peer.out += wire.CLIENT_HEADER.pack(kind, n) + payload
            peer.flush()
            if kind == wire.EXIT:
                self._drop(chan, tell_agent=False, linger=True)

    def _drop(self, chan, tell_agent, linger=False):
        peer = self.clients.pop(chan)
        self.sel.unregister(peer.sock)
        if linger and peer.out:
            # The exit status still to be written: hand the rest to the kernel.
            peer.sock.setblocking(True)
            peer.sock.settimeout(5)
            with contextlib.suppress(OSError):
                peer.sock.sendall(peer.out)
        peer.sock.close()
        if tell_agent:
            self.agent.out += wire.AGENT_HEADER.pack(chan, wire.CLOSE, 0)
            self.agent.flush()

    def _update_all(self):
        for data, peer in [("agent", self.agent)] + list(self.clients.items()):
            events = selectors.EVENT_READ | (selectors.EVENT_WRITE if peer.out else 0)
            if self.sel.get_key(peer.sock).events != events:
                self.sel.modify(peer.sock, events, data)

    def _close_all(self):
        for chan in list(self.clients):
            peer = self.clients.pop(chan)
            peer.sock.close()


def _listener(path):
    with contextlib.suppress(FileNotFoundError):
        os.remove(path)
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind(path)
    os.chmod(path, 0o600)
    return sock


def cached_folders(writable):
    """The virtualenv the tools run from, when it lies in a writable folder: it
    stays on the cached read-only root, so imports from it are as fast as in
    a throwaway guest (a change to it needs a new session)."""
    prefix = os.path.realpath(sys.prefix)
    if prefix != os.path.realpath(sys.base_prefix) and any(
            prefix.startswith(w.rstrip("/") + "/") for w in writable):
        return [prefix]
    return []


def read_record(directory):
    import json
    try:
        with open(os.path.join(directory, "session.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        raise OwmrError(f"no session record in {directory}")


def serve(directory):
    record = read_record(directory)
    record.update(pid=os.getpid(), pid_start=process_start(os.getpid()))
    write_record(directory, record)
    agent_sock = os.path.join(directory, "agent.sock")
    agent_listener = _listener(agent_sock)
    agent_listener.listen(1)
    client_listener = _listener(os.path.join(directory, "sock"))

    def ready():
        record["state"] = "ready"
        write_record(directory, record)
        log(f"owmr vcan: session '{record['name']}' ready; channels {','.join(record['channels'])}")

    mux = Mux(agent_listener, client_listener, ready)
    failed = []

    def relay():
        try:
            mux.run()
        except Exception as exc:  # noqa: BLE001 - a broken relay must end the session, not leave it mute
            traceback.print_exc()
            failed.append(f"the relay to the guest failed: {exc!r}")
            os.kill(os.getpid(), signal.SIGTERM)

    thread = threading.Thread(target=relay, name="mux", daemon=True)
    thread.start()
    agent = os.path.join(os.path.dirname(os.path.abspath(__file__)), "vcan_agent.py")
    argv = [sys.executable, "-I", "-S", agent, GUEST_AGENT_DEVICE]
    channels = record["channels"]
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "OWMR_VCAN": "guest",
           "OWMR_CAN_CHANNELS": ",".join(channels), "OWMR_CAN_CHANNEL": channels[0]}
    extra = ["-chardev", f"socket,id=agent,path={vcan_guest._q(agent_sock)}",
             "-device", f"virtserialport,bus=vser.0,nr={AGENT_PORT},chardev=agent,name=owmr.agent"]
    share = {"tmpfs": SESSION_TMPFS + "\n", "rwcache": "mmap\n", "cached": "".join(
        d + "\n" for d in cached_folders(record["writable"]))}
    reason = None
    try:
        status = vcan_guest.run(argv, channels, record["writable"], "/", env, None, log,
                                share_files=share, extra_args=extra)
        if status != 0:
            reason = f"the exec agent ended with status {status}"
    except OwmrError as exc:
        reason = str(exc)
    thread.join(5)
    reason = failed[0] if failed else reason
    if not failed and os.path.exists(os.path.join(directory, "stop")):
        log("owmr vcan: session stopped")
        return 0
    record.update(state="dead", reason=reason or "the guest powered off")
    write_record(directory, record)
    log(f"owmr vcan: session dead: {record['reason']}")
    return 1


def main(argv):
    if len(argv) != 2:
        print("usage: python -m owmr.vcan_session_daemon SESSION_DIR", file=sys.stderr)
        return 2
    try:
        return serve(os.path.abspath(argv[1]))
    except OwmrError as exc:
        log(f"error: {exc}")
        with contextlib.suppress(OwmrError, OSError):
            directory = os.path.abspath(argv[1])
            record = read_record(directory)
            record.update(state="dead", reason=str(exc))
            write_record(directory, record)
        return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
