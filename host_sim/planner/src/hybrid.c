/* The A*-FAHP hybrid planner, FAHP alone and the A* follower (hybrid.h). */
#include "owmr_planner/hybrid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "owmr_planner/candidates.h"
#include "owmr_planner/jps.h"
#include "owmr_planner/lidar.h"
#include "plan_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Alternative start/goal cells tried when downscaling blocks one. */
#define HYB_ALT_TRIES 6

typedef struct {
    int32_t dx;
    int32_t dy;
    double d2;
} hyb_offset_t;

struct hyb_planner {
    hyb_params_t p;
    grid_t map;    /* static map */
    grid_t infl;   /* static map inflated by the robot radius */
    grid_t known;  /* configuration space as now known: infl | cnt > 0 */
    uint8_t *obs;  /* observed obstacle cells (not in the static map) */
    uint16_t *cnt; /* observed cells within the robot radius of each cell */
    uint32_t *hit; /* scan number that last returned from each cell */
    uint32_t scan_no;
    hyb_offset_t *disk; /* cell offsets within the robot radius */
    size_t n_disk;
    hyb_offset_t *ring; /* cell offsets within r_s, by distance */
    size_t n_ring;
    double gx, gy;
    grid_cell_t goal_cell;
    plan_ws_t *ws;
    plan_path_t path;
    bool has_path;
    bool dirty;  /* known map changed since the path was checked */
    size_t prog; /* path index reached */
    bool has_dir;
    double last_dir; /* FAHP alone: direction of the last step */
    hyb_plan_t *plans;
    size_t n_plans, cap_plans;
    cand_t cand[CAND_MAX];
};

static const char *const method_names[HYB_METHOD_COUNT] = {"hybrid", "fahp", "astar"};
static const char *const search_names[HYB_SEARCH_COUNT] = {"astar", "jps"};
static const char *const why_names[HYB_WHY_COUNT] = {"initial", "blocked", "deviation"};
static const plan_search_fn searches[HYB_SEARCH_COUNT] = {astar_plan, jps_plan};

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
    grid_free(&h->known);
    free(h->obs);
    free(h->cnt);
    free(h->hit);
    free(h->disk);
    free(h->ring);
    plan_ws_destroy(h->ws);
    plan_path_free(&h->path);
    free(h->plans);
    free(h);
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
    int st = grid_copy(&h->map, map);
    if (st == PLAN_OK) {
        st = grid_inflate(&h->infl, map, p->robot_radius);
    }
    if (st == PLAN_OK) {
        st = grid_copy(&h->known, &h->infl);
    }
    if (st != PLAN_OK) {
        hyb_destroy(h);
        return st;
    }
    h->obs = calloc(n, 1);
    h->cnt = calloc(n, sizeof(*h->cnt));
    h->hit = calloc(n, sizeof(*h->hit));
    h->disk = make_offsets(p->robot_radius / map->resolution, &h->n_disk);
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

/* ---- the known map ------------------------------------------------------ */

static size_t cell_index(const grid_t *g, int32_t x, int32_t y)
{
    return (size_t)y * (size_t)g->width + (size_t)x;
}

/* Adds (+1) or removes (-1) observed cell (x, y) from the inflation counts. */
static void stamp(hyb_planner_t *h, int32_t x, int32_t y, int delta)
{
    for (size_t k = 0; k < h->n_disk; k++) {
        int32_t cx = x + h->disk[k].dx, cy = y + h->disk[k].dy;
        if (!grid_in_bounds(&h->map, cx, cy)) {
            continue;
        }
        size_t i = cell_index(&h->map, cx, cy);
        h->cnt[i] = (uint16_t)(h->cnt[i] + delta);
        h->known.cells[i] = (uint8_t)(h->infl.cells[i] != 0 || h->cnt[i] != 0);
    }
}

static size_t set_observed(hyb_planner_t *h, int32_t x, int32_t y, bool occupied)
{
    if (!grid_in_bounds(&h->map, x, y)) {
        return 0;
    }
    size_t i = cell_index(&h->map, x, y);
    if (h->map.cells[i] != 0 || (h->obs[i] != 0) == occupied) {
        return 0;
    }
    h->obs[i] = occupied ? 1u : 0u;
    stamp(h, x, y, occupied ? 1 : -1);
    return 1;
}

