"""`owmr reproduce`: statistics, the summary's entries, the report, the stages' refusals.

The statistics are checked against the standard library and scipy computed here; the
entries against synthetic parts whose values the test chooses; one real run of the
sweep and report stages with two seeds checks the files and the kept headline logs.
The bus stage runs in `make reproduce` (it needs `owmr vcan`); here only its refusals.
"""

import json
import math
import os
import statistics
import subprocess
import sys

import pytest
from scipy import stats as st

from owmr import paths, sweep
from owmr.reproduce import bus, paper, report, tracking, valet

KEYS = ("p2p", "circle", "random_target", "table2", "warehouse_static", "warehouse_dynamic", "valet", "runs")


def owmr(*args, env=None):
    return subprocess.run([sys.executable, "-m", "owmr.cli", *args], capture_output=True, text=True, timeout=600,
                          env=env)


def test_stats_against_scipy():
    v = [0.031, 0.047, 0.038, 0.052, 0.029, 0.044]
    s = tracking.stats(v)
    assert s["n"] == 6
    assert s["mean"] == pytest.approx(statistics.mean(v), rel=1e-12)
    assert s["sd"] == pytest.approx(statistics.stdev(v), rel=1e-12)
    lo, hi = st.t.interval(0.95, len(v) - 1, loc=statistics.mean(v), scale=st.sem(v))
    assert s["ci95"] == pytest.approx([lo, hi], rel=1e-9)
    assert tracking.stats([1.0, None, float("nan"), 3.0])["n"] == 2
    assert tracking.stats([])["mean"] is None
    one = tracking.stats([2.0])
    assert one["sd"] == 0.0 and one["ci95"] is None


def _rows(values):
    """Synthetic sweep rows: values[(task, ctrl)] = list of RMS by seed 1.."""
    rows = []
    for (task, ctrl), rms in values.items():
        for seed, v in enumerate(rms, 1):
            rows.append({"job": len(rows), "scenario": paths.scenario(bus.TRACKING_FILES[task]), "seed": seed,
                         "controller": ctrl, "status": "ok", "rms_m": v,
                         "settling_s": 10.0 + seed if task == "p2p" and seed != 2 else None})
    return rows


def test_summarise_means_pairs_and_headline():
    vals = {(t, c): [0.1 * (i + 1) + (0.01 if c == "pid" else 0.0) for i in range(4)]
            for t in bus.TRACKING for c in bus.CONTROLLERS}
    rows = _rows(vals)
    bus_runs = {"circle.bls": {"status": "ok", "seed": 1, "log": "x", "rms_tracking_error_m": vals[("circle", "bls")][0]},
                "circle.pid": {"status": "ok", "seed": 1, "log": "y", "rms_tracking_error_m": 0.5},
                "p2p.bls": {"status": "error", "error": "the firmware did not start\nmore"}}
    doc = tracking.summarise(rows, bus_runs)
    c = doc["circle"]
    assert c["bls"]["rms_m"] == pytest.approx(0.25) and c["bls"]["seeds"] == 4
    assert c["bls"]["sd"] == pytest.approx(statistics.stdev(vals[("circle", "bls")]))
    assert c["bls"]["paper"] == paper.CIRCLE["bls"]
    assert c["bls"]["rms_m_headline"] == vals[("circle", "bls")][0] and c["bls"]["bus_equals_sil"] is True
    assert c["pid"]["bus_equals_sil"] is False
    assert c["bls_minus_pid"]["rms_m"] == pytest.approx(-0.01) and c["bls_minus_pid"]["sd"] == pytest.approx(0, abs=1e-12)
    assert "firmware did not start" in doc["p2p"]["bls"]["rms_m_headline"]
    assert "bus stage" in doc["random_target"]["pid"]["rms_m_headline"]
    p = doc["p2p"]["bls"]
    assert p["not_settled"] == 1 and p["settling_s"] == pytest.approx(statistics.mean([11.0, 13.0, 14.0]))


def _map_run(robots):
    return {"status": "ok", "log": "l", "robots": [
        {"name": n, "reached": ok, "travel_m": m, "min_separation_m": 5.5, "replans": 2, "plans": 3, "subgoals": 9,
         "min_clearance_m": 0.4, "simulated_s": 40.0, "arrival_s": 30.0 if ok else None,
         "travel_to_arrival_m": m - 0.5 if ok else None} for n, m, ok in robots]}


def test_valet_and_closed_loop_entries():
    runs = {"valet.independent.hybrid": _map_run([("R1", 34.0, True), ("R2", 35.0, True)]),
            "valet.independent.astar": _map_run([("R1", 32.4, True), ("R2", 33.3, True)]),
            "valet.interacting.hybrid": {"status": "error", "error": "timed out"},
            "closed_loop.hybrid": _map_run([("", 88.0, True)]),
            "closed_loop.astar": _map_run([("", 87.0, True)])}
    v = valet.summarise(runs)
    assert v["independent"]["R2"]["hybrid_m"] == 35.0 and v["independent"]["R1"]["astar_m"] == 32.4
    assert v["independent"]["R1"]["paper"] == paper.VALET["independent"]["R1"]
    assert "timed out" in v["interacting"]["R1"]["hybrid_m"]
    assert "not run" in v["interacting"]["R2"]["astar_m"]
    c = valet.closed_loop(runs)
    assert c["hybrid_shorter"] is False and c["hybrid_minus_astar_m"] == pytest.approx(1.0)
    assert c["hybrid"]["travel_to_arrival_m"] == 87.5
    assert "hybrid_shorter" not in valet.closed_loop({"closed_loop.hybrid": runs["closed_loop.hybrid"]})


