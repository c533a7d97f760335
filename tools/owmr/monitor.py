"""``owmr monitor``: live decoded frames, per-ID rates, frames not seen and rejected.

A passive observer of the bus: it sends nothing. On SocketCAN it reads a raw
CAN socket of its own with a large receive buffer (``--rcvbuf``; the size the
kernel granted is printed), kernel receive times (as candump's) and the
kernel's count of frames dropped because the buffer was full (SO_RXQ_OVFL).
Each frame costs the hot path a CRC and a counter check only; values are
decoded when they are shown. Other python-can interfaces (``-i pcan``,
``-i virtual``) are read through python-can.

Every identifier's E2E counter sequence is followed as a passive observer
sees it. A gap in it counts as "not seen": frames this monitor missed, or
that never reached the bus. "Rejected" is only a frame a receiver refuses: a
wrong DLC or CRC, a repeated counter, or a replayed one (a counter a few
steps behind that arrives too soon to follow a gap). A sequence silent for
longer than the E2E resynchronisation time starts afresh (a sender that
restarted).

On a terminal, a table of the identifiers seen is redrawn every
``--interval`` s, values with their units and enumerations by name (EMCY
codes in hex). Off a terminal, a plain log: one line per period, one per
event (an identifier first seen, a node or NMT state change, EMCY and other
event-driven frames, frames not seen or rejected), and the table once at the
end. ``--frames`` writes every frame as a ``candump -L`` line, which
canplayer, ``python -m can.player`` and ``cantools decode`` read; to stdout
(the summary goes to stderr) or to ``--frames FILE`` beside the table.
"""

import collections
import io
import math
import os
import select
import shutil
import signal
import socket
import stat
import struct
import sys
import time

from . import protocol as p
from .argtypes import positive_float
from .bus import NOMINAL_BITRATE, add_bus_arguments, bus_config, explain, frame_bits, open_bus
from .errors import OwmrError, UsageError

DEFAULT_RCVBUF = 16 << 20

# Linux's values, for Python builds whose socket module does not name them.
SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)
SO_TIMESTAMP = getattr(socket, "SO_TIMESTAMP", 29)
SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)
CAN_EFF_FLAG = 0x80000000
CAN_RTR_FLAG = 0x40000000
CAN_ERR_FLAG = 0x20000000
CAN_EFF_MASK = 0x1FFFFFFF
CAN_ERR_MASK = 0x1FFFFFFF
CAN_RAW_ERR_FILTER = 2
CAN_FRAME = struct.Struct("=IB3x8s")  # struct can_frame
TIMEVAL = struct.Struct("@ll")  # struct timeval, native longs
OVFL = struct.Struct("=I")

# Statuses of a frame: accepted ones, then the rejected ones.
OK, INITIAL, GAP = "ok", "initial", "not-seen"
REJECTED = ("dlc", "crc", "repeated", "replayed")
UNKNOWN, ERROR_FRAME = "unknown", "error-frame"

HEARTBEATS = (p.HB_FW, p.HB_CMD, p.HB_PLANT)
EVENTS_PER_PERIOD = 3  # event lines per identifier and period in the plain log
MESSAGES = {m["name"]: m for m in p.GEN["messages"]}


def add_subparser(subparsers):
    parser = subparsers.add_parser("monitor", help="live decoded frames, per-ID rates and bus load",
                                   description=__doc__.split("\n\n")[1])
    parser.add_argument("--frames", nargs="?", const="-", default=None, metavar="FILE",
                        help="write every frame as a candump -L line, to stdout or to FILE")
    parser.add_argument("--duration", type=positive_float, default=None,
                        help="stop after this many seconds")
    parser.add_argument("--count", type=int, default=None, help="stop after this many frames")
    parser.add_argument("--interval", type=positive_float, default=1.0,
                        help="table refresh / log period, s (default 1)")
    parser.add_argument("--rcvbuf", type=int, default=DEFAULT_RCVBUF, metavar="BYTES",
                        help=f"socket receive buffer to ask for (default {DEFAULT_RCVBUF >> 20} MiB)")
    parser.add_argument("--nominal-bitrate", type=int, default=NOMINAL_BITRATE,
                        help="bitrate the load is computed against (default 1000000)")
    parser.add_argument("--stuffing", action="store_true",
                        help="count worst-case stuff bits in the load (as canbusload -e)")
    add_bus_arguments(parser)
    parser.set_defaults(func=run)


