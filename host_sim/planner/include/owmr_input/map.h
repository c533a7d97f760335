/**
 * @file map.h
 * @brief Loading ROS map_server maps (YAML + PGM/PNG) into a grid_t.
 *
 * YAML keys (map_server): image (path, relative to the YAML file's folder),
 * resolution (m/pixel), origin [x, y, yaw] (pose of the lower-left pixel;
 * yaw must be 0), occupied_thresh, free_thresh, negate (0/1, true/false), and
 * optionally mode (trinary, the default, or scale/raw, read as trinary).
 * Pixel occupancy p = (255 - v) / 255 (v the grey value, the mean of RGB;
 * negate swaps to p = v / 255); p > occupied_thresh is occupied,
 * p < free_thresh is free, anything between is unknown. An alpha of 0 is
 * unknown. Unknown cells are BLOCKED in the grid (the planner only drives
 * through known free space).
 * Images: binary PGM (P5, maxval <= 65535; 16-bit values are scaled to 8 bits),
 * and PNG of any bit depth / colour type (libpng).
 *
 * Hostile input: the YAML and the image must be regular files (a FIFO, a
 * folder or a device is refused at once, never read or waited on), and an
 * image's width * height must be within a cell budget, checked from the
 * image's header before any pixel memory is allocated: MAP_MAX_CELLS_DEFAULT
 * (10^8 cells, about 0.7 GB while decoding a PNG) unless the caller gives
 * another, at most GRID_MAX_CELLS (the programs' `--max-cells N`).
 */
#ifndef OWMR_INPUT_MAP_H
#define OWMR_INPUT_MAP_H

#include <stddef.h>

#include "owmr_search/grid.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The default cell budget of map_load() and map_load_image(). */
#define MAP_MAX_CELLS_DEFAULT ((size_t)100000000u)

/**
 * Loads the map described by the YAML file at yaml_path into *g (allocated
 * here; grid_free it).
 * @return PLAN_OK; PLAN_EINVAL (yaml_path or g NULL); PLAN_EMAP (a file
 *         unreadable or malformed); PLAN_ENOMEM (image too large or out of
 *         memory, or more cells than MAP_MAX_CELLS_DEFAULT). On failure *g is
 *         zeroed and a message naming the file and the problem is written
 *         into err (if not NULL).
 */
int map_load(const char *yaml_path, grid_t *g, char err[PLAN_DETAIL_LEN]);

/**
 * map_load() with a cell budget of max_cells (1 .. GRID_MAX_CELLS) instead of
 * the default.
 * @return as map_load(); PLAN_EINVAL also for a budget out of range.
 */
int map_load_budget(const char *yaml_path, size_t max_cells, grid_t *g, char err[PLAN_DETAIL_LEN]);

/**
 * Loads only an image (PGM or PNG, by content) with the given thresholds.
 * Used by map_load(); exposed for tools and tests. Resolution 1, origin 0.
 * @return as map_load() (PLAN_EMAP also for thresholds outside
 *         0 <= free_thresh <= occupied_thresh <= 1).
 */
int map_load_image(const char *image_path, double occupied_thresh, double free_thresh, int negate,
                   grid_t *g, char err[PLAN_DETAIL_LEN]);

/** map_load_image() with a cell budget (as map_load_budget()). */
int map_load_image_budget(const char *image_path, double occupied_thresh, double free_thresh,
                          int negate, size_t max_cells, grid_t *g, char err[PLAN_DETAIL_LEN]);

/**
 * Writes an 8-bit RGB PNG of grid g (free white, blocked black), with cells of
 * `overlay` (may be NULL; same size, value 1 grey = inflated, 2 red = path,
 * 3 green = start, 4 blue = goal) drawn on top. Row 0 of the grid is the
 * bottom row of the picture.
 * @return PLAN_OK; PLAN_EINVAL (no file name or grid); PLAN_EMAP (the file
 *         cannot be written); PLAN_ENOMEM; err (if not NULL) says why.
 */
int map_write_png(const char *png_path, const grid_t *g, const uint8_t *overlay,
                  char err[PLAN_DETAIL_LEN]);

#ifdef __cplusplus
}
#endif

#endif /* OWMR_INPUT_MAP_H */
