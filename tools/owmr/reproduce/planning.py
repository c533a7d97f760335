"""The planning part of ``owmr reproduce``: Table 2, the static and the dynamic warehouse, Figs. 11-12.

The numbers are the measurement docs/maps.md documents,
host_sim/planner/bench/table2.py, used here as a library: for the warehouse
after the paper's geometry (paper_warehouse, the headline) and for today's
harder warehouse (the second map),

- Table 2: owmr-plan's A* on the map downscaled by each k, with the static
  scenario's start and goal; the median time of ``repeat`` plans and the path
  length mapped back to full resolution, with its increase over k = 1;
- the static and the dynamic run of owmr-hybrid (ideal kinematic robot):
  the A* follower at k = 1 with plain A* (as the paper; the same run with the
  scenario's JPS beside it), the hybrid at the scenario's k and, static only,
  FAHP alone. time_ms is the median over ``repeat`` runs of the sum over a
  run's plans (the bench's); plan_ms, of the dynamic runs, lists the median
  time of each plan over ``repeat`` more runs of owmr-hybrid (the bench keeps
  one run's only).

The figures come from those runs and one more of each static method (the
robot is ideal, the runs deterministic: the routes measured):

- fig11_static.png (Fig. 11): the map with the A*, FAHP and hybrid routes;
- fig12_dynamic.png (Fig. 12): a panel per plan of the hybrid, the route it
  drove under that plan, until the next replan, and the obstacles there by
  then; a last panel with the final routes of the hybrid and of A*;
- the same two for the second map, with the map's name in the file name.

run() returns the summary's part as a dict; every entry carries ``"paper"``.

    python -m owmr.reproduce.planning --out DIR [--repeat N]
"""

import argparse
import contextlib
import importlib.util
import io
import json
import math
import os
import statistics
import string
import sys

from .. import paths, scenario
from ..errors import OwmrError, UsageError
from . import paper

BENCH = os.path.join(paths.ROOT, "host_sim", "planner", "bench", "table2.py")
DEFAULT_REPEAT = 11
STEPS = 6  # progress.update() counts to this: per map Table 2, the runs, the figures

# The paper's figures the bench does not hold (it has Table 2's times and increases).
PAPER_TABLE2_PX = paper.TABLE2_PX
PAPER_DYNAMIC_PLAN_S = paper.DYNAMIC_PLAN_S

# The runs as summarised: our name -> the bench's run (RUNS) and its JPS twin.
ASTAR, ASTAR_JPS = "astar_search", "astar"
STATIC_METHODS = {"astar": ASTAR, "fahp": "fahp", "hybrid": "hybrid"}
DYNAMIC_METHODS = {"astar": ASTAR, "hybrid": "hybrid"}
DYNAMIC_TIMED = {**DYNAMIC_METHODS, "astar_jps": ASTAR_JPS}  # each plan timed over repeated runs
COLOURS = {"astar": "C0", "fahp": "C2", "hybrid": "C3"}
LABELS = {"astar": "A* (k = 1)", "fahp": "FAHP alone", "hybrid": "A*-FAHP hybrid"}
PNG_DPI = 110


