"""The fixed-point kinematics (kin.c) against numpy in double precision.

The reference is independent: J from Eq. 1 with numpy's sin/cos of the
quantised wheel angles and radii held by kin_params_t, J+ from
np.linalg.pinv. The error bounds are derived here (e_j, e_jp) from the
formats and the operations of kin_init, kin_inverse and kin_forward.
"""

import ctypes
import re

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


# sin and cos in Q2.30 (fx_sincos_q30): within 4.37e-9, derived in
# test_fx_reference.py (SINCOS_Q30_TOL).
EPS_Q30 = 4.37e-9


def e_j(k, r):
    """Per-entry error bound of J. [-sin a, cos a] / r: the Q30 sine and
    cosine's EPS_Q30 over r, the muldiv into Q40 (2^-41), the rounding to
    j_frac bits; R / r (column 3) has no sine in it."""
    e = 2.0 ** -(k.j_frac + 1) + 2.0**-41
    return np.array([e + EPS_Q30 / r, e + EPS_Q30 / r, e])


def e_jp(k, p):
    """Per-entry error bound of J+ (3 x 4), to first order in the roundings.

    kin_init forms J+ = r D^-1 B+, D = diag(1, 1, R), B+ = adj(M) B^T / det M,
    M = B^T B, from B in Q30 (rows [-sin a, cos a, 1]):
    - B's first two columns are off by E, |E| <= EPS_Q30; to first order
      dB+ = -B+ E B+ + M^-1 E^T (1 - B B+), so
      |dB+_ij| <= EPS (sum_k |B+_ik|)(sum_{l<2} |B+_lj|)
                + EPS (sum_{l<2} |M^-1_il|)(sum_k |(1 - B B+)_kj|);
    - M is rounded to Q29 (2^-30 per entry): dB+ = -M^-1 dM B+, so
      2^-30 (sum_k |M^-1_ik|)(sum_l |B+_lj|);
    - N = adj(M) B^T takes the cofactors rounded to Q27: 3 * 2^-28 / det;
    - det takes them rounded to Q26: |B+_ij| (sum_v |M_0v|) 2^-27 / det;
    - the muldivs into Q40: 2^-40 (two for the third row); the rounding to
      jp_frac bits: 2^-(jp_frac+1).
    """
    a = np.array(list(p.alpha), dtype=float) * LSB
    R = p.mount_radius_m * LSB
    r = p.wheel_radius_m * LSB
    B = np.column_stack([-np.sin(a), np.cos(a), np.ones(NW)])
    M = B.T @ B
    Mi = np.linalg.inv(M)
    Bp = Mi @ B.T
    det = np.linalg.det(M)
    A = np.abs(Bp)
    proj = np.abs(np.eye(NW) - B @ Bp).sum(axis=0)
    dB = (EPS_Q30 * np.outer(A.sum(axis=1), A[:2].sum(axis=0))
          + EPS_Q30 * np.outer(np.abs(Mi[:, :2]).sum(axis=1), proj)
          + 2.0**-30 * np.outer(np.abs(Mi).sum(axis=1), A.sum(axis=0))
          + 3 * 2.0**-28 / det
          + A * np.abs(M[0]).sum() * 2.0**-27 / det)
    scale = np.array([r, r, r / R])[:, None]
    return 2.0 ** -(k.jp_frac + 1) + 2.0**-40 + scale * dB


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
    assert np.all(np.abs(jq - J) <= e_j(k, r))
    assert np.all(np.abs(jpq - Jp) <= e_jp(k, p))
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
        ej, ejp = e_j(k, rq), e_jp(k, p)
        worst_j = max(worst_j, np.max(np.abs(jq - J) / ej))
        worst_jp = max(worst_jp, np.max(np.abs(jpq - Jp) / ejp))
        for _ in range(10):
            v = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-10, 10)])
            v = np.array([corelib.fx(x) for x in v]) * LSB  # the quantised input
            ref = J @ v
            rc, w = inverse(lib, k, v)
            if np.max(np.abs(ref)) < 32767:
                assert rc == FW_OK
                bound = 0.5 * LSB + ej @ np.abs(v) + 1e-12
                worst_inv = max(worst_inv, np.max(np.abs(w - ref)) / bound)
            wi = rng.uniform(-200, 200, NW)
            wi = np.array([corelib.fx(x) for x in wi]) * LSB
            rc, vv = forward(lib, k, wi)
            assert rc == FW_OK
            bound = 0.5 * LSB + ejp @ np.abs(wi) + 1e-12
            worst_fwd = max(worst_fwd, np.max(np.abs(vv - Jp @ wi) / bound))
    print(f"accepted {accepted} rejected {rejected}; worst error / bound: "
          f"J {worst_j:.3f} J+ {worst_jp:.3f} inverse {worst_inv:.3f} forward {worst_fwd:.3f}")
    assert accepted > 300 and rejected > 0
    assert worst_j <= 1.0 and worst_jp <= 1.0
    assert worst_inv <= 1.0 and worst_fwd <= 1.0


