"""The owmr CAN protocol in Python: the DBC, node ids and E2E protection.

The DBC (``can_protocol/owmr.dbc``) is the single source of truth; this module
loads it with cantools and adds what a DBC cannot say: the E2E fields (CRC and
alive counter, docs/can-protocol.md) and the node-relative identifiers.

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
raises E2EError, ``crc8(data)`` is CRC-8/SAE-J1850.
"""

import enum
import os
import time

import cantools

from .errors import OwmrError

# ---- the DBC ----------------------------------------------------------------

DBC_PATH = os.path.normpath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "can_protocol", "owmr.dbc")
)

# ---- node ids (CANopen) ------------------------------------------------------

NODE_FW = 0x01
NODE_COMMANDER = 0x02
NODE_PLANT = 0x03

NMT_ID = 0x000
SYNC_ID = 0x080
EMCY_BASE = 0x080
HEARTBEAT_BASE = 0x700


def heartbeat_id(node):
    """CANopen heartbeat identifier of a node: 0x700 + node id."""
    return HEARTBEAT_BASE + _node(node)


def emcy_id(node):
    """CANopen EMCY identifier of a node: 0x080 + node id."""
    return EMCY_BASE + _node(node)


def _node(node):
    if not 1 <= int(node) <= 127:
        raise ValueError(f"CANopen node id must be 1..127, not {node}")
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
WHEEL_CMD = ("WheelCmd1", "WheelCmd2", "WheelCmd3", "WheelCmd4")
WHEEL_FB = ("WheelFb1", "WheelFb2", "WheelFb3", "WheelFb4")
POSE_FB_POS = "PoseFbPos"
POSE_FB_HEAD = "PoseFbHead"
FW_STATUS = "FwStatus"
FW_DIAG = "FwDiag"
TELEM_ERR = "TelemErr"
TELEM_V = "TelemV"
TELEM_W = "TelemW"
HB_FW = "HbFw"
HB_CMD = "HbCmd"
HB_PLANT = "HbPlant"

# ---- enumerations ---------------------------------------------------------------


class NodeState(enum.IntEnum):
    """The firmware's node state (FwStatus.node_state, HbFw.node_state)."""

    BOOT = 0
    PRE_OPERATIONAL = 1
    OPERATIONAL = 2
    STOPPED = 3
    FAULT = 4
    ESTOP = 5


class NmtState(enum.IntEnum):
    """CANopen NMT state in byte 0 of a heartbeat."""

    BOOT_UP = 0x00
    STOPPED = 0x04
    OPERATIONAL = 0x05
    PRE_OPERATIONAL = 0x7F


class NmtCommand(enum.IntEnum):
    """CANopen NMT command specifiers (Nmt.command)."""

    START = 0x01
    STOP = 0x02
    ENTER_PRE_OPERATIONAL = 0x80
    RESET_NODE = 0x81
    RESET_COMMUNICATION = 0x82


CONTROLLER_BLS = 0
CONTROLLER_PID = 1
CONTROLLERS = {"bls": CONTROLLER_BLS, "pid": CONTROLLER_PID}

# FwStatus.faults bits.
FAULT_POSE_TIMEOUT = 1 << 0
FAULT_WHEEL_TIMEOUT = 1 << 1
FAULT_CMD_TIMEOUT = 1 << 2
FAULT_ESTOP = 1 << 3
FAULT_CAN_ERROR = 1 << 4
FAULT_OVERRUN = 1 << 5
FAULT_TX_DROP = 1 << 6
FAULT_INTERNAL = 1 << 7
FAULT_NAMES = {
    FAULT_POSE_TIMEOUT: "pose-timeout",
    FAULT_WHEEL_TIMEOUT: "wheel-timeout",
    FAULT_CMD_TIMEOUT: "cmd-timeout",
    FAULT_ESTOP: "estop",
    FAULT_CAN_ERROR: "can-error",
    FAULT_OVERRUN: "overrun",
    FAULT_TX_DROP: "tx-drop",
    FAULT_INTERNAL: "internal",
}

