/* Unity tests of several robots (cooperate.h): the joint choice of two
 * robots against a brute force written here, its symmetry, tie rule and
 * fallback, a head-on meeting that must not deadlock; the other robots'
 * states blocking moves, with exact geometry worked in the comments; the
 * split decision (hyb_offer + hyb_commit) against hyb_next. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "owmr_local/cooperate.h"
#include "planner_params.h"
#include "unity.h"

#define PI 3.14159265358979323846

void setUp(void) {}
void tearDown(void) {}

static coop_offer_t oa, ob, oc, od;
static grid_t g;

/* A deterministic generator (Numerical Recipes' LCG), uniform in [0, 1). */
static uint32_t rng_state = 12345u;
static double rnd(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return (double)(rng_state >> 8) / 16777216.0;
}

static void offer_init(coop_offer_t *o, const char *name, double x, double y, double radius)
{
    memset(o, 0, sizeof(*o));
    snprintf(o->name, sizeof(o->name), "%s", name);
    o->x = x;
    o->y = y;
    o->radius = radius;
    o->sense_radius = 5.0;
    o->what = HYB_NEXT_OK;
}

static void offer_add(coop_offer_t *o, double x, double y, double gain, bool blocked)
{
    o->c[o->n++] = (coop_candidate_t){x, y, gain, blocked};
}

/* The least distance of the two robots moving in step, by the quadratic
 * |d0 + s (d1 - d0)|^2 minimised over s in [0, 1] (written apart from the
 * planner's point-to-segment distance). */
static double brute_swept(double ax0, double ay0, double ax1, double ay1, double bx0, double by0,
                          double bx1, double by1)
{
    double px = ax0 - bx0, py = ay0 - by0;
    double qx = (ax1 - bx1) - px, qy = (ay1 - by1) - py;
    double qq = qx * qx + qy * qy;
    double s = qq > 0.0 ? -(px * qx + py * qy) / qq : 0.0;
    s = fmax(0.0, fmin(1.0, s));
    return sqrt((px + s * qx) * (px + s * qx) + (py + s * qy) * (py + s * qy));
}

static bool brute_apart(const coop_offer_t *a, size_t i, const coop_offer_t *b, size_t j,
                        double margin)
{
    double need = a->radius + b->radius + margin;
    double d0 = sqrt((a->x - b->x) * (a->x - b->x) + (a->y - b->y) * (a->y - b->y));
    double ax = i == COOP_WAIT ? a->x : a->c[i].x, ay = i == COOP_WAIT ? a->y : a->c[i].y;
    double bx = j == COOP_WAIT ? b->x : b->c[j].x, by = j == COOP_WAIT ? b->y : b->c[j].y;
    return brute_swept(a->x, a->y, ax, ay, b->x, b->y, bx, by) >= fmin(need, d0) - 1e-9;
}

/* The best feasible summed gain by brute force; -INFINITY when none. The
 * pairs reaching it: the first with the first-named robot's index lowest. */
static double brute_best(const coop_offer_t *a, const coop_offer_t *b, double margin, size_t *ia,
                         size_t *ib)
{
    double best = -INFINITY;
    bool a_first = strcmp(a->name, b->name) <= 0;
    for (size_t i = 0; i < a->n; i++) {
        for (size_t j = 0; j < b->n; j++) {
            if (a->c[i].blocked || b->c[j].blocked || !brute_apart(a, i, b, j, margin)) {
                continue;
            }
            double sum = a->c[i].gain + b->c[j].gain;
            bool earlier =
                a_first ? (i < *ia || (i == *ia && j < *ib)) : (j < *ib || (j == *ib && i < *ia));
            if (sum > best || (sum == best && earlier)) {
                best = sum;
                *ia = i;
                *ib = j;
            }
        }
    }
    return best;
}

/* Two robots (radii 1) 2.5 to 6.5 m apart, n candidates each at random
 * within 3 m, some blocked; the gains rounded to 1/8 so that ties happen. */
