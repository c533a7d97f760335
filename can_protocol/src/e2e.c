/* End-to-end protection of CAN frames: CRC-8/SAE-J1850 and alive counter. */
#include "e2e.h"

#include "fw_err.h"

static uint32_t count_inc(uint32_t v)
{
    return v == UINT32_MAX ? v : v + 1u;
}

static uint32_t count_add(uint32_t v, uint32_t d)
{
    return v > UINT32_MAX - d ? UINT32_MAX : v + d;
}

uint8_t e2e_crc8_update(uint8_t crc_in, const uint8_t *data, size_t len)
{
    uint8_t crc = crc_in;
    for (size_t i = 0; i < len; i++) {
        crc = (uint8_t)(crc ^ data[i]);
        for (int bit = 0; bit < 8; bit++) {
            if ((crc & 0x80u) != 0u) {
                crc = (uint8_t)((uint8_t)(crc << 1) ^ E2E_CRC8_POLY);
            } else {
                crc = (uint8_t)(crc << 1);
            }
        }
    }
    return crc;
}

uint8_t e2e_crc8(const uint8_t *data, size_t len)
{
    return (uint8_t)(e2e_crc8_update(E2E_CRC8_INIT, data, len) ^ E2E_CRC8_XOROUT);
}

uint8_t e2e_frame_crc(uint16_t data_id, const uint8_t *frame, uint8_t dlc)
{
    if (frame == NULL || dlc < E2E_MIN_DLC || dlc > E2E_MAX_DLC) {
        return 0u;
    }
    const uint8_t id[2] = {(uint8_t)(data_id & 0xFFu), (uint8_t)(data_id >> 8)};
    uint8_t crc = e2e_crc8_update(E2E_CRC8_INIT, id, sizeof id);
    crc = e2e_crc8_update(crc, frame, (size_t)dlc - 1u);
    return (uint8_t)(crc ^ E2E_CRC8_XOROUT);
}

uint8_t e2e_frame_counter(const uint8_t *frame, uint8_t dlc)
{
    if (frame == NULL || dlc < E2E_MIN_DLC || dlc > E2E_MAX_DLC) {
        return 0u;
    }
    return (uint8_t)(frame[dlc - 2u] & 0x0Fu);
}

int e2e_tx_init(e2e_tx_t *tx, uint16_t data_id, uint8_t dlc)
{
    if (tx == NULL) {
        return FW_EFAULT;
    }
    if (dlc < E2E_MIN_DLC || dlc > E2E_MAX_DLC) {
        return FW_EINVAL;
    }
    tx->data_id = data_id;
    tx->dlc = dlc;
    tx->counter = 0u;
    return FW_OK;
}

int e2e_tx_protect(e2e_tx_t *tx, uint8_t *frame)
{
    if (tx == NULL || frame == NULL) {
        return FW_EFAULT;
    }
    const uint8_t ci = (uint8_t)(tx->dlc - 2u);
    frame[ci] = (uint8_t)((frame[ci] & 0xF0u) | (tx->counter & 0x0Fu));
    frame[tx->dlc - 1u] = e2e_frame_crc(tx->data_id, frame, tx->dlc);
    tx->counter = (uint8_t)((tx->counter + 1u) % E2E_COUNTER_MOD);
    return FW_OK;
}

int e2e_rx_init(e2e_rx_t *rx, const e2e_cfg_t *cfg)
{
    if (rx == NULL || cfg == NULL) {
        return FW_EFAULT;
    }
    if (cfg->dlc < E2E_MIN_DLC || cfg->dlc > E2E_MAX_DLC || cfg->max_delta < 1u ||
        cfg->max_delta >= E2E_COUNTER_MOD || cfg->sync_counter > E2E_SYNC_COUNTER_MAX) {
        return FW_EINVAL;
    }
    *rx = (e2e_rx_t){0};
    rx->cfg = *cfg;
    if (rx->cfg.sync_counter < E2E_SYNC_COUNTER_MIN) {
        rx->cfg.sync_counter = E2E_SYNC_COUNTER_MIN;
    }
    return FW_OK;
}

void e2e_rx_resync(e2e_rx_t *rx)
{
    if (rx != NULL) {
        rx->synced = false;
        rx->cand = false;
    }
}

