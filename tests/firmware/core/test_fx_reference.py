"""The Q16.16 library (fx.c) against independent references.

Exact functions are compared with Python integer arithmetic (big integers,
fractions), the others with numpy/libm in double precision. The bounds are
read from the FX_ERR_* constants of fx.h, so the header stays the single
place where they are written.
"""

import ctypes
import math
import re
from fractions import Fraction

import numpy as np
import pytest

import corelib

LSB = corelib.FX_LSB
FX_MAX, FX_MIN = corelib.FX_MAX, corelib.FX_MIN
HEADER = corelib.ROOT / "firmware" / "core" / "include" / "fx.h"

I32 = ctypes.c_int32


def bounds():
    text = HEADER.read_text()
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"#define FX_ERR_(\w+)\s+(\d+)", text)}


B = bounds()


@pytest.fixture(scope="module")
def lib():
    lib = corelib.load()
    for name in ("sqrt", "sin", "cos", "exp", "sigmoid", "wrap_angle", "neg", "abs",
                 "from_int", "to_int"):
        corelib.bind(lib, "fx_" + name, I32, I32)
    for name in ("add", "sub", "mul", "div", "hypot", "atan2", "min", "max"):
        corelib.bind(lib, "fx_" + name, I32, I32, I32)
    corelib.bind(lib, "fx_from_q", I32, I32, ctypes.c_int)
    corelib.bind(lib, "fx_to_q", I32, I32, ctypes.c_int)
    corelib.bind(lib, "fx_clamp", I32, I32, I32, I32)
    corelib.bind(lib, "fx_sincos", None, I32, ctypes.POINTER(I32), ctypes.POINTER(I32))
    corelib.bind(lib, "fx_sincos_q30", None, I32, ctypes.POINTER(I32), ctypes.POINTER(I32))
    return lib


EDGES = [FX_MIN, FX_MIN + 1, -65536, -32768, -1, 0, 1, 32768, 65536, FX_MAX - 1, FX_MAX,
         205887, -205887, 102944, 411775, -411775]


def inputs(n, seed):
    """Edges, a stride over all 2^32 values, uniform and magnitude-spread random values."""
    rng = np.random.default_rng(seed)
    stride = np.linspace(FX_MIN, FX_MAX, n, dtype=np.int64)
    uni = rng.integers(FX_MIN, FX_MAX, n, endpoint=True)
    spread = (rng.integers(FX_MIN, FX_MAX, n, endpoint=True) >> rng.integers(0, 32, n))
    return [int(x) for x in np.concatenate([EDGES, stride, uni, spread])]


