"""Reads a run's LCM event log into numpy arrays.

A run's log (written by owmr-world ``--log FILE``, by lcm-logger, or
``run.lcmlog`` of ``owmr run``) holds one ``owmr.plant_state_t`` per step on
channel OWMR_PLANT_STATE, and possibly ``owmr.plan_t`` on OWMR_PLAN,
``owmr.subgoal_t`` on OWMR_SUBGOAL and ``owmr.laser_scan_t`` on OWMR_SCAN. A
fleet's log has these channels once per robot, suffixed with the robot's name
(OWMR_PLANT_STATE_R1, OWMR_SCAN_R1, ...): :func:`robots` lists the names,
:func:`read_fleet` reads every robot's messages in one pass. Event timestamps
are simulated microseconds in the world's log and in ``run.lcmlog``, wall
clock in the planners' own logs and in lcm-logger's; compare runs with
:func:`state_payloads` or the arrays, or a lockstep run's log bytes.
"""

import os

import numpy as np

from .errors import OwmrError
from .lcm_types import (PLAN_CHANNEL, SCAN_CHANNEL, STATE_CHANNEL, SUBGOAL_CHANNEL, laser_scan_t, plan_t,
                        plant_state_t, subgoal_t)

# Scalar fields of plant_state_t -> (key, numpy dtype).
_SCALARS = [
    ("step", "step", np.int64),
    ("t", "t", np.float64),
    ("dt", "dt", np.float64),
    ("setpoint_valid", "setpoint_valid", bool),
    ("fw_state", "fw_state", np.int8),
    ("fw_nmt_state", "fw_nmt_state", np.int8),
    ("fw_controller", "fw_controller", np.int8),
    ("fw_faults", "fw_faults", np.int32),
    ("fw_rejected", "fw_rejected", np.int32),
    ("sync_counter", "sync_counter", np.int32),
    ("cmd_missing", "cmd_missing", np.int32),
    ("rx_rejected", "rx_rejected", np.int32),
    ("overruns", "overruns", np.int32),
]
# 3-vectors split into one key per component.
_TRIPLES = [
    ("pose", ("x", "y", "theta")),
    ("pose_meas", ("x_meas", "y_meas", "theta_meas")),
    ("vel_body", ("vx", "vy", "wz")),
    ("setpoint", ("target_x", "target_y", "target_theta")),
    ("setpoint_vel", ("target_vx", "target_vy", "target_wz")),
]
# 4-vectors kept as N x 4 arrays.
_WHEELS = [
    ("wheel_cmd", np.float64),
    ("wheel_actual", np.float64),
    ("wheel_meas", np.float64),
    ("encoder", np.int32),
]

_SYNC_WORD = b"\xed\xa1\xda\x01"  # starts every event of an LCM log

KEYS = (
    [k for _, k, _ in _SCALARS]
    + [k for _, ks in _TRIPLES for k in ks]
    + [f for f, _ in _WHEELS]
    + ["utime"]
)


def _events(path, channel):
    import lcm

    if not os.path.isfile(path):
        raise OwmrError(f"no such log file: {path}")
    with open(path, "rb") as f:
        head = f.read(4)
    if head and head != _SYNC_WORD:
        raise OwmrError(f"{path}: not an LCM event log (no LCM sync word at the start)")
    try:
        log = lcm.EventLog(path, "r")
    except (IOError, OSError, ValueError) as exc:
        raise OwmrError(f"{path}: not an LCM event log ({exc})") from exc
    try:
        while True:
            try:
                ev = log.read_next_event()
            except (IOError, OSError, ValueError) as exc:
                raise OwmrError(f"{path}: corrupt LCM event log ({exc})") from exc
            if ev is None:
                return
            if channel is None or ev.channel == channel:
                yield ev
    finally:
        log.close()


def _decode(path, ev, lcm_type):
    try:
        return lcm_type.decode(ev.data)
    except ValueError as exc:
        raise OwmrError(f"{path}: event {ev.eventnum} on {ev.channel} does not decode ({exc})") from exc


def read_messages(path, channel=STATE_CHANNEL, lcm_type=plant_state_t):
    """Decoded messages of one channel, in log order, as a list of (utime, msg)."""
    return [(ev.timestamp, _decode(path, ev, lcm_type)) for ev in _events(path, channel)]


