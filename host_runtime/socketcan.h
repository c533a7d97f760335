/*
 * SocketCAN raw socket for the owmr host programs (owmr-fw, owmr-plant,
 * owmr-planner): the only code of theirs that knows about Linux CAN.
 *
 * One socket per program: bound to one interface, non-blocking, kernel
 * acceptance filters for the program's standard identifiers, every error
 * frame enabled and reported. The fd is for the caller's poll/epoll loop.
 * Every call returns 0 (or a count) or -errno; sock_open also writes a
 * sentence naming the interface and the cause.
 */
#ifndef OWMR_HOST_SOCKETCAN_H
#define OWMR_HOST_SOCKETCAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SOCK_IFNAME_LEN 16      /* IFNAMSIZ: 15 characters and the NUL */
#define SOCK_MAX_FILTERS 256    /* identifiers sock_open accepts: a fleet bus of 15 robots */
#define SOCK_MSG_LEN 256        /* a buffer that holds any sock_open message */
#define SOCK_TX_RETRIES 3       /* ENOBUFS/EAGAIN retries before a frame is dropped */
#define SOCK_TX_RETRY_WAIT_MS 1 /* wait for POLLOUT at most this long before each retry */

/* Error-frame summary (SOCK_ERR_*), from the class bits of linux/can/error.h. */
#define SOCK_ERR_PASSIVE 0x01u   /* controller went error passive (rx or tx) */
#define SOCK_ERR_BUSOFF 0x02u    /* controller went bus-off */
#define SOCK_ERR_RESTARTED 0x04u /* controller restarted after bus-off */

typedef struct {
    int fd;                       /* raw CAN socket, -1 when closed */
    char ifname[SOCK_IFNAME_LEN]; /* interface name */
    uint32_t tx_frames;           /* frames sent */
    uint32_t tx_retries;          /* ENOBUFS/EAGAIN retries that were needed */
    uint32_t tx_drops;            /* frames dropped after SOCK_TX_RETRIES retries */
    uint32_t rx_frames;           /* data frames received (after the kernel filters) */
    uint32_t rx_errors;           /* error frames received */
} sock_t;

/* One received frame: a standard data frame or an error frame. */
typedef struct {
    bool is_error;      /* an error frame: err_class, err_flags and data valid, id and dlc 0 */
    uint16_t id;        /* 11-bit identifier */
    uint8_t dlc;        /* the frame's DLC as received, 0..15 (9..15 only from a faulty
                           sender: never clamped, the reader rejects it); data[min(dlc,8)..7]
                           are 0 */
    uint8_t data[8];    /* payload, or the error frame's data (linux/can/error.h) */
    uint32_t err_class; /* CAN_ERR_* class bits of an error frame */
    uint8_t err_flags;  /* SOCK_ERR_* of an error frame */
} sock_frame_t;

/*
 * Opens a raw CAN socket on ifname: bound, non-blocking, close-on-exec,
 * receiving only the standard data frames with the identifiers ids[0..n_ids)
 * (at most SOCK_MAX_FILTERS) plus every error frame. Returns 0 or -errno:
 * -EINVAL (empty name, too many ids), -ENAMETOOLONG, -EAFNOSUPPORT (this
 * kernel has no SocketCAN), -ENODEV (no such interface) or the errno of
 * socket/setsockopt/bind. On error msg (msg_len bytes, SOCK_MSG_LEN is
 * enough) holds a sentence naming the interface and the cause; s->fd is -1.
 */
int sock_open(sock_t *s, const char *ifname, const uint16_t *ids, size_t n_ids, char *msg,
              size_t msg_len);

/* Sets the socket's receive buffer (SO_RCVBUF), for a reader that may stall. */
int sock_set_rcvbuf(sock_t *s, int bytes);

/*
 * Sends one standard data frame (dlc 0..8). ENOBUFS/EAGAIN are retried up to
 * SOCK_TX_RETRIES times, waiting for POLLOUT at most SOCK_TX_RETRY_WAIT_MS
 * before each; then the frame is dropped and counted in tx_drops.
 * Returns 0, -ENOBUFS (dropped), -EINVAL (dlc > 8) or another -errno.
 */
int sock_send(sock_t *s, uint16_t id, const uint8_t *data, uint8_t dlc);

/*
 * Reads one frame, waiting at most timeout_ms for it (0: do not wait,
 * -1: without a limit). Returns 1 (a frame in *f), 0 (nothing came, or a
 * signal interrupted the wait) or -errno.
 */
int sock_recv(sock_t *s, sock_frame_t *f, int timeout_ms);

/* Closes the socket; a closed one is left alone. */
void sock_close(sock_t *s);

#endif /* OWMR_HOST_SOCKETCAN_H */
