/**
 * @file hybrid.h
 * @brief The A*-FAHP hybrid planner (paper section 4.3, Fig. 6), FAHP alone,
 *        and the A* path follower they are compared with.
 *
 * A planner instance keeps the map AS NOW KNOWN: the static map plus the
 * obstacle cells its LiDAR scans have shown (hyb_observe()). Cells a later
 * ray passes through are cleared again, so an obstacle that moves on leaves
 * no trail. The known map is inflated by the robot radius like the static
 * one (configuration space). The planner never sees the scenario's
 * obstacles, only the scans.
 *
 * Hybrid (HYB_HYBRID), one decision per call of hyb_next():
 *  1. Without a reference path, or when a scan has shown an obstacle on the
 *     rest of the path (reason HYB_WHY_BLOCKED), A* plans one on the known
 *     map downscaled by `scale` (plan_downscaled()).
 *  2. The reference point is where the path leaves the sensing circle of
 *     radius r_s around the robot (the first crossing after the path point
 *     nearest the robot, searched within 2 r_s of path length ahead of the
 *     progress made so far). When the circle no longer meets the path (the
 *     robot is more than r_s plus one cell from its nearest point), A*
 *     replans from the robot's position (reason HYB_WHY_DEVIATION).
 *  3. FAHP places the candidates on the half-circle centred on the
 *     direction of the reference point and picks the best (candidates.h),
 *     with O1 the distance to the reference point.
 *  When the goal is within r_s and the straight move to it is clear, the
 *  goal itself is the next sub-goal.
 *
 * FAHP alone (HYB_FAHP): no A*; O1 is the distance to the goal and the
 * half-circle is centred on the direction of the last step (the goal's
 * direction before the first step), so the robot can follow a wall.
 *
 * A* (HYB_ASTAR): the path follower of the comparisons: sub-goals are the
 * path points about r_s further along the path; it replans (on the known
 * map, downscaled by `scale`, normally 1) when a scan shows an obstacle on
 * the rest of its path.
 *
 * Blocked candidates: a candidate is blocked when it is outside the map,
 * or when the straight move to it passes closer than robot radius + safety
 * margin to a blocked cell of the static map (exact point-to-square
 * distance, sampled every half cell) or to a LiDAR return. A move that
 * starts closer than that may not get any closer. When every candidate is blocked the robot
 * stops and hyb_next() decides HYB_NEXT_BLOCKED.
 *
 * A start or goal coarse cell that downscaling blocks (a coarse cell is
 * blocked when any fine cell in it is) is replaced, for the search only, by
 * the nearest fine cell within r_s whose coarse cell is free and, for the
 * start, which a straight line reaches without crossing an obstacle cell
 * (static or observed). So a robot that has come within the robot radius of
 * a newly seen obstacle can still plan away from it, but never through it.
 */
#ifndef OWMR_LOCAL_HYBRID_H
#define OWMR_LOCAL_HYBRID_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "owmr_search/path.h"
#include "owmr_local/fahp.h"
#include "owmr_search/grid.h"

/** Planning method of a run. */
typedef enum {
    HYB_HYBRID = 0,  /**< A* reference path + FAHP sub-goals (the paper's A*-FAHP). */
    HYB_FAHP,        /**< FAHP alone, O1 = closeness to the goal. */
    HYB_ASTAR,       /**< A* path follower, replanning on new obstacles. */
    HYB_METHOD_COUNT /**< Sentinel. */
} hyb_method_t;

/** Grid search used by the A* steps. */
typedef enum {
    HYB_SEARCH_ASTAR = 0, /**< astar_plan(). */
    HYB_SEARCH_JPS,       /**< jps_plan() (same optimal cost). */
    HYB_SEARCH_COUNT      /**< Sentinel. */
} hyb_search_t;

/** Why a plan was made. */
typedef enum {
    HYB_WHY_INITIAL = 0, /**< First plan of the run. */
    HYB_WHY_BLOCKED,     /**< A scan showed an obstacle on the rest of the path. */
    HYB_WHY_DEVIATION,   /**< The sensing circle no longer meets the path. */
    HYB_WHY_COUNT        /**< Sentinel. */
} hyb_why_t;

/** Parameters of a planner instance. */
typedef struct {
    hyb_method_t method;   /**< Method. */
    hyb_search_t search;   /**< Grid search of the A* steps. */
    int32_t scale;         /**< Downscaling factor k >= 1 of the A* steps. */
    double robot_radius;   /**< m, >= 0: inflation of the maps (hyb_path_radius()). */
    double safety_margin;  /**< m, >= 0: extra clearance of every move (hyb_move_clear()). */
    double r_s;            /**< Sensing circle radius (candidate distance), m, > 0. */
    double dtheta_deg;     /**< Candidate angular resolution, degrees, 0.25..180. */
    double goal_tol;       /**< Distance at which the goal counts as reached, m, > 0. */
    double weights[AHP_N]; /**< FAHP weights O1, O2, O3 (fahp_weights()). */
} hyb_params_t;

/** One plan or replan. */
typedef struct {
    double t;          /**< Time of the plan, s. */
    double x;          /**< Robot position when planning, m. */
    double y;          /**< Robot position when planning, m. */
    hyb_why_t why;     /**< Reason. */
    int status;        /**< PLAN_OK or the search's plan_status_t. */
    uint64_t expanded; /**< Nodes expanded (all attempts). */
    double time_ms;    /**< Search time incl. downscaling and mapping back, ms. */
    double wall_ms;    /**< Whole replan incl. building the known grid, ms. */
    double length_m;   /**< Length of the path found, m. */
    size_t n_cells;    /**< Cells of the path found. */
} hyb_plan_t;

