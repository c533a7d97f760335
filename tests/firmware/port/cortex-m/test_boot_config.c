/*
 * Host tests of the image's boot configuration sector (boot_config.c) and of
 * the clock read-back (clock_from_regs() in clock.c) with the bit timing the
 * bxCAN transport derives from it.
 *
 * Blobs are written out byte by byte from the layout in boot_config.h; the
 * CRC-32 is first checked against the standard check value of CRC-32/IEEE
 * ("123456789" -> 0xCBF43926). Register values come from RM0090 (RCC_CR
 * reset value 0x0000XX83, CFGR fields), expected frequencies by hand.
 */
#include <string.h>

#include "boot_config.h"
#include "bxcan.h"
#include "clock.h"
#include "fw_err.h"
#include "owmr_protocol.h"
#include "stm32f4.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

/* A version-1 blob for: node 3, lockstep, 250 Hz, pid, autostart, cmd 300 ms,
 * fb 50 ms, heartbeat 20 ms, resync 0, stop-decel 2.5 (0x00028000),
 * telemetry 1, status -1. */
static uint8_t blob[BOOT_CONFIG_LEN] = {
    0x4F, 0x57, 0x4D, 0x43, /* "OWMC" */
    0x01, 0x00,             /* version 1 */
    0x1E, 0x00,             /* 30 bytes */
    0x03,                   /* node 3 */
    0x01,                   /* lockstep */
    0xFA, 0x00,             /* 250 Hz */
    0x01,                   /* pid */
    0x01,                   /* autostart */
    0x2C, 0x01, 0x00, 0x00, /* cmd-timeout 300 */
    0x32, 0x00, 0x00, 0x00, /* fb-timeout 50 */
    0x14, 0x00, 0x00, 0x00, /* heartbeat 20 */
    0x00, 0x00, 0x00, 0x00, /* e2e-resync 0 */
    0x00, 0x80, 0x02, 0x00, /* stop-decel 2.5 */
    0x01, 0x00,             /* telemetry-every 1 */
    0xFF, 0xFF,             /* status-every -1 */
    0,    0,    0,    0,    /* CRC, set by seal() */
};

static void put_le32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) {
        p[i] = (uint8_t)(v >> (8 * i));
    }
}

static void seal(uint8_t *b)
{
    const size_t body = BOOT_CONFIG_LEN - 4u;
    put_le32(b + body, boot_config_crc32(b, body));
}

static void test_crc32_check_value(void)
{
    TEST_ASSERT_EQUAL_HEX32(0xCBF43926u, boot_config_crc32((const uint8_t *)"123456789", 9u));
    TEST_ASSERT_EQUAL_HEX32(0x00000000u, boot_config_crc32(NULL, 0u));
}

static void test_blob_parses_every_field(void)
{
    seal(blob);
    node_options_t o;
    TEST_ASSERT_EQUAL(BOOT_CONFIG_OK, boot_config_parse(blob, sizeof blob, &o));
    TEST_ASSERT_EQUAL_UINT8(3u, o.node_id);
    TEST_ASSERT_TRUE(o.lockstep);
    TEST_ASSERT_EQUAL_UINT16(250u, o.rate_hz);
    TEST_ASSERT_EQUAL(MOTION_CTRL_PID, o.controller);
    TEST_ASSERT_TRUE(o.autostart);
    TEST_ASSERT_EQUAL_UINT32(300u, o.cmd_timeout_ms);
    TEST_ASSERT_EQUAL_UINT32(50u, o.fb_timeout_ms);
    TEST_ASSERT_EQUAL_UINT32(20u, o.heartbeat_ms);
    TEST_ASSERT_EQUAL_UINT32(0u, o.e2e_resync_ms);
    TEST_ASSERT_EQUAL_INT32(0x00028000, o.stop_decel);
    TEST_ASSERT_EQUAL_INT32(1, o.telemetry_every);
    TEST_ASSERT_EQUAL_INT32(-1, o.status_every);
    /* and into the node's configuration: 50 ms at 250 Hz = 12.5 -> 13 periods,
     * status every max(1, 250 / 100) = 2 (node_init forces 1 in lockstep) */
    node_config_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_config_from_options(&c, &o));
    TEST_ASSERT_EQUAL_UINT16(13u, c.fb_timeout_steps);
    TEST_ASSERT_EQUAL_UINT16(2u, c.status_every);
    TEST_ASSERT_EQUAL_UINT16(1u, c.telemetry_every);
    TEST_ASSERT_EQUAL(MOTION_CTRL_PID, c.motion.ctrl);
}

