"""The tracking tasks of ``owmr reproduce``: many seeds in the SIL, statistics, Figs. 8-10.

The paper's three control tasks (point-to-point, the circle, the random moving
target; section 5.1) with BLS and with PID, each over seeds 1..N in the SIL
(owmr.sweep, the same log bytes as the bus), give the mean and standard
deviation of the RMS error over seeds, a 95 % confidence interval (Student's
t), and the paired difference BLS - PID seed by seed (the same seed gives both
controllers the same noise). Seed 1 is the headline: its run over the bus
(owmr.reproduce.bus) draws the figures, and its RMS is reported beside the
mean. ``bus_equals_sil`` says whether the bus run's RMS is the SIL's seed 1
to the last bit, and ``bus_log_equals_sil_log`` whether the two LCM logs are
the same bytes, as they must be (the SIL's headline logs are kept).
"""

import math
import os

from .. import sweep
from . import paper
from .bus import CONTROLLERS, TRACKING, TRACKING_FILES
from ..paths import ROOT, scenario as scenario_path

HEADLINE_SEED = 1
PAPER = {"p2p": paper.P2P, "circle": paper.CIRCLE, "random_target": paper.RANDOM_TARGET}
TITLES = {
    "p2p": "Fig. 8 after the paper: (0,0,0) -> (12 m, 11 m, 2pi/3), 3 % localisation noise",
    "circle": "Fig. 9 after the paper: circle r 2 m at 0.5 m/s, 3 % localisation noise",
    "random_target": "Fig. 10 after the paper: random moving target, 30 m, 3 % localisation noise",
}
FIGURES = {"p2p": "fig08_point_to_point.png", "circle": "fig09_circle.png",
           "random_target": "fig10_random_target.png"}


def jobs(seeds):
    """The sweep's jobs: every task x controller x seed."""
    return sweep.make_jobs([scenario_path(TRACKING_FILES[t]) for t in TRACKING], seeds,
                           [{"controller": c} for c in CONTROLLERS])


def is_headline(job):
    """True for the jobs whose logs are kept: the headline seed's."""
    return job["seed"] == HEADLINE_SEED


def same_bytes(a, b):
    """True if the files at a and b (relative to the root) hold the same bytes."""
    paths = [os.path.join(ROOT, p) for p in (a, b)]
    if not all(os.path.exists(p) for p in paths):
        return None
    with open(paths[0], "rb") as fa, open(paths[1], "rb") as fb:
        return fa.read() == fb.read()


def task_of(row):
    name = os.path.basename(row["scenario"])
    return next(t for t, f in TRACKING_FILES.items() if f == name)


def stats(values):
    """n, mean, sd (n - 1) and the 95 % confidence interval of the mean (Student's t) of the
    finite values, as summary.json holds them: owmr.compare's mean_ci, with None where there
    is no value or no interval, and sd 0 for one value."""
    from ..compare import mean_ci

    s = mean_ci([x for x in values if x is not None and math.isfinite(x)], level=0.95)
    if s["n"] == 0:
        return {"n": 0, "mean": None, "sd": None, "ci95": None}
    if s["n"] == 1:
        return {"n": 1, "mean": s["mean"], "sd": 0.0, "ci95": None}
    return {"n": s["n"], "mean": s["mean"], "sd": s["sd"], "ci95": s["ci"]}


def summarise(rows, bus_runs=None):
    """The summary.json entries p2p, circle and random_target of the sweep's rows, with the
    headline bus runs (bus.json's runs) beside them."""
    bus_runs = bus_runs or {}
    out = {}
    for task in TRACKING:
        entry = {}
        by_seed = {}
        for ctrl in CONTROLLERS:
            mine = [r for r in rows if task_of(r) == task and r["controller"] == ctrl]
            ok = [r for r in mine if r["status"] == "ok"]
            rms = stats([r["rms_m"] for r in ok])
            e = {"rms_m": rms["mean"], "sd": rms["sd"], "ci95": rms["ci95"], "seeds": rms["n"],
                 "failed": len(mine) - len(ok), "transport": "sil",
                 "paper": PAPER[task][ctrl]}
            head = next((r for r in ok if r["seed"] == HEADLINE_SEED), None)
            e["rms_m_headline_sil"] = None if head is None else head["rms_m"]
            bus = bus_runs.get(f"{task}.{ctrl}", {})
            if bus.get("status") == "ok":
                key = "rms_distance_error_m" if task == "p2p" else "rms_tracking_error_m"
                e["rms_m_headline"] = bus[key]
                e["headline"] = {"seed": bus["seed"], "transport": "bus", "log": bus["log"]}
                e["bus_equals_sil"] = head is not None and bus[key] == head["rms_m"]
                e["bus_log_equals_sil_log"] = None if head is None or not head.get("log") else \
                    same_bytes(bus["log"], head["log"])
            else:
                e["rms_m_headline"] = f"not measured: the headline bus run failed: {bus['error'].splitlines()[0]}" \
                    if bus else "not measured: the bus stage has not run this run"
            if task == "p2p":
                settled = [r["settling_s"] for r in ok if r.get("settling_s") is not None]
                s = stats(settled)
                e.update(settling_s=s["mean"], settling_sd=s["sd"], settling_ci95=s["ci95"],
                         not_settled=len(ok) - len(settled))
                if bus.get("status") == "ok":
                    e["settling_s_headline"] = bus["settling_time_s"]
            entry[ctrl] = e
            by_seed[ctrl] = {r["seed"]: r["rms_m"] for r in ok}
        common = sorted(set(by_seed["bls"]) & set(by_seed["pid"]))
        diff = stats([by_seed["bls"][s] - by_seed["pid"][s] for s in common])
        entry["bls_minus_pid"] = {"rms_m": diff["mean"], "sd": diff["sd"], "ci95": diff["ci95"],
                                  "seeds": diff["n"]}
        out[task] = entry
    return out


def figures(bus_runs, fig_dir):
    """Figs. 8-10 from the headline bus logs: trajectory, error and wheel speeds, BLS and PID.
    Returns {task: PNG path or the reason it is missing}."""
    from ..lcmlog import read_states
    from ..plot import plot_runs

    out = {}
    for task in TRACKING:
        runs = []
        for ctrl in CONTROLLERS:
            bus = bus_runs.get(f"{task}.{ctrl}", {})
            if bus.get("status") == "ok" and os.path.exists(os.path.join(ROOT, bus["log"])):
                runs.append((ctrl.upper(), read_states(os.path.join(ROOT, bus["log"]))))
        if len(runs) != len(CONTROLLERS):
            out[task] = "missing: the headline bus runs of both controllers are needed"
            continue
        out[task] = plot_runs(runs, os.path.join(fig_dir, FIGURES[task]), title=TITLES[task])[0]
    return out
