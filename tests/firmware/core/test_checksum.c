/*
 * Bit-exactness of the fixed-point core across builds.
 *
 * Runs one shared vector set through the core's modules and prints one line
 *
 *     CHECKSUM <module> 0x%08x
 *
 * per module: an FNV-1a hash over every output (and return code), each taken
 * as four little-endian bytes. The vectors come from a fixed xorshift32
 * sequence mixed with edge values (0, +-1 LSB, +-1.0, FX_MAX, FX_MIN, ...),
 * so the host build and the Cortex-M4 build see the same inputs. The host
 * run (make suite-firmware-host) and the emulated target run
 * (make test-target) both print the lines; make test-target requires them to
 * be equal. The assertions here only make sure every module really produced
 * varied output, so that equal checksums mean something.
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "bls.h"
#include "e2e.h"
#include "fw_err.h"
#include "fx.h"
#include "kin.h"
#include "motion.h"
#include "pid.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

typedef struct {
    uint32_t h;        /* FNV-1a state */
    uint32_t n;        /* values hashed */
    int32_t first;     /* first value hashed */
    uint32_t distinct; /* values that differ from the first (capped) */
} hash_t;

static void hash_init(hash_t *s) {
    memset(s, 0, sizeof(*s));
    s->h = 2166136261u;
}

static void hash_i32(hash_t *s, int32_t v) {
    uint32_t u = (uint32_t)v;
    for (int i = 0; i < 4; i++) {
        s->h ^= (u >> (8 * i)) & 0xFFu;
        s->h *= 16777619u;
    }
    if (s->n == 0) {
        s->first = v;
    } else if (v != s->first && s->distinct < 1000000u) {
        s->distinct++;
    }
    s->n++;
}

static void hash_report(const char *name, const hash_t *s, uint32_t min_values) {
    printf("CHECKSUM %s 0x%08" PRIx32 "\n", name, s->h);
    TEST_ASSERT_GREATER_OR_EQUAL_UINT32(min_values, s->n);
    TEST_ASSERT_GREATER_THAN_UINT32(s->n / 4u, s->distinct);
}

/* The shared vector set: xorshift32 from a fixed seed, one value in eight an
 * edge value. */
typedef struct {
    uint32_t x;
} vec_t;

static uint32_t vec_next_u32(vec_t *v) {
    v->x ^= v->x << 13;
    v->x ^= v->x >> 17;
    v->x ^= v->x << 5;
    return v->x;
}

static const fx_t edges[] = {0, 1, -1, FX_ONE, -FX_ONE, FX_HALF, -FX_HALF, FX_MAX, FX_MIN, FX_MAX - 1,
                             FX_MIN + 1, FX_PI, -FX_PI, FX_HALF_PI, FX_TWO_PI, 0x7FFF0000, -0x7FFF0000,
                             FX(181.0), FX(-181.0), FX(10.4), FX(-10.4)};

static fx_t vec_fx(vec_t *v) {
    uint32_t r = vec_next_u32(v);
    if ((r & 7u) == 0u) {
        return edges[(r >> 3) % (sizeof(edges) / sizeof(edges[0]))];
    }
    uint32_t q = vec_next_u32(v);
    /* Spread the magnitude over the whole range: shift by 0..31. */
    return (fx_t)q >> ((r >> 3) & 31u);
}

/* A value in [-range, range] (range > 0, Q16.16). */
static fx_t vec_range(vec_t *v, fx_t range) {
    uint32_t r = vec_next_u32(v);
    int64_t span = 2 * (int64_t)range + 1;
    return (fx_t)((int64_t)(r % (uint32_t)span) - range);
}

#define FX_VECTORS 4000