# ---- reading ----------------------------------------------------------------------


class RawSource:
    """A raw SocketCAN socket: kernel receive times, a large buffer, the kernel's drop count.

    ``read(timeout)`` waits up to ``timeout`` s for a frame, then drains the
    socket: a list of (sec, usec, can_id, data), can_id with the kernel's
    flags (CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_ERR_FLAG).
    """

    BATCH = 4096

    def __init__(self, channel, rcvbuf):
        self.channel = channel
        try:
            self.sock = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        except OSError as exc:
            raise OwmrError(f"cannot open CAN interface {channel}: {explain(exc, 'socketcan', channel)}") from None
        self.sock.setsockopt(socket.SOL_CAN_RAW, CAN_RAW_ERR_FILTER, CAN_ERR_MASK)
        try:
            self.sock.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, rcvbuf)
        except PermissionError:  # needs CAP_NET_ADMIN; SO_RCVBUF is capped at rmem_max
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.rcvbuf = self.sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMP, 1)
        try:
            self.sock.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
            self.counts_drops = True
        except OSError:
            self.counts_drops = False
        try:
            self.sock.bind((channel,))
        except OSError as exc:
            self.sock.close()
            raise OwmrError(f"cannot open CAN interface {channel}: {explain(exc, 'socketcan', channel)}") from None
        self.sock.setblocking(False)
        self.poll = select.poll()
        self.poll.register(self.sock, select.POLLIN)
        self.ancsize = socket.CMSG_SPACE(TIMEVAL.size) + socket.CMSG_SPACE(OVFL.size)
        self.drops = 0
        self.wake = None

    def watch(self, wake):
        """Also wakes ``read`` when the socket ``wake`` becomes readable (its bytes are dropped)."""
        self.wake = wake
        self.poll.register(wake, select.POLLIN)

    def read(self, timeout):
        ready = self.poll.poll(max(0, int(math.ceil(timeout * 1000))))
        if self.wake is not None and any(fd == self.wake.fileno() for fd, _ in ready):
            _drain(self.wake)
        if not ready:
            return []
        out = []
        recvmsg, unpack, append = self.sock.recvmsg, CAN_FRAME.unpack_from, out.append
        for _ in range(self.BATCH):
            try:
                raw, anc, _flags, _addr = recvmsg(CAN_FRAME.size, self.ancsize)
            except BlockingIOError:
                break
            sec = usec = 0
            for level, kind, value in anc:
                if kind == SO_TIMESTAMP:
                    sec, usec = TIMEVAL.unpack_from(value)
                elif kind == SO_RXQ_OVFL:
                    self.drops = OVFL.unpack_from(value)[0]
            can_id, dlc, data = unpack(raw)
            append((sec, usec, can_id, data[:dlc]))
        return out

    def close(self):
        self.sock.close()


