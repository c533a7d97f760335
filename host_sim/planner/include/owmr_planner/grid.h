/**
 * @file grid.h
 * @brief Occupancy grid, frames, configuration-space inflation, downscaling.
 *
 * A grid is a flat, row-major array of cells, one byte each (0 free,
 * 1 blocked). Row 0 is the BOTTOM row of the map, so cell (x, y) grows with
 * the map frame's axes: y points up, as in ROS. (The map image has its top
 * row first; map_load() flips it.)
 *
 * Frames: `origin_x, origin_y` is the pose of the lower-left corner of cell
 * (0, 0) in the map frame, as the ROS map_server `origin` field defines it;
 * cell (x, y) covers [origin_x + x*res, origin_x + (x+1)*res) and its centre
 * is origin + (x + 0.5, y + 0.5) * res. A non-zero origin yaw is rejected by
 * map_load() (see map.h).
 *
 * Errors, for the whole planner library (every header under owmr_planner/):
 * every fallible function returns an int status, PLAN_OK (0) or a negative
 * plan_status_t, and plan_strerror() gives its message. A value a function
 * computes (a count, an index, a weight) goes to an out-parameter. Functions
 * that read files or run scenarios also take a detail buffer of
 * PLAN_DETAIL_LEN chars that they fill with the context of a failure (file,
 * line, key, value) for the caller to print; the library itself never
 * prints. Functions documented without a status cannot fail (or return a
 * plain predicate, a count or a name).
 */
#ifndef OWMR_PLANNER_GRID_H
#define OWMR_PLANNER_GRID_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Status codes of the planner library: 0 or negative. */
typedef enum {
    PLAN_OK = 0,
    PLAN_EINVAL = -1,         /**< bad argument (NULL, size <= 0, k < 1 ...) */
    PLAN_ENOMEM = -2,         /**< allocation failed or grid too large */
    PLAN_EMAP = -3,           /**< map file unreadable or malformed */
    PLAN_ESTART_OUTSIDE = -4, /**< start is outside the map */
    PLAN_ESTART_BLOCKED = -5, /**< start cell is an obstacle (after inflation) */
    PLAN_EGOAL_OUTSIDE = -6,  /**< goal is outside the map */
    PLAN_EGOAL_BLOCKED = -7,  /**< goal cell is an obstacle (after inflation) */
    PLAN_ENOPATH = -8,        /**< goal unreachable from start */
    PLAN_ENOSYS = -9,         /**< method not available in this build */
    PLAN_EINCONSISTENT = -10, /**< AHP judgements refused: consistency ratio above the limit */
    PLAN_ESPREAD = -11,       /**< fuzzy spread d not smaller than every judgement */
    PLAN_EBLOCKED = -12,      /**< every FAHP candidate is blocked */
    PLAN_ESCENARIO = -13,     /**< scenario file unreadable or malformed */
    PLAN_ESTATUS_COUNT = 14   /**< number of codes (sentinel, not a status) */
} plan_status_t;

/** Message for a status code ("unknown status" for anything else). */
const char *plan_strerror(int status);

/** Size of the error-detail buffers (map_load(), scenario_load(), plan methods ...). */
#define PLAN_DETAIL_LEN 512

/** A cell index pair; x is the column, y the row counted from the bottom. */
typedef struct {
    int32_t x;
    int32_t y;
} grid_cell_t;

/** Occupancy grid. `cells` is owned by the grid (grid_free releases it). */
typedef struct {
    int32_t width;     /**< cells along x */
    int32_t height;    /**< cells along y */
    double resolution; /**< metres per cell side, > 0 */
    double origin_x;   /**< map-frame x of the lower-left corner of cell (0,0), m */
    double origin_y;   /**< map-frame y of the lower-left corner of cell (0,0), m */
    uint8_t *cells;    /**< width*height bytes, index y*width + x; 0 free, 1 blocked */
} grid_t;

/** Largest accepted width*height (2^28 cells = 256 MiB of cells). */
#define GRID_MAX_CELLS (1L << 28)

/**
 * Allocates a width x height grid, all cells free.
 * @return PLAN_OK, PLAN_EINVAL (size <= 0, resolution not finite/positive),
 *         PLAN_ENOMEM (too large or out of memory). On error *g is zeroed.
 */
int grid_init(grid_t *g, int32_t width, int32_t height, double resolution, double origin_x,
              double origin_y);

/** Releases the cells; safe on a zeroed grid and twice. */
void grid_free(grid_t *g);

/**
 * Deep copy into an uninitialised dst.
 * @return PLAN_OK, PLAN_EINVAL (src NULL or without cells), PLAN_ENOMEM.
 */
int grid_copy(grid_t *dst, const grid_t *src);

/** True when (x, y) is a cell of the grid. */
static inline bool grid_in_bounds(const grid_t *g, int32_t x, int32_t y)
{
    return x >= 0 && y >= 0 && x < g->width && y < g->height;
}

/** True when (x, y) is blocked; cells outside the grid count as blocked. */
static inline bool grid_blocked(const grid_t *g, int32_t x, int32_t y)
{
    return !grid_in_bounds(g, x, y) || g->cells[(size_t)y * (size_t)g->width + (size_t)x] != 0;
}

/** Sets one cell (ignored outside the grid). */
static inline void grid_set(grid_t *g, int32_t x, int32_t y, bool blocked)
{
    if (grid_in_bounds(g, x, y)) {
        g->cells[(size_t)y * (size_t)g->width + (size_t)x] = blocked ? 1u : 0u;
    }
}

/**
 * Map-frame point (metres) to the cell containing it.
 * @return PLAN_OK, or PLAN_EINVAL when the point is outside the grid or not finite
 *         (*c is left unchanged then).
 */
int grid_world_to_cell(const grid_t *g, double wx, double wy, grid_cell_t *c);

/** Centre of a cell in the map frame (metres). */
void grid_cell_to_world(const grid_t *g, grid_cell_t c, double *wx, double *wy);

/**
 * Configuration space: dst = src with every cell whose centre lies within
 * `radius_m` (centre-to-centre Euclidean distance <= radius_m / resolution
 * cells) of a blocked cell's centre also blocked. radius_m == 0 copies.
 * Exact squared Euclidean distance transform (Felzenszwalb-Huttenlocher),
 * O(width*height). dst must be uninitialised (it is allocated here).
 * Cells outside the map are not obstacles for inflation.
 * @return PLAN_OK, PLAN_EINVAL (radius < 0 or not finite), PLAN_ENOMEM.
 */
int grid_inflate(grid_t *dst, const grid_t *src, double radius_m);

/**
 * Conservative downscaling by an integer factor k >= 1: coarse cell (X, Y)
 * covers fine cells [X*k, X*k+k) x [Y*k, Y*k+k) clipped to the fine grid and
 * is blocked when ANY of those fine cells is blocked. The coarse grid is
 * ceil(w/k) x ceil(h/k) with resolution k*res and the same origin.
 * dst must be uninitialised.
 * @return PLAN_OK, PLAN_EINVAL (k < 1), PLAN_ENOMEM.
 */
int grid_downscale(grid_t *dst, const grid_t *src, int32_t k);

/** Number of blocked cells. */
size_t grid_count_blocked(const grid_t *g);

#ifdef __cplusplus
}
#endif

#endif /* OWMR_PLANNER_GRID_H */
