/*
 * Host tests of the serial-line CAN codec (firmware/port/cortex-m/slcan.c).
 *
 * Expected lines are written out by hand from the LAWICEL protocol
 * ("tIIIL" + two hex digits per data byte + '\r'), not produced by the
 * encoder: a test that encodes and decodes also compares the line with the
 * hand-written one. Every byte goes through slcan_rx_byte() one at a time,
 * as the USART delivers it.
 */
#include <stdio.h>
#include <string.h>

#include "slcan.h"
#include "unity.h"

static slcan_t dec;

void setUp(void)
{
    slcan_init(&dec);
}
void tearDown(void) {}

/* Feeds a string; returns the event of its last byte, counts the non-NONE events. */
typedef struct {
    slcan_event_t last;
    int frames, oks, errors;
    hal_can_frame_t frame;
} feed_t;

static feed_t feed(const char *s)
{
    feed_t r = {.last = SLCAN_EV_NONE};
    for (const char *p = s; *p != '\0'; p++) {
        hal_can_frame_t f;
        memset(&f, 0xEE, sizeof f);
        r.last = slcan_rx_byte(&dec, (uint8_t)*p, &f);
        if (r.last == SLCAN_EV_FRAME) {
            r.frames++;
            r.frame = f;
        } else if (r.last == SLCAN_EV_OK) {
            r.oks++;
        } else if (r.last == SLCAN_EV_ERROR) {
            r.errors++;
        }
    }
    return r;
}

static void open_channel(void)
{
    TEST_ASSERT_EQUAL_INT(1, feed("O\r").oks);
}

/* The same frame, byte by byte, for DLC 0..8: payload 0x11, 0x22, ... 0x88 cut to dlc. */
static const char *const DLC_LINES[9] = {
    "t1230\r",
    "t123111\r",
    "t12321122\r",
    "t1233112233\r",
    "t123411223344\r",
    "t12351122334455\r",
    "t1236112233445566\r",
    "t123711223344556677\r",
    "t12381122334455667788\r",
};

static void test_every_dlc_decodes(void)
{
    open_channel();
    for (uint8_t dlc = 0; dlc <= 8u; dlc++) {
        feed_t r = feed(DLC_LINES[dlc]);
        TEST_ASSERT_EQUAL_INT_MESSAGE(1, r.frames, DLC_LINES[dlc]);
        TEST_ASSERT_EQUAL_HEX32(0x123u, r.frame.id);
        TEST_ASSERT_EQUAL_UINT8(dlc, r.frame.dlc);
        TEST_ASSERT_EQUAL_UINT8(0u, r.frame.flags);
        for (uint8_t i = 0; i < 8u; i++) {
            /* bytes past the DLC are 0, not left over */
            TEST_ASSERT_EQUAL_HEX8(i < dlc ? (uint8_t)(0x11u * (i + 1u)) : 0u, r.frame.data[i]);
        }
    }
    TEST_ASSERT_EQUAL_UINT32(9u, dec.frames);
    TEST_ASSERT_EQUAL_UINT32(0u, slcan_errors(&dec));
}

static void test_every_dlc_encodes(void)
{
    for (uint8_t dlc = 0; dlc <= 8u; dlc++) {
        hal_can_frame_t f = {.id = 0x123u, .dlc = dlc};
        for (uint8_t i = 0; i < dlc; i++) {
            f.data[i] = (uint8_t)(0x11u * (i + 1u));
        }
        char out[SLCAN_FRAME_LINE_MAX];
        memset(out, 'x', sizeof out);
        size_t n = slcan_format(&f, out, sizeof out);
        TEST_ASSERT_EQUAL_size_t(strlen(DLC_LINES[dlc]), n);
        TEST_ASSERT_EQUAL_MEMORY(DLC_LINES[dlc], out, n);
    }
}

