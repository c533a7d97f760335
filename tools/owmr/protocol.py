"""The owmr CAN protocol in Python: the DBC, node ids and E2E protection.

The DBC (``can_protocol/owmr.dbc``) is the single source of truth. The
generator (can_protocol/tools/gen_protocol.py) writes its facts into
build/gen/owmr_protocol.py: every message and signal with its layout,
scaling, limits, unit and value table. This module encodes and decodes from
that generated module alone, so a command that only sends a frame pays for
neither cantools nor parsing the DBC; it adds what a DBC cannot say: the E2E
fields (CRC and alive counter, docs/can-protocol.md) and the node-relative
identifiers. ``Protocol.db`` (the cantools database) is still there for code
that needs one, loaded on first use.

Typical use::

    from owmr import protocol as p

    proto = p.Protocol()
    tx = p.E2ETx(proto, p.MODE_CMD)
    msg = tx.message({"controller": p.CONTROLLER_PID, "enable": 1, "estop": 0, "reset": 0})
    bus.send(msg)                                  # a can.Message

    rx = p.E2EReceiver(proto)                       # one E2ERx per message inside
    name, values, status = rx.feed(frame.arbitration_id, frame.data)

Lower level: ``proto.encode(name, values, counter) -> bytes`` fills counter and
CRC, ``proto.decode(frame_id, data) -> (name, values)`` checks DLC and CRC and
raises E2EError, ``crc8(data)`` is CRC-8/SAE-J1850. Names, units and value
tables: ``proto.signals(name)``, ``proto.unit(name, signal)``,
``proto.choices(name, signal)`` and ``proto.describe(name, values)``.
"""

import enum
import importlib.util
import os
import sys
import time

from .errors import OwmrError

# ---- the DBC and what is generated from it ------------------------------------

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
DBC_PATH = os.path.join(ROOT, "can_protocol", "owmr.dbc")
GEN_TOOL = os.path.join(ROOT, "can_protocol", "tools", "gen_protocol.py")
GEN_DIR = os.environ.get("OWMR_GEN") or os.path.join(ROOT, "build", "gen")


