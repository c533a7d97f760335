/* Unity tests of the scenario loader's robots: the one-robot view of a
 * top-level start and goal, the multi-robot format, node ids and buses by
 * the rule (contiguous blocks of ceil(N / buses), node id j + 1 on a bus),
 * and each refusal naming FILE:LINE; and the loader's hostile-input rules:
 * regular files only, plain keys in every section, the obstacle and ray
 * bounds. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "owmr_input/scenario.h"
#include "unity.h"

static char dir[64];
static char path[128];
static char detail[PLAN_DETAIL_LEN];
static scenario_t s;

void setUp(void)
{
    snprintf(dir, sizeof(dir), "/tmp/owmr-scn-XXXXXX");
    TEST_ASSERT_NOT_NULL(mkdtemp(dir));
    snprintf(path, sizeof(path), "%s/s.yaml", dir);
    detail[0] = '\0';
}

void tearDown(void)
{
    scenario_free(&s);
    unlink(path);
    rmdir(dir);
}

/* Writes the scenario text and loads it. */
static int load(const char *text)
{
    FILE *f = fopen(path, "w");
    TEST_ASSERT_NOT_NULL(f);
    fputs(text, f);
    fclose(f);
    return scenario_load(path, &s, detail);
}

/* The load failed with a message "PATH:LINE: ..." containing `want`. */
static void refused(int rc, unsigned long line, const char *want)
{
    char head[320];
    snprintf(head, sizeof(head), "%s:%lu: ", path, line);
    TEST_ASSERT_EQUAL_INT(PLAN_ESCENARIO, rc);
    TEST_ASSERT_EQUAL_STRING_LEN(head, detail, strlen(head));
    if (strstr(detail, want) == NULL) {
        TEST_FAIL_MESSAGE(detail);
    }
    TEST_ASSERT_NULL(s.robots); /* released on failure */
}

static void test_one_robot_as_before(void)
{
    TEST_ASSERT_EQUAL_INT(PLAN_OK, load("map: m.yaml\n"
                                        "start: [1, 2, 0.5]\n"
                                        "goal: [3, 4]\n"
                                        "robot_radius: 0.3\n"));
    TEST_ASSERT_FALSE(s.has_robots);
    TEST_ASSERT_EQUAL_DOUBLE(1.0, s.start[0]);
    TEST_ASSERT_EQUAL_DOUBLE(0.5, s.start[2]);
    TEST_ASSERT_EQUAL_DOUBLE(4.0, s.goal[1]);
    TEST_ASSERT_EQUAL_DOUBLE(0.3, s.planner.robot_radius);
    /* ... and as a one-entry robots array named "". */
    TEST_ASSERT_EQUAL_size_t(1, s.n_robots);
    TEST_ASSERT_EQUAL_STRING("", s.robots[0].name);
    TEST_ASSERT_EQUAL_DOUBLE(2.0, s.robots[0].start[1]);
    TEST_ASSERT_EQUAL_DOUBLE(0.5, s.robots[0].start[2]);
    TEST_ASSERT_EQUAL_DOUBLE(3.0, s.robots[0].goal[0]);
    TEST_ASSERT_EQUAL_DOUBLE(0.0, s.robots[0].goal[2]);
    TEST_ASSERT_EQUAL_DOUBLE(0.3, s.robots[0].radius);
    TEST_ASSERT_EQUAL_INT(1, s.robots[0].node_id);
    TEST_ASSERT_EQUAL_INT(0, s.robots[0].bus);
    TEST_ASSERT_EQUAL_UINT32(2, s.robots[0].start_line);
    TEST_ASSERT_EQUAL_UINT32(3, s.robots[0].goal_line);
    TEST_ASSERT_EQUAL_INT(SCN_INTERACTING, s.interaction);
    TEST_ASSERT_EQUAL_INT(1, s.buses);
}

