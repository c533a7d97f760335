/* Unity tests of the E2E protection (CRC-8/SAE-J1850 and alive counter). */
#include <string.h>

#include "e2e.h"
#include "fw_err.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static const e2e_cfg_t CFG = {
    .data_id = 0x1120u, .dlc = 5u, .max_delta = 2u, .resync_ms = 1000u, .sync_counter = 1u};

/* The catalogue check value of CRC-8/SAE-J1850. */
static void test_crc8_check_value(void)
{
    const uint8_t msg[] = "123456789";
    TEST_ASSERT_EQUAL_HEX8(0x4B, e2e_crc8(msg, 9));
}

/* The examples of the AUTOSAR CRC library specification for its 8-bit SAE J1850 CRC. */
static void test_crc8_autosar_examples(void)
{
    static const uint8_t a[] = {0x00, 0x00, 0x00, 0x00};
    static const uint8_t b[] = {0xF2, 0x01, 0x83};
    static const uint8_t c[] = {0x0F, 0xAA, 0x00, 0x55};
    static const uint8_t d[] = {0x00, 0xFF, 0x55, 0x11};
    static const uint8_t e[] = {0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF};
    static const uint8_t f[] = {0x92, 0x6B, 0x55};
    static const uint8_t g[] = {0xFF, 0xFF, 0xFF, 0xFF};
    TEST_ASSERT_EQUAL_HEX8(0x59, e2e_crc8(a, sizeof a));
    TEST_ASSERT_EQUAL_HEX8(0x37, e2e_crc8(b, sizeof b));
    TEST_ASSERT_EQUAL_HEX8(0x79, e2e_crc8(c, sizeof c));
    TEST_ASSERT_EQUAL_HEX8(0xB8, e2e_crc8(d, sizeof d));
    TEST_ASSERT_EQUAL_HEX8(0xCB, e2e_crc8(e, sizeof e));
    TEST_ASSERT_EQUAL_HEX8(0x8C, e2e_crc8(f, sizeof f));
    TEST_ASSERT_EQUAL_HEX8(0x74, e2e_crc8(g, sizeof g));
}

static void test_crc8_empty_and_chained(void)
{
    const uint8_t msg[] = "123456789";
    TEST_ASSERT_EQUAL_HEX8(0x00, e2e_crc8(NULL, 0));
    uint8_t crc = e2e_crc8_update(E2E_CRC8_INIT, msg, 4);
    crc = e2e_crc8_update(crc, msg + 4, 5);
    TEST_ASSERT_EQUAL_HEX8(0x4B, crc ^ E2E_CRC8_XOROUT);
}

/* The frame CRC covers data id low, data id high, then the payload without the CRC byte. */
static void test_frame_crc_covers_data_id_then_payload(void)
{
    const uint8_t frame[5] = {0x10, 0x27, 0x05, 0x03, 0x00};
    const uint8_t buf[6] = {0x20, 0x11, 0x10, 0x27, 0x05, 0x03};
    TEST_ASSERT_EQUAL_HEX8(e2e_crc8(buf, sizeof buf), e2e_frame_crc(0x1120u, frame, 5));
    TEST_ASSERT_NOT_EQUAL(e2e_frame_crc(0x1120u, frame, 5), e2e_frame_crc(0x1121u, frame, 5));
    TEST_ASSERT_EQUAL_HEX8(0, e2e_frame_crc(0x1120u, frame, 1));
    TEST_ASSERT_EQUAL_HEX8(0, e2e_frame_crc(0x1120u, frame, 9));
}

static void test_tx_protect_places_counter_and_crc(void)
{
    e2e_tx_t tx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_tx_init(&tx, 0x1120u, 5));
    uint8_t frame[5] = {0x34, 0x12, 0x07, 0xA0, 0x00};
    for (uint8_t i = 0; i < 20; i++) {
        frame[3] = 0xA0;
        TEST_ASSERT_EQUAL_INT(FW_OK, e2e_tx_protect(&tx, frame));
        TEST_ASSERT_EQUAL_HEX8(0xA0u | (i % 16u), frame[3]); /* high nibble kept */
        TEST_ASSERT_EQUAL_HEX8(e2e_frame_crc(0x1120u, frame, 5), frame[4]);
        TEST_ASSERT_EQUAL_UINT8(i % 16u, e2e_frame_counter(frame, 5));
    }
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_tx_init(&tx, 1, 1));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_tx_init(&tx, 1, 9));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, e2e_tx_init(NULL, 1, 5));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, e2e_tx_protect(&tx, NULL));
}

