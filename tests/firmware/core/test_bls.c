/* Unity tests of the BLS controller (bls.h). Integer-only, so the same file
 * runs on the host and on the Cortex-M4 target. */
#include <stdint.h>

#include "bls.h"
#include "fw_err.h"
#include "fx.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static uint32_t rng_state;

static uint32_t rng(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state;
}

/* Uniform in [lo, hi]. */
static fx_t rng_fx(fx_t lo, fx_t hi)
{
    uint64_t span = (uint64_t)((int64_t)hi - (int64_t)lo) + 1u;
    return (fx_t)((int64_t)lo + (int64_t)(((uint64_t)rng() * span) >> 32));
}

static bls_t make(bls_channel_t ch)
{
    bls_params_t p;
    bls_t s;
    bls_default_params(&p, ch);
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &p));
    return s;
}

static fx_t sig_curve(fx_t rho)
{
    return fx_sigmoid(12 * (rho - FX_HALF));
}

static fx_t sin_curve(fx_t rho)
{
    return fx_sin(fx_mul(FX_HALF_PI, rho));
}

/* The crossing of sin(pi/2 x) and 1/(1+exp(-12(x-0.5))) in [0.5, 0.75] is
 * 0.6419320... (double precision); the fixed-point functions' errors of a
 * few LSB move it by at most a few LSB. */
static void test_rho_c_is_the_crossing(void)
{
    fx_t rc = bls_rho_c();
    TEST_ASSERT_INT32_WITHIN(4, FX(0.6419320), rc);
    /* It is computed, and it is the crossing of the functions the core uses. */
    TEST_ASSERT_TRUE(sig_curve(rc) <= sin_curve(rc));
    TEST_ASSERT_TRUE(sig_curve(rc + 1) > sin_curve(rc + 1));
    bls_t s = make(BLS_CH_TRANS);
    TEST_ASSERT_EQUAL_INT32(rc, s.rho_c);
}

static void test_si_shape_and_range(void)
{
    fx_t rc = bls_rho_c();
    TEST_ASSERT_EQUAL_INT32(0, bls_si(0, rc));
    TEST_ASSERT_EQUAL_INT32(0, bls_si(-FX_ONE, rc));
    TEST_ASSERT_EQUAL_INT32(0, bls_si(FX_MIN, rc));
    /* SI(1) = sigmoid(6) = 0.9975274. */
    TEST_ASSERT_INT32_WITHIN(3, FX(0.9975274), bls_si(FX_ONE, rc));
    TEST_ASSERT_EQUAL_INT32(bls_si(FX_ONE, rc), bls_si(FX_MAX, rc));
    TEST_ASSERT_EQUAL_INT32(bls_si(FX_ONE, rc), bls_si(FX(7.5), rc));
    /* sin(pi/4) below the crossing, sigmoid(3) above it. */
    TEST_ASSERT_INT32_WITHIN(3, FX(0.7071068), bls_si(FX_HALF, rc));
    TEST_ASSERT_INT32_WITHIN(3, FX(0.9525741), bls_si(FX(0.75), rc));
    /* Continuous at rho_c: the two curves meet there. */
    TEST_ASSERT_INT32_WITHIN(3, bls_si(rc, rc), bls_si(rc + 1, rc));
    /* In [0, 1] everywhere, and increasing up to rho = 0.9 (the sigmoid
     * dips below the sine again near 0.933, by < 0.0025, as in Eq. 9). */
    fx_t prev = -1;
    for (fx_t r = 0; r <= FX(0.9); r += 97) {
        fx_t si = bls_si(r, rc);
        TEST_ASSERT_TRUE(si >= 0 && si <= FX_ONE);
        TEST_ASSERT_TRUE(si >= prev);
        prev = si;
    }
    for (int i = 0; i < 20000; i++) {
        fx_t si = bls_si((fx_t)rng(), rc);
        TEST_ASSERT_TRUE(si >= 0 && si <= FX_ONE);
    }
}

