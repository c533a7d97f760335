/*
 * Unity tests of the Q16.16 library (fx.h): saturation at the extremes,
 * INT32_MIN and overflow paths, divide-by-zero guards, and every function's
 * error bound (the FX_ERR_* constants of fx.h) against libm in double
 * precision over edges, a stride sweep of all 2^32 inputs and random inputs.
 * The point counts are moderate so the same suite runs on the emulated
 * Cortex-M4, where the double reference is soft-float; the dense
 * measurement is `make measure-fx-bounds`.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "fx.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

#define LSB (1.0 / 65536.0)
#define PI_D 3.14159265358979323846
#define STRIDE_POINTS 12000u /* stride sweep over the 2^32 inputs */
#define RANDOM_POINTS 6000
#define PAIR_POINTS 12000

static uint32_t rng_state = 12345u;

static uint32_t rng(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

/* Random value with a random magnitude (so small inputs are common too). */
static int32_t rng_scaled(void)
{
    return (int32_t)rng() >> (rng() & 31u);
}

static double d(fx_t a)
{
    return (double)a * LSB;
}

static double sat(double v)
{
    double hi = (double)INT32_MAX * LSB;
    double lo = (double)INT32_MIN * LSB;
    return v > hi ? hi : (v < lo ? lo : v);
}

typedef struct {
    double worst; /* LSB */
    int32_t a;
    int32_t b;
} worst_t;

static void note(worst_t *w, fx_t got, double ref, int32_t a, int32_t b)
{
    double e = fabs(d(got) - ref) / LSB;
    if (e > w->worst) {
        w->worst = e;
        w->a = a;
        w->b = b;
    }
}

static void assert_bound(const worst_t *w, int bound_mlsb, const char *what)
{
    char msg[128];
    snprintf(msg, sizeof msg, "%s: %.5f LSB at a=%ld b=%ld", what, w->worst, (long)w->a,
             (long)w->b);
    TEST_ASSERT_LESS_OR_EQUAL_DOUBLE_MESSAGE((double)bound_mlsb / 1000.0 + 1e-9, w->worst, msg);
}

static const int32_t edges[] = {
    INT32_MIN, INT32_MIN + 1, -FX_TWO_PI, -FX_PI, -FX_HALF_PI, -FX_ONE,       -FX_HALF, -1, 0, 1,
    FX_HALF,   FX_ONE,        FX_HALF_PI, FX_PI,  FX_TWO_PI,   INT32_MAX - 1, INT32_MAX};
#define NEDGES ((int)(sizeof edges / sizeof edges[0]))

/* Calls f on the edges, the stride sweep and random points. */
typedef void (*visit_fn)(worst_t *w, int32_t a);

static void sweep(worst_t *w, visit_fn f)
{
    for (int i = 0; i < NEDGES; i++) {
        f(w, edges[i]);
    }
    uint32_t step = 0xFFFFFFFFu / STRIDE_POINTS;
    for (uint32_t i = 0; i < STRIDE_POINTS; i++) {
        f(w, (int32_t)(0x80000000u + i * step));
    }
    for (int i = 0; i < RANDOM_POINTS; i++) {
        f(w, rng_scaled());
    }
}

/* ---- conversions and basic arithmetic ------------------------------------ */

static void test_conversions_saturate_and_round(void)
{
    TEST_ASSERT_EQUAL_INT32(FX_ONE * 7, fx_from_int(7));
    TEST_ASSERT_EQUAL_INT32(-FX_ONE * 32768, fx_from_int(-32768));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_from_int(32768));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_from_int(-32769));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_from_int(INT32_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_from_int(INT32_MIN));

    TEST_ASSERT_EQUAL_INT32(3, fx_to_int(FX(2.5)));
    TEST_ASSERT_EQUAL_INT32(-3, fx_to_int(FX(-2.5)));
    TEST_ASSERT_EQUAL_INT32(2, fx_to_int(FX(2.4999)));
    TEST_ASSERT_EQUAL_INT32(32768, fx_to_int(FX_MAX));
    TEST_ASSERT_EQUAL_INT32(-32768, fx_to_int(FX_MIN));
    TEST_ASSERT_EQUAL_INT32(0, fx_to_int(-FX_HALF + 1));

    /* Q31 and Q8 inputs. */
    TEST_ASSERT_EQUAL_INT32(FX_HALF, fx_from_q(1 << 30, 31));
    TEST_ASSERT_EQUAL_INT32(-FX_ONE, fx_from_q(INT32_MIN, 31));
    TEST_ASSERT_EQUAL_INT32(FX(1.5), fx_from_q(384, 8));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_from_q(INT32_MAX, 0));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_from_q(INT32_MIN, 15));
    TEST_ASSERT_EQUAL_INT32(1, fx_from_q(1, 16));
    TEST_ASSERT_EQUAL_INT32(1, fx_from_q(1, 17)); /* 0.5 LSB rounds away from zero */
    TEST_ASSERT_EQUAL_INT32(-1, fx_from_q(-1, 17));
    TEST_ASSERT_EQUAL_INT32(0, fx_from_q(1, 18));
    TEST_ASSERT_EQUAL_INT32(-1, fx_from_q(INT32_MIN, 48)); /* -0.5 LSB */
    TEST_ASSERT_EQUAL_INT32(0, fx_from_q(INT32_MIN, 49));
    TEST_ASSERT_EQUAL_INT32(0, fx_from_q(INT32_MAX, 1000));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_from_q(1, -1000));
    TEST_ASSERT_EQUAL_INT32(0, fx_from_q(0, -1000));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_from_q(-1, INT32_MIN));

    TEST_ASSERT_EQUAL_INT32(1 << 30, fx_to_q(FX_HALF, 31));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, fx_to_q(FX_ONE, 31));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, fx_to_q(-FX_ONE, 31));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, fx_to_q(FX_MIN, 17));
    TEST_ASSERT_EQUAL_INT32(384, fx_to_q(FX(1.5), 8));
    TEST_ASSERT_EQUAL_INT32(-2, fx_to_q(FX(-1.5), 0));
    TEST_ASSERT_EQUAL_INT32(0, fx_to_q(FX_MAX, -17));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, fx_to_q(1, INT32_MAX));

    /* Round trips are exact. */
    for (int i = 0; i < 2000; i++) {
        int32_t a = rng_scaled();
        TEST_ASSERT_EQUAL_INT32(a >> 8, fx_from_q(fx_to_q(a >> 8, 24), 24));
        TEST_ASSERT_EQUAL_INT32(a, fx_from_q(a, 16));
        TEST_ASSERT_EQUAL_INT32(a, fx_to_q(a, 16));
    }
}

