/**
 * @file can_io.h
 * @brief The plant's SocketCAN port: one raw socket with kernel ID filters,
 * non-blocking, read in a poll loop. The only file of the plant that talks to
 * the CAN bus.
 */
#ifndef OWMR_PLANT_CAN_IO_H
#define OWMR_PLANT_CAN_IO_H

#include <stddef.h>
#include <stdint.h>

#include <net/if.h>

#include <linux/can.h>

typedef struct {
    int fd;                 /**< raw CAN socket, -1 when closed. */
    char ifname[IFNAMSIZ];  /**< interface name. */
    uint32_t tx_frames;     /**< frames sent. */
    uint32_t tx_dropped;    /**< frames dropped after the bounded ENOBUFS retry. */
    uint32_t rx_frames;     /**< frames received (after the kernel filters). */
    uint32_t rx_errors;     /**< error frames received. */
} canio_t;

/**
 * Opens a raw CAN socket on ifname, non-blocking, receiving only the standard
 * IDs in ids[0..n_ids) and error frames. Returns 0 or a negative errno:
 * -EAFNOSUPPORT (no SocketCAN in the kernel), -ENODEV (no such interface),
 * -ENAMETOOLONG, or the errno of socket/bind/setsockopt. On error, msg
 * (msg_len bytes) holds a sentence naming the interface and the cause.
 */
int canio_open(canio_t *c, const char *ifname, const uint32_t *ids, size_t n_ids, char *msg, size_t msg_len);

void canio_close(canio_t *c);

/**
 * Sends one standard-ID data frame. On ENOBUFS/EAGAIN it waits for the socket
 * to become writable, up to 10 tries of 1 ms each, then drops the frame and
 * counts it. Returns 0, -ENOBUFS (dropped) or another negative errno.
 */
int canio_send(canio_t *c, uint32_t id, const uint8_t *data, uint8_t dlc);

/**
 * Receives one frame, waiting at most timeout_ms (0: do not wait, -1: forever).
 * Returns 1 (frame in *f), 0 (timeout, or interrupted by a signal) or a
 * negative errno. Error frames are counted and returned with CAN_ERR_FLAG set.
 */
int canio_recv(canio_t *c, struct can_frame *f, int timeout_ms);

#endif
