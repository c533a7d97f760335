#!/usr/bin/env python3
"""Writes what cantools does not emit from the DBC: one C header, one Python module.

cantools generates the codec (build/gen/owmr.{c,h}: pack, unpack, range
checks). This generator adds the protocol facts around it, read from
can_protocol/owmr.dbc with cantools:

- the bit rate, and the node ids of the nodes (BU_ NodeId);
- the identifier rule of node-addressed messages (CANopen's function code
  plus node id, NodeIdBits wide), as a macro per message taking the node id,
  and the E2E Data ID that moves with it;
- the DLC and the cycle time (GenMsgCycleTime) of every message;
- per signal everything a codec needs (start bit, length, signedness,
  scale, offset, physical and raw limits, unit, value table), so that
  owmr.protocol encodes and decodes frames from this module alone, without
  cantools or the DBC at run time; its scale also as an integer count per
  unit where it is 1/n;
- per message its receivers and whether it carries the E2E fields (counter
  and CRC, with the Data ID);
- the value tables (VAL_TABLE_) as named constants: node states, NMT states
  and commands, controllers, fault bits, EMCY codes, config parameters;
- the E2E parameters (E2EMaxDeltaCounter, E2EResyncMs, E2ESyncCounter).

The DBC is checked on the way: a node-addressed message must be listed with
the identifier and Data ID of node 1, every signal's VAL_ must equal a named
value table, Data IDs must be unique for every node id, a protected message
must have both E2E fields, and every signal must be one the Python codec
packs (little-endian integers, no multiplexing). A violation is an error
naming the message.

Usage: gen_protocol.py DBC OUT.h OUT.py
"""

import os
import py_compile
import re
import sys
from fractions import Fraction

import cantools

LISTED_NODE = 1  # node-addressed messages are listed with node 1's identifier
E2E_SIGNALS = ("counter", "crc")  # the E2E fields of a protected message


class DbcError(Exception):
    pass


def snake(name):
    name = re.sub(r"(.)([A-Z][a-z]+)", r"\1_\2", name)
    return re.sub(r"([a-z0-9])([A-Z])", r"\1_\2", name).lower()


def ident(text):
    """A C identifier part from a value-table entry name."""
    return re.sub(r"[^0-9A-Za-z]+", "_", text).strip("_").upper()


def attr(obj, name, default=None):
    a = obj.dbc.attributes.get(name) if obj.dbc else None
    return a.value if a is not None else default


