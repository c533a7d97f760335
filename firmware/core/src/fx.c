/*
 * Q16.16 fixed-point arithmetic. See fx.h for the contract and the measured
 * error bound of each function, docs/fixed-point.md for the design.
 *
 * Internal formats: polynomials are evaluated in Q2.30 (int32_t, products in
 * 64 bits); argument reductions are done in Q46 (int64_t) against constants
 * with 46 fraction bits. Signed right shifts are arithmetic (floor), as on
 * every compiler the project uses (GCC, Clang); left shifts are only applied
 * to unsigned values or written as multiplications, so no shift is undefined.
 */
#include "fx.h"

#include <stdbool.h>
#include <stdint.h>

/* ---- helpers ------------------------------------------------------------ */

static fx_t sat64(int64_t v)
{
    if (v > INT32_MAX) {
        return FX_MAX;
    }
    if (v < INT32_MIN) {
        return FX_MIN;
    }
    return (fx_t)v;
}

/* |v| as an unsigned value; exact for INT32_MIN (2^31). */
static uint32_t mag32(int32_t v)
{
    return v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
}

/* Count of leading zeros; x != 0. */
static int clz32(uint32_t x)
{
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_clz(x);
#else
    int n = 0;
    if (x <= 0x0000FFFFu) {
        n += 16;
        x <<= 16;
    }
    if (x <= 0x00FFFFFFu) {
        n += 8;
        x <<= 8;
    }
    if (x <= 0x0FFFFFFFu) {
        n += 4;
        x <<= 4;
    }
    if (x <= 0x3FFFFFFFu) {
        n += 2;
        x <<= 2;
    }
    if (x <= 0x7FFFFFFFu) {
        n += 1;
    }
    return n;
#endif
}

static int clz64(uint64_t x)
{
    uint32_t hi = (uint32_t)(x >> 32);
    return hi != 0u ? clz32(hi) : 32 + clz32((uint32_t)x);
}

/* Q30 product, rounded half up. */
static int32_t mul30(int32_t a, int32_t b)
{
    return (int32_t)(((int64_t)a * b + ((int64_t)1 << 29)) >> 30);
}

/*
 * round(a b / 2^32), ties toward +inf: the high word of a b + 2^31, the
 * single instruction SMMULR on cores with the DSP extension. With one
 * operand scaled by 4, or both by 2, it is mul30 of the unscaled operands
 * exactly, since floor((4 a b + 2^31) / 2^32) = floor((a b + 2^29) / 2^30);
 * the callers scale only values whose scaled form fits in int32_t.
 */
static inline int32_t mulhr(int32_t a, int32_t b)
{
#if defined(__ARM_FEATURE_DSP) && defined(__GNUC__)
    int32_t r;
    __asm__("smmulr %0, %1, %2" : "=r"(r) : "r"(a), "r"(b));
    return r;
#else
    return (int32_t)(((int64_t)a * b + ((int64_t)1 << 31)) >> 32);
#endif
}

/* Q30 to Q16, rounded half away from zero (keeps odd functions odd). */
static fx_t q30_to_fx(int32_t v)
{
    return v >= 0 ? (fx_t)((v + (1 << 13)) >> 14) : (fx_t)(-((-v + (1 << 13)) >> 14));
}

/*
 * v * 2^d, rounded half away from zero, saturated to int32_t. Any d: shifts
 * left by 32 or more saturate (v != 0), shifts right by more than 32 give 0.
 */
static int32_t shift_round_sat(int32_t v, int d)
{
    if (v == 0) {
        return 0;
    }
    if (d >= 0) {
        if (d >= 32) {
            return v > 0 ? INT32_MAX : INT32_MIN;
        }
        return sat64((int64_t)v * ((int64_t)1 << d));
    }
    if (d < -32) {
        return 0;
    }
    uint64_t m = mag32(v);
    int s = -d;
    uint64_t q = (m + ((uint64_t)1 << (s - 1))) >> s;
    return v < 0 ? (int32_t)(-(int64_t)q) : (int32_t)q;
}

