/**
 * @file scenario.h
 * @brief Scenario files (YAML) and the standalone run of a planner in them
 *        with an ideal kinematic robot.
 *
 * Format (every length in metres, angles in radians, times in seconds;
 * keys not listed are an error, so a typo never goes unnoticed):
 *
 *     map: ../maps/warehouse.yaml   # ROS map_server YAML, relative to this file
 *     start: [5.0, 5.0, 0.0]        # x, y, theta (theta optional)
 *     goal: [70.0, 50.0, 0.0]
 *     robot_radius: 0.4
 *     sensor:
 *       range: 2.0                  # r_s: radius of the candidate half-circle
 *       resolution_deg: 10          # delta theta of the candidates
 *       lidar_range: 3.0            # optional, default range + 2 * robot_radius
 *       lidar_rays: 720             # optional, default 720 (0.5 degree)
 *     fahp: {a: 2, b: 3, c: 2, d: 1, method: chang}   # method chang|buckley
 *     planner:
 *       method: hybrid              # hybrid | fahp | astar
 *       scale: 15                   # A* downscaling factor k
 *       search: jps                 # astar | jps
 *       safety_margin: 0.05
 *       goal_tolerance: 0.1
 *     speed: 1.0                    # m/s of the kinematic robot
 *     time_step: 0.05               # s, integration step of the motion
 *     max_time: 1000                # s, the run stops after this
 *     obstacles:                    # appear during the run, seen only by the LiDAR
 *       - {shape: rect, center: [30, 20], size: [2, 3], appear: 0}
 *       - {shape: circle, center: [40, 12], radius: 0.8, appear: 5,
 *          velocity: [0.0, 0.3], vanish: 60}
 *
 * The keys of a closed-loop run (`owmr run`: name, controller, duration_s,
 * dt_s, mode, seed, localisation_noise, plant_args, firmware_args) are
 * accepted and left to it, so one file can describe both.
 *
 * Required: map, start, goal. Defaults: robot_radius 0, sensor range 2,
 * resolution 10 degrees, FAHP a=2 b=3 c=2 d=1 chang, hybrid, scale 1,
 * jps, margin 0.05, tolerance 0.1, speed 1, step 0.05, max_time 3600.
 */
#ifndef OWMR_PLANNER_SCENARIO_H
#define OWMR_PLANNER_SCENARIO_H

#include <stddef.h>

#include "owmr_planner/fahp.h"
#include "owmr_planner/grid.h"
#include "owmr_planner/hybrid.h"
#include "owmr_planner/lidar.h"

#define SCN_PATH_LEN 4096 /**< Longest map path. */

/** A scenario as read from its file. */
typedef struct {
    char map_path[SCN_PATH_LEN]; /**< Map YAML, resolved against the scenario's folder. */
    double start[3];             /**< x, y, theta. */
    double goal[3];              /**< x, y, theta. */
    hyb_params_t planner;        /**< Planner parameters (weights from fahp). */
    fahp_params_t fahp;          /**< FAHP judgements. */
    double lidar_range;          /**< m. */
    size_t lidar_rays;           /**< Rays per scan. */
    double speed;                /**< m/s. */
    double time_step;            /**< s. */
    double max_time;             /**< s. */
    world_obstacle_t *obs;       /**< Obstacles (malloc'd). */
    size_t n_obs;                /**< Number of obstacles. */
} scenario_t;

/** Fills s with the defaults listed above (no map, no obstacles). */
void scenario_defaults(scenario_t *s);

/**
 * Reads a scenario file. FAHP weights are computed (a refused matrix is an
 * error naming its CR). Does not load the map.
 * @return PLAN_OK; PLAN_ESCENARIO (the file cannot be opened, is not YAML, or
 *         a key or value is wrong or missing: err says which, as
 *         "FILE:LINE: message" where the line is known); PLAN_ENOMEM;
 *         PLAN_EINVAL (path or s NULL). err may be NULL. On failure s holds
 *         no obstacles.
 */
int scenario_load(const char *path, scenario_t *s, char err[PLAN_DETAIL_LEN]);

/** Releases what scenario_load() allocated. */
void scenario_free(scenario_t *s);

/**
 * How a run ended. Not a status: a run that ends blocked, without a path or
 * out of time still worked (scenario_run() returns PLAN_OK); the outcome says
 * where it stopped.
 */
typedef enum {
    RUN_REACHED = 0,  /**< The goal was reached. */
    RUN_BLOCKED,      /**< Every candidate was blocked: the robot stopped. */
    RUN_NOPATH,       /**< A* found no path on the known map. */
    RUN_TIMEOUT,      /**< max_time passed. */
    RUN_OUTCOME_COUNT /**< Sentinel. */
} run_outcome_t;

/** A sub-goal the planner chose. */
typedef struct {
    double t; /**< Time it was chosen, s. */
    double x; /**< m. */
    double y; /**< m. */
} run_subgoal_t;

/** Report of a run. */
typedef struct {
    run_outcome_t outcome;
    hyb_plan_t *plans; /**< Every plan and replan. */
    size_t n_plans;
    run_subgoal_t *subgoals; /**< Every sub-goal, in order. */
    size_t n_subgoals;
    double travel_m;         /**< Distance travelled. */
    double min_clearance_m;  /**< Least distance from the robot centre to any obstacle of the true
                                world. */
    double sim_time_s;       /**< Simulated time at the end. */
    double plan_ms_total;    /**< Sum of the plans' time_ms. */
    double wall_ms;          /**< Wall time of the whole run. */
    double final_x, final_y; /**< Where the robot ended. */
    size_t scans;            /**< LiDAR scans taken. */
} run_report_t;

/** Outcome names ("reached", "blocked", "no_path", "timeout"). */
const char *run_outcome_name(run_outcome_t o);

/**
 * Runs scenario s on the static map @p map with an ideal kinematic robot:
 * scan, choose a sub-goal, drive to it at `speed` in steps of `time_step`
 * (re-scanning every quarter of r_s and stopping short when the rest of the
 * move is no longer clear), until the goal, a stop, or max_time. A run also
 * ends as RUN_TIMEOUT after 5e6 integration steps or 1e8 LiDAR rays, so no
 * parameter set makes it hang.
 * @return PLAN_OK (the outcome is in the report), or PLAN_ESTART_OUTSIDE,
 *         PLAN_ESTART_BLOCKED, PLAN_EGOAL_OUTSIDE, PLAN_EGOAL_BLOCKED,
 *         PLAN_EINVAL (bad planner parameters, sensor range below the map
 *         resolution, or a NULL argument), PLAN_ENOMEM, with a message in err.
 *         The report is valid (run_report_free() it) whatever the status.
 */
int scenario_run(const scenario_t *s, const grid_t *map, run_report_t *r,
                 char err[PLAN_DETAIL_LEN]);

/** Releases a report. */
void run_report_free(run_report_t *r);

#endif /* OWMR_PLANNER_SCENARIO_H */
