"""The Q16.16 library (fx.c) against independent references.

Exact functions are compared with Python integer arithmetic (big integers,
fractions), the others with numpy/libm in double precision. Each tolerance is
a number written here and derived below from the Q formats and the operation
counts of fx.c; a separate test checks that the FX_ERR_* constants of fx.h are
no looser than these numbers, instead of reading them as the tolerances.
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


# ---- tolerances, in LSB (1 LSB = 2^-16) ------------------------------------
#
# Each function computes in a wider format and rounds once to Q16.16 at the
# end (0.5 LSB); the tolerance is that plus the wider format's error, added
# up from: Q30 products mul30 rounded to 2^-31; Q46 reductions; the
# polynomial errors that fx.c states for its quantised coefficients (sin
# 2.5e-9, cos 3e-10, atan 9e-8, exp 3e-9 relative); the reciprocal
# recip_q30, relative error below 2^-28 (three Newton steps from a 1/17 seed,
# as bls.c states for the same routine). Q30 = 2^-30 = 9.31e-10,
# 2^-31 = 4.66e-10.

# sin, cos: |a| = k pi/2 + r, r rounded from Q46 to Q30 (2^-31) and k pi/2
# off by k * 2^-47 (PIO2_Q46 to half a unit, k <= 32768 / (pi/2) = 20861):
# 4.66e-10 + 1.48e-10 = 6.14e-10 in r, carried with slope <= 1.
# sin_poly, |r| <= pi/4 + 0.002 = 0.7874, s = r^2 <= 0.62: the three rounded
# products of the Horner chain reach the result through s^2, s, 1 and then r:
# 0.7874 (0.384 + 0.62 + 1) 2^-31 = 7.35e-10, the last product 4.66e-10, the
# rounding of s through dp/ds ~ -1/6 and r: 0.61e-10; 1.26e-9.
# cos_poly: four products through s^3, s^2, s, 1: 2.242 * 2^-31 = 1.04e-9, s's
# rounding through dp/ds ~ -1/2: 2.3e-10; 1.28e-9.
# Q30 result: max(2.5e-9 + 1.26e-9, 3e-10 + 1.28e-9) + 6.14e-10 = 4.37e-9.
SINCOS_Q30_TOL = 4.37e-9  # absolute, of the Q2.30 outputs
SIN_TOL = 0.5 + 4.37e-9 * 65536  # 0.50029 LSB

# atan2: t = lo / hi as lo * recip_q30(hi), t <= 1: 2^-28 relative and the
# product's truncation 2^-30: 4.66e-9, slope of atan <= 1. atan_poly: 9e-8;
# its Horner chain of seven products and the last one, each 2^-31 through
# factors <= 1: 8 * 4.66e-10 = 3.73e-9, s's rounding through t dp/ds ~ t/3:
# 1.6e-10. To Q29 with rounding: 2^-30; pi/2 and pi in Q29: half a unit each,
# 2 * 2^-30. Sum 9e-8 + 3.89e-9 + 4.66e-9 + 2.79e-9 = 1.0134e-7 = 0.00664 LSB.
ATAN2_TOL = 0.5 + 1.0134e-7 * 65536  # 0.50664 LSB

# exp: a = k ln2 + r, |r| <= ln2/2 + a hair = 0.3466, r rounded to Q30 (2^-31,
# and k * 2^-47 for LN2_Q46, k <= 24: 2e-13): relative 4.66e-10 in exp(r).
# exp_parts: 3e-9 relative; its six Horner products through |r|^j:
# 2^-31 / (1 - 0.3466) = 7.13e-10 absolute, over exp(r) >= exp(-0.3466) =
# 0.707: 1.01e-9 relative. So m = exp(r) within 4.47e-9 relative; the result
# m 2^(k-30) is shifted exactly (left) or rounded once (right, 0.5 LSB).
EXP_REL_TOL = 4.47e-9
# a <= 0: exp(a) <= 1, so 0.5 LSB + 4.47e-9 = 0.5 + 0.00029 LSB.
EXP_TOL = 0.5 + 4.47e-9 * 65536  # 0.50029 LSB

# sigmoid(|a|) = 1 / (1 + e), e = exp(-|a|) <= 1 from exp_parts (4.47e-9 e)
# rounded to Q31 (2^-32), through |d/de| = 1/(1+e)^2: at most
# max e / (1+e)^2 * 4.47e-9 + 2.3e-10 = 1.12e-9 + 2.3e-10 = 1.35e-9;
# recip_q30 of D = (1+e)/2: 2^-28 relative of a result <= 1: 3.73e-9. Sum
# 5.08e-9 = 0.00033 LSB. Beyond exp(-|a|) < 2^-24 the result is 1: off by
# < 2^-24 = 0.004 LSB. sigmoid(-a) = 1 - sigmoid(a) is exact.
SIGMOID_TOL = 0.5 + 5.08e-9 * 65536  # 0.50033 LSB

# wrap: k 2 pi is off by k * 2^-47 (TWO_PI_Q46 to half a unit,
# k <= 32768 / (2 pi) = 5215): 3.7e-11 = 2.4e-6 LSB; then one rounding.
WRAP_TOL = 0.5 + 5215 * 2.0**-47 * 65536  # 0.5000024 LSB

# mul, div, sqrt, hypot are checked for equality with the correctly rounded
# value (0.5 LSB); the conversions, add, sub, neg and abs for exactness.
ROUNDED_TOL = 0.5
EXACT_TOL = 0.0


def header_bounds():
    """The FX_ERR_* constants of fx.h."""
    text = HEADER.read_text()
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"#define FX_ERR_(\w+)\s+(\d+)", text)}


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


def test_header_bounds_no_looser_than_derived():
    """fx.h's bounds are whole thousandths of an LSB (or whole 1e-9): each is at
    most the derived tolerance rounded up to that unit."""
    derived = {"CONV_MLSB": EXACT_TOL, "MUL_MLSB": ROUNDED_TOL, "DIV_MLSB": ROUNDED_TOL,
               "SQRT_MLSB": ROUNDED_TOL, "HYPOT_MLSB": ROUNDED_TOL, "SIN_MLSB": SIN_TOL,
               "ATAN2_MLSB": ATAN2_TOL, "EXP_MLSB": EXP_TOL, "SIGMOID_MLSB": SIGMOID_TOL,
               "WRAP_MLSB": WRAP_TOL}
    header = header_bounds()
    assert set(derived) | {"EXP_REL_PPB", "SINCOS_Q30_PPB"} == set(header)
    for key, tol in derived.items():
        assert header[key] <= math.ceil(tol * 1000 - 1e-9), key
    assert header["EXP_REL_PPB"] <= math.ceil(EXP_REL_TOL * 1e9 - 1e-9)
    assert header["SINCOS_Q30_PPB"] <= math.ceil(SINCOS_Q30_TOL * 1e9 - 1e-9)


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
    assert es <= SIN_TOL and ec <= SIN_TOL
    assert q30 <= SINCOS_Q30_TOL
    assert max(map(abs, got_s + got_c)) <= 65536


def test_atan2_within_bound(lib):
    ps = pairs(40000, 7)
    got = [lib.fx_atan2(y, x) for y, x in ps]
    ref = [0.0 if (x == 0 and y == 0) else math.atan2(y * LSB, x * LSB) for y, x in ps]
    e, i = worst_lsb(got, ref)
    print(f"atan2 {e:.5f} LSB at {ps[i]}")
    assert e <= ATAN2_TOL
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
    assert err[neg].max() / LSB <= EXP_TOL
    bound = 0.5 * LSB + EXP_REL_TOL * refc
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
    assert e <= SIGMOID_TOL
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
    assert worst <= WRAP_TOL