static void test_add_sub_neg_abs_saturate(void)
{
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_add(FX_MAX, 1));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_add(FX_MAX, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_add(FX_MIN, -1));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_add(FX_MIN, FX_MIN));
    TEST_ASSERT_EQUAL_INT32(-1, fx_add(FX_MIN, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_sub(FX_MAX, -1));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_sub(0, FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_sub(FX_MIN, 1));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_sub(FX_MIN + 5, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_neg(FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX_MIN + 1, fx_neg(FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_abs(FX_MIN));
    TEST_ASSERT_EQUAL_INT32(5, fx_abs(-5));
    TEST_ASSERT_EQUAL_INT32(FX(-2.0), fx_min(FX(-2.0), FX(3.0)));
    TEST_ASSERT_EQUAL_INT32(FX(3.0), fx_max(FX(-2.0), FX(3.0)));
    TEST_ASSERT_EQUAL_INT32(FX(1.0), fx_clamp(FX(5.0), FX(-1.0), FX(1.0)));
    TEST_ASSERT_EQUAL_INT32(FX(-1.0), fx_clamp(FX_MIN, FX(-1.0), FX(1.0)));
    TEST_ASSERT_EQUAL_INT32(FX(0.25), fx_clamp(FX(0.25), FX(-1.0), FX(1.0)));
    TEST_ASSERT_EQUAL_INT32(FX(2.0), fx_clamp(FX(0.0), FX(2.0), FX(1.0))); /* lo wins */

    for (int i = 0; i < PAIR_POINTS; i++) {
        int32_t a = (int32_t)rng();
        int32_t b = (int32_t)rng();
        TEST_ASSERT_EQUAL_DOUBLE(sat(d(a) + d(b)), d(fx_add(a, b)));
        TEST_ASSERT_EQUAL_DOUBLE(sat(d(a) - d(b)), d(fx_sub(a, b)));
    }
}

static void test_mul_saturates_and_rounds(void)
{
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_mul(FX_MAX, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_mul(FX_MIN, FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_mul(FX_MIN, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_mul(FX_MIN, -FX_ONE)); /* +32768 does not fit */
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_mul(FX_MIN, FX_ONE));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_mul(FX(200.0), FX(200.0)));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_mul(FX(-200.0), FX(200.0)));
    TEST_ASSERT_EQUAL_INT32(FX(6.0), fx_mul(FX(2.0), FX(3.0)));
    TEST_ASSERT_EQUAL_INT32(FX(-0.25), fx_mul(FX(0.5), FX(-0.5)));
    TEST_ASSERT_EQUAL_INT32(1, fx_mul(1, FX_HALF)); /* 0.5 LSB: ties toward +inf */
    TEST_ASSERT_EQUAL_INT32(0, fx_mul(-1, FX_HALF));
    TEST_ASSERT_EQUAL_INT32(0, fx_mul(1, FX_HALF - 1));

    worst_t w = {0};
    for (int i = 0; i < NEDGES; i++) {
        for (int j = 0; j < NEDGES; j++) {
            note(&w, fx_mul(edges[i], edges[j]), sat(d(edges[i]) * d(edges[j])), edges[i],
                 edges[j]);
        }
    }
    for (int i = 0; i < PAIR_POINTS; i++) {
        int32_t a = rng_scaled();
        int32_t b = rng_scaled();
        note(&w, fx_mul(a, b), sat(d(a) * d(b)), a, b);
    }
    assert_bound(&w, FX_ERR_MUL_MLSB, "mul");
}

static void test_div_guards_zero_and_saturates(void)
{
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_div(FX_ONE, 0));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_div(1, 0));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_div(-1, 0));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_div(FX_MIN, 0));
    TEST_ASSERT_EQUAL_INT32(0, fx_div(0, 0));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_div(FX_MIN, -FX_ONE));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_div(FX_MIN, FX_ONE));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_div(FX_MIN, -1));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, fx_div(FX_MAX, -1));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_div(FX_MAX, 1));
    TEST_ASSERT_EQUAL_INT32(FX_ONE, fx_div(FX_MIN, FX_MIN));
    TEST_ASSERT_EQUAL_INT32(0, fx_div(1, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX(-2.5), fx_div(FX(5.0), FX(-2.0)));
    TEST_ASSERT_EQUAL_INT32(FX(1.0 / 3.0), fx_div(FX_ONE, FX(3.0)));
    TEST_ASSERT_EQUAL_INT32(1, fx_div(1, 2 * FX_ONE)); /* 0.5 LSB: away from zero */
    TEST_ASSERT_EQUAL_INT32(-1, fx_div(-1, 2 * FX_ONE));

    worst_t w = {0};
    for (int i = 0; i < NEDGES; i++) {
        for (int j = 0; j < NEDGES; j++) {
            if (edges[j] != 0) {
                note(&w, fx_div(edges[i], edges[j]), sat(d(edges[i]) / d(edges[j])), edges[i],
                     edges[j]);
            }
        }
    }
    for (int i = 0; i < PAIR_POINTS; i++) {
        int32_t a = rng_scaled();
        int32_t b = rng_scaled();
        if (b != 0) {
            note(&w, fx_div(a, b), sat(d(a) / d(b)), a, b);
        }
    }
    assert_bound(&w, FX_ERR_DIV_MLSB, "div");
}

