"""owmr.reproduce.planning: Table 2 and the warehouse runs on both maps, with the paper's values, Figs. 11-12.

run() is run once on the real tools (owmr-plan, owmr-hybrid) with one repeat per
figure. The checks are what must hold whatever the numbers: the keys, every k
of both maps, the optimum at k = 1 as the shortest, lengths above the straight
line from start to goal, the hybrid near A*, a plan time per plan with the
paper's two replans, the paper's values as the paper prints them (checked
against each other), and PNGs with the routes drawn in them.
"""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from PIL import Image

from owmr import paths
from owmr.errors import OwmrError, UsageError
from owmr.reproduce import planning

SCALES = [1, 2, 3, 5, 6, 10, 15]
MAPS = {"paper_warehouse": ("paper_warehouse_static.yaml", "paper_warehouse_dynamic.yaml"),
        "warehouse": ("warehouse_static.yaml", "warehouse_dynamic.yaml")}
# The paper: Table 2 (k: s, px, +%), Table 3 and section 5.2.2.
PAPER_TABLE2 = {1: (2310.6, 863.01, 0.00), 2: (207.9, 864.18, 0.14), 3: (59.1, 863.6, 0.07),
                5: (17.9, 867.7, 0.54), 6: (12.5, 868.87, 0.68), 10: (5.1, 873.55, 1.22), 15: (2.8, 873.55, 1.22)}
PAPER_STATIC = {"astar": (2310.6, 87.94), "fahp": (None, 106.36), "hybrid": (2.8, 87.54)}
PAPER_DYNAMIC = {"astar": ([1348.12, 577.13, 22.15], 52.14), "hybrid": ([1.18, 0.82, 0.19], 51.0)}
HYBRID_RED = (0xD6, 0x27, 0x28)  # matplotlib's C3, the hybrid's route


class Recorder:
    def __init__(self):
        self.updates = []

    def update(self, n, text=None):
        self.updates.append((n, text))

    def write(self, line):
        pass


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp("planning")
    progress = Recorder()
    return planning.run(str(out), progress=progress, repeat=1), progress, out


def scenario(name):
    with open(paths.scenario(name)) as f:
        return yaml.safe_load(f)


def resolution(map_name):
    with open(os.path.join(paths.ROOT, "host_sim", "maps", f"{map_name}.yaml")) as f:
        return float(yaml.safe_load(f)["resolution"])


def straight_m(sc):
    return math.dist(sc["start"][:2], sc["goal"][:2])


def entries(result, key):
    """{map name: entry} of the headline map and the second map."""
    first = result[key]
    return {first["map"]: first, first["second_map"]["map"]: first["second_map"]}


def test_keys(done):
    result, _, _ = done
    assert set(result) == {"table2", "warehouse_static", "warehouse_dynamic", "figures"}
    json.dumps(result)  # JSON-able
    for key in ("warehouse_static", "warehouse_dynamic"):
        assert set(entries(result, key)) == set(MAPS)
        assert result[key]["map"] == "paper_warehouse"


def test_table2_rows(done):
    result, _, _ = done
    for name, (static, _) in MAPS.items():
        rows = [r for r in result["table2"] if r["map"] == name]
        assert [r["k"] for r in rows] == SCALES
        assert rows[0]["length_increase_pct"] == 0.0
        sc = scenario(static)
        res = resolution(name)
        best = rows[0]["length_px"]
        assert best >= straight_m(sc) / res - 1e-6
        for r in rows:
            assert r["time_ms"] > 0 and r["length_px"] > 0
            assert r["length_px"] >= best - 1e-6  # the full-resolution optimum is the shortest
            assert r["length_increase_pct"] == pytest.approx(100 * (r["length_px"] / best - 1), abs=1e-9)
            assert r["length_m"] == pytest.approx(r["length_px"] * res)
            s, px, inc = PAPER_TABLE2[r["k"]]
            assert r["paper"] == {"time_s": s, "length_px": px, "length_increase_pct": inc}


def test_paper_table2_is_consistent():
    # The quoted increases follow from the quoted lengths (a mistyped value would not).
    best = PAPER_TABLE2[1][1]
    for _, px, inc in PAPER_TABLE2.values():
        assert 100 * (px / best - 1) == pytest.approx(inc, abs=0.01)


