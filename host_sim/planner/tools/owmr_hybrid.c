/* owmr-hybrid: runs a scenario (map, start, goal, obstacles that appear)
 * with the A*-FAHP hybrid, FAHP alone or the A* follower on an ideal
 * kinematic robot, and reports every plan and replan, the sub-goals, the
 * travel distance and the minimum clearance. A scenario with robots: runs
 * them all (scenario_run_fleet(): together, the pairs within reach
 * deciding jointly, or each alone) and reports each robot.
 *
 * Exit status: 0 goal reached (every robot's), 1 internal error, 2 bad
 * command line, 3 bad scenario or map, 4 start or goal outside the map or
 * in an obstacle, 5 goal unreachable, 7 stopped (every candidate blocked),
 * 8 timed out, 9 a collision (robots only; the first robot's failure
 * otherwise). */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "owmr_input/map.h"
#include "owmr_input/scenario.h"
#include "owmr_world/kinematic_run.h"

enum {
    EXIT_INTERNAL = 1,
    EXIT_USAGE = 2,
    EXIT_INPUT = 3,
    EXIT_ENDPOINT = 4,
    EXIT_NOPATH = 5,
    EXIT_BLOCKED = 7,
    EXIT_TIMEOUT = 8,
    EXIT_COLLISION = 9
};

static void print_usage(FILE *f)
{
    fprintf(f, "Usage: owmr-hybrid SCENARIO.yaml [options]\n"
               "Runs the scenario with an ideal kinematic robot and reports every plan and\n"
               "replan (time, expansions), the sub-goals, the travel distance and the\n"
               "minimum clearance (robot centre to the nearest obstacle).\n\n"
               "Options:\n"
               "  --method M     hybrid, fahp or astar (default: the scenario's)\n"
               "  --scale K      A* downscaling factor (default: the scenario's)\n"
               "  --search S     astar or jps (default: the scenario's)\n"
               "  --json         print one JSON object\n"
               "  --png FILE     draw the map, the known obstacles and the travelled route\n"
               "  --max-cells N  refuse a map image of more than N cells (default 10^8,\n"
               "                 at most 2^28), checked before the image is decoded\n"
               "  -h, --help     this text\n\n"
               "A scenario with robots: runs them all (interaction: interacting, in one world,\n"
               "the pairs within reach deciding jointly; alone, each in a world of its own)\n"
               "and reports each robot: reached, travel, time, replans, minimum clearance,\n"
               "minimum separation to any other robot (centre to centre), collisions.\n\n"
               "Exit status: 0 reached, 2 usage, 3 bad scenario/map, 4 bad start/goal,\n"
               "5 unreachable, 7 stopped (all candidates blocked), 8 timed out, 9 a collision.\n\n"
               "Examples:\n"
               "  owmr-hybrid host_sim/scenarios/warehouse_dynamic.yaml --json\n"
               "  owmr-hybrid host_sim/scenarios/warehouse_static.yaml --method astar --scale 1\n"
               "  owmr-hybrid host_sim/scenarios/valet_interacting.yaml --json\n");
}

static void json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') {
            putchar('\\');
        }
        putchar(*s);
    }
    putchar('"');
}

/* The plans as a JSON array, one a line after `indent`. */
static void print_plans(const hyb_plan_t *plans, size_t n, const char *indent)
{
    printf("[");
    for (size_t i = 0; i < n; i++) {
        const hyb_plan_t *p = &plans[i];
        printf(
            "%s\n%s{\"t\": %.17g, \"x\": %.17g, \"y\": %.17g, \"why\": \"%s\", \"status\": \"%s\","
            " \"expanded\": %llu, \"time_ms\": %.6f, \"wall_ms\": %.6f, \"length_m\": %.17g,"
            " \"cells\": %zu}",
            i ? "," : "", indent, p->t, p->x, p->y, hyb_why_name(p->why),
            p->status == PLAN_OK ? "ok" : plan_strerror(p->status), (unsigned long long)p->expanded,
            p->time_ms, p->wall_ms, p->length_m, p->n_cells);
    }
    printf("]");
}

/* The sub-goals as a JSON array of [x, y, t]. */
static void print_subgoals(const run_subgoal_t *sg, size_t n)
{
    printf("[");
    for (size_t i = 0; i < n; i++) {
        printf("%s[%.17g, %.17g, %.17g]", i ? ", " : "", sg[i].x, sg[i].y, sg[i].t);
    }
    printf("]");
}

