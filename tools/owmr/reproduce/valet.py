"""The valet lot and the closed-loop planning runs of ``owmr reproduce``: entries and Figs. 13-15.

Both come from the bus runs (owmr.reproduce.bus): two robots in the parking
lot, alone and interacting, each with the A*-FAHP hybrid and with the A* path
follower (section 5.2.3); and one robot driving the paper's static warehouse
with 3 % localisation noise, the hybrid against A*, to test the paper's claim
that the hybrid's any-angle sub-goals give a shorter route than grid A*.
The distances are what the true pose travelled, closed loop.
"""

import os

from .. import scenario
from ..paths import ROOT, scenario as scenario_path
from . import paper
from .bus import ARRIVAL_M, CLOSED_LOOP_FILE, CLOSED_LOOP_NOISE, CLOSED_LOOP_S, METHODS, VALET_FILES

FIGURES = {"scenario": "fig13_valet_scenario.png",
           "independent": "fig14_valet_independent_{method}.png",
           "interacting": "fig15_valet_interacting_{method}.png"}


def _robots(run):
    return {r["name"]: r for r in run["robots"]}


def _why(run, name):
    return f"the bus run {name} failed: {run.get('error', 'not run').splitlines()[0]}"


def summarise(bus_runs):
    """The summary.json entry ``valet``: per mode, per robot, astar_m and hybrid_m (strings where
    a run is missing), reached flags, the run's minimum separation, and the paper's values."""
    out = {}
    for mode in VALET_FILES:
        entry = {}
        for method in METHODS:
            name = f"valet.{mode}.{method}"
            run = bus_runs.get(name, {})
            robots = _robots(run) if run.get("status") == "ok" else None
            for rname, want in paper.VALET[mode].items():
                e = entry.setdefault(rname, {"paper": want})
                if robots is None:
                    e[f"{method}_m"] = _why(run, name)
                    continue
                r = robots[rname]
                e[f"{method}_m"] = r["travel_m"]
                e[f"{method}_reached"] = r["reached"]
                e[f"{method}_min_separation_m"] = r["min_separation_m"]
                e[f"{method}_replans"] = r["replans"]
        out[mode] = entry
    return out


def closed_loop(bus_runs):
    """The entry ``closed_loop_planning``: the paper warehouse driven with 3 % noise, per method:
    the route's length up to the first time the true pose is within ARRIVAL_M of the goal."""
    out = {"scenario": f"host_sim/scenarios/{CLOSED_LOOP_FILE}", "localisation_noise": CLOSED_LOOP_NOISE,
           "arrival_m": ARRIVAL_M, "duration_s": CLOSED_LOOP_S}
    for method in METHODS:
        run = bus_runs.get(f"closed_loop.{method}", {})
        if run.get("status") != "ok":
            out[method] = _why(run, f"closed_loop.{method}")
            continue
        r = run["robots"][0]
        out[method] = {k: r.get(k) for k in ("arrival_s", "travel_to_arrival_m", "travel_m", "reached", "plans",
                                             "replans", "subgoals", "min_clearance_m", "simulated_s",
                                             "final_goal_distance_m")}
    a, h = out.get("astar"), out.get("hybrid")
    if isinstance(a, dict) and isinstance(h, dict) and a["arrival_s"] is not None and h["arrival_s"] is not None:
        out["hybrid_minus_astar_m"] = h["travel_to_arrival_m"] - a["travel_to_arrival_m"]
        out["hybrid_shorter"] = h["travel_to_arrival_m"] < a["travel_to_arrival_m"]
    return out


def _scenario_figure(path, png):
    """Fig. 13: the lot, each robot's start s_i and target t_i with its footprint."""
    from ..plot import draw_grid, load_map, pyplot

    plt = pyplot()
    sc = scenario.load(path, kind="map")
    fig, ax = plt.subplots(figsize=(11, 6))
    draw_grid(ax, load_map(sc["map_yaml"]))
    for i, r in enumerate(sc["robots"]):
        colour = f"C{i}"
        for (x, y, _), label, fill in ((r["start"], f"s{i + 1}", 0.25), (r["goal"], f"t{i + 1}", 0.0)):
            ax.add_patch(plt.Circle((x, y), r["radius"], color=colour, alpha=fill if fill else 1.0,
                                    fill=bool(fill), lw=1.5))
            ax.annotate(label, (x, y), ha="center", va="center", fontsize=11, color=colour, weight="bold")
        ax.annotate("", xy=r["goal"][:2], xytext=r["start"][:2],
                    arrowprops={"arrowstyle": "->", "color": colour, "lw": 1, "ls": "--"})
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Fig. 13 after the paper: the valet lot, R1 s1 -> t1 and R2 s2 -> t2 (radius 2.7 m)")
    fig.savefig(png, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return png


def figures(bus_runs, fig_dir):
    """Figs. 13-15: the scenario, then each valet run's picture (map, footprints along the paths,
    plans and replans). Returns {name: PNG path or the reason it is missing}."""
    from .. import plot_fleet as pf
    from ..lcmlog import read_fleet
    from ..plot import load_map

    out = {"valet_scenario": _scenario_figure(scenario_path(VALET_FILES["interacting"]),
                                              os.path.join(fig_dir, FIGURES["scenario"]))}
    for mode, file in VALET_FILES.items():
        sc = scenario.load(scenario_path(file), kind="map")
        grid = load_map(sc["map_yaml"])
        for method in METHODS:
            name = f"valet.{mode}.{method}"
            run = bus_runs.get(name, {})
            if run.get("status") != "ok":
                out[name] = _why(run, name)
                continue
            log = os.path.join(ROOT, run["log"])
            robots = pf.fleet_robots(read_fleet(log), log, sc, sc["path"])
            fig = "14" if mode == "independent" else "15"
            title = f"Fig. {fig} after the paper: valet, {mode}, {'A*-FAHP hybrid' if method == 'hybrid' else 'A*'}" \
                    f" (bus, closed loop)"
            out[name] = pf.plot_fleet(robots, os.path.join(fig_dir, FIGURES[mode].format(method=method)),
                                      sc["obstacles"], grid, title)
    return out
