"""``owmr ps``: what ``owmr up`` started, whether it still runs, and the firmware's state on the bus.

One line per process (pid, alive, uptime, program); a process that has ended
shows its exit status and the tail of its log. Then, while the firmware runs,
what it says on the bus over a fraction of a second: the NMT state of its
heartbeat and, from FwStatus, its node state, controller, faults (by name)
and whether it holds a setpoint. It only listens: it sends nothing, so it
never becomes the robot's commander.
"""

import os
import time

from . import protocol as p
from .up_state import State, add_dir_argument, default_dir, describe_status

# How long ps listens: three heartbeat periods, many FwStatus ones.
LISTEN_S = 0.3
# ... and at most this long for a heartbeat it has not seen yet.
LISTEN_MAX_S = 1.0


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "ps", help="show what `owmr up` started and its state on the bus (NMT state, faults)",
        description=__doc__.split("\n\n")[1])
    add_dir_argument(parser)
    parser.set_defaults(func=cmd_ps)


def _uptime(seconds):
    m, s = divmod(int(seconds), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def process_lines(state, doc, now=None):
    """The table of the processes: a header, one row each, the log tail under an ended one."""
    now = time.time() if now is None else now
    foreign = state.foreign(doc)
    rows = [f"{'PROCESS':10s} {'PID':>7s}  {'ALIVE':5s}  {'UPTIME':>8s}  PROGRAM"]
    for e in doc["processes"]:
        alive = not foreign and state.alive(e)
        up = _uptime(now - e["started"]) if alive else "-"
        shown = "?" if foreign else "yes" if alive else "no"
        rows.append(f"{e['name']:10s} {e['pid']:>7d}  {shown:5s}  {up:>8s}  {os.path.basename(e['argv'][0])}")
        if not alive and not foreign:
            status, t = state.exit_status(e["name"])
            when = f" at {time.strftime('%H:%M:%S', time.localtime(t))}" if t else ""
            rows.append(f"{'':10s} {describe_status(status)}{when}; {state.log_path(e['name'])}:")
            rows += [f"{'':12s}| {line}" for line in state.tail(e["name"], 5).splitlines()]
    return rows


def _name(enum, value):
    try:
        return enum(int(value)).name
    except ValueError:
        return str(value)


def _controller(value):
    return next((k.upper() for k, v in p.CONTROLLERS.items() if v == int(value)), str(value))


def bus_line(channel, hb, status):
    """The firmware's state as its heartbeat (hb) and FwStatus (status) give it."""
    if hb is None and status is None:
        return f"bus {channel}: no firmware heartbeat or FwStatus within {LISTEN_MAX_S:g} s"
    parts = [f"NMT {_name(p.NmtState, hb['nmt_state'])}" if hb is not None else "no heartbeat"]
    if status is None:
        parts.append("no FwStatus")
    else:
        faults = [n for b, n in p.FAULT_NAMES.items() if int(status["faults"]) & b]
        parts += [f"node state {_name(p.NodeState, status['node_state'])}",
                  f"controller {_controller(status['controller'])}",
                  f"faults {','.join(faults) or 'none'}",
                  "setpoint held" if status["setpoint_valid"] else "no setpoint"]
    return f"bus {channel}: " + ", ".join(parts)


def listen(channel):
    """The firmware's heartbeat and FwStatus values heard on channel: at least LISTEN_S, until
    both are in or LISTEN_MAX_S."""
    from .bus import open_socketcan  # python-can: only when there is a firmware to listen to
    from .commander import Commander

    proto = p.Protocol()
    bus = open_socketcan(channel)
    try:
        bus.set_filters([{"can_id": i, "can_mask": 0x7FF, "extended": False}
                         for i in (p.heartbeat_id(p.NODE_FW), proto.frame_id(p.FW_STATUS))])
        c = Commander(bus, proto)
        c.poll(LISTEN_S)
        c.wait_for(lambda c: c.hb_fw is not None and c.status is not None, LISTEN_MAX_S - LISTEN_S)
        return c.hb_fw, c.status
    finally:
        bus.shutdown()


def cmd_ps(args):
    state = State(args.dir or default_dir())
    doc = state.load()
    if doc is None:
        print(f"nothing is up ({state.dir} holds no bring-up; `owmr up` starts one)")
        return 0
    since = time.strftime("%H:%M:%S", time.localtime(doc["started"]))
    print(f"up: {doc['name']} ({doc['mode']}, {doc['controller']}) on {doc['channel']} since {since}; {state.dir}")
    if state.foreign(doc):
        print("it runs on another kernel (a bus session's guest, or before a reboot): its processes are not "
              "visible here; ask there: `owmr vcan exec -- owmr ps`")
    for line in process_lines(state, doc):
        print(line)
    fw = next((e for e in doc["processes"] if e["name"] == "firmware"), None)
    if fw is not None and not state.foreign(doc) and state.alive(fw):
        print(bus_line(doc["channel"], *listen(doc["channel"])))
    return 0
