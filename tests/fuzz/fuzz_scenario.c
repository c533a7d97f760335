/* libFuzzer harness: scenario_load()
 * (host_sim/planner/include/owmr_input/scenario.h) on a scenario YAML. The
 * map it names is not loaded (scenario_load() does not).
 *
 * Invariants: a load that succeeds lists 1..SCN_BUSES_MAX * SCN_NODES_PER_BUS
 * robots, each with a node id 1..SCN_NODES_PER_BUS on a bus 0..buses-1, at
 * most SCN_OBSTACLES_MAX obstacles and SCN_RAYS_MIN..SCN_RAYS_MAX rays; one
 * that fails holds no obstacles or robots and says why in err, a message
 * whose unprintable bytes (if any) all occur in the input: nothing from memory. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_files.h"
#include "owmr_input/scenario.h"

static void violated(const char *what)
{
    fprintf(stderr, "invariant violated: %s\n", what);
    abort();
}

static void check_loaded(const scenario_t *s)
{
    if (s->n_robots < 1u || s->n_robots > (size_t)SCN_BUSES_MAX * SCN_NODES_PER_BUS ||
        s->robots == NULL) {
        violated("robot count out of bounds");
    }
    for (size_t i = 0; i < s->n_robots; i++) {
        const scenario_robot_t *r = &s->robots[i];
        if (r->node_id < 1 || r->node_id > SCN_NODES_PER_BUS || r->bus < 0 || r->bus >= s->buses) {
            violated("a robot's node id or bus out of range");
        }
    }
    if (s->n_obs > SCN_OBSTACLES_MAX || (s->n_obs > 0u && s->obs == NULL)) {
        violated("obstacle count out of bounds");
    }
    if (s->lidar_rays < SCN_RAYS_MIN || s->lidar_rays > SCN_RAYS_MAX) {
        violated("lidar_rays out of bounds");
    }
}

/* A byte of the message that is not printable must come from the input (a key
 * or value quoted back); any other is memory the message should not show. */
static void check_message(const char *err, const uint8_t *in, size_t size)
{
    for (const char *p = err; *p != '\0'; p++) {
        const unsigned char ch = (unsigned char)*p;
        if ((ch < 0x20u || ch >= 0x7fu) && memchr(in, ch, size) == NULL) {
            violated("a message shows a byte the input does not hold");
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *in, size_t size)
{
    const char *path = fuzz_write("scenario.yaml", in, size);
    char err[PLAN_DETAIL_LEN] = "";
    scenario_t s;
    const int rc = scenario_load(path, &s, err);
    if (rc == PLAN_OK) {
        check_loaded(&s);
    } else if (s.obs != NULL || s.robots != NULL || err[0] == '\0' ||
               memchr(err, '\0', PLAN_DETAIL_LEN) == NULL) {
        violated("a failed load left obstacles or robots, or no message");
    } else {
        check_message(err, in, size);
    }
    scenario_free(&s);
    return 0;
}
