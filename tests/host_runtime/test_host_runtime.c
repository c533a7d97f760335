/* Unity tests of host_runtime that need no CAN bus: the number parsers, the
 * help text, the default channel, the clock, the signals, and the socket's
 * argument checks and failure messages (on a kernel without SocketCAN the
 * open fails with -EAFNOSUPPORT; with it, on a missing interface). */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE
#endif
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "clock.h"
#include "signals.h"
#include "socketcan.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

/* ---- number parsers ------------------------------------------------------- */

static void test_parse_i64_takes_whole_numbers_in_range(void)
{
    int64_t v = -7;
    TEST_ASSERT_EQUAL_INT(0, cli_parse_i64("127", 1, 127, &v));
    TEST_ASSERT_EQUAL_INT64(127, v);
    TEST_ASSERT_EQUAL_INT(0, cli_parse_i64("-5", -10, 10, &v));
    TEST_ASSERT_EQUAL_INT64(-5, v);
    TEST_ASSERT_EQUAL_INT(0, cli_parse_i64("9223372036854775807", 0, INT64_MAX, &v));
    TEST_ASSERT_TRUE(v == INT64_MAX);
}

static void test_parse_i64_refuses_garbage_and_out_of_range(void)
{
    int64_t v = 42;
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_i64("", 0, 10, &v));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_i64("100x", 0, 1000, &v));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_i64("1.5", 0, 10, &v));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_i64("abc", 0, 10, &v));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_i64("0", 1, 1000, &v));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_i64("1001", 1, 1000, &v));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_i64("-5", 1, 3600000, &v));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_i64("99999999999999999999", 0, INT64_MAX, &v));
    TEST_ASSERT_EQUAL_INT64(42, v); /* untouched */
}

static void test_parse_double_refuses_nan_inf_and_garbage(void)
{
    double d = 3.0;
    TEST_ASSERT_EQUAL_INT(0, cli_parse_double("0.01", 1e-5, 1.0, &d));
    TEST_ASSERT_EQUAL_DOUBLE(0.01, d);
    TEST_ASSERT_EQUAL_INT(0, cli_parse_double("-2.5e1", -100.0, 0.0, &d));
    TEST_ASSERT_EQUAL_DOUBLE(-25.0, d);
    d = 3.0;
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_double("nan", -HUGE_VAL, HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_double("inf", -HUGE_VAL, HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_double("-infinity", -HUGE_VAL, HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_double("1e999", -HUGE_VAL, HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_double("", 0.0, 1.0, &d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_double("0.5s", 0.0, 1.0, &d));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_double("1.5", 0.0, 1.0, &d));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_double("-0.1", 0.0, 1.0, &d));
    TEST_ASSERT_EQUAL_DOUBLE(3.0, d);
}

/* Every spelling strtod reads as NaN or infinity, and a finite-looking
 * number that overflows: each refused even with the widest bounds, since a
 * NaN compares false with any bound. */
static void test_parse_double_refuses_every_nan_and_inf_spelling(void)
{
    static const char *const bad[] = {"NAN",    "-nan",   "+NaN",      "nan(123)",   "nan()",
                                      "INF",    "+inf",   "-Inf",      "Infinity",   "+INFINITY",
                                      " inf",   "\tnan",  "0x1p99999", "-0x1p99999", "1e309",
                                      "-1e309", "1e99999"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        double d = 7.0;
        TEST_ASSERT_NOT_EQUAL_INT_MESSAGE(0, cli_parse_double(bad[i], -HUGE_VAL, HUGE_VAL, &d),
                                          bad[i]);
        TEST_ASSERT_NOT_EQUAL_INT_MESSAGE(0, cli_parse_positive(bad[i], HUGE_VAL, &d), bad[i]);
        TEST_ASSERT_EQUAL_DOUBLE_MESSAGE(7.0, d, bad[i]);
    }
    double v[3] = {1.0, 2.0, 3.0};
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("inf,0,0", v, 3));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("0,0,-INFINITY", v, 3));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("0,NAN(1),0", v, 3));
    TEST_ASSERT_EQUAL_DOUBLE(2.0, v[1]);
    /* Large but finite numbers still pass where the bounds allow them. */
    TEST_ASSERT_EQUAL_INT(0, cli_parse_double("1e308", -HUGE_VAL, HUGE_VAL, &v[0]));
    TEST_ASSERT_EQUAL_DOUBLE(1e308, v[0]);
}

