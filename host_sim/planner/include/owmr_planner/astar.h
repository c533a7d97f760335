/**
 * @file astar.h
 * @brief Optimal 8-connected grid search: A* and the shared path/workspace types.
 *
 * Moves: the 8 neighbours, cost 1 for a straight step and sqrt(2) for a
 * diagonal step (in cells; length_m multiplies by the resolution). No corner
 * cutting: a diagonal step from (x, y) to (x+dx, y+dy) is allowed only when
 * both (x+dx, y) and (x, y+dy) are free, so the robot's square never grazes
 * an obstacle corner.
 *
 * Heuristic: octile distance h = max(|dx|,|dy|) + (sqrt(2)-1)*min(|dx|,|dy|),
 * admissible and consistent for these moves, so the first expansion of the
 * goal gives an optimal path.
 *
 * Tie-breaking (documented, deterministic): the open list is a binary
 * min-heap ordered by f = g + h; among equal f the node with the LARGER g
 * (smaller h, nearer the goal) is expanded first; remaining ties are decided by
 * the heap's own order, which depends only on the input. Neighbours are
 * generated in the order E, N, W, S, NE, NW, SW, SE, and a neighbour's parent
 * changes only on a strictly smaller g. So the same input gives the same path.
 *
 * Memory: one workspace (plan_ws_t) holds flat arrays sized to the grid
 * (g, parent, heap, heap position, a generation stamp per cell); it is
 * allocated once and reused by later calls on grids of the same or smaller
 * size, with no allocation per node and no clearing between calls.
 */
#ifndef OWMR_PLANNER_ASTAR_H
#define OWMR_PLANNER_ASTAR_H

#include <stddef.h>
#include <stdint.h>

#include "owmr_planner/grid.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PLAN_SQRT2 1.41421356237309504880

/** A planned path: cells from the start cell to the goal cell, both included. */
typedef struct {
    grid_cell_t *cells; /**< n cells, each an 8-neighbour of the previous one */
    double *xy;         /**< 2*n doubles: map-frame cell centres, metres (x0,y0,x1,y1,...) */
    size_t n;           /**< number of cells (1 when start == goal) */
    size_t cap;         /**< allocated capacity of cells/xy, in cells */
    double cost;        /**< path cost in cells: straight steps + sqrt(2) * diagonal steps */
    double length_m;    /**< cost * resolution of the grid searched at full resolution */
    uint64_t expanded;  /**< nodes taken off the open list and expanded */
    double time_ms;     /**< wall time of the search (monotonic clock), ms */
} plan_path_t;

/** Zeroes a path (no allocation). */
void plan_path_init(plan_path_t *p);

/** Releases a path's arrays and zeroes it. */
void plan_path_free(plan_path_t *p);

/**
 * Recomputes p->xy from p->cells on grid g, and p->cost / p->length_m from
 * the steps (straight 1, diagonal sqrt(2), any other step its Euclidean
 * length). Used after building or remapping a path.
 */
void plan_path_finish(plan_path_t *p, const grid_t *g);

/** Opaque search workspace (flat arrays, reused between calls). */
typedef struct plan_ws plan_ws_t;

/**
 * Allocates an empty workspace (arrays grow on first use).
 * @return the workspace, or NULL when out of memory (its only failure, so a
 *         pointer rather than a status: the Python bindings call it too).
 */
plan_ws_t *plan_ws_create(void);

/** Releases a workspace; NULL is allowed. */
void plan_ws_destroy(plan_ws_t *ws);

/**
 * Checks start and goal against grid g: PLAN_ESTART_OUTSIDE,
 * PLAN_ESTART_BLOCKED, PLAN_EGOAL_OUTSIDE, PLAN_EGOAL_BLOCKED or PLAN_OK.
 */
int plan_check_endpoints(const grid_t *g, grid_cell_t start, grid_cell_t goal);

/**
 * A* from start to goal on g (see the file comment for moves, heuristic and
 * tie-breaking). ws may be NULL (a temporary workspace is used).
 * On success fills *out (previous contents are released/reused):
 * cells, xy, n, cost, length_m, expanded, time_ms.
 * @return PLAN_OK, PLAN_EINVAL, PLAN_ENOMEM, PLAN_ESTART_OUTSIDE,
 *         PLAN_ESTART_BLOCKED, PLAN_EGOAL_OUTSIDE, PLAN_EGOAL_BLOCKED,
 *         PLAN_ENOPATH (out->expanded still tells the work done).
 */
int astar_plan(const grid_t *g, grid_cell_t start, grid_cell_t goal, plan_ws_t *ws,
               plan_path_t *out);

/**
 * A* between two map-frame points (metres): converts them with
 * grid_world_to_cell() and calls astar_plan().
 * @return as astar_plan(); a point outside the grid gives PLAN_ESTART_OUTSIDE
 *         / PLAN_EGOAL_OUTSIDE.
 */
int astar_plan_world(const grid_t *g, double sx, double sy, double gx, double gy, plan_ws_t *ws,
                     plan_path_t *out);

/** Signature shared by the optimal grid searches (astar_plan, jps_plan). */
typedef int (*plan_search_fn)(const grid_t *g, grid_cell_t start, grid_cell_t goal, plan_ws_t *ws,
                              plan_path_t *out);

/**
 * The paper's downscaled planning: coarse = grid_downscale(g, k), search the
 * coarse grid with `search` from the coarse cells holding start and goal, then
 * map the coarse path back to full resolution: start cell -> representative
 * fine cell of each coarse cell (centre of its part inside the map; skipped
 * for the first and last coarse cell of a path of two or more) -> goal cell,
 * consecutive cells joined by diagonal-then-straight 8-connected steps that
 * stay inside the (all-free) coarse cells, so the fine path never passes a
 * blocked fine cell nor cuts a corner. k == 1 is the plain search.
 * out->cost/length_m are those of the fine path on g; expanded and time_ms
 * cover downscaling, search and mapping back.
 * @return as astar_plan(), and PLAN_EINVAL for k < 1 or a NULL search; a
 *         start/goal whose coarse cell is blocked gives PLAN_ESTART_BLOCKED /
 *         PLAN_EGOAL_BLOCKED.
 */
int plan_downscaled(const grid_t *g, int32_t k, plan_search_fn search, grid_cell_t start,
                    grid_cell_t goal, plan_ws_t *ws, plan_path_t *out);

#ifdef __cplusplus
}
#endif

#endif /* OWMR_PLANNER_ASTAR_H */