static void make_frame(uint8_t *frame, uint8_t counter, uint8_t payload)
{
    frame[0] = payload;
    frame[1] = 0x55;
    frame[2] = 0x01;
    frame[3] = (uint8_t)(counter & 0x0Fu);
    frame[4] = e2e_frame_crc(CFG.data_id, frame, 5);
}

static void test_rx_sequence_wraps_and_accepts(void)
{
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &CFG));
    uint8_t f[5];
    make_frame(f, 9, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 0));
    for (uint32_t i = 1; i <= 40; i++) {
        make_frame(f, (uint8_t)((9u + i) % 16u), (uint8_t)i);
        TEST_ASSERT_EQUAL_INT(E2E_OK, e2e_rx_check(&rx, f, 5, i * 10u));
    }
    TEST_ASSERT_EQUAL_UINT32(41, rx.n_ok);
    TEST_ASSERT_EQUAL_UINT32(0, rx.n_lost + rx.n_crc + rx.n_dlc + rx.n_jump + rx.n_repeated);
}

static void test_rx_repeated_lost_and_jump(void)
{
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &CFG));
    uint8_t f[5];
    make_frame(f, 14, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 0));
    /* The same frame again is a repeat, however often. */
    TEST_ASSERT_EQUAL_INT(E2E_ERR_REPEATED, e2e_rx_check(&rx, f, 5, 1));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_REPEATED, e2e_rx_check(&rx, f, 5, 2));
    TEST_ASSERT_EQUAL_UINT32(2, rx.n_repeated);
    /* 14 -> 0 is a step of 2 over the wrap: one frame lost, accepted. */
    make_frame(f, 0, 1);
    TEST_ASSERT_EQUAL_INT(E2E_OK_LOST, e2e_rx_check(&rx, f, 5, 3));
    TEST_ASSERT_EQUAL_UINT32(1, rx.n_lost);
    /* 0 -> 3 is a step of 3 > max_delta 2: rejected, the window stays on 0
     * and 3 is only a candidate... */
    make_frame(f, 3, 2);
    TEST_ASSERT_EQUAL_INT(E2E_ERR_JUMP, e2e_rx_check(&rx, f, 5, 4));
    TEST_ASSERT_EQUAL_UINT32(1, rx.n_jump);
    TEST_ASSERT_EQUAL_UINT8(0, rx.last_counter);
    /* ...which 4, following on from it, confirms: a new sequence. */
    make_frame(f, 4, 3);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 5));
    TEST_ASSERT_EQUAL_UINT32(1, rx.n_resync);
    make_frame(f, 5, 4);
    TEST_ASSERT_EQUAL_INT(E2E_OK, e2e_rx_check(&rx, f, 5, 6));
    /* Every step from 3 to 15 is a jump; 1 and 2 are accepted. */
    for (uint8_t d = 3; d < 16; d++) {
        e2e_rx_t r;
        (void)e2e_rx_init(&r, &CFG);
        make_frame(f, 5, 0);
        (void)e2e_rx_check(&r, f, 5, 0);
        make_frame(f, (uint8_t)((5u + d) % 16u), 0);
        TEST_ASSERT_EQUAL_INT(E2E_ERR_JUMP, e2e_rx_check(&r, f, 5, 1));
    }
}

static void test_rx_bad_crc_every_bit(void)
{
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &CFG));
    uint8_t f[5];
    make_frame(f, 1, 0x42);
    for (int bit = 0; bit < 40; bit++) {
        uint8_t g[5];
        memcpy(g, f, sizeof g);
        g[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        TEST_ASSERT_EQUAL_INT(E2E_ERR_CRC, e2e_rx_check(&rx, g, 5, 0));
    }
    TEST_ASSERT_EQUAL_UINT32(40, rx.n_crc);
    TEST_ASSERT_FALSE(rx.synced); /* a bad frame never synchronises */
    /* A frame protected with another data id (a masquerading message) fails too. */
    uint8_t h[5];
    memcpy(h, f, sizeof h);
    h[4] = e2e_frame_crc(0x1121u, h, 5);
    TEST_ASSERT_EQUAL_INT(E2E_ERR_CRC, e2e_rx_check(&rx, h, 5, 0));
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 0));
}

