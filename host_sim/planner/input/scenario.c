/* Scenario files: the YAML (libyaml) into a scenario_t, its robots included
 * (their checks across robots: scenario_robots.c). */
#define _POSIX_C_SOURCE 200809L
#include "owmr_input/scenario.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

#include "input_internal.h"

/* ---- YAML helpers -------------------------------------------------------- */

typedef struct {
    yaml_document_t doc;
    const char *path;
    char *err;
} scn_ctx_t;

/* Writes "FILE:LINE: message" (or "FILE: message" without a node) into the
 * detail buffer and returns PLAN_ESCENARIO. */
static int fail(scn_ctx_t *c, const yaml_node_t *n, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static int fail(scn_ctx_t *c, const yaml_node_t *n, const char *fmt, ...)
{
    char msg[PLAN_DETAIL_LEN];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);
    if (n != NULL) {
        plan_set_detail(c->err, "%.200s:%lu: %.300s", c->path,
                        (unsigned long)n->start_mark.line + 1, msg);
    } else {
        plan_set_detail(c->err, "%.200s: %.300s", c->path, msg);
    }
    return PLAN_ESCENARIO;
}

static yaml_node_t *node(scn_ctx_t *c, int id)
{
    return yaml_document_get_node(&c->doc, id);
}

/* The key k of a mapping of section `where` (sensor, robots, ...) as a
 * string: a key that is not a plain scalar (a list, a mapping: `? []`) is
 * refused, never read as one. */
static int get_key(scn_ctx_t *c, yaml_node_t *k, const char *where, const char **key)
{
    if (k == NULL || k->type != YAML_SCALAR_NODE) {
        return fail(c, k, "the keys of '%s' must be plain words, not a %s", where,
                    k != NULL && k->type == YAML_SEQUENCE_NODE ? "list" : "mapping");
    }
    *key = (const char *)k->data.scalar.value;
    return PLAN_OK;
}

static int get_number(scn_ctx_t *c, yaml_node_t *n, const char *key, double *out)
{
    if (n == NULL || n->type != YAML_SCALAR_NODE) {
        return fail(c, n, "'%s' must be a number", key);
    }
    const char *s = (const char *)n->data.scalar.value;
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (s[0] == '\0' || *end != '\0' || errno == ERANGE || !isfinite(v)) {
        return fail(c, n, "'%s' must be a finite number, got '%s'", key, s);
    }
    *out = v;
    return PLAN_OK;
}

static int get_string(scn_ctx_t *c, yaml_node_t *n, const char *key, const char **out)
{
    if (n == NULL || n->type != YAML_SCALAR_NODE) {
        return fail(c, n, "'%s' must be a string", key);
    }
    *out = (const char *)n->data.scalar.value;
    return PLAN_OK;
}

/* A sequence of nmin..nmax numbers. */
static int get_vec(scn_ctx_t *c, yaml_node_t *n, const char *key, size_t nmin, size_t nmax,
                   double *out, size_t *count)
{
    if (n == NULL || n->type != YAML_SEQUENCE_NODE) {
        return fail(c, n, "'%s' must be a list of %zu to %zu numbers", key, nmin, nmax);
    }
    size_t k = (size_t)(n->data.sequence.items.top - n->data.sequence.items.start);
    if (k < nmin || k > nmax) {
        return fail(c, n, "'%s' must be a list of %zu to %zu numbers, got %zu", key, nmin, nmax, k);
    }
    for (size_t i = 0; i < k; i++) {
        int err = get_number(c, node(c, n->data.sequence.items.start[i]), key, &out[i]);
        if (err != PLAN_OK) {
            return err;
        }
    }
    if (count != NULL) {
        *count = k;
    }
    return PLAN_OK;
}

