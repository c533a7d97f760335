"""Conservative downscaling and configuration-space inflation, against
references computed here (numpy reshaping, scipy's exact distance transform)."""

import math

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt

from owmr.plan import PlanError
from planner_refs import blob_map, check_path, dijkstra_all, free_cell, maze, random_map


def coarse_ref(b, k):
    h, w = b.shape
    H, W = -(-h // k), -(-w // k)
    pad = np.zeros((H * k, W * k), dtype=bool)
    pad[:h, :w] = b
    return pad.reshape(H, k, W, k).any(axis=(1, 3))


@pytest.mark.parametrize("k", [1, 2, 3, 4, 5, 7])
def test_downscale_is_any_blocked(planner, k):
    rng = np.random.default_rng(k)
    for _ in range(20):
        b = random_map(rng, int(rng.integers(1, 60)), int(rng.integers(1, 60)), 0.05)
        assert np.array_equal(planner.downscale(b, k).astype(bool), coarse_ref(b, k))


@pytest.mark.parametrize("k", [2, 3, 4, 5, 6, 10, 15])
def test_downscaled_paths_never_touch_a_blocked_fine_cell(planner, k):
    rng = np.random.default_rng(100 + k)
    planned = 0
    for i in range(40):
        w, h = int(rng.integers(k, 12 * k)), int(rng.integers(k, 12 * k))
        b = blob_map(rng, w, h, int(rng.integers(0, 12))) if i % 2 else random_map(rng, w, h, 0.01)
        coarse = coarse_ref(b, k)
        for _ in range(4):
            s, g = free_cell(rng, b), free_cell(rng, b)
            cs, cg = (s[0] // k, s[1] // k), (g[0] // k, g[1] // k)
            for method in ("astar", "jps"):
                try:
                    r = planner.plan(b, s, g, method, scale=k)
                except PlanError as e:
                    if coarse[cs[1], cs[0]]:
                        assert e.status == -5
                    elif coarse[cg[1], cg[0]]:
                        assert e.status == -7
                    else:
                        assert e.status == -8
                        assert math.isinf(dijkstra_all(coarse, cs)[cg[1], cg[0]])
                    continue
                cost = check_path(b, r["cells"], s, g)  # free, 8-connected, no corner cut
                assert abs(cost - r["cost"]) < 1e-9 * max(1, cost)
                opt = dijkstra_all(b, s)[g[1], g[0]]
                assert cost >= opt - 1e-9
                planned += 1
    assert planned > 50


def test_downscaled_maze_stays_in_corridors(planner):
    # Maze corridors 3 cells wide (each maze cell repeated 3x3), downscaled by 3
    # aligned with the corridors: a path must exist and never touch a wall.
    rng = np.random.default_rng(5)
    b = np.repeat(np.repeat(maze(rng, 12, 9), 3, axis=0), 3, axis=1)
    s, g = (4, 4), (b.shape[1] - 5, b.shape[0] - 5)
    for method in ("astar", "jps"):
        r = planner.plan(b, s, g, method, scale=3)
        check_path(b, r["cells"], s, g)


@pytest.mark.parametrize("radius", [0.0, 0.7, 1.0, 1.5, 2.3, 3.7, 6.2])
def test_inflation_matches_exact_distance_transform(planner, radius):
    rng = np.random.default_rng(int(radius * 10))
    for _ in range(15):
        w, h = int(rng.integers(1, 80)), int(rng.integers(1, 80))
        b = random_map(rng, w, h, float(rng.uniform(0.0, 0.05)))
        got = planner.inflate(b, radius).astype(bool)
        if b.any():
            ref = distance_transform_edt(~b) <= radius
        else:
            ref = np.zeros_like(b)
        assert np.array_equal(got, ref | b)


def test_inflation_single_obstacle_disc(planner):
    b = np.zeros((21, 21), dtype=bool)
    b[10, 10] = True
    got = planner.inflate(b, 3.0).astype(bool)
    ys, xs = np.mgrid[0:21, 0:21]
    assert np.array_equal(got, (xs - 10) ** 2 + (ys - 10) ** 2 <= 9)


def test_inflation_rejects_negative_radius(planner):
    with pytest.raises(PlanError) as e:
        planner.inflate(np.zeros((3, 3), bool), -1.0)
    assert e.value.status == -1
