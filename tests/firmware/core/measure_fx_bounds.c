/*
 * Measures the error of every fx function against libm in double precision
 * over its whole Q16.16 input range: a stride sweep over all 2^32 inputs, a
 * dense sweep around zero, pseudo-random inputs and the edge values. Prints
 * one line per function with the worst error in LSB (2^-16) and where it
 * occurs. The bounds written in fx.h come from this program:
 *
 *   make measure-fx-bounds            (FX_BOUNDS_STRIDE=... for a finer sweep)
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "fx.h"

#define LSB (1.0 / 65536.0)

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

static uint32_t rng(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (uint32_t)(rng_state >> 16);
}

static double d(fx_t a)
{
    return (double)a * LSB;
}

/* Saturating the reference to the Q16.16 range: a result that the type
 * cannot hold is measured against the nearest representable value. */
static double sat(double v)
{
    double hi = (double)INT32_MAX * LSB;
    double lo = (double)INT32_MIN * LSB;
    return v > hi ? hi : (v < lo ? lo : v);
}

typedef struct {
    const char *name;
    double worst;    /* LSB */
    double worst_rel; /* relative, |ref| > 1 */
    double excess_rel; /* max (|err| - 0.5 LSB) / |ref|, for exp */
    int32_t at_a;
    int32_t at_b;
    uint64_t n;
} stat_t;

static void record(stat_t *s, double got, double ref, int32_t a, int32_t b)
{
    double e = fabs(got - ref) / LSB;
    s->n++;
    if (e > s->worst) {
        s->worst = e;
        s->at_a = a;
        s->at_b = b;
    }
    if (ref != 0.0) {
        double r = fabs(got - ref) / fabs(ref);
        if (r > s->worst_rel && fabs(ref) > 1.0) {
            s->worst_rel = r;
        }
        double x = (fabs(got - ref) - 0.5 * LSB) / fabs(ref);
        if (x > s->excess_rel) {
            s->excess_rel = x;
        }
    }
}

static void print(const stat_t *s)
{
    printf("%-10s points=%-10llu max_err=%.5f LSB (%.3e) at a=%ld b=%ld", s->name,
           (unsigned long long)s->n, s->worst, s->worst * LSB, (long)s->at_a, (long)s->at_b);
    if (s->worst_rel > 0.0) {
        printf(" max_rel(|ref|>1)=%.3e", s->worst_rel);
    }
    if (s->excess_rel > 0.0) {
        printf(" (|err|-0.5LSB)/|ref|<=%.3e", s->excess_rel);
    }
    printf("\n");
}

typedef void (*unary_check)(stat_t *s, int32_t a);

static void c_sqrt(stat_t *s, int32_t a)
{
    record(s, d(fx_sqrt(a)), a <= 0 ? 0.0 : sqrt(d(a)), a, 0);
}
static void c_sin(stat_t *s, int32_t a)
{
    record(s, d(fx_sin(a)), sin(d(a)), a, 0);
}
static void c_cos(stat_t *s, int32_t a)
{
    record(s, d(fx_cos(a)), cos(d(a)), a, 0);
}
static void c_sincos(stat_t *s, int32_t a)
{
    fx_t sv;
    fx_t cv;
    fx_sincos(a, &sv, &cv);
    record(s, d(sv), sin(d(a)), a, 0);
    record(s, d(cv), cos(d(a)), a, 1);
}
static void c_exp(stat_t *s, int32_t a)
{
    record(s, d(fx_exp(a)), sat(exp(d(a))), a, 0);
}
static void c_exp_le0(stat_t *s, int32_t a)
{
    if (a <= 0) {
        record(s, d(fx_exp(a)), exp(d(a)), a, 0);
    }
}
static void c_sigmoid(stat_t *s, int32_t a)
{
    record(s, d(fx_sigmoid(a)), 1.0 / (1.0 + exp(-d(a))), a, 0);
}
static void c_wrap(stat_t *s, int32_t a)
{
    double x = d(a);
    double r = x - 2.0 * M_PI * floor((x + M_PI) / (2.0 * M_PI));
    record(s, d(fx_wrap_angle(a)), r, a, 0);
}
/* Conversions are exact: errors are measured in units of the result. */
static void c_to_int(stat_t *s, int32_t a)
{
    record(s, (double)fx_to_int(a) * LSB, round(d(a)) * LSB, a, 0);
}
static void c_from_int(stat_t *s, int32_t a)
{
    double ref = (double)a * 65536.0;
    ref = ref > INT32_MAX ? INT32_MAX : (ref < INT32_MIN ? INT32_MIN : ref);
    record(s, (double)fx_from_int(a) * LSB, ref * LSB, a, 0);
}
static void c_q(stat_t *s, int32_t a)
{
    /* One of the shifts -2, 1, ..., 34 per input, in rotation. */
    static int turn;
    turn = (turn + 1) % 13;
    {
        int sh = -2 + 3 * turn;
        double ref = round(ldexp((double)a, 16 - sh));
        ref = ref > INT32_MAX ? INT32_MAX : (ref < INT32_MIN ? INT32_MIN : ref);
        record(s, (double)fx_from_q(a, sh) * LSB, ref * LSB, a, sh);
        ref = round(ldexp((double)a, sh - 16));
        ref = ref > INT32_MAX ? INT32_MAX : (ref < INT32_MIN ? INT32_MIN : ref);
        record(s, (double)fx_to_q(a, sh) * LSB, ref * LSB, a, 100 + sh);
    }
}