static void assert_defaults(const node_options_t *o)
{
    node_options_t d;
    node_default_options(&d);
    TEST_ASSERT_EQUAL_UINT8(d.node_id, o->node_id);
    TEST_ASSERT_EQUAL(d.lockstep, o->lockstep);
    TEST_ASSERT_EQUAL_UINT16(d.rate_hz, o->rate_hz);
    TEST_ASSERT_EQUAL(d.controller, o->controller);
    TEST_ASSERT_EQUAL(d.autostart, o->autostart);
    TEST_ASSERT_EQUAL_UINT32(d.cmd_timeout_ms, o->cmd_timeout_ms);
    TEST_ASSERT_EQUAL_UINT32(d.fb_timeout_ms, o->fb_timeout_ms);
    TEST_ASSERT_EQUAL_UINT32(d.heartbeat_ms, o->heartbeat_ms);
    TEST_ASSERT_EQUAL_UINT32(d.e2e_resync_ms, o->e2e_resync_ms);
    TEST_ASSERT_EQUAL_INT32(d.stop_decel, o->stop_decel);
    TEST_ASSERT_EQUAL_INT32(d.telemetry_every, o->telemetry_every);
    TEST_ASSERT_EQUAL_INT32(d.status_every, o->status_every);
    /* the documented defaults, not just whatever node_default_options() says */
    TEST_ASSERT_EQUAL_UINT8(1u, o->node_id);
    TEST_ASSERT_FALSE(o->lockstep);
    TEST_ASSERT_EQUAL_UINT16(100u, o->rate_hz);
    TEST_ASSERT_EQUAL_UINT32(100u, o->heartbeat_ms);
}

static void test_erased_flash_gives_defaults(void)
{
    uint8_t erased[BOOT_CONFIG_LEN];
    memset(erased, 0xFF, sizeof erased);
    node_options_t o;
    memset(&o, 0x55, sizeof o);
    TEST_ASSERT_EQUAL(BOOT_CONFIG_NONE, boot_config_parse(erased, sizeof erased, &o));
    assert_defaults(&o);
    TEST_ASSERT_EQUAL(BOOT_CONFIG_NONE, boot_config_parse(NULL, 0u, &o));
    TEST_ASSERT_EQUAL(BOOT_CONFIG_NONE, boot_config_parse(blob, 4u, &o));
}