static int check_range(scn_ctx_t *c, yaml_node_t *n, const char *key, double v, double lo,
                       double hi, int lo_open)
{
    if ((lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) {
        return fail(c, n, "'%s' = %g is out of range (%s%g .. %g)", key, v, lo_open ? ">" : "", lo,
                    hi);
    }
    return PLAN_OK;
}

#define TRY(expr)                                                                                  \
    do {                                                                                           \
        int try_err_ = (expr);                                                                     \
        if (try_err_ != PLAN_OK) {                                                                 \
            return try_err_;                                                                       \
        }                                                                                          \
    } while (0)

/* ---- sections ------------------------------------------------------------ */

static int parse_sensor(scn_ctx_t *c, yaml_node_t *m, scenario_t *s, int *has_lidar_range)
{
    if (m->type != YAML_MAPPING_NODE) {
        return fail(c, m, "'sensor' must be a mapping");
    }
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(c, p->key), *v = node(c, p->value);
        const char *key = "";
        TRY(get_key(c, k, "sensor", &key));
        if (strcmp(key, "range") == 0) {
            TRY(get_number(c, v, "sensor.range", &s->planner.r_s));
            TRY(check_range(c, v, "sensor.range", s->planner.r_s, 0.0, 1e3, 1));
        } else if (strcmp(key, "resolution_deg") == 0) {
            TRY(get_number(c, v, "sensor.resolution_deg", &s->planner.dtheta_deg));
            TRY(check_range(c, v, "sensor.resolution_deg", s->planner.dtheta_deg, 0.25, 180.0, 0));
        } else if (strcmp(key, "lidar_range") == 0) {
            TRY(get_number(c, v, "sensor.lidar_range", &s->lidar_range));
            TRY(check_range(c, v, "sensor.lidar_range", s->lidar_range, 0.0, 1e3, 1));
            *has_lidar_range = 1;
        } else if (strcmp(key, "lidar_rays") == 0) {
            double r;
            TRY(get_number(c, v, "sensor.lidar_rays", &r));
            TRY(check_range(c, v, "sensor.lidar_rays", r, SCN_RAYS_MIN, SCN_RAYS_MAX, 0));
            if (r != floor(r)) {
                return fail(c, v, "'sensor.lidar_rays' must be an integer");
            }
            s->lidar_rays = (size_t)r;
        } else {
            return fail(c, k,
                        "unknown key 'sensor.%s' (range, resolution_deg, lidar_range, lidar_rays)",
                        key);
        }
    }
    return PLAN_OK;
}

static int parse_fahp(scn_ctx_t *c, yaml_node_t *m, scenario_t *s)
{
    if (m->type != YAML_MAPPING_NODE) {
        return fail(c, m, "'fahp' must be a mapping");
    }
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(c, p->key), *v = node(c, p->value);
        const char *key = "";
        TRY(get_key(c, k, "fahp", &key));
        if (strcmp(key, "a") == 0) {
            TRY(get_number(c, v, "fahp.a", &s->fahp.a));
        } else if (strcmp(key, "b") == 0) {
            TRY(get_number(c, v, "fahp.b", &s->fahp.b));
        } else if (strcmp(key, "c") == 0) {
            TRY(get_number(c, v, "fahp.c", &s->fahp.c));
        } else if (strcmp(key, "d") == 0) {
            TRY(get_number(c, v, "fahp.d", &s->fahp.d));
        } else if (strcmp(key, "method") == 0) {
            const char *name = "";
            TRY(get_string(c, v, "fahp.method", &name));
            if (fahp_method_parse(name, &s->fahp.method) != PLAN_OK) {
                return fail(c, v, "unknown fahp.method '%s' (chang or buckley)", name);
            }
        } else {
            return fail(c, k, "unknown key 'fahp.%s' (a, b, c, d, method)", key);
        }
    }
    return PLAN_OK;
}