static void sweep_unary(stat_t *s, unary_check f, uint32_t stride)
{
    static const int32_t edges[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, INT32_MAX - 1, INT32_MAX,
                                    FX_PI, -FX_PI, FX_HALF_PI, -FX_HALF_PI, FX_TWO_PI, -FX_TWO_PI,
                                    681391, 681392, -772243, -772244};
    for (size_t i = 0; i < sizeof edges / sizeof edges[0]; i++) {
        f(s, edges[i]);
    }
    for (uint64_t u = 0; u <= 0xFFFFFFFFull; u += stride) {
        f(s, (int32_t)(uint32_t)u);
    }
    for (int32_t a = -(1 << 21); a <= (1 << 21); a++) {
        f(s, a);
    }
    for (int i = 0; i < 2000000; i++) {
        f(s, (int32_t)rng());
        f(s, (int32_t)rng() >> (rng() & 31u));
    }
}

typedef void (*binary_check)(stat_t *s, int32_t a, int32_t b);

static void b_mul(stat_t *s, int32_t a, int32_t b)
{
    record(s, d(fx_mul(a, b)), sat(d(a) * d(b)), a, b);
}
static void b_div(stat_t *s, int32_t a, int32_t b)
{
    double ref = b == 0 ? (a > 0 ? 1e300 : (a < 0 ? -1e300 : 0.0)) : d(a) / d(b);
    record(s, d(fx_div(a, b)), sat(ref), a, b);
}
static void b_hypot(stat_t *s, int32_t a, int32_t b)
{
    record(s, d(fx_hypot(a, b)), sat(hypot(d(a), d(b))), a, b);
}
static void b_atan2(stat_t *s, int32_t a, int32_t b)
{
    record(s, d(fx_atan2(a, b)), (a == 0 && b == 0) ? 0.0 : atan2(d(a), d(b)), a, b);
}
static void b_add(stat_t *s, int32_t a, int32_t b)
{
    record(s, d(fx_add(a, b)), sat(d(a) + d(b)), a, b);
    record(s, d(fx_sub(a, b)), sat(d(a) - d(b)), a, b);
}

static int32_t rand_scaled(void)
{
    return (int32_t)rng() >> (rng() & 31u);
}

static void sweep_binary(stat_t *s, binary_check f)
{
    static const int32_t edges[] = {INT32_MIN, INT32_MIN + 1, -65536, -1, 0, 1, 65536, INT32_MAX - 1,
                                    INT32_MAX};
    size_t ne = sizeof edges / sizeof edges[0];
    for (size_t i = 0; i < ne; i++) {
        for (size_t j = 0; j < ne; j++) {
            f(s, edges[i], edges[j]);
        }
    }
    for (int i = 0; i < 4000000; i++) {
        f(s, (int32_t)rng(), (int32_t)rng());
        f(s, rand_scaled(), rand_scaled());
    }
    for (int32_t a = -512; a <= 512; a++) {
        for (int32_t b = -512; b <= 512; b++) {
            f(s, a, b);
        }
    }
}

int main(int argc, char **argv)
{
    uint32_t stride = argc > 1 ? (uint32_t)strtoul(argv[1], 0, 0) : 251u;
    struct {
        const char *name;
        unary_check f;
    } un[] = {{"sqrt", c_sqrt},     {"sin", c_sin},         {"cos", c_cos},
              {"sincos", c_sincos}, {"exp", c_exp},         {"exp(a<=0)", c_exp_le0},
              {"sigmoid", c_sigmoid}, {"wrap_angle", c_wrap}, {"to_int", c_to_int},
              {"from_int", c_from_int}, {"from_q/to_q", c_q}};
    struct {
        const char *name;
        binary_check f;
    } bi[] = {{"add/sub", b_add}, {"mul", b_mul}, {"div", b_div}, {"hypot", b_hypot},
              {"atan2", b_atan2}};
    printf("stride %lu over the int32 range, plus dense |a| <= 2^21 and random\n",
           (unsigned long)stride);
    for (size_t i = 0; i < sizeof un / sizeof un[0]; i++) {
        stat_t s = {un[i].name, 0.0, 0.0, 0.0, 0, 0, 0};
        sweep_unary(&s, un[i].f, stride);
        print(&s);
        fflush(stdout);
    }
    for (size_t i = 0; i < sizeof bi / sizeof bi[0]; i++) {
        stat_t s = {bi[i].name, 0.0, 0.0, 0.0, 0, 0, 0};
        sweep_binary(&s, bi[i].f);
        print(&s);
        fflush(stdout);
    }
    return 0;
}
