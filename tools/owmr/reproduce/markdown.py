"""report.md of ``owmr reproduce``: the summary document as tables, ours beside the paper's.

Every table takes its numbers from summary.json's document (owmr.reproduce.report),
so the report and the JSON cannot disagree; each section ends with the lines
that say where ours and the paper's differ and why. A part that was not
measured shows the reason its entry gives.
"""

import os

from ..paths import ROOT


def _f(v, spec=".3f", unit=""):
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (list, tuple)):
        return ", ".join(_f(x, spec) for x in v)
    return f"{v:{spec}}{unit}"


def _ci(ci, spec=".4f"):
    return "-" if not ci else f"[{ci[0]:{spec}}, {ci[1]:{spec}}]"


def _table(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(head))) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def _figure(doc, key, caption):
    path = doc.get("figures", {}).get(key)
    if not isinstance(path, str) or not path.endswith(".png"):
        return f"*{caption}: {path or 'not drawn'}.*\n"
    rel = os.path.relpath(os.path.join(ROOT, path), doc["out"])
    return f"![{caption}]({rel})\n"


def _figures(doc, keys):
    """The figures of [(key, caption), ...], one paragraph each."""
    return [_figure(doc, key, caption) for key, caption in keys]


def _significance(diff):
    ci = diff.get("ci95")
    if not ci:
        return "too few seeds for an interval"
    if ci[1] < 0:
        return "BLS lower, the interval excludes 0"
    if ci[0] > 0:
        return "PID lower, the interval excludes 0"
    return "no difference the seeds can tell (the interval includes 0)"


WHY = {
    "p2p": "The paper's \"RMS error\" has no unit or formula; we read it as the RMS distance to the target over a "
           "20 s window (owmr.metrics), a window the paper does not state, so the value depends on it. Under this "
           "reading a move that settles in about 11 s gives about 5.7, the paper's size.",
    "circle": "The paper gives neither the circle's radius nor its speed. We chose r = 2 m at 0.5 m/s "
              "(docs/controller.md): the RMS grows with speed, and about 1.5 m/s gives the paper's size.",
    "random_target": "The paper gives the walk's length (30 m) but not its law; ours is a seeded walk at "
                     "0.3-1.0 m/s turning at most 0.5 rad/s (docs/controller.md), and the RMS scales with the "
                     "walk's speed.",
}


def _control(doc):
    out = ["## Motion control (section 5.1, Figs. 8-10)\n",
           "Each task runs with BLS and with PID over seeds 1..n in the SIL (the same bytes as the bus). "
           "*mean ± sd* is over the seeds, the interval is the mean's 95 % (Student's t), and *headline* is "
           "seed 1 run over the CAN bus, whose log `runs` names. *BLS - PID* pairs the seeds: the same seed "
           "gives both controllers the same noise.\n"]
    rows = []
    for task, label in (("p2p", "point-to-point RMS [m]"), ("circle", "circle RMS [m]"),
                        ("random_target", "random target RMS [m]")):
        e = doc.get(task)
        if isinstance(e, str):
            rows.append([label, "-", e, "", "", "", ""])
            continue
        for ctrl in ("bls", "pid"):
            c = e[ctrl]
            rows.append([label, ctrl.upper(), f"{_f(c['rms_m'], '.4f')} ± {_f(c['sd'], '.4f')}", c["seeds"],
                         _ci(c.get("ci95")), _f(c.get("rms_m_headline"), ".4f"), _f(c["paper"]["rms_m"], "g")])
        if task == "p2p":
            for ctrl in ("bls", "pid"):
                c = e[ctrl]
                rows.append(["point-to-point settling [s]", ctrl.upper(),
                             f"{_f(c.get('settling_s'), '.2f')} ± {_f(c.get('settling_sd'), '.2f')}",
                             f"{c['seeds'] - c.get('not_settled', 0)} settled",
                             _ci(c.get("settling_ci95"), ".2f"), _f(c.get("settling_s_headline"), ".2f"),
                             _f(c["paper"]["settling_s"], "g")])
    out.append(_table(["figure", "controller", "ours: mean ± sd", "seeds", "95 % CI", "headline (bus, seed 1)",
                       "paper"], rows))
    for task in ("p2p", "circle", "random_target"):
        e = doc.get(task)
        if isinstance(e, str):
            continue
        d = e["bls_minus_pid"]
        same = [e[c].get("bus_log_equals_sil_log") for c in ("bls", "pid")]
        same = "not compared" if None in same else _f(all(same))
        out.append(f"- **{task}.** BLS - PID = {_f(d['rms_m'], '+.4f')} m, 95 % CI {_ci(d['ci95'])} over "
                   f"{d['seeds']} seeds: {_significance(d)}. The paper has BLS lower. {WHY[task]}"
                   f" The headline bus logs and the SIL's seed-1 logs are the same bytes: {same}.")
    out.append("")
    return out + _figures(doc, (("p2p", "Fig. 8: point-to-point, BLS and PID"), ("circle", "Fig. 9: circle tracking"),
                                ("random_target", "Fig. 10: random moving target"), ("seeds", "RMS of every seed")))


