/*
 * An in-memory CAN bus for the software-in-the-loop run (SIL): the frames
 * the nodes of one process send each other, in the order they were sent,
 * with SocketCAN's receive semantics. No heap, no I/O, one instance struct.
 *
 * - A node attaches a port with its acceptance filter, the identifiers it
 *   reads (the list its kernel filter would have: CAN_RAW_FILTER entries with
 *   mask 0x7FF), or every identifier.
 * - membus_send() puts a copy of the frame into the queue of every other
 *   port whose filter passes it, never back into the sender's own (SocketCAN
 *   without CAN_RAW_RECV_OWN_MSGS). Each port reads its frames in the order
 *   they were sent, which is all the order a CAN bus guarantees a receiver.
 * - A queue holds MEMBUS_QUEUE_LEN frames. A frame for a full queue is not
 *   queued there (the others still get it); the port counts it in
 *   `overflows` and membus_send() returns -ENOBUFS, so that a run never
 *   loses a frame without knowing.
 */
#ifndef OWMR_SIL_MEMBUS_H
#define OWMR_SIL_MEMBUS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define MEMBUS_MAX_PORTS 4
#define MEMBUS_QUEUE_LEN 64  /* frames per port */
#define MEMBUS_ID_SPACE 2048 /* 11-bit identifiers */
#define MEMBUS_ALL NULL      /* membus_attach(b, MEMBUS_ALL, 0): every identifier */

/** One classic CAN data frame. */
typedef struct {
    uint16_t id;     /**< 11-bit identifier */
    uint8_t dlc;     /**< 0..8 */
    uint8_t data[8]; /**< payload; bytes past dlc are 0 */
} membus_frame_t;

typedef struct {
    uint8_t accept[MEMBUS_ID_SPACE / 8]; /**< bit id: the filter passes it */
    membus_frame_t q[MEMBUS_QUEUE_LEN];  /**< ring of received frames */
    size_t head;                         /**< index of the oldest */
    size_t len;                          /**< frames queued */
    uint32_t received;                   /**< frames queued so far */
    uint32_t overflows;                  /**< frames lost to a full queue */
} membus_port_t;

typedef struct {
    membus_port_t port[MEMBUS_MAX_PORTS];
    int n_ports;
    uint64_t sent; /**< frames sent (each counted once) */
} membus_t;

void membus_init(membus_t *b);

/**
 * Attaches a port that reads the n_ids identifiers of ids (MEMBUS_ALL and 0:
 * every identifier). Returns the port number (0, 1, ...), or -EINVAL for an
 * identifier above 0x7FF or ids NULL with n_ids > 0, -ENOSPC when
 * MEMBUS_MAX_PORTS are attached.
 */
int membus_attach(membus_t *b, const uint16_t *ids, size_t n_ids);

/**
 * Sends a frame from port `from` to every other port whose filter passes
 * it. Returns how many ports queued it, -EINVAL for a bad port, identifier
 * (> 0x7FF) or dlc (> 8), or -ENOBUFS when a receiver's queue was full.
 */
int membus_send(membus_t *b, int from, uint16_t id, uint8_t dlc, const uint8_t *data);

/** Takes the oldest frame queued for port; false when there is none. */
bool membus_recv(membus_t *b, int port, membus_frame_t *f);

/** Frames queued for port (0 for a bad port). */
size_t membus_pending(const membus_t *b, int port);

#endif
