"""``owmr plot LOG``: trajectory, pose error against time and wheel speeds, as PNG.

Reads a run's LCM event log (the plant's state on every step) and draws
three figures next to each other in one PNG, or three PNGs with ``--split``.
A fleet's log (its robots' channels suffixed with their names) is drawn as
one picture of the whole run and, with ``--gif``, as an animated GIF
(owmr.plot_fleet); ``--gif`` animates a one-robot log too.
"""

import os

import numpy as np

from .argtypes import positive_float
from .errors import OwmrError, UsageError


def add_subparser(subparsers):
    p = subparsers.add_parser(
        "plot",
        help="plot a run's LCM log (trajectory, errors, wheel speeds) as PNG",
        description="Plots the trajectory, the pose error against time and the wheel speeds "
        "of one or more runs' LCM logs. Several logs are drawn on the same axes, "
        "labelled by --label or by file name.",
    )
    p.add_argument("logs", nargs="+", metavar="LOG", help="LCM event log of a run")
    p.add_argument("-o", "--output", "--out", default=None, help="PNG to write (default: LOG with .png)")
    p.add_argument("--label", action="append", default=None, help="label of each LOG, in order")
    p.add_argument("--split", action="store_true", help="write trajectory/error/wheels as three PNGs")
    p.add_argument("--title", default=None)
    p.add_argument("--map", default=None, metavar="MAP.yaml",
                   help="draw this map behind the trajectory (default: the --scenario's map)")
    f = p.add_argument_group("runs of a map scenario (a fleet's log, and --gif)")
    f.add_argument("--scenario", default=None, metavar="FILE",
                   help="the run's scenario: robots' radii (footprints) and goals, obstacles; its robots "
                   "must be the log's")
    f.add_argument("--gif", default=None, metavar="OUT.gif", help="also write an animated GIF of the run")
    f.add_argument("--frame-dt", type=positive_float, default=None, metavar="S",
                   help="simulated seconds between GIF frames (default 0.5)")
    f.add_argument("--fps", type=positive_float, default=None, help="GIF frames per second (default 10)")
    f.add_argument("--max-frames", type=_positive_int, default=None, metavar="N",
                   help="at most N frames: a longer run is drawn every k-th frame, with a note (default 400)")
    f.add_argument("--dpi", type=_positive_int, default=None, help="GIF resolution (default 72: 576 pixels wide)")
    f.add_argument("--footprint-dt", type=positive_float, default=None, metavar="S",
                   help="seconds between the footprints of the PNG (default: about 8 along the run)")
    f.add_argument("-q", "--quiet", action="store_true", help="no progress bar while the GIF renders")
    p.set_defaults(func=run)


def _positive_int(text):
    import argparse

    try:
        v = int(text)
    except ValueError:
        v = None
    if v is None or not v > 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return v


def _load(path):
    from .lcmlog import read_states

    if not os.path.isfile(path):
        raise OwmrError(f"no such log file: {path}")
    states = read_states(path)
    if len(states["t"]) == 0:
        raise OwmrError(f"{path}: holds no plant state messages")
    return states


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def errors(s):
    """Distance and heading error of the true pose against the setpoint, per step."""
    dist = np.hypot(s["target_x"] - s["x"], s["target_y"] - s["y"])
    head = wrap(s["target_theta"] - s["theta"])
    return dist, head


def draw_trajectory(ax, runs):
    for label, s in runs:
        ax.plot(s["x"], s["y"], label=f"{label} true")
        if "x_meas" in s:
            ax.plot(s["x_meas"], s["y_meas"], ".", ms=1, alpha=0.3, label=f"{label} measured")
    s0 = runs[0][1]
    if np.ptp(s0["target_x"]) > 0 or np.ptp(s0["target_y"]) > 0:  # a moving reference: its path
        ax.plot(s0["target_x"], s0["target_y"], "k--", lw=1, label="reference")
    ax.plot(s0["x"][0], s0["y"][0], "bo", label="start")
    ax.plot(s0["target_x"][-1], s0["target_y"][-1], "r*", ms=12, label="target")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend(fontsize=7)
    ax.set_title("trajectory")


def draw_errors(ax, runs):
    ax2 = ax.twinx()
    for label, s in runs:
        dist, head = errors(s)
        (line,) = ax.plot(s["t"], dist, label=f"{label} distance")
        ax2.plot(s["t"], np.degrees(head), "--", color=line.get_color(), label=f"{label} heading")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance error [m]")
    ax2.set_ylabel("heading error [deg] (dashed)")
    ax.grid(True)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("pose error")


def draw_wheels(ax, runs):
    for label, s in runs:
        for i in range(s["wheel_actual"].shape[1]):
            ax.plot(s["t"], s["wheel_actual"][:, i], label=f"{label} w{i + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wheel speed [rad/s]")
    ax.grid(True)
    ax.legend(fontsize=6, ncol=2)
    ax.set_title("wheel speeds (actual)")


def load_map(map_yaml):
    """(blocked array with row 0 at the bottom, resolution, origin) of a ROS map_server map, read
    by the planner's own loader; UsageError naming the file if it does not load."""
    from .plan import GridPlanner

    planner = GridPlanner()
    try:
        return planner.load_map(map_yaml)
    except OwmrError as exc:
        raise UsageError(f"map {map_yaml} does not load: {exc}") from None
    finally:
        planner.close()


def draw_map(ax, map_yaml):
    """The occupied cells of a ROS map_server map, in metres, behind what is drawn next."""
    draw_grid(ax, load_map(map_yaml))