def pairs(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.integers(FX_MIN, FX_MAX, n, endpoint=True) >> rng.integers(0, 32, n)
    b = rng.integers(FX_MIN, FX_MAX, n, endpoint=True) >> rng.integers(0, 32, n)
    out = [(x, y) for x in EDGES for y in EDGES]
    return out + [(int(x), int(y)) for x, y in zip(a, b)]


def sat(v):
    return max(FX_MIN, min(FX_MAX, v))


def round_half_away(q):
    """Nearest integer to the Fraction q, ties away from zero."""
    n = abs(q)
    r = math.floor(n + Fraction(1, 2))
    return r if q >= 0 else -r


def worst_lsb(got, ref):
    got = np.asarray(got, dtype=float) * LSB
    ref = np.clip(np.asarray(ref, dtype=float), FX_MIN * LSB, FX_MAX * LSB)
    err = np.abs(got - ref) / LSB
    return float(err.max()), int(err.argmax())


def test_header_lists_every_bound():
    for key in ("CONV_MLSB", "MUL_MLSB", "DIV_MLSB", "SQRT_MLSB", "HYPOT_MLSB", "SIN_MLSB",
                "ATAN2_MLSB", "EXP_MLSB", "EXP_REL_PPB", "SIGMOID_MLSB", "WRAP_MLSB",
                "SINCOS_Q30_PPB"):
        assert key in B


def test_conversions_exact(lib):
    for a in inputs(3000, 1):
        assert lib.fx_to_int(a) == round_half_away(Fraction(a, 65536))
        i = a >> 8
        assert lib.fx_from_int(i) == sat(i * 65536)
        for shift in (-3, 0, 1, 8, 15, 16, 17, 24, 31, 40, 48, 50):
            assert lib.fx_from_q(a, shift) == sat(round_half_away(Fraction(a) * Fraction(2) ** (16 - shift)))
            assert lib.fx_to_q(a, shift) == sat(round_half_away(Fraction(a) * Fraction(2) ** (shift - 16)))


def test_add_sub_neg_abs_exact(lib):
    for a, b in pairs(5000, 2):
        assert lib.fx_add(a, b) == sat(a + b)
        assert lib.fx_sub(a, b) == sat(a - b)
        assert lib.fx_min(a, b) == min(a, b)
        assert lib.fx_max(a, b) == max(a, b)
        assert lib.fx_neg(a) == sat(-a)
        assert lib.fx_abs(a) == sat(abs(a))
        lo, hi = min(a, b), max(a, b)
        assert lib.fx_clamp(0, lo, hi) == max(lo, min(0, hi))


def test_mul_and_div_correctly_rounded(lib):
    for a, b in pairs(20000, 3):
        # fx_mul: nearest, ties toward +inf; fx_div: nearest, ties away from zero.
        assert lib.fx_mul(a, b) == sat(math.floor(Fraction(a * b, 65536) + Fraction(1, 2)))
        if b != 0:
            assert lib.fx_div(a, b) == sat(round_half_away(Fraction(a * 65536, b)))
        else:
            assert lib.fx_div(a, b) == (FX_MAX if a > 0 else FX_MIN if a < 0 else 0)
    assert B["MUL_MLSB"] == 500 and B["DIV_MLSB"] == 500


def test_div_exact_on_digit_boundaries(lib):
    """Divisors whose 16-bit digits stress the quotient-digit corrections."""
    rng = np.random.default_rng(31)
    divisors = [1, 2, 3, 0x7FFF, 0x8000, 0x8001, 0xFFFF, 0x10000, 0x10001, 0x1FFFF,
                0x7FFF0000, 0x7FFFFFFF, 0x80000001, 0xFFFF0001, 0x80008000]
    divisors += [int(x) for x in rng.integers(1, 2**32, 40)]
    divisors += [1 << k for k in range(32)] + [(1 << k) - 1 for k in range(2, 33)]
    for ub in divisors:
        for b in (ub - 2**32 if ub >= 2**31 else ub, -ub if ub <= 2**31 else None):
            if b is None or not FX_MIN <= b <= FX_MAX or b == 0:
                continue
            for a in [FX_MIN, FX_MAX, 1, -1, 0x7FFF, 0x8000, 0xFFFF0000]  + \
                     [int(x) for x in rng.integers(FX_MIN, FX_MAX, 30)]:
                a = max(FX_MIN, min(FX_MAX, a))
                assert lib.fx_div(a, b) == sat(round_half_away(Fraction(a * 65536, b))), (a, b)


def isqrt_round(n):
    r = math.isqrt(n)
    return r + 1 if n - r * r > r else r


def test_sqrt_and_hypot_correctly_rounded(lib):
    for a in inputs(20000, 4):
        assert lib.fx_sqrt(a) == (isqrt_round(a << 16) if a > 0 else 0)
    for a, b in pairs(20000, 5):
        assert lib.fx_hypot(a, b) == sat(isqrt_round(a * a + b * b))
    # Sums of squares near 2^62..2^63, where the square-root estimate is
    # furthest off in units and the exact corrections do the most work.
    rng = np.random.default_rng(55)
    big = rng.integers(2**29, 2**31, (20000, 2)) * rng.choice([-1, 1], (20000, 2))
    for a, b in big:
        a, b = max(FX_MIN, int(a)), max(FX_MIN, int(b))
        assert lib.fx_hypot(a, b) == sat(isqrt_round(a * a + b * b))
        assert lib.fx_hypot(a, b & 0xFFFF) == sat(isqrt_round(a * a + (b & 0xFFFF) ** 2))
    assert B["SQRT_MLSB"] == 500 and B["HYPOT_MLSB"] == 500


def test_sin_cos_within_bound(lib):
    xs = inputs(30000, 6)
    s, c = I32(), I32()
    got_s, got_c, q30 = [], [], 0.0
    for a in xs:
        lib.fx_sincos(a, ctypes.byref(s), ctypes.byref(c))
        assert s.value == lib.fx_sin(a) and c.value == lib.fx_cos(a)
        got_s.append(s.value)
        got_c.append(c.value)
        lib.fx_sincos_q30(a, ctypes.byref(s), ctypes.byref(c))
        x = a * LSB
        q30 = max(q30, abs(s.value / 2**30 - math.sin(x)), abs(c.value / 2**30 - math.cos(x)))
    x = np.array(xs, dtype=float) * LSB
    es, i = worst_lsb(got_s, np.sin(x))
    ec, j = worst_lsb(got_c, np.cos(x))
    print(f"sin {es:.5f} LSB at {xs[i]}, cos {ec:.5f} LSB at {xs[j]}, q30 {q30:.3e}")
    assert es <= B["SIN_MLSB"] / 1000 and ec <= B["SIN_MLSB"] / 1000
    assert q30 <= B["SINCOS_Q30_PPB"] * 1e-9
    assert max(map(abs, got_s + got_c)) <= 65536


def test_atan2_within_bound(lib):
    ps = pairs(40000, 7)
    got = [lib.fx_atan2(y, x) for y, x in ps]
    ref = [0.0 if (x == 0 and y == 0) else math.atan2(y * LSB, x * LSB) for y, x in ps]
    e, i = worst_lsb(got, ref)
    print(f"atan2 {e:.5f} LSB at {ps[i]}")
    assert e <= B["ATAN2_MLSB"] / 1000
    assert max(map(abs, got)) <= 205887


def test_exp_within_bound(lib):
    xs = inputs(30000, 8) + list(range(-800000, 700000, 997))
    got = np.array([lib.fx_exp(a) for a in xs], dtype=float) * LSB
    x = np.array(xs, dtype=float) * LSB
    with np.errstate(over="ignore"):
        ref = np.exp(x)
    refc = np.clip(ref, 0, FX_MAX * LSB)
    err = np.abs(got - refc)
    neg = x <= 0
    assert err[neg].max() / LSB <= B["EXP_MLSB"] / 1000
    bound = 0.5 * LSB + B["EXP_REL_PPB"] * 1e-9 * refc
    assert np.all(err <= bound + 1e-12)
    assert lib.fx_exp(681392) == FX_MAX and lib.fx_exp(681391) < FX_MAX
    assert lib.fx_exp(-772244) == 0 and lib.fx_exp(-772243) == 1


def test_sigmoid_within_bound(lib):
    xs = inputs(30000, 9)
    got = [lib.fx_sigmoid(a) for a in xs]
    x = np.array(xs, dtype=float) * LSB
    with np.errstate(over="ignore"):
        e, i = worst_lsb(got, 1.0 / (1.0 + np.exp(-x)))
    print(f"sigmoid {e:.5f} LSB at {xs[i]}")
    assert e <= B["SIGMOID_MLSB"] / 1000
    for a, g in zip(xs, got):
        if a != FX_MIN:
            assert lib.fx_sigmoid(-a) == 65536 - g


def test_wrap_angle_within_bound(lib):
    xs = inputs(30000, 10)
    got = [lib.fx_wrap_angle(a) for a in xs]
    # Reference with pi to 30 digits in exact rational arithmetic.
    pi = Fraction("3.141592653589793238462643383280")
    worst = 0.0
    for a, g in zip(xs, got):
        x = Fraction(a, 65536)
        k = math.floor((x + pi) / (2 * pi))
        r = x - 2 * pi * k
        worst = max(worst, float(abs(Fraction(g, 65536) - r)) / LSB)
        assert -205887 <= g <= 205887
    assert worst <= B["WRAP_MLSB"] / 1000 + 1e-9