/* ---- sqrt and hypot ------------------------------------------------------ */

static void v_sqrt(worst_t *w, int32_t a)
{
    note(w, fx_sqrt(a), a <= 0 ? 0.0 : sqrt(d(a)), a, 0);
}

static void test_sqrt(void)
{
    TEST_ASSERT_EQUAL_INT32(0, fx_sqrt(FX_MIN));
    TEST_ASSERT_EQUAL_INT32(0, fx_sqrt(-1));
    TEST_ASSERT_EQUAL_INT32(0, fx_sqrt(0));
    TEST_ASSERT_EQUAL_INT32(FX(2.0), fx_sqrt(FX(4.0)));
    TEST_ASSERT_EQUAL_INT32(FX(0.5), fx_sqrt(FX(0.25)));
    TEST_ASSERT_EQUAL_INT32(FX(181.0), fx_sqrt(FX(32761.0)));
    TEST_ASSERT_EQUAL_INT32(256, fx_sqrt(1));           /* sqrt(2^-16) = 2^-8 */
    TEST_ASSERT_EQUAL_INT32(11863283, fx_sqrt(FX_MAX)); /* 181.01933598... * 2^16 */
    worst_t w = {0};
    sweep(&w, v_sqrt);
    assert_bound(&w, FX_ERR_SQRT_MLSB, "sqrt");
    /* Monotonic over a dense run. */
    fx_t prev = 0;
    for (int32_t a = 0; a < 200000; a += 7) {
        fx_t r = fx_sqrt(a);
        TEST_ASSERT_TRUE(r >= prev);
        prev = r;
    }
}

static void test_hypot_no_overflow(void)
{
    TEST_ASSERT_EQUAL_INT32(FX(5.0), fx_hypot(FX(3.0), FX(-4.0)));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_hypot(FX_MAX, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_hypot(FX_MIN, FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_hypot(FX_MIN, 0)); /* 32768 does not fit */
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_hypot(FX_MAX, 0));
    TEST_ASSERT_EQUAL_INT32(FX_MAX - 1, fx_hypot(0, FX_MAX - 1));
    TEST_ASSERT_EQUAL_INT32(0, fx_hypot(0, 0));
    TEST_ASSERT_EQUAL_INT32(1, fx_hypot(1, 1));                               /* 1.414 LSB */
    TEST_ASSERT_EQUAL_INT32(FX(20000.0), fx_hypot(FX(12000.0), FX(16000.0))); /* 2^60 squares */
    worst_t w = {0};
    for (int i = 0; i < NEDGES; i++) {
        for (int j = 0; j < NEDGES; j++) {
            note(&w, fx_hypot(edges[i], edges[j]), sat(hypot(d(edges[i]), d(edges[j]))), edges[i],
                 edges[j]);
        }
    }
    for (int i = 0; i < PAIR_POINTS; i++) {
        int32_t a = rng_scaled();
        int32_t b = (i & 1) != 0 ? rng_scaled() : (int32_t)rng();
        note(&w, fx_hypot(a, b), sat(hypot(d(a), d(b))), a, b);
    }
    assert_bound(&w, FX_ERR_HYPOT_MLSB, "hypot");
}

/* ---- trigonometry -------------------------------------------------------- */

static void v_sin(worst_t *w, int32_t a)
{
    fx_t s = fx_sin(a);
    TEST_ASSERT_TRUE(s >= -FX_ONE && s <= FX_ONE);
    note(w, s, sin(d(a)), a, 0);
}

static void v_cos(worst_t *w, int32_t a)
{
    fx_t c = fx_cos(a);
    TEST_ASSERT_TRUE(c >= -FX_ONE && c <= FX_ONE);
    note(w, c, cos(d(a)), a, 1);
}

static void v_sincos(worst_t *w, int32_t a)
{
    fx_t s;
    fx_t c;
    fx_sincos(a, &s, &c);
    TEST_ASSERT_EQUAL_INT32(fx_sin(a), s);
    TEST_ASSERT_EQUAL_INT32(fx_cos(a), c);
    int32_t s30;
    int32_t c30;
    fx_sincos_q30(a, &s30, &c30);
    /* Q30 results: FX_ERR_SINCOS_Q30_PPB, expressed here in LSB. */
    double e = fmax(fabs((double)s30 / 1073741824.0 - sin(d(a))),
                    fabs((double)c30 / 1073741824.0 - cos(d(a))));
    if (e / LSB > w->worst) {
        w->worst = e / LSB;
        w->a = a;
    }
}

