/**
 * @file can_port.h
 * @brief The image's CAN transport, chosen at link time.
 *
 * main.c talks to the bus only through these functions; exactly one of two
 * implementations is linked into an image:
 *
 *   can_port_bxcan.c  CAN1 through the bxCAN driver (bxcan.h) at the DBC's
 *                     bit rate, acceptance filters for the node's identifiers:
 *                     build/target/owmr-fw.elf, for a board with a transceiver;
 *   can_port_slcan.c  serial-line CAN (slcan.h) on USART1 (usart.h):
 *                     build/target/owmr-fw-slcan.elf, for qemu's netduinoplus2
 *                     and for a board on a USB-UART (slcand on the host).
 *
 * Classic 11-bit data frames only. Every function returns at once (no wait
 * without a bound) and is called from the main loop only, except
 * can_port_emergency_send(), which the fault handlers call.
 */
#ifndef OWMR_CAN_PORT_H
#define OWMR_CAN_PORT_H

#include <stdint.h>

#include "clock.h"
#include "hal_can.h"

/** What the transport needs at start-up. */
typedef struct {
    const clock_info_t *clk; /**< Bus clocks. */
    const uint16_t *ids;     /**< Identifiers the node receives (node_rx_ids()). */
    uint8_t n_ids;           /**< Their number. */
} can_port_config_t;

/** Errors and state changes since the last can_port_take_events(). */
typedef struct {
    uint32_t errors;   /**< Error events: error frames, dropped serial lines, lost bytes. */
    uint8_t passive;   /**< Entered error passive. */
    uint8_t bus_off;   /**< Went bus-off. */
    uint8_t restarted; /**< Left bus-off again. */
} can_port_events_t;

/** Name of the transport ("bxcan", "slcan"). */
extern const char can_port_name[];

/**
 * Brings the transport up. A bus that is not there yet is no error: the
 * port joins it when it appears (bxCAN: leaves initialisation mode; slcan:
 * the host opens the channel with `O`).
 * @return FW_OK, or the driver's error (bad bit timing, controller absent).
 */
int can_port_init(const can_port_config_t *cfg);

/**
 * Queues one frame.
 * @return FW_OK; FW_EAGAIN (no room: the frame is dropped, count it);
 *         FW_EPERM (not on a bus: closed channel or controller not started);
 *         FW_EINVAL (extended, remote or malformed frame).
 */
int can_port_send(const hal_can_frame_t *f);

/** Takes one received frame. @return FW_OK or FW_EAGAIN (none). */
int can_port_recv(hal_can_frame_t *f);

/** Moves data between the hardware and the queues; call every loop. */
void can_port_poll(void);

/** Non-zero while the transport has output to move or input not yet taken (the loop must not
 * sleep). */
int can_port_busy(void);

/** Fills *ev and clears it. */
void can_port_take_events(can_port_events_t *ev);

/**
 * Fault path: sends f with bounded waits, without the port's RAM state (the
 * registers are found at their fixed addresses); may be called before
 * can_port_init() or after memory was corrupted.
 */
void can_port_emergency_send(const hal_can_frame_t *f);

#endif /* OWMR_CAN_PORT_H */