def _generated():
    """build/gen/owmr_protocol.py, written by the generator when missing or older than the DBC."""
    path = os.path.join(GEN_DIR, "owmr_protocol.py")
    try:
        stale = os.path.getmtime(path) < max(os.path.getmtime(DBC_PATH), os.path.getmtime(GEN_TOOL))
    except OSError:
        stale = True
    if stale:
        import subprocess

        header = os.path.join(GEN_DIR, "owmr_protocol.h")
        done = subprocess.run([sys.executable, GEN_TOOL, DBC_PATH, header, path], capture_output=True, text=True)
        if done.returncode != 0:
            raise OwmrError(f"cannot generate {path}: {done.stderr.strip() or done.stdout.strip()}")
    spec = importlib.util.spec_from_file_location("owmr_protocol_generated", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.PROTOCOL


GEN = _generated()
NODE_ID_BITS = GEN["node_id_bits"]
NODE_ID_MASK = (1 << NODE_ID_BITS) - 1
NODE_ID_MIN, NODE_ID_MAX = 1, NODE_ID_MASK
BITRATE = GEN["bitrate"]
_MESSAGES = {m["name"]: m for m in GEN["messages"]}
GEN_CYCLE_MS = {name: m["cycle_ms"] for name, m in _MESSAGES.items()}
GEN_DLC = {name: m["dlc"] for name, m in _MESSAGES.items()}

# ---- node ids (CANopen) ------------------------------------------------------

NODE_FW = GEN["nodes"]["FW"]
NODE_COMMANDER = GEN["nodes"]["COMMANDER"]
NODE_PLANT = GEN["nodes"]["PLANT"]
COMMANDER_NODE_OFFSET = NODE_COMMANDER - NODE_FW

NMT_ID = _MESSAGES["Nmt"]["frame_id"]
SYNC_ID = _MESSAGES["Sync"]["frame_id"]
EMCY_BASE = _MESSAGES["EmcyFw"]["fc"] << NODE_ID_BITS
HEARTBEAT_BASE = _MESSAGES["HbFw"]["fc"] << NODE_ID_BITS


def heartbeat_id(node):
    """CANopen heartbeat identifier of a node: 0x700 + node id."""
    return HEARTBEAT_BASE + _node(node, 127)


def emcy_id(node):
    """CANopen EMCY identifier of a firmware node: 0x080 + node id."""
    return EMCY_BASE + _node(node)


def _node(node, top=NODE_ID_MAX):
    if not 1 <= int(node) <= top:
        raise ValueError(f"node id must be 1..{top}, not {node}")
    return int(node)


# ---- message names -----------------------------------------------------------

NMT = "Nmt"
SYNC = "Sync"
EMCY_FW = "EmcyFw"
MODE_CMD = "ModeCmd"
CONFIG_CMD = "ConfigCmd"
POSE_SP_POS = "PoseSpPos"
POSE_SP_HEAD = "PoseSpHead"
VEL_FF = "VelFf"
CMD_ACK = "CmdAck"
WHEEL_CMD = ("WheelCmd1", "WheelCmd2", "WheelCmd3", "WheelCmd4")
WHEEL_FB = ("WheelFb1", "WheelFb2", "WheelFb3", "WheelFb4")
POSE_FB_POS = "PoseFbPos"
POSE_FB_HEAD = "PoseFbHead"
FW_STATUS = "FwStatus"
FW_DIAG = "FwDiag"
TELEM_ERR = "TelemErr"
TELEM_V = "TelemV"
TELEM_W = "TelemW"
ROBOT_SHARE_POSE = "RobotSharePose"
ROBOT_SHARE_VEL = "RobotShareVel"
ROBOT_SHARE_GOAL = "RobotShareGoal"
HB_FW = "HbFw"
HB_CMD = "HbCmd"
HB_PLANT = "HbPlant"

# ---- enumerations: the DBC's value tables ------------------------------------------


def _enum(name, table):
    return enum.IntEnum(name, {v.upper(): k for k, v in GEN["tables"][table].items()})


NodeState = _enum("NodeState", "NodeState")
NodeState.__doc__ = "The firmware's node state (FwStatus.node_state, HbFw.node_state)."
NmtState = _enum("NmtState", "NmtState")
NmtState.__doc__ = "CANopen NMT state in byte 0 of a heartbeat."
NmtCommand = _enum("NmtCommand", "NmtCommand")
NmtCommand.__doc__ = "CANopen NMT command specifiers (Nmt.command)."
EmcyCode = _enum("EmcyCode", "EmcyCode")
ConfigParam = _enum("ConfigParam", "ConfigParam")

CONTROLLERS = {v.lower(): k for k, v in GEN["tables"]["Controller"].items()}
CONTROLLER_BLS = CONTROLLERS["bls"]
CONTROLLER_PID = CONTROLLERS["pid"]

# FwStatus.faults bits.
# Bit-field signals and the value tables naming their bits.
BIT_TABLES = {"faults": "FaultBit", "error_register": "ErrorRegisterBit"}
# Value tables whose codes read in hex (digits): CANopen EMCY codes.
HEX_TABLES = {"EmcyCode": 4}
FAULT_NAMES = {k: v.replace("_", "-") for k, v in GEN["tables"]["FaultBit"].items()}
_FAULT = {v.upper(): k for k, v in GEN["tables"]["FaultBit"].items()}
FAULT_POSE_TIMEOUT = _FAULT["POSE_TIMEOUT"]
FAULT_WHEEL_TIMEOUT = _FAULT["WHEEL_TIMEOUT"]
FAULT_CMD_TIMEOUT = _FAULT["CMD_TIMEOUT"]
FAULT_ESTOP = _FAULT["ESTOP"]
FAULT_CAN_ERROR = _FAULT["CAN_ERROR"]
FAULT_OVERRUN = _FAULT["OVERRUN"]
FAULT_TX_DROP = _FAULT["TX_DROP"]
FAULT_INTERNAL = _FAULT["INTERNAL"]

_SYNC_COUNTER = _MESSAGES["Sync"]["signals"][0]
SYNC_COUNTER_MIN = _SYNC_COUNTER["raw_min"]
SYNC_COUNTER_MAX = _SYNC_COUNTER["raw_max"]  # CANopen SYNC counter 1..240, wraps 240 -> 1


def next_sync_counter(counter):
    """The SYNC counter after ``counter`` (1..240, wrapping; 0 starts at 1)."""
    return SYNC_COUNTER_MIN if counter >= SYNC_COUNTER_MAX or counter < SYNC_COUNTER_MIN else counter + 1


# ---- E2E -------------------------------------------------------------------------

COUNTER_MOD = 16
MAX_DELTA = GEN["e2e_max_delta"]
RESYNC_S = GEN["e2e_resync_ms"] / 1000.0
SYNC_COUNTER = GEN["e2e_sync_counter"]
BEHIND_MAX = 7  # a counter 0..7 steps before the window's is behind it (e2e.h E2E_BEHIND_MAX)
E2E_SIGNALS = ("counter", "crc")


def _crc8_table(poly=0x1D):
    table = []
    for byte in range(256):
        reg = byte
        for _ in range(8):
            reg = ((reg << 1) ^ poly) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
        table.append(reg)
    return bytes(table)


_CRC8_TABLE = _crc8_table()


def crc8(data):
    """CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF); check value 0x4B."""
    reg = 0xFF
    for byte in bytes(data):
        reg = _CRC8_TABLE[reg ^ byte]
    return reg ^ 0xFF


def frame_crc(data_id, data):
    """The E2E CRC of a frame: over data_id (low, high byte) and data[:-1]."""
    data = bytes(data)
    return crc8(bytes((data_id & 0xFF, data_id >> 8)) + data[:-1])


def frame_counter(data):
    """The alive counter of a protected frame (low nibble of its second-last byte)."""
    return bytes(data)[-2] & 0x0F


class ProtocolError(OwmrError):
    """A frame or value that does not fit the protocol."""


class E2EError(ProtocolError):
    """A frame rejected by the E2E check; ``reason`` is 'dlc', 'crc', 'repeated' or 'jump'."""

    def __init__(self, message, reason):
        super().__init__(message)
        self.reason = reason


class Protocol:
    """The DBC with E2E-aware encode and decode, from the generated module.

    Messages are named as in the DBC (the constants above). The DBC lists
    node-addressed messages with node 1's identifier; ``frame_id(name, node)``
    and ``data_id(name, node)`` apply the generated rule (function code plus
    node id) for any robot, and ``decode`` reads the node from the identifier.
    ``db`` and ``message(name)`` give the cantools database and Message, loaded
    on first use; encoding and decoding never need them.
    """

    dbc_path = DBC_PATH

    def __init__(self):
        self._db = None
        self._fixed = {m["frame_id"]: m["name"] for m in GEN["messages"] if not m["node_addressed"]}
        self._by_fc = {m["fc"]: m["name"] for m in GEN["messages"] if m["node_addressed"]}

    # -- lookup --
    @property
    def names(self):
        """The message names, in identifier order."""
        return [m["name"] for m in GEN["messages"]]

    def _gen(self, name):
        try:
            return _MESSAGES[name]
        except KeyError:
            raise ProtocolError(f"no message {name!r} in {os.path.basename(self.dbc_path)} "
                                f"(messages: {', '.join(self.names)})") from None

    @property
    def db(self):
        """The cantools database of the DBC (loaded on first use)."""
        if self._db is None:
            import cantools

            try:
                self._db = cantools.database.load_file(self.dbc_path, strict=True)
            except (OSError, cantools.database.UnsupportedDatabaseFormatError) as exc:
                raise OwmrError(f"cannot load the CAN database {self.dbc_path}: {exc}") from exc
        return self._db

    def message(self, name):
        """The cantools Message called ``name``."""
        self._gen(name)
        return self.db.get_message_by_name(name)

    def length(self, name):
        """The DLC of ``name``."""
        return self._gen(name)["dlc"]

    def is_node_addressed(self, name):
        return self._gen(name)["node_addressed"]

    def frame_id(self, name, node=NODE_FW):
        """The identifier of ``name`` for robot ``node`` (ignored for fixed identifiers)."""
        gen = self._gen(name)
        if not gen["node_addressed"]:
            return gen["frame_id"]
        return (gen["fc"] << NODE_ID_BITS) | _node(node)

    def node_of(self, frame_id):
        """The robot a frame belongs to, or None for a fixed identifier."""
        return None if frame_id in self._fixed else frame_id & NODE_ID_MASK

    def name_of(self, frame_id):
        """The message name of an identifier, or None."""
        if frame_id in self._fixed:
            return self._fixed[frame_id]
        if frame_id & NODE_ID_MASK == 0:
            return None
        return self._by_fc.get(frame_id >> NODE_ID_BITS)

    def data_id(self, name, node=NODE_FW):
        """The implicit E2E Data ID of a message for robot ``node``, or None (Sync)."""
        gen = self._gen(name)
        if gen["data_id"] is None:
            return None
        return gen["data_id"] - NODE_FW + _node(node) if gen["node_addressed"] else gen["data_id"]

    def is_protected(self, name):
        return self._gen(name)["protected"]

    def payload_signals(self, name):
        """Signal names of a message other than the E2E fields."""
        protected = self.is_protected(name)
        return [s["name"] for s in self._gen(name)["signals"] if not (protected and s["name"] in E2E_SIGNALS)]

    # -- names, units and value tables --
    def signals(self, name):
        """The generated description of each signal of ``name`` (dicts: name, start, length,
        signed, scale, offset, minimum, maximum, raw_min, raw_max, unit, table), E2E fields
        included."""
        return list(self._gen(name)["signals"])

    def signal(self, name, signal):
        """The generated description of one signal; ProtocolError naming the valid ones."""
        for s in self._gen(name)["signals"]:
            if s["name"] == signal:
                return s
        raise ProtocolError(f"{name} has no signal {signal!r} (signals: "
                            f"{', '.join(s['name'] for s in self._gen(name)['signals'])})")

    def unit(self, name, signal):
        """The unit of a signal ('' if it has none)."""
        return self.signal(name, signal)["unit"]

    def choices(self, name, signal):
        """A signal's value table as {raw value: name}, or None."""
        table = self.signal(name, signal)["table"]
        return dict(GEN["tables"][table]) if table else None

    @staticmethod
    def bit_names(signal, raw):
        """The names of the bits set in a bit-field signal (``faults``...), "|"-joined; "0" for none."""
        bits = GEN["tables"][BIT_TABLES[signal["name"]]]
        names = [bits.get(1 << i, f"bit{i}") for i in range(signal["length"]) if int(raw) >> i & 1]
        return "|".join(names) if names else "0"

    def describe(self, name, values):
        """[(signal, value, unit, choice name or None)] of decoded ``values``, in DBC order."""
        rows = []
        for s in self._gen(name)["signals"]:
            if s["name"] in values:
                value = values[s["name"]]
                table = GEN["tables"].get(s["table"]) if s["table"] else None
                choice = table.get(int(value)) if table is not None and value == int(value) else None
                rows.append((s["name"], value, s["unit"], choice))
        return rows

    # -- encode / decode --
    def encode(self, name, values, counter=0, node=NODE_FW):
        """The payload bytes of ``name`` with physical ``values``.

        Every non-E2E signal must be given, as a number or as the name of an
        entry of its value table. For protected messages ``counter`` (0..15) is
        written and the CRC computed; values outside the DBC range raise
        ProtocolError.
        """
        gen = self._gen(name)
        values = dict(values)
        protected = gen["protected"]
        if protected:
            for key in E2E_SIGNALS:
                values.pop(key, None)
            values["counter"] = int(counter) % COUNTER_MOD
            values["crc"] = 0
        names = [s["name"] for s in gen["signals"]]
        missing = [n for n in names if n not in values]
        if missing:
            raise ProtocolError(f"{name}: missing signal(s) {', '.join(missing)}")
        unknown = sorted(set(values) - set(names))
        if unknown:
            raise ProtocolError(f"{name}: unknown signal(s) {', '.join(unknown)}")
        word = 0
        for s in gen["signals"]:
            raw = _to_raw(name, s, values[s["name"]])
            word |= (raw & ((1 << s["length"]) - 1)) << s["start"]
        data = bytearray(word.to_bytes(gen["dlc"], "little"))
        if protected:
            data[-1] = frame_crc(self.data_id(name, node), data)
        return bytes(data)

    def decode(self, frame_id, data, check=True, name=None):
        """(name, physical values) of a frame; the E2E fields are kept in values.

        ``name`` decodes a frame sent on another identifier (e.g. a heartbeat
        of another CANopen node id). With ``check`` a wrong DLC or CRC raises
        E2EError; an unknown identifier raises ProtocolError. Without it a
        short frame gives the signals it holds, a long one is cut to the DLC.
        Values are ints where scale and offset are integers, floats otherwise.
        """
        name = name or self.name_of(frame_id)
        if name is None:
            raise ProtocolError(f"unknown CAN identifier 0x{frame_id:03X}")
        gen = self._gen(name)
        node = self.node_of(frame_id) if gen["node_addressed"] else NODE_FW
        node = node or NODE_FW
        data = bytes(data)
        if check:
            if len(data) != gen["dlc"]:
                raise E2EError(f"{name}: DLC {len(data)}, expected {gen['dlc']}", "dlc")
            data_id = self.data_id(name, node)
            if data_id is not None and frame_crc(data_id, data) != data[-1]:
                raise E2EError(f"{name}: bad CRC 0x{data[-1]:02X}", "crc")
        data = data[:gen["dlc"]]
        bits = 8 * len(data)
        word = int.from_bytes(data, "little")
        values = {}
        for s in gen["signals"]:
            if s["start"] + s["length"] <= bits:
                values[s["name"]] = _to_physical(s, (word >> s["start"]) & ((1 << s["length"]) - 1))
        return name, values

    def can_message(self, name, values, counter=0, frame_id=None, node=NODE_FW):
        """A python-can Message carrying ``encode(name, values, counter, node)``."""
        import can

        return can.Message(
            arbitration_id=self.frame_id(name, node) if frame_id is None else frame_id,
            data=self.encode(name, values, counter, node),
            is_extended_id=False,
        )


def _to_raw(message, s, value):
    """The raw integer of a physical value (or value-table name), with the DBC's range check
    (cantools' rule: a value of the signal's table passes; a tolerance of 1e-6 scale)."""
    table = GEN["tables"].get(s["table"]) if s["table"] else None
    if isinstance(value, str):
        by_name = {v: k for k, v in (table or {}).items()}
        if value not in by_name:
            valid = f" (one of {', '.join(by_name)})" if by_name else " (it has no value table)"
            raise ProtocolError(f"{message}: signal {s['name']} has no value {value!r}{valid}")
        return by_name[value]
    if isinstance(value, bool):
        value = int(value)
    if not isinstance(value, (int, float)):
        raise ProtocolError(f"{message}: signal {s['name']}: {value!r} is not a number")
    if s["integer"]:
        scale, offset = int(s["scale"]), int(s["offset"])
        quotient, remainder = divmod(value - offset, scale)
        raw = quotient if remainder == 0 else (value - offset) / scale
    else:
        raw = (value - s["offset"]) / s["scale"]
    try:
        raw = round(raw)
    except (ValueError, OverflowError):
        raise ProtocolError(f"{message}: signal {s['name']}: {value!r} is not a finite number") from None
    if table is not None and raw in table:
        return raw
    tolerance = abs(s["scale"]) * 1e-6
    if not s["minimum"] - tolerance <= value <= s["maximum"] + tolerance:
        raise ProtocolError(f"{message}: signal {s['name']} value {value} is outside "
                            f"{_num(s['minimum'])}..{_num(s['maximum'])}"
                            + (f" {s['unit']}" if s["unit"] else ""))
    return raw


def _to_physical(s, raw):
    if s["signed"] and raw >> (s["length"] - 1):
        raw -= 1 << s["length"]
    if s["integer"]:
        return raw * int(s["scale"]) + int(s["offset"])
    return raw * s["scale"] + s["offset"]


def _num(x):
    """A limit as written in the DBC: 300, not 300.0."""
    return f"{x:g}" if x == int(x) else repr(x)


class E2ETx:
    """Sender side of one message: encodes with a counter that advances per frame."""

    def __init__(self, proto, name, counter=0, frame_id=None, node=NODE_FW):
        self.proto = proto
        self.name = name
        self.node = node
        self.counter = int(counter) % COUNTER_MOD
        self.frame_id = proto.frame_id(name, node) if frame_id is None else frame_id

    def encode(self, values):
        """(frame_id, payload bytes) of the next frame."""
        data = self.proto.encode(self.name, values, self.counter, self.node)
        if self.proto.is_protected(self.name):
            self.counter = (self.counter + 1) % COUNTER_MOD
        return self.frame_id, data

    def message(self, values):
        """The next frame as a python-can Message."""
        import can

        frame_id, data = self.encode(values)
        return can.Message(arbitration_id=frame_id, data=data, is_extended_id=False)


# Receive statuses: accepted ones, then rejected ones.
OK = "ok"
OK_LOST = "lost"
OK_INITIAL = "initial"
REJECTED = ("dlc", "crc", "repeated", "jump")


class E2ERx:
    """Receiver side of one message, with the firmware's rules (docs/can-protocol.md, e2e.c).

    ``check(data, now)`` returns "ok", "lost" or "initial" (accepted) or "dlc",
    "crc", "repeated", "jump" (rejected) and counts each in ``counts``.
    ``now`` is a monotonic time in seconds (default time.monotonic()).

    The window follows the last accepted counter and silence never reopens it.
    A counter outside it is only a candidate: it is adopted (status "initial")
    when ``sync_counter`` more frames follow on from it, each within
    ``max_delta`` counts and ``resync_s`` seconds of the one before (0: no time
    limit), with no frame of the established sequence in between. A frame that
    follows on from the candidate counts even if it repeats the last accepted
    counter. ``resyncs`` counts the sequences adopted.
    """

    def __init__(self, proto, name, max_delta=MAX_DELTA, resync_s=RESYNC_S, node=NODE_FW,
                 sync_counter=SYNC_COUNTER):
        self.proto = proto
        self.name = name
        self.length = proto.length(name)
        self.data_id = proto.data_id(name, node)
        self.max_delta = max_delta
        self.resync_s = resync_s
        self.sync_counter = max(1, int(sync_counter))
        self.synced = False
        self.last_counter = 0
        self.last_time = 0.0
        self.candidate = None  # (latest counter, frames that followed on, latest time, began behind)
        self.counts = {k: 0 for k in (OK, OK_LOST, OK_INITIAL) + REJECTED}
        self.lost = 0
        self.resyncs = 0

    def resync(self):
        self.synced, self.candidate = False, None

    def check(self, data, now=None):
        status = self._check(bytes(data), time.monotonic() if now is None else now)
        self.counts[status] += 1
        return status

    def _accept(self, counter, now):
        self.synced, self.last_counter, self.last_time, self.candidate = True, counter, now, None

    def _check(self, data, now):
        if len(data) != self.length:
            return "dlc"
        if self.data_id is None:
            return OK
        if frame_crc(self.data_id, data) != data[-1]:
            return "crc"
        counter = frame_counter(data)
        if not self.synced:
            self._accept(counter, now)
            return OK_INITIAL
        delta = (counter - self.last_counter) % COUNTER_MOD
        if delta == 0 or delta > self.max_delta:
            return self._outside_window(counter, now, delta)
        self._accept(counter, now)
        if delta > 1:
            self.lost += delta - 1
            return OK_LOST
        return OK

    def _outside_window(self, counter, now, delta):
        # The candidate is asked first: a new sequence may repeat the last accepted
        # counter (a session that restarts at 0 where the old one ended at 1).
        fresh = self.candidate is not None and (not self.resync_s or now - self.candidate[2] <= self.resync_s)
        step = (counter - self.candidate[0]) % COUNTER_MOD if fresh else None
        if fresh and 1 <= step <= self.max_delta:
            followed, behind = min(self.candidate[1] + 1, self.sync_counter), self.candidate[3]
            # A candidate that began behind the window looks like late or replayed frames:
            # adopted only once the window has been quiet for resync_s (never with 0).
            quiet = bool(self.resync_s) and now - self.last_time >= self.resync_s
            if followed >= self.sync_counter and (not behind or quiet):
                self._accept(counter, now)
                self.resyncs += 1
                return OK_INITIAL
            self.candidate = (counter, followed, now, behind)
            return "repeated" if delta == 0 else "jump"
        if delta == 0 or step == 0:
            return "repeated"
        self.candidate = (counter, 0, now, (self.last_counter - counter) % COUNTER_MOD <= BEHIND_MAX)
        return "jump"


class E2EReceiver:
    """One E2ERx per identifier seen; ``feed`` checks and decodes a frame.

    Returns (name, values, status): name None for an unknown identifier,
    values None for a rejected frame. ``rx`` maps each identifier to its E2ERx;
    ``by_name(name)`` gives robot 1's.
    """

    def __init__(self, proto=None, max_delta=MAX_DELTA, resync_s=RESYNC_S):
        self.proto = proto or Protocol()
        self.max_delta, self.resync_s = max_delta, resync_s
        self.rx = {}

    def by_name(self, name, node=NODE_FW):
        return self._rx(self.proto.frame_id(name, node), name)

    def _rx(self, frame_id, name):
        rx = self.rx.get(frame_id)
        if rx is None:
            node = (self.proto.node_of(frame_id) or NODE_FW) if self.proto.is_node_addressed(name) else NODE_FW
            rx = self.rx[frame_id] = E2ERx(self.proto, name, self.max_delta, self.resync_s, node)
        return rx

    def feed(self, frame_id, data, now=None, name=None):
        name = name or self.proto.name_of(frame_id)
        if name is None:
            return None, None, "unknown"
        status = self._rx(frame_id, name).check(data, now)
        if status in REJECTED:
            return name, None, status
        return name, self.proto.decode(frame_id, data, check=False, name=name)[1], status
