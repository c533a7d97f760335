/* Unity tests of the motion controller (motion.h). Integer-only. */
#include <stdint.h>

#include "fw_err.h"
#include "fx.h"
#include "kin.h"
#include "motion.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static uint32_t rng_state;

static uint32_t rng(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state;
}

static motion_t m;

static void init_default(motion_ctrl_t c)
{
    motion_params_t p;
    motion_default_params(&p);
    p.ctrl = c;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
}

static motion_pose_t pose(fx_t x, fx_t y, fx_t th)
{
    motion_pose_t q = {x, y, th};
    return q;
}

static fx_t max_abs4(const fx_t w[KIN_NUM_WHEELS])
{
    fx_t r = 0;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        r = fx_max(r, fx_abs(w[i]));
    }
    return r;
}

static void test_init_rejects_bad_params(void)
{
    motion_params_t p;
    motion_default_params(&p);
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, motion_init(NULL, &p));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, motion_init(&m, NULL));
    motion_params_t q;
    q = p; q.ctrl = MOTION_CTRL_COUNT;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    q = p; q.dt = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    q = p; q.v_max = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    q = p; q.wheel_max = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    q = p; q.bls[MOTION_CH_ROT].alpha = q.bls[MOTION_CH_ROT].beta;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    q = p; q.pid[MOTION_CH_TRANS].out_min = FX(5.0);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    /* A rank-deficient layout: all wheels at the same angle. */
    q = p;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        q.kin.alpha[i] = FX(0.785398);
    }
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
}

/* The speed points at the target, rotated into the body frame by -theta. */
static void test_direction_in_body_frame(void)
{
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t tgt = pose(FX(5.0), 0, 0);
    /* Heading 0: body x is world x. */
    init_default(MOTION_CTRL_BLS);
    motion_pose_t at = pose(0, 0, 0);
    for (int i = 0; i < 50; i++) {
        motion_step(&m, &at, &tgt, NULL, w, &tm);
    }
    TEST_ASSERT_TRUE(tm.body.vx > FX(0.5));
    TEST_ASSERT_INT32_WITHIN(2, 0, tm.body.vy);
    /* Heading +90 deg: the world +x target lies along body -y. */
    init_default(MOTION_CTRL_BLS);
    motion_pose_t turned = pose(0, 0, FX_HALF_PI);
    tgt.theta = FX_HALF_PI;
    for (int i = 0; i < 50; i++) {
        motion_step(&m, &turned, &tgt, NULL, w, &tm);
    }
    TEST_ASSERT_TRUE(tm.body.vy < -FX(0.5));
    TEST_ASSERT_INT32_WITHIN(4, 0, tm.body.vx);
    TEST_ASSERT_INT32_WITHIN(1, FX(5.0), tm.dist_err);
    TEST_ASSERT_INT32_WITHIN(1, 0, tm.heading_err);
}

/* Acceleration limit from rest, velocity limit with a large feed-forward. */
static void test_velocity_and_acceleration_limits(void)
{
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    init_default(MOTION_CTRL_PID);
    motion_pose_t at = pose(0, 0, 0);
    motion_pose_t tgt = pose(FX(100.0), FX(-50.0), FX(3.0));
    motion_step(&m, &at, &tgt, NULL, w, &tm);
    TEST_ASSERT_TRUE((tm.flags & MOTION_FLAG_ACC_LIMIT) != 0);
    TEST_ASSERT_TRUE(fx_hypot(tm.body.vx, tm.body.vy) <= m.dv_max + 2);
    TEST_ASSERT_TRUE(fx_abs(tm.body.wz) <= m.dw_max);
    motion_twist_t ff = {FX(10.0), FX(10.0), FX(-20.0)};
    for (int i = 0; i < 500; i++) {
        motion_step(&m, &at, &tgt, &ff, w, &tm);
        TEST_ASSERT_TRUE(fx_hypot(tm.body.vx, tm.body.vy) <= m.p.v_max + 2);
        TEST_ASSERT_TRUE(fx_abs(tm.body.wz) <= m.p.w_max);
    }
    TEST_ASSERT_TRUE((tm.flags & MOTION_FLAG_VEL_LIMIT) != 0);
    TEST_ASSERT_INT32_WITHIN(4, m.p.v_max, fx_hypot(tm.body.vx, tm.body.vy));
    TEST_ASSERT_EQUAL_INT32(-m.p.w_max, tm.body.wz);

    /* An absurd feed-forward saturates nothing past the limit. */
    motion_twist_t huge = {FX_MAX, FX_MAX, FX_MIN};
    for (int i = 0; i < 500; i++) {
        motion_step(&m, &at, &tgt, &huge, w, &tm);
        TEST_ASSERT_TRUE(fx_hypot(tm.body.vx, tm.body.vy) <= m.p.v_max + 2);
        TEST_ASSERT_TRUE(fx_abs(tm.body.wz) <= m.p.w_max);
    }
}