/* The planner's parameters, the opening of both JSON objects. */
static void print_params(const char *path, const scenario_t *s)
{
    printf("{\"scenario\": ");
    json_string(path);
    printf(", \"method\": \"%s\", \"search\": \"%s\", \"scale\": %d, \"robot_radius\": %.17g,"
           " \"r_s\": %.17g, \"dtheta_deg\": %.17g, \"weights\": [%.17g, %.17g, %.17g],\n",
           hyb_method_name(s->planner.method), hyb_search_name(s->planner.search), s->planner.scale,
           s->planner.robot_radius, s->planner.r_s, s->planner.dtheta_deg, s->planner.weights[0],
           s->planner.weights[1], s->planner.weights[2]);
}

static void print_json(const char *path, const scenario_t *s, const run_report_t *r)
{
    print_params(path, s);
    printf(" \"outcome\": \"%s\", \"reached\": %s, \"start\": [%.17g, %.17g], \"goal\": [%.17g, "
           "%.17g],"
           " \"final\": [%.17g, %.17g],\n",
           run_outcome_name(r->outcome), r->outcome == RUN_REACHED ? "true" : "false", s->start[0],
           s->start[1], s->goal[0], s->goal[1], r->final_x, r->final_y);
    printf(" \"travel_m\": %.17g, \"min_clearance_m\": %.17g, \"sim_time_s\": %.17g,"
           " \"plan_ms_total\": %.17g, \"wall_ms\": %.6f, \"scans\": %zu, \"n_replans\": %zu,\n",
           r->travel_m, r->min_clearance_m, r->sim_time_s, r->plan_ms_total, r->wall_ms, r->scans,
           r->n_plans > 0 ? r->n_plans - 1 : 0);
    printf(" \"plans\": ");
    print_plans(r->plans, r->n_plans, "  ");
    printf(",\n \"subgoals\": ");
    print_subgoals(r->subgoals, r->n_subgoals);
    printf("}\n");
}

static void print_text(const char *path, const scenario_t *s, const run_report_t *r)
{
    printf("%s: %s, %s after %.2f m in %.1f s (simulated), %zu sub-goals\n", path,
           hyb_method_name(s->planner.method), run_outcome_name(r->outcome), r->travel_m,
           r->sim_time_s, r->n_subgoals);
    printf("minimum clearance %.3f m (robot radius %.3f m)\n", r->min_clearance_m,
           s->planner.robot_radius);
    for (size_t i = 0; i < r->n_plans; i++) {
        const hyb_plan_t *p = &r->plans[i];
        printf("  plan %zu at t=%.2f s (%.2f, %.2f) %-9s %s: %.3f ms search, %.3f ms total, "
               "%llu expanded, %.2f m\n",
               i, p->t, p->x, p->y, hyb_why_name(p->why),
               p->status == PLAN_OK ? "ok" : plan_strerror(p->status), p->time_ms, p->wall_ms,
               (unsigned long long)p->expanded, p->length_m);
    }
    printf("planning time %.3f ms in %zu plans\n", r->plan_ms_total, r->n_plans);
}

/* One robot's route for draw(): its start, goal and sub-goals. */
typedef struct {
    double start[2], goal[2];
    const run_subgoal_t *subgoals;
    size_t n_subgoals;
} route_t;

/* Draws the routes (red), the starts (green) and the goals, the obstacles
 * where they were at time t_end. */
