"""Scenario files: the one schema, defaults and checks of every owmr tool that reads them.

``owmr run``, ``owmr demo``, ``owmr plan --scenario`` and the benchmarks load
scenarios here. A bad file gives a ScenarioError ``FILE: KEY: what is wrong``
(the CLI prints ``error: ...``), never a traceback.

Two kinds of scenario, told apart by the ``map`` key:

- point-to-point (host_sim/scenarios/point_to_point.yaml): ``goal`` is
  required, ``start`` and the run keys below have defaults;
- map (host_sim/scenarios/warehouse_*.yaml, docs/fahp-hybrid.md): the planner
  drives the loop. ``map``, ``start`` and ``goal`` are required; the
  planner's own keys (robot_radius, sensor, fahp, planner, speed, time_step,
  max_time, obstacles) are the ones host_sim/planner/input/scenario.c accepts,
  checked here with the same types and ranges. Defaults the planner alone
  uses (sensor range, planner method, ...) stay the C loader's.

Run keys, in both kinds (the C loader skips them): name, controller (bls |
pid), duration_s, dt_s, mode (lockstep | realtime; a map scenario runs in
lockstep only), seed, localisation_noise (a fraction, 0..1), plant_args and
firmware_args (extra command-line arguments of the two processes).

Two blocks in point-to-point and reference scenarios (docs/controller.md
"Fair comparison"):

- ``gains:`` firmware parameters, ConfigParam name -> value (the DBC's value
  table: pid_trans_kp ... bls_rot_err_norm, v_max ... wheel_max), each within
  ConfigCmd's value range. The commander sends one ConfigCmd per entry, in
  the file's order, before the setpoint (run.send_start), on the bus and in
  the SIL alike; a value the firmware refuses (its own rules, such as BLS
  alpha < beta) leaves the old one and counts as a rejected frame.
- ``plant:`` the true plant where it differs from the firmware's nominal
  model, for robustness runs: wheel_radius (r, m; the firmware keeps its
  0.05), mount_radius (R, m), tau (motor lag, s), omega_max (wheel speed
  saturation, rad/s, 0 none) and cpr (encoder counts per revolution, 0
  exact), with owmr-world's ranges. Given keys become owmr-world's and
  owmr-sil's options (procs.plant_model_args); absent ones keep the plant's
  defaults.

A reference scenario (``reference: circle`` or ``reference: random_target``,
docs/controller.md "Moving references") has no goal: the commander streams a
moving reference (owmr.reference) every step, in lockstep only. Its
parameters are in a block named after the kind (``circle:`` centre, radius,
speed, laps, heading; ``random_target:`` length, speed_min, speed_max,
turn_rate_max, segment_s, start, heading, seed), each key with a default;
the block of the other kind is refused. ``duration_s`` defaults to the time
the reference takes (whole steps), ``start`` to the reference's first pose,
and ``random_target.seed`` to the scenario's seed.

A map scenario may list several robots instead of a top-level start and goal
(``robots:``, the two are mutually exclusive; docs/maps.md): each entry has a
name (1..16 of A-Z a-z 0-9 _, unique), start and goal and an optional radius
(default robot_radius); ``interaction`` (interacting | alone, default
interacting) and ``buses`` (1..owmr.vcan.MAX_BUSES, default 1) go with them.
The robots are split over the buses in order, in contiguous blocks of
ceil(N / buses); the j-th robot of a bus (from 0) has node id j + 1
(assign_nodes). Refused, each naming its line: duplicate names, start circles
that overlap, a start or goal whose circle touches an occupied cell of the map
(or lies outside it), more robots on a bus than node ids (15) or than the bus
carries at the scenario's rate (busload.max_robots_per_bus at 1 / dt_s).

A loaded scenario is a plain dict with every default filled in, poses as
three floats; a map scenario also has ``path`` (the file, absolute) and
``map_yaml`` (the map, resolved against the file's folder as the C loader
does). A scenario with robots has ``robots`` (a list of dicts: name, start,
goal, radius, node_id, bus; bus counts from 0), ``interaction`` and
``buses``, and no top-level start or goal; a one-robot scenario's dict is
what it always was (no ``robots`` view).

Errors in a file name its line (``FILE:LINE: KEY: problem``), taken from
PyYAML's node marks; a missing top-level key has no line.

Hostile input ends the same way, never in a traceback: every value is
type-checked, nested ones too; numbers are finite and bounded (seed within
owmr-world's 0..2^63-1, dt_s within its 1e-5..1 s, duration_s at most 10^7 s,
at most MAX_OBSTACLES obstacles and MAX_RAYS lidar rays, the C loader's
budgets); YAML nested past Python's recursion limit, a recursive anchor or a
file that is not UTF-8 is refused; ``name`` must stay one file name inside the
output folder (no ``/``, ``\\``, NUL, ``.`` or ``..``: out/run/NAME-CONTROLLER
cannot leave out/run); and the scenario and its map must be regular files (a
FIFO is refused without blocking, owmr.files).
"""

