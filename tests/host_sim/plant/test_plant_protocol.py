"""The plant's protocol constants (host_sim/plant/proto.h) against the DBC.

proto.h names the frame IDs the plant sends and reads; the DBC is the single
source of truth, so each constant is checked against cantools' reading of
can_protocol/owmr.dbc, and the plant's Data ID rule (0x1000 | ID) against
the DBC's E2EDataID attributes.
"""

import os
import re

import pytest

cantools = pytest.importorskip("cantools")

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
PROTO_H = os.path.join(ROOT, "host_sim", "plant", "proto.h")
DBC = os.path.join(ROOT, "can_protocol", "owmr.dbc")

NAMES = {
    "NMT": "Nmt",
    "SYNC": "Sync",
    "EMCY_FW": "EmcyFw",
    "POSE_SP_POS": "PoseSpPos",
    "POSE_SP_HEAD": "PoseSpHead",
    "VEL_FF": "VelFf",
    "CMD_ACK": "CmdAck",
    "WHEEL_CMD1": "WheelCmd1",
    "WHEEL_FB1": "WheelFb1",
    "POSE_FB_POS": "PoseFbPos",
    "POSE_FB_HEAD": "PoseFbHead",
    "FW_STATUS": "FwStatus",
    "FW_DIAG": "FwDiag",
    "HB_FW": "HbFw",
    "HB_PLANT": "HbPlant",
}


@pytest.fixture(scope="module")
def ids():
    text = open(PROTO_H).read()
    return {m.group(1): int(m.group(2), 16) for m in re.finditer(r"#define PROTO_ID_(\w+) (0x[0-9A-Fa-f]+)u", text)}


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(DBC)


def test_every_id_matches_the_dbc(ids, db):
    assert set(ids) == set(NAMES)
    for const, name in NAMES.items():
        assert ids[const] == db.get_message_by_name(name).frame_id, const


def test_wheel_channels_are_consecutive(db):
    for kind in ("WheelCmd", "WheelFb"):
        base = db.get_message_by_name(f"{kind}1").frame_id
        for i in range(1, 5):
            m = db.get_message_by_name(f"{kind}{i}")
            assert m.frame_id == base + i - 1
            assert m.length == db.get_message_by_name(f"{kind}1").length


def test_data_id_rule_matches_the_dbc(db):
    for m in db.messages:
        attr = m.dbc.attributes.get("E2EDataID")
        if m.name == "Sync":
            assert attr is None or attr.value == 0
            continue
        assert attr.value == 0x1000 | m.frame_id, m.name


def test_signal_scales_the_plant_uses(db):
    # proto.c packs/unpacks raw values with these scales (and ranges).
    expect = {
        ("WheelCmd1", "speed"): 0.002,
        ("WheelFb1", "speed"): 0.002,
        ("PoseFbPos", "x"): 0.001,
        ("PoseFbPos", "y"): 0.001,
        ("PoseFbHead", "theta"): 0.001,
        ("PoseSpPos", "x"): 0.001,
        ("PoseSpHead", "theta"): 0.001,
        ("VelFf", "vx"): 0.001,
        ("VelFf", "omega"): 0.001,
    }
    for (msg, sig), scale in expect.items():
        s = db.get_message_by_name(msg).get_signal_by_name(sig)
        assert s.scale == scale and s.offset == 0, (msg, sig)
    assert db.get_message_by_name("PoseFbPos").get_signal_by_name("x").length == 20
    assert db.get_message_by_name("WheelFb1").get_signal_by_name("encoder").length == 16


# ---- the frames the plant packs, byte for byte against the shared vectors ----

import ctypes  # noqa: E402
import glob  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402

PROTO_LIB = os.path.join(ROOT, "build", "host_sim", "libowmr_plant_proto.so")


class Frame(ctypes.Structure):
    _fields_ = [("id", ctypes.c_uint32), ("dlc", ctypes.c_uint8), ("data", ctypes.c_uint8 * 8)]


@pytest.fixture(scope="module")
def lib():
    if not os.path.isfile(PROTO_LIB):
        pytest.fail(f"{PROTO_LIB} not built; run `make {os.path.relpath(PROTO_LIB, ROOT)}`")
    lib = ctypes.CDLL(PROTO_LIB)
    lib.proto_sizeof.restype = ctypes.c_size_t
    lib.proto_pack_wheel_fb.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_int64,
                                        ctypes.POINTER(Frame)]
    lib.proto_pack_pose_fb.argtypes = [ctypes.c_void_p, ctypes.c_double * 3, ctypes.c_uint8,
                                       ctypes.POINTER(Frame), ctypes.POINTER(Frame)]
    return lib


def vectors(*names):
    out = []
    for path in sorted(glob.glob(os.path.join(ROOT, "can_protocol", "vectors", "*.json"))):
        out += [v for v in json.load(open(path))["vectors"] if v["message"] in names]
    return out


def fresh(lib):
    buf = ctypes.create_string_buffer(lib.proto_sizeof())
    assert lib.proto_init(buf) == 0
    return buf


def frame_bytes(f):
    return bytes(f.data[: f.dlc])


def test_wheel_feedback_matches_vectors(lib):
    vecs = vectors("WheelFb1", "WheelFb2", "WheelFb3", "WheelFb4")
    assert vecs
    for v in vecs:
        wheel = int(v["message"][-1]) - 1
        proto = fresh(lib)
        f = Frame()
        for _ in range(v["physical"]["counter"]):  # the sender's counter starts at 0
            lib.proto_pack_wheel_fb(proto, wheel, 0.0, 0, ctypes.byref(f))
        lib.proto_pack_wheel_fb(proto, wheel, v["physical"]["speed"], v["raw"]["encoder"], ctypes.byref(f))
        assert f.id == v["frame_id"] and f.dlc == v["dlc"]
        assert frame_bytes(f).hex().upper() == v["data"], v


def test_pose_feedback_matches_vectors(lib):
    vecs = vectors("PoseFbPos", "PoseFbHead")
    assert vecs
    checked = 0
    for v in vecs:
        phys = v["physical"]
        if abs(phys.get("theta", 0.0)) > math.pi:
            # a raw edge of the signal (-3.142 < -pi): the plant sends a heading
            # wrapped into (-pi, pi], so it never produces this frame
            lib_theta = wrapped_raw(lib, phys["theta"])
            assert lib_theta == round(math.remainder(phys["theta"], 2 * math.pi) / 0.001)
            continue
        checked += 1
        proto = fresh(lib)
        pos, head = Frame(), Frame()
        pose = (ctypes.c_double * 3)(phys.get("x", 0.0), phys.get("y", 0.0), phys.get("theta", 0.0))
        for _ in range(phys["counter"]):
            lib.proto_pack_pose_fb(proto, pose, 0, ctypes.byref(pos), ctypes.byref(head))
        lib.proto_pack_pose_fb(proto, pose, phys["sample_id"], ctypes.byref(pos), ctypes.byref(head))
        f = pos if v["message"] == "PoseFbPos" else head
        assert f.id == v["frame_id"] and f.dlc == v["dlc"]
        assert frame_bytes(f).hex().upper() == v["data"], v
    assert checked >= len(vecs) - 1


def wrapped_raw(lib, theta):
    proto = fresh(lib)
    pos, head = Frame(), Frame()
    lib.proto_pack_pose_fb(proto, (ctypes.c_double * 3)(0.0, 0.0, theta), 0, ctypes.byref(pos), ctypes.byref(head))
    return int.from_bytes(bytes(head.data[:2]), "little", signed=True)
