/* The planner instance (hybrid.h): names, parameters, creation and the
 * accessors. Its decisions: decision.c. */
#include "owmr_local/hybrid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "local_internal.h"

static const char *const method_names[HYB_METHOD_COUNT] = {"hybrid", "fahp", "astar"};
static const char *const search_names[HYB_SEARCH_COUNT] = {"astar", "jps"};
static const char *const why_names[HYB_WHY_COUNT] = {"initial", "blocked", "deviation"};

const char *hyb_method_name(hyb_method_t m)
{
    return ((int)m >= 0 && m < HYB_METHOD_COUNT) ? method_names[m] : NULL;
}

int hyb_method_parse(const char *name, hyb_method_t *out)
{
    for (int i = 0; i < HYB_METHOD_COUNT; i++) {
        if (name != NULL && strcmp(name, method_names[i]) == 0) {
            *out = (hyb_method_t)i;
            return PLAN_OK;
        }
    }
    return PLAN_EINVAL;
}

const char *hyb_search_name(hyb_search_t s)
{
    return ((int)s >= 0 && s < HYB_SEARCH_COUNT) ? search_names[s] : NULL;
}

int hyb_search_parse(const char *name, hyb_search_t *out)
{
    for (int i = 0; i < HYB_SEARCH_COUNT; i++) {
        if (name != NULL && strcmp(name, search_names[i]) == 0) {
            *out = (hyb_search_t)i;
            return PLAN_OK;
        }
    }
    return PLAN_EINVAL;
}

const char *hyb_why_name(hyb_why_t w)
{
    return ((int)w >= 0 && w < HYB_WHY_COUNT) ? why_names[w] : NULL;
}

static int cmp_offset(const void *a, const void *b)
{
    const hyb_offset_t *x = a, *y = b;
    if (x->d2 != y->d2) {
        return x->d2 < y->d2 ? -1 : 1;
    }
    if (x->dy != y->dy) {
        return x->dy < y->dy ? -1 : 1;
    }
    return (x->dx > y->dx) - (x->dx < y->dx);
}

/* Offsets with dx^2 + dy^2 <= r^2 (r in cells), sorted by distance. */
static hyb_offset_t *make_offsets(double r, size_t *n)
{
    int32_t ri = (int32_t)floor(r);
    size_t cap = (size_t)(2 * ri + 1) * (size_t)(2 * ri + 1);
    hyb_offset_t *o = malloc(cap * sizeof(*o));
    if (o == NULL) {
        return NULL;
    }
    size_t k = 0;
    for (int32_t dy = -ri; dy <= ri; dy++) {
        for (int32_t dx = -ri; dx <= ri; dx++) {
            double d2 = (double)dx * dx + (double)dy * dy;
            if (d2 <= r * r + 1e-9) {
                o[k].dx = dx;
                o[k].dy = dy;
                o[k].d2 = d2;
                k++;
            }
        }
    }
    qsort(o, k, sizeof(*o), cmp_offset);
    *n = k;
    return o;
}

static bool params_ok(const hyb_params_t *p)
{
    if ((int)p->method < 0 || p->method >= HYB_METHOD_COUNT || (int)p->search < 0 ||
        p->search >= HYB_SEARCH_COUNT || p->scale < 1) {
        return false;
    }
    if (!isfinite(p->robot_radius) || p->robot_radius < 0.0 || !isfinite(p->safety_margin) ||
        p->safety_margin < 0.0 || !isfinite(p->r_s) || p->r_s <= 0.0 || !isfinite(p->goal_tol) ||
        p->goal_tol <= 0.0 || !isfinite(p->dtheta_deg) || p->dtheta_deg < 0.25 ||
        p->dtheta_deg > 180.0) {
        return false;
    }
    double sum = 0.0;
    for (int k = 0; k < AHP_N; k++) {
        if (!isfinite(p->weights[k]) || p->weights[k] < 0.0) {
            return false;
        }
        sum += p->weights[k];
    }
    return sum > 0.0;
}

