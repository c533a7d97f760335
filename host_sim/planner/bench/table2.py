#!/usr/bin/env python3
"""The paper's Table 2 and its warehouse runs (section 5.2), on both warehouses.

For each map (the warehouse after the paper's geometry, paper_warehouse, and
today's harder warehouse), with the start and goal of its static scenario:

  - Table 2: owmr-plan's A* and JPS on the map downscaled by each k in
    {1, 2, 3, 5, 6, 10, 15} (no inflation, as the paper's figure: a point on
    the map), the median planning time of --repeat plans, and the length of
    the path mapped back to full resolution, with its increase over k = 1;
  - the static and dynamic runs with owmr-hybrid (ideal kinematic robot):
    the A* follower at k = 1 (with the scenario's search, JPS, and with plain
    A*), the hybrid at the scenario's k and FAHP alone,
    each run --repeat times: travel, number of plans, median planning time
    (sum over the run's plans).

Every command is printed before its table, so each number can be reproduced
by hand. --json FILE also writes the numbers as one object.

    table2.py [--repeat N] [--json FILE]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, os.pardir, os.pardir, os.pardir, "tools"))

from owmr import paths, scenario  # noqa: E402
from owmr.errors import OwmrError  # noqa: E402

SCALES = (1, 2, 3, 5, 6, 10, 15)
MAPS = (  # name, static scenario, dynamic scenario
    ("paper_warehouse", "paper_warehouse_static.yaml", "paper_warehouse_dynamic.yaml"),
    ("warehouse", "warehouse_static.yaml", "warehouse_dynamic.yaml"),
)
PAPER_TABLE2 = {1: (2310.6, 0.00), 2: (207.9, 0.14), 3: (59.1, 0.07), 5: (17.9, 0.54),
                6: (12.5, 0.68), 10: (5.1, 1.22), 15: (2.8, 1.22)}  # k: (s, +%)
PAPER_RUNS = {  # (travel m, plans, planning s) of the paper's Tables 3 and section 5.2.2
    ("static", "astar"): (87.94, 1, 2310.6), ("static", "hybrid"): (87.54, 1, 2.8),
    ("static", "fahp"): (106.36, 0, None),
    ("dynamic", "astar"): (52.14, 3, 1947.40), ("dynamic", "hybrid"): (51.0, 3, 2.19),
}
RUNS = (("astar", ["--method", "astar", "--scale", "1"]),  # the A* follower, the scenario's search (JPS)
        ("astar_search", ["--method", "astar", "--scale", "1", "--search", "astar"]),  # plain A*, as the paper
        ("hybrid", ["--method", "hybrid"]), ("fahp", ["--method", "fahp"]))


def rel(path):
    return os.path.relpath(path, paths.ROOT)


def tool(name):
    path = os.path.join(paths.build_dir(), "host_sim", name)
    if not os.access(path, os.X_OK):
        sys.exit(f"error: {rel(path)} is not built: run `make planner fahp`")
    return path


def run_json(cmd, ok=(0,)):
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=paths.ROOT)
    if p.returncode not in ok:
        sys.exit(f"error: {' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    return json.loads(p.stdout)


def table2(plan, yaml_map, start, goal, repeat):
    base = [rel(plan), rel(yaml_map), "--start", "%g,%g" % start, "--goal", "%g,%g" % goal,
            "--json", "--no-path", "--repeat", str(repeat)]
    print(f"    {' '.join(base[:6])} --scale K --method astar|jps --json --repeat {repeat}")
    rows, opt = [], None
    for k in SCALES:
        a = run_json(base + ["--scale", str(k), "--method", "astar"])
        j = run_json(base + ["--scale", str(k), "--method", "jps"])
        opt = a["cost_cells"] if k == 1 else opt
        rows.append({"k": k, "time_ms": a["time_ms"], "jps_ms": j["time_ms"],
                     "length_px": a["cost_cells"], "length_increase_pct": 100 * (a["cost_cells"] / opt - 1)})
    print("| k | paper s | paper +% | A* ms | JPS ms | length px | +% over k = 1 |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        ps, pinc = PAPER_TABLE2[r["k"]]
        print(f"| {r['k']} | {ps} | {pinc:.2f} | {r['time_ms']:.2f} | {r['jps_ms']:.2f} | "
              f"{r['length_px']:.2f} | {r['length_increase_pct']:.2f} |")
    return rows


def runs(hybrid, scenarios, repeat):
    out = {}
    print(f"    {rel(hybrid)} SCENARIO --json --method astar --scale 1 [--search astar] | --method hybrid"
          f" | --method fahp  ({repeat} runs each, median planning ms)")
    print("| run | method | outcome | travel m | plans | planning ms | paper m | paper plans | paper s |")
    print("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for run, sc in scenarios:
        for name, args in RUNS:
            reps = [run_json([rel(hybrid), rel(sc), "--json"] + args, ok=(0, 5, 7, 8))
                    for _ in range(repeat)]
            r = reps[0]
            ms = statistics.median(x["plan_ms_total"] for x in reps)
            row = {"outcome": r["outcome"], "travel_m": r["travel_m"], "plans": len(r["plans"]),
                   "plan_ms": ms, "plan_ms_each": [p["time_ms"] for p in r["plans"]],
                   "scale": r["scale"]}
            out[f"{run}.{name}"] = row
            pm, pp, ps = PAPER_RUNS.get((run, name.split("_")[0]), (None, None, None))
            label = f"{name} (k = {r['scale']})" if name == "hybrid" else name
            print(f"| {run} | {label} | {r['outcome']} | {r['travel_m']:.2f} | {row['plans']} | "
                  f"{ms:.2f} | {pm if pm is not None else '-'} | {pp if pp is not None else '-'} | "
                  f"{ps if ps is not None else '-'} |")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=11, help="runs per figure; times are medians (default 11)")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers into FILE")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        sys.exit("error: --repeat must be at least 1")
    plan, hybrid = tool("owmr-plan"), tool("owmr-hybrid")
    result = {}
    for name, static, dynamic in MAPS:
        try:
            st = scenario.load(paths.scenario(static), kind="map")
            scenario.load(paths.scenario(dynamic), kind="map")
        except OwmrError as exc:
            sys.exit(f"error: {exc}")
        yaml_map = os.path.normpath(os.path.join(os.path.dirname(paths.scenario(static)), st["map"]))
        start, goal = tuple(st["start"][:2]), tuple(st["goal"][:2])
        print(f"\n## {name}: Table 2, {static}'s start {start} and goal {goal}")
        rows = table2(plan, yaml_map, start, goal, args.repeat)
        print(f"\n## {name}: the static and dynamic runs")
        result[name] = {"table2": rows, "runs": runs(
            hybrid, (("static", paths.scenario(static)), ("dynamic", paths.scenario(dynamic))), args.repeat)}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
