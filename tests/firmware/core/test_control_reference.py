"""The fixed-point controllers against the double-precision reference model.

The reference (tests/reference) is independent code, given the same
parameters as the C core after their rounding to Q16.16, and the same
(rounded) inputs, so every difference measured is the arithmetic of the core.

Each tolerance below is a number written here, derived from the Q16.16
format and the operations of bls.c, pid.c and motion.c (which products are
rounded, which constants are rounded, how errors carry from step to step);
the measured values are in docs/controller.md. The bounds that the headers
document (BLS_SI_ERR_BOUND, ...) are not used as tolerances: a separate test
checks that each is no looser than the number derived here.

Where a derivation is a worst case it says so; where it adds up rounding
sources over many steps without proving that the earlier differences do not
grow, it says "budget".
"""

import math
import pathlib
import re
import sys

import numpy as np
import pytest

import corelib_control as cc

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))
from reference import bls as rbls  # noqa: E402
from reference import motion as rmotion  # noqa: E402
from reference import pid as rpid  # noqa: E402
from reference import sim as rsim  # noqa: E402
from reference.kinematics import Kinematics  # noqa: E402

INCLUDE = pathlib.Path(__file__).resolve().parents[3] / "firmware" / "core" / "include"
LSB = 1.0 / 65536.0
STEPS = 2000  # length of each error sequence and of the closed-loop runs


def header_bound(header, name):
    """Value of `#define NAME FX(x)` in a core header."""
    text = (INCLUDE / header).read_text()
    m = re.search(rf"#define\s+{name}\s+FX\(([-0-9.eE]+)\)", text)
    assert m, f"{name} not in {header}"
    return float(m.group(1))


# ---- tolerances -------------------------------------------------------------
#
# Error sources used below (1 LSB = 2^-16):
# - every rounded Q16.16 product or quotient: 0.5 LSB;
# - fx_sin, fx_sigmoid: 0.5 LSB + 3e-4 LSB (0.50029 and 0.50033 LSB, derived
#   in test_fx_reference.py); written 0.501;
# - FX_HALF_PI = 102944 / 65536 is pi/2 + 0.2919 LSB.

# SI = fx_sin(fx_mul(FX_HALF_PI, rho)): the constant's 0.292 LSB times rho <= 1,
# plus the product's rounding 0.5 LSB, carried by the sine's slope <= 1, plus
# fx_sin's 0.501 LSB: 1.293 LSB. The sigmoid branch, fx_sigmoid(12 (rho - 0.5)),
# has an exact argument: 0.501 LSB. rho is the same Q16.16 value on both sides.
SI_TOL = 1.3 * LSB

# rho_c: the bisection compares the fixed-point sigmoid and sine, whose
# difference is off by at most 0.501 + 1.293 = 1.794 LSB; at the root the
# difference of the true curves has slope 12 s (1 - s) - (pi/2) cos(pi/2 rho_c)
# = 1.5638 - 0.8376 = 0.7262, so the root moves by at most 1.794 / 0.7262 =
# 2.47 LSB; the bisection returns lo, up to 1 LSB below the fixed-point root:
# 3.47 LSB.
RHO_C_TOL = 3.5 * LSB

# SI as bls_step forms it from an error e: rho = round(|e| inv_norm), inv_norm =
# fx_div(1, err_norm) within 0.5 LSB of 1/err_norm, so rho is within
# 0.5 |e| + 0.5 LSB of |e| / err_norm, i.e. 0.5 err_norm + 0.5 LSB where rho < 1
# (3.0 LSB for err_norm 5 m, 2.07 LSB for pi); times the largest slope of the
# SI curve, pi/2 (the sigmoid's is 1.564 at rho_c and less above), plus SI_TOL:
# 1.571 * 3.0 + 1.3 = 6.0 LSB (translation), 1.571 * 2.07 + 1.3 = 4.6 LSB (rotation).
SI_STEP_ERR = {"trans": 6.0 * LSB, "rot": 4.6 * LSB}

