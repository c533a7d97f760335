/* Unity tests of the gateway's core (host_sim/gateway/gateway.h), without a
 * bus: the SPEC grammar and its refusals, and what each fault does to a
 * stream of frames, counted and seeded. */
#include <errno.h>
#include <string.h>

#include "gateway.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

#define BITRATE 1000000u
#define US_PER_STEP 10000u

static gw_t g;
static char msg[GW_MSG_LEN];

static gw_spec_t spec(const char *text)
{
    gw_spec_t s;
    const int rc = gw_spec_parse(&s, text, msg, sizeof msg);
    TEST_ASSERT_EQUAL_INT_MESSAGE(0, rc, msg);
    return s;
}

static void start(const char *text)
{
    const gw_spec_t s = spec(text);
    gw_init(&g, &s, BITRATE);
}

static gw_frame_t frame(uint16_t id, uint8_t n)
{
    gw_frame_t f = {.id = id, .dlc = 8};
    for (int i = 0; i < 8; i++) {
        f.data[i] = (uint8_t)(n + i);
    }
    return f;
}

static gw_frame_t sync_frame(uint8_t counter)
{
    gw_frame_t f = {.id = GW_SYNC_ID, .dlc = 1, .data = {counter}};
    return f;
}

/* Pops everything; returns how many frames went to `to`, the last one in *last. */
static int drain(gw_dir_t to, gw_frame_t *last)
{
    int n = 0;
    gw_frame_t f;
    gw_dir_t d;
    while (gw_tx_pop(&g, &f, &d)) {
        if (d == to) {
            n++;
            if (last != NULL) {
                *last = f;
            }
        }
    }
    return n;
}

/* ---- the SPEC ------------------------------------------------------------------ */

static void test_spec_reads_every_fault(void)
{
    const gw_spec_t s =
        spec("loss=0.2,dup=0.01,reorder=0.5,delay=0.125:3,flip=1,replay=0.000001,syncflood=5,"
             "busoff=fw@5+1.5,babble=plant@0.25+2,dir=plant,seed=18446744073709551615");
    TEST_ASSERT_EQUAL_UINT32(200000, s.loss_ppm);
    TEST_ASSERT_EQUAL_UINT32(10000, s.dup_ppm);
    TEST_ASSERT_EQUAL_UINT32(500000, s.reorder_ppm);
    TEST_ASSERT_EQUAL_UINT32(125000, s.delay_ppm);
    TEST_ASSERT_EQUAL_UINT32(3, s.delay_syncs);
    TEST_ASSERT_EQUAL_UINT32(GW_PPM, s.flip_ppm);
    TEST_ASSERT_EQUAL_UINT32(1, s.replay_ppm);
    TEST_ASSERT_EQUAL_UINT32(5, s.flood);
    TEST_ASSERT_EQUAL_UINT8(GW_TO_FW, s.busoff.side);
    TEST_ASSERT_EQUAL_UINT32(5000, s.busoff.start_ms);
    TEST_ASSERT_EQUAL_UINT32(1500, s.busoff.len_ms);
    TEST_ASSERT_EQUAL_UINT8(GW_TO_PLANT, s.babble.side);
    TEST_ASSERT_EQUAL_UINT32(250, s.babble.start_ms);
    TEST_ASSERT_EQUAL_UINT32(2000, s.babble.len_ms);
    TEST_ASSERT_EQUAL_UINT8(1u << GW_TO_PLANT, s.dirs);
    TEST_ASSERT_TRUE(s.seed == UINT64_MAX);
}

static void test_spec_defaults_are_no_fault_on_both_directions(void)
{
    const gw_spec_t s = spec("seed=3");
    TEST_ASSERT_EQUAL_UINT32(0, s.loss_ppm + s.dup_ppm + s.flip_ppm + s.flood);
    TEST_ASSERT_EQUAL_UINT32(0, s.busoff.len_ms + s.babble.len_ms);
    TEST_ASSERT_EQUAL_UINT8(3, s.dirs);
    TEST_ASSERT_TRUE(s.seed == 3);
}

static void refused(const char *text, const char *says)
{
    gw_spec_t s;
    msg[0] = '\0';
    TEST_ASSERT_EQUAL_INT_MESSAGE(-EINVAL, gw_spec_parse(&s, text, msg, sizeof msg), text);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(msg, says), msg);
}

