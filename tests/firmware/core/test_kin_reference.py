"""The fixed-point kinematics (kin.c) against numpy in double precision.

The reference is independent: J from Eq. 1 with numpy's sin/cos of the
quantised wheel angles and radii held by kin_params_t, J+ from
np.linalg.pinv. Bounds checked are those documented in kin.h.
"""

import ctypes

import numpy as np
import pytest

import corelib

NW = 4
FW_OK, FW_EFAULT, FW_EINVAL, FW_ERANGE = 0, -14, -22, -34
LSB = corelib.FX_LSB


class KinParams(ctypes.Structure):
    _fields_ = [("alpha", ctypes.c_int32 * NW),
                ("mount_radius_m", ctypes.c_int32),
                ("wheel_radius_m", ctypes.c_int32)]


class Kin(ctypes.Structure):
    _fields_ = [("p", KinParams),
                ("j", (ctypes.c_int32 * 3) * NW),
                ("jp", (ctypes.c_int32 * NW) * 3),
                ("j_frac", ctypes.c_int),
                ("jp_frac", ctypes.c_int),
                ("det_q30", ctypes.c_int64)]


@pytest.fixture(scope="module")
def lib():
    lib = corelib.load()
    corelib.check_layout(lib, {"kin_params_t": KinParams, "kin_t": Kin})
    pk = ctypes.POINTER(Kin)
    pp = ctypes.POINTER(KinParams)
    corelib.bind(lib, "kin_default_params", None, pp)
    corelib.bind(lib, "kin_init", ctypes.c_int, pk, pp)
    corelib.bind(lib, "kin_inverse", ctypes.c_int, pk, ctypes.c_int32, ctypes.c_int32,
                 ctypes.c_int32, ctypes.POINTER(ctypes.c_int32))
    corelib.bind(lib, "kin_forward", ctypes.c_int, pk, ctypes.POINTER(ctypes.c_int32),
                 ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_int32),
                 ctypes.POINTER(ctypes.c_int32))
    return lib


def make_params(alphas, R, r):
    p = KinParams()
    for i, a in enumerate(alphas):
        p.alpha[i] = corelib.fx(a)
    p.mount_radius_m = corelib.fx(R)
    p.wheel_radius_m = corelib.fx(r)
    return p


def reference(p):
    """J, J+ and det(B^T B) of the layout exactly as p holds it."""
    a = np.array(list(p.alpha), dtype=float) * LSB
    R = p.mount_radius_m * LSB
    r = p.wheel_radius_m * LSB
    B = np.column_stack([-np.sin(a), np.cos(a), np.ones(NW)])
    J = np.column_stack([-np.sin(a), np.cos(a), np.full(NW, R)]) / r
    return J, np.linalg.pinv(J), np.linalg.det(B.T @ B), r


def inverse(lib, k, v):
    w = (ctypes.c_int32 * NW)()
    rc = lib.kin_inverse(ctypes.byref(k), *(corelib.fx(x) for x in v), w)
    return rc, np.array(list(w), dtype=float) * LSB


def forward(lib, k, w):
    wa = (ctypes.c_int32 * NW)(*(corelib.fx(x) for x in w))
    out = [ctypes.c_int32() for _ in range(3)]
    rc = lib.kin_forward(ctypes.byref(k), wa, *(ctypes.byref(o) for o in out))
    return rc, np.array([o.value for o in out], dtype=float) * LSB


def e_j(k, r):
    """kin.h: per-entry error bound of J."""
    return 2.0 ** -(k.j_frac + 1) + 4e-9 / r


def e_jp(k, Jp, det):
    """kin.h: per-entry error bound of J+."""
    return 2.0 ** -(k.jp_frac + 1) + 1.6e-7 / det * np.max(np.abs(Jp))


