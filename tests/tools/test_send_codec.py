"""The generated-module codec of owmr.protocol against cantools on the same DBC.

owmr.protocol encodes and decodes from build/gen/owmr_protocol.py so that
``owmr send`` needs no cantools; cantools, reading the DBC itself, is the
reference here: same bytes, same values, same value types, for every message.
"""

import math
import random

import cantools
import pytest

from owmr import protocol as p

DB = cantools.database.load_file(p.DBC_PATH, strict=True)
PROTO = p.Protocol()


def _random_values(msg, rng):
    values = {}
    for s in msg.signals:
        raw_lo = math.ceil((s.minimum - s.offset) / s.scale - 1e-9)
        raw_hi = math.floor((s.maximum - s.offset) / s.scale + 1e-9)
        values[s.name] = s.conversion.raw_to_scaled(rng.randint(raw_lo, raw_hi), decode_choices=False)
    return values


@pytest.mark.parametrize("name", [m.name for m in DB.messages])
def test_encode_and_decode_equal_cantools(name):
    msg = DB.get_message_by_name(name)
    rng = random.Random(name)
    for _ in range(50):
        values = _random_values(msg, rng)
        counter = values.get("counter", 0)
        ours = PROTO.encode(name, values, counter=counter)
        theirs = bytearray(msg.encode(values, scaling=True, padding=False, strict=True))
        if PROTO.is_protected(name):
            theirs[-1] = p.frame_crc(PROTO.data_id(name), theirs)
            values["crc"] = theirs[-1]
        assert ours == bytes(theirs)
        decoded = PROTO.decode(msg.frame_id, ours)[1]
        expected = msg.decode(ours, decode_choices=False, scaling=True)
        assert decoded == expected
        assert [type(v) for v in decoded.values()] == [type(v) for v in expected.values()]


def test_truncated_frame_decodes_the_signals_it_holds():
    data = PROTO.encode(p.FW_STATUS, {k: 0 for k in PROTO.payload_signals(p.FW_STATUS)})
    got = PROTO.decode(PROTO.frame_id(p.FW_STATUS), data[:3], check=False)[1]
    theirs = DB.get_message_by_name(p.FW_STATUS).decode(data[:3], decode_choices=False, allow_truncated=True)
    assert got == theirs and len(got) < len(PROTO.signals(p.FW_STATUS))


def test_out_of_range_and_bad_values_are_refused():
    good = {"x": 0.0, "y": 0.0, "setpoint_id": 1}
    for key, value in (("x", 300.5), ("x", -301.0), ("x", float("nan")), ("x", float("inf")),
                       ("setpoint_id", "seven")):
        with pytest.raises(p.ProtocolError):
            PROTO.encode(p.POSE_SP_POS, {**good, key: value})
    with pytest.raises(p.ProtocolError, match="outside -300..300 m"):
        PROTO.encode(p.POSE_SP_POS, {**good, "x": 400})


def test_value_table_names_encode_like_their_numbers():
    base = {"enable": 1, "estop": 0, "reset": 0}
    assert PROTO.encode(p.MODE_CMD, {**base, "controller": "PID"}) == \
        PROTO.encode(p.MODE_CMD, {**base, "controller": p.CONTROLLER_PID})
    with pytest.raises(p.ProtocolError, match="one of BLS, PID"):
        PROTO.encode(p.MODE_CMD, {**base, "controller": "LQR"})


def test_names_units_and_value_tables_come_from_the_dbc():
    for m in DB.messages:
        for s in m.signals:
            assert PROTO.unit(m.name, s.name) == (s.unit or "")
            choices = PROTO.choices(m.name, s.name)
            assert choices == ({int(k): str(v) for k, v in s.choices.items()} if s.choices else None)
    rows = PROTO.describe(p.MODE_CMD, {"controller": 1, "enable": 1})
    assert rows == [("controller", 1, "", "PID"), ("enable", 1, "", None)]
    with pytest.raises(p.ProtocolError, match="signals: controller, enable"):
        PROTO.signal(p.MODE_CMD, "nope")


def test_crc8_table_matches_the_bitwise_definition():
    def bitwise(data):
        reg = 0xFF
        for byte in data:
            reg ^= byte
            for _ in range(8):
                reg = ((reg << 1) ^ 0x1D) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
        return reg ^ 0xFF

    rng = random.Random(1)
    for n in range(40):
        data = bytes(rng.randrange(256) for _ in range(n))
        assert p.crc8(data) == bitwise(data)
    assert p.crc8(b"123456789") == 0x4B
