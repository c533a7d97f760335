/* Unity tests of owmr-planner's robot share (host_sim/planner/tools/
 * robot_share.h): the frames it sends against the independent packer's
 * vectors (can_protocol/vectors/nodes.json), and the receiver: E2E checks per
 * node, the pose and velocity halves paired by step in either order, the
 * epoch of a latched pair, the goal latched until replaced, frames of nodes
 * it does not listen to (its own among them) left to the caller. */
#include <errno.h>
#include <string.h>

#include "robot_share.h"
#include "unity.h"

void setUp(void) {}

void tearDown(void) {}

/* nodes.json: the bytes of robot 2's and robot 15's share frames. */
static void test_frames_match_the_vectors(void)
{
    static const uint8_t pose2[8] = {0x7F, 0x38, 0xF1, 0xA5, 0x0E, 0x01, 0x04, 0xF1};
    static const uint8_t vel2[7] = {0xDC, 0x05, 0x06, 0xFF, 0x01, 0x03, 0x1D};
    static const uint8_t goal2[8] = {0xFC, 0x80, 0xC0, 0x57, 0x01, 0x07, 0x04, 0x82};
    static const uint8_t pose15[8] = {0x7F, 0x38, 0xF1, 0xA5, 0x0E, 0x01, 0x0B, 0xA9};
    share_tx_t t;
    share_frame_t f[2], g;
    double qx, qy;
    TEST_ASSERT_EQUAL_INT(0, share_tx_init(&t, 2));
    t.pose.counter = 4;
    t.vel.counter = 3;
    t.goal.counter = 4;
    share_tx_state(&t, 79.999, 59.999, 1.5, -0.25, 1, f, &qx, &qy);
    TEST_ASSERT_EQUAL_HEX16(0x252, f[0].id);
    TEST_ASSERT_EQUAL_UINT8(8, f[0].dlc);
    TEST_ASSERT_EQUAL_HEX8_ARRAY(pose2, f[0].data, 8);
    TEST_ASSERT_EQUAL_HEX16(0x262, f[1].id);
    TEST_ASSERT_EQUAL_UINT8(7, f[1].dlc);
    TEST_ASSERT_EQUAL_HEX8_ARRAY(vel2, f[1].data, 7);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 79.999, qx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 59.999, qy);
    share_tx_goal(&t, 33.02, 5.5, 7, &g);
    TEST_ASSERT_EQUAL_HEX16(0x272, g.id);
    TEST_ASSERT_EQUAL_HEX8_ARRAY(goal2, g.data, 8);
    TEST_ASSERT_EQUAL_INT(0, share_tx_init(&t, 15));
    t.pose.counter = 11;
    share_tx_state(&t, 79.999, 59.999, 1.5, -0.25, 1, f, NULL, NULL);
    TEST_ASSERT_EQUAL_HEX16(0x25F, f[0].id);
    TEST_ASSERT_EQUAL_HEX8_ARRAY(pose15, f[0].data, 8);
    TEST_ASSERT_EQUAL_INT(-EINVAL, share_tx_init(&t, 0));
    TEST_ASSERT_EQUAL_INT(-EINVAL, share_tx_init(&t, 16));
}

/* The pose as sent is rounded to the frame's millimetre. */
static void test_sent_pose_is_rounded(void)
{
    share_tx_t t;
    share_frame_t f[2];
    double qx, qy;
    TEST_ASSERT_EQUAL_INT(0, share_tx_init(&t, 3));
    share_tx_state(&t, 1.23449, -7.0006, 0.0, 0.0, 9, f, &qx, &qy);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 1.234, qx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, -7.001, qy);
}

static void test_receiver_pairs_halves_by_step(void)
{
    share_tx_t t;
    share_rx_t r;
    share_frame_t f[2], g;
    TEST_ASSERT_EQUAL_INT(0, share_tx_init(&t, 2));
    TEST_ASSERT_EQUAL_INT(0, share_rx_init(&r, 1));
    TEST_ASSERT_EQUAL_INT(0, share_rx_listen(&r, 2));
    TEST_ASSERT_EQUAL_INT(-EINVAL, share_rx_listen(&r, 1)); /* its own */
    uint16_t ids[8];
    TEST_ASSERT_EQUAL_size_t(3, share_rx_ids(&r, ids, 8));
    TEST_ASSERT_EQUAL_HEX16(0x252, ids[0]);
    TEST_ASSERT_EQUAL_HEX16(0x262, ids[1]);
    TEST_ASSERT_EQUAL_HEX16(0x272, ids[2]);

    share_rx_set_epoch(&r, 41);
    share_tx_state(&t, 10.0, 20.0, 0.5, -0.5, 40, f, NULL, NULL);
    /* The velocity half first: nothing is latched until the pose of the same step. */
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(&r, f[1].id, f[1].data, f[1].dlc, 0));
    TEST_ASSERT_FALSE(r.peer[2].known);
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(&r, f[0].id, f[0].data, f[0].dlc, 0));
    TEST_ASSERT_TRUE(r.peer[2].known);
    TEST_ASSERT_EQUAL_UINT8(40, r.peer[2].step);
    TEST_ASSERT_EQUAL_INT64(41, r.peer[2].epoch);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 10.0, r.peer[2].x);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 20.0, r.peer[2].y);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 0.5, r.peer[2].vx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, -0.5, r.peer[2].vy);
    TEST_ASSERT_FALSE(r.peer[2].have_goal);

    /* A pose of step 41 and a velocity of step 42 do not pair: the state stays. */
    share_frame_t a[2], b[2];
    share_tx_state(&t, 11.0, 21.0, 0.0, 0.0, 41, a, NULL, NULL);
    share_tx_state(&t, 12.0, 22.0, 0.0, 0.0, 42, b, NULL, NULL);
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(&r, a[0].id, a[0].data, a[0].dlc, 0));
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(&r, b[1].id, b[1].data, b[1].dlc, 0));
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 10.0, r.peer[2].x);

    share_tx_goal(&t, 5.0, 6.0, 9, &g);
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(&r, g.id, g.data, g.dlc, 0));
    TEST_ASSERT_TRUE(r.peer[2].have_goal);
    TEST_ASSERT_EQUAL_UINT8(9, r.peer[2].goal_id);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 5.0, r.peer[2].gx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 6.0, r.peer[2].gy);
    TEST_ASSERT_EQUAL_UINT32(0, r.rejected);
}