/* ---- conversions -------------------------------------------------------- */

fx_t fx_from_int(int32_t i)
{
    return shift_round_sat(i, FX_FRAC_BITS);
}

int32_t fx_to_int(fx_t a)
{
    return shift_round_sat(a, -FX_FRAC_BITS);
}

/* Shifts are clamped to a range where every result is already decided, so
 * 16 - shift cannot overflow. */
static int clamp_shift(int shift)
{
    return shift < -64 ? -64 : (shift > 96 ? 96 : shift);
}

fx_t fx_from_q(int32_t v, int shift)
{
    return shift_round_sat(v, FX_FRAC_BITS - clamp_shift(shift));
}

int32_t fx_to_q(fx_t a, int shift)
{
    return shift_round_sat(a, clamp_shift(shift) - FX_FRAC_BITS);
}

/* ---- basic arithmetic --------------------------------------------------- */

/* External definitions of the inline functions of fx.h. */
extern inline fx_t fx_add(fx_t a, fx_t b);
extern inline fx_t fx_sub(fx_t a, fx_t b);
extern inline fx_t fx_neg(fx_t a);
extern inline fx_t fx_abs(fx_t a);
extern inline fx_t fx_mul(fx_t a, fx_t b);
extern inline fx_t fx_min(fx_t a, fx_t b);
extern inline fx_t fx_max(fx_t a, fx_t b);
extern inline fx_t fx_clamp(fx_t a, fx_t lo, fx_t hi);

/*
 * floor((u1 * 2^32 + u0) / v) for u1 < v (the quotient fits 32 bits), with
 * two 32-bit divisions of 16-bit digits (Knuth's algorithm D as in Hacker's
 * Delight, divlu): each digit estimate is at most two too large.
 */
static inline uint32_t divlu(uint32_t u1, uint32_t u0, uint32_t v)
{
    const uint32_t b = 65536u;
    int s = clz32(v);
    v <<= s;
    uint32_t vn1 = v >> 16;
    uint32_t vn0 = v & 0xFFFFu;
    uint32_t un32 = s == 0 ? u1 : (u1 << s) | (u0 >> (32 - s));
    uint32_t un10 = u0 << s;
    uint32_t un1 = un10 >> 16;
    uint32_t un0 = un10 & 0xFFFFu;

    uint32_t q1 = un32 / vn1;
    uint32_t rhat = un32 - q1 * vn1;
    for (int i = 0; i < 2 && rhat < b && (q1 >= b || q1 * vn0 > b * rhat + un1); i++) {
        q1--;
        rhat += vn1;
    }
    uint32_t un21 = un32 * b + un1 - q1 * v; /* exact modulo 2^32, and < v */
    uint32_t q0 = un21 / vn1;
    rhat = un21 - q0 * vn1;
    for (int i = 0; i < 2 && rhat < b && (q0 >= b || q0 * vn0 > b * rhat + un0); i++) {
        q0--;
        rhat += vn1;
    }
    return q1 * b + q0;
}

uint32_t fx_frac_q32(uint32_t n, uint32_t d)
{
    if (n >= d) {
        return UINT32_MAX;
    }
    return divlu(n, 0u, d);
}

fx_t fx_div(fx_t a, fx_t b)
{
    if (b == 0) {
        return a > 0 ? FX_MAX : (a < 0 ? FX_MIN : 0);
    }
    uint32_t ua = mag32(a);
    uint32_t ub = mag32(b);
    bool neg = (a < 0) != (b < 0);
    /* |a/b| >= 2^15: the result saturates (-2^15 itself is FX_MIN). */
    if ((ua >> 15) >= ub) {
        return neg ? FX_MIN : FX_MAX;
    }
    /* floor(2^17 |a| / |b|) < 2^32, then halve with rounding: half away from
     * zero. */
    uint32_t q2 = divlu(ua >> 15, ua << 17, ub);
    uint32_t q = (uint32_t)(((uint64_t)q2 + 1u) >> 1);
    if (neg) {
        return q >= 0x80000000u ? FX_MIN : -(fx_t)q;
    }
    return q > (uint32_t)INT32_MAX ? FX_MAX : (fx_t)q;
}

