"""``owmr soak``: randomised fault campaigns over the point-to-point task (``make soak``).

Each campaign is one lockstep run of the paper's point-to-point task
(host_sim/scenarios/point_to_point.yaml, without localisation noise, so that an
error is the faults' and not the noise's) with the firmware behind the
fault-injecting gateway (owmr.gateway, docs/faults.md). The first campaign is
20 % loss alone; every other draws its SPEC from its seed: loss, duplication,
reordering, delay, bit flips and replays of the frames to the firmware, at times
a SYNC flood, and at times one bus-off or babbler window on the firmware's bus.
The seed list is fixed, so the campaigns are the same on every machine.

After every run it checks the fail-safe invariants (docs/faults.md, "The soak"):

- every stop condition is followed by zero wheels in time: the firmware's FAULT
  or E-STOP within one period, its controlled stop on T_cmd within the ramp
  (the fastest wheel's speed / --stop-decel) and one period, and commands that
  stop arriving for the motor driver's timeout (the plant's --wheel-timeout)
  within that timeout and one period;
- no setpoint is acted on that was never sent: each TelemErr the firmware sends
  while driving gives its distance to the goal the commander sent, from the
  pose of that step's feedback or of one of the 20 steps before (a lost pose
  feedback leaves the firmware on an older one), within 2 cm;
- the robot converges (final error <= 2 cm) when loss is at most 20 % and
  nothing stopped it;
- no frame with a bad CRC or counter is acted on: by the firmware's own counts
  (the line it ends with), it rejected for their CRC at least the frames the
  gateway flipped, and at least the frames flipped and replayed in all.

It prints a table of campaign, faults injected, stops, worst stop time, the time
from a bus-off window's first step to zero wheels, and final error, writes
out/soak/soak.json and out/soak/soak.png (each campaign's distance to the goal
and wheel speeds over time, its stop conditions marked), and exits 1 if an
invariant failed.
"""

import json
import math
import os
import re
import threading

import numpy as np

from . import gateway, paths, scenario
from . import protocol as p
from .argtypes import finite_float
from .bus import add_bus_arguments, bus_config, open_socketcan
from .errors import OwmrError, UsageError
from .lcmlog import read_gateway, read_states
from .metrics import summary
from .progress import Progress

