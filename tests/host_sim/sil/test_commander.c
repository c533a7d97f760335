/* Unity tests of the SIL's scripted commander: a script's frames handed out
 * on the step they belong to, byte for byte, and every malformed line
 * refused with its file and line. The frames are docs/can-protocol.md's
 * worked examples (the demo setpoint of robot 1, the commander heartbeat,
 * an e-stop), written out by hand there. */
#include <stdio.h>
#include <string.h>

#include "commander.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static int read_text(cmdr_t *c, const char *text, char *err)
{
    FILE *f = fmemopen((void *)text, strlen(text), "r");
    TEST_ASSERT_NOT_NULL(f);
    const int rc = cmdr_read(c, f, "script", err);
    fclose(f);
    return rc;
}

static void assert_frame(const cmdr_frame_t *f, int64_t step, uint16_t id, const uint8_t *data,
                         uint8_t dlc)
{
    TEST_ASSERT_EQUAL_INT64(step, f->step);
    TEST_ASSERT_EQUAL_HEX16(id, f->id);
    TEST_ASSERT_EQUAL_UINT8(dlc, f->dlc);
    uint8_t want[8] = {0};
    if (dlc > 0) {
        memcpy(want, data, dlc);
    }
    TEST_ASSERT_EQUAL_HEX8_ARRAY(want, f->data, 8);
}

static const uint8_t SP_POS[] = {0xE0, 0x2E, 0x80, 0xAF, 0x02, 0x01, 0x00, 0x97};
static const uint8_t SP_HEAD[] = {0x2E, 0x08, 0x01, 0x00, 0x2F};
static const uint8_t HB[] = {0x05, 0x00, 0x00, 0xCC};
static const uint8_t ESTOP[] = {0x00, 0x02, 0x00, 0x5A};

static void test_frames_come_on_their_step_byte_for_byte(void)
{
    const char *text = "owmr-sil-script 1\n"
                       "# the start\n"
                       "-1 1C1#E02E80AF02010097\n"
                       "-1 1d1#2e0801002f\n"
                       "\n"
                       "0 711#050000CC\n"
                       "   0 101#0002005A\n"
                       "2 711#050000CC\n"
                       "4 80#\n";
    cmdr_t c;
    char err[CMDR_ERR_LEN] = "";
    TEST_ASSERT_EQUAL_INT_MESSAGE(0, read_text(&c, text, err), err);
    TEST_ASSERT_EQUAL_size_t(6, c.n);
    TEST_ASSERT_EQUAL_INT64(4, cmdr_last_step(&c));
    const cmdr_frame_t *f = NULL;
    TEST_ASSERT_EQUAL_size_t(2, cmdr_frames(&c, CMDR_START, &f));
    assert_frame(&f[0], -1, 0x1C1, SP_POS, 8);
    assert_frame(&f[1], -1, 0x1D1, SP_HEAD, 5);
    TEST_ASSERT_EQUAL_size_t(2, cmdr_frames(&c, 0, &f));
    assert_frame(&f[0], 0, 0x711, HB, 4);
    assert_frame(&f[1], 0, 0x101, ESTOP, 4);
    TEST_ASSERT_EQUAL_size_t(0, cmdr_frames(&c, 1, &f));
    TEST_ASSERT_EQUAL_size_t(1, cmdr_frames(&c, 2, &f));
    assert_frame(&f[0], 2, 0x711, HB, 4);
    TEST_ASSERT_EQUAL_size_t(0, cmdr_frames(&c, 3, &f));
    TEST_ASSERT_EQUAL_size_t(1, cmdr_frames(&c, 4, &f));
    assert_frame(&f[0], 4, 0x080, NULL, 0);
    TEST_ASSERT_EQUAL_size_t(0, cmdr_frames(&c, 5, &f));
    TEST_ASSERT_NULL(f);
    /* Asked again, a step already handed out has nothing left. */
    TEST_ASSERT_EQUAL_size_t(0, cmdr_frames(&c, 0, &f));
    cmdr_free(&c);
}

static void test_steps_skipped_are_not_handed_out_later(void)
{
    cmdr_t c;
    char err[CMDR_ERR_LEN] = "";
    TEST_ASSERT_EQUAL_INT(0,
                          read_text(&c, "owmr-sil-script 1\n-1 000#01\n1 001#02\n3 002#03\n", err));
    const cmdr_frame_t *f = NULL;
    TEST_ASSERT_EQUAL_size_t(1, cmdr_frames(&c, 1, &f)); /* the start frame is passed over */
    TEST_ASSERT_EQUAL_HEX16(0x001, f[0].id);
    TEST_ASSERT_EQUAL_size_t(1, cmdr_frames(&c, 3, &f));
    TEST_ASSERT_EQUAL_HEX16(0x002, f[0].id);
    cmdr_free(&c);
}

static void assert_refused(const char *text, const char *where, const char *what)
{
    cmdr_t c;
    char err[CMDR_ERR_LEN] = "";
    TEST_ASSERT_EQUAL_INT_MESSAGE(-1, read_text(&c, text, err), text);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(err, where), err);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(err, what), err);
    TEST_ASSERT_NULL(c.f);
    TEST_ASSERT_EQUAL_size_t(0, c.n);
}

static void test_malformed_scripts_are_refused_with_file_and_line(void)
{
    assert_refused("", "script:1:", "empty");
    assert_refused("owmr-sil-script 2\n0 711#00\n", "script:1:", "not a SIL commander script");
    assert_refused("owmr-sil-script 1\n0 711#00\n2 711#01\n1 711#02\n",
                   "script:4:", "must not decrease");
    assert_refused("owmr-sil-script 1\n0 800#00\n", "script:2:", "above 0x7FF");
    assert_refused("owmr-sil-script 1\n0 1234#00\n", "script:2:", "1 to 3 hex digits");
    assert_refused("owmr-sil-script 1\n0 711\n", "script:2:", "1 to 3 hex digits");
    assert_refused("owmr-sil-script 1\n0 #00\n", "script:2:", "1 to 3 hex digits");
    assert_refused("owmr-sil-script 1\n0 711#050\n", "script:2:", "hex pairs");
    assert_refused("owmr-sil-script 1\n0 711#0G\n", "script:2:", "hex pairs");
    assert_refused("owmr-sil-script 1\n0 711#000102030405060708\n", "script:2:", "more than 8");
    assert_refused("owmr-sil-script 1\n0 711#00 junk\n", "script:2:", "unexpected text");
    assert_refused("owmr-sil-script 1\n-2 711#00\n", "script:2:", "expected a step");
    assert_refused("owmr-sil-script 1\nx 711#00\n", "script:2:", "expected a step");
    assert_refused("owmr-sil-script 1\n5\n", "script:2:", "expected a step");
    char longline[400];
    memset(longline, '0', sizeof(longline));
    memcpy(longline, "owmr-sil-script 1\n0 711#", 24);
    longline[sizeof(longline) - 2] = '\n';
    longline[sizeof(longline) - 1] = '\0';
    assert_refused(longline, "script:2:", "too long");
}

static void test_a_missing_file_is_named(void)
{
    cmdr_t c;
    char err[CMDR_ERR_LEN] = "";
    TEST_ASSERT_EQUAL_INT(-1, cmdr_load(&c, "/nonexistent/commander.script", err));
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(err, "/nonexistent/commander.script: cannot open"), err);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_frames_come_on_their_step_byte_for_byte);
    RUN_TEST(test_steps_skipped_are_not_handed_out_later);
    RUN_TEST(test_malformed_scripts_are_refused_with_file_and_line);
    RUN_TEST(test_a_missing_file_is_named);
    return UNITY_END();
}