static int draw(const char *png, const grid_t *map, const route_t *routes, size_t n_routes,
                const scenario_t *s, double t_end)
{
    size_t n = (size_t)map->width * (size_t)map->height;
    uint8_t *ov = calloc(n, 1);
    if (ov == NULL) {
        return -1;
    }
    for (size_t ri = 0; ri < n_routes; ri++) {
        const route_t *rt = &routes[ri];
        double px = rt->start[0], py = rt->start[1];
        for (size_t i = 0; i < rt->n_subgoals; i++) {
            double qx = rt->subgoals[i].x, qy = rt->subgoals[i].y;
            double len = hypot(qx - px, qy - py);
            size_t steps = (size_t)(len / (0.5 * map->resolution)) + 1u;
            for (size_t k = 0; k <= steps; k++) {
                double f = (double)k / (double)steps;
                grid_cell_t c;
                if (grid_world_to_cell(map, px + f * (qx - px), py + f * (qy - py), &c) ==
                    PLAN_OK) {
                    ov[(size_t)c.y * (size_t)map->width + (size_t)c.x] = 2;
                }
            }
            px = qx;
            py = qy;
        }
    }
    for (size_t ri = 0; ri < n_routes; ri++) {
        const double *pts[2] = {routes[ri].start, routes[ri].goal};
        for (int k = 0; k < 2; k++) {
            grid_cell_t c;
            if (grid_world_to_cell(map, pts[k][0], pts[k][1], &c) == PLAN_OK) {
                for (int32_t dy = -2; dy <= 2; dy++) {
                    for (int32_t dx = -2; dx <= 2; dx++) {
                        if (grid_in_bounds(map, c.x + dx, c.y + dy)) {
                            ov[(size_t)(c.y + dy) * (size_t)map->width + (size_t)(c.x + dx)] =
                                (uint8_t)(3 + k);
                        }
                    }
                }
            }
        }
    }
    /* The obstacles of the scenario, in grey, where they were at the end. */
    for (size_t k = 0; k < s->n_obs; k++) {
        const world_obstacle_t *o = &s->obs[k];
        double ox, oy;
        if (!world_obstacle_at(o, t_end, &ox, &oy)) {
            continue;
        }
        double hx = o->shape == WORLD_CIRCLE ? o->radius : o->w / 2.0;
        double hy = o->shape == WORLD_CIRCLE ? o->radius : o->h / 2.0;
        for (double wy = oy - hy; wy <= oy + hy; wy += 0.5 * map->resolution) {
            for (double wx = ox - hx; wx <= ox + hx; wx += 0.5 * map->resolution) {
                grid_cell_t cc;
                bool inside = o->shape == WORLD_RECT || hypot(wx - ox, wy - oy) <= o->radius;
                if (inside && grid_world_to_cell(map, wx, wy, &cc) == PLAN_OK) {
                    size_t i = (size_t)cc.y * (size_t)map->width + (size_t)cc.x;
                    if (ov[i] == 0) {
                        ov[i] = 1;
                    }
                }
            }
        }
    }
    char err[PLAN_DETAIL_LEN];
    int rc = map_write_png(png, map, ov, err);
    free(ov);
    if (rc != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: %s\n", err);
        return -1;
    }
    return 0;
}

/* The error line of a run that did not reach the goal (who: "" or "R1: "),
 * and its exit status; 0 when it reached it. */
static int outcome_status(const char *path, const char *who, run_outcome_t o, const double goal[2],
                          double fx, double fy, double max_time)
{
    switch (o) {
    case RUN_REACHED:
        return 0;
    case RUN_NOPATH:
        fprintf(stderr,
                "owmr-hybrid: error: %s: %sgoal (%g, %g) is unreachable from (%g, %g) on the map "
                "as known\n",
                path, who, goal[0], goal[1], fx, fy);
        return EXIT_NOPATH;
    case RUN_BLOCKED:
        fprintf(stderr,
                "owmr-hybrid: error: %s: %sstopped at (%g, %g): every candidate is blocked\n", path,
                who, fx, fy);
        return EXIT_BLOCKED;
    default:
        fprintf(stderr,
                "owmr-hybrid: error: %s: %sgoal not reached within max_time %g s (stopped at %g, "
                "%g)\n",
                path, who, max_time, fx, fy);
        return EXIT_TIMEOUT;
    }
}

static int run_status(int rc)
{
    return rc == PLAN_ENOMEM ? EXIT_INTERNAL : (rc == PLAN_EINVAL ? EXIT_INPUT : EXIT_ENDPOINT);
}

/* A one-robot scenario (top-level start and goal), as always. */
static int run_one(const char *path, const scenario_t *s, const grid_t *map, int json,
                   const char *png)
{
    run_report_t r;
    char err[PLAN_DETAIL_LEN];
    int rc = scenario_run(s, map, &r, err);
    int status = 0;
    if (rc != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: %s: %s\n", path, err);
        status = run_status(rc);
    } else {
        if (json) {
            print_json(path, s, &r);
        } else {
            print_text(path, s, &r);
        }
        route_t rt = {
            {s->start[0], s->start[1]}, {s->goal[0], s->goal[1]}, r.subgoals, r.n_subgoals};
        if (png != NULL && draw(png, map, &rt, 1, s, r.sim_time_s) != 0) {
            status = EXIT_INTERNAL;
        }
        int os = outcome_status(path, "", r.outcome, s->goal, r.final_x, r.final_y, s->max_time);
        status = os != 0 ? os : status;
    }
    run_report_free(&r);
    return status;
}

/* A distance that may be infinite (alone), as JSON. */
static void json_distance(double d)
{
    if (isfinite(d)) {
        printf("%.17g", d);
    } else {
        printf("null");
    }
}