/* ---- square root -------------------------------------------------------- */

/*
 * Seeds of 1/sqrt(M) in Q1.31 for the 24 intervals M in [i/8, (i+1)/8),
 * i = 8..31, which cover M in [1, 4): 2 / (sqrt(lo) + sqrt(hi)), relative
 * error at most 2.9 %, so that after three Newton steps only the
 * fixed-point rounding (about 2^-30) remains.
 */
static const uint32_t rsqrt_seed[24] = {
    2084267632u, 1971349340u, 1875009246u, 1791548762u, 1718330757u, 1653417312u,
    1595348018u, 1542998564u, 1495487386u, 1452112166u, 1412305532u, 1375603442u,
    1341622182u, 1310041324u, 1280590906u, 1253041652u, 1227197411u, 1202889249u,
    1179970774u, 1158314413u, 1137808411u, 1118354393u, 1099865375u, 1082264121u,
};

/* One Newton step x <- x (3 - M x^2) / 2 for 1/sqrt(M), M = m / 2^30, x in Q1.31. */
static inline uint32_t rsqrt_newton(uint32_t m, uint32_t x)
{
    uint32_t x2 = (uint32_t)(((uint64_t)x * x) >> 31); /* Q.31 */
    uint32_t t = (uint32_t)(((uint64_t)m * x2) >> 31); /* Q.30, M x^2 */
    uint32_t u = 3221225472u - t;                      /* Q.30, 3 - M x^2 */
    return (uint32_t)(((uint64_t)x * u) >> 31);
}

/*
 * round(sqrt(n)) for n <= 2^63, exactly rounded. Normalises n, takes
 * 1/sqrt of the top 32 bits by three Newton steps (x <- x (3 - M x^2) / 2,
 * multiplications only), multiplies back, then fixes the last units with
 * exact 64-bit checks: round(sqrt(n)) = r iff r^2 - r < n <= r^2 + r. The
 * estimate is within 3 units of the result over the whole range (bit-exact
 * model of this code over 500 000 values, most of them above 2^62, where
 * the units are largest); the loops allow 6.
 */
static inline uint32_t isqrt64_round(uint64_t n)
{
    if (n == 0u) {
        return 0u;
    }
    int s = clz64(n) & ~1;
    uint32_t m = (uint32_t)((n << s) >> 32); /* M = m / 2^30 in [1, 4) */
    uint32_t x = rsqrt_seed[(m >> 27) - 8u];
    x = rsqrt_newton(m, rsqrt_newton(m, rsqrt_newton(m, x)));
    /* sqrt(M) in Q.61 is below 2^62: its top 32 bits, shifted by s/2, are
     * floor(sqrt(n)) to within a few units, and the exact checks settle it. */
    uint32_t r = (uint32_t)(((uint64_t)m * x) >> 30) >> (s / 2);
    /* d = n - r^2, exact: |d| < 2^36 for r within a few units of sqrt(n). */
    int64_t d = (int64_t)(n - (uint64_t)r * r);
    for (int i = 0; i < 6 && d > (int64_t)r; i++) { /* r^2 + r < n */
        d -= 2 * (int64_t)r + 1;
        r++;
    }
    for (int i = 0; i < 6 && d <= -(int64_t)r; i++) { /* r^2 - r >= n */
        r--;
        d += 2 * (int64_t)r + 1;
    }
    return r;
}

fx_t fx_sqrt(fx_t a)
{
    if (a <= 0) {
        return 0;
    }
    return (fx_t)isqrt64_round((uint64_t)a << FX_FRAC_BITS);
}

