#include "can_io.h"

#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <linux/can/error.h>
#include <linux/can/raw.h>

#define CANIO_MAX_FILTERS 64
#define CANIO_TX_RETRIES 10

int canio_open(canio_t *c, const char *ifname, const uint32_t *ids, size_t n_ids, char *msg, size_t msg_len)
{
    memset(c, 0, sizeof(*c));
    c->fd = -1;
    if (strlen(ifname) >= IFNAMSIZ || ifname[0] == '\0') {
        snprintf(msg, msg_len, "CAN interface name '%s' is empty or too long", ifname);
        return -ENAMETOOLONG;
    }
    if (n_ids > CANIO_MAX_FILTERS) {
        snprintf(msg, msg_len, "too many CAN filters (%zu)", n_ids);
        return -EINVAL;
    }
    snprintf(c->ifname, sizeof(c->ifname), "%s", ifname);
    const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        const int e = errno;
        snprintf(msg, msg_len,
                 "cannot open a CAN socket for '%s': %s%s", ifname, strerror(e),
                 e == EAFNOSUPPORT ? " (this kernel has no SocketCAN; run inside `owmr vcan -- ...`)" : "");
        return -e;
    }
    const unsigned idx = if_nametoindex(ifname);
    if (idx == 0) {
        snprintf(msg, msg_len, "CAN interface '%s' not found (%s)", ifname, strerror(errno));
        close(fd);
        return -ENODEV;
    }
    struct can_filter filters[CANIO_MAX_FILTERS];
    for (size_t i = 0; i < n_ids; i++) {
        filters[i].can_id = ids[i] & CAN_SFF_MASK;
        filters[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters, (socklen_t)(n_ids * sizeof(filters[0]))) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
        const int e = errno;
        snprintf(msg, msg_len, "setsockopt on CAN interface '%s': %s", ifname, strerror(e));
        close(fd);
        return -e;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof(addr));
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
        const int e = errno;
        snprintf(msg, msg_len, "cannot bind to CAN interface '%s': %s", ifname, strerror(e));
        close(fd);
        return -e;
    }
    c->fd = fd;
    return 0;
}

void canio_close(canio_t *c)
{
    if (c->fd >= 0) {
        close(c->fd);
        c->fd = -1;
    }
}

int canio_send(canio_t *c, uint32_t id, const uint8_t *data, uint8_t dlc)
{
    struct can_frame f;
    memset(&f, 0, sizeof(f));
    if (dlc > CAN_MAX_DLEN) {
        return -EINVAL;
    }
    f.can_id = id & CAN_SFF_MASK;
    f.can_dlc = dlc;
    memcpy(f.data, data, dlc);
    for (int attempt = 0; attempt <= CANIO_TX_RETRIES; attempt++) {
        const ssize_t n = write(c->fd, &f, sizeof(f));
        if (n == (ssize_t)sizeof(f)) {
            c->tx_frames++;
            return 0;
        }
        if (n >= 0) {
            return -EIO;
        }
        if (errno == EINTR) {
            continue;
        }
        if (errno != ENOBUFS && errno != EAGAIN) {
            return -errno;
        }
        struct pollfd p = {.fd = c->fd, .events = POLLOUT};
        (void)poll(&p, 1, 1);
    }
    c->tx_dropped++;
    return -ENOBUFS;
}

int canio_recv(canio_t *c, struct can_frame *f, int timeout_ms)
{
    for (;;) {
        const ssize_t n = read(c->fd, f, sizeof(*f));
        if (n == (ssize_t)sizeof(*f)) {
            c->rx_frames++;
            if (f->can_id & CAN_ERR_FLAG) {
                c->rx_errors++;
            }
            return 1;
        }
        if (n >= 0) {
            return -EIO; /* short read: not a classic CAN frame */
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
        struct pollfd p = {.fd = c->fd, .events = POLLIN};
        const int r = poll(&p, 1, timeout_ms);
        if (r == 0) {
            return 0;
        }
        if (r < 0) {
            return errno == EINTR ? 0 : -errno;
        }
        timeout_ms = 0; /* readable now: read once more without waiting */
        if (p.revents & (POLLERR | POLLNVAL)) {
            return -EIO;
        }
    }
}
