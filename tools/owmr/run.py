"""``owmr run SCENARIO.yaml``: one closed-loop run on a CAN bus.

Starts the firmware node and the plant on one bus, acts as the commander
(the code of ``owmr send goto``), runs the scenario, keeps the run's LCM log,
and stops everything on completion, on failure or on Ctrl-C. Every child
dies with this process, so nothing is left behind.

A point-to-point scenario is YAML::

    name: point-to-point
    start: [0.0, 0.0, 0.0]          # x m, y m, theta rad
    goal: [12.0, 11.0, 2.0943951]
    controller: bls                 # bls | pid
    duration_s: 20                  # simulated seconds
    dt_s: 0.01                      # control period
    mode: lockstep                  # lockstep | realtime
    seed: 1
    localisation_noise: 0.03        # the paper's 3 %
"""

import os
import signal
import sys
import time

import yaml

from . import paths
from . import protocol as p
from .bus import add_bus_arguments, bus_config, open_bus, open_socketcan
from .commander import Commander
from .errors import OwmrError, UsageError
from .procs import ProcessGroup

DEFAULTS = {
    "name": "run",
    "start": [0.0, 0.0, 0.0],
    "controller": "bls",
    "duration_s": 20.0,
    "dt_s": 0.01,
    "mode": "lockstep",
    "seed": 1,
    "localisation_noise": 0.03,
}
KNOWN = set(DEFAULTS) | {"goal", "plant_args", "firmware_args"}


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "run", help="run a scenario in closed loop: firmware, plant and commander on a CAN bus",
        description="Runs firmware, plant and commander on one CAN bus for a scenario and keeps "
        "the LCM log. Options override the scenario's values.")
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument("--out", default=None, help="output folder (default out/run/NAME-CONTROLLER)")
    parser.add_argument("--controller", choices=sorted(p.CONTROLLERS), default=None)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--noise", type=float, default=None, help="localisation noise fraction")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds")
    parser.add_argument("--mode", choices=("lockstep", "realtime"), default=None)
    parser.add_argument("--plot", action="store_true", help="also write the run's PNG")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    add_bus_arguments(parser)
    parser.set_defaults(func=cmd_run)


