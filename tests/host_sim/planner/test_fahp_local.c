/* Unity tests of the FAHP local planner: candidate geometry (Eq. 21-23), the
 * objectives on constructed situations (Eq. 24-26), the weighted selection
 * (Eq. 19-20) and the known map of the hybrid. Expected
 * values are worked by hand in the comments. */
#include <math.h>
#include <string.h>

#include "owmr_input/scenario.h"
#include "owmr_local/candidates.h"
#include "owmr_local/fahp.h"
#include "owmr_local/hybrid.h"
#include "planner_params.h"
#include "unity.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

void setUp(void) {}
void tearDown(void) {}

static cand_t cs[CAND_MAX];

static void test_candidate_geometry(void)
{
    /* dtheta = 10: N = 180/10 + 1 = 19, from ahead - 90 deg to ahead + 90 deg. */
    size_t n = 0;
    TEST_ASSERT_EQUAL_INT(PLAN_OK,
                          cand_generate(1.0, 2.0, 30.0 * DEG, 1.5, 10.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_size_t(19, n);
    for (size_t i = 0; i < n; i++) {
        double want = (30.0 - 90.0 + 10.0 * (double)i) * DEG;
        TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.0, cand_wrap(cs[i].angle - want));
        TEST_ASSERT_DOUBLE_WITHIN(1e-12, 1.5, hypot(cs[i].x - 1.0, cs[i].y - 2.0));
        TEST_ASSERT_DOUBLE_WITHIN(1e-12, 1.0 + 1.5 * cos(want), cs[i].x);
        TEST_ASSERT_DOUBLE_WITHIN(1e-12, 2.0 + 1.5 * sin(want), cs[i].y);
    }
    /* The middle candidate lies straight ahead. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 1.0 + 1.5 * cos(30.0 * DEG), cs[9].x);
    /* dtheta = 7 does not divide 180: floor(180/7) + 1 = 26, last at +85 deg. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, cand_generate(0.0, 0.0, 0.0, 1.0, 7.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_size_t(26, n);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 85.0 * DEG, cs[25].angle);
    /* The angles wrap to (-pi, pi]: ahead = 180 deg, first at 90 deg, last at -90 deg. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK,
                          cand_generate(0.0, 0.0, 180.0 * DEG, 1.0, 90.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_size_t(3, n);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 90.0 * DEG, cs[0].angle);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 180.0 * DEG, cs[1].angle);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, -90.0 * DEG, cs[2].angle);
    /* dtheta = 0.25 gives the most candidates, CAND_MAX. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, cand_generate(0.0, 0.0, 0.0, 1.0, 0.25, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_size_t(CAND_MAX, n);
}

static void test_candidate_bad_input(void)
{
    size_t n = 99;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, 1.0, 0.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, 1.0, 0.2, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, 1.0, 181.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, 1.0, NAN, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, 0.0, 10.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, -1.0, 10.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(NAN, 0, 0, 1.0, 10.0, cs, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL,
                          cand_generate(0, 0, 0, 1.0, 10.0, cs, 18, &n)); /* needs 19 */
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, 1.0, 10.0, NULL, CAND_MAX, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_generate(0, 0, 0, 1.0, 10.0, cs, CAND_MAX, NULL));
    TEST_ASSERT_EQUAL_size_t(99, n); /* untouched on error */
}

