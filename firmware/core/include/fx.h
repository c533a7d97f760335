/**
 * @file fx.h
 * @brief Q16.16 fixed-point arithmetic for the owmr firmware core.
 *
 * One type, fx_t: a signed 32-bit integer holding value * 65536, so the range
 * is [-32768, 32768 - 2^-16] and the resolution 2^-16 (about 1.5e-5).
 * Positions are metres, angles radians, speeds m/s and rad/s.
 *
 * Overflow policy: every arithmetic function saturates to FX_MAX or FX_MIN
 * instead of wrapping. FX_MIN (INT32_MIN) is a legal input everywhere; where
 * its negation is needed it is treated as -FX_MAX. Intermediate products are
 * computed in 64 bits. No function allocates, loops unboundedly, or uses
 * floating point at run time.
 *
 * Each function's error bound, measured against libm in double precision over
 * its whole input range (`make measure-fx-bounds`,
 * tests/firmware/core/measure_fx_bounds.c) and asserted by
 * tests/firmware/core/test_fx.c and test_fx_reference.py, is written next to
 * it, in the FX_ERR_* constants below. Costs: docs/fixed-point.md.
 */
#ifndef OWMR_FX_H
#define OWMR_FX_H

#include <stdint.h>

typedef int32_t fx_t; /**< Q16.16 value. */

#define FX_FRAC_BITS 16
#define FX_ONE ((fx_t)0x00010000)
#define FX_HALF ((fx_t)0x00008000)
#define FX_MAX ((fx_t)INT32_MAX)
#define FX_MIN ((fx_t)INT32_MIN)
#define FX_EPS ((fx_t)1)
#define FX_PI ((fx_t)205887)      /**< pi rounded to Q16.16. */
#define FX_HALF_PI ((fx_t)102944) /**< pi/2 rounded to Q16.16. */
#define FX_TWO_PI ((fx_t)411775)  /**< 2*pi rounded to Q16.16. */

/**
 * Q16.16 constant from a literal, rounded to nearest; folded by the compiler,
 * so it costs no floating point at run time. Only for constant expressions.
 */
#define FX(x) ((fx_t)((x) >= 0 ? ((x)*65536.0 + 0.5) : ((x)*65536.0 - 0.5)))

/*
 * Error bounds in thousandths of an LSB (1 LSB = 2^-16), measured by
 * `make measure-fx-bounds` against libm in double precision: every 251st of
 * the 2^32 inputs (every 7th for the unary functions in the published run,
 * docs/fixed-point.md), every input with |a| <= 32 (2^21 LSB), 4 million
 * random inputs or pairs, and the edges (INT32_MIN, INT32_MAX, +-1, ...).
 * A reference the type cannot hold is taken as the saturated value. The
 * Unity suite (tests/firmware/core/test_fx.c) asserts these numbers; the pytest
 * comparison (tests/firmware/core/test_fx_reference.py) asserts bounds derived
 * from the formats and operation counts of fx.c and checks that these are no
 * looser. 500 means correctly rounded; 0 means exact.
 */
#define FX_ERR_CONV_MLSB 0      /**< from_int, to_int, from_q, to_q, add, sub, neg, abs: exact. */
#define FX_ERR_MUL_MLSB 500     /**< Correctly rounded. */
#define FX_ERR_DIV_MLSB 500     /**< Correctly rounded. */
#define FX_ERR_SQRT_MLSB 500    /**< Correctly rounded (exact integer square root). */
#define FX_ERR_HYPOT_MLSB 500   /**< Correctly rounded. */
#define FX_ERR_SIN_MLSB 501     /**< sin, cos, sincos; measured 0.50018 LSB. */
#define FX_ERR_ATAN2_MLSB 506   /**< Measured 0.50549 LSB. */
#define FX_ERR_EXP_MLSB 501     /**< For a <= 0 (results <= 1); measured 0.50006 LSB. */
#define FX_ERR_EXP_REL_PPB 4    /**< Any a: |err| <= 0.5 LSB + 4e-9 * exp(a) (measured 3.64e-9). */
#define FX_ERR_SIGMOID_MLSB 501 /**< Measured 0.50004 LSB. */
#define FX_ERR_WRAP_MLSB 500    /**< Correctly rounded a - 2 pi k. */
#define FX_ERR_SINCOS_Q30_PPB 4 /**< fx_sincos_q30: |err| <= 4e-9 absolute (measured 2.9e-9). */