static uint8_t counter_step(uint8_t from, uint8_t to)
{
    return (uint8_t)((uint8_t)(to - from) & 0x0Fu);
}

/* Accepts a frame with this counter: the window follows it, a candidate is dropped. */
static void accept(e2e_rx_t *rx, uint8_t counter, uint32_t now_ms)
{
    rx->synced = true;
    rx->last_counter = counter;
    rx->last_ms = now_ms;
    rx->cand = false;
    rx->n_ok = count_inc(rx->n_ok);
}

/* Whether there is a candidate whose latest frame is at most resync_ms old. */
static bool candidate_fresh(const e2e_rx_t *rx, uint32_t now_ms)
{
    return rx->cand &&
           (rx->cfg.resync_ms == 0u || (uint32_t)(now_ms - rx->cand_ms) <= rx->cfg.resync_ms);
}

/* A frame that follows on from the candidate. The sync_counter-th adopts it as
 * the new window (INITIAL), the ones before are JUMP. A candidate that began
 * behind the window looks like late or replayed frames of the sequence, so it
 * is adopted only once the window has been quiet for resync_ms (never with
 * resync_ms 0); until then its frames are rejected but still followed. */
static e2e_status_t confirm(e2e_rx_t *rx, uint8_t counter, uint8_t delta, uint32_t now_ms)
{
    if (rx->cand_n < rx->cfg.sync_counter) {
        rx->cand_n++;
    }
    const bool quiet =
        rx->cfg.resync_ms != 0u && (uint32_t)(now_ms - rx->last_ms) >= rx->cfg.resync_ms;
    if (rx->cand_n >= rx->cfg.sync_counter && (!rx->cand_behind || quiet)) {
        accept(rx, counter, now_ms);
        rx->n_resync = count_inc(rx->n_resync);
        return E2E_OK_INITIAL;
    }
    rx->cand_counter = counter;
    rx->cand_ms = now_ms;
    if (delta == 0u) {
        rx->n_repeated = count_inc(rx->n_repeated);
        return E2E_ERR_REPEATED;
    }
    rx->n_jump = count_inc(rx->n_jump);
    return E2E_ERR_JUMP;
}

e2e_status_t e2e_rx_check(e2e_rx_t *rx, const uint8_t *frame, uint8_t dlc, uint32_t now_ms)
{
    if (rx == NULL) {
        return E2E_ERR_DLC;
    }
    if (frame == NULL || dlc != rx->cfg.dlc) {
        rx->n_dlc = count_inc(rx->n_dlc);
        return E2E_ERR_DLC;
    }
    if (e2e_frame_crc(rx->cfg.data_id, frame, dlc) != frame[dlc - 1u]) {
        rx->n_crc = count_inc(rx->n_crc);
        return E2E_ERR_CRC;
    }
    const uint8_t counter = e2e_frame_counter(frame, dlc);
    if (!rx->synced) {
        accept(rx, counter, now_ms);
        return E2E_OK_INITIAL;
    }
    const uint8_t delta = counter_step(rx->last_counter, counter);
    if (delta == 0u || delta > rx->cfg.max_delta) {
        /* Outside the window. The candidate is asked first: a new sequence may
         * repeat the last accepted counter (a session that restarts at 0 where
         * the old one ended at 1). */
        const bool fresh = candidate_fresh(rx, now_ms);
        const uint8_t step = counter_step(rx->cand_counter, counter);
        if (fresh && step >= 1u && step <= rx->cfg.max_delta) {
            return confirm(rx, counter, delta, now_ms);
        }
        if (delta == 0u || (fresh && step == 0u)) {
            rx->n_repeated = count_inc(rx->n_repeated);
            return E2E_ERR_REPEATED;
        }
        /* A wrong sequence: remembered as the candidate, the window stays. */
        rx->cand = true;
        rx->cand_counter = counter;
        rx->cand_n = 0u;
        rx->cand_behind = counter_step(counter, rx->last_counter) <= E2E_BEHIND_MAX;
        rx->cand_ms = now_ms;
        rx->n_jump = count_inc(rx->n_jump);
        return E2E_ERR_JUMP;
    }
    accept(rx, counter, now_ms);
    if (delta > 1u) {
        rx->n_lost = count_add(rx->n_lost, (uint32_t)delta - 1u);
        return E2E_OK_LOST;
    }
    return E2E_OK;
}
