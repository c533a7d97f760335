/*
 * Control-step benchmark, built twice from this one source:
 *  - for the Cortex-M4 (semihosting image on qemu mps2-an386): runs every
 *    segment; each measured call sits between bench_begin_<segment>() and
 *    bench_end(), and the instruction count comes from qemu's exec log;
 *  - for the host: `bench_steps.host MODE STEPS` runs one segment, counted
 *    with callgrind (--toggle-collect on the measured function).
 *
 * The workload is the paper's point-to-point task, (0,0,0) -> (12 m, 11 m,
 * 2 pi/3), in closed loop with an ideal kinematic plant integrated in fixed
 * point, so the controllers see the errors of a real run (large at first,
 * then converging); then steps on which motion_step's limits act together
 * (run_motion_all).
 *
 * Each marker pair also reads the MPS2 board's FPGA counter, and the
 * differences are printed at the end ("ICOUNT" lines): under qemu's -icount
 * the counter follows the executed instructions, a second count of the same
 * calls (docs/wcet.md).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bls.h"
#include "fw_err.h"
#include "fx.h"
#include "kin.h"
#include "motion.h"
#include "pid.h"

#ifndef BENCH_STEPS
#define BENCH_STEPS 200
#endif

/* The segments, named as their markers bench_begin_<name>. */
enum {
    SEG_EMPTY,
    SEG_MOTION_BLS,
    SEG_MOTION_PID,
    SEG_MOTION_BLS_ALL,
    SEG_BLS_STEP,
    SEG_PIDC_STEP,
    SEG_KIN_INVERSE,
    SEG_COUNT
};

#ifdef __arm__
/* COUNTER of the MPS2 FPGA I/O block (AN386: 0x40028000 + 0x18), 25 MHz of
 * the emulator's virtual clock; under -icount shift=N that clock advances
 * 2^N ns per executed instruction. */
#define BENCH_COUNTER (*(volatile uint32_t *)0x40028018u)
#else
static volatile uint32_t bench_counter_host;
#define BENCH_COUNTER bench_counter_host
#endif

/* Markers: distinct bodies so no two are folded into one symbol. Each one
 * reads the counter as its last access; bench_end reads it first. */
volatile uint32_t bench_sink;
static uint32_t bench_seg;
static uint32_t bench_t0;
static uint32_t bench_n[SEG_COUNT];
static uint32_t bench_ticks[SEG_COUNT][BENCH_STEPS];
#define MARKER(name, seg)                                                                          \
    __attribute__((noinline, used)) void name(void);                                               \
    __attribute__((noinline, used)) void name(void)                                                \
    {                                                                                              \
        bench_sink = (seg);                                                                        \
        bench_seg = (seg);                                                                         \
        bench_t0 = BENCH_COUNTER;                                                                  \
    }
MARKER(bench_begin_empty, SEG_EMPTY)
MARKER(bench_begin_motion_bls, SEG_MOTION_BLS)
MARKER(bench_begin_motion_pid, SEG_MOTION_PID)
MARKER(bench_begin_motion_bls_all, SEG_MOTION_BLS_ALL)
MARKER(bench_begin_bls_step, SEG_BLS_STEP)
MARKER(bench_begin_pidc_step, SEG_PIDC_STEP)
MARKER(bench_begin_kin_inverse, SEG_KIN_INVERSE)

__attribute__((noinline, used)) void bench_end(void);
__attribute__((noinline, used)) void bench_end(void)
{
    uint32_t t = BENCH_COUNTER;
    uint32_t s = bench_seg;
    if (bench_n[s] < BENCH_STEPS) {
        bench_ticks[s][bench_n[s]++] = t - bench_t0;
    }
}

#ifdef __arm__
static const char *const seg_name[SEG_COUNT] = {
    "empty", "motion_bls", "motion_pid", "motion_bls_all", "bls_step", "pidc_step", "kin_inverse",
};

/* "ICOUNT <segment> <first index> <ticks>..." lines, 20 calls each. */
static void print_ticks(void)
{
    for (int s = 0; s < SEG_COUNT; s++) {
        for (uint32_t i = 0; i < bench_n[s]; i += 20) {
            printf("ICOUNT %s %lu", seg_name[s], (unsigned long)i);
            for (uint32_t j = i; j < i + 20 && j < bench_n[s]; j++) {
                printf(" %lu", (unsigned long)bench_ticks[s][j]);
            }
            printf("\n");
        }
    }
}
#endif