static void test_parse_positive_excludes_zero(void)
{
    double d = 1.0;
    TEST_ASSERT_EQUAL_INT(0, cli_parse_positive("600", HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_DOUBLE(600.0, d);
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_positive("0", HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_positive("-1", HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_positive("3601", 3600.0, &d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_positive("nan", HUGE_VAL, &d));
    TEST_ASSERT_EQUAL_DOUBLE(600.0, d);
}

static void test_parse_doubles_needs_exactly_n_fields(void)
{
    double v[4] = {0};
    TEST_ASSERT_EQUAL_INT(0, cli_parse_doubles("45,135,225,315", v, 4));
    TEST_ASSERT_EQUAL_DOUBLE(45.0, v[0]);
    TEST_ASSERT_EQUAL_DOUBLE(315.0, v[3]);
    TEST_ASSERT_EQUAL_INT(0, cli_parse_doubles("1.5,-2,0.25", v, 3));
    TEST_ASSERT_EQUAL_DOUBLE(-2.0, v[1]);
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("1,2", v, 3));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("1,2,3,4", v, 3));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("1,,3", v, 3));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("1,2,3,", v, 3));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_doubles("1,nan,3", v, 3));
    TEST_ASSERT_EQUAL_DOUBLE(1.5, v[0]); /* untouched by the failures */
}

static void test_parse_q16_fixed_point(void)
{
    int32_t q = -1;
    TEST_ASSERT_EQUAL_INT(0, cli_parse_q16("40", 1000, &q));
    TEST_ASSERT_EQUAL_INT32(40 * 65536, q);
    TEST_ASSERT_EQUAL_INT(0, cli_parse_q16("0.5", 1000, &q));
    TEST_ASSERT_EQUAL_INT32(32768, q);
    TEST_ASSERT_EQUAL_INT(0, cli_parse_q16("1000", 1000, &q));
    TEST_ASSERT_EQUAL_INT32(1000 * 65536, q);
    TEST_ASSERT_EQUAL_INT(0, cli_parse_q16("0.0001", 1000, &q));
    TEST_ASSERT_EQUAL_INT32(7, q); /* 6.5536 rounded */
    q = -1;
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_q16("0", 1000, &q));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_q16("1000.5", 1000, &q));
    TEST_ASSERT_EQUAL_INT(-ERANGE, cli_parse_q16("1001", 1000, &q));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_q16("abc", 1000, &q));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_q16("-1", 1000, &q));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_q16(".5", 1000, &q));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_q16("1.23456", 1000, &q));
    TEST_ASSERT_EQUAL_INT(-EINVAL, cli_parse_q16("", 1000, &q));
    TEST_ASSERT_EQUAL_INT32(-1, q);
}

/* ---- help text and default channel ------------------------------------------ */

static void test_usage_has_can_utils_shape(void)
{
    static const cli_opt_t opts[] = {
        {'c', "channel", "IFACE", "CAN interface"},
        {0, "rate", "HZ", "control rate\n(default 100)"},
        {0, "a-very-long-option-name", "N", "help"},
        {'h', "help", NULL, "this text"},
    };
    static const char *const examples[] = {"-c vcan0", "--rate 1000"};
    const cli_usage_t u = {
        "prog", "[options]", "What it is.", opts, 4, "Exit status: 0 done.", examples, 2};
    FILE *f = tmpfile();
    TEST_ASSERT_NOT_NULL(f);
    cli_print_usage(f, &u);
    char buf[1024] = {0};
    rewind(f);
    const size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    TEST_ASSERT_EQUAL_STRING("Usage: prog [options]\n"
                             "What it is.\n"
                             "\n"
                             "Options:\n"
                             "  -c, --channel IFACE     CAN interface\n"
                             "      --rate HZ           control rate\n"
                             "                          (default 100)\n"
                             "      --a-very-long-option-name N  help\n"
                             "  -h, --help              this text\n"
                             "\n"
                             "Exit status: 0 done.\n"
                             "\n"
                             "Examples:\n"
                             "  prog -c vcan0\n"
                             "  prog --rate 1000\n",
                             buf);
}

