/* Unity tests of the pairs of joint decisions (owmr_local/pairing.h): two robots whose sensing
 * circles overlap pair, apart they do not; of three in a row the two nearest pair and the third is
 * left alone; equal distances go to the smaller name; an inactive robot pairs with none; every
 * robot of a fleet comes to the same pairs. */
#include <stddef.h>

#include "owmr_local/pairing.h"
#include "unity.h"

void setUp(void) {}

void tearDown(void) {}

static void test_two_overlapping_pair(void)
{
    pair_robot_t r[2] = {{"R1", 0.0, 0.0, 5.0, true}, {"R2", 9.9, 0.0, 5.0, true}};
    TEST_ASSERT_EQUAL_size_t(1, pair_partner(r, 2, 0));
    TEST_ASSERT_EQUAL_size_t(0, pair_partner(r, 2, 1));
    /* Centres 10 m apart: the circles of 5 m touch, they do not overlap. */
    r[1].x = 10.0;
    TEST_ASSERT_EQUAL_size_t(PAIR_NONE, pair_partner(r, 2, 0));
    TEST_ASSERT_EQUAL_size_t(PAIR_NONE, pair_partner(r, 2, 1));
}

static void test_three_in_a_row(void)
{
    /* A at 0, B at 4, C at 7: B's nearest is C (3 m), C's is B, A's is B
     * (not mutual): A decides alone. */
    pair_robot_t r[3] = {
        {"A", 0.0, 0.0, 5.0, true}, {"B", 4.0, 0.0, 5.0, true}, {"C", 7.0, 0.0, 5.0, true}};
    TEST_ASSERT_EQUAL_size_t(1, pair_nearest(r, 3, 0));
    TEST_ASSERT_EQUAL_size_t(PAIR_NONE, pair_partner(r, 3, 0));
    TEST_ASSERT_EQUAL_size_t(2, pair_partner(r, 3, 1));
    TEST_ASSERT_EQUAL_size_t(1, pair_partner(r, 3, 2));
}

static void test_tie_goes_to_the_smaller_name(void)
{
    /* M at the centre, Z and B at 3 m on either side: M pairs with B. The
     * list order must not matter. */
    pair_robot_t r[3] = {
        {"Z", -3.0, 0.0, 5.0, true}, {"M", 0.0, 0.0, 5.0, true}, {"B", 3.0, 0.0, 5.0, true}};
    TEST_ASSERT_EQUAL_size_t(2, pair_partner(r, 3, 1));
    TEST_ASSERT_EQUAL_size_t(1, pair_partner(r, 3, 2));
    TEST_ASSERT_EQUAL_size_t(PAIR_NONE, pair_partner(r, 3, 0));
    pair_robot_t q[3] = {r[2], r[1], r[0]};
    TEST_ASSERT_EQUAL_size_t(0, pair_partner(q, 3, 1));
}

static void test_inactive_robot_pairs_with_none(void)
{
    pair_robot_t r[3] = {
        {"A", 0.0, 0.0, 5.0, true}, {"B", 2.0, 0.0, 5.0, false}, {"C", 6.0, 0.0, 5.0, true}};
    TEST_ASSERT_EQUAL_size_t(PAIR_NONE, pair_partner(r, 3, 1));
    TEST_ASSERT_EQUAL_size_t(2, pair_partner(r, 3, 0)); /* B does not count */
    TEST_ASSERT_EQUAL_size_t(0, pair_partner(r, 3, 2));
    TEST_ASSERT_EQUAL_size_t(PAIR_NONE, pair_partner(NULL, 3, 0));
    TEST_ASSERT_EQUAL_size_t(PAIR_NONE, pair_partner(r, 3, 3));
}

/* Pairs are mutual: if i's partner is j, j's partner is i, for a fleet on a grid. */
static void test_pairs_are_mutual(void)
{
    static const char *names[8] = {"R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8"};
    pair_robot_t r[8];
    for (size_t i = 0; i < 8; i++) {
        r[i] = (pair_robot_t){names[i], (double)(i % 4) * 3.0 + (i == 5 ? 0.5 : 0.0),
                              (double)(i / 4) * 3.0, 2.0, true};
    }
    size_t paired = 0;
    for (size_t i = 0; i < 8; i++) {
        const size_t j = pair_partner(r, 8, i);
        if (j != PAIR_NONE) {
            TEST_ASSERT_EQUAL_size_t(i, pair_partner(r, 8, j));
            paired++;
        }
    }
    TEST_ASSERT_TRUE(paired >= 2 && paired % 2 == 0);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_two_overlapping_pair);
    RUN_TEST(test_three_in_a_row);
    RUN_TEST(test_tie_goes_to_the_smaller_name);
    RUN_TEST(test_inactive_robot_pairs_with_none);
    RUN_TEST(test_pairs_are_mutual);
    return UNITY_END();
}
