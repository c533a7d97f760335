"""Bus load of the owmr protocol: bits per frame, a robot's frames per lockstep step, how many
robots one bus carries, and ``owmr busload``, which measures it on a bus.

Everything is computed from the DBC through owmr.protocol (DLCs, the 100 ms cycle times) and
the frame lengths of classic CAN 2.0A (owmr.bus.frame_bits): 47 + 8*DLC bits without stuffing,
plus at most floor((34 + 8*DLC - 1) / 4) stuff bits. docs/can-protocol.md ("Bus load") gives
the reference, the frame set and the numbers.

The frame set of one robot's lockstep step at rate R Hz (docs/can-protocol.md, "Lockstep
sequence"): the plant's WheelFb1..4 and PoseFbPos + PoseFbHead, the firmware's WheelCmd1..4 and
FwStatus, telemetry (TelemErr, TelemV, TelemW) every max(1, R // 100) steps as the firmware
sends it by default, the commander's CmdAck and robot share (RobotSharePose, RobotShareVel);
per decision PoseSpPos + PoseSpHead and RobotShareGoal; every cycle time of the DBC (100 ms)
HbFw, HbCmd, FwDiag and the RobotShareGoal repeat. The Sync and the plant's heartbeat are
shared by every robot on the bus.
"""

import math
import signal
import sys
import time
from collections import namedtuple

from . import protocol as p
from .argtypes import positive_float
from .bus import NOMINAL_BITRATE, add_bus_arguments, frame_bits, open_bus
from .errors import UsageError

# A bus carries a robot count when the frames of one step, each with its worst-case stuffing,
# take at most this share of the bit time of one step. Worst-case stuffing adds about 20 %
# (Nolte et al. 2001 found real frames some 10 % shorter than that), so the nominal load stays
# at or below about 83 %.
CEILING = 1.0
# The node-id field: robots 1..15 on one bus.
MAX_ROBOTS = p.NODE_ID_MAX
# Decisions (new sub-goals) a planner takes per second, for the frames it sends per decision.
# The hybrid took 76 sub-goals in 112.7 s of the dynamic warehouse (docs/fahp-hybrid.md); 2 per
# second leaves room for replanning among other robots.
DECISIONS_PER_S = 2.0
# Telemetry: the firmware's default sends it every max(1, rate // TELEMETRY_HZ) steps.
TELEMETRY_HZ = 100

STEP = (*p.WHEEL_FB, p.POSE_FB_POS, p.POSE_FB_HEAD, *p.WHEEL_CMD, p.FW_STATUS, p.CMD_ACK,
        p.ROBOT_SHARE_POSE, p.ROBOT_SHARE_VEL)
TELEMETRY = (p.TELEM_ERR, p.TELEM_V, p.TELEM_W)
PER_DECISION = (p.POSE_SP_POS, p.POSE_SP_HEAD, p.ROBOT_SHARE_GOAL)
CYCLIC = (p.HB_FW, p.HB_CMD, p.FW_DIAG, p.ROBOT_SHARE_GOAL)
SHARED_STEP = (p.SYNC,)
SHARED_CYCLIC = (p.HB_PLANT,)

Row = namedtuple("Row", "message per_step bits worst")
Row.__doc__ = ("One message of a step: frames per step (a fraction for the decimated ones), bits "
               "per frame without stuffing and with worst-case stuffing.")


def message_bits(name, stuffing=False):
    """Bits one frame of message ``name`` occupies, by its DLC in the DBC."""
    return frame_bits(p.GEN_DLC[name], stuffing)


def _check_rate(rate_hz):
    if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be a finite number > 0, not {rate_hz!r}")