static void test_closeness_and_rotation(void)
{
    /* O1: 3-4-5 triangle. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 5.0, obj_closeness(1.0, 1.0, 4.0, 5.0));
    /* O3: target straight along the travel direction -> 0. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.0, obj_rotation(1.0, 0.0, 5.0, 0.0, 0.0));
    /* Target behind -> pi. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, PI, obj_rotation(1.0, 0.0, -5.0, 0.0, 0.0));
    /* Target at 45 deg left from a candidate, heading 0 -> pi/4. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, PI / 4, obj_rotation(0.0, 0.0, 2.0, 2.0, 0.0));
    /* Wrap-around: heading 179 deg, target direction -179 deg -> 2 deg, not 358. */
    double tx = cos(-179.0 * DEG), ty = sin(-179.0 * DEG);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 2.0 * DEG, obj_rotation(0.0, 0.0, tx, ty, 179.0 * DEG));
    /* A candidate on the target itself needs no rotation. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.0, obj_rotation(2.0, 3.0, 2.0, 3.0, 1.0));
}

static double scan[360];

/* Free rays (range 10) for ray indices in [lo, hi], blocked (range 1) else. */
static void gap(int lo, int hi)
{
    for (int i = 0; i < 360; i++) {
        scan[i] = (i >= lo && i <= hi) ? 10.0 : 1.0;
    }
}

static void test_safety(void)
{
    const double rs = 2.0, free_range = 2.3, m = 0.2;
    /* Nothing seen: SM_max everywhere. */
    for (int i = 0; i < 360; i++) {
        scan[i] = 10.0;
    }
    TEST_ASSERT_EQUAL_DOUBLE(OBJ_SM_MAX, obj_safety(scan, 360, 1.0, rs, free_range, m));
    /* Free gap of rays 10..50 deg; its edges lie half a ray beyond: 9.5 and 50.5 deg. */
    gap(10, 50);
    /* Middle, 30 deg: e = 2 m * 20.5 deg = 0.716 m >= 2m -> SM_max. */
    TEST_ASSERT_EQUAL_DOUBLE(OBJ_SM_MAX, obj_safety(scan, 360, 30.0 * DEG, rs, free_range, m));
    /* 12 deg: e = 2 * 2.5 deg = 0.0873 m <= m -> SM_min. */
    TEST_ASSERT_EQUAL_DOUBLE(OBJ_SM_MIN, obj_safety(scan, 360, 12.0 * DEG, rs, free_range, m));
    /* 15.5 deg: e = 2 * 6 deg = 0.20944 m -> ramp (0.20944 - 0.2) / 0.2 = 0.04720. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-4, 0.04720, obj_safety(scan, 360, 15.5 * DEG, rs, free_range, m));
    /* Mirror image near the other edge, 44.5 deg: the same value (case 4 of Eq. 25, read with
     * theta_max). */
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, obj_safety(scan, 360, 15.5 * DEG, rs, free_range, m),
                              obj_safety(scan, 360, 44.5 * DEG, rs, free_range, m));
    /* 20 deg: e = 2 * 10.5 deg = 0.36652 m -> (0.36652 - 0.2) / 0.2 = 0.8326. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-4, 0.8326, obj_safety(scan, 360, 20.0 * DEG, rs, free_range, m));
    /* A direction inside the blocked part scores SM_min. */
    TEST_ASSERT_EQUAL_DOUBLE(OBJ_SM_MIN, obj_safety(scan, 360, 5.0 * DEG, rs, free_range, m));
    TEST_ASSERT_EQUAL_DOUBLE(OBJ_SM_MIN, obj_safety(scan, 360, -90.0 * DEG, rs, free_range, m));
    /* A gap across ray 0 (350..10 deg): 0 deg is 10.5 deg from both edges. */
    for (int i = 0; i < 360; i++) {
        scan[i] = (i >= 350 || i <= 10) ? 10.0 : 1.0;
    }
    TEST_ASSERT_DOUBLE_WITHIN(1e-4, 0.8326, obj_safety(scan, 360, 0.0, rs, free_range, m));
    /* A return farther than free_range is no obstacle for the candidate. */
    gap(10, 50);
    scan[30] = 2.31;
    TEST_ASSERT_EQUAL_DOUBLE(OBJ_SM_MAX, obj_safety(scan, 360, 30.0 * DEG, rs, free_range, m));
    scan[30] = 2.2; /* nearer than r_s + radius: the direction is blocked */
    TEST_ASSERT_EQUAL_DOUBLE(OBJ_SM_MIN, obj_safety(scan, 360, 30.0 * DEG, rs, free_range, m));
}