# BLS gains after a 2000-step sequence (budget): each step rounds each
# learning product once (mul3_unit, 0.5 LSB), added up over the steps:
# 2000 * 0.5 LSB = 0.0153. The SI error that enters each update is assumed not
# to build up: both rules contract the gain they update (factors 1 - alpha SI^2
# and 1 - beta SI^2) and a gain at its bound is the same on both sides. The
# one-step test below bounds a single step without this assumption.
BLS_GAIN_TOL = 0.0153

# BLS output u = round(out_gain (qmul(G_A, SI) - qmul(G_OFC, SI))): the two
# products round (1 LSB), the gains differ by <= BLS_GAIN_TOL each and are
# multiplied by SI <= 1, SI differs by SI_STEP_ERR, multiplied by
# |G_A - G_OFC| <= g_a_max + g_ofc_max = 40; times out_gain, plus the output's
# rounding (0.5 LSB); clipping only shrinks a difference.
# trans: 1.8 (2 * 0.0153 + 40 * 6.0 LSB + 1 LSB) + 0.5 LSB = 0.0617
# rot:   1.5 (2 * 0.0153 + 40 * 4.6 LSB + 1 LSB) + 0.5 LSB = 0.0501
BLS_OUT_TOL = {"trans": 0.062, "rot": 0.0502}

# PID output, 2000-step sequences. P = kp e and I = ki ie round once each
# (1 LSB); ie is exact (Q32 sum of the exact products e dt) as long as the hold
# decisions agree. D: kd_over_dt = fx_div(kd, dt) within 0.5 LSB, so D_raw is
# within 0.5 |dy| + 0.5 LSB; the filter D += a (D_raw - D), a = fx_div(dt,
# d_tf + dt) within 0.5 LSB, adds 0.5 |D_raw - D| + 0.5 LSB per step, and
# forgets earlier differences by (1 - a) per step, so the D difference stays
# below (a (0.5 |dy| + 0.5) + 0.5 |D_raw - D| + 0.5) / a LSB, with 1/a = 6.0
# (dt 0.01, d_tf 0.05). The sequences move by |dy| <= 8 m (jumps, translation)
# and 6.4 rad (rotation), so |D_raw| <= kd/dt |dy| = 10 * 8 = 80 and
# 20 * 6.4 = 128, and |D_raw - D| <= twice that (D is an average of D_raw):
# trans: 1 + 0.5 * 8 + 0.5 + 6 * (0.5 * 160 + 0.5) = 488.5 LSB = 0.0075
# rot:   1 + 0.5 * 6.4 + 0.5 + 6 * (0.5 * 256 + 0.5) = 775.7 LSB = 0.0118
PID_OUT_TOL = {"trans": 0.0075, "rot": 0.0119}

# Wheel speeds after 40 steps from a fresh state at a still pose (budget).
# Controller inputs: d = fx_hypot(dx, dy) and the wrapped heading error are
# rounded (0.5 LSB), which moves rho by 0.1 LSB (err_norm 5) and 0.16 LSB (pi)
# and SI by pi/2 times that: SI within 6.2 LSB (trans) and 4.85 LSB (rot).
# Controllers over 40 steps: BLS gains 40 * 0.5 LSB = 20 LSB, so (as for
# BLS_OUT_TOL) s within 1.8 (2 * 20 + 40 * 6.2 + 1) + 0.5 = 521 LSB and w within
# 1.5 (2 * 20 + 40 * 4.85 + 1) + 0.5 = 353 LSB; PID with dy = 0 (still pose,
# D = 0): the roundings of P and I (1 LSB) and kp times the input's 0.5 LSB:
# 1.5 LSB (trans), 2 LSB (rot), and I's share of it, ki 40 * 0.5 * 0.01 LSB:
# 0.2 LSB.
# Velocity pipeline, per step and component: the direction dx s / d (d's
# 0.5 LSB rounding is s 0.5 / d LSB, <= 1 LSB for d >= 0.9 m; the product
# rounded) 1.5 LSB, the v_max scaling 1 LSB, the acceleration limit
# (dv_max = round(a_max dt), the norm, the scaling) 1.5 LSB; the acceleration
# limit hands the previous command's difference on unchanged, so 40 steps add
# up: 40 * 4 = 160 LSB per component, |dv| <= sqrt 2 * 160 = 226 LSB; the
# yaw-rate limit adds dw_max's 0.5 LSB a step: 20 LSB.
# Body frame: fx_sincos 0.501 LSB each on |v| <= 2 m/s and one rounding per
# component: 3 LSB each. Kinematics (default layout, r 0.05, R 0.2):
# |dw_i| <= 0.707/r (|dbx| + |dby|) + (R/r) |dw| + 0.539 LSB (kin_inverse,
# test_kin_reference.py) <= 20 |dv| + 14.14 * 6 + 4 |dw| + 0.54, and the wheel
# scaling 1 LSB.
# BLS: 20 (521 + 226) + 85 + 4 (353 + 20) + 1.6 = 16459 LSB = 0.2512 rad/s
# PID: 20 (1.5 + 226) + 85 + 4 (2.2 + 20) + 1.6 = 4724 LSB = 0.0721 rad/s
MOTION_WHEEL_TOL = {"bls": 0.2512, "pid": 0.0721}