def _table2(doc):
    out = ["## Downscaled A* (section 4.1, Table 2)\n"]
    t2 = doc.get("table2")
    if isinstance(t2, str):
        return out + [t2 + "\n"]
    rows = []
    for r in t2:
        pp = r.get("paper") or {}
        rows.append([r.get("map", "-"), r["k"], _f(r.get("time_ms"), ".1f"), _f(r.get("length_px"), ".2f"),
                     _f(r.get("length_increase_pct"), ".2f"), _f(pp.get("time_s"), "g"), _f(pp.get("length_px"), "g"),
                     _f(pp.get("length_increase_pct"), ".2f")])
    out.append(_table(["map", "k", "time [ms]", "length [px]", "increase [%]", "paper time [s]",
                       "paper length [px]", "paper increase [%]"], rows))
    out.append("- Times are not comparable in absolute terms: the paper's are seconds of its A* "
               "(2310.6 s at k = 1), ours milliseconds of compiled jump point search on the same grid size. "
               "The increase with k is the figure to compare; our paper-like map puts obstacle edges on a "
               "30 px lattice, as the paper's appears to, and the second map (ours) does not.\n")
    return out


def _methods_table(entry, methods, keys, paper=True):
    """Rows of method, then per (ours key, paper key, format) ours beside the paper's (a blank
    for a map the paper did not use)."""
    rows = []
    for m in methods:
        e = entry.get(m)
        if not isinstance(e, dict):
            rows.append([m, _f(e)] + [""] * (len(keys) * 2 - 1))
            continue
        pp = e.get("paper") or {}
        cells = [m]
        for ours, theirs, spec in keys:
            cells += [_f(e.get(ours), spec), _f(pp.get(theirs), spec) if paper else ""]
        rows.append(cells)
    return rows