static void test_encode_decode_round_trip_extremes(void)
{
    open_channel();
    const hal_can_frame_t cases[] = {
        {.id = 0x000u, .dlc = 8u, .data = {0, 0, 0, 0, 0, 0, 0, 0}},
        {.id = 0x7FFu, .dlc = 8u, .data = {0xFF, 0xFE, 0xA5, 0x5A, 0x0F, 0xF0, 0x01, 0x80}},
        {.id = 0x701u, .dlc = 4u, .data = {0x7F, 0x01, 0x06, 0x67}},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char out[SLCAN_FRAME_LINE_MAX + 1];
        size_t n = slcan_format(&cases[k], out, SLCAN_FRAME_LINE_MAX);
        TEST_ASSERT_TRUE(n > 0u);
        out[n] = '\0';
        feed_t r = feed(out);
        TEST_ASSERT_EQUAL_INT(1, r.frames);
        TEST_ASSERT_EQUAL_HEX32(cases[k].id, r.frame.id);
        TEST_ASSERT_EQUAL_UINT8(cases[k].dlc, r.frame.dlc);
        TEST_ASSERT_EQUAL_HEX8_ARRAY(cases[k].data, r.frame.data, 8);
    }
    char out[SLCAN_FRAME_LINE_MAX];
    TEST_ASSERT_EQUAL_size_t(22u, slcan_format(&cases[1], out, sizeof out));
    TEST_ASSERT_EQUAL_MEMORY("t7FF8FFFEA55A0FF00180\r", out, 22);
}

static void test_lower_case_hex_accepted(void)
{
    open_channel();
    feed_t r = feed("t7ff2abcd\r");
    TEST_ASSERT_EQUAL_INT(1, r.frames);
    TEST_ASSERT_EQUAL_HEX32(0x7FFu, r.frame.id);
    TEST_ASSERT_EQUAL_HEX8(0xABu, r.frame.data[0]);
    TEST_ASSERT_EQUAL_HEX8(0xCDu, r.frame.data[1]);
}

static void test_extended_and_remote_frames_refused_and_counted(void)
{
    open_channel();
    feed_t r = feed("T1234567821122\r");
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, r.last);
    r = feed("r1230\r");
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, r.last);
    r = feed("R123456780\r");
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, r.last);
    TEST_ASSERT_EQUAL_UINT32(3u, dec.err[SLCAN_ERR_REFUSED]);
    TEST_ASSERT_EQUAL_UINT32(3u, slcan_errors(&dec));
    TEST_ASSERT_EQUAL_UINT32(0u, dec.frames);
}

static void test_encoder_refuses_what_the_line_cannot_carry(void)
{
    char out[SLCAN_FRAME_LINE_MAX];
    hal_can_frame_t ext = {.id = 0x123u, .dlc = 1u, .flags = HAL_CAN_FLAG_EXT};
    hal_can_frame_t rtr = {.id = 0x123u, .dlc = 0u, .flags = HAL_CAN_FLAG_RTR};
    hal_can_frame_t wide = {.id = 0x800u, .dlc = 0u};
    hal_can_frame_t long9 = {.id = 0x123u, .dlc = 9u};
    hal_can_frame_t ok = {.id = 0x123u, .dlc = 8u};
    TEST_ASSERT_EQUAL_size_t(0u, slcan_format(&ext, out, sizeof out));
    TEST_ASSERT_EQUAL_size_t(0u, slcan_format(&rtr, out, sizeof out));
    TEST_ASSERT_EQUAL_size_t(0u, slcan_format(&wide, out, sizeof out));
    TEST_ASSERT_EQUAL_size_t(0u, slcan_format(&long9, out, sizeof out));
    TEST_ASSERT_EQUAL_size_t(0u, slcan_format(&ok, out, sizeof out - 1u));
    TEST_ASSERT_EQUAL_size_t(0u, slcan_format(NULL, out, sizeof out));
}