SYNC_COUNTER_MAX = 240  # CANopen SYNC counter 1..240, wraps 240 -> 1


def next_sync_counter(counter):
    """The SYNC counter after ``counter`` (1..240, wrapping; 0 starts at 1)."""
    return 1 if counter >= SYNC_COUNTER_MAX or counter < 1 else counter + 1


# ---- E2E -------------------------------------------------------------------------

CRC8_POLY = 0x1D
CRC8_INIT = 0xFF
CRC8_XOROUT = 0xFF
COUNTER_MOD = 16
MAX_DELTA = 2
RESYNC_S = 1.0
E2E_SIGNALS = ("counter", "crc")


def crc8(data, crc=CRC8_INIT, final=True):
    """CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF); check value 0x4B."""
    for byte in bytes(data):
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ CRC8_POLY) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ CRC8_XOROUT if final else crc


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
    """The DBC with E2E-aware encode and decode.

    ``db`` is the cantools database. Messages are named as in the DBC
    (the constants above). Heartbeat and EMCY frames of the default node ids
    decode by their DBC identifiers.
    """

    def __init__(self, dbc_path=DBC_PATH):
        try:
            self.db = cantools.database.load_file(dbc_path, strict=True)
        except (OSError, cantools.database.UnsupportedDatabaseFormatError) as exc:
            raise OwmrError(f"cannot load the CAN database {dbc_path}: {exc}") from exc
        self.dbc_path = dbc_path
        self._by_name = {m.name: m for m in self.db.messages}
        self._by_id = {m.frame_id: m for m in self.db.messages}

    # -- lookup --
    def message(self, name):
        """The cantools Message called ``name``."""
        try:
            return self._by_name[name]
        except KeyError:
            raise ProtocolError(f"no message {name!r} in {os.path.basename(self.dbc_path)}") from None

    def frame_id(self, name):
        return self.message(name).frame_id

    def name_of(self, frame_id):
        """The message name of an identifier, or None."""
        m = self._by_id.get(frame_id)
        return m.name if m else None

    def data_id(self, name):
        """The implicit E2E Data ID of a message, or None (Sync)."""
        attr = self.message(name).dbc.attributes.get("E2EDataID")
        return attr.value if attr is not None and attr.value else None

    def is_protected(self, name):
        return self.data_id(name) is not None

    def payload_signals(self, name):
        """Signal names of a message other than the E2E fields."""
        protected = self.is_protected(name)
        return [s.name for s in self.message(name).signals if not (protected and s.name in E2E_SIGNALS)]

    # -- encode / decode --
    def encode(self, name, values, counter=0):
        """The payload bytes of ``name`` with physical ``values``.

        Every non-E2E signal must be given. For protected messages ``counter``
        (0..15) is written and the CRC computed; values outside the DBC range
        raise ProtocolError.
        """
        m = self.message(name)
        values = dict(values)
        protected = self.is_protected(name)
        if protected:
            for key in E2E_SIGNALS:
                values.pop(key, None)
            values["counter"] = int(counter) % COUNTER_MOD
            values["crc"] = 0
        missing = [s.name for s in m.signals if s.name not in values]
        if missing:
            raise ProtocolError(f"{name}: missing signal(s) {', '.join(missing)}")
        unknown = sorted(set(values) - {s.name for s in m.signals})
        if unknown:
            raise ProtocolError(f"{name}: unknown signal(s) {', '.join(unknown)}")
        try:
            data = bytearray(m.encode(values, scaling=True, padding=False, strict=True))
        except (cantools.database.EncodeError, ValueError, KeyError) as exc:
            raise ProtocolError(f"{name}: {exc}") from exc
        if protected:
            data[-1] = frame_crc(self.data_id(name), data)
        return bytes(data)

    def decode(self, frame_id, data, check=True, name=None):
        """(name, physical values) of a frame; the E2E fields are kept in values.

        ``name`` decodes a frame sent on a moved identifier (e.g. a heartbeat
        of another node id). With ``check`` a wrong DLC or CRC raises E2EError;
        an unknown identifier raises ProtocolError.
        """
        m = self.message(name) if name else self._by_id.get(frame_id)
        if m is None:
            raise ProtocolError(f"unknown CAN identifier 0x{frame_id:03X}")
        data = bytes(data)
        if check:
            if len(data) != m.length:
                raise E2EError(f"{m.name}: DLC {len(data)}, expected {m.length}", "dlc")
            data_id = self.data_id(m.name)
            if data_id is not None and frame_crc(data_id, data) != data[-1]:
                raise E2EError(f"{m.name}: bad CRC 0x{data[-1]:02X}", "crc")
        try:
            values = m.decode(data, decode_choices=False, scaling=True, allow_truncated=not check)
        except (cantools.database.DecodeError, ValueError) as exc:
            raise ProtocolError(f"{m.name}: {exc}") from exc
        return m.name, values

    def can_message(self, name, values, counter=0, frame_id=None):
        """A python-can Message carrying ``encode(name, values, counter)``."""
        import can

        return can.Message(
            arbitration_id=self.frame_id(name) if frame_id is None else frame_id,
            data=self.encode(name, values, counter),
            is_extended_id=False,
        )