/* Node 3's share of `step` sent by t and read by r. */
static void share_step(share_tx_t *t, share_rx_t *r, uint8_t step)
{
    share_frame_t f[2];
    share_tx_state(t, 1.0, 2.0, 0.0, 0.0, step, f, NULL, NULL);
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(r, f[0].id, f[0].data, f[0].dlc, 0));
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(r, f[1].id, f[1].data, f[1].dlc, 0));
}

static void test_fresh_share(void)
{
    share_tx_t t;
    share_rx_t r;
    TEST_ASSERT_EQUAL_INT(0, share_tx_init(&t, 3));
    TEST_ASSERT_EQUAL_INT(0, share_rx_init(&r, 1));
    TEST_ASSERT_EQUAL_INT(0, share_rx_listen(&r, 3));
    TEST_ASSERT_FALSE(share_rx_fresh(&r, 3, 0)); /* never heard */
    /* Step 255's share latched at epoch 256: fresh at 256 (255 = 256 - 1
     * modulo 256 as the frame carries it), no longer at 257. */
    share_rx_set_epoch(&r, 256);
    share_step(&t, &r, 255);
    TEST_ASSERT_TRUE(share_rx_fresh(&r, 3, 256));
    TEST_ASSERT_FALSE(share_rx_fresh(&r, 3, 257));
    /* Latched at 257, but of step 1 where step 257 - 1 = 0 (mod 256) was
     * due: not fresh at 257, and at 258 it is an epoch old. */
    share_rx_set_epoch(&r, 257);
    share_step(&t, &r, 1);
    TEST_ASSERT_FALSE(share_rx_fresh(&r, 3, 257));
    TEST_ASSERT_FALSE(share_rx_fresh(&r, 3, 258));
    /* Step 0 at 257: fresh. */
    share_step(&t, &r, 0);
    TEST_ASSERT_TRUE(share_rx_fresh(&r, 3, 257));
    TEST_ASSERT_FALSE(share_rx_fresh(&r, 2, 257)); /* not listened to */
    TEST_ASSERT_FALSE(share_rx_fresh(&r, 0, 257));
    TEST_ASSERT_FALSE(share_rx_fresh(&r, SHARE_NODES, 257));
    TEST_ASSERT_FALSE(share_rx_fresh(NULL, 3, 257));
}

static void test_receiver_refuses_bad_frames(void)
{
    share_tx_t t;
    share_rx_t r;
    share_frame_t f[2];
    TEST_ASSERT_EQUAL_INT(0, share_tx_init(&t, 2));
    TEST_ASSERT_EQUAL_INT(0, share_rx_init(&r, 1));
    TEST_ASSERT_EQUAL_INT(0, share_rx_listen(&r, 2));
    share_tx_state(&t, 1.0, 2.0, 0.0, 0.0, 5, f, NULL, NULL);
    /* A flipped bit: the CRC fails. */
    share_frame_t bad = f[0];
    bad.data[1] ^= 0x10u;
    TEST_ASSERT_EQUAL_INT(-1, share_rx_frame(&r, bad.id, bad.data, bad.dlc, 0));
    /* The wrong length. */
    TEST_ASSERT_EQUAL_INT(-1, share_rx_frame(&r, f[1].id, f[1].data, 6, 0));
    /* The same counter twice: a repeat. */
    TEST_ASSERT_EQUAL_INT(1, share_rx_frame(&r, f[0].id, f[0].data, f[0].dlc, 0));
    TEST_ASSERT_EQUAL_INT(-1, share_rx_frame(&r, f[0].id, f[0].data, f[0].dlc, 0));
    TEST_ASSERT_EQUAL_UINT32(3, r.rejected);
    /* Robot 2's frame with robot 3's identifier fails robot 3's Data ID. */
    TEST_ASSERT_EQUAL_INT(0, share_rx_listen(&r, 3));
    TEST_ASSERT_EQUAL_INT(-1, share_rx_frame(&r, OWMR_ROBOT_SHARE_POSE_ID(3), f[0].data, 8, 0));
    TEST_ASSERT_FALSE(r.peer[3].known);
    /* Frames that are not another robot's share are the caller's. */
    TEST_ASSERT_EQUAL_INT(0, share_rx_frame(&r, OWMR_SYNC_ID, f[0].data, 1, 0));
    TEST_ASSERT_EQUAL_INT(0, share_rx_frame(&r, OWMR_POSE_FB_POS_ID(2), f[0].data, 8, 0));
    TEST_ASSERT_EQUAL_INT(0, share_rx_frame(&r, OWMR_ROBOT_SHARE_POSE_ID(1), f[0].data, 8, 0));
    TEST_ASSERT_EQUAL_INT(0, share_rx_frame(&r, OWMR_ROBOT_SHARE_POSE_ID(4), f[0].data, 8, 0));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_frames_match_the_vectors);
    RUN_TEST(test_sent_pose_is_rounded);
    RUN_TEST(test_receiver_pairs_halves_by_step);
    RUN_TEST(test_receiver_refuses_bad_frames);
    RUN_TEST(test_fresh_share);
    return UNITY_END();
}
