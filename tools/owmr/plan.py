"""``owmr plan MAP.yaml --start X,Y --goal X,Y``: plan once and print the result.

Runs the C planner tool ``owmr-plan`` (built by ``make planner`` into
build/host_sim/; the environment variable OWMR_PLAN overrides the path) and
prints its JSON (``--json``) or a short summary. Coordinates are metres in
the ROS map frame of the map: ``origin`` is the pose of the lower-left pixel
and y points up. Write a negative coordinate as ``--start=-1.5,2``.

Exit status: 0 planned, 2 bad argument, 3 bad map, 4 start or goal outside
the map or in an obstacle, 5 goal unreachable, 6 method not available.
"""

import argparse
import json
import os
import subprocess

from .errors import OwmrError, UsageError

METHODS = ("astar", "jps", "fahp", "hybrid")


def default_tool():
    here = os.path.dirname(os.path.abspath(__file__))
    return os.environ.get("OWMR_PLAN") or os.path.join(
        here, os.pardir, os.pardir, "build", "host_sim", "owmr-plan"
    )


def point(text):
    """'X,Y' in metres -> (x, y)."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise UsageError(f"expected X,Y in metres, not {text!r}") from None


def positive_int(text):
    try:
        k = int(text)
    except ValueError:
        k = 0
    if k < 1:
        raise UsageError(f"--scale must be an integer >= 1, not {text!r}")
    return k


def radius(text):
    try:
        r = float(text)
    except ValueError:
        r = -1.0
    if not r >= 0.0 or r == float("inf"):
        raise UsageError(f"--robot-radius must be a number >= 0 (metres), not {text!r}")
    return r


def add_subparser(subparsers):
    p = subparsers.add_parser(
        "plan",
        help="plan a path once on a ROS map (A*, JPS, FAHP or the hybrid)",
        description="Plans a path on a ROS map_server map (YAML + PGM/PNG) and prints it. "
        "--method astar returns the raw grid-optimal path through cell centres, "
        "unsmoothed; jps returns a path of the same optimal cost, faster.",
    )
    p.add_argument("map", metavar="MAP.yaml", help="map_server YAML file")
    p.add_argument("--start", required=True, type=str, help="start X,Y in metres (map frame)")
    p.add_argument("--goal", required=True, type=str, help="goal X,Y in metres (map frame)")
    p.add_argument("--method", choices=METHODS, default="astar", help="planning method (default astar)")
    p.add_argument("--scale", type=str, default="1", help="downscaling factor K >= 1 (default 1)")
    p.add_argument("--robot-radius", type=str, default=None,
                   help="inflate obstacles by R metres (default: the scenario's, else 0)")
    p.add_argument("--scenario", default=None, help="scenario YAML (fahp, hybrid; robot radius)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--png", metavar="FILE", default=None, help="draw the map and the path into FILE")
    p.add_argument("--tool", default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def scenario_radius(path):
    """robot_radius from a scenario YAML, or None when it has none."""
    import yaml

    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as exc:
        raise UsageError(f"cannot read scenario {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise UsageError(f"{path}: malformed YAML: {exc}") from None
    if not isinstance(doc, dict):
        raise UsageError(f"{path}: a scenario must be a YAML mapping")
    r = doc.get("robot_radius")
    if r is None and isinstance(doc.get("robot"), dict):
        r = doc["robot"].get("radius")
    return None if r is None else radius(str(r))


def plan(map_yaml, start, goal, method="astar", scale=1, robot_radius=0.0, png=None,
         scenario=None, tool=None, repeat=1, with_path=True):
    """Runs owmr-plan; returns its JSON result as a dict or raises OwmrError."""
    tool = tool or default_tool()
    if not os.access(tool, os.X_OK):
        raise OwmrError(f"the planner tool is not built ({tool}): run `make planner`")
    cmd = [tool, map_yaml, f"--start={start[0]!r},{start[1]!r}", f"--goal={goal[0]!r},{goal[1]!r}",
           "--method", method, "--scale", str(scale), "--robot-radius", repr(float(robot_radius)),
           "--json", "--repeat", str(repeat)]
    if not with_path:
        cmd.append("--no-path")
    if png:
        cmd += ["--png", png]
    if scenario:
        cmd += ["--scenario", scenario]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        msg = proc.stderr.strip().splitlines()
        msg = [m for m in msg if m.startswith("owmr-plan: error: ")] or msg or [f"exit {proc.returncode}"]
        err = OwmrError(msg[-1].replace("owmr-plan: error: ", ""))
        err.exit_code = proc.returncode
        raise err
    try:
        return json.loads(proc.stdout)
    except json.JSONDecodeError:
        raise OwmrError("owmr-plan printed no valid JSON") from None


def run(args):
    start, goal = point(args.start), point(args.goal)
    scale = positive_int(args.scale)
    if args.robot_radius is not None:
        r = radius(args.robot_radius)
    elif args.scenario:
        r = scenario_radius(args.scenario) or 0.0
    else:
        r = 0.0
    res = plan(args.map, start, goal, method=args.method, scale=scale, robot_radius=r,
               png=args.png, scenario=args.scenario, tool=args.tool)
    if args.json:
        print(json.dumps(res))
    else:
        print(f"{res['method']}: {res['length_m']:.3f} m through {res['n_points']} points, "
              f"{res['expanded']} nodes expanded, {res['time_ms']:.3f} ms")
        print(f"map {res['map']}: {res['width']}x{res['height']} cells of {res['resolution']:.3f} m, "
              f"scale {res['scale']}, robot radius {res['robot_radius']:.3f} m")
        if args.png:
            print(f"picture: {args.png}")
    return 0
