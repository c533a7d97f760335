"""The moving references (tools/owmr/reference.py) against values computed by hand or from
their definitions: the circle's analytic positions and velocities, the walk's length,
speed and turn-rate bounds and its determinism per seed."""

import math

import numpy as np
import pytest

from owmr.reference import Circle, RandomTarget


def test_circle_positions_and_velocities_are_analytic():
    # Radius 2 m at 0.5 m/s: a quarter lap takes pi s; dt 0.25 s puts t = pi/2 ... on the grid
    # only approximately, so check at the exact samples k dt with the formulas written out.
    c = Circle(centre=(1.0, -3.0), radius=2.0, speed=0.5, laps=1, heading=0.7, dt=0.25)
    n = 10
    p, v = c.poses(n), c.velocities(n)
    for k in range(n):
        phi = 0.5 * 0.25 * k / 2.0          # v t / R
        assert p[k, 0] == pytest.approx(1.0 + 2.0 * math.cos(phi), abs=1e-12)
        assert p[k, 1] == pytest.approx(-3.0 + 2.0 * math.sin(phi), abs=1e-12)
        assert p[k, 2] == 0.7
        assert v[k, 0] == pytest.approx(-0.5 * math.sin(phi), abs=1e-12)
        assert v[k, 1] == pytest.approx(0.5 * math.cos(phi), abs=1e-12)
        assert v[k, 2] == 0.0
    # The start is centre + (R, 0); every sample is R from the centre and moves at the speed.
    assert tuple(p[0, :2]) == (3.0, -3.0)
    np.testing.assert_allclose(np.hypot(p[:, 0] - 1.0, p[:, 1] + 3.0), 2.0, atol=1e-12)
    np.testing.assert_allclose(np.hypot(v[:, 0], v[:, 1]), 0.5, atol=1e-12)
    # Velocity perpendicular to the radius, counter-clockwise (cross product > 0).
    cross = (p[:, 0] - 1.0) * v[:, 1] - (p[:, 1] + 3.0) * v[:, 0]
    np.testing.assert_allclose(cross, 2.0 * 0.5, atol=1e-12)


def test_circle_duration_and_rest_after_the_laps():
    c = Circle(centre=(0.0, 0.0), radius=1.0, speed=math.pi / 2, laps=2, dt=0.5)
    assert c.duration_s == pytest.approx(8.0)        # 2 laps of 2 pi m at pi/2 m/s
    assert c.length_m == pytest.approx(4 * math.pi)
    p, v = c.poses(24), c.velocities(24)
    # A lap takes 4 s: t = 1 s is a quarter lap, (0, 1); t = 2 s half a lap, (-1, 0).
    np.testing.assert_allclose(p[2, :2], [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(p[4, :2], [-1.0, 0.0], atol=1e-12)
    # From t = 8 s on it stands at the end point, (1, 0), with no velocity.
    np.testing.assert_allclose(p[16:, :2], np.tile([1.0, 0.0], (8, 1)), atol=1e-12)
    assert (v[16:] == 0.0).all() and np.hypot(v[15, 0], v[15, 1]) == pytest.approx(math.pi / 2)


WALK = dict(length=30.0, speed_min=0.3, speed_max=1.0, turn_rate_max=0.5, segment_s=2.0, dt=0.01)


@pytest.mark.parametrize("seed", [1, 2, 17])
def test_walk_length_and_bounds(seed):
    w = RandomTarget(seed, **WALK)
    n = w.steps + 1
    p, v = w.poses(n), w.velocities(n)
    chords = np.hypot(*np.diff(p[:, :2], axis=0).T)
    assert chords.sum() == pytest.approx(30.0, abs=1e-9)
    assert p[0, 0] == 0.0 and p[0, 1] == 0.0
    speed = chords / 0.01
    assert speed.max() <= 1.0 + 1e-9
    assert speed[:-1].min() >= 0.3 - 1e-9            # the last step is shortened to the length
    # Turn rate: the direction of travel changes by at most turn_rate_max dt between steps.
    travel = np.unwrap(np.arctan2(np.diff(p[:, 1]), np.diff(p[:, 0])))
    assert np.abs(np.diff(travel)).max() <= 0.5 * 0.01 + 1e-9
    assert np.abs(w.turn_rates).max() <= 0.5
    # The speed is continuous: it changes by at most (speed_max - speed_min) / segment_s per second.
    assert np.abs(np.diff(speed[:-1])).max() <= (1.0 - 0.3) / 2.0 * 0.01 + 1e-9
    # The velocity of step k carries the reference to sample k + 1.
    np.testing.assert_allclose(p[:-1, :2] + v[:-1, :2] * 0.01, p[1:, :2], atol=1e-12)
    # The duration is the steps taken; then the target stands.
    assert w.duration_s == pytest.approx(w.steps * 0.01)
    assert 30.0 / 1.0 <= w.duration_s <= 30.0 / 0.3 + 0.01
    later = w.poses(n + 50)
    assert (later[n:, :2] == p[-1, :2]).all() and (w.velocities(n + 50)[n - 1:] == 0.0).all()


def test_walk_is_deterministic_per_seed():
    a, b, c = (RandomTarget(s, **WALK) for s in (5, 5, 6))
    assert a.steps == b.steps
    assert np.array_equal(a.poses(a.steps + 1), b.poses(b.steps + 1))
    n = min(a.steps, c.steps)
    assert not np.array_equal(a.poses(n)[1:], c.poses(n)[1:])


def test_walk_with_constant_speed_and_no_turn_is_a_straight_line():
    w = RandomTarget(3, length=2.0, speed_min=0.5, speed_max=0.5, turn_rate_max=0.0, segment_s=1.0,
                     start=(1.0, 2.0), dt=0.01)
    assert w.steps == 400                            # 2 m at 0.5 m/s
    p = w.poses(401)
    d = p[-1, :2] - p[0, :2]
    assert math.hypot(*d) == pytest.approx(2.0, abs=1e-9)
    # Every point on the line from the start in the first direction.
    u = d / math.hypot(*d)
    off = (p[:, 0] - 1.0) * u[1] - (p[:, 1] - 2.0) * u[0]
    np.testing.assert_allclose(off, 0.0, atol=1e-12)
