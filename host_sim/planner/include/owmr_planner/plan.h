/**
 * @file plan.h
 * @brief One planning request, and the table of methods `owmr-plan --method`
 * dispatches on (astar, jps, fahp, hybrid).
 *
 * A method takes a request (the map, its configuration space, start and goal
 * in the map frame and as cells, the downscaling factor, the robot radius,
 * a workspace) and fills a plan_path_t. Methods that do not move cell to cell
 * (FAHP) fill `xy` with their points and `cells` with the cells holding them.
 */
#ifndef OWMR_PLANNER_PLAN_H
#define OWMR_PLANNER_PLAN_H

#include "owmr_planner/astar.h"
#include "owmr_planner/grid.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Everything one plan needs. */
typedef struct {
    const grid_t *map;      /**< the map as loaded (obstacles not inflated) */
    const grid_t *cspace;   /**< map inflated by robot_radius: what the searches use */
    double start_x;         /**< start, map frame, m */
    double start_y;
    double goal_x;          /**< goal, map frame, m */
    double goal_y;
    grid_cell_t start;      /**< cell of cspace holding the start */
    grid_cell_t goal;       /**< cell of cspace holding the goal */
    int32_t scale;          /**< downscaling factor for the grid search, >= 1 */
    double robot_radius;    /**< m, >= 0 (already applied in cspace) */
    plan_ws_t *ws;          /**< search workspace, reused between plans */
    const char *scenario;   /**< scenario YAML for methods that need one, or NULL */
} plan_request_t;

/** A planning method: PLAN_OK or a negative plan_status_t. */
typedef int (*plan_method_fn)(const plan_request_t *rq, plan_path_t *out);

/** One row of the method table. */
typedef struct {
    const char *name;     /**< the --method value */
    plan_method_fn run;
    const char *summary;  /**< one line for the usage text */
} plan_method_t;

/** The methods, ending with a row whose name is NULL. */
extern const plan_method_t plan_methods[];

/** The method called `name`, or NULL. */
const plan_method_t *plan_method_find(const char *name);

/** A* on cspace, downscaled by rq->scale (plan_downscaled with astar_plan). */
int plan_method_astar(const plan_request_t *rq, plan_path_t *out);

/** Jump point search on cspace, downscaled by rq->scale. */
int plan_method_jps(const plan_request_t *rq, plan_path_t *out);

/** FAHP alone (section 4.1): defined with the FAHP local planner. */
int plan_method_fahp(const plan_request_t *rq, plan_path_t *out);

/** The A*-FAHP hybrid (section 4.3): defined with the hybrid planner. */
int plan_method_hybrid(const plan_request_t *rq, plan_path_t *out);

#ifdef __cplusplus
}
#endif

#endif /* OWMR_PLANNER_PLAN_H */