static void test_spec_refuses_bad_text_with_a_reason(void)
{
    refused("", "empty SPEC");
    refused("loss=0.2,", "empty item");
    refused("loss", "KEY=VALUE");
    refused("=3", "KEY=VALUE");
    refused("lose=0.2", "unknown fault 'lose'");
    refused("loss=1.5", "loss=1.5: expected a probability");
    refused("loss=-0.1", "expected a probability");
    refused("loss=nan", "expected a probability");
    refused("loss=0.1234567", "at most 6 decimals");
    refused("loss=.", "expected a probability");
    refused("loss=0.1,loss=0.2", "'loss' given twice");
    refused("delay=0.1", "delay=0.1: expected P:N");
    refused("delay=0.1:0", "expected P:N");
    refused("delay=0.1:101", "expected P:N");
    refused("syncflood=0", "syncflood=0");
    refused("syncflood=65", "1..64");
    refused("busoff=fw", "expected SIDE@START+LENGTH");
    refused("busoff=wheel@1+1", "expected SIDE@START+LENGTH");
    refused("busoff=fw@1+0", "LENGTH > 0");
    refused("babble=fw@1.2345+1", "at most 3 decimals");
    refused("busoff=fw@1+1,babble=fw@3+1", "same side");
    refused("dir=up", "dir=up: expected fw");
    refused("seed=abc", "seed=abc: expected a whole number");
    refused("ids=0x800", "ids=0x800: expected up to 16 identifiers");
    refused("ids=0x191/", "expected up to 16 identifiers");
    refused("ids=1/2/3/4/5/6/7/8/9/10/11/12/13/14/15/16/17", "expected up to 16");
    refused("seed=18446744073709551616", "expected a whole number");
    char long_spec[GW_SPEC_LEN + 2];
    memset(long_spec, 'a', sizeof long_spec - 1);
    long_spec[sizeof long_spec - 1] = '\0';
    refused(long_spec, "at most 256");
}

/* ---- the faults ------------------------------------------------------------------- */

static void test_no_fault_forwards_every_frame_unchanged_in_order(void)
{
    start("seed=1");
    for (uint8_t i = 0; i < 50; i++) {
        const gw_frame_t in = frame(0x151, i);
        gw_rx(&g, GW_TO_FW, &in, (uint64_t)i * US_PER_STEP);
        gw_frame_t out;
        TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, &out));
        TEST_ASSERT_EQUAL_MEMORY(&in, &out, sizeof in);
    }
    TEST_ASSERT_EQUAL_UINT32(50, g.count[GW_TO_FW][GW_FORWARDED]);
    TEST_ASSERT_EQUAL_UINT32(0, g.count[GW_TO_PLANT][GW_FORWARDED]);
}

/* n frames to the firmware; returns how many came out. */
static int pass(int n)
{
    int out = 0;
    for (int i = 0; i < n; i++) {
        const gw_frame_t in = frame(0x191, (uint8_t)i);
        gw_rx(&g, GW_TO_FW, &in, (uint64_t)i * US_PER_STEP);
        out += drain(GW_TO_FW, NULL);
    }
    return out;
}

static void test_loss_drops_about_its_share_and_counts_it(void)
{
    start("loss=0.2,seed=3");
    const int out = pass(10000);
    const uint32_t lost = g.count[GW_TO_FW][GW_LOST];
    TEST_ASSERT_EQUAL_INT(10000, out + (int)lost);
    TEST_ASSERT_UINT32_WITHIN(200, 2000, lost); /* 5 sigma of a binomial(10^4, 0.2) */
}

static void test_the_same_seed_gives_the_same_decisions_and_another_seed_others(void)
{
    uint8_t first[200], again[200], other[200];
    const char *specs[3] = {"loss=0.5,seed=9", "loss=0.5,seed=9", "loss=0.5,seed=10"};
    uint8_t *outs[3] = {first, again, other};
    for (int r = 0; r < 3; r++) {
        start(specs[r]);
        for (int i = 0; i < 200; i++) {
            const gw_frame_t in = frame(0x191, (uint8_t)i);
            gw_rx(&g, GW_TO_FW, &in, 0);
            outs[r][i] = (uint8_t)drain(GW_TO_FW, NULL);
        }
    }
    TEST_ASSERT_EQUAL_MEMORY(first, again, sizeof first);
    TEST_ASSERT_TRUE(memcmp(first, other, sizeof first) != 0);
}

