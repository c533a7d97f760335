"""``owmr up [SCENARIO]``: the firmware node and the plant, started in the background on the bus.

The bring-up for commanding the robot by hand: it starts owmr-fw and
owmr-world for a point-to-point scenario (default the paper's,
host_sim/scenarios/point_to_point.yaml; only its start pose, step, noise and
model are used, the goal is the user's to send), waits until both
heartbeats are on the bus, prints what it started and the next commands, and
returns. ``owmr send goto`` then drives the robot, ``owmr ps`` shows what
runs, ``owmr down`` stops it.

The processes outlive this command and the terminal (and the
``owmr vcan exec`` call) it ran in: one supervisor, forked from this command,
starts a new session (setsid: its own process group, no controlling
terminal), points its standard streams at up.log and starts the two nodes as
its children through owmr.procs (ProcessGroup: stdout and stderr to
NAME.log, SIGTERM when the supervisor dies). It waits for them and writes
NAME.exit with the status of each that ends, so ``owmr ps`` can tell why a
node is gone; on SIGTERM it stops both. The state (pids, start times, command
lines, the kernel's boot id) is in out/up/state.json (owmr.up_state).

``--mode realtime`` (the default) runs both on the wall clock, the firmware
producing SYNC, as a robot a person commands; ``--mode lockstep`` has the plant
send SYNC and step as soon as the firmware has answered, faster than real
time. The nodes are SocketCAN programs: a real adapter is its SocketCAN
interface (``-c can0``).
"""

import argparse
import json
import os
import signal
import sys
import time

from . import paths, scenario
from . import protocol as p
from .argtypes import finite_float, positive_float
from .bus import add_bus_arguments, bus_config, open_bus
from .commander import Commander
from .errors import OwmrError, UsageError
from .procs import ProcessGroup, firmware_command, plant_command, require_built
from .up_state import (GRACE_S, SUPERVISOR_LOG, State, add_dir_argument, boot_id, default_dir, describe_status,
                       start_ticks)

DEFAULT_SCENARIO = "point_to_point.yaml"
# How long the nodes have to put their heartbeats on the bus (sanitized builds in an emulated
# guest take a few seconds to start).
HEARTBEAT_TIMEOUT_S = 30.0
# How long the plant waits for the firmware's heartbeat before it gives up (owmr-world --wait-timeout).
PLANT_WAIT_S = 60
PLANT_LCM_LOG = "plant.lcmlog"
# How long a node that cannot open the bus has to end with its own message.
NODE_FAIL_S = 2.0
# The supervisor's look at its children.
SUPERVISE_POLL_S = 0.2


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "up", help="start firmware and plant in the background on the bus (then owmr send, ps, down)",
        description="Starts the firmware node and the plant for a point-to-point scenario in the background "
        "on the current bus, waits for their heartbeats and returns; `owmr down` stops them.",
        epilog="examples:\n  owmr up\n  owmr up --controller pid -c vcan0\n"
               "  owmr vcan -- sh -c 'owmr up && owmr send goto 1 0.5 0.3 && owmr down'",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", nargs="?", default=None,
                        help=f"point-to-point scenario YAML (default host_sim/scenarios/{DEFAULT_SCENARIO})")
    parser.add_argument("--controller", choices=sorted(p.CONTROLLERS), default=None,
                        help="the firmware's controller at start (default the scenario's)")
    parser.add_argument("--mode", choices=scenario.MODES, default="realtime",
                        help="realtime: wall clock, the firmware sends SYNC (default); lockstep: the plant "
                             "sends SYNC and steps as fast as the firmware answers")
    parser.add_argument("--noise", type=finite_float, default=None,
                        help="localisation noise fraction (default the scenario's; 0 for exact feedback)")
    parser.add_argument("--timeout", type=positive_float, default=HEARTBEAT_TIMEOUT_S,
                        help=f"wait this long for the heartbeats, s (default {HEARTBEAT_TIMEOUT_S:g})")
    add_dir_argument(parser)
    add_bus_arguments(parser)
    parser.set_defaults(func=cmd_up)


def load_scenario(args):
    path = args.scenario or paths.scenario(DEFAULT_SCENARIO)
    return path, scenario.load(path, kind="point-to-point", controller=args.controller, mode=args.mode,
                               localisation_noise=args.noise)


def node_commands(sc, channel, folder):
    """(name, argv) of the firmware and the plant: owmr run's command lines (owmr.procs), with a
    plant that runs until stopped, starts once the firmware's heartbeat is there, and waits
    for it as long as a slow start may take."""
    return [("firmware", firmware_command(sc, channel)),
            ("plant", plant_command(sc, channel, os.path.join(folder, PLANT_LCM_LOG),
                                    "--steps", "0", "--wait", "fw", "--wait-timeout", str(PLANT_WAIT_S)))]


