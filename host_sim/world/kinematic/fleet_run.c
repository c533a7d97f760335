/* The fleet run (scenario_run_fleet()): the robots of a scenario with
 * robots:, each an ideal kinematic robot with its own planner instance; in
 * one world when they interact (each a disc in the others' scans and
 * collisions, pairs that overlap deciding together), or each in a world of
 * its own when they are alone. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "owmr_local/cooperate.h"
#include "owmr_local/pairing.h"
#include "owmr_search/clock.h"
#include "owmr_world/collision.h"
#include "owmr_world/kinematic_run.h"
#include "owmr_world/scan.h"
#include "run_internal.h"

#define NONE ((size_t)-1)

/* One robot of the run. */
typedef struct {
    hyb_planner_t *h;
    double x, y;   /* position */
    double vx, vy; /* velocity of the last step */
    double gx, gy; /* sub-goal (its position when it has none) */
    bool moving;   /* it has a sub-goal it has not reached */
    bool done;     /* it has reached its goal or stopped */
    bool colliding;
    size_t partner;      /* the robot it decided its move with, or NONE */
    double since_scan;   /* travel since its last scan */
    double stuck_since;  /* time since which it has been blocked or without a path, or -1 */
    double *ranges;      /* its latest scan */
    size_t sub_cap;      /* allocated sub-goals */
    hyb_other_t *others; /* the others' states for its planner */
} fleet_bot_t;

void fleet_report_free(fleet_report_t *r)
{
    if (r == NULL) {
        return;
    }
    for (size_t i = 0; r->robots != NULL && i < r->n_robots; i++) {
        free(r->robots[i].plans);
        free(r->robots[i].subgoals);
    }
    free(r->robots);
    memset(r, 0, sizeof(*r));
}

/* interaction alone: each robot by scenario_run() on the scenario with its
 * start, goal and radius. */
static int run_alone(const scenario_t *s, const grid_t *map, fleet_report_t *r,
                     char err[PLAN_DETAIL_LEN])
{
    for (size_t i = 0; i < s->n_robots; i++) {
        const scenario_robot_t *sr = &s->robots[i];
        scenario_t one = *s;
        memcpy(one.start, sr->start, sizeof(one.start));
        memcpy(one.goal, sr->goal, sizeof(one.goal));
        one.planner.robot_radius = sr->radius;
        run_report_t rr;
        char e[PLAN_DETAIL_LEN] = "";
        int st = scenario_run(&one, map, &rr, e);
        fleet_robot_report_t *fr = &r->robots[i];
        fr->outcome = rr.outcome;
        fr->plans = rr.plans;
        fr->n_plans = rr.n_plans;
        fr->subgoals = rr.subgoals;
        fr->n_subgoals = rr.n_subgoals;
        fr->travel_m = rr.travel_m;
        fr->sim_time_s = rr.sim_time_s;
        fr->min_clearance_m = rr.min_clearance_m;
        fr->final_x = rr.final_x;
        fr->final_y = rr.final_y;
        fr->scans = rr.scans;
        fr->collisions = rr.collisions;
        r->collisions += rr.collisions;
        r->sim_time_s = fmax(r->sim_time_s, rr.sim_time_s);
        if (st != PLAN_OK) {
            plan_set_detail(err, "%s: %s", sr->name, e);
            return st;
        }
    }
    return PLAN_OK;
}

/* The shared state of robot j as the others know it. */
static hyb_other_t shared_state(const fleet_bot_t *b, double radius)
{
    hyb_other_t o = {b->x,   b->y, b->vx, b->vy, b->moving ? b->gx : b->x, b->moving ? b->gy : b->y,
                     radius, false};
    return o;
}

/* Gives robot i's planner the states in `st` of every robot but i, its
 * partner's marked joint. */
static int set_others(fleet_bot_t *bots, size_t n, size_t i, const hyb_other_t *st)
{
    size_t k = 0;
    for (size_t j = 0; j < n; j++) {
        if (j != i) {
            bots[i].others[k] = st[j];
            bots[i].others[k++].joint = j == bots[i].partner;
        }
    }
    return hyb_set_others(bots[i].h, bots[i].others, k);
}

