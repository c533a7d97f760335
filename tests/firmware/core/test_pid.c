/* Unity tests of the PID baseline (pid.h). Integer-only. */
#include <stdint.h>

#include "fw_err.h"
#include "fx.h"
#include "pid.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static uint32_t rng_state;

static uint32_t rng(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state;
}

static pidc_params_t params(fx_t kp, fx_t ki, fx_t kd, fx_t lo, fx_t hi)
{
    pidc_params_t p;
    pidc_default_params(&p, PIDC_CH_ROT);
    p.kp = kp;
    p.ki = ki;
    p.kd = kd;
    p.out_min = lo;
    p.out_max = hi;
    p.i_max = FX(10.0);
    p.d_tf = 0;
    return p;
}

/* The defaults are docs/controller.md's PID table. */
static void test_default_params(void)
{
    pidc_params_t t;
    pidc_params_t r;
    pidc_default_params(&t, PIDC_CH_TRANS);
    pidc_default_params(&r, PIDC_CH_ROT);
    TEST_ASSERT_EQUAL_INT32(FX(0.01), t.dt);
    TEST_ASSERT_EQUAL_INT32(FX(0.01), r.dt);
    TEST_ASSERT_EQUAL_INT32(FX(0.05), t.d_tf);
    TEST_ASSERT_EQUAL_INT32(FX(0.05), r.d_tf);
    TEST_ASSERT_EQUAL_INT32(FX(1.0), t.kp);
    TEST_ASSERT_EQUAL_INT32(FX(0.05), t.ki);
    TEST_ASSERT_EQUAL_INT32(FX(0.1), t.kd);
    TEST_ASSERT_EQUAL_INT32(FX(0.02), t.i_max);
    TEST_ASSERT_EQUAL_INT32(0, t.out_min);
    TEST_ASSERT_EQUAL_INT32(FX(1.8), t.out_max);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), r.kp);
    TEST_ASSERT_EQUAL_INT32(FX(1.0), r.ki);
    TEST_ASSERT_EQUAL_INT32(FX(0.2), r.kd);
    TEST_ASSERT_EQUAL_INT32(FX(0.3), r.i_max);
    TEST_ASSERT_EQUAL_INT32(FX(-1.5), r.out_min);
    TEST_ASSERT_EQUAL_INT32(FX(1.5), r.out_max);
    /* No channel is written through a NULL pointer. */
    pidc_default_params(NULL, PIDC_CH_ROT);
}

static void test_init_rejects_bad_params(void)
{
    pidc_params_t p;
    pidc_t c;
    pidc_default_params(&p, PIDC_CH_TRANS);
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, pidc_init(NULL, &p));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, pidc_init(&c, NULL));
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    pidc_params_t q;
    q = p; q.dt = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    q = p; q.dt = FX(1.5);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    q = p; q.kp = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    q = p; q.ki = PIDC_PARAM_MAX + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    q = p; q.kd = FX_MIN;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    q = p; q.i_max = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    q = p; q.d_tf = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    q = p; q.out_min = FX(2.0); q.out_max = FX(1.0);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
}

/* Each limit of pid.h's parameter ranges: the bound itself is accepted,
 * one LSB beyond it is rejected, and out_min == out_max is allowed. */
static void test_init_parameter_bounds(void)
{
    pidc_params_t p;
    pidc_t c;
    pidc_default_params(&p, PIDC_CH_ROT);
    pidc_params_t q;
    q = p;
    q.dt = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &q));
    q.dt = FX_ONE;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &q));
    q.dt = FX_ONE + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    fx_t *gains[] = {&q.kp, &q.ki, &q.kd, &q.i_max, &q.d_tf};
    for (unsigned i = 0; i < sizeof gains / sizeof gains[0]; i++) {
        q = p;
        fx_t *g = gains[i];
        *g = 0;
        TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &q));
        *g = PIDC_PARAM_MAX;
        TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &q));
        *g = PIDC_PARAM_MAX + 1;
        TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
        *g = -1;
        TEST_ASSERT_EQUAL_INT(FW_EINVAL, pidc_init(&c, &q));
    }
    q = p;
    q.out_min = FX(0.5);
    q.out_max = FX(0.5);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &q));
    TEST_ASSERT_EQUAL_INT32(FX(0.5), pidc_step(&c, FX(-3.0), 0));
}

