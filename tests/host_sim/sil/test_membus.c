/* Unity tests of the SIL's in-memory CAN bus: the order of the bus, the
 * acceptance filters, no echo to the sender, a full queue counted and the
 * frame refused there, bad arguments. */
#include <errno.h>
#include <string.h>

#include "membus.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static membus_t bus; /* large: not on the stack */

static void send_byte(int from, uint16_t id, uint8_t b)
{
    TEST_ASSERT_GREATER_OR_EQUAL_INT(0, membus_send(&bus, from, id, 1, &b));
}

static void test_every_port_reads_in_send_order_and_not_its_own(void)
{
    membus_init(&bus);
    const int a = membus_attach(&bus, MEMBUS_ALL, 0);
    const int b = membus_attach(&bus, MEMBUS_ALL, 0);
    const int c = membus_attach(&bus, MEMBUS_ALL, 0);
    TEST_ASSERT_EQUAL_INT(0, a);
    TEST_ASSERT_EQUAL_INT(1, b);
    TEST_ASSERT_EQUAL_INT(2, c);
    /* a and b interleave; c hears both in the order sent. */
    const uint16_t ids[] = {0x151, 0x111, 0x080, 0x121, 0x1B1};
    const int from[] = {0, 1, 0, 1, 1};
    for (int i = 0; i < 5; i++) {
        send_byte(from[i], ids[i], (uint8_t)i);
    }
    TEST_ASSERT_EQUAL_size_t(5, membus_pending(&bus, c));
    TEST_ASSERT_EQUAL_size_t(3, membus_pending(&bus, a)); /* b's three */
    TEST_ASSERT_EQUAL_size_t(2, membus_pending(&bus, b)); /* a's two */
    membus_frame_t f;
    for (int i = 0; i < 5; i++) {
        TEST_ASSERT_TRUE(membus_recv(&bus, c, &f));
        TEST_ASSERT_EQUAL_HEX16(ids[i], f.id);
        TEST_ASSERT_EQUAL_UINT8(1, f.dlc);
        TEST_ASSERT_EQUAL_UINT8(i, f.data[0]);
    }
    TEST_ASSERT_FALSE(membus_recv(&bus, c, &f));
    const int of_b[] = {1, 3, 4};
    for (int i = 0; i < 3; i++) {
        TEST_ASSERT_TRUE(membus_recv(&bus, a, &f));
        TEST_ASSERT_EQUAL_HEX16(ids[of_b[i]], f.id);
    }
    TEST_ASSERT_TRUE(membus_recv(&bus, b, &f));
    TEST_ASSERT_EQUAL_HEX16(0x151, f.id);
    TEST_ASSERT_TRUE(membus_recv(&bus, b, &f));
    TEST_ASSERT_EQUAL_HEX16(0x080, f.id);
    TEST_ASSERT_EQUAL_UINT64(5, bus.sent);
}

static void test_filters_pass_only_their_identifiers(void)
{
    membus_init(&bus);
    const int tx = membus_attach(&bus, MEMBUS_ALL, 0);
    const uint16_t want[] = {0x080, 0x1B1, 0x7FF};
    const int rx = membus_attach(&bus, want, 3);
    const int none = membus_attach(&bus, MEMBUS_ALL, 0);
    /* Every identifier once: rx gets exactly its three, in order. */
    for (uint16_t id = 0; id < MEMBUS_ID_SPACE; id++) {
        const uint8_t d[2] = {(uint8_t)(id >> 8), (uint8_t)id};
        const int n = membus_send(&bus, tx, id, 2, d);
        const bool wanted = id == 0x080 || id == 0x1B1 || id == 0x7FF;
        /* rx when wanted, and the catch-all third port always (it passes everything). */
        TEST_ASSERT_EQUAL_INT(wanted ? 2 : 1, n);
        membus_frame_t f;
        while (membus_recv(&bus, none, &f)) {
        }
    }
    TEST_ASSERT_EQUAL_size_t(3, membus_pending(&bus, rx));
    membus_frame_t f;
    for (int i = 0; i < 3; i++) {
        TEST_ASSERT_TRUE(membus_recv(&bus, rx, &f));
        TEST_ASSERT_EQUAL_HEX16(want[i], f.id);
        TEST_ASSERT_EQUAL_UINT8(2, f.dlc);
        TEST_ASSERT_EQUAL_UINT8(want[i] >> 8, f.data[0]);
        TEST_ASSERT_EQUAL_UINT8(want[i] & 0xFF, f.data[1]);
        for (int j = 2; j < 8; j++) {
            TEST_ASSERT_EQUAL_UINT8(0, f.data[j]); /* past the dlc */
        }
    }
    TEST_ASSERT_EQUAL_UINT32(3, bus.port[rx].received);
}

