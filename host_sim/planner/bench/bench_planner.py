#!/usr/bin/env python3
"""`make bench-planner`: our A* and jump point search against the PyPI peers
on identical maps and costs, and the paper's Table 2 (map downscaling).

Every search plans warehouse_static.yaml's start and goal, (4, 4) m ->
(76, 56) m across the warehouse, on the same blocked cells, with straight
steps costing 1 and diagonal ones sqrt(2). Each peer's path is re-costed
here with those costs, and checked for blocked cells and corner cutting (a
diagonal step past a blocked side cell, which our planner never takes): the
tables say where a peer's rule differs. Times are medians of wall-clock time around the call
(perf_counter); our times include copying the map into the search workspace
on every call, tcod's do not (its AStar object copies the map once, outside
the timing). Ratios are peer time / our time, measured in the same run.
"""

import argparse
import math
import os
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, os.pardir, os.pardir, os.pardir, "tools"))

from owmr import paths, scenario  # noqa: E402
from owmr.plan import GridPlanner  # noqa: E402

SQRT2 = math.sqrt(2.0)
# The stationary warehouse run's start and goal.
_STATIC = scenario.load(paths.scenario("warehouse_static.yaml"), kind="map")
START_M, GOAL_M = tuple(_STATIC["start"][:2]), tuple(_STATIC["goal"][:2])
PAPER_TABLE2 = {  # factor: (time s, travel distance px, increase %), MATLAB, the paper's Table 2
    1: (2310.6, 863.01, 0.00), 2: (207.9, 864.18, 0.14), 3: (59.1, 863.6, 0.07),
    5: (17.9, 867.7, 0.54), 6: (12.5, 868.87, 0.68), 10: (5.1, 873.55, 1.22),
    15: (2.8, 873.55, 1.22),
}


def timed(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), out


def audit(blocked, cells_xy):
    """(cost with our costs, corner-cutting diagonals, steps into blocked cells)."""
    c = np.asarray(cells_xy, dtype=np.int64)
    d = np.abs(np.diff(c, axis=0))
    diag = (d[:, 0] == 1) & (d[:, 1] == 1)
    cost = float(np.sum(np.where(diag, SQRT2, 1.0)))
    x0, y0, x1, y1 = c[:-1, 0], c[:-1, 1], c[1:, 0], c[1:, 1]
    cuts = int(np.sum(diag & (blocked[y0, x1] | blocked[y1, x0])))
    into = int(np.sum(blocked[c[:, 1], c[:, 0]]))
    return cost, cuts, into


def scipy_graph(blocked):
    from scipy.sparse import coo_matrix

    h, w = blocked.shape
    free = ~blocked
    idx = np.arange(w * h, dtype=np.int64).reshape(h, w)
    rows, cols, vals = [], [], []
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)):
        ys, xs = np.nonzero(free)
        nx, ny = xs + dx, ys + dy
        ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
        xs, ys, nx, ny = xs[ok], ys[ok], nx[ok], ny[ok]
        ok = free[ny, nx]
        if dx and dy:
            ok &= free[ys, nx] & free[ny, xs]
        rows.append(idx[ys[ok], xs[ok]])
        cols.append(idx[ny[ok], nx[ok]])
        vals.append(np.full(int(ok.sum()), SQRT2 if dx and dy else 1.0))
    return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(w * h, w * h)).tocsr()