/* P and I are rounded to nearest, not truncated: kp = 0.5 times one LSB is
 * half an LSB, which rounds up; with ki = 1 one step of e = 100 LSB adds
 * I = 100 * 655 / 65536 = 0.9995 LSB, which rounds to 1, 60 LSB give
 * 0.5997 LSB, which rounds to 1 too, and 49 LSB give 0.4897 LSB, which
 * rounds to 0. */
static void test_terms_round_to_nearest(void)
{
    pidc_params_t p = params(FX(0.5), 0, 0, FX(-100.0), FX(100.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(1, pidc_step(&c, 1, 0));
    TEST_ASSERT_EQUAL_INT32(1, c.p_term);
    TEST_ASSERT_EQUAL_INT32(1, c.u);

    p = params(0, FX(1.0), 0, FX(-100.0), FX(100.0));
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(1, pidc_step(&c, 100, 0));
    TEST_ASSERT_EQUAL_INT32(1, c.i_term);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(1, pidc_step(&c, 60, 0));
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(0, pidc_step(&c, 49, 0));
}

/* The smallest integral gain, one LSB, still integrates: 100 steps of
 * e = 100 give ie = 100 * 100 * 2^16 * 655 in Q32, so I = 100 * 655 / 65536
 * = 0.9995 LSB, rounded 1. */
static void test_smallest_integral_gain(void)
{
    pidc_params_t p = params(0, 1, 0, FX(-100.0), FX(100.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    fx_t u = 0;
    for (int i = 0; i < 100; i++) {
        u = pidc_step(&c, FX(100.0), 0);
    }
    TEST_ASSERT_EQUAL_INT32(100, u);
}

/* The stored D saturates to Q16.16 (kd / dt = 1000, dy = +-100 m per step)
 * and the output stays within its limits. */
static void test_derivative_saturates(void)
{
    pidc_params_t p = params(0, 0, FX(10.0), FX(-100.0), FX(100.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(FX(-100.0), pidc_step(&c, 0, FX(100.0)));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, c.d_term);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(FX(100.0), pidc_step(&c, 0, FX(-100.0)));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, c.d_term);
}

/* The hold looks at P + I + D before the limit. With kd = 0.1 and dy =
 * -+0.2 per 10 ms step, D = +-2 alone is past the limits +-1. */
static void test_hold_counts_every_term(void)
{
    pidc_params_t p = params(0, FX(1.0), FX(0.1), FX(-1.0), FX(1.0));
    pidc_t c;
    /* D pushes past out_max and e > 0 pushes further: I holds at 0, even
     * for the smallest e. */
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 100; i++) {
        TEST_ASSERT_EQUAL_INT32(FX(1.0), pidc_step(&c, FX(1.0), FX(-0.2)));
    }
    TEST_ASSERT_EQUAL_INT32(0, c.i_term);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 1000; i++) {
        pidc_step(&c, 1, FX(-0.2));
    }
    TEST_ASSERT_TRUE(c.ie == 0);
    /* The same below out_min. */
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 100; i++) {
        TEST_ASSERT_EQUAL_INT32(FX(-1.0), pidc_step(&c, FX(-1.0), FX(0.2)));
    }
    TEST_ASSERT_EQUAL_INT32(0, c.i_term);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 1000; i++) {
        pidc_step(&c, -1, FX(0.2));
    }
    TEST_ASSERT_TRUE(c.ie == 0);
    /* Past a limit with e pulling back inside: 10 steps of e = -+0.5
     * integrate to I = -+0.5 * 0.01 * 10 = -+0.05. */
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 10; i++) {
        pidc_step(&c, FX(-0.5), FX(-0.2));
    }
    TEST_ASSERT_INT32_WITHIN(2, FX(-0.05), c.i_term);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 10; i++) {
        pidc_step(&c, FX(0.5), FX(0.2));
    }
    TEST_ASSERT_INT32_WITHIN(2, FX(0.05), c.i_term);

    /* I alone past out_max holds too: kp = kd = 0, ki = 1, e = 5. I stops
     * at the first step past 1.0, which is at most 1.0 + 5 * 0.01. */
    p = params(0, FX(1.0), 0, FX(-1.0), FX(1.0));
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 1000; i++) {
        pidc_step(&c, FX(5.0), 0);
    }
    TEST_ASSERT_TRUE(c.i_term > FX(1.0) && c.i_term <= FX(1.05) + 1);
}