static void test_a_full_queue_refuses_the_frame_and_counts_it(void)
{
    membus_init(&bus);
    const int tx = membus_attach(&bus, MEMBUS_ALL, 0);
    const int slow = membus_attach(&bus, MEMBUS_ALL, 0);
    const int fast = membus_attach(&bus, MEMBUS_ALL, 0);
    membus_frame_t f;
    for (int i = 0; i < MEMBUS_QUEUE_LEN; i++) {
        send_byte(tx, 0x123, (uint8_t)i);
        TEST_ASSERT_TRUE(membus_recv(&bus, fast, &f)); /* fast keeps up */
    }
    const uint8_t extra = 0xEE;
    TEST_ASSERT_EQUAL_INT(-ENOBUFS, membus_send(&bus, tx, 0x124, 1, &extra));
    TEST_ASSERT_EQUAL_UINT32(1, bus.port[slow].overflows);
    TEST_ASSERT_EQUAL_UINT32(0, bus.port[fast].overflows);
    /* fast still got it; slow has its first MEMBUS_QUEUE_LEN frames, unchanged and in order. */
    TEST_ASSERT_TRUE(membus_recv(&bus, fast, &f));
    TEST_ASSERT_EQUAL_HEX16(0x124, f.id);
    TEST_ASSERT_EQUAL_size_t(MEMBUS_QUEUE_LEN, membus_pending(&bus, slow));
    for (int i = 0; i < MEMBUS_QUEUE_LEN; i++) {
        TEST_ASSERT_TRUE(membus_recv(&bus, slow, &f));
        TEST_ASSERT_EQUAL_HEX16(0x123, f.id);
        TEST_ASSERT_EQUAL_UINT8(i, f.data[0]);
    }
    /* Room again: the ring wraps and keeps the order. */
    for (int i = 0; i < 3 * MEMBUS_QUEUE_LEN / 2; i++) {
        send_byte(tx, 0x125, (uint8_t)i);
        TEST_ASSERT_TRUE(membus_recv(&bus, slow, &f));
        TEST_ASSERT_EQUAL_UINT8(i, f.data[0]);
        TEST_ASSERT_TRUE(membus_recv(&bus, fast, &f));
    }
    TEST_ASSERT_EQUAL_UINT32(1, bus.port[slow].overflows);
}

static void test_bad_arguments_are_refused(void)
{
    membus_init(&bus);
    const uint16_t too_big[] = {0x7FF, 0x800};
    TEST_ASSERT_EQUAL_INT(-EINVAL, membus_attach(&bus, too_big, 2));
    TEST_ASSERT_EQUAL_INT(-EINVAL, membus_attach(&bus, NULL, 3));
    for (int i = 0; i < MEMBUS_MAX_PORTS; i++) {
        TEST_ASSERT_EQUAL_INT(i, membus_attach(&bus, MEMBUS_ALL, 0));
    }
    TEST_ASSERT_EQUAL_INT(-ENOSPC, membus_attach(&bus, MEMBUS_ALL, 0));
    const uint8_t d[9] = {0};
    TEST_ASSERT_EQUAL_INT(-EINVAL, membus_send(&bus, 0, 0x800, 1, d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, membus_send(&bus, 0, 0x100, 9, d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, membus_send(&bus, -1, 0x100, 1, d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, membus_send(&bus, MEMBUS_MAX_PORTS, 0x100, 1, d));
    TEST_ASSERT_EQUAL_INT(-EINVAL, membus_send(&bus, 0, 0x100, 1, NULL));
    TEST_ASSERT_EQUAL_UINT64(0, bus.sent);
    /* A frame with no data is fine. */
    TEST_ASSERT_EQUAL_INT(MEMBUS_MAX_PORTS - 1, membus_send(&bus, 0, 0x100, 0, NULL));
    membus_frame_t f;
    TEST_ASSERT_FALSE(membus_recv(&bus, MEMBUS_MAX_PORTS, &f));
    TEST_ASSERT_EQUAL_size_t(0, membus_pending(&bus, -1));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_every_port_reads_in_send_order_and_not_its_own);
    RUN_TEST(test_filters_pass_only_their_identifiers);
    RUN_TEST(test_a_full_queue_refuses_the_frame_and_counts_it);
    RUN_TEST(test_bad_arguments_are_refused);
    return UNITY_END();
}
