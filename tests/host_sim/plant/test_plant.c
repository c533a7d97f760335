/* Unity tests of the whole plant: noise statistics, determinism, a drive. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "plant.h"
#include "rng.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static void test_rng_same_seed_same_stream(void)
{
    rng_t a, b, c;
    rng_seed(&a, 42);
    rng_seed(&b, 42);
    rng_seed(&c, 43);
    int differ = 0;
    for (int i = 0; i < 1000; i++) {
        const uint64_t x = rng_next(&a);
        TEST_ASSERT_TRUE(x == rng_next(&b));
        differ += x != rng_next(&c);
    }
    TEST_ASSERT_EQUAL_INT(1000, differ);
}

static void test_rng_normal_moments(void)
{
    rng_t r;
    rng_seed(&r, 7);
    const int n = 200000;
    double sum = 0.0, sum2 = 0.0, sum4 = 0.0;
    for (int i = 0; i < n; i++) {
        const double x = rng_normal(&r);
        TEST_ASSERT_TRUE(isfinite(x));
        sum += x;
        sum2 += x * x;
        sum4 += x * x * x * x;
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    /* standard errors: mean 1/sqrt(n) = 0.0022, variance sqrt(2/n) = 0.0032, */
    /* fourth moment sqrt(96/n) = 0.022; bounds at about 5 sigma */
    TEST_ASSERT_DOUBLE_WITHIN(0.011, 0.0, mean);
    TEST_ASSERT_DOUBLE_WITHIN(0.016, 1.0, var);
    TEST_ASSERT_DOUBLE_WITHIN(0.11, 3.0, sum4 / n);
}

static void test_rng_uniform_never_zero(void)
{
    rng_t r;
    rng_seed(&r, 0);
    for (int i = 0; i < 100000; i++) {
        const double u = rng_uniform(&r);
        TEST_ASSERT_TRUE(u > 0.0 && u <= 1.0);
    }
}

static void test_noise_is_relative_to_displacement(void)
{
    plant_params_t p;
    plant_default_params(&p);
    p.noise.rel = 0.03;
    plant_t s;
    TEST_ASSERT_EQUAL_INT(0, plant_init(&s, &p));
    s.pose[0] = 10.0; /* 10 m from the start along x, 0 along y */
    s.pose[1] = 0.0;
    s.pose[2] = 2.0;
    const int n = 20000;
    double sx = 0.0, sx2 = 0.0, st2 = 0.0;
    for (int i = 0; i < n; i++) {
        plant_measure(&s);
        const double ex = s.pose_meas[0] - 10.0;
        sx += ex;
        sx2 += ex * ex;
        st2 += (s.pose_meas[2] - 2.0) * (s.pose_meas[2] - 2.0);
        TEST_ASSERT_EQUAL_DOUBLE(0.0, s.pose_meas[1]);
    }
    TEST_ASSERT_DOUBLE_WITHIN(0.3 * 0.05, 0.3, sqrt(sx2 / n)); /* 3% of 10 m */
    TEST_ASSERT_DOUBLE_WITHIN(0.3 * 0.04, 0.0, sx / n);
    TEST_ASSERT_DOUBLE_WITHIN(0.06 * 0.05, 0.06, sqrt(st2 / n)); /* 3% of 2 rad */
}

static void test_noise_floor_and_off(void)
{
    plant_params_t p;
    plant_default_params(&p);
    p.noise.rel = 0.0;
    plant_t s;
    TEST_ASSERT_EQUAL_INT(0, plant_init(&s, &p));
    s.pose[0] = 3.0;
    plant_measure(&s);
    TEST_ASSERT_EQUAL_DOUBLE(3.0, s.pose_meas[0]);
    p.noise.abs_xy = 0.01;
    TEST_ASSERT_EQUAL_INT(0, plant_init(&s, &p));
    double sy2 = 0.0;
    for (int i = 0; i < 10000; i++) {
        plant_measure(&s);
        sy2 += s.pose_meas[1] * s.pose_meas[1];
        TEST_ASSERT_EQUAL_DOUBLE(0.0, s.pose_meas[2]);
    }
    TEST_ASSERT_DOUBLE_WITHIN(0.0006, 0.01, sqrt(sy2 / 10000));
}