static void test_robots_format(void)
{
    TEST_ASSERT_EQUAL_INT(
        PLAN_OK, load("map: ../maps/parking_lot.yaml\n"
                      "robot_radius: 2.7\n"
                      "interaction: alone\n"
                      "robots:\n"
                      "  - {name: R1, start: [10, 5, 1.5], goal: [40, 20, 0], radius: 2.5}\n"
                      "  - {name: r_2, start: [20, 5], goal: [50, 20]}\n"));
    TEST_ASSERT_TRUE(s.has_robots);
    TEST_ASSERT_EQUAL_size_t(2, s.n_robots);
    TEST_ASSERT_EQUAL_STRING("R1", s.robots[0].name);
    TEST_ASSERT_EQUAL_DOUBLE(1.5, s.robots[0].start[2]);
    TEST_ASSERT_EQUAL_DOUBLE(2.5, s.robots[0].radius);
    TEST_ASSERT_EQUAL_STRING("r_2", s.robots[1].name);
    TEST_ASSERT_EQUAL_DOUBLE(50.0, s.robots[1].goal[0]);
    TEST_ASSERT_EQUAL_DOUBLE(2.7, s.robots[1].radius); /* robot_radius */
    TEST_ASSERT_EQUAL_INT(SCN_ALONE, s.interaction);
    TEST_ASSERT_EQUAL_STRING("alone", scenario_interaction_name(s.interaction));
    /* One bus: node ids 1 and 2. */
    TEST_ASSERT_EQUAL_INT(1, s.robots[0].node_id);
    TEST_ASSERT_EQUAL_INT(2, s.robots[1].node_id);
    TEST_ASSERT_EQUAL_INT(0, s.robots[1].bus);
    /* start and goal are the first robot's. */
    TEST_ASSERT_EQUAL_DOUBLE(10.0, s.start[0]);
    TEST_ASSERT_EQUAL_DOUBLE(40.0, s.goal[0]);
    TEST_ASSERT_EQUAL_UINT32(5, s.robots[0].line);
    TEST_ASSERT_EQUAL_UINT32(6, s.robots[1].start_line);
    /* robot_radius given after robots: still the default. */
    scenario_free(&s);
    TEST_ASSERT_EQUAL_INT(PLAN_OK, load("map: m.yaml\n"
                                        "robots:\n"
                                        "  - {name: A, start: [0, 0], goal: [9, 9]}\n"
                                        "robot_radius: 0.4\n"));
    TEST_ASSERT_EQUAL_DOUBLE(0.4, s.robots[0].radius);
}

/* A fleet of n robots 10 m apart on one line, over `buses` buses. */
static int fleet(int n, int buses)
{
    static char text[8192];
    int k =
        snprintf(text, sizeof(text), "map: m.yaml\nrobot_radius: 1\nbuses: %d\nrobots:\n", buses);
    for (int i = 0; i < n; i++) {
        k += snprintf(text + k, sizeof(text) - (size_t)k,
                      "  - {name: R%d, start: [%d, 0], goal: [%d, 50]}\n", i, 10 * i, 10 * i);
    }
    return load(text);
}

static void test_node_ids_and_buses(void)
{
    /* 5 robots over 2 buses: ceil(5/2) = 3 per bus: bus 0 gets R0..R2 with
     * ids 1..3, bus 1 R3, R4 with ids 1, 2. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, fleet(5, 2));
    const int bus[5] = {0, 0, 0, 1, 1}, id[5] = {1, 2, 3, 1, 2};
    for (int i = 0; i < 5; i++) {
        TEST_ASSERT_EQUAL_INT(bus[i], s.robots[i].bus);
        TEST_ASSERT_EQUAL_INT(id[i], s.robots[i].node_id);
    }
    scenario_free(&s);
    /* 30 over 2: 15 a bus, the last robot id 15 on bus 1. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, fleet(30, 2));
    TEST_ASSERT_EQUAL_INT(15, s.robots[14].node_id);
    TEST_ASSERT_EQUAL_INT(0, s.robots[14].bus);
    TEST_ASSERT_EQUAL_INT(1, s.robots[15].node_id);
    TEST_ASSERT_EQUAL_INT(1, s.robots[29].bus);
    TEST_ASSERT_EQUAL_INT(15, s.robots[29].node_id);
    scenario_free(&s);
    /* 2 over 3: one a bus, the third bus empty. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, fleet(2, 3));
    TEST_ASSERT_EQUAL_INT(1, s.robots[1].bus);
    TEST_ASSERT_EQUAL_INT(1, s.robots[1].node_id);
    /* The rule itself. */
    int b = -1, n = -1;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, scenario_assign_node(16, 2, 8, &b, &n));
    TEST_ASSERT_EQUAL_INT(1, b);
    TEST_ASSERT_EQUAL_INT(1, n);
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, scenario_assign_node(16, 1, 0, &b, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, scenario_assign_node(3, 0, 0, &b, &n));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, scenario_assign_node(3, 1, 3, &b, &n));
}