static motion_t motion;

static void plant_step(const kin_t *k, fx_t dt, const fx_t w[KIN_NUM_WHEELS], motion_pose_t *pose)
{
    fx_t vx = 0, vy = 0, wz = 0, sn = 0, cs = 0;
    (void)kin_forward(k, w, &vx, &vy, &wz);
    fx_sincos(pose->theta, &sn, &cs);
    pose->x = fx_add(pose->x, fx_mul(fx_sub(fx_mul(cs, vx), fx_mul(sn, vy)), dt));
    pose->y = fx_add(pose->y, fx_mul(fx_add(fx_mul(sn, vx), fx_mul(cs, vy)), dt));
    pose->theta = fx_add(pose->theta, fx_mul(wz, dt));
}

static int run_motion(motion_ctrl_t ctrl, int steps, int marked)
{
    motion_params_t p;
    motion_default_params(&p);
    p.ctrl = ctrl;
    if (motion_init(&motion, &p) != FW_OK) {
        printf("motion_init failed\n");
        return 1;
    }
    motion_pose_t pose = {0, 0, 0};
    const motion_pose_t target = {FX(12.0), FX(11.0), FX(2.0943951)};
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    for (int n = 0; n < steps; n++) {
        if (marked) {
            if (ctrl == MOTION_CTRL_BLS) {
                bench_begin_motion_bls();
            } else {
                bench_begin_motion_pid();
            }
        }
        motion_step(&motion, &pose, &target, NULL, w, &tm);
        if (marked) {
            bench_end();
        }
        plant_step(&motion.kin, p.dt, w, &pose);
    }
    printf("%s: after %d steps pose (%ld, %ld, %ld) mm/mrad\n",
           ctrl == MOTION_CTRL_BLS ? "bls" : "pid", steps,
           (long)fx_to_int(fx_mul(pose.x, FX(1000.0))), (long)fx_to_int(fx_mul(pose.y, FX(1000.0))),
           (long)fx_to_int(fx_mul(pose.theta, FX(1000.0))));
    return 0;
}

/* xorshift32: the same pseudo-random sequence on every machine. */
static uint32_t next_rand(uint32_t *st)
{
    uint32_t x = *st;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *st = x;
    return x;
}

/* A value in [-span, span) LSB. */
static fx_t rand_span(uint32_t *st, fx_t span)
{
    return (fx_t)(next_rand(st) % (2u * (uint32_t)span)) - span;
}

/*
 * The limit branches of motion_step together: limits tight enough that the
 * speed (or yaw-rate), acceleration and wheel limits act on the same step, a
 * feed-forward twist, and poses drawn at random within 14 m (x and y) and
 * 3 rad of the target, so that on many steps both BLS channels are also past
 * their sine/sigmoid crossing. Counts, in *all_steps, the steps on which the
 * speed, acceleration and wheel limits all acted.
 */
static int run_motion_all(int steps, int marked, int *all_steps)
{
    motion_params_t p;
    motion_default_params(&p);
    p.v_max = FX(1.0);
    p.w_max = FX(1.0);
    p.a_max = FX(40.0);
    p.alpha_max = FX(40.0);
    p.wheel_max = FX(8.0);
    if (motion_init(&motion, &p) != FW_OK) {
        printf("motion_init failed\n");
        return 1;
    }
    const motion_pose_t target = {FX(12.0), FX(11.0), FX(2.0943951)};
    const motion_twist_t ff = {FX(0.01), FX(-0.01), FX(0.01)};
    const uint32_t want = MOTION_FLAG_VEL_LIMIT | MOTION_FLAG_ACC_LIMIT | MOTION_FLAG_WHEEL_SCALE;
    uint32_t st = 0x2545F491u;
    fx_t w[KIN_NUM_WHEELS];
    motion_telemetry_t tm;
    *all_steps = 0;
    for (int n = 0; n < steps; n++) {
        motion_pose_t pose;
        pose.x = fx_add(target.x, rand_span(&st, FX(14.0)));
        pose.y = fx_add(target.y, rand_span(&st, FX(14.0)));
        pose.theta = fx_add(target.theta, rand_span(&st, FX(3.0)));
        if (marked) {
            bench_begin_motion_bls_all();
        }
        motion_step(&motion, &pose, &target, &ff, w, &tm);
        if (marked) {
            bench_end();
        }
        *all_steps += (tm.flags & want) == want;
    }
    printf("bls, limits together: %d of %d steps with the speed, acceleration and wheel limits "
           "acting\n",
           *all_steps, steps);
    return 0;
}