import copy
import functools
import math
import os
import re

import yaml

from . import protocol as p
from .errors import OwmrError, ScenarioError
from .files import check_regular, open_regular
from .vcan import MAX_BUSES

MODES = ("lockstep", "realtime")
INTERACTIONS = ("interacting", "alone")

RUN_DEFAULTS = {"controller": "bls", "dt_s": 0.01, "mode": "lockstep", "seed": 1,
                "plant_args": [], "firmware_args": []}
POINT_TO_POINT_DEFAULTS = {**RUN_DEFAULTS, "name": "run", "start": [0.0, 0.0, 0.0], "duration_s": 20.0,
                           "localisation_noise": 0.03}
# A map run: duration_s is a cap; no localisation noise by default, as the
# planner decides on the measured pose. name defaults to the file's stem.
MAP_DEFAULTS = {**RUN_DEFAULTS, "duration_s": 300.0, "localisation_noise": 0.0, "robot_radius": 0.0,
                "obstacles": []}
OBSTACLE_DEFAULTS = {"velocity": [0.0, 0.0], "appear": 0.0, "vanish": math.inf}
FLEET_DEFAULTS = {"interaction": "interacting", "buses": 1}
# Input budgets, the C loader's (SCN_OBSTACLES_MAX, SCN_RAYS_MAX in
# host_sim/planner/include/owmr_input/scenario.h): the world checks every obstacle against
# every ray of every robot's scan each step.
MAX_OBSTACLES = 4096
MAX_RAYS = 10000
# The longest run, simulated seconds (the planner's max_time bound): with dt_s >= 1e-5 at most
# 10^12 steps, within owmr-world's --steps (2^40).
MAX_DURATION_S = 1e7


class _Bad(Exception):
    """What is wrong with a value, and the key under the one being checked (``sensor.range``)."""

    def __init__(self, problem, key=""):
        super().__init__(problem)
        self.problem, self.key = problem, key


def _join(key, sub):
    return str(key) if not sub else f"{key}{sub}" if sub.startswith("[") else f"{key}.{sub}"


# ---- value checks: each returns the value normalised or raises _Bad ---------------------------

# PyYAML reads 1e3 (no dot) as a string; the C loader (strtod) as a number.
_NUMBER_TEXT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _bounds(lo, hi, lo_open):
    if hi == math.inf:
        return f"a number {'>' if lo_open else '>='} {lo:g}" if lo > -math.inf else "a finite number"
    return f"a number {'>' if lo_open else '>='} {lo:g} and <= {hi:g}"


def _finite(v):
    """math.isfinite, and False for an integer too large for a float (10**400)."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def number(lo=-math.inf, hi=math.inf, lo_open=False):
    """A finite number in lo..hi (lo excluded with lo_open)."""

    def check(v):
        if isinstance(v, str) and _NUMBER_TEXT.fullmatch(v.strip()):
            v = float(v)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v):
            raise _Bad(f"must be {_bounds(lo, hi, lo_open)}, got {v!r}")
        if (v <= lo if lo_open else v < lo) or v > hi:
            raise _Bad(f"must be {_bounds(lo, hi, lo_open)}, got {v!r}")
        return v

    return check


def integer(lo, hi=math.inf):
    """A whole number in lo..hi (5.0 counts, as in the C loader)."""
    as_number = number(lo, hi)

    def check(v):
        try:
            x = as_number(v)
        except _Bad:
            x = None
        if x is None or x != int(x):
            bound = f"an integer >= {lo:g}" + ("" if hi == math.inf else f" and <= {hi}")
            raise _Bad(f"must be {bound}, got {v!r}")
        return int(x)

    return check


def choice(*names):
    def check(v):
        if v not in names:
            raise _Bad(f"must be {', '.join(names[:-1])} or {names[-1]}, got {v!r}")
        return v

    return check


def text(v):
    if not isinstance(v, str) or not v:
        raise _Bad(f"must be a non-empty string, got {v!r}")
    return v


def output_name(v):
    """A run's name: it names the run's folder under the output folder (out/run/NAME-CONTROLLER),
    so it must stay a single file name there; no separator, no ``..``, no NUL."""
    if not isinstance(v, str) or not v:
        raise _Bad(f"must be a non-empty string, got {v!r}")
    if "/" in v or "\\" in v or "\0" in v or v in (".", ".."):
        raise _Bad(f"must be a file name inside the output folder (no '/', '\\', NUL, '.' or '..'), got {v!r}")
    return v


_ROBOT_NAME = re.compile(r"[A-Za-z0-9_]{1,16}")


def robot_name(v):
    """A robot's name: it becomes part of LCM channel names (OWMR_PLANT_STATE_<NAME>)."""
    if not isinstance(v, str) or not _ROBOT_NAME.fullmatch(v):
        raise _Bad(f"must be 1..16 characters of A-Z, a-z, 0-9 and _, got {v!r}")
    return v


