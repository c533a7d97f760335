/* Unity tests of the A* path follower (method astar, local/follower.c) and
 * its path radius (hyb_path_radius()): sub-goals r_s apart along a straight
 * row whose cell centres are not exact in binary; a robot slightly off the
 * path drives on, one further off goes back to it first; every point of the
 * follower's path keeps radius + margin from a wall's squares (the distance
 * worked in the test from the wall's rectangle); the start check. */
#include <math.h>
#include <string.h>

#include "owmr_local/hybrid.h"
#include "planner_params.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

static grid_t g;

static hyb_params_t params(hyb_method_t m)
{
    return test_params(m, 0.2, 0.05, 1.5);
}

/* A free 300 x 20 row of 0.1 m cells whose origin (3.7, -1.0) makes the
 * cell centres sums that are not exact in binary (4.75, 4.85, ...). */
static void row_grid(void)
{
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 300, 20, 0.1, 3.7, -1.0));
}

static void test_path_radius(void)
{
    hyb_params_t p = params(HYB_ASTAR);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.2 + 0.05 + 0.05 * sqrt(2.0), hyb_path_radius(&p, 0.1));
    p.method = HYB_HYBRID;
    TEST_ASSERT_EQUAL_DOUBLE(0.2, hyb_path_radius(&p, 0.1));
    p.method = HYB_FAHP;
    TEST_ASSERT_EQUAL_DOUBLE(0.2, hyb_path_radius(&p, 0.1));
}

static void test_subgoals_r_s_apart_on_a_straight_row(void)
{
    row_grid();
    hyb_params_t p = params(HYB_ASTAR);
    /* Start and goal on the row of cell centres y = -0.05, 26 m apart. */
    const double y = -0.05, x0 = 4.75, gx = 30.75;
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, gx, y, &h));
    double x = x0;
    int decisions = 0;
    hyb_next_t nx = HYB_NEXT_OK;
    while (decisions < 100) {
        double sx = NAN, sy = NAN;
        TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, x, y, decisions, NULL, 0, 3.0, &nx, &sx, &sy));
        if (nx == HYB_NEXT_AT_GOAL) {
            break;
        }
        TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, nx);
        TEST_ASSERT_DOUBLE_WITHIN(1e-9, y, sy);
        const double step = sx - x;
        /* r_s of path length (0.1 m steps summed: up to one step more),
         * or the rest to the goal. */
        if (gx - x > p.r_s + 1e-9) {
            TEST_ASSERT_TRUE(step >= p.r_s - 1e-9 && step <= p.r_s + 0.1 + 1e-9);
        } else {
            TEST_ASSERT_DOUBLE_WITHIN(1e-9, gx, sx);
        }
        x = sx; /* an ideal robot lands on it */
        decisions++;
    }
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_AT_GOAL, nx);
    /* 26 m in steps of 1.5 .. 1.6 m: 17 or 18 decisions, not 260. */
    TEST_ASSERT_TRUE(decisions >= 17 && decisions <= 18);
    hyb_destroy(h);
    grid_free(&g);
}

static void test_off_the_path(void)
{
    row_grid();
    hyb_params_t p = params(HYB_ASTAR);
    const double y = -0.05;
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 30.75, y, &h));
    hyb_next_t nx;
    double s1x, s1y, sx, sy;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, 4.75, y, 0.0, NULL, 0, 3.0, &nx, &s1x, &s1y));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, nx);
    /* 0.3 m off the path beside the sub-goal (beyond margin + half
     * diagonal, 0.12 m): back to the path, at the sub-goal, first. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, s1x, y + 0.3, 1.0, NULL, 0, 3.0, &nx, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, nx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, s1x, sx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, y, sy);
    /* Driven near it, 0.05 m short and 0.1 m off (0.112 m, within the
     * 0.12 m): on along the path, r_s further. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK,
                          hyb_next(h, s1x - 0.05, y + 0.1, 2.0, NULL, 0, 3.0, &nx, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, nx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, y, sy);
    TEST_ASSERT_TRUE(sx - s1x >= p.r_s - 1e-9);
    hyb_destroy(h);
    grid_free(&g);
}

/* 60 x 40 cells of 0.1 m at (0, 0) with a wall in column 30 over the
 * first `rows` rows; the follower's parameters with r_s 0.5 m. */
