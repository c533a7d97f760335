"""``owmr compare``: BLS against PID, both tuned by one rule, judged on tasks neither was tuned on.

The paper compares its BLS with a PID whose gains it does not justify. Here
both controllers are tuned the same way, then compared where neither was
tuned (docs/controller.md "Fair comparison"):

1. **Tuning.** One optimiser (scipy's Nelder-Mead, deterministic, from the
   controller's shipped gains, in the logarithms of the gains within fixed
   bounds) with the same number of cost evaluations (``--budget``) for each,
   and one cost (owmr.metrics.tuning_cost: ITAE of the distance error plus
   0.2 times the wheel-command effort, each divided by the task's reference,
   the mean of both controllers' shipped gains on it), averaged over the
   training set: TRAIN_TASKS x ``--train-seeds``. Each controller tunes every
   gain of its translation channel that ConfigCmd sets (PID kp, ki, kd; BLS
   alpha, beta, out_gain, err_norm); the cost is blind to the heading, so the
   rotation channel keeps its gains. A gain set the firmware refuses (BLS
   alpha >= beta) costs REFUSED_COST.
2. **Held-out comparison.** TEST_TASKS x ``--seeds`` (other goals, another
   circle, the random target), with the shipped and the tuned gains: mean,
   sd and the 95 % t confidence interval of each controller's RMS error (and
   of the cost and, for point-to-point, the settling time), and of the paired
   difference BLS - PID over the same task and seed (negative: BLS better).
3. **Robustness.** The tuned gains on ROBUST_TASKS x ``--robust-seeds``
   under a wheel radius 5 % smaller and larger than the firmware's nominal
   0.05 m, motor lag x2 and localisation noise 0, 3, 6 and 10 %. 20 % frame
   loss needs the fault gateway between two buses (``owmr run --inject``),
   which a SIL run has no place for: that condition is listed in ``not_run``
   with the reason (``owmr soak`` runs it on the bus, docs/faults.md).

Every run is a SIL run (owmr.sweep.run, the same bytes as the bus). The
gains reach the firmware as ConfigCmd frames (scenario key ``gains:``), the
plant changes as owmr-sil options (scenario block ``plant:``).

Output in ``--out`` (default out/compare): compare.json, compare.md (the
tables) and compare.png (RMS per condition with 95 % CI bars).
compare.json's top-level keys:

- ``config``: budget, seeds of each set, tasks (name -> scenario and keys),
  optimiser, cost weight, confidence level;
- ``tuning``: per controller, ``params`` (tuned names), ``bounds``,
  ``default`` and ``tuned`` gains, ``cost_default`` and ``cost_tuned`` on the
  training set, ``evaluations`` and ``history`` (the cost of each);
- ``train_refs``: per training task, the ``itae`` and ``effort`` references;
- ``held_out``: rows ``{task, gains, metric, bls, pid, diff}``, each of
  bls/pid/diff ``{n, mean, sd, ci: [lo, hi]}``, diff being BLS - PID paired
  by seed, plus ``better`` ("bls", "pid" or "neither": the CI of the
  difference holds 0);
- ``robustness``: rows of the same form with ``condition`` instead of
  ``gains`` (tuned gains; RMS error, and settling time of a point-to-point
  task);
- ``not_run``: ``{condition, reason}`` of what could not be run;
- ``runs``: how many SIL runs were made;
- ``failed``: the runs that failed (task, controller, seed, error);
- ``wall_s``: the wall time of the whole comparison.
"""

import json
import math
import os
import shutil
import tempfile
import time

import numpy as np

from . import paths
from .errors import OwmrError, UsageError
from .metrics import EFFORT_WEIGHT, control_effort, itae, tuning_cost
from .progress import Progress
from .sweep import make_jobs, parse_seeds
from .sweep import run as run_jobs

LEVEL = 0.95
REFUSED_COST = 100.0  # a gain set the firmware refuses: far above any run's cost (about 1)
NOMINAL_WHEEL_RADIUS = 0.05  # the firmware's r (kin.h), which the plant's true r departs from
NOMINAL_TAU = 0.02  # the plant's motor lag (plant_default_params)

