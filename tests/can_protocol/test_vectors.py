"""The shared vectors and the DBC's E2E layout against owmr.protocol (cantools)."""

import glob
import json
import os
import random

import pytest
from crccheck.crc import Crc8SaeJ1850

from owmr import protocol as p

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
VECTOR_FILES = sorted(glob.glob(os.path.join(ROOT, "can_protocol", "vectors", "*.json")))
SEQUENCES_FILE = os.path.join(ROOT, "can_protocol", "vectors", "e2e_rx", "sequences.json")


def load_vectors():
    out = []
    for path in VECTOR_FILES:
        with open(path) as f:
            for i, v in enumerate(json.load(f)["vectors"]):
                out.append(pytest.param(v, id=f"{os.path.basename(path)}:{i}:{v['message']}"))
    return out


VECTORS = load_vectors()


@pytest.fixture(scope="module")
def proto():
    return p.Protocol()


def test_vectors_cover_every_message(proto):
    names = {v.values[0]["message"] for v in VECTORS}
    assert names == {m.name for m in proto.db.messages}


@pytest.mark.parametrize("v", VECTORS)
def test_vector_encode_decode(proto, v):
    name = v["message"]
    data = bytes.fromhex(v["data"])
    node = v.get("node", p.NODE_FW)
    assert proto.frame_id(name, node) == v["frame_id"]
    assert proto.data_id(name, node) == v["data_id"]
    assert proto.name_of(v["frame_id"]) == name
    phys = dict(v["physical"])
    counter = phys.pop("counter") if proto.is_protected(name) else 0
    if proto.is_protected(name):
        phys.pop("crc")
    # Encode: the E2E fields are filled by the helper.
    assert proto.encode(name, phys, counter, node) == data
    # Decode: checked, physical values within half a scale step.
    got_name, values = proto.decode(v["frame_id"], data)
    assert got_name == name
    msg = proto.message(name)
    for sig in msg.signals:
        assert values[sig.name] == pytest.approx(v["physical"][sig.name], abs=sig.scale / 2)
    # Raw values.
    raw = msg.decode(data, decode_choices=False, scaling=False)
    assert raw == v["raw"]


@pytest.mark.parametrize("v", VECTORS)
def test_vector_rejections(proto, v):
    name = v["message"]
    data = bytes.fromhex(v["data"])
    rx = p.E2ERx(proto, name, node=v.get("node", p.NODE_FW))
    if not proto.is_protected(name):
        assert rx.check(data, now=0.0) == p.OK
        return
    assert rx.check(data, now=0.0) == p.OK_INITIAL
    assert rx.check(data, now=0.1) == "repeated"
    assert rx.check(data[:-1], now=0.2) == "dlc"
    assert rx.check(data + b"\0", now=0.2) == "dlc"
    for i in range(len(data)):
        bad = bytearray(data)
        bad[i] ^= 0x10
        assert rx.check(bytes(bad), now=0.3) == "crc"
        with pytest.raises(p.E2EError) as exc:
            proto.decode(v["frame_id"], bytes(bad))
        assert exc.value.reason == "crc"
    assert rx.counts == {"ok": 0, "lost": 0, "initial": 1, "dlc": 2, "crc": len(data), "repeated": 1, "jump": 0}