static void test_init_rejects_bad_params(void)
{
    bls_params_t p;
    bls_t s;
    bls_default_params(&p, BLS_CH_TRANS);
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, bls_init(NULL, &p));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, bls_init(&s, NULL));
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &p));
    bls_params_t q;

    q = p; q.alpha = q.beta; /* alpha < beta */
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.alpha = FX(0.2); /* alpha > beta */
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.beta = FX(1.5);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.alpha = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.err_norm = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.dt = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.g_a_max = BLS_PARAM_MAX + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.g_a_init = q.g_a_max + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.g_ofc_init = -q.g_ofc_max - 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.rew_max = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.rew_zero = 0; /* c_v must be a positive constant */
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.rew_zero = q.rew_max + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.int_max = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p; q.out_max = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
}

/* The defaults are docs/controller.md's BLS table. */
static void test_default_params(void)
{
    for (int ch = 0; ch < 2; ch++) {
        bls_params_t p;
        bls_default_params(&p, ch == 0 ? BLS_CH_TRANS : BLS_CH_ROT);
        TEST_ASSERT_EQUAL_INT32(FX(0.01), p.dt);
        TEST_ASSERT_EQUAL_INT32(FX(0.05), p.alpha);
        TEST_ASSERT_EQUAL_INT32(FX(0.1), p.beta);
        TEST_ASSERT_EQUAL_INT32(0, p.g_a_init);
        TEST_ASSERT_EQUAL_INT32(0, p.g_ofc_init);
        TEST_ASSERT_EQUAL_INT32(FX(20.0), p.g_a_max);
        TEST_ASSERT_EQUAL_INT32(FX(20.0), p.g_ofc_max);
        TEST_ASSERT_EQUAL_INT32(FX(10.0), p.rew_max);
        TEST_ASSERT_EQUAL_INT32(FX(1.0), p.rew_zero);
        TEST_ASSERT_EQUAL_INT32(FX(1000.0), p.int_max);
        TEST_ASSERT_EQUAL_INT32(ch == 0 ? FX(5.0) : FX_PI, p.err_norm);
        TEST_ASSERT_EQUAL_INT32(ch == 0 ? FX(1.8) : FX(1.5), p.out_gain);
        TEST_ASSERT_EQUAL_INT32(ch == 0 ? FX(1.8) : FX(1.5), p.out_max);
    }
    bls_default_params(NULL, BLS_CH_ROT);
}

/* Each limit of bls.h's parameter ranges is accepted at the limit itself
 * and refused one LSB beyond. */
static void test_init_parameter_limits(void)
{
    bls_params_t p;
    bls_t s;
    bls_default_params(&p, BLS_CH_TRANS);
    bls_params_t q;
    q = p;
    q.dt = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q.dt = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.dt = FX_ONE;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.dt = FX_ONE + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.err_norm = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.err_norm = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.alpha = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.beta = FX_ONE;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q = p;
    q.g_a_max = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.g_a_max = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.g_a_max = BLS_PARAM_MAX;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q = p;
    q.g_ofc_init = 0;
    q.g_ofc_max = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.g_ofc_max = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q.g_ofc_max = BLS_PARAM_MAX + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q.g_ofc_max = BLS_PARAM_MAX;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q = p;
    q.g_a_init = q.g_a_max;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.g_a_init = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.g_ofc_init = -q.g_ofc_max;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.g_ofc_init = -FX(1.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.g_ofc_init = q.g_ofc_max;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.g_ofc_init = q.g_ofc_max + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.rew_max = 1;
    q.rew_zero = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.rew_max = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.rew_max = BLS_PARAM_MAX;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.rew_max = BLS_PARAM_MAX + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.rew_zero = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q.rew_zero = q.rew_max;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q = p;
    q.int_max = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.int_max = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
    q = p;
    q.out_gain = 0;
    q.out_max = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &q));
    q.out_gain = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bls_init(&s, &q));
}

/* The smallest error that reaches rho = 1 LSB already gives SI > 0:
 * sin(pi/2 / 65536) is 1.6 LSB. */