static void test_corrupt_lines_counted_and_dropped(void)
{
    open_channel();
    const char *const bad[] = {
        "tXYZ0\r",      /* identifier not hex */
        "t800\r",       /* too short for a header */
        "t8000\r",      /* identifier above 0x7FF */
        "t1239\r",      /* DLC 9 */
        "t123A\r",      /* DLC 10 (hex) */
        "t1232112\r",   /* one digit short */
        "t123211223\r", /* one digit too many */
        "t1231G0\r",    /* data not hex */
        "t123\x01\r",   /* control character */
        "O1\r",         /* command with junk */
        "S9\r",         /* no such bit rate */
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        feed_t r = feed(bad[k]);
        TEST_ASSERT_EQUAL_MESSAGE(SLCAN_EV_ERROR, r.last, bad[k]);
        TEST_ASSERT_EQUAL_INT_MESSAGE(0, r.frames, bad[k]);
    }
    TEST_ASSERT_EQUAL_UINT32(sizeof bad / sizeof bad[0], dec.err[SLCAN_ERR_CORRUPT]);
    /* the next good line decodes: nothing of the bad ones is left over */
    feed_t r = feed("t0011AA\r");
    TEST_ASSERT_EQUAL_INT(1, r.frames);
    TEST_ASSERT_EQUAL_HEX32(0x001u, r.frame.id);
    TEST_ASSERT_EQUAL_HEX8(0xAAu, r.frame.data[0]);
}

static void test_truncated_line_resyncs_on_next_cr(void)
{
    open_channel();
    /* A line cut short, its '\r' lost, runs into the next frame: one line
     * of garbage, dropped at the next '\r'; the frame after that decodes. */
    feed_t r = feed("t1238112233t4561AB\rt7892CAFE\r");
    TEST_ASSERT_EQUAL_INT(1, r.errors);
    TEST_ASSERT_EQUAL_INT(1, r.frames);
    TEST_ASSERT_EQUAL_HEX32(0x789u, r.frame.id);
    TEST_ASSERT_EQUAL_HEX8(0xCAu, r.frame.data[0]);
    TEST_ASSERT_EQUAL_HEX8(0xFEu, r.frame.data[1]);
    TEST_ASSERT_EQUAL_UINT32(1u, slcan_errors(&dec));
}

static void test_overlong_line_bounded_and_counted_once(void)
{
    open_channel();
    char line[1000];
    line[0] = 't';
    memset(&line[1], '1', sizeof line - 3u);
    line[sizeof line - 2u] = '\r';
    line[sizeof line - 1u] = '\0';
    feed_t r = feed(line);
    TEST_ASSERT_EQUAL_INT(1, r.errors);
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, r.last);
    TEST_ASSERT_EQUAL_UINT32(1u, dec.err[SLCAN_ERR_OVERLONG]);
    TEST_ASSERT_TRUE(dec.len == 0u && !dec.overlong);
    /* exactly SLCAN_LINE_MAX characters still fit (an unknown command here) */
    char fit[SLCAN_LINE_MAX + 2u];
    memset(fit, 'x', SLCAN_LINE_MAX);
    fit[SLCAN_LINE_MAX] = '\r';
    fit[SLCAN_LINE_MAX + 1u] = '\0';
    feed(fit);
    TEST_ASSERT_EQUAL_UINT32(1u, dec.err[SLCAN_ERR_OVERLONG]);
    TEST_ASSERT_EQUAL_UINT32(1u, dec.err[SLCAN_ERR_COMMAND]);
    r = feed("t1230\r");
    TEST_ASSERT_EQUAL_INT(1, r.frames);
}

