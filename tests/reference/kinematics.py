"""Kinematics of the 4-omni-wheel robot, paper Eq. 1-3."""

import numpy as np

DEFAULT_ALPHAS_DEG = (45.0, 135.0, 225.0, 315.0)


class Kinematics:
    """Wheel angles alpha_i [rad], mounting radius R [m], wheel radius r [m]."""

    def __init__(self, alphas, mount_radius, wheel_radius):
        self.alphas = np.asarray(alphas, dtype=float)
        self.R = float(mount_radius)
        self.r = float(wheel_radius)
        # Eq. 1: V_w = (1/r) [-sin a_i, cos a_i, R] v.
        self.J = np.column_stack(
            [-np.sin(self.alphas), np.cos(self.alphas), np.full(len(self.alphas), self.R)]
        ) / self.r
        if np.linalg.matrix_rank(self.J) < 3:
            raise ValueError("rank-deficient wheel layout")
        # Eq. 2: J+ = (J^T J)^-1 J^T.
        self.J_pinv = np.linalg.solve(self.J.T @ self.J, self.J.T)

    def inverse(self, vx, vy, wz):
        """Body twist -> wheel angular speeds [rad/s]."""
        return self.J @ np.array([vx, vy, wz], dtype=float)

    def forward(self, wheels):
        """Wheel angular speeds -> body twist (vx, vy, wz), least squares."""
        return self.J_pinv @ np.asarray(wheels, dtype=float)