static void test_rx_wrong_dlc(void)
{
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &CFG));
    uint8_t f[8] = {0};
    make_frame(f, 1, 0);
    TEST_ASSERT_EQUAL_INT(E2E_ERR_DLC, e2e_rx_check(&rx, f, 4, 0));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_DLC, e2e_rx_check(&rx, f, 6, 0));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_DLC, e2e_rx_check(&rx, f, 0, 0));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_DLC, e2e_rx_check(&rx, NULL, 5, 0));
    TEST_ASSERT_EQUAL_UINT32(4, rx.n_dlc);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 0));
}

/* Silence never reopens the window: a restarted sender's counter 0 is a
 * repeat after a second, an hour or across the clock wrap; only an explicit
 * resynchronisation starts the window anew. */
static void test_rx_silence_keeps_the_window(void)
{
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &CFG));
    uint8_t f[5];
    make_frame(f, 0, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 0xFFFFFF00u));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_REPEATED, e2e_rx_check(&rx, f, 5, 0xFFFFFF00u + 999u));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_REPEATED, e2e_rx_check(&rx, f, 5, 0xFFFFFF00u + 1000u));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_REPEATED, e2e_rx_check(&rx, f, 5, 3600000u));
    TEST_ASSERT_EQUAL_UINT32(3, rx.n_repeated);
    /* Explicit resynchronisation. */
    e2e_rx_resync(&rx);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 3600001u));
    /* resync_ms 0 behaves the same. */
    e2e_cfg_t never = CFG;
    never.resync_ms = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &never));
    (void)e2e_rx_check(&rx, f, 5, 0);
    TEST_ASSERT_EQUAL_INT(E2E_ERR_REPEATED, e2e_rx_check(&rx, f, 5, 0x7FFFFFFFu));
}

/* Two consecutive counters after any history. Once the window has been quiet
 * for resync_ms (a sender that restarts), the second of the two is always
 * accepted, and the first exactly when it is in the window. Within resync_ms
 * (the sequence may still be alive) a pair that begins behind the window, as
 * replayed or late frames do, is refused whole; any other pair gets its second
 * frame through. */
static void test_rx_two_consecutive_always_get_through(void)
{
    static const uint32_t gap[] = {CFG.resync_ms, 1u};
    for (size_t g = 0; g < sizeof gap / sizeof gap[0]; g++) {
        for (uint8_t last = 0; last < 16; last++) {
            for (uint8_t start = 0; start < 16; start++) {
                e2e_rx_t rx;
                (void)e2e_rx_init(&rx, &CFG);
                uint8_t f[5];
                make_frame(f, last, 0);
                (void)e2e_rx_check(&rx, f, 5, 0);
                const uint8_t step = (uint8_t)((start - last) & 0x0Fu);
                const uint8_t back = (uint8_t)((last - start) & 0x0Fu);
                const bool in_window = step >= 1u && step <= CFG.max_delta;
                make_frame(f, start, 1);
                const int a = e2e_rx_check(&rx, f, 5, gap[g]);
                make_frame(f, (uint8_t)((start + 1u) % 16u), 1);
                const int b = e2e_rx_check(&rx, f, 5, gap[g]);
                TEST_ASSERT_EQUAL(in_window, a >= 0);
                const bool refused = gap[g] < CFG.resync_ms && back >= 1u && back <= E2E_BEHIND_MAX;
                TEST_ASSERT_EQUAL(!refused, b >= 0);
            }
        }
    }
}

static void test_rx_init_rejects_bad_config(void)
{
    e2e_rx_t rx;
    e2e_cfg_t c = CFG;
    c.dlc = 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_rx_init(&rx, &c));
    c = CFG;
    c.max_delta = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_rx_init(&rx, &c));
    c.max_delta = 16;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_rx_init(&rx, &c));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, e2e_rx_init(NULL, &CFG));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, e2e_rx_init(&rx, NULL));
    TEST_ASSERT_EQUAL_INT(E2E_ERR_DLC, e2e_rx_check(NULL, NULL, 0, 0));
}