def arguments(v):
    """Command-line arguments: a list of words or numbers, as strings."""
    if not (isinstance(v, list) and all(isinstance(a, (str, int, float)) and not isinstance(a, bool)
                                        for a in v)):
        raise _Bad(f"must be a list of command-line arguments, got {v!r}")
    return [str(a) for a in v]


def pose(min_len):
    """[x, y, theta] (or [x, y] with min_len 2, theta 0) as three floats."""
    shape = "[x, y, theta]" if min_len == 3 else "[x, y] or [x, y, theta]"
    finite = number()

    def check(v):
        if not isinstance(v, list) or not min_len <= len(v) <= 3:
            raise _Bad(f"must be {shape}, got {v!r}")
        try:
            xs = [float(finite(a)) for a in v]
        except _Bad:
            raise _Bad(f"must be {shape} of finite numbers, got {v!r}") from None
        return xs + [0.0] * (3 - len(xs))

    return check


def pair(each):
    """Two numbers, each checked by ``each``."""

    def check(v):
        if not isinstance(v, list) or len(v) != 2:
            raise _Bad(f"must be a list of 2 numbers, got {v!r}")
        out = []
        for i, a in enumerate(v):
            try:
                out.append(each(a))
            except _Bad as exc:
                raise _Bad(exc.problem, f"[{i}]") from None
        return out

    return check


def mapping(schema, required=(), defaults=None, then=None):
    """A mapping whose keys are those of schema (key -> check); then(out) checks the whole."""

    def check(v):
        if not isinstance(v, dict):
            raise _Bad(f"must be a mapping of keys, got {v!r}")
        out = copy.deepcopy(defaults or {})
        for key, value in v.items():
            if key not in schema:
                raise _Bad(f"unknown key (known: {', '.join(schema)})", str(key))
            try:
                out[key] = schema[key](value)
            except _Bad as exc:
                raise _Bad(exc.problem, _join(key, exc.key)) from None
        for key in required:
            if key not in v:
                raise _Bad("is required", key)
        if then is not None:
            then(out)
        return out

    return check


def list_of(each, most=math.inf):
    """A list of at most ``most`` items, each checked by ``each``."""

    def check(v):
        if not isinstance(v, list):
            raise _Bad(f"must be a list, got {v!r}")
        if len(v) > most:
            raise _Bad(f"must have at most {most} entries, got {len(v)}")
        out = []
        for i, item in enumerate(v):
            try:
                out.append(each(item))
            except _Bad as exc:
                raise _Bad(exc.problem, _join(f"[{i}]", exc.key)) from None
        return out

    return check


# ---- the schema ----------------------------------------------------------------------------

RUN_KEYS = {
    "name": output_name,
    "controller": choice(*p.CONTROLLERS),
    "duration_s": number(0.0, MAX_DURATION_S, lo_open=True),
    "dt_s": number(1e-5, 1.0),  # owmr-world's --dt range
    "mode": choice(*MODES),
    "seed": integer(0, 2**63 - 1),  # owmr-world's and owmr-sil's --seed range
    "localisation_noise": number(0.0, 1.0),  # owmr-world's --noise range
    "plant_args": arguments,
    "firmware_args": arguments,
}

@functools.lru_cache(maxsize=None)
def _protocol():
    """The CAN database, loaded once per process: every check of a scenario reads it, and a
    sweep checks thousands."""
    return p.Protocol()