/* Robot i leaves its partner of the move before (which keeps its move but
 * no longer counts i as its partner). */
static void unpair(fleet_bot_t *bots, size_t i)
{
    size_t j = bots[i].partner;
    if (j != NONE && bots[j].partner == i) {
        bots[j].partner = NONE;
    }
    bots[i].partner = NONE;
}

/* Robot i's partner of step k (pairing.h: each the other's nearest within
 * reach; robots that are done take no part), or NONE. */
static size_t partner_of(const scenario_t *s, const fleet_bot_t *bots, pair_robot_t *pr, size_t n,
                         size_t i)
{
    for (size_t j = 0; j < n; j++) {
        pr[j] = (pair_robot_t){
            s->robots[j].name, bots[j].x, bots[j].y,
            pair_reach_radius(s->planner.r_s, s->robots[j].radius, s->planner.safety_margin),
            !bots[j].done};
    }
    const size_t j = pair_partner(pr, n, i);
    return j == PAIR_NONE ? NONE : j;
}

/* Applies robot i's decision at time t: a sub-goal, a wait, its goal, or a
 * stop. */
static int apply(fleet_bot_t *b, fleet_robot_report_t *fr, hyb_next_t what, bool waits, double gx,
                 double gy, double t)
{
    if (what == HYB_NEXT_AT_GOAL) {
        b->done = true;
        b->moving = false;
        fr->outcome = RUN_REACHED;
        fr->sim_time_s = t;
        return PLAN_OK;
    }
    if (what != HYB_NEXT_OK) {
        /* Blocked or no path: wait, and stop after FLEET_PATIENCE_S of it. */
        b->moving = false;
        if (b->stuck_since < 0.0) {
            b->stuck_since = t;
        } else if (t - b->stuck_since >= FLEET_PATIENCE_S) {
            b->done = true;
            fr->outcome = what == HYB_NEXT_NOPATH ? RUN_NOPATH : RUN_BLOCKED;
            fr->sim_time_s = t;
        }
        return PLAN_OK;
    }
    b->stuck_since = -1.0;
    if (waits) {
        fr->waits++;
    }
    int st = run_push_subgoal(&fr->subgoals, &fr->n_subgoals, &b->sub_cap, t, gx, gy);
    b->gx = gx;
    b->gy = gy;
    b->moving = hypot(gx - b->x, gy - b->y) >= 1e-9;
    return st;
}

/* Scans the world from robot i and adds the scan to its known map. */
static void scan(const scenario_t *s, const world_t *w, fleet_bot_t *b, size_t i,
                 fleet_robot_report_t *fr)
{
    /* The arguments were checked by the first scan of the run. */
    (void)world_scan(w, i, b->x, b->y, 0.0, s->lidar_range, s->lidar_rays, b->ranges);
    fr->scans++;
    hyb_observe(b->h, b->x, b->y, b->ranges, s->lidar_rays, s->lidar_range);
    b->since_scan = 0.0;
}