static void test_smallest_error_is_sensed(void)
{
    /* At rho = rho_c itself the sine branch applies (bls.h: rho <= rho_c). */
    fx_t rc = bls_rho_c();
    TEST_ASSERT_EQUAL_INT32(sin_curve(rc), bls_si(rc, rc));
    TEST_ASSERT_EQUAL_INT32(sig_curve(rc + 1), bls_si(rc + 1, rc));
    /* The same for any crossing the caller gives, where the curves differ. */
    TEST_ASSERT_EQUAL_INT32(sin_curve(FX(0.3)), bls_si(FX(0.3), FX(0.3)));
    TEST_ASSERT_EQUAL_INT32(sig_curve(FX(0.3) + 1), bls_si(FX(0.3) + 1, FX(0.3)));
    bls_t s = make(BLS_CH_TRANS);
    bls_step(&s, 5); /* rho = 5 * 0.2 LSB = 1 LSB */
    TEST_ASSERT_TRUE(s.si >= 1 && s.si <= 2);
}

/* With a tiny err_norm one LSB of error is a large rho: the output then
 * carries the sign of the error, for -1 LSB as for any negative error. */
static void test_sign_of_the_smallest_errors(void)
{
    bls_params_t p;
    bls_default_params(&p, BLS_CH_TRANS);
    p.err_norm = 4; /* rho = 1 LSB / 4 LSB = 0.25 */
    bls_t pos;
    bls_t neg;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&pos, &p));
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&neg, &p));
    for (int i = 0; i < 20; i++) {
        bls_step(&pos, 2);
        bls_step(&neg, -2);
    }
    fx_t up = bls_step(&pos, 1);
    fx_t un = bls_step(&neg, -1);
    /* SI = sin(pi/2 * 0.25) = 0.382683, to the LSBs of fx_sin. */
    TEST_ASSERT_INT32_WITHIN(2, FX(0.382683), pos.si);
    TEST_ASSERT_EQUAL_INT32(pos.si, neg.si);
    TEST_ASSERT_TRUE(up > 0);
    TEST_ASSERT_EQUAL_INT32(-up, un);
}

/* The integral of MO never goes below 0: with an inhibiting G_OFC from the
 * start, MO < 0 and I stays 0. */
static void test_integral_floor(void)
{
    bls_params_t p;
    bls_default_params(&p, BLS_CH_TRANS);
    p.g_ofc_init = FX(5.0);
    bls_t s;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &p));
    bls_step(&s, FX(2.0));
    TEST_ASSERT_TRUE(s.mo < 0);
    TEST_ASSERT_EQUAL_INT32(0, s.mo_int);
}

/* Eq. 11 with the bound of bls.h: whenever Rew < rew_max it is
 * SI + 1/(SI I) with the reciprocal within one LSB of the exact quotient:
 * |(Rew - SI) SI I - 2^48| < SI I in Q48. */
static void test_reward_reciprocal_within_one_lsb(void)
{
    bls_t s = make(BLS_CH_TRANS);
    rng_state = 99u;
    int checked = 0;
    for (int i = 0; i < 3000; i++) {
        fx_t i_prev = s.mo_int;
        bls_step(&s, rng_fx(FX(0.5), FX(5.0)));
        if (s.rew < s.p.rew_max && s.si > 0 && i_prev > 0) {
            int64_t q = (int64_t)s.si * i_prev;
            int64_t lhs = (int64_t)(s.rew - s.si) * q;
            int64_t one = (int64_t)1 << 48;
            int64_t d = lhs > one ? lhs - one : one - lhs;
            TEST_ASSERT_TRUE(d < q);
            checked++;
        }
    }
    TEST_ASSERT_TRUE(checked > 100);
}

/* G_OFC is bounded above too: with G_A at its bound 20 and g_ofc_max = 5,
 * MO = (G_A - G_OFC) SI stays above the reward (at most 10) while G_OFC < 10,
 * so Eq. 8 drives G_OFC up, to g_ofc_max and no further. */
static void test_ofc_gain_bounded_above(void)
{
    bls_params_t p;
    bls_default_params(&p, BLS_CH_TRANS);
    p.g_a_init = p.g_a_max;
    p.g_ofc_max = FX(5.0);
    p.g_ofc_init = -p.g_ofc_max;
    bls_t s;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &p));
    fx_t top = -p.g_ofc_max;
    for (int i = 0; i < 400; i++) {
        bls_step(&s, FX(5.0));
        TEST_ASSERT_TRUE(s.g_ofc <= p.g_ofc_max);
        top = s.g_ofc > top ? s.g_ofc : top;
    }
    TEST_ASSERT_EQUAL_INT32(p.g_ofc_max, top);
}