/* Clears the observed cells a ray crosses before distance `len`. */
static size_t clear_ray(hyb_planner_t *h, double x, double y, double dx, double dy, double len)
{
    const grid_t *g = &h->map;
    double res = g->resolution;
    double px = (x - g->origin_x) / res, py = (y - g->origin_y) / res;
    int32_t ix = (int32_t)floor(px), iy = (int32_t)floor(py);
    int32_t sx = dx > 0.0 ? 1 : -1, sy = dy > 0.0 ? 1 : -1;
    double tdx = dx != 0.0 ? 1.0 / fabs(dx) : INFINITY;
    double tdy = dy != 0.0 ? 1.0 / fabs(dy) : INFINITY;
    double tmx = dx > 0.0 ? (ix + 1 - px) * tdx : (dx < 0.0 ? (px - ix) * tdx : INFINITY);
    double tmy = dy > 0.0 ? (iy + 1 - py) * tdy : (dy < 0.0 ? (py - iy) * tdy : INFINITY);
    double limit = len / res;
    size_t changed = 0;
    size_t max_steps = (size_t)(2.0 * limit) + 4u;
    for (size_t s = 0; s < max_steps; s++) {
        double texit = fmin(tmx, tmy);
        if (texit >= limit) {
            break; /* the hit (or the range end) is in this cell */
        }
        if (grid_in_bounds(g, ix, iy) && h->hit[cell_index(g, ix, iy)] != h->scan_no) {
            changed += set_observed(h, ix, iy, false);
        }
        if (tmx < tmy) {
            tmx += tdx;
            ix += sx;
        } else {
            tmy += tdy;
            iy += sy;
        }
    }
    return changed;
}

size_t hyb_observe(hyb_planner_t *h, double x, double y, const double *ranges, size_t n_rays,
                   double max_range)
{
    size_t changed = 0;
    if (ranges == NULL || n_rays == 0) {
        return 0;
    }
    /* First the cells this scan returns from, so that a ray grazing one of
     * them does not clear it; then the clearing; then the returns. */
    h->scan_no++;
    double eps = h->map.resolution * 1e-3;
    for (int pass = 0; pass < 3; pass++) {
        for (size_t i = 0; i < n_rays; i++) {
            double a = 2.0 * M_PI * (double)i / (double)n_rays;
            if (pass == 1) {
                changed += clear_ray(h, x, y, cos(a), sin(a), fmin(ranges[i], max_range));
                continue;
            }
            if (!(ranges[i] < max_range)) {
                continue;
            }
            double r = ranges[i] + eps;
            grid_cell_t c;
            if (grid_world_to_cell(&h->map, x + r * cos(a), y + r * sin(a), &c) != PLAN_OK) {
                continue;
            }
            if (pass == 0) {
                h->hit[cell_index(&h->map, c.x, c.y)] = h->scan_no;
            } else {
                changed += set_observed(h, c.x, c.y, true);
            }
        }
    }
    if (changed != 0) {
        h->dirty = true;
    }
    return changed;
}

/* ---- moves -------------------------------------------------------------- */

/* True when the segment, sampled every half cell, crosses no obstacle cell
 * (static or observed; not the inflation around them). */
static bool segment_crosses_nothing(const hyb_planner_t *h, double x0, double y0, double x1,
                                    double y1)
{
    const grid_t *g = &h->map;
    double len = hypot(x1 - x0, y1 - y0);
    size_t n = (size_t)ceil(len / (0.5 * g->resolution)) + 1u;
    for (size_t i = 0; i <= n; i++) {
        double s = (double)i / (double)n;
        grid_cell_t c;
        if (grid_world_to_cell(g, x0 + s * (x1 - x0), y0 + s * (y1 - y0), &c) != PLAN_OK) {
            return false;
        }
        size_t k = cell_index(g, c.x, c.y);
        if (g->cells[k] != 0 || h->obs[k] != 0) {
            return false;
        }
    }
    return true;
}