def load_bench():
    """host_sim/planner/bench/table2.py as a module."""
    if not os.path.isfile(BENCH):
        raise OwmrError(f"{os.path.relpath(BENCH, paths.ROOT)} is missing")
    spec = importlib.util.spec_from_file_location("owmr_bench_table2", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def quietly(fn, *args):
    """fn(*args) with its printed tables kept back; its sys.exit("error: ...") as OwmrError."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            return fn(*args)
    except SystemExit as exc:
        raise OwmrError(str(exc.code).removeprefix("error: ")) from None


class Map:
    """One map of the bench: its name, static and dynamic scenario (loaded), map YAML and grid."""

    def __init__(self, name, static, dynamic):
        from ..plot import load_map

        self.name = name
        self.static_path, self.dynamic_path = paths.scenario(static), paths.scenario(dynamic)
        self.static = scenario.load(self.static_path, kind="map")
        self.dynamic = scenario.load(self.dynamic_path, kind="map")
        self.yaml = os.path.normpath(os.path.join(os.path.dirname(self.static_path), self.static["map"]))
        self.grid = load_map(self.yaml)
        self.resolution = self.grid[1]


def rel(path):
    """path relative to the project's root if it lies inside it, else absolute."""
    path = os.path.abspath(path)
    inside = os.path.commonpath([path, paths.ROOT]) == paths.ROOT
    return os.path.relpath(path, paths.ROOT) if inside else path


# ---- the numbers -----------------------------------------------------------------------------

def table2_rows(bench, m, repeat):
    """Table 2 of map m, one row per k, with the paper's row beside."""
    start, goal = tuple(m.static["start"][:2]), tuple(m.static["goal"][:2])
    rows = quietly(bench.table2, quietly(bench.tool, "owmr-plan"), m.yaml, start, goal, repeat)
    out = []
    for r in rows:
        s, inc = bench.PAPER_TABLE2[r["k"]]
        out.append({"map": m.name, "k": r["k"], "time_ms": r["time_ms"], "jps_ms": r["jps_ms"],
                    "length_px": r["length_px"], "length_m": r["length_px"] * m.resolution,
                    "length_increase_pct": r["length_increase_pct"],
                    "paper": {"time_s": s, "length_px": PAPER_TABLE2_PX[r["k"]], "length_increase_pct": inc}})
    return out


def measured_runs(bench, m, repeat):
    """The bench's static and dynamic runs of map m: {"static.astar": {...}, ...}."""
    return quietly(bench.runs, quietly(bench.tool, "owmr-hybrid"),
                   (("static", m.static_path), ("dynamic", m.dynamic_path)), repeat)


def _run(r):
    return {"time_ms": r["plan_ms"], "length_m": r["travel_m"], "plans": r["plans"], "outcome": r["outcome"],
            "scale": r["scale"]}


def static_entry(bench, m, runs):
    """warehouse_static of map m: astar (plain A*, JPS beside), fahp and hybrid."""
    out = {"map": m.name, "scenario": rel(m.static_path)}
    for name, key in STATIC_METHODS.items():
        length, _, secs = bench.PAPER_RUNS[("static", name)]
        out[name] = {**_run(runs[f"static.{key}"]), "paper": {"time_s": secs, "length_m": length}}
    out["astar"]["search"] = "astar"
    out["astar"]["jps"] = _run(runs[f"static.{ASTAR_JPS}"])
    out["fahp"]["note"] = "FAHP alone makes no global plan: no planning time, as in the paper"
    return out


def plan_medians(reps):
    """The median time of each plan over runs that plan alike (the robot is ideal, the runs
    deterministic); OwmrError if they do not."""
    counts = {len(r["plans"]) for r in reps}
    if len(counts) != 1:
        raise OwmrError(f"{reps[0]['scenario']} --method {reps[0]['method']}: the runs made "
                        f"{' or '.join(map(str, sorted(counts)))} plans, not the same each time")
    return [statistics.median(r["plans"][i]["time_ms"] for r in reps) for i in range(counts.pop())]


def dynamic_entry(bench, m, runs, reps):
    """warehouse_dynamic of map m: astar (plain A*, JPS beside) and hybrid, with each plan's
    median time over the repeated runs ``reps`` (route_runs)."""
    out = {"map": m.name, "scenario": rel(m.dynamic_path)}

    def one(name, key):
        r = runs[f"dynamic.{key}"]
        return {"plan_ms": plan_medians(reps[name]), "time_ms": r["plan_ms"], "length_m": r["travel_m"],
                "plans": r["plans"], "outcome": r["outcome"], "scale": r["scale"]}

    for name, key in DYNAMIC_METHODS.items():
        length, plans, secs = bench.PAPER_RUNS[("dynamic", name)]
        out[name] = {**one(name, key), "paper": {"plan_s": PAPER_DYNAMIC_PLAN_S[name], "time_s": secs,
                                                 "length_m": length, "plans": plans}}
    out["astar"]["search"] = "astar"
    out["astar"]["jps"] = one("astar_jps", ASTAR_JPS)
    return out


def route_runs(bench, sc_path, methods, repeat=1):
    """``repeat`` owmr-hybrid runs per method of the scenario, each its whole JSON (route, plans)."""
    hybrid = quietly(bench.tool, "owmr-hybrid")
    args = dict(bench.RUNS)
    return {name: [quietly(bench.run_json, [hybrid, sc_path, "--json"] + args[key], (0, 5, 7, 8))
                   for _ in range(repeat)]
            for name, key in methods.items()}


# ---- the figures -----------------------------------------------------------------------------

def route(run):
    """(x, y, t) of the run's route: the start (t = 0), then every sub-goal with the time it was
    chosen."""
    x0, y0 = run["start"][:2]
    return [(x0, y0, 0.0)] + [tuple(s[:3]) for s in run["subgoals"]]


def _draw_ends(ax, sc):
    ax.plot(*sc["start"][:2], "o", color="tab:blue", mec="k", ms=8, zorder=7, label="start")
    ax.plot(*sc["goal"][:2], "o", color="tab:red", mec="k", ms=8, zorder=7, label="goal")


def _route_label(name, run):
    plans = len(run["plans"])
    made = f", {plans} plan{'' if plans == 1 else 's'}" if plans else ""
    k = f" (k = {run['scale']})" if name == "hybrid" else ""
    end = "" if run["outcome"] == "reached" else f", {run['outcome']}"
    return f"{LABELS[name]}{k}: {run['travel_m']:.2f} m{made}{end}"


def _setup(ax, grid, view=None):
    from ..plot import draw_grid

    draw_grid(ax, grid)
    if view is not None:
        ax.set_xlim(view[0], view[1])
        ax.set_ylim(view[2], view[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)


def fig_static(path, m, runs):
    """Fig. 11: the static map with each method's route, start and goal."""
    from ..plot import pyplot

    plt = pyplot()
    blocked, res, _ = m.grid
    h, w = blocked.shape
    fig, ax = plt.subplots(figsize=(10.0, 10.0 * h / w + 0.6))
    _setup(ax, m.grid)
    for name, run in runs.items():
        pts = route(run)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", color=COLOURS[name], lw=1.8, zorder=5,
                label=_route_label(name, run))
    _draw_ends(ax, m.static)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.set_title(f"Fig. 11 after the paper: stationary warehouse ({m.name}, {w} x {h} px at {res:g} m/px)")
    fig.savefig(path, dpi=PNG_DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def _view(m, runs, margin=3.0):
    """The dynamic runs' routes, start, goal and obstacles plus a margin, within the map."""
    from ..plot_fleet import obstacle_centre

    xs, ys = [m.dynamic["start"][0], m.dynamic["goal"][0]], [m.dynamic["start"][1], m.dynamic["goal"][1]]
    for run in runs.values():
        xs += [p[0] for p in route(run)]
        ys += [p[1] for p in route(run)]
    for obs in m.dynamic["obstacles"]:
        x, y = obstacle_centre(obs, float(obs["appear"]))
        e = max(obs["size"]) / 2.0 if obs["shape"] == "rect" else float(obs["radius"])
        xs += [x - e, x + e]
        ys += [y - e, y + e]
    blocked, res, (ox, oy) = m.grid
    h, w = blocked.shape
    return (max(min(xs) - margin, ox), min(max(xs) + margin, ox + w * res),
            max(min(ys) - margin, oy), min(max(ys) + margin, oy + h * res))


def _draw_obstacles(ax, obstacles, t0, t1):
    """The obstacles there at t1: grey if there before t0, outlined red with the time if they
    appeared after t0 (by t1)."""
    from ..plot_fleet import obstacle_at, obstacle_patch

    for obs in obstacles:
        at = obstacle_at(obs, t1)
        if at is None:
            continue
        new = float(obs["appear"]) > t0
        ax.add_patch(obstacle_patch(obs, *at, fc="0.35", ec="tab:red" if new else "k", hatch="//" if new else None,
                                    lw=1.6 if new else 0.8, alpha=0.8, zorder=3))
        if new:
            ax.annotate(f"appears {float(obs['appear']):g} s", at, fontsize=7, ha="center", va="center", zorder=8,
                        bbox=dict(boxstyle="round,pad=0.15", fc="w", alpha=0.8, lw=0))


def fig_dynamic(path, m, runs):
    """Fig. 12: a panel per plan of the hybrid (the route driven under it, the obstacles there by
    the next replan), and the final routes of the hybrid and A*."""
    from ..plot import pyplot

    plt = pyplot()
    hyb, obstacles = runs["hybrid"], m.dynamic["obstacles"]
    plans, pts = hyb["plans"], route(hyb)
    ends = [p["t"] for p in plans[1:]] + [max(hyb["sim_time_s"], pts[-1][2])]
    n = len(plans) + 1
    cols = 2
    rows = math.ceil(n / cols)
    view = _view(m, runs)
    aspect = (view[3] - view[2]) / (view[1] - view[0])
    fig, axes = plt.subplots(rows, cols, figsize=(13.0, rows * (6.5 * aspect + 0.9)), squeeze=False)
    axes = axes.ravel()
    for i, (plan, t1) in enumerate(zip(plans, ends)):
        ax, t0 = axes[i], plan["t"]
        _setup(ax, m.grid, view)
        _draw_obstacles(ax, obstacles, t0, t1)
        # A sub-goal's t is when it was chosen (when the robot reached the one before).
        here = (plan["x"], plan["y"])
        before = [p[:2] for p in pts if p[2] < t0] + [here]
        during = [here] + [p[:2] for p in pts[1:] if t0 <= p[2] < (t1 if i + 1 < len(plans) else math.inf)]
        ax.plot(*zip(*before), "-", color="0.55", lw=1.4, zorder=4, label="driven before")
        ax.plot(*zip(*during), "-", color=COLOURS["hybrid"], lw=2.0, zorder=5,
                label=f"driven under plan {i + 1}, {t0:.1f}-{t1:.1f} s")
        ax.plot(*here, "X", color=COLOURS["hybrid"], mec="k", ms=9, zorder=7, label=f"plan {i + 1} made here")
        _draw_ends(ax, m.dynamic)
        ax.legend(fontsize=7, loc="best")
        ax.set_title(f"({string.ascii_lowercase[i]}) plan {i + 1} at {t0:.1f} s ({plan['why']}), "
                     f"reference path {plan['length_m']:.1f} m", fontsize=9)
    ax = axes[n - 1]
    _setup(ax, m.grid, view)
    _draw_obstacles(ax, obstacles, -1.0, ends[-1])
    for name, run in runs.items():
        r = route(run)
        ax.plot([p[0] for p in r], [p[1] for p in r], "-", color=COLOURS[name], lw=1.8, zorder=5,
                label=_route_label(name, run))
        for plan in run["plans"][1:]:
            ax.plot(plan["x"], plan["y"], "X", color=COLOURS[name], mec="k", ms=7, zorder=7)
    _draw_ends(ax, m.dynamic)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"({string.ascii_lowercase[n - 1]}) final routes (\u2715 a replan)", fontsize=9)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.suptitle(f"Fig. 12 after the paper: dynamic warehouse ({m.name}), the hybrid's plans", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=PNG_DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def figure_names(m, headline):
    suffix = "" if headline else f"_{m.name}"
    return f"fig11_static{suffix}.png", f"fig12_dynamic{suffix}.png"


# ---- the whole part --------------------------------------------------------------------------

def run(out_dir, progress=None, repeat=DEFAULT_REPEAT):
    """Measures both maps, draws the figures into out_dir; returns the summary's planning part:
    table2, warehouse_static, warehouse_dynamic (each map's entry, the second map's under
    "second_map") and figures (the PNGs' paths, relative to the project's root where inside).
    progress.update(done, text) counts to STEPS."""
    if repeat < 1:
        raise UsageError(f"repeat must be at least 1, not {repeat}")
    os.makedirs(out_dir, exist_ok=True)
    bench = load_bench()
    done = 0

    def step(text):
        nonlocal done
        done += 1
        if progress is not None:
            progress.update(done, text)

    table2, static, dynamic, figures = [], [], [], []
    for i, (name, st, dyn) in enumerate(bench.MAPS):
        m = Map(name, st, dyn)
        table2 += table2_rows(bench, m, repeat)
        step(f"planning: {name} Table 2")
        runs = measured_runs(bench, m, repeat)
        reps = route_runs(bench, m.dynamic_path, DYNAMIC_TIMED, repeat)
        static.append(static_entry(bench, m, runs))
        dynamic.append(dynamic_entry(bench, m, runs, reps))
        step(f"planning: {name} static and dynamic runs")
        f11, f12 = (os.path.join(out_dir, f) for f in figure_names(m, i == 0))
        routes = {n: r[0] for n, r in route_runs(bench, m.static_path, STATIC_METHODS).items()}
        figures.append(rel(fig_static(f11, m, routes)))
        figures.append(rel(fig_dynamic(f12, m, {n: reps[n][0] for n in DYNAMIC_METHODS})))
        step(f"planning: {name} figures")
    for entries in (static, dynamic):
        entries[0]["repeat"] = repeat
        entries[0]["second_map"] = entries.pop(1)
    return {"table2": table2, "warehouse_static": static[0], "warehouse_dynamic": dynamic[0], "figures": figures}


# ---- trying it alone -------------------------------------------------------------------------

def _ms(x):
    return "-" if x is None else f"{x:.2f}"


def table(result):
    """A short plain-text table of run()'s result."""
    lines = ["Table 2 (A* on the map downscaled by k)",
             f"  {'map':<16} {'k':>3} {'ms':>8} {'px':>9} {'+%':>6}   paper: {'s':>7} {'px':>7} {'+%':>5}"]
    for r in result["table2"]:
        p = r["paper"]
        lines.append(f"  {r['map']:<16} {r['k']:>3} {r['time_ms']:>8.2f} {r['length_px']:>9.2f} "
                     f"{r['length_increase_pct']:>6.2f}   paper: {p['time_s']:>7} {p['length_px']:>7} "
                     f"{p['length_increase_pct']:>5.2f}")
    for title, key in (("static", "warehouse_static"), ("dynamic", "warehouse_dynamic")):
        first = result[key]
        lines.append(f"Warehouse, {title} (owmr-hybrid, ideal robot; planning ms, travel m)")
        for entry in (first, first["second_map"]):
            for name in ("astar", "fahp", "hybrid"):
                if name not in entry:
                    continue
                e, p = entry[name], entry[name]["paper"]
                each = " + ".join(_ms(x) for x in e["plan_ms"]) if "plan_ms" in e else _ms(e["time_ms"])
                paper_t = " + ".join(f"{x:g}" for x in p["plan_s"]) if "plan_s" in p else (
                    "-" if p["time_s"] is None else f"{p['time_s']:g}")
                lines.append(f"  {entry['map']:<16} {name:<7} {each:>28} ms {e['length_m']:>7.2f} m "
                             f"{e['outcome']:<8} paper: {paper_t} s, {p['length_m']} m")
    lines.append("Figures: " + ", ".join(result["figures"]))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m owmr.reproduce.planning", description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, metavar="DIR", help="folder for the figures and planning.json")
    ap.add_argument("--repeat", type=int, default=DEFAULT_REPEAT,
                    help=f"runs per figure; times are medians (default {DEFAULT_REPEAT})")
    args = ap.parse_args(argv)
    from ..progress import Progress

    try:
        if args.repeat < 1:
            raise UsageError(f"--repeat must be at least 1, not {args.repeat}")
        with Progress(total=STEPS, unit="step") as progress:
            result = run(args.out, progress, args.repeat)
        with open(os.path.join(args.out, "planning.json"), "w") as f:
            json.dump(result, f, indent=1)
    except OwmrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    print(table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