def test_report_of_a_sweep_alone_says_why_the_rest_is_missing(tmp_path):
    out = tmp_path / "rep"
    (out / "parts").mkdir(parents=True)
    vals = {(t, c): [0.2, 0.3, 0.25] for t in bus.TRACKING for c in bus.CONTROLLERS}
    sweep.write_csv(_rows(vals), str(out / "parts" / "sweep.csv"))
    with open(out / "parts" / "stages.json", "w") as f:
        json.dump({"sweep": {"status": "ok", "wall_s": 1.0}, "planning": {"status": "error", "error": "no owmr-hybrid"}},
                  f)
    written = report.write(str(out), seeds_wanted=3)
    assert sorted(os.path.basename(p) for p in written) == ["report.md", "summary.json"]
    doc = json.load(open(out / "summary.json"))
    for key in KEYS:
        assert key in doc
    assert doc["circle"]["pid"]["rms_m"] == pytest.approx(0.25) and doc["circle"]["pid"]["seeds"] == 3
    assert "planning stage failed: no owmr-hybrid" in doc["table2"]
    assert "bus stage has not run" in doc["valet"]
    assert doc["runs"]["circle"]["bls"].startswith("missing")
    text = open(out / "report.md").read()
    assert "| circle RMS [m] | BLS | 0.2500 ± 0.0500 | 3 |" in text
    assert "0.1886" in text and "0.2074" in text and "5.69" in text
    fig = os.path.join(paths.ROOT, doc["figures"]["seeds"]) if not os.path.isabs(doc["figures"]["seeds"]) \
        else doc["figures"]["seeds"]
    with open(fig, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_cli_refusals(tmp_path):
    for args, msg in ((["--stages", "nope"], "--stages"), (["--seeds", "0"], "--seeds"),
                      (["--workers", "2", "--scheduler", "tcp://h:1"], "--workers")):
        proc = owmr("reproduce", "--out", str(tmp_path), *args)
        assert proc.returncode == 2 and proc.stderr.startswith("error:") and msg in proc.stderr, proc.stderr


def test_bus_stage_refusals(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("OWMR_CAN")}
    proc = subprocess.run([sys.executable, "-m", "owmr.reproduce.bus", "--out", str(tmp_path), "--only", "nope"],
                          capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 2 and "no run named nope" in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "owmr.reproduce.bus", "--out", str(tmp_path)],
                          capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 2 and "owmr vcan" in proc.stderr
    names = [r["name"] for r in bus.runs()]
    assert len(names) == len(set(names)) == 12
    assert {"circle.bls", "valet.interacting.astar", "closed_loop.hybrid"} <= set(names)


def test_sweep_and_report_stages_end_to_end(tmp_path):
    out = tmp_path / "rep"
    proc = owmr("reproduce", "--out", str(out), "--stages", "sweep,report", "--seeds", "2", "--workers", "2")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    doc = json.load(open(out / "summary.json"))
    rows = sweep.read_csv(str(out / "parts" / "sweep.csv"))
    assert len(rows) == 3 * 2 * 2 and all(r["status"] == "ok" for r in rows)
    for task in bus.TRACKING:
        for ctrl in bus.CONTROLLERS:
            mine = [r["rms_m"] for r in rows if tracking.task_of(r) == task and r["controller"] == ctrl]
            assert doc[task][ctrl]["rms_m"] == pytest.approx(statistics.mean(mine), rel=1e-12)
            assert doc[task][ctrl]["seeds"] == 2
    kept = [r for r in rows if r.get("log")]
    assert sorted({r["seed"] for r in kept}) == [tracking.HEADLINE_SEED] and len(kept) == 6
    for r in kept:
        assert os.path.exists(os.path.join(paths.ROOT, r["log"]))
    assert doc["stages"]["sweep"]["status"] == "ok"
    assert math.isfinite(doc["p2p"]["bls"]["settling_s"])
    assert (out / "report.md").exists()


def test_arrival_is_the_first_step_within_the_radius(tmp_path):
    import numpy as np

    from owmr import scenario
    from owmr.lcmlog import read_states
    from owmr.run_sil import run_scenario_sil

    sc = scenario.load(paths.scenario("point_to_point.yaml"), seed=2)
    log = run_scenario_sil(sc, str(tmp_path / "p2p"))
    goal = sc["goal"]
    got = bus.arrival(log, [{"name": "", "goal": goal}], radius=1.0)[""]
    s = read_states(log)
    k = int(round(got["arrival_s"] / sc["dt_s"]))
    d = np.hypot(s["x"] - goal[0], s["y"] - goal[1])
    assert d[k] <= 1.0 < d[k - 1]
    # the straight 16.3 m move, less the last metre, give or take the corner it rounds
    assert 14.5 < got["travel_to_arrival_m"] < 16.5
    assert bus.arrival(log, [{"name": "", "goal": [100.0, 100.0, 0.0]}])[""]["arrival_s"] is None


def test_background_stage_keeps_its_output_and_reports_failure(tmp_path, capsys):
    from owmr.errors import OwmrError
    from owmr.reproduce import Background

    ok = Background([sys.executable, "-c", "print('one'); print('two')"], "bus", str(tmp_path / "ok.log"))
    ok.wait()
    assert open(tmp_path / "ok.log").read() == "one\ntwo\n"
    assert "bus: one" in capsys.readouterr().out
    bad = Background([sys.executable, "-c", "import sys; print('x'); sys.exit(3)"], "bus", str(tmp_path / "bad.log"))
    with pytest.raises(OwmrError, match="status 3"):
        bad.wait()
    slow = Background([sys.executable, "-c", "import time; time.sleep(60)"], "bus", str(tmp_path / "slow.log"))
    slow.stop()
    assert slow.proc.poll() is not None