static double point_segment(double px, double py, double x0, double y0, double x1, double y1)
{
    double vx = x1 - x0, vy = y1 - y0;
    double l2 = vx * vx + vy * vy;
    double s = l2 > 0.0 ? ((px - x0) * vx + (py - y0) * vy) / l2 : 0.0;
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    return hypot(px - (x0 + s * vx), py - (y0 + s * vy));
}

/* Least distance from (x, y) to a blocked cell of the static map (as a
 * square; the map border counts), capped at cap. */
static double static_clearance(const hyb_planner_t *h, double x, double y, double cap)
{
    world_t w = {&h->map, NULL, 0, 0.0};
    return world_clearance(&w, x, y, cap);
}

bool hyb_move_clear(const hyb_planner_t *h, double x0, double y0, double x1, double y1,
                    const double *ranges, size_t n_rays, double max_range)
{
    grid_cell_t c;
    if (grid_world_to_cell(&h->map, x1, y1, &c) != PLAN_OK) {
        return false;
    }
    const double need = h->p.robot_radius + h->p.safety_margin;
    /* The static map is known exactly: sample the move every half cell. A
     * move starting closer than `need` may not get any closer. */
    double c0 = static_clearance(h, x0, y0, need);
    double len = hypot(x1 - x0, y1 - y0);
    size_t ns = (size_t)ceil(len / (0.5 * h->map.resolution)) + 1u;
    for (size_t i = 1; i <= ns; i++) {
        double f = (double)i / (double)ns;
        double cs = static_clearance(h, x0 + f * (x1 - x0), y0 + f * (y1 - y0), need);
        if (cs < fmin(need, c0) - 1e-9) {
            return false;
        }
    }
    for (size_t i = 0; ranges != NULL && i < n_rays; i++) {
        if (!(ranges[i] < max_range)) {
            continue;
        }
        double a = 2.0 * M_PI * (double)i / (double)n_rays;
        double qx = x0 + ranges[i] * cos(a), qy = y0 + ranges[i] * sin(a);
        double d = point_segment(qx, qy, x0, y0, x1, y1);
        /* A return already closer than `need` may not get any closer. */
        double limit = fmin(need, ranges[i]) - 1e-9;
        if (d < limit) {
            return false;
        }
    }
    return true;
}

/* ---- planning ----------------------------------------------------------- */

static bool coarse_free(const grid_t *g, int32_t k, int32_t x, int32_t y)
{
    int32_t bx = (x / k) * k, by = (y / k) * k;
    for (int32_t cy = by; cy < by + k && cy < g->height; cy++) {
        for (int32_t cx = bx; cx < bx + k && cx < g->width; cx++) {
            if (g->cells[cell_index(g, cx, cy)] != 0) {
                return false;
            }
        }
    }
    return true;
}

/* The nearest cell to `from` (within r_s) usable as a search endpoint:
 * its coarse cell free and, when `line` is set, reachable in a straight
 * move from `from` in the known configuration space. */
static bool alt_cell(const hyb_planner_t *h, grid_cell_t from, bool line, int skip,
                     grid_cell_t *out)
{
    const grid_t *g = &h->known;
    int found = 0;
    double fx, fy;
    grid_cell_to_world(g, from, &fx, &fy);
    for (size_t k = 1; k < h->n_ring; k++) {
        grid_cell_t c = {from.x + h->ring[k].dx, from.y + h->ring[k].dy};
        if (grid_blocked(g, c.x, c.y) || !coarse_free(g, h->p.scale, c.x, c.y)) {
            continue;
        }
        if (line) {
            double cx, cy;
            grid_cell_to_world(g, c, &cx, &cy);
            if (!segment_crosses_nothing(h, fx, fy, cx, cy)) {
                continue;
            }
        }
        if (found++ == skip) {
            *out = c;
            return true;
        }
    }
    return false;
}

