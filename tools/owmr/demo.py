"""``owmr demo``: the paper's point-to-point task over CAN, BLS against PID.

Runs host_sim/scenarios/point_to_point.yaml once per controller with
``owmr run``'s machinery (firmware, plant and commander on a real SocketCAN
bus; run it under ``owmr vcan --``, as ``make demo`` does), then prints the
RMS error and settling time of both beside the paper's figures and writes
out/demo/: the LCM logs, trajectory/error/wheel PNGs and summary.json. In
the pictures BLS is solid with circles and PID dashed with squares, and an
inset zooms on where the two settle.
See owmr.metrics for how RMS error and settling time are defined.
"""

import json
import os
import shutil

from . import paths, scenario
from .argtypes import finite_float
from .bus import add_bus_arguments, bus_config
from .errors import OwmrError
from .metrics import summary
from .procs import FIRMWARES
from .run import run_scenario

PAPER = {
    "bls": {"rms_error": 5.69, "settling_time_s": 10.83},
    "pid": {"rms_error": 5.70, "settling_time_s": 11.02},
}


def add_subparser(subparsers):
    parser = subparsers.add_parser("demo", help="the paper's point-to-point task, BLS against PID",
                                   description=__doc__.split("\n\n")[1])
    parser.add_argument("--out", default=os.path.join("out", "demo"), help="output folder (default out/demo)")
    parser.add_argument("--scenario", default=paths.scenario("point_to_point.yaml"))
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--noise", type=finite_float, default=None, help="localisation noise fraction")
    parser.add_argument("--duration", type=finite_float, default=None, help="simulated seconds")
    parser.add_argument("--firmware", choices=FIRMWARES, default="posix",
                        help="posix: the firmware node as a Linux process (default); pil: the board image on an "
                             "emulated STM32F405 (docs/pil.md)")
    add_bus_arguments(parser)
    parser.set_defaults(func=cmd_demo)


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def cmd_demo(args):
    from .lcmlog import read_states
    from .plot import plot_runs

    channel = bus_config(args)["channel"]
    os.makedirs(args.out, exist_ok=True)
    results, runs = {}, []
    for ctrl in ("bls", "pid"):
        sc = scenario.load(args.scenario, kind="point-to-point", controller=ctrl, seed=args.seed,
                           localisation_noise=args.noise, duration_s=args.duration)
        where = "the emulated MCU" if args.firmware == "pil" else "owmr-fw"
        print(f"demo: {sc['name']} with {ctrl.upper()} ({where}) on {channel} "
              f"({sc['duration_s']:g} s simulated, noise {sc['localisation_noise']:g}, seed {sc['seed']})",
              flush=True)
        work = os.path.join(args.out, ctrl)
        log = run_scenario(sc, channel, work, bus_args=args, firmware=args.firmware)
        final_log = os.path.join(args.out, f"{ctrl}.lcmlog")
        shutil.move(log, final_log)
        states = read_states(final_log)
        if len(states["t"]) == 0:
            raise OwmrError(f"{final_log}: the run logged no state")
        results[ctrl] = {**summary(states), "log": os.path.basename(final_log), "paper": PAPER[ctrl]}
        runs.append((ctrl.upper(), states))
    pngs = plot_runs(runs, os.path.join(args.out, "demo.png"),
                     title="(0,0,0) -> (12 m, 11 m, 2pi/3), 3 % localisation noise", settling_inset=True)
    pngs += plot_runs(runs, os.path.join(args.out, "demo.png"), split=True, settling_inset=True)
    summary_doc = {
        "scenario": os.path.relpath(args.scenario),
        "rms_definition": "sqrt(mean over all control steps of the squared true distance to the target), m",
        "settling_definition": "first time after which the true distance to the target stays within "
                               "2 % of the initial distance",
        "results": results,
        "plots": [os.path.basename(x) for x in pngs],
    }
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary_doc, f, indent=2)
    print()
    print(f"{'controller':<10} {'RMS error [m]':>14} {'paper':>7} {'settling [s]':>13} {'paper':>7} "
          f"{'final error':>14}")
    for ctrl, r in results.items():
        print(f"{ctrl.upper():<10} {r['rms_distance_error_m']:>14.3f} {PAPER[ctrl]['rms_error']:>7.2f} "
              f"{_fmt(r['settling_time_s'], '.2f'):>13} {PAPER[ctrl]['settling_time_s']:>7.2f} "
              f"{r['final_distance_error_m'] * 1000:>9.1f} mm")
    print(f"\nwrote {args.out}/: bls.lcmlog pid.lcmlog summary.json " + " ".join(os.path.basename(x) for x in pngs))
    return 0
