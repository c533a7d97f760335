#!/usr/bin/env python3
"""make bench-sil: the SIL's speed on the paper's point-to-point task, beside the bus's.

Prints, each the median of --repeats runs of host_sim/scenarios/point_to_point.yaml (BLS,
2000 steps of 10 ms):
- the SIL's stepping: steps per wall second and simulated seconds per wall second of the
  run itself, as owmr-sil measures it (from the first SYNC to the last step logged);
- the SIL's whole run, `owmr run --transport sil` end to end from Python: the commander's
  script, the process start, the log;
- the peer: the same scenario's lockstep run over vcan (`owmr run`), timed end to end the
  same way as the SIL's whole run (bench-loop's measure). It runs inside `owmr vcan`, started
  from here unless --no-bus; where no bus can be had, the SIL's figures stand alone and the
  output says so. The SIL itself is measured here, outside any guest.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from owmr import paths, scenario  # noqa: E402
from owmr.run_sil import SCRIPT_NAME, commander_frames, run_scenario_sil, sil_command, write_script  # noqa: E402

SIL_RE = re.compile(r"owmr-sil: (\d+) steps, ([0-9.]+) s simulated in ([0-9.]+) s wall")


def p2p(controller="bls"):
    return scenario.load(paths.scenario("point_to_point.yaml"), controller=controller)


def bench_stepping(sc, repeats, out):
    """owmr-sil's own measure of its run, repeats times: (steps/s, x real time) medians."""
    os.makedirs(out, exist_ok=True)
    script = os.path.join(out, SCRIPT_NAME)
    write_script(commander_frames(sc), script)
    rates, speeds = [], []
    for _ in range(repeats):
        proc = subprocess.run(sil_command(sc, script, os.path.join(out, "run.lcmlog")), capture_output=True,
                              text=True, check=True)
        m = SIL_RE.search(proc.stderr)
        if m is None:
            raise SystemExit(f"bench-sil: no summary from owmr-sil:\n{proc.stderr}")
        steps, sim, wall = int(m.group(1)), float(m.group(2)), float(m.group(3))
        rates.append(steps / wall)
        speeds.append(sim / wall)
    return statistics.median(rates), statistics.median(speeds)


def bench_whole(run, sc, repeats):
    """Simulated seconds per wall second of run(i), end to end, median of repeats."""
    speeds = []
    for i in range(repeats):
        t0 = time.monotonic()
        run(i)
        speeds.append(float(sc["duration_s"]) / (time.monotonic() - t0))
    return statistics.median(speeds)


def bus_peer(args):
    """Inside `owmr vcan`: the bus run's speed, written to --peer-json."""
    sc = p2p()
    from owmr.run import run_scenario

    channel = os.environ["OWMR_CAN_CHANNEL"]
    speed = bench_whole(lambda i: run_scenario(sc, channel, os.path.join(args.out, f"bus-{i}"), quiet=True), sc,
                        args.bus_repeats)
    with open(args.peer_json, "w") as f:
        json.dump({"where": os.environ.get("OWMR_VCAN", ""), "sim_s_per_wall_s": speed}, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench-sil"))
    ap.add_argument("--repeats", type=int, default=21, help="SIL runs per figure (default 21)")
    ap.add_argument("--bus-repeats", type=int, default=3, help="bus runs for the peer (default 3)")
    ap.add_argument("--no-bus", action="store_true", help="the SIL alone, no `owmr vcan` for the peer")
    ap.add_argument("--peer-json", help=argparse.SUPPRESS)  # inside owmr vcan: the peer only
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if args.peer_json:
        return bus_peer(args)

    sc = p2p()
    print(f"bench-sil: {sc['name']}, {scenario.steps(sc)} steps of {float(sc['dt_s']) * 1e3:g} ms, BLS, "
          f"median of {args.repeats} runs", flush=True)
    rate, speed = bench_stepping(sc, args.repeats, os.path.join(args.out, "stepping"))
    print(f"  SIL stepping (owmr-sil's own clock): {rate:,.0f} steps/s, {speed:,.0f}x real time", flush=True)
    whole = bench_whole(lambda i: run_scenario_sil(sc, os.path.join(args.out, f"sil-{i % 2}")), sc, args.repeats)
    print(f"  SIL whole run (owmr run --transport sil, end to end): {whole:,.1f}x real time", flush=True)
    result = {"steps": scenario.steps(sc), "sil_steps_per_s": rate, "sil_sim_s_per_wall_s": speed,
              "sil_run_sim_s_per_wall_s": whole, "bus": None}
    if args.no_bus:
        print("  bus peer: not measured (--no-bus); the SIL's figures stand alone")
    else:
        peer_json = os.path.join(args.out, "peer.json")
        if os.path.exists(peer_json):
            os.remove(peer_json)
        proc = subprocess.run([os.path.join(os.path.dirname(sys.executable), "owmr"), "vcan", "--timeout", "1200",
                               "--", sys.executable, os.path.abspath(__file__), "--out", args.out,
                               "--bus-repeats", str(args.bus_repeats), "--peer-json", peer_json],
                              capture_output=True, text=True)
        if proc.returncode != 0 or not os.path.exists(peer_json):
            why = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            print(f"  bus peer: no bus here ({why}); the SIL's figures stand alone")
        else:
            with open(peer_json) as f:
                peer = json.load(f)
            result["bus"] = peer
            bus = peer["sim_s_per_wall_s"]
            print(f"  bus peer (owmr run over vcan, {peer['where'] or 'owmr vcan'}, end to end, median of "
                  f"{args.bus_repeats}): {bus:.2f}x real time")
            print(f"  SIL / bus: stepping {speed / bus:,.0f}x, whole run {whole / bus:,.1f}x")
    with open(os.path.join(args.out, "bench-sil.json"), "w") as f:
        json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