static void set_raw(cand_t *c, double o1, double o2, double o3, bool blocked)
{
    memset(c, 0, sizeof(*c));
    c->raw[0] = o1;
    c->raw[1] = o2;
    c->raw[2] = o3;
    c->blocked = blocked;
}

static void test_selection(void)
{
    cand_t c[4];
    set_raw(&c[0], 1.0, 0.0, 0.5, false);
    set_raw(&c[1], 3.0, 1.0, 0.0, false);
    set_raw(&c[2], 2.0, 0.5, 1.0, false);
    set_raw(&c[3], 0.0, 1.0, 0.0, true); /* best in everything, but blocked */
    const double w1[3] = {1, 0, 0}, w2[3] = {0, 1, 0}, w3[3] = {0, 0, 1};
    size_t best = 99;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, cand_select(c, 4, w1, &best));
    TEST_ASSERT_EQUAL_size_t(0, best); /* smallest O1 among the free */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, cand_select(c, 4, w2, &best));
    TEST_ASSERT_EQUAL_size_t(1, best); /* largest O2 */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, cand_select(c, 4, w3, &best));
    TEST_ASSERT_EQUAL_size_t(1, best); /* smallest O3 */
    TEST_ASSERT_EQUAL_DOUBLE(-1.0, c[3].total);
    /* Normalised scores, weights (0.5, 0.3, 0.2):
     * O1 (smaller better, 1..3): 1, 0, 0.5;  O2 (larger better, 0..1): 0, 1, 0.5;
     * O3 (smaller better, 0..1): 0.5, 1, 0.
     * totals: 0.5 + 0 + 0.1 = 0.6;  0 + 0.3 + 0.2 = 0.5;  0.25 + 0.15 + 0 = 0.4. */
    const double w[3] = {0.5, 0.3, 0.2};
    TEST_ASSERT_EQUAL_INT(PLAN_OK, cand_select(c, 4, w, &best));
    TEST_ASSERT_EQUAL_size_t(0, best);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.5, c[2].score[0]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.5, c[0].score[2]);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.6, c[0].total);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.5, c[1].total);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.4, c[2].total);
    /* Equal raw values score 1 and the first candidate wins the tie. */
    set_raw(&c[0], 1.0, 0.5, 0.5, true);
    set_raw(&c[1], 1.0, 0.5, 0.5, false);
    set_raw(&c[2], 1.0, 0.5, 0.5, false);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, cand_select(c, 3, w, &best));
    TEST_ASSERT_EQUAL_size_t(1, best);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 1.0, c[2].total);
    /* Every candidate blocked: stop, and the index is left alone. */
    for (int i = 0; i < 4; i++) {
        c[i].blocked = true;
    }
    best = 99;
    TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, cand_select(c, 4, w, &best));
    TEST_ASSERT_EQUAL_size_t(99, best);
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_select(c, 0, w, &best));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, cand_select(c, 4, w, NULL));
    TEST_ASSERT_EQUAL_STRING("every candidate is blocked", plan_strerror(PLAN_EBLOCKED));
}

/* A 40 x 40 grid of 0.1 m at origin (-1, -1) with a wall in column 30. */
static grid_t g;

static void wall_grid(void)
{
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 40, 40, 0.1, -1.0, -1.0));
    for (int32_t y = 0; y < 40; y++) {
        grid_set(&g, 30, y, true);
    }
}

static hyb_params_t params(hyb_method_t m)
{
    return test_params(m, 0.2, 0.05, 0.5);
}

