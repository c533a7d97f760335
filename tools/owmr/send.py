"""``owmr send``: command the firmware over CAN.

    owmr send goto X Y THETA   setpoint, then heartbeat and progress until reached
    owmr send estop            e-stop (latched until reset)
    owmr send reset            clear a latched e-stop or fault (back to PRE-OPERATIONAL)
    owmr send mode bls|pid     select the controller
    owmr send start|stop       NMT start (OPERATIONAL) or stop

``goto`` keeps the commander heartbeat going while it runs. Ctrl-C (or the
end of the command) stops the heartbeat, and the firmware's commander
watchdog stops the robot: a dead-man's handle.
"""

import math
import signal
import sys
import time

from . import protocol as p
from .argtypes import finite_float, positive_float
from .bus import add_bus_arguments, open_bus
from .commander import Commander
from .errors import OwmrError
from .progress import Progress


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "send", help="send commands to the firmware (goto, estop, reset, mode, start, stop)",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True

    g = sub.add_parser("goto", help="drive to a pose and show progress until it is reached")
    g.add_argument("x", type=finite_float, help="target x, m (world frame)")
    g.add_argument("y", type=finite_float, help="target y, m")
    g.add_argument("theta", type=finite_float, help="target heading, rad")
    g.add_argument("--controller", choices=sorted(p.CONTROLLERS), default=None,
                   help="select BLS or PID first (default: keep the current one)")
    g.add_argument("--timeout", type=positive_float, default=60.0,
                   help="give up after this many seconds, exit 1 (default 60)")
    g.add_argument("--tolerance", type=positive_float, default=0.02,
                   help="distance that counts as reached, m (default 0.02)")
    g.add_argument("--tolerance-deg", type=positive_float, default=1.0,
                   help="heading error that counts as reached, degrees (default 1)")
    g.add_argument("--keep", action="store_true",
                   help="keep heartbeating after the target is reached, until Ctrl-C or SIGTERM")
    g.add_argument("--heartbeat-ms", type=positive_float, default=float(p.GEN_CYCLE_MS[p.HB_CMD]),
                   help=f"commander heartbeat period (default {p.GEN_CYCLE_MS[p.HB_CMD]} ms, the DBC's)")
    g.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    add_bus_arguments(g)
    g.set_defaults(func=cmd_goto)

    for name, helptext in (("estop", "e-stop: wheels to 0 at once, latched until reset"),
                           ("reset", "clear a latched e-stop or fault: the firmware goes to "
                                     "PRE-OPERATIONAL; `start` or `goto` drives again"),
                           ("start", "NMT start: the firmware goes OPERATIONAL"),
                           ("stop", "NMT stop: the firmware goes STOPPED")):
        s = sub.add_parser(name, help=helptext)
        add_bus_arguments(s)
        s.set_defaults(func=cmd_simple)

    m = sub.add_parser("mode", help="select the controller")
    m.add_argument("controller", choices=sorted(p.CONTROLLERS))
    add_bus_arguments(m)
    m.set_defaults(func=cmd_simple)


def cmd_simple(args):
    with open_bus(args) as bus:
        c = Commander(bus)
        # Learn the current controller so that estop/reset do not change it.
        c.wait_for(lambda c: c.status is not None, 0.3)
        if args.action == "estop":
            c.estop()
        elif args.action == "reset":
            c.reset()
        elif args.action == "start":
            c.start_node()
        elif args.action == "stop":
            c.nmt(p.NmtCommand.STOP)
        elif args.action == "mode":
            c.mode(controller=p.CONTROLLERS[args.controller])
        if c.status is None:
            print(f"sent {args.action}; no FwStatus seen from the firmware yet", file=sys.stderr)
        else:
            print(f"sent {args.action}")
    return 0


def _state_name(value):
    try:
        return p.NodeState(int(value)).name
    except ValueError:
        return str(value)


def _faults(bits):
    names = [n for b, n in p.FAULT_NAMES.items() if int(bits) & b]
    return ",".join(names) or "none"


# How long goto waits for the firmware to confirm its setpoint (FwStatus.setpoint_valid)
# before it sends it again.
SETPOINT_RESEND_S = 0.5


def cmd_goto(args):
    # SIGTERM (e.g. from `owmr run`) ends the command like Ctrl-C: heartbeat off.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    tol_head = math.radians(args.tolerance_deg)
    with open_bus(args) as bus, Commander(bus) as c, Progress(quiet=args.quiet) as progress:
        c.heartbeat(args.heartbeat_ms / 1000.0)
        c.start_node()
        if args.controller:
            c.mode(controller=p.CONTROLLERS[args.controller])
        else:
            c.wait_for(lambda c: c.status is not None, 0.3)
            c.mode()
        sid = c.goto(args.x, args.y, args.theta)
        start = last_sent = time.monotonic()
        reached = confirmed = False
        while True:
            now = time.monotonic()
            if now - start > args.timeout and not reached:
                break
            c.poll(0.05)
            s, t = c.status, c.telem
            if s is not None and int(s["node_state"]) in (p.NodeState.FAULT, p.NodeState.ESTOP):
                raise OwmrError(f"firmware is in {_state_name(s['node_state'])} "
                                f"(faults {_faults(s['faults'])}); `owmr send reset` clears it")
            confirmed = confirmed or bool(s is not None and s["setpoint_valid"])
            if not confirmed and now - last_sent >= SETPOINT_RESEND_S:
                # Not latched yet (its halves too far apart on a busy machine, or the firmware
                # not OPERATIONAL yet when they came): the same setpoint again.
                c.goto(args.x, args.y, args.theta, setpoint_id=sid)
                last_sent = now
            ok = (s is not None and t is not None and s["setpoint_valid"]
                  and t["dist"] <= args.tolerance and abs(t["heading"]) <= tol_head)
            progress.update(text=_progress(s, t, now - start))
            if ok and not reached:
                reached = True
                if not args.quiet:
                    progress.write(f"reached ({args.x}, {args.y}, {args.theta}) "
                                   f"in {now - start:.2f} s: distance {t['dist'] * 1000:.1f} mm, "
                                   f"heading {math.degrees(t['heading']):.2f} deg")
                if not args.keep:
                    return 0
        raise OwmrError(f"target not reached within {args.timeout:g} s "
                        f"(setpoint id {sid}; {_progress(c.status, c.telem, args.timeout)})")


def _progress(s, t, elapsed):
    if s is None:
        return f"{elapsed:6.1f} s  waiting for the firmware's FwStatus ..."
    parts = [f"{elapsed:6.1f} s", _state_name(s["node_state"])]
    if t is not None:
        parts.append(f"distance {t['dist']:.3f} m")
        parts.append(f"heading {math.degrees(t['heading']):+.2f} deg")
    if int(s["faults"]):
        parts.append(f"faults {_faults(s['faults'])}")
    return "  ".join(parts)
