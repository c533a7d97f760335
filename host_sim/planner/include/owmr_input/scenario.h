/**
 * @file scenario.h
 * @brief Scenario files (YAML): the map, the robot's start and goal, the
 *        planner and sensor parameters, the obstacles of the true world.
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
 *       lidar_rays: 720             # optional, 8..10000, default 720 (0.5 degree)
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
 *     obstacles:                    # appear during the run, seen only by the LiDAR (at most 4096)
 *       - {shape: rect, center: [30, 20], size: [2, 3], appear: 0}
 *       - {shape: circle, center: [40, 12], radius: 0.8, appear: 5,
 *          velocity: [0.0, 0.3], vanish: 60}
 *
 * The keys of a closed-loop run (`owmr run`: name, controller, duration_s,
 * dt_s, mode, seed, localisation_noise, plant_args, firmware_args) are
 * accepted and left to it, so one file can describe both.
 *
 * Hostile input: the file must be a regular file (a FIFO or a folder is
 * refused at once, never waited on); every key is a plain word (a key such as
 * `? []` is refused with its line); at most SCN_OBSTACLES_MAX obstacles and
 * SCN_RAYS_MIN..SCN_RAYS_MAX rays (docs/maps.md lists the bounds).
 *
 * Required: map, start, goal. Defaults: robot_radius 0, sensor range 2,
 * resolution 10 degrees, FAHP a=2 b=3 c=2 d=1 chang, hybrid, scale 1,
 * jps, margin 0.05, tolerance 0.1, speed 1, step 0.05, max_time 3600.
 *
 * Several robots: instead of start and goal (the two are mutually exclusive)
 *
 *     robot_radius: 2.7             # default radius of the robots that give none
 *     interaction: interacting      # interacting (default) | alone
 *     buses: 1                      # CAN buses the fleet is split over, 1..8
 *     robots:
 *       - {name: R1, start: [x, y, theta], goal: [x, y, theta], radius: 2.7}
 *       - {name: R2, start: [x, y], goal: [x, y]}
 *
 * name: 1..16 characters of [A-Za-z0-9_], unique. The robots are split over
 * the buses in order, in contiguous blocks of ceil(N / buses); robot j of a
 * bus (from 0) has node id j + 1, so at most 15 robots per bus (the node id
 * is 4 bits). Refused, each as "FILE:LINE: ...": robots: with a top-level
 * start or goal, interaction or buses without robots:, a robot without a
 * name, start or goal, a bad or duplicate name, start circles that overlap
 * (distance < r1 + r2), more than 15 robots on a bus; and, by
 * scenario_check_map() once the map is loaded, a start or goal outside the
 * map or whose circle touches an occupied cell (distance <= radius).
 *
 * Either way the scenario lists its robots in `robots` (a top-level start
 * and goal give one robot named "" with radius robot_radius, node id 1, bus
 * 0), and start/goal hold the first robot's.
 */
#ifndef OWMR_INPUT_SCENARIO_H
#define OWMR_INPUT_SCENARIO_H

#include <stdbool.h>
#include <stddef.h>

#include "owmr_local/fahp.h"
#include "owmr_local/hybrid.h"
#include "owmr_search/grid.h"
#include "owmr_world/world.h"

#define SCN_PATH_LEN 4096      /**< Longest map path. */
#define SCN_NAME_MAX 16        /**< Longest robot name. */
#define SCN_BUSES_MAX 8        /**< Most buses of a fleet (what one run may have). */
#define SCN_NODES_PER_BUS 15   /**< Node ids 1..15 on a bus (a 4-bit field). */
#define SCN_OBSTACLES_MAX 4096 /**< Most obstacles (each costs every LiDAR ray a test). */
#define SCN_RAYS_MIN 8         /**< Fewest LiDAR rays per scan. */
#define SCN_RAYS_MAX 10000     /**< Most LiDAR rays per scan (0.036 degree). */

/** How the robots of a scenario share the world. */
typedef enum {
    SCN_INTERACTING = 0,  /**< All in one world, each seeing the others (default). */
    SCN_ALONE,            /**< Each in its own world, the others absent. */
    SCN_INTERACTION_COUNT /**< Sentinel. */
} scn_interaction_t;

/** One robot of a scenario. */
typedef struct {
    char name[SCN_NAME_MAX + 1]; /**< "" for the robot of a top-level start and goal. */
    double start[3];             /**< x, y, theta. */
    double goal[3];              /**< x, y, theta. */
    double radius;               /**< m (robot_radius unless given). */
    int node_id;                 /**< 1..15 on its bus. */
    int bus;                     /**< Bus index, from 0. */
    unsigned long line;          /**< Line of its entry (of start for a top-level one). */
    unsigned long start_line;    /**< Line of its start. */
    unsigned long goal_line;     /**< Line of its goal. */
} scenario_robot_t;

/** A scenario as read from its file. */
typedef struct {
    char map_path[SCN_PATH_LEN];   /**< Map YAML, resolved against the scenario's folder. */
    double start[3];               /**< x, y, theta. */
    double goal[3];                /**< x, y, theta. */
    hyb_params_t planner;          /**< Planner parameters (weights from fahp). */
    fahp_params_t fahp;            /**< FAHP judgements. */
    double lidar_range;            /**< m. */
    size_t lidar_rays;             /**< Rays per scan. */
    double speed;                  /**< m/s. */
    double time_step;              /**< s. */
    double max_time;               /**< s. */
    world_obstacle_t *obs;         /**< Obstacles (malloc'd). */
    size_t n_obs;                  /**< Number of obstacles. */
    char source[SCN_PATH_LEN];     /**< The scenario file, for messages. */
    bool has_robots;               /**< The file lists robots: (else top-level start/goal). */
    scenario_robot_t *robots;      /**< The robots (malloc'd), at least one after loading. */
    size_t n_robots;               /**< Number of robots. */
    scn_interaction_t interaction; /**< interacting (default) or alone. */
    int buses;                     /**< Buses the fleet is split over (default 1). */
} scenario_t;

/** "interacting", "alone"; NULL out of range. */
const char *scenario_interaction_name(scn_interaction_t i);

/**
 * Bus and node id of robot j of n split over `buses` buses (the rule above).
 * @return PLAN_OK, or PLAN_EINVAL when n, buses or j is out of range or a bus
 *         would get more than SCN_NODES_PER_BUS robots.
 */
int scenario_assign_node(size_t n, int buses, size_t j, int *bus, int *node_id);

/**
 * The checks that need the map (static, not inflated): each robot's start
 * and goal inside it and its circle touching no occupied cell (distance from
 * the centre to the cell's square <= radius). Top-level start/goal scenarios
 * are left to the run's own checks (scenario_run()), as before.
 * @return PLAN_OK, or PLAN_ESCENARIO with "FILE:LINE: ..." in err;
 *         PLAN_EINVAL for a NULL argument.
 */
int scenario_check_map(const scenario_t *s, const grid_t *map, char err[PLAN_DETAIL_LEN]);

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

#endif /* OWMR_INPUT_SCENARIO_H */