/* Exactly at a limit the output is not past it, so the integral moves:
 * P = 1 * 1 = out_max and one step of e = 1 adds I = 0.01. */
static void test_integrates_at_the_limit(void)
{
    pidc_params_t p = params(FX(1.0), FX(1.0), 0, FX(-1.0), FX(1.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(FX(1.0), pidc_step(&c, FX(1.0), 0));
    TEST_ASSERT_INT32_WITHIN(1, FX(0.01), c.i_term);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(FX(-1.0), pidc_step(&c, FX(-1.0), 0));
    TEST_ASSERT_INT32_WITHIN(1, FX(-0.01), c.i_term);
}

/* |I| <= i_max on the negative side too. */
static void test_integral_bound_below(void)
{
    pidc_params_t p = params(FX(1.0), FX(2.0), 0, FX(-100.0), FX(100.0));
    p.i_max = FX(0.2);
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 1000; i++) {
        pidc_step(&c, FX(-5.0), 0);
    }
    TEST_ASSERT_INT32_WITHIN(1, FX(-0.2), c.i_term);
    /* And the integral leaves the bound at once when e turns: by
     * ki e dt = 2 * 5 * dt, dt being 655 LSB. */
    pidc_step(&c, FX(5.0), 0);
    TEST_ASSERT_INT32_WITHIN(1, FX(-0.2) + 10 * p.dt, c.i_term);
}

static void test_proportional(void)
{
    pidc_params_t p = params(FX(2.5), 0, 0, FX(-100.0), FX(100.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_INT32_WITHIN(1, FX(2.5), pidc_step(&c, FX_ONE, 0));
    TEST_ASSERT_INT32_WITHIN(1, FX(-5.0), pidc_step(&c, FX(-2.0), 0));
}

/* The integral is kept exactly: 1000 steps of e = 0.001 (65 LSB, whose
 * product with dt = 0.01 is below one Q16.16 LSB) add up to 0.01. */
static void test_integral_of_small_errors(void)
{
    pidc_params_t p = params(0, FX(1.0), 0, FX(-100.0), FX(100.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    fx_t e = 66; /* 0.00100708 */
    fx_t u = 0;
    for (int i = 0; i < 1000; i++) {
        u = pidc_step(&c, e, 0);
    }
    /* 1000 * 66 * 0.01 LSB = 660 LSB, dt quantised to 655/65536. */
    TEST_ASSERT_INT32_WITHIN(1, (fx_t)(((int64_t)1000 * 66 * FX(0.01) + 32768) >> 16), u);
}

static void test_output_limits_and_extremes(void)
{
    pidc_params_t p = params(FX(3.0), FX(1.0), FX(0.5), FX(-2.0), FX(1.5));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(FX(1.5), pidc_step(&c, FX_MAX, 0));
    TEST_ASSERT_EQUAL_INT32(FX(-2.0), pidc_step(&c, FX_MIN, 0));
    TEST_ASSERT_EQUAL_INT32(FX(-2.0), pidc_step(&c, 0, FX_MAX));
    TEST_ASSERT_EQUAL_INT32(FX(1.5), pidc_step(&c, FX_MAX, FX_MIN));
    rng_state = 7u;
    for (int i = 0; i < 20000; i++) {
        fx_t u = pidc_step(&c, (fx_t)rng(), (fx_t)rng());
        TEST_ASSERT_TRUE(u >= FX(-2.0) && u <= FX(1.5));
        TEST_ASSERT_TRUE(c.i_term >= -p.i_max && c.i_term <= p.i_max);
    }
    TEST_ASSERT_EQUAL_INT32(0, pidc_step(NULL, FX_ONE, 0));
}

/* Anti-windup: 1000 saturated steps with a positive error leave the
 * integral where it was, so the output leaves the limit on the first step
 * after the error changes sign. */
static void test_anti_windup(void)
{
    pidc_params_t p = params(FX(1.0), FX(2.0), 0, FX(-1.0), FX(1.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 1000; i++) {
        TEST_ASSERT_EQUAL_INT32(FX(1.0), pidc_step(&c, FX(5.0), 0));
    }
    TEST_ASSERT_EQUAL_INT32(0, c.i_term);
    fx_t u = pidc_step(&c, FX(-0.5), 0);
    /* P = -0.5 and the integral of one step, -0.5 * 0.01 * 2 = -0.01. */
    TEST_ASSERT_INT32_WITHIN(2, FX(-0.51), u);

    /* Without the hold the same run would have wound up; the bound i_max
     * still limits what an unsaturated integral can reach. */
    p.i_max = FX(0.2);
    p.out_max = FX(100.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 1000; i++) {
        pidc_step(&c, FX(5.0), 0);
    }
    TEST_ASSERT_INT32_WITHIN(1, FX(0.2), c.i_term);
}

/* Derivative on measurement: a setpoint jump (a jump of e with dy = 0) does
 * not kick D; a measurement change does, with the filter's first-order
 * response. */
static void test_derivative_on_measurement(void)
{
    pidc_params_t p = params(0, 0, FX(0.5), FX(-100.0), FX(100.0));
    pidc_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    TEST_ASSERT_EQUAL_INT32(0, pidc_step(&c, FX(10.0), 0));
    TEST_ASSERT_EQUAL_INT32(0, pidc_step(&c, FX(-10.0), 0));
    /* dy = 0.01 per 10 ms step: dy/dt = 1, D = -kd = -0.5. */
    TEST_ASSERT_INT32_WITHIN(64, FX(-0.5), pidc_step(&c, 0, FX(0.01)));

    p.d_tf = FX(0.09); /* a = 0.01 / 0.1 = 0.1 */
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    fx_t u1 = pidc_step(&c, 0, FX(0.01));
    TEST_ASSERT_INT32_WITHIN(64, FX(-0.05), u1);
    fx_t u = u1;
    for (int i = 0; i < 200; i++) {
        fx_t n = pidc_step(&c, 0, FX(0.01));
        TEST_ASSERT_TRUE(n <= u); /* monotonic approach */
        u = n;
    }
    TEST_ASSERT_INT32_WITHIN(64, FX(-0.5), u);
}

static void test_reset(void)
{
    pidc_params_t p;
    pidc_t c;
    pidc_default_params(&p, PIDC_CH_ROT);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    for (int i = 0; i < 100; i++) {
        pidc_step(&c, FX(0.3), FX(0.001));
    }
    TEST_ASSERT_NOT_EQUAL(0, c.ie);
    pidc_reset(&c);
    TEST_ASSERT_TRUE(c.ie == 0);
    TEST_ASSERT_EQUAL_INT32(0, c.p_term);
    TEST_ASSERT_EQUAL_INT32(0, c.i_term);
    TEST_ASSERT_EQUAL_INT32(0, c.d_term);
    TEST_ASSERT_EQUAL_INT32(0, c.u);
    TEST_ASSERT_INT32_WITHIN(1, fx_mul(p.kp, FX(0.3)) + (fx_t)(((int64_t)FX(0.3) * p.dt * p.ki + ((int64_t)1 << 31)) >> 32),
                             pidc_step(&c, FX(0.3), 0));
    pidc_reset(NULL);
}

/* Closed loop on an integrator: the default rotation PID turns 2 rad into
 * less than 1 mrad within 10 s. */
static void test_drives_integrator_to_zero(void)
{
    pidc_params_t p;
    pidc_t c;
    pidc_default_params(&p, PIDC_CH_ROT);
    TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
    fx_t y = 0;
    fx_t r = FX(2.0);
    fx_t y_prev = 0;
    for (int i = 0; i < 1000; i++) {
        fx_t u = pidc_step(&c, fx_sub(r, y), fx_sub(y, y_prev));
        y_prev = y;
        y = fx_add(y, fx_mul(u, p.dt));
    }
    TEST_ASSERT_INT32_WITHIN(FX(0.001), r, y);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_default_params);
    RUN_TEST(test_init_rejects_bad_params);
    RUN_TEST(test_init_parameter_bounds);
    RUN_TEST(test_terms_round_to_nearest);
    RUN_TEST(test_smallest_integral_gain);
    RUN_TEST(test_derivative_saturates);
    RUN_TEST(test_hold_counts_every_term);
    RUN_TEST(test_integrates_at_the_limit);
    RUN_TEST(test_integral_bound_below);
    RUN_TEST(test_proportional);
    RUN_TEST(test_integral_of_small_errors);
    RUN_TEST(test_output_limits_and_extremes);
    RUN_TEST(test_anti_windup);
    RUN_TEST(test_derivative_on_measurement);
    RUN_TEST(test_reset);
    RUN_TEST(test_drives_integrator_to_zero);
    return UNITY_END();
}
