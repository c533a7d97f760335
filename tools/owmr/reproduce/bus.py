"""The headline runs of ``owmr reproduce``, every one over a CAN bus.

Run under ``owmr vcan --`` (``owmr reproduce`` starts it so): each run is the
``owmr run`` of its scenario, with the real firmware node, plant or world and
planners as their own processes on the bus, in lockstep, seed 1:

- the tracking tasks: point_to_point, circle and random_target, BLS and PID;
- the valet lot: valet_independent and valet_interacting, with the A*-FAHP
  hybrid and with the A* path follower at full resolution (the paper's
  comparison);
- closed-loop planning: paper_warehouse_static with 3 % localisation noise,
  the hybrid against the A* path follower (is the hybrid's any-angle route
  shorter than grid A*'s when the robot has to drive it?).

The processes are the -O2 builds (``--binaries release``, owmr.paths): a
lockstep run's log does not depend on the build, and the SIL, itself -O2,
is checked against these logs byte for byte. Each run's folder is ``OUT/runs/NAME`` (its ``run.lcmlog`` and the processes'
logs); the figures of all of them go to ``OUT/parts/bus.json``, written after
every run, so a run that fails or an interrupted stage loses nothing done
before it. ``--only NAME...`` runs some of them (the rest of bus.json kept).

    python -m owmr.reproduce.bus --out out/reproduce [--only circle.bls ...]
"""

import argparse
import json
import os
import sys
import time

from .. import scenario
from ..errors import OwmrError, UsageError
from ..paths import ROOT, scenario as scenario_path
from . import write_json

TRACKING = ("p2p", "circle", "random_target")
TRACKING_FILES = {"p2p": "point_to_point.yaml", "circle": "circle.yaml", "random_target": "random_target.yaml"}
CONTROLLERS = ("bls", "pid")
VALET_FILES = {"independent": "valet_independent.yaml", "interacting": "valet_interacting.yaml"}
# The planner methods of a map run: (method, scale) given to the scenario; None keeps the file's.
METHODS = {"hybrid": (None, None), "astar": ("astar", 1)}
CLOSED_LOOP_FILE = "paper_warehouse_static.yaml"
CLOSED_LOOP_NOISE = 0.03
# The localisation error grows with the distance from the start (3 % of it, docs/plant.md):
# about 2 m at the end of the warehouse route, so the planner, which sees the measured pose,
# cannot hold its goal tolerance there and circles. The run is capped at CLOSED_LOOP_S
# (the hybrid arrives in about 103 s), and a route ends where the true pose first
# comes within ARRIVAL_M of the goal.
CLOSED_LOOP_S = 112.0
ARRIVAL_M = 1.0


def runs():
    """Every headline run: a list of dicts name, kind (tracking | map), file and overrides."""
    out = []
    for task in TRACKING:
        for ctrl in CONTROLLERS:
            out.append({"name": f"{task}.{ctrl}", "kind": "tracking", "file": TRACKING_FILES[task],
                        "controller": ctrl})
    for mode, path in VALET_FILES.items():
        for method in METHODS:
            out.append({"name": f"valet.{mode}.{method}", "kind": "map", "file": path, "method": method})
    for method in METHODS:
        out.append({"name": f"closed_loop.{method}", "kind": "map", "file": CLOSED_LOOP_FILE, "method": method,
                    "noise": CLOSED_LOOP_NOISE, "duration": CLOSED_LOOP_S})
    return out


def run_dir(out, name):
    return os.path.join(out, "runs", *name.split("."))


def _tracking(spec, channel, work):
    from ..lcmlog import read_states
    from ..metrics import summary, tracking_summary
    from ..run import run_scenario

    sc = scenario.load(scenario_path(spec["file"]), kind="point-to-point", controller=spec["controller"])
    log = run_scenario(sc, channel, work, quiet=True)
    states = read_states(log)
    if len(states["t"]) == 0:
        raise OwmrError(f"{log}: the run logged no state")
    figs = tracking_summary(states) if scenario.is_reference(sc) else summary(states)
    return log, {"seed": int(sc["seed"]), "controller": sc["controller"],
                 "localisation_noise": float(sc["localisation_noise"]), **figs}


def _map(spec, channels, work):
    from ..run_planner import derived_scenario, load_map_scenario, robots_of, run_map_scenario

    sc = load_map_scenario(scenario_path(spec["file"]), localisation_noise=spec.get("noise"),
                           duration_s=spec.get("duration"))
    method, scale = METHODS[spec["method"]]
    if method is not None:
        sc = derived_scenario(sc, work, method=method, scale=scale)
    r = run_map_scenario(sc, channels, work, quiet=True)
    keep = ("name", "reached", "planner_status", "simulated_s", "travel_m", "plans", "replans", "subgoals",
            "min_clearance_m", "min_separation_m", "closest", "final_goal_distance_m", "steps")
    robots = [{k: fig.get(k) for k in keep} for fig in r["robots"]]
    arrivals = arrival(r["log"], robots_of(sc))
    for fig in robots:
        fig.update(arrivals[fig["name"]])
        for k, v in fig.items():
            if isinstance(v, float) and v != v:  # NaN: no neighbour, no obstacle in range
                fig[k] = None
    return r["log"], {"seed": int(sc["seed"]), "method": spec["method"], "scenario": spec["file"],
                      "localisation_noise": float(sc["localisation_noise"]), "wall_s": r["wall_s"],
                      "robots": robots}