fx_t fx_hypot(fx_t a, fx_t b)
{
    uint64_t ua = mag32(a);
    uint64_t ub = mag32(b);
    return fx_hypot_sq(ua * ua + ub * ub); /* sum <= 2^63 */
}

fx_t fx_hypot_sq(uint64_t n)
{
    uint32_t r = isqrt64_round(n > ((uint64_t)1 << 63) ? (uint64_t)1 << 63 : n);
    return r > (uint32_t)INT32_MAX ? FX_MAX : (fx_t)r;
}

/* ---- reciprocal --------------------------------------------------------- */

/*
 * Linear seed 48/17 - 32/17 D (relative error <= 1/17), then three Newton
 * steps R <- R (2 - D R), written out.
 */
static inline uint32_t recip_newton(uint32_t d, uint32_t r)
{
    uint32_t p = (uint32_t)(((uint64_t)d * r) >> 32); /* D R, Q.30 */
    uint32_t e = 2147483648u - p;                     /* 2 - D R, Q.30 */
    return (uint32_t)(((uint64_t)r * e) >> 30);
}

uint32_t fx_recip_q30(uint32_t d)
{
    uint32_t r = 3031741621u - (uint32_t)(((uint64_t)2021161080u * d) >> 32);
    return recip_newton(d, recip_newton(d, recip_newton(d, r)));
}

/* ---- sine and cosine ---------------------------------------------------- */

#define Q46_ONE ((int64_t)1 << 46)
#define PIO2_Q46 ((int64_t)110534964875444)   /* pi/2 * 2^46 */
#define PI_Q46 ((int64_t)221069929750889)     /* pi * 2^46 */
#define TWO_PI_Q46 ((int64_t)442139859501778) /* 2 pi * 2^46 */
#define LN2_Q46 ((int64_t)48775896626292)     /* ln 2 * 2^46 */
#define TWO_OVER_PI_Q30 ((int64_t)683565276)  /* 2/pi * 2^30 */
#define INV_TWO_PI_Q30 ((int64_t)170891319)   /* 1/(2 pi) * 2^30 */
#define INV_LN2_Q30 ((int64_t)1549082005)     /* 1/ln 2 * 2^30 */
#define PI_Q29 ((int32_t)1686629713)          /* pi * 2^29 */
#define PIO2_Q29 ((int32_t)843314857)         /* pi/2 * 2^29 */

/*
 * |a| = k pi/2 + r with |r| <= pi/4 (plus a hair where the estimate of k
 * is off by one at a boundary); r in Q30, returns k mod 4. The product
 * k * (pi/2) is exact to 2^-47 per unit of k, so r is good to 2^-31 over
 * the whole Q16.16 range (|k| <= 21000).
 */
static uint32_t reduce_pio2(fx_t a, int32_t *r30)
{
    int64_t ua = (int64_t)mag32(a);
    int64_t k = (ua * TWO_OVER_PI_Q30 + (Q46_ONE >> 1)) >> 46;
    int64_t r46 = ua * ((int64_t)1 << 30) - k * PIO2_Q46;
    *r30 = (int32_t)((r46 + (1 << 15)) >> 16);
    return (uint32_t)k & 3u;
}

/* Near-minimax polynomials on [0, pi/4 + 0.002], coefficients Q30; the
 * errors quoted are those of the quantised coefficients in exact arithmetic. */
static int32_t sin_poly(int32_t r)
{
    int32_t s = mulhr(2 * r, 2 * r);
    int32_t p = -209323;
    p = 8946358 + mulhr(2 * p, 2 * s);
    p = -178956773 + mulhr(2 * p, 2 * s);
    p = 1073741819 + mulhr(2 * p, 2 * s);
    return mulhr(2 * r, 2 * p); /* |error| <= 2.5e-9 */
}

