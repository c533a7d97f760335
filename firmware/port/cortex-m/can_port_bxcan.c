/*
 * The bxCAN transport (can_port.h): CAN1 at the DBC's bit rate
 * (OWMR_BITRATE), 87.5 % sample point requested, automatic bus-off recovery.
 * Acceptance filters pass exactly the node's identifiers: node_rx_ids() in
 * 32-bit identifier-list banks, two per bank, to FIFO 0 and FIFO 1
 * alternately. The receive interrupts (FMP0, FMP1) move frames into a queue,
 * so the 3-deep FIFOs cannot overrun while a control step runs, and wake the
 * main loop for a lockstep Sync.
 *
 * Error events: every status poll that sees a new last-error code is one;
 * error passive, bus-off and the return from bus-off are reported as such.
 * Without a bus (no transceiver) leaving initialisation mode times out; the
 * port keeps polling MSR.INAK and starts sending once the controller has
 * joined the bus. A controller that does not even enter initialisation mode
 * (no clock; qemu, which has no bxCAN) leaves the port off the bus for good:
 * every frame is FW_EPERM, and the node runs on without a bus.
 */
#include "can_port.h"

#include "bxcan.h"
#include "cortex_m4.h"
#include "fw_err.h"
#include "owmr_protocol.h"

#define RX_QUEUE 32u /* a power of two */
#define EMERGENCY_TME_POLLS 200000u
#define BXCAN_IER_FMPIE0 (1u << 1)
#define BXCAN_IER_FMPIE1 (1u << 4)
#define BXCAN_RX0_IRQN 20u
#define BXCAN_RX1_IRQN 21u
#define CAN_IRQ_PRIORITY 0x40u

const char can_port_name[] = "bxcan";

static bxcan_t can;
static uint8_t ready; /* controller set up: init mode acknowledged, filters written */
static hal_can_frame_t rxq[RX_QUEUE];
static volatile uint32_t rxq_head; /* written by the interrupts */
static uint32_t rxq_tail;
static volatile uint32_t rx_lost;
static uint32_t rx_lost_seen;
static hal_can_state_t last_state;
static can_port_events_t pending;

void CAN1_RX0_IRQHandler(void);
void CAN1_RX1_IRQHandler(void);

static void drain_fifo(uint8_t fifo)
{
    hal_can_frame_t f;
    while (hal_can_recv(&can, fifo, &f, NULL) == FW_OK) {
        const uint32_t head = rxq_head;
        if (head - rxq_tail >= RX_QUEUE) {
            rx_lost = rx_lost + 1u;
        } else {
            rxq[head % RX_QUEUE] = f;
            rxq_head = head + 1u;
        }
    }
}

/* Both receive interrupts run at one priority, so they never preempt each other. */
void CAN1_RX0_IRQHandler(void)
{
    drain_fifo(0u);
}

void CAN1_RX1_IRQHandler(void)
{
    drain_fifo(1u);
}

static int set_filters(const uint16_t *ids, uint8_t n)
{
    int rc = FW_OK;
    for (uint8_t i = 0; i < n && rc == FW_OK; i += 2u) {
        const uint8_t bank = (uint8_t)(i / 2u);
        /* An odd count lists the last identifier twice. */
        const uint16_t second = (uint8_t)(i + 1u) < n ? ids[i + 1u] : ids[i];
        rc = hal_can_filter_list(&can, bank, ids[i], second, 0u, (uint8_t)(bank & 1u));
    }
    return rc;
}

int can_port_init(const can_port_config_t *cfg)
{
    if (cfg == NULL || cfg->clk == NULL || cfg->ids == NULL || cfg->n_ids == 0u ||
        cfg->n_ids > 2u * BXCAN_FILTER_BANKS) {
        return FW_EINVAL;
    }
    clock_enable_can1();
    const bxcan_config_t bc = {
        .pclk_hz = cfg->clk->pclk1_hz,
        .bitrate = OWMR_BITRATE, /* the DBC's Baudrate */
        .sample_permille = 875u,
        .sjw = 1u,
        .auto_bus_off = 1u,
        .timeout_polls = 100000u,
    };
    int rc = bxcan_init(&can, (volatile bxcan_regs_t *)BXCAN1_BASE, &bc);
    if (rc == FW_OK) {
        rc = set_filters(cfg->ids, cfg->n_ids);
    }
    if (rc != FW_OK) {
        return rc; /* no controller answering (no clock, or an emulator without bxCAN) */
    }
    ready = 1u;
    can.regs->IER = BXCAN_IER_FMPIE0 | BXCAN_IER_FMPIE1;
    nvic_set_priority(BXCAN_RX0_IRQN, CAN_IRQ_PRIORITY);
    nvic_set_priority(BXCAN_RX1_IRQN, CAN_IRQ_PRIORITY);
    nvic_enable_irq(BXCAN_RX0_IRQN);
    nvic_enable_irq(BXCAN_RX1_IRQN);
    (void)hal_can_start(&can); /* FW_ETIMEDOUT without a bus: joined later in can_port_poll() */
    return FW_OK;
}

int can_port_send(const hal_can_frame_t *f)
{
    if (!ready) {
        return FW_EPERM;
    }
    const int rc = hal_can_send(&can, f, NULL);
    if (rc == FW_EIO) {
        return FW_EPERM; /* bus-off: not on the bus until it recovers */
    }
    return rc;
}

int can_port_recv(hal_can_frame_t *f)
{
    if (rxq_tail == rxq_head) {
        return FW_EAGAIN;
    }
    *f = rxq[rxq_tail % RX_QUEUE];
    rxq_tail++;
    return FW_OK;
}

void can_port_poll(void)
{
    if (!ready) {
        return;
    }
    if (!can.started && (can.regs->MSR & BXCAN_MSR_INAK) == 0u) {
        can.started = 1u;
    }
    (void)hal_can_tx_poll(&can, NULL, NULL);
    hal_can_status_t st;
    if (hal_can_status(&can, &st) != FW_OK) {
        return;
    }
    if (st.lec != HAL_CAN_LEC_NONE && st.lec != HAL_CAN_LEC_UNCHANGED) {
        pending.errors++;
    }
    const uint32_t lost = rx_lost + st.rx_overruns;
    pending.errors += lost - rx_lost_seen;
    rx_lost_seen = lost;
    if (st.state != last_state) {
        if (st.state == HAL_CAN_ERROR_PASSIVE) {
            pending.passive = 1u;
        } else if (st.state == HAL_CAN_BUS_OFF) {
            pending.bus_off = 1u;
        } else if (last_state == HAL_CAN_BUS_OFF) {
            pending.restarted = 1u;
        } else {
            /* no change worth an event */
        }
        last_state = st.state;
    }
}

int can_port_busy(void)
{
    return rxq_head != rxq_tail; /* frames the loop has not taken yet */
}

void can_port_take_events(can_port_events_t *ev)
{
    *ev = pending;
    pending = (can_port_events_t){0};
}

void can_port_emergency_send(const hal_can_frame_t *f)
{
    /* A driver instance on the stack: the fixed register block, no RAM state. */
    bxcan_t dev = {
        .regs = (volatile bxcan_regs_t *)BXCAN1_BASE, .timeout_polls = 1u, .started = 1u};
    for (uint32_t i = 0; i < EMERGENCY_TME_POLLS; i++) {
        if (hal_can_send(&dev, f, NULL) != FW_EAGAIN) {
            return;
        }
    }
}