def state_payloads(path, channel=STATE_CHANNEL):
    """The raw encoded state messages, in order: equal lists mean identical runs."""
    return [ev.data for ev in _events(path, channel)]


def states_from_messages(msgs):
    """Dict of numpy arrays (see read_states) from plant_state_t messages."""
    n = len(msgs)
    out = {}
    for field, key, dtype in _SCALARS:
        out[key] = np.array([getattr(m, field) for m in msgs], dtype=dtype).reshape(n)
    for field, keys in _TRIPLES:
        arr = np.array([getattr(m, field) for m in msgs], dtype=np.float64).reshape(n, 3)
        for i, key in enumerate(keys):
            out[key] = arr[:, i].copy()
    for field, dtype in _WHEELS:
        out[field] = np.array([getattr(m, field) for m in msgs], dtype=dtype).reshape(n, 4)
    return out


def read_states(path, channel=STATE_CHANNEL):
    """Reads the plant states of a log as a dict of numpy arrays, one row per step.

    Keys: step, t, dt, x, y, theta (true pose), x_meas, y_meas, theta_meas
    (measured pose sent on the bus), vx, vy, wz (true body velocity),
    target_x, target_y, target_theta, target_vx, target_vy, target_wz (latest
    setpoint seen on the bus; setpoint_valid says whether one was), wheel_cmd,
    wheel_actual, wheel_meas (N x 4, rad/s), encoder (N x 4), fw_state,
    fw_nmt_state, fw_controller, fw_faults, fw_rejected, sync_counter, cmd_missing,
    rx_rejected, overruns, and utime (the events' timestamps, microseconds: simulated time in
    the world's log and in run.lcmlog, wall clock in a log lcm-logger wrote).
    A log without state messages gives arrays of length 0.
    """
    return _states(read_messages(path, channel, plant_state_t))


def _states(events):
    out = states_from_messages([m for _, m in events])
    out["utime"] = np.array([u for u, _ in events], dtype=np.int64)
    return out


def read_states_list(path, channel=STATE_CHANNEL):
    """The plant states as a list of dicts (field name -> value), one per step."""
    rows = []
    for utime, m in read_messages(path, channel, plant_state_t):
        row = {f: (list(getattr(m, f)) if isinstance(getattr(m, f), (list, tuple)) else getattr(m, f))
               for f in m.__slots__}
        row["utime"] = utime
        rows.append(row)
    return rows


def read_plans(path, channel=PLAN_CHANNEL):
    """The plans of a log as a list of dicts with seq, t, start, goal, status,
    cost and subgoals (an n x 5 array: x, y, theta, tol_xy, tol_theta)."""
    return _plans(read_messages(path, channel, plan_t))


def _plans(events):
    plans = []
    for utime, m in events:
        plans.append({"utime": utime, "seq": m.seq, "t": m.t, "start": tuple(m.start),
                      "goal": tuple(m.goal), "status": m.status, "cost": m.cost,
                      "subgoals": _subgoal_rows(m.subgoals)})
    return plans


def _subgoal_rows(goals):
    return np.array([[g.x, g.y, g.theta, g.tol_xy, g.tol_theta] for g in goals],
                    dtype=np.float64).reshape(len(goals), 5)


def read_subgoals(path, channel=SUBGOAL_CHANNEL):
    """The sub-goals sent, in order: a dict of utime (the events' timestamps, simulated
    microseconds in a run's log) and subgoals (an n x 5 array as in read_plans)."""
    return _subgoals(read_messages(path, channel, subgoal_t))


def _subgoals(events):
    return {"utime": np.array([u for u, _ in events], dtype=np.int64),
            "subgoals": _subgoal_rows([m for _, m in events])}


def read_scans(path, channel=SCAN_CHANNEL):
    """The LiDAR scans of a log (owmr.laser_scan_t, ROS LaserScan's fields) as a dict of numpy
    arrays, one row per scan: step, t, angle_min, angle_max, angle_increment, scan_time,
    range_min, range_max, n (rays of each scan), ranges (scans x most rays, m; a scan with fewer
    rays is padded with inf, no return) and utime. Ray i of a scan points at the robot's heading
    + angle_min + i * angle_increment (robot frame, counter-clockwise); a range >= range_max
    is no return (scan_returns). A log without scans gives arrays of length 0."""
    return _scans(read_messages(path, channel, laser_scan_t))


