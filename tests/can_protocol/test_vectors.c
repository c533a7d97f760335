/* The shared vectors (the JSON files in can_protocol/vectors) against the generated C
 * codec, the generated identifier rule and the protocol's E2E check, byte for byte,
 * and the shared receiver sequences (can_protocol/vectors/e2e_rx) against e2e.c. */
#include <stdio.h>
#include <stdint.h>
#include <string.h>

#include "e2e.h"
#include "owmr.h"
#include "owmr_protocol.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

/* A vector frame is accepted as INITIAL, its repeat rejected, and a single
 * flipped bit in any byte fails the CRC. */
static void check_e2e_rx(uint16_t data_id, const uint8_t *data, uint8_t dlc)
{
    const e2e_cfg_t cfg = {
        .data_id = data_id, .dlc = dlc, .max_delta = OWMR_E2E_MAX_DELTA, .resync_ms = 0};
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(0, e2e_rx_init(&rx, &cfg));
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, data, dlc, 0));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_REPEATED, e2e_rx_check(&rx, data, dlc, 1));
    for (uint8_t i = 0; i < dlc; i++) {
        uint8_t bad[8];
        memcpy(bad, data, dlc);
        bad[i] ^= (uint8_t)(1u << (i % 8u));
        TEST_ASSERT_EQUAL_INT(E2E_ERR_CRC, e2e_rx_check(&rx, bad, dlc, 2));
    }
    TEST_ASSERT_EQUAL_INT(E2E_ERR_DLC, e2e_rx_check(&rx, data, (uint8_t)(dlc - 1u), 3));
}

#include "owmr_vectors.h"

/* One step of a receiver sequence: a frame with a counter at a time, or a resync. */
typedef enum { SEQ_GOOD, SEQ_BAD_CRC, SEQ_SHORT, SEQ_RESYNC } seq_frame_t;
typedef struct {
    uint32_t t_ms;
    uint8_t counter;
    seq_frame_t frame;
    e2e_status_t expect;
} seq_step_t;

/* Feeds a sequence to a fresh receiver; each frame carries its step number in
 * its payload, so no two frames of a sequence are alike but for the counter. */
static void run_sequence(const char *name, const e2e_cfg_t *cfg, const seq_step_t *steps,
                         uint32_t n)
{
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(0, e2e_rx_init(&rx, cfg));
    for (uint32_t i = 0; i < n; i++) {
        const seq_step_t *s = &steps[i];
        if (s->frame == SEQ_RESYNC) {
            e2e_rx_resync(&rx);
            continue;
        }
        uint8_t f[E2E_MAX_DLC] = {0};
        for (uint8_t b = 0; b + 2u < cfg->dlc; b++) {
            f[b] = (uint8_t)(i + b);
        }
        f[cfg->dlc - 2u] = s->counter;
        f[cfg->dlc - 1u] = e2e_frame_crc(cfg->data_id, f, cfg->dlc);
        if (s->frame == SEQ_BAD_CRC) {
            f[cfg->dlc - 1u] ^= 0x01u;
        }
        const uint8_t dlc = s->frame == SEQ_SHORT ? (uint8_t)(cfg->dlc - 1u) : cfg->dlc;
        char msg[96];
        (void)snprintf(msg, sizeof msg, "%s, step %u (counter %u)", name, (unsigned)i,
                       (unsigned)s->counter);
        TEST_ASSERT_EQUAL_INT_MESSAGE(s->expect, e2e_rx_check(&rx, f, dlc, s->t_ms), msg);
    }
}

#include "owmr_e2e_sequences.h"

/* The DBC's defaults are the ones the sequences are written for, and the
 * sequences' message is WheelCmd1 of robot 1. */
static void test_sequence_defaults_are_the_dbcs(void)
{
    TEST_ASSERT_EQUAL_UINT32(2u, OWMR_E2E_MAX_DELTA);
    TEST_ASSERT_EQUAL_UINT32(1u, OWMR_E2E_SYNC_COUNTER);
    TEST_ASSERT_EQUAL_UINT32(1000u, OWMR_E2E_RESYNC_MS);
    TEST_ASSERT_EQUAL_UINT32(4369u, OWMR_WHEEL_CMD1_DATA_ID(1u));
    TEST_ASSERT_EQUAL_UINT32(5u, OWMR_WHEEL_CMD1_LENGTH);
}

int main(void)
{
    UNITY_BEGIN();
    for (int i = 0; i < VECTOR_COUNT; i++) {
        UnityDefaultTestRun(VECTOR_TESTS[i], VECTOR_NAMES[i], __LINE__);
    }
    for (int i = 0; i < SEQUENCE_COUNT; i++) {
        UnityDefaultTestRun(SEQUENCE_TESTS[i], SEQUENCE_NAMES[i], __LINE__);
    }
    RUN_TEST(test_sequence_defaults_are_the_dbcs);
    return UNITY_END();
}