static void test_known_map(void)
{
    wall_grid();
    hyb_params_t p = params(HYB_HYBRID);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 1.5, 1.5, &h));
    TEST_ASSERT_NOT_NULL(h);
    grid_cell_t c;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_world_to_cell(&g, 1.05, 0.05, &c));
    TEST_ASSERT_FALSE(grid_blocked(hyb_known(h), c.x, c.y));
    /* An obstacle seen 1 m east: a scan whose ray 0 returns at 1.0 m. */
    double r[360];
    for (int i = 0; i < 360; i++) {
        r[i] = 3.0;
    }
    r[0] = 1.0;
    TEST_ASSERT_EQUAL_size_t(1, hyb_observe(h, 0.05, 0.05, r, 360, 3.0));
    /* The returned cell, and cells within the robot radius of it, are now blocked. */
    TEST_ASSERT_TRUE(grid_blocked(hyb_known(h), c.x, c.y));
    TEST_ASSERT_TRUE(grid_blocked(hyb_known(h), c.x, c.y + 2));
    TEST_ASSERT_FALSE(grid_blocked(hyb_known(h), c.x, c.y + 3));
    /* The same scan again changes nothing. */
    TEST_ASSERT_EQUAL_size_t(0, hyb_observe(h, 0.05, 0.05, r, 360, 3.0));
    /* The move east through it is not clear; the move north is. */
    TEST_ASSERT_FALSE(hyb_move_clear(h, 0.05, 0.05, 1.5, 0.05, r, 360, 3.0));
    TEST_ASSERT_TRUE(hyb_move_clear(h, 0.05, 0.05, 0.05, 0.5, r, 360, 3.0));
    /* Later the ray passes through: the obstacle has gone and is cleared. */
    r[0] = 3.0;
    TEST_ASSERT_EQUAL_size_t(1, hyb_observe(h, 0.05, 0.05, r, 360, 3.0));
    TEST_ASSERT_FALSE(grid_blocked(hyb_known(h), c.x, c.y));
    /* Static cells are never cleared: the wall at column 30 stays. */
    TEST_ASSERT_TRUE(grid_blocked(hyb_known(h), 30, c.y));
    hyb_destroy(h);
    grid_free(&g);
}

static void test_move_clear_rules(void)
{
    wall_grid();
    hyb_params_t p = params(HYB_FAHP);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 0.0, 0.0, &h));
    TEST_ASSERT_NOT_NULL(h);
    /* The static wall at x = 2.0: a move ending 0.2 m before it passes within
     * radius + margin = 0.25 -> blocked; ending 0.3 m before -> clear. */
    TEST_ASSERT_FALSE(hyb_move_clear(h, 1.0, 0.0, 1.8, 0.0, NULL, 0, 3.0));
    TEST_ASSERT_TRUE(hyb_move_clear(h, 1.0, 0.0, 1.7, 0.0, NULL, 0, 3.0));
    /* Ending outside the map. */
    TEST_ASSERT_FALSE(hyb_move_clear(h, 0.0, 0.0, -1.5, 0.0, NULL, 0, 3.0));
    /* A LiDAR return 0.1 m east of the robot (closer than 0.25): moving
     * away is allowed, moving along it (closer) is not. */
    double r[360];
    for (int i = 0; i < 360; i++) {
        r[i] = 3.0;
    }
    r[0] = 0.1;
    TEST_ASSERT_TRUE(hyb_move_clear(h, 0.0, 0.0, -0.5, 0.0, r, 360, 3.0));
    TEST_ASSERT_FALSE(hyb_move_clear(h, 0.0, 0.0, 0.5, 0.0, r, 360, 3.0));
    TEST_ASSERT_FALSE(hyb_move_clear(h, 0.0, 0.0, 0.1, 0.4, r, 360, 3.0));
    hyb_destroy(h);
    grid_free(&g);
}

