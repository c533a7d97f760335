"""``owmr run SCENARIO.yaml`` for a map scenario: the planner drives the loop.

A scenario with a ``map`` key (host_sim/scenarios/warehouse_*.yaml, format in
docs/fahp-hybrid.md) runs owmr-planner as the commander node, with the
firmware node and the plant, on one CAN bus, in lockstep with
acknowledgements: the plant (``--wait-commander``) starts step k + 1 only
after the planner's CmdAck of Sync k, so a sub-goal decided on the feedback of
step k takes effect in the firmware at step k + 1 however long the planner
thinks (docs/can-protocol.md). The planner ends the run: its last CmdAck has
``finish`` set, the plant then closes its log and exits.

The run's log ``run.lcmlog`` holds the plant's state of every step
(OWMR_PLANT_STATE) and the planner's plans (OWMR_PLAN), merged after the run
from the two logs the processes write themselves (``states.lcmlog``,
``planner.lcmlog``, which also has the sub-goals on OWMR_SUBGOAL). No
multicast is needed. Event times in run.lcmlog are simulated time (step x dt);
a plan made on the feedback of step k follows state k. Two runs with the same
scenario and seed therefore give byte-identical run.lcmlog files.

Keys of the closed-loop run that a map scenario may set beside the planner's
own: name, controller, dt_s (0.01), duration_s (a cap on simulated time,
default 300), seed (1), localisation_noise (default 0 here: the planner
decides on the measured pose), plant_args, firmware_args. mode must be
lockstep.
"""

import math
import os
import sys
import time

import numpy as np
import yaml

from . import paths
from . import protocol as p
from .bus import open_socketcan
from .errors import OwmrError, UsageError
from .procs import ProcessGroup

RUN_DEFAULTS = {"controller": "bls", "dt_s": 0.01, "duration_s": 300.0, "seed": 1,
                "localisation_noise": 0.0, "mode": "lockstep"}
PLANNER_EXIT = {1: "run-time error", 2: "bad argument", 3: "bad scenario or map",
                4: "start or goal invalid", 5: "goal unreachable", 7: "stopped: every candidate blocked",
                8: "timed out", 130: "interrupted", "duration": "duration_s reached first"}


