"""``owmr send``: command the firmware over CAN.

    owmr send goto X Y THETA   setpoint, then heartbeat and progress until reached
    owmr send estop            e-stop (latched until reset)
    owmr send reset            clear a latched e-stop or fault (back to PRE-OPERATIONAL)
    owmr send mode bls|pid     select the controller
    owmr send start|stop       NMT start (OPERATIONAL) or stop

``goto`` keeps the commander heartbeat going while it runs. Ctrl-C (or the
end of the command) stops the heartbeat, and the firmware's commander
watchdog stops the robot: a dead-man's handle. With no firmware heartbeat on
the bus within 1 s it gives up at once. Its progress is a status line on a
terminal, and elsewhere a line per state change or per second.

The one-shot commands send at once (``reset`` first learns the controller, so
that it keeps it) and then listen briefly for the firmware's confirmation.
They import nothing beyond python-can and the generated protocol module, so
they cost about as much as ``python -c "import can"``.
"""

import math
import signal
import sys
import time

from . import protocol as p
from .argtypes import finite_float, positive_float
from .bus import add_bus_arguments, bus_config, open_bus
from .commander import Commander
from .errors import OwmrError

# How long a one-shot command listens for the firmware (its FwStatus comes every 10 ms,
# its heartbeat every 100 ms): before `reset` to learn the controller, after every
# command for the confirmation.
LISTEN_S = 0.3
# How long goto waits for the first firmware heartbeat before it gives up.
HEARTBEAT_WAIT_S = 1.0
# How long goto waits for the firmware to confirm its setpoint (FwStatus.setpoint_valid)
# before it sends it again.
SETPOINT_RESEND_S = 0.5
# goto's target counts as reached once the robot has stayed inside the tolerances this long:
# a robot passing through the target at speed leaves them again (and would overshoot in its
# controlled stop when the heartbeat ends).
REACHED_HOLD_S = 0.5
# Off a terminal, goto prints a line on every change of state, and at least this often.
LOG_EVERY_S = 1.0
# The firmware's commander timeout unless it was started with another --cmd-timeout.
T_CMD_DEFAULT_MS = 500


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
                   help=f"distance that counts as reached once held for {REACHED_HOLD_S:g} s, m (default 0.02)")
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
        if args.action == "reset":
            # ModeCmd carries the controller: learn the current one so that reset keeps it.
            c.wait_for(lambda c: c.status is not None, LISTEN_S)
        _send_simple(c, args)
        c.status = c.hb_fw = None  # from here on, only what the firmware says after the command
        expected = _expected(args)
        confirmed = c.wait_for(lambda c: expected(_seen(c)), LISTEN_S)
        seen = _seen(c)
        if confirmed:
            print(f"sent {args.action}: the firmware is {_describe(seen)}")
            return 0
        if seen is None:
            print(f"sent {args.action}; no FwStatus or heartbeat seen from the firmware within {LISTEN_S:g} s",
                  file=sys.stderr)
            return 0
        raise OwmrError(f"sent {args.action}, but the firmware is {_describe(seen)}")


def _send_simple(c, args):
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


def _seen(c):
    """(node state, controller or None, faults or None) of the latest FwStatus, else of the
    latest heartbeat; None before either."""
    if c.status is not None:
        return int(c.status["node_state"]), int(c.status["controller"]), int(c.status["faults"])
    if c.hb_fw is not None:
        return int(c.hb_fw["node_state"]), None, None
    return None


def _expected(args):
    """The predicate on _seen() that confirms the command."""
    if args.action == "reset":
        # A latched FAULT or E-STOP goes to PRE-OPERATIONAL; any other state stays.
        return lambda seen: seen is not None and seen[0] not in (p.NodeState.FAULT, p.NodeState.ESTOP)
    state = {"estop": p.NodeState.ESTOP, "start": p.NodeState.OPERATIONAL,
             "stop": p.NodeState.STOPPED}.get(args.action)
    if state is not None:
        return lambda seen: seen is not None and seen[0] == state
    controller = p.CONTROLLERS[args.controller]
    return lambda seen: seen is not None and seen[1] == controller


def _describe(seen):
    state, controller, faults = seen
    text = f"in {_state_name(state)}"
    if controller is not None:
        text += f", controller {p.GEN['tables']['Controller'].get(controller, controller)}"
    if faults:
        text += f", faults {_faults(faults)}"
    return text


def _state_name(value):
    try:
        return p.NodeState(int(value)).name
    except ValueError:
        return str(value)


def _faults(bits):
    names = [n for b, n in p.FAULT_NAMES.items() if int(bits) & b]
    return ",".join(names) or "none"


def cmd_goto(args):
    # SIGTERM (e.g. from `owmr run`) ends the command like Ctrl-C: heartbeat off.
    channel = bus_config(args)["channel"]
    with open_bus(args) as bus, Commander(bus) as c:
        previous = signal.signal(signal.SIGTERM, _terminated)
        try:
            return _goto(c, args, channel)
        except (KeyboardInterrupt, _Terminated) as stop:
            c.stop_heartbeat()
            lead = "\n" if sys.stderr.isatty() else ""  # below the status line
            print(f"{lead}heartbeat stopped, robot stopping (T_cmd after the last heartbeat: "
                  f"{T_CMD_DEFAULT_MS} ms unless the firmware runs with another --cmd-timeout)", file=sys.stderr)
            return 143 if isinstance(stop, _Terminated) else 130
        finally:
            signal.signal(signal.SIGTERM, previous)