static void test_open_close_and_bitrate_commands(void)
{
    TEST_ASSERT_FALSE(dec.open);
    feed_t r = feed("S6\r");
    TEST_ASSERT_EQUAL(SLCAN_EV_OK, r.last);
    TEST_ASSERT_EQUAL_UINT8(6u, dec.bitrate_code);
    TEST_ASSERT_EQUAL(SLCAN_EV_OK, feed("O\r").last);
    TEST_ASSERT_TRUE(dec.open);
    /* while open: a second O and a bit rate change are refused */
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, feed("O\r").last);
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, feed("S8\r").last);
    TEST_ASSERT_EQUAL_UINT8(6u, dec.bitrate_code);
    TEST_ASSERT_EQUAL_UINT32(2u, dec.err[SLCAN_ERR_COMMAND]);
    TEST_ASSERT_EQUAL(SLCAN_EV_OK, feed("C\r").last);
    TEST_ASSERT_FALSE(dec.open);
    TEST_ASSERT_EQUAL(SLCAN_EV_OK, feed("C\r").last); /* slcand may close first */
    for (char c = '0'; c <= '8'; c++) {
        char cmd[4] = {'S', c, '\r', '\0'};
        TEST_ASSERT_EQUAL(SLCAN_EV_OK, feed(cmd).last);
        TEST_ASSERT_EQUAL_UINT8((uint8_t)(c - '0'), dec.bitrate_code);
    }
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, feed("V\r").last); /* not implemented: refused */
}

static void test_frames_only_while_open(void)
{
    feed_t r = feed("t1230\r");
    TEST_ASSERT_EQUAL(SLCAN_EV_ERROR, r.last);
    TEST_ASSERT_EQUAL_UINT32(1u, dec.err[SLCAN_ERR_CLOSED]);
    open_channel();
    TEST_ASSERT_EQUAL_INT(1, feed("t1230\r").frames);
    feed("C\r");
    TEST_ASSERT_EQUAL_INT(0, feed("t1230\r").frames);
    TEST_ASSERT_EQUAL_UINT32(2u, dec.err[SLCAN_ERR_CLOSED]);
}

static void test_empty_lines_and_newlines_ignored(void)
{
    open_channel();
    feed_t r = feed("\r\r\n\r");
    TEST_ASSERT_EQUAL_INT(0, r.errors + r.oks + r.frames);
    r = feed("t1231\n42\r\n"); /* CRLF terminals; a stray '\n' inside is skipped too */
    TEST_ASSERT_EQUAL_INT(1, r.frames);
    TEST_ASSERT_EQUAL_HEX8(0x42u, r.frame.data[0]);
    TEST_ASSERT_EQUAL_UINT32(0u, slcan_errors(&dec));
}

static void test_every_byte_value_never_stalls(void)
{
    /* All 256 byte values in a row, several times: the decoder consumes
     * them all, its line stays bounded, and a frame decodes afterwards. */
    open_channel();
    for (int round = 0; round < 4; round++) {
        for (int c = 0; c < 256; c++) {
            (void)slcan_rx_byte(&dec, (uint8_t)c, NULL);
            TEST_ASSERT_TRUE(dec.len <= SLCAN_LINE_MAX);
        }
    }
    (void)feed("\r");
    TEST_ASSERT_TRUE(slcan_errors(&dec) > 0u);
    TEST_ASSERT_EQUAL_INT(1, feed("t5551FF\r").frames);
}

static void test_error_counters_saturate(void)
{
    dec.err[SLCAN_ERR_CORRUPT] = UINT32_MAX;
    dec.err[SLCAN_ERR_COMMAND] = 5u;
    feed("tZ\r");
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, dec.err[SLCAN_ERR_CORRUPT]);
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, slcan_errors(&dec));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_every_dlc_decodes);
    RUN_TEST(test_every_dlc_encodes);
    RUN_TEST(test_encode_decode_round_trip_extremes);
    RUN_TEST(test_lower_case_hex_accepted);
    RUN_TEST(test_extended_and_remote_frames_refused_and_counted);
    RUN_TEST(test_encoder_refuses_what_the_line_cannot_carry);
    RUN_TEST(test_corrupt_lines_counted_and_dropped);
    RUN_TEST(test_truncated_line_resyncs_on_next_cr);
    RUN_TEST(test_overlong_line_bounded_and_counted_once);
    RUN_TEST(test_open_close_and_bitrate_commands);
    RUN_TEST(test_frames_only_while_open);
    RUN_TEST(test_empty_lines_and_newlines_ignored);
    RUN_TEST(test_every_byte_value_never_stalls);
    RUN_TEST(test_error_counters_saturate);
    return UNITY_END();
}
