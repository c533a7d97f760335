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

/* The defaults are docs/controller.md's: the motion limits, and each
 * channel's BLS and PID defaults. */
static void test_default_params(void)
{
    motion_params_t p;
    motion_default_params(&p);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_BLS, p.ctrl);
    TEST_ASSERT_EQUAL_INT32(FX(0.01), p.dt);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), p.v_max);
    TEST_ASSERT_EQUAL_INT32(FX(1.5), p.w_max);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), p.a_max);
    TEST_ASSERT_EQUAL_INT32(FX(4.0), p.alpha_max);
    TEST_ASSERT_EQUAL_INT32(FX(50.0), p.wheel_max);
    TEST_ASSERT_EQUAL_INT32(FX(1.8), p.bls[MOTION_CH_TRANS].out_max);
    TEST_ASSERT_EQUAL_INT32(FX(1.5), p.bls[MOTION_CH_ROT].out_max);
    TEST_ASSERT_EQUAL_INT32(FX(1.0), p.pid[MOTION_CH_TRANS].kp);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), p.pid[MOTION_CH_ROT].kp);
    motion_default_params(NULL);
}

/* Every limit must be positive (one LSB is enough), dt at most 1 s; dt is
 * copied into both controllers of both channels, and the per-step limits
 * are a_max dt and alpha_max dt. */
static void test_init_limits_and_copies(void)
{
    motion_params_t p;
    motion_default_params(&p);
    motion_params_t q;
    fx_t *lims[] = {&q.dt, &q.v_max, &q.w_max, &q.a_max, &q.alpha_max, &q.wheel_max};
    for (unsigned i = 0; i < sizeof lims / sizeof lims[0]; i++) {
        q = p;
        *lims[i] = 0;
        TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
        *lims[i] = -1;
        TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
        *lims[i] = 1;
        TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &q));
    }
    q = p;
    q.dt = FX_ONE;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &q));
    q.dt = FX_ONE + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, motion_init(&m, &q));
    q.dt = FX(0.02);
    q.ctrl = MOTION_CTRL_PID;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &q));
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, m.ctrl);
    for (int c = 0; c < MOTION_CH_COUNT; c++) {
        TEST_ASSERT_EQUAL_INT32(FX(0.02), m.p.bls[c].dt);
        TEST_ASSERT_EQUAL_INT32(FX(0.02), m.p.pid[c].dt);
        TEST_ASSERT_EQUAL_INT32(FX(0.02), m.bls[c].p.dt);
        TEST_ASSERT_EQUAL_INT32(FX(0.02), m.pid[c].p.dt);
    }
    /* 2 m/s^2 * 0.02 s and 4 rad/s^2 * 0.02 s. */
    TEST_ASSERT_INT32_WITHIN(1, FX(0.04), m.dv_max);
    TEST_ASSERT_INT32_WITHIN(1, FX(0.08), m.dw_max);
}

/* Reset forgets the previous pose and command and resets both controllers,
 * the one not running too. */
static void test_reset_forgets_everything(void)
{
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t tgt = pose(FX(4.0), FX(3.0), FX(1.0));
    init_default(MOTION_CTRL_BLS);
    for (int i = 0; i < 50; i++) {
        motion_pose_t at = pose(FX(0.01) * i, 0, 0);
        motion_step(&m, &at, &tgt, NULL, w, &tm);
    }
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_set_controller(&m, MOTION_CTRL_PID));
    for (int i = 0; i < 50; i++) {
        motion_pose_t at = pose(FX(0.5), FX(0.01) * i, FX(0.01) * i);
        motion_step(&m, &at, &tgt, NULL, w, &tm);
    }
    TEST_ASSERT_TRUE(m.bls[MOTION_CH_TRANS].g_a > 0);
    TEST_ASSERT_TRUE(m.pid[MOTION_CH_ROT].ie != 0);
    motion_reset(&m);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, m.ctrl);
    for (int c = 0; c < MOTION_CH_COUNT; c++) {
        TEST_ASSERT_EQUAL_INT32(m.p.bls[c].g_a_init, m.bls[c].g_a);
        TEST_ASSERT_EQUAL_INT32(m.p.bls[c].g_ofc_init, m.bls[c].g_ofc);
        TEST_ASSERT_EQUAL_INT32(0, m.bls[c].mo_int);
        TEST_ASSERT_TRUE(m.pid[c].ie == 0);
        TEST_ASSERT_EQUAL_INT32(0, m.pid[c].d_term);
    }
    TEST_ASSERT_EQUAL_INT32(0, m.prev_pose.x);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_pose.y);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_pose.theta);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_cmd.vx);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_cmd.vy);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_cmd.wz);
    TEST_ASSERT_EQUAL_UINT8(0, m.have_prev);
}