def _config_params():
    """{ConfigParam name: id} and the (lo, hi) of ConfigCmd's value, from the CAN database."""
    sig = {s.name: s for s in _protocol().message(p.CONFIG_CMD).signals}
    return {c.name.lower(): int(c) for c in p.ConfigParam}, (sig["value"].minimum, sig["value"].maximum)


def gains(v):
    """ConfigParam name -> value within ConfigCmd's range, in the order given."""
    if not isinstance(v, dict):
        raise _Bad(f"must be a mapping of ConfigParam names to values, got {v!r}")
    names, (lo, hi) = _config_params()
    out = {}
    for key, value in v.items():
        if key not in names:
            raise _Bad(f"unknown ConfigParam (known: {', '.join(names)})", str(key))
        try:
            out[key] = float(number(lo, hi)(value))
        except _Bad as exc:
            raise _Bad(f"{exc.problem} (ConfigCmd's value range)", str(key)) from None
    return out


# The plant's model keys -> owmr-world's and owmr-sil's options, with their ranges
# (host_sim/world/sim/plant_opts.c).
PLANT_OPTIONS = {"wheel_radius": "--wheel-radius", "mount_radius": "--mount-radius", "tau": "--tau",
                 "omega_max": "--omega-max", "cpr": "--cpr"}
PLANT_KEYS = {"wheel_radius": number(0.0, 10.0, lo_open=True), "mount_radius": number(0.0, 100.0, lo_open=True),
              "tau": number(0.0, 100.0), "omega_max": number(0.0), "cpr": integer(0, 1 << 24)}

CONTROL_KEYS = {"gains": gains, "plant": mapping(PLANT_KEYS)}

POINT_TO_POINT_KEYS = {**RUN_KEYS, **CONTROL_KEYS, "start": pose(3), "goal": pose(3)}


def _obstacle_shape(o):
    if o["shape"] == "circle" and "radius" not in o:
        raise _Bad("a circle obstacle needs a radius")
    if o["shape"] == "rect" and "size" not in o:
        raise _Bad("a rect obstacle needs size: [w, h]")
    if not o["vanish"] > o["appear"]:
        raise _Bad(f"must be later than appear ({o['appear']:g}), got {o['vanish']!r}", "vanish")


OBSTACLE_KEYS = {
    "shape": choice("circle", "rect"),
    "center": pair(number()),
    "radius": number(0.0, 1e4, lo_open=True),
    "size": pair(number(0.0, 1e4, lo_open=True)),
    "velocity": pair(number()),
    "appear": number(0.0, 1e9),
    "vanish": number(),
}

MAP_KEYS = {
    **RUN_KEYS,
    "map": text,
    "start": pose(2),
    "goal": pose(2),
    "robot_radius": number(0.0, 100.0),
    "sensor": mapping({"range": number(0.0, 1e3, lo_open=True), "resolution_deg": number(0.25, 180.0),
                       "lidar_range": number(0.0, 1e3, lo_open=True), "lidar_rays": integer(8, MAX_RAYS)}),
    "fahp": mapping({"a": number(), "b": number(), "c": number(), "d": number(),
                     "method": choice("chang", "buckley")}),
    "planner": mapping({"method": choice("hybrid", "fahp", "astar"), "search": choice("astar", "jps"),
                        "scale": integer(1, 1000), "safety_margin": number(0.0, 100.0),
                        "goal_tolerance": number(0.0, 100.0, lo_open=True)}),
    "speed": number(0.0, 100.0, lo_open=True),
    "time_step": number(0.0, 10.0, lo_open=True),
    "max_time": number(0.0, 1e7, lo_open=True),
    "obstacles": list_of(mapping(OBSTACLE_KEYS, required=("shape", "center"), defaults=OBSTACLE_DEFAULTS,
                                 then=_obstacle_shape), most=MAX_OBSTACLES),
}


_ROBOT = mapping({"name": robot_name, "start": pose(2), "goal": pose(2), "radius": MAP_KEYS["robot_radius"]},
                 required=("name", "start", "goal"))


def robots(v):
    """The robots: a list of at least one entry (the checks across entries are _fleet_checks)."""
    out = list_of(_ROBOT)(v)
    if not out:
        raise _Bad("must list at least one robot")
    return out


# A map scenario with robots: no top-level start or goal; the robots instead.
FLEET_KEYS = {
    **{k: v for k, v in MAP_KEYS.items() if k not in ("start", "goal")},
    "interaction": choice(*INTERACTIONS),
    "buses": integer(1, MAX_BUSES),  # the buses one run may have
    "robots": robots,
}