def draw_grid(ax, grid):
    """The occupied cells of load_map's grid, in metres, behind what is drawn next."""
    blocked, res, (ox, oy) = grid
    h, w = blocked.shape
    ax.imshow(blocked, origin="lower", cmap="Greys", vmin=0, vmax=1.5, interpolation="nearest",
              extent=(ox, ox + w * res, oy, oy + h * res), zorder=0)


def zoom_to_runs(ax, runs, margin=3.0):
    """Limits the axes to the trajectories plus a margin (a map is much larger than a run)."""
    xs = np.concatenate([s["x"] for _, s in runs] + [s["target_x"][-1:] for _, s in runs])
    ys = np.concatenate([s["y"] for _, s in runs] + [s["target_y"][-1:] for _, s in runs])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(xs.min() - margin, xs.max() + margin)
    ax.set_ylim(ys.min() - margin, ys.max() + margin)


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    if "MPLCONFIGDIR" not in os.environ:
        # Matplotlib's cache, in a folder that is writable also inside `owmr vcan`'s guest.
        from .paths import build_dir

        os.environ["MPLCONFIGDIR"] = os.path.join(build_dir(), "matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_runs(runs, output, title=None, split=False, map_yaml=None):
    """Draws runs, a list of (label, states), into output (a .png path), with the map of
    map_yaml behind the trajectory if given. Returns the files."""
    plt = pyplot()
    drawers = [("trajectory", draw_trajectory), ("error", draw_errors), ("wheels", draw_wheels)]
    written = []
    if split:
        stem = output[:-4] if output.endswith(".png") else output
        for name, draw in drawers:
            fig, ax = plt.subplots(figsize=(6, 5))
            if map_yaml and draw is draw_trajectory:
                draw_map(ax, map_yaml)
            draw(ax, runs)
            if map_yaml and draw is draw_trajectory:
                zoom_to_runs(ax, runs)
            if title:
                fig.suptitle(title)
            fig.tight_layout()
            path = f"{stem}_{name}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
        return written
    fig, axes = plt.subplots(1, 3, figsize=(17, 5))
    for ax, (_, draw) in zip(axes, drawers):
        if map_yaml and draw is draw_trajectory:
            draw_map(ax, map_yaml)
        draw(ax, runs)
        if map_yaml and draw is draw_trajectory:
            zoom_to_runs(ax, runs)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(output, dpi=110)
    plt.close(fig)
    return [output]


def run(args):
    labels = args.label or []
    if labels and len(labels) != len(args.logs):
        raise OwmrError(f"{len(labels)} --label for {len(args.logs)} logs: give one per log or none")
    sc = None
    if args.scenario is not None:
        from .scenario import load

        sc = load(args.scenario, kind="map")
    map_yaml = args.map or (sc["map_yaml"] if sc is not None else None)
    grid = load_map(map_yaml) if map_yaml else None
    fleet = None
    if len(args.logs) == 1:
        from .lcmlog import read_fleet

        if not os.path.isfile(args.logs[0]):
            raise OwmrError(f"no such log file: {args.logs[0]}")
        fleet = read_fleet(args.logs[0])
        if any(fleet) or args.gif or sc is not None:
            return _run_fleet(args, fleet, sc, map_yaml, grid)
    if args.gif or args.scenario:
        raise UsageError(f"--gif and --scenario take one log, got {len(args.logs)}")
    runs = []
    for i, path in enumerate(args.logs):
        label = labels[i] if labels else os.path.splitext(os.path.basename(path))[0]
        read = fleet is not None and "" in fleet and len(fleet[""]["states"]["t"]) > 0
        runs.append((label, fleet[""]["states"] if read else _load(path)))
    output = args.output or os.path.splitext(args.logs[0])[0] + ".png"
    for path in plot_runs(runs, output, args.title, args.split, map_yaml=map_yaml):
        print(path)
    return 0


def _run_fleet(args, fleet, sc, map_yaml, grid):
    """A fleet's log: its picture (and GIF); a one-robot log with --gif: its usual figures and the GIF."""
    import sys

    from . import plot_fleet as pf

    log = args.logs[0]
    robots = pf.fleet_robots(fleet, log, sc, args.scenario)
    obstacles = sc["obstacles"] if sc is not None else []
    stem = os.path.splitext(os.path.basename(log))[0]
    title = args.title or (sc["name"] if sc is not None else stem)
    output = args.output or os.path.splitext(log)[0] + ".png"
    if any(fleet):
        if args.split or args.label:
            raise UsageError(f"{log} is a fleet's log (robots {', '.join(fleet)}): it is drawn as one picture, "
                             "without --split or --label")
        print(pf.plot_fleet(robots, output, obstacles, grid, title, args.footprint_dt))
    else:
        for path in plot_runs([(args.label[0] if args.label else stem, robots[0].states)], output, args.title,
                              args.split, map_yaml=map_yaml):
            print(path)
    if args.gif:
        gif, frames = pf.write_gif(
            robots, args.gif, obstacles, grid, title, frame_dt=args.frame_dt or pf.FRAME_DT_S,
            fps=args.fps or pf.FPS, max_frames=args.max_frames or pf.MAX_FRAMES, dpi=args.dpi or pf.GIF_DPI,
            quiet=args.quiet, note=lambda text: print(f"note: {text}", file=sys.stderr))
        print(f"{gif} ({frames} frames)")
    return 0