class _Terminated(Exception):
    """SIGTERM, raised in the main thread like KeyboardInterrupt."""


def _terminated(*_):
    raise _Terminated()


def _goto(c, args, channel):
    from .progress import Progress

    tol_head = math.radians(args.tolerance_deg)
    report = _Report(args.quiet)
    with Progress(quiet=args.quiet or not report.tty) as progress:
        c.heartbeat(args.heartbeat_ms / 1000.0)
        c.start_node()
        if not c.wait_for(lambda c: c.hb_fw is not None or c.status is not None, HEARTBEAT_WAIT_S):
            raise OwmrError(f"no firmware heartbeat on {channel} within {HEARTBEAT_WAIT_S:g} s "
                            f"(is the firmware running on this bus? `owmr up` starts it)")
        if args.controller:
            c.mode(controller=p.CONTROLLERS[args.controller])
        else:
            c.wait_for(lambda c: c.status is not None, LISTEN_S)
            c.mode()
        sid = c.goto(args.x, args.y, args.theta)
        c.status = c.telem = None  # only what the firmware says after our setpoint counts
        start = last_sent = time.monotonic()
        confirmed, fresh, seen, inside_since = False, 0, None, None
        while True:
            now = time.monotonic()
            if now - start > args.timeout:
                break
            c.poll(0.05)
            s, t = c.status, c.telem
            if s is not None and int(s["node_state"]) in (p.NodeState.FAULT, p.NodeState.ESTOP):
                raise OwmrError(f"firmware is in {_state_name(s['node_state'])} "
                                f"(faults {_faults(s['faults'])}); `owmr send reset` clears it")
            # The setpoint counts once FwStatus says the firmware holds one; the first FwStatus
            # after ours went out may have been on its way before the firmware read it (and an
            # earlier setpoint's say so too), so from the second on. The distance counts from
            # the TelemErr after that.
            if s is not None and s is not seen:
                seen, fresh = s, fresh + 1
            if not confirmed and fresh >= 2 and s["setpoint_valid"]:
                confirmed, c.telem = True, None
                t = None
            if not confirmed and now - last_sent >= SETPOINT_RESEND_S:
                # Not latched yet (its halves too far apart on a busy machine, or the firmware
                # not OPERATIONAL yet when they came): the same setpoint again.
                c.goto(args.x, args.y, args.theta, setpoint_id=sid)
                last_sent = now
            text = _progress(s, t if confirmed else None, now - start, confirmed)
            progress.update(text=text)
            report.update(text, _state_key(s, confirmed), now)
            inside = confirmed and t is not None and t["dist"] <= args.tolerance and abs(t["heading"]) <= tol_head
            inside_since = (inside_since or now) if inside else None
            if inside and now - inside_since >= REACHED_HOLD_S:
                if not args.quiet:
                    progress.write(f"reached ({args.x}, {args.y}, {args.theta}) "
                                   f"in {now - start:.2f} s: distance {t['dist'] * 1000:.1f} mm, "
                                   f"heading {math.degrees(t['heading']):.2f} deg")
                if not args.keep:
                    return 0
                return _keep(c, progress, report, start)
        raise OwmrError(f"target not reached within {args.timeout:g} s (setpoint id {sid}; "
                        f"{_progress(c.status, c.telem if confirmed else None, args.timeout, confirmed).strip()})")


def _keep(c, progress, report, start):
    """--keep: heartbeat on after the target is reached, until Ctrl-C or SIGTERM."""
    while True:
        c.poll(0.2)
        now = time.monotonic()
        text = _progress(c.status, c.telem, now - start, True)
        progress.update(text=text)
        report.update(text, _state_key(c.status, True), now)


class _Report:
    """Off a terminal, goto's progress as plain lines: one on every change of state (node state,
    faults, setpoint confirmed) and at least one every LOG_EVERY_S."""

    def __init__(self, quiet):
        self.tty = sys.stderr.isatty()
        self.on = not quiet and not self.tty
        self.key, self.last = None, None

    def update(self, text, key, now):
        if not self.on:
            return
        if key != self.key or self.last is None or now - self.last >= LOG_EVERY_S:
            print(text.strip(), file=sys.stderr, flush=True)
            self.key, self.last = key, now


def _state_key(s, confirmed):
    return None if s is None else (int(s["node_state"]), int(s["faults"]), confirmed)


def _progress(s, t, elapsed, confirmed):
    if s is None:
        return f"{elapsed:6.1f} s  waiting for the firmware's FwStatus ..."
    parts = [f"{elapsed:6.1f} s", _state_name(s["node_state"])]
    if not confirmed:
        parts.append("setpoint sent, not latched yet")
    elif t is not None:
        parts.append(f"distance {t['dist']:.3f} m")
        parts.append(f"heading {math.degrees(t['heading']):+.2f} deg")
    if int(s["faults"]):
        parts.append(f"faults {_faults(s['faults'])}")
    return "  ".join(parts)