def bench_map(gp, path, big, rows_out):
    blocked, res, origin = gp.load_map(path)
    h, w = blocked.shape
    s = (int((START_M[0] - origin[0]) / res), int((START_M[1] - origin[1]) / res))
    g = (int((GOAL_M[0] - origin[0]) / res), int((GOAL_M[1] - origin[1]) / res))
    n = w * h
    rep_ours = 21 if n <= 500_000 else 11 if n <= 2_000_000 else 5
    rep_peer = 7 if n <= 500_000 else 5 if n <= 2_000_000 else 3
    rep_tcod = rep_peer if n <= 2_000_000 else 1  # about a minute per search at 4000 x 3000
    print(f"\n## {os.path.basename(path)}: {w} x {h} cells of {res:g} m, "
          f"start cell {s}, goal cell {g}")
    rows = []

    t_a, cost_a, exp_a = gp.time_plan(blocked, s, g, "astar", rep_ours)
    t_j, cost_j, exp_j = gp.time_plan(blocked, s, g, "jps", rep_ours)
    opt = cost_a
    rows.append(("owmr A* (C)", t_a, cost_a, 0, 0, f"{exp_a} expanded"))
    rows.append(("owmr JPS (C)", t_j, cost_j, 0, 0, f"{exp_j} jump points expanded"))

    # tcod: libtcod's A*, sqrt(2) diagonals. Array index order (row, col) = (y, x).
    import tcod.path

    astar = tcod.path.AStar((~blocked).astype(np.int8), diagonal=SQRT2)
    t, p = timed(lambda: astar.get_path(s[1], s[0], g[1], g[0]), rep_tcod)
    cells = [(s[0], s[1])] + [(j, i) for i, j in p]
    cost, cuts, into = audit(blocked, cells)
    rows.append(("tcod AStar (libtcod C)", t, cost, cuts, into,
                 f"map copied at construction; {rep_tcod} run(s)"))

    # pyastar2d: C++ A*, every step costs the weight of the cell entered (1),
    # diagonals included.
    import pyastar2d

    wts = np.where(blocked, np.inf, 1.0).astype(np.float32)
    t, p = timed(lambda: pyastar2d.astar_path(wts, (s[1], s[0]), (g[1], g[0]),
                                              allow_diagonal=True), rep_peer)
    cost, cuts, into = audit(blocked, [(j, i) for i, j in p])
    rows.append(("pyastar2d (C++)", t, cost, cuts, into, "diagonal step charged 1"))

    # scipy csgraph Dijkstra from the start (the whole map: no early exit).
    if n <= 2_000_000:
        from scipy.sparse.csgraph import dijkstra

        t0 = time.perf_counter()
        G = scipy_graph(blocked)
        t_build = (time.perf_counter() - t0) * 1e3
        src = s[1] * w + s[0]
        t, d = timed(lambda: dijkstra(G, indices=src), 3)
        rows.append(("scipy csgraph dijkstra", t, float(d[g[1] * w + g[0]]), 0, 0,
                     f"single source, all cells; graph build {t_build:.0f} ms not timed"))
    else:
        rows.append(("scipy csgraph dijkstra", None, None, None, None,
                     "skipped: ~100 M edges, graph build alone takes too long"))

    if not big:
        # networkx: A* on a Graph of the same edges, octile heuristic. Once.
        import networkx as nx

        t0 = time.perf_counter()
        G = nx.Graph()
        free = ~blocked
        ys, xs = np.nonzero(free)
        for dx, dy, c in ((1, 0, 1.0), (0, 1, 1.0), (1, 1, SQRT2), (-1, 1, SQRT2)):
            nx_, ny_ = xs + dx, ys + dy
            ok = (nx_ >= 0) & (nx_ < w) & (ny_ < h)
            a, b, a2, b2 = xs[ok], ys[ok], nx_[ok], ny_[ok]
            ok = free[b2, a2]
            if dx and dy:
                ok &= free[b, a2] & free[b2, a]
            G.add_weighted_edges_from(zip(zip(a[ok].tolist(), b[ok].tolist()),
                                          zip(a2[ok].tolist(), b2[ok].tolist()),
                                          [c] * int(ok.sum())))
        t_build = (time.perf_counter() - t0) * 1e3

        def octile(u, v):
            dx, dy = abs(u[0] - v[0]), abs(u[1] - v[1])
            return max(dx, dy) + (SQRT2 - 1) * min(dx, dy)

        t, p = timed(lambda: nx.astar_path(G, s, g, heuristic=octile, weight="weight"), 1)
        cost, cuts, into = audit(blocked, p)
        rows.append(("networkx astar_path (Python)", t, cost, cuts, into,
                     f"once; graph build {t_build:.0f} ms not timed"))

        # python-pathfinding: pure-Python A*, diagonals only past free side cells.
        from pathfinding.core.diagonal_movement import DiagonalMovement
        from pathfinding.core.grid import Grid
        from pathfinding.finder.a_star import AStarFinder

        matrix = free.astype(np.int8).tolist()  # row y of our grid is row y of theirs

        def pf():
            grid = Grid(matrix=matrix)
            finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)
            return finder.find_path(grid.node(*s), grid.node(*g), grid)[0]

        t, p = timed(pf, 1)
        cost, cuts, into = audit(blocked, [(nd.x, nd.y) for nd in p])
        rows.append(("python-pathfinding A* (Python)", t, cost, cuts, into,
                     "once, grid build included"))
    else:
        rows.append(("networkx / python-pathfinding", None, None, None, None,
                     "skipped: minutes per search in pure Python"))

    print(f"{'method':32s} {'median ms':>11s} {'vs JPS':>9s} {'vs A*':>8s} "
          f"{'cost (cells)':>13s} {'excess':>8s} {'corner cuts':>11s} {'blocked':>7s}  note")
    for name, t, cost, cuts, into, note in rows:
        if t is None:
            print(f"{name:32s} {'-':>11s} {'':>9s} {'':>8s} {'':>13s} {'':>8s} {'':>11s} "
                  f"{'':>7s}  {note}")
            continue
        excess = 100.0 * (cost / opt - 1.0)
        print(f"{name:32s} {t:11.2f} {t / t_j:8.1f}x {t / t_a:7.2f}x {cost:13.3f} "
              f"{excess:+7.2f}% {cuts:11d} {into:7d}  {note}")
    for name, t, cost, cuts, into, note in rows:
        if cuts:
            print(f"  {name}: {cuts} diagonal steps pass a blocked side cell, so it allows corner "
                  f"cutting, which our rule forbids; its cost is {100 * (cost / opt - 1):+.2f}% "
                  "against our no-corner-cutting optimum.")
    rows_out.append((os.path.basename(path), w, h, rows))
    return blocked, s, g, opt