# Tasks: name -> (scenario file, scenario keys).
TRAIN_TASKS = {
    "p2p-paper": ("point_to_point.yaml", {}),
    "p2p-west": ("point_to_point.yaml", {"goal": [-6.0, 8.0, -1.5]}),
    "circle-r1-fast": ("circle.yaml", {"circle.radius": 1.0, "circle.speed": 1.0}),
    "circle-r1.5": ("circle.yaml", {"circle.radius": 1.5, "circle.speed": 0.6}),
}
TEST_TASKS = {
    "p2p-south": ("point_to_point.yaml", {"goal": [8.0, -10.0, -0.8]}),
    "circle-r3": ("circle.yaml", {"circle.radius": 3.0, "circle.speed": 0.8}),
    "random-target": ("random_target.yaml", {}),
}
ROBUST_TASKS = ("p2p-south", "random-target")
# Condition -> scenario keys, beside the nominal plant (3 % noise, r 0.05 m, tau 0.02 s).
CONDITIONS = {
    "nominal": {},
    "wheel radius -5 %": {"plant.wheel_radius": NOMINAL_WHEEL_RADIUS * 0.95},
    "wheel radius +5 %": {"plant.wheel_radius": NOMINAL_WHEEL_RADIUS * 1.05},
    "motor lag x2": {"plant.tau": NOMINAL_TAU * 2},
    "noise 0 %": {"localisation_noise": 0.0},
    "noise 6 %": {"localisation_noise": 0.06},
    "noise 10 %": {"localisation_noise": 0.10},
}
NOT_RUN = [{"condition": "frame loss 20 %",
            "reason": "needs the fault gateway between two CAN buses (owmr run --inject, docs/faults.md); "
                      "these are SIL runs, whose in-memory bus delivers every frame. owmr soak's first "
                      "campaign is the point-to-point task under 20 % loss on the bus"}]

# The tuned gains: ConfigParam name -> (lower, upper bound); the start is the firmware's default.
PARAMS = {
    "pid": {"pid_trans_kp": (0.1, 10.0), "pid_trans_ki": (0.005, 0.5), "pid_trans_kd": (0.01, 1.0)},
    "bls": {"bls_trans_alpha": (0.005, 0.5), "bls_trans_beta": (0.01, 1.0),
            "bls_trans_out_gain": (0.5, 10.0), "bls_trans_err_norm": (0.5, 50.0)},
}
# The firmware's defaults of those gains (bls_default_params, pidc_default_params; docs/controller.md).
DEFAULTS = {
    "pid": {"pid_trans_kp": 1.0, "pid_trans_ki": 0.05, "pid_trans_kd": 0.1},
    "bls": {"bls_trans_alpha": 0.05, "bls_trans_beta": 0.1, "bls_trans_out_gain": 1.8,
            "bls_trans_err_norm": 5.0},
}
CONTROLLERS = ("bls", "pid")
SIMPLEX_STEP = 0.7  # the first simplex: each gain times e^0.7 (about 2)


# ---- statistics ----------------------------------------------------------------------------

def mean_ci(x, level=LEVEL):
    """{n, mean, sd, ci: [lo, hi]} of the sample x: the Student t interval of the mean
    (sd with n - 1; for n < 2 the sd and the interval are NaN)."""
    from scipy.special import stdtrit

    x = np.asarray([v for v in x if v is not None and not math.isnan(v)], dtype=float)
    n = len(x)
    if n == 0:
        return {"n": 0, "mean": math.nan, "sd": math.nan, "ci": [math.nan, math.nan]}
    mean = float(np.mean(x))
    if n < 2:
        return {"n": 1, "mean": mean, "sd": math.nan, "ci": [math.nan, math.nan]}
    sd = float(np.std(x, ddof=1))
    half = float(stdtrit(n - 1, 0.5 + level / 2)) * sd / math.sqrt(n)
    return {"n": n, "mean": mean, "sd": sd, "ci": [mean - half, mean + half]}