class PythonCanSource:
    """Any python-can interface: the same frames as RawSource, without a drop count."""

    counts_drops = False
    rcvbuf = None

    def __init__(self, args):
        self.bus = open_bus(args)
        self.channel = str(bus_config(args)["channel"])
        self.drops = 0

    def watch(self, wake):
        """python-can's recv cannot be woken: a signal takes effect within --interval."""

    def read(self, timeout):
        out = []
        msg = self.bus.recv(timeout=timeout)
        while msg is not None:
            can_id = msg.arbitration_id
            if msg.is_extended_id:
                can_id |= CAN_EFF_FLAG
            if msg.is_remote_frame:
                can_id |= CAN_RTR_FLAG
            if msg.is_error_frame:
                can_id |= CAN_ERR_FLAG
            usec_total = int(round(msg.timestamp * 1e6))
            out.append((usec_total // 1_000_000, usec_total % 1_000_000, can_id, bytes(msg.data)))
            if len(out) >= RawSource.BATCH:
                break
            msg = self.bus.recv(timeout=0.0)
        return out

    def close(self):
        self.bus.shutdown()


def _drain(sock):
    try:
        while sock.recv(4096):
            pass
    except BlockingIOError:
        pass


def candump_line(sec, usec, channel, can_id, data):
    """A frame as candump -L writes it: ``(1699999999.123456) vcan0 101#0002005A``."""
    if can_id & CAN_ERR_FLAG:
        ident = f"{can_id & (CAN_ERR_MASK | CAN_ERR_FLAG):08X}"
    elif can_id & CAN_EFF_FLAG:
        ident = f"{can_id & CAN_EFF_MASK:08X}"
    else:
        ident = f"{can_id & 0x7FF:03X}"
    body = "R" if can_id & CAN_RTR_FLAG else data.hex().upper()
    return f"({sec:010d}.{usec:06d}) {channel} {ident}#{body}"


# ---- accounting -------------------------------------------------------------------


class Sequence:
    """One identifier: its counts and its counter sequence as a passive observer sees it."""

    def __init__(self, can_id, name, gen, node):
        self.can_id, self.name, self.gen = can_id, name, gen
        self.count = self.window = self.not_seen = 0
        self.rate = 0.0
        self.first_t = self.seen_t = None  # receive times of the first and the latest frame
        self.gap = None  # (counter before, counter after) of the latest gap
        self.rejected = collections.Counter()
        self.data = None  # the last accepted payload
        self.last_counter = self.last_time = None
        self.interval = None  # running mean time between consecutive frames, s
        self.events = 0  # event lines this period
        self.dlc = gen["dlc"] if gen else None
        self.data_id = None
        if gen and gen["data_id"] is not None:
            self.data_id = gen["data_id"] - p.NODE_FW + node if gen["node_addressed"] else gen["data_id"]
        self.is_sync = gen is not None and name == p.SYNC

    def check(self, t, data):
        """The status of a frame received at ``t`` (s) and moves the sequence on."""
        if self.gen is None:
            self.data = data
            return UNKNOWN
        if len(data) != self.dlc:
            return "dlc"
        if self.data_id is not None:
            if p.frame_crc(self.data_id, data) != data[-1]:
                return "crc"
            counter, modulo = data[-2] & 0x0F, p.COUNTER_MOD
        elif self.is_sync:
            counter, modulo = data[0], p.SYNC_COUNTER_MAX
        else:
            self.data = data
            return OK
        status = self._follow(t, counter, modulo)
        if status not in REJECTED:
            self.data = data
        return status

    def _follow(self, t, counter, modulo):
        last, elapsed = self.last_counter, None if self.last_time is None else t - self.last_time
        if last is None or elapsed > p.RESYNC_S:
            status = INITIAL
        else:
            delta = (counter - last) % modulo
            if delta == 0:
                return "repeated"
            if delta == 1:
                status = OK
                self.interval = elapsed if self.interval is None else 0.9 * self.interval + 0.1 * elapsed
            elif self.is_sync and delta > modulo // 2:
                status = INITIAL  # a Sync producer that restarted at 1
            elif not self.is_sync and modulo - delta <= p.BEHIND_MAX and \
                    (self.interval is None or elapsed < 0.5 * (delta - 1) * self.interval):
                return "replayed"  # a few steps behind, too soon for the frames between
            else:
                status = GAP
                self.gap = (last, counter)
                self.not_seen += delta - 1
        self.last_counter, self.last_time = counter, t
        return status


class Stats:
    """Every identifier's Sequence, the totals and the bus load; ``events`` collects what
    the plain log prints (time, text)."""

    def __init__(self, proto, nominal_bitrate=NOMINAL_BITRATE, stuffing=False, clock=time.monotonic):
        self.proto, self.nominal, self.stuffing, self.clock = proto, nominal_bitrate, stuffing, clock
        self.rows = {}
        self.start = self.window_start = clock()
        self.epoch = time.time()  # receive times are epoch seconds: events are shown from here
        self.window_bits = self.total_bits = 0
        self.frames = self.window_frames = self.error_frames = 0
        self.events = []
        self.drops = 0

    @property
    def not_seen(self):
        return sum(r.not_seen for r in self.rows.values())

    @property
    def rejected(self):
        return sum(sum(r.rejected.values()) for r in self.rows.values())

    def add(self, t, can_id, data):
        """Counts one frame received at ``t`` (epoch s); returns its status."""
        self.frames += 1
        self.window_frames += 1
        if can_id & CAN_ERR_FLAG:
            self.error_frames += 1
            self._event(t, None, f"error frame 0x{can_id & CAN_ERR_MASK:08X} {data.hex().upper()}")
            return ERROR_FRAME
        bits = frame_bits(len(data), self.stuffing)
        self.window_bits += bits
        self.total_bits += bits
        row = self.rows.get(can_id)
        if row is None:
            row = self.rows[can_id] = self._new_row(can_id)
            self._event(t, row, "first seen")
        row.count += 1
        row.window += 1
        if row.first_t is None:
            row.first_t = t
        row.seen_t = t
        before = row.data
        status = row.check(t, data)
        if status in REJECTED:
            row.rejected[status] += 1
            self._event(t, row, f"rejected ({status}) {data.hex().upper()}")
        elif status == GAP:
            a, b = row.gap
            missed = (b - a) % (p.SYNC_COUNTER_MAX if row.is_sync else p.COUNTER_MOD) - 1
            self._event(t, row, f"{missed} not seen (counter {a} -> {b}), {row.not_seen} in all")
        if status not in REJECTED and row.gen is not None:
            self._note_change(t, row, before, data)
        return status

    def _new_row(self, can_id):
        fid = can_id & CAN_EFF_MASK
        name = None if can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG) else self.proto.name_of(fid)
        if name is None and not can_id & CAN_EFF_FLAG and (fid & ~p.NODE_ID_MASK) == p.HEARTBEAT_BASE:
            name = p.HB_FW  # the heartbeat of a node the DBC does not list
        gen = MESSAGES.get(name) if name else None
        node = (fid & p.NODE_ID_MASK) if gen and gen["node_addressed"] else p.NODE_FW
        return Sequence(can_id, name or "?", gen, node)

    def _note_change(self, t, row, before, data):
        if row.name in HEARTBEATS:
            if before is None or before[:-2] != data[:-2]:
                self._event(t, row, values_text(row.name, data))
        elif row.gen["cycle_ms"] == 0:
            self._event(t, row, values_text(row.name, data))

    def _event(self, t, row, text):
        if row is not None:
            row.events += 1
            if row.events > EVENTS_PER_PERIOD:
                return
            text = f"0x{row.can_id & CAN_EFF_MASK:03X} {row.name} {text}"
        self.events.append((t, text))

    def take_events(self):
        events, self.events = self.events, []
        for r in self.rows.values():
            r.events = 0
        return events

    # -- the views' numbers --
    def period(self):
        """(seconds since the last period, its frames, its load %) and starts a new period."""
        now = self.clock()
        span = max(now - self.window_start, 1e-9)
        result = (span, self.window_frames, 100.0 * self.window_bits / span / self.nominal)
        self.window_start, self.window_bits, self.window_frames = now, 0, 0
        for r in self.rows.values():
            r.rate, r.window = r.window / span, 0
        return result

    def summary(self):
        elapsed = max(self.clock() - self.start, 1e-9)
        load = 100.0 * self.total_bits / elapsed / self.nominal
        text = (f"{self.frames} frames in {elapsed:.1f} s, average bus load {load:.1f} % of "
                f"{self.nominal / 1e6:g} Mbit/s; not seen {self.not_seen}, rejected {self.rejected}, "
                f"kernel drops {self.drops}")
        return text + (f", error frames {self.error_frames}" if self.error_frames else "")

    def table(self, width=None, average=False):
        """The identifiers seen, one row each; values wrapped to ``width`` columns if given.
        The rate is the last period's, or with ``average`` the mean from first to last frame."""
        rows = [self.rows[k] for k in sorted(self.rows)]
        cells = [(f"0x{r.can_id & CAN_EFF_MASK:03X}", r.name, str(r.count),
                  f"{_average_rate(r) if average else r.rate:.1f}",
                  str(r.not_seen), _rejected_text(r.rejected), _last_values(r)) for r in rows]
        head = ("ID", "message", "count", "rate/s", "not seen", "rejected", "last values")
        widths = [max([len(head[i])] + [len(c[i]) for c in cells]) for i in range(6)]
        fmt = "{:<%d} {:<%d} {:>%d} {:>%d} {:>%d} {:>%d}  " % tuple(widths)
        indent = sum(widths) + 7
        lines = [fmt.format(*head[:6]) + head[6]]
        for c in cells:
            lines += _wrap(fmt.format(*c[:6]), c[6], indent, width)
        return lines


def _average_rate(row):
    span = row.seen_t - row.first_t
    return (row.count - 1) / span if span > 0 else 0.0


def _last_values(row):
    if row.data is None:
        return ""
    return values_text(row.name, row.data) if row.gen else row.data.hex().upper()


def _rejected_text(counter):
    total = sum(counter.values())
    if not total:
        return "0"
    return f"{total} (" + " ".join(f"{k} {v}" for k, v in sorted(counter.items())) + ")"


def _wrap(prefix, text, indent, width):
    """``prefix + text``, with text broken after its commas to fit ``width`` (None: one line)."""
    if width is None or indent + len(text) <= width or width - indent < 20:
        return [prefix + text]
    lines, line = [], ""
    for part in text.split(", "):
        piece = part if not line else f"{line}, {part}"
        if line and indent + len(piece) > width:
            lines.append(line + ",")
            line = part
        else:
            line = piece
    lines.append(line)
    return [prefix + lines[0]] + [" " * indent + rest for rest in lines[1:]]


# ---- values -----------------------------------------------------------------------


def values_text(name, data):
    """The payload of ``name`` (E2E fields left out): ``signal=value unit, ...``."""
    gen = MESSAGES[name]
    word = int.from_bytes(data, "little")
    parts = []
    for s in gen["signals"]:
        if gen["data_id"] is not None and s["name"] in p.E2E_SIGNALS:
            continue
        if s["start"] + s["length"] > 8 * len(data):
            continue
        raw = (word >> s["start"]) & ((1 << s["length"]) - 1)
        parts.append(f"{s['name']}={format_value(s, raw)}")
    return ", ".join(parts)


def format_value(s, raw):
    """One signal's raw value as shown: enumerations by name (EMCY codes in hex beside it),
    bit fields as the names of the bits set, numbers scaled with the unit."""
    if s["table"]:
        label = p.GEN["tables"][s["table"]].get(raw)
        if s["table"] in p.HEX_TABLES:
            code = f"0x{raw:0{p.HEX_TABLES[s['table']]}X}"
            return f"{code} {label}" if label else code
        return label if label is not None else str(raw)
    if s["name"] in p.BIT_TABLES:
        return p.Protocol.bit_names(s, raw)
    if s["signed"] and raw >> (s["length"] - 1):
        raw -= 1 << s["length"]
    scale, offset = s["scale"], s["offset"]
    if scale == int(scale) and offset == int(offset):
        text = str(raw * int(scale) + int(offset))
    else:
        decimals = max(0, math.ceil(-math.log10(abs(scale)) - 1e-9))
        text = f"{raw * scale + offset:.{decimals}f}"
    return f"{text} {s['unit']}" if s["unit"] else text


# ---- views ------------------------------------------------------------------------


class TableView:
    """A terminal: the table redrawn each period, the last events below it."""

    def __init__(self, out, header):
        self.out, self.header = out, header
        self.recent = collections.deque(maxlen=8)

    def period(self, stats):
        span, frames, load = stats.period()
        self.recent.extend(stats.take_events())
        width = shutil.get_terminal_size().columns
        lines = [f"{stats.summary()}", f"{frames / span:.0f} frames/s, bus load {load:.1f} %; {self.header}"]
        lines += stats.table(width)
        if self.recent:
            lines += ["", "recent events:"] + [_event_line(stats, t, text) for t, text in self.recent]
        self.out.write("\033[H\033[J" + "\n".join(lines) + "\n")
        self.out.flush()

    def finish(self, stats):
        lines = [stats.summary()] + stats.table(shutil.get_terminal_size().columns, average=True)
        self.out.write("\n".join(lines) + "\n")
        self.out.flush()


class LogView:
    """Not a terminal: one line per period and per event, the table once at the end."""

    def __init__(self, out, header):
        self.out = out
        out.write(f"monitor: {header}\n")
        out.flush()

    def period(self, stats):
        events = stats.take_events()
        for t, text in events:
            self.out.write(_event_line(stats, t, text) + "\n")
        span, frames, load = stats.period()
        self.out.write(f"{stats.clock() - stats.start:8.1f} s  {frames / span:6.0f} frames/s  "
                       f"load {load:5.1f} %  frames {stats.frames}  not seen {stats.not_seen}  "
                       f"rejected {stats.rejected}  kernel drops {stats.drops}\n")
        self.out.flush()

    def finish(self, stats):
        for t, text in stats.take_events():
            self.out.write(_event_line(stats, t, text) + "\n")
        self.out.write("\n".join([stats.summary()] + stats.table(average=True)) + "\n")
        self.out.flush()


class QuietView:
    """Frames on stdout: nothing but the summary at the end, on stderr."""

    def __init__(self, out, header):
        self.out = out
        out.write(f"monitor: {header}\n")

    def period(self, stats):
        stats.period()
        stats.take_events()

    def finish(self, stats):
        self.out.write(stats.summary() + "\n")
        self.out.flush()


def _event_line(stats, t, text):
    return f"{t - stats.epoch:8.3f} s  {text}"


# ---- the command ------------------------------------------------------------------


class StopFlag:
    """SIGINT and SIGTERM set ``is_set`` and wake the reader's poll (``fd``), so the frames
    already taken off the socket and those still queued in it are counted before the end."""

    def __init__(self):
        self.is_set = False
        self._r, self._w = socket.socketpair()
        self._r.setblocking(False)
        self._w.setblocking(False)
        self.wake = self._r
        self._old_fd = signal.set_wakeup_fd(self._w.fileno())
        self._old = {s: signal.signal(s, self._set) for s in (signal.SIGINT, signal.SIGTERM)}

    def _set(self, *_):
        if self.is_set:
            raise KeyboardInterrupt  # a second signal: stop at once
        self.is_set = True

    def close(self):
        for s, handler in self._old.items():
            signal.signal(s, handler)
        signal.set_wakeup_fd(self._old_fd)
        self._r.close()
        self._w.close()


def open_source(args):
    config = bus_config(args)
    if config["interface"] == "socketcan" and not getattr(args, "bus_kwargs", None):
        return RawSource(str(config["channel"]), args.rcvbuf)
    return PythonCanSource(args)


def source_header(source):
    if source.rcvbuf is None:
        return f"{source.channel}, read through python-can (no kernel drop count)"
    drops = "kernel drops counted" if source.counts_drops else "no kernel drop count"
    return f"{source.channel}, socket buffer {source.rcvbuf / (1 << 20):.1f} MiB, {drops}"


def run(args):
    if args.count is not None and args.count < 1:
        raise UsageError(f"--count must be >= 1, got {args.count}")
    if args.rcvbuf < 1024:
        raise UsageError(f"--rcvbuf must be >= 1024 bytes, got {args.rcvbuf}")
    frames_out = None
    if args.frames == "-":
        frames_out = sys.stdout
    elif args.frames is not None:
        try:
            frames_out = open(args.frames, "w")
        except OSError as exc:
            raise OwmrError(f"cannot write {args.frames}: {exc}") from None
    stats = Stats(p.Protocol(), args.nominal_bitrate, args.stuffing)
    source = open_source(args)
    header = source_header(source)
    if frames_out is sys.stdout:
        view = QuietView(sys.stderr, header)
    elif sys.stdout.isatty():
        view = TableView(sys.stdout, header)
    else:
        view = LogView(sys.stdout, header)
    stop = StopFlag()
    source.watch(stop.wake)
    try:
        _loop(args, source, stats, view, frames_out, stop)
    except KeyboardInterrupt:
        pass
    finally:
        stop.close()
        source.close()
        if frames_out is not None:
            frames_out.flush()
            if frames_out is not sys.stdout:
                frames_out.close()
    stats.drops = source.drops
    view.finish(stats)
    return 0


def _is_file(out):
    try:
        return stat.S_ISREG(os.fstat(out.fileno()).st_mode)
    except (OSError, ValueError, io.UnsupportedOperation):
        return False


def _loop(args, source, stats, view, frames_out, stop):
    start = time.monotonic()
    deadline = None if args.duration is None else start + args.duration
    next_period = start + args.interval
    channel, add = source.channel, stats.add
    write = None if frames_out is None else frames_out.write
    # A terminal or a pipe gets each batch at once; a file is flushed once a period
    # (on the guest's shared folder every write is a round trip to the host).
    eager = frames_out is not None and not _is_file(frames_out)

    def take(batch):
        """Counts (and writes) a batch; True once --count frames are in."""
        for sec, usec, can_id, data in batch:
            add(sec + usec * 1e-6, can_id, data)
            if write is not None:
                write(candump_line(sec, usec, channel, can_id, data) + "\n")
            if args.count is not None and stats.frames >= args.count:
                return True
        if eager and batch:
            frames_out.flush()
        return False

    while not stop.is_set:
        now = time.monotonic()
        if deadline is not None and now >= deadline:
            return
        if now >= next_period:
            stats.drops = source.drops
            view.period(stats)
            if frames_out is not None:
                frames_out.flush()
            next_period = now + args.interval
        until = next_period if deadline is None else min(next_period, deadline)
        if take(source.read(until - now)):
            return
    # Stopped by a signal: what the kernel had queued for the socket is still counted.
    batch = source.read(0)
    while batch and not take(batch):
        batch = source.read(0)
