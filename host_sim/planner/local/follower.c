/* The A* path follower of the comparisons: sub-goals along the grid path
 * (inflated by hyb_path_radius()), corner to corner, at most r_s apart. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "local_internal.h"

int hyb_next_astar(hyb_planner_t *h, double x, double y, double t, hyb_next_t *what, double *sx,
                   double *sy)
{
    size_t j;
    double dist;
    int st = hyb_track_path(h, x, y, t, what, &j, &dist);
    if (st != PLAN_OK || *what != HYB_NEXT_OK) {
        return st;
    }
    const double *xy = h->path.xy;
    size_t n = h->path.n;
    /* The path keeps radius + margin + half a cell diagonal from every
     * obstacle square (hyb_path_radius()); a robot that is off the path by
     * at most the excess over its radius drives on along it, its straight
     * move to the next corner staying within that distance of the path's
     * run to it, so at least its radius from every obstacle. */
    const double on_path = hyb_path_radius(&h->p, h->map.resolution) - h->p.robot_radius;
    if (dist > on_path || j + 1 >= n) {
        /* Off the path (an alternative start, or driven off it): go to the
         * nearest point first; at the end, go to the goal. */
        if (j + 1 >= n && dist <= on_path) {
            *sx = h->gx;
            *sy = h->gy;
        } else {
            *sx = xy[2 * j];
            *sy = xy[2 * j + 1];
        }
        h->prog = j;
        return PLAN_OK;
    }
    /* Along the path to its next corner, at most r_s of path length. A
     * corner is where the step between cells changes: compared on the
     * cells, as the centres' coordinates differ in their last bits. */
    const grid_cell_t *c = h->path.cells;
    const int32_t dx0 = c[j + 1].x - c[j].x, dy0 = c[j + 1].y - c[j].y;
    double along = 0.0;
    size_t k = j + 1;
    for (; k + 1 < n; k++) {
        along += hypot(xy[2 * k] - xy[2 * k - 2], xy[2 * k + 1] - xy[2 * k - 1]);
        if (along >= h->p.r_s || c[k + 1].x - c[k].x != dx0 || c[k + 1].y - c[k].y != dy0) {
            break;
        }
    }
    *sx = xy[2 * k];
    *sy = xy[2 * k + 1];
    h->prog = k;
    return PLAN_OK;
}