def load(dbc_path):
    """The protocol facts of the DBC as plain data (what both outputs are written from)."""
    db = cantools.database.load_file(dbc_path, strict=True)
    bits = attr(db, "NodeIdBits")
    if not isinstance(bits, int) or not 1 <= bits <= 7:
        raise DbcError("global attribute NodeIdBits must be an integer 1..7")
    mask = (1 << bits) - 1
    nodes = {n.name: attr(n, "NodeId") for n in db.nodes}
    tables = {name: {int(k): str(v) for k, v in values.items()} for name, values in db.dbc.value_tables.items()}
    messages = []
    data_ids = {}
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        addressed = bool(attr(m, "NodeAddressed", 0))
        data_id = attr(m, "E2EDataID", 0) or None
        entry = {
            "name": m.name,
            "c": snake(m.name).upper(),
            "frame_id": m.frame_id,
            "node_addressed": addressed,
            "fc": m.frame_id >> bits if addressed else None,
            "dlc": m.length,
            "cycle_ms": attr(m, "GenMsgCycleTime", 0),
            "data_id": data_id,
            "senders": list(m.senders),
            "receivers": sorted({r for s in m.signals for r in s.receivers}),
            "protected": data_id is not None,
            "signals": [],
        }
        if data_id is not None and not set(E2E_SIGNALS) <= {s.name for s in m.signals}:
            raise DbcError(f"{m.name}: has an E2EDataID, so it needs the signals {' and '.join(E2E_SIGNALS)}")
        if addressed and m.frame_id & mask != LISTED_NODE:
            raise DbcError(f"{m.name}: node-addressed, so it must be listed with node {LISTED_NODE}'s "
                           f"identifier, not 0x{m.frame_id:03X}")
        if addressed and data_id is not None and data_id & mask != LISTED_NODE:
            raise DbcError(f"{m.name}: node-addressed, so its E2EDataID must be node {LISTED_NODE}'s")
        if data_id is not None:
            for node in range(1, mask + 1) if addressed else [None]:
                key = data_id - LISTED_NODE + node if addressed else data_id
                if key in data_ids:
                    raise DbcError(f"{m.name}: E2E Data ID 0x{key:04X} also belongs to {data_ids[key]}")
                data_ids[key] = m.name
        for s in m.signals:
            if s.byte_order != "little_endian" or s.is_float or s.is_multiplexer or s.multiplexer_ids:
                raise DbcError(f"{m.name}.{s.name}: only little-endian integer signals without "
                               f"multiplexing are supported")
            scale = Fraction(str(s.scale))
            raw_min = round((Fraction(str(s.minimum)) - Fraction(str(s.offset))) / scale)
            raw_max = round((Fraction(str(s.maximum)) - Fraction(str(s.offset))) / scale)
            table = None
            if s.choices:
                choices = {int(k): str(v) for k, v in s.choices.items()}
                table = next((t for t, vals in tables.items() if vals == choices), None)
                if table is None:
                    raise DbcError(f"{m.name}.{s.name}: its VAL_ equals no VAL_TABLE_")
            entry["signals"].append({
                "name": s.name,
                "start": s.start,
                "length": s.length,
                "signed": s.is_signed,
                "scale": float(s.scale),
                "offset": float(s.offset),
                # Scale and offset both integers: decoded values are ints, as cantools gives them.
                "integer": scale.denominator == 1 and Fraction(str(s.offset)).denominator == 1,
                "per_unit": int(1 / scale) if scale != 0 and (1 / scale).denominator == 1 else None,
                "minimum": float(s.minimum),
                "maximum": float(s.maximum),
                "raw_min": int(raw_min),
                "raw_max": int(raw_max),
                "unit": s.unit or "",
                "table": table,
            })
        messages.append(entry)
    return {
        "bitrate": attr(db, "Baudrate"),
        "node_id_bits": bits,
        "nodes": nodes,
        "tables": tables,
        "e2e_max_delta": attr(db, "E2EMaxDeltaCounter"),
        "e2e_resync_ms": attr(db, "E2EResyncMs"),
        "e2e_sync_counter": attr(db, "E2ESyncCounter"),
        "messages": messages,
    }


