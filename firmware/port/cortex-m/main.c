/*
 * Firmware image for an STM32F4-class board: clocks, SysTick and bxCAN set up
 * at register level, the motion controller stepped from the SysTick
 * interrupt.
 *
 * What this image does and does not do (docs/target.md):
 *  - SysTick runs at 1 kHz; every MOTION_DIVIDER-th tick the handler runs one
 *    motion_step() towards a fixed target and integrates its own wheel
 *    command through the forward kinematics as the pose estimate (the board
 *    has no encoder input in this port);
 *  - bxCAN is brought up at the DBC's bit rate with filters for NMT, SYNC
 *    and every identifier of its node id; the main loop drains both FIFOs and counts
 *    frames, and collects finished transmissions. The CAN protocol itself
 *    (decoding setpoints, sending wheel commands) is the node's job and is
 *    not in this image;
 *  - without a crystal the clock stays on the 16 MHz HSI; without a
 *    transceiver hal_can_start() times out and the control loop runs anyway.
 * It builds and links; it has not run on a board.
 */
#include <stdint.h>

#include "bxcan.h"
#include "clock.h"
#include "cortex_m4.h"
#include "fw_err.h"
#include "fx.h"
#include "kin.h"
#include "motion.h"
#include "owmr_protocol.h"
#include "systick.h"

#define TICK_HZ 1000u

/* State shared between the SysTick handler and the main loop. */
static motion_t motion;
static motion_pose_t pose;
static const motion_pose_t target = {FX(12.0), FX(11.0), FX(2.0943951)};
static fx_t wheels[KIN_NUM_WHEELS];
static uint32_t motion_divider;
static volatile uint32_t ticks;
static volatile uint32_t control_steps;
static bxcan_t can;
static uint8_t can_up;

static void control_step(void)
{
    motion_telemetry_t tm;
    motion_step(&motion, &pose, &target, NULL, wheels, &tm);
    fx_t vx = 0, vy = 0, wz = 0, sn = 0, cs = 0;
    (void)kin_forward(&motion.kin, wheels, &vx, &vy, &wz);
    fx_sincos(pose.theta, &sn, &cs);
    pose.x = fx_add(pose.x, fx_mul(fx_sub(fx_mul(cs, vx), fx_mul(sn, vy)), motion.p.dt));
    pose.y = fx_add(pose.y, fx_mul(fx_add(fx_mul(sn, vx), fx_mul(cs, vy)), motion.p.dt));
    pose.theta = fx_add(pose.theta, fx_mul(wz, motion.p.dt));
    control_steps = control_steps + 1u;
}

void SysTick_Handler(void)
{
    uint32_t t = ticks + 1u;
    ticks = t;
    if (motion_divider != 0u && t % motion_divider == 0u) {
        control_step();
    }
}

static int can_setup(const clock_info_t *clk)
{
    clock_enable_can1();
    const bxcan_config_t cfg = {
        .pclk_hz = clk->pclk1_hz,
        .bitrate = OWMR_BITRATE, /* the DBC's Baudrate */
        .sample_permille = 875u,
        .sjw = 1u,
        .auto_bus_off = 1u,
        .timeout_polls = 100000u,
    };
    int rc = bxcan_init(&can, (volatile bxcan_regs_t *)BXCAN1_BASE, &cfg);
    if (rc != FW_OK) {
        return rc;
    }
    /* FIFO 0: NMT and SYNC, to every node. FIFO 1: every frame of this robot,
     * whose node id is in the identifier's low bits (docs/can-protocol.md). */
    rc = hal_can_filter_list(&can, 0, OWMR_NMT_ID, OWMR_SYNC_ID, 0u, 0u);
    if (rc == FW_OK) {
        rc = hal_can_filter_mask(&can, 1, OWMR_NODE_ID_FW, OWMR_NODE_ID_MASK, 0u, false, 1u);
    }
    if (rc == FW_OK) {
        rc = hal_can_start(&can);
    }
    return rc;
}

int main(void)
{
    clock_info_t clk;
    (void)clock_init(&clk); /* on FW_ETIMEDOUT clk describes the HSI fallback */
    can_up = can_setup(&clk) == FW_OK;

    motion_params_t p;
    motion_default_params(&p);
    if (motion_init(&motion, &p) != FW_OK) {
        for (;;) {
        }
    }
    /* Control period dt in ticks, rounded: dt * TICK_HZ. */
    motion_divider = (uint32_t)fx_to_int(fx_mul(p.dt, fx_from_int((int32_t)TICK_HZ)));
    if (motion_divider == 0u) {
        motion_divider = 1u;
    }
    if (systick_init(clk.sysclk_hz, TICK_HZ) != FW_OK) {
        for (;;) {
        }
    }

    for (;;) {
        if (can_up) {
            hal_can_frame_t f;
            for (uint8_t fifo = 0; fifo < BXCAN_RX_FIFOS; fifo++) {
                while (hal_can_recv(&can, fifo, &f, NULL) == FW_OK) {
                }
            }
            (void)hal_can_tx_poll(&can, NULL, NULL);
        }
        __asm volatile("wfi");
    }
}
