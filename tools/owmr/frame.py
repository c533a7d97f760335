"""``owmr frame``: build a CAN frame by hand, or take one apart.

    owmr frame ModeCmd estop=1 --counter 0       ->  101#0002005A
    cansend vcan0 $(owmr frame Nmt command=start node_id=1)
    owmr frame --decode 101#0002005A             ->  each signal, and the E2E verdict

The frame is printed in cansend's ``ID#DATA`` form with the E2E alive counter
and CRC filled in (docs/can-protocol.md "Building frames by hand"). A signal
not given is 0 where 0 is in its range. Values are physical, in the DBC's
units (``x=1.5`` or ``x=1.5m``), or a name of the signal's value table
(``controller=PID``). ``--decode`` prints the message, every signal with
its unit and value-table name, and whether the E2E check passes; it exits 1
when it does not (wrong DLC or CRC).
"""

import math
import re

from . import protocol as p
from .errors import OwmrError, UsageError

FRAME_RE = re.compile(r"^([0-9A-Fa-f]{1,3})#((?:[0-9A-Fa-f]{2}\.?){0,8})$")


def add_subparser(subparsers):
    parser = subparsers.add_parser(
        "frame", help="build a cansend-ready frame (E2E counter and CRC filled in), or decode one",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    parser.add_argument("message", nargs="?", help="message name as in the DBC (e.g. ModeCmd)")
    parser.add_argument("assignments", nargs="*", metavar="SIGNAL=VALUE",
                        help="signal values (physical, optionally with the unit, or a value-table name)")
    parser.add_argument("--counter", type=int, default=0, help="E2E alive counter 0..15 (default 0)")
    parser.add_argument("--node", type=int, default=None,
                        help=f"robot (firmware node id) of a node-addressed message (default {p.NODE_FW})")
    parser.add_argument("--decode", metavar="ID#DATA", help="decode a frame instead and check its E2E fields")
    parser.set_defaults(func=cmd_frame)


def cmd_frame(args):
    proto = p.Protocol()
    if args.decode:
        if args.message or args.node is not None:
            raise UsageError("--decode takes the frame alone, no MESSAGE, SIGNAL=VALUE or --node")
        return decode(proto, args.decode)
    if not args.message:
        raise UsageError(f"give a MESSAGE (one of {', '.join(proto.names)}) or --decode ID#DATA")
    print(build(proto, args.message, args.assignments, args.counter, args.node))
    return 0


# ---- building ----

def build(proto, message, assignments, counter=0, node=None):
    """The ``ID#DATA`` text of ``message`` with ``assignments`` ("signal=value" strings)."""
    name = _message_name(proto, message)
    if proto.is_protected(name):
        if not 0 <= counter < p.COUNTER_MOD:
            raise UsageError(f"--counter must be 0..{p.COUNTER_MOD - 1}, not {counter}")
    elif counter:
        raise UsageError(f"{name} carries no E2E counter: leave out --counter")
    if node is not None and not proto.is_node_addressed(name):
        raise UsageError(f"{name} has a fixed identifier (0x{proto.frame_id(name):03X}): leave out --node")
    node = p.NODE_FW if node is None else node
    if not p.NODE_ID_MIN <= node <= p.NODE_ID_MAX:
        raise UsageError(f"--node must be {p.NODE_ID_MIN}..{p.NODE_ID_MAX}, not {node}")
    values = _values(proto, name, assignments)
    try:
        data = proto.encode(name, values, counter=counter, node=node)
    except p.ProtocolError as exc:
        raise UsageError(str(exc)) from None
    return f"{proto.frame_id(name, node):03X}#{data.hex().upper()}"


def _message_name(proto, text):
    if text in proto.names:
        return text
    folded = {n.lower(): n for n in proto.names}
    if text.lower() in folded:
        return folded[text.lower()]
    raise UsageError(f"no message {text!r}; messages: {', '.join(proto.names)}")


def _values(proto, name, assignments):
    payload = proto.payload_signals(name)
    given = {}
    for item in assignments:
        signal, sep, text = item.partition("=")
        if not sep or not signal:
            raise UsageError(f"{item!r}: give SIGNAL=VALUE")
        if signal not in payload:
            raise UsageError(f"{name} has no signal {signal!r}; its signals: {', '.join(payload)}")
        if signal in given:
            raise UsageError(f"{name}: signal {signal} given twice")
        given[signal] = _value(proto.signal(name, signal), name, text)
    for signal in payload:
        if signal not in given:
            s = proto.signal(name, signal)
            if not s["minimum"] <= 0 <= s["maximum"]:
                raise UsageError(f"{name}: give {signal}=VALUE ({_range(s)}); 0 is outside its range")
            given[signal] = 0
    return given


def _value(s, message, text):
    """A number or a value-table name for signal ``s``; a unit that is the signal's may follow."""
    text = text.strip()
    table = p.GEN["tables"].get(s["table"]) if s["table"] else None
    if table:
        by_name = {v.lower(): k for k, v in table.items()}
        if text.lower() in by_name:
            return by_name[text.lower()]
    if s["unit"] and text.endswith(s["unit"]):
        text = text[: -len(s["unit"])].strip()
    try:
        value = int(text, 0) if re.fullmatch(r"[+-]?(0[xX][0-9a-fA-F]+|\d+)", text) else float(text)
    except ValueError:
        raise UsageError(f"{message}: {s['name']}={text!r} is not a number"
                         + (f" or a name ({', '.join(table.values())})" if table else "")
                         + f"; {_range(s)}") from None
    if not math.isfinite(value) or not (s["minimum"] <= value <= s["maximum"] or (table and value in table)):
        raise UsageError(f"{message}: {s['name']}={text} is outside its range; {_range(s)}")
    return value


def _range(s):
    unit = f" {s['unit']}" if s["unit"] else ""
    text = f"range {_num(s['minimum'])}..{_num(s['maximum'])}{unit}"
    table = p.GEN["tables"].get(s["table"]) if s["table"] else None
    if table:
        text += "; names " + ", ".join(f"{v}={k}" for k, v in table.items())
    return text


def _num(x):
    return f"{x:g}" if x == int(x) else repr(x)


# ---- decoding ----

def parse_frame(text):
    """(identifier, data) of a cansend-style ``ID#DATA`` (11-bit identifier, classic CAN)."""
    m = FRAME_RE.match(text.strip())
    if not m:
        raise UsageError(f"{text!r} is not a frame in cansend's form ID#DATA "
                         "(3 hex digits, '#', 0..8 bytes in hex, e.g. 101#0002005A)")
    return int(m[1], 16), bytes.fromhex(m[2].replace(".", ""))


def decode(proto, text):
    """Prints the decoded frame; 0 if its E2E fields check out, 1 if not."""
    frame_id, data = parse_frame(text)
    name = proto.name_of(frame_id)
    if name is None:
        raise OwmrError(f"0x{frame_id:03X} is no identifier of the owmr protocol")
    node = proto.node_of(frame_id)
    where = f"robot {node}" if node is not None else "fixed identifier"
    print(f"{name}  0x{frame_id:03X} ({where})  DLC {len(data)}")
    dlc = proto.length(name)
    values = proto.decode(frame_id, data, check=False, name=name)[1]
    width = max((len(s) for s in values), default=0)
    for signal, value, unit, choice in proto.describe(name, values):
        s = proto.signal(name, signal)
        shown = f"0x{value:02X}" if signal == "crc" and proto.is_protected(name) else _shown(s, value)
        if s["table"] in p.HEX_TABLES:
            shown = f"0x{int(value):0{p.HEX_TABLES[s['table']]}X}"
        elif s["name"] in p.BIT_TABLES:
            choice = proto.bit_names(s, value) if value else None
        extra = "  ".join(x for x in (unit, choice) if x)
        print(f"  {signal:<{width}}  {shown}" + (f"  {extra}" if extra else ""))
    verdict, ok = _verdict(proto, name, frame_id, data, dlc)
    print(verdict)
    return 0 if ok else 1


def _shown(s, value):
    if isinstance(value, int):
        return str(value)
    decimals = max(0, math.ceil(-math.log10(abs(s["scale"])))) if s["scale"] else 6
    return f"{value:.{decimals}f}"


def _verdict(proto, name, frame_id, data, dlc):
    if len(data) != dlc:
        return f"E2E: bad DLC {len(data)}, {name} has {dlc}", False
    if not proto.is_protected(name):
        return "E2E: none (not protected)", True
    data_id = proto.data_id(name, proto.node_of(frame_id) or p.NODE_FW)
    expected = p.frame_crc(data_id, data)
    counter = p.frame_counter(data)
    if expected != data[-1]:
        return (f"E2E: CRC bad (0x{data[-1]:02X}, expected 0x{expected:02X} over Data ID "
                f"0x{data_id:04X}), counter {counter}"), False
    return f"E2E: CRC ok (Data ID 0x{data_id:04X}), counter {counter}", True
