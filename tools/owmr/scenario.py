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
  max_time, obstacles) are the ones host_sim/planner/src/scenario.c accepts,
  checked here with the same types and ranges. Defaults the planner alone
  uses (sensor range, planner method, ...) stay the C loader's.

Run keys, in both kinds (the C loader skips them): name, controller (bls |
pid), duration_s, dt_s, mode (lockstep | realtime; a map scenario runs in
lockstep only), seed, localisation_noise (a fraction, 0..1), plant_args and
firmware_args (extra command-line arguments of the two processes).

A loaded scenario is a plain dict with every default filled in, poses as
three floats; a map scenario also has ``path`` (the file, absolute) and
``map_yaml`` (the map, resolved against the file's folder as the C loader
does).
"""

import copy
import math
import os
import re

import yaml

from . import protocol as p
from .errors import ScenarioError

MODES = ("lockstep", "realtime")

RUN_DEFAULTS = {"controller": "bls", "dt_s": 0.01, "mode": "lockstep", "seed": 1,
                "plant_args": [], "firmware_args": []}
POINT_TO_POINT_DEFAULTS = {**RUN_DEFAULTS, "name": "run", "start": [0.0, 0.0, 0.0], "duration_s": 20.0,
                           "localisation_noise": 0.03}
# A map run: duration_s is a cap; no localisation noise by default, as the
# planner decides on the measured pose. name defaults to the file's stem.
MAP_DEFAULTS = {**RUN_DEFAULTS, "duration_s": 300.0, "localisation_noise": 0.0, "robot_radius": 0.0,
                "obstacles": []}
OBSTACLE_DEFAULTS = {"velocity": [0.0, 0.0], "appear": 0.0, "vanish": math.inf}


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


def number(lo=-math.inf, hi=math.inf, lo_open=False):
    """A finite number in lo..hi (lo excluded with lo_open)."""

    def check(v):
        if isinstance(v, str) and _NUMBER_TEXT.fullmatch(v.strip()):
            v = float(v)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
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
            bound = f"an integer >= {lo:g}" + ("" if hi == math.inf else f" and <= {hi:g}")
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


def list_of(each):
    def check(v):
        if not isinstance(v, list):
            raise _Bad(f"must be a list, got {v!r}")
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
    "name": text,
    "controller": choice(*p.CONTROLLERS),
    "duration_s": number(0.0, lo_open=True),
    "dt_s": number(0.0, lo_open=True),
    "mode": choice(*MODES),
    "seed": integer(0),
    "localisation_noise": number(0.0, 1.0),  # owmr-plant's --noise range
    "plant_args": arguments,
    "firmware_args": arguments,
}

POINT_TO_POINT_KEYS = {**RUN_KEYS, "start": pose(3), "goal": pose(3)}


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
                       "lidar_range": number(0.0, 1e3, lo_open=True), "lidar_rays": integer(8, 10000)}),
    "fahp": mapping({"a": number(), "b": number(), "c": number(), "d": number(),
                     "method": choice("chang", "buckley")}),
    "planner": mapping({"method": choice("hybrid", "fahp", "astar"), "search": choice("astar", "jps"),
                        "scale": integer(1, 1000), "safety_margin": number(0.0, 100.0),
                        "goal_tolerance": number(0.0, 100.0, lo_open=True)}),
    "speed": number(0.0, 100.0, lo_open=True),
    "time_step": number(0.0, 10.0, lo_open=True),
    "max_time": number(0.0, 1e7, lo_open=True),
    "obstacles": list_of(mapping(OBSTACLE_KEYS, required=("shape", "center"), defaults=OBSTACLE_DEFAULTS,
                                 then=_obstacle_shape)),
}


def _protocol_limits():
    """The range of a setpoint's x and y, from the CAN database."""
    sig = {s.name: s for s in p.Protocol().message(p.POSE_SP_POS).signals}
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


# ---- loading -------------------------------------------------------------------------------

def read(path):
    """The YAML mapping in path, or ScenarioError."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise ScenarioError(path, None, f"cannot read scenario: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(path, None, f"not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ScenarioError(path, None, f"expected a mapping of keys, got {type(data).__name__}")
    return data


def is_map(sc):
    """True for a map scenario (the planner drives the loop)."""
    return "map" in sc


def steps(sc):
    """The number of control steps in a scenario's duration_s."""
    return int(round(float(sc["duration_s"]) / float(sc["dt_s"])))


def from_dict(data, source, **overrides):
    """The scenario of mapping ``data`` (named ``source`` in errors), checked, with defaults;
    overrides not None (from the command line) replace its values and are checked too."""
    if not isinstance(data, dict):
        raise ScenarioError(source, None, f"expected a mapping of keys, got {type(data).__name__}")
    if is_map(data):
        keys, defaults, required, then = MAP_KEYS, MAP_DEFAULTS, ("map", "start", "goal"), _map_checks
    else:
        keys, defaults, required, then = POINT_TO_POINT_KEYS, POINT_TO_POINT_DEFAULTS, ("goal",), \
            _point_to_point_checks
    check = mapping(keys, required, defaults)
    try:
        sc = check(data)
    except _Bad as exc:
        raise ScenarioError(source, exc.key, exc.problem) from None
    given = {k: v for k, v in overrides.items() if v is not None}
    try:
        sc.update(mapping(keys)(given))
    except _Bad as exc:
        raise ScenarioError("command line", exc.key, exc.problem) from None
    try:
        then(sc)
    except _Bad as exc:
        raise ScenarioError("command line" if exc.key in given else source, exc.key, exc.problem) from None
    return sc


def load(path, kind=None, **overrides):
    """The scenario in the file at path (see from_dict); kind "map" or "point-to-point"
    refuses the other kind."""
    data = read(path)
    if kind is not None and is_map(data) != (kind == "map"):
        raise ScenarioError(path, "map", "is required: this takes a map scenario" if kind == "map"
                            else "this takes a point-to-point scenario, not a map scenario")
    sc = from_dict(data, path, **overrides)
    if is_map(sc):
        sc.setdefault("name", os.path.splitext(os.path.basename(path))[0])
        sc["path"] = os.path.abspath(path)
        sc["map_yaml"] = os.path.normpath(os.path.join(os.path.dirname(sc["path"]), sc["map"]))
    return sc