static void test_all_candidates_blocked_stops(void)
{
    /* Robot at (0, 0) inside a ring of radius 0.35 at t = 0: no move keeps
     * 0.25 m from every return, so FAHP stops and says so. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 40, 40, 0.1, -2.0, -2.0));
    /* The scan of 12 discs of radius 0.12 centred 0.35 from the robot, every
     * 30 deg: ray a meets disc k where |a - 30k deg| <= asin(0.12 / 0.35),
     * at 0.35 cos(da) - sqrt(0.12^2 - (0.35 sin(da))^2); else nothing within
     * 1 m. */
    double r[720];
    for (int i = 0; i < 720; i++) {
        double a = 2.0 * PI * i / 720.0;
        r[i] = 1.0;
        for (int k = 0; k < 12; k++) {
            double da = fabs(remainder(a - 2.0 * PI * k / 12.0, 2.0 * PI));
            double s = 0.35 * sin(da), q = 0.12 * 0.12 - s * s;
            if (da < PI / 2.0 && q >= 0.0) {
                r[i] = fmin(r[i], 0.35 * cos(da) - sqrt(q));
            }
        }
    }
    for (hyb_method_t m = HYB_HYBRID; m <= HYB_FAHP; m++) {
        hyb_params_t p = params(m);
        hyb_planner_t *h = NULL;
        TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 1.5, 1.5, &h));
        hyb_observe(h, 0.0, 0.0, r, 720, 1.0);
        double sx = 99, sy = 99;
        hyb_next_t nx = HYB_NEXT_OK;
        /* Stopping is a decision of a call that worked: PLAN_OK. */
        TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, 0.0, 0.0, 0.0, r, 720, 1.0, &nx, &sx, &sy));
        /* The hybrid's A* finds the ring closed on the known map: no path.
         * FAHP alone finds every candidate blocked. Neither moves. */
        TEST_ASSERT_EQUAL_INT(m == HYB_FAHP ? HYB_NEXT_BLOCKED : HYB_NEXT_NOPATH, nx);
        TEST_ASSERT_EQUAL_DOUBLE(99, sx);
        hyb_destroy(h);
    }
    grid_free(&g);
}

static void test_create_errors(void)
{
    wall_grid();
    hyb_params_t p = params(HYB_HYBRID);
    hyb_planner_t *h = (hyb_planner_t *)&g; /* anything but NULL: an error sets it NULL */
    TEST_ASSERT_EQUAL_INT(PLAN_EGOAL_OUTSIDE, hyb_create(&g, &p, 10.0, 0.0, &h));
    TEST_ASSERT_NULL(h);
    /* in the wall, then within the robot radius of it */
    TEST_ASSERT_EQUAL_INT(PLAN_EGOAL_BLOCKED, hyb_create(&g, &p, 2.05, 0.0, &h));
    TEST_ASSERT_NULL(h);
    TEST_ASSERT_EQUAL_INT(PLAN_EGOAL_BLOCKED, hyb_create(&g, &p, 1.9, 0.0, &h));
    hyb_params_t bad = p;
    bad.scale = 0;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_create(&g, &bad, 0.0, 0.0, &h));
    bad = p;
    bad.r_s = 0.0;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_create(&g, &bad, 0.0, 0.0, &h));
    bad = p;
    bad.r_s = 0.05; /* smaller than the 0.1 m cells */
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_create(&g, &bad, 0.0, 0.0, &h));
    bad = p;
    bad.weights[0] = bad.weights[1] = bad.weights[2] = 0.0;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_create(&g, &bad, 0.0, 0.0, &h));
    bad = p;
    bad.dtheta_deg = NAN;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_create(&g, &bad, 0.0, 0.0, &h));
    TEST_ASSERT_NULL(h);
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_create(NULL, &p, 0.0, 0.0, &h));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_create(&g, &p, 0.0, 0.0, NULL));
    grid_free(&g);
}