static void test_every_flipped_bit_is_caught(void)
{
    seal(blob);
    node_options_t o;
    for (size_t bit = 0; bit < 8u * sizeof blob; bit++) {
        uint8_t b[BOOT_CONFIG_LEN];
        memcpy(b, blob, sizeof b);
        b[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        boot_config_status_t st = boot_config_parse(b, sizeof b, &o);
        TEST_ASSERT_NOT_EQUAL_MESSAGE(BOOT_CONFIG_OK, st, "a flipped bit was accepted");
        assert_defaults(&o);
    }
}

static void test_other_layouts_refused(void)
{
    node_options_t o;
    uint8_t b[BOOT_CONFIG_LEN];
    memcpy(b, blob, sizeof b);
    b[4] = 2u; /* version 2 */
    seal(b);
    TEST_ASSERT_EQUAL(BOOT_CONFIG_BAD_LAYOUT, boot_config_parse(b, sizeof b, &o));
    memcpy(b, blob, sizeof b);
    b[6] = 29u; /* payload length */
    seal(b);
    TEST_ASSERT_EQUAL(BOOT_CONFIG_BAD_LAYOUT, boot_config_parse(b, sizeof b, &o));
    seal(blob);
    TEST_ASSERT_EQUAL(BOOT_CONFIG_BAD_LAYOUT, boot_config_parse(blob, sizeof blob - 1u, &o));
    put_le32(b, 0u);
    TEST_ASSERT_EQUAL(BOOT_CONFIG_NONE, boot_config_parse(b, sizeof b, &o));
}

static void test_out_of_range_options_refused(void)
{
    /* (offset in the blob, bytes, value) that a correct CRC does not make valid */
    const struct {
        size_t off;
        int n;
        uint32_t v;
    } bad[] = {
        {8, 1, 0},           /* node 0 */
        {8, 1, 16},          /* node 16 */
        {9, 1, 2},           /* mode 2 */
        {10, 2, 0},          /* rate 0 */
        {10, 2, 1001},       /* rate 1001 */
        {12, 1, 2},          /* controller 2 */
        {13, 1, 2},          /* autostart 2 */
        {14, 4, 0},          /* cmd-timeout 0 */
        {18, 4, 3600001},    /* fb-timeout */
        {22, 4, 65536},      /* heartbeat */
        {26, 4, 3600001},    /* resync */
        {30, 4, 0},          /* stop-decel 0 */
        {30, 4, 0x03E80001}, /* stop-decel just above 1000 */
        {34, 2, 1001},       /* telemetry-every */
        {34, 2, 0xFFFE},     /* telemetry-every -2 */
        {36, 2, 0},          /* status-every 0 */
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        uint8_t b[BOOT_CONFIG_LEN];
        memcpy(b, blob, sizeof b);
        for (int i = 0; i < bad[k].n; i++) {
            b[bad[k].off + (size_t)i] = (uint8_t)(bad[k].v >> (8 * i));
        }
        seal(b);
        node_options_t o;
        TEST_ASSERT_EQUAL_MESSAGE(BOOT_CONFIG_RANGE, boot_config_parse(b, sizeof b, &o),
                                  "an out-of-range option was accepted");
        assert_defaults(&o);
    }
}

/* ---- clocks read back from the RCC, and the CAN bit rate they give --------------------- */

#define CR_RESET 0x00000083u /* HSION | HSIRDY | trim 16 */
#define CR_PLL_UP (CR_RESET | RCC_CR_HSEON | RCC_CR_HSERDY | RCC_CR_PLLON | RCC_CR_PLLRDY)
#define PLLCFGR_168 (8u | (336u << 6) | RCC_PLLCFGR_SRC_HSE | (7u << 24))
#define CFGR_PLL (RCC_CFGR_SW_PLL | RCC_CFGR_SWS_PLL | RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2)

static void test_clock_reset_state_is_hsi(void)
{
    clock_info_t c;
    clock_from_regs(CR_RESET, 0x24003010u /* PLLCFGR reset */, 0u, &c);
    TEST_ASSERT_EQUAL(CLOCK_SRC_HSI, c.source);
    TEST_ASSERT_EQUAL_UINT32(16000000u, c.sysclk_hz);
    TEST_ASSERT_EQUAL_UINT32(16000000u, c.pclk1_hz);
    TEST_ASSERT_EQUAL_UINT32(16000000u, c.pclk2_hz);
}

static void test_clock_pll_168mhz(void)
{
    clock_info_t c;
    clock_from_regs(CR_PLL_UP, PLLCFGR_168, CFGR_PLL, &c);
    TEST_ASSERT_EQUAL(CLOCK_SRC_PLL, c.source);
    TEST_ASSERT_EQUAL_UINT32(168000000u, c.sysclk_hz);
    TEST_ASSERT_EQUAL_UINT32(42000000u, c.pclk1_hz);
    TEST_ASSERT_EQUAL_UINT32(84000000u, c.pclk2_hz);
}

static void test_clock_prescalers_without_switch_are_seen(void)
{
    /* The switch to the PLL refused but the prescalers written: APB1 is
     * 16 MHz / 4. The image used to report 16 MHz here. */
    clock_info_t c;
    clock_from_regs(CR_PLL_UP, PLLCFGR_168, RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2, &c);
    TEST_ASSERT_EQUAL(CLOCK_SRC_HSI, c.source);
    TEST_ASSERT_EQUAL_UINT32(4000000u, c.pclk1_hz);
    TEST_ASSERT_EQUAL_UINT32(8000000u, c.pclk2_hz);
    /* AHB /2 (HPRE 1000) halves everything */
    clock_from_regs(CR_RESET, 0u, 0x8u << 4, &c);
    TEST_ASSERT_EQUAL_UINT32(8000000u, c.sysclk_hz);
    clock_from_regs(CR_RESET, 0u, 0xFu << 4, &c);
    TEST_ASSERT_EQUAL_UINT32(16000000u / 512u, c.sysclk_hz);
}

static void test_clock_all_zero_rcc_is_the_emulator(void)
{
    clock_info_t c;
    clock_from_regs(0u, 0u, 0u, &c);
    TEST_ASSERT_EQUAL(CLOCK_SRC_EMULATED, c.source);
    TEST_ASSERT_EQUAL_UINT32(168000000u, c.sysclk_hz);
    TEST_ASSERT_EQUAL_UINT32(42000000u, c.pclk1_hz);
    TEST_ASSERT_EQUAL_UINT32(84000000u, c.pclk2_hz);
}

static void test_can_bit_rate_is_the_dbc_s_on_every_usable_clock(void)
{
    TEST_ASSERT_EQUAL_UINT32(1000000u, OWMR_BITRATE); /* can_protocol/owmr.dbc "Baudrate" */
    const uint32_t cfgrs[][3] = {
        {CR_PLL_UP, PLLCFGR_168, CFGR_PLL}, /* 42 MHz */
        {CR_RESET, 0u, 0u},                 /* HSI fallback, 16 MHz */
    };
    for (size_t k = 0; k < 2u; k++) {
        clock_info_t c;
        clock_from_regs(cfgrs[k][0], cfgrs[k][1], cfgrs[k][2], &c);
        uint32_t btr = 0u;
        TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_bit_timing(c.pclk1_hz, OWMR_BITRATE, 875u, 1u, &btr));
        TEST_ASSERT_EQUAL_UINT32(OWMR_BITRATE, bxcan_btr_bitrate(c.pclk1_hz, btr));
    }
    /* 4 MHz cannot make 1 Mbit/s with >= 8 quanta: the port refuses rather
     * than run the bus at another rate */
    uint32_t btr = 0u;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(4000000u, OWMR_BITRATE, 875u, 1u, &btr));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_crc32_check_value);
    RUN_TEST(test_blob_parses_every_field);
    RUN_TEST(test_erased_flash_gives_defaults);
    RUN_TEST(test_every_flipped_bit_is_caught);
    RUN_TEST(test_other_layouts_refused);
    RUN_TEST(test_out_of_range_options_refused);
    RUN_TEST(test_clock_reset_state_is_hsi);
    RUN_TEST(test_clock_pll_168mhz);
    RUN_TEST(test_clock_prescalers_without_switch_are_seen);
    RUN_TEST(test_clock_all_zero_rcc_is_the_emulator);
    RUN_TEST(test_can_bit_rate_is_the_dbc_s_on_every_usable_clock);
    return UNITY_END();
}