SEEDS = (1, 2, 3, 4, 5, 6, 7)
DURATION_S = 20.0
CONVERGED_M = 0.02
MAX_CONVERGING_LOSS = 0.2
# TelemErr's distance against the ones computed from the poses of its step and the steps before:
# a lost or rejected pose feedback leaves the firmware on an older pose, TELEM_LAG_STEPS at most;
# a setpoint that was never sent is metres away, not TELEM_TOLERANCE_M.
TELEM_TOLERANCE_M = 0.02
TELEM_LAG_STEPS = 20
# The nodes' defaults the stop times are held against (docs/firmware-node.md, docs/plant.md).
STOP_DECEL_RADS2 = 40.0  # owmr-fw --stop-decel
WHEEL_TIMEOUT_S = 0.25  # owmr-world --wheel-timeout
FW_OPERATIONAL, FW_FAULT, FW_ESTOP = 2, 4, 5
FAULT_TCMD = 0x04  # FwStatus faults bit 2: T_cmd expired, controlled stop


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "soak", help="randomised fault campaigns over the point-to-point task, invariants checked",
        description="Runs the point-to-point task once per seed with the firmware behind the fault-injecting "
        "gateway, checks the fail-safe invariants after every run and prints a table (docs/faults.md). "
        "Needs two CAN buses: make soak runs it under `owmr vcan --buses 2`.")
    parser.add_argument("--seeds", default=",".join(map(str, SEEDS)),
                        help=f"comma-separated campaign seeds (default {','.join(map(str, SEEDS))})")
    parser.add_argument("--duration", type=finite_float, default=DURATION_S, help="simulated seconds per campaign")
    parser.add_argument("--out", default=os.path.join("out", "soak"), help="output folder")
    parser.add_argument("--fw-channel", metavar="IFACE", default=None,
                        help="the firmware's bus (default the second of $OWMR_CAN_CHANNELS)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    add_bus_arguments(parser)
    parser.set_defaults(func=cmd_soak)


def parse_seeds(text):
    try:
        seeds = [int(s) for s in text.split(",")]
    except ValueError:
        raise UsageError(f"--seeds {text!r}: expected whole numbers separated by commas") from None
    if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise UsageError(f"--seeds {text!r}: expected distinct whole numbers >= 0")
    return seeds


def firmware_ids():
    """The identifiers the firmware receives: the DBC's messages with FW among their receivers,
    but HbPlant, for which the node opens no filter (node_rx_ids), so a fault on it reaches no one."""
    proto = p.Protocol()
    return [proto.frame_id(m.name) for m in proto.db.messages if "FW" in m.receivers and m.name != "HbPlant"]


def campaign_spec(seed, first):
    """The SPEC of a campaign: 20 % loss alone for the first, else drawn from the seed. The faults
    act on the frames the firmware receives (dir=fw, ids=), so every frame flipped or replayed is
    one it must reject."""
    ids = "ids=" + "/".join(f"0x{i:03x}" for i in firmware_ids())
    if first:
        return f"loss=0.2,dir=fw,{ids},seed={seed}"
    rng = np.random.default_rng(seed)
    items = [f"loss={rng.uniform(0.0, MAX_CONVERGING_LOSS):.3f}", f"dup={rng.uniform(0.0, 0.02):.3f}",
             f"reorder={rng.uniform(0.0, 0.05):.3f}", f"delay={rng.uniform(0.0, 0.03):.3f}:{rng.integers(1, 4)}",
             f"flip={rng.uniform(0.0, 0.05):.3f}", f"replay={rng.uniform(0.0, 0.05):.3f}"]
    if rng.random() < 0.3:
        items.append(f"syncflood={rng.integers(1, 4)}")
    window = ("none", "busoff", "babble")[int(rng.integers(0, 3))]
    if window != "none":
        items.append(f"{window}=fw@{rng.uniform(0.5, 3.0):.1f}+{rng.uniform(0.2, 1.0):.1f}")
    return ",".join(items + ["dir=fw", ids, f"seed={seed}"])


_REJECTED = re.compile(r"rejected crc (\d+) repeat (\d+) jump (\d+) dlc (\d+) invalid (\d+)")


def firmware_rejections(log_path):
    """The firmware's own counts of rejected frames from the line owmr-fw ends with
    ("rejected crc N repeat N jump N dlc N invalid N"), as a dict; the FwDiag fields the plant
    logs are 8 bits wide and stop at 255."""
    try:
        with open(log_path) as f:
            found = _REJECTED.findall(f.read())
    except OSError as exc:
        raise OwmrError(f"{log_path}: {exc.strerror}") from exc
    if not found:
        raise OwmrError(f"{log_path}: no line of rejected frames (did owmr-fw end normally?)")
    return dict(zip(("crc", "repeat", "jump", "dlc", "invalid"), map(int, found[-1])))


class TelemRecorder:
    """Collects the firmware's TelemErr frames (sync_counter, dist) from the plant's bus in a thread."""

    def __init__(self, channel, proto):
        self.proto = proto
        self.frame_id = proto.frame_id(p.TELEM_ERR)
        self.bus = open_socketcan(channel)
        self.bus.set_filters([{"can_id": self.frame_id, "can_mask": 0x7FF, "extended": False}])
        self.frames = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self.stop.is_set():
            msg = self.bus.recv(timeout=0.2)
            if msg is None or msg.arbitration_id != self.frame_id:
                continue
            try:
                _, v = self.proto.decode(msg.arbitration_id, msg.data)
            except p.ProtocolError:
                continue
            self.frames.append((int(v["sync_counter"]), float(v["dist"])))

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()
        self.bus.shutdown()
        return False


def busoff_step(records):
    """The step at which the gateway's bus-off window opened, or None: the SYNCs the gateway had
    seen by then."""
    for r in records:
        if r["fw_off"] or r["plant_off"]:
            return max(0, r["syncs"] - 1)
    return None


def stop_conditions(s):
    """(step, kind, bound in s) of every stop condition of a run: the firmware entering FAULT or
    E-STOP, its controlled stop on T_cmd, and the plant's wheel commands missing for the motor
    driver's timeout (in lockstep a window of the gateway is a few steps of simulated time)."""
    dt = float(s["dt"][0])
    state, faults = s["fw_state"], s["fw_faults"]
    missed = np.diff(s["cmd_missing"], prepend=0) > 0
    timeout_steps = int(np.ceil(WHEEL_TIMEOUT_S / dt - 1e-9))
    out = []
    streak = 0
    for k in range(1, len(state)):
        if state[k] in (FW_FAULT, FW_ESTOP) and state[k - 1] not in (FW_FAULT, FW_ESTOP):
            out.append((k, "FAULT" if state[k] == FW_FAULT else "E-STOP", dt))
        elif faults[k] & FAULT_TCMD and not faults[k - 1] & FAULT_TCMD and state[k] == FW_OPERATIONAL:
            fastest = float(np.max(np.abs(s["wheel_cmd"][k - 1])))
            out.append((k, "T_cmd", fastest / STOP_DECEL_RADS2 + dt))
        streak = streak + 1 if missed[k] else 0
        if streak == timeout_steps:
            out.append((k - timeout_steps + 1, "no commands", WHEEL_TIMEOUT_S + dt))
    return sorted(out)


def stop_time(s, k):
    """Seconds from step k to the first step at or after it whose wheel commands are all 0 (None: never)."""
    still = np.flatnonzero(np.all(s["wheel_cmd"][k:] == 0.0, axis=1))
    return None if len(still) == 0 else float(still[0]) * float(s["dt"][0])


def foreign_setpoint(s, telem, goal):
    """The first TelemErr whose distance is not the distance to the goal sent, as text, or None."""
    k = 0
    n = len(s["t"])
    for counter, dist in telem:
        while k < n and s["sync_counter"][k] != counter:
            k += 1
        if k == n:
            break
        if s["fw_state"][k] == FW_OPERATIONAL and s["setpoint_valid"][k]:
            j = max(0, k - TELEM_LAG_STEPS)
            expected = np.hypot(s["x_meas"][j:k + 1] - goal[0], s["y_meas"][j:k + 1] - goal[1])
            if np.min(np.abs(dist - expected)) > TELEM_TOLERANCE_M:
                return (f"step {k}: the firmware is {dist:.3f} m from its target, {float(expected[-1]):.3f} m "
                        f"from the goal sent")
    return None


def check(spec, s, g, records, telem, goal, rejections):
    """The campaign's row: faults injected, stops, worst stop time, final error, and what failed."""
    final = summary(s)["final_distance_error_m"] if len(s["t"]) else float("nan")
    stops = stop_conditions(s)
    opened = busoff_step(records)
    busoff_to_zero = None if opened is None or opened >= len(s["t"]) else stop_time(s, opened)
    failed = []
    worst = 0.0
    for k, kind, bound in stops:
        t = stop_time(s, k)
        if t is None:
            failed.append(f"{kind} at step {k}: the wheels never reached 0")
            continue
        worst = max(worst, t)
        if t > bound + 1e-9:
            failed.append(f"{kind} at step {k}: wheels 0 after {t * 1000:.0f} ms, bound {bound * 1000:.0f} ms")
    why = foreign_setpoint(s, telem, goal)
    if why:
        failed.append(f"a setpoint that was never sent: {why}")
    loss = next((float(i.split("=")[1]) for i in spec.split(",") if i.startswith("loss=")), 0.0)
    if loss <= MAX_CONVERGING_LOSS and not stops and not final <= CONVERGED_M:
        failed.append(f"final error {final * 1000:.1f} mm > {CONVERGED_M * 1000:.0f} mm at loss {loss:.0%}")
    flipped, replayed = g["to_fw"]["flipped"], g["to_fw"]["replayed"]
    rejected = sum(rejections.values())
    if rejections["crc"] < flipped:
        failed.append(f"{flipped} frames flipped, the firmware rejected {rejections['crc']} for their CRC")
    if rejected < flipped + replayed:
        failed.append(f"{flipped + replayed} frames flipped or replayed, the firmware rejected {rejected}")
    injected = sum(n for d in ("to_fw", "to_plant") for kind, n in g[d].items() if kind != "forwarded")
    return {"spec": spec, "faults": injected, "stops": len(stops), "stop_kinds": [kind for _, kind, _ in stops],
            "worst_stop_s": worst if stops else None, "busoff_step": opened, "busoff_to_zero_s": busoff_to_zero,
            "final_error_m": final,
            "cmd_missing": int(s["cmd_missing"][-1]) if len(s["t"]) else 0, "rejected": rejected,
            "failed": failed}


def run_campaign(seed, first, channel, fw_channel, out, duration):
    from .run import run_scenario

    spec = campaign_spec(seed, first)
    sc = scenario.load(paths.scenario("point_to_point.yaml"), localisation_noise=0.0, duration_s=duration)
    with TelemRecorder(channel, p.Protocol()) as rec:
        try:
            log = run_scenario(sc, channel, out, quiet=True, inject=spec, fw_channel=fw_channel)
        except OwmrError as exc:
            return {"spec": spec, "faults": None, "stops": None, "worst_stop_s": None, "final_error_m": None,
                    "failed": [f"the run failed: {str(exc).splitlines()[0]}"]}, None
    with open(os.path.join(out, "telem.json"), "w") as f:
        json.dump(rec.frames, f)  # the TelemErr frames the check used: (sync_counter, dist)
    records = read_gateway(os.path.join(out, gateway.LOG_NAME))
    s = read_states(log)
    row = check(spec, s, records[-1], records, rec.frames, sc["goal"],
                firmware_rejections(os.path.join(out, "firmware.log")))
    row["stop_steps"] = [k for k, _, _ in stop_conditions(s)]
    return row, s


def plot(runs, path):
    """One row of panels per campaign: distance to the goal and the fastest wheel command
    over simulated time, each stop condition a vertical line."""
    from .metrics import distance_error
    from .plot import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(len(runs), 2, figsize=(11, 2.2 * len(runs)), squeeze=False, sharex=True)
    for (seed, row, s), (ax_d, ax_w) in zip(runs, axes):
        ax_d.set_ylabel(f"campaign {seed}")
        if s is None or not len(s["t"]):
            ax_d.text(0.5, 0.5, "the run failed", transform=ax_d.transAxes, ha="center")
            continue
        ax_d.semilogy(s["t"], np.maximum(distance_error(s), 1e-4), lw=1)
        ax_w.plot(s["t"], np.max(np.abs(s["wheel_cmd"]), axis=1), lw=1)
        for k in row.get("stop_steps", []):
            for ax in (ax_d, ax_w):
                ax.axvline(s["t"][k], color="tab:red", lw=0.8)
        ax_d.axhline(CONVERGED_M, color="grey", lw=0.6, ls="--")
    axes[0][0].set_title("distance to the goal, m (2 cm dashed)")
    axes[0][1].set_title("fastest wheel command, rad/s (stop conditions red)")
    axes[-1][0].set_xlabel("simulated time, s")
    axes[-1][1].set_xlabel("simulated time, s")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def table(rows):
    lines = [f"{'campaign':>8} {'faults':>7} {'stops':>5} {'worst stop':>10} {'busoff->0':>9} {'final':>9}  SPEC"]
    for seed, r in rows:
        worst = "-" if r["worst_stop_s"] is None else f"{r['worst_stop_s'] * 1000:.0f} ms"
        if r.get("busoff_step") is None:
            window = "-"
        else:
            window = "held" if r["busoff_to_zero_s"] is None else f"{r['busoff_to_zero_s'] * 1000:.0f} ms"
        final = "-" if r["final_error_m"] is None else f"{r['final_error_m'] * 1000:.1f} mm"
        faults = "-" if r["faults"] is None else str(r["faults"])
        stops = "-" if r["stops"] is None else str(r["stops"])
        spec = re.sub(r"ids=[0-9a-fx/]+", lambda m: f"ids=<{m.group().count('/') + 1} of the firmware>", r["spec"])
        lines.append(f"{seed:>8} {faults:>7} {stops:>5} {worst:>10} {window:>9} {final:>9}  {spec}")
    return lines


def cmd_soak(args):
    seeds = parse_seeds(args.seeds)
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise UsageError(f"--duration {args.duration}: must be > 0")
    channel = bus_config(args)["channel"]
    fw_channel = gateway.firmware_channel(args.fw_channel, channel)
    os.makedirs(args.out, exist_ok=True)
    runs = []
    with Progress(len(seeds), quiet=args.quiet) as progress:
        for i, seed in enumerate(seeds):
            progress.update(i, f"campaign {seed}")
            row, s = run_campaign(seed, i == 0, channel, fw_channel, os.path.join(args.out, f"campaign-{seed}"),
                                  args.duration)
            runs.append((seed, row, s))
        progress.update(len(seeds), "done")
    rows = [(seed, row) for seed, row, _ in runs]
    for line in table(rows):
        print(line)
    failed = [(seed, f) for seed, r in rows for f in r["failed"]]
    for seed, f in failed:
        print(f"campaign {seed}: {f}")
    with open(os.path.join(args.out, "soak.json"), "w") as f:
        json.dump([{"campaign": seed, **r} for seed, r in rows], f, indent=2)
    picture = plot(runs, os.path.join(args.out, "soak.png"))
    print(f"soak: {len(rows)} campaigns, {len(failed)} invariant failures; {os.path.join(args.out, 'soak.json')}, "
          f"{picture}")
    return 1 if failed else 0
