#!/usr/bin/env python3
"""`make bench-vcan`: what `owmr vcan` costs, so loop figures can be read against it.

- Start overhead: `owmr vcan -- true` cold (empty cache: download, unpack,
  initramfs, boot) once, and warm as the median of several runs; the peer is
  the same `true` run directly on the host.
- Bus figures between two processes on one interface, inside the guest (and
  natively where the kernel allows): round-trip latency p50/p99 with one frame
  in flight, and round trips per second with one and with WINDOW frames in
  flight; once over raw AF_CAN sockets, once through python-can's socketcan
  bus; and again with both processes pinned to one CPU (in the guest a wake-up
  across virtual CPUs is slow). The ratio to raw is printed next to them.

Usage: bench_vcan.py [--runs N] [--no-cold] [--frames N]
The same file is the measuring program inside the bus (--inner) and its echo
process (--echo).
"""

import argparse
import contextlib
import json
import os
import shutil
import socket
import statistics
import struct
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT_DIR = os.path.join(ROOT, "build", "bench-vcan")
CAN_FRAME = struct.Struct("=IB3x8s")
PING_ID, PONG_ID = 0x100, 0x200
WINDOW = 16


# ---- the two processes on the bus --------------------------------------------


def raw_socket(channel, want_id):
    sock = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    # Only frames with WANT_ID: each side ignores what it sends itself.
    sock.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", want_id, 0x7FF))
    sock.bind((channel,))
    return sock


class RawEnd:
    def __init__(self, channel, send_id, want_id):
        self.sock = raw_socket(channel, want_id)
        self.send_id = send_id

    def send(self, payload):
        self.sock.send(CAN_FRAME.pack(self.send_id, len(payload), payload.ljust(8, b"\0")))

    def recv(self):
        _, length, data = CAN_FRAME.unpack(self.sock.recv(CAN_FRAME.size))
        return data[:length]

    def close(self):
        self.sock.close()


class PythonCanEnd:
    def __init__(self, channel, send_id, want_id):
        import can
        self.can = can
        self.bus = can.Bus(interface="socketcan", channel=channel,
                           can_filters=[{"can_id": want_id, "can_mask": 0x7FF, "extended": False}])
        self.send_id = send_id

    def send(self, payload):
        self.bus.send(self.can.Message(arbitration_id=self.send_id, data=payload, is_extended_id=False))

    def recv(self):
        return bytes(self.bus.recv().data)

    def close(self):
        self.bus.shutdown()


ENDS = {"raw": RawEnd, "python-can": PythonCanEnd}


def echo(kind, channel, pin):
    if pin == "pin":
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    end = ENDS[kind](channel, PONG_ID, PING_ID)
    print("ready", flush=True)
    while True:
        payload = end.recv()
        end.send(payload)
        if payload == b"stop":
            end.close()
            return


