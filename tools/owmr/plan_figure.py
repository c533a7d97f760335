"""The picture of one ``owmr plan``: the map in metres, the inflated obstacles, the path.

``owmr plan --png FILE`` draws what the planner tool ``owmr-plan`` used and found:
the configuration space it searched (``--cspace``: the map's obstacles and the
cells that only the robot radius blocks, shaded apart), the path as a line, or
for FAHP and the hybrid the start and every sub-goal joined in order and
numbered, start and goal markers, a scale bar, metric axes and a legend. The
title names the method, the length and cost, and the map's cells. A plan that
failed (goal unreachable, start in an obstacle) is drawn too, with the reason
as the title, so one can see why.
"""

import os

import numpy as np

from .errors import OwmrError

# owmr-plan --cspace: the values of its PGM.
CSPACE_OBSTACLE, CSPACE_INFLATED, CSPACE_FREE = 0, 128, 255

METHOD_NAMES = {"astar": "A*", "jps": "JPS", "fahp": "FAHP", "hybrid": "A*-FAHP hybrid"}
SUBGOAL_METHODS = ("fahp", "hybrid")

FREE_COLOUR = "#ffffff"
INFLATED_COLOUR = "#f5c77e"
OBSTACLE_COLOUR = "#3a3a3a"
PATH_COLOUR = "#1f5fbf"
START_COLOUR = "#2ca02c"
SCENARIO_COLOUR = "#8c564b"
MOVING_ARROW_S = 5.0
GOAL_COLOUR = "#d62728"
# At most this many sub-goal numbers are written; a longer route is numbered every k-th.
MAX_NUMBERS = 25


def read_cspace(path):
    """The configuration space owmr-plan wrote with --cspace: (cells, resolution, origin), cells
    an array with row 0 the BOTTOM row (the grid's y up) holding CSPACE_* values, resolution in
    m and origin (x, y) in m from its comment line; OwmrError if the file is not such a PGM."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise OwmrError(f"cannot read the planner's configuration space {path}: {exc.strerror}") from None
    lines = data.split(b"\n", 4)
    try:
        magic, comment, size, maxval = (x.decode("ascii") for x in lines[:4])
        words = comment.split()
        if (magic, maxval, len(words)) != ("P5", "255", 6) or (words[0], words[1], words[3]) != (
                "#", "resolution", "origin"):
            raise ValueError
        w, h = (int(v) for v in size.split())
        resolution, origin = float(words[2]), (float(words[4]), float(words[5]))
    except (ValueError, IndexError, UnicodeDecodeError):
        raise OwmrError(f"{path}: not the PGM owmr-plan --cspace writes") from None
    pixels = lines[4] if len(lines) == 5 else b""
    if w < 1 or h < 1 or len(pixels) != w * h:
        raise OwmrError(f"{path}: a {w}x{h} PGM needs {w * h} bytes of pixels, it has {len(pixels)}")
    cells = np.flipud(np.frombuffer(pixels, dtype=np.uint8).reshape(h, w))
    return cells, resolution, origin


def nice_length(span):
    """A round scale-bar length (1, 2 or 5 times a power of ten) of about a fifth of span."""
    target = span / 5.0
    power = 10.0 ** np.floor(np.log10(target))
    for k in (5.0, 2.0, 1.0):
        if k * power <= target:
            return float(k * power)
    return float(power)


def numbered(n):
    """Which of the sub-goals 1..n-1 get their number written: all, or every k-th and the last."""
    if n <= 1:
        return []
    every = max(1, int(np.ceil((n - 1) / MAX_NUMBERS)))
    picks = list(range(every, n, every))
    if picks[-1] != n - 1:
        picks.append(n - 1)
    return picks


def draw_cspace(ax, cspace, resolution, origin):
    """Free cells white, the map's obstacles dark, the cells the robot radius adds shaded."""
    from matplotlib.colors import ListedColormap

    layers = np.full(cspace.shape, 0, dtype=np.uint8)
    layers[cspace == CSPACE_INFLATED] = 1
    layers[cspace == CSPACE_OBSTACLE] = 2
    h, w = cspace.shape
    ox, oy = origin
    ax.imshow(layers, origin="lower", interpolation="nearest", vmin=0, vmax=2,
              cmap=ListedColormap([FREE_COLOUR, INFLATED_COLOUR, OBSTACLE_COLOUR]),
              extent=(ox, ox + w * resolution, oy, oy + h * resolution), zorder=0, gid="cspace")


def draw_route(ax, res):
    """The path (A*, JPS) or the sub-goals in order (FAHP, hybrid); returns the legend handles."""
    xy = np.asarray(res.get("path") or [], dtype=float).reshape(-1, 2)
    if len(xy) == 0:
        return []
    if res["method"] not in SUBGOAL_METHODS:
        (line,) = ax.plot(xy[:, 0], xy[:, 1], "-", color=PATH_COLOUR, lw=1.8, zorder=3, gid="path",
                          label=f"path ({len(xy)} cells)")
        return [line]
    (line,) = ax.plot(xy[:, 0], xy[:, 1], "-o", color=PATH_COLOUR, lw=1.2, ms=3.5, zorder=3, gid="subgoals",
                      label=f"sub-goals in order ({len(xy) - 1})")
    for i in numbered(len(xy)):
        ax.annotate(str(i), xy[i], xytext=(3, 3), textcoords="offset points", fontsize=6, color=PATH_COLOUR,
                    zorder=6, gid=f"subgoal:{i}", bbox=dict(boxstyle="round,pad=0.1", fc="w", alpha=0.75, lw=0))
    return [line]


