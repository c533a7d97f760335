"""Closed-loop point-to-point runs and the paper's figures of merit.

Settling time: the first time after which the distance error stays within
2 % of the initial distance and the heading error within 2 % of the initial
heading error, to the end of the run. RMS error: root mean square of the
distance to the target over every control step of the run (section 5.1.1
gives 5.69 m for BLS and 5.70 m for PID without stating the window; our runs
last 20 s).
"""

import math

import numpy as np

from .motion import Motion, MotionParams, wrap
from .plant import IdealPlant

START = (0.0, 0.0, 0.0)
TARGET = (12.0, 11.0, 2.0 * math.pi / 3.0)
STEPS = 2000
SETTLING_BAND = 0.02


def run(controller_step, kin, steps=STEPS, dt=0.01, start=START, target=TARGET):
    """Runs controller_step(pose, target) -> wheels against the ideal plant.
    Returns the poses before each step, shape (steps + 1, 3), the last row
    the final pose."""
    plant = IdealPlant(kin, start)
    poses = np.empty((steps + 1, 3))
    poses[0] = plant.pose
    for k in range(steps):
        wheels = controller_step(tuple(plant.pose), target)
        poses[k + 1] = plant.step(wheels, dt)
    return poses


def run_reference(ctrl, params=None, **kw):
    params = params or MotionParams()
    params.ctrl = ctrl
    m = Motion(params)
    poses = run(lambda pose, tgt: m.step(pose, tgt)[0], m.kin, dt=params.dt, **kw)
    return poses


def metrics(poses, dt=0.01, target=TARGET):
    d = np.hypot(target[0] - poses[:, 0], target[1] - poses[:, 1])
    e = np.abs(wrap(target[2] - poses[:, 2]))
    ok = (d <= SETTLING_BAND * d[0]) & (e <= SETTLING_BAND * e[0])
    bad = np.nonzero(~ok)[0]
    if len(bad) == 0:
        settle = 0.0
    elif bad[-1] == len(ok) - 1:
        settle = math.inf
    else:
        settle = (bad[-1] + 1) * dt
    return {
        "settling_s": settle,
        "rms_m": float(np.sqrt(np.mean(d[:-1] ** 2))),
        "final_dist_m": float(d[-1]),
        "final_heading_rad": float(e[-1]),
    }


def main():
    for ctrl in ("bls", "pid"):
        m = metrics(run_reference(ctrl))
        print(ctrl, " ".join(f"{k}={v:.4g}" for k, v in m.items()))


if __name__ == "__main__":
    main()
