"""Moving references: the pose and velocity a robot is asked to follow, step by step.

A scenario with ``reference: circle`` or ``reference: random_target``
(owmr.scenario, docs/controller.md "Moving references") has the commander of
``owmr run`` stream, on each lockstep SYNC, the reference pose of the next
control step as a pose setpoint and its velocity as the VelFf feed-forward
(world frame). This module only computes them; it sends nothing.

Both references are sampled on the control grid t_k = k dt, k = 0, 1, ...:
``poses(n)`` is an n x 3 array (x, y, theta) and ``velocities(n)`` n x 3
(vx, vy, omega). The heading is constant (the scenario's ``heading``), so
omega is 0: an omni-wheel robot tracks a path without turning.

- Circle: p(t) = c + R (cos phi(t), sin phi(t)), phi(t) = phi0 + v t / R
  (counter-clockwise, phi0 = 0: the start is c + (R, 0)), velocity
  v (-sin phi, cos phi), analytic at t_k; after ``laps`` laps (time
  laps 2 pi R / v) the reference stays at the end point with velocity 0.
- Random target: a seeded walk whose samples p_k are the vertices of a
  polyline of total length ``length``. Every ``segment_s`` seconds a new
  speed knot is drawn uniformly in [speed_min, speed_max] and a new turn rate
  uniformly in [-turn_rate_max, turn_rate_max]; the speed is interpolated
  linearly between knots (so it is continuous and its change bounded by
  (speed_max - speed_min) / segment_s), the turn rate held within a segment.
  Step k moves the heading of travel by the step's turn rate times dt and
  the point by the step's mean speed times dt along the mid-step heading;
  the last step is shortened so the length is ``length`` (to LENGTH_TOL), after which
  the target stands. The velocity of step k is (p_{k+1} - p_k) / dt, the one
  that carries the reference to its next sample. The first heading of travel
  is drawn uniformly in [-pi, pi). The generator is Python's ``random.Random``
  (Mersenne Twister, the same stream on every platform and Python 3
  version), seeded with ``seed``.
"""

import math
import random

import numpy as np

# The walk ends when less than this is left of its length (m): sums of steps round.
LENGTH_TOL = 1e-9


class Circle:
    def __init__(self, centre, radius, speed, laps, heading=0.0, dt=0.01):
        self.centre = (float(centre[0]), float(centre[1]))
        self.radius, self.speed, self.laps = float(radius), float(speed), float(laps)
        self.heading, self.dt = float(heading), float(dt)

    @property
    def duration_s(self):
        """Time of the laps, s."""
        return self.laps * 2.0 * math.pi * self.radius / self.speed

    @property
    def length_m(self):
        return self.laps * 2.0 * math.pi * self.radius

    def _phase(self, n):
        t = np.minimum(np.arange(n) * self.dt, self.duration_s)
        return t * self.speed / self.radius, np.arange(n) * self.dt < self.duration_s

    def poses(self, n):
        phi, _ = self._phase(n)
        cx, cy = self.centre
        return np.column_stack([cx + self.radius * np.cos(phi), cy + self.radius * np.sin(phi),
                                np.full(n, self.heading)])

    def velocities(self, n):
        phi, moving = self._phase(n)
        v = np.where(moving, self.speed, 0.0)
        return np.column_stack([-v * np.sin(phi), v * np.cos(phi), np.zeros(n)])


class RandomTarget:
    def __init__(self, seed, length=30.0, speed_min=0.3, speed_max=1.0, turn_rate_max=0.5, segment_s=2.0,
                 start=(0.0, 0.0), heading=0.0, dt=0.01):
        self.seed, self.length = int(seed), float(length)
        self.speed_min, self.speed_max = float(speed_min), float(speed_max)
        self.turn_rate_max, self.segment_s = float(turn_rate_max), float(segment_s)
        self.start, self.heading, self.dt = (float(start[0]), float(start[1])), float(heading), float(dt)
        self._points, self._turn = self._walk()

    def _walk(self):
        """The polyline's vertices p_0 .. p_m (p_m at the whole length) and each step's turn rate."""
        rng = random.Random(self.seed)
        per_segment = max(1, int(round(self.segment_s / self.dt)))
        travel = rng.uniform(-math.pi, math.pi)
        knot0, knot1 = rng.uniform(self.speed_min, self.speed_max), rng.uniform(self.speed_min, self.speed_max)
        turn = rng.uniform(-self.turn_rate_max, self.turn_rate_max)
        pts, turns = [self.start], []
        x, y = self.start
        done, k = 0.0, 0
        while self.length - done > LENGTH_TOL:
            j = k % per_segment
            if j == 0 and k > 0:
                knot0, knot1 = knot1, rng.uniform(self.speed_min, self.speed_max)
                turn = rng.uniform(-self.turn_rate_max, self.turn_rate_max)
            # Mean speed over the step: the linear ramp's value at its middle.
            s = knot0 + (knot1 - knot0) * (j + 0.5) / per_segment
            step = min(s * self.dt, self.length - done)
            mid = travel + 0.5 * turn * self.dt
            x, y = x + step * math.cos(mid), y + step * math.sin(mid)
            travel += turn * self.dt
            done += step
            pts.append((x, y))
            turns.append(turn)
            k += 1
        return np.array(pts), np.array(turns)

    @property
    def steps(self):
        """Steps the walk takes (then the target stands)."""
        return len(self._points) - 1

    @property
    def duration_s(self):
        return self.steps * self.dt

    @property
    def turn_rates(self):
        """The turn rate of each step of the walk, rad/s."""
        return self._turn.copy()

    def poses(self, n):
        idx = np.minimum(np.arange(n), self.steps)
        p = self._points[idx]
        return np.column_stack([p[:, 0], p[:, 1], np.full(n, self.heading)])

    def velocities(self, n):
        chords = np.diff(self._points, axis=0) / self.dt
        v = np.zeros((n, 3))
        m = min(n, self.steps)
        v[:m, :2] = chords[:m]
        return v


def from_scenario(sc):
    """The reference of a loaded scenario with a ``reference`` key (owmr.scenario), or None."""
    kind = sc.get("reference")
    if kind is None:
        return None
    dt = float(sc["dt_s"])
    if kind == "circle":
        c = sc["circle"]
        return Circle(c["centre"], c["radius"], c["speed"], c["laps"], c["heading"], dt)
    w = sc["random_target"]
    seed = sc["seed"] if w.get("seed") is None else w["seed"]
    return RandomTarget(seed, w["length"], w["speed_min"], w["speed_max"], w["turn_rate_max"], w["segment_s"],
                        w["start"], w["heading"], dt)