def paired(a, b, level=LEVEL):
    """mean_ci of a - b over the pairs where both are known (a, b: {key: value})."""
    keys = [k for k in a if k in b and a[k] is not None and b[k] is not None]
    return mean_ci([a[k] - b[k] for k in keys], level)


def better(diff):
    """Which controller the paired difference (BLS - PID) favours, or neither if its CI holds 0."""
    lo, hi = diff["ci"]
    if math.isnan(lo) or lo <= 0.0 <= hi:
        return "neither"
    return "bls" if hi < 0 else "pid"


# ---- runs ----------------------------------------------------------------------------------

class Runner:
    """Runs (task, controller, gains, seed, extra keys) in the SIL through owmr.sweep and keeps
    each run's figures: rms_m, settling_s, itae, effort, refused (the firmware refused a frame)."""

    def __init__(self, tasks, workers, progress, binary=None):
        self.tasks, self.workers, self.progress, self.binary = tasks, workers, progress, binary
        self.runs = 0
        self.failed = []

    def run(self, specs, text):
        """specs: a list of (task, controller, gains, seed, extra); returns a list of figures."""
        from .lcmlog import read_states

        jobs = []
        for task, ctrl, gains, seed, extra in specs:
            path, keys = self.tasks[task]
            params = {**keys, **extra, "controller": ctrl, **{f"gains.{k}": v for k, v in gains.items()}}
            job = make_jobs([paths.scenario(path)], [seed], [params])[0]
            jobs.append({**job, "job": len(jobs)})
        work = tempfile.mkdtemp(prefix="owmr-compare-")
        try:
            rows = run_jobs(jobs, workers=self.workers, keep=work, binary=self.binary, quiet=True)
            out = []
            for spec, row in zip(specs, rows):
                if row["status"] != "ok":
                    self.failed.append({"task": spec[0], "controller": spec[1], "seed": spec[3],
                                        "error": row.get("error")})
                    out.append(None)
                    continue
                states = read_states(row["log"])
                out.append({"rms_m": row["rms_m"], "settling_s": row.get("settling_s"), "itae": itae(states),
                            "effort": control_effort(states), "refused": int(np.max(states["fw_rejected"])) > 0})
        finally:
            shutil.rmtree(work, ignore_errors=True)
        self.runs += len(specs)
        self.progress.update(self.runs, text)
        return out


# ---- tuning --------------------------------------------------------------------------------

class _Spent(Exception):
    """The evaluation budget is used up."""


def train_refs(runner, seeds):
    """{task: {itae, effort}}: the mean of both controllers' shipped gains over the seeds."""
    specs = [(t, c, {}, s, {}) for t in TRAIN_TASKS for c in CONTROLLERS for s in seeds]
    figs = runner.run(specs, "training set, shipped gains")
    refs = {}
    for task in TRAIN_TASKS:
        got = [f for sp, f in zip(specs, figs) if sp[0] == task and f is not None]
        if not got:
            raise OwmrError(f"compare: every run of the training task {task} failed: {runner.failed[-1]}")
        refs[task] = {"itae": float(np.mean([f["itae"] for f in got])),
                      "effort": float(np.mean([f["effort"] for f in got]))}
    return refs, {(sp[0], sp[1], sp[3]): f for sp, f in zip(specs, figs)}


def training_cost(figs, refs):
    """The mean tuning cost of a gain set's training runs; REFUSED_COST if the firmware refused
    it or a run failed."""
    costs = []
    for task, f in figs:
        if f is None or f["refused"]:
            return REFUSED_COST
        costs.append(tuning_cost(f["itae"], f["effort"], refs[task]["itae"], refs[task]["effort"]))
    return float(np.mean(costs))