def test_static_runs(done):
    result, _, _ = done
    for name, e in entries(result, "warehouse_static").items():
        static = MAPS[name][0]
        assert e["scenario"] == os.path.join("host_sim", "scenarios", static)
        line = straight_m(scenario(static))
        for method, (secs, metres) in PAPER_STATIC.items():
            run = e[method]
            assert run["outcome"] == "reached"
            assert run["length_m"] > line
            assert run["paper"] == {"time_s": secs, "length_m": metres}
        assert e["astar"]["time_ms"] > 0 and e["hybrid"]["time_ms"] > 0
        assert e["astar"]["plans"] == 1 and e["fahp"]["plans"] == 0
        assert e["astar"]["scale"] == 1 and e["hybrid"]["scale"] == scenario(static)["planner"]["scale"]
        assert e["astar"]["jps"]["length_m"] == pytest.approx(e["astar"]["length_m"], rel=0.05)
        assert 0.9 * e["astar"]["length_m"] <= e["hybrid"]["length_m"] <= 1.5 * e["astar"]["length_m"]


def test_dynamic_runs(done):
    result, _, _ = done
    for name, e in entries(result, "warehouse_dynamic").items():
        dynamic = MAPS[name][1]
        assert e["scenario"] == os.path.join("host_sim", "scenarios", dynamic)
        line = straight_m(scenario(dynamic))
        for method, (plan_s, metres) in PAPER_DYNAMIC.items():
            run = e[method]
            assert run["outcome"] == "reached"
            assert run["length_m"] > line
            assert len(run["plan_ms"]) == run["plans"] >= 1
            assert all(ms > 0 for ms in run["plan_ms"])
            assert run["paper"]["plan_s"] == plan_s and run["paper"]["length_m"] == metres
            assert run["paper"]["time_s"] == pytest.approx(sum(plan_s), abs=0.01)
        assert 0.9 * e["astar"]["length_m"] <= e["hybrid"]["length_m"] <= 1.5 * e["astar"]["length_m"]
    paper_map = result["warehouse_dynamic"]
    # Two obstacles appear on the paper warehouse's route: the initial plan and two replans at least.
    assert len(paper_map["hybrid"]["plan_ms"]) >= 3 and len(paper_map["astar"]["plan_ms"]) >= 3


def test_plan_medians():
    def run(*ms):
        return {"scenario": "s.yaml", "method": "hybrid", "plans": [{"time_ms": x} for x in ms]}

    assert planning.plan_medians([run(1.0, 5.0), run(3.0, 4.0), run(2.0, 9.0)]) == [2.0, 5.0]
    with pytest.raises(OwmrError, match="1 or 2 plans"):
        planning.plan_medians([run(1.0, 5.0), run(3.0)])


def test_figures(done):
    result, _, out = done
    names = [os.path.basename(p) for p in result["figures"]]
    assert names[:2] == ["fig11_static.png", "fig12_dynamic.png"]
    assert len(names) == 4 and len(set(names)) == 4
    for p in result["figures"]:
        path = p if os.path.isabs(p) else os.path.join(paths.ROOT, p)
        assert os.path.dirname(path) == str(out)
        with Image.open(path) as im:
            assert im.format == "PNG"
            px = np.asarray(im.convert("RGB")).reshape(-1, 3)
        assert px.shape[0] > 400 * 300
        # The hybrid's route is drawn (its colour covers some pixels, not a legend swatch only).
        red = np.all(np.abs(px.astype(int) - HYBRID_RED) <= 8, axis=1).sum()
        assert red > 500, p


def test_progress_counts_to_steps(done):
    _, progress, _ = done
    counts = [n for n, _ in progress.updates]
    assert counts == list(range(1, planning.STEPS + 1))
    assert all(text.startswith("planning: ") for _, text in progress.updates)


def test_bad_repeat(tmp_path):
    with pytest.raises(UsageError):
        planning.run(str(tmp_path), repeat=0)
    r = subprocess.run([sys.executable, "-m", "owmr.reproduce.planning", "--out", str(tmp_path), "--repeat", "0"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "error: --repeat" in r.stderr and "Traceback" not in r.stderr


def test_missing_tools(tmp_path):
    env = {**os.environ, "OWMR_BUILD": str(tmp_path / "nobuild")}
    r = subprocess.run([sys.executable, "-m", "owmr.reproduce.planning", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode != 0
    assert "error:" in r.stderr and "is not built" in r.stderr and "Traceback" not in r.stderr


def test_cli_writes_json_and_table(tmp_path, capsys):
    assert planning.main(["--out", str(tmp_path), "--repeat", "1"]) == 0
    with open(tmp_path / "planning.json") as f:
        written = json.load(f)
    assert len(written["table2"]) == 2 * len(SCALES)
    shown = capsys.readouterr().out
    assert "Table 2" in shown and "paper_warehouse" in shown and "fig12_dynamic.png" in shown