static void test_dir_limits_the_faults_to_one_direction(void)
{
    start("loss=1,dir=plant,seed=1");
    TEST_ASSERT_EQUAL_INT(20, pass(20));
    const gw_frame_t in = frame(0x111, 0);
    gw_rx(&g, GW_TO_PLANT, &in, 0);
    TEST_ASSERT_EQUAL_INT(0, drain(GW_TO_PLANT, NULL));
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_PLANT][GW_LOST]);
}

static void test_ids_limit_the_faults_to_the_listed_identifiers(void)
{
    const gw_spec_t s = spec("loss=1,ids=0x191/417/0X1A1");
    TEST_ASSERT_EQUAL_UINT8(3, s.n_ids);
    TEST_ASSERT_EQUAL_UINT16(0x191, s.ids[0]);
    TEST_ASSERT_EQUAL_UINT16(0x1a1, s.ids[1]);
    TEST_ASSERT_EQUAL_UINT16(0x1a1, s.ids[2]);
    gw_init(&g, &s, BITRATE);
    const gw_frame_t listed = frame(0x191, 0), other = frame(0x151, 0);
    gw_rx(&g, GW_TO_FW, &listed, 0);
    gw_rx(&g, GW_TO_FW, &other, 0);
    gw_frame_t out;
    TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, &out));
    TEST_ASSERT_EQUAL_UINT16(0x151, out.id);
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_LOST]);
}

static void test_dup_sends_a_second_identical_copy(void)
{
    start("dup=1,seed=2");
    const gw_frame_t in = frame(0x1c1, 7);
    gw_rx(&g, GW_TO_FW, &in, 0);
    gw_frame_t a, b;
    gw_dir_t d;
    TEST_ASSERT_TRUE(gw_tx_pop(&g, &a, &d));
    TEST_ASSERT_TRUE(gw_tx_pop(&g, &b, &d));
    TEST_ASSERT_FALSE(gw_tx_pop(&g, &a, &d));
    TEST_ASSERT_EQUAL_MEMORY(&in, &b, sizeof in);
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_DUPLICATED]);
}

static void test_reorder_sends_a_frame_after_the_next_of_its_direction(void)
{
    start("reorder=1,seed=4");
    const gw_frame_t a = frame(0x151, 1), b = frame(0x161, 2);
    gw_rx(&g, GW_TO_FW, &a, 0);
    TEST_ASSERT_EQUAL_INT(0, drain(GW_TO_FW, NULL)); /* held back */
    gw_rx(&g, GW_TO_FW, &b, 1);
    gw_frame_t first, second;
    gw_dir_t d;
    TEST_ASSERT_TRUE(gw_tx_pop(&g, &first, &d));
    TEST_ASSERT_TRUE(gw_tx_pop(&g, &second, &d));
    TEST_ASSERT_EQUAL_UINT16(b.id, first.id);
    TEST_ASSERT_EQUAL_UINT16(a.id, second.id);
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_REORDERED]);
}

static void test_delay_holds_a_frame_for_n_syncs(void)
{
    start("delay=1:3,seed=5");
    const gw_frame_t fb = frame(0x191, 1);
    gw_rx(&g, GW_TO_FW, &fb, 0);
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_DELAYED]);
    int came_after = -1;
    for (uint8_t k = 1; k <= 5 && came_after < 0; k++) {
        const gw_frame_t s = sync_frame(k);
        /* the SYNCs themselves are delayed too; only the feedback frame is looked for */
        gw_rx(&g, GW_TO_FW, &s, (uint64_t)k * US_PER_STEP);
        gw_frame_t f;
        gw_dir_t d;
        while (gw_tx_pop(&g, &f, &d)) {
            if (f.id == fb.id) {
                came_after = k;
            }
        }
    }
    TEST_ASSERT_EQUAL_INT(3, came_after);
}

