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
