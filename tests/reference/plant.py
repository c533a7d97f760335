"""Ideal kinematic plant: the wheels turn exactly at their commanded speeds.

The body twist is the least-squares forward kinematics J+ w (Eq. 3 through
Eq. 2); the pose integrates it in the world frame over one period with the
heading at mid-period: p += R(theta + wz dt / 2) (vx, vy) dt, theta += wz dt.
"""

import math

import numpy as np


class IdealPlant:
    def __init__(self, kin, pose=(0.0, 0.0, 0.0)):
        self.kin = kin
        self.pose = np.array(pose, dtype=float)

    def step(self, wheels, dt):
        vx, vy, wz = self.kin.forward(wheels)
        th = self.pose[2] + 0.5 * wz * dt
        c, s = math.cos(th), math.sin(th)
        self.pose += np.array([(c * vx - s * vy) * dt, (s * vx + c * vy) * dt, wz * dt])
        return self.pose.copy()