def test_dbc_e2e_layout(proto):
    """Every message but Sync: crc is the last byte, counter the low nibble of the one before,
    the Data ID one offset from the identifier for every message and robot (the vectors, packed
    independently, pin its value), unique; DLC <= 8, 11-bit ids."""
    seen, offsets = set(), set()
    for m in proto.db.messages:
        assert m.frame_id < 0x800 and not m.is_extended_frame and 1 <= m.length <= 8
        sig = {s.name: s for s in m.signals}
        if m.name == p.SYNC:
            assert m.frame_id == p.SYNC_ID and m.length == 1 and proto.data_id(m.name) is None
            continue
        nodes = range(p.NODE_ID_MIN, p.NODE_ID_MAX + 1) if proto.is_node_addressed(m.name) else [p.NODE_FW]
        for node in nodes:
            data_id = proto.data_id(m.name, node)
            offsets.add(data_id - proto.frame_id(m.name, node))
            assert data_id not in seen, (m.name, node)
            seen.add(data_id)
        assert (sig["crc"].start, sig["crc"].length) == (8 * (m.length - 1), 8)
        assert (sig["counter"].start, sig["counter"].length) == (8 * (m.length - 2), 4)
        for s in m.signals:
            assert s.byte_order == "little_endian"
            if s.name != "crc":
                assert s.start + s.length <= 8 * (m.length - 1), f"{m.name}.{s.name} overlaps the CRC"
    assert proto.frame_id(p.HB_FW) == p.heartbeat_id(p.NODE_FW)
    assert proto.frame_id(p.HB_CMD) == p.heartbeat_id(p.NODE_COMMANDER)
    assert proto.frame_id(p.HB_PLANT) == p.heartbeat_id(p.NODE_PLANT)
    assert proto.frame_id(p.EMCY_FW) == p.emcy_id(p.NODE_FW)
    assert proto.frame_id(p.NMT) == p.NMT_ID
    assert len(offsets) == 1, offsets


def test_setpoint_resolution_and_range(proto):
    for name, sig_names in ((p.POSE_SP_POS, ("x", "y")),):
        for s in proto.message(name).signals:
            if s.name in sig_names:
                assert s.scale <= 0.001 and s.minimum <= -300 and s.maximum >= 300
    theta = next(s for s in proto.message(p.POSE_SP_HEAD).signals if s.name == "theta")
    assert theta.scale <= 0.001 and theta.minimum <= -3.1416 + 0.001 and theta.maximum >= 3.1416 - 0.001


def test_robot_share_resolution_and_range(proto):
    """The share's positions are PoseFbPos's (1 mm, +-524.288 m), its velocity VelFf's (1 mm/s):
    an 80 m x 60 m warehouse and the parking lot fit with room, wherever their origin is."""
    def sig(name, signal):
        return next(s for s in proto.message(name).signals if s.name == signal)

    for name in (p.ROBOT_SHARE_POSE, p.ROBOT_SHARE_GOAL):
        for axis in ("x", "y"):
            s, ref = sig(name, axis), sig(p.POSE_FB_POS, axis)
            assert (s.length, s.is_signed, s.scale, s.minimum, s.maximum) == \
                (ref.length, ref.is_signed, ref.scale, ref.minimum, ref.maximum)
            assert s.scale <= 0.001 and s.minimum <= -80 and s.maximum >= 80
    for axis in ("vx", "vy"):
        s, ref = sig(p.ROBOT_SHARE_VEL, axis), sig(p.VEL_FF, axis)
        assert (s.length, s.scale, s.minimum, s.maximum) == (ref.length, ref.scale, ref.minimum, ref.maximum)
    # The two halves of one step carry the same 8-bit step; the goal its own id.
    assert sig(p.ROBOT_SHARE_POSE, "step").length == sig(p.ROBOT_SHARE_VEL, "step").length == 8
    assert sig(p.ROBOT_SHARE_GOAL, "goal_id").length == 8
    # The velocity half is as short as its content: 2 x 16 + 8 bits, counter and CRC in 7 bytes.
    assert proto.message(p.ROBOT_SHARE_VEL).length == 7


