/**
 * @file e2e.h
 * @brief End-to-end protection of owmr CAN frames, AUTOSAR E2E style.
 *
 * Every protected frame ends with a CRC byte; the low nibble of the byte before
 * it is a 4-bit alive counter. The CRC is CRC-8/SAE-J1850 (polynomial 0x1D,
 * init 0xFF, xorout 0xFF, not reflected; check value 0x4B for "123456789")
 * computed in one run over the message's 16-bit Data ID (low byte, then high
 * byte) and the payload bytes 0 .. dlc-2. docs/can-protocol.md has the Data ID
 * table and the receiver rules implemented here.
 *
 * No heap, no floating point, no file-scope state: one e2e_tx_t per message a
 * node sends and one e2e_rx_t per message it receives. The protocol's own
 * parameters (the accepted counter step, the confirmation of a new sequence,
 * the resynchronisation time, the Data IDs) come from the DBC through
 * build/gen/owmr_protocol.h. Functions return 0 or a negative errno code of
 * fw_err.h, the project's one error scheme.
 *
 * The receiver follows AUTOSAR E2E Profile 1/11's counter check and sync
 * counter: a counter within 1..max_delta of the last accepted one is accepted
 * (the counter window); an equal one is REPEATED (unless it confirms a
 * candidate, below); any other is a wrong sequence (JUMP) that leaves the
 * window where it is and is only remembered as a candidate. The candidate
 * becomes the new window when sync_counter more frames follow on from it
 * (each 1..max_delta after the one before, each at most resync_ms after the
 * one before) with no frame of the established sequence in between. A
 * candidate that began behind the window (late or replayed frames look so) is
 * adopted only once the window has been quiet for resync_ms. Silence alone
 * never opens the window.
 */
#ifndef OWMR_E2E_H
#define OWMR_E2E_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define E2E_CRC8_POLY 0x1Du
#define E2E_CRC8_INIT 0xFFu
#define E2E_CRC8_XOROUT 0xFFu
#define E2E_COUNTER_MOD 16u /**< Counter 0..15, wraps 15 -> 0. */
#define E2E_MIN_DLC 2u      /**< Counter byte + CRC byte. */
#define E2E_MAX_DLC 8u
#define E2E_SYNC_COUNTER_MIN 1u /**< A jumped counter always needs a frame that follows on. */
/** Largest confirmation count accepted by e2e_rx_init: a longer candidate would
 * have to pass through the window (whose frames drop it) within 16 counts. */
#define E2E_SYNC_COUNTER_MAX 8u
/** A counter 0..E2E_BEHIND_MAX steps before the window's (half the ring) is
 * behind it: what a late or replayed frame of the sequence carries. */
#define E2E_BEHIND_MAX 7u

/** Result of a receive check. Values >= 0 accept the frame, < 0 reject it. */
typedef enum {
    E2E_OK = 0,      /**< Counter advanced by 1. */
    E2E_OK_LOST = 1, /**< Counter advanced by 2..max_delta: frames lost. */
    E2E_OK_INITIAL =
        2, /**< First frame after init/e2e_rx_resync, or the frame that confirms a new sequence. */
    E2E_ERR_DLC = -1,      /**< Wrong DLC. */
    E2E_ERR_CRC = -2,      /**< CRC mismatch. */
    E2E_ERR_REPEATED = -3, /**< Counter equal to the last accepted (or last candidate) one. */
    E2E_ERR_JUMP = -4      /**< Wrong sequence, not (yet) confirmed; the window did not move. */
} e2e_status_t;

/** Static description of one protected message. */
typedef struct {
    uint16_t data_id;     /**< Implicit Data ID, covered by the CRC, never sent. */
    uint8_t dlc;          /**< The message's only valid DLC, E2E_MIN_DLC..8. */
    uint8_t max_delta;    /**< Largest accepted counter step, 1..15. */
    uint32_t resync_ms;   /**< Longest gap (ms) between the frames of a candidate sequence; 0 = no
                             limit. */
    uint8_t sync_counter; /**< Frames that must follow on from a jumped counter before it is
                               adopted, E2E_SYNC_COUNTER_MIN..MAX; 0 is taken as the minimum. */
} e2e_cfg_t;

/** Sender state of one message. */
typedef struct {
    uint16_t data_id; /**< Data ID of the message. */
    uint8_t dlc;      /**< DLC of the message. */
    uint8_t counter;  /**< Counter the next frame carries. */
} e2e_tx_t;

