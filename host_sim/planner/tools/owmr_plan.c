/* owmr-plan: plans once on a ROS map_server map and prints the result.
 *
 * Exit status: 0 planned, 1 internal error, 2 bad command line, 3 bad map or
 * scenario, 4 start or goal outside the map or in an obstacle, 5 goal
 * unreachable, 6 method not available. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "owmr_input/map.h"
#include "owmr_methods/plan.h"

enum {
    EXIT_INTERNAL = 1,
    EXIT_USAGE = 2,
    EXIT_MAP = 3,
    EXIT_ENDPOINT = 4,
    EXIT_NOPATH = 5,
    EXIT_NOSYS = 6
};

static void print_usage(FILE *f)
{
    fprintf(f, "Usage: owmr-plan MAP.yaml --start X,Y --goal X,Y [options]\n"
               "Plans a path on a ROS map_server map (YAML + PGM/PNG). Coordinates are\n"
               "metres in the map frame: origin is the lower-left pixel, y points up.\n"
               "\n"
               "Options:\n"
               "  --method NAME        planning method (default astar):\n");
    for (const plan_method_t *m = plan_methods; m->name != NULL; m++) {
        fprintf(f, "                         %-7s %s\n", m->name, m->summary);
    }
    fprintf(
        f, "  --scale K            downscale the grid by the integer K >= 1 (default 1)\n"
           "  --robot-radius R     inflate obstacles by R metres (default 0)\n"
           "  --scenario FILE      scenario YAML for the fahp and hybrid methods\n"
           "  --json               print one JSON object instead of a summary\n"
           "  --no-path            leave the path out of the JSON (benchmarks)\n"
           "  --png FILE           draw the map and the path into FILE\n"
           "  --cspace FILE        write the grid the search runs on (the map inflated by\n"
           "                       the robot radius) into FILE as an 8-bit PGM, top row\n"
           "                       first: 0 obstacle, 128 inflated, 255 free (its comment\n"
           "                       line: resolution and origin)\n"
           "  --repeat N           plan N times, report the median time (default 1)\n"
           "  --max-cells N        refuse a map image of more than N cells (default 10^8,\n"
           "                       at most 2^28), checked before the image is decoded\n"
           "  -h, --help           this text\n"
           "\n"
           "Examples:\n"
           "  owmr-plan host_sim/maps/warehouse.yaml --start 5,5 --goal 75,55\n"
           "  owmr-plan host_sim/maps/warehouse.yaml --start 5,5 --goal 75,55 --scale 15 --json\n");
}

static int fail(int code, const char *fmt, const char *a, const char *b)
{
    fprintf(stderr, "owmr-plan: error: ");
    fprintf(stderr, fmt, a, b);
    fputc('\n', stderr);
    return code;
}

static int parse_point(const char *s, double *x, double *y)
{
    char *end;
    errno = 0;
    *x = strtod(s, &end);
    if (errno != 0 || end == s || *end != ',' || !isfinite(*x)) {
        return -1;
    }
    const char *t = end + 1;
    *y = strtod(t, &end);
    if (errno != 0 || end == t || *end != '\0' || !isfinite(*y)) {
        return -1;
    }
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Marks a (2r+1)^2 square around c in the overlay. */
static void mark(uint8_t *ov, const grid_t *g, grid_cell_t c, int32_t r, uint8_t v)
{
    for (int32_t y = c.y - r; y <= c.y + r; y++) {
        for (int32_t x = c.x - r; x <= c.x + r; x++) {
            if (grid_in_bounds(g, x, y)) {
                ov[(size_t)y * g->width + x] = v;
            }
        }
    }
}

/* The configuration space as a PGM (P5, top row first): 0 where the map has an
 * obstacle, 128 where only the inflation blocks the cell, 255 where it is free.
 * A comment line gives the resolution and the origin (m). */
