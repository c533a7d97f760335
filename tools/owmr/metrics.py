"""Performance figures of a point-to-point run, as the demo reports them.

The paper (section 5.1.1) gives an "RMS error" of 5.69 (BLS) and 5.70 (PID)
for the move (0,0,0) -> (12 m, 11 m, 2*pi/3), without units or a formula.
The starting distance is 16.28 m, and a value of about 5.7 is what the
root-mean-square of the distance to the target over the run gives for an
approach that settles in about 11 s, so we read it as

    RMS = sqrt(mean over the run's steps of |p_target - p(t)|^2)   [m]

with the true position p(t) sampled at every control step from t = 0 to the
end of the run (the demo runs 20 s). It depends on the run's length, which
the paper does not state either; both controllers are measured over the same
window, so their ratio is comparable.

Settling time: the first time after which the distance error stays within
2 % of the initial distance (0.33 m for the paper's task) until the end of
the run. The heading is left out: under the paper's 3 % localisation noise
the measured heading scatters by about 3.6 degrees at the target, and the
true heading error follows it, so a 2 % band of the initial heading error
(2.4 degrees) is never held; the final heading error is reported apart.

A moving reference (the paper's sections 5.1.2 and 5.1.3, owmr.reference):
the RMS tracking error is

    RMS = sqrt(mean over all control steps k of |p_ref,k - p_k|^2)   [m]

with p_k the true position of step k and p_ref,k the reference of that step:
the ``setpoint`` the plant logs in record k, which in lockstep is the
setpoint in force when SYNC k went out, the one the firmware stepped on. It
is the formula of the point-to-point RMS with a target that moves, and it
needs the LCM log alone.
"""

import numpy as np

SETTLING_BAND = 0.02


def wrap(a):
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def distance_error(states):
    return np.hypot(states["target_x"] - states["x"], states["target_y"] - states["y"])


def heading_error(states):
    return wrap(states["target_theta"] - states["theta"])


def rms_distance_error(states):
    d = distance_error(states)
    return float(np.sqrt(np.mean(d**2)))


def rms_tracking_error(states):
    """RMS over all steps of the distance from the true position to the step's logged setpoint, m."""
    return rms_distance_error(states)


def settling_time(states, band=SETTLING_BAND):
    """Seconds from the start until the distance error stays inside its band; None if never."""
    t = np.asarray(states["t"], dtype=float)
    d = distance_error(states)
    ok = d <= band * max(d[0], 1e-9)
    if not ok[-1]:
        return None
    outside = np.nonzero(~ok)[0]
    first_in = 0 if len(outside) == 0 else outside[-1] + 1
    return float(t[first_in] - t[0])


def summary(states):
    """The figures the demo prints for one run."""
    d = distance_error(states)
    h = heading_error(states)
    return {
        "rms_distance_error_m": rms_distance_error(states),
        "settling_time_s": settling_time(states),
        "final_distance_error_m": float(d[-1]),
        "final_heading_error_deg": float(np.degrees(abs(h[-1]))),
        "max_distance_error_m": float(np.max(d)),
        "steps": int(len(states["t"])),
        "duration_s": float(states["t"][-1] - states["t"][0]),
    }


def tracking_summary(states):
    """The figures of a run that tracks a moving reference."""
    d = distance_error(states)
    return {
        "rms_tracking_error_m": rms_tracking_error(states),
        "max_tracking_error_m": float(np.max(d)),
        "final_tracking_error_m": float(d[-1]),
        "steps": int(len(states["t"])),
        "duration_s": float(states["t"][-1] - states["t"][0]),
    }


EFFORT_WEIGHT = 0.2


def itae(states):
    """ITAE of the distance error, sum_k t_k |e_k| dt with t_k from the first step, m s^2."""
    t = np.asarray(states["t"], dtype=float)
    dt = float(states["dt"][0]) if len(t) else 0.0
    return float(np.sum((t - t[0]) * distance_error(states)) * dt) if len(t) else 0.0


def control_effort(states):
    """Integral of the squared rate of the wheel-speed commands over the run, rad^2/s^3: the sum
    over steps and wheels of ((w_k - w_k-1) / dt)^2 dt, the command before the first step 0."""
    w = np.asarray(states["wheel_cmd"], dtype=float)
    if len(w) == 0:
        return 0.0
    dt = float(states["dt"][0])
    rate = np.diff(w, axis=0, prepend=np.zeros((1, w.shape[1]))) / dt
    return float(np.sum(rate**2) * dt)


def tuning_cost(itae_value, effort_value, itae_ref, effort_ref, weight=EFFORT_WEIGHT):
    """J = ITAE / ITAE_ref + weight * effort / effort_ref: one run's cost against its task's
    reference values (both > 0)."""
    return float(itae_value / itae_ref + weight * effort_value / effort_ref)