def draw_ends(ax, start, goal):
    """Start and goal markers; returns the legend handles."""
    (s,) = ax.plot(*start, "o", ms=10, mfc=START_COLOUR, mec="k", zorder=5, gid="start",
                   label=f"start ({start[0]:g}, {start[1]:g})")
    (g,) = ax.plot(*goal, "*", ms=16, mfc=GOAL_COLOUR, mec="k", zorder=5, gid="goal",
                   label=f"goal ({goal[0]:g}, {goal[1]:g})")
    return [s, g]


def draw_obstacles(ax, obstacles):
    """A scenario's obstacles (owmr.scenario, kind map) where they appear, hatched, with the time
    they appear and, for a moving one, an arrow of where it goes in MOVING_ARROW_S. Returns the
    legend handles."""
    from matplotlib.patches import Patch

    from .plot_fleet import obstacle_centre, obstacle_patch

    for j, obs in enumerate(obstacles):
        x, y = obstacle_centre(obs, float(obs["appear"]))
        ax.add_patch(obstacle_patch(obs, x, y, fc=SCENARIO_COLOUR, ec="k", hatch="//", alpha=0.7, lw=0.8, zorder=2,
                                    gid=f"obstacle:{j}"))
        vx, vy = obs["velocity"]
        if vx or vy:
            ax.annotate("", (x + vx * MOVING_ARROW_S, y + vy * MOVING_ARROW_S), xytext=(x, y), zorder=2,
                        arrowprops=dict(arrowstyle="->", color=SCENARIO_COLOUR, lw=1))
        ax.annotate(f"{float(obs['appear']):g} s", (x, y), fontsize=6, ha="center", va="center", zorder=6,
                    bbox=dict(boxstyle="round,pad=0.1", fc="w", alpha=0.75, lw=0))
    if not obstacles:
        return []
    moving = any(o["velocity"][0] or o["velocity"][1] for o in obstacles)
    arrow = f"; arrow: its next {MOVING_ARROW_S:g} s" if moving else ""
    return [Patch(fc=SCENARIO_COLOUR, ec="k", hatch="//", alpha=0.7,
                  label=f"scenario obstacle (from the time shown{arrow})")]


def draw_scale_bar(ax, width_m):
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    length = nice_length(width_m)
    bar = AnchoredSizeBar(ax.transData, length, f"{length:g} m", "lower right", pad=0.4, color="k",
                          frameon=True, size_vertical=width_m / 250.0, label_top=True)
    bar.set_gid("scale bar")
    ax.add_artist(bar)
    return length


def title_of(res, grid, error=None):
    """Method, length, cost and points (or why there is no plan); the map, its cells, the scale
    and the robot radius. grid is (width, height, resolution) of the map."""
    name = METHOD_NAMES.get(res["method"], res["method"])
    cells = f"{grid[0]}x{grid[1]} cells of {grid[2]:g} m"
    where = (f"{os.path.basename(res['map'])}: {cells}, scale {res['scale']}, "
             f"robot radius {res['robot_radius']:g} m")
    if error is not None:
        return f"{name}: no plan, {error}\n{where}"
    return (f"{name}: {res['length_m']:.2f} m, cost {res['cost_cells']:.1f} cells, {res['n_points']} points, "
            f"{res['expanded']} nodes expanded\n{where}")


def draw_plan(ax, res, cspace, error=None, obstacles=()):
    """Everything of one plan on ax: res is owmr-plan's JSON (for a failed plan, a dict with the
    request's method, start, goal, map, scale and robot radius), cspace what read_cspace returns,
    error the reason a plan failed, obstacles the scenario's. Returns the legend handles."""
    from matplotlib.patches import Patch

    cells, resolution, origin = cspace
    h, w = cells.shape
    draw_cspace(ax, cells, resolution, origin)
    handles = [Patch(fc=OBSTACLE_COLOUR, label="obstacle (map)"),
               Patch(fc=INFLATED_COLOUR, ec="0.6", label=f"inflated by the robot radius {res['robot_radius']:g} m")]
    handles += draw_obstacles(ax, list(obstacles))
    handles += draw_route(ax, res) if error is None else []
    handles += draw_ends(ax, res["start"], res["goal"])
    draw_scale_bar(ax, w * resolution)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_xlim(origin[0], origin[0] + w * resolution)
    ax.set_ylim(origin[1], origin[1] + h * resolution)
    ax.set_title(title_of(res, (w, h, resolution), error), fontsize=9)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=8,
              frameon=False)
    return handles


def plan_figure(res, cspace, error=None, obstacles=()):
    """The matplotlib figure of a plan (see draw_plan)."""
    from .plot import pyplot

    plt = pyplot()
    h, w = cspace[0].shape
    fig, ax = plt.subplots(figsize=(10, min(max(10 * h / w, 3.0), 14.0) + 1.6))
    draw_plan(ax, res, cspace, error, obstacles)
    fig.tight_layout()
    return fig


def write_plan_png(res, cspace, output, error=None, obstacles=()):
    """Draws the plan into the PNG output; returns output."""
    from .plot import pyplot

    fig = plan_figure(res, cspace, error, obstacles)
    try:
        fig.savefig(output, dpi=120)
    except OSError as exc:
        raise OwmrError(f"cannot write {output}: {exc.strerror or exc}") from None
    finally:
        pyplot().close(fig)
    return output
