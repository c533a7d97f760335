/**
 * @file kinematic_run.h
 * @brief The standalone kinematic run (owmr-hybrid, owmr-plan --method
 *        fahp|hybrid): one ideal robot, no lag, no localisation noise,
 *        driven by a planner instance (owmr_local/hybrid.h) through the true
 *        world of a scenario (owmr_input/scenario.h), which it senses only
 *        through the simulated LiDAR (scan.h); and the fleet run of a
 *        scenario with robots:, each robot with its own planner, the
 *        interacting ones deciding together (owmr_local/cooperate.h).
 */
#ifndef OWMR_WORLD_KINEMATIC_RUN_H
#define OWMR_WORLD_KINEMATIC_RUN_H

#include <stddef.h>

#include "owmr_input/scenario.h"
#include "owmr_local/hybrid.h"
#include "owmr_search/grid.h"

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
    size_t collisions;       /**< Collisions begun (with the map or an obstacle). */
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

/** One robot's part of a fleet run (scenario_run_fleet()). */
typedef struct {
    char name[SCN_NAME_MAX + 1]; /**< Its name. */
    double radius;               /**< m. */
    run_outcome_t outcome;       /**< How its run ended. */
    hyb_plan_t *plans;           /**< Every plan and replan. */
    size_t n_plans;
    run_subgoal_t *subgoals; /**< Every sub-goal, in order (a wait is one on the spot). */
    size_t n_subgoals;
    double travel_m;         /**< Distance travelled. */
    double sim_time_s;       /**< Simulated time when it reached its goal or stopped. */
    double min_clearance_m;  /**< Least distance from its centre to the map and obstacles. */
    double min_separation_m; /**< Least centre distance to any other robot; INFINITY alone. */
    size_t collisions;       /**< Collisions begun (map, obstacle or robot). */
    size_t joint_decisions;  /**< Decisions taken with another robot (coop_choose()). */
    size_t waits;            /**< Decisions to keep its position for another robot. */
    double final_x, final_y; /**< Where it ended. */
    size_t scans;            /**< LiDAR scans taken. */
} fleet_robot_report_t;

/** Report of a fleet run. */
typedef struct {
    fleet_robot_report_t *robots; /**< One per robot of the scenario, in its order. */
    size_t n_robots;
    double sim_time_s;       /**< Simulated time at the end. */
    double wall_ms;          /**< Wall time of the whole run. */
    double min_separation_m; /**< Least centre distance of any two robots; INFINITY alone. */
    size_t collisions;       /**< Sum of the robots' collisions. */
    size_t joint_decisions;  /**< coop_choose() calls. */
    size_t fallbacks;        /**< Of them, without a feasible pair (one robot waited). */
    double choose_ms_max;    /**< Longest coop_choose() call, ms. */
} fleet_report_t;

/**
 * Runs the robots of a scenario with robots: (s->has_robots) on the static
 * map @p map, each with its own planner instance (parameters of the
 * scenario, its own radius and goal), ideal kinematic robots at `speed` in
 * steps of `time_step`, until every robot has reached its goal or stopped,
 * or max_time.
 *
 * interaction alone: each robot runs by scenario_run() in a world of its
 * own (the others absent). interacting: all robots in one world, discs in
 * each other's scans and collisions. On each time step the robots without
 * a sub-goal decide (a robot reaching its sub-goal, stopping short or
 * waiting needs one); such a robot decides with its partner (pair_partner()
 * of owmr_local/pairing.h, the rule of owmr-planner on the bus: each the
 * other's nearest within reach), which decides on that step too, even in
 * the middle of a move (hyb_offer(), coop_choose() with the safety margin,
 * hyb_commit()). Every robot knows the others' states of the step before
 * (hyb_set_others()), its partner marked joint, and re-scans every r_s / 4
 * of travel, stopping short when the rest of its move is no longer clear of
 * the scan or of the others. A robot that is blocked or finds no path waits
 * and tries again on the next step; it stops (RUN_BLOCKED, RUN_NOPATH)
 * after FLEET_PATIENCE_S (pairing.h) of it without moving. A robot at its
 * goal stays there, a disc in the others' world.
 * @return PLAN_OK (outcomes in the report), or the errors of
 *         scenario_run() with the robot's name in err. The report is valid
 *         (fleet_report_free() it) whatever the status.
 */
int scenario_run_fleet(const scenario_t *s, const grid_t *map, fleet_report_t *r,
                       char err[PLAN_DETAIL_LEN]);

/** Releases a fleet report. */
void fleet_report_free(fleet_report_t *r);

#endif /* OWMR_WORLD_KINEMATIC_RUN_H */