static void print_fleet_json(const char *path, const scenario_t *s, const fleet_report_t *r)
{
    print_params(path, s);
    bool all = true;
    for (size_t i = 0; i < r->n_robots; i++) {
        all = all && r->robots[i].outcome == RUN_REACHED;
    }
    printf(" \"interaction\": \"%s\", \"safety_margin\": %.17g, \"time_step\": %.17g,"
           " \"speed\": %.17g,\n",
           scenario_interaction_name(s->interaction), s->planner.safety_margin, s->time_step,
           s->speed);
    printf(" \"all_reached\": %s, \"collisions\": %zu, \"min_separation_m\": ",
           all ? "true" : "false", r->collisions);
    json_distance(r->min_separation_m);
    printf(", \"joint_decisions\": %zu, \"fallbacks\": %zu, \"choose_ms_max\": %.6f,"
           " \"sim_time_s\": %.17g, \"wall_ms\": %.6f,\n \"robots\": [",
           r->joint_decisions, r->fallbacks, r->choose_ms_max, r->sim_time_s, r->wall_ms);
    for (size_t i = 0; i < r->n_robots; i++) {
        const fleet_robot_report_t *fr = &r->robots[i];
        const scenario_robot_t *sr = &s->robots[i];
        printf("%s\n  {\"name\": ", i ? "," : "");
        json_string(fr->name);
        printf(", \"radius\": %.17g, \"outcome\": \"%s\", \"reached\": %s,"
               " \"start\": [%.17g, %.17g], \"goal\": [%.17g, %.17g], \"final\": [%.17g, %.17g],\n",
               fr->radius, run_outcome_name(fr->outcome),
               fr->outcome == RUN_REACHED ? "true" : "false", sr->start[0], sr->start[1],
               sr->goal[0], sr->goal[1], fr->final_x, fr->final_y);
        printf("   \"travel_m\": %.17g, \"sim_time_s\": %.17g, \"n_replans\": %zu,"
               " \"min_clearance_m\": %.17g, \"min_separation_m\": ",
               fr->travel_m, fr->sim_time_s, fr->n_plans > 0 ? fr->n_plans - 1 : 0,
               fr->min_clearance_m);
        json_distance(fr->min_separation_m);
        printf(", \"collisions\": %zu, \"joint_decisions\": %zu, \"waits\": %zu, \"scans\": %zu,\n"
               "   \"plans\": ",
               fr->collisions, fr->joint_decisions, fr->waits, fr->scans);
        print_plans(fr->plans, fr->n_plans, "    ");
        printf(",\n   \"subgoals\": ");
        print_subgoals(fr->subgoals, fr->n_subgoals);
        printf("}");
    }
    printf("]}\n");
}

static void print_fleet_text(const char *path, const scenario_t *s, const fleet_report_t *r)
{
    printf("%s: %s, %zu robots %s\n", path, hyb_method_name(s->planner.method), r->n_robots,
           scenario_interaction_name(s->interaction));
    for (size_t i = 0; i < r->n_robots; i++) {
        const fleet_robot_report_t *fr = &r->robots[i];
        printf("  %-16s %-8s %8.2f m %7.1f s  %zu replans  clearance %.3f m  separation ", fr->name,
               run_outcome_name(fr->outcome), fr->travel_m, fr->sim_time_s,
               fr->n_plans > 0 ? fr->n_plans - 1 : 0, fr->min_clearance_m);
        if (isfinite(fr->min_separation_m)) {
            printf("%.3f m", fr->min_separation_m);
        } else {
            printf("-");
        }
        printf("  collisions %zu  joint %zu  waits %zu\n", fr->collisions, fr->joint_decisions,
               fr->waits);
    }
    printf("minimum separation ");
    if (isfinite(r->min_separation_m)) {
        printf("%.3f m", r->min_separation_m);
    } else {
        printf("-");
    }
    printf(" (centre to centre), %zu collisions, %zu joint decisions (%zu without a feasible pair,"
           " longest %.3f ms)\n",
           r->collisions, r->joint_decisions, r->fallbacks, r->choose_ms_max);
}

