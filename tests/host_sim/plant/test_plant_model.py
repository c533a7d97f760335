"""The plant's C model against independent numpy/scipy code.

Loads build/host_sim/libowmr_plant.so (built by `make` as a PYTEST_DEPS item)
through ctypes and compares: J+ with numpy.linalg.pinv over random layouts,
the motor channel with a fine ODE integration, the pose integration with
scipy's solve_ivp, and the random generator with a Python re-implementation
of splitmix64 / xoshiro256** / Box-Muller.
"""

import ctypes
import math
import os

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from owmr import ctypes_layout

LIB = os.path.join(os.path.dirname(__file__), "..", "..", "..", "build", "host_sim", "libowmr_plant.so")


class MotorParams(ctypes.Structure):
    _fields_ = [("tau", ctypes.c_double), ("omega_max", ctypes.c_double), ("cpr", ctypes.c_int32)]


class Motor(ctypes.Structure):
    _fields_ = [("omega", ctypes.c_double), ("angle", ctypes.c_double),
                ("count", ctypes.c_int64), ("omega_meas", ctypes.c_double)]


class KinParams(ctypes.Structure):
    _fields_ = [("alpha", ctypes.c_double * 4), ("mount_radius", ctypes.c_double),
                ("wheel_radius", ctypes.c_double)]


class Kin(ctypes.Structure):
    _fields_ = [("J", (ctypes.c_double * 3) * 4), ("Jp", (ctypes.c_double * 4) * 3)]


class Rng(ctypes.Structure):
    _fields_ = [("s", ctypes.c_uint64 * 4), ("spare", ctypes.c_double), ("has_spare", ctypes.c_bool)]


@pytest.fixture(scope="module")
def lib():
    if not os.path.isfile(LIB):
        pytest.fail(f"{LIB} not built; run `make {os.path.relpath(LIB)}`")
    lib = ctypes.CDLL(LIB)
    ctypes_layout.check(lib, "plant_layout", {
        "plant_motor_params_t": MotorParams, "plant_motor_t": Motor,
        "plant_kin_params_t": KinParams, "plant_kin_t": Kin, "rng_t": Rng})
    lib.plant_motor_step.restype = ctypes.c_double
    lib.plant_motor_step.argtypes = [ctypes.POINTER(Motor), ctypes.POINTER(MotorParams),
                                     ctypes.c_double, ctypes.c_double]
    lib.plant_kin_init.argtypes = [ctypes.POINTER(Kin), ctypes.POINTER(KinParams)]
    lib.plant_kin_forward.argtypes = [ctypes.POINTER(Kin), ctypes.c_double * 4, ctypes.c_double * 3]
    lib.plant_pose_integrate.argtypes = [ctypes.c_double * 3, ctypes.c_double * 3, ctypes.c_double]
    lib.rng_seed.argtypes = [ctypes.POINTER(Rng), ctypes.c_uint64]
    lib.rng_next.restype = ctypes.c_uint64
    lib.rng_next.argtypes = [ctypes.POINTER(Rng)]
    lib.rng_normal.restype = ctypes.c_double
    lib.rng_normal.argtypes = [ctypes.POINTER(Rng)]
    return lib


def kin_init(lib, alpha, R, r):
    p = KinParams((ctypes.c_double * 4)(*alpha), R, r)
    k = Kin()
    return lib.plant_kin_init(ctypes.byref(k), ctypes.byref(p)), k


def test_pseudo_inverse_matches_numpy(lib):
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(300):
        alpha = rng.uniform(0, 2 * np.pi, 4)
        R, r = rng.uniform(0.05, 3.0), rng.uniform(0.01, 0.5)
        J = np.column_stack([-np.sin(alpha), np.cos(alpha), np.full(4, R)]) / r
        rc, k = kin_init(lib, alpha, R, r)
        if np.linalg.cond(J) > 1e4:
            continue
        assert rc == 0
        Jp = np.array([[k.Jp[a][i] for i in range(4)] for a in range(3)])
        np.testing.assert_allclose(Jp, np.linalg.pinv(J), rtol=1e-9, atol=1e-12 * np.abs(Jp).max())
        w = rng.normal(size=4) * 10
        v = (ctypes.c_double * 3)()
        lib.plant_kin_forward(ctypes.byref(k), (ctypes.c_double * 4)(*w), v)
        v_ls = np.linalg.lstsq(J, w, rcond=None)[0]
        np.testing.assert_allclose(list(v), v_ls, rtol=1e-8, atol=1e-10)
        checked += 1
    assert checked > 250


