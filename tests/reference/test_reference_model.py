"""The double-precision reference model checked against the paper's equations
and against properties that do not depend on any implementation."""

import math

import numpy as np
import pytest

from reference import bls, motion, pid, sim
from reference.kinematics import DEFAULT_ALPHAS_DEG, Kinematics


def default_kin():
    return Kinematics(np.radians(DEFAULT_ALPHAS_DEG), 0.20, 0.05)


def test_pseudo_inverse_is_eq3_for_the_default_layout():
    k = default_kin()
    a = k.alphas
    eq3 = k.r / 2 * np.vstack([-np.sin(a), np.cos(a), np.full(4, 1 / (2 * k.R))])
    assert np.allclose(k.J_pinv, eq3, atol=1e-12)
    assert np.allclose(k.J_pinv @ k.J, np.eye(3), atol=1e-12)


def test_forward_inverts_inverse_for_any_layout():
    rng = np.random.default_rng(0)
    for _ in range(50):
        k = Kinematics(rng.uniform(0, 2 * np.pi, 4), rng.uniform(0.1, 1), rng.uniform(0.02, 0.2))
        v = rng.uniform(-2, 2, 3)
        assert np.allclose(k.forward(k.inverse(*v)), v, atol=1e-9)


def test_rank_deficient_layout_is_rejected():
    with pytest.raises(ValueError):
        Kinematics([0.3] * 4, 0.2, 0.05)


def test_sine_and_sigmoid_cross_three_times():
    """The curves of Eq. 9 cross near 0.0016, 0.6419 and 0.9333; rho_c is the
    middle one, where the sigmoid overtakes the sine."""
    r = np.linspace(0, 1, 200001)
    f = 1 / (1 + np.exp(-12 * (r - 0.5))) - np.sin(np.pi / 2 * r)
    roots = r[np.nonzero(np.diff(np.sign(f)))[0]]
    assert len(roots) == 3
    assert roots[0] == pytest.approx(0.0016, abs=1e-4)
    assert roots[1] == pytest.approx(bls.RHO_C, abs=1e-5)
    assert roots[2] == pytest.approx(0.9333, abs=1e-4)
    assert bls.RHO_C == pytest.approx(0.641932, abs=1e-6)


def test_si_is_continuous_and_bounded():
    rc = bls.RHO_C
    assert bls.si_design(rc - 1e-12) == pytest.approx(bls.si_design(rc + 1e-12), abs=1e-9)
    assert bls.si_design(0.0) == 0.0 and bls.si_design(-1.0) == 0.0
    assert bls.si_design(5.0) == bls.si_design(1.0) == pytest.approx(1 / (1 + math.exp(-6)))
    for rho in np.linspace(-1, 2, 3001):
        assert 0.0 <= bls.si_design(rho) <= 1.0


def test_bls_guards_and_learning():
    b = bls.Bls(bls.default_params("trans"))
    b.step(3.0)
    assert b.rew == b.p.rew_max  # first step: the integral is 0
    rng = np.random.default_rng(1)
    prev = b.g_a
    for e in np.abs(rng.normal(2.0, 2.0, 3000)):
        b.step(e)
        assert b.g_a >= prev  # Eq. 7: monotonic
        assert -b.p.g_ofc_max <= b.g_ofc <= b.p.g_ofc_max
        assert 0 <= b.rew <= b.p.rew_max
        assert abs(b.u) <= b.p.out_max
        prev = b.g_a
    ga, go = b.g_a, b.g_ofc
    b.step(0.0)
    assert b.rew == b.p.rew_zero and b.g_a == ga and b.g_ofc == go and b.u == 0.0
    with pytest.raises(ValueError):
        bls.Bls(bls.BlsParams(alpha=0.2, beta=0.1))


def test_bls_reward_is_eq11():
    b = bls.Bls(bls.default_params("trans"))
    for _ in range(500):
        b.step(4.0)
    i_prev = b.mo_int
    b.step(3.9)
    assert b.rew == pytest.approx(min(b.si + 1 / (b.si * i_prev), b.p.rew_max))


def test_pid_anti_windup():
    c = pid.Pid(pid.PidParams(kp=1.0, ki=2.0, kd=0.0, i_max=10.0, out_min=-1.0, out_max=1.0))
    for _ in range(1000):
        assert c.step(5.0, 0.0) == 1.0
    assert c.i_term == 0.0
    assert c.step(-0.5, 0.0) == pytest.approx(-0.51)


def test_motion_body_frame_and_wheel_scaling():
    p = motion.MotionParams(ctrl="pid", a_max=1e3, alpha_max=1e3, v_max=5.0, wheel_max=1e3)
    m = motion.Motion(p)
    w_free, tm = m.step((0.0, 0.0, math.pi / 2), (5.0, 0.0, math.pi / 2))
    # The world +x target lies along body -y when the robot faces +y.
    assert tm["body"][1] < 0 and abs(tm["body"][0]) < 1e-12
    p2 = motion.MotionParams(ctrl="pid", a_max=1e3, alpha_max=1e3, v_max=5.0, wheel_max=8.0)
    w_sat, tm2 = motion.Motion(p2).step((0.0, 0.0, math.pi / 2), (5.0, 0.0, math.pi / 2))
    assert "wheel" in tm2["flags"]
    assert np.max(np.abs(w_sat)) == pytest.approx(8.0)
    assert np.allclose(w_sat / 8.0, w_free / np.max(np.abs(w_free)))


@pytest.mark.parametrize("ctrl", ["bls", "pid"])
def test_point_to_point_reference_runs(ctrl):
    m = sim.metrics(sim.run_reference(ctrl))
    assert 9.0 <= m["settling_s"] <= 13.0
    assert m["final_dist_m"] < 1e-3 and m["final_heading_rad"] < 1e-3