/* Robots i and j decide together at time t (step k). */
static int decide_pair(const scenario_t *s, fleet_bot_t *bots, fleet_report_t *r, size_t i,
                       size_t j, double t, int64_t k, coop_offer_t *oa, coop_offer_t *ob)
{
    fleet_bot_t *a = &bots[i], *b = &bots[j];
    int st = hyb_offer(a->h, a->x, a->y, t, a->ranges, s->lidar_rays, s->lidar_range, oa);
    if (st == PLAN_OK) {
        st = hyb_offer(b->h, b->x, b->y, t, b->ranges, s->lidar_rays, s->lidar_range, ob);
    }
    if (st != PLAN_OK) {
        return st;
    }
    snprintf(oa->name, sizeof(oa->name), "%s", s->robots[i].name);
    snprintf(ob->name, sizeof(ob->name), "%s", s->robots[j].name);
    oa->step = ob->step = k;
    size_t ia, ib;
    double t0 = plan_now_ms();
    int cs = coop_choose(oa, ob, s->planner.safety_margin, &ia, &ib);
    r->choose_ms_max = fmax(r->choose_ms_max, plan_now_ms() - t0);
    if (cs != PLAN_OK && cs != PLAN_EBLOCKED) {
        return cs;
    }
    r->joint_decisions++;
    r->fallbacks += cs == PLAN_EBLOCKED;
    r->robots[i].joint_decisions++;
    r->robots[j].joint_decisions++;
    const coop_offer_t *offers[2] = {oa, ob};
    const size_t idx[2] = {ia, ib}, who[2] = {i, j};
    for (int m = 0; m < 2; m++) {
        fleet_bot_t *bm = &bots[who[m]];
        double gx, gy;
        st = hyb_commit(bm->h, offers[m], idx[m], &gx, &gy);
        if (st != PLAN_OK) {
            return st;
        }
        hyb_next_t what = offers[m]->what;
        bool waits = what == HYB_NEXT_OK && idx[m] == COOP_WAIT;
        st = apply(bm, &r->robots[who[m]], what, waits, gx, gy, t);
        if (st != PLAN_OK) {
            return st;
        }
    }
    return PLAN_OK;
}

/* Each robot's clearance, separation and collisions in the world as it is. */
static void measure(const world_t *w, fleet_bot_t *bots, fleet_report_t *r, double cap_extra)
{
    for (size_t i = 0; i < r->n_robots; i++) {
        fleet_robot_report_t *fr = &r->robots[i];
        const world_robot_t *wi = &w->robots[i];
        fr->min_clearance_m =
            fmin(fr->min_clearance_m, world_robot_clearance(w, i, wi->radius + cap_extra));
        for (size_t j = 0; j < r->n_robots; j++) {
            if (j != i) {
                double d = hypot(w->robots[j].x - wi->x, w->robots[j].y - wi->y);
                fr->min_separation_m = fmin(fr->min_separation_m, d);
                r->min_separation_m = fmin(r->min_separation_m, d);
            }
        }
        bool hit = world_robot_collides(w, i, NULL);
        if (hit && !bots[i].colliding) {
            fr->collisions++;
            r->collisions++;
        }
        bots[i].colliding = hit;
    }
}

