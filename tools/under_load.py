#!/usr/bin/env python3
"""Runs a command with one busy loop per core beside it: `make test-under-load`.

The lockstep suites must give the same verdicts on a loaded machine as on an
idle one (docs/lockstep.md). The hogs are plain CPU-bound processes at the
same priority as the command; they are stopped when the command ends, also on
Ctrl-C. The command's exit status is returned, and the wall time is printed
with the number of hogs.

Usage: under_load.py [--hogs N] -- COMMAND...
"""

import argparse
import os
import signal
import subprocess
import sys
import time

HOG = "while True:\n    pass\n"


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hogs", type=int, default=os.cpu_count() or 1,
                        help="busy loops beside the command (default: the number of cores)")
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command given (under_load.py [--hogs N] -- COMMAND...)")
    if args.hogs < 0:
        parser.error("--hogs must be >= 0")
    hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(args.hogs)]
    print(f"under load: {len(hogs)} busy loop(s) beside: {' '.join(command)}", flush=True)
    t0 = time.monotonic()
    try:
        status = subprocess.call(command)
    except KeyboardInterrupt:
        status = 130
    finally:
        for h in hogs:
            h.send_signal(signal.SIGTERM)
        for h in hogs:
            h.wait()
    print(f"under load: {time.monotonic() - t0:.0f} s with {len(hogs)} busy loop(s), exit status {status}",
          flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