static void random_pair(size_t n)
{
    double d = 2.5 + 4.0 * rnd();
    offer_init(&oa, "R1", 0.0, 0.0, 1.0);
    offer_init(&ob, "R2", d, 0.0, 1.0);
    for (size_t i = 0; i < n; i++) {
        double t = 2.0 * PI * rnd(), r = 3.0 * rnd();
        offer_add(&oa, r * cos(t), r * sin(t), floor(8.0 * rnd()) / 8.0, rnd() < 0.3);
        t = 2.0 * PI * rnd();
        r = 3.0 * rnd();
        offer_add(&ob, d + r * cos(t), r * sin(t), floor(8.0 * rnd()) / 8.0, rnd() < 0.3);
    }
}

static void test_overlap_and_swept(void)
{
    /* Sensing circles 5 + 5: overlapping below 10 m, symmetric. */
    TEST_ASSERT_TRUE(coop_overlap(0.0, 0.0, 5.0, 9.99, 0.0, 5.0));
    TEST_ASSERT_TRUE(coop_overlap(9.99, 0.0, 5.0, 0.0, 0.0, 5.0));
    TEST_ASSERT_FALSE(coop_overlap(0.0, 0.0, 5.0, 6.0, 8.0, 5.0)); /* exactly 10 */
    TEST_ASSERT_FALSE(coop_overlap(0.0, 0.0, 2.0, 0.0, 9.0, 5.0));
    /* Head-on 10 m apart, 4 m each: 2 m at the end. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 2.0, coop_swept_distance(0, 0, 4, 0, 10, 0, 6, 0));
    /* Crossing: both at (1, 1) halfway. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 0.0, coop_swept_distance(0, 0, 2, 2, 2, 0, 0, 2));
    /* Passing 3 m apart: a (0,0)->(4,0), b (4,3)->(0,3); a - b goes from
     * (-4,-3) to (4,-3), nearest (0,-3) halfway. */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 3.0, coop_swept_distance(0, 0, 4, 0, 4, 3, 0, 3));
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 3.0, coop_swept_distance(4, 3, 0, 3, 0, 0, 4, 0));
    /* One standing: the point-to-segment distance, 5 from (0,0)->(8,0) to (4,5). */
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 5.0, coop_swept_distance(0, 0, 8, 0, 4, 5, 4, 5));
}

static void test_choose_brute_force_and_symmetry(void)
{
    const double margin = 0.5;
    int fallbacks = 0;
    for (int trial = 0; trial < 200; trial++) {
        random_pair(1 + (size_t)(rnd() * 12.0));
        size_t bi = COOP_WAIT, bj = COOP_WAIT, ia, ib, ja, jb;
        double best = brute_best(&oa, &ob, margin, &bi, &bj);
        int st = coop_choose(&oa, &ob, margin, &ia, &ib);
        /* Swapped arguments: the same pair, swapped. */
        int st2 = coop_choose(&ob, &oa, margin, &jb, &ja);
        TEST_ASSERT_EQUAL_INT(st, st2);
        TEST_ASSERT_EQUAL_size_t(ia, ja);
        TEST_ASSERT_EQUAL_size_t(ib, jb);
        if (best == -INFINITY) {
            /* No pair: one robot waits; both only when neither could
             * move alone even without the margin; the mover keeps away
             * from the one waiting (with the margin when it can). */
            TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, st);
            bool a_can = false, b_can = false;
            for (size_t i = 0; i < oa.n; i++) {
                a_can = a_can || (!oa.c[i].blocked && brute_apart(&oa, i, &ob, COOP_WAIT, 0.0));
            }
            for (size_t j = 0; j < ob.n; j++) {
                b_can = b_can || (!ob.c[j].blocked && brute_apart(&oa, COOP_WAIT, &ob, j, 0.0));
            }
            TEST_ASSERT_TRUE(ia == COOP_WAIT || ib == COOP_WAIT);
            TEST_ASSERT_EQUAL(!(a_can || b_can), ia == COOP_WAIT && ib == COOP_WAIT);
            TEST_ASSERT_TRUE(ia == COOP_WAIT || brute_apart(&oa, ia, &ob, COOP_WAIT, 0.0));
            TEST_ASSERT_TRUE(ib == COOP_WAIT || brute_apart(&oa, COOP_WAIT, &ob, ib, 0.0));
            fallbacks++;
            continue;
        }
        TEST_ASSERT_EQUAL_INT(PLAN_OK, st);
        /* The best summed gain, by the tie rule (R1 first), feasible:
         * separation at least 1 + 1 + 0.5 at the end (they start 6 apart). */
        TEST_ASSERT_EQUAL_DOUBLE(best, oa.c[ia].gain + ob.c[ib].gain);
        TEST_ASSERT_EQUAL_size_t(bi, ia);
        TEST_ASSERT_EQUAL_size_t(bj, ib);
        TEST_ASSERT_FALSE(oa.c[ia].blocked || ob.c[ib].blocked);
        double d0 = hypot(oa.x - ob.x, oa.y - ob.y);
        TEST_ASSERT_TRUE(hypot(oa.c[ia].x - ob.c[ib].x, oa.c[ia].y - ob.c[ib].y) >=
                         fmin(2.5, d0) - 1e-9);
        /* Renamed so that R2's robot comes first: the brute force by the
         * new order agrees too. */
        snprintf(oa.name, sizeof(oa.name), "S");
        size_t ci = COOP_WAIT, cj = COOP_WAIT;
        TEST_ASSERT_EQUAL_DOUBLE(best, brute_best(&oa, &ob, margin, &ci, &cj));
        TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oa, &ob, margin, &ia, &ib));
        TEST_ASSERT_EQUAL_size_t(ci, ia);
        TEST_ASSERT_EQUAL_size_t(cj, ib);
    }
    printf("random pairs without a feasible pair: %d of 200\n", fallbacks);
}