static int replan(hyb_planner_t *h, double x, double y, double t, hyb_why_t why)
{
    double t0 = plan_now_ms();
    hyb_plan_t ev;
    memset(&ev, 0, sizeof(ev));
    ev.t = t;
    ev.x = x;
    ev.y = y;
    ev.why = why;
    grid_cell_t start;
    int st = grid_world_to_cell(&h->map, x, y, &start) == PLAN_OK ? PLAN_OK : PLAN_ESTART_OUTSIDE;
    grid_cell_t goal = h->goal_cell;
    int start_try = 0, goal_try = 0;
    grid_cell_t s = start, g = goal;
    plan_search_fn search = searches[h->p.search];
    while (st == PLAN_OK) {
        st = plan_downscaled(&h->known, h->p.scale, search, s, g, h->ws, &h->path);
        ev.expanded += h->path.expanded;
        ev.time_ms += h->path.time_ms;
        if (st == PLAN_ESTART_BLOCKED && start_try < HYB_ALT_TRIES &&
            alt_cell(h, start, true, start_try++, &s)) {
            st = PLAN_OK;
            continue;
        }
        if (st == PLAN_EGOAL_BLOCKED && goal_try < HYB_ALT_TRIES &&
            alt_cell(h, goal, false, goal_try++, &g)) {
            st = PLAN_OK;
            continue;
        }
        break;
    }
    ev.status = st;
    h->has_path = st == PLAN_OK;
    h->prog = 0;
    h->dirty = false;
    if (h->has_path) {
        ev.length_m = h->path.length_m;
        ev.n_cells = h->path.n;
    }
    ev.wall_ms = plan_now_ms() - t0;
    if (h->n_plans == h->cap_plans) {
        size_t cap = h->cap_plans ? 2 * h->cap_plans : 8;
        hyb_plan_t *np = realloc(h->plans, cap * sizeof(*np));
        if (np == NULL) {
            return PLAN_ENOMEM;
        }
        h->plans = np;
        h->cap_plans = cap;
    }
    h->plans[h->n_plans++] = ev;
    return st;
}

static bool path_blocked_from(const hyb_planner_t *h, size_t from)
{
    for (size_t i = from; i < h->path.n; i++) {
        if (grid_blocked(&h->known, h->path.cells[i].x, h->path.cells[i].y)) {
            return true;
        }
    }
    return false;
}

/* Index of the path point nearest (x, y), searched from h->prog over 2 r_s
 * of path length (at least one point). */
static size_t nearest_on_path(const hyb_planner_t *h, double x, double y, double *dist)
{
    const double *xy = h->path.xy;
    size_t best = h->prog;
    double bd = INFINITY, along = 0.0;
    for (size_t i = h->prog; i < h->path.n; i++) {
        if (i > h->prog) {
            along += hypot(xy[2 * i] - xy[2 * i - 2], xy[2 * i + 1] - xy[2 * i - 1]);
            if (along > 2.0 * h->p.r_s + h->map.resolution) {
                break;
            }
        }
        double d = hypot(xy[2 * i] - x, xy[2 * i + 1] - y);
        if (d < bd) {
            bd = d;
            best = i;
        }
    }
    *dist = bd;
    return best;
}

/* Where the path leaves the circle of radius r around (x, y), after index
 * j. Returns false when the path ends inside the circle (*ox, *oy then is
 * its last point). */
static bool crossing(const hyb_planner_t *h, size_t j, double x, double y, double r, double *ox,
                     double *oy)
{
    const double *xy = h->path.xy;
    for (size_t k = j + 1; k < h->path.n; k++) {
        double x1 = xy[2 * k], y1 = xy[2 * k + 1];
        if (hypot(x1 - x, y1 - y) < r) {
            continue;
        }
        double x0 = xy[2 * k - 2], y0 = xy[2 * k - 1];
        /* Solve |p0 + s (p1 - p0) - c| = r for s in [0, 1]. */
        double vx = x1 - x0, vy = y1 - y0, fx = x0 - x, fy = y0 - y;
        double a = vx * vx + vy * vy, b = 2.0 * (fx * vx + fy * vy), c = fx * fx + fy * fy - r * r;
        double disc = fmax(0.0, b * b - 4.0 * a * c);
        double s = a > 0.0 ? (-b + sqrt(disc)) / (2.0 * a) : 1.0;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        *ox = x0 + s * vx;
        *oy = y0 + s * vy;
        return true;
    }
    *ox = xy[2 * (h->path.n - 1)];
    *oy = xy[2 * (h->path.n - 1) + 1];
    return false;
}