/** Receiver state and counters of one message. */
typedef struct {
    e2e_cfg_t cfg;        /**< Copy of the configuration. */
    bool synced;          /**< A frame has been accepted since init/resync. */
    uint8_t last_counter; /**< Counter of the last accepted frame: the window follows it. */
    uint32_t last_ms;     /**< Time of the last accepted frame. */
    bool cand;            /**< A wrong-sequence frame is waiting for confirmation. */
    uint8_t cand_counter; /**< Counter of the candidate sequence's latest frame. */
    uint8_t cand_n;   /**< Frames that followed on from the candidate's first, 0..sync_counter. */
    bool cand_behind; /**< The candidate began behind the window (late or replayed frames?). */
    uint32_t cand_ms; /**< Time of the candidate sequence's latest frame. */
    uint32_t n_ok;    /**< Accepted frames, saturating. */
    uint32_t n_lost;  /**< Frames lost as seen from counter steps, saturating. */
    uint32_t n_dlc;   /**< Rejected: wrong DLC. */
    uint32_t n_crc;   /**< Rejected: bad CRC. */
    uint32_t n_repeated; /**< Rejected: repeated counter. */
    uint32_t n_jump;     /**< Rejected: wrong sequence (counter jump), not confirmed. */
    uint32_t n_resync;   /**< New sequences adopted after confirmation, saturating. */
} e2e_rx_t;

/**
 * CRC-8/SAE-J1850 of len bytes, continuing from crc (pass E2E_CRC8_INIT to
 * start). Returns the register before the final xor; apply E2E_CRC8_XOROUT
 * once at the end. data may be NULL only if len is 0.
 */
uint8_t e2e_crc8_update(uint8_t crc, const uint8_t *data, size_t len);

/** Complete CRC-8/SAE-J1850 of a buffer (init and xorout applied). */
uint8_t e2e_crc8(const uint8_t *data, size_t len);

/**
 * The E2E CRC of a frame: over data_id (low, high) and frame[0 .. dlc-2].
 * dlc must be E2E_MIN_DLC..E2E_MAX_DLC (else 0 is returned).
 */
uint8_t e2e_frame_crc(uint16_t data_id, const uint8_t *frame, uint8_t dlc);

/** Sets up a sender; counter starts at 0. Returns 0 or FW_EINVAL/FW_EFAULT. */
int e2e_tx_init(e2e_tx_t *tx, uint16_t data_id, uint8_t dlc);

/**
 * Writes the counter (low nibble of byte dlc-2; the high nibble is kept) and
 * the CRC (byte dlc-1) into frame, which already holds the payload, then
 * advances the counter. Returns 0 or FW_EFAULT.
 */
int e2e_tx_protect(e2e_tx_t *tx, uint8_t *frame);

/**
 * Sets up a receiver. Returns 0, FW_EFAULT or FW_EINVAL (bad dlc, max_delta or
 * sync_counter above E2E_SYNC_COUNTER_MAX).
 */
int e2e_rx_init(e2e_rx_t *rx, const e2e_cfg_t *cfg);

/**
 * Forgets the counter history and any candidate: the next CRC-valid frame is
 * INITIAL. Keeps the counts. For a reset the receiving node itself asks for
 * (NMT reset communication), never on a timer.
 */
void e2e_rx_resync(e2e_rx_t *rx);

/**
 * Checks one received frame at time now_ms (a free-running ms clock; wrap-around
 * is handled by unsigned differences). Updates the state and the counters as
 * described in docs/can-protocol.md ("Receiver") and returns the status. frame
 * may be NULL only with dlc 0 (rejected as E2E_ERR_DLC).
 *
 * With d = (counter - last_counter) mod 16 after the DLC and CRC checks:
 * - not synced (after init or e2e_rx_resync): INITIAL, the window starts here;
 * - 1 <= d <= max_delta: OK (d = 1) or OK_LOST (d - 1 frames lost); the window
 *   moves and a candidate is dropped;
 * - otherwise the window stays, and:
 *   - a frame that follows on from the candidate (step 1..max_delta from its
 *     latest counter, at most resync_ms after its latest frame) counts towards
 *     it, even if d = 0; the sync_counter-th is accepted as INITIAL and becomes
 *     the window, the ones before are JUMP (REPEATED if d = 0). A candidate
 *     that began 0..E2E_BEHIND_MAX counts behind last_counter is adopted only
 *     if no frame was accepted for resync_ms (never with resync_ms 0);
 *   - else d = 0, or the counter of a candidate at most resync_ms old: REPEATED;
 *   - else JUMP, and the frame becomes the candidate.
 */
e2e_status_t e2e_rx_check(e2e_rx_t *rx, const uint8_t *frame, uint8_t dlc, uint32_t now_ms);

/** The alive counter carried by a frame of the given dlc (0 if dlc < 2). */
uint8_t e2e_frame_counter(const uint8_t *frame, uint8_t dlc);

#endif /* OWMR_E2E_H */
