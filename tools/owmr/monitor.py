"""``owmr monitor``: live decoded frames, per-ID rates and bus load.

Every frame is decoded with the DBC and its E2E fields checked (a passive
check: the monitor sends nothing). By default a table of the identifiers
seen is redrawn every second: count, rate, E2E rejections, the last decoded
values, and the bus load at the nominal bitrate counted from the frames.
``--frames`` prints every frame instead, one line each, in candump's log
format followed by the decoded values.
"""

import signal
import sys
import time

from . import protocol as p
from .argtypes import positive_float
from .bus import NOMINAL_BITRATE, add_bus_arguments, frame_bits, open_bus


def add_subparser(subparsers):
    parser = subparsers.add_parser("monitor", help="live decoded frames, per-ID rates and bus load",
                                   description=__doc__.split("\n\n")[1])
    parser.add_argument("--frames", action="store_true", help="print every frame, decoded")
    parser.add_argument("--duration", type=positive_float, default=None,
                        help="stop after this many seconds")
    parser.add_argument("--count", type=int, default=None, help="stop after this many frames")
    parser.add_argument("--interval", type=positive_float, default=1.0,
                        help="table refresh period, s (default 1)")
    parser.add_argument("--nominal-bitrate", type=int, default=NOMINAL_BITRATE,
                        help="bitrate the load is computed against (default 1000000)")
    parser.add_argument("--stuffing", action="store_true",
                        help="count worst-case stuff bits in the load (as canbusload -e)")
    add_bus_arguments(parser)
    parser.set_defaults(func=run)


class Stats:
    """Per-identifier counters and the bus load over the last interval and in total."""

    def __init__(self, proto, nominal_bitrate, stuffing):
        self.proto = proto
        self.rx = p.E2EReceiver(proto)
        self.nominal = nominal_bitrate
        self.stuffing = stuffing
        self.rows = {}
        self.start = time.monotonic()
        self.window_start = self.start
        self.window_bits = 0
        self.total_bits = 0
        self.frames = 0
        self.error_frames = 0

    def add(self, msg):
        self.frames += 1
        if msg.is_error_frame:
            self.error_frames += 1
            return None, None, "error-frame"
        bits = frame_bits(msg.dlc, self.stuffing)
        self.window_bits += bits
        self.total_bits += bits
        fid = msg.arbitration_id
        name = self.proto.name_of(fid)
        if name is None and (fid & ~0x7F) == p.HEARTBEAT_BASE:
            name = p.HB_FW
        if name is None:
            values, status = None, "unknown"
        else:
            name, values, status = self.rx.feed(fid, msg.data, name=name)
        row = self.rows.setdefault(fid, {"name": name or "?", "count": 0, "window": 0,
                                         "rejected": 0, "values": None, "status": ""})
        row["count"] += 1
        row["window"] += 1
        row["status"] = status
        if values is None and status != "unknown":
            row["rejected"] += 1
        if values is not None:
            row["values"] = {k: v for k, v in values.items() if k not in p.E2E_SIGNALS}
        return name, values, status

    def table(self):
        now = time.monotonic()
        span = max(now - self.window_start, 1e-9)
        load = 100.0 * self.window_bits / span / self.nominal
        total_load = 100.0 * self.total_bits / max(now - self.start, 1e-9) / self.nominal
        lines = [f"{self.frames} frames in {now - self.start:.1f} s, bus load {load:.1f} % "
                 f"(average {total_load:.1f} %) of {self.nominal / 1e6:g} Mbit/s"
                 + (f", {self.error_frames} error frames" if self.error_frames else ""),
                 f"{'ID':>5} {'message':<11} {'count':>8} {'rate/s':>8} {'rej':>5}  last values"]
        for fid in sorted(self.rows):
            r = self.rows[fid]
            vals = "" if r["values"] is None else " ".join(f"{k}={_fmt(v)}" for k, v in r["values"].items())
            lines.append(f"0x{fid:03X} {r['name']:<11} {r['count']:>8} {r['window'] / span:>8.1f} "
                         f"{r['rejected']:>5}  {vals[:90]}")
            r["window"] = 0
        self.window_start, self.window_bits = now, 0
        return lines


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def run(args):
    proto = p.Protocol()
    stats = Stats(proto, args.nominal_bitrate, args.stuffing)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    tty = sys.stdout.isatty()
    deadline = None if args.duration is None else time.monotonic() + args.duration
    next_table = time.monotonic() + args.interval
    try:
        with open_bus(args) as bus:
            channel = getattr(bus, "channel_info", "") or ""
            while True:
                now = time.monotonic()
                if deadline is not None and now >= deadline:
                    break
                if args.count is not None and stats.frames >= args.count:
                    break
                wait = next_table - now
                if deadline is not None:
                    wait = min(wait, deadline - now)
                msg = bus.recv(timeout=max(0.0, wait))
                if msg is not None:
                    name, values, status = stats.add(msg)
                    if args.frames:
                        data = msg.data.hex().upper()
                        decoded = "" if values is None else " ".join(
                            f"{k}={_fmt(v)}" for k, v in values.items() if k not in p.E2E_SIGNALS)
                        print(f"({msg.timestamp:.6f}) {channel} {msg.arbitration_id:03X}#{data}  "
                              f"{name or '?'} {status} {decoded}", flush=True)
                if not args.frames and time.monotonic() >= next_table:
                    next_table = time.monotonic() + args.interval
                    lines = stats.table()
                    if tty:
                        sys.stdout.write("\033[H\033[J")
                    print("\n".join(lines) + ("" if tty else "\n"), flush=True)
    except KeyboardInterrupt:
        pass
    if not args.frames or not tty:
        print("\n".join(stats.table()), flush=True)
    return 0