def check_interface(config):
    """UsageError unless the bus is SocketCAN, the only bus owmr-fw and owmr-world speak."""
    if config["interface"] != "socketcan":
        raise UsageError(f"--interface {config['interface']}: owmr-fw and owmr-world speak SocketCAN only; "
                         "under Linux a PCAN or Kvaser adapter is a SocketCAN interface (its driver, "
                         "peak_usb or kvaser_usb): use -i socketcan -c can0")


def cmd_up(args):
    config = bus_config(args)
    check_interface(config)
    channel = config["channel"]
    path, sc = load_scenario(args)
    require_built(paths.firmware_bin(), paths.world_bin(), make="make demo")
    folder = os.path.abspath(args.dir or default_dir())
    state = State(folder)
    doc = {"boot_id": boot_id(), "started": time.time(), "scenario": os.path.abspath(path), "name": sc["name"],
           "mode": sc["mode"], "controller": sc["controller"], "channel": channel,
           "lcm_log": PLANT_LCM_LOG, "up_pid": os.getpid(), "processes": []}
    claim(state, doc)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # stopped while starting: stop what started
    try:
        commands = node_commands(sc, channel, folder)
        state.remove_files([f"{name}.log" for name, _ in commands] + [SUPERVISOR_LOG, PLANT_LCM_LOG])
        doc["supervisor"], doc["processes"] = start_supervisor(state, commands)
        state.save(doc)
        fw_hb = wait_heartbeats(state, doc, args)
    except BaseException:
        state.stop(doc)
        state.remove()
        raise
    report(doc, folder, fw_hb, explicit_channel=getattr(args, "channel", None) is not None)
    return 0


def claim(state, doc):
    """Writes the new state, or OwmrError if a bring-up runs already; a stale state (its
    processes gone, or from another kernel) is replaced, with a note."""
    while not state.claim(doc):
        old = state.load()
        if old is None:
            continue
        if state.running(old) or (not state.foreign(old) and _starting(old)):
            names = ", ".join(f"{e['name']} pid {e['pid']}" for e in old["processes"]) or "starting"
            raise OwmrError(f"owmr up already runs on {old.get('channel')} ({names}; {state.dir}): "
                            "`owmr ps` shows it, `owmr down` stops it")
        where = "on another kernel (a guest's, or before a reboot)" if state.foreign(old) else "and has ended"
        print(f"note: the last bring-up ran {where}; its state is replaced", file=sys.stderr)
        state.remove()


def _starting(doc):
    """A state claimed by an `owmr up` that is still starting its processes."""
    return not doc["processes"] and doc.get("up_pid") is not None and start_ticks(doc["up_pid"]) is not None


def start_supervisor(state, commands):
    """Forks the supervisor (see the module's text); returns its entry and those of the nodes
    once they run, or OwmrError with the reason one could not start."""
    rfd, wfd = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        os.close(rfd)
        _supervisor(state, commands, wfd)  # never returns
    os.close(wfd)
    try:
        with os.fdopen(rfd) as r:
            answer = r.read()
    except BaseException:  # Ctrl-C or SIGTERM while it starts them: it stops what it started
        os.kill(pid, signal.SIGTERM)
        os.waitpid(pid, 0)
        raise
    try:
        started = json.loads(answer)
    except ValueError:
        started = {"error": f"the supervisor ended without starting the nodes; {state.log_path('up')}:\n"
                            f"{state.tail('up')}"}
    if "error" in started:
        os.waitpid(pid, 0)
        raise OwmrError(started["error"])
    return {"name": "supervisor", "pid": pid, "start_ticks": start_ticks(pid)}, started["processes"]


def _supervisor(state, commands, wfd):
    """The forked supervisor: a session of its own, the nodes as its children, their exit
    statuses written down as they end. Ends with os._exit, never returns into the CLI."""
    status = 1
    try:
        os.setsid()
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        log = os.open(os.path.join(state.dir, SUPERVISOR_LOG), os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        os.dup2(log, 1)
        os.dup2(log, 2)
        sys.stdout = sys.stderr = os.fdopen(log, "w", buffering=1)
        stop = []
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, lambda n, _: stop.append(n))
        with ProcessGroup(state.dir) as group:
            try:
                procs = []
                for name, argv in commands:
                    pid = group.start(name, argv).pid
                    # read at once: a node that has ended already has none, and counts as ended
                    procs.append({"name": name, "pid": pid, "argv": argv, "started": time.time(),
                                  "start_ticks": start_ticks(pid)})
            except OwmrError as exc:
                os.write(wfd, json.dumps({"error": str(exc)}).encode())
                raise
            os.write(wfd, json.dumps({"processes": procs}).encode())
            os.close(wfd)
            started = ", ".join(f"{e['name']} {e['pid']}" for e in procs)
            print(f"supervisor {os.getpid()}: started {started}", flush=True)
            _watch(state, group, stop)
        status = 0
    except BaseException as exc:  # the supervisor's end is in its log, whatever it was
        print(f"supervisor: {exc!r}", file=sys.stderr, flush=True)
    finally:
        os._exit(status)