def measure(kind, channel, frames, pin):
    """Round trips against an echo process; returns the figures as a dict.
    PIN puts both processes on one CPU."""
    peer = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--echo", kind, channel,
                             "pin" if pin else "free"], stdout=subprocess.PIPE, text=True)
    mask = os.sched_getaffinity(0)
    if pin:
        os.sched_setaffinity(0, {min(mask)})
    try:
        assert peer.stdout.readline().strip() == "ready"
        end = ENDS[kind](channel, PING_ID, PONG_ID)
        clock = time.perf_counter_ns
        for i in range(min(200, frames)):  # warm-up
            end.send(struct.pack("=I", i))
            end.recv()
        rtts = []
        start = clock()
        for i in range(frames):
            t0 = clock()
            end.send(struct.pack("=I", i))
            end.recv()
            rtts.append(clock() - t0)
        pingpong_s = (clock() - start) / 1e9
        start = clock()
        sent = got = 0
        while got < frames:
            while sent < frames and sent - got < WINDOW:
                end.send(struct.pack("=I", sent))
                sent += 1
            end.recv()
            got += 1
        window_s = (clock() - start) / 1e9
        end.send(b"stop")
        end.recv()
        end.close()
        peer.wait(timeout=120)
    finally:
        os.sched_setaffinity(0, mask)
        if peer.poll() is None:
            peer.kill()
    rtts.sort()
    return {
        "frames": frames,
        "rtt_p50_us": rtts[len(rtts) // 2] / 1e3,
        "rtt_p99_us": rtts[min(len(rtts) - 1, int(len(rtts) * 0.99))] / 1e3,
        "pingpong_per_s": frames / pingpong_s,
        "window_per_s": frames / window_s,
    }


def inner(args):
    channel = os.environ["OWMR_CAN_CHANNEL"]
    result = {}
    for pin in (False, True):
        for kind in ENDS:
            result[kind + (", 1 cpu" if pin else "")] = measure(kind, channel, args.frames, pin)
    result["cpus"] = len(os.sched_getaffinity(0))
    result["path"] = os.environ.get("OWMR_VCAN", "?")
    with open(args.inner, "w") as f:
        json.dump(result, f)


# ---- the host side ------------------------------------------------------------------


def owmr_vcan(*args):
    return [sys.executable, "-m", "owmr.vcan", *args]


def timed(argv, env=None):
    t0 = time.monotonic()
    subprocess.run(argv, env=env, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - t0


def bus_figures(mode, frames):
    path = os.path.join(OUT_DIR, f"{mode}.json")
    with contextlib.suppress(OSError):
        os.remove(path)
    proc = subprocess.run(owmr_vcan("--mode", mode, "--timeout", "1800", "--", sys.executable,
                                    os.path.abspath(__file__), "--inner", path, "--frames", str(frames)),
                          cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        print(f"  {mode}: failed ({proc.returncode}): {proc.stderr.strip()[-400:]}")
        return None
    with open(path) as f:
        return json.load(f)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="warm starts to take the median of (default 5)")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold start (it downloads the kernel)")
    parser.add_argument("--frames", type=int, default=1000, help="round trips per figure (default 1000)")
    parser.add_argument("--inner", metavar="JSON", help=argparse.SUPPRESS)
    parser.add_argument("--echo", nargs=3, metavar=("KIND", "CHANNEL", "PIN"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.echo:
        return echo(*args.echo)
    if args.inner:
        return inner(args)

    sys.path.insert(0, os.path.join(ROOT, "tools"))
    from owmr import vcan_native
    native = vcan_native.unavailable_reason([], 1) is None
    os.makedirs(OUT_DIR, exist_ok=True)
    print(f"bench-vcan: native path {'available' if native else 'not available'} on this kernel")

    host_true = statistics.median(timed(["true"]) for _ in range(args.runs))
    print("\nstart overhead of `owmr vcan -- true` (seconds)")
    print(f"  {'':28} {'time':>9} {'x host true':>12}")
    if not args.no_cold:
        cache = tempfile.mkdtemp(prefix="bench-vcan-cache-", dir=OUT_DIR)
        try:
            env = dict(os.environ, OWMR_VCAN_CACHE=cache)
            cold = timed(owmr_vcan("--mode", "guest", "--", "true"), env=env)
            print(f"  {'guest, cold (builds cache)':28} {cold:9.2f} {cold / host_true:12.0f}")
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    subprocess.run(owmr_vcan("--mode", "guest", "--prepare"), cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    warm = [timed(owmr_vcan("--mode", "guest", "--", "true")) for _ in range(args.runs)]
    print(f"  {f'guest, warm (median of {args.runs})':28} {statistics.median(warm):9.2f} "
          f"{statistics.median(warm) / host_true:12.0f}   (min {min(warm):.2f}, max {max(warm):.2f})")
    if native:
        nat = [timed(owmr_vcan("--mode", "native", "--", "true")) for _ in range(args.runs)]
        print(f"  {f'native (median of {args.runs})':28} {statistics.median(nat):9.2f} "
              f"{statistics.median(nat) / host_true:12.0f}")
    print(f"  {'host `true` (median)':28} {host_true:9.4f} {1:12.0f}")

    print(f"\nbus between two processes, {args.frames} round trips each")
    print(f"  {'path':7} {'end':18} {'p50 us':>9} {'p99 us':>9} {'trips/s':>9} {f'w={WINDOW} /s':>9} {'p50 x raw':>10}")
    for mode in (["native"] if native else []) + ["guest"]:
        figures = bus_figures(mode, args.frames)
        if not figures:
            continue
        for name, f in figures.items():
            if not isinstance(f, dict):
                continue
            raw = figures["raw" + name[len(name.split(",")[0]):]]
            print(f"  {mode:7} {name:18} {f['rtt_p50_us']:9.0f} {f['rtt_p99_us']:9.0f} "
                  f"{f['pingpong_per_s']:9.0f} {f['window_per_s']:9.0f} {f['rtt_p50_us'] / raw['rtt_p50_us']:10.2f}")
        print(f"  ({mode}: {figures['cpus']} CPUs; '1 cpu' rows pin both processes to one of them)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