/* Wheel saturation scales all four together: the ratios between wheels, and
 * so the direction of motion, are those of the unscaled command. */
static void test_wheel_scaling_keeps_direction(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.v_max = FX(5.0);
    p.a_max = FX(1000.0);
    p.alpha_max = FX(1000.0);
    p.w_max = FX(5.0);
    p.wheel_max = FX(1000.0);
    p.ctrl = MOTION_CTRL_PID; /* BLS starts with zero gains: no motion on step 1 */
    motion_t big;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&big, &p));
    p.wheel_max = FX(8.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    rng_state = 4242u;
    int scaled = 0;
    for (int k = 0; k < 200; k++) {
        fx_t wa[KIN_NUM_WHEELS];
        fx_t wb[KIN_NUM_WHEELS];
        motion_telemetry_t ta;
        motion_telemetry_t tb;
        motion_pose_t at = pose((fx_t)(rng() >> 12) - FX(8.0), (fx_t)(rng() >> 12) - FX(8.0),
                                (fx_t)(rng() >> 13));
        motion_pose_t tgt = pose((fx_t)(rng() >> 12) - FX(8.0), (fx_t)(rng() >> 12) - FX(8.0),
                                 (fx_t)(rng() >> 13));
        motion_reset(&big);
        motion_reset(&m);
        motion_step(&big, &at, &tgt, NULL, wa, &ta);
        motion_step(&m, &at, &tgt, NULL, wb, &tb);
        fx_t ma = max_abs4(wa);
        TEST_ASSERT_TRUE(max_abs4(wb) <= p.wheel_max);
        if (ma > p.wheel_max) {
            scaled++;
            TEST_ASSERT_TRUE((tb.flags & MOTION_FLAG_WHEEL_SCALE) != 0);
            /* The largest wheel lands on the limit (the Q32 ratio rounds down). */
            TEST_ASSERT_INT32_WITHIN(1, p.wheel_max, max_abs4(wb));
            /* wb_i / wheel_max = wa_i / max|wa|, to the rounding of one LSB. */
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                int64_t lhs = (int64_t)wb[i] * ma;
                int64_t rhs = (int64_t)wa[i] * p.wheel_max;
                int64_t diff = lhs > rhs ? lhs - rhs : rhs - lhs;
                TEST_ASSERT_TRUE(diff <= 2 * (int64_t)ma);
            }
            /* The body command is scaled with the wheels. */
            TEST_ASSERT_INT32_WITHIN(2, (fx_t)((int64_t)ta.body.vx * p.wheel_max / ma), tb.body.vx);
            TEST_ASSERT_INT32_WITHIN(2, (fx_t)((int64_t)ta.body.vy * p.wheel_max / ma), tb.body.vy);
        } else {
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                TEST_ASSERT_EQUAL_INT32(wa[i], wb[i]);
            }
        }
    }
    TEST_ASSERT_TRUE(scaled > 100);
}

/* Extreme and hostile inputs: no UB (the suite runs under UBSan), wheel
 * speeds bounded, and NULLs tolerated. */
static void test_extreme_inputs(void)
{
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    const fx_t vals[] = {FX_MIN, FX_MIN + 1, -FX_ONE, 0, 1, FX_ONE, FX_MAX - 1, FX_MAX};
    const int n = (int)(sizeof vals / sizeof vals[0]);
    for (int c = 0; c < MOTION_CTRL_COUNT; c++) {
        init_default((motion_ctrl_t)c);
        for (int a = 0; a < n; a++) {
            for (int b = 0; b < n; b++) {
                motion_pose_t at = pose(vals[a], vals[b], vals[(a + b) % n]);
                motion_pose_t tgt = pose(vals[b], vals[a], vals[(a * 3 + b) % n]);
                motion_twist_t ff = {vals[(a + 1) % n], vals[(b + 2) % n], vals[(a + b + 3) % n]};
                motion_step(&m, &at, &tgt, &ff, w, &tm);
                TEST_ASSERT_TRUE(max_abs4(w) <= m.p.wheel_max);
                motion_step(&m, &at, &tgt, NULL, w, NULL);
                TEST_ASSERT_TRUE(max_abs4(w) <= m.p.wheel_max);
            }
        }
    }
    motion_pose_t z = pose(0, 0, 0);
    w[0] = FX_ONE;
    motion_step(&m, NULL, &z, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT32(0, w[0]);
    motion_step(NULL, &z, &z, NULL, w, &tm);
    motion_step(&m, &z, &z, NULL, NULL, &tm);
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, motion_set_controller(NULL, MOTION_CTRL_PID));
    motion_reset(NULL);
}