static int parse_planner(scn_ctx_t *c, yaml_node_t *m, scenario_t *s)
{
    if (m->type != YAML_MAPPING_NODE) {
        return fail(c, m, "'planner' must be a mapping");
    }
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(c, p->key), *v = node(c, p->value);
        const char *key = "";
        TRY(get_key(c, k, "planner", &key));
        if (strcmp(key, "method") == 0) {
            const char *name = "";
            TRY(get_string(c, v, "planner.method", &name));
            if (hyb_method_parse(name, &s->planner.method) != PLAN_OK) {
                return fail(c, v, "unknown planner.method '%s' (hybrid, fahp or astar)", name);
            }
        } else if (strcmp(key, "search") == 0) {
            const char *name = "";
            TRY(get_string(c, v, "planner.search", &name));
            if (hyb_search_parse(name, &s->planner.search) != PLAN_OK) {
                return fail(c, v, "unknown planner.search '%s' (astar or jps)", name);
            }
        } else if (strcmp(key, "scale") == 0) {
            double k2;
            TRY(get_number(c, v, "planner.scale", &k2));
            TRY(check_range(c, v, "planner.scale", k2, 1.0, 1000.0, 0));
            if (k2 != floor(k2)) {
                return fail(c, v, "'planner.scale' must be an integer");
            }
            s->planner.scale = (int32_t)k2;
        } else if (strcmp(key, "safety_margin") == 0) {
            TRY(get_number(c, v, "planner.safety_margin", &s->planner.safety_margin));
            TRY(check_range(c, v, "planner.safety_margin", s->planner.safety_margin, 0.0, 100.0,
                            0));
        } else if (strcmp(key, "goal_tolerance") == 0) {
            TRY(get_number(c, v, "planner.goal_tolerance", &s->planner.goal_tol));
            TRY(check_range(c, v, "planner.goal_tolerance", s->planner.goal_tol, 0.0, 100.0, 1));
        } else {
            return fail(
                c, k,
                "unknown key 'planner.%s' (method, scale, search, safety_margin, goal_tolerance)",
                key);
        }
    }
    return PLAN_OK;
}

static int parse_obstacle(scn_ctx_t *c, yaml_node_t *m, world_obstacle_t *o)
{
    if (m->type != YAML_MAPPING_NODE) {
        return fail(c, m, "each obstacle must be a mapping");
    }
    memset(o, 0, sizeof(*o));
    o->vanish = INFINITY;
    int has_shape = 0, has_center = 0, has_radius = 0, has_size = 0;
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(c, p->key), *v = node(c, p->value);
        const char *key = "";
        TRY(get_key(c, k, "obstacles", &key));
        double vec[2];
        if (strcmp(key, "shape") == 0) {
            const char *name = "";
            TRY(get_string(c, v, "shape", &name));
            if (strcmp(name, "circle") == 0) {
                o->shape = WORLD_CIRCLE;
            } else if (strcmp(name, "rect") == 0) {
                o->shape = WORLD_RECT;
            } else {
                return fail(c, v, "unknown obstacle shape '%s' (circle or rect)", name);
            }
            has_shape = 1;
        } else if (strcmp(key, "center") == 0) {
            TRY(get_vec(c, v, "center", 2, 2, vec, NULL));
            o->x = vec[0];
            o->y = vec[1];
            has_center = 1;
        } else if (strcmp(key, "radius") == 0) {
            TRY(get_number(c, v, "radius", &o->radius));
            TRY(check_range(c, v, "radius", o->radius, 0.0, 1e4, 1));
            has_radius = 1;
        } else if (strcmp(key, "size") == 0) {
            TRY(get_vec(c, v, "size", 2, 2, vec, NULL));
            TRY(check_range(c, v, "size[0]", vec[0], 0.0, 1e4, 1));
            TRY(check_range(c, v, "size[1]", vec[1], 0.0, 1e4, 1));
            o->w = vec[0];
            o->h = vec[1];
            has_size = 1;
        } else if (strcmp(key, "velocity") == 0) {
            TRY(get_vec(c, v, "velocity", 2, 2, vec, NULL));
            o->vx = vec[0];
            o->vy = vec[1];
        } else if (strcmp(key, "appear") == 0) {
            TRY(get_number(c, v, "appear", &o->appear));
            TRY(check_range(c, v, "appear", o->appear, 0.0, 1e9, 0));
        } else if (strcmp(key, "vanish") == 0) {
            TRY(get_number(c, v, "vanish", &o->vanish));
        } else {
            return fail(
                c, k,
                "unknown obstacle key '%s' (shape, center, radius, size, velocity, appear, vanish)",
                key);
        }
    }
    if (!has_shape || !has_center) {
        return fail(c, m, "an obstacle needs 'shape' and 'center'");
    }
    if (o->shape == WORLD_CIRCLE && !has_radius) {
        return fail(c, m, "a circle obstacle needs 'radius'");
    }
    if (o->shape == WORLD_RECT && !has_size) {
        return fail(c, m, "a rect obstacle needs 'size: [w, h]'");
    }
    if (!(o->vanish > o->appear)) {
        return fail(c, m, "'vanish' (%g) must be later than 'appear' (%g)", o->vanish, o->appear);
    }
    return PLAN_OK;
}