static void test_flip_inverts_exactly_one_payload_bit(void)
{
    start("flip=1,seed=6");
    for (uint8_t i = 0; i < 100; i++) {
        const gw_frame_t in = frame(0x1c1, i);
        gw_rx(&g, GW_TO_FW, &in, 0);
        gw_frame_t out;
        TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, &out));
        int bits = 0;
        for (int b = 0; b < 8; b++) {
            bits += __builtin_popcount((unsigned)(in.data[b] ^ out.data[b]));
        }
        TEST_ASSERT_EQUAL_INT(1, bits);
        TEST_ASSERT_EQUAL_UINT16(in.id, out.id);
        TEST_ASSERT_EQUAL_UINT8(in.dlc, out.dlc);
    }
    TEST_ASSERT_EQUAL_UINT32(100, g.count[GW_TO_FW][GW_FLIPPED]);
}

static void test_replay_sends_an_earlier_genuine_frame_again(void)
{
    start("replay=1,seed=7");
    const gw_frame_t first = frame(0x1c1, 10);
    gw_rx(&g, GW_TO_FW, &first, 0);
    TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, NULL)); /* nothing earlier to replay yet */
    const gw_frame_t second = frame(0x1c1, 20);
    gw_rx(&g, GW_TO_FW, &second, 1);
    gw_frame_t last;
    TEST_ASSERT_EQUAL_INT(2, drain(GW_TO_FW, &last));
    TEST_ASSERT_EQUAL_MEMORY(&first, &last, sizeof first);
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_REPLAYED]);
}

static void test_flip_and_replay_leave_sync_alone(void)
{
    start("flip=1,replay=1,seed=9");
    for (uint8_t k = 1; k <= 20; k++) {
        const gw_frame_t s = sync_frame(k);
        gw_rx(&g, GW_TO_FW, &s, k);
        gw_frame_t out;
        TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, &out));
        TEST_ASSERT_EQUAL_MEMORY(&s, &out, sizeof s);
    }
    const gw_frame_t fb = frame(0x191, 0);
    gw_rx(&g, GW_TO_FW, &fb, 21);
    TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, NULL)); /* flipped, and no SYNC to replay */
    TEST_ASSERT_EQUAL_UINT32(0, g.count[GW_TO_FW][GW_REPLAYED]);
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_FLIPPED]);
}

static void test_syncflood_repeats_every_sync_with_its_counter(void)
{
    start("syncflood=5,seed=8");
    const gw_frame_t s = sync_frame(42);
    gw_rx(&g, GW_TO_FW, &s, 0);
    gw_frame_t f;
    gw_dir_t d;
    int n = 0;
    while (gw_tx_pop(&g, &f, &d)) {
        TEST_ASSERT_EQUAL_UINT16(GW_SYNC_ID, f.id);
        TEST_ASSERT_EQUAL_UINT8(42, f.data[0]);
        n++;
    }
    TEST_ASSERT_EQUAL_INT(6, n);
    TEST_ASSERT_EQUAL_UINT32(5, g.count[GW_TO_FW][GW_FLOODED]);
    const gw_frame_t other = frame(0x191, 0);
    gw_rx(&g, GW_TO_FW, &other, 1);
    TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, NULL)); /* only SYNCs are flooded */
}

static void test_busoff_window_starts_at_the_first_sync_and_loses_both_ways(void)
{
    start("busoff=fw@1+0.5,seed=1");
    const uint64_t t0 = 7000000u;                 /* an arbitrary monotonic time */
    gw_tick(&g, t0 - 6000000u);                   /* 1 s into the window if the clock ran from 0 */
    TEST_ASSERT_FALSE(gw_side_off(&g, GW_TO_FW)); /* no SYNC yet: the clock has not started */
    const gw_frame_t s = sync_frame(1), fb = frame(0x191, 0), cmd = frame(0x111, 0);
    gw_rx(&g, GW_TO_FW, &s, t0);
    TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, NULL));
    gw_tick(&g, t0 + 999000u);
    TEST_ASSERT_FALSE(gw_side_off(&g, GW_TO_FW));
    gw_tick(&g, t0 + 1000000u);
    TEST_ASSERT_TRUE(gw_side_off(&g, GW_TO_FW));
    TEST_ASSERT_FALSE(gw_side_off(&g, GW_TO_PLANT));
    gw_rx(&g, GW_TO_FW, &fb, t0 + 1200000u);
    gw_rx(&g, GW_TO_PLANT, &cmd, t0 + 1200000u);
    TEST_ASSERT_EQUAL_INT(0, drain(GW_TO_FW, NULL) + drain(GW_TO_PLANT, NULL));
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_BUSOFF]);
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_PLANT][GW_BUSOFF]);
    gw_tick(&g, t0 + 1500000u);
    TEST_ASSERT_FALSE(gw_side_off(&g, GW_TO_FW));
    gw_rx(&g, GW_TO_FW, &fb, t0 + 1500000u);
    TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_FW, NULL));
}

