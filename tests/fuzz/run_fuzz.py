#!/usr/bin/env python3
"""Runs one libFuzzer harness of tests/fuzz: its regressions, then a timed search.

Usage: run_fuzz.py --dir build/fuzz --regressions tests/fuzz/regressions
                   --seconds S --rss-limit-mb M NAME

1. Every input in REGRESSIONS/NAME/ (each one crashed the harness once) is
   run once; any that crashes again fails the run.
2. The harness searches for S seconds from its seeds (DIR/seeds/NAME/) and
   what earlier runs found (DIR/corpus/NAME/, where new inputs are kept),
   with the dictionary tests/fuzz/NAME.dict where there is one,
   under an RSS limit of M MB and a 10 s limit per input. A crash, a leak,
   a timeout or an out-of-memory input stops it; the input is written to
   DIR/crashes/NAME/ and its report to DIR/logs/NAME.log.

It ends with exactly one line, ``fuzz NAME: N execs, K crashes`` (N the
inputs run, regressions included), followed by ``: PATH`` for a crash, and
exits 1 if K > 0. Copy a crash input into REGRESSIONS/NAME/ once it is fixed.
"""

import argparse
import os
import re
import subprocess
import sys

# Longest input per harness: a node session of ~370 records, a CAN frame for
# the codec, a small map image.
MAX_LEN = {"node_rx": 4096, "e2e": 1024, "codec": 64, "map_load": 16384, "scenario": 8192}
HERE = os.path.dirname(os.path.abspath(__file__))
EXECS_RE = re.compile(r"^stat::number_of_executed_units:\s*(\d+)", re.M)
ARTIFACT_RE = re.compile(r"Test unit written to (\S+)")


def regressions(binary, folder, rss, log):
    """Runs each regression input once. Returns (execs, crashed input or None)."""
    inputs = sorted(os.path.join(folder, f) for f in os.listdir(folder)
                    if not f.startswith(".") and f != "README.md") if os.path.isdir(folder) else []
    for i, path in enumerate(inputs):
        r = subprocess.run([binary, f"-rss_limit_mb={rss}", "-timeout=10", path],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace")
        log.write(r.stdout)
        if r.returncode != 0:
            return i + 1, path
    return len(inputs), None


def search(binary, name, args, log):
    """The timed search. Returns (execs, crash input or None, exit status)."""
    corpus = os.path.join(args.dir, "corpus", name)
    crashes = os.path.join(args.dir, "crashes", name)
    os.makedirs(corpus, exist_ok=True)
    os.makedirs(crashes, exist_ok=True)
    cmd = [binary, f"-max_total_time={args.seconds}", f"-rss_limit_mb={args.rss_limit_mb}", "-timeout=10",
           f"-max_len={MAX_LEN.get(name, 4096)}", "-print_final_stats=1", "-detect_leaks=1",
           f"-artifact_prefix={crashes}/"]
    if os.path.exists(os.path.join(HERE, f"{name}.dict")):
        cmd.append(f"-dict={os.path.join(HERE, name + '.dict')}")
    cmd += [corpus, os.path.join(args.dir, "seeds", name)]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace")
    log.write(r.stdout)
    m = EXECS_RE.search(r.stdout)
    a = ARTIFACT_RE.search(r.stdout)
    execs = int(m.group(1)) if m else 0
    if r.returncode != 0 and a is None:
        return execs, f"(no input written; exit {r.returncode}, see the log)", r.returncode
    return execs, (a.group(1) if a else None), r.returncode


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", required=True, help="the harnesses' build folder")
    ap.add_argument("--regressions", required=True, help="folder of NAME/ folders of crash inputs")
    ap.add_argument("--seconds", type=int, default=5, help="time of the search")
    ap.add_argument("--rss-limit-mb", type=int, default=2048)
    ap.add_argument("name")
    args = ap.parse_args(argv)
    if args.seconds < 1:
        ap.error("--seconds must be at least 1")
    binary = os.path.join(args.dir, f"fuzz_{args.name}")
    if not os.access(binary, os.X_OK):
        print(f"error: no harness {binary} (make fuzz-build)", file=sys.stderr)
        return 2
    os.makedirs(os.path.join(args.dir, "logs"), exist_ok=True)
    log_path = os.path.join(args.dir, "logs", f"{args.name}.log")
    with open(log_path, "w") as log:
        execs, crash = regressions(binary, os.path.join(args.regressions, args.name), args.rss_limit_mb, log)
        if crash is None:
            more, crash, _ = search(binary, args.name, args, log)
            execs += more
    if crash is not None:
        with open(log_path) as log:
            report = [line for line in log if line.startswith(("==", "    #", "invariant", "SUMMARY"))]
        sys.stdout.write("".join(report[-40:]))
        print(f"fuzz {args.name}: {execs} execs, 1 crashes: {crash} (log {log_path})", flush=True)
        return 1
    print(f"fuzz {args.name}: {execs} execs, 0 crashes", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
