#!/usr/bin/env python3
"""Writes the seed corpus of each fuzzing harness (tests/fuzz/fuzz_*.c).

Usage: make_seeds.py --dbc can_protocol/owmr.dbc --out build/fuzz/seeds

A fuzzer finds its way much sooner from inputs that already pass the first
checks, so each harness starts from real ones, in its own input format:

- node_rx: short sessions a commander and a plant would hold with node 1 (NMT
  start, feedback, setpoint halves, Syncs, a heartbeat, a mode change, a
  ConfigCmd, an e-stop and its reset), each payload packed from the DBC with
  cantools, for both option bytes; the harness adds the counters and CRCs.
- e2e: the configuration of a real message (its DLC) and a run of genuine frames, one
  with a bad CRC, a repeat, a gap and a silence.
- codec: one frame of every message of the DBC, signals at mid-range.
- map_load: the maps of host_sim/maps with small images (a PGM, an 8-bit
  grey PNG, an RGBA PNG) in place of their own, which are too large to
  mutate quickly.
- scenario: the scenarios of host_sim/scenarios as they are.
"""

import argparse
import os
import struct
import sys
import zlib

import cantools

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

# The node's receive identifiers in node_rx_ids() order: Sync, then its slots.
NODE_SLOTS = ["Sync", "Nmt", "ModeCmd", "ConfigCmd", "PoseSpPos", "PoseSpHead", "VelFf",
              "WheelFb1", "WheelFb2", "WheelFb3", "WheelFb4", "PoseFbPos", "PoseFbHead", "HbCmd"]
PROTECT, TICK = 0x10, 0x20


def encode(db, name, **values):
    """A message's payload packed from the DBC (counter and CRC 0), padded to 8 bytes."""
    msg = db.get_message_by_name(name)
    full = {s.name: 0 for s in msg.signals}
    full.update(values)
    return msg.encode(full, scaling=True, strict=False).ljust(8, b"\0")


def record(dt_ms, name, payload, flags=PROTECT):
    """One 11-byte record of fuzz_node.c."""
    return bytes([dt_ms, flags | NODE_SLOTS.index(name), 8]) + payload


def node_session(db, lockstep):
    """A commander's and a plant's frames to node 1 over a few control periods."""
    recs = [record(5, "Nmt", encode(db, "Nmt", command=1, node_id=1)),
            record(1, "HbCmd", encode(db, "HbCmd", nmt_state=5))]
    for step in range(6):
        for w in range(1, 5):
            recs.append(record(0, f"WheelFb{w}", encode(db, f"WheelFb{w}", speed=0.5 * step, encoder=step)))
        recs.append(record(0, "PoseFbPos", encode(db, "PoseFbPos", x=0.01 * step, y=0.0, sample_id=step)))
        recs.append(record(0, "PoseFbHead", encode(db, "PoseFbHead", theta=0.0, sample_id=step)))
        if step == 1:
            recs.append(record(0, "PoseSpPos", encode(db, "PoseSpPos", x=1.0, y=0.5, setpoint_id=7)))
            recs.append(record(0, "PoseSpHead", encode(db, "PoseSpHead", theta=0.3, setpoint_id=7)))
        sync = bytes([0]) * 8
        recs.append(record(10, "Sync", sync, PROTECT | TICK) if lockstep else
                    bytes([10, PROTECT | TICK | NODE_SLOTS.index("HbCmd"), 8]) + encode(db, "HbCmd", nmt_state=5))
    recs.append(record(3, "VelFf", encode(db, "VelFf", vx=0.1, vy=0.0, omega=0.05)))
    recs.append(record(3, "ModeCmd", encode(db, "ModeCmd", controller=1, enable=1)))
    recs.append(record(3, "Nmt", encode(db, "Nmt", command=2, node_id=1)))
    recs.append(record(3, "ConfigCmd", encode(db, "ConfigCmd", param=36, value=20.0)))
    recs.append(record(3, "ModeCmd", encode(db, "ModeCmd", estop=1)))
    recs.append(record(3, "ModeCmd", encode(db, "ModeCmd", reset=1)))
    recs.append(record(255, "HbCmd", encode(db, "HbCmd", nmt_state=5)))
    return b"".join(recs)


