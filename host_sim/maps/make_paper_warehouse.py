#!/usr/bin/env python3
"""Generates the warehouse after the paper's geometry (YAML + PGM, ROS map_server format).

The paper's section 5.2 plans on an 800 x 600 pixel warehouse (Figs. 11-12,
Table 2): its A* optimum between the static start and goal is 863.01 px and
downscaling the map by k = 15 costs only +1.22 %. The text gives no
dimensions, so this map is our reading, documented in docs/maps.md:
0.1 m per pixel (80 m x 60 m), every obstacle edge on a 30 px lattice, so
that a coarse cell of every k in {1, 2, 3, 5, 6, 10, 15} (all divide 30) is
either wholly free or wholly blocked: downscaling loses nothing from
alignment. Every two obstacles are at least 60 px (6 m) apart, more than
30 px plus twice the inflation of the scenarios' robot (0.3 m radius +
0.05 m margin = 3.5 px), so after inflation every passage still holds a
whole 15 px coarse cell.

The layout: a wall around the floor x 30 .. 780, y 30 .. 570 px (30 px thick,
20 px on the right, where the map ends); a loading area
on the left with a row of pallets; two storage blocks of shelf rows (3 m deep,
6 m aisles) split by a 6 m short aisle; a 9 m main cross aisle between the
lower block (three rows) and the upper one (two rows); a 9 m aisle along the
right wall.

    make_paper_warehouse.py                  writes host_sim/maps/paper_warehouse.{pgm,yaml}
    make_paper_warehouse.py --out DIR        writes them into DIR instead
    make_paper_warehouse.py --check          exits 1 if the committed files differ from
                                             what this script makes
    make_paper_warehouse.py --preview FILE   also draws FILE (PNG): the map and the
                                             scenarios' starts and goals
"""

import argparse
import filecmp
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_maps import write_map  # noqa: E402  (the maps' one writer)

NAME = "paper_warehouse"
RESOLUTION = 0.1  # a pixel is a decimetre: all geometry below is in pixels
WIDTH, HEIGHT = 800, 600  # the paper's map size
LATTICE = 30  # every obstacle edge is a multiple of this (the map's own edge, x = 800, aside)
SCALES = (1, 2, 3, 5, 6, 10, 15)  # the paper's Table 2: each divides LATTICE
MIN_GAP = 60  # pixels between any two obstacles

WALL = 30  # the outer wall: x < 30, x >= 780, y < 30, y >= 570
FLOOR = (WALL, WALL, 780, HEIGHT - WALL)  # x0, y0, x1, y1 of the free floor inside the wall
SHELF_DEPTH = 30
BLOCKS_X = ((210, 420), (480, 690))  # the two storage blocks; the short aisle x 420 .. 480
SHELF_ROWS_Y = (90, 180, 270, 390, 480)  # lower edges; aisles 60 px, the main cross aisle 300 .. 390
PALLETS = tuple((90, y) for y in (90, 210, 330, 450))  # 30 x 30 px, the loading area's row

# The scenarios' starts and goals, metres (x, y, theta); the tests check the
# scenarios use these.
SPOTS = {
    "static_start": (6.0, 6.0, 0.0),
    "static_goal": (73.5, 45.0, 0.0),
    "dynamic_start": (15.0, 16.5, 0.0),
    "dynamic_goal": (43.5, 16.5, 0.0),
}


def rectangles():
    """The obstacles as pixel rectangles (x0, y0, x1, y1), y measured from the bottom."""
    x0, y0, x1, y1 = FLOOR
    rects = [(0, 0, WIDTH, y0), (0, y1, WIDTH, HEIGHT), (0, y0, x0, y1), (x1, y0, WIDTH, y1)]
    for (bx0, bx1) in BLOCKS_X:
        for y in SHELF_ROWS_Y:
            rects.append((bx0, y, bx1, y + SHELF_DEPTH))
    for (px, py) in PALLETS:
        rects.append((px, py, px + LATTICE, py + LATTICE))
    return rects


def paper_warehouse():
    """Blocked pixels of the 800 x 600 map, row 0 = top of the image."""
    occ = np.zeros((HEIGHT, WIDTH), dtype=bool)
    for (x0, y0, x1, y1) in rectangles():
        occ[HEIGHT - y1:HEIGHT - y0, x0:x1] = True
    return occ


def check(folder):
    """Names of the files in folder that differ from what this script makes (empty: all equal)."""
    with tempfile.TemporaryDirectory() as tmp:
        write_map(tmp, NAME, paper_warehouse(), RESOLUTION, "pgm", generator="make_paper_warehouse.py")
        names = (f"{NAME}.pgm", f"{NAME}.yaml")
        return [n for n in names if not os.path.exists(os.path.join(folder, n))
                or not filecmp.cmp(os.path.join(tmp, n), os.path.join(folder, n), shallow=False)]


def draw_preview(occ, path):
    """The map with the static and dynamic starts and goals marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w, h = WIDTH * RESOLUTION, HEIGHT * RESOLUTION
    fig, ax = plt.subplots(figsize=(8, 6.4))
    ax.imshow(occ, cmap="Greys", vmin=0, vmax=1.3, interpolation="nearest", extent=(0, w, 0, h))
    for run, c in (("static", "tab:blue"), ("dynamic", "tab:red")):
        (sx, sy, _), (gx, gy, _) = SPOTS[f"{run}_start"], SPOTS[f"{run}_goal"]
        ax.plot([sx], [sy], "o", color=c, ms=5, label=f"{run} start")
        ax.plot([gx], [gy], "s", color=c, ms=5, label=f"{run} goal")
    ax.set_xticks(np.arange(0, w + 0.1, LATTICE * RESOLUTION), minor=True)
    ax.set_yticks(np.arange(0, h + 0.1, LATTICE * RESOLUTION), minor=True)
    ax.grid(which="minor", lw=0.2, color="0.8")
    ax.set_xlim(0, w)
    ax.set_ylim(0, h)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("paper_warehouse.yaml: 800 x 600 px, edges on a 3 m lattice", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=here, help=f"folder for {NAME}.{{pgm,yaml}}")
    parser.add_argument("--check", action="store_true",
                        help="compare the files in --out with what this script makes, write nothing")
    parser.add_argument("--preview", metavar="FILE", help="also draw a PNG preview with the starts and goals")
    args = parser.parse_args(argv)
    if args.check:
        differ = check(args.out)
        if differ:
            print(f"error: {', '.join(differ)} in {args.out} differ from what make_paper_warehouse.py "
                  f"makes: run host_sim/maps/make_paper_warehouse.py", file=sys.stderr)
            return 1
        return 0
    occ = paper_warehouse()
    print(write_map(args.out, NAME, occ, RESOLUTION, "pgm", generator="make_paper_warehouse.py"))
    if args.preview:
        os.makedirs(os.path.dirname(os.path.abspath(args.preview)), exist_ok=True)
        draw_preview(occ, args.preview)
        print(args.preview)
    return 0


if __name__ == "__main__":
    sys.exit(main())