/* First step: the integral of MO is 0, so 1/(SI I) is unbounded and the
 * reward takes its bound; no division by zero. */
static void test_first_step_reward_is_bounded(void)
{
    bls_t s = make(BLS_CH_TRANS);
    TEST_ASSERT_EQUAL_INT32(0, s.mo_int);
    bls_step(&s, FX(2.0));
    TEST_ASSERT_EQUAL_INT32(s.p.rew_max, s.rew);
    TEST_ASSERT_TRUE(s.si > 0);
}

/* Zero error: SI = 0, the reward is c (rew_zero), and nothing is learnt,
 * because both updates are proportional to SI. */
static void test_zero_error_keeps_gains(void)
{
    bls_t s = make(BLS_CH_TRANS);
    for (int i = 0; i < 50; i++) {
        bls_step(&s, FX(1.0));
    }
    fx_t ga = s.g_a;
    fx_t go = s.g_ofc;
    fx_t u = bls_step(&s, 0);
    TEST_ASSERT_EQUAL_INT32(0, s.si);
    TEST_ASSERT_EQUAL_INT32(s.p.rew_zero, s.rew);
    TEST_ASSERT_EQUAL_INT32(0, u);
    TEST_ASSERT_EQUAL_INT32(ga, s.g_a);
    TEST_ASSERT_EQUAL_INT32(go, s.g_ofc);
}

/* Eq. 11 once the integral is large: Rew - SI = 1/(SI I), checked as
 * (Rew - SI) * SI * I = 1 within the rounding of the Q16.16 values. */
static void test_reward_formula(void)
{
    bls_t s = make(BLS_CH_TRANS);
    for (int i = 0; i < 600; i++) {
        bls_step(&s, FX(4.0));
    }
    int checked = 0;
    for (int i = 0; i < 100; i++) {
        fx_t i_prev = s.mo_int;
        bls_step(&s, FX(4.0) - i * FX(0.01));
        if (s.rew < s.p.rew_max) {
            /* (rew - si) * si * I in Q48, compared with 2^48. */
            int64_t lhs = (int64_t)(s.rew - s.si) * s.si * i_prev;
            int64_t one = (int64_t)1 << 48;
            int64_t tol = one / 500; /* 0.2 %: a few LSB of the reciprocal term */
            TEST_ASSERT_TRUE(lhs > one - tol && lhs < one + tol);
            checked++;
        }
    }
    TEST_ASSERT_TRUE(checked > 50);
}

/* Random error sequences: G_A never decreases (Eq. 7's max(0, .)), and every
 * gain, the integral, the reward and the output stay in their bounds. */
static void test_bounds_and_monotonic_amygdala(void)
{
    rng_state = 12345u;
    for (int ch = 0; ch < BLS_CH_COUNT; ch++) {
        for (int run = 0; run < 20; run++) {
            bls_t s = make((bls_channel_t)ch);
            fx_t scale = run < 10 ? FX(8.0) : FX_MAX;
            fx_t prev_ga = s.g_a;
            for (int i = 0; i < 500; i++) {
                fx_t e = (run % 3 == 0) ? rng_fx(-scale, scale) : fx_abs(rng_fx(-scale, scale));
                fx_t u = bls_step(&s, e);
                TEST_ASSERT_TRUE(s.g_a >= prev_ga);
                TEST_ASSERT_TRUE(s.g_a >= s.p.g_a_init && s.g_a <= s.p.g_a_max);
                TEST_ASSERT_TRUE(s.g_ofc >= -s.p.g_ofc_max && s.g_ofc <= s.p.g_ofc_max);
                TEST_ASSERT_TRUE(s.mo_int >= 0 && s.mo_int <= s.p.int_max);
                TEST_ASSERT_TRUE(s.rew >= 0 && s.rew <= s.p.rew_max);
                TEST_ASSERT_TRUE(s.si >= 0 && s.si <= FX_ONE);
                TEST_ASSERT_TRUE(u >= -s.p.out_max && u <= s.p.out_max);
                prev_ga = s.g_a;
            }
        }
    }
}