# Closed loop, 20 s on the same double plant (budget). During the run the
# speed is the cruise bound or the acceleration limit, or (at the end) a
# proportional approach that pulls both runs to the same target.
# Position: the integral of the velocity pipeline's rounding, per step and
# component the direction 1.5 LSB, the acceleration limit 1.5 LSB, the body
# rotation 3 LSB, the wheels' 0.54 LSB carried back by J+ (4 * 0.0177 * 0.54 =
# 0.04 LSB): 6 LSB, |dv| <= sqrt 2 * 6 = 8.5 LSB = 1.3e-4 m/s, over 20 s:
# 2.6e-3 m; plus the controller's one-step error (test_bls_one_step's bound
# near the target, 1.8 (40 * 6.2 + 1) + 0.5 = 449 LSB) over the loop gain
# there, 1.8 * 40 * (pi/2) / 5 = 22.6 1/s: 20 LSB = 3.0e-4 m. 2.9e-3 m.
# Heading: the yaw-rate limit's 0.5 LSB and the wheels' 0.54 LSB carried back
# by J+ (4 * 0.0625 * 0.54 = 0.135 LSB) a step, over 20 s: 20 * 0.635 LSB =
# 1.94e-4 rad, plus the rotation controller's one-step bound
# 1.5 (40 * 4.85 + 1) + 0.5 = 293 LSB over its loop gain
# 1.5 * 40 * (pi/2) / pi = 30 1/s: 9.8 LSB = 1.5e-4 rad. 3.4e-4 rad.
TRAJ_POS_TOL = 0.0029
TRAJ_HEADING_TOL = 3.4e-4

# Final errors after 20 s.
# Fixed-point BLS: the robot stops where rho rounds to 0. d = fx_hypot of
# the rounded pose (0.5 LSB per coordinate, 0.71 LSB in distance; the target
# 12, 11 is exact) and rounded (0.5 LSB); rho = round(d_raw * 13107 / 65536) is 0
# for d_raw <= 2 LSB: d <= 2 + 0.5 + 0.71 = 3.21 LSB = 4.9e-5 m. The heading
# error: rho = round(e_raw * 20861 / 65536) is 0 for |e_raw| <= 1 LSB, plus the
# rounding of the pose's and of the target's heading (0.5 LSB each): 2 LSB.
FINAL_DIST_BLS_FX = 4.9e-5
FINAL_HEADING_TOL = 2.0 * LSB
# PID (fixed and double): the translation integral never unwinds (d >= 0), so
# the robot dithers around the target: one step past it moves at most
# (i_max + kp d) dt, and D, the low-passed -kd dy/dt, adds at most kd = 0.1
# of the speed: i_max dt / ((1 - kp dt)(1 - 0.1)) = 0.02 * 0.01 / (0.99 * 0.9)
# = 2.24e-4 m. The heading error is signed, so its integral unwinds, and the
# fixed-point PID rests where the rounded heading error is 0, or 1 LSB off as
# the BLS: FINAL_HEADING_TOL. The double BLS has neither an integral nor a
# dead zone and goes below both.
FINAL_DIST_TOL = 2.25e-4