static void test_next_status_and_decisions(void)
{
    wall_grid();
    hyb_params_t p = params(HYB_HYBRID);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 1.5, 1.5, &h));
    hyb_next_t nx = HYB_NEXT_NOPATH;
    double sx = 99, sy = 99;
    /* At the goal: a decision, PLAN_OK. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, 1.5, 1.5, 0.0, NULL, 0, 3.0, &nx, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_AT_GOAL, nx);
    /* On the way: a sub-goal r_s away. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, 0.0, 0.0, 0.0, NULL, 0, 3.0, &nx, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, nx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, p.r_s, hypot(sx, sy));
    /* Bad arguments are a status, and the decision then stops the robot. */
    nx = HYB_NEXT_OK;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_next(h, NAN, 0.0, 0.0, NULL, 0, 3.0, &nx, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_BLOCKED, nx);
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_next(h, 0.0, 0.0, 0.0, NULL, 0, 3.0, NULL, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_next(NULL, 0.0, 0.0, 0.0, NULL, 0, 3.0, &nx, &sx, &sy));
    hyb_destroy(h);
    grid_free(&g);
}

static void test_weight_statuses(void)
{
    double ri = -1.0;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, ahp_random_index(3, &ri));
    TEST_ASSERT_EQUAL_DOUBLE(0.58, ri);
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, ahp_random_index(0, &ri));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, ahp_random_index(11, &ri));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, ahp_random_index(3, NULL));
    TEST_ASSERT_EQUAL_DOUBLE(0.58, ri); /* untouched on error */
    fahp_params_t p;
    fahp_params_default(&p);
    fahp_result_t r;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, fahp_weights(&p, &r));
    /* b far from a*c: CR above 0.1, refused with the CR filled in. */
    p.b = 9.0;
    p.c = 0.5;
    TEST_ASSERT_EQUAL_INT(PLAN_EINCONSISTENT, fahp_weights(&p, &r));
    TEST_ASSERT_TRUE(r.ahp.cr > AHP_CR_MAX);
    char msg[PLAN_DETAIL_LEN];
    fahp_explain(PLAN_EINCONSISTENT, &p, &r, msg, sizeof(msg));
    TEST_ASSERT_NOT_NULL(strstr(msg, "CR = "));
    /* d as large as a judgement: no reciprocal of the lower bound. */
    fahp_params_default(&p);
    p.d = 2.0;
    TEST_ASSERT_EQUAL_INT(PLAN_ESPREAD, fahp_weights(&p, &r));
    fahp_params_default(&p);
    p.a = -1.0;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, fahp_weights(&p, &r));
    fahp_method_t m = FAHP_CHANG;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, fahp_method_parse("buckley", &m));
    TEST_ASSERT_EQUAL_INT(FAHP_BUCKLEY, m);
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, fahp_method_parse("saaty", &m));
    hyb_method_t hm;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_method_parse("bug2", &hm));
    hyb_search_t hs;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_search_parse("jps", &hs));
    TEST_ASSERT_EQUAL_INT(HYB_SEARCH_JPS, hs);
}

static void test_scenario_statuses(void)
{
    scenario_t s;
    char detail[PLAN_DETAIL_LEN] = "";
    TEST_ASSERT_EQUAL_INT(PLAN_ESCENARIO, scenario_load("no/such/scenario.yaml", &s, detail));
    TEST_ASSERT_NOT_NULL(strstr(detail, "no/such/scenario.yaml: cannot open scenario"));
    TEST_ASSERT_EQUAL_INT(PLAN_ESCENARIO, scenario_load("no/such/scenario.yaml", &s, NULL));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, scenario_load(NULL, &s, detail));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_candidate_geometry);
    RUN_TEST(test_candidate_bad_input);
    RUN_TEST(test_closeness_and_rotation);
    RUN_TEST(test_safety);
    RUN_TEST(test_selection);
    RUN_TEST(test_known_map);
    RUN_TEST(test_move_clear_rules);
    RUN_TEST(test_all_candidates_blocked_stops);
    RUN_TEST(test_create_errors);
    RUN_TEST(test_next_status_and_decisions);
    RUN_TEST(test_weight_statuses);
    RUN_TEST(test_scenario_statuses);
    return UNITY_END();
}