/* interaction interacting: all robots in one world. */
static int run_together(const scenario_t *s, const grid_t *map, fleet_report_t *r,
                        char err[PLAN_DETAIL_LEN])
{
    const size_t n = s->n_robots;
    fleet_bot_t *bots = calloc(n, sizeof(*bots));
    world_robot_t *wr = calloc(n, sizeof(*wr));
    hyb_other_t *states = calloc(n, sizeof(*states));
    bool *need = calloc(n, sizeof(*need)), *paired = calloc(n, sizeof(*paired));
    coop_offer_t *offers = malloc(2 * sizeof(*offers));
    pair_robot_t *pr = malloc(n * sizeof(*pr));
    int st = PLAN_OK;
    if (bots == NULL || wr == NULL || states == NULL || need == NULL || paired == NULL ||
        offers == NULL || pr == NULL) {
        st = PLAN_ENOMEM;
        plan_set_detail(err, "out of memory");
    }
    for (size_t i = 0; st == PLAN_OK && i < n; i++) {
        const scenario_robot_t *sr = &s->robots[i];
        hyb_params_t p = s->planner;
        p.robot_radius = sr->radius;
        char who[SCN_NAME_MAX + 3];
        snprintf(who, sizeof(who), "%s: ", sr->name);
        st = run_make_planner(map, &p, sr->start[0], sr->start[1], sr->goal[0], sr->goal[1], who,
                              &bots[i].h, err);
        bots[i].ranges = malloc(s->lidar_rays * sizeof(*bots[i].ranges));
        bots[i].others = malloc(n * sizeof(*bots[i].others));
        if (st == PLAN_OK && (bots[i].ranges == NULL || bots[i].others == NULL)) {
            st = PLAN_ENOMEM;
            plan_set_detail(err, "out of memory");
        }
        bots[i].x = bots[i].gx = sr->start[0];
        bots[i].y = bots[i].gy = sr->start[1];
        bots[i].partner = NONE;
        bots[i].stuck_since = -1.0;
        wr[i] = (world_robot_t){sr->start[0], sr->start[1], sr->start[2], sr->radius};
        r->robots[i].outcome = RUN_TIMEOUT;
        r->robots[i].min_clearance_m = INFINITY;
        r->robots[i].min_separation_m = INFINITY;
    }
    world_t w = {map, s->obs, s->n_obs, 0.0, wr, n};
    const double cap_extra = 1.0, rescan = s->planner.r_s / 4.0, ds = s->speed * s->time_step;
    const double max_ray_casts = 1e8;
    double t = 0.0;
    if (st == PLAN_OK) {
        measure(&w, bots, r, cap_extra);
        /* The first scan checks the scan's arguments for the run. */
        st = world_scan(&w, 0, bots[0].x, bots[0].y, 0.0, s->lidar_range, s->lidar_rays,
                        bots[0].ranges);
        if (st != PLAN_OK) {
            plan_set_detail(err, "bad LiDAR parameters (range %g m, %zu rays)", s->lidar_range,
                            s->lidar_rays);
        }
    }
    for (int64_t k = 0; st == PLAN_OK; k++) {
        bool all_done = true;
        size_t casts_scans = 0;
        for (size_t i = 0; i < n; i++) {
            all_done = all_done && bots[i].done;
            casts_scans += r->robots[i].scans;
        }
        if (all_done) {
            break;
        }
        if (t > s->max_time || (double)casts_scans * (double)s->lidar_rays > max_ray_casts) {
            break; /* the robots not done time out */
        }
        w.t = t;
        /* The states of the step before, as shared. */
        for (size_t i = 0; i < n; i++) {
            states[i] = shared_state(&bots[i], s->robots[i].radius);
            need[i] = !bots[i].done && !bots[i].moving;
            paired[i] = false;
        }
        /* Pairs (pairing.h, the rule of owmr-planner on the bus): a robot
         * that needs a sub-goal decides with its partner, which decides on
         * this step too. */
        for (size_t i = 0; i < n; i++) {
            if (!need[i] || paired[i]) {
                continue;
            }
            size_t j = partner_of(s, bots, pr, n, i);
            unpair(bots, i);
            if (j != NONE) {
                unpair(bots, j);
                bots[i].partner = j;
                paired[i] = paired[j] = true;
                bots[j].partner = i;
                need[j] = true;
            }
        }
        for (size_t i = 0; st == PLAN_OK && i < n; i++) {
            if (!need[i]) {
                continue;
            }
            st = set_others(bots, n, i, states);
            scan(s, &w, &bots[i], i, &r->robots[i]);
        }
        for (size_t i = 0; st == PLAN_OK && i < n; i++) {
            if (!need[i]) {
                continue;
            }
            size_t j = bots[i].partner;
            if (j != NONE && j < i) {
                continue; /* decided with its partner */
            }
            if (j != NONE) {
                st = decide_pair(s, bots, r, i, j, t, k, &offers[0], &offers[1]);
                continue;
            }
            hyb_next_t what;
            double gx = 0.0, gy = 0.0;
            st = hyb_next(bots[i].h, bots[i].x, bots[i].y, t, bots[i].ranges, s->lidar_rays,
                          s->lidar_range, &what, &gx, &gy);
            if (st == PLAN_OK) {
                st = apply(&bots[i], &r->robots[i], what, false, gx, gy, t);
            }
        }
        if (st != PLAN_OK) {
            plan_set_detail(err, "the run stopped at t = %g s: %s", t, plan_strerror(st));
            break;
        }
        /* Every robot with a sub-goal moves one step towards it. */
        t += s->time_step;
        w.t = t;
        for (size_t i = 0; i < n; i++) {
            fleet_bot_t *b = &bots[i];
            if (b->moving) {
                double len = hypot(b->gx - b->x, b->gy - b->y);
                double step = fmin(ds, len);
                if (step >= len) {
                    b->x = b->gx; /* land exactly on the sub-goal */
                    b->y = b->gy;
                    b->moving = false;
                } else {
                    b->x += (b->gx - b->x) / len * step;
                    b->y += (b->gy - b->y) / len * step;
                }
                b->since_scan += step;
                r->robots[i].travel_m += step;
            }
            /* The ideal robot drives at `speed` while it moves (a last
             * step cut short by the sub-goal included), else it stands. */
            double moved = hypot(b->x - wr[i].x, b->y - wr[i].y);
            b->vx = moved > 0.0 ? (b->x - wr[i].x) / moved * s->speed : 0.0;
            b->vy = moved > 0.0 ? (b->y - wr[i].y) / moved * s->speed : 0.0;
            wr[i].x = b->x;
            wr[i].y = b->y;
        }
        measure(&w, bots, r, cap_extra);
        /* Re-scan every r_s / 4 of travel; stop short when the rest of the
         * move is no longer clear of the scan or of the others. */
        for (size_t i = 0; i < n; i++) {
            states[i] = shared_state(&bots[i], s->robots[i].radius);
        }
        for (size_t i = 0; st == PLAN_OK && i < n; i++) {
            fleet_bot_t *b = &bots[i];
            if (!b->moving || b->since_scan < rescan) {
                continue;
            }
            st = set_others(bots, n, i, states);
            scan(s, &w, b, i, &r->robots[i]);
            if (st == PLAN_OK && (!hyb_move_clear(b->h, b->x, b->y, b->gx, b->gy, b->ranges,
                                                  s->lidar_rays, s->lidar_range) ||
                                  !hyb_move_clear_of_others(b->h, b->x, b->y, b->gx, b->gy))) {
                b->moving = false;
            }
        }
    }
    r->sim_time_s = t;
    for (size_t i = 0; bots != NULL && i < n; i++) {
        fleet_robot_report_t *fr = &r->robots[i];
        if (!bots[i].done) {
            fr->sim_time_s = t;
        }
        fr->final_x = bots[i].x;
        fr->final_y = bots[i].y;
        double ms = 0.0;
        if (bots[i].h != NULL &&
            run_copy_plans(bots[i].h, &fr->plans, &fr->n_plans, &ms) != PLAN_OK && st == PLAN_OK) {
            st = PLAN_ENOMEM;
            plan_set_detail(err, "out of memory");
        }
        hyb_destroy(bots[i].h);
        free(bots[i].ranges);
        free(bots[i].others);
    }
    free(bots);
    free(wr);
    free(states);
    free(need);
    free(paired);
    free(offers);
    free(pr);
    return st;
}