/* At the target, nothing moves. */
static void test_at_target_is_still(void)
{
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    for (int c = 0; c < MOTION_CTRL_COUNT; c++) {
        init_default((motion_ctrl_t)c);
        motion_pose_t at = pose(FX(3.0), FX(-2.0), FX(1.0));
        motion_step(&m, &at, &at, NULL, w, &tm);
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            TEST_ASSERT_EQUAL_INT32(0, w[i]);
        }
        TEST_ASSERT_EQUAL_INT32(0, tm.dist_err);
    }
}

/* Run-time switching through the table; the new controller starts fresh. */
static void test_controller_switching(void)
{
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    init_default(MOTION_CTRL_BLS);
    motion_pose_t at = pose(0, 0, 0);
    motion_pose_t tgt = pose(FX(4.0), FX(3.0), FX(1.0));
    for (int i = 0; i < 100; i++) {
        motion_step(&m, &at, &tgt, NULL, w, &tm);
    }
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_BLS, tm.ctrl);
    TEST_ASSERT_TRUE(tm.si[MOTION_CH_TRANS] > 0 && tm.rew[MOTION_CH_TRANS] > 0);
    fx_t learnt = m.bls[MOTION_CH_TRANS].g_a;
    TEST_ASSERT_TRUE(learnt > 0);

    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_set_controller(&m, MOTION_CTRL_COUNT));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_set_controller(&m, (motion_ctrl_t)-1));
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_BLS, m.ctrl);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_set_controller(&m, MOTION_CTRL_PID));
    motion_twist_t before = m.prev_cmd;
    motion_step(&m, &at, &tgt, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, tm.ctrl);
    TEST_ASSERT_EQUAL_INT32(0, tm.si[MOTION_CH_TRANS]);
    /* PID's output: P + I + D of the fresh PID; the command stays continuous. */
    TEST_ASSERT_TRUE(fx_hypot(fx_sub(m.prev_cmd.vx, before.vx), fx_sub(m.prev_cmd.vy, before.vy)) <=
                     m.dv_max + 2);
    /* Switching back resets the BLS to its initial gains. */
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_set_controller(&m, MOTION_CTRL_BLS));
    TEST_ASSERT_EQUAL_INT32(m.p.bls[MOTION_CH_TRANS].g_a_init, m.bls[MOTION_CH_TRANS].g_a);
    /* Selecting the running controller changes nothing. */
    for (int i = 0; i < 10; i++) {
        motion_step(&m, &at, &tgt, NULL, w, &tm);
    }
    learnt = m.bls[MOTION_CH_TRANS].g_a;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_set_controller(&m, MOTION_CTRL_BLS));
    TEST_ASSERT_EQUAL_INT32(learnt, m.bls[MOTION_CH_TRANS].g_a);
}

/* Closed loop in fixed point with the core's own forward kinematics as the
 * plant: both controllers bring the paper's task, (0,0,0) to
 * (12 m, 11 m, 2 pi / 3), within 1 cm and 0.01 rad in 20 s. */
static void test_closed_loop_point_to_point(void)
{
    for (int c = 0; c < MOTION_CTRL_COUNT; c++) {
        init_default((motion_ctrl_t)c);
        motion_pose_t at = pose(0, 0, 0);
        motion_pose_t tgt = pose(FX(12.0), FX(11.0), FX(2.0943951));
        fx_t w[KIN_NUM_WHEELS];
        motion_telemetry_t tm;
        for (int k = 0; k < 2000; k++) {
            motion_step(&m, &at, &tgt, NULL, w, &tm);
            fx_t vx, vy, wz;
            TEST_ASSERT_EQUAL_INT(FW_OK, kin_forward(&m.kin, w, &vx, &vy, &wz));
            fx_t cs = fx_cos(at.theta);
            fx_t sn = fx_sin(at.theta);
            at.x = fx_add(at.x, fx_mul(fx_sub(fx_mul(cs, vx), fx_mul(sn, vy)), m.p.dt));
            at.y = fx_add(at.y, fx_mul(fx_add(fx_mul(sn, vx), fx_mul(cs, vy)), m.p.dt));
            at.theta = fx_add(at.theta, fx_mul(wz, m.p.dt));
        }
        TEST_ASSERT_INT32_WITHIN(FX(0.01), FX(12.0), at.x);
        TEST_ASSERT_INT32_WITHIN(FX(0.01), FX(11.0), at.y);
        TEST_ASSERT_INT32_WITHIN(FX(0.01), FX(2.0943951), at.theta);
    }
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_init_rejects_bad_params);
    RUN_TEST(test_direction_in_body_frame);
    RUN_TEST(test_velocity_and_acceleration_limits);
    RUN_TEST(test_wheel_scaling_keeps_direction);
    RUN_TEST(test_extreme_inputs);
    RUN_TEST(test_at_target_is_still);
    RUN_TEST(test_controller_switching);
    RUN_TEST(test_closed_loop_point_to_point);
    return UNITY_END();
}
