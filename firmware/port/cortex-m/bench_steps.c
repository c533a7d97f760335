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
 * then converging).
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

/* Markers: distinct bodies so no two are folded into one symbol. */
volatile uint32_t bench_sink;
#define MARKER(name, v)                                                                            \
    __attribute__((noinline, used)) void name(void);                                               \
    __attribute__((noinline, used)) void name(void)                                                \
    {                                                                                              \
        bench_sink = (v);                                                                          \
    }
MARKER(bench_begin_empty, 1u)
MARKER(bench_begin_motion_bls, 2u)
MARKER(bench_begin_motion_pid, 3u)
MARKER(bench_begin_bls_step, 4u)
MARKER(bench_begin_pidc_step, 5u)
MARKER(bench_begin_kin_inverse, 6u)
MARKER(bench_end, 7u)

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
    rc |= run_bls(BENCH_STEPS, 1);
    rc |= run_pid(BENCH_STEPS, 1);
    rc |= run_kin(BENCH_STEPS, 1);
    return rc;
}
#else
int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s motion-bls|motion-pid|bls|pid|kin STEPS\n", argv[0]);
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
