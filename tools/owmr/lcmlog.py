"""Reads a run's LCM event log into numpy arrays.

A run's log (written by owmr-plant ``--log FILE`` or by lcm-logger) holds one
``owmr.plant_state_t`` per step on channel OWMR_PLANT_STATE, and possibly
``owmr.plan_t`` on OWMR_PLAN. Event timestamps are wall-clock (LCM's own);
the state itself holds none, so compare runs with :func:`state_payloads` or
the arrays, never the event times.
"""

import os

import numpy as np

from .errors import OwmrError
from .lcm_types import PLAN_CHANNEL, STATE_CHANNEL, plan_t, plant_state_t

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


def read_messages(path, channel=STATE_CHANNEL, lcm_type=plant_state_t):
    """Decoded messages of one channel, in log order, as a list of (utime, msg)."""
    out = []
    for ev in _events(path, channel):
        try:
            out.append((ev.timestamp, lcm_type.decode(ev.data)))
        except ValueError as exc:
            raise OwmrError(f"{path}: event {ev.eventnum} on {channel} does not decode ({exc})") from exc
    return out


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
    rx_rejected, overruns, and utime (the events' wall-clock timestamps, microseconds).
    A log without state messages gives arrays of length 0.
    """
    events = read_messages(path, channel, plant_state_t)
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
    plans = []
    for utime, m in read_messages(path, channel, plan_t):
        sub = np.array([[g.x, g.y, g.theta, g.tol_xy, g.tol_theta] for g in m.subgoals],
                       dtype=np.float64).reshape(len(m.subgoals), 5)
        plans.append({"utime": utime, "seq": m.seq, "t": m.t, "start": tuple(m.start),
                      "goal": tuple(m.goal), "status": m.status, "cost": m.cost, "subgoals": sub})
    return plans