def arrival(log, robots, radius=ARRIVAL_M):
    """Per robot name: arrival_s, the first time its true position is within radius of its goal
    (None if never), and travel_to_arrival_m, the distance its true pose travelled until then."""
    import numpy as np

    from ..lcmlog import read_fleet

    fleet = read_fleet(log)
    out = {}
    for rb in robots:
        s = fleet[rb["name"]]["states"]
        near = np.nonzero(np.hypot(s["x"] - rb["goal"][0], s["y"] - rb["goal"][1]) <= radius)[0]
        if len(near) == 0:
            out[rb["name"]] = {"arrival_s": None, "travel_to_arrival_m": None}
            continue
        k = int(near[0])
        travel = float(np.sum(np.hypot(np.diff(s["x"][:k + 1]), np.diff(s["y"][:k + 1]))))
        out[rb["name"]] = {"arrival_s": float(s["t"][k] - s["t"][0]), "travel_to_arrival_m": travel}
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m owmr.reproduce.bus", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="the reproduction's folder")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME", help="run only these")
    parser.add_argument("--binaries", choices=("sanitized", "release"), default="release",
                        help="the firmware, world and planner builds to run (default release: -O2, the "
                             "sanitized builds' bytes, faster; owmr.paths)")
    args = parser.parse_args(argv)
    os.environ["OWMR_BINARIES"] = args.binaries
    todo = runs()
    names = [r["name"] for r in todo]
    if args.only:
        bad = [n for n in args.only if n not in names]
        if bad:
            print(f"error: --only: no run named {', '.join(bad)} (runs: {', '.join(names)})", file=sys.stderr)
            return 2
        todo = [r for r in todo if r["name"] in args.only]
    channels = [c for c in os.environ.get("OWMR_CAN_CHANNELS", "").split(",") if c] or \
        [c for c in [os.environ.get("OWMR_CAN_CHANNEL")] if c]
    if not channels:
        print("error: no CAN channel: run under `owmr vcan --` (it sets OWMR_CAN_CHANNEL)", file=sys.stderr)
        return 2
    parts = os.path.join(args.out, "parts")
    os.makedirs(parts, exist_ok=True)
    path = os.path.join(parts, "bus.json")
    doc = {"runs": {}}
    if os.path.exists(path):
        with open(path) as f:
            doc = json.load(f)
    failed = 0
    for i, spec in enumerate(todo, 1):
        work = run_dir(args.out, spec["name"])
        print(f"bus {i}/{len(todo)}: {spec['name']} ({spec['file']}) ...", flush=True)
        t0 = time.monotonic()
        try:
            log, figs = _tracking(spec, channels[0], work) if spec["kind"] == "tracking" else \
                _map(spec, channels, work)
            entry = {"status": "ok", "log": os.path.relpath(log, ROOT), **figs}
        except (OwmrError, UsageError) as exc:
            failed += 1
            entry = {"status": "error", "error": str(exc).strip()}
        entry["wall_s"] = round(time.monotonic() - t0, 1)
        doc["runs"][spec["name"]] = entry
        write_json(path, doc)
        what = entry.get("error", "").splitlines()[0] if entry["status"] != "ok" else _line(entry)
        print(f"bus {i}/{len(todo)}: {spec['name']}: {what} ({entry['wall_s']:.0f} s wall)", flush=True)
    return 1 if failed else 0


def _line(entry):
    if "rms_tracking_error_m" in entry:
        return f"RMS tracking error {entry['rms_tracking_error_m']:.4f} m"
    if "rms_distance_error_m" in entry:
        return f"RMS distance error {entry['rms_distance_error_m']:.3f} m"
    def arrived(r):
        if r.get("arrival_s") is None:
            return f"never within {ARRIVAL_M:g} m of its goal"
        return f"within {ARRIVAL_M:g} m of its goal at {r['arrival_s']:.1f} s after {r['travel_to_arrival_m']:.2f} m"

    return ", ".join(f"{r['name'] or 'robot'} {'reached' if r['reached'] else 'did NOT reach'} its goal, "
                     f"{r['travel_m']:.2f} m, {arrived(r)}" for r in entry["robots"])


if __name__ == "__main__":
    sys.exit(main())