static void test_tie_rule(void)
{
    /* Radii 1, margin 0: need 2. a at (0,0) with a0 (3,0), a1 (-3,0); b at
     * (0,6) with b0 (3,1), b1 (-3,1), all gains 0.5. a0-b0 and a1-b1 end
     * 1 m apart (infeasible); a0-b1: a - b goes from (0,-6) to (6,-1), nearest
     * the origin at s = 30/61, 4.6 m (feasible); a1-b0 likewise. Two pairs
     * sum 1.0: the first-named robot's lower index wins. */
    offer_init(&oa, "R1", 0.0, 0.0, 1.0);
    offer_add(&oa, 3.0, 0.0, 0.5, false);
    offer_add(&oa, -3.0, 0.0, 0.5, false);
    offer_init(&ob, "R2", 0.0, 6.0, 1.0);
    offer_add(&ob, 3.0, 1.0, 0.5, false);
    offer_add(&ob, -3.0, 1.0, 0.5, false);
    size_t ia, ib;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(0, ia); /* R1's index 0 */
    TEST_ASSERT_EQUAL_size_t(1, ib);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&ob, &oa, 0.0, &ib, &ia));
    TEST_ASSERT_EQUAL_size_t(0, ia);
    TEST_ASSERT_EQUAL_size_t(1, ib);
    /* b named first ("A"): its index 0 wins, so a takes 1. */
    snprintf(ob.name, sizeof(ob.name), "A");
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(1, ia);
    TEST_ASSERT_EQUAL_size_t(0, ib);
    /* A larger sum beats the tie rule: b1's gain 0.6 makes (0, 1) best. */
    ob.c[1].gain = 0.6;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(0, ia);
    TEST_ASSERT_EQUAL_size_t(1, ib);
    /* Equal names: the position decides the order, (0, 0) before (0, 6),
     * so a (at the origin) is first again. */
    snprintf(ob.name, sizeof(ob.name), "R1");
    ob.c[1].gain = 0.5;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&ob, &oa, 0.0, &ib, &ia));
    TEST_ASSERT_EQUAL_size_t(0, ia);
    TEST_ASSERT_EQUAL_size_t(1, ib);
}