static void test_usage_with_headings(void)
{
    static const cli_opt_t opts[] = {
        {0, NULL, NULL, "Bus:"},
        {0, "channel", "IF", "CAN interface"},
        {0, NULL, NULL, "Output:"},
        {'q', "quiet", NULL, "no summary"},
    };
    const cli_usage_t u = {"p", "[options]", "S.", opts, 4, NULL, NULL, 0};
    FILE *f = tmpfile();
    TEST_ASSERT_NOT_NULL(f);
    cli_print_usage(f, &u);
    char buf[512] = {0};
    rewind(f);
    const size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    TEST_ASSERT_EQUAL_STRING(
        "Usage: p [options]\nS.\n\nBus:\n      --channel IF        CAN interface\n"
        "\nOutput:\n  -q, --quiet             no summary\n",
        buf);
}

static void test_default_channel_is_the_first_of_the_list(void)
{
    char buf[SOCK_IFNAME_LEN + 1];
    TEST_ASSERT_EQUAL_INT(0, unsetenv("OWMR_CAN_CHANNEL"));
    TEST_ASSERT_EQUAL_STRING("vcan0", cli_default_channel(buf, sizeof buf));
    TEST_ASSERT_EQUAL_INT(0, setenv("OWMR_CAN_CHANNEL", "", 1));
    TEST_ASSERT_EQUAL_STRING("vcan0", cli_default_channel(buf, sizeof buf));
    TEST_ASSERT_EQUAL_INT(0, setenv("OWMR_CAN_CHANNEL", "can1", 1));
    TEST_ASSERT_EQUAL_STRING("can1", cli_default_channel(buf, sizeof buf));
    TEST_ASSERT_EQUAL_INT(0, setenv("OWMR_CAN_CHANNEL", "vcan3,vcan4", 1));
    TEST_ASSERT_EQUAL_STRING("vcan3", cli_default_channel(buf, sizeof buf));
    TEST_ASSERT_EQUAL_INT(0, setenv("OWMR_CAN_CHANNEL", "vcan5 vcan6", 1));
    TEST_ASSERT_EQUAL_STRING("vcan5", cli_default_channel(buf, sizeof buf));
    /* too long: cut to 16 characters, so sock_open still refuses it */
    TEST_ASSERT_EQUAL_INT(0, setenv("OWMR_CAN_CHANNEL", "a-very-long-interface-name", 1));
    TEST_ASSERT_EQUAL_size_t(SOCK_IFNAME_LEN, strlen(cli_default_channel(buf, sizeof buf)));
    TEST_ASSERT_EQUAL_INT(0, unsetenv("OWMR_CAN_CHANNEL"));
}

/* ---- clock and signals ------------------------------------------------------- */

static void test_clock_is_monotonic_and_consistent(void)
{
    const uint64_t us0 = mono_us();
    const double s0 = mono_s();
    const uint32_t ms0 = mono_ms();
    const uint64_t us1 = mono_us();
    TEST_ASSERT_TRUE(us1 >= us0);
    TEST_ASSERT_TRUE(fabs(s0 - (double)us0 * 1e-6) < 0.5);
    TEST_ASSERT_TRUE((uint32_t)(ms0 - (uint32_t)(us0 / 1000u)) < 500u);
}

static void test_sigterm_clears_the_running_flag(void)
{
    TEST_ASSERT_EQUAL_INT(0, sig_install());
    TEST_ASSERT_EQUAL_INT(1, sig_running);
    TEST_ASSERT_EQUAL_INT(0, raise(SIGPIPE)); /* ignored */
    TEST_ASSERT_EQUAL_INT(1, sig_running);
    TEST_ASSERT_EQUAL_INT(0, raise(SIGTERM));
    TEST_ASSERT_EQUAL_INT(0, sig_running);
    sig_running = 1;
    TEST_ASSERT_EQUAL_INT(0, raise(SIGINT));
    TEST_ASSERT_EQUAL_INT(0, sig_running);
}