static void test_checksum_fx(void) {
    hash_t s;
    hash_init(&s);
    vec_t v = {0x2545F491u};
    for (int i = 0; i < FX_VECTORS; i++) {
        fx_t a = vec_fx(&v), b = vec_fx(&v), c = vec_fx(&v);
        int shift = (int)(vec_next_u32(&v) & 31u);
        hash_i32(&s, fx_from_int((int32_t)a));
        hash_i32(&s, fx_to_int(a));
        hash_i32(&s, fx_from_q(a, shift));
        hash_i32(&s, fx_to_q(a, shift));
        hash_i32(&s, fx_add(a, b));
        hash_i32(&s, fx_sub(a, b));
        hash_i32(&s, fx_neg(a));
        hash_i32(&s, fx_abs(a));
        hash_i32(&s, fx_mul(a, b));
        hash_i32(&s, fx_div(a, b));
        hash_i32(&s, fx_min(a, b));
        hash_i32(&s, fx_max(a, b));
        hash_i32(&s, fx_clamp(a, fx_min(b, c), fx_max(b, c)));
        hash_i32(&s, fx_sqrt(a));
        hash_i32(&s, fx_hypot(a, b));
        hash_i32(&s, fx_sin(a));
        hash_i32(&s, fx_cos(a));
        fx_t sn = 0, cs = 0;
        fx_sincos(a, &sn, &cs);
        hash_i32(&s, sn);
        hash_i32(&s, cs);
        int32_t s30 = 0, c30 = 0;
        fx_sincos_q30(a, &s30, &c30);
        hash_i32(&s, s30);
        hash_i32(&s, c30);
        hash_i32(&s, fx_atan2(a, b));
        hash_i32(&s, fx_exp(vec_range(&v, FX(12.0))));
        hash_i32(&s, fx_exp(a));
        hash_i32(&s, fx_sigmoid(a));
        hash_i32(&s, fx_wrap_angle(a));
    }
    hash_report("fx", &s, FX_VECTORS * 26u);
}

static void test_checksum_kin(void) {
    hash_t s;
    hash_init(&s);
    vec_t v = {0x9E3779B9u};
    kin_params_t p;
    kin_default_params(&p);
    kin_t k;
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &p));
    for (int layout = 0; layout < 40; layout++) {
        if (layout > 0) {
            /* Random layouts, some of them rank-deficient or ill-conditioned. */
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                p.alpha[i] = vec_range(&v, FX(7.0));
            }
            if (layout % 5 == 0) {
                p.alpha[1] = p.alpha[0];
                p.alpha[2] = p.alpha[0];
                p.alpha[3] = p.alpha[0];
            }
            p.mount_radius_m = vec_range(&v, FX(1.0)) + FX(1.2);
            p.wheel_radius_m = vec_range(&v, FX(0.04)) + FX(0.05);
            int rc = kin_init(&k, &p);
            hash_i32(&s, rc);
            if (rc != FW_OK) {
                continue;
            }
        }
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < KIN_NUM_WHEELS; j++) {
                hash_i32(&s, k.j[j][i]);
                hash_i32(&s, k.jp[i][j]);
            }
        }
        for (int n = 0; n < 50; n++) {
            fx_t w[KIN_NUM_WHEELS];
            fx_t vx = vec_range(&v, FX(20.0)), vy = vec_range(&v, FX(20.0)), wz = vec_range(&v, FX(40.0));
            if (n == 0) {
                vx = FX_MAX; /* saturating path */
            }
            hash_i32(&s, kin_inverse(&k, vx, vy, wz, w));
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                hash_i32(&s, w[i]);
                w[i] = vec_range(&v, FX(400.0));
            }
            hash_i32(&s, kin_forward(&k, w, &vx, &vy, &wz));
            hash_i32(&s, vx);
            hash_i32(&s, vy);
            hash_i32(&s, wz);
        }
    }
    hash_report("kin", &s, 1000u);
}

static void test_checksum_bls(void) {
    hash_t s;
    hash_init(&s);
    vec_t v = {0xC0FFEE11u};
    hash_i32(&s, bls_rho_c());
    for (int i = 0; i < 200; i++) {
        fx_t rho = vec_range(&v, FX(1.5));
        hash_i32(&s, bls_si(rho, bls_rho_c()));
    }
    for (int ch = 0; ch < BLS_CH_COUNT; ch++) {
        bls_params_t p;
        bls_default_params(&p, (bls_channel_t)ch);
        bls_t b;
        TEST_ASSERT_EQUAL_INT(FW_OK, bls_init(&b, &p));
        /* A decaying error with noise, a sign change, then edge values. */
        fx_t err = ch == BLS_CH_TRANS ? FX(16.0) : FX(2.0);
        for (int n = 0; n < 1500; n++) {
            fx_t e = fx_add(err, vec_range(&v, FX(0.01)));
            if (n == 700) {
                e = fx_neg(err);
            }
            if (n >= 1400) {
                e = vec_fx(&v);
            }
            hash_i32(&s, bls_step(&b, e));
            hash_i32(&s, b.g_a);
            hash_i32(&s, b.g_ofc);
            hash_i32(&s, b.mo_int);
            hash_i32(&s, b.si);
            hash_i32(&s, b.rew);
            hash_i32(&s, b.mo);
            err = fx_mul(err, FX(0.995));
        }
    }
    hash_report("bls", &s, 2000u);
}