static void test_more_than_15_per_bus(void)
{
    /* 16 on one bus: the buses line (3) is blamed. */
    refused(fleet(16, 1), 3, "16 robots over 1 bus put 16 on a bus, more than its 15 node ids");
    TEST_ASSERT_NOT_NULL(strstr(detail, "use buses: 2 or more"));
    /* 31 over 2: 16 a bus. */
    refused(fleet(31, 2), 3, "31 robots over 2 buses put 16 on a bus");
    /* Without buses: the robots list is blamed (line 3). */
    static char text[4096];
    int k = snprintf(text, sizeof(text), "map: m.yaml\nrobot_radius: 1\nrobots:\n");
    for (int i = 0; i < 16; i++) {
        k += snprintf(text + k, sizeof(text) - (size_t)k,
                      "  - {name: R%d, start: [%d, 0], goal: [%d, 50]}\n", i, 10 * i, 10 * i);
    }
    refused(load(text), 4, "16 robots over 1 bus");
}

static void test_duplicate_names(void)
{
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - {name: R1, start: [0, 0], goal: [9, 9]}\n"
                 "  - {name: R2, start: [5, 0], goal: [9, 0]}\n"
                 "  - {name: R1, start: [10, 0], goal: [1, 9]}\n"),
            5, "robots[2]: duplicate name 'R1' (first at line 3)");
}

static void test_overlapping_starts(void)
{
    /* 3-4-5: 5 m apart, radii 2.7 + 2.5 = 5.2 > 5: overlap, blamed on the
     * second's start (line 5). */
    refused(load("map: m.yaml\n"
                 "robot_radius: 2.7\n"
                 "robots:\n"
                 "  - {name: R1, start: [0, 0], goal: [30, 0]}\n"
                 "  - {name: R2, start: [3, 4], goal: [30, 10], radius: 2.5}\n"),
            5, "the start of R2 overlaps the start of R1 (line 4): 5 m apart");
    /* Touching (5 = 2.5 + 2.5) is allowed. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, load("map: m.yaml\n"
                                        "robot_radius: 2.5\n"
                                        "robots:\n"
                                        "  - {name: R1, start: [0, 0], goal: [30, 0]}\n"
                                        "  - {name: R2, start: [3, 4], goal: [30, 10]}\n"));
}

static void test_missing_start_goal_and_bad_names(void)
{
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - {name: R1, start: [0, 0], goal: [9, 9]}\n"
                 "  - {name: R2, start: [5, 0]}\n"),
            4, "robots[1] R2 needs 'goal'");
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - name: R1\n"
                 "    goal: [9, 9]\n"),
            3, "robots[0] R1 needs 'start'");
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - {start: [0, 0], goal: [9, 9]}\n"),
            3, "robots[0] needs 'name'");
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - {name: R-1, start: [0, 0], goal: [9, 9]}\n"),
            3, "robots[0].name 'R-1' must be 1 to 16 characters");
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - {name: R1, start: [0, 0], goal: [9, 9]}\n"
                 "  - {name: ABCDEFGHIJKLMNOPQ, start: [9, 0], goal: [0, 9]}\n"),
            4, "robots[1].name 'ABCDEFGHIJKLMNOPQ'");
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - {name: R1, start: [0, 0], goal: [9, 9], speed: 2}\n"),
            3, "unknown key 'robots[0].speed'");
    refused(load("map: m.yaml\nrobots: []\n"), 2, "at least one robot");
}

static void test_robots_with_start_or_goal(void)
{
    refused(load("map: m.yaml\n"
                 "robots:\n"
                 "  - {name: R1, start: [0, 0], goal: [9, 9]}\n"
                 "goal: [1, 1]\n"),
            4, "'goal' cannot be given with robots: (line 2)");
    refused(load("map: m.yaml\n"
                 "start: [1, 1]\n"
                 "robots:\n"
                 "  - {name: R1, start: [0, 0], goal: [9, 9]}\n"),
            2, "'start' cannot be given with robots: (line 3)");
    /* buses and interaction go with robots: only. */
    refused(load("map: m.yaml\nstart: [1, 1]\ngoal: [2, 2]\nbuses: 2\n"), 4,
            "'buses' goes with robots: only");
    refused(load("map: m.yaml\nrobots:\n  - {name: R1, start: [0, 0], goal: [9, 9]}\n"
                 "interaction: friendly\n"),
            4, "unknown interaction 'friendly'");
    refused(load("map: m.yaml\nrobots:\n  - {name: R1, start: [0, 0], goal: [9, 9]}\n"
                 "buses: 9\n"),
            4, "'buses' = 9 is out of range");
}

