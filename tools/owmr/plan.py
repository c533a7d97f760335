"""``owmr plan MAP.yaml --start X,Y --goal X,Y``: plan once and print the result.

Runs the C planner tool ``owmr-plan`` (built by ``make setup`` into
build/host_sim/; the environment variable OWMR_PLAN overrides the path) and
prints its JSON (``--json``) or a short summary. Coordinates are metres in
the ROS map frame of the map: ``origin`` is the pose of the lower-left pixel
and y points up. Write a negative coordinate as ``--start=-1.5,2``.

``--png FILE`` draws the plan with metric axes, a scale bar, the obstacles
and the inflated obstacles, the path or the numbered sub-goals and a legend
(owmr.plan_figure), from the configuration space the tool writes with
``--cspace``; a plan that fails is drawn too, with its reason. ``--raw-png
FILE`` is the tool's own picture, one pixel per cell.

Exit status: 0 planned, 2 bad argument, 3 bad map, 4 start or goal outside
the map or in an obstacle, 5 goal unreachable, 6 method not available.
"""

import argparse
import json
import os
import re
import subprocess
import sys

from . import ctypes_layout
from .argtypes import finite_float
from .errors import OwmrError, UsageError
from .files import check_regular

METHODS = ("astar", "jps", "fahp", "hybrid")


def default_tool():
    here = os.path.dirname(os.path.abspath(__file__))
    return os.environ.get("OWMR_PLAN") or os.path.join(
        here, os.pardir, os.pardir, "build", "host_sim", "owmr-plan"
    )