def test_robot_share_priority(proto):
    """For every robot, the share yields to every control, command, status and telemetry frame
    of every robot (lower priority = higher identifier) and goes before the heartbeats; it is
    never a frame the firmware receives."""
    shares = (p.ROBOT_SHARE_POSE, p.ROBOT_SHARE_VEL, p.ROBOT_SHARE_GOAL)
    nodes = range(p.NODE_ID_MIN, p.NODE_ID_MAX + 1)
    heartbeats = {p.HB_FW, p.HB_CMD, p.HB_PLANT}
    others = [m.name for m in proto.db.messages if m.name not in shares and m.name not in heartbeats]
    lowest_share = min(proto.frame_id(s, k) for s in shares for k in nodes)
    highest_share = max(proto.frame_id(s, k) for s in shares for k in nodes)
    assert max(proto.frame_id(o, k) for o in others for k in nodes) < lowest_share
    assert highest_share < min(proto.frame_id(h, k) for h in heartbeats for k in nodes)
    # The Data ID sits where every protected message's does, one offset from its identifier.
    offset = proto.data_id(p.MODE_CMD) - proto.frame_id(p.MODE_CMD)
    for s in shares:
        msg = proto.message(s)
        assert msg.senders == ["COMMANDER"]
        assert all(set(sg.receivers) == {"COMMANDER", "PLANT"} for sg in msg.signals)
        assert proto.data_id(s, 9) - proto.frame_id(s, 9) == offset
        assert proto.name_of(proto.frame_id(s, 9)) == s and proto.node_of(proto.frame_id(s, 9)) == 9


def test_robot_share_of_another_robot_fails_robot_1s_check(proto):
    """A share of robot 2 read as robot 1's: the Data ID differs, so the CRC fails."""
    values = {"x": 40.0, "y": 30.0, "step": 3}
    data = proto.encode(p.ROBOT_SHARE_POSE, values, counter=5, node=2)
    rx2, rx1 = p.E2ERx(proto, p.ROBOT_SHARE_POSE, node=2), p.E2ERx(proto, p.ROBOT_SHARE_POSE)
    assert rx2.check(data, now=0.0) == p.OK_INITIAL
    assert rx1.check(data, now=0.0) == "crc"
    name, got = proto.decode(proto.frame_id(p.ROBOT_SHARE_POSE, 2), data)
    assert name == p.ROBOT_SHARE_POSE and (got["x"], got["y"], got["step"]) == (40.0, 30.0, 3)


def test_crc8_check_value_and_against_crccheck():
    assert p.crc8(b"123456789") == 0x4B
    rng = random.Random(7)
    for _ in range(300):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 12)))
        assert p.crc8(data) == Crc8SaeJ1850.calc(data)


def test_receiver_counter_rules(proto):
    tx = p.E2ETx(proto, p.WHEEL_CMD[0], counter=14)
    rx = p.E2ERx(proto, p.WHEEL_CMD[0])
    vals = {"speed": 1.0, "sync_counter": 1, "node_state": 2}
    frames = [tx.encode(vals)[1] for _ in range(6)]  # counters 14, 15, 0, 1, 2, 3
    assert rx.check(frames[0], 0.0) == p.OK_INITIAL
    assert rx.check(frames[1], 0.01) == p.OK  # 14 -> 15
    assert rx.check(frames[3], 0.02) == p.OK_LOST  # 15 -> 1 over the wrap: one lost
    assert rx.check(frames[3], 0.03) == "repeated"
    # Silence longer than the resync time reopens nothing: still a repeat.
    late = 10 * p.RESYNC_S
    assert rx.check(frames[3], late) == "repeated"
    # A late frame (1 -> 0, a step of 15) does not move the window: 2 follows on from 1.
    assert rx.check(frames[2], late + 0.01) == "jump"
    assert rx.last_counter == 1
    assert rx.check(frames[4], late + 0.02) == p.OK
    assert rx.check(frames[5], late + 0.03) == p.OK
    assert rx.counts == {"ok": 3, "lost": 1, "initial": 1, "dlc": 0, "crc": 0, "repeated": 2, "jump": 1}


def load_sequences():
    with open(SEQUENCES_FILE) as f:
        doc = json.load(f)
    return doc, [pytest.param(s, id=s["name"]) for s in doc["sequences"]]


SEQ_DOC, SEQUENCES = load_sequences()


