/* What the one-robot and the fleet runs share (run_internal.h): a robot's
 * planner with the refusals of its start and goal, its sub-goals, the copy
 * of its plans. */
#include <stdlib.h>
#include <string.h>

#include "run_internal.h"

int run_push_subgoal(run_subgoal_t **v, size_t *n, size_t *cap, double t, double x, double y)
{
    if (*n == *cap) {
        size_t nc = *cap ? 2 * *cap : 64;
        run_subgoal_t *m = realloc(*v, nc * sizeof(*m));
        if (m == NULL) {
            return PLAN_ENOMEM;
        }
        *v = m;
        *cap = nc;
    }
    (*v)[(*n)++] = (run_subgoal_t){t, x, y};
    return PLAN_OK;
}

int run_make_planner(const grid_t *map, const hyb_params_t *p, double x, double y, double gx,
                     double gy, const char *who, hyb_planner_t **out, char err[PLAN_DETAIL_LEN])
{
    *out = NULL;
    grid_cell_t sc;
    if (grid_world_to_cell(map, x, y, &sc) != PLAN_OK) {
        plan_set_detail(err, "%sstart (%g, %g) is outside the map", who, x, y);
        return PLAN_ESTART_OUTSIDE;
    }
    if (p->r_s < map->resolution) {
        plan_set_detail(err, "%ssensor.range %g m is smaller than the map resolution %g m", who,
                        p->r_s, map->resolution);
        return PLAN_EINVAL;
    }
    hyb_planner_t *h;
    int st = hyb_create(map, p, gx, gy, &h);
    if (st != PLAN_OK) {
        if (st == PLAN_EGOAL_OUTSIDE) {
            plan_set_detail(err, "%sgoal (%g, %g) is outside the map", who, gx, gy);
        } else if (st == PLAN_EGOAL_BLOCKED) {
            plan_set_detail(err,
                            "%sgoal (%g, %g) is in an obstacle (map inflated by robot radius %g m)",
                            who, gx, gy, p->robot_radius);
        } else {
            plan_set_detail(err, "%scannot create the planner: %s", who, plan_strerror(st));
        }
        return st;
    }
    if (hyb_check_start(h, x, y) == PLAN_ESTART_BLOCKED) {
        plan_set_detail(err,
                        "%sstart (%g, %g) is in an obstacle (map inflated by robot radius %g m)",
                        who, x, y, p->robot_radius);
        hyb_destroy(h);
        return PLAN_ESTART_BLOCKED;
    }
    *out = h;
    return PLAN_OK;
}

int run_copy_plans(const hyb_planner_t *h, hyb_plan_t **out, size_t *n_out, double *ms_total)
{
    size_t n;
    const hyb_plan_t *plans = hyb_plans(h, &n);
    *out = NULL;
    *n_out = 0;
    if (n == 0) {
        return PLAN_OK;
    }
    *out = malloc(n * sizeof(**out));
    if (*out == NULL) {
        return PLAN_ENOMEM;
    }
    memcpy(*out, plans, n * sizeof(*plans));
    *n_out = n;
    for (size_t i = 0; i < n; i++) {
        *ms_total += plans[i].time_ms;
    }
    return PLAN_OK;
}