static void test_start_inside_an_obstacle(void)
{
    /* 20 x 20 cells of 0.5 m at the origin; cell (10, 10) = [5, 5.5)^2
     * occupied. */
    grid_t g;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, grid_init(&g, 20, 20, 0.5, 0.0, 0.0));
    grid_set(&g, 10, 10, true);
    /* R2's start (4.25, 4) is hypot(0.75, 1) = 1.25 from the cell's corner
     * (5, 5): radius 1.25 touches it. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK,
                          load("map: m.yaml\n"
                               "robots:\n"
                               "  - {name: R1, start: [1, 1], goal: [9, 9], radius: 0.5}\n"
                               "  - {name: R2, start: [4.25, 4], goal: [9, 1], radius: 1.25}\n"));
    int rc = scenario_check_map(&s, &g, detail);
    char head[320];
    snprintf(head, sizeof(head), "%s:4: the start of R2 is in an obstacle", path);
    TEST_ASSERT_EQUAL_INT(PLAN_ESCENARIO, rc);
    TEST_ASSERT_EQUAL_STRING_LEN(head, detail, strlen(head));
    TEST_ASSERT_NOT_NULL(strstr(detail, "(5.25, 5.25) m, 1.250 m away"));
    /* Radius 1.2: 0.05 m short of it: accepted. */
    s.robots[1].radius = 1.2;
    TEST_ASSERT_EQUAL_INT(PLAN_OK, scenario_check_map(&s, &g, detail));
    /* A goal outside the map. */
    s.robots[0].goal[0] = 10.0;
    TEST_ASSERT_EQUAL_INT(PLAN_ESCENARIO, scenario_check_map(&s, &g, detail));
    snprintf(head, sizeof(head), "%s:3: the goal of R1 (10, 9) is outside the map", path);
    TEST_ASSERT_EQUAL_STRING_LEN(head, detail, strlen(head));
    scenario_free(&s);
    /* A top-level start/goal scenario is left to the run, as before. */
    TEST_ASSERT_EQUAL_INT(PLAN_OK, load("map: m.yaml\nstart: [5.2, 5.2]\ngoal: [1, 1]\n"));
    TEST_ASSERT_EQUAL_INT(PLAN_OK, scenario_check_map(&s, &g, detail));
    TEST_ASSERT_EQUAL_INT(PLAN_EINVAL, scenario_check_map(&s, NULL, detail));
    grid_free(&g);
}

static void test_fifo_and_folder_refused_without_blocking(void)
{
    char fifo[160];
    snprintf(fifo, sizeof(fifo), "%s/fifo.yaml", dir);
    TEST_ASSERT_EQUAL_INT(0, mkfifo(fifo, 0600));
    /* With no writer, opening the FIFO for reading would wait forever. */
    alarm(10);
    int rc = scenario_load(fifo, &s, detail);
    alarm(0);
    unlink(fifo);
    TEST_ASSERT_EQUAL_INT(PLAN_ESCENARIO, rc);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(detail, "a FIFO"), detail);
    TEST_ASSERT_EQUAL_INT(PLAN_ESCENARIO, scenario_load(dir, &s, detail));
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(detail, "a folder"), detail);
}

