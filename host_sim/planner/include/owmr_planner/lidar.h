/**
 * @file lidar.h
 * @brief The true world of a simulated run (static map plus obstacles that
 *        appear, optionally moving) and the simulated 2-D LiDAR that senses it.
 *
 * The planner never reads the obstacles of the world directly: it sees them
 * only through lidar_scan(). The run's bookkeeping (clearance, collisions)
 * uses world_clearance().
 *
 * Ray casting on the grid walks the cells the ray crosses (Amanatides-Woo);
 * the range is the distance at which the ray enters the first blocked cell,
 * cells outside the map counting as blocked. Obstacle shapes are intersected
 * analytically. Ranges are capped at the sensor range (no hit = range).
 */
#ifndef OWMR_PLANNER_LIDAR_H
#define OWMR_PLANNER_LIDAR_H

#include <stdbool.h>
#include <stddef.h>

#include "owmr_planner/grid.h"

/** Shapes of obstacles, chosen by enum. */
typedef enum {
    WORLD_CIRCLE = 0, /**< Disc: centre and radius. */
    WORLD_RECT,       /**< Axis-aligned rectangle: centre and size. */
    WORLD_SHAPE_COUNT /**< Sentinel. */
} world_shape_t;

/** An obstacle that appears during a run. */
typedef struct {
    world_shape_t shape; /**< Shape. */
    double x;            /**< Centre at the appear time, m. */
    double y;            /**< Centre at the appear time, m. */
    double radius;       /**< WORLD_CIRCLE: radius, m. */
    double w;            /**< WORLD_RECT: size along x, m. */
    double h;            /**< WORLD_RECT: size along y, m. */
    double vx;           /**< Velocity after it appears, m/s. */
    double vy;           /**< Velocity after it appears, m/s. */
    double appear;       /**< Time it appears, s (0: there from the start). */
    double vanish;       /**< Time it disappears, s; infinity for never. */
} world_obstacle_t;

/** The true world at time t. */
typedef struct {
    const grid_t *map;           /**< Static map (not inflated). */
    const world_obstacle_t *obs; /**< Obstacles, may be NULL when n_obs == 0. */
    size_t n_obs;                /**< Number of obstacles. */
    double t;                    /**< Current time, s. */
} world_t;

/** True when obstacle o exists at time t; its centre then goes to (*x, *y). */
bool world_obstacle_at(const world_obstacle_t *o, double t, double *x, double *y);

/**
 * Distance from (x, y) to the nearest obstacle surface of the world at w->t
 * (blocked map cells as squares, map border included, and obstacles),
 * capped at @p cap. 0 inside an obstacle.
 */
double world_clearance(const world_t *w, double x, double y, double cap);

/**
 * Simulated LiDAR: n_rays rays, ray i at map-frame angle 2*pi*i/n_rays,
 * from (x, y) at time w->t. ranges[i] is the distance to the first surface,
 * or @p range when nothing is hit within range.
 * @return PLAN_OK, or PLAN_EINVAL (n_rays == 0, range not finite and > 0,
 *         w or ranges NULL).
 */
int lidar_scan(const world_t *w, double x, double y, double range, size_t n_rays, double *ranges);

/** Range along one ray of direction (dx, dy) (unit vector) from (x, y). */
double lidar_ray(const world_t *w, double x, double y, double dx, double dy, double range);

#endif /* OWMR_PLANNER_LIDAR_H */
