/* The known map of a planner instance: the static map plus the cells its
 * scans returned from, cleared again where later rays pass (hyb_observe()),
 * inflated incrementally by the path radius. Returns from the other robots
 * whose states it knows (hyb_set_others()) are not obstacles of the map. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "local_internal.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Adds (+1) or removes (-1) observed cell (x, y) from the inflation counts. */
static void stamp(hyb_planner_t *h, int32_t x, int32_t y, int delta)
{
    for (size_t k = 0; k < h->n_disk; k++) {
        int32_t cx = x + h->disk[k].dx, cy = y + h->disk[k].dy;
        if (!grid_in_bounds(&h->map, cx, cy)) {
            continue;
        }
        size_t i = hyb_cell_index(&h->map, cx, cy);
        h->cnt[i] = (uint16_t)(h->cnt[i] + delta);
        h->known.cells[i] = (uint8_t)(h->base.cells[i] != 0 || h->cnt[i] != 0);
    }
}

static size_t set_observed(hyb_planner_t *h, int32_t x, int32_t y, bool occupied)
{
    if (!grid_in_bounds(&h->map, x, y)) {
        return 0;
    }
    size_t i = hyb_cell_index(&h->map, x, y);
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
        if (grid_in_bounds(g, ix, iy) && h->hit[hyb_cell_index(g, ix, iy)] != h->scan_no) {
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

/* True when the return at (px, py) is on another robot that moves
 * (hyb_set_others(): faster than HYB_OTHER_MOVING_SPEED), within its radius
 * and two cells of its shared position. A robot that stands is an
 * obstacle. */
static bool on_other_robot(const hyb_planner_t *h, double px, double py)
{
    for (size_t i = 0; i < h->n_others; i++) {
        const hyb_other_t *o = &h->others[i];
        bool moving = hypot(o->vx, o->vy) > HYB_OTHER_MOVING_SPEED;
        if (moving && hypot(px - o->x, py - o->y) <= o->radius + 2.0 * h->map.resolution) {
            return true;
        }
    }
    return false;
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
            double px = x + r * cos(a), py = y + r * sin(a);
            grid_cell_t c;
            if (grid_world_to_cell(&h->map, px, py, &c) != PLAN_OK || on_other_robot(h, px, py)) {
                continue;
            }
            if (pass == 0) {
                h->hit[hyb_cell_index(&h->map, c.x, c.y)] = h->scan_no;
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

/* True when the segment, sampled every half cell, crosses no obstacle cell
 * (static or observed; not the inflation around them). */
bool hyb_segment_crosses_nothing(const hyb_planner_t *h, double x0, double y0, double x1, double y1)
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
        size_t k = hyb_cell_index(g, c.x, c.y);
        if (g->cells[k] != 0 || h->obs[k] != 0) {
            return false;
        }
    }
    return true;
}