static hyb_params_t wall_grid(int32_t rows)
{
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 60, 40, 0.1, 0.0, 0.0));
    for (int32_t y = 0; y < rows; y++) {
        grid_set(&g, 30, y, true);
    }
    hyb_params_t p = params(HYB_ASTAR);
    p.r_s = 0.5;
    return p;
}

/* Distance from (x, y) to the rectangle [x0, x1] x [y0, y1]. */
static double rect_distance(double x, double y, double x0, double x1, double y0, double y1)
{
    const double dx = fmax(fmax(x0 - x, 0.0), x - x1), dy = fmax(fmax(y0 - y, 0.0), y - y1);
    return hypot(dx, dy);
}

static void test_path_keeps_radius_and_margin_from_a_wall(void)
{
    /* 60 x 40 cells of 0.1 m at (0, 0); a wall in column 30 from row 0 to
     * row 24: the square x 3.0 .. 3.1, y 0 .. 2.5. Start west, goal east,
     * both low: the path goes round the wall's top end. */
    hyb_params_t p = wall_grid(25);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 5.05, 0.55, &h));
    hyb_next_t nx;
    double sx, sy;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, 1.05, 0.55, 0.0, NULL, 0, 3.0, &nx, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, nx);
    const plan_path_t *path = hyb_path(h);
    TEST_ASSERT_NOT_NULL(path);
    const double need = p.robot_radius + p.safety_margin;
    double least = INFINITY;
    for (size_t i = 0; i < path->n; i++) {
        const double d = rect_distance(path->xy[2 * i], path->xy[2 * i + 1], 3.0, 3.1, 0.0, 2.5);
        /* The map border counts as well: the path keeps it too. */
        const double b = fmin(fmin(path->xy[2 * i], 6.0 - path->xy[2 * i]),
                              fmin(path->xy[2 * i + 1], 4.0 - path->xy[2 * i + 1]));
        TEST_ASSERT_TRUE(d >= need - 1e-9);
        TEST_ASSERT_TRUE(b > 0.0);
        least = fmin(least, d);
    }
    /* It hugs the wall's end: within a cell of the clearance it keeps. */
    TEST_ASSERT_TRUE(least <= need + 0.1 + 1e-9);
    hyb_destroy(h);
    grid_free(&g);
}

static void test_start_check(void)
{
    /* The wall of column 30 over the whole height: the square x 3.0 .. 3.1. */
    hyb_params_t p = wall_grid(40);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 1.05, 2.05, &h));
    /* A cell centre 0.3 m from the wall cells' centres (x 3.05): outside
     * the robot radius 0.2 m, within the path radius 0.32 m. A valid
     * start, left on the first decision; 0.1 m is not valid. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_check_start(h, 2.75, 2.05));
    TEST_ASSERT_EQUAL_INT(PLAN_ESTART_BLOCKED, hyb_check_start(h, 2.95, 2.05));
    TEST_ASSERT_EQUAL_INT(PLAN_ESTART_OUTSIDE, hyb_check_start(h, -0.5, 2.05));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_check_start(h, NAN, 2.05));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_check_start(NULL, 1.0, 1.0));
    hyb_next_t nx;
    double sx, sy;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, 2.75, 2.05, 0.0, NULL, 0, 3.0, &nx, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, nx);
    TEST_ASSERT_TRUE(sx < 2.75);
    /* The goal is checked against the robot radius as before: a centre
     * 0.3 m from the wall cells' is a valid goal, 0.2 m (inflation
     * includes the cells exactly at the radius) is not. */
    hyb_planner_t *h2 = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 2.75, 1.05, &h2));
    hyb_destroy(h2);
    TEST_ASSERT_EQUAL_INT(PLAN_EGOAL_BLOCKED, hyb_create(&g, &p, 2.85, 1.05, &h2));
    hyb_destroy(h);
    grid_free(&g);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_path_radius);
    RUN_TEST(test_subgoals_r_s_apart_on_a_straight_row);
    RUN_TEST(test_off_the_path);
    RUN_TEST(test_path_keeps_radius_and_margin_from_a_wall);
    RUN_TEST(test_start_check);
    return UNITY_END();
}