static void test_sin_cos(void)
{
    TEST_ASSERT_EQUAL_INT32(0, fx_sin(0));
    TEST_ASSERT_EQUAL_INT32(FX_ONE, fx_cos(0));
    TEST_ASSERT_EQUAL_INT32(FX_ONE, fx_sin(FX_HALF_PI));
    TEST_ASSERT_EQUAL_INT32(-FX_ONE, fx_cos(FX_PI));
    TEST_ASSERT_EQUAL_INT32(fx_sin(FX(1.0)), -fx_sin(FX(-1.0)));
    TEST_ASSERT_EQUAL_INT32(fx_cos(FX(1.0)), fx_cos(FX(-1.0)));
    fx_t s;
    fx_sincos(FX_MIN, &s, NULL); /* either pointer may be NULL */
    TEST_ASSERT_EQUAL_INT32(fx_sin(FX_MIN), s);
    fx_sincos(FX_MAX, NULL, &s);
    TEST_ASSERT_EQUAL_INT32(fx_cos(FX_MAX), s);

    worst_t ws = {0};
    worst_t wc = {0};
    worst_t wq = {0};
    sweep(&ws, v_sin);
    sweep(&wc, v_cos);
    sweep(&wq, v_sincos);
    assert_bound(&ws, FX_ERR_SIN_MLSB, "sin");
    assert_bound(&wc, FX_ERR_SIN_MLSB, "cos");
    TEST_ASSERT_LESS_OR_EQUAL_DOUBLE_MESSAGE((double)FX_ERR_SINCOS_Q30_PPB * 1e-9 / LSB, wq.worst,
                                             "sincos_q30");
}