static int run_bls(int steps, int marked)
{
    bls_params_t p;
    bls_default_params(&p, BLS_CH_TRANS);
    bls_t b;
    if (bls_init(&b, &p) != FW_OK) {
        return 1;
    }
    fx_t err = FX(16.3);
    fx_t acc = 0;
    for (int n = 0; n < steps; n++) {
        if (marked) {
            bench_begin_bls_step();
        }
        fx_t u = bls_step(&b, err);
        if (marked) {
            bench_end();
        }
        err = fx_sub(err, fx_mul(u, p.dt));
        acc = fx_add(acc, u);
    }
    printf("bls_step: final error %ld mm\n", (long)fx_to_int(fx_mul(err, FX(1000.0))));
    return acc == 0; /* a dead controller would be a broken benchmark */
}

static int run_pid(int steps, int marked)
{
    pidc_params_t p;
    pidc_default_params(&p, PIDC_CH_TRANS);
    pidc_t c;
    if (pidc_init(&c, &p) != FW_OK) {
        return 1;
    }
    fx_t y = 0, dy = 0;
    const fx_t target = FX(16.3);
    for (int n = 0; n < steps; n++) {
        if (marked) {
            bench_begin_pidc_step();
        }
        fx_t u = pidc_step(&c, fx_sub(target, y), dy);
        if (marked) {
            bench_end();
        }
        dy = fx_mul(u, p.dt);
        y = fx_add(y, dy);
    }
    printf("pidc_step: final error %ld mm\n",
           (long)fx_to_int(fx_mul(fx_sub(target, y), FX(1000.0))));
    return 0;
}

static int run_kin(int steps, int marked)
{
    kin_params_t p;
    kin_default_params(&p);
    kin_t k;
    if (kin_init(&k, &p) != FW_OK) {
        return 1;
    }
    fx_t w[KIN_NUM_WHEELS];
    fx_t vx = FX(0.7), vy = FX(-0.3), wz = FX(0.5);
    int32_t sum = 0;
    for (int n = 0; n < steps; n++) {
        if (marked) {
            bench_begin_kin_inverse();
        }
        (void)kin_inverse(&k, vx, vy, wz, w);
        if (marked) {
            bench_end();
        }
        sum += w[n & 3] & 1;
        vx = fx_add(vx, 17);
    }
    return sum < 0;
}

#ifdef __arm__
int main(void)
{
    int rc = 0;
    for (int n = 0; n < 20; n++) {
        bench_begin_empty();
        bench_end();
    }
    rc |= run_motion(MOTION_CTRL_BLS, BENCH_STEPS, 1);
    rc |= run_motion(MOTION_CTRL_PID, BENCH_STEPS, 1);
    int all_steps = 0;
    rc |= run_motion_all(BENCH_STEPS, 1, &all_steps);
    rc |= all_steps == 0; /* the segment must reach the limits together */
    rc |= run_bls(BENCH_STEPS, 1);
    rc |= run_pid(BENCH_STEPS, 1);
    rc |= run_kin(BENCH_STEPS, 1);
    print_ticks();
    return rc;
}
#else
int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s motion-bls|motion-pid|motion-bls-all|bls|pid|kin STEPS\n",
                argv[0]);
        return 2;
    }
    int steps = atoi(argv[2]);
    if (steps <= 0) {
        fprintf(stderr, "error: STEPS must be a positive number\n");
        return 2;
    }
    const char *mode = argv[1];
    if (strcmp(mode, "motion-bls") == 0) {
        return run_motion(MOTION_CTRL_BLS, steps, 0);
    }
    if (strcmp(mode, "motion-pid") == 0) {
        return run_motion(MOTION_CTRL_PID, steps, 0);
    }
    if (strcmp(mode, "motion-bls-all") == 0) {
        int all_steps = 0;
        return run_motion_all(steps, 0, &all_steps) || all_steps == 0;
    }
    if (strcmp(mode, "bls") == 0) {
        return run_bls(steps, 0);
    }
    if (strcmp(mode, "pid") == 0) {
        return run_pid(steps, 0);
    }
    if (strcmp(mode, "kin") == 0) {
        return run_kin(steps, 0);
    }
    fprintf(stderr, "error: unknown mode '%s'\n", mode);
    return 2;
}
#endif