static void test_fallback(void)
{
    /* Radii 1, margin 0, need 2. a at (0,0), b at (3,0); each has one
     * candidate, both at (0,-3): the pair ends at one point (infeasible).
     * Alone: a to (0,-3) stays 3 m from b standing at (3,0); b's move
     * (3,0)->(0,-3) passes 3/sqrt(2) = 2.12 m from a standing: both could
     * move alone. Equal waits: the larger name (R2) waits. */
    offer_init(&oa, "R1", 0.0, 0.0, 1.0);
    offer_add(&oa, 0.0, -3.0, 0.9, false);
    offer_init(&ob, "R2", 3.0, 0.0, 1.0);
    offer_add(&ob, 0.0, -3.0, 0.9, false);
    size_t ia, ib;
    TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(0, ia);
    TEST_ASSERT_EQUAL_size_t(COOP_WAIT, ib);
    /* The waits as hyb_commit() counts them: whoever waited moves next, so
     * the robots take turns (R2, R1, R2, ...) and neither starves; the
     * swapped call agrees every time. */
    for (int k = 0; k < 6; k++) {
        size_t ja, jb;
        TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, coop_choose(&oa, &ob, 0.0, &ia, &ib));
        TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, coop_choose(&ob, &oa, 0.0, &jb, &ja));
        TEST_ASSERT_EQUAL_size_t(ia, ja);
        TEST_ASSERT_EQUAL_size_t(ib, jb);
        TEST_ASSERT_TRUE((ia == COOP_WAIT) != (ib == COOP_WAIT)); /* exactly one waits */
        TEST_ASSERT_EQUAL_size_t(COOP_WAIT, k % 2 == 0 ? ib : ia);
        oa.waited = ia == COOP_WAIT ? oa.waited + 1 : 0;
        ob.waited = ib == COOP_WAIT ? ob.waited + 1 : 0;
    }
    /* b has waited more: b moves, a waits. */
    oa.waited = 0;
    ob.waited = 3;
    TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(COOP_WAIT, ia);
    TEST_ASSERT_EQUAL_size_t(0, ib);
    /* The mover cannot move alone: the roles swap. b's candidate (0, -1.2)
     * ends 1.2 m from a standing, and 1.8 m from a's (0, -3) (no pair); a
     * to (0, -3) alone keeps 3 m from b. */
    ob.c[0] = (coop_candidate_t){0.0, -1.2, 0.9, false};
    TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(0, ia);
    TEST_ASSERT_EQUAL_size_t(COOP_WAIT, ib);
    /* Neither can: a's candidate (2.5, 0) ends 0.5 m from b standing, and
     * passes 0.64 m from b's move (a - b from (-3, 0) to (2.5, 1.2)). Both
     * wait. */
    oa.c[0] = (coop_candidate_t){2.5, 0.0, 0.9, false};
    TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(COOP_WAIT, ia);
    TEST_ASSERT_EQUAL_size_t(COOP_WAIT, ib);
    /* The margin given up as a last resort. Radii 1, margin 1: need 3; b
     * at (2.5, 0) is already closer, so no move may bring them closer than
     * 2.5. a to (0.4, -0.5) ends 2.16 m from b standing, b to (2.1, -0.5)
     * 2.16 m from a, the pair 1.7 m apart: nothing keeps 2.5; without the
     * margin, a's move keeps the discs apart (2.16 >= 2) and a (R1, equal
     * waits) moves. */
    offer_init(&oc, "R1", 0.0, 0.0, 1.0);
    offer_add(&oc, 0.4, -0.5, 0.9, false);
    offer_init(&od, "R2", 2.5, 0.0, 1.0);
    offer_add(&od, 2.1, -0.5, 0.9, false);
    TEST_ASSERT_EQUAL_INT(PLAN_EBLOCKED, coop_choose(&oc, &od, 1.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(0, ia);
    TEST_ASSERT_EQUAL_size_t(COOP_WAIT, ib);
    /* An offer without candidates (at its goal) stays; the other takes its
     * best candidate that keeps away from it: (0,-3) of gain 0.2, not
     * (2.5, 0) of gain 0.9. PLAN_OK: nothing had to give way. */
    oa.c[1] = (coop_candidate_t){0.0, -3.0, 0.2, false};
    oa.n = 2;
    ob.what = HYB_NEXT_AT_GOAL;
    ob.n = 0;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_size_t(1, ia);
    TEST_ASSERT_EQUAL_size_t(COOP_WAIT, ib);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&ob, &oa, 0.0, &ib, &ia));
    TEST_ASSERT_EQUAL_size_t(1, ia);
    /* Bad input. */
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, coop_choose(NULL, &ob, 0.0, &ia, &ib));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, coop_choose(&oa, &ob, -1.0, &ia, &ib));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, coop_choose(&oa, &ob, NAN, &ia, &ib));
    oa.n = COOP_MAX_CANDIDATES + 1;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, coop_choose(&oa, &ob, 0.0, &ia, &ib));
}