def _warehouse(doc):
    out = ["## Warehouse (sections 5.2.1-5.2.2, Table 3, Figs. 11-12)\n",
           "One robot of the paper's size, ideal (it moves exactly as planned), on the paper-like map and on "
           "ours. *astar* is full-resolution A* and its path follower; the hybrid downscales by the "
           "scenario's k.\n"]
    heads = ["method", "ours [ms]", "paper [s]", "ours [m]", "paper [m]"]
    for key, title, methods, keys in (
            ("warehouse_static", "Static warehouse", ("astar", "fahp", "hybrid"),
             (("time_ms", "time_s", ".2f"), ("length_m", "length_m", ".2f"))),
            ("warehouse_dynamic", "Dynamic warehouse: each plan's time", ("astar", "hybrid"),
             (("plan_ms", "plan_s", ".2f"), ("length_m", "length_m", ".2f")))):
        entry = doc.get(key)
        out.append(f"**{title}.**\n")
        if isinstance(entry, str):
            out.append(entry + "\n")
            continue
        out.append(f"Paper-like map (`{entry.get('scenario', '?')}`):\n")
        out.append(_table(heads, _methods_table(entry, methods, keys)))
        second = entry.get("second_map")
        if isinstance(second, dict):
            out.append(f"Our harder map (`{second.get('scenario', '?')}`, passages off the coarse grid):\n")
            out.append(_table(heads, _methods_table(second, methods, keys, paper=False)))
    out.append("- The paper's times are seconds of its planner; ours are milliseconds of the C planner, so only "
               "the ratio of A* to the hybrid compares. The paper's map is not published: ours is generated after "
               "its geometry (host_sim/maps/make_paper_warehouse.py, docs/maps.md).")
    s, d = doc.get("warehouse_static"), doc.get("warehouse_dynamic")
    if isinstance(s, dict) and isinstance(s.get("hybrid"), dict) and isinstance(s.get("astar"), dict):
        longer = s["hybrid"]["length_m"] > s["astar"]["length_m"]
        out.append(f"- The hybrid's route is {'longer' if longer else 'shorter'} than A*'s on the static map "
                   f"({s['hybrid']['length_m']:.2f} against {s['astar']['length_m']:.2f} m); the paper has it "
                   "0.4 m shorter." + (" The inflation by radius and margin puts the inflated edges off the 30 px "
                                       "lattice at k = 15, so the coarse path detours (docs/maps.md gives the "
                                       "lengths at k = 5)." if longer else ""))
    if isinstance(d, dict) and isinstance(d.get("astar"), dict) and isinstance(d.get("hybrid"), dict):
        out.append(f"- Dynamic map: A* planned {len(d['astar'].get('plan_ms', []))} times and the hybrid "
                   f"{len(d['hybrid'].get('plan_ms', []))} (the paper: 3 each).")
    out.append("")
    return out + _figures(doc, (("fig11_static", "Fig. 11: static warehouse"),
                                ("fig12_dynamic", "Fig. 12: dynamic warehouse"),
                                ("fig11_static_warehouse", "Fig. 11 on our map"),
                                ("fig12_dynamic_warehouse", "Fig. 12 on our map")))


def _valet(doc):
    out = ["## Valet parking (section 5.2.3, Figs. 13-15)\n",
           "Two robots of radius 2.7 m in the lot over one CAN bus, closed loop with the firmware; distances "
           "are what the true pose travelled.\n"]
    v = doc.get("valet")
    if isinstance(v, str):
        return out + [v + "\n"]
    rows = []
    for mode in ("independent", "interacting"):
        for name, e in v[mode].items():
            rows.append([mode, name, _f(e.get("astar_m"), ".2f"), _f(e["paper"]["astar_m"], ".2f"),
                         _f(e.get("hybrid_m"), ".2f"), _f(e["paper"]["hybrid_m"], ".2f"),
                         f"{_f(e.get('astar_reached'))} / {_f(e.get('hybrid_reached'))}",
                         f"{_f(e.get('astar_min_separation_m'), '.2f')} / {_f(e.get('hybrid_min_separation_m'), '.2f')}"])
    out.append(_table(["run", "robot", "A* [m]", "paper A*", "hybrid [m]", "paper hybrid", "reached A* / hybrid",
                       "min separation A* / hybrid [m]"], rows))
    out.append("- For the interacting run the paper quotes A*'s distances of the independent run; ours are "
               "A* followers that meet and avoid each other. The interacting split between the robots is "
               "one-sided (docs/fahp-hybrid.md, \"Valet and fleet, measured\").\n")
    return out + _figures(doc, (("valet_scenario", "Fig. 13: the valet scenario"),
                                ("valet.independent.astar", "Fig. 14: independent, A*"),
                                ("valet.independent.hybrid", "Fig. 14: independent, A*-FAHP"),
                                ("valet.interacting.astar", "Fig. 15: interacting, A*"),
                                ("valet.interacting.hybrid", "Fig. 15: interacting, A*-FAHP")))


