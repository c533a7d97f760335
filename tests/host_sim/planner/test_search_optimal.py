"""A* and JPS against an independent scipy Dijkstra on random, blob and maze maps."""

import math

import numpy as np
import pytest

from owmr.plan import PlanError
from planner_refs import blob_map, check_path, dijkstra_all, free_cell, maze, random_map

EPS = 1e-9


def maps(seed, count):
    rng = np.random.default_rng(seed)
    for i in range(count):
        kind = i % 3
        if kind == 0:
            w, h = int(rng.integers(2, 70)), int(rng.integers(2, 70))
            yield f"random{i}", random_map(rng, w, h, float(rng.uniform(0.0, 0.45)))
        elif kind == 1:
            w, h = int(rng.integers(5, 90)), int(rng.integers(5, 90))
            yield f"blob{i}", blob_map(rng, w, h, int(rng.integers(1, 25)))
        else:
            yield f"maze{i}", maze(rng, int(rng.integers(2, 25)), int(rng.integers(2, 25)))


@pytest.mark.parametrize("seed", range(6))
def test_astar_and_jps_match_dijkstra(planner, seed):
    rng = np.random.default_rng(1000 + seed)
    checked = unreachable = 0
    for name, b in maps(seed, 60):
        if (~b).sum() < 1:
            continue
        for _ in range(3):
            s, g = free_cell(rng, b), free_cell(rng, b)
            ref = dijkstra_all(b, s)[g[1], g[0]]
            for method in ("astar", "jps"):
                if math.isinf(ref):
                    with pytest.raises(PlanError) as e:
                        planner.plan(b, s, g, method)
                    assert e.value.status == -8, f"{name} {method}: {e.value}"
                    unreachable += 1
                    continue
                r = planner.plan(b, s, g, method)
                cost = check_path(b, r["cells"], s, g)
                assert abs(cost - ref) <= EPS * max(1.0, ref), f"{name} {method}: {cost} vs {ref}"
                assert abs(r["cost"] - cost) <= EPS * max(1.0, cost)
                assert abs(r["length_m"] - cost) <= EPS * max(1.0, cost)  # resolution 1
                checked += 1
    assert checked > 200
    assert unreachable > 0  # the dense random maps do give unreachable pairs


def test_open_grid_diagonal_cost(planner):
    b = np.zeros((40, 50), dtype=bool)
    for method in ("astar", "jps"):
        r = planner.plan(b, (0, 0), (49, 30), method)
        assert abs(r["cost"] - (19 + 30 * 2 ** 0.5)) < 1e-9
        check_path(b, r["cells"], (0, 0), (49, 30))


def test_no_corner_cutting_through_a_diagonal_gap(planner):
    # Two blocked cells touching at a corner: the diagonal between them is closed.
    b = np.zeros((3, 3), dtype=bool)
    b[0, 1] = b[1, 0] = True
    for method in ("astar", "jps"):
        with pytest.raises(PlanError) as e:
            planner.plan(b, (0, 0), (1, 1), method)
        assert e.value.status == -8


def test_start_equals_goal(planner):
    b = np.zeros((5, 5), dtype=bool)
    for method in ("astar", "jps"):
        r = planner.plan(b, (2, 3), (2, 3), method)
        assert r["cells"].tolist() == [[2, 3]] and r["cost"] == 0.0


def test_jps_expands_far_fewer_nodes_on_the_warehouse(planner):
    import os

    from planner_refs import REPO

    b, res, _ = planner.load_map(os.path.join(REPO, "host_sim", "maps", "warehouse.yaml"))
    s, g = (40, 40), (760, 560)
    a = planner.plan(b, s, g, "astar")
    j = planner.plan(b, s, g, "jps")
    assert abs(a["cost"] - j["cost"]) < 1e-9
    assert j["expanded"] * 20 < a["expanded"]
    ref = dijkstra_all(b, s)[g[1], g[0]]
    assert abs(a["cost"] - ref) < 1e-9 * ref


def test_workspace_reuse_across_sizes(planner):
    # The same workspace serves a big grid, a small one and the big one again.
    rng = np.random.default_rng(7)
    big = random_map(rng, 120, 90, 0.2)
    small = random_map(rng, 9, 7, 0.1)
    for b in (big, small, big, small):
        s, g = free_cell(rng, b), free_cell(rng, b)
        ref = dijkstra_all(b, s)[g[1], g[0]]
        if math.isinf(ref):
            continue
        r = planner.plan(b, s, g, "astar")
        assert abs(r["cost"] - ref) < 1e-9 * max(1, ref)
