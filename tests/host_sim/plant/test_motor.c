/* Unity tests of the plant's motor channel: lag, saturation, quantisation.
 * Expected values come from the analytic solution of tau w' = u - w. */
#include <math.h>

#include "plant.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static const double kTwoPi = 6.283185307179586;

static void test_no_lag_follows_command_at_once(void)
{
    const plant_motor_params_t p = {.tau = 0.0, .omega_max = 0.0, .cpr = 0};
    plant_motor_t m;
    plant_motor_init(&m);
    const double dphi = plant_motor_step(&m, &p, 12.5, 0.01);
    TEST_ASSERT_EQUAL_DOUBLE(12.5, m.omega);
    TEST_ASSERT_DOUBLE_WITHIN(1e-15, 0.125, dphi);
    TEST_ASSERT_DOUBLE_WITHIN(1e-15, 12.5, m.omega_meas);
}

static void test_lag_matches_step_response(void)
{
    const double tau = 0.05, dt = 0.001, u = 20.0;
    const plant_motor_params_t p = {.tau = tau, .omega_max = 0.0, .cpr = 0};
    plant_motor_t m;
    plant_motor_init(&m);
    for (int k = 1; k <= 300; k++) {
        plant_motor_step(&m, &p, u, dt);
        const double t = k * dt;
        const double w = u * (1.0 - exp(-t / tau));
        const double phi = u * (t - tau * (1.0 - exp(-t / tau)));
        TEST_ASSERT_DOUBLE_WITHIN(1e-9, w, m.omega);
        TEST_ASSERT_DOUBLE_WITHIN(1e-9, phi, m.angle);
    }
    /* after 6 tau: within 0.25% of the command */
    TEST_ASSERT_TRUE(fabs(m.omega - u) < 0.0025 * u);
}

static void test_lag_independent_of_step_size(void)
{
    /* The exact discretisation gives the same state at t = 0.1 s whether it
     * is reached in 1 step or in 100. */
    const plant_motor_params_t p = {.tau = 0.03, .omega_max = 0.0, .cpr = 0};
    plant_motor_t a, b;
    plant_motor_init(&a);
    plant_motor_init(&b);
    a.omega = b.omega = -4.0;
    plant_motor_step(&a, &p, 7.0, 0.1);
    for (int k = 0; k < 100; k++) {
        plant_motor_step(&b, &p, 7.0, 0.001);
    }
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, a.omega, b.omega);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, a.angle, b.angle);
}

static void test_saturation_clamps_both_signs(void)
{
    const plant_motor_params_t p = {.tau = 0.0, .omega_max = 30.0, .cpr = 0};
    plant_motor_t m;
    plant_motor_init(&m);
    plant_motor_step(&m, &p, 1000.0, 0.01);
    TEST_ASSERT_EQUAL_DOUBLE(30.0, m.omega);
    plant_motor_step(&m, &p, -1e9, 0.01);
    TEST_ASSERT_EQUAL_DOUBLE(-30.0, m.omega);
    plant_motor_step(&m, &p, -29.0, 0.01);
    TEST_ASSERT_EQUAL_DOUBLE(-29.0, m.omega);
}

static void test_saturation_with_lag_converges_to_limit(void)
{
    const plant_motor_params_t p = {.tau = 0.02, .omega_max = 10.0, .cpr = 0};
    plant_motor_t m;
    plant_motor_init(&m);
    for (int k = 0; k < 1000; k++) {
        plant_motor_step(&m, &p, 50.0, 0.001);
        TEST_ASSERT_TRUE(m.omega <= 10.0);
    }
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 10.0, m.omega);
}

static void test_non_finite_command_is_zero(void)
{
    const plant_motor_params_t p = {.tau = 0.0, .omega_max = 0.0, .cpr = 0};
    plant_motor_t m;
    plant_motor_init(&m);
    plant_motor_step(&m, &p, NAN, 0.01);
    TEST_ASSERT_EQUAL_DOUBLE(0.0, m.omega);
    plant_motor_step(&m, &p, INFINITY, 0.01);
    TEST_ASSERT_EQUAL_DOUBLE(0.0, m.omega);
}

static void test_encoder_quantises_angle(void)
{
    const int32_t cpr = 1000;
    const double dt = 0.01, q = kTwoPi / cpr;
    const plant_motor_params_t p = {.tau = 0.01, .omega_max = 0.0, .cpr = cpr};
    plant_motor_t m;
    plant_motor_init(&m);
    double sum_meas = 0.0;
    for (int k = 0; k < 500; k++) {
        const double cmd = 3.0 * sin(0.05 * k) - 0.7; /* both directions */
        const int64_t c0 = m.count;
        const double a0 = m.angle;
        plant_motor_step(&m, &p, cmd, dt);
        /* the count is the number of whole ticks below the angle */
        TEST_ASSERT_TRUE((double)m.count * q <= m.angle + 1e-12);
        TEST_ASSERT_TRUE((double)(m.count + 1) * q > m.angle);
        /* measured speed: an integer number of ticks per step, within one
         * tick per step of the true mean speed */
        const double ticks = m.omega_meas * dt / q;
        TEST_ASSERT_DOUBLE_WITHIN(1e-6, (double)(m.count - c0), ticks);
        TEST_ASSERT_TRUE(fabs(m.omega_meas - (m.angle - a0) / dt) <= q / dt + 1e-9);
        sum_meas += m.omega_meas * dt;
    }
    TEST_ASSERT_TRUE(m.count < 0); /* the offset made it go backwards overall */
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, (double)m.count * q, sum_meas);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_no_lag_follows_command_at_once);
    RUN_TEST(test_lag_matches_step_response);
    RUN_TEST(test_lag_independent_of_step_size);
    RUN_TEST(test_saturation_clamps_both_signs);
    RUN_TEST(test_saturation_with_lag_converges_to_limit);
    RUN_TEST(test_non_finite_command_is_zero);
    RUN_TEST(test_encoder_quantises_angle);
    return UNITY_END();
}