static void test_atan2(void)
{
    TEST_ASSERT_EQUAL_INT32(0, fx_atan2(0, 0));
    TEST_ASSERT_EQUAL_INT32(0, fx_atan2(0, FX_ONE));
    TEST_ASSERT_EQUAL_INT32(FX_PI, fx_atan2(0, -FX_ONE));
    TEST_ASSERT_EQUAL_INT32(FX_PI, fx_atan2(0, FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX_HALF_PI, fx_atan2(FX_ONE, 0));
    TEST_ASSERT_EQUAL_INT32(-FX_HALF_PI, fx_atan2(FX_MIN, 0));
    TEST_ASSERT_EQUAL_INT32(FX(-2.35619449019234492), fx_atan2(FX_MIN, FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX(0.78539816339744831), fx_atan2(FX_MAX, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX(0.78539816339744831), fx_atan2(1, 1));
    TEST_ASSERT_EQUAL_INT32(-FX_PI, fx_atan2(-1, FX_MIN)); /* just below -pi rounds to -FX_PI */

    worst_t w = {0};
    for (int i = 0; i < NEDGES; i++) {
        for (int j = 0; j < NEDGES; j++) {
            int32_t y = edges[i];
            int32_t x = edges[j];
            note(&w, fx_atan2(y, x), (x == 0 && y == 0) ? 0.0 : atan2(d(y), d(x)), y, x);
        }
    }
    for (int i = 0; i < PAIR_POINTS; i++) {
        int32_t y = (i & 1) != 0 ? rng_scaled() : (int32_t)rng();
        int32_t x = rng_scaled();
        fx_t r = fx_atan2(y, x);
        TEST_ASSERT_TRUE(r >= -FX_PI && r <= FX_PI);
        note(&w, r, (x == 0 && y == 0) ? 0.0 : atan2(d(y), d(x)), y, x);
    }
    assert_bound(&w, FX_ERR_ATAN2_MLSB, "atan2");
}

static void v_wrap(worst_t *w, int32_t a)
{
    fx_t r = fx_wrap_angle(a);
    TEST_ASSERT_TRUE(r >= -FX_PI && r <= FX_PI);
    TEST_ASSERT_EQUAL_INT32(r, fx_wrap_angle(r));
    double x = d(a);
    double ref = x - 2.0 * PI_D * floor((x + PI_D) / (2.0 * PI_D));
    note(w, r, ref, a, 0);
}

static void test_wrap_angle(void)
{
    TEST_ASSERT_EQUAL_INT32(FX_PI, fx_wrap_angle(FX_PI));
    TEST_ASSERT_EQUAL_INT32(-FX_PI, fx_wrap_angle(-FX_PI));
    TEST_ASSERT_EQUAL_INT32(0, fx_wrap_angle(0));
    TEST_ASSERT_EQUAL_INT32(FX_PI - FX_TWO_PI + 1, fx_wrap_angle(FX_PI + 1));
    TEST_ASSERT_EQUAL_INT32(1, fx_wrap_angle(FX_TWO_PI + 1)); /* 2 pi is 411774.83 LSB */
    worst_t w = {0};
    sweep(&w, v_wrap);
    assert_bound(&w, FX_ERR_WRAP_MLSB, "wrap_angle");
}

/* ---- exp and sigmoid ----------------------------------------------------- */

static void v_exp(worst_t *w, int32_t a)
{
    fx_t r = fx_exp(a);
    TEST_ASSERT_TRUE(r >= 0);
    double ref = exp(d(a));
    if (a <= 0) {
        note(w, r, ref, a, 0);
    } else {
        double bound = 0.5 * LSB + (double)FX_ERR_EXP_REL_PPB * 1e-9 * ref;
        TEST_ASSERT_TRUE_MESSAGE(fabs(d(r) - sat(ref)) <= bound, "exp relative bound");
    }
}

static void test_exp(void)
{
    TEST_ASSERT_EQUAL_INT32(FX_ONE, fx_exp(0));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_exp(FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_exp(681392));
    TEST_ASSERT_TRUE(fx_exp(681391) < FX_MAX);
    TEST_ASSERT_TRUE(fx_exp(681391) > FX_MAX - 20000);
    TEST_ASSERT_EQUAL_INT32(0, fx_exp(FX_MIN));
    TEST_ASSERT_EQUAL_INT32(0, fx_exp(FX(-12.0)));
    TEST_ASSERT_EQUAL_INT32(1, fx_exp(-772243)); /* just above 0.5 LSB */
    TEST_ASSERT_EQUAL_INT32(0, fx_exp(-772244));
    TEST_ASSERT_EQUAL_INT32(FX(2.718281828459045), fx_exp(FX_ONE));
    worst_t w = {0};
    sweep(&w, v_exp);
    assert_bound(&w, FX_ERR_EXP_MLSB, "exp, a <= 0");
    /* Monotonic over the range that is neither 0 nor saturated. */
    fx_t prev = 0;
    for (int32_t a = -800000; a < 700000; a += 37) {
        fx_t r = fx_exp(a);
        TEST_ASSERT_TRUE(r >= prev);
        prev = r;
    }
}

static void v_sigmoid(worst_t *w, int32_t a)
{
    fx_t r = fx_sigmoid(a);
    TEST_ASSERT_TRUE(r >= 0 && r <= FX_ONE);
    if (a != FX_MIN) {
        TEST_ASSERT_EQUAL_INT32(FX_ONE - r, fx_sigmoid(-a));
    }
    note(w, r, 1.0 / (1.0 + exp(-d(a))), a, 0);
}

static void test_sigmoid(void)
{
    TEST_ASSERT_EQUAL_INT32(FX_HALF, fx_sigmoid(0));
    TEST_ASSERT_EQUAL_INT32(FX_ONE, fx_sigmoid(FX_MAX));
    TEST_ASSERT_EQUAL_INT32(0, fx_sigmoid(FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX_ONE, fx_sigmoid(FX(12.0)));
    TEST_ASSERT_EQUAL_INT32(FX(0.7310585786300049), fx_sigmoid(FX_ONE));
    worst_t w = {0};
    sweep(&w, v_sigmoid);
    assert_bound(&w, FX_ERR_SIGMOID_MLSB, "sigmoid");
    fx_t prev = 0;
    for (int32_t a = -900000; a < 900000; a += 41) {
        fx_t r = fx_sigmoid(a);
        TEST_ASSERT_TRUE(r >= prev);
        prev = r;
    }
}

/* ---- exact integer references ------------------------------------------- */

/* The inline functions have external definitions too (fx.h): called through
 * pointers they give what the inline ones give. The pointers are volatile
 * so that the calls cannot be inlined back. */
static void test_external_definitions(void)
{
    fx_t (*volatile add)(fx_t, fx_t) = fx_add;
    fx_t (*volatile sub)(fx_t, fx_t) = fx_sub;
    fx_t (*volatile neg)(fx_t) = fx_neg;
    fx_t (*volatile abs_)(fx_t) = fx_abs;
    fx_t (*volatile mul)(fx_t, fx_t) = fx_mul;
    fx_t (*volatile min)(fx_t, fx_t) = fx_min;
    fx_t (*volatile max)(fx_t, fx_t) = fx_max;
    fx_t (*volatile clamp)(fx_t, fx_t, fx_t) = fx_clamp;
    fx_t (*volatile scale)(fx_t, uint32_t) = fx_scale_q32;
    TEST_ASSERT_EQUAL_INT32(FX_MAX, add(FX_MAX, 1));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, sub(FX_MIN, 1));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, neg(FX_MIN));
    TEST_ASSERT_EQUAL_INT32(FX_ONE, abs_(-FX_ONE));
    TEST_ASSERT_EQUAL_INT32(FX(6.0), mul(FX(2.0), FX(3.0)));
    TEST_ASSERT_EQUAL_INT32(-2, min(-2, 3));
    TEST_ASSERT_EQUAL_INT32(3, max(-2, 3));
    TEST_ASSERT_EQUAL_INT32(5, clamp(9, 1, 5));
    TEST_ASSERT_EQUAL_INT32(-FX(1.5), scale(-FX(3.0), 0x80000000u));
}

/* round(a 2^16 / b), ties away from zero, saturated: exact in 64 bits. */
static fx_t div_ref(int32_t a, int32_t b)
{
    int64_t n = (int64_t)a * 65536;
    int64_t m = b < 0 ? -(int64_t)b : b;
    int64_t an = n < 0 ? -n : n;
    int64_t q = (an + m / 2) / m; /* a half rounds up in magnitude */
    int64_t r = (n < 0) != (b < 0) ? -q : q;
    return r > INT32_MAX ? FX_MAX : (r < INT32_MIN ? FX_MIN : (fx_t)r);
}

/* Division against the exact quotient, over divisors whose leading 16-bit
 * digit makes the quotient digit estimates of the long division too large
 * (a digit 0xFFFF.. or 0x8000.., dividends just below the divisor's
 * multiples) and over random pairs. */
static void test_div_exact(void)
{
    static const uint32_t tops[] = {0x8000u, 0x8001u, 0xFFFFu, 0xFFFEu, 0xC000u, 0x0001u, 0x0100u};
    for (int i = 0; i < 40000; i++) {
        uint32_t bt = tops[(unsigned)i % (sizeof tops / sizeof tops[0])];
        int sh = (int)(rng() % 16u);
        int32_t b = (int32_t)(((bt << 15) | (rng() & 0x7FFFu)) >> sh);
        if (b == 0) {
            b = 1;
        }
        /* a close to a multiple of b below the saturation point */
        int64_t k = (int64_t)(rng() % 32768u);
        int64_t a64 = (k * b) / 65536 + (int64_t)(rng() % 5u) - 2;
        int32_t a = (int32_t)(a64 > INT32_MAX ? INT32_MAX : a64);
        if ((rng() & 1u) != 0) {
            a = -a;
        }
        if ((rng() & 1u) != 0) {
            b = -b;
        }
        TEST_ASSERT_EQUAL_INT32(div_ref(a, b), fx_div(a, b));
    }
    for (int i = 0; i < 40000; i++) {
        int32_t a = (int32_t)rng();
        int32_t b = rng_scaled();
        if (b != 0) {
            TEST_ASSERT_EQUAL_INT32(div_ref(a, b), fx_div(a, b));
        }
    }
}

/* Correctly rounded hypot checked exactly: r = round(sqrt(n)) iff
 * r^2 - r < n <= r^2 + r, in 64 bits, over the whole range of the sum and
 * every 1/8 octave of it (each seed interval of the square root). */
static void test_hypot_exact(void)
{
    for (int i = 0; i < 60000; i++) {
        int32_t a = (int32_t)rng() >> (rng() % 32u);
        int32_t b = (i & 3) == 0 ? 0 : (int32_t)rng() >> (rng() % 32u);
        uint64_t ua = a < 0 ? 0u - (uint64_t)(int64_t)a : (uint64_t)a;
        uint64_t ub = b < 0 ? 0u - (uint64_t)(int64_t)b : (uint64_t)b;
        uint64_t n = ua * ua + ub * ub;
        fx_t r = fx_hypot(a, b);
        if (r == FX_MAX) {
            uint64_t m = (uint64_t)FX_MAX;
            TEST_ASSERT_TRUE(n > m * m - m);
            continue;
        }
        uint64_t u = (uint64_t)r;
        TEST_ASSERT_TRUE(u * u - u < n || n == 0);
        TEST_ASSERT_TRUE(n <= u * u + u);
    }
}

/* Half-way rounding of the Q30 results: fx_sincos is fx_sincos_q30
 * rounded half away from zero to 16 fraction bits, at every angle. */
static void test_sincos_rounds_the_q30_result(void)
{
    int32_t only;
    fx_sincos_q30(FX_ONE, NULL, &only); /* either output may be left out */
    fx_sincos_q30(FX_ONE, &only, NULL);
    for (int32_t a = -FX_TWO_PI; a <= FX_TWO_PI; a += 7) {
        int32_t s30;
        int32_t c30;
        fx_sincos_q30(a, &s30, &c30);
        fx_t s;
        fx_t c;
        fx_sincos(a, &s, &c);
        int32_t rs = s30 >= 0 ? (s30 + 8192) / 16384 : -((-s30 + 8192) / 16384);
        int32_t rc = c30 >= 0 ? (c30 + 8192) / 16384 : -((-c30 + 8192) / 16384);
        TEST_ASSERT_EQUAL_INT32(rs, s);
        TEST_ASSERT_EQUAL_INT32(rc, c);
    }
}

/* Angles within a few LSB of an odd multiple of pi, where the estimate of
 * the number of turns is the closest call: still correctly rounded, and in
 * [-FX_PI, FX_PI]. */
static void test_wrap_angle_near_half_turns(void)
{
    worst_t w = {0};
    for (int k = -5000; k <= 5000; k++) {
        double c = (2.0 * k + 1.0) * PI_D * 65536.0;
        if (c >= 2147483640.0 || c <= -2147483640.0) {
            continue;
        }
        for (int off = -3; off <= 3; off++) {
            v_wrap(&w, (int32_t)lround(c) + off);
        }
    }
    assert_bound(&w, FX_ERR_WRAP_MLSB, "wrap_angle near odd multiples of pi");
}

/* The Q32 fraction against the 64-bit quotient: divisors of every size,
 * among them those whose low half makes the two-digit estimate too large
 * (0xFFFF, 0x8000 and 0x0001 below a 16-bit digit), numerators just below
 * the divisor, and the refusals n >= d and d == 0. */
static void test_frac_q32_exact(void)
{
    TEST_ASSERT_EQUAL_UINT32(0u, fx_frac_q32(0u, 1u));
    TEST_ASSERT_EQUAL_UINT32(0x80000000u, fx_frac_q32(1u, 2u));
    TEST_ASSERT_EQUAL_UINT32(0xFFFFFFFEu, fx_frac_q32(0xFFFFFFFEu, 0xFFFFFFFFu));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, fx_frac_q32(5u, 5u));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, fx_frac_q32(6u, 5u));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, fx_frac_q32(0u, 0u));
    static const uint32_t lows[] = {0xFFFFu, 0x8000u, 0x0001u, 0x0000u};
    for (int i = 0; i < 40000; i++) {
        uint32_t d = rng() >> (rng() % 32u);
        if ((i & 7) == 0) {
            d = (d & 0xFFFF0000u) | lows[(i >> 3) & 3];
        }
        if (d == 0u) {
            d = 1u;
        }
        uint32_t n = (i & 3) == 1 ? d - 1u - (rng() & 3u) % d : rng() % d;
        uint32_t want = (uint32_t)(((uint64_t)n << 32) / d);
        TEST_ASSERT_EQUAL_UINT32(want, fx_frac_q32(n, d));
    }
}