static int32_t cos_poly(int32_t r)
{
    int32_t s = mulhr(2 * r, 2 * r);
    int32_t p = 26196;
    p = -1491102 + mulhr(2 * p, 2 * s);
    p = 44739211 + mulhr(2 * p, 2 * s);
    p = -536870912 + mulhr(2 * p, 2 * s);
    return 1073741824 + mulhr(2 * p, 2 * s); /* |error| <= 3e-10 */
}

void fx_sincos_q30(fx_t a, int32_t *s, int32_t *c)
{
    int32_t r;
    uint32_t q = reduce_pio2(a, &r);
    int32_t ps = sin_poly(r);
    int32_t pc = cos_poly(r);
    int32_t sv;
    int32_t cv;
    switch (q) {
    case 0:
        sv = ps;
        cv = pc;
        break;
    case 1:
        sv = pc;
        cv = -ps;
        break;
    case 2:
        sv = -ps;
        cv = -pc;
        break;
    default:
        sv = -pc;
        cv = ps;
        break;
    }
    if (a < 0) {
        sv = -sv;
    }
    if (s != 0) {
        *s = sv;
    }
    if (c != 0) {
        *c = cv;
    }
}

void fx_sincos(fx_t a, fx_t *s, fx_t *c)
{
    int32_t sv;
    int32_t cv;
    fx_sincos_q30(a, &sv, &cv);
    if (s != 0) {
        *s = q30_to_fx(sv);
    }
    if (c != 0) {
        *c = q30_to_fx(cv);
    }
}

fx_t fx_sin(fx_t a)
{
    int32_t r;
    uint32_t q = reduce_pio2(a, &r);
    int32_t v = (q & 1u) != 0u ? cos_poly(r) : sin_poly(r);
    if ((q & 2u) != 0u) {
        v = -v;
    }
    if (a < 0) {
        v = -v;
    }
    return q30_to_fx(v);
}

fx_t fx_cos(fx_t a)
{
    int32_t r;
    uint32_t q = reduce_pio2(a, &r);
    int32_t v = (q & 1u) != 0u ? sin_poly(r) : cos_poly(r);
    if (q == 1u || q == 2u) {
        v = -v;
    }
    return q30_to_fx(v);
}

/* ---- arc tangent -------------------------------------------------------- */

/* atan(t) for t in [0, 1], Q30 in and out: t P(t^2), near-minimax degree 15. */
static int32_t atan_poly(int32_t t)
{
    int32_t s = mul30(t, t);
    int32_t p = -5072164;
    p = 26136442 + mul30(p, s);
    p = -63969906 + mul30(p, s);
    p = 106487483 + mul30(p, s);
    p = -150528011 + mul30(p, s);
    p = 214417832 + mul30(p, s);
    p = -357898596 + mul30(p, s);
    p = 1073741684 + mul30(p, s);
    return mul30(t, p); /* |error| <= 9e-8 */
}

fx_t fx_atan2(fx_t y, fx_t x)
{
    uint32_t ux = mag32(x);
    uint32_t uy = mag32(y);
    if (ux == 0u && uy == 0u) {
        return 0;
    }
    bool swap = uy > ux;
    uint32_t hi = swap ? uy : ux;
    uint32_t lo = swap ? ux : uy;
    int z = clz32(hi);
    hi <<= z;
    lo <<= z;
    /* t = lo / hi in Q30, through 1/hi. */
    int32_t t = (int32_t)(((uint64_t)lo * fx_recip_q30(hi)) >> 32);
    int32_t a = (atan_poly(t) + 1) >> 1; /* Q29, in [0, pi/4] */
    if (swap) {
        a = PIO2_Q29 - a;
    }
    if (x < 0) {
        a = PI_Q29 - a;
    }
    fx_t r = (fx_t)((a + (1 << 12)) >> 13);
    return y < 0 ? -r : r;
}

/* ---- exponential and sigmoid -------------------------------------------- */