/* The telemetry carries each BLS channel's SI, Rew and MO, and under PID
 * zeros and the PID output. */
static void test_telemetry_per_controller(void)
{
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(0, 0, 0);
    motion_pose_t tgt = pose(FX(4.0), FX(3.0), FX(1.0));
    init_default(MOTION_CTRL_BLS);
    for (int i = 0; i < 5; i++) {
        motion_step(&m, &at, &tgt, NULL, w, &tm);
    }
    for (int c = 0; c < MOTION_CH_COUNT; c++) {
        TEST_ASSERT_TRUE(m.bls[c].si > 0);
        TEST_ASSERT_EQUAL_INT32(m.bls[c].si, tm.si[c]);
        TEST_ASSERT_EQUAL_INT32(m.bls[c].rew, tm.rew[c]);
        TEST_ASSERT_EQUAL_INT32(m.bls[c].mo, tm.mo[c]);
    }
    TEST_ASSERT_EQUAL_INT32(m.bls[MOTION_CH_TRANS].u, tm.cmd[MOTION_CH_TRANS]);
    TEST_ASSERT_EQUAL_INT32(m.bls[MOTION_CH_ROT].u, tm.cmd[MOTION_CH_ROT]);
    init_default(MOTION_CTRL_PID);
    motion_step(&m, &at, &tgt, NULL, w, &tm);
    for (int c = 0; c < MOTION_CH_COUNT; c++) {
        TEST_ASSERT_EQUAL_INT32(0, tm.si[c]);
        TEST_ASSERT_EQUAL_INT32(0, tm.rew[c]);
        TEST_ASSERT_EQUAL_INT32(m.pid[c].u, tm.mo[c]);
        TEST_ASSERT_EQUAL_INT32(m.pid[c].u, tm.cmd[c]);
    }
}

/* The PID's translation D is taken on the progress towards the target,
 * (m . d) / |d| rounded to nearest. With kd = dt, kd / dt is exactly 1 and
 * d_tf = 0 leaves D unfiltered, so D = -progress to the LSB. The target
 * is (3 m, 4 m) away after each move, so |d| = 5 m and a move (mx, my) LSB
 * makes progress (3 mx + 4 my) / 5 LSB. */