def tune(runner, ctrl, seeds, refs, first, budget):
    """Nelder-Mead over log(gain / default) within PARAMS' bounds, at most ``budget`` cost
    evaluations (the shipped gains, whose runs ``first`` holds, are the first); the best gains."""
    from scipy.optimize import minimize

    names = list(PARAMS[ctrl])
    g0 = np.array([DEFAULTS[ctrl][n] for n in names])
    bounds = [(math.log(lo / d), math.log(hi / d)) for (lo, hi), d in zip(PARAMS[ctrl].values(), g0)]
    history, seen = [], {}

    def gains_of(z):
        return {n: float(f"{v:.6g}") for n, v in zip(names, g0 * np.exp(z))}

    def cost(z):
        gains = gains_of(z)
        key = tuple(gains.values())
        if key in seen:
            return seen[key]
        if len(history) >= budget:
            raise _Spent
        if not history:
            figs = [(t, first[(t, ctrl, s)]) for t in TRAIN_TASKS for s in seeds]
        else:
            specs = [(t, ctrl, gains, s, {}) for t in TRAIN_TASKS for s in seeds]
            figs = list(zip([sp[0] for sp in specs],
                            runner.run(specs, f"tuning {ctrl}: evaluation {len(history) + 1}/{budget}, "
                                              f"best {min(h['cost'] for h in history):.4f}")))
        seen[key] = c = training_cost(figs, refs)
        history.append({"gains": gains, "cost": c})
        return c

    z0 = np.zeros(len(names))
    simplex = np.vstack([z0] + [z0 + SIMPLEX_STEP * np.eye(len(names))[i] for i in range(len(names))])
    try:
        minimize(cost, z0, method="Nelder-Mead", bounds=bounds,
                 options={"initial_simplex": simplex, "maxfev": budget, "xatol": 1e-3, "fatol": 1e-4})
    except _Spent:
        pass
    best = min(history, key=lambda h: h["cost"])
    return {"params": names, "bounds": {n: list(b) for n, b in zip(names, PARAMS[ctrl].values())},
            "default": dict(DEFAULTS[ctrl]), "tuned": best["gains"], "cost_default": history[0]["cost"],
            "cost_tuned": best["cost"], "evaluations": len(history), "history": [h["cost"] for h in history]}


# ---- the comparisons -----------------------------------------------------------------------

def _rows(by, metrics):
    """Table rows of one block of runs: by[(label, ctrl)] = {seed: figures}; metrics: name -> fn."""
    rows = []
    for label in dict.fromkeys(k[0] for k in by):
        for metric, fn in metrics.items():
            vals = {c: {s: (None if f is None else fn(f)) for s, f in by[(label, c)].items()} for c in CONTROLLERS}
            if all(v is None for c in CONTROLLERS for v in vals[c].values()):
                continue
            diff = paired(vals["bls"], vals["pid"])
            rows.append({"label": label, "metric": metric, "bls": mean_ci(vals["bls"].values()),
                         "pid": mean_ci(vals["pid"].values()), "diff": diff, "better": better(diff)})
    return rows


def _metrics(task):
    """The figures compared on a held-out task: the RMS error, and a point-to-point task's
    settling time (its RMS is mostly the cruise at the common output bound)."""
    out = {"rms_m": lambda f: f["rms_m"]}
    if TEST_TASKS[task][0] == "point_to_point.yaml":
        out["settling_s"] = lambda f: f["settling_s"]
    return out


def held_out(runner, tuned, seeds):
    """The held-out rows: each task with the shipped and the tuned gains."""
    sets = {"default": {c: {} for c in CONTROLLERS}, "tuned": {c: tuned[c]["tuned"] for c in CONTROLLERS}}
    specs = [(t, c, sets[g][c], s, {}) for t in TEST_TASKS for g in sets for c in CONTROLLERS for s in seeds]
    labels = [(t, g) for t in TEST_TASKS for g in sets for _ in CONTROLLERS for _ in seeds]
    figs = runner.run(specs, "held-out tasks")
    # The cost's references on a held-out task: the mean of both controllers' shipped gains.
    refs = {}
    for t in TEST_TASKS:
        got = [f for (tt, g), f in zip(labels, figs) if tt == t and g == "default" and f is not None]
        refs[t] = ({"itae": float(np.mean([f["itae"] for f in got])),
                    "effort": float(np.mean([f["effort"] for f in got]))} if got else None)
    rows = []
    for t in TEST_TASKS:
        by = {}
        for (tt, g), sp, f in zip(labels, specs, figs):
            if tt == t:
                by.setdefault((g, sp[1]), {})[sp[3]] = f
        metrics = _metrics(t)
        if refs[t] is not None:
            metrics["cost"] = lambda f, r=refs[t]: tuning_cost(f["itae"], f["effort"], r["itae"], r["effort"])
        for row in _rows(by, metrics):
            rows.append({"task": t, "gains": row.pop("label"), **row})
    return rows, figs, specs