/* The amygdala gain actually learns while a reward is pending. */
static void test_amygdala_learns(void)
{
    bls_t s = make(BLS_CH_TRANS);
    for (int i = 0; i < 200; i++) {
        bls_step(&s, FX(3.0));
    }
    TEST_ASSERT_TRUE(s.g_a > s.p.g_a_init);
    /* OFC learning is inhibitory: it tracks MO towards Rew, here by going
     * negative while MO is below the reward. */
    TEST_ASSERT_TRUE(s.mo > 0);
}

/* Gains saturate at their bounds and no further. */
static void test_gain_bounds_reached(void)
{
    bls_params_t p;
    bls_t s;
    bls_default_params(&p, BLS_CH_TRANS);
    p.g_a_max = FX(0.5);
    p.g_ofc_max = FX(0.25);
    p.alpha = FX(0.5);
    p.beta = FX(1.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &p));
    for (int i = 0; i < 300; i++) {
        bls_step(&s, FX(0.2));
    }
    TEST_ASSERT_EQUAL_INT32(p.g_a_max, s.g_a);
    TEST_ASSERT_EQUAL_INT32(-p.g_ofc_max, s.g_ofc);
    /* MO = (G_A - G_OFC) SI at most (0.5 + 0.25) SI. */
    TEST_ASSERT_INT32_WITHIN(2, fx_mul(FX(0.75), s.si), s.mo);
}

/* The extremes of the input: FX_MIN and FX_MAX saturate rho at 1 and give
 * outputs of opposite sign and equal size. */
static void test_extreme_inputs(void)
{
    bls_t a = make(BLS_CH_ROT);
    bls_t b = make(BLS_CH_ROT);
    for (int i = 0; i < 300; i++) {
        fx_t ua = bls_step(&a, FX_MIN);
        fx_t ub = bls_step(&b, FX_MAX);
        TEST_ASSERT_TRUE(ua <= 0);
        TEST_ASSERT_TRUE(ub >= 0);
        TEST_ASSERT_EQUAL_INT32(-ub, ua);
        TEST_ASSERT_EQUAL_INT32(a.si, b.si);
    }
    TEST_ASSERT_INT32_WITHIN(3, FX(0.9975274), a.si);
    TEST_ASSERT_EQUAL_INT32(-a.p.out_max, a.u);
}

/* A signed error enters through |e|; the sign goes to the output. */
static void test_sign_symmetry(void)
{
    bls_t a = make(BLS_CH_ROT);
    bls_t b = make(BLS_CH_ROT);
    rng_state = 99u;
    for (int i = 0; i < 1000; i++) {
        fx_t e = rng_fx(0, FX(3.2));
        TEST_ASSERT_EQUAL_INT32(-bls_step(&a, e), bls_step(&b, -e));
    }
}

static void test_reset_restores_initial_state(void)
{
    bls_t s = make(BLS_CH_TRANS);
    bls_t fresh = s;
    for (int i = 0; i < 100; i++) {
        bls_step(&s, FX(2.5));
    }
    TEST_ASSERT_NOT_EQUAL(fresh.g_a, s.g_a);
    bls_reset(&s);
    TEST_ASSERT_EQUAL_INT32(fresh.g_a, s.g_a);
    TEST_ASSERT_EQUAL_INT32(fresh.g_ofc, s.g_ofc);
    TEST_ASSERT_EQUAL_INT32(0, s.mo_int);
    TEST_ASSERT_EQUAL_INT32(0, s.si);
    TEST_ASSERT_EQUAL_INT32(0, s.rew);
    TEST_ASSERT_EQUAL_INT32(0, s.mo);
    TEST_ASSERT_EQUAL_INT32(0, s.u);
    /* Same inputs after a reset give the same outputs. */
    bls_t t = fresh;
    for (int i = 0; i < 50; i++) {
        TEST_ASSERT_EQUAL_INT32(bls_step(&t, FX(1.5)), bls_step(&s, FX(1.5)));
    }
    bls_reset(NULL);
    TEST_ASSERT_EQUAL_INT32(0, bls_step(NULL, FX_ONE));
}

/* Closed loop on a fixed-point integrator x' = u: BLS drives a 4 m error
 * below 1 mm and a 2 rad heading error below 1 mrad within 12 s. */