/* The shortest frame (counter and CRC only) and the longest are valid;
 * outside them, or without a frame, the CRC and the counter read as 0. */
static void test_frame_crc_and_counter_at_the_dlc_limits(void)
{
    uint8_t f[16];
    memset(f, 0x0F, sizeof f);
    const uint8_t two[3] = {0x20, 0x11, 0x0F};
    TEST_ASSERT_EQUAL_HEX8(e2e_crc8(two, sizeof two), e2e_frame_crc(0x1120u, f, 2));
    TEST_ASSERT_EQUAL_UINT8(0x0F, e2e_frame_counter(f, 2));
    TEST_ASSERT_EQUAL_UINT8(0x0F, e2e_frame_counter(f, 8));
    TEST_ASSERT_EQUAL_UINT8(0, e2e_frame_counter(f + 1, 1));
    TEST_ASSERT_EQUAL_UINT8(0, e2e_frame_counter(f, 9));
    TEST_ASSERT_EQUAL_UINT8(0, e2e_frame_counter(NULL, 5));
    TEST_ASSERT_EQUAL_HEX8(0, e2e_frame_crc(0x1120u, NULL, 5));

    e2e_tx_t tx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_tx_init(&tx, 0x1120u, 2));
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_tx_init(&tx, 0x1120u, 8));
    e2e_rx_t rx;
    e2e_cfg_t c = CFG;
    c.dlc = 2;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &c));
    c.dlc = 8;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &c));
    c.dlc = 9;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_rx_init(&rx, &c));
}

/* The counter replaces the whole low nibble, whatever the payload left
 * there, and the sender's next counter stays in 0..15. */
static void test_tx_counter_replaces_the_low_nibble(void)
{
    e2e_tx_t tx;
    tx.counter = 9u; /* a sender set up again starts at 0 */
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_tx_init(&tx, 0x1120u, 5));
    uint8_t frame[5] = {0x34, 0x12, 0x07, 0x00, 0x00};
    for (uint8_t i = 0; i < 40; i++) {
        frame[3] = 0x5F;
        TEST_ASSERT_EQUAL_INT(FW_OK, e2e_tx_protect(&tx, frame));
        TEST_ASSERT_EQUAL_HEX8(0x50u | (i % 16u), frame[3]);
        TEST_ASSERT_EQUAL_UINT8((i + 1u) % 16u, tx.counter);
    }
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, e2e_tx_protect(NULL, frame));
}

/* max_delta 1 (no loss tolerated) and 15 are valid; anything above is not. */
static void test_rx_init_max_delta_limits(void)
{
    e2e_rx_t rx;
    e2e_cfg_t c = CFG;
    c.max_delta = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &c));
    c.max_delta = 15;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &c));
    c.max_delta = 17;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_rx_init(&rx, &c));
    c.max_delta = 255;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_rx_init(&rx, &c));
    e2e_rx_resync(NULL);
}

/* The candidate's timer: frames of a new sequence 600 ms apart confirm it
 * (resync_ms 1000); 1001 ms apart they never do, each starts a new candidate;
 * the window's own frames may be any time apart. */
static void test_rx_candidate_timer(void)
{
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &CFG));
    uint8_t f[5];
    make_frame(f, 0, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 0));
    for (uint8_t i = 1; i <= 10; i++) {
        make_frame(f, (uint8_t)(4u + i), 0);
        TEST_ASSERT_EQUAL_INT(E2E_ERR_JUMP, e2e_rx_check(&rx, f, 5, 1001u * i));
        TEST_ASSERT_EQUAL_UINT8(0, rx.last_counter);
    }
    make_frame(f, 15, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 10010u + 1000u));
    TEST_ASSERT_EQUAL_UINT32(10, rx.n_jump);
    make_frame(f, 8, 0);
    TEST_ASSERT_EQUAL_INT(E2E_ERR_JUMP, e2e_rx_check(&rx, f, 5, 20000u));
    make_frame(f, 9, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 20600u));
    make_frame(f, 10, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK, e2e_rx_check(&rx, f, 5, 20600u + 3600000u));
    TEST_ASSERT_EQUAL_UINT32(2, rx.n_resync);
}