def robustness(runner, tuned, seeds, nominal):
    """The robustness rows: the tuned gains on ROBUST_TASKS under each condition. The nominal
    condition's runs come from the held-out ones where they were made (``nominal``:
    {(task, ctrl, seed): figures}), else they are run here."""
    specs = [(t, c, tuned[c]["tuned"], s, CONDITIONS[cond], cond) for cond in CONDITIONS for t in ROBUST_TASKS
             for c in CONTROLLERS for s in seeds if cond != "nominal" or (t, c, s) not in nominal]
    figs = runner.run([sp[:5] for sp in specs], "robustness")
    rows = []
    for t in ROBUST_TASKS:
        by = {("nominal", c): {s: nominal[(t, c, s)] for s in seeds if (t, c, s) in nominal} for c in CONTROLLERS}
        for sp, f in zip(specs, figs):
            if sp[0] == t:
                by.setdefault((sp[5], sp[1]), {})[sp[3]] = f
        for row in _rows(by, _metrics(t)):
            rows.append({"task": t, "condition": row.pop("label"), **row})
    return rows


def compare(budget, train_seeds, seeds, robust_seeds, workers=None, quiet=False, binary=None):
    """The whole comparison; returns the compare.json document."""
    t0 = time.monotonic()
    tasks = {**TRAIN_TASKS, **TEST_TASKS}
    n_train = len(TRAIN_TASKS) * len(train_seeds)
    total = (n_train * (2 + 2 * (budget - 1)) + len(TEST_TASKS) * 4 * len(seeds)
             + len(CONDITIONS) * len(ROBUST_TASKS) * 2 * len(robust_seeds))
    with Progress(total=total, unit="run", quiet=quiet) as bar:
        runner = Runner(tasks, workers, bar, binary)
        refs, first = train_refs(runner, train_seeds)
        tuned = {c: tune(runner, c, train_seeds, refs, first, budget) for c in CONTROLLERS}
        held, figs, specs = held_out(runner, tuned, seeds)
        nominal = {(sp[0], sp[1], sp[3]): f for sp, f in zip(specs, figs) if sp[2] == tuned[sp[1]]["tuned"]}
        robust = robustness(runner, tuned, robust_seeds, nominal)
        bar.update(runner.runs, "done")
    return {
        "config": {"budget": budget, "train_seeds": train_seeds, "seeds": seeds, "robust_seeds": robust_seeds,
                   "optimiser": "scipy.optimize.minimize Nelder-Mead in log(gain / default), bounded, "
                                f"first simplex step {SIMPLEX_STEP}",
                   "cost": f"mean over runs of ITAE / ITAE_ref + {EFFORT_WEIGHT} effort / effort_ref "
                           "(owmr.metrics.tuning_cost)",
                   "effort_weight": EFFORT_WEIGHT, "level": LEVEL,
                   "train_tasks": {t: {"scenario": v[0], **v[1]} for t, v in TRAIN_TASKS.items()},
                   "test_tasks": {t: {"scenario": v[0], **v[1]} for t, v in TEST_TASKS.items()},
                   "robust_tasks": list(ROBUST_TASKS), "conditions": CONDITIONS},
        "tuning": tuned,
        "train_refs": refs,
        "held_out": held,
        "robustness": robust,
        "not_run": NOT_RUN,
        "runs": runner.runs,
        "failed": runner.failed,
        "wall_s": round(time.monotonic() - t0, 1),
    }


