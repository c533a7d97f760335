#!/usr/bin/env python3
"""make sweep-reference: how the RMS tracking error depends on the moving references' parameters.

Run inside `owmr vcan --` (make sweep-reference does): one guest, the runs one
after another over the bus, each through owmr run's machinery (firmware,
plant and the streaming commander, lockstep). It varies, one at a time from
the shipped scenarios (host_sim/scenarios/circle.yaml, random_target.yaml),
the circle's radius and speed and the walk's speed bound, for BLS and PID at
one seed, and writes OUT/sweep.csv and OUT/sweep.md (the table in
docs/controller.md). Each RMS is recomputed from its run's LCM log.
"""

import argparse
import copy
import csv
import os
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from owmr import paths, scenario  # noqa: E402
from owmr.lcmlog import read_states  # noqa: E402
from owmr.metrics import tracking_summary  # noqa: E402
from owmr.run import run_scenario  # noqa: E402

# (scenario file, block key, parameter, values); the shipped value is among them.
GRID = [
    ("circle.yaml", "circle", "radius", [1.0, 2.0, 3.0]),
    ("circle.yaml", "circle", "speed", [1.0, 1.5]),
    ("random_target.yaml", "random_target", "speed_max", [0.5, 1.0, 1.5]),
]
CONTROLLERS = ("bls", "pid")


def cases():
    """(scenario file, block, parameter, value) of every run, without repeats: the shipped
    scenario appears once, in the first row that holds its value."""
    seen = set()
    for name, block, key, values in GRID:
        base = scenario.load(paths.scenario(name))
        for v in values:
            sc = copy.deepcopy(base)
            sc[block][key] = v
            ident = (name, repr(sorted(sc[block].items())))
            if ident not in seen:
                seen.add(ident)
                yield name, block, key, v


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "reference-sweep"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--channel", default=os.environ.get("OWMR_CAN_CHANNEL", "vcan0"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = []
    todo = [(c, ctrl) for c in cases() for ctrl in CONTROLLERS]
    for i, ((name, block, key, value), ctrl) in enumerate(todo, 1):
        # Load again so that the duration follows the changed parameter.
        data = scenario.read(paths.scenario(name))
        data.setdefault(block, {})[key] = value
        sc = scenario.from_dict(data, name, controller=ctrl, seed=args.seed)
        work = os.path.join(args.out, f"{block}-{key}-{value:g}-{ctrl}")
        print(f"[{i}/{len(todo)}] {name} {block}.{key} = {value:g}, {ctrl.upper()}, "
              f"{sc['duration_s']:.1f} s simulated", flush=True)
        s = tracking_summary(read_states(run_scenario(sc, args.channel, work, quiet=True)))
        rows.append({"reference": block, "parameter": key, "value": value, "controller": ctrl,
                     "seed": args.seed, **{k: sc[block][k] for k in sorted(sc[block])},
                     "duration_s": sc["duration_s"], "rms_m": s["rms_tracking_error_m"],
                     "max_m": s["max_tracking_error_m"]})
    with open(os.path.join(args.out, "sweep.csv"), "w", newline="") as f:
        fields = sorted({k for r in rows for k in r}, key=lambda k: (k not in rows[0], k))
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    lines = ["| reference | parameter | value | duration [s] | RMS BLS [m] | RMS PID [m] | max BLS [m] | max PID [m] |",
             "|---|---|---|---|---|---|---|---|"]
    by = {}
    for r in rows:
        by.setdefault((r["reference"], r["parameter"], r["value"]), {})[r["controller"]] = r
    for (ref, key, value), r in by.items():
        b, p = r["bls"], r["pid"]
        lines.append(f"| {ref} | {key} | {value:g} | {b['duration_s']:.1f} | {b['rms_m']:.4f} | {p['rms_m']:.4f} "
                     f"| {b['max_m']:.3f} | {p['max_m']:.3f} |")
    table = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "sweep.md"), "w") as f:
        f.write(table)
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