# The promises the headers document (bls.h, pid.h, motion.h; docs/controller.md),
# written here as numbers. Where the derived budgets above are looser (rounding
# added up over many steps without a contraction argument), these measured
# promises, each some 5 to 10 times the largest difference measured, are what
# the runs must also keep, so a core that drifts within the budget but past its
# promise still fails.
PROMISED_BLS_OUT = 0.002       # BLS_OUT_ERR_BOUND; measured 2.5e-4 / 3.8e-4
PROMISED_PID_OUT = 0.0005      # PIDC_OUT_ERR_BOUND; measured 5.9e-5 / 7.6e-5
PROMISED_WHEEL = 0.02          # MOTION_WHEEL_ERR_BOUND [rad/s]; measured 0.0072 / 0.0061
PROMISED_TRAJ = 0.002          # MOTION_TRAJ_ERR_BOUND [m, rad]; measured 1.7e-4 m, 3.0e-5 rad


# ---- parameters: the C defaults, as floats, for the reference -------------

def ref_bls_params(p):
    return rbls.BlsParams(**{n: cc.from_fx(getattr(p, n)) for n, _ in cc.BlsParams._fields_})


def ref_pid_params(p):
    return rpid.PidParams(**{n: cc.from_fx(getattr(p, n)) for n, _ in cc.PidcParams._fields_})


def ref_motion_params(p):
    f = cc.from_fx
    return rmotion.MotionParams(
        alphas=tuple(f(a) for a in p.kin.alpha),
        mount_radius=f(p.kin.mount_radius_m),
        wheel_radius=f(p.kin.wheel_radius_m),
        bls={"trans": ref_bls_params(p.bls[0]), "rot": ref_bls_params(p.bls[1])},
        pid={"trans": ref_pid_params(p.pid[0]), "rot": ref_pid_params(p.pid[1])},
        ctrl="bls" if p.ctrl == cc.MOTION_CTRL_BLS else "pid",
        dt=f(p.dt), v_max=f(p.v_max), w_max=f(p.w_max), a_max=f(p.a_max),
        alpha_max=f(p.alpha_max), wheel_max=f(p.wheel_max))


@pytest.fixture(scope="module")
def lib():
    cc.check_layout()
    return cc.load()


def test_documented_defaults_match(lib):
    """The reference's defaults (docs/controller.md) are the core's."""
    for ch, name in ((cc.BLS_CH_TRANS, "trans"), (cc.BLS_CH_ROT, "rot")):
        got = ref_bls_params(cc.bls_default_params(ch))
        want = rbls.default_params(name)
        for k in vars(want):
            assert getattr(got, k) == pytest.approx(getattr(want, k), abs=LSB), (name, k)
        got = ref_pid_params(cc.pidc_default_params(ch))
        want = rpid.default_params(name)
        for k in vars(want):
            assert getattr(got, k) == pytest.approx(getattr(want, k), abs=LSB), (name, k)
    got = ref_motion_params(cc.motion_default_params())
    want = rmotion.MotionParams()
    for k in ("mount_radius", "wheel_radius", "dt", "v_max", "w_max", "a_max", "alpha_max", "wheel_max"):
        assert getattr(got, k) == pytest.approx(getattr(want, k), abs=LSB), k
    assert np.allclose(got.alphas, want.alphas, atol=2 * LSB)


# ---- BLS ------------------------------------------------------------------

def test_rho_c_matches_double(lib):
    rc = lib.bls_rho_c()
    assert abs(cc.from_fx(rc) - rbls.RHO_C) <= RHO_C_TOL
    # The crossing in double: where the sigmoid overtakes the sine.
    assert rbls.sigmoid_curve(rbls.RHO_C - 1e-6) < rbls.sine_curve(rbls.RHO_C - 1e-6)
    assert rbls.sigmoid_curve(rbls.RHO_C + 1e-6) > rbls.sine_curve(rbls.RHO_C + 1e-6)


def test_si_random(lib):
    rng = np.random.default_rng(1)
    rc_fx = lib.bls_rho_c()
    rc = cc.from_fx(rc_fx)
    worst = 0.0
    for rho in np.concatenate([rng.uniform(-0.2, 1.3, 20000), np.linspace(rc - 1e-3, rc + 1e-3, 200)]):
        r = cc.to_fx(rho)
        got = cc.from_fx(lib.bls_si(r, rc_fx))
        want = rbls.si_design(cc.from_fx(r), rc)
        worst = max(worst, abs(got - want))
    assert worst <= SI_TOL


