/* SocketCAN raw socket for the owmr host programs. */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE
#endif
#include "socketcan.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

_Static_assert(SOCK_IFNAME_LEN == IFNAMSIZ, "SOCK_IFNAME_LEN is IFNAMSIZ");
_Static_assert(CAN_MAX_DLEN == 8, "classic CAN frames");

int sock_open(sock_t *s, const char *ifname, const uint16_t *ids, size_t n_ids, char *msg,
              size_t msg_len)
{
    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (ifname[0] == '\0') {
        snprintf(msg, msg_len, "empty CAN interface name");
        return -EINVAL;
    }
    if (strlen(ifname) >= SOCK_IFNAME_LEN) {
        snprintf(msg, msg_len, "CAN interface name '%s' is too long (at most %d characters)",
                 ifname, SOCK_IFNAME_LEN - 1);
        return -ENAMETOOLONG;
    }
    if (n_ids > SOCK_MAX_FILTERS) {
        snprintf(msg, msg_len, "too many receive filters for '%s' (%zu, at most %d)", ifname, n_ids,
                 SOCK_MAX_FILTERS);
        return -EINVAL;
    }
    snprintf(s->ifname, sizeof s->ifname, "%s", ifname);
    const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        const int e = errno;
        snprintf(msg, msg_len, "cannot open a CAN socket for '%s': %s%s", ifname, strerror(e),
                 e == EAFNOSUPPORT
                     ? " (this kernel has no SocketCAN; run inside `owmr vcan -- ...`)"
                     : "");
        return -e;
    }
    const unsigned idx = if_nametoindex(ifname);
    if (idx == 0) {
        snprintf(msg, msg_len, "CAN interface '%s' not found (%s)", ifname, strerror(errno));
        close(fd);
        return -ENODEV;
    }
    struct can_filter filters[SOCK_MAX_FILTERS];
    for (size_t i = 0; i < n_ids; i++) {
        filters[i].can_id = ids[i] & CAN_SFF_MASK;
        filters[i].can_mask =
            CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG; /* standard data frames only */
    }
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters,
                   (socklen_t)(n_ids * sizeof filters[0])) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
        const int e = errno;
        snprintf(msg, msg_len, "setsockopt(CAN_RAW_FILTER/ERR_FILTER) on CAN interface '%s': %s",
                 ifname, strerror(e));
        close(fd);
        return -e;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        const int e = errno;
        snprintf(msg, msg_len, "cannot bind to CAN interface '%s': %s", ifname, strerror(e));
        close(fd);
        return -e;
    }
    s->fd = fd;
    return 0;
}

int sock_set_rcvbuf(sock_t *s, int bytes)
{
    return setsockopt(s->fd, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes) < 0 ? -errno : 0;
}

int sock_send(sock_t *s, uint16_t id, const uint8_t *data, uint8_t dlc)
{
    if (dlc > CAN_MAX_DLEN) {
        return -EINVAL;
    }
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id & CAN_SFF_MASK;
    f.can_dlc = dlc;
    memcpy(f.data, data, dlc);
    for (int retries = 0;;) {
        const ssize_t n = write(s->fd, &f, sizeof f);
        if (n == (ssize_t)sizeof f) {
            s->tx_frames++;
            return 0;
        }
        const int e = n < 0 ? errno : EIO;
        if (e == EINTR) {
            continue;
        }
        if (e != ENOBUFS && e != EAGAIN && e != EWOULDBLOCK) {
            return -e;
        }
        if (retries >= SOCK_TX_RETRIES) {
            s->tx_drops++;
            return -ENOBUFS;
        }
        retries++;
        s->tx_retries++;
        struct pollfd p = {.fd = s->fd, .events = POLLOUT};
        (void)poll(&p, 1, SOCK_TX_RETRY_WAIT_MS);
    }
}

static uint8_t error_flags(const struct can_frame *f)
{
    uint8_t flags = 0;
    if ((f->can_id & CAN_ERR_CRTL) != 0u &&
        (f->data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0u) {
        flags |= SOCK_ERR_PASSIVE;
    }
    if ((f->can_id & CAN_ERR_BUSOFF) != 0u) {
        flags |= SOCK_ERR_BUSOFF;
    }
    if ((f->can_id & CAN_ERR_RESTARTED) != 0u) {
        flags |= SOCK_ERR_RESTARTED;
    }
    return flags;
}

int sock_recv(sock_t *s, sock_frame_t *out, int timeout_ms)
{
    for (;;) {
        struct can_frame f;
        const ssize_t n = read(s->fd, &f, sizeof f);
        if (n == (ssize_t)sizeof f) {
            memset(out, 0, sizeof *out);
            if ((f.can_id & CAN_ERR_FLAG) != 0u) {
                s->rx_errors++;
                out->is_error = true;
                out->err_class = f.can_id & CAN_ERR_MASK;
                out->err_flags = error_flags(&f);
                memcpy(out->data, f.data, sizeof out->data);
                return 1;
            }
            if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0u) {
                continue; /* not let through by the filters; skipped if it comes anyway */
            }
            s->rx_frames++;
            out->id = (uint16_t)(f.can_id & CAN_SFF_MASK);
            /* A DLC of 9..15 is passed on as it is, for the reader to reject:
             * clamped to 8 it would pass as a valid 8-byte frame. */
            out->dlc = (uint8_t)(f.can_dlc & 0x0Fu);
            memcpy(out->data, f.data, out->dlc > CAN_MAX_DLEN ? CAN_MAX_DLEN : out->dlc);
            return 1;
        }
        if (n >= 0) {
            return -EIO; /* short read: CAN FD is not enabled, so this does not happen */
        }
        if (errno == EINTR) {
            return 0;
        }
        if (errno != EAGAIN && errno != EWOULDBLOCK) {
            return -errno;
        }
        if (timeout_ms == 0) {
            return 0;
        }
        struct pollfd p = {.fd = s->fd, .events = POLLIN};
        const int r = poll(&p, 1, timeout_ms);
        if (r == 0) {
            return 0;
        }
        if (r < 0) {
            return errno == EINTR ? 0 : -errno;
        }
        if ((p.revents & (POLLERR | POLLNVAL)) != 0) {
            return -EIO;
        }
        timeout_ms = 0; /* readable now: read once more without waiting */
    }
}

void sock_close(sock_t *s)
{
    if (s->fd >= 0) {
        close(s->fd);
        s->fd = -1;
    }
}