_SCAN_SCALARS = [("step", np.int64), ("t", np.float64), ("angle_min", np.float64), ("angle_max", np.float64),
                 ("angle_increment", np.float64), ("scan_time", np.float64), ("range_min", np.float64),
                 ("range_max", np.float64), ("n", np.int64)]


def _scans(events):
    msgs = [m for _, m in events]
    out = {f: np.array([getattr(m, f) for m in msgs], dtype=dtype).reshape(len(msgs))
           for f, dtype in _SCAN_SCALARS}
    width = int(out["n"].max()) if len(msgs) else 0
    ranges = np.full((len(msgs), width), np.inf)
    for i, m in enumerate(msgs):
        ranges[i, :len(m.ranges)] = m.ranges
    out["ranges"] = ranges
    out["utime"] = np.array([u for u, _ in events], dtype=np.int64)
    return out


def scan_returns(scans, i, x, y, theta):
    """The returns of scan i (an index into read_scans' arrays) taken from the pose (x, y,
    theta) in the map frame: an m x 2 array of the points hit, no-return rays left out."""
    r = scans["ranges"][i, :int(scans["n"][i])]
    a = theta + scans["angle_min"][i] + scans["angle_increment"][i] * np.arange(len(r))
    hit = (r < scans["range_max"][i]) & np.isfinite(r)
    return np.column_stack([x + r[hit] * np.cos(a[hit]), y + r[hit] * np.sin(a[hit])])


# A robot's channels: its messages by kind (read_fleet's keys), type and reader.
_KINDS = {STATE_CHANNEL: ("states", plant_state_t, _states), PLAN_CHANNEL: ("plans", plan_t, _plans),
          SCAN_CHANNEL: ("scans", laser_scan_t, _scans), SUBGOAL_CHANNEL: ("subgoals", subgoal_t, _subgoals)}


def _robot_of(channel):
    """(base channel, robot name) of one of a robot's channels ("" for the unnamed robot), or None."""
    for base in _KINDS:
        if channel == base:
            return base, ""
        if channel.startswith(base + "_") and len(channel) > len(base) + 1:
            return base, channel[len(base) + 1:]
    return None


def robots(path):
    """The names of the robots a log holds messages of, in the order they first appear: the
    suffixes NAME of OWMR_PLANT_STATE_NAME, OWMR_PLAN_NAME, OWMR_SCAN_NAME, OWMR_SUBGOAL_NAME;
    "" for a one-robot log's unsuffixed channels; [] for a log with none of them."""
    names = {}
    for ev in _events(path, None):
        which = _robot_of(ev.channel)
        if which is not None:
            names.setdefault(which[1], None)
    return list(names)


def read_fleet(path):
    """Every robot's messages in one pass over the log: {name: {"states": read_states' dict,
    "plans": read_plans' list, "scans": read_scans' dict, "subgoals": read_subgoals' dict}},
    names as robots() gives them (in that order; "" for a one-robot log). A robot without
    messages of a kind gets that kind empty."""
    events = {}
    for ev in _events(path, None):
        which = _robot_of(ev.channel)
        if which is None:
            continue
        base, name = which
        lcm_type = _KINDS[base][1]
        events.setdefault(name, {}).setdefault(base, []).append((ev.timestamp, _decode(path, ev, lcm_type)))
    return {name: {key: parse(by_kind.get(base, [])) for base, (key, _, parse) in _KINDS.items()}
            for name, by_kind in events.items()}


GATEWAY_CHANNEL = "OWMR_GATEWAY"


def read_gateway(path, channel=GATEWAY_CHANNEL):
    """The fault-injecting gateway's records (owmr.gateway_stats_t, docs/faults.md), in log
    order, as dicts: t_us, spec, seed, syncs, fw_off, plant_off, babbling, final, and to_fw and
    to_plant, each {kind: count} with the kinds the record names, in its order."""
    from .lcm_types import PACKAGE_PREFIX  # noqa: F401  (puts the generated types on the path)
    from owmr_lcmtypes.owmr import gateway_stats_t

    out = []
    for _, m in read_messages(path, channel, gateway_stats_t):
        out.append({"t_us": m.t_us, "spec": m.spec, "seed": m.seed, "syncs": m.syncs, "fw_off": m.fw_off,
                    "plant_off": m.plant_off, "babbling": m.babbling, "final": m.final,
                    "to_fw": dict(zip(m.kinds, m.to_fw)), "to_plant": dict(zip(m.kinds, m.to_plant))})
    return out
