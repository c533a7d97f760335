#!/usr/bin/env python3
"""make bench-pil: the firmware on an emulated MCU against the Linux build of the node.

Run inside `owmr vcan --` (make bench-pil does). For the paper's point-to-point
task in lockstep, each round runs the same scenario with the node as a Linux
process (posix, the peer) and as the board image on qemu's STM32F405 (pil),
each for a short and a long simulated duration. Prints, as medians over the
rounds:
- lockstep speed, simulated seconds per wall second: of the whole run (start-up
  included: the long run's duration over its wall time) and of the stepping
  alone (the long run's extra simulated seconds over its extra wall time);
- the ratio of the PIL speed to the posix speed;
- frames per second through the serial line (slcan) in the long PIL run, as the
  link's own counters give them, in both directions;
- the most the serial line carries to the MCU: frames of an identifier the node
  ignores, sent onto the bus for --flood seconds faster than the line takes
  them, counted as the serial interface writes them into the line.
"""

import argparse
import os
import re
import statistics
import sys
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from owmr import paths, pil, scenario  # noqa: E402
from owmr.bus import open_socketcan  # noqa: E402
from owmr.procs import ProcessGroup  # noqa: E402
from owmr.progress import Progress  # noqa: E402
from owmr.run import run_scenario  # noqa: E402

LINK_LINE = re.compile(r"carried (\d+) frames to the MCU and (\d+) from it in ([0-9.]+) s")


def timed_run(sc, channel, out, firmware):
    t0 = time.monotonic()
    run_scenario(sc, channel, out, quiet=True, firmware=firmware)
    return time.monotonic() - t0


def link_rate(out):
    """(frames/s to the MCU, from it) from the PIL process's last line, or None."""
    with open(os.path.join(out, "firmware.log")) as f:
        m = LINK_LINE.search(f.read())
    if m is None:
        return None
    to_mcu, from_mcu, wall = int(m.group(1)), int(m.group(2)), float(m.group(3))
    return to_mcu / wall, from_mcu / wall


# An identifier no node of the protocol uses, so the MCU decodes and drops every flood frame.
FLOOD_ID = 0x7FE


def flood(channel, seconds, out):
    """Frames per second the serial line takes towards an idle MCU."""
    import can

    with ProcessGroup(out) as group:
        group.start("firmware", pil.command(channel, ["--mode", "lockstep"], out))
        deadline = time.monotonic() + 60.0
        name = None
        while name is None:
            group.check_alive("firmware")
            if time.monotonic() > deadline:
                raise SystemExit("bench-pil: the emulated MCU did not come up within 60 s")
            time.sleep(0.1)
            with open(group.log_path("firmware")) as f:
                m = re.search(r" as (\S+), routed", f.read())
            name = m.group(1) if m else None
        stats = f"/sys/class/net/{name}/statistics/tx_packets"

        def written():
            with open(stats) as f:
                return int(f.read())

        bus = open_socketcan(channel)
        try:
            msg = can.Message(arbitration_id=FLOOD_ID, data=bytes(8), is_extended_id=False)
            # Fill the line's queue first, then count what it writes while it stays full.
            t_fill = time.monotonic() + 1.0
            while time.monotonic() < t_fill:
                try:
                    bus.send(msg)
                except can.CanOperationError:
                    time.sleep(0.001)
            base, t0 = written(), time.monotonic()
            while time.monotonic() - t0 < seconds:
                try:
                    bus.send(msg)
                except can.CanOperationError:
                    time.sleep(0.001)  # the bus's queue is full: the line is the bottleneck
            group.check_alive("firmware")
            return (written() - base) / (time.monotonic() - t0)
        finally:
            bus.shutdown()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--short", type=float, default=1.0, help="simulated seconds of the short run")
    ap.add_argument("--long", type=float, default=8.0, help="simulated seconds of the long run")
    ap.add_argument("--flood", type=float, default=5.0, help="seconds of the throughput measurement (0: none)")
    ap.add_argument("--out", default=os.path.join("out", "bench-pil"))
    args = ap.parse_args()
    if not 0 < args.short < args.long or args.rounds < 1:
        ap.error("need 0 < --short < --long and --rounds >= 1")
    channel = os.environ.get("OWMR_CAN_CHANNEL", "vcan0").split(",")[0]
    base = scenario.load(paths.scenario("point_to_point.yaml"), kind="point-to-point")
    whole = {"posix": [], "pil": []}
    stepping = {"posix": [], "pil": []}
    rates = []
    with Progress(args.rounds * 4, quiet=False) as progress:
        done = 0
        for r in range(args.rounds):
            # Alternate which goes first, so a drift of the machine's load hits both alike.
            for fw in (("posix", "pil") if r % 2 == 0 else ("pil", "posix")):
                walls = {}
                for d in (args.short, args.long):
                    sc = dict(base, duration_s=d)
                    out = os.path.join(args.out, f"{fw}-{d:g}s-{r}")
                    walls[d] = timed_run(sc, channel, out, fw)
                    done += 1
                    progress.update(done, f"{fw} {d:g} s: {walls[d]:.1f} s wall")
                whole[fw].append(args.long / walls[args.long])
                stepping[fw].append((args.long - args.short) / max(walls[args.long] - walls[args.short], 1e-9))
                if fw == "pil":
                    rate = link_rate(os.path.join(args.out, f"pil-{args.long:g}s-{r}"))
                    if rate is not None:
                        rates.append(rate)
    print(f"bench-pil: the paper's point-to-point task in lockstep, {args.rounds} rounds, "
          f"{args.short:g} s and {args.long:g} s simulated, on {os.environ.get('OWMR_VCAN', 'native')} SocketCAN")
    print(f"{'firmware':10} {'whole run (sim s / wall s)':>28} {'stepping (sim s / wall s)':>27}")
    for fw in ("posix", "pil"):
        print(f"{fw:10} {statistics.median(whole[fw]):28.3f} {statistics.median(stepping[fw]):27.3f}")
    print(f"pil / posix: whole run {statistics.median(whole['pil']) / statistics.median(whole['posix']):.3f}, "
          f"stepping {statistics.median(stepping['pil']) / statistics.median(stepping['posix']):.3f}")
    if rates:
        to_mcu = statistics.median(r[0] for r in rates)
        from_mcu = statistics.median(r[1] for r in rates)
        print(f"serial line (slcan) in the {args.long:g} s PIL run: {to_mcu:.0f} frames/s to the MCU, "
              f"{from_mcu:.0f} frames/s from it, {to_mcu + from_mcu:.0f} in all")
    if args.flood > 0:
        rate = flood(channel, args.flood, os.path.join(args.out, "flood"))
        print(f"serial line (slcan) at its fastest: {rate:.0f} frames/s to an idle MCU "
              f"(8-byte frames of id 0x{FLOOD_ID:X} for {args.flood:g} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