def test_default_layout_output_errors_in_lsb(lib):
    """The default layout (45, 135, 225, 315 deg, R 0.2 m, r 0.05 m; j_frac 26,
    jp_frac 31), in LSB.

    kin_inverse, |v| <= 3: 0.5 LSB for the output's rounding plus e_j times
    |v|: columns 1-2 2^-27 + 2^-41 + 4.37e-9 / 0.05 = 9.49e-8, column 3
    7.45e-9, so 3 (2 * 9.49e-8 + 7.45e-9) = 5.92e-7 = 0.039 LSB: 0.539 LSB.
    kin_forward, |w_i| <= 200: B+ has entries 0.354 (rows 1-2) and 0.25 (row 3),
    M = diag(2, 2, 4), det 16, 1 - B B+ = n n^T with n = (1, -1, 1, -1)/2; e_jp's
    terms for row 3: EPS 1.0 * 0.707 + 2^-30 * 0.25 * 0.957 + 3 * 2^-28 / 16 +
    0.25 * 2 * 2^-27 / 16 = 3.09e-9 + 2.2e-10 + 7.0e-10 + 2.3e-10 = 4.24e-9,
    times r / R = 0.25: 1.06e-9, plus 2^-32 + 2^-40: 1.29e-9 per entry, times
    4 * 200: 1.03e-6 = 0.068 LSB (rows 1-2 are smaller): 0.568 LSB.
    Round trip forward(inverse(v)): the wheels are within 0.539 LSB of J v,
    so J+ w is within 4 * 0.0625 * 0.539 = 0.135 LSB of v (row 3, the largest),
    plus J+'s error on |w_i| <= 14.14 * 6 + 4 * 3 = 96.9: 1.29e-9 * 388 =
    0.033 LSB; 0.168 LSB < 0.5 before the final rounding, and v is on the
    Q16.16 grid, so the round trip gives v exactly."""
    p = KinParams()
    lib.kin_default_params(ctypes.byref(p))
    k = Kin()
    assert lib.kin_init(ctypes.byref(k), ctypes.byref(p)) == FW_OK
    assert (k.j_frac, k.jp_frac) == (26, 31)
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
        rc, back = forward(lib, k, w)
        e_rt = max(e_rt, np.max(np.abs(back - v)) / LSB)
    print(f"default layout: inverse {e_inv:.3f} LSB, forward {e_fwd:.3f} LSB, "
          f"round trip {e_rt:.3f} LSB")
    assert e_inv <= 0.539
    assert e_fwd <= 0.568
    assert e_rt == 0.0


def test_header_bound_of_j_no_looser_than_derived():
    """kin.h documents E_J = 2^-(j_frac+1) + c / r: c is no looser than the
    Q30 sine error e_j is derived with. (Its E_J+ has another form than
    e_jp, so the two are not compared.)"""
    text = (corelib.ROOT / "firmware" / "core" / "include" / "kin.h").read_text()
    m = re.search(r"E_J\s+= 2\^-\(j_frac\+1\) \+ ([0-9.e-]+) / r", text)
    assert m
    assert float(m.group(1)) <= EPS_Q30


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