def point(text):
    """'X,Y' in metres -> (x, y), both finite."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return finite_float(parts[0]), finite_float(parts[1])
    except (ValueError, argparse.ArgumentTypeError):
        raise UsageError(f"expected X,Y in metres (two finite numbers), not {text!r}") from None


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
    p.add_argument("--start", required=True, metavar="X,Y", help="start X,Y in metres (map frame)")
    p.add_argument("--goal", required=True, metavar="X,Y", help="goal X,Y in metres (map frame)")
    p.add_argument("--method", choices=METHODS, default="astar", help="planning method (default astar)")
    p.add_argument("--scale", default="1", metavar="K", help="downscaling factor K >= 1 (default 1)")
    p.add_argument("--robot-radius", default=None, metavar="R",
                   help="inflate obstacles by R metres (default: the scenario's, else 0)")
    p.add_argument("--scenario", default=None, metavar="FILE", help="scenario YAML (fahp, hybrid; robot radius)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--png", metavar="FILE", default=None,
                   help="draw the plan into FILE: metric axes, scale bar, obstacles and inflated obstacles, "
                   "path or numbered sub-goals, legend (also for a plan that fails)")
    p.add_argument("--raw-png", metavar="FILE", default=None,
                   help="the planner tool's own picture into FILE: one pixel per cell, path red, start green, "
                   "goal blue")
    p.add_argument("--tool", default=None, help=argparse.SUPPRESS)
    # Let "--start -1.5,2" through: argparse takes only plain numbers like
    # "-1.5" for negative values, and an X,Y pair is not one.
    p._negative_number_matcher = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[0-9.eE+-]*,[0-9.eE+-]*$")
    p.set_defaults(func=run)


def plan(map_yaml, start, goal, method="astar", scale=1, robot_radius=0.0, png=None,
         scenario=None, tool=None, repeat=1, with_path=True, cspace=None):
    """Runs owmr-plan; returns its JSON result as a dict or raises OwmrError. png is the tool's
    own picture; cspace a file for the configuration space (owmr.plan_figure.read_cspace)."""
    tool = tool or default_tool()
    if not os.access(tool, os.X_OK):
        raise OwmrError(f"the planner tool is not built ({tool}): run `make setup`")
    cmd = [tool, map_yaml, f"--start={start[0]!r},{start[1]!r}", f"--goal={goal[0]!r},{goal[1]!r}",
           "--method", method, "--scale", str(scale), "--robot-radius", repr(float(robot_radius)),
           "--json", "--repeat", str(repeat)]
    if not with_path:
        cmd.append("--no-path")
    if png:
        cmd += ["--png", png]
    if cspace:
        cmd += ["--cspace", cspace]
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
    wrong = check_regular(args.map)
    if wrong is not None:
        raise UsageError(f"{args.map}: {wrong}")
    start, goal = point(args.start), point(args.goal)
    scale = positive_int(args.scale)
    r = radius(args.robot_radius) if args.robot_radius is not None else None
    sc = None
    if args.scenario and (r is None or args.png):  # its robot radius, its obstacles for the picture
        from .scenario import load

        sc = load(args.scenario, kind="map")
    if r is None:
        r = sc["robot_radius"] if sc is not None else 0.0
    request = dict(method=args.method, scale=scale, robot_radius=r, png=args.raw_png,
                   scenario=args.scenario, tool=args.tool)
    if args.png:
        res = _plan_and_draw(args.map, start, goal, args.png, request, sc["obstacles"] if sc is not None else ())
    else:
        res = plan(args.map, start, goal, **request)
    if args.json:
        print(json.dumps(res))
    else:
        print(f"{res['method']}: {res['length_m']:.3f} m through {res['n_points']} points, "
              f"{res['expanded']} nodes expanded, {res['time_ms']:.3f} ms")
        print(f"map {res['map']}: {res['width']}x{res['height']} cells of {res['resolution']:.3f} m, "
              f"scale {res['scale']}, robot radius {res['robot_radius']:.3f} m")
        for picture in (args.png, args.raw_png):
            if picture:
                print(f"picture: {picture}")
    return 0


def _plan_and_draw(map_yaml, start, goal, png, request, obstacles=()):
    """plan() with the picture of owmr.plan_figure in png (with the scenario's obstacles); a plan
    that fails for its start, goal or route (exit 4, 5) is drawn with the reason before its error
    is raised."""
    import tempfile

    from . import plan_figure as pf

    with tempfile.TemporaryDirectory(prefix="owmr-plan-") as tmp:
        cspace_file = os.path.join(tmp, "cspace.pgm")
        try:
            res = plan(map_yaml, start, goal, cspace=cspace_file, **request)
        except OwmrError as exc:
            if getattr(exc, "exit_code", None) in (4, 5) and os.path.isfile(cspace_file):
                failed = {"method": request["method"], "map": map_yaml, "start": list(start),
                          "goal": list(goal), "scale": request["scale"], "robot_radius": request["robot_radius"]}
                pf.write_plan_png(failed, pf.read_cspace(cspace_file), png, error=str(exc), obstacles=obstacles)
                print(f"picture: {png}", file=sys.stderr)
            raise
        pf.write_plan_png(res, pf.read_cspace(cspace_file), png, obstacles=obstacles)
    return res


# ---- the C library from Python (ctypes), for tests and benchmarks -----------

PLAN_STATUS = {
    0: "ok", -1: "invalid argument", -2: "out of memory", -3: "bad map",
    -4: "start is outside the map", -5: "start is inside an obstacle",
    -6: "goal is outside the map", -7: "goal is inside an obstacle",
    -8: "goal is unreachable from start", -9: "method not available",
}


def default_library():
    here = os.path.dirname(os.path.abspath(__file__))
    return os.environ.get("OWMR_PLANNER_LIB") or os.path.join(
        here, os.pardir, os.pardir, "build", "host_sim", "libowmr_planner.so"
    )


class PlanError(OwmrError):
    """A planning call returned a negative status (in .status)."""

    def __init__(self, status):
        super().__init__(PLAN_STATUS.get(status, f"status {status}"))
        self.status = status


class GridPlanner:
    """Plans on numpy occupancy arrays with libowmr_planner.so.

    ``blocked[y, x]`` is truthy for an obstacle, row 0 the BOTTOM row (the
    grid_t convention, y up). Results are dicts with ``cells`` (an (n, 2)
    array of x, y), ``cost`` (cells), ``length_m``, ``expanded``, ``time_ms``.
    One workspace is reused between calls, as a planner process would.
    The ctypes mirrors of grid_t, grid_cell_t and plan_path_t are checked
    against the library's layout table on load (ctypes_layout.LayoutError).
    """

    def __init__(self, lib_path=None):
        import ctypes as C

        self.C = C

        class Grid(C.Structure):
            _fields_ = [("width", C.c_int32), ("height", C.c_int32), ("resolution", C.c_double),
                        ("origin_x", C.c_double), ("origin_y", C.c_double),
                        ("cells", C.POINTER(C.c_uint8))]

        class Cell(C.Structure):
            _fields_ = [("x", C.c_int32), ("y", C.c_int32)]

        class Path(C.Structure):
            _fields_ = [("cells", C.POINTER(Cell)), ("xy", C.POINTER(C.c_double)),
                        ("n", C.c_size_t), ("cap", C.c_size_t), ("cost", C.c_double),
                        ("length_m", C.c_double), ("expanded", C.c_uint64),
                        ("time_ms", C.c_double)]

        self.Grid, self.Cell, self.Path = Grid, Cell, Path
        path = lib_path or default_library()
        if not os.path.isfile(path):
            raise OwmrError(f"the planner library is not built ({path}): run `make setup`")
        lib = self.lib = C.CDLL(path)
        ctypes_layout.check(lib, "planner_layout", {"grid_t": Grid, "grid_cell_t": Cell,
                                                    "plan_path_t": Path})
        G, P = C.POINTER(Grid), C.POINTER(Path)
        lib.plan_ws_create.restype = C.c_void_p
        lib.plan_ws_destroy.argtypes = [C.c_void_p]
        for name in ("astar_plan", "jps_plan"):
            fn = getattr(lib, name)
            fn.argtypes = [G, Cell, Cell, C.c_void_p, P]
            fn.restype = C.c_int
        lib.plan_downscaled.argtypes = [G, C.c_int32, C.c_void_p, Cell, Cell, C.c_void_p, P]
        lib.plan_downscaled.restype = C.c_int
        lib.plan_path_free.argtypes = [P]
        lib.grid_inflate.argtypes = [G, G, C.c_double]
        lib.grid_inflate.restype = C.c_int
        lib.grid_downscale.argtypes = [G, G, C.c_int32]
        lib.grid_downscale.restype = C.c_int
        lib.grid_free.argtypes = [G]
        lib.map_load.argtypes = [C.c_char_p, G, C.c_char_p]
        lib.map_load.restype = C.c_int
        self.ws = lib.plan_ws_create()
        self.search = {"astar": C.cast(lib.astar_plan, C.c_void_p),
                       "jps": C.cast(lib.jps_plan, C.c_void_p)}

    def close(self):
        if self.ws:
            self.lib.plan_ws_destroy(self.ws)
            self.ws = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def _grid(self, blocked, resolution=1.0, origin=(0.0, 0.0)):
        import numpy as np

        arr = np.ascontiguousarray(np.asarray(blocked) != 0, dtype=np.uint8)
        h, w = arr.shape
        g = self.Grid(w, h, resolution, origin[0], origin[1],
                      arr.ctypes.data_as(self.C.POINTER(self.C.c_uint8)))
        return g, arr  # keep arr alive while g is used

    def _take(self, grid_struct):
        import numpy as np

        g = grid_struct
        out = np.ctypeslib.as_array(g.cells, shape=(g.height, g.width)).copy()
        self.lib.grid_free(self.C.byref(g))
        return out

    def plan(self, blocked, start, goal, method="astar", scale=1, resolution=1.0):
        """start/goal are (x, y) cells. Raises PlanError on a negative status."""
        import numpy as np

        C = self.C
        g, keep = self._grid(blocked, resolution)
        p = self.Path()
        s, t = self.Cell(*start), self.Cell(*goal)
        if scale == 1:
            rc = getattr(self.lib, f"{method}_plan")(C.byref(g), s, t, self.ws, C.byref(p))
        else:
            rc = self.lib.plan_downscaled(C.byref(g), scale, self.search[method], s, t, self.ws,
                                          C.byref(p))
        try:
            if rc != 0:
                err = PlanError(rc)
                err.expanded = p.expanded
                raise err
            cells = np.array([(p.cells[i].x, p.cells[i].y) for i in range(p.n)], dtype=np.int64)
            return {"cells": cells, "cost": p.cost, "length_m": p.length_m,
                    "expanded": int(p.expanded), "time_ms": p.time_ms}
        finally:
            self.lib.plan_path_free(C.byref(p))
            del keep

    def time_plan(self, blocked, start, goal, method="astar", repeat=5, scale=1):
        """Median wall time (ms, perf_counter around the C call), cost and expanded
        nodes of `repeat` searches; scale > 1 goes through plan_downscaled."""
        import statistics
        import time

        C = self.C
        g, keep = self._grid(blocked)
        fn = getattr(self.lib, f"{method}_plan")
        p = self.Path()
        s, t = self.Cell(*start), self.Cell(*goal)
        times = []
        try:
            for _ in range(repeat):
                t0 = time.perf_counter()
                if scale == 1:
                    rc = fn(C.byref(g), s, t, self.ws, C.byref(p))
                else:
                    rc = self.lib.plan_downscaled(C.byref(g), scale, self.search[method], s, t,
                                                  self.ws, C.byref(p))
                times.append((time.perf_counter() - t0) * 1e3)
                if rc != 0:
                    raise PlanError(rc)
            return statistics.median(times), p.cost, int(p.expanded)
        finally:
            self.lib.plan_path_free(C.byref(p))
            del keep

    def inflate(self, blocked, radius_cells):
        g, keep = self._grid(blocked)
        out = self.Grid()
        rc = self.lib.grid_inflate(self.C.byref(out), self.C.byref(g), float(radius_cells))
        if rc != 0:
            raise PlanError(rc)
        return self._take(out)

    def downscale(self, blocked, k):
        g, keep = self._grid(blocked)
        out = self.Grid()
        rc = self.lib.grid_downscale(self.C.byref(out), self.C.byref(g), int(k))
        if rc != 0:
            raise PlanError(rc)
        return self._take(out)

    def load_map(self, yaml_path):
        """(blocked array with row 0 at the bottom, resolution, origin) or OwmrError (a path that
        is not a regular file too: a FIFO would block the loader)."""
        wrong = check_regular(yaml_path)
        if wrong is not None:
            raise OwmrError(f"{yaml_path}: {wrong}")
        out = self.Grid()
        err = self.C.create_string_buffer(512)
        rc = self.lib.map_load(os.fsencode(yaml_path), self.C.byref(out), err)
        if rc != 0:
            raise OwmrError(err.value.decode(errors="replace"))
        res, origin = out.resolution, (out.origin_x, out.origin_y)  # before grid_free
        return self._take(out).astype(bool), res, origin