class E2ETx:
    """Sender side of one message: encodes with a counter that advances per frame."""

    def __init__(self, proto, name, counter=0, frame_id=None):
        self.proto = proto
        self.name = name
        self.counter = int(counter) % COUNTER_MOD
        self.frame_id = proto.frame_id(name) if frame_id is None else frame_id

    def encode(self, values):
        """(frame_id, payload bytes) of the next frame."""
        data = self.proto.encode(self.name, values, self.counter)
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
    """Receiver side of one message, with the firmware's rules (docs/can-protocol.md).

    ``check(data, now)`` returns "ok", "lost" or "initial" (accepted) or "dlc",
    "crc", "repeated", "jump" (rejected) and counts each in ``counts``.
    ``now`` is a monotonic time in seconds (default time.monotonic()).
    """

    def __init__(self, proto, name, max_delta=MAX_DELTA, resync_s=RESYNC_S):
        self.proto = proto
        self.name = name
        self.length = proto.message(name).length
        self.data_id = proto.data_id(name)
        self.max_delta = max_delta
        self.resync_s = resync_s
        self.synced = False
        self.last_counter = 0
        self.last_time = 0.0
        self.counts = {k: 0 for k in (OK, OK_LOST, OK_INITIAL) + REJECTED}
        self.lost = 0

    def resync(self):
        self.synced = False

    def check(self, data, now=None):
        status = self._check(bytes(data), time.monotonic() if now is None else now)
        self.counts[status] += 1
        return status

    def _check(self, data, now):
        if len(data) != self.length:
            return "dlc"
        if self.data_id is None:
            return OK
        if frame_crc(self.data_id, data) != data[-1]:
            return "crc"
        counter = frame_counter(data)
        if self.synced and self.resync_s and now - self.last_time >= self.resync_s:
            self.synced = False
        if not self.synced:
            self.synced, self.last_counter, self.last_time = True, counter, now
            return OK_INITIAL
        delta = (counter - self.last_counter) % COUNTER_MOD
        if delta == 0:
            return "repeated"
        self.last_counter = counter
        if delta > self.max_delta:
            return "jump"
        self.last_time = now
        if delta > 1:
            self.lost += delta - 1
            return OK_LOST
        return OK


class E2EReceiver:
    """One E2ERx per message of the DBC; ``feed`` checks and decodes a frame.

    Returns (name, values, status): name None for an unknown identifier,
    values None for a rejected frame.
    """

    def __init__(self, proto=None, max_delta=MAX_DELTA, resync_s=RESYNC_S):
        self.proto = proto or Protocol()
        self.rx = {m.name: E2ERx(self.proto, m.name, max_delta, resync_s) for m in self.proto.db.messages}

    def feed(self, frame_id, data, now=None, name=None):
        name = name or self.proto.name_of(frame_id)
        if name is None:
            return None, None, "unknown"
        status = self.rx[name].check(data, now)
        if status in REJECTED:
            return name, None, status
        return name, self.proto.decode(frame_id, data, check=False, name=name)[1], status
