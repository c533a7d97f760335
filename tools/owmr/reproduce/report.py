"""The report of ``owmr reproduce``: summary.json, report.md and the figures, from the parts.

Reads what the stages left in out/reproduce/parts/ (sweep.csv, bus.json,
planning.json, compare/compare.json, stages.json) and writes:

- ``summary.json``: the keys p2p, circle, random_target (per controller
  ``rms_m`` the mean over seeds, ``sd``, ``seeds``, ``rms_m_headline``, and for
  p2p ``settling_s``), table2, warehouse_static, warehouse_dynamic, valet,
  closed_loop_planning and controller_comparison, each entry with ``"paper"``
  beside ours; ``runs``, each headline run's LCM log relative to the project's
  root (``runs.circle.bls``); ``figures``. An entry whose stage did not run or
  failed is a string that says why.
- ``report.md``: the same as tables a reader can check, with one line per
  result on where ours and the paper's differ and why.
- ``figures/``: Figs. 8-10 and 13-15 drawn here from the bus logs (11 and 12
  come from the planning stage), and a picture of the seeds' spread.
"""

import json
import os
import subprocess

from .. import sweep
from ..paths import ROOT
from . import paper, tracking, valet, write_json
from .bus import CONTROLLERS, TRACKING

REPORT = "report.md"
SUMMARY = "summary.json"
SEEDS_FIGURE = "seeds_rms.png"


def _read(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def _why(stages, stage, what):
    s = (stages or {}).get(stage)
    if s is None:
        return f"not measured: the {stage} stage has not run (owmr reproduce --stages {stage})"
    if s.get("status") != "ok":
        return f"not measured: the {stage} stage failed: {s.get('error', '?').splitlines()[0]}"
    return f"not measured: the {stage} stage left no {what}"


def _commit():
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT, capture_output=True, text=True,
                             timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _runs(bus_runs):
    """The ``runs`` entry: every headline run's log, relative to the root, or why it is missing."""
    def log(name):
        r = bus_runs.get(name, {})
        return r["log"] if r.get("status") == "ok" else f"missing: {r.get('error', 'the run has not run')}"

    out = {t: {c: log(f"{t}.{c}") for c in CONTROLLERS} for t in TRACKING}
    out["valet"] = {m: {meth: log(f"valet.{m}.{meth}") for meth in ("astar", "hybrid")}
                    for m in ("independent", "interacting")}
    out["closed_loop"] = {meth: log(f"closed_loop.{meth}") for meth in ("astar", "hybrid")}
    return out


def _seeds_figure(rows, png):
    """The RMS of every seed, per task and controller, with the mean and its 95 % interval."""
    from ..plot import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(1, len(TRACKING), figsize=(13, 4))
    for ax, task in zip(axes, TRACKING):
        for i, ctrl in enumerate(CONTROLLERS):
            v = [r["rms_m"] for r in rows if tracking.task_of(r) == task and r["controller"] == ctrl
                 and r["status"] == "ok"]
            if not v:
                continue
            s = tracking.stats(v)
            ax.plot([i + 0.08 * ((j % 5) - 2) for j in range(len(v))], v, "o", ms=3, alpha=0.6, color=f"C{i}")
            if s["ci95"]:
                ax.errorbar([i + 0.3], [s["mean"]], yerr=[[s["mean"] - s["ci95"][0]], [s["ci95"][1] - s["mean"]]],
                            fmt="s", color="k", capsize=4)
            ax.plot([i - 0.3, i + 0.4], [tracking.PAPER[task][ctrl]["rms_m"]] * 2, "--", color=f"C{i}", lw=1)
        ax.set_xticks(range(len(CONTROLLERS)), [c.upper() for c in CONTROLLERS])
        ax.set_title(f"{task}")
        ax.set_ylabel("RMS [m]")
        ax.grid(True, alpha=0.3)
    fig.suptitle("RMS error of every seed (dots), the mean and its 95 % interval (square), the paper's (dashed)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def build(out, seeds_wanted=None):
    """The summary document of the parts in out/parts (also drawing the figures); returns it."""
    parts = os.path.join(out, "parts")
    fig_dir = os.path.join(out, "figures")
    os.makedirs(fig_dir, exist_ok=True)
    stages = _read(os.path.join(parts, "stages.json")) or {}
    bus_doc = _read(os.path.join(parts, "bus.json"))
    bus_runs = (bus_doc or {}).get("runs", {})
    csv_path = os.path.join(parts, "sweep.csv")
    rows = sweep.read_csv(csv_path) if os.path.exists(csv_path) else None
    for r in rows or []:
        r["controller"] = str(r["controller"])
    planning = _read(os.path.join(parts, "planning.json"))
    compare = _read(os.path.join(parts, "compare", "compare.json"))

    doc = {"paper": "Kim, Suh & Han (2020), Development of a Hybrid Path Planning Algorithm and a Bio-Inspired "
                    "Control for an Omni-Wheel Mobile Robot",
           "commit": _commit(), "seeds_wanted": seeds_wanted, "sections": paper.SECTIONS}
    figures = {}
    if rows:
        doc.update(tracking.summarise(rows, bus_runs))
        figures["seeds"] = _seeds_figure(rows, os.path.join(fig_dir, SEEDS_FIGURE))
    else:
        for t in TRACKING:
            doc[t] = _why(stages, "sweep", "sweep.csv")
    for key in ("table2", "warehouse_static", "warehouse_dynamic"):
        doc[key] = planning[key] if planning and key in planning else _why(stages, "planning", key)
    if planning:
        for f in planning.get("figures", []):
            figures[os.path.splitext(os.path.basename(f))[0]] = f
    if bus_doc is not None:
        doc["valet"] = valet.summarise(bus_runs)
        doc["closed_loop_planning"] = valet.closed_loop(bus_runs)
        figures.update(tracking.figures(bus_runs, fig_dir))
        figures.update(valet.figures(bus_runs, fig_dir))
    else:
        doc["valet"] = doc["closed_loop_planning"] = _why(stages, "bus", "bus.json")
    doc["controller_comparison"] = compare if compare is not None else _why(stages, "compare", "compare.json")
    doc["runs"] = _runs(bus_runs)
    doc["figures"] = {k: (os.path.relpath(v, ROOT) if isinstance(v, str) and os.path.isabs(v) else v)
                      for k, v in figures.items()}
    doc["stages"] = stages
    doc["out"] = os.path.abspath(out)
    return doc


def write(out, seeds_wanted=None):
    """Writes summary.json and report.md into out; returns their paths."""
    from .markdown import render

    compare_md = os.path.join(out, "parts", "compare", "compare.md")
    doc = build(out, seeds_wanted)
    text = render(doc, compare_md if os.path.exists(compare_md) else None)
    del doc["out"]
    summary = os.path.join(out, SUMMARY)
    write_json(summary, doc)
    report = os.path.join(out, REPORT)
    with open(report, "w") as f:
        f.write(text)
    return [summary, report]

