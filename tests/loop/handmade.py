"""Frames built by hand, independently of owmr.protocol and cantools.

The bit layout is copied from docs/can-protocol.md (little-endian signals,
CRC in the last byte, alive counter in the low nibble of the byte before),
and the CRC is a plain bitwise CRC-8/SAE-J1850, so a mistake in the codec
and in these tests would have to agree to pass unnoticed. For the same reason
the identifiers and Data IDs of robot 1 are typed here from the table in
docs/can-protocol.md, not taken from the generated protocol module.
"""


def crc8_j1850(data):
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


assert crc8_j1850(b"123456789") == 0x4B


def seal(data_id, payload, counter):
    """payload (all bytes but the CRC) with the counter nibble set, plus the CRC byte."""
    body = bytearray(payload)
    body[-1] = (body[-1] & 0xF0) | (counter & 0x0F)
    crc = crc8_j1850(bytes([data_id & 0xFF, data_id >> 8]) + bytes(body))
    return bytes(body) + bytes([crc])


def pack_le(fields, nbytes):
    """fields: list of (start_bit, length, raw int); little-endian into nbytes."""
    value = 0
    for start, length, raw in fields:
        value |= (raw & ((1 << length) - 1)) << start
    return value.to_bytes(nbytes, "little")


def mode_cmd(controller=0, enable=1, estop=0, reset=0, counter=0):
    payload = pack_le([(0, 8, controller), (8, 1, enable), (9, 1, estop), (10, 1, reset)], 3)
    return 0x101, seal(0x1101, payload, counter)


def nmt_start(node=1, counter=0):
    return 0x000, seal(0x1000, pack_le([(0, 8, 1), (8, 8, node)], 3), counter)


def pose_sp_pos(x, y, sid, counter=0):
    payload = pack_le([(0, 20, round(x * 1000)), (20, 20, round(y * 1000)), (40, 8, sid)], 7)
    return 0x1C1, seal(0x11C1, payload, counter)


def pose_sp_head(theta, sid, counter=0):
    payload = pack_le([(0, 16, round(theta * 1000)), (16, 8, sid)], 4)
    return 0x1D1, seal(0x11D1, payload, counter)