#define EXP_SAT_FX ((fx_t)681392)   /* exp(a) >= 32768: saturate */
#define EXP_ZERO_FX ((fx_t)-772243) /* below: exp(a) < 2^-17, rounds to 0 */

/*
 * exp(a) = m * 2^(k - 30) with m = exp(r) in Q30, |r| <= ln2/2 + a hair.
 * Valid for the a the callers pass (|a| < 2^24). Near-minimax degree 6,
 * |error| <= 3e-9 relative.
 */
static uint32_t exp_parts(fx_t a, int32_t *k_out)
{
    int64_t k = ((int64_t)a * INV_LN2_Q30 + (Q46_ONE >> 1)) >> 46;
    int64_t r46 = (int64_t)a * ((int64_t)1 << 30) - k * LN2_Q46;
    int32_t r = (int32_t)((r46 + (1 << 15)) >> 16);
    int32_t r4 = 4 * r;
    int32_t p = 1499102;
    p = 8993245 + mulhr(p, r4);
    p = 44738511 + mulhr(p, r4);
    p = 178954211 + mulhr(p, r4);
    p = 536870935 + mulhr(p, r4);
    p = 1073741866 + mulhr(p, r4);
    p = 1073741824 + mulhr(p, r4);
    *k_out = (int32_t)k;
    return (uint32_t)p;
}

fx_t fx_exp(fx_t a)
{
    if (a >= EXP_SAT_FX) {
        return FX_MAX;
    }
    if (a < EXP_ZERO_FX) {
        return 0;
    }
    int32_t k;
    uint32_t m = exp_parts(a, &k); /* k in [-17, 15] */
    int sh = 14 - k;
    if (sh > 0) {
        return (fx_t)((m + (1u << (sh - 1))) >> sh);
    }
    return sat64((int64_t)((uint64_t)m << -sh));
}

#define SIG_ONE_FX                                                                                 \
    ((fx_t)-1100000) /* exp(a) < 2^-24 below: sigmoid(-a) is 1                                     \
                      */

fx_t fx_sigmoid(fx_t a)
{
    if (a == 0) {
        return FX_HALF;
    }
    fx_t z = a > 0 ? -a : a; /* -|a|; INT32_MIN stays */
    fx_t hi;                 /* sigmoid(|a|) */
    if (z < SIG_ONE_FX) {
        hi = FX_ONE;
    } else {
        int32_t k;
        uint32_t m = exp_parts(z, &k); /* k in [-24, 0] */
        /* e = exp(z) in Q31, then D = (1 + e) / 2 in Q32. */
        int sh = -k - 1;
        uint32_t e31 = sh < 0 ? m << 1 : (sh == 0 ? m : (m + (1u << (sh - 1))) >> sh);
        uint32_t r = fx_recip_q30(2147483648u + e31); /* 2 / (1 + e), Q30 */
        hi = (fx_t)((r + (1u << 14)) >> 15);
    }
    return a > 0 ? hi : FX_ONE - hi;
}

/* ---- angle wrapping ----------------------------------------------------- */

/* v >> n rounded toward -inf, for negative v too, without the implementation-
 * defined right shift of a negative value. */
static int64_t asr64(int64_t v, int n)
{
    return v >= 0 ? v >> n : ~(~v >> n);
}

fx_t fx_wrap_angle(fx_t a)
{
    if (a >= -FX_PI && a <= FX_PI) {
        return a; /* already inside [-pi, pi): FX_PI < pi */
    }
    int64_t k = asr64((int64_t)a * INV_TWO_PI_Q30 + (Q46_ONE >> 1), 46);
    int64_t r46 = (int64_t)a * ((int64_t)1 << 30) - k * TWO_PI_Q46;
    if (r46 >= PI_Q46) {
        r46 -= TWO_PI_Q46;
    } else if (r46 < -PI_Q46) {
        r46 += TWO_PI_Q46;
    }
    return (fx_t)asr64(r46 + ((int64_t)1 << 29), 30);
}