/* A single injected frame never moves the window: for every last counter and
 * every counter outside the window, the genuine sender's next frame is still
 * accepted, and the candidate is dropped by it. */
static void test_rx_single_injected_frame_never_moves_the_window(void)
{
    for (uint8_t last = 0; last < 16; last++) {
        for (uint8_t step = 3; step <= 16; step++) {
            e2e_rx_t rx;
            (void)e2e_rx_init(&rx, &CFG);
            uint8_t f[5];
            make_frame(f, last, 0);
            TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 0));
            const uint8_t x = (uint8_t)((last + step) % 16u);
            make_frame(f, x, 0xEE);
            const e2e_status_t injected = e2e_rx_check(&rx, f, 5, 1);
            TEST_ASSERT_TRUE(injected == E2E_ERR_JUMP || injected == E2E_ERR_REPEATED);
            TEST_ASSERT_EQUAL_UINT8(last, rx.last_counter);
            make_frame(f, (uint8_t)((last + 1u) % 16u), 1);
            TEST_ASSERT_EQUAL_INT(E2E_OK, e2e_rx_check(&rx, f, 5, 2));
            TEST_ASSERT_FALSE(rx.cand);
            /* The injected counter's successor is no confirmation any more. */
            make_frame(f, (uint8_t)((x + 1u) % 16u), 0xEE);
            TEST_ASSERT_TRUE(e2e_rx_check(&rx, f, 5, 3) < 0);
            TEST_ASSERT_EQUAL_UINT32(0, rx.n_resync);
        }
    }
}

/* A replay, after any silence, of one recorded frame of the last 14 is never
 * accepted: only counters one or two ahead of the last accepted one are, and
 * those belong to frames 15 and 14 back (the limit of a 4-bit counter). */
static void test_rx_replay_of_a_recent_frame_is_rejected(void)
{
    static const uint32_t silence[] = {1u, 1000u, 60000u, 3600000u};
    e2e_rx_t rx;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &CFG));
    uint8_t log[20][5];
    for (uint8_t i = 0; i < 20; i++) {
        make_frame(log[i], (uint8_t)(i % 16u), i);
        TEST_ASSERT_TRUE(e2e_rx_check(&rx, log[i], 5, 10u * i) >= 0);
    }
    for (size_t s = 0; s < sizeof silence / sizeof silence[0]; s++) {
        for (uint8_t back = 0; back < 14; back++) {
            e2e_rx_t r = rx;
            TEST_ASSERT_TRUE(e2e_rx_check(&r, log[19u - back], 5, 190u + silence[s]) < 0);
            TEST_ASSERT_EQUAL_UINT8(19u % 16u, r.last_counter);
        }
        e2e_rx_t r = rx;
        TEST_ASSERT_EQUAL_INT(E2E_OK, e2e_rx_check(&r, log[4], 5, 190u + silence[s]));
    }
}

/* sync_counter 0 is taken as the minimum (a jump is never adopted by itself);
 * E2E_SYNC_COUNTER_MAX is the largest accepted, and takes that many frames
 * that follow on. */
static void test_rx_sync_counter_limits(void)
{
    e2e_rx_t rx;
    e2e_cfg_t c = CFG;
    c.sync_counter = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &c));
    TEST_ASSERT_EQUAL_UINT8(E2E_SYNC_COUNTER_MIN, rx.cfg.sync_counter);
    c.sync_counter = E2E_SYNC_COUNTER_MAX + 1u;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, e2e_rx_init(&rx, &c));
    c.sync_counter = E2E_SYNC_COUNTER_MAX;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &c));
    uint8_t f[5];
    make_frame(f, 0, 0);
    (void)e2e_rx_check(&rx, f, 5, 0);
    for (uint8_t i = 0; i < E2E_SYNC_COUNTER_MAX; i++) {
        make_frame(f, (uint8_t)(3u + i), 0);
        TEST_ASSERT_EQUAL_INT(E2E_ERR_JUMP, e2e_rx_check(&rx, f, 5, i));
    }
    make_frame(f, (uint8_t)(3u + E2E_SYNC_COUNTER_MAX), 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 20));
    TEST_ASSERT_EQUAL_UINT32(1, rx.n_resync);
}