static unsigned long line_of(const yaml_node_t *n)
{
    return (unsigned long)n->start_mark.line + 1;
}

/* A robot's name: 1..SCN_NAME_MAX characters of [A-Za-z0-9_]. */
static bool name_ok(const char *name)
{
    size_t n = strlen(name);
    if (n == 0 || n > SCN_NAME_MAX) {
        return false;
    }
    for (size_t i = 0; i < n; i++) {
        char ch = name[i];
        if (!((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') ||
              ch == '_')) {
            return false;
        }
    }
    return true;
}

/* One entry of robots: (entry i). */
static int parse_robot(scn_ctx_t *c, yaml_node_t *m, size_t i, scenario_robot_t *r)
{
    if (m == NULL || m->type != YAML_MAPPING_NODE) {
        return fail(c, m, "robots[%zu] must be a mapping (name, start, goal, radius)", i);
    }
    memset(r, 0, sizeof(*r));
    r->radius = NAN; /* robot_radius, once the whole file is read */
    r->line = line_of(m);
    int has_name = 0, has_start = 0, has_goal = 0;
    for (yaml_node_pair_t *p = m->data.mapping.pairs.start; p < m->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(c, p->key), *v = node(c, p->value);
        const char *key = "";
        TRY(get_key(c, k, "robots", &key));
        if (strcmp(key, "name") == 0) {
            const char *name = "";
            TRY(get_string(c, v, "name", &name));
            if (!name_ok(name)) {
                return fail(c, v,
                            "robots[%zu].name '%.40s' must be 1 to %d characters of A-Z, a-z, 0-9 "
                            "and _ (it becomes part of LCM channel names)",
                            i, name, SCN_NAME_MAX);
            }
            snprintf(r->name, sizeof(r->name), "%s", name);
            has_name = 1;
        } else if (strcmp(key, "start") == 0) {
            TRY(get_vec(c, v, "start", 2, 3, r->start, NULL));
            r->start_line = line_of(v);
            has_start = 1;
        } else if (strcmp(key, "goal") == 0) {
            TRY(get_vec(c, v, "goal", 2, 3, r->goal, NULL));
            r->goal_line = line_of(v);
            has_goal = 1;
        } else if (strcmp(key, "radius") == 0) {
            TRY(get_number(c, v, "radius", &r->radius));
            TRY(check_range(c, v, "radius", r->radius, 0.0, 100.0, 0));
        } else {
            return fail(c, k, "unknown key 'robots[%zu].%s' (name, start, goal, radius)", i, key);
        }
    }
    if (!has_name || !has_start || !has_goal) {
        return fail(c, m, "robots[%zu]%s%s needs '%s'", i, has_name ? " " : "",
                    has_name ? r->name : "", !has_name ? "name" : (!has_start ? "start" : "goal"));
    }
    return PLAN_OK;
}

static int parse_robots(scn_ctx_t *c, yaml_node_t *v, scenario_t *s)
{
    if (v->type != YAML_SEQUENCE_NODE) {
        return fail(c, v, "'robots' must be a list of robots");
    }
    size_t n = (size_t)(v->data.sequence.items.top - v->data.sequence.items.start);
    if (n == 0) {
        return fail(c, v, "'robots' must list at least one robot");
    }
    if (n > (size_t)SCN_BUSES_MAX * SCN_NODES_PER_BUS) {
        return fail(c, v, "'robots' lists %zu robots, more than %d buses of %d node ids carry", n,
                    SCN_BUSES_MAX, SCN_NODES_PER_BUS);
    }
    free(s->robots);
    s->robots = calloc(n, sizeof(*s->robots));
    s->n_robots = 0;
    if (s->robots == NULL) {
        (void)fail(c, v, "out of memory");
        return PLAN_ENOMEM;
    }
    for (size_t i = 0; i < n; i++) {
        TRY(parse_robot(c, node(c, v->data.sequence.items.start[i]), i, &s->robots[i]));
        s->n_robots++;
    }
    return PLAN_OK;
}

/* The one robot of a top-level start and goal. */
static int single_robot(scn_ctx_t *c, const yaml_node_t *start, const yaml_node_t *goal,
                        scenario_t *s)
{
    s->robots = calloc(1, sizeof(*s->robots));
    if (s->robots == NULL) {
        (void)fail(c, NULL, "out of memory");
        return PLAN_ENOMEM;
    }
    scenario_robot_t *r = &s->robots[0];
    memcpy(r->start, s->start, sizeof(r->start));
    memcpy(r->goal, s->goal, sizeof(r->goal));
    r->radius = s->planner.robot_radius;
    r->node_id = 1;
    r->bus = 0;
    r->line = r->start_line = line_of(start);
    r->goal_line = line_of(goal);
    s->n_robots = 1;
    return PLAN_OK;
}

static int resolve_map(scn_ctx_t *c, yaml_node_t *v, const char *rel, scenario_t *s)
{
    if (rel[0] == '\0') {
        return fail(c, v, "'map' is empty");
    }
    const char *slash = strrchr(c->path, '/');
    int n;
    if (rel[0] == '/' || slash == NULL) {
        n = snprintf(s->map_path, sizeof(s->map_path), "%s", rel);
    } else {
        n = snprintf(s->map_path, sizeof(s->map_path), "%.*s/%s", (int)(slash - c->path), c->path,
                     rel);
    }
    if (n < 0 || (size_t)n >= sizeof(s->map_path)) {
        return fail(c, v, "'map' path is too long");
    }
    return PLAN_OK;
}

/* Keys of the closed-loop run (`owmr run`) that a planner scenario may share. */
static int is_run_key(const char *key)
{
    static const char *const keys[] = {
        "name", "controller",         "duration_s", "dt_s",         "mode",
        "seed", "localisation_noise", "plant_args", "firmware_args"};
    for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
        if (strcmp(key, keys[i]) == 0) {
            return 1;
        }
    }
    return PLAN_OK;
}

