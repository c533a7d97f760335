"""``owmr run SCENARIO.yaml``: one closed-loop run on a CAN bus.

Starts the firmware node and the plant on one bus, acts as the commander
(the code of ``owmr send goto``), runs the scenario, keeps the run's LCM log,
and stops everything on completion, on failure or on Ctrl-C. Every child
dies with this process, so nothing is left behind.

A point-to-point scenario is YAML (keys and defaults: owmr.scenario)::

    name: point-to-point
    start: [0.0, 0.0, 0.0]          # x m, y m, theta rad
    goal: [12.0, 11.0, 2.0943951]
    controller: bls                 # bls | pid
    duration_s: 20                  # simulated seconds
    dt_s: 0.01                      # control period
    mode: lockstep                  # lockstep | realtime
    seed: 1
    localisation_noise: 0.03        # the paper's 3 %

A scenario with a ``reference`` key (``circle`` or ``random_target``,
owmr.reference) has no goal: on every SYNC k, once the firmware has answered
it, the commander sends the reference of step k + 1, VelFf (its velocity)
then the pose setpoint, before its CmdAck of SYNC k, with an acknowledgement window of 1, so the firmware
steps on the reference of each step and the plant logs it as that step's
``setpoint`` (docs/controller.md "Moving references"). The run's
summary.json and the printed line give the RMS tracking error.

A scenario with a ``map`` key runs with the planner as the commander
(run_planner.py).
"""

import json

import os
import signal
import sys
import time

from . import gateway, paths
from . import protocol as p
from . import reference, scenario
from .argtypes import finite_float
from .bus import add_bus_arguments, bus_config, open_bus, open_socketcan
from .commander import Commander
from .errors import OwmrError, UsageError
from .procs import FIRMWARES, ProcessGroup, firmware_command, plant_command, require_built, require_firmware
from .progress import Progress