/* The candidates of a robot at (x, y) heading to `ahead`: a half-circle of
 * radius r_s in 5 degree steps, gain cos(offset) (straight ahead best). */
static void half_circle(coop_offer_t *o, double ahead, double r_s)
{
    o->n = 0;
    for (int k = 0; k <= 36; k++) {
        double off = (-90.0 + 5.0 * k) * PI / 180.0;
        offer_add(o, o->x + r_s * cos(ahead + off), o->y + r_s * sin(ahead + off), cos(off), false);
    }
}

static void test_head_on_does_not_deadlock(void)
{
    /* Valet-sized robots (radius 2.7, margin 0.3, r_s 5) facing each other
     * 12 m apart on the x axis, mirrored candidates: the pair must sidestep
     * to opposite sides on the first decision and pass each other, every
     * step keeping 5.7 m, and reach the other's start within 10 steps. */
    offer_init(&oc, "R1", 0.0, 0.0, 2.7);
    offer_init(&od, "R2", 12.0, 0.0, 2.7);
    const double ga[2] = {12.0, 0.0}, gb[2] = {0.0, 0.0};
    int steps = 0;
    bool first = true;
    while (steps < 10 &&
           (hypot(oc.x - ga[0], oc.y - ga[1]) > 5.0 || hypot(od.x - gb[0], od.y - gb[1]) > 5.0)) {
        half_circle(&oc, atan2(ga[1] - oc.y, ga[0] - oc.x), 5.0);
        half_circle(&od, atan2(gb[1] - od.y, gb[0] - od.x), 5.0);
        size_t ia, ib, ja, jb;
        TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oc, &od, 0.3, &ia, &ib));
        TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&od, &oc, 0.3, &jb, &ja));
        TEST_ASSERT_EQUAL_size_t(ia, ja);
        TEST_ASSERT_EQUAL_size_t(ib, jb);
        double ax = oc.c[ia].x, ay = oc.c[ia].y, bx = od.c[ib].x, by = od.c[ib].y;
        TEST_ASSERT_TRUE(brute_swept(oc.x, oc.y, ax, ay, od.x, od.y, bx, by) >= 5.7 - 1e-9);
        if (first) {
            /* Mirrored: the pair sidesteps to opposite sides. */
            TEST_ASSERT_TRUE(ay * by < 0.0);
            first = false;
        }
        oc.x = ax;
        oc.y = ay;
        od.x = bx;
        od.y = by;
        steps++;
    }
    TEST_ASSERT_TRUE(steps < 10);
    TEST_ASSERT_TRUE(oc.x > od.x); /* they have passed each other */
}