static void test_pid_derivative_on_progress(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.ctrl = MOTION_CTRL_PID;
    p.pid[MOTION_CH_TRANS].kp = 0;
    p.pid[MOTION_CH_TRANS].ki = 0;
    p.pid[MOTION_CH_TRANS].kd = p.dt;
    p.pid[MOTION_CH_TRANS].d_tf = 0;
    p.pid[MOTION_CH_TRANS].out_min = FX(-1.0);
    static const struct {
        fx_t mx, my, d;
    } moves[] = {
        {1, 0, -1}, /* 3/5 = 0.6 rounds to 1 */
        {-1, 1, 0}, /* 1/5 = 0.2 rounds to 0 */
        {-1, 0, 1}, /* -0.6 rounds to -1 */
        {1, -1, 0}, /* -0.2 rounds to 0 */
        {7, 1, -5}, /* 25/5 = 5 exactly */
        {0, 0, 0},  /* no move, no progress */
    };
    /* At the target there is no direction, so no progress; one LSB away the
     * progress is the move along that LSB. */
    {
        motion_pose_t a = pose(FX(1.0), FX(1.0), 0);
        motion_pose_t b = pose(FX(1.0) + 5, FX(1.0), 0);
        fx_t w0[KIN_NUM_WHEELS];
        motion_telemetry_t t0;
        TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
        motion_step(&m, &a, &b, NULL, w0, &t0);
        motion_step(&m, &b, &b, NULL, w0, &t0);
        TEST_ASSERT_EQUAL_INT32(0, m.pid[MOTION_CH_TRANS].d_term);
        motion_pose_t c = pose(b.x + 1, b.y, 0);
        TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
        motion_step(&m, &a, &c, NULL, w0, &t0);
        motion_step(&m, &b, &c, NULL, w0, &t0);
        TEST_ASSERT_EQUAL_INT32(1, t0.dist_err);
        TEST_ASSERT_EQUAL_INT32(-5, m.pid[MOTION_CH_TRANS].d_term);
    }
    /* The rotation's D is on the heading change: with kd = dt, D = -3 LSB
     * for a turn of +3 LSB. */
    {
        motion_params_t q = p;
        q.pid[MOTION_CH_ROT].kp = 0;
        q.pid[MOTION_CH_ROT].ki = 0;
        q.pid[MOTION_CH_ROT].kd = q.dt;
        q.pid[MOTION_CH_ROT].d_tf = 0;
        TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &q));
        motion_pose_t a = pose(0, 0, FX(0.5));
        motion_pose_t b = pose(0, 0, FX(0.5) + 3);
        motion_pose_t tgt = pose(0, 0, FX(1.0));
        fx_t w0[KIN_NUM_WHEELS];
        motion_telemetry_t t0;
        motion_step(&m, &a, &tgt, NULL, w0, &t0);
        motion_step(&m, &b, &tgt, NULL, w0, &t0);
        TEST_ASSERT_EQUAL_INT32(-3, m.pid[MOTION_CH_ROT].d_term);
    }
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    for (unsigned i = 0; i < sizeof moves / sizeof moves[0]; i++) {
        TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
        motion_pose_t a = pose(FX(1.0), FX(1.0), 0);
        motion_pose_t b = pose(FX(1.0) + moves[i].mx, FX(1.0) + moves[i].my, 0);
        motion_pose_t tgt = pose(b.x + FX(3.0), b.y + FX(4.0), 0);
        motion_step(&m, &a, &tgt, NULL, w, &tm);
        /* The first step has no previous pose: no progress. */
        TEST_ASSERT_EQUAL_INT32(0, m.pid[MOTION_CH_TRANS].d_term);
        TEST_ASSERT_EQUAL_INT32(0, m.pid[MOTION_CH_ROT].d_term);
        motion_step(&m, &b, &tgt, NULL, w, &tm);
        TEST_ASSERT_EQUAL_INT32(FX(5.0), tm.dist_err);
        TEST_ASSERT_EQUAL_INT32(moves[i].d, m.pid[MOTION_CH_TRANS].d_term);
        /* With out_min = -1 the PID output is D itself, but the speed s is
         * never negative; one LSB is one LSB. */
        TEST_ASSERT_EQUAL_INT32(moves[i].d > 0 ? moves[i].d : 0, tm.cmd[MOTION_CH_TRANS]);
    }
}

/* The speed s along (dx, dy) / d is exact to the rounding: with the
 * translation PID's output at its limit 1.8 m/s (117965 LSB) and the target
 * (3 m, 4 m) away, v = s (3, 4) / 5 = (70779, 94372) LSB exactly. */