/* The normalised reciprocal's documented range and relative error, 2e-9,
 * at both ends of [2^31, 2^32), over a stride sweep and at random. */
static void test_recip_q30_bound(void)
{
    const double bound = 2e-9;
    double worst = 0.0;
    static const uint32_t ends[] = {0x80000000u, 0x80000001u, 0xAAAAAAABu, 0xFFFFFFFEu,
                                    0xFFFFFFFFu};
    for (int i = 0; i < 5 + 2 * (int)STRIDE_POINTS; i++) {
        uint32_t d = i < 5                        ? ends[i]
                     : i < 5 + (int)STRIDE_POINTS ? 0x80000000u + (uint32_t)(i - 5) * 178956u
                                                  : rng() | 0x80000000u;
        uint32_t r = fx_recip_q30(d);
        double exact = ldexp(1.0, 62) / (double)d;
        double e = fabs((double)r - exact) / exact;
        worst = e > worst ? e : worst;
        TEST_ASSERT_TRUE(r >= 0x40000000u && r <= 0x80000000u);
    }
    printf("recip_q30: worst relative error %.3g (bound %.3g)\n", worst, bound);
    TEST_ASSERT_TRUE(worst <= bound);
}

/* fx_hypot_sq of the sum of squares is fx_hypot, and it is correctly rounded
 * and saturating on sums that no pair of Q16.16 values gives exactly. */
