"""The warehouse after the paper's geometry (host_sim/maps/make_paper_warehouse.py, docs/maps.md):
the committed map is what the generator makes, every obstacle edge lies on the 30 px lattice
(checked by downscaling and scaling back), passages are wide enough, the static optimum is the
paper's, downscaling costs no more than the corner rounding bounds, and the dynamic scenario
makes the hybrid replan at least twice. The image is read with Pillow, apart from the planner's
loader; optima come from scipy's Dijkstra on the no-corner-cutting graph (planner_refs), not
from the planner."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from PIL import Image
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tests", "host_sim", "planner"))
from planner_refs import graph  # noqa: E402  (the reference Dijkstra's graph)

sys.path.insert(0, os.path.join(REPO, "host_sim", "maps"))
import make_paper_warehouse as PW  # noqa: E402  (its constants: the layout and the spots)

MAPS = os.path.join(REPO, "host_sim", "maps")
SCENARIOS = os.path.join(REPO, "host_sim", "scenarios")
GENERATOR = os.path.join(MAPS, "make_paper_warehouse.py")
PLAN = os.path.join(REPO, "build", "host_sim", "owmr-plan")
HYBRID = os.path.join(REPO, "build", "host_sim", "owmr-hybrid")
RES = 0.1
PAPER_OPTIMUM = 863.01  # px, the paper's Table 2 at k = 1
SQRT2 = math.sqrt(2.0)




def scenario(name):
    with open(os.path.join(SCENARIOS, name)) as f:
        return yaml.safe_load(f)


@pytest.fixture(scope="module")
def occupied():
    """Occupied pixels of the committed PGM, row 0 at the BOTTOM (y up)."""
    image = np.array(Image.open(os.path.join(MAPS, "paper_warehouse.pgm")))
    assert image.shape == (600, 800) and image.dtype == np.uint8
    return np.flipud((255 - image.astype(float)) / 255 > 0.65)


def cell(xy):
    return tuple(int(math.floor(v / RES)) for v in xy[:2])


def optimum(blocked, start, goal):
    """(cost, cells) of an optimal 8-connected path without corner cutting (scipy's Dijkstra)."""
    h, w = blocked.shape
    d, pred = dijkstra(graph(blocked), indices=start[1] * w + start[0], return_predecessors=True)
    i, cells = goal[1] * w + goal[0], []
    while i >= 0:
        cells.append((i % w, i // w))
        i = pred[i]
    return float(d[goal[1] * w + goal[0]]), cells[::-1]


def plan_px(start, goal, k, radius=0.0):
    p = subprocess.run([PLAN, os.path.join(MAPS, "paper_warehouse.yaml"), "--start", "%g,%g" % tuple(start[:2]),
                        "--goal", "%g,%g" % tuple(goal[:2]), "--scale", str(k), "--robot-radius", str(radius),
                        "--json", "--no-path"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)["cost_cells"]


def test_committed_map_is_what_the_generator_makes():
    # --check compares byte for byte (the next test shows it can fail).
    p = subprocess.run([sys.executable, GENERATOR, "--check"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout == p.stderr == ""


def test_check_names_a_file_that_differs(tmp_path):
    subprocess.run([sys.executable, GENERATOR, "--out", str(tmp_path)], check=True, capture_output=True,
                   timeout=120)
    pgm = tmp_path / "paper_warehouse.pgm"
    data = bytearray(pgm.read_bytes())
    data[-1] ^= 0xFF
    pgm.write_bytes(bytes(data))
    p = subprocess.run([sys.executable, GENERATOR, "--check", "--out", str(tmp_path)], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 1
    assert p.stderr.startswith("error: paper_warehouse.pgm in ") and "yaml" not in p.stderr.split(" in ")[0]


def test_map_server_yaml():
    text = open(os.path.join(MAPS, "paper_warehouse.yaml")).read()
    assert "image: paper_warehouse.pgm\n" in text and "resolution: 0.1\n" in text
    assert "origin: [0.0, 0.0, 0.0]\n" in text and "negate: 0\n" in text


@pytest.mark.parametrize("k", [1, 2, 3, 5, 6, 10, 15, 30])
def test_every_obstacle_edge_is_on_the_lattice(occupied, k):
    # Downscale by k (a coarse cell blocked when any of its pixels is), scale back by repeating
    # each coarse cell k x k times, and compare: equal only if every coarse cell is wholly free
    # or wholly blocked, that is every edge is on the k lattice. 30 is the lattice itself.
    h, w = occupied.shape
    H, W = -(-h // k), -(-w // k)
    pad = np.zeros((H * k, W * k), dtype=bool)
    pad[:h, :w] = occupied
    coarse = pad.reshape(H, k, W, k).any(axis=(1, 3))
    back = np.repeat(np.repeat(coarse, k, axis=0), k, axis=1)[:h, :w]
    assert np.array_equal(back, occupied)


def test_a_map_off_the_lattice_fails_the_alignment_check(occupied):
    # The check above can fail: shift the map by one pixel and the k = 2 round trip differs.
    shifted = np.roll(occupied, 1, axis=1)
    coarse = shifted.reshape(300, 2, 400, 2).any(axis=(1, 3))
    assert not np.array_equal(np.repeat(np.repeat(coarse, 2, axis=0), 2, axis=1), shifted)


def inflation_px():
    """The largest inflation (robot radius + safety margin) of the map's scenarios, in pixels."""
    out = []
    for name in ("paper_warehouse_static.yaml", "paper_warehouse_dynamic.yaml"):
        sc = scenario(name)
        out.append((sc["robot_radius"] + sc["planner"]["safety_margin"]) / RES)
    return max(out)


def test_passages_hold_30_px_plus_twice_the_inflation(occupied):
    # Every two obstacles (connected components, the wall one of them) are at least
    # 30 px + 2 * inflation apart (Euclidean, between the pixels' squares: centre distance - 1).
    need = 30 + 2 * inflation_px()
    labels, n = ndimage.label(occupied, structure=np.ones((3, 3)))
    assert n == 1 + 2 * len(PW.SHELF_ROWS_Y) + len(PW.PALLETS)  # the wall, the shelves, the pallets
    gaps = []
    for i in range(1, n + 1):
        dist = ndimage.distance_transform_edt(labels != i)
        others = (labels != i) & occupied
        gaps.append(dist[others].min() - 1)
    assert min(gaps) >= need
    assert min(gaps) == PW.MIN_GAP


def test_scenarios_use_the_spots_and_start_free(occupied):
    for run in ("static", "dynamic"):
        sc = scenario(f"paper_warehouse_{run}.yaml")
        assert sc["map"] == "../maps/paper_warehouse.yaml"
        assert tuple(sc["start"]) == PW.SPOTS[f"{run}_start"] and tuple(sc["goal"]) == PW.SPOTS[f"{run}_goal"]
        for xy in (sc["start"], sc["goal"]):
            x, y = cell(xy)
            r = int(math.ceil((sc["robot_radius"] + sc["planner"]["safety_margin"]) / RES)) + 1
            assert not occupied[y - r:y + r + 1, x - r:x + r + 1].any()


@pytest.fixture(scope="module")
def static_optimum(occupied):
    sc = scenario("paper_warehouse_static.yaml")
    s, g = cell(sc["start"]), cell(sc["goal"])
    return optimum(occupied, s, g)


def test_static_optimum_is_the_papers(static_optimum):
    # On the map as drawn (a point robot, as the paper's Table 2), within 0.5 % of 863.01 px;
    # owmr-plan finds the same cost.
    cost, _ = static_optimum
    assert abs(cost - PAPER_OPTIMUM) <= 0.005 * PAPER_OPTIMUM
    sc = scenario("paper_warehouse_static.yaml")
    assert plan_px(sc["start"], sc["goal"], 1) == pytest.approx(cost, abs=1e-6)


def test_static_optimum_for_the_robot(occupied, static_optimum):
    # Inflated by the robot's 0.3 m (cells whose centre is within 3 px of a blocked centre,
    # scipy's exact distance transform): the optimum stays within 1 % of the paper's, and
    # owmr-plan with --robot-radius finds the same.
    sc = scenario("paper_warehouse_static.yaml")
    inflated = ndimage.distance_transform_edt(~occupied) <= sc["robot_radius"] / RES + 1e-9
    cost, _ = optimum(inflated, cell(sc["start"]), cell(sc["goal"]))
    assert static_optimum[0] <= cost <= 1.01 * PAPER_OPTIMUM
    assert plan_px(sc["start"], sc["goal"], 1, sc["robot_radius"]) == pytest.approx(cost, abs=1e-6)


def regime_switches(cells):
    """How often the straight steps of a path change between horizontal and vertical."""
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(cells, cells[1:])]
    straight = ["h" if dy == 0 else "v" for dx, dy in steps if dx == 0 or dy == 0]
    return sum(1 for a, b in zip(straight, straight[1:]) if a != b)


@pytest.mark.parametrize("k", [2, 3, 5, 6, 10, 15])
def test_downscaling_costs_no_more_than_the_corner_rounding(static_optimum, k):
    # On an aligned map the coarse free space is the fine one, so the only loss is where the
    # mapped-back path runs: through coarse-cell representatives, floor((k-1)/2) and
    # ceil((k-1)/2) px from the two edges of their cell. Between bends the octile length is
    # linear in the end points, so shifting a run's ends costs nothing; it costs
    # (2 - sqrt 2) * (a + b) <= (2 - sqrt 2) * (k - 1) at a corner where the path switches
    # between x- and y-dominant runs (a, b the shifts along the two axes), and at most as much
    # at each end, where the start and goal join the second and second-last representatives.
    # Hence L_1 <= L_k <= L_1 + (S + 2) * (k - 1) * (2 - sqrt 2), S the switches of the
    # optimum (2 here: up past the first pallet, along the aisles, up to the goal).
    cost, cells = static_optimum
    switches = regime_switches(cells)
    assert switches == 2
    sc = scenario("paper_warehouse_static.yaml")
    length = plan_px(sc["start"], sc["goal"], k)
    assert cost - 1e-9 <= length <= cost + (switches + 2) * (k - 1) * (2 - SQRT2) + 1e-9


def hybrid(name, *args):
    p = subprocess.run([HYBRID, os.path.join(SCENARIOS, name), "--json", *args], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_dynamic_obstacles_are_on_the_lattice():
    for ob in scenario("paper_warehouse_dynamic.yaml")["obstacles"]:
        assert ob["shape"] == "rect"
        for c, s in zip(ob["center"], ob["size"]):
            for edge in (c - s / 2, c + s / 2):
                assert edge / (PW.LATTICE * RES) == pytest.approx(round(edge / (PW.LATTICE * RES)), abs=1e-9)


def test_dynamic_run_replans_twice_and_the_route_is_about_52_m(tmp_path):
    r = hybrid("paper_warehouse_dynamic.yaml")
    assert r["outcome"] == "reached" and r["method"] == "hybrid"
    assert r["n_replans"] >= 2 and len(r["plans"]) == r["n_replans"] + 1
    assert all(p["why"] == "blocked" for p in r["plans"][1:])
    # The replans come from the obstacles: the same scenario without them plans once.
    sc = scenario("paper_warehouse_dynamic.yaml")
    del sc["obstacles"]
    sc["map"] = os.path.join(MAPS, "paper_warehouse.yaml")
    bare = tmp_path / "bare.yaml"
    bare.write_text(yaml.safe_dump(sc))
    p = subprocess.run([HYBRID, str(bare), "--json"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["n_replans"] == 0
    # The A* follower's final route is the paper's order (52.14 m): within 50 .. 56 m.
    a = hybrid("paper_warehouse_dynamic.yaml", "--method", "astar", "--scale", "1")
    assert a["outcome"] == "reached" and 50.0 <= a["travel_m"] <= 56.0