static void test_speed_along_the_direction(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.ctrl = MOTION_CTRL_PID;
    p.a_max = FX(1000.0);
    p.pid[MOTION_CH_TRANS].kp = FX(100.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    TEST_ASSERT_EQUAL_INT32(117965, FX(1.8));
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(FX(1.0), FX(-2.0), 0);
    motion_pose_t tgt = pose(FX(4.0), FX(2.0), 0);
    motion_step(&m, &at, &tgt, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT32(FX(1.8), tm.cmd[MOTION_CH_TRANS]);
    TEST_ASSERT_EQUAL_INT32(70779, tm.body.vx);
    TEST_ASSERT_EQUAL_INT32(94372, tm.body.vy);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    /* Away from the target, with the same vectors mirrored. */
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    tgt = pose(FX(-2.0), FX(-6.0), 0);
    motion_step(&m, &at, &tgt, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT32(-70779, tm.body.vx);
    TEST_ASSERT_EQUAL_INT32(-94372, tm.body.vy);
    /* Speeds whose exact components s 3/5 and s 4/5 end in .6 and .8 LSB
     * (s = 1 mod 5), .2 and .6 (s = 2 mod 5), or .8 and .4 (s = 3 mod 5):
     * each rounds to the nearest. */
    static const fx_t speeds[] = {117966, 117967, 117968};
    for (int i = 0; i < 3; i++) {
        p.pid[MOTION_CH_TRANS].out_max = speeds[i];
        TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
        tgt = pose(FX(4.0), FX(2.0), 0);
        motion_step(&m, &at, &tgt, NULL, w, &tm);
        TEST_ASSERT_EQUAL_INT32(speeds[i], tm.cmd[MOTION_CH_TRANS]);
        TEST_ASSERT_EQUAL_INT32((speeds[i] * 6 + 5) / 10, tm.body.vx);
        TEST_ASSERT_EQUAL_INT32((speeds[i] * 8 + 5) / 10, tm.body.vy);
    }
}

/* Nothing commanded: the BLS's first step outputs 0 (its gains start at
 * 0), so the command is the feed-forward alone, and exactly on a limit is
 * not past it: no flag, nothing scaled. */
static void test_limits_act_only_past_the_limit(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.a_max = FX(1000.0);
    p.alpha_max = FX(1000.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(0, 0, 0);
    motion_pose_t tgt = pose(FX(5.0), 0, 0);
    motion_step(&m, &at, &tgt, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT32(0, tm.cmd[MOTION_CH_TRANS]);
    TEST_ASSERT_EQUAL_INT32(0, tm.body.vx);
    TEST_ASSERT_EQUAL_INT32(0, tm.body.vy);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);

    /* |v| one hair above v_max rounds to v_max: kept as it is, flagged. */
    motion_twist_t ff = {FX(2.0), 1, FX(1.5)};
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), tm.body.vx);
    TEST_ASSERT_EQUAL_INT32(1, tm.body.vy);
    TEST_ASSERT_EQUAL_INT32(FX(1.5), tm.body.wz);
    TEST_ASSERT_EQUAL_UINT32(MOTION_FLAG_VEL_LIMIT, tm.flags);
    /* Exactly w_max, and v below v_max: no flag. */
    ff.vx = FX(1.0);
    ff.vy = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(FX(1.5), tm.body.wz);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    /* Past w_max alone sets the flag too. */
    ff.wz = FX(1.5) + 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(FX(1.5), tm.body.wz);
    TEST_ASSERT_EQUAL_UINT32(MOTION_FLAG_VEL_LIMIT, tm.flags);
    /* Past v_max alone as well. */
    ff.vx = FX(3.0);
    ff.wz = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_UINT32(MOTION_FLAG_VEL_LIMIT, tm.flags);

    /* The yaw acceleration limit: a step of exactly -dw_max from rest is
     * allowed, one LSB more is limited. */
    motion_default_params(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    motion_twist_t turn = {0, 0, -m.dw_max};
    motion_step(&m, &at, &at, &turn, w, &tm);
    TEST_ASSERT_EQUAL_INT32(-m.dw_max, tm.body.wz);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    turn.wz = -2 * m.dw_max - 1;
    motion_step(&m, &at, &at, &turn, w, &tm);
    TEST_ASSERT_EQUAL_INT32(-2 * m.dw_max, tm.body.wz);
    TEST_ASSERT_EQUAL_UINT32(MOTION_FLAG_ACC_LIMIT, tm.flags);
}

/* The rotation into the body frame is rounded once: b = round((v . (cos,
 * sin)) / 2^16) with the cosine and sine of fx_sincos, checked exactly for
 * a heading of 0.7 rad. */
static void test_body_frame_rounded_once(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.a_max = FX(1000.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(0, 0, FX(0.7));
    motion_twist_t ff = {FX(0.6) + 3, FX(-0.45) + 7, 0};
    motion_step(&m, &at, &at, &ff, w, &tm);
    fx_t sn;
    fx_t c;
    fx_sincos(at.theta, &sn, &c);
    int64_t bx = ((int64_t)ff.vx * c + (int64_t)ff.vy * sn + 0x8000) >> 16;
    int64_t by = ((int64_t)ff.vy * c - (int64_t)ff.vx * sn + 0x8000) >> 16;
    TEST_ASSERT_EQUAL_INT32((fx_t)bx, tm.body.vx);
    TEST_ASSERT_EQUAL_INT32((fx_t)by, tm.body.vy);
}

/* Exactly on the yaw-rate limit from below, or a change of exactly dv_max,
 * is not past the limit; a change one hair above dv_max that rounds to it
 * is flagged and kept. */
static void test_limits_exactly_reached(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.alpha_max = FX(1000.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(0, 0, 0);
    motion_twist_t ff = {0, 0, -p.w_max};
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(-p.w_max, tm.body.wz);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    motion_params_t slow;
    motion_default_params(&slow); /* dw_max = 4 rad/s^2 * 10 ms, below w_max */
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &slow));
    ff = (motion_twist_t){0, 0, m.dw_max};
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(m.dw_max, tm.body.wz);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    motion_params_t fast = p;
    fast.a_max = FX(1000.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &fast));
    ff = (motion_twist_t){p.v_max, 0, 0}; /* exactly v_max */
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(p.v_max, tm.body.vx);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    /* The largest wheel exactly at wheel_max is not scaled. */
    fast.wheel_max = max_abs4(w);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &fast));
    fx_t w2[KIN_NUM_WHEELS];
    motion_step(&m, &at, &at, &ff, w2, &tm);
    TEST_ASSERT_EQUAL_INT32_ARRAY(w, w2, KIN_NUM_WHEELS);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    ff = (motion_twist_t){m.dv_max, 0, 0};
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(m.dv_max, tm.body.vx);
    TEST_ASSERT_EQUAL_UINT32(0, tm.flags);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    ff = (motion_twist_t){m.dv_max, 1, 0};
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(m.dv_max, tm.body.vx);
    TEST_ASSERT_EQUAL_INT32(1, tm.body.vy);
    TEST_ASSERT_EQUAL_UINT32(MOTION_FLAG_ACC_LIMIT, tm.flags);
}

