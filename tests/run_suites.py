#!/usr/bin/env python3
"""Runs owmr's test suites and prints one closing line "N passed, N failed".

Usage: run_suites.py SUITE...

Each SUITE is a make target ``suite-SUITE`` (defined by a layer's .mk file).
Its output is streamed and also kept in build/test-logs/SUITE.log. Counts are
read from the runners' own summaries: Unity's "N Tests N Failures N Ignored"
(summed over every Unity binary the suite ran) and pytest's closing
"N passed, N failed, N skipped, N errors in T s" line. A suite that exits
non-zero without reporting a failure, or reports no test at all, counts as
one failure, so nothing fails silently.
"""

import os
import re
import subprocess
import sys

UNITY_RE = re.compile(r"^(\d+) Tests (\d+) Failures (\d+) Ignored", re.M)
PYTEST_RE = re.compile(r"^=*\s*((?:\d+ (?:passed|failed|skipped|errors?|xfailed|xpassed|deselected|warnings?)(?:, )?)+) in [\d.]+s", re.M)
PYTEST_PART_RE = re.compile(r"(\d+) (passed|failed|skipped|errors?|xfailed|xpassed)")


def count(output):
    """Returns (passed, failed, skipped, found) from a suite's output."""
    passed = failed = skipped = 0
    found = False
    for tests, failures, ignored in UNITY_RE.findall(output):
        found = True
        tests, failures, ignored = int(tests), int(failures), int(ignored)
        passed += tests - failures - ignored
        failed += failures
        skipped += ignored
    for summary in PYTEST_RE.findall(output):
        found = True
        for n, kind in PYTEST_PART_RE.findall(summary):
            n = int(n)
            if kind in ("passed", "xfailed"):
                passed += n
            elif kind in ("failed", "error", "errors", "xpassed"):
                failed += n
            elif kind == "skipped":
                skipped += n
    return passed, failed, skipped, found


def run_suite(name, log_dir):
    cmd = [os.environ.get("MAKE", "make"), "--no-print-directory", f"suite-{name}"]
    print(f"==> suite {name}", flush=True)
    chunks = []
    with open(os.path.join(log_dir, f"{name}.log"), "w") as log:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
        for line in proc.stdout:
            sys.stdout.write(line)
            log.write(line)
            chunks.append(line)
        status = proc.wait()
    passed, failed, skipped, found = count("".join(chunks))
    if status != 0 and failed == 0:
        print(f"suite {name}: exited {status} without a failing test; counted as one failure")
        failed = 1
    elif not found:
        print(f"suite {name}: reported no test; counted as one failure")
        failed = 1
    return passed, failed, skipped


def main(argv):
    if not argv:
        print("usage: run_suites.py SUITE...", file=sys.stderr)
        return 2
    log_dir = os.path.join(os.environ.get("BUILD", "build"), "test-logs")
    os.makedirs(log_dir, exist_ok=True)
    totals = [0, 0, 0]
    rows = []
    for name in argv:
        result = run_suite(name, log_dir)
        rows.append((name, *result))
        totals = [t + r for t, r in zip(totals, result)]
    print()
    print(f"{'suite':<20} {'passed':>7} {'failed':>7} {'skipped':>8}")
    for name, p, f, s in rows:
        print(f"{name:<20} {p:>7} {f:>7} {s:>8}")
    line = f"{totals[0]} passed, {totals[1]} failed"
    if totals[2]:
        line += f", {totals[2]} skipped"
    print(line)
    return 1 if totals[1] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
