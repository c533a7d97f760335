/*
 * Firmware image for an STM32F405/407: the owmr CAN node (firmware/node) on
 * the Cortex-M4, with the transport chosen at link time (can_port.h: bxCAN
 * on CAN1, or serial-line CAN on USART1). docs/firmware-image.md describes
 * the image; this file is its glue:
 *
 *  - boot: clocks (clock.h), the node's options from the boot configuration
 *    sector (boot_config.h; defaults when it is missing or bad), node_init(),
 *    the transport with the node's identifiers, SysTick, the IWDG;
 *  - SysTick runs at tick_hz, the smallest multiple of the control rate that
 *    is at least 100 Hz, so node_poll() runs at least every 10 ms; in
 *    real-time mode every ticks_per_step-th tick makes one control period due;
 *  - the main loop does all node work, so no node function is ever
 *    interrupted by another: every received frame to node_rx() (lockstep: a
 *    Sync runs the step there), one node_tick() per due period (more than one
 *    due: node_overrun() for the missed ones), node_poll(), the outbox
 *    drained to the transport after each (a refused frame: node_tx_dropped()),
 *    transport errors to node_can_error(); then it sleeps in wfi until the
 *    next interrupt (SysTick, a received byte or frame);
 *  - the IWDG is refreshed only when the loop is healthy (loop_healthy());
 *  - a fault handler sends zero wheel commands and resets (safe_stop()).
 */
#include <stdint.h>

#include "boot_config.h"
#include "can_port.h"
#include "clock.h"
#include "cortex_m4.h"
#include "fw_err.h"
#include "iwdg.h"
#include "node.h"
#include "owmr.h"
#include "owmr_protocol.h"
#include "systick.h"

#define MIN_TICK_HZ 100u     /* node_poll() at least every 10 ms */
#define WATCHDOG_MIN_MS 100u /* nominal; >= 68 ms with the fastest LSI */
#define WATCHDOG_PERIODS 4u  /* or four control periods, if longer */
#define SAFE_STOP_ROUNDS 2u  /* zero wheel commands sent per wheel */
#define AIRCR_SYSRESETREQ 0x05FA0004u

/* Read by a debugger or qemu's monitor: what the image booted with. */
volatile boot_config_status_t owmr_boot_config;
volatile uint32_t owmr_tick_hz;

static node_t node;
static node_config_t cfg;
static clock_info_t clk;
static uint32_t reload_plus_1; /* SysTick period in core cycles */
static uint32_t ticks_per_step;
static volatile uint32_t ticks;
static volatile uint32_t periods_due; /* written by SysTick, read by the loop */
static uint32_t periods_done;

/* Health since the last watchdog refresh. */
static uint32_t wd_ticks_seen;
static uint32_t wd_steps_seen;

void SysTick_Handler(void)
{
    const uint32_t t = ticks + 1u;
    ticks = t;
    if (ticks_per_step != 0u && t % ticks_per_step == 0u) {
        periods_due = periods_due + 1u;
    }
}

/* Free-running milliseconds from SysTick's count and its current value. */
static uint32_t now_ms(void)
{
    uint32_t t;
    uint32_t cvr;
    do {
        t = ticks;
        cvr = SYSTICK->CVR;
    } while (t != ticks);
    const uint64_t cycles = (uint64_t)t * reload_plus_1 + (reload_plus_1 - 1u - cvr);
    return (uint32_t)(cycles * 1000u / clk.sysclk_hz);
}

static void flush(void)
{
    node_frame_t f;
    while (node_tx_pop(&node, &f)) {
        hal_can_frame_t h = {.id = f.id, .dlc = f.dlc};
        for (uint8_t i = 0; i < f.dlc && i < 8u; i++) {
            h.data[i] = f.data[i];
        }
        const int rc = can_port_send(&h);
        /* FW_EPERM: not on a bus (closed channel, controller not started),
         * nothing to drop from; a full queue loses the frame. */
        if (rc == FW_EAGAIN || rc == FW_EINVAL) {
            node_tx_dropped(&node, 1u);
        }
    }
}