def _closed_loop(doc):
    out = ["## Beyond the paper: planning in closed loop with 3 % noise\n"]
    c = doc.get("closed_loop_planning")
    if isinstance(c, str):
        return out + [c + "\n"]
    out.append(f"`{c['scenario']}` over the bus, BLS, localisation noise {c['localisation_noise']:g}, seed 1. The "
               f"noise grows with the distance from the start (3 % of it: about 2 m at the goal), so the planner, "
               f"which sees the measured pose, cannot hold its goal tolerance there. A route ends where the true "
               f"pose first comes within {c['arrival_m']:g} m of the goal; runs stop at {c['duration_s']:g} s.\n")
    rows = []
    for m in ("astar", "hybrid"):
        e = c.get(m)
        if not isinstance(e, dict):
            rows.append([m, _f(e), "", "", "", ""])
            continue
        rows.append([m, _f(e["arrival_s"], ".2f"), _f(e["travel_to_arrival_m"], ".2f"), e["plans"], e["replans"],
                     _f(e["min_clearance_m"], ".3f")])
    out.append(_table(["method", "arrival [s]", "route to arrival [m]", "plans", "replans", "min clearance [m]"],
                      rows))
    if "hybrid_shorter" in c:
        verdict = "shorter" if c["hybrid_shorter"] else "longer"
        out.append(f"- The paper's claim (any-angle sub-goals give a shorter route than grid A*): in closed loop "
                   f"the hybrid's route is {verdict} than A*'s, by {_f(abs(c['hybrid_minus_astar_m']), '.2f')} m. "
                   "One seed.\n")
    else:
        for m, other in (("hybrid", "astar"), ("astar", "hybrid")):
            e, o = c.get(m), c.get(other)
            if isinstance(e, dict) and isinstance(o, dict) and e["arrival_s"] is not None and o["arrival_s"] is None:
                out.append(f"- The {m} arrived after {e['travel_to_arrival_m']:.2f} m; the {other} did not come within "
                           f"{c['arrival_m']:g} m of the goal in {c['duration_s']:g} s: it drove "
                           f"{_f(o['travel_m'], '.2f')} m in {o['replans']} replans and ended "
                           f"{_f(o['final_goal_distance_m'], '.2f')} m from the goal. One seed.\n")
    return out


def _comparison(doc, compare_md):
    out = ["## Beyond the paper: a fair controller comparison\n"]
    c = doc.get("controller_comparison")
    if isinstance(c, str):
        return out + [c + "\n"]
    if compare_md:
        with open(compare_md) as f:
            text = f.read()
        lines = text.splitlines()
        if lines and lines[0].startswith("# "):
            lines = lines[1:]
        out.append("\n".join(("#" + ln) if ln.startswith("## ") or ln.startswith("### ") else ln
                             for ln in lines).strip() + "\n")
    else:
        out.append("See summary.json, `controller_comparison`.\n")
    return out


def render(doc, compare_md=None):
    """The text of report.md for the summary document doc."""
    head = [f"# Reproducing {doc['paper']}\n",
            f"Made by `make reproduce` (owmr reproduce) at commit `{doc.get('commit') or '?'}`. "
            "Every number below is in summary.json, each beside the paper's, with the LCM log of each "
            "headline run under `runs`. Stages and their wall times: " +
            ", ".join(f"{k} {v.get('status')} ({v.get('wall_s', 0):.0f} s)" for k, v in doc.get("stages", {}).items())
            + ".\n"]
    body = _control(doc) + _table2(doc) + _warehouse(doc) + _valet(doc) + _closed_loop(doc) + \
        _comparison(doc, compare_md)
    return "\n".join(head + body)