def test_default_layout_matches_pinv_and_eq3(lib):
    p = KinParams()
    lib.kin_default_params(ctypes.byref(p))
    assert [x * LSB for x in p.alpha] == pytest.approx(np.radians([45, 135, 225, 315]), abs=LSB)
    assert p.mount_radius_m * LSB == pytest.approx(0.20, abs=LSB)
    assert p.wheel_radius_m * LSB == pytest.approx(0.05, abs=LSB)
    k = Kin()
    assert lib.kin_init(ctypes.byref(k), ctypes.byref(p)) == FW_OK
    J, Jp, det, r = reference(p)
    assert det == pytest.approx(16.0, rel=1e-4)
    assert k.det_q30 / 2**30 == pytest.approx(det, rel=1e-7)
    jq = np.array([list(row) for row in k.j], dtype=float) / 2.0**k.j_frac
    jpq = np.array([list(row) for row in k.jp], dtype=float) / 2.0**k.jp_frac
    assert np.max(np.abs(jq - J)) <= e_j(k, r)
    assert np.max(np.abs(jpq - Jp)) <= e_jp(k, Jp, det)
    # The paper's closed form, Eq. 3, holds for this symmetric layout.
    a = np.array(list(p.alpha), dtype=float) * LSB
    R = p.mount_radius_m * LSB
    eq3 = r / 2 * np.vstack([-np.sin(a), np.cos(a), np.full(NW, 1 / (2 * R))])
    assert np.max(np.abs(jpq - eq3)) < 1e-6
    assert k.j_frac >= 24 and k.jp_frac >= 30  # documented formats: Q7.24 or better, Q1.30 or better


def test_random_layouts_and_inputs_within_bounds(lib):
    rng = np.random.default_rng(20201)
    worst_inv = worst_fwd = worst_j = worst_jp = 0.0
    accepted = rejected = 0
    for t in range(400):
        if t % 3 == 0:
            alphas = rng.uniform(-8.0, 8.0, NW)
        else:
            alphas = np.sort(rng.uniform(0.0, 2 * np.pi, NW))
        R = rng.uniform(0.02, 3.0)
        r = rng.uniform(0.01, 0.5)
        p = make_params(alphas, R, r)
        J, Jp, det, rq = reference(p)
        k = Kin()
        rc = lib.kin_init(ctypes.byref(k), ctypes.byref(p))
        if det < 1 / 16 * (1 - 1e-5):
            assert rc == FW_EINVAL, det
        if det > 1 / 16 * (1 + 1e-5):
            assert rc == FW_OK, det
        if rc != FW_OK:
            rejected += 1
            continue
        accepted += 1
        jq = np.array([list(row) for row in k.j], dtype=float) / 2.0**k.j_frac
        jpq = np.array([list(row) for row in k.jp], dtype=float) / 2.0**k.jp_frac
        worst_j = max(worst_j, np.max(np.abs(jq - J)) / e_j(k, rq))
        worst_jp = max(worst_jp, np.max(np.abs(jpq - Jp)) / e_jp(k, Jp, det))
        for _ in range(10):
            v = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-10, 10)])
            v = np.array([corelib.fx(x) for x in v]) * LSB  # the quantised input
            ref = J @ v
            rc, w = inverse(lib, k, v)
            if np.max(np.abs(ref)) < 32767:
                assert rc == FW_OK
                bound = 0.5 * LSB + e_j(k, rq) * np.sum(np.abs(v)) + 1e-12
                worst_inv = max(worst_inv, np.max(np.abs(w - ref)) / bound)
            wi = rng.uniform(-200, 200, NW)
            wi = np.array([corelib.fx(x) for x in wi]) * LSB
            rc, vv = forward(lib, k, wi)
            assert rc == FW_OK
            bound = 0.5 * LSB + e_jp(k, Jp, det) * np.sum(np.abs(wi)) + 1e-12
            worst_fwd = max(worst_fwd, np.max(np.abs(vv - Jp @ wi)) / bound)
    print(f"accepted {accepted} rejected {rejected}; worst error / bound: "
          f"J {worst_j:.3f} J+ {worst_jp:.3f} inverse {worst_inv:.3f} forward {worst_fwd:.3f}")
    assert accepted > 300 and rejected > 0
    assert worst_j <= 1.0 and worst_jp <= 1.0
    assert worst_inv <= 1.0 and worst_fwd <= 1.0