def error_sequences(rng, channel, n=2000):
    """Error sequences of the kinds a channel sees: closed-loop-like decays
    (with the integrator plant x' = -u), noisy walks, and random jumps."""
    span = 8.0 if channel == "trans" else 3.2
    seqs = []
    for k in range(12):
        kind = k % 3
        if kind == 0:
            seqs.append(("decay", rng.uniform(0.3, 1.0) * span * (1 if channel == "trans" else rng.choice([-1, 1]))))
        elif kind == 1:
            walk = np.cumsum(rng.normal(0, 0.02 * span, n)) + rng.uniform(0, span)
            seqs.append(("walk", walk if channel == "rot" else np.abs(walk)))
        else:
            jumps = np.repeat(rng.uniform(-span, span, n // 100), 100)
            seqs.append(("jumps", jumps if channel == "rot" else np.abs(jumps)))
    return seqs


def run_bls_pair(lib, cp, kind, data, n=2000):
    s = cc.Bls()
    assert lib.bls_init(cc.C.byref(s), cc.C.byref(cp)) == 0
    ref = rbls.Bls(ref_bls_params(cp))
    du = dg = 0.0
    x = data
    for k in range(n):
        e = x if kind == "decay" else data[k]
        e_fx = cc.to_fx(e)
        u_c = cc.from_fx(lib.bls_step(cc.C.byref(s), e_fx))
        u_r = ref.step(cc.from_fx(e_fx))
        du = max(du, abs(u_c - u_r))
        dg = max(dg, abs(cc.from_fx(s.g_a) - ref.g_a), abs(cc.from_fx(s.g_ofc) - ref.g_ofc))
        if kind == "decay":  # both see the error the double model's output leaves
            x = x - u_r * ref.p.dt
    return du, dg


@pytest.mark.parametrize("channel", ["trans", "rot"])
def test_bls_sequences(lib, channel):
    """Output and both gains along 2000-step sequences, each side running freely."""
    rng = np.random.default_rng(2 if channel == "trans" else 3)
    cp = cc.bls_default_params(cc.BLS_CH_TRANS if channel == "trans" else cc.BLS_CH_ROT)
    worst_u = worst_g = 0.0
    for kind, data in error_sequences(rng, channel):
        du, dg = run_bls_pair(lib, cp, kind, data)
        worst_u = max(worst_u, du)
        worst_g = max(worst_g, dg)
    print(f"BLS {channel}: u {worst_u:.3g}, gains {worst_g:.3g}")
    assert worst_u <= BLS_OUT_TOL[channel]
    assert worst_u <= PROMISED_BLS_OUT
    assert worst_g <= BLS_GAIN_TOL


@pytest.mark.parametrize("channel", ["trans", "rot"])
def test_bls_one_step(lib, channel):
    """One step at a time: before each step the reference takes the core's
    gains and integral, so each difference is that one step's arithmetic.

    Bounds, from the state before the step (first order in the SI error dSI =
    SI_STEP_ERR):
    - u: out_gain (|G_A - G_OFC| dSI + 1 LSB) + 0.5 LSB (two products, the
      output's rounding);
    - Rew: the reciprocal 1/(SI I) is within 1 LSB (bls.c, normalised Newton
      reciprocal) and moves with SI by (1/(SI I)) dSI / SI, at most
      rew_max dSI / SI where unclamped; times SI (both rules multiply Rew by
      SI): SI (dSI + 1 LSB) + rew_max dSI;
    - G_A: 0.5 LSB (the product's rounding) + alpha (dSI |Rew - A| + SI dA +
      SI dRew), dA = |G_A| dSI + 0.5 LSB;
    - G_OFC: 0.5 LSB + beta (dSI |MO - Rew| + SI dMO + SI dRew),
      dMO = |G_A - G_OFC| dSI + 1 LSB;
    - I: dt dMO + 0.5 LSB (qmul(MO, dt)).
    """
    rng = np.random.default_rng(12 if channel == "trans" else 13)
    cp = cc.bls_default_params(cc.BLS_CH_TRANS if channel == "trans" else cc.BLS_CH_ROT)
    dsi = SI_STEP_ERR[channel]
    worst = {"u": 0.0, "g_a": 0.0, "g_ofc": 0.0, "int": 0.0}
    for kind, data in error_sequences(rng, channel):
        s = cc.Bls()
        assert lib.bls_init(cc.C.byref(s), cc.C.byref(cp)) == 0
        ref = rbls.Bls(ref_bls_params(cp))
        p = ref.p
        x = data
        for k in range(STEPS):
            e = x if kind == "decay" else data[k]
            e_fx = cc.to_fx(e)
            ga, go, mi = cc.from_fx(s.g_a), cc.from_fx(s.g_ofc), cc.from_fx(s.mo_int)
            ref.g_a, ref.g_ofc, ref.mo_int = ga, go, mi
            u_c = cc.from_fx(lib.bls_step(cc.C.byref(s), e_fx))
            u_r = ref.step(cc.from_fx(e_fx))
            si, rew, mo, a = ref.si, ref.rew, ref.mo, ga * ref.si
            dmo = abs(ga - go) * dsi + LSB
            si_drew = si * (dsi + LSB) + p.rew_max * dsi
            b_u = p.out_gain * dmo + 0.5 * LSB
            b_ga = 0.5 * LSB + p.alpha * (dsi * abs(rew - a) + si * (abs(ga) * dsi + 0.5 * LSB) + si_drew)
            b_go = 0.5 * LSB + p.beta * (dsi * abs(mo - rew) + si * dmo + si_drew)
            b_i = p.dt * dmo + 0.5 * LSB
            for name, d, b in (("u", u_c - u_r, b_u), ("g_a", cc.from_fx(s.g_a) - ref.g_a, b_ga),
                               ("g_ofc", cc.from_fx(s.g_ofc) - ref.g_ofc, b_go),
                               ("int", cc.from_fx(s.mo_int) - ref.mo_int, b_i)):
                worst[name] = max(worst[name], abs(d) / b)
            if kind == "decay":
                x = x - u_r * p.dt
    print(f"BLS {channel} one step, worst error / bound: " +
          ", ".join(f"{k} {v:.3f}" for k, v in worst.items()))
    for name, ratio in worst.items():
        assert ratio <= 1.0, name


@pytest.mark.parametrize("channel", ["trans", "rot"])
def test_pid_sequences(lib, channel):
    rng = np.random.default_rng(4 if channel == "trans" else 5)
    cp = cc.pidc_default_params(cc.PIDC_CH_TRANS if channel == "trans" else cc.PIDC_CH_ROT)
    worst = 0.0
    for kind, data in error_sequences(rng, channel):
        c = cc.Pidc()
        assert lib.pidc_init(cc.C.byref(c), cc.C.byref(cp)) == 0
        ref = rpid.Pid(ref_pid_params(cp))
        prev = None
        x = data
        for k in range(2000):
            e = x if kind == "decay" else data[k]
            e_fx = cc.to_fx(e)
            dy_fx = 0 if prev is None else cc.to_fx(-(cc.from_fx(e_fx) - cc.from_fx(prev)))
            prev = e_fx
            u_c = cc.from_fx(lib.pidc_step(cc.C.byref(c), e_fx, dy_fx))
            u_r = ref.step(cc.from_fx(e_fx), cc.from_fx(dy_fx))
            worst = max(worst, abs(u_c - u_r))
            if kind == "decay":
                x = x - u_r * ref.p.dt
    print(f"PID {channel}: u {worst:.3g}")
    assert worst <= PID_OUT_TOL[channel]
    assert worst <= PROMISED_PID_OUT


@pytest.mark.parametrize("channel", ["trans", "rot"])
def test_pid_one_step(lib, channel):
    """One step at a time: before each step the reference takes the core's
    integral and filter state. Bound: P and I round once (1 LSB); D_raw is
    within 0.5 |dy| + 0.5 LSB, the filter adds a times that, 0.5 |D_raw - D|
    LSB for a's rounding and 0.5 LSB for its product."""
    rng = np.random.default_rng(14 if channel == "trans" else 15)
    cp = cc.pidc_default_params(cc.PIDC_CH_TRANS if channel == "trans" else cc.PIDC_CH_ROT)
    worst = 0.0
    for kind, data in error_sequences(rng, channel):
        c = cc.Pidc()
        assert lib.pidc_init(cc.C.byref(c), cc.C.byref(cp)) == 0
        ref = rpid.Pid(ref_pid_params(cp))
        p = ref.p
        a = p.dt / (p.d_tf + p.dt)
        prev = None
        x = data
        for k in range(STEPS):
            e = x if kind == "decay" else data[k]
            e_fx = cc.to_fx(e)
            dy_fx = 0 if prev is None else cc.to_fx(-(cc.from_fx(e_fx) - cc.from_fx(prev)))
            prev = e_fx
            ref.ie = c.ie / 2.0**32
            ref.i_term, ref.d_term = cc.from_fx(c.i_term), cc.from_fx(c.d_term)
            dy = cc.from_fx(dy_fx)
            d_raw = -p.kd * dy / p.dt
            bound = (1.0 + a * (0.5 * abs(dy) + 0.5) + 0.5 * abs(d_raw - ref.d_term) + 0.5) * LSB
            u_c = cc.from_fx(lib.pidc_step(cc.C.byref(c), e_fx, dy_fx))
            u_r = ref.step(cc.from_fx(e_fx), dy)
            worst = max(worst, abs(u_c - u_r) / bound)
            if kind == "decay":
                x = x - u_r * p.dt
    print(f"PID {channel} one step, worst error / bound {worst:.3f}")
    assert worst <= 1.0


# ---- motion controller ------------------------------------------------------

@pytest.mark.parametrize("ctrl", ["bls", "pid"])
def test_motion_random_steps(lib, ctrl):
    """Random poses, targets and feed-forward, 40 steps each from a fresh
    state (the pose held still, so the controllers learn and integrate)."""
    rng = np.random.default_rng(6 if ctrl == "bls" else 7)
    worst = 0.0
    for _ in range(60):
        cp = cc.motion_default_params()
        cp.ctrl = cc.CTRL_BY_NAME[ctrl]
        mc = cc.MotionController(cp)
        ref = rmotion.Motion(ref_motion_params(cp))
        q = lambda v: tuple(cc.from_fx(cc.to_fx(x)) for x in v)
        pose = q((*rng.uniform(-20, 20, 2), rng.uniform(-10, 10)))
        target = q((*rng.uniform(-20, 20, 2), rng.uniform(-10, 10)))
        ff = q(rng.uniform(-1, 1, 3)) if rng.random() < 0.5 else None
        for _ in range(40):
            w_c = np.array(mc.step(pose, target, ff))
            w_r, _ = ref.step(pose, target, ff)
            worst = max(worst, float(np.max(np.abs(w_c - w_r))))
    print(f"motion {ctrl}: wheels {worst:.3g}")
    assert worst <= MOTION_WHEEL_TOL[ctrl]
    assert worst <= PROMISED_WHEEL


def closed_loop(ctrl):
    """The paper's task with the C controller and with the reference, both
    on the same double-precision ideal plant. Returns both pose arrays."""
    cp = cc.motion_default_params()
    cp.ctrl = cc.CTRL_BY_NAME[ctrl]
    rp = ref_motion_params(cp)
    kin = Kinematics(rp.alphas, rp.mount_radius, rp.wheel_radius)
    mc = cc.MotionController(cp)
    fixed = rsim.run(lambda pose, tgt: mc.step(pose, tgt), kin, dt=rp.dt)
    ref = rmotion.Motion(rp)
    double = rsim.run(lambda pose, tgt: ref.step(pose, tgt)[0], kin, dt=rp.dt)
    return fixed, double


@pytest.mark.parametrize("ctrl", ["bls", "pid"])
def test_closed_loop_point_to_point(lib, ctrl):
    fixed, double = closed_loop(ctrl)
    dev = np.hypot(fixed[:, 0] - double[:, 0], fixed[:, 1] - double[:, 1])
    dth = np.abs(rmotion.wrap(fixed[:, 2] - double[:, 2]))
    mf, md = rsim.metrics(fixed), rsim.metrics(double)
    print(f"closed loop {ctrl}: position {dev.max():.3g} m, heading {dth.max():.3g} rad, "
          f"final fixed {mf['final_dist_m']:.3g} m {mf['final_heading_rad']:.3g} rad, "
          f"double {md['final_dist_m']:.3g} m {md['final_heading_rad']:.3g} rad")
    assert float(dev.max()) <= TRAJ_POS_TOL
    assert float(np.max(dth)) <= TRAJ_HEADING_TOL
    assert float(dev.max()) <= PROMISED_TRAJ and float(np.max(dth)) <= PROMISED_TRAJ
    final_fx = FINAL_DIST_BLS_FX if ctrl == "bls" else FINAL_DIST_TOL
    assert mf["final_dist_m"] <= final_fx
    assert md["final_dist_m"] <= FINAL_DIST_TOL
    for m in (mf, md):
        assert m["final_heading_rad"] <= FINAL_HEADING_TOL
        # Like the paper's Fig. 8: settled in about 11 s (10.83 s / 11.02 s).
        assert 9.0 <= m["settling_s"] <= 13.0
    # Settling is read in whole steps. A position difference of TRAJ_POS_TOL
    # moves the crossing of the 2 % band (0.33 m from the target) by
    # TRAJ_POS_TOL over the speed there (0.3 m/s or more: the PID's kp d =
    # 0.33 m/s less D's tenth, the BLS faster): under 9.7 ms, less than a step,
    # so the count moves by one step at most; the heading band likewise
    # (3.4e-4 rad over the PID's 2 * 0.042 rad/s: 4 ms).
    assert abs(mf["settling_s"] - md["settling_s"]) <= 0.01 + 1e-9
    # RMS over 2000 steps of trajectories within TRAJ_POS_TOL of each other
    # differs by at most TRAJ_POS_TOL (the triangle inequality).
    assert abs(mf["rms_m"] - md["rms_m"]) <= TRAJ_POS_TOL


# ---- the headers' documented bounds ----------------------------------------

def test_header_bounds_no_looser_than_derived():
    """The bounds the headers document are no looser than the tolerances
    derived here, so a header cannot promise less than the tests establish.
    FX() rounds to whole LSB, so a derived bound is first rounded up to the
    next LSB."""
    def up(x):
        return math.ceil(x / LSB - 1e-9) * LSB

    assert header_bound("bls.h", "BLS_SI_ERR_BOUND") <= up(SI_TOL)
    assert header_bound("bls.h", "BLS_OUT_ERR_BOUND") <= up(min(BLS_OUT_TOL.values()))
    assert header_bound("pid.h", "PIDC_OUT_ERR_BOUND") <= up(min(PID_OUT_TOL.values()))
    assert header_bound("motion.h", "MOTION_WHEEL_ERR_BOUND") <= up(min(MOTION_WHEEL_TOL.values()))
    # One header bound for position [m] and heading [rad].
    assert header_bound("motion.h", "MOTION_TRAJ_ERR_BOUND") <= up(max(TRAJ_POS_TOL,
                                                                        TRAJ_HEADING_TOL))
    assert header_bound("motion.h", "MOTION_FINAL_ERR_BOUND") <= up(max(
        FINAL_DIST_BLS_FX, FINAL_DIST_TOL, FINAL_HEADING_TOL))


def test_header_promises_are_the_tests():
    """The measured promises the headers document are the numbers the runs above
    must keep: loosening a #define does not loosen a test, it fails here."""
    for header, name, promised in (("bls.h", "BLS_OUT_ERR_BOUND", PROMISED_BLS_OUT),
                                   ("pid.h", "PIDC_OUT_ERR_BOUND", PROMISED_PID_OUT),
                                   ("motion.h", "MOTION_WHEEL_ERR_BOUND", PROMISED_WHEEL),
                                   ("motion.h", "MOTION_TRAJ_ERR_BOUND", PROMISED_TRAJ)):
        assert header_bound(header, name) == pytest.approx(promised, abs=LSB), name