static int parse_root(scn_ctx_t *c, yaml_node_t *root, scenario_t *s)
{
    int has_map = 0, has_start = 0, has_goal = 0, has_lidar_range = 0;
    yaml_node_t *start_k = NULL, *goal_k = NULL, *start_v = NULL, *goal_v = NULL;
    yaml_node_t *robots_k = NULL, *robots_v = NULL, *fleet_k = NULL, *buses_k = NULL;
    if (root == NULL) {
        return fail(c, NULL, "the file is empty");
    }
    if (root->type != YAML_MAPPING_NODE) {
        return fail(c, root, "a scenario must be a mapping of keys (map, start, goal, ...)");
    }
    for (yaml_node_pair_t *p = root->data.mapping.pairs.start; p < root->data.mapping.pairs.top;
         p++) {
        yaml_node_t *k = node(c, p->key), *v = node(c, p->value);
        if (k->type != YAML_SCALAR_NODE) {
            return fail(c, k, "keys must be plain words");
        }
        const char *key = (const char *)k->data.scalar.value;
        size_t cnt;
        if (strcmp(key, "map") == 0) {
            const char *rel = "";
            TRY(get_string(c, v, "map", &rel));
            TRY(resolve_map(c, v, rel, s));
            has_map = 1;
        } else if (strcmp(key, "start") == 0) {
            TRY(get_vec(c, v, "start", 2, 3, s->start, &cnt));
            has_start = 1;
            start_k = k;
            start_v = v;
        } else if (strcmp(key, "goal") == 0) {
            TRY(get_vec(c, v, "goal", 2, 3, s->goal, &cnt));
            has_goal = 1;
            goal_k = k;
            goal_v = v;
        } else if (strcmp(key, "robots") == 0) {
            TRY(parse_robots(c, v, s));
            robots_k = k;
            robots_v = v;
        } else if (strcmp(key, "interaction") == 0) {
            const char *name = "";
            TRY(get_string(c, v, "interaction", &name));
            if (strcmp(name, "interacting") == 0) {
                s->interaction = SCN_INTERACTING;
            } else if (strcmp(name, "alone") == 0) {
                s->interaction = SCN_ALONE;
            } else {
                return fail(c, v, "unknown interaction '%s' (interacting or alone)", name);
            }
            fleet_k = fleet_k != NULL ? fleet_k : k;
        } else if (strcmp(key, "buses") == 0) {
            double b;
            TRY(get_number(c, v, "buses", &b));
            TRY(check_range(c, v, "buses", b, 1.0, SCN_BUSES_MAX, 0));
            if (b != floor(b)) {
                return fail(c, v, "'buses' must be an integer");
            }
            s->buses = (int)b;
            fleet_k = fleet_k != NULL ? fleet_k : k;
            buses_k = k;
        } else if (strcmp(key, "robot_radius") == 0) {
            TRY(get_number(c, v, "robot_radius", &s->planner.robot_radius));
            TRY(check_range(c, v, "robot_radius", s->planner.robot_radius, 0.0, 100.0, 0));
        } else if (strcmp(key, "sensor") == 0) {
            TRY(parse_sensor(c, v, s, &has_lidar_range));
        } else if (strcmp(key, "fahp") == 0) {
            TRY(parse_fahp(c, v, s));
        } else if (strcmp(key, "planner") == 0) {
            TRY(parse_planner(c, v, s));
        } else if (strcmp(key, "speed") == 0) {
            TRY(get_number(c, v, "speed", &s->speed));
            TRY(check_range(c, v, "speed", s->speed, 0.0, 100.0, 1));
        } else if (strcmp(key, "time_step") == 0) {
            TRY(get_number(c, v, "time_step", &s->time_step));
            TRY(check_range(c, v, "time_step", s->time_step, 0.0, 10.0, 1));
        } else if (strcmp(key, "max_time") == 0) {
            TRY(get_number(c, v, "max_time", &s->max_time));
            TRY(check_range(c, v, "max_time", s->max_time, 0.0, 1e7, 1));
        } else if (strcmp(key, "obstacles") == 0) {
            if (v->type != YAML_SEQUENCE_NODE) {
                return fail(c, v, "'obstacles' must be a list");
            }
            size_t n = (size_t)(v->data.sequence.items.top - v->data.sequence.items.start);
            if (n > SCN_OBSTACLES_MAX) {
                return fail(c, v, "'obstacles' lists %zu obstacles, more than the %d allowed", n,
                            SCN_OBSTACLES_MAX);
            }
            free(s->obs);
            s->obs = calloc(n ? n : 1, sizeof(*s->obs));
            s->n_obs = 0;
            if (s->obs == NULL) {
                (void)fail(c, v, "out of memory");
                return PLAN_ENOMEM;
            }
            for (size_t i = 0; i < n; i++) {
                TRY(parse_obstacle(c, node(c, v->data.sequence.items.start[i]), &s->obs[i]));
                s->n_obs++;
            }
        } else if (is_run_key(key)) {
            continue; /* read by `owmr run` (firmware, plant), not by the planner */
        } else {
            return fail(c, k,
                        "unknown key '%s' (map, start, goal, robots, robot_radius, sensor, "
                        "fahp, planner, speed, time_step, max_time, obstacles, interaction, buses)",
                        key);
        }
    }
    if (robots_k != NULL && (start_k != NULL || goal_k != NULL)) {
        const yaml_node_t *k = start_k != NULL ? start_k : goal_k;
        return fail(c, k,
                    "'%s' cannot be given with robots: (line %lu): each robot has its own start "
                    "and goal",
                    (const char *)k->data.scalar.value, line_of(robots_k));
    }
    if (robots_k == NULL && fleet_k != NULL) {
        return fail(c, fleet_k, "'%s' goes with robots: only",
                    (const char *)fleet_k->data.scalar.value);
    }
    if (robots_k != NULL) {
        if (!has_map) {
            return fail(c, root, "a scenario needs 'map' and 'robots' (or 'start' and 'goal')");
        }
        s->has_robots = true;
        for (size_t i = 0; i < s->n_robots; i++) {
            if (isnan(s->robots[i].radius)) {
                s->robots[i].radius = s->planner.robot_radius;
            }
        }
        TRY(scn_check_fleet(s, line_of(robots_v), buses_k != NULL ? line_of(buses_k) : 0, c->err));
        memcpy(s->start, s->robots[0].start, sizeof(s->start));
        memcpy(s->goal, s->robots[0].goal, sizeof(s->goal));
    } else if (!has_map || !has_start || !has_goal) {
        return fail(c, root, "a scenario needs 'map', 'start' and 'goal'");
    } else {
        TRY(single_robot(c, start_v, goal_v, s));
    }
    if (!has_lidar_range) {
        s->lidar_range = s->planner.r_s + 2.0 * s->planner.robot_radius;
    }
    if (s->lidar_range < s->planner.r_s) {
        return fail(c, root, "'sensor.lidar_range' (%g) must be at least 'sensor.range' (%g)",
                    s->lidar_range, s->planner.r_s);
    }
    fahp_result_t fr;
    int err = fahp_weights(&s->fahp, &fr);
    if (err != PLAN_OK) {
        char msg[PLAN_DETAIL_LEN];
        fahp_explain(err, &s->fahp, &fr, msg, sizeof(msg));
        return fail(c, NULL, "fahp: %s", msg);
    }
    for (int i = 0; i < AHP_N; i++) {
        s->planner.weights[i] = fr.weights[i];
    }
    return PLAN_OK;
}