def test_sequences_are_for_the_dbcs_defaults_and_message(proto):
    """The sequences' message and defaults are the DBC's, so they test the receiver as deployed."""
    assert proto.data_id(SEQ_DOC["message"]) == SEQ_DOC["data_id"]
    assert proto.message(SEQ_DOC["message"]).length == SEQ_DOC["dlc"]
    assert SEQ_DOC["defaults"] == {"max_delta": p.MAX_DELTA, "sync_counter": p.SYNC_COUNTER,
                                   "resync_ms": round(p.RESYNC_S * 1000)}
    assert len(SEQUENCES) >= 10


def sequence_frame(index, counter, dlc, data_id):
    """The frame of step ``index``: its step number in the payload, as the Unity suite builds it."""
    data = bytearray((index + b) & 0xFF for b in range(dlc - 2)) + bytearray(2)
    data[-2] = counter
    data[-1] = p.frame_crc(data_id, data)
    return bytes(data)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_receiver_sequence(proto, seq):
    """The shared receiver sequences, step by step (the Unity suite runs them against e2e.c).
    Times stay in ms: the receiver only compares differences with resync_s."""
    cfg = dict(SEQ_DOC["defaults"], **seq.get("config", {}))
    rx = p.E2ERx(proto, SEQ_DOC["message"], max_delta=cfg["max_delta"], resync_s=cfg["resync_ms"],
                 sync_counter=cfg["sync_counter"])
    wraps, prev = 0, 0
    for i, step in enumerate(seq["steps"]):
        # The C side's clock is a free-running 32-bit ms count; Python's is monotonic.
        if step["t"] + wraps < prev:
            wraps += 2**32
        prev = step["t"] + wraps
        if step.get("resync"):
            rx.resync()
            continue
        data = sequence_frame(i, step["c"], SEQ_DOC["dlc"], SEQ_DOC["data_id"])
        if step.get("frame") == "bad_crc":
            data = data[:-1] + bytes([data[-1] ^ 1])
        elif step.get("frame") == "short":
            data = data[:-1]
        assert rx.check(data, prev) == step["expect"], f"{seq['name']}, step {i} (counter {step['c']})"


def test_encode_rejects_bad_input(proto):
    with pytest.raises(p.ProtocolError):
        proto.encode(p.POSE_SP_POS, {"x": 300.001, "y": 0, "setpoint_id": 0})
    with pytest.raises(p.ProtocolError):
        proto.encode(p.POSE_SP_POS, {"x": 0, "setpoint_id": 0})
    with pytest.raises(p.ProtocolError):
        proto.encode(p.POSE_SP_POS, {"x": 0, "y": 0, "setpoint_id": 0, "z": 1})
    with pytest.raises(p.ProtocolError):
        proto.decode(0x7FF, b"\0")
    with pytest.raises(p.E2EError):
        proto.decode(p.SYNC_ID, b"")


def test_receiver_feed_and_heartbeat_of_other_node(proto):
    rx = p.E2EReceiver(proto)
    # Robot 9's commander heartbeat: CANopen node 16 + 9, identifier 0x719.
    msg = proto.can_message(p.HB_CMD, {"nmt_state": 5, "node_state": 0}, counter=3, node=9)
    assert msg.arbitration_id == p.heartbeat_id(9 + p.COMMANDER_NODE_OFFSET) == 0x719
    name, values, status = rx.feed(msg.arbitration_id, msg.data, 0.0)
    assert (name, values["nmt_state"], values["counter"], status) == (p.HB_CMD, 5, 3, p.OK_INITIAL)
    # Robot 1's receiver rejects robot 9's frame: the Data ID differs.
    assert rx.feed(proto.frame_id(p.HB_CMD), msg.data, 0.0)[2] == "crc"
    # Node id 0 and unused function codes are no message.
    assert rx.feed(0x710, msg.data, 0.0) == (None, None, "unknown")
    assert rx.feed(0x7F1, msg.data, 0.0) == (None, None, "unknown")
    assert p.next_sync_counter(240) == 1 and p.next_sync_counter(0) == 1 and p.next_sync_counter(7) == 8