def c_header(p, source):
    bits = p["node_id_bits"]
    out = [
        f"/* Generated by can_protocol/tools/gen_protocol.py from {source}. Do not edit. */",
        "#ifndef OWMR_PROTOCOL_H",
        "#define OWMR_PROTOCOL_H",
        "",
        "#include <stdint.h>",
        "",
        "/* ---- bus and nodes ---- */",
        f"#define OWMR_BITRATE {p['bitrate']}u",
        f"#define OWMR_NODE_ID_BITS {bits}u",
        f"#define OWMR_NODE_ID_MASK 0x{(1 << bits) - 1:02X}u",
        "#define OWMR_NODE_ID_MIN 1u",
        f"#define OWMR_NODE_ID_MAX {(1 << bits) - 1}u",
    ]
    for name, nid in p["nodes"].items():
        out.append(f"#define OWMR_NODE_ID_{ident(name)} {nid}u")
    out += [
        "/** The commander of robot (firmware node) k has node id k + this. */",
        f"#define OWMR_COMMANDER_NODE_OFFSET {p['nodes']['COMMANDER'] - p['nodes']['FW']}u",
        "",
        "/** Identifier of a node-addressed message: function code plus node id (CANopen's rule). */",
        "#define OWMR_FRAME_ID(fc, node) \\",
        "    ((uint16_t)(((uint32_t)(fc) << OWMR_NODE_ID_BITS) | ((uint32_t)(node) & OWMR_NODE_ID_MASK)))",
        "/** Function code of an identifier. */",
        "#define OWMR_FRAME_FC(id) ((uint16_t)((uint32_t)(id) >> OWMR_NODE_ID_BITS))",
        "/** Node id of an identifier of a node-addressed message. */",
        "#define OWMR_FRAME_NODE(id) ((uint8_t)((uint32_t)(id) & OWMR_NODE_ID_MASK))",
        "",
        "/* ---- E2E ---- */",
        f"#define OWMR_E2E_MAX_DELTA {p['e2e_max_delta']}u",
        f"#define OWMR_E2E_RESYNC_MS {p['e2e_resync_ms']}u",
        f"#define OWMR_E2E_SYNC_COUNTER {p['e2e_sync_counter']}u",
        "",
        "/* ---- messages ---- */",
    ]
    for m in p["messages"]:
        c = f"OWMR_{m['c']}"
        out.append(f"/* {m['name']} */")
        if m["node_addressed"]:
            out.append(f"#define {c}_FC 0x{m['fc']:02X}u")
            out.append(f"#define {c}_ID(node) OWMR_FRAME_ID({c}_FC, node)")
            if m["data_id"] is not None:
                out.append(f"#define {c}_DATA_ID(node) ((uint16_t)({m['data_id'] - LISTED_NODE}u + "
                           f"((uint32_t)(node) & OWMR_NODE_ID_MASK)))")
        else:
            out.append(f"#define {c}_ID 0x{m['frame_id']:03X}u")
            if m["data_id"] is not None:
                out.append(f"#define {c}_DATA_ID {m['data_id']}u")
        out.append(f"#define {c}_DLC {m['dlc']}u")
        out.append(f"#define {c}_CYCLE_MS {m['cycle_ms']}u")
        for s in m["signals"]:
            if m["data_id"] is not None and s["name"] in E2E_SIGNALS:
                continue
            sc = f"{c}_{s['name'].upper()}"
            if s["scale"] != 1.0:
                out.append(f"#define {sc}_SCALE {s['scale']!r} /* host code only */")
            if s["per_unit"] is not None and s["per_unit"] != 1:
                out.append(f"#define {sc}_PER_UNIT {s['per_unit']}")
            out.append(f"#define {sc}_RAW_MIN ({s['raw_min']})")
            out.append(f"#define {sc}_RAW_MAX ({s['raw_max']})")
    out += ["", "/* ---- value tables ---- */"]
    for table, values in p["tables"].items():
        prefix = f"OWMR_{snake(table).upper()}"
        out.append(f"/* {table} */")
        for v, name in values.items():
            out.append(f"#define {prefix}_{ident(name)} 0x{v:X}u")
        if sorted(values) == list(range(len(values))):
            out.append(f"#define {prefix}_COUNT {len(values)}u")
    out += ["", "#endif /* OWMR_PROTOCOL_H */", ""]
    return "\n".join(out)


def py_module(p, source):
    import pprint

    body = pprint.pformat(p, width=100, sort_dicts=False)
    return (
        f'"""The owmr CAN protocol facts. Generated by can_protocol/tools/gen_protocol.py from {source}. '
        'Do not edit."""\n\n'
        f"PROTOCOL = {body}\n"
    )


def write(path, text):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv):
    if len(argv) != 4:
        sys.exit("usage: gen_protocol.py DBC OUT.h OUT.py")
    dbc, out_h, out_py = argv[1:]
    try:
        p = load(dbc)
    except (DbcError, OSError, cantools.database.UnsupportedDatabaseFormatError) as exc:
        sys.exit(f"error: {dbc}: {exc}")
    source = os.path.basename(dbc)
    for path in (out_h, out_py):
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    write(out_h, c_header(p, source))
    write(out_py, py_module(p, source))
    # Its bytecode too, so a tool that imports it never compiles 100 kB of literals, also where
    # Python writes no bytecode itself (PYTHONDONTWRITEBYTECODE, a read-only build folder).
    py_compile.compile(out_py, doraise=True)


if __name__ == "__main__":
    main(sys.argv)