static void test_bad_params_rejected(void)
{
    plant_params_t p;
    plant_t s;
    plant_default_params(&p);
    p.dt = 0.0;
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_init(&s, &p));
    plant_default_params(&p);
    p.motor.tau = -1.0;
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_init(&s, &p));
    plant_default_params(&p);
    p.noise.rel = -0.03;
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_init(&s, &p));
    plant_default_params(&p);
    p.pose0[1] = NAN;
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_init(&s, &p));
    plant_default_params(&p);
    p.kin.alpha[1] = p.kin.alpha[0];
    p.kin.alpha[3] = p.kin.alpha[2];
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_init(&s, &p));
}

static void test_drive_reaches_commanded_velocity(void)
{
    /* Command the wheel speeds of a body twist; after the lag has settled the
     * plant moves with that twist. */
    plant_params_t p;
    plant_default_params(&p);
    p.motor.cpr = 0;
    p.pose0[2] = 0.4;
    plant_t s;
    TEST_ASSERT_EQUAL_INT(0, plant_init(&s, &p));
    const double v[3] = {0.6, 0.2, 0.0};
    double w[4];
    plant_kin_inverse(&s.kin, v, w);
    for (int k = 0; k < 200; k++) {
        plant_step(&s, w);
    }
    for (int a = 0; a < 3; a++) {
        TEST_ASSERT_DOUBLE_WITHIN(1e-9, v[a], s.vel_body[a]);
    }
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 2.0, s.t);
    TEST_ASSERT_EQUAL_INT64(200, s.step);
    /* heading unchanged; displacement along the rotated body velocity, less
     * the lag's lost distance tau * |v| */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.4, s.pose[2]);
    const double speed = hypot(v[0], v[1]);
    const double dist = hypot(s.pose[0], s.pose[1]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-6, speed * (2.0 - p.motor.tau), dist);
    const double dir = atan2(s.pose[1], s.pose[0]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 0.4 + atan2(v[1], v[0]), dir);
}

static void test_same_seed_same_run(void)
{
    plant_params_t p;
    plant_default_params(&p);
    p.seed = 99;
    plant_t a, b;
    TEST_ASSERT_EQUAL_INT(0, plant_init(&a, &p));
    TEST_ASSERT_EQUAL_INT(0, plant_init(&b, &p));
    const double w[4] = {5.0, -3.0, 2.0, 8.0};
    for (int k = 0; k < 500; k++) {
        plant_measure(&a);
        plant_measure(&b);
        plant_step(&a, w);
        plant_step(&b, w);
    }
    TEST_ASSERT_EQUAL_MEMORY(a.pose, b.pose, sizeof(a.pose));
    TEST_ASSERT_EQUAL_MEMORY(a.pose_meas, b.pose_meas, sizeof(a.pose_meas));
    p.seed = 100;
    TEST_ASSERT_EQUAL_INT(0, plant_init(&b, &p));
    for (int k = 0; k < 500; k++) {
        plant_measure(&b);
        plant_step(&b, w);
    }
    TEST_ASSERT_EQUAL_MEMORY(a.pose, b.pose, sizeof(a.pose)); /* noise does not act on the truth */
    TEST_ASSERT_TRUE(memcmp(a.pose_meas, b.pose_meas, sizeof(a.pose_meas)) != 0);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_rng_same_seed_same_stream);
    RUN_TEST(test_rng_normal_moments);
    RUN_TEST(test_rng_uniform_never_zero);
    RUN_TEST(test_noise_is_relative_to_displacement);
    RUN_TEST(test_noise_floor_and_off);
    RUN_TEST(test_bad_params_rejected);
    RUN_TEST(test_drive_reaches_commanded_velocity);
    RUN_TEST(test_same_seed_same_run);
    return UNITY_END();
}
