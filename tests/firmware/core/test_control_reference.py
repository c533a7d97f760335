"""The fixed-point controllers against the double-precision reference model.

Each bound checked here is the one written in the C header (bls.h, pid.h,
motion.h), read from the header itself. The reference (tests/reference) is
independent code, given the same parameters as the C core after their
rounding to Q16.16, and the same (rounded) inputs, so every difference
measured is the arithmetic of the core.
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


def header_bound(header, name):
    """Value of `#define NAME FX(x)` in a core header."""
    text = (INCLUDE / header).read_text()
    m = re.search(rf"#define\s+{name}\s+FX\(([-0-9.eE]+)\)", text)
    assert m, f"{name} not in {header}"
    return float(m.group(1))


BLS_SI_ERR = header_bound("bls.h", "BLS_SI_ERR_BOUND")
BLS_OUT_ERR = header_bound("bls.h", "BLS_OUT_ERR_BOUND")
PIDC_OUT_ERR = header_bound("pid.h", "PIDC_OUT_ERR_BOUND")
MOTION_WHEEL_ERR = header_bound("motion.h", "MOTION_WHEEL_ERR_BOUND")
MOTION_TRAJ_ERR = header_bound("motion.h", "MOTION_TRAJ_ERR_BOUND")
MOTION_FINAL_ERR = header_bound("motion.h", "MOTION_FINAL_ERR_BOUND")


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
    assert abs(cc.from_fx(rc) - rbls.RHO_C) <= 4 * LSB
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
    assert worst <= BLS_SI_ERR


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
    rng = np.random.default_rng(2 if channel == "trans" else 3)
    cp = cc.bls_default_params(cc.BLS_CH_TRANS if channel == "trans" else cc.BLS_CH_ROT)
    worst = 0.0
    for kind, data in error_sequences(rng, channel):
        du, _ = run_bls_pair(lib, cp, kind, data)
        worst = max(worst, du)
    assert worst <= BLS_OUT_ERR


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
    assert worst <= PIDC_OUT_ERR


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
    assert worst <= MOTION_WHEEL_ERR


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
    assert float(dev.max()) <= MOTION_TRAJ_ERR
    dth = np.abs(rmotion.wrap(fixed[:, 2] - double[:, 2]))
    assert float(np.max(dth)) <= MOTION_TRAJ_ERR  # rad, same bound
    mf, md = rsim.metrics(fixed), rsim.metrics(double)
    for m in (mf, md):
        assert m["final_dist_m"] <= MOTION_FINAL_ERR
        assert m["final_heading_rad"] <= MOTION_FINAL_ERR
        # Like the paper's Fig. 8: settled in about 11 s (10.83 s / 11.02 s).
        assert 9.0 <= m["settling_s"] <= 13.0
    assert abs(mf["settling_s"] - md["settling_s"]) <= 0.1
    assert mf["rms_m"] == pytest.approx(md["rms_m"], rel=1e-3)