static void test_drives_integrator_to_zero(void)
{
    bls_t t = make(BLS_CH_TRANS);
    bls_t r = make(BLS_CH_ROT);
    fx_t d = FX(4.0);
    fx_t e = FX(-2.0);
    for (int i = 0; i < 1200; i++) {
        d = fx_sub(d, fx_mul(bls_step(&t, d), t.p.dt));
        e = fx_sub(e, fx_mul(bls_step(&r, e), r.p.dt));
    }
    TEST_ASSERT_INT32_WITHIN(FX(0.001), 0, d);
    TEST_ASSERT_INT32_WITHIN(FX(0.001), 0, e);
}

/* OFC learning, paper Eq. 7 and 8, over three steps worked out by hand.
 *
 * Parameters: err_norm 3, error 1 (so rho = 1/3 and SI = sin(pi/6) = 1/2),
 * alpha 1/4, beta 1/2, G_A(0) 1, G_OFC(0) 1/2, rew_max 10, dt 1 s,
 * out_gain 2, out_max and both gain bounds 10 (never reached). Per step,
 * with the gains learnt so far and the integral I of the steps before:
 *   A = G_A SI, OFC = G_OFC SI, MO = A - OFC, u = 2 MO,
 *   Rew = min(SI + 1 / (SI I), rew_max)                             Eq. 11
 *   G_A   += alpha SI max(0, Rew - A)   = 1/8 max(0, Rew - A)       Eq. 7
 *   G_OFC += beta SI (A - OFC - Rew)    = 1/4 (MO - Rew)            Eq. 8
 *   I     += MO dt
 *
 * Step 1: A = 1/2, OFC = 1/4, MO = 1/4, u = 1/2; I = 0, so Rew = rew_max = 10;
 *   G_A   = 1     + (10 - 1/2) / 8    = 2.1875
 *   G_OFC = 1/2   + (1/4 - 10) / 4    = -1.9375
 *   I     = 1/4.
 * Step 2: A = 1.09375, OFC = -0.96875, MO = 2.0625, u = 4.125;
 *   Rew   = 1/2 + 1 / (1/2 * 1/4)     = 8.5 (below 10)
 *   G_A   = 2.1875 + (8.5 - 1.09375) / 8 = 3.11328125
 *   G_OFC = -1.9375 + (2.0625 - 8.5) / 4 = -3.546875
 *   I     = 2.3125.
 * Step 3: A = 1.556640625, OFC = -1.7734375, MO = 3.330078125, u = 6.66015625;
 *   Rew   = 1/2 + 1 / (1/2 * 2.3125)  = 1.3648649 (= 1/2 + 32/37)
 *   Rew - A = -0.1917758 < 0, so Eq. 7's max(0, .) keeps G_A = 3.11328125
 *   (without it G_A would drop by 0.0239720);
 *   G_OFC = -3.546875 + (3.330078125 - 1.3648649) / 4 = -3.0555717: the
 *   OFC gain moves up now, Eq. 8 is not monotonic.
 *
 * Tolerance, in LSB of Q16.16 (2^-16):
 * - SI is exactly 1/2 = 32768 LSB: inv_norm = round(2^16 / 3) = 21845, so rho =
 *   21845; the sine's argument is round(102944 * 21845 / 2^16) = 34314 (pi/6 is
 *   34314.57), whose sine is 32767.507 LSB, and fx_sin is within 0.501 LSB
 *   (FX_ERR_SIN_MLSB), so the only integer it can return is 32768.
 * - With SI = 1/2, every value of steps 1 and 2 is a multiple of 2^-8, so every
 *   rounded product there is exact; the one inexact operation is the reward's
 *   reciprocal at step 2, < 1 LSB (bls.c), which reaches G_A by 1/8 and G_OFC
 *   by 1/4, each rounded once more: G_A <= 0.625, G_OFC <= 0.75 LSB after step 2.
 * - Step 3: A and OFC take half of that plus 0.5 LSB each, so MO <= 1.69 and
 *   u = 2 MO <= 3.38 LSB; Rew3 <= 1 LSB (reciprocal; I is exact); G_OFC <= 0.75 +
 *   (1.69 + 1) / 4 + 0.5 = 1.92 LSB; the hand values given to FX() round by at
 *   most 0.5 LSB more. The largest, u at step 3, is below 3.9 LSB: 4 LSB.
 * A wrong rule moves a value by far more: Eq. 7 without max(0, .) by 1571 LSB,
 * Eq. 8 with OFC's sign flipped by 8192 LSB at step 1, learning before the
 * output by 237568 LSB in u at step 1. */