static void test_hypot_sq(void)
{
    TEST_ASSERT_EQUAL_INT32(0, fx_hypot_sq(0u));
    TEST_ASSERT_EQUAL_INT32(1, fx_hypot_sq(2u)); /* 1.414 */
    TEST_ASSERT_EQUAL_INT32(2, fx_hypot_sq(3u)); /* 1.732 */
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_hypot_sq((uint64_t)1 << 63));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_hypot_sq(UINT64_MAX));
    for (int i = 0; i < 20000; i++) {
        int32_t a = (int32_t)rng() >> (rng() % 32u);
        int32_t b = (int32_t)rng() >> (rng() % 32u);
        uint64_t ua = a < 0 ? 0u - (uint64_t)(int64_t)a : (uint64_t)a;
        uint64_t ub = b < 0 ? 0u - (uint64_t)(int64_t)b : (uint64_t)b;
        TEST_ASSERT_EQUAL_INT32(fx_hypot(a, b), fx_hypot_sq(ua * ua + ub * ub));
        uint64_t n = (((uint64_t)rng() << 32) | rng()) >> (1u + rng() % 63u);
        fx_t r = fx_hypot_sq(n);
        uint64_t u = (uint64_t)r;
        if (r == FX_MAX) {
            TEST_ASSERT_TRUE(n > u * u - u);
            continue;
        }
        TEST_ASSERT_TRUE(u * u - u < n || n == 0u);
        TEST_ASSERT_TRUE(n <= u * u + u);
    }
}

/* round(a k / 2^32), ties toward +inf, in 64 bits: the reference of
 * fx_scale_q32. */
static fx_t scale_ref(fx_t a, uint32_t k)
{
    int64_t p = (int64_t)a * (int64_t)k + ((int64_t)1 << 31);
    return (fx_t)(p >= 0 ? p / ((int64_t)1 << 32) : -((-p + ((int64_t)1 << 32) - 1) >> 32));
}

/* The Q32 scaling against the 64-bit product, on both sides of k = 2^31
 * (where the M4 form takes k as a negative word and adds a back), at the
 * ends of a and k, at the ties, and at random; never above |a|. */
