"""``owmr plot LOG``: trajectory, pose error against time and wheel speeds, as PNG.

Reads a run's LCM event log (the plant's state on every step) and draws
three figures next to each other in one PNG, or three PNGs with ``--split``.
Behind the time plots, bands shade the firmware's state (OPERATIONAL,
STOPPED, E-STOP, FAULT: the logged fw_state, else the heartbeat's NMT state),
dotted lines mark where the setpoint changes, and no error is drawn before
the first setpoint. Several runs are told apart by colour, line style and
markers; ``make demo`` adds an inset zooming on where they settle.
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


# How the runs of one picture are told apart: colour, line style and a marker every few points.
RUN_STYLES = [
    {"color": "#1f5fbf", "ls": "-", "marker": "o"},
    {"color": "#e0621b", "ls": "--", "marker": "s"},
    {"color": "#2a9d3a", "ls": "-.", "marker": "^"},
    {"color": "#8e44ad", "ls": ":", "marker": "D"},
]
MARKS_PER_LINE = 12
WHEEL_COLOURS = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a"]

# The firmware states shaded behind the time plots (fw_state; the heartbeat's NMT state where the
# node state is unknown), and their colours.
BAND_COLOURS = {"OPERATIONAL": "#cdeccd", "STOPPED": "#d9d9d9", "E-STOP": "#f4a6a6", "FAULT": "#f7c873"}
# One run's bands fill the plot's height; with several runs each gets a strip of this height.
STRIP = 0.035
# More setpoint changes than this are a streamed reference: only its first and last are marked.
MAX_SETPOINT_MARKS = 20


def run_style(i, n_points):
    """Line style of run i: colour, line style and its marker every n_points / MARKS_PER_LINE."""
    return dict(RUN_STYLES[i % len(RUN_STYLES)], markevery=max(1, n_points // MARKS_PER_LINE), ms=4)


def node_states(s):
    """The firmware's state per step as a band name (BAND_COLOURS) or None: fw_state, or where that
    is unknown (-1) the NMT state of its heartbeat (operational, stopped)."""
    from .protocol import NmtState, NodeState

    names = {NodeState.OPERATIONAL: "OPERATIONAL", NodeState.STOPPED: "STOPPED", NodeState.ESTOP: "E-STOP",
             NodeState.FAULT: "FAULT"}
    nmt = {NmtState.OPERATIONAL: "OPERATIONAL", NmtState.STOPPED: "STOPPED"}
    fw, hb = s["fw_state"], s["fw_nmt_state"]
    return [names.get(int(f)) if f >= 0 else nmt.get(int(h)) for f, h in zip(fw, hb)]


def state_bands(s):
    """[(t0, t1, name)]: the stretches of equal firmware state; a step's state lasts until the next
    step (the last one until the log's end). Stretches without a banded state are left out."""
    t, states = np.asarray(s["t"], dtype=float), node_states(s)
    bands, first = [], 0
    for k in range(1, len(t) + 1):
        if k == len(t) or states[k] != states[first]:
            if states[first] is not None:
                bands.append((float(t[first]), float(t[min(k, len(t) - 1)]), states[first]))
            first = k
    return bands


def setpoint_changes(s):
    """Indices of the steps where the setpoint changes: the first valid one, then every step whose
    target differs from the step before."""
    valid = np.asarray(s["setpoint_valid"], dtype=bool)
    target = np.column_stack([s["target_x"], s["target_y"], s["target_theta"]])
    new = valid.copy()
    new[1:] &= ~valid[:-1] | np.any(target[1:] != target[:-1], axis=1)
    return np.nonzero(new)[0]


def errors(s):
    """Distance and heading error of the true pose against the setpoint, per step; NaN (not drawn)
    while no setpoint has been seen."""
    valid = np.asarray(s["setpoint_valid"], dtype=bool)
    dist = np.where(valid, np.hypot(s["target_x"] - s["x"], s["target_y"] - s["y"]), np.nan)
    head = np.where(valid, wrap(s["target_theta"] - s["theta"]), np.nan)
    return dist, head


def draw_bands(ax, runs, names=True):
    """The firmware state bands of every run behind ax's curves: one run over the whole height,
    several as strips along the bottom (with names, labelled with the runs' names). Returns legend
    handles of the states shown."""
    from matplotlib.patches import Patch

    shown = []
    for i, (label, s) in enumerate(runs):
        y0, y1 = (0.0, 1.0) if len(runs) == 1 else (i * STRIP, (i + 1) * STRIP)
        for t0, t1, name in state_bands(s):
            ax.axvspan(t0, t1, ymin=y0, ymax=y1, color=BAND_COLOURS[name], alpha=0.55 if len(runs) == 1 else 0.75,
                       lw=0, zorder=0, gid=f"band:{label}:{name}")
            shown += [] if name in shown else [name]
        if len(runs) > 1 and names:
            ax.text(0.005, (y0 + y1) / 2, label, transform=ax.transAxes, fontsize=6, va="center", zorder=1)
    return [Patch(fc=BAND_COLOURS[n], label=n) for n in BAND_COLOURS if n in shown]


def draw_setpoint_changes(ax, runs):
    """Vertical lines where each run's setpoint changes (a streamed reference: where it starts and
    ends). Returns the legend handle, or none when no run has a setpoint."""
    from matplotlib.lines import Line2D

    marked, streamed = 0, False
    for i, (label, s) in enumerate(runs):
        k = setpoint_changes(s)
        if len(k) > MAX_SETPOINT_MARKS:
            k, streamed = k[[0, -1]], True
        for j in k:
            ax.axvline(s["t"][j], color=RUN_STYLES[i % len(RUN_STYLES)]["color"], ls=":", lw=1.1, zorder=1,
                       gid=f"setpoint:{label}")
        marked += len(k)
    what = "streamed setpoint: first and last" if streamed else "setpoint change"
    return [Line2D([], [], color="k", ls=":", lw=1.1, label=what)] if marked else []


def draw_trajectory(ax, runs):
    for i, (label, s) in enumerate(runs):
        st = run_style(i, len(s["x"]))
        ax.plot(s["x"], s["y"], label=f"{label} true", lw=1.5, **st)
        if "x_meas" in s:
            ax.plot(s["x_meas"], s["y_meas"], ".", ms=1, alpha=0.25, color=st["color"], label=f"{label} measured")
    s0 = runs[0][1]
    valid = np.asarray(s0["setpoint_valid"], dtype=bool)
    tx, ty = s0["target_x"][valid], s0["target_y"][valid]
    changes = setpoint_changes(s0)
    if len(changes) > MAX_SETPOINT_MARKS:  # a moving reference: its path
        ax.plot(tx, ty, "k--", lw=1, label="reference")
    elif len(changes) > 1:
        ax.plot(s0["target_x"][changes[:-1]], s0["target_y"][changes[:-1]], "*", ms=9, mfc="none", mec="r",
                label="earlier setpoints")
    ax.plot(s0["x"][0], s0["y"][0], "ko", mfc="w", ms=7, label="start")
    if len(tx):
        ax.plot(tx[-1], ty[-1], "r*", ms=12, label="target")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend(fontsize=7)
    ax.set_title("trajectory")


def draw_distance(ax, runs, inset=False):
    """Distance error against time, the state bands and setpoint changes behind it; with inset,
    a zoom on the settling region."""
    lines = []
    for i, (label, s) in enumerate(runs):
        dist, _ = errors(s)
        (line,) = ax.plot(s["t"], dist, label=f"{label}", lw=1.5, zorder=3, **run_style(i, len(dist)))
        lines.append(line)
    extra = draw_bands(ax, runs) + draw_setpoint_changes(ax, runs)
    ax.set_ylabel("distance error [m]")
    ax.grid(True)
    ax.set_title("pose error (not drawn before the first setpoint)")
    if inset:
        draw_settling_inset(ax, runs)
    ax.legend(handles=lines + extra, fontsize=7, loc="center left" if inset else "best")


def draw_heading(ax, runs):
    """Heading error against time, with the same bands and setpoint marks as the distance."""
    for i, (label, s) in enumerate(runs):
        _, head = errors(s)
        ax.plot(s["t"], np.degrees(head), label=f"{label}", lw=1.2, zorder=3, **run_style(i, len(head)))
    draw_bands(ax, runs, names=False)
    draw_setpoint_changes(ax, runs)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("heading error [deg]")
    ax.grid(True)


def draw_errors(ax, runs, inset=False):
    """Distance (ax) and heading error (an axis below it, sharing t)."""
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    below = make_axes_locatable(ax).append_axes("bottom", size="40%", pad=0.3, sharex=ax)
    draw_distance(ax, runs, inset)
    draw_heading(below, runs)
    ax.tick_params(labelbottom=False)
    return below


def draw_settling_inset(ax, runs):
    """An inset of ax zooming on where the runs settle: the settling band (owmr.metrics) as a line,
    each run's settling time marked. Returns the inset axes, or None if no run has a setpoint."""
    from .metrics import SETTLING_BAND, settling_time

    ends, settle, d0 = [], [], None
    for _, s in runs:
        dist, _ = errors(s)
        ok = np.nonzero(np.isfinite(dist))[0]
        ends.append(float(s["t"][-1]))
        if len(ok) == 0:
            settle.append(None)
            continue
        d0 = dist[ok[0]] if d0 is None else max(d0, dist[ok[0]])
        sub = {k: v[ok] for k, v in s.items() if isinstance(v, np.ndarray) and len(v) == len(dist)}
        ts = settling_time(sub)
        settle.append(None if ts is None else float(s["t"][ok[0]]) + ts)
    if d0 is None:
        return None
    band = SETTLING_BAND * d0
    known = [t for t in settle if t is not None]
    t_end = max(ends)
    t0 = min(known) if known else t_end - 0.3 * (t_end - float(runs[0][1]["t"][0]))
    t0 = max(float(runs[0][1]["t"][0]), t0 - 0.25 * (t_end - t0))
    inset = ax.inset_axes([0.45, 0.4, 0.52, 0.55])
    inset.set_gid("settling inset")
    for i, (label, s) in enumerate(runs):
        dist, _ = errors(s)
        inset.plot(s["t"], dist, lw=1.3, **run_style(i, len(dist)))
        if settle[i] is not None:
            style = RUN_STYLES[i % len(RUN_STYLES)]
            inset.axvline(settle[i], color=style["color"], ls=style["ls"], lw=1,
                          gid=f"settled:{label}", label=f"{label} settled at t = {settle[i]:.2f} s")
    inset.axhline(band, color="0.3", ls="--", lw=0.9, gid="settling band",
                  label=f"{SETTLING_BAND:.0%} band: {band:.2f} m")
    inset.legend(fontsize=6, loc="upper right", framealpha=0.85)
    inset.set_xlim(t0, t_end)
    inset.set_ylim(0.0, 3.0 * band)
    inset.tick_params(labelsize=6)
    inset.set_title("settling (zoom)", fontsize=7)
    inset.grid(True, lw=0.4)
    ax.indicate_inset_zoom(inset, edgecolor="0.4").set_gid("settling zoom")
    return inset


def draw_wheels(ax, runs):
    """Wheel speeds: colour per wheel, line style and marker per run."""
    from matplotlib.lines import Line2D

    for i, (label, s) in enumerate(runs):
        st = run_style(i, len(s["t"]))
        st.pop("color")
        if len(runs) == 1:  # the colours tell the wheels apart; markers would only crowd them
            st.pop("marker")
        for w in range(s["wheel_actual"].shape[1]):
            ax.plot(s["t"], s["wheel_actual"][:, w], color=WHEEL_COLOURS[w % len(WHEEL_COLOURS)], lw=1, zorder=3,
                    gid=f"wheel:{label}:{w + 1}", **dict(st, ms=3))
    extra = draw_bands(ax, runs) + draw_setpoint_changes(ax, runs)
    handles = [Line2D([], [], color=c, lw=1.5, label=f"w{w + 1}") for w, c in enumerate(WHEEL_COLOURS)]
    if len(runs) > 1:
        handles += [Line2D([], [], color="k", ls=RUN_STYLES[i % len(RUN_STYLES)]["ls"],
                           marker=RUN_STYLES[i % len(RUN_STYLES)]["marker"], ms=4, label=label)
                    for i, (label, _) in enumerate(runs)]
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wheel speed [rad/s]")
    ax.grid(True)
    ax.legend(handles=handles + extra, fontsize=6, ncol=2)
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


def plot_runs(runs, output, title=None, split=False, map_yaml=None, settling_inset=False):
    """Draws runs, a list of (label, states), into output (a .png path), with the map of
    map_yaml behind the trajectory if given, and with settling_inset a zoom on where the
    distance errors settle. Returns the files."""
    plt = pyplot()
    written = []
    for fig, name in figures(plt, runs, split, map_yaml, settling_inset):
        if title:
            fig.suptitle(title)
        if split:
            stem = output[:-4] if output.endswith(".png") else output
            path = f"{stem}_{name}.png"
        else:
            path = output
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def figures(plt, runs, split=False, map_yaml=None, settling_inset=False):
    """[(figure, name)]: one figure with the trajectory, the errors and the wheel speeds side by
    side, or with split one figure each (names trajectory, error, wheels)."""
    if split:
        axes = {}
        out = []
        for name in ("trajectory", "error", "wheels"):
            fig, axes[name] = plt.subplots(figsize=(6, 5))
            out.append((fig, name))
    else:
        fig, row = plt.subplots(1, 3, figsize=(17, 5))
        axes = dict(zip(("trajectory", "error", "wheels"), row))
        out = [(fig, "all")]
    if map_yaml:
        draw_map(axes["trajectory"], map_yaml)
    draw_trajectory(axes["trajectory"], runs)
    if map_yaml:
        zoom_to_runs(axes["trajectory"], runs)
    draw_errors(axes["error"], runs, inset=settling_inset)
    draw_wheels(axes["wheels"], runs)
    return out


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