# ---- output --------------------------------------------------------------------------------

def _fmt(v, unit=""):
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.4g}{unit}"


def _stat(s):
    return f"{_fmt(s['mean'])} ± {_fmt(s['sd'])}"


def _ci(s):
    return f"{_fmt(s['mean'])} [{_fmt(s['ci'][0])}, {_fmt(s['ci'][1])}]"


def markdown(doc):
    """compare.md: the tuned gains, the held-out table and the robustness table."""
    cfg = doc["config"]
    out = ["# BLS against PID, tuned by the same rule", "",
           f"Tuning: {cfg['optimiser']}; budget {cfg['budget']} evaluations each; cost {cfg['cost']}; "
           f"training tasks {', '.join(cfg['train_tasks'])} x seeds {_seeds(cfg['train_seeds'])}. "
           f"Held out: {', '.join(cfg['test_tasks'])} x seeds {_seeds(cfg['seeds'])}. "
           f"{doc['runs']} SIL runs, {len(doc['failed'])} failed, {doc['wall_s']} s.", "",
           "## Tuned gains", "", "| controller | gain | shipped | tuned | bounds |", "|---|---|---|---|---|"]
    for c, t in doc["tuning"].items():
        for n in t["params"]:
            out.append(f"| {c} | {n} | {t['default'][n]:g} | {t['tuned'][n]:g} | "
                       f"{t['bounds'][n][0]:g} .. {t['bounds'][n][1]:g} |")
    out += ["", "| controller | training cost, shipped | tuned | evaluations |", "|---|---|---|---|"]
    for c, t in doc["tuning"].items():
        out.append(f"| {c} | {t['cost_default']:.4f} | {t['cost_tuned']:.4f} | {t['evaluations']} |")
    out += ["", f"## Held-out tasks (mean ± sd; BLS − PID paired by seed, mean [{int(cfg['level'] * 100)} % CI])",
            "", "| task | gains | metric | n | BLS | PID | BLS − PID | better |", "|---|---|---|---|---|---|---|---|"]
    for r in doc["held_out"]:
        out.append(f"| {r['task']} | {r['gains']} | {r['metric']} | {r['diff']['n']} | {_stat(r['bls'])} | "
                   f"{_stat(r['pid'])} | {_ci(r['diff'])} | {r['better']} |")
    out += ["", f"## Robustness (tuned gains, seeds {_seeds(cfg['robust_seeds'])})", "",
            "| task | condition | metric | n | BLS | PID | BLS − PID | better |", "|---|---|---|---|---|---|---|---|"]
    for r in doc["robustness"]:
        out.append(f"| {r['task']} | {r['condition']} | {r['metric']} | {r['diff']['n']} | {_stat(r['bls'])} | "
                   f"{_stat(r['pid'])} | {_ci(r['diff'])} | {r['better']} |")
    for nr in doc["not_run"]:
        out.append(f"| – | {nr['condition']} | – | 0 | not run: {nr['reason']} | | | |")
    if doc["failed"]:
        out += ["", "## Failed runs", ""] + [f"- {f['task']} {f['controller']} seed {f['seed']}: {f['error']}"
                                             for f in doc["failed"]]
    return "\n".join(out) + "\n"


def _seeds(seeds):
    return f"{seeds[0]}-{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) else ",".join(map(str, seeds))


