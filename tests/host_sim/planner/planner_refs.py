"""Independent references for the planner tests: map generators, a scipy
Dijkstra on the same 8-connected, no-corner-cutting graph, and a path checker.

Arrays are ``blocked[y, x]`` with row 0 the bottom row (the grid_t convention).
None of this calls the planner library.
"""

import os

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, os.pardir))
TOOL = os.path.join(REPO, "build", "host_sim", "owmr-plan")
SAN_TOOL = os.path.join(REPO, "build", "host_sim", "planner", "asan", "owmr-plan")
LIB = os.path.join(REPO, "build", "host_sim", "libowmr_planner.so")
SQRT2 = 2.0 ** 0.5

# (dx, dy, cost) of the 8 moves
MOVES = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
         (1, 1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (-1, -1, SQRT2)]


def random_map(rng, w, h, density):
    return rng.random((h, w)) < density


def blob_map(rng, w, h, n_rects):
    """Random rectangles: long walls and blocks, like rooms and shelves."""
    b = np.zeros((h, w), dtype=bool)
    for _ in range(n_rects):
        x0, y0 = rng.integers(0, w), rng.integers(0, h)
        bw, bh = rng.integers(1, max(2, w // 3)), rng.integers(1, max(2, h // 3))
        if rng.random() < 0.5:
            bh = rng.integers(1, 3)
        else:
            bw = rng.integers(1, 3)
        b[y0:y0 + bh, x0:x0 + bw] = True
    return b


def maze(rng, cw, ch):
    """A perfect maze (iterative depth-first carving) of cw x ch rooms, walls one cell."""
    w, h = 2 * cw + 1, 2 * ch + 1
    b = np.ones((h, w), dtype=bool)
    seen = np.zeros((ch, cw), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    b[1, 1] = False
    while stack:
        x, y = stack[-1]
        nbrs = [(x + dx, y + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= x + dx < cw and 0 <= y + dy < ch and not seen[y + dy, x + dx]]
        if not nbrs:
            stack.pop()
            continue
        nx, ny = nbrs[rng.integers(len(nbrs))]
        seen[ny, nx] = True
        b[2 * ny + 1, 2 * nx + 1] = False
        b[y + ny + 1, x + nx + 1] = False  # the wall between the two rooms
        stack.append((nx, ny))
    return b


def graph(blocked):
    """Sparse adjacency of free cells: 8 moves, a diagonal only when both side cells are free."""
    blocked = np.asarray(blocked, dtype=bool)
    h, w = blocked.shape
    free = ~blocked
    rows, cols, vals = [], [], []
    idx = np.arange(w * h).reshape(h, w)
    for dx, dy, c in MOVES:
        ys, xs = np.nonzero(free)
        nx, ny = xs + dx, ys + dy
        ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
        xs, ys, nx, ny = xs[ok], ys[ok], nx[ok], ny[ok]
        ok = free[ny, nx]
        if dx and dy:
            ok &= free[ys, nx] & free[ny, xs]
        rows.append(idx[ys[ok], xs[ok]])
        cols.append(idx[ny[ok], nx[ok]])
        vals.append(np.full(ok.sum(), c))
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    return coo_matrix((v, (r, c)), shape=(w * h, w * h)).tocsr()


def dijkstra_cost(blocked, start, goal):
    """Optimal cost from start to goal (x, y cells), inf when unreachable."""
    h, w = blocked.shape
    d = dijkstra(graph(blocked), indices=start[1] * w + start[0])
    return float(d[goal[1] * w + goal[0]])


def dijkstra_all(blocked, start):
    h, w = blocked.shape
    return dijkstra(graph(blocked), indices=start[1] * w + start[0]).reshape(h, w)


def check_path(blocked, cells, start, goal):
    """Asserts the path is valid on `blocked`; returns its cost recomputed here."""
    cells = np.asarray(cells)
    blocked = np.asarray(blocked, dtype=bool)
    assert len(cells) >= 1
    assert tuple(cells[0]) == tuple(start), f"path starts at {cells[0]}, not {start}"
    assert tuple(cells[-1]) == tuple(goal), f"path ends at {cells[-1]}, not {goal}"
    h, w = blocked.shape
    cost = 0.0
    for (x0, y0), (x1, y1) in zip(cells[:-1], cells[1:]):
        dx, dy = int(x1 - x0), int(y1 - y0)
        assert max(abs(dx), abs(dy)) == 1, f"step ({x0},{y0})->({x1},{y1}) is not to a neighbour"
        assert 0 <= x1 < w and 0 <= y1 < h, f"step leaves the map at ({x1},{y1})"
        assert not blocked[y1, x1], f"path enters blocked cell ({x1},{y1})"
        if dx and dy:
            assert not blocked[y0, x1] and not blocked[y1, x0], (
                f"diagonal ({x0},{y0})->({x1},{y1}) cuts a corner")
            cost += SQRT2
        else:
            cost += 1.0
    assert not blocked[cells[0][1], cells[0][0]]
    return cost


def free_cell(rng, blocked):
    blocked = np.asarray(blocked, dtype=bool)
    ys, xs = np.nonzero(~blocked)
    i = rng.integers(len(xs))
    return int(xs[i]), int(ys[i])