/* The acceleration limit scales the change as a vector, rounded to
 * nearest: from rest towards (0.6, 0.8) m/s the first step is dv_max (3, 4) / 5,
 * exact when dv_max is a multiple of 5 LSB. */
static void test_acceleration_limit_scales_the_change(void)
{
    init_default(MOTION_CTRL_BLS);
    TEST_ASSERT_EQUAL_INT32(0, m.dv_max % 5);
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(0, 0, 0);
    motion_twist_t ff = {FX(0.6), FX(0.8), 0};
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_EQUAL_INT32(m.dv_max / 5 * 3, tm.body.vx);
    TEST_ASSERT_EQUAL_INT32(m.dv_max / 5 * 4, tm.body.vy);
    TEST_ASSERT_EQUAL_UINT32(MOTION_FLAG_ACC_LIMIT, tm.flags);
    /* A change whose scaled components are not whole LSBs: each is the
     * integer nearest to dv_max a / |a|, checked exactly as
     * (2 e - 1)^2 |a|^2 <= (2 dv_max a)^2 < (2 e + 1)^2 |a|^2. */
    init_default(MOTION_CTRL_BLS);
    motion_twist_t odd = {30133, 52429, 0};
    motion_step(&m, &at, &at, &odd, w, &tm);
    const int64_t n2 = (int64_t)odd.vx * odd.vx + (int64_t)odd.vy * odd.vy;
    const fx_t comp[2] = {odd.vx, odd.vy};
    const fx_t got[2] = {tm.body.vx, tm.body.vy};
    for (int i = 0; i < 2; i++) {
        int64_t e = got[i];
        int64_t t = 2 * (int64_t)m.dv_max * comp[i];
        TEST_ASSERT_TRUE((2 * e - 1) * (2 * e - 1) * n2 <= t * t);
        TEST_ASSERT_TRUE(t * t < (2 * e + 1) * (2 * e + 1) * n2);
    }
}

/* A wheel speed of exactly -32768 rad/s is not a saturation of the
 * kinematics, and wheel scaling takes its magnitude as the largest: R / r =
 * 4 and omega = -8192 rad/s give -32768 on every wheel. */