def table2(gp, blocked, s, g, opt):
    print("\n## The paper's Table 2 on the 800 x 600 warehouse: A* on the map downscaled by k"
          " (conservative: a coarse cell is blocked if any of its cells is), path mapped back"
          " to full resolution and measured there")
    print(f"{'k':>3s} {'paper s':>9s} {'paper px':>9s} {'paper +%':>9s} | {'A* ms':>8s} "
          f"{'JPS ms':>8s} {'length px':>10s} {'+% vs k=1':>10s} {'coarse*k px':>12s} "
          f"{'+%':>7s} {'A* expanded':>12s}")
    for k, (pt, pd, pinc) in PAPER_TABLE2.items():
        ta, cost, exp = gp.time_plan(blocked, s, g, "astar", 11, scale=k)
        tj, cost_j, _ = gp.time_plan(blocked, s, g, "jps", 11, scale=k)
        coarse = gp.downscale(blocked, k)
        ck = gp.plan(coarse, (s[0] // k, s[1] // k), (g[0] // k, g[1] // k))["cost"] * k
        print(f"{k:3d} {pt:9.1f} {pd:9.2f} {pinc:9.2f} | {ta:8.2f} {tj:8.2f} {cost:10.2f} "
              f"{100 * (cost / opt - 1):+10.2f} {ck:12.2f} {100 * (ck / opt - 1):+7.2f} "
              f"{exp:12d}")
    print("(paper: MATLAB, 863 px optimum on its own warehouse; ours: C on ours, "
          f"{opt:.2f} px optimum; time includes downscaling and mapping back; 'length px' is "
          "the full-resolution path, 'coarse*k' the coarse path's cost times k, as if each "
          "coarse step were k pixels)")


def replanning(gp, blocked, s, g):
    """The grid-search half of a hybrid replan: a 3 m x 3 m obstacle appears on
    the path halfway; plan again from a third of the way along, on the map
    that now holds it."""
    first = gp.plan(blocked, s, g, "jps")["cells"]
    mid, at = first[len(first) // 2], first[len(first) // 3]
    known = blocked.copy()
    known[max(0, mid[1] - 15):mid[1] + 15, max(0, mid[0] - 15):mid[0] + 15] = True
    print("\n## Replanning after an obstacle appears on the path (800 x 600, from "
          f"cell {tuple(int(v) for v in at)}; median of 11)")
    print(f"{'method':10s} {'k':>3s} {'ms':>8s} {'cost (cells)':>13s}")
    for method in ("astar", "jps"):
        for k in (1, 15):
            try:
                t, cost, _ = gp.time_plan(known, tuple(int(v) for v in at), g, method, 11, scale=k)
                print(f"{method:10s} {k:3d} {t:8.2f} {cost:13.2f}")
            except Exception as exc:  # a start whose coarse cell is now blocked
                print(f"{method:10s} {k:3d} {'-':>8s} {str(exc):>13s}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lib", required=True, help="libowmr_planner.so")
    ap.add_argument("--maps", nargs="+", required=True, help="warehouse YAMLs, smallest first")
    args = ap.parse_args(argv)
    gp = GridPlanner(args.lib)
    print(__doc__.split("\n\n")[1].replace("\n", " "))
    out = []
    first = None
    for i, m in enumerate(args.maps):
        r = bench_map(gp, m, big=i > 0, rows_out=out)
        if first is None:
            first = r
    table2(gp, *first)
    replanning(gp, first[0], first[1], first[2])
    print("\n## Summary: median ms (ratio peer / owmr JPS)")
    names = ["owmr A* (C)", "owmr JPS (C)", "tcod AStar (libtcod C)", "pyastar2d (C++)",
             "scipy csgraph dijkstra"]
    print(f"{'map':36s} " + " ".join(f"{n.split(' (')[0]:>20s}" for n in names))
    for mapname, w, h, rows in out:
        by = {r[0]: r for r in rows}
        tj = by["owmr JPS (C)"][1]
        cells = []
        for n in names:
            t = by.get(n, (None, None))[1]
            cells.append(f"{'-':>20s}" if t is None else f"{t:10.2f} ({t / tj:5.1f}x)".rjust(20))
        print(f"{f'{mapname} {w}x{h}':36s} " + " ".join(cells))
    gp.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