void scenario_defaults(scenario_t *s)
{
    memset(s, 0, sizeof(*s));
    fahp_params_default(&s->fahp);
    s->planner.method = HYB_HYBRID;
    s->planner.search = HYB_SEARCH_JPS;
    s->planner.scale = 1;
    s->planner.robot_radius = 0.0;
    s->planner.safety_margin = 0.05;
    s->planner.r_s = 2.0;
    s->planner.dtheta_deg = 10.0;
    s->planner.goal_tol = 0.1;
    s->lidar_rays = 720;
    s->speed = 1.0;
    s->time_step = 0.05;
    s->max_time = 3600.0;
    s->interaction = SCN_INTERACTING;
    s->buses = 1;
}

int scenario_load(const char *path, scenario_t *s, char err[PLAN_DETAIL_LEN])
{
    if (path == NULL || s == NULL) {
        plan_set_detail(err, "no scenario given");
        return PLAN_EINVAL;
    }
    scenario_defaults(s);
    snprintf(s->source, sizeof(s->source), "%s", path);
    scn_ctx_t c = {.path = path, .err = err};
    const char *why = "";
    FILE *f = input_open_regular(path, &why);
    if (f == NULL) {
        plan_set_detail(err, "%s: cannot open scenario: %s", path, why);
        return PLAN_ESCENARIO;
    }
    yaml_parser_t parser;
    if (!yaml_parser_initialize(&parser)) {
        fclose(f);
        plan_set_detail(err, "%s: out of memory", path);
        return PLAN_ENOMEM;
    }
    yaml_parser_set_input_file(&parser, f);
    if (!yaml_parser_load(&parser, &c.doc)) {
        plan_set_detail(err, "%s:%lu: YAML error: %s", path,
                        (unsigned long)parser.problem_mark.line + 1,
                        parser.problem ? parser.problem : "malformed");
        yaml_parser_delete(&parser);
        fclose(f);
        return PLAN_ESCENARIO;
    }
    int rc = parse_root(&c, yaml_document_get_root_node(&c.doc), s);
    yaml_document_delete(&c.doc);
    yaml_parser_delete(&parser);
    fclose(f);
    if (rc != PLAN_OK) {
        scenario_free(s);
    }
    return rc;
}

void scenario_free(scenario_t *s)
{
    free(s->obs);
    s->obs = NULL;
    s->n_obs = 0;
    free(s->robots);
    s->robots = NULL;
    s->n_robots = 0;
}
