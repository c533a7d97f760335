/*
 * The serial-line transport (can_port.h): slcan lines on USART1. Received
 * bytes go through the slcan decoder; commands are answered ('\r' / '\a'),
 * frames pass to the node while the channel is open. Every line the decoder
 * drops (corrupt, overlong, extended or remote frame, frame while closed,
 * bad command) and every received byte lost in the USART is one error
 * event, which main.c reports as a CAN error (FwDiag.can_errors). Output
 * frames are written only while the channel is open, as LAWICEL devices do.
 *
 * Whether the channel is open survives a reset that is not a power cycle
 * (fault handler, watchdog): the host's slcand opened it once and does not
 * know the MCU restarted, so after such a reset the image goes on sending,
 * starting with the node's boot-up heartbeat, which tells the commander.
 */
#include "can_port.h"

#include "fw_err.h"
#include "slcan.h"
#include "usart.h"

#define RX_QUEUE 16u /* frames decoded but not yet taken: a power of two */
#define EMERGENCY_TXE_POLLS 20000u

const char can_port_name[] = "slcan";

static slcan_t dec;
static hal_can_frame_t rxq[RX_QUEUE];
static uint32_t rxq_head;
static uint32_t rxq_tail;
static uint32_t errors_seen;
static uint32_t events;
/* "OPEN" and its complement while open; in RAM that Reset_Handler leaves alone. */
#define KEEP_OPEN_MAGIC 0x4F50454Eu
__attribute__((section(".noinit"))) static uint32_t keep_open[2];

static void remember_open(bool open)
{
    keep_open[0] = open ? KEEP_OPEN_MAGIC : 0u;
    keep_open[1] = open ? ~KEEP_OPEN_MAGIC : 0u;
}

int can_port_init(const can_port_config_t *cfg)
{
    if (cfg == NULL || cfg->clk == NULL) {
        return FW_EFAULT;
    }
    slcan_init(&dec);
    dec.open = keep_open[0] == KEEP_OPEN_MAGIC && keep_open[1] == ~KEEP_OPEN_MAGIC;
    remember_open(dec.open);
    usart1_init(cfg->clk->pclk2_hz, USART_BAUD);
    return FW_OK;
}

int can_port_send(const hal_can_frame_t *f)
{
    char line[SLCAN_FRAME_LINE_MAX];
    const size_t n = slcan_format(f, line, sizeof line);
    if (n == 0u) {
        return FW_EINVAL;
    }
    if (!dec.open) {
        return FW_EPERM;
    }
    return usart1_write((const uint8_t *)line, n) == n ? FW_OK : FW_EAGAIN;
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

static void reply(uint8_t c)
{
    /* A reply that finds the queue full is lost; the host's next command retries. */
    (void)usart1_write(&c, 1u);
}

void can_port_poll(void)
{
    /* Decode only while there is room for a frame, so none is lost here:
     * the bytes wait in the USART ring (and, under qemu, in the chardev). */
    while (rxq_head - rxq_tail < RX_QUEUE) {
        uint8_t c;
        if (usart1_read(&c, 1u) == 0u) {
            break;
        }
        hal_can_frame_t f;
        switch (slcan_rx_byte(&dec, c, &f)) {
        case SLCAN_EV_FRAME:
            rxq[rxq_head % RX_QUEUE] = f;
            rxq_head++;
            break;
        case SLCAN_EV_OK:
            remember_open(dec.open);
            reply((uint8_t)SLCAN_OK);
            break;
        case SLCAN_EV_ERROR:
            reply((uint8_t)SLCAN_ERROR);
            break;
        case SLCAN_EV_NONE:
        default:
            break;
        }
    }
    const uint32_t e = slcan_errors(&dec);
    events += (e - errors_seen) + usart1_take_rx_lost();
    errors_seen = e;
    usart1_poll_tx();
}

int can_port_busy(void)
{
    /* Output to move, or input the decoder left in the ring because the frame queue was full. */
    return usart1_tx_pending() != 0u || usart1_rx_pending() != 0u || rxq_head != rxq_tail;
}

void can_port_take_events(can_port_events_t *ev)
{
    *ev = (can_port_events_t){.errors = events};
    events = 0u;
}

void can_port_emergency_send(const hal_can_frame_t *f)
{
    /* A leading '\r' ends whatever line the fault interrupted: the host drops
     * that one as corrupt and reads this one whole. */
    char line[1u + SLCAN_FRAME_LINE_MAX] = {'\r'};
    const size_t n = slcan_format(f, &line[1], SLCAN_FRAME_LINE_MAX);
    if (n != 0u) {
        usart1_write_direct((const uint8_t *)line, 1u + n, EMERGENCY_TXE_POLLS);
    }
}