static void test_checksum_pid(void) {
    hash_t s;
    hash_init(&s);
    vec_t v = {0x1234567u};
    for (int ch = 0; ch < PIDC_CH_COUNT; ch++) {
        pidc_params_t p;
        pidc_default_params(&p, (pidc_channel_t)ch);
        pidc_t c;
        TEST_ASSERT_EQUAL_INT(FW_OK, pidc_init(&c, &p));
        fx_t y = 0, target = ch == PIDC_CH_TRANS ? FX(16.0) : FX(2.0);
        for (int n = 0; n < 1500; n++) {
            fx_t e = fx_sub(target, y);
            fx_t u = pidc_step(&c, e, n == 0 ? 0 : fx_mul(c.u, p.dt));
            hash_i32(&s, u);
            hash_i32(&s, c.p_term);
            hash_i32(&s, c.i_term);
            hash_i32(&s, c.d_term);
            hash_i32(&s, (int32_t)(c.ie >> 32));
            hash_i32(&s, (int32_t)c.ie);
            y = fx_add(y, fx_mul(u, p.dt));
            if (n >= 1400) {
                /* Two statements: argument evaluation order is unspecified. */
                fx_t e_edge = vec_fx(&v);
                fx_t dy_edge = vec_fx(&v);
                hash_i32(&s, pidc_step(&c, e_edge, dy_edge));
            }
        }
    }
    hash_report("pid", &s, 2000u);
}

/* Closed loop with an ideal kinematic plant, integrated in fixed point:
 * body twist from the wheels (forward kinematics), rotated into the world
 * frame, Euler step of dt. The paper's task (0,0,0) -> (12, 11, 2 pi / 3). */
static void run_motion(hash_t *s, motion_ctrl_t ctrl, int steps) {
    motion_params_t p;
    motion_default_params(&p);
    p.ctrl = ctrl;
    static motion_t m; /* large; kept off the stack of the semihosting image */
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&m, &p));
    motion_pose_t pose = {0, 0, 0};
    const motion_pose_t target = {FX(12.0), FX(11.0), FX(2.0943951)};
    for (int n = 0; n < steps; n++) {
        fx_t w[KIN_NUM_WHEELS];
        motion_telemetry_t tm;
        motion_step(&m, &pose, &target, NULL, w, &tm);
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            hash_i32(s, w[i]);
        }
        hash_i32(s, tm.dist_err);
        hash_i32(s, tm.heading_err);
        hash_i32(s, tm.cmd[0]);
        hash_i32(s, tm.cmd[1]);
        hash_i32(s, (int32_t)tm.flags);
        fx_t vx, vy, wz;
        hash_i32(s, kin_forward(&m.kin, w, &vx, &vy, &wz));
        fx_t sn, cs;
        fx_sincos(pose.theta, &sn, &cs);
        pose.x = fx_add(pose.x, fx_mul(fx_sub(fx_mul(cs, vx), fx_mul(sn, vy)), p.dt));
        pose.y = fx_add(pose.y, fx_mul(fx_add(fx_mul(sn, vx), fx_mul(cs, vy)), p.dt));
        pose.theta = fx_add(pose.theta, fx_mul(wz, p.dt));
        hash_i32(s, pose.x);
        hash_i32(s, pose.y);
        hash_i32(s, pose.theta);
    }
}

static void test_checksum_motion(void) {
    hash_t s;
    hash_init(&s);
    run_motion(&s, MOTION_CTRL_BLS, 3000);
    run_motion(&s, MOTION_CTRL_PID, 3000);
    hash_report("motion", &s, 6000u);
}

static void test_checksum_e2e(void) {
    hash_t s;
    hash_init(&s);
    vec_t v = {0xE2E0E2E0u};
    uint8_t buf[8];
    for (int n = 0; n < 2000; n++) {
        for (int i = 0; i < 8; i++) {
            buf[i] = (uint8_t)vec_next_u32(&v);
        }
        uint8_t dlc = (uint8_t)(1u + (vec_next_u32(&v) % 8u));
        hash_i32(&s, e2e_crc8(buf, dlc));
        hash_i32(&s, e2e_frame_crc((uint16_t)vec_next_u32(&v), buf, dlc));
    }
    hash_report("e2e", &s, 4000u);
}

int main(void) {
    UNITY_BEGIN();
    RUN_TEST(test_checksum_fx);
    RUN_TEST(test_checksum_kin);
    RUN_TEST(test_checksum_bls);
    RUN_TEST(test_checksum_pid);
    RUN_TEST(test_checksum_motion);
    RUN_TEST(test_checksum_e2e);
    return UNITY_END();
}