#define OFC_TOL_LSB 4

static bls_params_t ofc_case_params(void)
{
    bls_params_t p;
    bls_default_params(&p, BLS_CH_TRANS);
    p.dt = FX(1.0);
    p.err_norm = FX(3.0);
    p.alpha = FX(0.25);
    p.beta = FX(0.5);
    p.g_a_init = FX(1.0);
    p.g_ofc_init = FX(0.5);
    p.g_a_max = FX(10.0);
    p.g_ofc_max = FX(10.0);
    p.rew_max = FX(10.0);
    p.rew_zero = FX(1.0);
    p.int_max = FX(100.0);
    p.out_gain = FX(2.0);
    p.out_max = FX(10.0);
    return p;
}

/* The three steps above; e_sign = -1 runs them on the error -1. */
static void check_ofc_steps(bls_t *s, int e_sign)
{
    /* Per step: u, MO, Rew, G_A, G_OFC after the step, I after the step. */
    const fx_t want[3][6] = {
        {FX(0.5), FX(0.25), FX(10.0), FX(2.1875), FX(-1.9375), FX(0.25)},
        {FX(4.125), FX(2.0625), FX(8.5), FX(3.11328125), FX(-3.546875), FX(2.3125)},
        {FX(6.66015625), FX(3.330078125), FX(1.3648649), FX(3.11328125), FX(-3.0555717),
         FX(5.642578125)},
    };
    for (int k = 0; k < 3; k++) {
        fx_t u = bls_step(s, e_sign * FX(1.0));
        TEST_ASSERT_EQUAL_INT32(FX_HALF, s->si);
        TEST_ASSERT_INT32_WITHIN(OFC_TOL_LSB, e_sign * want[k][0], u);
        TEST_ASSERT_INT32_WITHIN(OFC_TOL_LSB, want[k][1], s->mo);
        TEST_ASSERT_INT32_WITHIN(OFC_TOL_LSB, want[k][2], s->rew);
        TEST_ASSERT_INT32_WITHIN(OFC_TOL_LSB, want[k][3], s->g_a);
        TEST_ASSERT_INT32_WITHIN(OFC_TOL_LSB, want[k][4], s->g_ofc);
        TEST_ASSERT_INT32_WITHIN(OFC_TOL_LSB, want[k][5], s->mo_int);
    }
}

static void test_ofc_learning_by_hand(void)
{
    bls_params_t p = ofc_case_params();
    bls_t s;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&s, &p));
    TEST_ASSERT_EQUAL_INT32(21845, s.inv_norm);
    check_ofc_steps(&s, 1);
    /* A reset restores G_OFC(0) = 1/2 (not 0) and the empty integral: the same
     * three steps again. */
    bls_reset(&s);
    check_ofc_steps(&s, 1);
    /* A negative error learns the same (through |err|); only u changes sign. */
    bls_t n;
    TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&n, &p));
    check_ofc_steps(&n, -1);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_rho_c_is_the_crossing);
    RUN_TEST(test_si_shape_and_range);
    RUN_TEST(test_init_rejects_bad_params);
    RUN_TEST(test_default_params);
    RUN_TEST(test_init_parameter_limits);
    RUN_TEST(test_smallest_error_is_sensed);
    RUN_TEST(test_sign_of_the_smallest_errors);
    RUN_TEST(test_integral_floor);
    RUN_TEST(test_reward_reciprocal_within_one_lsb);
    RUN_TEST(test_ofc_gain_bounded_above);
    RUN_TEST(test_first_step_reward_is_bounded);
    RUN_TEST(test_zero_error_keeps_gains);
    RUN_TEST(test_reward_formula);
    RUN_TEST(test_bounds_and_monotonic_amygdala);
    RUN_TEST(test_amygdala_learns);
    RUN_TEST(test_gain_bounds_reached);
    RUN_TEST(test_extreme_inputs);
    RUN_TEST(test_sign_symmetry);
    RUN_TEST(test_reset_restores_initial_state);
    RUN_TEST(test_drives_integrator_to_zero);
    RUN_TEST(test_ofc_learning_by_hand);
    return UNITY_END();
}
