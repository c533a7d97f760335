/* The shared vectors (the JSON files in can_protocol/vectors) against the generated C
 * codec, the generated identifier rule and the protocol's E2E check, byte for byte. */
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
    const e2e_cfg_t cfg = {.data_id = data_id, .dlc = dlc, .max_delta = OWMR_E2E_MAX_DELTA, .resync_ms = 0};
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

int main(void)
{
    UNITY_BEGIN();
    for (int i = 0; i < VECTOR_COUNT; i++) {
        UnityDefaultTestRun(VECTOR_TESTS[i], VECTOR_NAMES[i], __LINE__);
    }
    return UNITY_END();
}