/* A key written `? []` (a list) or `? {a: 1}` (a mapping) in a section is
 * refused with its line, never printed as if it were a string. */
static void test_nested_keys_must_be_plain_words(void)
{
    static const char *const head = "map: m.yaml\nstart: [1, 1]\ngoal: [2, 2]\n";
    static const struct {
        const char *section, *body, *want;
    } cases[] = {
        {"sensor", "sensor:\n  ? []\n  : 1\n",
         "the keys of 'sensor' must be plain words, not a list"},
        {"fahp", "fahp:\n  ? {a: 1}\n  : 1\n",
         "the keys of 'fahp' must be plain words, not a mapping"},
        {"planner", "planner:\n  ? [1, 2]\n  : 3\n", "the keys of 'planner' must be plain words"},
        {"obstacles", "obstacles:\n  - {? [] : 1, shape: circle}\n", "the keys of 'obstacles'"},
    };
    char text[512];
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        snprintf(text, sizeof(text), "%s%s", head, cases[i].body);
        refused(load(text), 5, cases[i].want);
        scenario_free(&s);
    }
    refused(load("map: m.yaml\nrobots:\n  - {? [] : R1, start: [1, 1], goal: [2, 2]}\n"), 3,
            "the keys of 'robots' must be plain words, not a list");
}

static void test_obstacle_and_ray_bounds(void)
{
    /* SCN_OBSTACLES_MAX obstacles load; one more is refused before any is read. */
    size_t len = 64 + (size_t)(SCN_OBSTACLES_MAX + 1) * 64;
    char *text = malloc(len);
    TEST_ASSERT_NOT_NULL(text);
    for (int extra = 0; extra < 2; extra++) {
        size_t n =
            (size_t)snprintf(text, len, "map: m.yaml\nstart: [1, 1]\ngoal: [2, 2]\nobstacles:\n");
        for (int i = 0; i < SCN_OBSTACLES_MAX + extra; i++) {
            n += (size_t)snprintf(text + n, len - n,
                                  "  - {shape: circle, center: [%d, 1], radius: 1}\n", i);
        }
        int rc = load(text);
        if (extra == 0) {
            TEST_ASSERT_EQUAL_INT_MESSAGE(PLAN_OK, rc, detail);
            TEST_ASSERT_EQUAL_size_t(SCN_OBSTACLES_MAX, s.n_obs);
        } else {
            refused(rc, 5, "'obstacles' lists 4097 obstacles, more than the 4096 allowed");
        }
        scenario_free(&s);
    }
    free(text);
    const char *head = "map: m.yaml\nstart: [1, 1]\ngoal: [2, 2]\nsensor: {lidar_rays: ";
    char buf[160];
    snprintf(buf, sizeof(buf), "%s%d}\n", head, SCN_RAYS_MAX);
    TEST_ASSERT_EQUAL_INT_MESSAGE(PLAN_OK, load(buf), detail);
    TEST_ASSERT_EQUAL_size_t(SCN_RAYS_MAX, s.lidar_rays);
    scenario_free(&s);
    snprintf(buf, sizeof(buf), "%s%d}\n", head, SCN_RAYS_MAX + 1);
    refused(load(buf), 4, "'sensor.lidar_rays' = 10001 is out of range (8 .. 10000)");
    scenario_free(&s);
    snprintf(buf, sizeof(buf), "%s%d}\n", head, SCN_RAYS_MIN - 1);
    refused(load(buf), 4, "out of range");
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_one_robot_as_before);
    RUN_TEST(test_robots_format);
    RUN_TEST(test_node_ids_and_buses);
    RUN_TEST(test_more_than_15_per_bus);
    RUN_TEST(test_duplicate_names);
    RUN_TEST(test_overlapping_starts);
    RUN_TEST(test_missing_start_goal_and_bad_names);
    RUN_TEST(test_robots_with_start_or_goal);
    RUN_TEST(test_start_inside_an_obstacle);
    RUN_TEST(test_fifo_and_folder_refused_without_blocking);
    RUN_TEST(test_nested_keys_must_be_plain_words);
    RUN_TEST(test_obstacle_and_ray_bounds);
    return UNITY_END();
}