def is_map_scenario(path):
    """True if the scenario at path has a ``map`` key (then run_map_scenario runs it)."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except (OSError, yaml.YAMLError):
        return False  # load_scenario names the problem
    return isinstance(data, dict) and "map" in data


def load_map_scenario(path, **overrides):
    """The scenario dict (raw keys plus run defaults, map path resolved); UsageError on a problem
    found here. The planner itself checks the rest of the file and names any error."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise UsageError(f"cannot read scenario {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise UsageError(f"scenario {path} is not valid YAML: {exc}") from None
    sc = {**RUN_DEFAULTS, **data, **{k: v for k, v in overrides.items() if v is not None}}
    sc.setdefault("name", os.path.splitext(os.path.basename(path))[0])
    sc["path"] = os.path.abspath(path)
    sc["map_yaml"] = os.path.normpath(os.path.join(os.path.dirname(sc["path"]), str(sc["map"])))
    if sc["mode"] != "lockstep":
        raise UsageError(f"scenario {path}: a map scenario runs in lockstep only, not {sc['mode']!r}")
    if sc["controller"] not in p.CONTROLLERS:
        raise UsageError(f"scenario {path}: controller must be bls or pid, not {sc['controller']!r}")
    for key in ("duration_s", "dt_s"):
        if not (isinstance(sc[key], (int, float)) and sc[key] > 0):
            raise UsageError(f"scenario {path}: {key} must be a positive number")
    if not (isinstance(sc["localisation_noise"], (int, float)) and sc["localisation_noise"] >= 0):
        raise UsageError(f"scenario {path}: localisation_noise must be >= 0")
    for key in ("start", "goal"):
        v = sc.get(key)
        if not (isinstance(v, list) and len(v) in (2, 3) and all(isinstance(a, (int, float)) for a in v)):
            raise UsageError(f"scenario {path}: {key} must be [x, y] or [x, y, theta], got {v!r}")
    sc["start"] = [float(a) for a in sc["start"]] + [0.0] * (3 - len(sc["start"]))
    sc["goal"] = [float(a) for a in sc["goal"]] + [0.0] * (3 - len(sc["goal"]))
    return sc


def run_map_scenario(sc, channel, out_dir, quiet=False, wall_timeout=1800.0):
    """Runs a map scenario on ``channel``; returns a dict: log, planner_status, reached, steps,
    plans, replans, subgoals, travel_m, min_clearance_m, final_goal_distance_m, wall_s."""
    for b in (paths.firmware_bin(), paths.plant_bin(), paths.planner_bin()):
        if not os.access(b, os.X_OK):
            raise OwmrError(f"{b} is not built: run `make fahp plant` or `make test`, which build it")
    out_dir = os.path.abspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    states_log = os.path.join(out_dir, "states.lcmlog")
    planner_log = os.path.join(out_dir, "planner.lcmlog")
    run_log = os.path.join(out_dir, "run.lcmlog")
    for f in (states_log, planner_log, run_log):
        if os.path.exists(f):
            os.remove(f)
    dt = float(sc["dt_s"])
    steps = int(round(float(sc["duration_s"]) / dt))
    fw = [paths.firmware_bin(), "--channel", channel, "--mode", "lockstep", "--controller", sc["controller"],
          "--rate", f"{1.0 / dt:g}", "--telemetry-every", "10", "--cmd-timeout", "3000"]
    fw += [str(a) for a in sc.get("firmware_args", [])]
    plant = [paths.plant_bin(), "--channel", channel, "--mode", "lockstep", "--dt", f"{dt:g}",
             "--steps", str(steps), "--seed", str(int(sc["seed"])),
             "--noise", f"{float(sc['localisation_noise']):g}",
             "--start", ",".join(f"{v:g}" for v in sc["start"]),
             "--timeout", "10000", "--wait", "setpoint", "--wait-timeout", "60",
             "--wait-commander", "--commander-timeout", "30000",
             "--lcm-url", "none", "--log", states_log]
    plant += [str(a) for a in sc.get("plant_args", [])]
    planner = [paths.planner_bin(), "--channel", channel, "--scenario", sc["path"], "--lockstep", "--ack",
               "--dt", f"{dt:g}", "--controller", sc["controller"], "--timeout", f"{wall_timeout:g}",
               "--lcm-url", f"file://{planner_log}?mode=w"]
    if any(c in planner_log for c in "?#"):
        raise OwmrError(f"the output folder {out_dir} must not contain '?' or '#' (it becomes an LCM URL)")
    bus = open_socketcan(channel)
    proto = p.Protocol()
    pos_id, fb_id = proto.frame_id(p.POSE_SP_POS), proto.frame_id(p.POSE_FB_POS)
    hb_fw, hb_plant = p.heartbeat_id(p.NODE_FW), p.heartbeat_id(p.NODE_PLANT)
    progress = _Progress(sc["goal"], steps, quiet)
    t0 = time.monotonic()
    try:
        bus.set_filters([{"can_id": i, "can_mask": 0x7FF, "extended": False}
                         for i in (pos_id, fb_id, hb_fw, hb_plant)])
        with ProcessGroup(out_dir) as group:
            group.start("firmware", fw)
            group.start("plant", plant)
            seen = set()
            deadline = time.monotonic() + 60.0
            while seen != {hb_fw, hb_plant}:
                if time.monotonic() > deadline:
                    group.check_alive("firmware", "plant")
                    raise OwmrError(f"no heartbeat from the firmware and the plant on {channel} within 60 s")
                group.check_alive("firmware", "plant")
                msg = bus.recv(0.2)
                if msg is not None and msg.arbitration_id in (hb_fw, hb_plant):
                    seen.add(msg.arbitration_id)
            group.start("planner", planner)
            planner_status = plant_status = None
            out_of_time = False
            while planner_status is None or plant_status is None:
                if planner_status is None:
                    planner_status = group.wait("planner", 0.0)
                if plant_status is None:
                    plant_status = group.wait("plant", 0.0)
                if plant_status is not None and planner_status is None:
                    # The plant ran out of steps (duration_s) or failed: the planner is done too.
                    group.procs["planner"][0].terminate()
                    planner_status = group.wait("planner", 10.0)
                    out_of_time = plant_status == 0
                if planner_status is not None and plant_status is None:
                    plant_status = group.wait("plant", 10.0)  # its finish ack ends the plant
                    if plant_status is None:
                        raise OwmrError(f"the planner exited ({planner_status}) but the plant did not stop:\n"
                                        f"{group.tail('plant')}")
                    break
                group.check_alive("firmware")
                end = time.monotonic() + 0.2
                while time.monotonic() < end:
                    msg = bus.recv(0.05)
                    if msg is not None:
                        progress.frame(msg, pos_id, fb_id)
                progress.show(time.monotonic() - t0)
            progress.close()
            if plant_status != 0:
                raise OwmrError(f"plant exited with status {plant_status}:\n{group.tail('plant')}\n"
                                f"planner log:\n{group.tail('planner')}\nfirmware log:\n{group.tail('firmware')}")
            if out_of_time:
                planner_status = "duration"
            elif planner_status not in (0, 5, 7):
                raise OwmrError(f"planner exited with status {planner_status} "
                                f"({PLANNER_EXIT.get(planner_status, 'error')}):\n{group.tail('planner')}")
    finally:
        bus.shutdown()
    wall = time.monotonic() - t0
    merge_logs(states_log, planner_log, run_log, dt)
    res = summarise(run_log, sc)
    res.update(log=run_log, planner_status=planner_status, wall_s=wall,
               subgoals=_count_subgoals(planner_log))
    res["reached"] = planner_status == 0
    return res


def merge_logs(states_log, planner_log, out, dt):
    """Writes out: every state of states_log and every OWMR_PLAN of planner_log, with event
    times in simulated microseconds. A plan made for simulated time t (= the number of Syncs
    the planner had seen x dt, so t = (k + 1) dt on the feedback of step k) goes before the
    state of step round(t / dt)."""
    import lcm

    from .lcm_types import PLAN_CHANNEL, STATE_CHANNEL, plan_t, plant_state_t

    states = [ev.data for ev in lcm.EventLog(states_log, "r") if ev.channel == STATE_CHANNEL]
    plans = []
    if os.path.exists(planner_log):
        plans = [ev.data for ev in lcm.EventLog(planner_log, "r") if ev.channel == PLAN_CHANNEL]
    plan_step = [int(round(plan_t.decode(d).t / dt)) for d in plans]
    log = lcm.EventLog(out, "w", overwrite=True)
    try:
        j = 0
        for d in states:
            step = plant_state_t.decode(d).step
            while j < len(plans) and plan_step[j] <= step:
                log.write_event(int(round(step * dt * 1e6)), PLAN_CHANNEL, plans[j])
                j += 1
            log.write_event(int(round(step * dt * 1e6)), STATE_CHANNEL, d)
        last = plant_state_t.decode(states[-1]).step + 1 if states else 0
        for d in plans[j:]:
            log.write_event(int(round(last * dt * 1e6)), PLAN_CHANNEL, d)
    finally:
        log.close()


def _count_subgoals(planner_log):
    import lcm

    if not os.path.exists(planner_log):
        return 0
    return sum(1 for ev in lcm.EventLog(planner_log, "r") if ev.channel == "OWMR_SUBGOAL")


def clearance_field(map_yaml):
    """(distance function (x, y) -> m to the nearest occupied map cell's edge) from the map."""
    from scipy.ndimage import distance_transform_edt

    from .plan import GridPlanner

    blocked, res, origin = GridPlanner().load_map(map_yaml)
    dist = distance_transform_edt(~blocked) * res - 0.5 * res  # cell centre -> cell edge
    h, w = blocked.shape

    def at(x, y):
        c = np.clip(np.floor((np.asarray(x) - origin[0]) / res).astype(int), 0, w - 1)
        r = np.clip(np.floor((np.asarray(y) - origin[1]) / res).astype(int), 0, h - 1)
        return dist[r, c]

    return at, blocked, res, origin


def obstacle_distance(obs, x, y, t):
    """Distance from (x, y) at times t to a scenario obstacle (inf while it is not there)."""
    appear, vanish = float(obs.get("appear", 0.0)), float(obs.get("vanish", math.inf))
    vx, vy = (obs.get("velocity") or [0.0, 0.0])[:2]
    cx = obs["center"][0] + vx * np.maximum(t - appear, 0.0)
    cy = obs["center"][1] + vy * np.maximum(t - appear, 0.0)
    if obs.get("shape") == "rect":
        hx, hy = obs["size"][0] / 2.0, obs["size"][1] / 2.0
        d = np.hypot(np.maximum(np.abs(x - cx) - hx, 0.0), np.maximum(np.abs(y - cy) - hy, 0.0))
    else:
        d = np.hypot(x - cx, y - cy) - float(obs.get("radius", 0.0))
    return np.where((t >= appear) & (t < vanish), d, np.inf)


def summarise(run_log, sc):
    """Figures of a map run from its log: steps, travel, plans, replans, clearance, goal distance."""
    from .lcmlog import read_plans, read_states

    s = read_states(run_log)
    plans = read_plans(run_log)
    x, y, t = s["x"], s["y"], s["t"]
    out = {"steps": int(len(t)), "plans": len(plans), "replans": max(len(plans) - 1, 0),
           "travel_m": float(np.sum(np.hypot(np.diff(x), np.diff(y)))) if len(x) > 1 else 0.0,
           "final_goal_distance_m": float(math.hypot(x[-1] - sc["goal"][0], y[-1] - sc["goal"][1]))
           if len(x) else math.nan, "simulated_s": float(t[-1]) if len(t) else 0.0}
    if len(x):
        at = clearance_field(sc["map_yaml"])[0]
        d = at(x, y)
        for obs in sc.get("obstacles") or []:
            d = np.minimum(d, obstacle_distance(obs, x, y, t))
        out["min_clearance_m"] = float(np.min(d))
    else:
        out["min_clearance_m"] = math.nan
    return out


class _Progress:
    """One progress line: sub-goals sent, distance of the measured pose to the goal."""

    def __init__(self, goal, steps, quiet):
        self.goal, self.steps, self.quiet = goal, steps, quiet
        self.subgoals, self.last_sp, self.dist, self.poses = 0, None, None, 0
        self.tty = sys.stderr.isatty()
        self.last = -1.0

    def frame(self, msg, sp_id, fb_id):
        d = bytes(msg.data)
        if msg.arbitration_id not in (sp_id, fb_id) or len(d) < 6:
            return
        v = int.from_bytes(d[:5], "little")
        x, y = _s20(v & 0xFFFFF) * 0.001, _s20(v >> 20) * 0.001
        if msg.arbitration_id == sp_id:
            if d[5] != self.last_sp:
                self.last_sp = d[5]
                self.subgoals += 1
        else:
            self.poses += 1
            self.dist = math.hypot(x - self.goal[0], y - self.goal[1])

    def show(self, elapsed):
        if self.quiet or elapsed - self.last < (0.5 if self.tty else 5.0):
            return
        self.last = elapsed
        dist = "" if self.dist is None else f", {self.dist:.2f} m to the goal"
        line = f"  {self.subgoals} sub-goals sent, {self.poses} poses{dist}, {elapsed:.1f} s"
        print(("\r" + line + "\033[K") if self.tty else line, end="" if self.tty else "\n",
              file=sys.stderr, flush=True)

    def close(self):
        if self.tty and not self.quiet and self.last >= 0:
            print(file=sys.stderr)


def _s20(v):
    return v - (1 << 20) if v & (1 << 19) else v


def cmd_run_map(args):
    """The ``owmr run`` command for a map scenario (called by run.cmd_run)."""
    from .bus import bus_config

    sc = load_map_scenario(args.scenario, controller=args.controller, seed=args.seed,
                           localisation_noise=args.noise, duration_s=args.duration, mode=args.mode)
    channel = bus_config(args)["channel"]
    out = args.out or os.path.join("out", "run", f"{sc['name']}-{sc['controller']}")
    r = run_map_scenario(sc, channel, out, quiet=args.quiet)
    status = "goal reached" if r["reached"] else \
        f"goal NOT reached (planner: {PLANNER_EXIT.get(r['planner_status'], r['planner_status'])})"
    print(f"{r['log']}: {status}, {r['steps']} steps ({r['simulated_s']:.2f} s simulated, {r['wall_s']:.1f} s wall), "
          f"travel {r['travel_m']:.2f} m, {r['plans']} plans ({r['replans']} replans), {r['subgoals']} sub-goals, "
          f"min clearance {r['min_clearance_m']:.3f} m (robot radius {float(sc.get('robot_radius', 0)):.3f} m), "
          f"final distance to goal {r['final_goal_distance_m']:.3f} m")
    if args.plot:
        from .lcmlog import read_states
        from .plot import plot_runs

        for path in plot_runs([(sc["controller"], read_states(r["log"]))], os.path.join(out, "run.png"),
                              title=sc["name"], map_yaml=sc["map_yaml"]):
            print(path)
    return 0 if r["reached"] else 1