# For scenarios built in code: {**DEFAULTS, "goal": [x, y, theta], ...}.
DEFAULTS = scenario.POINT_TO_POINT_DEFAULTS
# Lockstep: SYNCs the plant may run ahead of this commander's acknowledgements
# (keeps the run fast while a Python commander is scheduled late), and how
# long it waits for one before ending the run with an error.
ACK_WINDOW = 10
COMMANDER_TIMEOUT_MS = 30000
# Lockstep with the firmware on an emulated MCU: how long the plant waits for a step's
# wheel commands before it counts them missing (owmr-world --timeout).
PIL_STEP_TIMEOUT_MS = 10000


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "run", help="run a scenario in closed loop: firmware, plant and commander on a CAN bus",
        description="Runs firmware, plant and commander on one CAN bus for a scenario and keeps "
        "the LCM log. Options override the scenario's values.")
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument("--out", default=None, help="output folder (default out/run/NAME-CONTROLLER)")
    parser.add_argument("--controller", choices=sorted(p.CONTROLLERS), default=None)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--noise", type=finite_float, default=None, help="localisation noise fraction")
    parser.add_argument("--duration", type=finite_float, default=None, help="simulated seconds")
    parser.add_argument("--mode", choices=scenario.MODES, default=None)
    parser.add_argument("--method", choices=("hybrid", "fahp", "astar"), default=None,
                        help="map scenarios: the planners' method instead of the scenario's (astar: "
                             "the A* path follower, the paper's comparison)")
    parser.add_argument("--scale", type=int, default=None,
                        help="map scenarios: the A* downscaling factor instead of the scenario's (1: full resolution)")
    parser.add_argument("--transport", choices=("bus", "sil"), default="bus",
                        help="bus: the processes on a CAN bus (default); sil: one process with an in-memory "
                             "bus, the same log bytes, for sweeps (one-robot lockstep scenarios; run_sil.py)")
    parser.add_argument("--firmware", choices=FIRMWARES, default="posix",
                        help="posix: the firmware node as a Linux process (default); pil: the board image on "
                             "an emulated STM32F405 joined to the bus (processor-in-the-loop, docs/pil.md)")
    parser.add_argument("--inject", metavar="SPEC", default=None,
                        help="faults between the firmware and the rest, e.g. loss=0.2,dup=0.01,seed=3: the firmware "
                             "on its own bus behind the fault-injecting gateway (docs/faults.md)")
    parser.add_argument("--fw-channel", metavar="IFACE", default=None,
                        help="with --inject: the firmware's bus (default the second of $OWMR_CAN_CHANNELS)")
    parser.add_argument("--plot", action="store_true", help="also write the run's pictures (PNG; GIF for maps)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    add_bus_arguments(parser)
    parser.set_defaults(func=cmd_run)


def references(sc):
    """The reference poses and velocities of every step the plant runs and of the step after
    the last (owmr.reference), or (None, None) for a point-to-point scenario."""
    ref = reference.from_scenario(sc)
    if ref is None:
        return None, None
    n = scenario.steps(sc) + 1
    return ref.poses(n), ref.velocities(n)


def send_start(cmd, sc, ref_pose, ref_vel):
    """What the commander sends before the first SYNC, once it hears the firmware and the
    plant: the controller, the scenario's gains (one ConfigCmd each, in order; the firmware
    takes them only in PRE-OPERATIONAL or STOPPED), NMT start, then the setpoint (a
    reference's step 0, its feed-forward first; taken only in OPERATIONAL). Returns the
    setpoint (x, y, theta) and its id."""
    cmd.mode(controller=p.CONTROLLERS[sc["controller"]])
    for name, value in sc.get("gains", {}).items():
        cmd.config(p.ConfigParam[name.upper()], value)
    cmd.start_node()
    if ref_pose is not None:
        # Step 0's reference, the feed-forward first: the plant starts stepping on the
        # setpoint, so both are in the firmware before SYNC 0.
        x, y, th = ref_pose[0]
        cmd.vel_ff(*(float(v) for v in ref_vel[0]))
    else:
        x, y, th = sc["goal"]
    pose = (float(x), float(y), float(th))
    return pose, cmd.goto(*pose)


def answer_sync(cmd, k, counter, hb_steps, ref_pose=None, ref_vel=None):
    """The lockstep commander's answer to the k-th SYNC (from 0), whose counter is counter:
    HbCmd every hb_steps SYNCs, a reference's VelFf and setpoint of step k + 1, then CmdAck,
    so all of them reach the firmware before a SYNC the window holds back. The SIL replays
    these frames (run_sil.py)."""
    if k % hb_steps == 0:
        cmd.send_heartbeat()
    if ref_pose is not None:
        j = min(k + 1, len(ref_pose) - 1)
        cmd.track(ref_pose[j], ref_vel[j])
    cmd.ack(counter)


def heartbeat_steps(sc):
    """SYNCs between two lockstep heartbeats of the commander: the DBC's HbCmd cycle."""
    return max(1, round(p.GEN_CYCLE_MS[p.HB_CMD] * 1e-3 / float(sc["dt_s"])))


def ack_window(sc):
    """The plant's --ack-window for this commander: 1 for a streamed reference (the setpoint
    of step k + 1 must reach the firmware before SYNC k + 1, and the plant sends that SYNC
    only after the ack of step k), else ACK_WINDOW."""
    return 1 if scenario.is_reference(sc) else ACK_WINDOW


def run_scenario(sc, channel, out_dir, quiet=False, bus_args=None, firmware="posix", inject=None, fw_channel=None):
    """Runs one scenario on ``channel``; returns the LCM log's path.

    The firmware and the plant run as their own processes; this process is
    the commander (owmr.commander, the code behind ``owmr send``): it waits
    for the firmware's heartbeat, starts it, selects the controller, sends
    the setpoint and heartbeats until the plant has run the scenario.
    FIRMWARE is "posix" (owmr-fw) or "pil" (the board image on an emulated
    MCU, owmr.pil). With INJECT (a SPEC) the firmware runs on fw_channel behind
    the fault-injecting gateway (owmr.gateway).
    """
    sc = scenario.from_dict(sc, "scenario")
    ref_pose, ref_vel = references(sc)
    require_firmware(firmware)
    require_built(paths.world_bin(), make="make demo")
    os.makedirs(out_dir, exist_ok=True)
    log = os.path.join(out_dir, "run.lcmlog")
    if os.path.exists(log):
        os.remove(log)
    fw = firmware_command(sc, channel if inject is None else fw_channel, firmware, os.path.join(out_dir, "pil"))
    if firmware == "pil":
        from .pil import sha256

        elf = paths.firmware_slcan_elf()
        print(f"firmware: {os.path.relpath(elf)} on an emulated STM32F405, sha256 {sha256(elf)}", flush=True)
    lockstep = sc["mode"] == "lockstep"
    # In lockstep this commander acknowledges every SYNC and heartbeats in
    # simulated time; the plant runs at most ACK_WINDOW SYNCs ahead of the
    # acknowledgements, so no wait of the run depends on the wall clock
    # (docs/lockstep.md).
    window = ack_window(sc)
    plant = plant_command(sc, channel, log, "-q",
                          *(("--wait-commander", "--ack-window", str(window),
                             "--commander-timeout", str(COMMANDER_TIMEOUT_MS)) if lockstep else ()),
                          # an emulated MCU answers a step more slowly than a Linux process
                          *(("--timeout", str(PIL_STEP_TIMEOUT_MS)) if lockstep and firmware == "pil" else ()))
    if inject is not None and lockstep:
        plant += gateway.plant_arguments(sc)
    syncs = 0
    proto = p.Protocol()
    status_id = proto.frame_id(p.FW_STATUS)
    hb_steps = heartbeat_steps(sc)

    plant_hb = p.heartbeat_id(p.NODE_PLANT)
    seen = {"plant": False}
    commander = None

    # A streamed reference is answered once the firmware has answered: its last WheelCmd of
    # SYNC k says it has taken SYNC k off its socket, so the setpoint of step k + 1 cannot
    # reach it before that SYNC. (Answered on the SYNC itself, the VelFf of step k + 1 once
    # overtook SYNC k at the firmware: the guest's kernel hands one frame to its sockets
    # one after another, and another CPU runs the commander meanwhile.)
    answer_id = proto.frame_id(p.WHEEL_CMD[-1])
    pending = None  # (k, counter) of the SYNC whose answer waits for the firmware's

    def on_frame(msg):
        nonlocal syncs, pending
        if msg.arbitration_id == p.SYNC_ID and lockstep and len(msg.data) == 1:
            if ref_pose is None:
                answer_sync(commander, syncs, msg.data[0], hb_steps)
            else:
                pending = (syncs, msg.data[0])
            syncs += 1
        elif msg.arbitration_id == answer_id and pending is not None:
            if proto.decode(answer_id, msg.data)[1]["sync_counter"] == pending[1]:
                answer_sync(commander, pending[0], pending[1], hb_steps, ref_pose, ref_vel)
                pending = None
        elif msg.arbitration_id == status_id and not lockstep:
            syncs += 1
        elif msg.arbitration_id == plant_hb:
            seen["plant"] = True

    bus = open_bus(bus_args) if bus_args is not None else open_socketcan(channel)
    try:
        # Only what the commander reads reaches this process (kernel filters):
        # the control traffic itself stays between firmware and plant.
        bus.set_filters([{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in
                         (p.SYNC_ID if lockstep else status_id, proto.frame_id(p.TELEM_ERR),
                          p.heartbeat_id(p.NODE_FW), plant_hb) + ((answer_id,) if ref_pose is not None else ())])
        with ProcessGroup(out_dir) as group, Commander(bus, proto, on_frame=on_frame) as cmd, \
                Progress(scenario.steps(sc), quiet=quiet) as progress:
            commander = cmd
            if inject is not None:
                group.start("gateway", gateway.command(inject, fw_channel, channel, out_dir))
            group.start("firmware", fw)
            group.start("plant", plant)
            cmd.heartbeat(0.1)
            # Both nodes must be listening before the setpoint goes out: the
            # plant logs the setpoint it sees and starts stepping once the
            # firmware has latched it.
            group.wait_until(lambda: cmd.hb_fw is not None and seen["plant"], lambda: cmd.poll(0.05), 60.0,
                             f"heartbeat from the firmware and the plant on {channel}")
            (x, y, th), sid = send_start(cmd, sc, ref_pose, ref_vel)
            start = time.monotonic()
            last_send = start
            while True:
                if syncs == 0 and time.monotonic() - last_send > 1.0:
                    if ref_pose is not None:
                        cmd.vel_ff(*(float(v) for v in ref_vel[0]))
                    cmd.goto(float(x), float(y), float(th), setpoint_id=sid)  # not latched yet: again
                    last_send = time.monotonic()
                status = group.wait("plant", 0.0)
                if status is not None:
                    break
                group.check_alive("firmware", *(("gateway",) if inject is not None else ()))
                cmd.poll(0.2)
                dist = None if cmd.telem is None else f"distance to target {cmd.telem['dist']:.3f} m"
                progress.update(syncs, dist)
            progress.close()
            if status != 0:
                raise group.failure("plant", status, "firmware", *(("gateway",) if inject is not None else ()))
            if inject is not None and group.terminate("gateway") != 0:
                raise group.failure("gateway", group.wait("gateway", 0.0), why="after SIGTERM")
    finally:
        bus.shutdown()
    return log


def cmd_run(args):
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    sc = scenario.load(args.scenario, controller=args.controller, seed=args.seed,
                       localisation_noise=args.noise, duration_s=args.duration, mode=args.mode)
    if args.firmware == "pil" and (scenario.is_map(sc) or args.transport == "sil"):
        raise UsageError(f"{args.scenario}: --firmware pil runs a one-robot scenario without a map on the bus "
                         "(one emulated MCU; docs/pil.md)")
    if scenario.is_map(sc):
        if args.transport == "sil":
            raise UsageError(f"{args.scenario}: --transport sil runs one-robot scenarios without a map; "
                             "a map scenario (the planner as the commander) runs on the bus")
        from .run_planner import cmd_run_map

        return cmd_run_map(args, sc)  # the planner as the commander
    if args.inject is not None and (scenario.is_map(sc) or args.transport == "sil" or args.firmware == "pil"):
        raise UsageError(f"{args.scenario}: --inject runs a one-robot scenario without a map, the posix firmware "
                         "on the bus (docs/faults.md)")
    if args.method is not None or args.scale is not None:
        raise UsageError(f"{args.scenario}: --method and --scale are for map scenarios (a planner drives them)")
    out = args.out or os.path.join("out", "run", f"{sc['name']}-{sc['controller']}")
    fw_channel = None
    if args.inject is not None:
        account = gateway.check_spec(args.inject)
        fw_channel = gateway.firmware_channel(args.fw_channel, bus_config(args)["channel"])
        print(f"faults: {account}", flush=True)
    if args.transport == "sil":
        from .run_sil import run_scenario_sil

        log = run_scenario_sil(sc, out)
    else:
        log = run_scenario(sc, bus_config(args)["channel"], out, quiet=args.quiet, bus_args=args,
                           firmware=args.firmware, inject=args.inject, fw_channel=fw_channel)
    from .lcmlog import read_states
    from .metrics import summary, tracking_summary

    states = read_states(log)
    refused = int(states["fw_rejected"].max()) if len(states["t"]) else 0
    if sc.get("gains") and refused:
        raise OwmrError(f"{log}: the firmware rejected {refused} frame(s): a gain it refuses (docs/firmware-node.md, "
                        "ConfigCmd parameters), so the run used the old one")
    if scenario.is_reference(sc):
        s = tracking_summary(states)
        doc = {"scenario": os.path.relpath(args.scenario), "reference": sc["reference"],
               sc["reference"]: sc[sc["reference"]], "controller": sc["controller"], "seed": sc["seed"],
               "localisation_noise": sc["localisation_noise"], "log": os.path.basename(log), **s}
        with open(os.path.join(out, "summary.json"), "w") as f:
            json.dump(doc, f, indent=2)
        print(f"{log}: {s['steps']} steps, RMS tracking error {s['rms_tracking_error_m']:.4f} m, "
              f"max {s['max_tracking_error_m']:.3f} m")
    else:
        s = summary(states)
        settle = "not settled" if s["settling_time_s"] is None else f"{s['settling_time_s']:.2f} s"
        print(f"{log}: {s['steps']} steps, RMS distance error {s['rms_distance_error_m']:.3f} m, "
              f"settling {settle}, final error {s['final_distance_error_m'] * 1000:.1f} mm / "
              f"{s['final_heading_error_deg']:.2f} deg")
    if args.inject is not None:
        from .lcmlog import read_gateway

        records = read_gateway(os.path.join(out, gateway.LOG_NAME))
        if not records or not records[-1]["final"]:
            raise OwmrError(f"{os.path.join(out, gateway.LOG_NAME)}: the gateway wrote no final record")
        missing = int(states["cmd_missing"][-1]) if len(states["t"]) else 0
        for line in gateway.summary(records[-1]) + [f"plant: {missing} steps missed wheel commands (cmd_missing)"]:
            print(line)
    if args.plot:
        from .plot import plot_runs

        for path in plot_runs([(sc["controller"], states)], os.path.join(out, "run.png")):
            print(path)
    return 0