static int write_cspace(const char *file, const grid_t *map, const grid_t *cs)
{
    FILE *f = fopen(file, "wb");
    if (f == NULL) {
        return fail(EXIT_INTERNAL, "cannot write %s: %s", file, strerror(errno));
    }
    fprintf(f, "P5\n# resolution %.17g origin %.17g %.17g\n%d %d\n255\n", map->resolution,
            map->origin_x, map->origin_y, map->width, map->height);
    for (int32_t y = map->height - 1; y >= 0; y--) {
        for (int32_t x = 0; x < map->width; x++) {
            const size_t i = (size_t)y * (size_t)map->width + (size_t)x;
            fputc(map->cells[i] ? 0 : (cs->cells[i] ? 128 : 255), f);
        }
    }
    if (ferror(f) != 0 || fclose(f) != 0) {
        return fail(EXIT_INTERNAL, "cannot write %s: %s", file, strerror(errno));
    }
    return 0;
}

static int draw_png(const char *file, const grid_t *map, const grid_t *cs, const plan_path_t *p,
                    grid_cell_t s, grid_cell_t t, int have_path)
{
    const size_t n = (size_t)map->width * (size_t)map->height;
    uint8_t *ov = calloc(n, 1);
    if (ov == NULL) {
        return fail(EXIT_INTERNAL, "%s%s", "out of memory for the picture", "");
    }
    for (size_t i = 0; i < n; i++) {
        if (cs->cells[i] && !map->cells[i]) {
            ov[i] = 1;
        }
    }
    for (size_t i = 0; have_path && i < p->n; i++) {
        mark(ov, map, p->cells[i], 0, 2);
    }
    mark(ov, map, s, 2, 3);
    mark(ov, map, t, 2, 4);
    char err[PLAN_DETAIL_LEN];
    int rc = map_write_png(file, map, ov, err);
    free(ov);
    return rc == PLAN_OK ? 0 : fail(EXIT_INTERNAL, "%s%s", err, "");
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"start", required_argument, NULL, 's'},
        {"goal", required_argument, NULL, 'g'},
        {"method", required_argument, NULL, 'm'},
        {"scale", required_argument, NULL, 'k'},
        {"robot-radius", required_argument, NULL, 'r'},
        {"scenario", required_argument, NULL, 'S'},
        {"json", no_argument, NULL, 'j'},
        {"no-path", no_argument, NULL, 'n'},
        {"png", required_argument, NULL, 'p'},
        {"cspace", required_argument, NULL, 'c'},
        {"repeat", required_argument, NULL, 'R'},
        {"max-cells", required_argument, NULL, 'C'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *start_s = NULL, *goal_s = NULL, *method_s = "astar", *png = NULL, *scenario = NULL;
    const char *cspace = NULL;
    long scale = 1, repeat = 1, max_cells = (long)MAP_MAX_CELLS_DEFAULT;
    double radius = 0.0;
    int json = 0, no_path = 0, c;
    char *end;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 's':
            start_s = optarg;
            break;
        case 'g':
            goal_s = optarg;
            break;
        case 'm':
            method_s = optarg;
            break;
        case 'S':
            scenario = optarg;
            break;
        case 'j':
            json = 1;
            break;
        case 'n':
            no_path = 1;
            break;
        case 'p':
            png = optarg;
            break;
        case 'c':
            cspace = optarg;
            break;
        case 'k':
            errno = 0;
            scale = strtol(optarg, &end, 10);
            if (errno || end == optarg || *end || scale < 1 || scale > 100000) {
                return fail(EXIT_USAGE, "--scale must be an integer >= 1, not '%s'%s", optarg, "");
            }
            break;
        case 'R':
            errno = 0;
            repeat = strtol(optarg, &end, 10);
            if (errno || end == optarg || *end || repeat < 1 || repeat > 100000) {
                return fail(EXIT_USAGE, "--repeat must be an integer in 1..100000, not '%s'%s",
                            optarg, "");
            }
            break;
        case 'C':
            errno = 0;
            max_cells = strtol(optarg, &end, 10);
            if (errno || end == optarg || *end || max_cells < 1 || max_cells > GRID_MAX_CELLS) {
                return fail(EXIT_USAGE,
                            "--max-cells must be an integer in 1..268435456, not '%s'%s", optarg,
                            "");
            }
            break;
        case 'r':
            errno = 0;
            radius = strtod(optarg, &end);
            if (errno || end == optarg || *end || !isfinite(radius) || radius < 0.0) {
                return fail(EXIT_USAGE, "--robot-radius must be a number >= 0 (metres), not '%s'%s",
                            optarg, "");
            }
            break;
        case 'h':
            print_usage(stdout);
            return 0;
        default:
            print_usage(stderr);
            return fail(EXIT_USAGE, "unknown or incomplete option '%s'%s", argv[optind - 1], "");
        }
    }
    if (optind != argc - 1) {
        print_usage(stderr);
        return fail(EXIT_USAGE, "%s%s",
                    optind >= argc ? "no map YAML given" : "more than one map given", "");
    }
    const char *map_path = argv[optind];
    double sx, sy, gx, gy;
    if (start_s == NULL || parse_point(start_s, &sx, &sy)) {
        return fail(EXIT_USAGE, "--start must be X,Y in metres, not '%s'%s",
                    start_s ? start_s : "(missing)", "");
    }
    if (goal_s == NULL || parse_point(goal_s, &gx, &gy)) {
        return fail(EXIT_USAGE, "--goal must be X,Y in metres, not '%s'%s",
                    goal_s ? goal_s : "(missing)", "");
    }
    const plan_method_t *method = plan_method_find(method_s);
    if (method == NULL) {
        return fail(EXIT_USAGE, "unknown --method '%s' (astar, jps, fahp, hybrid)%s", method_s, "");
    }

    grid_t map, cs;
    char err[PLAN_DETAIL_LEN];
    int rc = map_load_budget(map_path, (size_t)max_cells, &map, err);
    if (rc != PLAN_OK) {
        return fail(EXIT_MAP, "%s%s", err, "");
    }
    rc = grid_inflate(&cs, &map, radius);
    if (rc != PLAN_OK) {
        grid_free(&map);
        return fail(EXIT_INTERNAL, "inflating the map: %s%s", plan_strerror(rc), "");
    }
    /* Written before planning, so that a failed plan can still be drawn. */
    if (cspace != NULL && write_cspace(cspace, &map, &cs) != 0) {
        grid_free(&cs);
        grid_free(&map);
        return EXIT_INTERNAL;
    }
    plan_request_t rq = {
        .map = &map,
        .cspace = &cs,
        .start_x = sx,
        .start_y = sy,
        .goal_x = gx,
        .goal_y = gy,
        .scale = (int32_t)scale,
        .robot_radius = radius,
        .ws = plan_ws_create(),
        .scenario = scenario,
    };
    plan_path_t path;
    plan_path_init(&path);
    double *times = calloc((size_t)repeat, sizeof *times);
    int status = 0;
    char where[160];
    const double x0 = map.origin_x, y0 = map.origin_y;
    const double x1 = x0 + map.width * map.resolution, y1 = y0 + map.height * map.resolution;
    snprintf(where, sizeof where, "the map spans x %.3f..%.3f, y %.3f..%.3f m", x0, x1, y0, y1);
    if (rq.ws == NULL || times == NULL) {
        status = fail(EXIT_INTERNAL, "%s%s", "out of memory", "");
        goto done;
    }
    if (grid_world_to_cell(&cs, sx, sy, &rq.start) != PLAN_OK) {
        status = fail(EXIT_ENDPOINT, "start %s is outside the map (%s)", start_s, where);
        goto done;
    }
    if (grid_world_to_cell(&cs, gx, gy, &rq.goal) != PLAN_OK) {
        status = fail(EXIT_ENDPOINT, "goal %s is outside the map (%s)", goal_s, where);
        goto done;
    }
    err[0] = '\0';
    for (long i = 0; i < repeat; i++) {
        rc = method->run(&rq, &path, err);
        times[i] = path.time_ms;
        if (rc != PLAN_OK) {
            break;
        }
    }
    if (rc != PLAN_OK) {
        char what[200];
        const char *infl = radius > 0.0 ? " (obstacles inflated by the robot radius)" : "";
        switch (rc) {
        case PLAN_ESTART_BLOCKED:
            snprintf(what, sizeof what, "start %s is inside an obstacle%s%s", start_s, infl,
                     scale > 1 ? " or its downscaled cell is blocked" : "");
            status = fail(EXIT_ENDPOINT, "%s%s", what, "");
            break;
        case PLAN_EGOAL_BLOCKED:
            snprintf(what, sizeof what, "goal %s is inside an obstacle%s%s", goal_s, infl,
                     scale > 1 ? " or its downscaled cell is blocked" : "");
            status = fail(EXIT_ENDPOINT, "%s%s", what, "");
            break;
        case PLAN_ESTART_OUTSIDE:
        case PLAN_EGOAL_OUTSIDE:
            status = fail(EXIT_ENDPOINT, "%s (%s)", plan_strerror(rc), where);
            break;
        case PLAN_ENOPATH:
            if (err[0] != '\0') {
                fprintf(stderr, "owmr-plan: error: goal %s is unreachable from start %s: %s\n",
                        goal_s, start_s, err);
            } else {
                fprintf(stderr,
                        "owmr-plan: error: goal %s is unreachable from start %s"
                        " (searched %llu cells%s)\n",
                        goal_s, start_s, (unsigned long long)path.expanded, infl);
            }
            status = EXIT_NOPATH;
            break;
        case PLAN_ESCENARIO:
            status = fail(EXIT_MAP, "%s%s", err, "");
            break;
        case PLAN_ENOSYS:
            status = fail(EXIT_NOSYS, "method '%s' is not available in this build%s", method_s, "");
            break;
        default:
            status = fail(EXIT_INTERNAL, "planning failed: %s%s",
                          err[0] != '\0' ? err : plan_strerror(rc), "");
        }
        goto done;
    }
    qsort(times, (size_t)repeat, sizeof *times, cmp_double);
    const double median =
        repeat % 2 ? times[repeat / 2] : 0.5 * (times[repeat / 2 - 1] + times[repeat / 2]);
    if (json) {
        printf("{\"method\": \"%s\", \"map\": \"", method->name);
        for (const char *q = map_path; *q; q++) {
            if (*q == '"' || *q == '\\') {
                putchar('\\');
            }
            putchar(*q);
        }
        printf(
            "\", \"width\": %d, \"height\": %d, \"resolution\": %.17g, \"origin\": [%.17g, %.17g],"
            " \"start\": [%.17g, %.17g], \"goal\": [%.17g, %.17g],"
            " \"start_cell\": [%d, %d], \"goal_cell\": [%d, %d],"
            " \"scale\": %ld, \"robot_radius\": %.17g,"
            " \"length_m\": %.17g, \"cost_cells\": %.17g, \"n_points\": %zu,"
            " \"expanded\": %llu, \"time_ms\": %.6f, \"repeat\": %ld",
            map.width, map.height, map.resolution, map.origin_x, map.origin_y, sx, sy, gx, gy,
            rq.start.x, rq.start.y, rq.goal.x, rq.goal.y, scale, radius, path.length_m, path.cost,
            path.n, (unsigned long long)path.expanded, median, repeat);
        if (!no_path) {
            printf(", \"path\": [");
            for (size_t i = 0; i < path.n; i++) {
                printf("%s[%.17g, %.17g]", i ? ", " : "", path.xy[2 * i], path.xy[2 * i + 1]);
            }
            printf("], \"path_cells\": [");
            for (size_t i = 0; i < path.n; i++) {
                printf("%s[%d, %d]", i ? ", " : "", path.cells[i].x, path.cells[i].y);
            }
            printf("]");
        }
        printf("}\n");
    } else {
        printf("%s: %.3f m through %zu points, %llu nodes expanded, %.3f ms%s\n", method->name,
               path.length_m, path.n, (unsigned long long)path.expanded, median,
               repeat > 1 ? " (median)" : "");
        printf("map %s: %dx%d cells of %.3f m, scale %ld, robot radius %.3f m\n", map_path,
               map.width, map.height, map.resolution, scale, radius);
    }
    if (png != NULL) {
        status = draw_png(png, &map, &cs, &path, rq.start, rq.goal, 1);
    }
done:
    free(times);
    plan_path_free(&path);
    plan_ws_destroy(rq.ws);
    grid_free(&cs);
    grid_free(&map);
    return status;
}