def load_scenario(path, **overrides):
    """The scenario as a dict with defaults filled in; UsageError naming any problem."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise UsageError(f"cannot read scenario {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise UsageError(f"scenario {path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise UsageError(f"scenario {path}: expected a mapping of keys, got {type(data).__name__}")
    unknown = sorted(set(data) - KNOWN)
    if unknown:
        raise UsageError(f"scenario {path}: unknown key(s) {', '.join(unknown)}")
    sc = {**DEFAULTS, **data, **{k: v for k, v in overrides.items() if v is not None}}
    if "goal" not in sc:
        raise UsageError(f"scenario {path}: no goal")
    for key in ("start", "goal"):
        v = sc[key]
        if not (isinstance(v, list) and len(v) == 3 and all(isinstance(a, (int, float)) for a in v)):
            raise UsageError(f"scenario {path}: {key} must be [x, y, theta], got {v!r}")
        if any(abs(a) > 300 for a in v[:2]):
            raise UsageError(f"scenario {path}: {key} is outside the protocol's +-300 m")
    if sc["controller"] not in p.CONTROLLERS:
        raise UsageError(f"scenario {path}: controller must be bls or pid, not {sc['controller']!r}")
    if sc["mode"] not in ("lockstep", "realtime"):
        raise UsageError(f"scenario {path}: mode must be lockstep or realtime, not {sc['mode']!r}")
    for key in ("duration_s", "dt_s"):
        if not (isinstance(sc[key], (int, float)) and sc[key] > 0):
            raise UsageError(f"scenario {path}: {key} must be a positive number")
    if not (isinstance(sc["localisation_noise"], (int, float)) and sc["localisation_noise"] >= 0):
        raise UsageError(f"scenario {path}: localisation_noise must be >= 0")
    return sc


def run_scenario(sc, channel, out_dir, quiet=False, bus_args=None):
    """Runs one scenario on ``channel``; returns the LCM log's path.

    The firmware and the plant run as their own processes; this process is
    the commander (owmr.commander, the code behind ``owmr send``): it waits
    for the firmware's heartbeat, starts it, selects the controller, sends
    the setpoint and heartbeats until the plant has run the scenario.
    """
    os.makedirs(out_dir, exist_ok=True)
    log = os.path.join(out_dir, "run.lcmlog")
    if os.path.exists(log):
        os.remove(log)
    dt = float(sc["dt_s"])
    fw = [paths.firmware_bin(), "--channel", channel, "--mode", sc["mode"],
          "--controller", sc["controller"], "--rate", f"{1.0 / dt:g}", "--telemetry-every", "10"]
    if sc["mode"] == "lockstep":
        # A simulated run must not stop because this process was starved for a
        # moment on a loaded machine (the QEMU guest): T_cmd of 3 s instead of
        # 0.5 s. A commander that dies still stops the robot.
        fw += ["--cmd-timeout", "3000"]
    fw += list(sc.get("firmware_args", []))
    plant = [paths.plant_bin(), "--channel", channel, "--mode", sc["mode"], "--dt", f"{dt:g}",
             "--duration", f"{float(sc['duration_s']):g}", "--seed", str(int(sc["seed"])),
             "--noise", f"{float(sc['localisation_noise']):g}",
             "--start", ",".join(f"{v:g}" for v in sc["start"]),
             "--wait", "setpoint", "--wait-timeout", "60", "--lcm-url", "none", "--log", log,
             "-q"] + list(sc.get("plant_args", []))
    for b in (paths.firmware_bin(), paths.plant_bin()):
        if not os.access(b, os.X_OK):
            raise OwmrError(f"{b} is not built: run `make demo` or `make test`, which build it")
    steps = int(round(float(sc["duration_s"]) / dt))
    progress = _Progress(steps, quiet)
    proto = p.Protocol()
    status_id = proto.frame_id(p.FW_STATUS)

    plant_hb = p.heartbeat_id(p.NODE_PLANT)
    seen = {"plant": False}

    def on_frame(msg):
        # In lockstep the firmware sends one FwStatus per control step.
        if msg.arbitration_id == status_id:
            progress.syncs += 1
        elif msg.arbitration_id == plant_hb:
            seen["plant"] = True

    bus = open_bus(bus_args) if bus_args is not None else open_socketcan(channel)
    try:
        # Only what the commander reads reaches this process (kernel filters):
        # the control traffic itself stays between firmware and plant.
        bus.set_filters([{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in
                         (status_id, proto.frame_id(p.TELEM_ERR), p.heartbeat_id(p.NODE_FW), plant_hb)])
        with ProcessGroup(out_dir) as group, Commander(bus, proto, on_frame=on_frame) as cmd:
            group.start("firmware", fw)
            group.start("plant", plant)
            cmd.heartbeat(0.1)
            # Both nodes must be listening before the setpoint goes out: the
            # plant logs the setpoint it sees and starts stepping once the
            # firmware has latched it.
            if not cmd.wait_for(lambda c: c.hb_fw is not None and seen["plant"], 60.0):
                group.check_alive("firmware", "plant")
                raise OwmrError(f"no heartbeat from the firmware and the plant on {channel} within 60 s")
            cmd.start_node()
            cmd.mode(controller=p.CONTROLLERS[sc["controller"]])
            x, y, th = sc["goal"]
            sid = cmd.goto(float(x), float(y), float(th))
            start = time.monotonic()
            last_send = start
            while True:
                if progress.syncs == 0 and time.monotonic() - last_send > 1.0:
                    cmd.goto(float(x), float(y), float(th), setpoint_id=sid)  # not latched yet: again
                    last_send = time.monotonic()
                status = group.wait("plant", 0.0)
                if status is not None:
                    break
                group.check_alive("firmware")
                cmd.poll(0.2)
                progress.show(cmd.telem, time.monotonic() - start)
            progress.close()
            if status != 0:
                raise OwmrError(f"plant exited with status {status}:\n{group.tail('plant')}\n"
                                f"firmware log:\n{group.tail('firmware')}")
    finally:
        bus.shutdown()
    return log


class _Progress:
    """One progress line: steps done (Sync frames seen) and the distance to the target."""

    def __init__(self, steps, quiet):
        self.steps, self.quiet = steps, quiet
        self.syncs = 0
        self.tty = sys.stderr.isatty()
        self.last = -1.0

    def show(self, telem, elapsed):
        if self.quiet or elapsed - self.last < (0.5 if self.tty else 5.0):
            return
        self.last = elapsed
        pct = 100.0 * min(self.syncs, self.steps) / max(self.steps, 1)
        dist = "" if telem is None else f", distance to target {telem['dist']:.3f} m"
        line = f"  step {self.syncs}/{self.steps} ({pct:.0f} %){dist}, {elapsed:.1f} s"
        print(("\r" + line + "\033[K") if self.tty else line, end="" if self.tty else "\n",
              file=sys.stderr, flush=True)

    def close(self):
        if self.tty and not self.quiet and self.last >= 0:
            print(file=sys.stderr)


def cmd_run(args):
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    from .run_planner import cmd_run_map, is_map_scenario

    if is_map_scenario(args.scenario):
        return cmd_run_map(args)  # the planner as the commander (run_planner.py)
    sc = load_scenario(args.scenario, controller=args.controller, seed=args.seed,
                       localisation_noise=args.noise, duration_s=args.duration, mode=args.mode)
    channel = bus_config(args)["channel"]
    out = args.out or os.path.join("out", "run", f"{sc['name']}-{sc['controller']}")
    log = run_scenario(sc, channel, out, quiet=args.quiet, bus_args=args)
    from .lcmlog import read_states
    from .metrics import summary

    states = read_states(log)
    s = summary(states)
    settle = "not settled" if s["settling_time_s"] is None else f"{s['settling_time_s']:.2f} s"
    print(f"{log}: {s['steps']} steps, RMS distance error {s['rms_distance_error_m']:.3f} m, "
          f"settling {settle}, final error {s['final_distance_error_m'] * 1000:.1f} mm / "
          f"{s['final_heading_error_deg']:.2f} deg")
    if args.plot:
        from .plot import plot_runs

        for path in plot_runs([(sc["controller"], states)], os.path.join(out, "run.png")):
            print(path)
    return 0