/* Conversions. Rounding is half away from zero; results saturate. */
fx_t fx_from_int(int32_t i); /**< Saturating. Exact inside the range. */
int32_t fx_to_int(fx_t a);   /**< Rounds half away from zero. Exact. */
/**
 * v * 2^-shift to Q16.16, rounded half away from zero, saturating; exact.
 * Any shift is accepted (shift 0..31 is the usual case; shift < 0 scales up).
 */
fx_t fx_from_q(int32_t v, int shift);
/** a to an integer with `shift` fraction bits, rounded half away from zero,
 * saturating; exact. */
int32_t fx_to_q(fx_t a, int shift);

/*
 * Saturating basic arithmetic (64-bit intermediates). These are C99 inline
 * definitions, so optimised callers pay no call; fx.c holds the external
 * definitions of the same code (for unoptimised builds, ctypes, pointers).
 * On cores with the DSP extension (Cortex-M4) add and sub are the
 * single-instruction QADD and QSUB, which saturate identically.
 */

/** Exact, saturating. */
inline fx_t fx_add(fx_t a, fx_t b)
{
#if defined(__ARM_FEATURE_DSP) && defined(__GNUC__)
    fx_t r;
    __asm__("qadd %0, %1, %2" : "=r"(r) : "r"(a), "r"(b));
    return r;
#else
    int64_t s = (int64_t)a + b;
    return s > INT32_MAX ? FX_MAX : (s < INT32_MIN ? FX_MIN : (fx_t)s);
#endif
}

/** Exact, saturating. */
inline fx_t fx_sub(fx_t a, fx_t b)
{
#if defined(__ARM_FEATURE_DSP) && defined(__GNUC__)
    fx_t r;
    __asm__("qsub %0, %1, %2" : "=r"(r) : "r"(a), "r"(b));
    return r;
#else
    int64_t s = (int64_t)a - b;
    return s > INT32_MAX ? FX_MAX : (s < INT32_MIN ? FX_MIN : (fx_t)s);
#endif
}

/** -FX_MIN gives FX_MAX. */
inline fx_t fx_neg(fx_t a)
{
    return a == FX_MIN ? FX_MAX : -a;
}

/** |FX_MIN| gives FX_MAX. */
inline fx_t fx_abs(fx_t a)
{
    return a >= 0 ? a : (a == FX_MIN ? FX_MAX : -a);
}

/** Rounded to nearest (ties toward +inf), saturating. 0.5 LSB. */
inline fx_t fx_mul(fx_t a, fx_t b)
{
    int64_t p = (int64_t)a * b + 0x8000;
    int32_t hi = (int32_t)(p >> 32);
    fx_t r = (fx_t)(((uint32_t)p >> 16) | ((uint32_t)hi << 16));
    if ((hi >> 15) != (r < 0 ? -1 : 0)) { /* bits 63..47 not all equal: overflow */
        r = hi < 0 ? FX_MIN : FX_MAX;
    }
    return r;
}

/**
 * Rounded to nearest (ties away from zero), saturating; 0.5 LSB.
 * b == 0 gives FX_MAX, FX_MIN or 0 by the sign of a.
 */
fx_t fx_div(fx_t a, fx_t b);

/**
 * floor(n 2^32 / d) for n < d: the fraction n / d in Q0.32, exact, with two
 * 32-bit divisions instead of a 64-bit division. n >= d (and d == 0) gives
 * UINT32_MAX.
 */
uint32_t fx_frac_q32(uint32_t n, uint32_t d);

/**
 * 1/D in Q2.30 for D = d / 2^32 in [0.5, 1) (d >= 2^31): a result in
 * [2^30, 2^31], |relative error| <= 2e-9 (measured 1.07e-9 over every 61st
 * d, asserted by test_fx.c). Multiplications only (a linear seed and three
 * Newton steps); for normalised reciprocals.
 */