static void test_choose_full_size(void)
{
    /* 721 x 721 candidates (0.25 degree): the brute force agrees; the time
     * is printed for docs/fahp-hybrid.md. */
    random_pair(COOP_MAX_CANDIDATES);
    size_t bi = COOP_WAIT, bj = COOP_WAIT, ia, ib;
    double best = brute_best(&oa, &ob, 0.5, &bi, &bj);
    clock_t c0 = clock();
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oa, &ob, 0.5, &ia, &ib));
    double ms = 1e3 * (double)(clock() - c0) / CLOCKS_PER_SEC;
    TEST_ASSERT_EQUAL_DOUBLE(best, oa.c[ia].gain + ob.c[ib].gain);
    TEST_ASSERT_EQUAL_size_t(bi, ia);
    TEST_ASSERT_EQUAL_size_t(bj, ib);
    /* The worst case: every pair is tried (gains all equal except the
     * last pair, the only feasible one, so pruning never cuts). */
    offer_init(&oa, "R1", 0.0, 0.0, 1.0);
    offer_init(&ob, "R2", 3.0, 0.0, 1.0);
    for (size_t i = 0; i < COOP_MAX_CANDIDATES; i++) {
        offer_add(&oa, 2.9, 0.0, 0.5, false);
        offer_add(&ob, 0.1, 0.0, 0.5, false);
    }
    /* a to (2.9, 0) and b to (0.1, 0) pass through each other; the last
     * ones end 0.5 m from the other's (a - b ends at (0, -0.5)) except
     * with each other: a to (0.1, -0.5), b to (2.9, 0.5) end 2.97 m apart. */
    oa.c[COOP_MAX_CANDIDATES - 1] = (coop_candidate_t){0.1, -0.5, 0.5, false};
    ob.c[COOP_MAX_CANDIDATES - 1] = (coop_candidate_t){2.9, 0.5, 0.5, false};
    clock_t c1 = clock();
    TEST_ASSERT_EQUAL_INT(PLAN_OK, coop_choose(&oa, &ob, 0.0, &ia, &ib));
    double worst = 1e3 * (double)(clock() - c1) / CLOCKS_PER_SEC;
    TEST_ASSERT_EQUAL_size_t(COOP_MAX_CANDIDATES - 1, ia);
    TEST_ASSERT_EQUAL_size_t(COOP_MAX_CANDIDATES - 1, ib);
    printf("coop_choose 721 x 721: random %.2f ms, every pair tried %.2f ms\n", ms, worst);
}

static hyb_params_t params(hyb_method_t m)
{
    return test_params(m, 0.5, 0.1, 2.0);
}

static void test_others_block_moves(void)
{
    /* 20 x 20 m, empty. Radii 0.5 + 0.5 + margin 0.1: need 1.1. The other
     * robot at (10, 10) heading for its sub-goal (10, 14). */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 200, 200, 0.1, 0.0, 0.0));
    hyb_params_t p = params(HYB_FAHP);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 18.0, 12.0, &h));
    hyb_other_t o = {10.0, 10.0, 0.0, 1.0, 10.0, 14.0, 0.5, false};
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 5.0, 12.0, 9.0, 12.0)); /* none set yet */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_set_others(h, &o, 1));
    /* Towards its segment x = 10: ending 1.1 m from it is clear, 1.05 m not. */
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 5.0, 12.0, 8.9, 12.0));
    TEST_ASSERT_FALSE(hyb_move_clear_of_others(h, 5.0, 12.0, 8.95, 12.0));
    /* Across beyond its sub-goal: y = 15.1 passes 1.1 m from (10, 14), y = 15.05 1.05 m. */
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 5.0, 15.1, 15.0, 15.1));
    TEST_ASSERT_FALSE(hyb_move_clear_of_others(h, 5.0, 15.05, 15.0, 15.05));
    /* Across its position from below: y = 8.9 clear, y = 8.95 not. */
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 5.0, 8.9, 15.0, 8.9));
    TEST_ASSERT_FALSE(hyb_move_clear_of_others(h, 5.0, 8.95, 15.0, 8.95));
    /* Crossing its segment: distance 0. */
    TEST_ASSERT_FALSE(hyb_move_clear_of_others(h, 8.0, 12.0, 12.0, 12.5));
    /* Starting 0.8 m from it: along it (0.8 all the way) or away is clear,
     * closer (0.7 at the end) is not. */
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 10.8, 12.0, 10.8, 13.0));
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 10.8, 12.0, 11.5, 12.0));
    TEST_ASSERT_FALSE(hyb_move_clear_of_others(h, 10.8, 12.0, 10.7, 13.0));
    /* A joint partner blocks nothing. */
    o.joint = true;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_set_others(h, &o, 1));
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 8.0, 12.0, 12.0, 12.5));
    /* Cleared: nothing blocks. */
    o.joint = false;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_set_others(h, NULL, 0));
    TEST_ASSERT_TRUE(hyb_move_clear_of_others(h, 8.0, 12.0, 12.0, 12.5));
    /* Bad input. */
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_set_others(h, NULL, 1));
    o.radius = -1.0;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_set_others(h, &o, 1));
    o.radius = 0.5;
    o.gx = NAN;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_set_others(h, &o, 1));
    hyb_destroy(h);
    grid_free(&g);
}

