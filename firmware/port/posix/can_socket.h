/*
 * SocketCAN raw socket for the posix port: the only file of the firmware that
 * knows about Linux CAN. Non-blocking, kernel acceptance filters for the
 * node's identifiers, error frames enabled.
 */
#ifndef OWMR_CAN_SOCKET_H
#define OWMR_CAN_SOCKET_H

#include <stddef.h>
#include <stdint.h>

#define CAN_SOCKET_SEND_RETRIES 3   /* ENOBUFS/EAGAIN retries before a frame is dropped */
#define CAN_SOCKET_RETRY_WAIT_MS 1  /* wait for POLLOUT between retries */

typedef struct {
    int fd;                /* -1 when closed */
    char ifname[16];       /* interface name */
    uint32_t send_retries; /* retries that were needed (ENOBUFS/EAGAIN) */
    uint32_t send_drops;   /* frames dropped after CAN_SOCKET_SEND_RETRIES */
} can_socket_t;

/* One received frame: data frame or error frame. */
typedef struct {
    int is_error;      /* 1: a CAN error frame (flags valid) */
    uint16_t id;       /* 11-bit identifier */
    uint8_t dlc;       /* 0..8 */
    uint8_t data[8];
    uint8_t err_flags; /* NODE_CANERR_* of an error frame */
} can_socket_frame_t;

/*
 * Opens a raw CAN socket on ifname, bound, non-blocking, receiving only the
 * standard data frames with the given identifiers plus every error frame.
 * Returns 0 or -errno; on error msg (size msglen) names the failing step.
 */
int can_socket_open(can_socket_t *s, const char *ifname, const uint16_t *ids, size_t n_ids, char *msg,
                    size_t msglen);

/* Reads one frame. Returns 1 (frame read), 0 (nothing pending) or -errno. */
int can_socket_recv(can_socket_t *s, can_socket_frame_t *f);

/*
 * Sends one standard data frame. ENOBUFS/EAGAIN are retried up to
 * CAN_SOCKET_SEND_RETRIES times, waiting for POLLOUT at most
 * CAN_SOCKET_RETRY_WAIT_MS each; then the frame is dropped and counted.
 * Returns 0, -ENOBUFS (dropped) or another -errno.
 */
int can_socket_send(can_socket_t *s, uint16_t id, uint8_t dlc, const uint8_t *data);

void can_socket_close(can_socket_t *s);

#endif /* OWMR_CAN_SOCKET_H */