uint32_t fx_recip_q30(uint32_t d);

/**
 * round(a k / 2^32) for a fraction k / 2^32 in [0, 1), ties toward +inf:
 * exact, |result| <= |a|, no overflow. On cores with the DSP extension it is
 * one AND and one SMMLAR: k is taken as a signed word, k - 2^32 when
 * k >= 2^31, and a is then added back above the product, which SMMLAR forms
 * in 64 bits. Elsewhere the 64-bit product.
 */
inline fx_t fx_scale_q32(fx_t a, uint32_t k)
{
#if defined(__ARM_FEATURE_DSP) && defined(__GNUC__)
    fx_t acc = (fx_t)((uint32_t)a & (0u - (k >> 31))); /* a if k >= 2^31, else 0 */
    fx_t r;
    __asm__("smmlar %0, %1, %2, %3" : "=r"(r) : "r"(a), "r"(k), "r"(acc));
    return r;
#else
    return (fx_t)(((int64_t)a * (int64_t)k + ((int64_t)1 << 31)) >> 32);
#endif
}

inline fx_t fx_min(fx_t a, fx_t b)
{
    return a < b ? a : b;
}

inline fx_t fx_max(fx_t a, fx_t b)
{
    return a > b ? a : b;
}

/** max(lo, min(a, hi)): lo wins if lo > hi. */
inline fx_t fx_clamp(fx_t a, fx_t lo, fx_t hi)
{
    fx_t m = a < hi ? a : hi;
    return m > lo ? m : lo;
}

/* Functions. Table-free except a 192-entry const seed table for sqrt (384 bytes). */
fx_t fx_sqrt(fx_t a); /**< a <= 0 gives 0. Correctly rounded. */
/** sqrt(a^2 + b^2) from a 64-bit sum, correctly rounded; saturates at FX_MAX.
 */
fx_t fx_hypot(fx_t a, fx_t b);
/**
 * The same from the sum of squares n = a^2 + b^2 of Q16.16 values (in LSB^2),
 * for a caller that has the sum already: round(sqrt(n)), correctly rounded;
 * FX_MAX for n > 2^62 - 2^31, where the root rounds to 2^31 or more.
 */
fx_t fx_hypot_sq(uint64_t n);
fx_t fx_sin(fx_t a); /**< Any a; exact reduction mod pi/2 (Q46 constant). 0.501 LSB. */
fx_t fx_cos(fx_t a); /**< Any a. 0.501 LSB. */
/** Both at once (one reduction); either pointer may be NULL. 0.501 LSB. */
void fx_sincos(fx_t a, fx_t *s, fx_t *c);
/**
 * sin and cos in Q2.30 (int32_t, 1.0 = 2^30), for callers that need more
 * than 16 fraction bits: |error| <= 4e-9 (FX_ERR_SINCOS_Q30_PPB).
 */
void fx_sincos_q30(fx_t a, int32_t *s, int32_t *c);
/** In [-FX_PI, FX_PI]; atan2(0, 0) = 0; any inputs incl. FX_MIN. 0.506 LSB. */
fx_t fx_atan2(fx_t y, fx_t x);
/**
 * exp(a), saturating to FX_MAX for a >= 681392 (10.3972, where exp(a) no
 * longer fits) and 0 for a < -772243 (exp(a) < 2^-17). |err| <= 0.501 LSB
 * for a <= 0, and 0.5 LSB + 4e-9 exp(a) everywhere (up to 9 LSB near 32768).
 */
fx_t fx_exp(fx_t a);
fx_t fx_sigmoid(fx_t a); /**< 1 / (1 + exp(-a)) in [0, FX_ONE]; sigmoid(-a) =
                            FX_ONE - sigmoid(a) exactly. 0.501 LSB. */
/** a - 2 pi k in [-pi, pi), correctly rounded; the result lies in [-FX_PI,
 * FX_PI]. */
fx_t fx_wrap_angle(fx_t a);

#endif /* OWMR_FX_H */