def _protocol_limits():
    """The range of a setpoint's x and y, from the CAN database."""
    sig = {s.name: s for s in _protocol().message(p.POSE_SP_POS).signals}
    return sig["x"].minimum, sig["x"].maximum


def _point_to_point_checks(sc):
    lo, hi = _protocol_limits()
    for key in ("start", "goal"):
        if not all(lo <= a <= hi for a in sc[key][:2]):
            raise _Bad(f"x and y must be within the protocol's {lo:g} .. {hi:g} m, got {sc[key]!r}", key)


def _map_checks(sc):
    if sc["mode"] != "lockstep":
        raise _Bad(f"a map scenario runs in lockstep only, got {sc['mode']!r}", "mode")
    sensor = sc.get("sensor", {})
    if "lidar_range" in sensor and "range" in sensor and sensor["lidar_range"] < sensor["range"]:
        raise _Bad(f"must be at least sensor.range ({sensor['range']:g}), got {sensor['lidar_range']!r}",
                   "sensor.lidar_range")


# A reference scenario: the kind, and each kind's block with its defaults. Bounds: positive
# sizes and speeds, the speed at most VelFf's range (checked with the protocol's limits).
REFERENCES = ("circle", "random_target")
REFERENCE_DEFAULTS = {**RUN_DEFAULTS, "name": "run", "localisation_noise": 0.03}
CIRCLE_DEFAULTS = {"centre": [0.0, 0.0], "radius": 2.0, "speed": 0.5, "laps": 1.0, "heading": 0.0}
RANDOM_TARGET_DEFAULTS = {"length": 30.0, "speed_min": 0.3, "speed_max": 1.0, "turn_rate_max": 0.5,
                          "segment_s": 2.0, "start": [0.0, 0.0], "heading": 0.0}
HEADING = number(-math.pi, math.pi)

REFERENCE_KEYS = {
    **RUN_KEYS,
    **CONTROL_KEYS,
    "start": pose(3),
    "reference": choice(*REFERENCES),
    "circle": mapping({"centre": pair(number()), "radius": number(0.0, 1e3, lo_open=True),
                       "speed": number(0.0, 1e3, lo_open=True), "laps": number(0.0, 1e3, lo_open=True),
                       "heading": HEADING}, defaults=CIRCLE_DEFAULTS),
    "random_target": mapping({"length": number(0.0, 1e4, lo_open=True), "speed_min": number(0.0, 1e3),
                              "speed_max": number(0.0, 1e3, lo_open=True), "turn_rate_max": number(0.0, 100.0),
                              "segment_s": number(0.0, 1e3, lo_open=True), "start": pair(number()),
                              "heading": HEADING, "seed": integer(0)}, defaults=RANDOM_TARGET_DEFAULTS),
}


def is_reference(sc):
    """True for a scenario with a moving reference (``reference:``)."""
    return "reference" in sc


def _speed_limit():
    """The largest speed VelFf carries on each axis, from the CAN database."""
    sig = {s.name: s for s in _protocol().message(p.VEL_FF).signals}
    return min(sig["vx"].maximum, sig["vy"].maximum)


def _reference_checks(sc, data):
    """The block of the kind (defaults if absent; the other kind's refused), its bounds against
    the protocol's, then the duration and start the reference implies, where not given."""
    from .reference import from_scenario

    kind = sc["reference"]
    other = [k for k in REFERENCES if k != kind and k in data]
    if other:
        raise _Bad(f"is the block of reference: {other[0]}, but this scenario has reference: {kind}", other[0])
    sc.setdefault(kind, copy.deepcopy(CIRCLE_DEFAULTS if kind == "circle" else RANDOM_TARGET_DEFAULTS))
    if sc["mode"] != "lockstep":
        raise _Bad(f"a reference scenario runs in lockstep only (the reference is streamed per step), "
                   f"got {sc['mode']!r}", "mode")
    lo, hi = _protocol_limits()
    vmax = _speed_limit()
    b = sc[kind]
    if kind == "circle":
        (cx, cy), r = b["centre"], b["radius"]
        if not (lo <= cx - r and cx + r <= hi and lo <= cy - r and cy + r <= hi):
            raise _Bad(f"the circle (centre {b['centre']!r}, radius {r:g} m) must lie within the protocol's "
                       f"{lo:g} .. {hi:g} m", f"{kind}.radius")
        if b["speed"] > vmax:
            raise _Bad(f"must be at most VelFf's {vmax:g} m/s, got {b['speed']!r}", f"{kind}.speed")
    else:
        if b["speed_max"] > vmax:
            raise _Bad(f"must be at most VelFf's {vmax:g} m/s, got {b['speed_max']!r}", f"{kind}.speed_max")
        if b["speed_min"] > b["speed_max"]:
            raise _Bad(f"must be at most speed_max ({b['speed_max']:g}), got {b['speed_min']!r}",
                       f"{kind}.speed_min")
        x0, y0 = b["start"]
        if not (lo <= x0 - b["length"] and x0 + b["length"] <= hi and lo <= y0 - b["length"]
                and y0 + b["length"] <= hi):
            raise _Bad(f"a walk of {b['length']:g} m from {b['start']!r} may leave the protocol's "
                       f"{lo:g} .. {hi:g} m", f"{kind}.start")
    ref = from_scenario(sc)
    dt = float(sc["dt_s"])
    sc.setdefault("duration_s", math.ceil(ref.duration_s / dt - 1e-9) * dt)
    sc.setdefault("start", [float(a) for a in ref.poses(1)[0]])
    if not all(lo <= a <= hi for a in sc["start"][:2]):
        raise _Bad(f"x and y must be within the protocol's {lo:g} .. {hi:g} m, got {sc['start']!r}", "start")