int scenario_run_fleet(const scenario_t *s, const grid_t *map, fleet_report_t *r,
                       char err[PLAN_DETAIL_LEN])
{
    if (r == NULL) {
        plan_set_detail(err, "no run report given");
        return PLAN_EINVAL;
    }
    memset(r, 0, sizeof(*r));
    r->min_separation_m = INFINITY;
    if (s == NULL || map == NULL || s->robots == NULL || s->n_robots == 0) {
        plan_set_detail(err, "no scenario with robots or no map given");
        return PLAN_EINVAL;
    }
    double wall0 = plan_now_ms();
    r->robots = calloc(s->n_robots, sizeof(*r->robots));
    if (r->robots == NULL) {
        plan_set_detail(err, "out of memory");
        return PLAN_ENOMEM;
    }
    r->n_robots = s->n_robots;
    for (size_t i = 0; i < s->n_robots; i++) {
        snprintf(r->robots[i].name, sizeof(r->robots[i].name), "%s", s->robots[i].name);
        r->robots[i].radius = s->robots[i].radius;
        r->robots[i].min_separation_m = INFINITY;
    }
    int st = s->interaction == SCN_ALONE ? run_alone(s, map, r, err) : run_together(s, map, r, err);
    r->wall_ms = plan_now_ms() - wall0;
    return st;
}
