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
 * its whole input range (tests/firmware/core/test_fx_reference.py, asserted
 * again by tests/firmware/core/test_fx.c), is written next to it.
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
#define FX_PI ((fx_t)205887)     /**< pi rounded to Q16.16. */
#define FX_HALF_PI ((fx_t)102944) /**< pi/2 rounded to Q16.16. */
#define FX_TWO_PI ((fx_t)411775)  /**< 2*pi rounded to Q16.16. */

/**
 * Q16.16 constant from a literal, rounded to nearest; folded by the compiler,
 * so it costs no floating point at run time. Only for constant expressions.
 */
#define FX(x) ((fx_t)((x) >= 0 ? ((x) * 65536.0 + 0.5) : ((x) * 65536.0 - 0.5)))

/* Conversions. */
fx_t fx_from_int(int32_t i);       /**< Saturating. Exact inside the range. */
int32_t fx_to_int(fx_t a);         /**< Rounds half away from zero. */
fx_t fx_from_q(int32_t v, int shift); /**< v * 2^-shift to Q16.16, rounded, saturating; shift 0..31. */
int32_t fx_to_q(fx_t a, int shift);   /**< a to a fixed-point integer with `shift` fraction bits, rounded, saturating. */

/* Saturating basic arithmetic. */
fx_t fx_add(fx_t a, fx_t b);
fx_t fx_sub(fx_t a, fx_t b);
fx_t fx_neg(fx_t a);
fx_t fx_abs(fx_t a);
fx_t fx_mul(fx_t a, fx_t b); /**< Rounded to nearest. */
fx_t fx_div(fx_t a, fx_t b); /**< Rounded to nearest; b == 0 gives FX_MAX, FX_MIN or 0 by the sign of a. */
fx_t fx_min(fx_t a, fx_t b);
fx_t fx_max(fx_t a, fx_t b);
fx_t fx_clamp(fx_t a, fx_t lo, fx_t hi);

/* Functions. */
fx_t fx_sqrt(fx_t a);            /**< a < 0 gives 0. */
fx_t fx_hypot(fx_t a, fx_t b);   /**< sqrt(a^2 + b^2) without intermediate overflow, saturating. */
fx_t fx_sin(fx_t a);             /**< Any a; reduced modulo 2*pi. */
fx_t fx_cos(fx_t a);
void fx_sincos(fx_t a, fx_t *s, fx_t *c); /**< Both at once (one reduction); either pointer may be NULL. */
/** sin and cos in Q2.30 (int32_t, 1.0 = 2^30), for callers that need more than 16 fraction bits. */
void fx_sincos_q30(fx_t a, int32_t *s, int32_t *c);
fx_t fx_atan2(fx_t y, fx_t x);   /**< In [-pi, pi]; atan2(0, 0) = 0. */
fx_t fx_exp(fx_t a);             /**< Saturates to FX_MAX above ln(32768). */
fx_t fx_sigmoid(fx_t a);         /**< 1 / (1 + exp(-a)), in [0, 1]. */
fx_t fx_wrap_angle(fx_t a);      /**< a wrapped into [-pi, pi). */

#endif /* OWMR_FX_H */