def test_default_layout_output_errors_in_lsb(lib):
    """The numbers quoted in kin.h for the default layout."""
    p = KinParams()
    lib.kin_default_params(ctypes.byref(p))
    k = Kin()
    assert lib.kin_init(ctypes.byref(k), ctypes.byref(p)) == FW_OK
    J, Jp, _, _ = reference(p)
    rng = np.random.default_rng(7)
    e_inv = e_fwd = e_rt = 0.0
    for _ in range(3000):
        v = np.array([corelib.fx(x) for x in rng.uniform(-3, 3, 3)]) * LSB
        rc, w = inverse(lib, k, v)
        assert rc == FW_OK
        e_inv = max(e_inv, np.max(np.abs(w - J @ v)) / LSB)
        wi = np.array([corelib.fx(x) for x in rng.uniform(-200, 200, NW)]) * LSB
        rc, vv = forward(lib, k, wi)
        assert rc == FW_OK
        e_fwd = max(e_fwd, np.max(np.abs(vv - Jp @ wi)) / LSB)
        # Round trip: forward(inverse(v)) returns v (J+ J = I) up to rounding.
        rc, back = forward(lib, k, w)
        e_rt = max(e_rt, np.max(np.abs(back - v)) / LSB)
    print(f"default layout: inverse {e_inv:.3f} LSB, forward {e_fwd:.3f} LSB, "
          f"round trip {e_rt:.3f} LSB")
    assert e_inv <= 0.52
    assert e_fwd <= 0.52
    assert e_rt <= 1.0


@pytest.mark.parametrize("alphas", [
    [0.0, 0.0, 0.0, 0.0],                        # all wheels at one angle
    [1.0, 1.0, 1.0, 1.0 + 2 * np.pi],            # the same, mod 2 pi
    [0.0, 0.0, np.pi / 2, np.pi / 2],            # two coincident pairs
    [0.0, np.pi, 0.0, np.pi],                    # opposite pairs: no sideways row
    [0.3, 0.3, 0.3, 2.0],                        # three coincident
    [0.0, 0.01, 0.02, 0.03],                     # nearly coincident: ill-conditioned
])
def test_rank_deficient_layouts_rejected(lib, alphas):
    p = make_params(alphas, 0.2, 0.05)
    k = Kin()
    assert lib.kin_init(ctypes.byref(k), ctypes.byref(p)) == FW_EINVAL
    w = (ctypes.c_int32 * NW)()
    assert lib.kin_inverse(ctypes.byref(k), 0, 0, 0, w) == FW_EINVAL  # unusable after failure


@pytest.mark.parametrize("R,r", [(0.2, 0.0), (0.2, -0.05), (0.0, 0.05), (-0.2, 0.05),
                                 (0.2, 0.004), (0.2, 2.5), (25.0, 0.05)])
def test_bad_radii_rejected(lib, R, r):
    p = make_params(np.radians([45, 135, 225, 315]), R, r)
    k = Kin()
    assert lib.kin_init(ctypes.byref(k), ctypes.byref(p)) == FW_EINVAL


def test_null_pointers_and_saturation(lib):
    p = KinParams()
    lib.kin_default_params(ctypes.byref(p))
    k = Kin()
    assert lib.kin_init(None, ctypes.byref(p)) == FW_EFAULT
    assert lib.kin_init(ctypes.byref(k), None) == FW_EFAULT
    assert lib.kin_init(ctypes.byref(k), ctypes.byref(p)) == FW_OK
    assert lib.kin_inverse(ctypes.byref(k), 0, 0, 0, None) == FW_EFAULT
    w = (ctypes.c_int32 * NW)()
    # 32767 m/s sideways needs 20 x that in rad/s: saturates, reported.
    assert lib.kin_inverse(ctypes.byref(k), corelib.FX_MAX, 0, 0, w) == FW_ERANGE
    J, _, _, _ = reference(p)
    for i in range(NW):
        expect = corelib.FX_MAX if J[i, 0] > 0 else corelib.FX_MIN
        assert w[i] == expect
    wa = (ctypes.c_int32 * NW)(*([corelib.FX_MAX] * NW))
    out = [ctypes.c_int32() for _ in range(3)]
    rc = lib.kin_forward(ctypes.byref(k), wa, *(ctypes.byref(o) for o in out))
    assert rc == FW_OK  # J+ shrinks: 4 * 0.0625 * 32768 fits
    assert out[2].value * LSB == pytest.approx(4 * 0.0625 * 32768, rel=1e-4)