/* A replan that fails for one of these is an error of hyb_next(); any other
 * failure (no path, no usable start or goal) is the decision HYB_NEXT_NOPATH. */
static bool replan_error(int st)
{
    return st == PLAN_ENOMEM || st == PLAN_EINVAL;
}

/* Shared by the hybrid and the A* follower: (re)plans when there is no path,
 * when a scan has shown an obstacle on the rest of it, or when the robot has
 * left it, and finds the path point *j nearest the robot (*dist away).
 * *what is HYB_NEXT_OK with a path, HYB_NEXT_NOPATH without one. */
static int track_path(hyb_planner_t *h, double x, double y, double t, hyb_next_t *what, size_t *j,
                      double *dist)
{
    *what = HYB_NEXT_NOPATH;
    if (!h->has_path || (h->dirty && path_blocked_from(h, h->prog))) {
        int st = replan(h, x, y, t, h->has_path ? HYB_WHY_BLOCKED : HYB_WHY_INITIAL);
        if (st != PLAN_OK) {
            return replan_error(st) ? st : PLAN_OK;
        }
    }
    h->dirty = false;
    *j = nearest_on_path(h, x, y, dist);
    if (*dist > h->p.r_s + h->map.resolution) {
        int st = replan(h, x, y, t, HYB_WHY_DEVIATION);
        if (st != PLAN_OK) {
            return replan_error(st) ? st : PLAN_OK;
        }
        *j = nearest_on_path(h, x, y, dist);
    }
    *what = HYB_NEXT_OK;
    return PLAN_OK;
}

/* FAHP over the half-circle centred on `ahead`, O1 towards (ox, oy). */
static int fahp_choose(hyb_planner_t *h, double x, double y, double ahead, double ox, double oy,
                       const double *ranges, size_t n_rays, double max_range, hyb_next_t *what,
                       double *sx, double *sy)
{
    size_t n;
    int st = cand_generate(x, y, ahead, h->p.r_s, h->p.dtheta_deg, h->cand, CAND_MAX, &n);
    if (st != PLAN_OK) {
        return st;
    }
    double free_range = h->p.r_s + h->p.robot_radius;
    double margin = h->p.robot_radius > 0.0 ? h->p.robot_radius : h->map.resolution;
    for (size_t i = 0; i < n; i++) {
        cand_t *c = &h->cand[i];
        c->blocked = !hyb_move_clear(h, x, y, c->x, c->y, ranges, n_rays, max_range);
        c->raw[0] = obj_closeness(c->x, c->y, ox, oy);
        c->raw[1] = ranges != NULL ? obj_safety(ranges, n_rays, c->angle, h->p.r_s,
                                                fmin(free_range, max_range - 1e-9), margin)
                                   : OBJ_SM_MAX;
        c->raw[2] = obj_rotation(c->x, c->y, h->gx, h->gy, ahead);
    }
    size_t best;
    st = cand_select(h->cand, n, h->p.weights, &best);
    if (st == PLAN_EBLOCKED) {
        *what = HYB_NEXT_BLOCKED;
        return PLAN_OK;
    }
    if (st != PLAN_OK) {
        return st;
    }
    *sx = h->cand[best].x;
    *sy = h->cand[best].y;
    *what = HYB_NEXT_OK;
    return PLAN_OK;
}

static int next_hybrid(hyb_planner_t *h, double x, double y, double t, const double *ranges,
                       size_t n_rays, double max_range, hyb_next_t *what, double *sx, double *sy)
{
    size_t j;
    double dist;
    int st = track_path(h, x, y, t, what, &j, &dist);
    if (st != PLAN_OK || *what != HYB_NEXT_OK) {
        return st;
    }
    h->prog = j;
    double ox, oy;
    if (!crossing(h, j, x, y, h->p.r_s, &ox, &oy)) {
        /* The path ends inside the circle: aim at the goal. */
        ox = h->gx;
        oy = h->gy;
    }
    double ahead = atan2(oy - y, ox - x);
    return fahp_choose(h, x, y, ahead, ox, oy, ranges, n_rays, max_range, what, sx, sy);
}

