/* SocketCAN raw socket for the posix port. */
#include "can_socket.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "node.h"

#define MAX_FILTERS 64

int can_socket_open(can_socket_t *s, const char *ifname, const uint16_t *ids, size_t n_ids, char *msg,
                    size_t msglen)
{
    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (strlen(ifname) == 0 || strlen(ifname) >= sizeof s->ifname || strlen(ifname) >= IFNAMSIZ) {
        snprintf(msg, msglen, "bad CAN interface name '%s'", ifname);
        return -EINVAL;
    }
    if (n_ids > MAX_FILTERS) {
        snprintf(msg, msglen, "too many receive filters (%zu)", n_ids);
        return -EINVAL;
    }
    snprintf(s->ifname, sizeof s->ifname, "%s", ifname);
    int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        int e = errno;
        snprintf(msg, msglen,
                 e == EAFNOSUPPORT ? "this kernel has no SocketCAN (socket(PF_CAN): %s); run under `owmr vcan --`"
                                   : "socket(PF_CAN): %s",
                 strerror(e));
        return -e;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        int e = errno;
        snprintf(msg, msglen, "CAN interface '%s' not found (%s)", ifname, strerror(e));
        close(fd);
        return -e;
    }
    struct can_filter filters[MAX_FILTERS];
    for (size_t i = 0; i < n_ids; i++) {
        filters[i].can_id = ids[i] & CAN_SFF_MASK;
        filters[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG; /* standard data frames only */
    }
    can_err_mask_t err_mask = CAN_ERR_MASK;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters, (socklen_t)(n_ids * sizeof filters[0])) < 0 ||
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
        int e = errno;
        snprintf(msg, msglen, "setsockopt(CAN_RAW_FILTER/ERR_FILTER) on '%s': %s", ifname, strerror(e));
        close(fd);
        return -e;
    }
    int flags = fcntl(fd, F_GETFL, 0);
    if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
        int e = errno;
        snprintf(msg, msglen, "fcntl(O_NONBLOCK): %s", strerror(e));
        close(fd);
        return -e;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        int e = errno;
        snprintf(msg, msglen, "bind to CAN interface '%s': %s", ifname, strerror(e));
        close(fd);
        return -e;
    }
    s->fd = fd;
    return 0;
}

static uint8_t error_flags(const struct can_frame *f)
{
    uint8_t flags = NODE_CANERR_OTHER;
    if ((f->can_id & CAN_ERR_BUSOFF) != 0u) {
        flags |= NODE_CANERR_BUSOFF;
    }
    if ((f->can_id & CAN_ERR_CRTL) != 0u &&
        (f->data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0u) {
        flags |= NODE_CANERR_PASSIVE;
    }
    if ((f->can_id & CAN_ERR_RESTARTED) != 0u) {
        flags |= NODE_CANERR_RESTART;
    }
    return flags;
}

int can_socket_recv(can_socket_t *s, can_socket_frame_t *out)
{
    struct can_frame f;
    ssize_t n = read(s->fd, &f, sizeof f);
    if (n < 0) {
        return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -errno;
    }
    if ((size_t)n != sizeof f) {
        return -EIO; /* CAN FD frames are not enabled, so this does not happen */
    }
    memset(out, 0, sizeof *out);
    if ((f.can_id & CAN_ERR_FLAG) != 0u) {
        out->is_error = 1;
        out->err_flags = error_flags(&f);
        return 1;
    }
    out->id = (uint16_t)(f.can_id & CAN_SFF_MASK);
    out->dlc = f.can_dlc > 8u ? 8u : f.can_dlc;
    memcpy(out->data, f.data, out->dlc);
    return 1;
}

int can_socket_send(can_socket_t *s, uint16_t id, uint8_t dlc, const uint8_t *data)
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id & CAN_SFF_MASK;
    f.can_dlc = dlc > 8u ? 8u : dlc;
    memcpy(f.data, data, f.can_dlc);
    for (int attempt = 0;; attempt++) {
        ssize_t n = write(s->fd, &f, sizeof f);
        if (n == (ssize_t)sizeof f) {
            return 0;
        }
        int e = n < 0 ? errno : EIO;
        if (e == EINTR) {
            continue;
        }
        if (e != ENOBUFS && e != EAGAIN && e != EWOULDBLOCK) {
            return -e;
        }
        if (attempt >= CAN_SOCKET_SEND_RETRIES) {
            s->send_drops++;
            return -ENOBUFS;
        }
        s->send_retries++;
        struct pollfd p = {.fd = s->fd, .events = POLLOUT};
        (void)poll(&p, 1, CAN_SOCKET_RETRY_WAIT_MS);
    }
}

void can_socket_close(can_socket_t *s)
{
    if (s->fd >= 0) {
        close(s->fd);
        s->fd = -1;
    }
}
