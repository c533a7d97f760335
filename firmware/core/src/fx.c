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
#include <stddef.h>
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
    uint32_t y = x;
    if (y <= 0x0000FFFFu) {
        n += 16;
        y <<= 16;
    }
    if (y <= 0x00FFFFFFu) {
        n += 8;
        y <<= 8;
    }
    if (y <= 0x0FFFFFFFu) {
        n += 4;
        y <<= 4;
    }
    if (y <= 0x3FFFFFFFu) {
        n += 2;
        y <<= 2;
    }
    if (y <= 0x7FFFFFFFu) {
        n += 1;
    }
    return n;
#endif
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
extern inline fx_t fx_scale_q32(fx_t a, uint32_t k);

/*
 * floor((u1 * 2^32 + u0) / v) for u1 < v (the quotient fits 32 bits), with
 * two 32-bit divisions of 16-bit digits (Knuth's algorithm D as in Hacker's
 * Delight, divlu): each digit estimate is at most two too large.
 */
static inline uint32_t divlu(uint32_t u1, uint32_t u0, uint32_t d)
{
    const uint32_t b = 65536u;
    int s = clz32(d);
    uint32_t v = d << s;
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
 * Seeds of sqrt(y) for the 192 intervals y in [i 2^24, (i + 1) 2^24),
 * i = 64..255, which cover y in [2^30, 2^32): the mean of the square roots
 * of the two ends, rounded. Each seed is within 128 of sqrt(y), so one
 * Newton step lands on floor(sqrt(y)) or one above (the step's error is at
 * most 128^2 / 2^16 = 0.25).
 */
static const uint16_t sqrt_seed[192] = {
    32896u, 33150u, 33402u, 33652u, 33900u, 34147u, 34392u, 34635u, 34876u, 35116u, 35354u, 35590u,
    35825u, 36059u, 36290u, 36521u, 36750u, 36977u, 37204u, 37428u, 37652u, 37874u, 38095u, 38314u,
    38533u, 38750u, 38966u, 39180u, 39394u, 39606u, 39818u, 40028u, 40237u, 40445u, 40652u, 40857u,
    41062u, 41266u, 41469u, 41671u, 41871u, 42071u, 42270u, 42468u, 42665u, 42861u, 43057u, 43251u,
    43445u, 43637u, 43829u, 44020u, 44210u, 44399u, 44588u, 44776u, 44963u, 45149u, 45334u, 45519u,
    45703u, 45886u, 46069u, 46250u, 46431u, 46612u, 46791u, 46970u, 47148u, 47326u, 47503u, 47679u,
    47855u, 48030u, 48204u, 48378u, 48551u, 48723u, 48895u, 49067u, 49237u, 49407u, 49577u, 49746u,
    49914u, 50082u, 50249u, 50416u, 50582u, 50747u, 50912u, 51077u, 51241u, 51404u, 51567u, 51730u,
    51892u, 52053u, 52214u, 52374u, 52534u, 52694u, 52853u, 53011u, 53169u, 53327u, 53484u, 53640u,
    53797u, 53952u, 54107u, 54262u, 54417u, 54571u, 54724u, 54877u, 55030u, 55182u, 55334u, 55485u,
    55636u, 55787u, 55937u, 56087u, 56236u, 56385u, 56534u, 56682u, 56830u, 56977u, 57124u, 57271u,
    57417u, 57563u, 57709u, 57854u, 57999u, 58143u, 58287u, 58431u, 58574u, 58717u, 58860u, 59002u,
    59144u, 59286u, 59427u, 59568u, 59709u, 59849u, 59989u, 60129u, 60268u, 60407u, 60546u, 60684u,
    60822u, 60960u, 61098u, 61235u, 61372u, 61508u, 61644u, 61780u, 61916u, 62051u, 62186u, 62321u,
    62456u, 62590u, 62724u, 62857u, 62991u, 63124u, 63256u, 63389u, 63521u, 63653u, 63785u, 63916u,
    64047u, 64178u, 64308u, 64439u, 64569u, 64699u, 64828u, 64957u, 65086u, 65215u, 65344u, 65472u,
};

/* The largest n whose rounded square root fits in int32_t: round(sqrt(n))
 * <= 2^31 - 1 iff n < (2^31 - 1/2)^2 = 2^62 - 2^31 + 1/4. */
#define ISQRT_N_MAX (((uint64_t)1 << 62) - ((uint64_t)1 << 31))

/*
 * q = floor(sqrt(y)) for y in [2^30, 2^32), and *e = y - q^2 (0 <= e <= 2q):
 * a seed from the table, one Newton step q <- (q + y / q) / 2, which is
 * never below floor(sqrt(y)) and at most one above it (or 2^16 at the very
 * top, taken back to 2^16 - 1 so that q^2 fits), and one exact check.
 * Checked for every y.
 */
static inline uint32_t isqrt_top(uint32_t y, uint32_t *e_out)
{
    uint32_t q = sqrt_seed[(y >> 24) - 64u];
    q = (q + y / q) >> 1;
    q -= q >> 16; /* 2^16 -> 2^16 - 1 */
    uint32_t e = y - q * q;
    if (e > y) { /* wrapped: q^2 > y, one too high */
        q--;
        e += 2u * q + 1u;
    }
    *e_out = e;
    return q;
}

/*
 * round(sqrt(n)) for n <= ISQRT_N_MAX, exactly rounded, with two 32-bit
 * divisions.
 *
 * n < 2^32: y = n 4^h in [2^30, 2^32), f = floor(sqrt(y)) / 2^h =
 * floor(sqrt(n)), and round(sqrt(n)) = f + 1 iff n > f^2 + f (32 bits).
 *
 * n >= 2^32: nn = n 4^h is in [2^62, 2^64) with h >= 1 (n < 2^62), y is its
 * top word and q = floor(sqrt(y)) with y - q^2 = e. A Newton step from
 * q 2^16 on the whole of nn: nn - (q 2^16)^2 = e 2^32 + lo, so sqrt(nn) ~
 * r1 = q 2^16 + t with t = (e 2^15 + lo / 2^17) / q, one 32-bit division
 * (e 2^15 < 2^32). From below, the step overshoots by at most
 * (2^16)^2 / (2 q 2^16) <= 1; the floors take away less than 1 + 1/q. So
 * sqrt(nn) - 1 - 2^-15 < r1 <= sqrt(nn) + 1 (t <= 2^16, and 2^16 is taken
 * back to 2^16 - 1 so that r1 cannot wrap, which keeps the lower bound).
 * With h >= 1, r = floor(r1 / 2^h) is round(sqrt(n)) or one below it: the
 * upper bound gives r <= floor(sqrt(n) + 1/2), and since r1 and
 * (round(sqrt(n)) - 1) 2^h <= sqrt(nn) - 1 are integers, r1 is not below the
 * latter. One exact 64-bit check settles it: r is too low iff n > r^2 + r.
 * Checked against the previous square root (Newton steps on 1/sqrt) over
 * every n < 2^27, every n within 2^24 of 2^32 and 3e7 of ISQRT_N_MAX, 3e8
 * random n of every size and 1.5e9 n within 2 of r^2 and r^2 +- r.
 */
static inline uint32_t isqrt64_round(uint64_t n)
{
    uint32_t hi = (uint32_t)(n >> 32);
    uint32_t lo = (uint32_t)n;
    uint32_t e;
    if (hi == 0u) {
        if (lo == 0u) {
            return 0u;
        }
        int s = clz32(lo) & ~1;
        uint32_t f = isqrt_top(lo << s, &e) >> (s / 2);
        return lo > f * f + f ? f + 1u : f; /* f^2 + f < 2^32 */
    }
    int s = clz32(hi) & ~1; /* 2..30 */
    uint32_t q = isqrt_top((hi << s) | (lo >> (32 - s)), &e);
    uint32_t t = ((e << 15) + ((lo << s) >> 17)) / q;
    t -= t >> 16; /* 2^16 -> 2^16 - 1 */
    uint32_t r = ((q << 16) + t) >> (s / 2);
    int64_t d = (int64_t)(n - (uint64_t)r * r); /* |d| < 2^33 */
    return d > (int64_t)r ? r + 1u : r;
}

fx_t fx_sqrt(fx_t a)
{
    if (a <= 0) {
        return 0;
    }
    return (fx_t)isqrt64_round((uint64_t)a << FX_FRAC_BITS); /* < 2^47 */
}

fx_t fx_hypot(fx_t a, fx_t b)
{
    /* a^2 + b^2 <= 2^63: each square is a non-negative int64_t, the sum is
     * exact in uint64_t. */
    return fx_hypot_sq((uint64_t)((int64_t)a * a) + (uint64_t)((int64_t)b * b));
}

fx_t fx_hypot_sq(uint64_t n)
{
    if (n > ISQRT_N_MAX) {
        return FX_MAX; /* round(sqrt(n)) >= 2^31 */
    }
    return (fx_t)isqrt64_round(n);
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
 *
 * r = round(r46 / 2^16) for r46 = |a| 2^30 - k PIO2_Q46 is formed in 32
 * bits: with PIO2_Q46 = H 2^16 + L, r = |a| 2^14 - k H + floor((2^15 - k L)
 * / 2^16) exactly (k L < 2^27). The first two terms wrap modulo 2^32, but r
 * itself fits in int32_t, so the wrapped sum is r.
 */
#define PIO2_Q46_HI ((uint32_t)(PIO2_Q46 >> 16))   /* 1686629713 */
#define PIO2_Q46_LO ((int32_t)(PIO2_Q46 & 0xFFFF)) /* 4276 */
static uint32_t reduce_pio2(fx_t a, int32_t *r30)
{
    uint32_t ua = mag32(a);
    int32_t k = (int32_t)(((int64_t)ua * TWO_OVER_PI_Q30 + (Q46_ONE >> 1)) >> 46);
    uint32_t r =
        (ua << 14) - (uint32_t)k * PIO2_Q46_HI + (uint32_t)((32768 - k * PIO2_Q46_LO) >> 16);
    *r30 = (int32_t)r;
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
    if (s != NULL) {
        *s = sv;
    }
    if (c != NULL) {
        *c = cv;
    }
}

void fx_sincos(fx_t a, fx_t *s, fx_t *c)
{
    int32_t sv;
    int32_t cv;
    fx_sincos_q30(a, &sv, &cv);
    if (s != NULL) {
        *s = q30_to_fx(sv);
    }
    if (c != NULL) {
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
 *
 * r = round(r46 / 2^16) for r46 = a 2^30 - k LN2_Q46 is formed in 32 bits
 * as in reduce_pio2: with LN2_Q46 = H 2^16 + L, r = a 2^14 - k H +
 * floor((2^15 - k L) / 2^16) exactly (|k| <= 370, so |k L| < 2^25); the
 * first two terms wrap modulo 2^32 and r fits in int32_t.
 */
#define LN2_Q46_HI ((uint32_t)(LN2_Q46 >> 16))   /* 744261117 */
#define LN2_Q46_LO ((int32_t)(LN2_Q46 & 0xFFFF)) /* 62580 */
static inline uint32_t exp_parts(fx_t a, int32_t *k_out)
{
    int32_t k = (int32_t)(((int64_t)a * INV_LN2_Q30 + (Q46_ONE >> 1)) >> 46);
    uint32_t rw = (uint32_t)a * 16384u - (uint32_t)k * LN2_Q46_HI +
                  (uint32_t)((32768 - k * LN2_Q46_LO) >> 16);
    int32_t r4 = (int32_t)(rw * 4u); /* 4 r: |r| < 2^29 */
    int32_t p = 1499102;
    p = 8993245 + mulhr(p, r4);
    p = 44738511 + mulhr(p, r4);
    p = 178954211 + mulhr(p, r4);
    p = 536870935 + mulhr(p, r4);
    p = 1073741866 + mulhr(p, r4);
    p = 1073741824 + mulhr(p, r4);
    *k_out = k;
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
    } else {
        /* already in [-pi, pi) */
    }
    return (fx_t)asr64(r46 + ((int64_t)1 << 29), 30);
}