/* A scenario with robots: all of them in one run (scenario_run_fleet()). */
static int run_fleet(const char *path, const scenario_t *s, const grid_t *map, int json,
                     const char *png)
{
    fleet_report_t r;
    char err[PLAN_DETAIL_LEN];
    int rc = scenario_run_fleet(s, map, &r, err);
    int status = 0;
    if (rc != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: %s: %s\n", path, err);
        status = run_status(rc);
    } else {
        if (json) {
            print_fleet_json(path, s, &r);
        } else {
            print_fleet_text(path, s, &r);
        }
        route_t *rt = calloc(r.n_robots, sizeof(*rt));
        if (rt == NULL) {
            status = EXIT_INTERNAL;
        }
        for (size_t i = 0; rt != NULL && i < r.n_robots; i++) {
            rt[i] = (route_t){{s->robots[i].start[0], s->robots[i].start[1]},
                              {s->robots[i].goal[0], s->robots[i].goal[1]},
                              r.robots[i].subgoals,
                              r.robots[i].n_subgoals};
        }
        if (rt != NULL && png != NULL && draw(png, map, rt, r.n_robots, s, r.sim_time_s) != 0) {
            status = EXIT_INTERNAL;
        }
        free(rt);
        for (size_t i = 0; i < r.n_robots; i++) {
            const fleet_robot_report_t *fr = &r.robots[i];
            char who[SCN_NAME_MAX + 3];
            snprintf(who, sizeof(who), "%s: ", fr->name);
            int os = outcome_status(path, who, fr->outcome, s->robots[i].goal, fr->final_x,
                                    fr->final_y, s->max_time);
            status = status == 0 ? os : status;
        }
        if (r.collisions > 0) {
            fprintf(stderr, "owmr-hybrid: error: %s: %zu collisions\n", path, r.collisions);
            status = status == 0 ? EXIT_COLLISION : status;
        }
    }
    fleet_report_free(&r);
    return status;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"method", required_argument, NULL, 'm'}, {"scale", required_argument, NULL, 'k'},
        {"search", required_argument, NULL, 's'}, {"json", no_argument, NULL, 'j'},
        {"png", required_argument, NULL, 'p'},    {"max-cells", required_argument, NULL, 'C'},
        {"help", no_argument, NULL, 'h'},         {NULL, 0, NULL, 0},
    };
    const char *method_s = NULL, *search_s = NULL, *png = NULL;
    long scale = 0, max_cells = (long)MAP_MAX_CELLS_DEFAULT;
    int json = 0, c;
    char *end;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'm':
            method_s = optarg;
            break;
        case 's':
            search_s = optarg;
            break;
        case 'j':
            json = 1;
            break;
        case 'p':
            png = optarg;
            break;
        case 'k':
            errno = 0;
            scale = strtol(optarg, &end, 10);
            if (errno || end == optarg || *end || scale < 1 || scale > 1000) {
                fprintf(stderr,
                        "owmr-hybrid: error: --scale must be an integer in 1..1000, not '%s'\n",
                        optarg);
                return EXIT_USAGE;
            }
            break;
        case 'C':
            errno = 0;
            max_cells = strtol(optarg, &end, 10);
            if (errno || end == optarg || *end || max_cells < 1 || max_cells > GRID_MAX_CELLS) {
                fprintf(stderr,
                        "owmr-hybrid: error: --max-cells must be an integer in 1..%ld, not '%s'\n",
                        (long)GRID_MAX_CELLS, optarg);
                return EXIT_USAGE;
            }
            break;
        case 'h':
            print_usage(stdout);
            return 0;
        default:
            print_usage(stderr);
            fprintf(stderr, "owmr-hybrid: error: unknown or incomplete option '%s'\n",
                    argv[optind - 1]);
            return EXIT_USAGE;
        }
    }
    if (optind != argc - 1) {
        print_usage(stderr);
        fprintf(stderr, "owmr-hybrid: error: %s\n",
                optind >= argc ? "no scenario given" : "more than one scenario given");
        return EXIT_USAGE;
    }
    const char *path = argv[optind];
    scenario_t s;
    char err[PLAN_DETAIL_LEN];
    if (scenario_load(path, &s, err) != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: %s\n", err);
        return EXIT_INPUT;
    }
    if (method_s != NULL && hyb_method_parse(method_s, &s.planner.method) != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: unknown --method '%s' (hybrid, fahp or astar)\n",
                method_s);
        scenario_free(&s);
        return EXIT_USAGE;
    }
    if (search_s != NULL && hyb_search_parse(search_s, &s.planner.search) != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: unknown --search '%s' (astar or jps)\n", search_s);
        scenario_free(&s);
        return EXIT_USAGE;
    }
    if (scale > 0) {
        s.planner.scale = (int32_t)scale;
    }
    grid_t map;
    char merr[PLAN_DETAIL_LEN];
    if (map_load_budget(s.map_path, (size_t)max_cells, &map, merr) != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: %s: map: %s\n", path, merr);
        scenario_free(&s);
        return EXIT_INPUT;
    }
    if (scenario_check_map(&s, &map, err) != PLAN_OK) {
        fprintf(stderr, "owmr-hybrid: error: %s\n", err);
        grid_free(&map);
        scenario_free(&s);
        return EXIT_INPUT;
    }
    int status =
        s.has_robots ? run_fleet(path, &s, &map, json, png) : run_one(path, &s, &map, json, png);
    grid_free(&map);
    scenario_free(&s);
    return status;
}