def node_seeds(db):
    seeds = {}
    for options in range(4):
        seeds[f"lockstep_{options}"] = bytes([options]) + node_session(db, True)
        seeds[f"realtime_{options}"] = bytes([options]) + node_session(db, False)
    return seeds


def e2e_seeds(db):
    mode = db.get_message_by_name("ModeCmd")
    # Any Data ID will do: the harness's genuine sender uses the same one.
    cfg = struct.pack("<HBBBB", 0x1101, mode.length, 3, 10, 1)
    genuine = lambda dt: bytes([dt, 1, mode.length]) + bytes(8)
    recs = [genuine(10) for _ in range(5)]
    recs.append(bytes([10, 0, mode.length]) + bytes([1, 0, 0, 0x5A, 0, 0, 0, 0]))  # bad CRC
    recs.append(bytes([10, 2, mode.length]) + bytes(8))  # right CRC, its own counter (a repeat)
    recs += [genuine(250), genuine(5), bytes([5, 4 | 1, mode.length]) + bytes(8)]
    return {"mode_cmd": cfg + b"".join(recs), "dlc_8": struct.pack("<HBBBB", 0x1111, 8, 1, 0, 3) + genuine(1) * 3}


def codec_seeds(db):
    seeds = {}
    for msg in db.messages:
        values = {}
        for s in msg.signals:
            if s.choices:
                values[s.name] = next(iter(s.choices))
            else:
                lo = s.minimum if s.minimum is not None else 0
                hi = s.maximum if s.maximum is not None else lo
                values[s.name] = (lo + hi) / 2 if s.scale != 1 else int((lo + hi) / 2)
        seeds[msg.name] = msg.encode(values, scaling=True, strict=False)
    return seeds


def pgm(w, h):
    pixels = bytes((254 if (x + y) % 5 else 0) for y in range(h) for x in range(w))
    return f"P5\n# seed\n{w} {h}\n255\n".encode() + pixels


def png(w, h, colour_type, channels):
    """A small PNG: colour type 0 (grey) or 6 (RGBA), 8 bits."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    rows = b"".join(b"\0" + bytes(((x * 37 + y * 11) % 256) for x in range(w * channels)) for y in range(h))
    ihdr = struct.pack(">IIBBBBB", w, h, 8, colour_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def map_seeds():
    seeds = {}
    images = {"pgm": pgm(12, 9), "png_grey": png(10, 7, 0, 1), "png_rgba": png(6, 5, 6, 4)}
    maps_dir = os.path.join(ROOT, "host_sim", "maps")
    for name in sorted(os.listdir(maps_dir)):
        if not name.endswith(".yaml"):
            continue
        with open(os.path.join(maps_dir, name)) as f:
            lines = [("image: image" if line.startswith("image:") else line) for line in f.read().splitlines()]
        yaml = ("\n".join(lines) + "\n").encode()
        for kind, image in images.items():
            seeds[f"{name[:-5]}_{kind}"] = struct.pack("<H", len(yaml)) + yaml + image
    return seeds


def scenario_seeds():
    seeds = {}
    scen_dir = os.path.join(ROOT, "host_sim", "scenarios")
    for name in sorted(os.listdir(scen_dir)):
        if name.endswith(".yaml"):
            with open(os.path.join(scen_dir, name), "rb") as f:
                seeds[name[:-5]] = f.read()
    return seeds


def write(out, harness, seeds):
    folder = os.path.join(out, harness)
    os.makedirs(folder, exist_ok=True)
    for old in os.listdir(folder):
        os.remove(os.path.join(folder, old))
    for name, data in seeds.items():
        with open(os.path.join(folder, name), "wb") as f:
            f.write(data)
    return len(seeds)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    db = cantools.database.load_file(args.dbc)
    counts = {h: write(args.out, h, s) for h, s in [
        ("node_rx", node_seeds(db)), ("e2e", e2e_seeds(db)), ("codec", codec_seeds(db)),
        ("map_load", map_seeds()), ("scenario", scenario_seeds())]}
    print("seeds: " + ", ".join(f"{h} {n}" for h, n in counts.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