static void test_others_in_the_decision(void)
{
    /* FAHP alone from (5, 10) to the goal (15, 10), no scan: straight
     * ahead, (7, 10), when alone. A robot standing at (7.5, 10): the moves
     * ending within 1.1 m of it are blocked; the choice keeps 1.1 m. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 200, 200, 0.1, 0.0, 0.0));
    hyb_params_t p = params(HYB_FAHP);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 15.0, 10.0, &h));
    hyb_next_t what;
    double sx, sy;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h, 5.0, 10.0, 0.0, NULL, 0, 10.0, &what, &sx, &sy));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, what);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 7.0, sx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, 10.0, sy);
    hyb_destroy(h);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 15.0, 10.0, &h));
    hyb_other_t o = {7.5, 10.0, 0.0, 0.0, 7.5, 10.0, 0.5, false};
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_set_others(h, &o, 1));
    coop_offer_t *off = &oa;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_offer(h, 5.0, 10.0, 0.0, NULL, 0, 10.0, off));
    TEST_ASSERT_EQUAL_INT(HYB_NEXT_OK, off->what);
    TEST_ASSERT_EQUAL_size_t(19, off->n);
    for (size_t i = 0; i < off->n; i++) {
        /* Candidate i at angle -90 + 10 i degrees, 2 m away: blocked exactly
         * when its move comes within 1.1 m of (7.5, 10) (the point-to-segment
         * distance, worked here). */
        double a = (-90.0 + 10.0 * (double)i) * PI / 180.0;
        double cx = 5.0 + 2.0 * cos(a), cy = 10.0 + 2.0 * sin(a);
        double vx = cx - 5.0, vy = cy - 10.0;
        double s = fmax(0.0, fmin(1.0, ((7.5 - 5.0) * vx) / (vx * vx + vy * vy)));
        double d = hypot(7.5 - (5.0 + s * vx), 10.0 - (10.0 + s * vy));
        TEST_ASSERT_DOUBLE_WITHIN(1e-9, cx, off->c[i].x);
        TEST_ASSERT_EQUAL(d < 1.1 - 1e-9, off->c[i].blocked);
    }
    TEST_ASSERT_TRUE(off->c[9].blocked); /* straight ahead */
    TEST_ASSERT_FALSE(off->c[off->best].blocked);
    double gx, gy;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_commit(h, off, off->best, &gx, &gy));
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, off->c[off->best].x, gx);
    /* The offer is spent: a second commit is refused. */
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_commit(h, off, off->best, &gx, &gy));
    hyb_destroy(h);
    grid_free(&g);
}

/* A 20 x 20 m map with a wall across x = 10 from y = 0 to 14. */
static void wall_map(void)
{
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 200, 200, 0.1, 0.0, 0.0));
    for (int32_t y = 0; y < 140; y++) {
        grid_set(&g, 100, y, true);
    }
}

/* A scan of the wall map from (x, y) by stepping along each ray. */
static void wall_scan(double x, double y, double *r, size_t n, double range)
{
    for (size_t i = 0; i < n; i++) {
        double a = 2.0 * PI * (double)i / (double)n;
        r[i] = range;
        for (double d = 0.0; d < range; d += 0.01) {
            grid_cell_t c;
            if (grid_world_to_cell(&g, x + d * cos(a), y + d * sin(a), &c) != PLAN_OK ||
                grid_blocked(&g, c.x, c.y)) {
                r[i] = d;
                break;
            }
        }
    }
}

