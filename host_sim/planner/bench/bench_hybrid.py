#!/usr/bin/env python3
"""Replanning time of the A*-FAHP hybrid against A* at full resolution.

Runs each scenario with owmr-hybrid, in the same process run, as
  - astar  k=1   the A* follower replanning at full resolution (the paper's
                 "original A*"),
  - hybrid k=scenario's scale and k=15 (the paper's factor),
  - fahp         FAHP alone (no plans),
each with the A* and the JPS search, several times, and prints the median
planning time (sum over the run's plans), the median time per plan, the
number of plans, the travel distance and the ratio to the full-resolution A*
of the same search. The paper's figures are printed beside ours.

    bench_hybrid.py --tool build/host_sim/owmr-hybrid SCENARIO.yaml...
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, os.pardir, os.pardir, os.pardir, "tools"))

from owmr import scenario  # noqa: E402
from owmr.errors import OwmrError  # noqa: E402

PAPER = {
    "warehouse_static": "paper (MATLAB, 800x600): A* 2310.6 s, 87.94 m; FAHP -, 106.36 m; "
                        "A*-FAHP (k=15) 2.8 s, 87.54 m",
    "warehouse_dynamic": "paper (MATLAB, 800x600): A* replans 1348.12 + 577.13 + 22.15 = 1947.40 s, "
                         "52.14 m; A*-FAHP 1.18 + 0.82 + 0.19 = 2.19 s, 51.0 m",
}


def run(tool, scenario, method, scale, search):
    cmd = [tool, scenario, "--json", "--method", method, "--search", search]
    if scale:
        cmd += ["--scale", str(scale)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 5, 7, 8):
        sys.exit(f"error: {' '.join(cmd)} failed: {p.stderr.strip()}")
    return json.loads(p.stdout)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tool", required=True)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("scenarios", nargs="+")
    args = ap.parse_args(argv)
    try:
        for sc in args.scenarios:
            scenario.load(sc, kind="map")
    except OwmrError as exc:
        sys.exit(f"error: {exc}")
    for sc in args.scenarios:
        name = os.path.splitext(os.path.basename(sc))[0]
        base = run(args.tool, sc, "hybrid", None, "jps")
        own_k = base["scale"]
        print(f"\n== {name} ({args.repeat} runs each, medians)")
        print(f"{'method':<8} {'search':<6} {'k':>3} {'outcome':<8} {'plans':>5} {'plan ms':>9} "
              f"{'ms/plan':>8} {'x A* k=1':>9} {'travel m':>9} {'min clr m':>9}")
        ref = {}
        rows = [("astar", 1), ("hybrid", own_k), ("hybrid", 15), ("fahp", 1)]
        if own_k == 15:
            rows.remove(("hybrid", 15))
        for search in ("astar", "jps"):
            for method, k in rows:
                if method == "fahp" and search == "jps":
                    continue
                reps = [run(args.tool, sc, method, k, search) for _ in range(args.repeat)]
                r = reps[0]
                total = statistics.median(x["plan_ms_total"] for x in reps)
                per = statistics.median(p["time_ms"] for x in reps for p in x["plans"]) if r["plans"] else 0.0
                if method == "astar":
                    ref[search] = total
                ratio = f"{ref[search] / total:9.1f}" if method == "hybrid" and total > 0 else f"{'-':>9}"
                print(f"{method:<8} {search if method != 'fahp' else '-':<6} {k if method != 'fahp' else '-':>3} "
                      f"{r['outcome']:<8} {len(r['plans']):>5} {total:9.3f} {per:8.3f} {ratio} "
                      f"{r['travel_m']:9.2f} {r['min_clearance_m']:9.3f}")
        if name in PAPER:
            print(PAPER[name])
        print("(x A* k=1: how many times less planning time than A* at full resolution, same search)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