/* ---- socket, without a bus ---------------------------------------------------- */

static void test_open_refuses_bad_names_and_too_many_ids(void)
{
    sock_t s;
    char msg[SOCK_MSG_LEN];
    uint16_t ids[SOCK_MAX_FILTERS + 1] = {0};
    TEST_ASSERT_EQUAL_INT(-EINVAL, sock_open(&s, "", ids, 1, msg, sizeof msg));
    TEST_ASSERT_EQUAL_INT(-1, s.fd);
    TEST_ASSERT_EQUAL_INT(-ENAMETOOLONG,
                          sock_open(&s, "a-very-long-interface-name", ids, 1, msg, sizeof msg));
    TEST_ASSERT_NOT_NULL(strstr(msg, "'a-very-long-interface-name'"));
    TEST_ASSERT_EQUAL_INT(-EINVAL,
                          sock_open(&s, "vcan0", ids, SOCK_MAX_FILTERS + 1, msg, sizeof msg));
    TEST_ASSERT_NOT_NULL(strstr(msg, "'vcan0'"));
    TEST_ASSERT_EQUAL_INT(-1, s.fd);
    sock_close(&s); /* closed: left alone */
    TEST_ASSERT_EQUAL_INT(-1, s.fd);
}

static void test_open_failure_names_the_interface_and_cause(void)
{
    sock_t s;
    char msg[SOCK_MSG_LEN];
    const uint16_t ids[] = {0x080u, 0x701u};
    const int rc = sock_open(&s, "owmrnosuch9", ids, 2, msg, sizeof msg);
    TEST_ASSERT_EQUAL_INT(-1, s.fd);
    TEST_ASSERT_NOT_NULL(strstr(msg, "'owmrnosuch9'"));
    if (rc == -EAFNOSUPPORT) { /* this kernel has no SocketCAN */
        TEST_ASSERT_NOT_NULL(strstr(msg, "no SocketCAN"));
        TEST_ASSERT_NOT_NULL(strstr(msg, "owmr vcan"));
    } else {
        TEST_ASSERT_EQUAL_INT(-ENODEV, rc);
        TEST_ASSERT_NOT_NULL(strstr(msg, "CAN interface 'owmrnosuch9' not found"));
    }
}

static void test_send_refuses_long_frames(void)
{
    sock_t s;
    memset(&s, 0, sizeof s);
    s.fd = -1;
    const uint8_t data[9] = {0};
    TEST_ASSERT_EQUAL_INT(-EINVAL, sock_send(&s, 0x123u, data, 9));
    TEST_ASSERT_EQUAL_INT(-EBADF, sock_send(&s, 0x123u, data, 8));
    TEST_ASSERT_EQUAL_UINT32(0, s.tx_frames);
    TEST_ASSERT_EQUAL_UINT32(0, s.tx_drops);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_parse_i64_takes_whole_numbers_in_range);
    RUN_TEST(test_parse_i64_refuses_garbage_and_out_of_range);
    RUN_TEST(test_parse_double_refuses_nan_inf_and_garbage);
    RUN_TEST(test_parse_double_refuses_every_nan_and_inf_spelling);
    RUN_TEST(test_parse_positive_excludes_zero);
    RUN_TEST(test_parse_doubles_needs_exactly_n_fields);
    RUN_TEST(test_parse_q16_fixed_point);
    RUN_TEST(test_usage_has_can_utils_shape);
    RUN_TEST(test_usage_with_headings);
    RUN_TEST(test_default_channel_is_the_first_of_the_list);
    RUN_TEST(test_clock_is_monotonic_and_consistent);
    RUN_TEST(test_sigterm_clears_the_running_flag);
    RUN_TEST(test_open_refuses_bad_names_and_too_many_ids);
    RUN_TEST(test_open_failure_names_the_interface_and_cause);
    RUN_TEST(test_send_refuses_long_frames);
    return UNITY_END();
}