static void test_wheel_at_the_bottom_of_the_range(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.kin.wheel_radius_m = FX(0.05);
    p.kin.mount_radius_m = 4 * p.kin.wheel_radius_m; /* R / r exactly 4 */
    p.dt = FX_ONE;
    p.w_max = FX(10000.0);
    p.alpha_max = FX(10000.0);
    p.wheel_max = FX(30000.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(0, 0, 0);
    motion_twist_t spin = {0, 0, FX(-8192.0)};
    motion_step(&m, &at, &at, &spin, w, &tm);
    TEST_ASSERT_EQUAL_UINT32(MOTION_FLAG_WHEEL_SCALE, tm.flags);
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        TEST_ASSERT_TRUE(w[i] < 0 && w[i] >= -p.wheel_max);
    }
    TEST_ASSERT_INT32_WITHIN(1, p.wheel_max, max_abs4(w));
}

/* Wheel speeds past the Q16.16 range make the inverse kinematics fail: the
 * step commands nothing, says so, and starts again from rest. */
static void test_kinematics_error_stops(void)
{
    motion_params_t p;
    motion_default_params(&p);
    p.dt = FX_ONE;
    p.v_max = FX(16000.0);
    p.a_max = FX(32000.0);
    p.alpha_max = FX(32000.0);
    p.w_max = FX(16000.0);
    p.wheel_max = FX(30000.0);
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(0, 0, 0);
    motion_twist_t ff = {FX(15000.0), FX(-15000.0), FX(15000.0)};
    motion_step(&m, &at, &at, &ff, w, &tm);
    TEST_ASSERT_TRUE((tm.flags & MOTION_FLAG_KIN_ERROR) != 0);
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        TEST_ASSERT_EQUAL_INT32(0, w[i]);
    }
    TEST_ASSERT_EQUAL_INT32(0, tm.body.vx);
    TEST_ASSERT_EQUAL_INT32(0, tm.body.vy);
    TEST_ASSERT_EQUAL_INT32(0, tm.body.wz);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_cmd.vx);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_cmd.vy);
    TEST_ASSERT_EQUAL_INT32(0, m.prev_cmd.wz);
}

/* Differences beyond the Q16.16 range saturate instead of wrapping. */
static void test_far_target_saturates(void)
{
    init_default(MOTION_CTRL_PID);
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    motion_pose_t at = pose(FX(30000.0), FX(30000.0), 0);
    motion_pose_t tgt = pose(FX(-30000.0), FX(-30000.0), 0);
    motion_step(&m, &at, &tgt, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT32(FX_MAX, tm.dist_err);
    TEST_ASSERT_TRUE(tm.body.vx < 0 && tm.body.vy < 0);
    motion_step(&m, &tgt, &at, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT32(FX_MAX, tm.dist_err);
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
            TEST_ASSERT_INT32_WITHIN(2, (fx_t)((int64_t)ta.body.wz * p.wheel_max / ma), tb.body.wz);
            /* And so is the stored world-frame command. */
            TEST_ASSERT_INT32_WITHIN(2, (fx_t)((int64_t)big.prev_cmd.vx * p.wheel_max / ma),
                                     m.prev_cmd.vx);
            TEST_ASSERT_INT32_WITHIN(2, (fx_t)((int64_t)big.prev_cmd.vy * p.wheel_max / ma),
                                     m.prev_cmd.vy);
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
    w[0] = FX_ONE;
    motion_step(&m, &z, NULL, NULL, w, &tm);
    TEST_ASSERT_EQUAL_INT32(0, w[0]);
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
    RUN_TEST(test_default_params);
    RUN_TEST(test_init_limits_and_copies);
    RUN_TEST(test_reset_forgets_everything);
    RUN_TEST(test_telemetry_per_controller);
    RUN_TEST(test_pid_derivative_on_progress);
    RUN_TEST(test_speed_along_the_direction);
    RUN_TEST(test_limits_act_only_past_the_limit);
    RUN_TEST(test_acceleration_limit_scales_the_change);
    RUN_TEST(test_kinematics_error_stops);
    RUN_TEST(test_wheel_at_the_bottom_of_the_range);
    RUN_TEST(test_body_frame_rounded_once);
    RUN_TEST(test_limits_exactly_reached);
    RUN_TEST(test_far_target_saturates);
    RUN_TEST(test_direction_in_body_frame);
    RUN_TEST(test_velocity_and_acceleration_limits);
    RUN_TEST(test_wheel_scaling_keeps_direction);
    RUN_TEST(test_extreme_inputs);
    RUN_TEST(test_at_target_is_still);
    RUN_TEST(test_controller_switching);
    RUN_TEST(test_closed_loop_point_to_point);
    return UNITY_END();
}