@pytest.mark.parametrize("alpha_deg", [(45, 45, 45, 45), (0, 0, 180, 180), (90, 90, 270, 270), (30, 210, 30, 210)])
def test_rank_deficient_layout_rejected(lib, alpha_deg):
    alpha = np.radians(alpha_deg)
    J = np.column_stack([-np.sin(alpha), np.cos(alpha), np.full(4, 0.2)]) / 0.05
    assert np.linalg.matrix_rank(J) < 3
    rc, _ = kin_init(lib, alpha, 0.2, 0.05)
    assert rc == -22  # -EINVAL


def test_motor_matches_ode(lib):
    """Piecewise-constant random commands through lag and saturation, against
    an adaptive ODE solution of tau w' = clip(u) - w, phi' = w."""
    tau, wmax, dt, cpr = 0.04, 25.0, 0.01, 2048
    p = MotorParams(tau, wmax, cpr)
    m = Motor()
    rng = np.random.default_rng(5)
    cmds = rng.uniform(-40, 40, 200)
    y = np.zeros(2)  # omega, angle
    for k, u in enumerate(cmds):
        lib.plant_motor_step(ctypes.byref(m), ctypes.byref(p), float(u), dt)
        uc = np.clip(u, -wmax, wmax)
        sol = solve_ivp(lambda t, s: [(uc - s[0]) / tau, s[0]], (0, dt), y, rtol=1e-11, atol=1e-12)
        y = sol.y[:, -1]
        assert m.omega == pytest.approx(y[0], abs=1e-7)
        assert m.angle == pytest.approx(y[1], abs=1e-7)
        assert m.count == math.floor(y[1] * cpr / (2 * np.pi) + 0.0)
        assert abs(m.omega) <= wmax + 1e-12


def test_pose_integration_matches_ode(lib):
    rng = np.random.default_rng(9)
    for _ in range(20):
        pose0 = rng.uniform(-5, 5, 3)
        v = rng.uniform(-2, 2, 3)
        T = rng.uniform(0.01, 3.0)

        def f(t, s):
            c, sn = np.cos(s[2]), np.sin(s[2])
            return [c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2]]

        sol = solve_ivp(f, (0, T), pose0, rtol=1e-11, atol=1e-12)
        pose = (ctypes.c_double * 3)(*pose0)
        lib.plant_pose_integrate(pose, (ctypes.c_double * 3)(*v), T)
        np.testing.assert_allclose(list(pose), sol.y[:, -1], atol=1e-8)


MASK = (1 << 64) - 1


def splitmix64(x):
    x = (x + 0x9E3779B97F4A7C15) & MASK
    z = x
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return x, z ^ (z >> 31)


class Xoshiro:
    def __init__(self, seed):
        self.s = []
        x = seed
        for _ in range(4):
            x, z = splitmix64(x)
            self.s.append(z)

    def next(self):
        s = self.s
        rotl = lambda v, k: ((v << k) | (v >> (64 - k))) & MASK  # noqa: E731
        result = (rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        return result

    def normals(self):
        while True:
            u1 = ((self.next() >> 11) + 1) * 2.0**-53
            u2 = ((self.next() >> 11) + 1) * 2.0**-53
            r = math.sqrt(-2.0 * math.log(u1))
            yield r * math.cos(2 * math.pi * u2)
            yield r * math.sin(2 * math.pi * u2)


@pytest.mark.parametrize("seed", [0, 1, 42, 2**63 + 12345])
def test_rng_matches_reference(lib, seed):
    r = Rng()
    lib.rng_seed(ctypes.byref(r), seed)
    ref = Xoshiro(seed)
    assert [lib.rng_next(ctypes.byref(r)) for _ in range(1000)] == [ref.next() for _ in range(1000)]
    lib.rng_seed(ctypes.byref(r), seed)
    gen = Xoshiro(seed).normals()
    for _ in range(1000):
        assert lib.rng_normal(ctypes.byref(r)) == pytest.approx(next(gen), rel=1e-14, abs=1e-15)


def test_xoshiro_published_vector(lib):
    """xoshiro256** from the state {1, 2, 3, 4}: the first outputs published
    with the reference implementation (also rand_xoshiro's test vector)."""
    r = Rng((ctypes.c_uint64 * 4)(1, 2, 3, 4), 0.0, False)
    got = [lib.rng_next(ctypes.byref(r)) for _ in range(4)]
    assert got == [11520, 0, 1509978240, 1215971899390074240]