# ---- robots: node ids, buses, and the checks across robots ---------------------------------

def assign_nodes(n, buses):
    """(bus, node id) of each of n robots split over ``buses`` buses in order: contiguous blocks
    of ceil(n / buses) robots, node ids 1, 2, ... within each bus; buses count from 0."""
    per_bus = -(-n // buses)
    return [(i // per_bus, i % per_bus + 1) for i in range(n)]


def _max_robots_per_bus(rate_hz):
    """How many robots one 1 Mbit/s bus carries at rate_hz by its load (owmr.busload, from the DBC)."""
    from .busload import max_robots_per_bus

    return max_robots_per_bus(rate_hz)


def _fleet_checks(sc, data, lines):
    """Node ids and buses into each robot, after the checks of names, bus capacity and overlap;
    ``data`` is the mapping as given (a bus capacity error blames buses: if it is there)."""
    fleet = sc["robots"]
    first = {}
    for i, r in enumerate(fleet):
        if r["name"] in first:
            j = first[r["name"]]
            at = _line(lines, f"robots[{j}].name")
            raise _Bad(f"duplicate name {r['name']!r} ({f'first at line {at}' if at else f'robots[{j}]'})",
                       f"robots[{i}].name")
        first[r["name"]] = i
    n, buses = len(fleet), sc["buses"]
    per_bus = -(-n // buses)
    on = f"{n} robot{'s' if n > 1 else ''} over {buses} bus{'es' if buses > 1 else ''} put {per_bus} on a bus"
    blame = "buses" if "buses" in data else "robots"
    if per_bus > p.NODE_ID_MAX:
        raise _Bad(f"{on}, more than its {p.NODE_ID_MAX} node ids ({p.NODE_ID_BITS}-bit field); "
                   f"use buses: {-(-n // p.NODE_ID_MAX)} or more", blame)
    rate = 1.0 / sc["dt_s"]
    most = _max_robots_per_bus(rate)
    if per_bus > most:
        use = f"use buses: {-(-n // most)} or more" if most > 0 else "a longer dt_s"
        raise _Bad(f"{on}, more than one bus carries at {rate:g} Hz ({most}, "
                   f"busload.max_robots_per_bus); {use}", blame)
    for r in fleet:
        r.setdefault("radius", sc["robot_radius"])
    for j, b in enumerate(fleet):
        for i, a in enumerate(fleet[:j]):
            d = math.hypot(b["start"][0] - a["start"][0], b["start"][1] - a["start"][1])
            if d < a["radius"] + b["radius"]:
                at = _line(lines, f"robots[{i}].start")
                raise _Bad(f"overlaps the start of {a['name']!r} ({f'line {at}' if at else f'robots[{i}]'}): "
                           f"the centres are {d:.3f} m apart, less than {a['radius']:g} + {b['radius']:g} m",
                           f"robots[{j}].start")
    for r, (bus, node_id) in zip(fleet, assign_nodes(n, buses)):
        r["node_id"], r["bus"] = node_id, bus


def _touched_cell(blocked, resolution, origin, x, y, radius):
    """(centre of the nearest occupied cell whose square is within radius of (x, y), distance to
    it) or None; blocked[row, col] with row 0 at the bottom, as the planner's map_load gives it."""
    import numpy as np

    h, w = blocked.shape
    ox, oy = origin
    cols = slice(max(int(math.floor((x - radius - ox) / resolution)), 0),
                 max(min(int(math.floor((x + radius - ox) / resolution)) + 1, w), 0))
    rows = slice(max(int(math.floor((y - radius - oy) / resolution)), 0),
                 max(min(int(math.floor((y + radius - oy) / resolution)) + 1, h), 0))
    iy, ix = np.nonzero(blocked[rows, cols])
    if ix.size == 0:
        return None
    x0, y0 = ox + (ix + cols.start) * resolution, oy + (iy + rows.start) * resolution
    # Distance from (x, y) to each square [x0, x0 + res] x [y0, y0 + res].
    dx = np.maximum(np.maximum(x0 - x, x - (x0 + resolution)), 0.0)
    dy = np.maximum(np.maximum(y0 - y, y - (y0 + resolution)), 0.0)
    d = np.hypot(dx, dy)
    k = int(np.argmin(d))
    if d[k] > radius:
        return None
    return (float(x0[k] + resolution / 2), float(y0[k] + resolution / 2)), float(d[k])


def _map_checks_of_robots(sc, source, lines):
    """Each robot's start and goal inside the map, its circle touching no occupied cell."""
    from .plan import GridPlanner

    planner = GridPlanner()
    try:
        blocked, res, origin = planner.load_map(sc["map_yaml"])
    except OwmrError as exc:
        raise ScenarioError(source, "map", f"cannot be read: {exc}", _line(lines, "map")) from None
    finally:
        planner.close()
    h, w = blocked.shape
    x1, y1 = origin[0] + w * res, origin[1] + h * res
    for i, r in enumerate(sc["robots"]):
        for end in ("start", "goal"):
            key = f"robots[{i}].{end}"
            x, y = r[end][:2]
            if not (origin[0] <= x < x1 and origin[1] <= y < y1):
                problem = (f"{r['name']} is outside the map (x {origin[0]:g} .. {x1:g}, "
                           f"y {origin[1]:g} .. {y1:g} m), got ({x:g}, {y:g})")
                raise ScenarioError(source, key, problem, _line(lines, key))
            hit = _touched_cell(blocked, res, origin, x, y, r["radius"])
            if hit is not None:
                (cx, cy), d = hit
                problem = (f"{r['name']}'s circle (radius {r['radius']:g} m) at ({x:g}, {y:g}) touches an "
                           f"obstacle: the map's occupied cell at ({cx:.2f}, {cy:.2f}) m is {d:.3f} m away")
                raise ScenarioError(source, key, problem, _line(lines, key))


# ---- loading -------------------------------------------------------------------------------

def _line_index(node, key="", out=None, above=()):
    """{key path: 1-based line} of every key and list item under a PyYAML node (the key's line
    for a mapping entry), key paths spelled as the checks spell them (``robots[1].name``).
    ``above`` are the nodes on the way down: an alias of one of them (``a: &x [*x]``) is a
    cycle, indexed once."""
    out = {} if out is None else out
    if key and key not in out:
        out[key] = node.start_mark.line + 1
    if any(node is n for n in above):
        return out
    above = (*above, node)
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            sub = _join(key, str(k.value)) if key else str(k.value)
            out.setdefault(sub, k.start_mark.line + 1)
            _line_index(v, sub, out, above)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _line_index(item, _join(key, f"[{i}]"), out, above)
    return out


_LAST_PART = re.compile(r"(\.[^.\[]*|\[\d+\])$")


def _line(lines, key):
    """The line of key, or of the nearest enclosing key the file has (a missing key is blamed
    on the entry that lacks it); None for a key at the top that the file lacks."""
    while key and lines:
        if key in lines:
            return lines[key]
        key = _LAST_PART.sub("", key) if _LAST_PART.search(key) else ""
    return None


def _parse(path):
    """(the YAML mapping in path, its line index), or ScenarioError. Only a regular file is read:
    a FIFO or a folder is refused without blocking."""
    try:
        f = open_regular(path)
    except OSError as exc:
        raise ScenarioError(path, None, f"cannot read scenario: {exc.strerror}") from None
    except ValueError as exc:
        raise ScenarioError(path, None, f"cannot read scenario: it {exc}") from None
    try:
        with f:
            loader = yaml.SafeLoader(f)
            loader.name = path  # marks name the file, not the descriptor
            try:
                node = loader.get_single_node()
                data = loader.construct_document(node) if node is not None else None
            finally:
                loader.dispose()
    except OSError as exc:
        raise ScenarioError(path, None, f"cannot read scenario: {exc.strerror}") from None
    except RecursionError:
        raise ScenarioError(path, None, "nested too deeply") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(path, None, f"not UTF-8 text: {exc.reason} at byte {exc.start}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(path, None, f"not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ScenarioError(path, None, f"expected a mapping of keys, got {type(data).__name__}")
    return data, _line_index(node)


def read(path):
    """The YAML mapping in path, or ScenarioError."""
    return _parse(path)[0]


def is_map(sc):
    """True for a map scenario (the planner drives the loop)."""
    return "map" in sc


def has_robots(sc):
    """True for a scenario that lists its robots (``robots:``)."""
    return "robots" in sc


def steps(sc):
    """The number of control steps in a scenario's duration_s."""
    return int(round(float(sc["duration_s"]) / float(sc["dt_s"])))


def from_dict(data, source, lines=None, **overrides):
    """The scenario of mapping ``data`` (named ``source`` in errors, with the line numbers of
    ``lines``, a key path -> line index, if given), checked, with defaults; overrides not None
    (from the command line) replace its values and are checked too. The map-based checks of
    robots (start or goal in an obstacle) need the map file: load() makes them."""
    if not isinstance(data, dict):
        raise ScenarioError(source, None, f"expected a mapping of keys, got {type(data).__name__}")

    def blame(key, problem):
        return ScenarioError(source, key, problem, _line(lines, key))

    fleet = has_robots(data)
    if fleet:
        at = _line(lines, "robots")
        for key in ("start", "goal"):
            if key in data:
                raise blame(key, f"cannot be given with robots:{f' (line {at})' if at else ''}: each robot "
                                 "has its own start and goal")
        if not is_map(data):
            raise blame("robots", "needs a map: a scenario with robots is a map scenario (map: FILE)")
        keys, defaults, required, then = FLEET_KEYS, {**MAP_DEFAULTS, **FLEET_DEFAULTS}, ("map", "robots"), \
            _map_checks
    elif is_map(data):
        keys, defaults, required, then = MAP_KEYS, MAP_DEFAULTS, ("map", "start", "goal"), _map_checks
    elif is_reference(data):
        keys, defaults, required, then = REFERENCE_KEYS, REFERENCE_DEFAULTS, ("reference",), \
            lambda sc: _reference_checks(sc, data)
    else:
        keys, defaults, required, then = POINT_TO_POINT_KEYS, POINT_TO_POINT_DEFAULTS, ("goal",), \
            _point_to_point_checks
    check = mapping(keys, required, defaults)
    try:
        sc = check(data)
    except _Bad as exc:
        raise blame(exc.key, exc.problem) from None
    given = {k: v for k, v in overrides.items() if v is not None}
    try:
        sc.update(mapping(keys)(given))
    except _Bad as exc:
        raise ScenarioError("command line", exc.key, exc.problem) from None
    checks = [then] + ([lambda sc: _fleet_checks(sc, data, lines)] if fleet else [])
    for each in checks:
        try:
            each(sc)
        except _Bad as exc:
            if exc.key in given:
                raise ScenarioError("command line", exc.key, exc.problem) from None
            raise blame(exc.key, exc.problem) from None
    return sc


def load(path, kind=None, **overrides):
    """The scenario in the file at path (see from_dict); kind "map" or "point-to-point"
    refuses the other kind. A scenario with robots has each robot's start and goal checked
    against the map."""
    data, lines = _parse(path)
    if kind is not None and is_map(data) != (kind == "map"):
        raise ScenarioError(path, "map", "is required: this takes a map scenario" if kind == "map"
                            else "this takes a point-to-point scenario, not a map scenario")
    sc = from_dict(data, path, lines, **overrides)
    if is_map(sc):
        if "name" not in sc:
            try:
                sc["name"] = output_name(os.path.splitext(os.path.basename(path))[0])
            except _Bad as exc:
                raise ScenarioError(path, "name", f"(the file's stem, the default) {exc.problem}") from None
        sc["path"] = os.path.abspath(path)
        sc["map_yaml"] = os.path.normpath(os.path.join(os.path.dirname(sc["path"]), sc["map"]))
        wrong = check_regular(sc["map_yaml"])
        if wrong is not None:
            raise ScenarioError(path, "map", f"cannot read {sc['map_yaml']}: {wrong}", _line(lines, "map"))
    if has_robots(sc):
        _map_checks_of_robots(sc, path, lines)
    return sc
