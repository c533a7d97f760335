#!/usr/bin/env python3
"""make bench-send: how long a one-shot ``owmr send`` takes, against ``import can``.

Runs each command --runs times as a fresh process and prints the median wall
time of each:

- ``python -c "import can"``: the peer, the least any python-can tool costs;
- ``owmr --version``: the CLI's own start-up;
- ``owmr send estop`` on the bus (``OWMR_CAN_CHANNEL`` or --channel) with no
  firmware on it: opening the bus, the frames, and the 0.3 s it listens for a
  confirmation that does not come;
- with --firmware, the same with the firmware (owmr-fw, real-time mode)
  running on the bus, which confirms the e-stop within a FwStatus period;
- ``owmr frame ModeCmd estop=1``: the protocol module without a bus;

and the ratios of ``owmr send estop`` to ``import can`` (the goal is at most
1.5). Run it inside ``owmr vcan --`` (make bench-send does), natively or in
the guest; timings on a shared machine are noisy, hence medians and a ratio
against a peer measured in the same run.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from owmr.progress import Progress  # noqa: E402

GOAL = 1.5


def where():
    """The path `owmr vcan` took (it sets OWMR_VCAN to native or guest)."""
    if os.environ.get("OWMR_VCAN") == "guest":
        return "the QEMU guest (TCG, Debian kernel)"
    return f"{platform.node()} ({platform.release()})"


SEND = "owmr send estop"
SEND_FW = "owmr send estop, firmware up"
PEER = "python -c 'import can'"


def commands(channel, interface=None, fw_channel=None):
    owmr = [sys.executable, "-m", "owmr.cli"]
    bus = ["--channel", channel] + (["--interface", interface] if interface else [])
    cmds = [
        (PEER, [sys.executable, "-c", "import can"]),
        ("owmr --version", owmr + ["--version"]),
        (SEND, owmr + ["send", "estop", *bus]),
        ("owmr frame ModeCmd estop=1", owmr + ["frame", "ModeCmd", "estop=1"]),
    ]
    if fw_channel:
        cmds.append((SEND_FW, owmr + ["send", "estop", "--channel", fw_channel]))
    return cmds


class Firmware:
    """owmr-fw in real-time mode on a channel, for the time of the measurement."""

    def __init__(self, path, channel):
        self.argv = [path, "--channel", channel]

    def __enter__(self):
        self.proc = subprocess.Popen(self.argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True)
        time.sleep(0.5)  # its boot-up; a firmware that failed to start has ended by then
        if self.proc.poll() is not None:
            sys.exit(f"error: {' '.join(self.argv)} ended at once: {self.proc.stderr.read().strip()}")
        return self

    def __exit__(self, *exc):
        self.proc.terminate()
        self.proc.wait(timeout=10)
        return False


def time_once(argv):
    start = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"error: {' '.join(argv)} failed ({done.returncode}): {done.stderr.strip()}")
    return elapsed


def measure(cmds, runs):
    """{label: [seconds per run]}, the commands interleaved so that a slow spell of the
    machine falls on all of them alike."""
    times = {label: [] for label, _ in cmds}
    with Progress(total=runs * len(cmds), unit="run") as progress:
        for i in range(runs):
            for j, (label, argv) in enumerate(cmds):
                progress.update(i * len(cmds) + j, text=label)
                times[label].append(time_once(argv))
        progress.update(runs * len(cmds))
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=7, help="runs of each command (default 7)")
    ap.add_argument("--channel", default=os.environ.get("OWMR_CAN_CHANNEL"),
                    help="the bus for owmr send (default $OWMR_CAN_CHANNEL)")
    ap.add_argument("--interface", help="python-can interface for owmr send (default socketcan; "
                    "`virtual` measures the command without a kernel bus)")
    ap.add_argument("--firmware", metavar="OWMR_FW",
                    help="also measure with this firmware binary running on --fw-channel")
    ap.add_argument("--fw-channel", help="the firmware's bus (default: the second of $OWMR_CAN_CHANNELS)")
    ap.add_argument("--skip", action="append", default=[], metavar="WORD",
                    help="leave out the commands whose label holds WORD (e.g. frame, for a tree without it)")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args()
    if not args.channel:
        sys.exit("error: no CAN channel: run under `owmr vcan --` (make bench-send) or give --channel")
    if args.runs < 1:
        sys.exit("error: --runs must be at least 1")
    fw_channel = None
    if args.firmware:
        fw_channel = args.fw_channel or next(iter(os.environ.get("OWMR_CAN_CHANNELS", "").split(",")[1:]), None)
        if not fw_channel:
            sys.exit("error: --firmware needs a second bus: --fw-channel, or `owmr vcan --buses 2`")
    cmds = [(label, argv) for label, argv in commands(args.channel, args.interface, fw_channel)
            if label in (PEER, SEND) or not any(word in label for word in args.skip)]
    if fw_channel:
        with Firmware(args.firmware, fw_channel):
            times = measure(cmds, args.runs)
    else:
        times = measure(cmds, args.runs)
    medians = {label: statistics.median(t) for label, t in times.items()}
    peer = medians[PEER]
    bus = f"{args.interface or 'socketcan'} {args.channel}"
    print(f"owmr send, one-shot commands on {bus} in {where()}; median of {args.runs} runs")
    for label, _ in cmds:
        print(f"  {label:<28} {medians[label]:7.3f} s  {medians[label] / peer:5.2f} x import can")
    ratio = medians[SEND] / peer
    print(f"send/import-can: {ratio:.2f} without firmware (goal <= {GOAL})")
    if SEND_FW in medians:
        print(f"send/import-can: {medians[SEND_FW] / peer:.2f} with the firmware answering")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"where": where(), "runs": args.runs, "medians_s": medians, "times_s": times,
                       "ratio_send_import_can": ratio}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