static void report_port_events(uint32_t t)
{
    can_port_events_t ev;
    can_port_take_events(&ev);
    for (uint32_t i = 0; i < ev.errors; i++) {
        node_can_error(&node, NODE_CANERR_OTHER, t);
    }
    uint8_t flags = 0u;
    if (ev.passive != 0u) {
        flags |= NODE_CANERR_PASSIVE;
    }
    if (ev.bus_off != 0u) {
        flags |= NODE_CANERR_BUSOFF;
    }
    if (ev.restarted != 0u) {
        flags |= NODE_CANERR_RESTART;
    }
    if (flags != 0u) {
        node_can_error(&node, (uint8_t)(flags | NODE_CANERR_OTHER), t);
    }
}

/*
 * Healthy = the loop that refreshes is the one that controls: SysTick has
 * advanced since the last refresh; in real-time mode at least one control
 * step ran since then; and the node's own state is sane (a valid state, the
 * outbox within bounds, the configuration it was started with). Lockstep
 * steps come from the bus, whose silence the node handles itself (feedback
 * and commander timeouts), so there the loop's own progress is the test.
 */
static int loop_healthy(void)
{
    const uint32_t t = ticks;
    if (t == wd_ticks_seen) {
        return 0;
    }
    if (!cfg.lockstep && node.steps == wd_steps_seen) {
        return 0;
    }
    if ((uint32_t)node.state > (uint32_t)NODE_ESTOP || node.out_len > NODE_OUTBOX_LEN ||
        node.cfg.node_id != cfg.node_id || node.cfg.rate_hz != cfg.rate_hz ||
        node.cfg.lockstep != cfg.lockstep) {
        return 0;
    }
    wd_ticks_seen = t;
    wd_steps_seen = node.steps;
    return 1;
}

static void boot(void)
{
    (void)clock_init(&clk); /* on FW_ETIMEDOUT clk describes what runs (HSI) */
    node_options_t o;
    owmr_boot_config =
        boot_config_parse((const uint8_t *)(uintptr_t)BOOT_CONFIG_ADDR, BOOT_CONFIG_LEN, &o);
    if (node_config_from_options(&cfg, &o) != FW_OK) {
        node_default_options(&o);
        (void)node_config_from_options(&cfg, &o);
    }
    const uint32_t per = (MIN_TICK_HZ + cfg.rate_hz - 1u) / cfg.rate_hz;
    const uint32_t tick_hz = cfg.rate_hz * per;
    ticks_per_step = cfg.lockstep ? 0u : per;
    owmr_tick_hz = tick_hz;
    reload_plus_1 = systick_reload(clk.sysclk_hz, tick_hz) + 1u;

    (void)node_init(&node, &cfg, 0u);
    uint16_t ids[NODE_RX_COUNT + 1u];
    const uint8_t n_ids = node_rx_ids(&node, ids, (uint8_t)(sizeof ids / sizeof ids[0]));
    const can_port_config_t pc = {.clk = &clk, .ids = ids, .n_ids = n_ids};
    (void)can_port_init(&pc);
    (void)systick_init(clk.sysclk_hz, tick_hz);
    const uint32_t period_ms = 1000u / cfg.rate_hz;
    const uint32_t wd_ms = WATCHDOG_PERIODS * period_ms > WATCHDOG_MIN_MS
                               ? WATCHDOG_PERIODS * period_ms
                               : WATCHDOG_MIN_MS;
    iwdg_start(wd_ms);
}

int main(void)
{
    boot();
    for (;;) {
        can_port_poll();
        hal_can_frame_t f;
        while (can_port_recv(&f) == FW_OK) {
            node_rx(&node, (uint16_t)f.id, f.dlc, f.data, now_ms());
            flush(); /* lockstep: answer a Sync at once */
        }
        const uint32_t t = now_ms();
        report_port_events(t);
        const uint32_t due = periods_due;
        if (due != periods_done) {
            const uint32_t missed = due - periods_done - 1u;
            periods_done = due;
            if (missed != 0u) {
                node_overrun(&node, missed);
            }
            (void)node_tick(&node, t);
        }
        node_poll(&node, t);
        flush();
        can_port_poll();
        if (loop_healthy() != 0) {
            iwdg_refresh();
        }
        /* Sleep unless work is waiting; with interrupts masked, an interrupt
         * that arrives after the check still ends the wfi. */
        __asm volatile("cpsid i" ::: "memory");
        if (!can_port_busy() && periods_due == periods_done) {
            __asm volatile("wfi");
        }
        __asm volatile("cpsie i" ::: "memory");
    }
}