static void test_babbler_fills_the_bus_at_its_bit_rate_and_starves_the_rest(void)
{
    start("babble=fw@0+1,seed=1");
    TEST_ASSERT_EQUAL_UINT32(BITRATE / GW_BABBLE_BITS, gw_babble_rate(&g));
    const gw_frame_t s = sync_frame(1);
    gw_rx(&g, GW_TO_FW, &s, 0); /* the window opens with this SYNC, which it starves */
    TEST_ASSERT_EQUAL_UINT32(1, g.count[GW_TO_FW][GW_STARVED]);
    uint64_t babbled = 0;
    for (uint64_t t = 1000; t <= 1000000u; t += 1000) { /* a 1 ms tick for a second */
        gw_tick(&g, t);
        gw_frame_t f;
        gw_dir_t d;
        while (gw_tx_pop(&g, &f, &d)) {
            TEST_ASSERT_EQUAL_INT(GW_TO_FW, d);
            TEST_ASSERT_EQUAL_UINT16(GW_BABBLE_ID, f.id);
            TEST_ASSERT_EQUAL_UINT8(GW_BABBLE_DLC, f.dlc);
            TEST_ASSERT_EQUAL_UINT8(GW_BABBLE_BYTE, f.data[7]);
            babbled++;
        }
    }
    /* frames due by 999 ms (the last tick at 1 s is outside the window) */
    TEST_ASSERT_UINT64_WITHIN(1, 999u * (BITRATE / GW_BABBLE_BITS) / 1000u, babbled);
    TEST_ASSERT_EQUAL_UINT32(babbled, g.count[GW_TO_FW][GW_BABBLED]);
    const gw_frame_t cmd = frame(0x111, 0);
    gw_rx(&g, GW_TO_PLANT, &cmd, 1000001u);
    TEST_ASSERT_EQUAL_INT(1, drain(GW_TO_PLANT, NULL)); /* the window has closed */
}

static void test_names_of_counts_and_directions(void)
{
    TEST_ASSERT_EQUAL_STRING("forwarded", gw_kind_name(GW_FORWARDED));
    TEST_ASSERT_EQUAL_STRING("busoff", gw_kind_name(GW_BUSOFF));
    TEST_ASSERT_EQUAL_STRING("?", gw_kind_name(GW_KINDS));
    TEST_ASSERT_EQUAL_STRING("to_fw", gw_dir_name(GW_TO_FW));
    TEST_ASSERT_EQUAL_STRING("to_plant", gw_dir_name(GW_TO_PLANT));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_spec_reads_every_fault);
    RUN_TEST(test_spec_defaults_are_no_fault_on_both_directions);
    RUN_TEST(test_spec_refuses_bad_text_with_a_reason);
    RUN_TEST(test_no_fault_forwards_every_frame_unchanged_in_order);
    RUN_TEST(test_loss_drops_about_its_share_and_counts_it);
    RUN_TEST(test_the_same_seed_gives_the_same_decisions_and_another_seed_others);
    RUN_TEST(test_dir_limits_the_faults_to_one_direction);
    RUN_TEST(test_ids_limit_the_faults_to_the_listed_identifiers);
    RUN_TEST(test_dup_sends_a_second_identical_copy);
    RUN_TEST(test_reorder_sends_a_frame_after_the_next_of_its_direction);
    RUN_TEST(test_delay_holds_a_frame_for_n_syncs);
    RUN_TEST(test_flip_inverts_exactly_one_payload_bit);
    RUN_TEST(test_replay_sends_an_earlier_genuine_frame_again);
    RUN_TEST(test_flip_and_replay_leave_sync_alone);
    RUN_TEST(test_syncflood_repeats_every_sync_with_its_counter);
    RUN_TEST(test_busoff_window_starts_at_the_first_sync_and_loses_both_ways);
    RUN_TEST(test_babbler_fills_the_bus_at_its_bit_rate_and_starves_the_rest);
    RUN_TEST(test_names_of_counts_and_directions);
    return UNITY_END();
}