/**
 * Decision of hyb_next(). Not a status: stopping (blocked, no path) is a
 * valid decision of a call that worked; hyb_next() returns PLAN_OK with it.
 */
typedef enum {
    HYB_NEXT_OK = 0,      /**< A sub-goal was chosen. */
    HYB_NEXT_AT_GOAL = 1, /**< The robot is within goal_tol of the goal. */
    HYB_NEXT_BLOCKED = 2, /**< Every candidate is blocked: stop. */
    HYB_NEXT_NOPATH = 3   /**< A* found no path on the known map. */
} hyb_next_t;

/** Opaque planner instance. */
typedef struct hyb_planner hyb_planner_t;

/** Method names ("hybrid", "fahp", "astar"), NULL when out of range. */
const char *hyb_method_name(hyb_method_t m);
/** Parses a method name. @return PLAN_OK, or PLAN_EINVAL for an unknown name. */
int hyb_method_parse(const char *name, hyb_method_t *out);
/** Search names ("astar", "jps"). */
const char *hyb_search_name(hyb_search_t s);
/** Parses a search name. @return PLAN_OK, or PLAN_EINVAL for an unknown name. */
int hyb_search_parse(const char *name, hyb_search_t *out);
/** Reason names ("initial", "blocked", "deviation"). */
const char *hyb_why_name(hyb_why_t w);

/**
 * The radius by which the planner inflates its maps for the reference path:
 * the robot radius for the hybrid and FAHP (whose moves go to candidates
 * checked with radius + margin), and for the A* follower, which drives its
 * grid path cell centre to cell centre, radius + safety margin + half a
 * cell diagonal, so that every point of its path keeps the clearance its
 * moves are checked with from every obstacle square.
 */
double hyb_path_radius(const hyb_params_t *p, double resolution);

/**
 * Creates a planner for the static map @p map (copied; not inflated) and
 * the goal (gx, gy) into *out (hyb_destroy() it).
 * @return PLAN_OK; PLAN_EINVAL (bad parameter, r_s smaller than the map
 *         resolution, or a NULL pointer); PLAN_ENOMEM; PLAN_EGOAL_OUTSIDE;
 *         PLAN_EGOAL_BLOCKED (goal in the static map inflated by the robot
 *         radius). On failure
 *         *out is NULL.
 */
int hyb_create(const grid_t *map, const hyb_params_t *p, double gx, double gy, hyb_planner_t **out);

/**
 * Whether (x, y) is a valid start: inside the map and its cell free in the
 * static map inflated by the robot radius (as the goal of hyb_create(); a
 * start inside the follower's larger path radius is left by the search's
 * alternative start cells).
 * @return PLAN_OK, PLAN_ESTART_OUTSIDE, PLAN_ESTART_BLOCKED, or PLAN_EINVAL.
 */
int hyb_check_start(const hyb_planner_t *h, double x, double y);

/** Releases a planner; NULL is allowed. */
void hyb_destroy(hyb_planner_t *h);

/**
 * Adds a LiDAR scan taken at (x, y) to the known map. Ray i has map-frame
 * angle 2*pi*i/n_rays; a range below @p max_range is a return.
 * @return the number of known cells that changed.
 */
size_t hyb_observe(hyb_planner_t *h, double x, double y, const double *ranges, size_t n_rays,
                   double max_range);

/**
 * Chooses the next sub-goal from the robot position (x, y) at time t, using
 * the latest scan @p ranges (n_rays rays, as in hyb_observe()).
 * Replans as described in the file comment; the plans are kept
 * (hyb_plans()). The decision goes to *what; on HYB_NEXT_OK (*sx, *sy) is
 * the sub-goal (else they are unchanged).
 * @return PLAN_OK (*what holds the decision); PLAN_ENOMEM (a plan could not
 *         be made or kept); PLAN_EINVAL (a NULL pointer). On an error *what
 *         is HYB_NEXT_BLOCKED, so a caller that ignores it stops the robot.
 */
int hyb_next(hyb_planner_t *h, double x, double y, double t, const double *ranges, size_t n_rays,
             double max_range, hyb_next_t *what, double *sx, double *sy);

/**
 * True when the straight move from (x0, y0) to (x1, y1) is clear: it ends
 * inside the map and keeps robot radius + safety margin from the static map
 * and from every LiDAR return of @p ranges taken at (x0, y0) (or, when it
 * starts closer, gets no closer).
 */
bool hyb_move_clear(const hyb_planner_t *h, double x0, double y0, double x1, double y1,
                    const double *ranges, size_t n_rays, double max_range);

/** The plans made so far (valid until the next hyb_next()). */
const hyb_plan_t *hyb_plans(const hyb_planner_t *h, size_t *n);

/** The current reference path (NULL before the first plan). */
const plan_path_t *hyb_path(const hyb_planner_t *h);

/** The known map, inflated (configuration space), as searched at scale 1. */
const grid_t *hyb_known(const hyb_planner_t *h);

#endif /* OWMR_LOCAL_HYBRID_H */