static int next_fahp(hyb_planner_t *h, double x, double y, const double *ranges, size_t n_rays,
                     double max_range, hyb_next_t *what, double *sx, double *sy)
{
    double ahead = h->has_dir ? h->last_dir : atan2(h->gy - y, h->gx - x);
    int st = fahp_choose(h, x, y, ahead, h->gx, h->gy, ranges, n_rays, max_range, what, sx, sy);
    if (st == PLAN_OK && *what == HYB_NEXT_OK) {
        h->last_dir = atan2(*sy - y, *sx - x);
        h->has_dir = true;
    }
    return st;
}

static int next_astar(hyb_planner_t *h, double x, double y, double t, hyb_next_t *what, double *sx,
                      double *sy)
{
    size_t j;
    double dist;
    int st = track_path(h, x, y, t, what, &j, &dist);
    if (st != PLAN_OK || *what != HYB_NEXT_OK) {
        return st;
    }
    const double *xy = h->path.xy;
    size_t n = h->path.n;
    if (dist > 1e-9 || j + 1 >= n) {
        /* Off the path's points (the start, or an alternative start): go to
         * the nearest one first; at the end, go to the goal. */
        if (j + 1 >= n && dist <= 1e-9) {
            *sx = h->gx;
            *sy = h->gy;
        } else {
            *sx = xy[2 * j];
            *sy = xy[2 * j + 1];
        }
        h->prog = j;
        return PLAN_OK;
    }
    /* Along the path to its next corner, at most r_s of path length. */
    double dx0 = xy[2 * j + 2] - xy[2 * j], dy0 = xy[2 * j + 3] - xy[2 * j + 1];
    double along = 0.0;
    size_t k = j + 1;
    for (; k + 1 < n; k++) {
        along += hypot(xy[2 * k] - xy[2 * k - 2], xy[2 * k + 1] - xy[2 * k - 1]);
        double dx = xy[2 * k + 2] - xy[2 * k], dy = xy[2 * k + 3] - xy[2 * k + 1];
        if (along >= h->p.r_s || dx != dx0 || dy != dy0) {
            break;
        }
    }
    *sx = xy[2 * k];
    *sy = xy[2 * k + 1];
    h->prog = k;
    return PLAN_OK;
}

int hyb_next(hyb_planner_t *h, double x, double y, double t, const double *ranges, size_t n_rays,
             double max_range, hyb_next_t *what, double *sx, double *sy)
{
    if (what != NULL) {
        *what = HYB_NEXT_BLOCKED;
    }
    if (h == NULL || what == NULL || sx == NULL || sy == NULL || !isfinite(x) || !isfinite(y) ||
        !isfinite(t)) {
        return PLAN_EINVAL;
    }
    if (hypot(h->gx - x, h->gy - y) <= h->p.goal_tol) {
        *what = HYB_NEXT_AT_GOAL;
        return PLAN_OK;
    }
    if (ranges == NULL) {
        n_rays = 0;
    }
    if (h->p.method != HYB_ASTAR && hypot(h->gx - x, h->gy - y) <= h->p.r_s &&
        hyb_move_clear(h, x, y, h->gx, h->gy, ranges, n_rays, max_range)) {
        *sx = h->gx;
        *sy = h->gy;
        *what = HYB_NEXT_OK;
        return PLAN_OK;
    }
    int st;
    switch (h->p.method) {
    case HYB_HYBRID:
        st = next_hybrid(h, x, y, t, ranges, n_rays, max_range, what, sx, sy);
        break;
    case HYB_FAHP:
        st = next_fahp(h, x, y, ranges, n_rays, max_range, what, sx, sy);
        break;
    default:
        st = next_astar(h, x, y, t, what, sx, sy);
        break;
    }
    if (st != PLAN_OK) {
        *what = HYB_NEXT_BLOCKED;
    }
    return st;
}
