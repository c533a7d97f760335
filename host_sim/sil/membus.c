/*
 * The in-memory CAN bus of the SIL (membus.h).
 */
#include "membus.h"

#include <errno.h>
#include <string.h>

void membus_init(membus_t *b)
{
    memset(b, 0, sizeof(*b));
}

int membus_attach(membus_t *b, const uint16_t *ids, size_t n_ids)
{
    if (ids == NULL && n_ids > 0) {
        return -EINVAL;
    }
    for (size_t i = 0; i < n_ids; i++) {
        if (ids[i] >= MEMBUS_ID_SPACE) {
            return -EINVAL;
        }
    }
    if (b->n_ports >= MEMBUS_MAX_PORTS) {
        return -ENOSPC;
    }
    membus_port_t *p = &b->port[b->n_ports];
    memset(p, 0, sizeof(*p));
    if (ids == NULL) {
        memset(p->accept, 0xFF, sizeof(p->accept));
    }
    for (size_t i = 0; i < n_ids; i++) {
        p->accept[ids[i] / 8] |= (uint8_t)(1u << (ids[i] % 8));
    }
    return b->n_ports++;
}

int membus_send(membus_t *b, int from, uint16_t id, uint8_t dlc, const uint8_t *data)
{
    if (from < 0 || from >= b->n_ports || id >= MEMBUS_ID_SPACE || dlc > 8 ||
        (dlc > 0 && data == NULL)) {
        return -EINVAL;
    }
    b->sent++;
    int queued = 0;
    bool full = false;
    for (int i = 0; i < b->n_ports; i++) {
        membus_port_t *p = &b->port[i];
        if (i == from || !(p->accept[id / 8] & (1u << (id % 8)))) {
            continue;
        }
        if (p->len == MEMBUS_QUEUE_LEN) {
            p->overflows++;
            full = true;
            continue;
        }
        membus_frame_t *f = &p->q[(p->head + p->len) % MEMBUS_QUEUE_LEN];
        memset(f, 0, sizeof(*f));
        f->id = id;
        f->dlc = dlc;
        if (dlc > 0) {
            memcpy(f->data, data, dlc);
        }
        p->len++;
        p->received++;
        queued++;
    }
    return full ? -ENOBUFS : queued;
}

bool membus_recv(membus_t *b, int port, membus_frame_t *f)
{
    if (port < 0 || port >= b->n_ports || b->port[port].len == 0) {
        return false;
    }
    membus_port_t *p = &b->port[port];
    *f = p->q[p->head];
    p->head = (p->head + 1) % MEMBUS_QUEUE_LEN;
    p->len--;
    return true;
}

size_t membus_pending(const membus_t *b, int port)
{
    return port < 0 || port >= b->n_ports ? 0 : b->port[port].len;
}