static void test_scale_q32_exact(void)
{
    TEST_ASSERT_EQUAL_INT32(0, fx_scale_q32(FX_MAX, 0u));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_scale_q32(FX_MAX, UINT32_MAX));     /* 2^31 - 1.5 + 2^-32 */
    TEST_ASSERT_EQUAL_INT32(FX_MIN + 1, fx_scale_q32(FX_MIN, UINT32_MAX)); /* -2^31 + 0.5 */
    TEST_ASSERT_EQUAL_INT32(1, fx_scale_q32(1, 0x80000000u));              /* 0.5: up */
    TEST_ASSERT_EQUAL_INT32(0, fx_scale_q32(-1, 0x80000000u));             /* -0.5: up */
    TEST_ASSERT_EQUAL_INT32(-1, fx_scale_q32(-3, 0x80000000u));            /* -1.5: up */
    static const int32_t as[] = {FX_MIN, FX_MIN + 1, -FX_ONE, -3, -1, 0, 1, 3, FX_ONE, FX_MAX};
    static const uint32_t ks[] = {0u,          1u,          0x7FFFFFFFu, 0x80000000u,
                                  0x80000001u, 0xC0000000u, 0xFFFFFFFEu, 0xFFFFFFFFu};
    for (unsigned i = 0; i < sizeof as / sizeof as[0]; i++) {
        for (unsigned j = 0; j < sizeof ks / sizeof ks[0]; j++) {
            TEST_ASSERT_EQUAL_INT32(scale_ref(as[i], ks[j]), fx_scale_q32(as[i], ks[j]));
        }
    }
    for (int i = 0; i < 100000; i++) {
        int32_t a = (int32_t)rng() >> (rng() % 32u);
        uint32_t k = rng() >> (rng() % 32u);
        fx_t r = fx_scale_q32(a, k);
        TEST_ASSERT_EQUAL_INT32(scale_ref(a, k), r);
        TEST_ASSERT_TRUE((r < 0 ? -(int64_t)r : r) <= (a < 0 ? -(int64_t)a : a));
    }
}

/* r = round(sqrt(n)) iff r^2 - r < n <= r^2 + r, or FX_MAX for n above
 * 2^62 - 2^31 (the largest n whose root rounds below 2^31). */
static void assert_hypot_sq_exact(uint64_t n)
{
    fx_t r = fx_hypot_sq(n);
    if (n > ((uint64_t)1 << 62) - ((uint64_t)1 << 31)) {
        TEST_ASSERT_EQUAL_INT32(FX_MAX, r);
        return;
    }
    uint64_t u = (uint64_t)r;
    TEST_ASSERT_TRUE(u * u - u < n || n == 0u);
    TEST_ASSERT_TRUE(n <= u * u + u);
}

/* The square root's own edges: every n below 2^16 and around 2^32 (its
 * 32-bit path and the first n with a high word), around the saturation
 * threshold, n whose normalised top word is all ones (the Newton step on
 * the whole value is then at its largest, 2^16, and taken back by one), the
 * neighbourhoods r^2 and r^2 +- r where the rounding turns. */
static void test_hypot_sq_edges(void)
{
    const uint64_t top = ((uint64_t)1 << 62) - ((uint64_t)1 << 31);
    TEST_ASSERT_EQUAL_INT32(FX_MAX, fx_hypot_sq(top)); /* 2^31 - 1 */
    TEST_ASSERT_EQUAL_INT32(FX_MAX - 1, fx_hypot_sq(top - ((uint64_t)1 << 32) + 1u));
    TEST_ASSERT_EQUAL_INT32(65536, fx_hypot_sq((uint64_t)1 << 32));
    TEST_ASSERT_EQUAL_INT32(65535, fx_hypot_sq(0xFFFFFFFFu - 65535u)); /* 65535^2 + 65535 */
    TEST_ASSERT_EQUAL_INT32(65536, fx_hypot_sq(0xFFFFFFFFu - 65534u));
    for (uint32_t n = 0; n < 65536u; n++) {
        assert_hypot_sq_exact(n);
    }
    for (int i = -2000; i <= 2000; i++) {
        assert_hypot_sq_exact((uint64_t)((int64_t)((uint64_t)1 << 32) + i));
        assert_hypot_sq_exact((uint64_t)((int64_t)top + i));
    }
    for (int s = 2; s <= 62; s += 2) {
        for (int i = 0; i < 200; i++) {
            uint64_t nn =
                ((uint64_t)0xFFFFFFFFu << 32) | (i < 100 ? 0xFFFFFFFFu - (uint32_t)i : rng());
            assert_hypot_sq_exact(nn >> s);
        }
    }
    for (int i = 0; i < 20000; i++) {
        /* r of every size, or next to a power of two */
        uint32_t b = rng() % 31u;
        uint64_t r = (i & 1) == 0 ? (uint64_t)(rng() >> b) : ((uint64_t)1 << b) + rng() % 5u - 2u;
        r = r > 2147483647u ? 2147483647u : r;
        uint64_t c[3] = {r * r, r * r + r, r * r - r};
        for (int j = 0; j < 3; j++) {
            for (int d = -2; d <= 2; d++) {
                assert_hypot_sq_exact(c[j] + (uint64_t)(int64_t)d);
            }
        }
    }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_conversions_saturate_and_round);
    RUN_TEST(test_add_sub_neg_abs_saturate);
    RUN_TEST(test_mul_saturates_and_rounds);
    RUN_TEST(test_div_guards_zero_and_saturates);
    RUN_TEST(test_sqrt);
    RUN_TEST(test_hypot_no_overflow);
    RUN_TEST(test_sin_cos);
    RUN_TEST(test_atan2);
    RUN_TEST(test_wrap_angle);
    RUN_TEST(test_exp);
    RUN_TEST(test_sigmoid);
    RUN_TEST(test_external_definitions);
    RUN_TEST(test_div_exact);
    RUN_TEST(test_hypot_exact);
    RUN_TEST(test_sincos_rounds_the_q30_result);
    RUN_TEST(test_wrap_angle_near_half_turns);
    RUN_TEST(test_frac_q32_exact);
    RUN_TEST(test_recip_q30_bound);
    RUN_TEST(test_hypot_sq);
    RUN_TEST(test_scale_q32_exact);
    RUN_TEST(test_hypot_sq_edges);
    return UNITY_END();
}