static void test_offer_commit_is_hyb_next(void)
{
    /* Around the wall from (3, 5) to (17, 5), every method: hyb_offer +
     * hyb_commit of the offer's best give hyb_next's sub-goals exactly. */
    wall_map();
    static double r[360];
    for (int m = 0; m < HYB_METHOD_COUNT; m++) {
        hyb_params_t p = params((hyb_method_t)m);
        hyb_planner_t *h1 = NULL, *h2 = NULL;
        TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 17.0, 5.0, &h1));
        TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 17.0, 5.0, &h2));
        double x = 3.0, y = 5.0;
        int k = 0, candidates_seen = 0;
        for (; k < 400; k++) {
            wall_scan(x, y, r, 360, 4.0);
            hyb_observe(h1, x, y, r, 360, 4.0);
            hyb_observe(h2, x, y, r, 360, 4.0);
            hyb_next_t what;
            double sx = 0, sy = 0, gx = 0, gy = 0;
            TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_next(h1, x, y, k, r, 360, 4.0, &what, &sx, &sy));
            TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_offer(h2, x, y, k, r, 360, 4.0, &oa));
            TEST_ASSERT_EQUAL_INT(what, oa.what);
            if (what != HYB_NEXT_OK) {
                break;
            }
            /* The best is the first of the largest gains of the unblocked. */
            for (size_t i = 0; i < oa.n; i++) {
                TEST_ASSERT_TRUE(oa.c[i].blocked || oa.c[i].gain <= oa.c[oa.best].gain);
                TEST_ASSERT_TRUE(i >= oa.best || oa.c[i].blocked ||
                                 oa.c[i].gain < oa.c[oa.best].gain);
            }
            candidates_seen += oa.n > 1;
            TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_commit(h2, &oa, oa.best, &gx, &gy));
            TEST_ASSERT_TRUE(sx == gx && sy == gy);
            x = sx;
            y = sy;
        }
        printf("%s: %d decisions, at (%g, %g)\n", hyb_method_name(p.method), k, x, y);
        TEST_ASSERT_TRUE_MESSAGE(hypot(x - 17.0, y - 5.0) <= p.goal_tol, hyb_method_name(p.method));
        /* FAHP and the hybrid offer half-circles; the A* follower one point. */
        TEST_ASSERT_TRUE(m == HYB_ASTAR ? candidates_seen == 0 : candidates_seen > 3);
        hyb_destroy(h1);
        hyb_destroy(h2);
    }
    grid_free(&g);
}

static void test_commit_choices(void)
{
    /* FAHP alone keeps the direction of the step committed: committing
     * candidate 3 (angle -60 deg) centres the next half-circle on -60 deg.
     * A wait keeps the position, counts in the next offer's `waited` and
     * is reset by a move. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 200, 200, 0.1, 0.0, 0.0));
    hyb_params_t p = params(HYB_FAHP);
    hyb_planner_t *h = NULL;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_create(&g, &p, 18.0, 10.0, &h));
    double gx, gy;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_offer(h, 5.0, 10.0, 0.0, NULL, 0, 10.0, &oa));
    TEST_ASSERT_EQUAL_UINT32(0, oa.waited);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_commit(h, &oa, COOP_WAIT, &gx, &gy));
    TEST_ASSERT_TRUE(gx == 5.0 && gy == 10.0);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_offer(h, 5.0, 10.0, 0.0, NULL, 0, 10.0, &oa));
    TEST_ASSERT_EQUAL_UINT32(1, oa.waited);
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_commit(h, &oa, oa.n, &gx, &gy));
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_commit(h, &oa, 3, &gx, &gy));
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 5.0 + 2.0 * cos(-PI / 3.0), gx);
    TEST_ASSERT_DOUBLE_WITHIN(1e-12, 10.0 + 2.0 * sin(-PI / 3.0), gy);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, hyb_offer(h, gx, gy, 0.0, NULL, 0, 10.0, &oa));
    TEST_ASSERT_EQUAL_UINT32(0, oa.waited);
    TEST_ASSERT_DOUBLE_WITHIN(1e-9, -PI / 3.0, atan2(oa.c[9].y - gy, oa.c[9].x - gx));
    /* A blocked candidate may not be committed. */
    oa.c[0].blocked = true;
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, hyb_commit(h, &oa, 0, &gx, &gy));
    hyb_destroy(h);
    grid_free(&g);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_overlap_and_swept);
    RUN_TEST(test_choose_brute_force_and_symmetry);
    RUN_TEST(test_tie_rule);
    RUN_TEST(test_fallback);
    RUN_TEST(test_head_on_does_not_deadlock);
    RUN_TEST(test_choose_full_size);
    RUN_TEST(test_others_block_moves);
    RUN_TEST(test_others_in_the_decision);
    RUN_TEST(test_offer_commit_is_hyb_next);
    RUN_TEST(test_commit_choices);
    return UNITY_END();
}