def _bars(ax, groups, rows, key, title, ylabel):
    """Bars of BLS and PID means with CI whiskers, one pair per group."""
    x = np.arange(len(groups))
    for i, c in enumerate(CONTROLLERS):
        stats = [next((r[c] for r in rows if r[key] == g), None) for g in groups]
        mean = np.array([s["mean"] if s else np.nan for s in stats])
        err = np.array([[s["mean"] - s["ci"][0], s["ci"][1] - s["mean"]] if s else [np.nan, np.nan]
                        for s in stats]).T
        ax.bar(x + (i - 0.5) * 0.38, mean, 0.38, yerr=np.nan_to_num(err), capsize=3, label=c.upper(),
               color=("tab:blue", "tab:orange")[i])
    ax.set_xticks(x)
    ax.set_xticklabels(groups, rotation=30, ha="right", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.set_ylabel(ylabel)


def plot(doc, path):
    """compare.png: RMS error (a point-to-point task's settling time) per held-out task and gain
    set, then per robustness condition, BLS beside PID with 95 % CI bars."""
    from .plot import pyplot

    plt = pyplot()
    tasks = list(doc["config"]["test_tasks"])
    robust = doc["config"]["robust_tasks"]
    fig, axes = plt.subplots(2, max(len(tasks), len(robust)), figsize=(4.2 * len(tasks), 8), squeeze=False)
    def shown(rows, t):
        metric = "settling_s" if any(r["metric"] == "settling_s" for r in rows if r["task"] == t) else "rms_m"
        return [r for r in rows if r["task"] == t and r["metric"] == metric], \
            "settling time [s]" if metric == "settling_s" else "RMS error [m]"

    for j, t in enumerate(tasks):
        rows, label = shown(doc["held_out"], t)
        _bars(axes[0][j], ["default", "tuned"], rows, "gains", f"held out: {t}", label)
    for j, t in enumerate(robust):
        rows, label = shown(doc["robustness"], t)
        _bars(axes[1][j], list(doc["config"]["conditions"]), rows, "condition", f"robustness (tuned): {t}", label)
    for j in range(len(robust), axes.shape[1]):
        axes[1][j].axis("off")
    axes[0][0].legend()
    fig.suptitle("BLS and PID tuned by the same rule: means with 95 % CI", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


def write(doc, out_dir):
    """compare.json, compare.md and compare.png in out_dir; returns their paths."""
    os.makedirs(out_dir, exist_ok=True)
    js = os.path.join(out_dir, "compare.json")
    with open(js, "w") as f:
        json.dump(_jsonable(doc), f, indent=2)
    md = os.path.join(out_dir, "compare.md")
    with open(md, "w") as f:
        f.write(markdown(doc))
    return [js, md, plot(doc, os.path.join(out_dir, "compare.png"))]


# ---- the command ---------------------------------------------------------------------------

def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "compare", help="BLS against PID, both tuned by the same rule, on held-out tasks and under faults",
        description=__doc__.split("\n\n")[1])
    parser.add_argument("--out", default=os.path.join("out", "compare"), help="output folder (default out/compare)")
    parser.add_argument("--budget", type=int, default=30, help="cost evaluations per controller (default 30)")
    parser.add_argument("--train-seeds", default="1-3", help="seeds of the training set (default 1-3)")
    parser.add_argument("--seeds", default="101-120", help="seeds of the held-out tasks (default 101-120)")
    parser.add_argument("--robust-seeds", default="101-110", help="seeds of the robustness runs (default 101-110)")
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: the cores)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    parser.set_defaults(func=cmd_compare)


def cmd_compare(args):
    if args.budget < 1:
        raise UsageError(f"--budget must be at least 1, got {args.budget}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    seeds = {k: parse_seeds(getattr(args, k)) for k in ("train_seeds", "seeds", "robust_seeds")}
    overlap = sorted(set(seeds["train_seeds"]) & (set(seeds["seeds"]) | set(seeds["robust_seeds"])))
    if overlap:
        raise UsageError(f"--train-seeds and the held-out seeds must differ, both have {overlap}")
    doc = compare(args.budget, seeds["train_seeds"], seeds["seeds"], seeds["robust_seeds"], workers=args.workers,
                  quiet=args.quiet)
    for path in write(doc, args.out):
        print(path)
    for c, t in doc["tuning"].items():
        print(f"{c}: training cost {t['cost_default']:.4f} -> {t['cost_tuned']:.4f} with "
              + ", ".join(f"{n} {v:g}" for n, v in t["tuned"].items()))
    return 1 if doc["failed"] else 0