void hyb_destroy(hyb_planner_t *h)
{
    if (h == NULL) {
        return;
    }
    grid_free(&h->map);
    grid_free(&h->infl);
    grid_free(&h->base);
    grid_free(&h->known);
    free(h->obs);
    free(h->cnt);
    free(h->hit);
    free(h->disk);
    free(h->ring);
    plan_ws_destroy(h->ws);
    plan_path_free(&h->path);
    free(h->plans);
    free(h->others);
    free(h);
}

double hyb_path_radius(const hyb_params_t *p, double resolution)
{
    if (p->method != HYB_ASTAR) {
        return p->robot_radius;
    }
    /* The follower's path through cell centres keeps radius + margin from
     * every obstacle square: a square's corner lies half a diagonal beyond
     * its centre, which the inflation measures from. */
    return p->robot_radius + p->safety_margin + 0.5 * sqrt(2.0) * resolution;
}

int hyb_create(const grid_t *map, const hyb_params_t *p, double gx, double gy, hyb_planner_t **out)
{
    if (out == NULL) {
        return PLAN_EINVAL;
    }
    *out = NULL;
    if (map == NULL || map->cells == NULL || p == NULL || !params_ok(p)) {
        return PLAN_EINVAL;
    }
    if (p->r_s < map->resolution) {
        return PLAN_EINVAL; /* the circle would fall between the path's cells */
    }
    hyb_planner_t *h = calloc(1, sizeof(*h));
    if (h == NULL) {
        return PLAN_ENOMEM;
    }
    h->p = *p;
    plan_path_init(&h->path);
    size_t n = (size_t)map->width * (size_t)map->height;
    const double path_r = hyb_path_radius(p, map->resolution);
    int st = grid_copy(&h->map, map);
    if (st == PLAN_OK) {
        st = grid_inflate(&h->infl, map, p->robot_radius);
    }
    if (st == PLAN_OK) {
        st = path_r == p->robot_radius ? grid_copy(&h->base, &h->infl)
                                       : grid_inflate(&h->base, map, path_r);
    }
    if (st == PLAN_OK) {
        st = grid_copy(&h->known, &h->base);
    }
    if (st != PLAN_OK) {
        hyb_destroy(h);
        return st;
    }
    h->obs = calloc(n, 1);
    h->cnt = calloc(n, sizeof(*h->cnt));
    h->hit = calloc(n, sizeof(*h->hit));
    h->disk = make_offsets(path_r / map->resolution, &h->n_disk);
    h->ring = make_offsets(p->r_s / map->resolution, &h->n_ring);
    h->ws = plan_ws_create();
    if (h->obs == NULL || h->cnt == NULL || h->hit == NULL || h->disk == NULL || h->ring == NULL ||
        h->ws == NULL) {
        st = PLAN_ENOMEM;
    } else if (grid_world_to_cell(map, gx, gy, &h->goal_cell) != PLAN_OK) {
        st = PLAN_EGOAL_OUTSIDE;
    } else if (grid_blocked(&h->infl, h->goal_cell.x, h->goal_cell.y)) {
        st = PLAN_EGOAL_BLOCKED;
    }
    if (st != PLAN_OK) {
        hyb_destroy(h);
        return st;
    }
    h->gx = gx;
    h->gy = gy;
    *out = h;
    return PLAN_OK;
}

int hyb_check_start(const hyb_planner_t *h, double x, double y)
{
    grid_cell_t c;
    if (h == NULL || !isfinite(x) || !isfinite(y)) {
        return PLAN_EINVAL;
    }
    if (grid_world_to_cell(&h->map, x, y, &c) != PLAN_OK) {
        return PLAN_ESTART_OUTSIDE;
    }
    return grid_blocked(&h->infl, c.x, c.y) ? PLAN_ESTART_BLOCKED : PLAN_OK;
}

const hyb_plan_t *hyb_plans(const hyb_planner_t *h, size_t *n)
{
    *n = h->n_plans;
    return h->plans;
}

const plan_path_t *hyb_path(const hyb_planner_t *h)
{
    return h->has_path ? &h->path : NULL;
}

const grid_t *hyb_known(const hyb_planner_t *h)
{
    return &h->known;
}