def _watch(state, group, stop):
    """Waits for the nodes, writing NAME.exit for each that ends, until all have ended or a
    signal asks to stop (then ProcessGroup's close stops the rest, SIGTERM then SIGKILL)."""
    ended = set()
    while len(ended) < len(group.procs) and not stop:
        for name in group.procs:
            if name not in ended:
                st = group.wait(name, 0.0)
                if st is not None:
                    state.write_exit(name, st)
                    print(f"{name} {describe_status(st)}", flush=True)
                    ended.add(name)
        time.sleep(SUPERVISE_POLL_S)
    if stop:
        print(f"supervisor: signal {stop[0]}, stopping", flush=True)
    group.close(grace=GRACE_S)
    for name, (proc, _) in group.procs.items():
        if name not in ended:
            state.write_exit(name, proc.returncode)
            print(f"{name} {describe_status(proc.returncode)}", flush=True)


def wait_heartbeats(state, doc, args):
    """Waits for the firmware's and the plant's heartbeats on the bus while both nodes run;
    returns the firmware's heartbeat values, or OwmrError with the log tail of the node
    that ended or did not answer."""
    fw_id, plant_id = p.heartbeat_id(p.NODE_FW), p.heartbeat_id(p.NODE_PLANT)
    seen = set()
    print(f"waiting for the firmware and plant heartbeats on {doc['channel']} ...", file=sys.stderr, flush=True)
    try:
        bus = open_bus(args)
    except OwmrError:
        # The nodes open the same interface: their own words (no such interface, no
        # SocketCAN) say more than python-can's, once they have had a moment to say them.
        deadline = time.monotonic() + NODE_FAIL_S
        while time.monotonic() < deadline:
            check_nodes(state, doc)
            time.sleep(0.05)
        raise
    with bus:
        bus.set_filters([{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in (fw_id, plant_id)])
        c = Commander(bus, on_frame=lambda m: seen.add(m.arbitration_id))
        deadline = time.monotonic() + args.timeout
        while not (c.hb_fw is not None and plant_id in seen):
            check_nodes(state, doc)
            if time.monotonic() > deadline:
                missing = [n for n, i in (("firmware", fw_id), ("plant", plant_id))
                           if (c.hb_fw is None if i == fw_id else i not in seen)]
                tails = "\n".join(f"{state.log_path(n)}:\n{state.tail(n)}" for n in missing)
                raise OwmrError(f"no heartbeat of the {' and the '.join(missing)} on {doc['channel']} within "
                                f"{args.timeout:g} s; everything stopped\n{tails}")
            c.poll(0.1)
        return c.hb_fw


def check_nodes(state, doc):
    """OwmrError with the exit status and log tail of a node that has ended."""
    for e in doc["processes"]:
        if not state.alive(e):
            time.sleep(SUPERVISE_POLL_S * 2)  # the supervisor's exit file
            st, _ = state.exit_status(e["name"])
            raise OwmrError(f"{e['name']} {describe_status(st)} before its heartbeat was seen on "
                            f"{doc['channel']}; everything stopped; {state.log_path(e['name'])}:\n"
                            f"{state.tail(e['name'])}")


def report(doc, folder, fw_hb, explicit_channel):
    """What runs, where its logs are, and what to type next."""
    rel = os.path.relpath(folder)
    rel = folder if rel.startswith("..") else rel
    print(f"up: {doc['name']} ({doc['mode']}, {doc['controller']}) on {doc['channel']}")
    for e in doc["processes"]:
        print(f"  {e['name']:9s} pid {e['pid']:<7d} {os.path.relpath(e['argv'][0])}  "
              f"log {os.path.join(rel, e['name'] + '.log')}")
    print(f"  plant's LCM log {os.path.join(rel, doc['lcm_log'])}; supervisor pid {doc['supervisor']['pid']}")
    print(f"firmware heartbeat: NMT {_name(p.NmtState, fw_hb['nmt_state'])}, "
          f"node state {_name(p.NodeState, fw_hb['node_state'])}")
    ch = f" -c {doc['channel']}" if explicit_channel else ""
    print("next:")
    for cmd, what in ((f"owmr send goto 1.0 0.5 0.3{ch}", "drive there (NMT start, heartbeat, progress)"),
                      (f"owmr send estop{ch}", "e-stop; `owmr send reset` clears it"),
                      ("owmr ps", "what runs, and its state on the bus"),
                      ("owmr down", "stop it all")):
        print(f"  {cmd:34s} {what}")
    if os.environ.get("OWMR_VCAN") == "guest":
        print("  (from another terminal: `owmr vcan exec [--name SESSION] -- owmr send goto ...`)")


def _name(enum, value):
    try:
        return enum(int(value)).name
    except ValueError:
        return str(value)
