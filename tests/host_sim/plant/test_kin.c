/* Unity tests of the plant's kinematics: J, J+ and the pose integration. */
#include <errno.h>
#include <math.h>

#include "plant.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static const double kPi = 3.141592653589793;

static plant_kin_params_t layout(double a1, double a2, double a3, double a4, double R, double r)
{
    plant_kin_params_t p = {.alpha = {a1 * kPi / 180, a2 * kPi / 180, a3 * kPi / 180, a4 * kPi / 180},
                            .mount_radius = R,
                            .wheel_radius = r};
    return p;
}

static void assert_left_inverse(const plant_kin_t *k)
{
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
            double sum = 0.0;
            for (int i = 0; i < PLANT_NUM_WHEELS; i++) {
                sum += k->Jp[a][i] * k->J[i][b];
            }
            TEST_ASSERT_DOUBLE_WITHIN(1e-12, a == b ? 1.0 : 0.0, sum);
        }
    }
}

static void test_symmetric_layout_matches_paper_eq3(void)
{
    const double R = 0.2, r = 0.05;
    const plant_kin_params_t p = layout(45, 135, 225, 315, R, r);
    plant_kin_t k;
    TEST_ASSERT_EQUAL_INT(0, plant_kin_init(&k, &p));
    assert_left_inverse(&k);
    /* Eq. 3: J+ = r/2 [-sin a_i; cos a_i; 1/(2R)] for this layout. */
    for (int i = 0; i < PLANT_NUM_WHEELS; i++) {
        TEST_ASSERT_DOUBLE_WITHIN(1e-14, -r / 2 * sin(p.alpha[i]), k.Jp[0][i]);
        TEST_ASSERT_DOUBLE_WITHIN(1e-14, r / 2 * cos(p.alpha[i]), k.Jp[1][i]);
        TEST_ASSERT_DOUBLE_WITHIN(1e-14, r / (4 * R), k.Jp[2][i]);
    }
}

static void test_inverse_then_forward_round_trips(void)
{
    const plant_kin_params_t p = layout(30, 150, 200, 330, 0.31, 0.07);
    plant_kin_t k;
    TEST_ASSERT_EQUAL_INT(0, plant_kin_init(&k, &p));
    assert_left_inverse(&k);
    const double v[3] = {1.3, -0.4, 2.2};
    double w[4], v2[3];
    plant_kin_inverse(&k, v, w);
    /* wheel 1 by hand: (-sin30 * 1.3 + cos30 * -0.4 + 0.31 * 2.2) / 0.07 */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, (-0.5 * 1.3 - 0.8660254037844386 * 0.4 + 0.31 * 2.2) / 0.07, w[0]);
    plant_kin_forward(&k, w, v2);
    for (int a = 0; a < 3; a++) {
        TEST_ASSERT_DOUBLE_WITHIN(1e-12, v[a], v2[a]);
    }
}

static void test_forward_is_least_squares(void)
{
    /* For wheel speeds that no body velocity explains, J+ w minimises
     * |J v - w|: the residual is orthogonal to the columns of J. */
    const plant_kin_params_t p = layout(10, 100, 230, 300, 0.25, 0.04);
    plant_kin_t k;
    TEST_ASSERT_EQUAL_INT(0, plant_kin_init(&k, &p));
    const double w[4] = {3.0, -1.0, 4.0, 1.5};
    double v[3], wj[4];
    plant_kin_forward(&k, w, v);
    plant_kin_inverse(&k, v, wj);
    for (int b = 0; b < 3; b++) {
        double dot = 0.0;
        for (int i = 0; i < PLANT_NUM_WHEELS; i++) {
            dot += k.J[i][b] * (wj[i] - w[i]);
        }
        TEST_ASSERT_DOUBLE_WITHIN(1e-10, 0.0, dot);
    }
}

static void test_rank_deficient_layouts_are_rejected(void)
{
    plant_kin_t k;
    plant_kin_params_t p = layout(45, 45, 45, 45, 0.2, 0.05);
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_kin_init(&k, &p));
    p = layout(0, 0, 180, 180, 0.2, 0.05); /* no wheel drives along x */
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_kin_init(&k, &p));
    p = layout(45, 135, 225, 315, 0.2, 0.0);
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_kin_init(&k, &p));
    p = layout(45, 135, 225, 315, -0.2, 0.05);
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_kin_init(&k, &p));
    p = layout(45, 135, 225, 315, 0.2, 0.05);
    p.alpha[2] = NAN;
    TEST_ASSERT_EQUAL_INT(-EINVAL, plant_kin_init(&k, &p));
}

static void test_pose_translation_is_rotated_into_world(void)
{
    double pose[3] = {1.0, 2.0, kPi / 2};
    const double v[3] = {0.5, 0.0, 0.0}; /* forward in the body frame = +y in the world */
    plant_pose_integrate(pose, v, 2.0);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 1.0, pose[0]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 3.0, pose[1]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, kPi / 2, pose[2]);
}

static void test_pose_full_circle_returns_to_start(void)
{
    double pose[3] = {0.0, 0.0, 0.0};
    const double v[3] = {1.0, 0.0, 1.0}; /* radius 1 m circle */
    plant_pose_integrate(pose, v, kPi); /* half circle in one step */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.0, pose[0]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 2.0, pose[1]);
    plant_pose_integrate(pose, v, kPi);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.0, pose[0]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.0, pose[1]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 2 * kPi, pose[2]);
}

static void test_pose_one_step_equals_many(void)
{
    const double v[3] = {0.8, -0.3, 0.45};
    double a[3] = {0.5, -1.0, 0.3}, b[3] = {0.5, -1.0, 0.3};
    plant_pose_integrate(a, v, 2.0);
    for (int i = 0; i < 2000; i++) {
        plant_pose_integrate(b, v, 0.001);
    }
    for (int i = 0; i < 3; i++) {
        TEST_ASSERT_DOUBLE_WITHIN(1e-9, a[i], b[i]);
    }
    /* tiny rotation uses the series branch; compare with the straight line */
    double c[3] = {0.0, 0.0, 0.0};
    const double vs[3] = {1.0, 0.0, 1e-9};
    plant_pose_integrate(c, vs, 1.0);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 1.0, c[0]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 0.5e-9, c[1]);
}

static void test_wrap_angle(void)
{
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, kPi, plant_wrap_angle(kPi));
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, kPi, plant_wrap_angle(-kPi));
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.5, plant_wrap_angle(0.5 + 6 * kPi));
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, -0.5, plant_wrap_angle(-0.5 - 4 * kPi));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_symmetric_layout_matches_paper_eq3);
    RUN_TEST(test_inverse_then_forward_round_trips);
    RUN_TEST(test_forward_is_least_squares);
    RUN_TEST(test_rank_deficient_layouts_are_rejected);
    RUN_TEST(test_pose_translation_is_rotated_into_world);
    RUN_TEST(test_pose_full_circle_returns_to_start);
    RUN_TEST(test_pose_one_step_equals_many);
    RUN_TEST(test_wrap_angle);
    return UNITY_END();
}