/* The counts add up and saturate at UINT32_MAX instead of wrapping. */
static void test_rx_counts_add_up_and_saturate(void)
{
    e2e_rx_t rx;
    e2e_cfg_t c = CFG;
    c.max_delta = 3;
    TEST_ASSERT_EQUAL_INT(FW_OK, e2e_rx_init(&rx, &c));
    uint8_t f[5];
    make_frame(f, 0, 0);
    (void)e2e_rx_check(&rx, f, 5, 0);
    make_frame(f, 2, 0); /* one lost */
    TEST_ASSERT_EQUAL_INT(E2E_OK_LOST, e2e_rx_check(&rx, f, 5, 1));
    make_frame(f, 5, 0); /* two lost */
    TEST_ASSERT_EQUAL_INT(E2E_OK_LOST, e2e_rx_check(&rx, f, 5, 2));
    TEST_ASSERT_EQUAL_UINT32(3, rx.n_lost);
    make_frame(f, 7, 0); /* one lost */
    TEST_ASSERT_EQUAL_INT(E2E_OK_LOST, e2e_rx_check(&rx, f, 5, 2));
    TEST_ASSERT_EQUAL_UINT32(4, rx.n_lost);
    TEST_ASSERT_EQUAL_UINT32(4, rx.n_ok);

    rx.n_lost = UINT32_MAX - 1u;
    make_frame(f, 10, 0); /* two more lost */
    TEST_ASSERT_EQUAL_INT(E2E_OK_LOST, e2e_rx_check(&rx, f, 5, 3));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, rx.n_lost);
    make_frame(f, 12, 0); /* one more */
    TEST_ASSERT_EQUAL_INT(E2E_OK_LOST, e2e_rx_check(&rx, f, 5, 4));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, rx.n_lost);

    rx.n_resync = UINT32_MAX;
    rx.n_jump = UINT32_MAX;
    make_frame(f, 2, 0); /* a jump, then its successor confirms it */
    TEST_ASSERT_EQUAL_INT(E2E_ERR_JUMP, e2e_rx_check(&rx, f, 5, 4));
    make_frame(f, 3, 0);
    TEST_ASSERT_EQUAL_INT(E2E_OK_INITIAL, e2e_rx_check(&rx, f, 5, 4));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, rx.n_resync);
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, rx.n_jump);

    rx.n_crc = UINT32_MAX - 1u;
    f[4] ^= 1u;
    TEST_ASSERT_EQUAL_INT(E2E_ERR_CRC, e2e_rx_check(&rx, f, 5, 5));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, rx.n_crc);
    TEST_ASSERT_EQUAL_INT(E2E_ERR_CRC, e2e_rx_check(&rx, f, 5, 6));
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, rx.n_crc);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_crc8_check_value);
    RUN_TEST(test_crc8_autosar_examples);
    RUN_TEST(test_crc8_empty_and_chained);
    RUN_TEST(test_frame_crc_covers_data_id_then_payload);
    RUN_TEST(test_tx_protect_places_counter_and_crc);
    RUN_TEST(test_rx_sequence_wraps_and_accepts);
    RUN_TEST(test_rx_repeated_lost_and_jump);
    RUN_TEST(test_rx_bad_crc_every_bit);
    RUN_TEST(test_rx_wrong_dlc);
    RUN_TEST(test_rx_silence_keeps_the_window);
    RUN_TEST(test_rx_two_consecutive_always_get_through);
    RUN_TEST(test_rx_init_rejects_bad_config);
    RUN_TEST(test_frame_crc_and_counter_at_the_dlc_limits);
    RUN_TEST(test_tx_counter_replaces_the_low_nibble);
    RUN_TEST(test_rx_init_max_delta_limits);
    RUN_TEST(test_rx_candidate_timer);
    RUN_TEST(test_rx_single_injected_frame_never_moves_the_window);
    RUN_TEST(test_rx_replay_of_a_recent_frame_is_rejected);
    RUN_TEST(test_rx_sync_counter_limits);
    RUN_TEST(test_rx_counts_add_up_and_saturate);
    return UNITY_END();
}