/* ---- faults ----------------------------------------------------------------------------- */

/*
 * safe_stop(): zero wheel commands for the node's four wheels, then reset.
 * It trusts only these fields of the node, each checked or masked: the node
 * id (outside 1..15: the default 1), the E2E counters of the four WheelCmd
 * senders (low nibble) and the Sync counter (clamped to the signal's range).
 * Frames, CRCs and identifiers are built afresh from the DBC's generated
 * rules. Each wheel gets SAFE_STOP_ROUNDS frames with consecutive counters,
 * so one lost frame does not keep a wheel turning; if the counters were
 * wrong, the plant's E2E check rejects the frames and its own wheel-command
 * timeout stops the wheels. The transport sends with bounded waits; a fault
 * inside this path ends in lockup, which the IWDG resets.
 */
__attribute__((noreturn, used)) void safe_stop(void);

__attribute__((noreturn, used)) void safe_stop(void)
{
    const uint8_t nid = node.cfg.node_id >= OWMR_NODE_ID_MIN && node.cfg.node_id <= OWMR_NODE_ID_MAX
                            ? node.cfg.node_id
                            : (uint8_t)OWMR_NODE_ID_FW;
    const uint16_t ids[4] = {OWMR_WHEEL_CMD1_ID(nid), OWMR_WHEEL_CMD2_ID(nid),
                             OWMR_WHEEL_CMD3_ID(nid), OWMR_WHEEL_CMD4_ID(nid)};
    const uint16_t data_ids[4] = {OWMR_WHEEL_CMD1_DATA_ID(nid), OWMR_WHEEL_CMD2_DATA_ID(nid),
                                  OWMR_WHEEL_CMD3_DATA_ID(nid), OWMR_WHEEL_CMD4_DATA_ID(nid)};
    const uint8_t sync = node.sync_counter > OWMR_WHEEL_CMD1_SYNC_COUNTER_RAW_MAX
                             ? (uint8_t)OWMR_WHEEL_CMD1_SYNC_COUNTER_RAW_MAX
                             : node.sync_counter;
    for (uint32_t round = 0; round < SAFE_STOP_ROUNDS; round++) {
        for (int i = 0; i < 4; i++) {
            e2e_tx_t tx = {.data_id = data_ids[i],
                           .dlc = OWMR_WHEEL_CMD1_DLC,
                           .counter =
                               (uint8_t)((node.tx[NODE_TX_WHEEL1 + i].counter + round) & 0xFu)};
            struct owmr_wheel_cmd1_t m = {
                .speed = 0, .sync_counter = sync, .node_state = (uint8_t)NODE_FAULT};
            hal_can_frame_t f = {.id = ids[i], .dlc = OWMR_WHEEL_CMD1_DLC};
            (void)owmr_wheel_cmd1_pack(f.data, &m, sizeof f.data);
            (void)e2e_tx_protect(&tx, f.data);
            can_port_emergency_send(&f);
        }
    }
    __asm volatile("dsb" ::: "memory");
    SCB->AIRCR = AIRCR_SYSRESETREQ;
    __asm volatile("dsb" ::: "memory");
    for (;;) {
    }
}

/* Every fault first gets a fresh stack (the fault may be a stack overflow)
 * and masks interrupts, then stops the outputs. */
#define FAULT_HANDLER(name)                                                                        \
    __attribute__((naked)) void name(void);                                                        \
    __attribute__((naked)) void name(void)                                                         \
    {                                                                                              \
        __asm volatile("cpsid i\n ldr r0, =_estack\n msr msp, r0\n b safe_stop\n");                \
    }
FAULT_HANDLER(HardFault_Handler)
FAULT_HANDLER(MemManage_Handler)
FAULT_HANDLER(BusFault_Handler)
FAULT_HANDLER(UsageFault_Handler)
FAULT_HANDLER(NMI_Handler)
