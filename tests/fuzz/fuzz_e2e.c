/* libFuzzer harness: the E2E receiver (can_protocol/include/e2e.h) over
 * sequences of e2e_rx_check() calls.
 *
 * Input: a 6-byte configuration (Data ID low and high, DLC, max_delta, the
 * candidate gap resync_ms in 100 ms, 0 = no limit, sync_counter; raw, so
 * e2e_rx_init()'s own refusals are exercised too), then records of 11 bytes:
 *
 *   dt     milliseconds the clock advances (0..249), or 1..6 s for 250..255;
 *   flags  bit 0: a genuine frame (the sender's next counter and the right
 *          CRC over the payload bytes); bit 1: the right CRC only (the
 *          fuzzer's own counter); bit 2: e2e_rx_resync() first;
 *   dlc    low nibble, 0..15 (a genuine frame has the configured DLC);
 *   frame  8 bytes.
 *
 * Invariants after each check: an accepted frame has the configured DLC and
 * the CRC e2e_frame_crc() computes (a frame whose CRC is wrong is never
 * accepted); exactly the counter named by the status advances (n_ok for an
 * accepted frame, n_dlc, n_crc, n_repeated, n_jump); an accepted frame leaves
 * the receiver synchronised on its counter at this time; E2E_OK is a step of
 * 1, E2E_OK_LOST a step of 2..max_delta with n_lost grown by the frames
 * missed; a rejected frame never moves the window (synced, last_counter,
 * last_ms); a synchronised receiver starts a new window (INITIAL) only as a
 * confirmed resynchronisation (n_resync). A violation aborts. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "e2e.h"

#define CFG_LEN 6u
#define REC_LEN 11u

static void violated(const char *what, int status, long value)
{
    fprintf(stderr, "invariant violated: %s (status %d, value %ld)\n", what, status, value);
    abort();
}

static uint32_t total(const e2e_rx_t *rx)
{
    return rx->n_ok + rx->n_dlc + rx->n_crc + rx->n_repeated + rx->n_jump;
}

/* The counter a status advances; *known = false for a status of its own
 * (only n_ok is checked for those). */
static uint32_t status_count(const e2e_rx_t *rx, e2e_status_t st, bool *known)
{
    switch (st) {
    case E2E_OK:
    case E2E_OK_LOST:
    case E2E_OK_INITIAL:
        return rx->n_ok;
    case E2E_ERR_DLC:
        return rx->n_dlc;
    case E2E_ERR_CRC:
        return rx->n_crc;
    case E2E_ERR_REPEATED:
        return rx->n_repeated;
    case E2E_ERR_JUMP:
        return rx->n_jump;
    default:
        *known = false;
        return 0u;
    }
}

static void check_one(e2e_rx_t *rx, const uint8_t *frame, uint8_t dlc, uint32_t now)
{
    const e2e_rx_t before = *rx;
    const e2e_status_t st = e2e_rx_check(rx, frame, dlc, now);
    const uint8_t counter = dlc <= E2E_MAX_DLC ? e2e_frame_counter(frame, dlc) : 0u;
    if (st >= 0) {
        if (dlc != rx->cfg.dlc) {
            violated("accepted a frame of the wrong DLC", st, dlc);
        }
        if (frame[dlc - 1u] != e2e_frame_crc(rx->cfg.data_id, frame, dlc)) {
            violated("accepted a frame whose CRC is wrong", st, frame[dlc - 1u]);
        }
        if (rx->n_ok != before.n_ok + 1u || !rx->synced || rx->last_counter != counter ||
            rx->last_ms != now) {
            violated("accepted frame not recorded", st, (long)rx->n_ok);
        }
        const uint8_t step = (uint8_t)((counter - before.last_counter) & 0x0Fu);
        if (st == E2E_OK && (!before.synced || step != 1u)) {
            violated("E2E_OK without a counter step of 1", st, step);
        }
        if (st == E2E_OK_LOST && (!before.synced || step < 2u || step > rx->cfg.max_delta ||
                                  rx->n_lost != before.n_lost + (uint32_t)(step - 1u))) {
            violated("E2E_OK_LOST inconsistent with the counter step", st, step);
        }
        if (st == E2E_OK_INITIAL && before.synced && rx->n_resync != before.n_resync + 1u) {
            violated("a synchronised receiver restarted without a confirmed resync", st,
                     (long)rx->n_resync);
        }
    } else if (rx->n_ok != before.n_ok) {
        violated("a rejected frame counted as accepted", st, (long)rx->n_ok);
    } else if (rx->synced != before.synced || rx->last_counter != before.last_counter ||
               rx->last_ms != before.last_ms) {
        violated("a rejected frame moved the window", st, (long)rx->last_counter);
    }
    bool known = true;
    const uint32_t now_count = status_count(rx, st, &known),
                   was = status_count(&before, st, &known);
    if (known && (now_count != was + 1u || total(rx) != total(&before) + 1u)) {
        violated("not exactly the status's own counter advanced", st, (long)total(rx));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *in, size_t size)
{
    if (size < CFG_LEN) {
        return 0;
    }
    const e2e_cfg_t cfg = {.data_id = (uint16_t)(in[0] | in[1] << 8),
                           .dlc = in[2],
                           .max_delta = in[3],
                           .resync_ms = (uint32_t)in[4] * 100u,
                           .sync_counter = in[5]};
    e2e_rx_t rx;
    if (e2e_rx_init(&rx, &cfg) != 0) {
        return 0;
    }
    e2e_tx_t tx;
    if (e2e_tx_init(&tx, cfg.data_id, cfg.dlc) != 0) {
        violated("the sender refused a configuration the receiver took", 0, cfg.dlc);
    }
    uint32_t now = 0u;
    for (size_t off = CFG_LEN; off + REC_LEN <= size; off += REC_LEN) {
        const uint8_t *rec = in + off;
        now += rec[0] < 250u ? rec[0] : (uint32_t)(rec[0] - 249u) * 1000u;
        uint8_t dlc = rec[2] & 0x0Fu, frame[E2E_MAX_DLC];
        memcpy(frame, rec + 3, sizeof frame);
        if ((rec[1] & 4u) != 0u) {
            e2e_rx_resync(&rx);
        }
        if ((rec[1] & 1u) != 0u) {
            dlc = cfg.dlc;
            (void)e2e_tx_protect(&tx, frame);
        } else if ((rec[1] & 2u) != 0u && dlc >= E2E_MIN_DLC && dlc <= E2E_MAX_DLC) {
            frame[dlc - 1u] = e2e_frame_crc(cfg.data_id, frame, dlc);
        }
        check_one(&rx, frame, dlc, now);
    }
    return 0;
}