def telemetry_every(rate_hz):
    """Steps between telemetry frames as the firmware sends them by default (owmr-fw
    --telemetry-every): rate / 100 above 100 Hz, else every step."""
    return max(1, int(rate_hz) // TELEMETRY_HZ) if rate_hz > TELEMETRY_HZ else 1


def _rows(names, per_step):
    return [Row(n, per_step, message_bits(n), message_bits(n, True)) for n in names]


def _cyclic(names, rate_hz):
    return [Row(n, 1000.0 / p.GEN_CYCLE_MS[n] / rate_hz, message_bits(n), message_bits(n, True))
            for n in names]


def robot_frames(rate_hz, telemetry=True, decisions_per_s=DECISIONS_PER_S):
    """The frames one robot adds to each lockstep step at ``rate_hz``, as Rows."""
    _check_rate(rate_hz)
    rows = _rows(STEP, 1.0)
    if telemetry:
        rows += _rows(TELEMETRY, 1.0 / telemetry_every(rate_hz))
    rows += _rows(PER_DECISION, decisions_per_s / rate_hz)
    rows += _cyclic(CYCLIC, rate_hz)
    return rows


def shared_frames(rate_hz):
    """The frames of each step that every robot on the bus shares (Sync, plant heartbeat)."""
    _check_rate(rate_hz)
    return _rows(SHARED_STEP, 1.0) + _cyclic(SHARED_CYCLIC, rate_hz)


def step_bits(rows, stuffing=False):
    """Bits of a list of Rows per step (worst-case stuffing with ``stuffing``)."""
    return sum(r.per_step * (r.worst if stuffing else r.bits) for r in rows)


def bus_bits_per_s(robots, rate_hz, stuffing=False, **kwargs):
    """Bits per second on one bus carrying ``robots`` robots at ``rate_hz``."""
    per_step = robots * step_bits(robot_frames(rate_hz, **kwargs), stuffing)
    return rate_hz * (per_step + step_bits(shared_frames(rate_hz), stuffing))


def load(robots, rate_hz, bitrate=NOMINAL_BITRATE, stuffing=True, **kwargs):
    """The share of ``bitrate`` that ``robots`` robots take at ``rate_hz`` (1.0 = full)."""
    return bus_bits_per_s(robots, rate_hz, stuffing, **kwargs) / bitrate


def max_robots_per_bus(rate_hz: float, bitrate: float = 1e6) -> int:
    """How many robots one bus at ``bitrate`` bit/s carries in lockstep at ``rate_hz``: the most
    whose frames, with worst-case stuffing, fit in CEILING of the bus, and never more than the
    node-id field allows (15). 0 when not even one fits."""
    _check_rate(rate_hz)
    if not (isinstance(bitrate, (int, float)) and math.isfinite(bitrate) and bitrate > 0):
        raise ValueError(f"bitrate must be a finite number > 0, not {bitrate!r}")
    robot = rate_hz * step_bits(robot_frames(rate_hz), stuffing=True)
    shared = rate_hz * step_bits(shared_frames(rate_hz), stuffing=True)
    fit = math.floor((CEILING * bitrate - shared) / robot) if CEILING * bitrate > shared else 0
    return max(0, min(MAX_ROBOTS, fit))


# ---- `owmr busload`: measured on a bus -----------------------------------------------------

# Extended (29-bit) frames: 67 + 8*DLC bits and 54 + 8*DLC stuffable ones (foreign traffic only).
_EXT_OVERHEAD, _EXT_STUFFABLE = 67, 54


def wire_bits(msg, stuffing=False):
    """Bits a received python-can frame took on the wire, by its DLC (a remote frame carries no
    data). Error frames count none."""
    if msg.is_error_frame:
        return 0
    dlc = 0 if msg.is_remote_frame else msg.dlc
    if not msg.is_extended_id:
        return frame_bits(dlc, stuffing)
    return _EXT_OVERHEAD + 8 * dlc + ((_EXT_STUFFABLE + 8 * dlc - 1) // 4 if stuffing else 0)


def sender_of(proto, frame_id, name):
    """The node that sends a frame: ("fw", K), ("commander", 16 + K), ("plant", 127) or None."""
    if name is None:
        return None
    role = proto.message(name).senders[0]
    node = proto.node_of(frame_id) if proto.is_node_addressed(name) else None
    if role == "FW":
        return ("fw", node)
    if role == "COMMANDER":
        return ("commander", None if node is None else node + p.COMMANDER_NODE_OFFSET)
    return ("plant", p.NODE_PLANT)


class Tally:
    """Frames and bits per identifier over a measurement."""

    def __init__(self, proto):
        self.proto = proto
        self.rows = {}
        self.error_frames = 0

    def add(self, msg):
        if msg.is_error_frame:
            self.error_frames += 1
            return
        key = (msg.arbitration_id, msg.is_extended_id)
        row = self.rows.get(key)
        if row is None:
            name = None if msg.is_extended_id else self.proto.name_of(msg.arbitration_id)
            row = self.rows[key] = {"name": name, "frames": 0, "bits": 0, "worst": 0,
                                    "sender": sender_of(self.proto, msg.arbitration_id, name)}
        row["frames"] += 1
        row["bits"] += wire_bits(msg)
        row["worst"] += wire_bits(msg, stuffing=True)


def _model_rates(rate_hz):
    """Worst-case bits/s of each message per robot (and shared) at rate_hz, by the model."""
    out = {}
    for r in robot_frames(rate_hz) + shared_frames(rate_hz):
        out[r.message] = out.get(r.message, 0.0) + rate_hz * r.per_step * r.worst
    return out


def _node_label(sender):
    return "?" if sender is None else f"{sender[0]} {sender[1] if sender[1] is not None else '?'}"


def _model_per_node(proto, model, robots):
    """Worst-case bits/s the model gives each node of a bus carrying ``robots`` (node ids)."""
    out = {}
    shared = {r.message for r in shared_frames(1.0)}
    for name, bits in model.items():
        for k in [None] if name in shared else sorted(robots):
            frame_id = proto.frame_id(name, k) if k is not None else proto.frame_id(name)
            label = _node_label(sender_of(proto, frame_id, name))
            out[label] = out.get(label, 0.0) + bits
    return out


def report(tally, duration, bitrate, rate_hz):
    """The measurement as text lines: per message, per node, the total, and the model's
    worst case beside each (per node: everything the model has that node send for the robots
    seen on the bus)."""
    model = _model_rates(rate_hz)

    def pct(bits):
        return 100.0 * bits / duration / bitrate

    lines = [f"measured over {duration:.1f} s at a nominal {bitrate / 1e6:g} Mbit/s; "
             f"'computed' is the worst case (all stuff bits) of the lockstep model at {rate_hz:g} Hz",
             "",
             f"{'ID':>8} {'message':<15} {'node':<14} {'frames':>8} {'frames/s':>9} {'bit/s':>9} "
             f"{'%':>6} {'worst %':>7} {'computed %':>10}"]
    nodes = {}
    robots = set()
    for (fid, ext), row in sorted(tally.rows.items()):
        name = row["name"]
        node = _node_label(row["sender"])
        computed = model.get(name)
        if name is not None and tally.proto.is_node_addressed(name):
            robots.add(tally.proto.node_of(fid))
        ident = f"{fid:08X}" if ext else f"0x{fid:03X}"
        lines.append(f"{ident:>8} {name or '?':<15} {node:<14} {row['frames']:>8} "
                     f"{row['frames'] / duration:>9.1f} {row['bits'] / duration:>9.0f} "
                     f"{pct(row['bits']):>6.2f} {pct(row['worst']):>7.2f} "
                     f"{'-' if computed is None else f'{100.0 * computed / bitrate:.2f}':>10}")
        agg = nodes.setdefault(node, {"frames": 0, "bits": 0, "worst": 0})
        agg["frames"] += row["frames"]
        agg["bits"] += row["bits"]
        agg["worst"] += row["worst"]
    robots.discard(None)
    per_node = _model_per_node(tally.proto, model, robots)
    lines += ["", f"{'node':<14} {'frames':>8} {'bit/s':>9} {'%':>6} {'worst %':>7} {'computed %':>10}"]
    total = {"frames": 0, "bits": 0, "worst": 0}
    for node, agg in sorted(nodes.items()):
        computed = per_node.get(node)
        lines.append(f"{node:<14} {agg['frames']:>8} {agg['bits'] / duration:>9.0f} {pct(agg['bits']):>6.2f} "
                     f"{pct(agg['worst']):>7.2f} "
                     f"{'-' if computed is None else f'{100.0 * computed / bitrate:.2f}':>10}")
        for k in total:
            total[k] += agg[k]
    computed_total = bus_bits_per_s(len(robots), rate_hz, stuffing=True) if robots else 0.0
    lines += ["", f"total: {total['frames']} frames, {total['bits'] / duration:.0f} bit/s, "
                  f"{pct(total['bits']):.2f} % ({pct(total['worst']):.2f} % with worst-case stuffing); "
                  f"computed for {len(robots)} robot(s) at {rate_hz:g} Hz: {100.0 * computed_total / bitrate:.2f} %; "
                  f"one bus carries {max_robots_per_bus(rate_hz, bitrate)} at {rate_hz:g} Hz"
              + (f"; {tally.error_frames} error frames" if tally.error_frames else "")]
    return lines


def computed_lines(rate_hz, bitrate):
    """The model alone: one robot's frames per step, and the robots a bus carries."""
    rows = robot_frames(rate_hz)
    shared = shared_frames(rate_hz)
    lines = [f"one robot's frames per lockstep step at {rate_hz:g} Hz (bits per frame: "
             f"47 + 8*DLC, worst case with stuff bits)",
             f"{'message':<15} {'per step':>9} {'bits':>5} {'worst':>5} {'bits/step':>10} {'worst/step':>10}"]
    for r in rows + shared:
        lines.append(f"{r.message:<15} {r.per_step:>9.4g} {r.bits:>5} {r.worst:>5} "
                     f"{r.per_step * r.bits:>10.2f} {r.per_step * r.worst:>10.2f}")
    robot, robot_w = step_bits(rows), step_bits(rows, True)
    lines += [f"per robot: {robot:.1f} bits per step ({robot_w:.1f} worst case), "
              f"{100.0 * rate_hz * robot / bitrate:.2f} % ({100.0 * rate_hz * robot_w / bitrate:.2f} %) "
              f"of {bitrate / 1e6:g} Mbit/s",
              f"shared per bus: {step_bits(shared):.1f} bits per step ({step_bits(shared, True):.1f} worst case)",
              f"one bus carries {max_robots_per_bus(rate_hz, bitrate)} robots at {rate_hz:g} Hz "
              f"(worst case within {100.0 * CEILING:g} %, at most {MAX_ROBOTS})"]
    return lines


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "busload", help="bus load per node and message: measured on a bus, beside the computed worst case",
        description="Listen on a CAN bus for --duration seconds and print bit/s and %% of the bitrate per "
                    "node and per message (frames counted by their DLC), with the worst case the "
                    "protocol's lockstep model computes beside it. --computed prints the model "
                    "alone, without a bus.")
    parser.add_argument("--duration", type=positive_float, default=10.0,
                        metavar="S", help="seconds to listen (default 10)")
    parser.add_argument("--rate", type=positive_float, default=100.0, metavar="HZ",
                        help="lockstep rate of the computed worst case (default 100)")
    parser.add_argument("--nominal-bitrate", type=positive_float,
                        default=float(p.BITRATE), metavar="BIT/S",
                        help=f"bitrate the load is a share of (default {p.BITRATE}, the DBC's)")
    parser.add_argument("--computed", action="store_true",
                        help="print the computed frame set and robots per bus only, open no bus")
    add_bus_arguments(parser)
    parser.set_defaults(func=run)


def run(args):
    if args.rate > 1000:
        raise UsageError(f"--rate {args.rate:g}: the firmware runs at most at 1000 Hz")
    if args.computed:
        print("\n".join(computed_lines(args.rate, args.nominal_bitrate)))
        return 0
    proto = p.Protocol()
    tally = Tally(proto)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    start = time.monotonic()
    deadline = start + args.duration
    try:
        with open_bus(args) as bus:
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                msg = bus.recv(timeout=left)
                if msg is not None:
                    tally.add(msg)
    except KeyboardInterrupt:
        pass
    duration = max(time.monotonic() - start, 1e-9)
    print("\n".join(report(tally, duration, args.nominal_bitrate, args.rate)), flush=True)
    return 0
