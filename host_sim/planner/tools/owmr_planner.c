/* owmr-planner: the A*-FAHP planner of one robot as the commander node on the
 * CAN bus.
 *
 * It waits for its firmware's heartbeat, starts it (NMT) and enables the
 * controller (ModeCmd), keeps the commander heartbeat (HbCmd) going, reads
 * the pose feedback (PoseFbPos + PoseFbHead, E2E-checked) and holds the
 * robot at its start until the first decision. It sees the world only
 * through its sensors: the LiDAR scans the world publishes on LCM
 * (owmr.laser_scan_t on OWMR_SCAN[_NAME] of --scan-url, in the robot frame,
 * turned into the planner's map-frame rays with the fed-back heading:
 * scan_frame.h) and the other robots' shares on the bus (robot_share.h).
 * Every scan goes into the known map; whenever the robot has reached its
 * sub-goal the planner chooses the next one and sends it as a pose setpoint
 * (PoseSpPos + PoseSpHead under a new setpoint id) and as RobotShareGoal.
 * Every plan and sub-goal is published on LCM (OWMR_PLAN[_NAME]:
 * owmr.plan_t, OWMR_SUBGOAL[_NAME]: owmr.subgoal_t).
 *
 * A robot of a scenario with robots: (--robot NAME) takes its start, goal,
 * radius and node id from its entry; every identifier and Data ID follows
 * the node id. In a fleet that interacts, two robots whose sensing circles
 * overlap decide jointly on the scan steps: each publishes its offer
 * (owmr.fahp_offer_t on OWMR_OFFER_<NAME>), reads its partner's, and both
 * take the pair coop_choose() gives (owmr_local/pairing.h, lcm_link.h,
 * docs/fahp-hybrid.md "owmr-planner in a fleet").
 *
 * Lockstep (--lockstep): decisions are taken only on the world's Sync, with
 * the feedback of that step, and the simulated time is the number of Syncs
 * times --dt; on a scan step the planner waits for that step's scan. With
 * --ack the planner answers every Sync with a CmdAck carrying its counter,
 * after the setpoint it decided on and its robot share, so a decision taken
 * at step k reaches the firmware before step k + 1; the ack that ends the
 * run has finish = 1.
 *
 * Exit status: 0 goal reached, 1 run-time error, 2 bad argument, 3 bad
 * scenario or map, 4 start/goal invalid, 5 unreachable, 7 stopped (every
 * candidate blocked), 8 timed out (--timeout, no firmware heartbeat, no scan
 * or no partner's offer in time), 130 interrupted. */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "cli.h"
#include "clock.h"
#include "e2e.h"
#include "lcm_link.h"
#include "owmr_protocol.h"
#include "owmr.h"
#include "owmr_plan_t.h"
#include "owmr_input/map.h"
#include "owmr_input/scenario.h"
#include "owmr_local/cooperate.h"
#include "owmr_local/pairing.h"
#include "owmr_subgoal_t.h"
#include "raw_field.h"
#include "robot_share.h"
#include "scan_frame.h"
#include "signals.h"
#include "socketcan.h"

enum {
    EXIT_RUNTIME = 1,
    EXIT_USAGE = CLI_EXIT_USAGE,
    EXIT_INPUT = 3,
    EXIT_ENDPOINT = 4,
    EXIT_NOPATH = 5,
    EXIT_BLOCKED = 7,
    EXIT_TIMEOUT = 8,
    EXIT_INTR = 130
};

#define PLAN_CHANNEL "OWMR_PLAN"
#define SUBGOAL_CHANNEL "OWMR_SUBGOAL"
#define DEFAULT_WAIT_MS 5000
/* Shares the velocity is estimated over: 10 steps (0.1 s at 100 Hz) make the
 * 1 mm steps of the fed-back position 0.01 m/s. */
#define VEL_WINDOW 10u
/* How long a lockstep planner waits for its firmware to answer a Sync (the
 * firmware steps at once; the world's own wait on maps is 10 s too). */
#define FW_STEP_TIMEOUT_S 10.0

static const cli_opt_t options[] = {
    {0, "channel", "IF", "CAN interface (default: first of $OWMR_CAN_CHANNEL, else vcan0)"},
    {0, "scenario", "FILE", "scenario YAML (map, start, goal or robots, planner)"},
    {0, "robot", "NAME", "the robot of a scenario with robots: this planner drives"},
    {0, "controller", "C", "bls (default) or pid"},
    {0, "lockstep", NULL, "decide on the world's Sync; simulated time = Syncs x --dt"},
    {0, "dt", "S", "lockstep step, s (default 0.01)"},
    {0, "ack", NULL,
     "lockstep: acknowledge every Sync (CmdAck) after deciding on it,\n"
     "for a world run with --wait-commander"},
    {0, "rate", "HZ", "setpoint repeat and heartbeat rate (default 10)"},
    {0, "reach", "M", "distance at which a sub-goal counts as reached (default r_s / 3)"},
    {0, "timeout", "S", "give up after S seconds of wall time (default 600)"},
    {0, "lcm-url", "URL", "LCM URL for plans, sub-goals and offers (default LCM's; none = off)"},
    {0, "scan-url", "URL", "live LCM of the scans and offers (default " LINK_DEFAULT_URL ")"},
    {0, "scan-timeout", "MS", "lockstep: wait for a step's scan at most MS ms (default 5000)"},
    {0, "offer-timeout", "MS", "wait for a partner's offer at most MS ms (default 5000)"},
    {'q', "quiet", NULL, "no summary on stderr"},
    {'h', "help", NULL, "this text"},
};

static const char *const examples[] = {
    "--channel vcan0 --scenario host_sim/scenarios/warehouse_bus.yaml",
    "--lockstep --ack --scenario s.yaml --lcm-url file://run.lcmlog?mode=w",
    "--lockstep --ack --scenario host_sim/scenarios/valet_interacting.yaml --robot R2",
};

static const cli_usage_t usage = {
    .prog = "owmr-planner",
    .synopsis = "--scenario FILE [--robot NAME] [options]",
    .summary = "The A*-FAHP planner of one robot as the commander node on a CAN bus: sends\n"
               "pose setpoints (sub-goals) to its firmware from the pose feedback, the\n"
               "LiDAR scans on LCM and the other robots' shares.",
    .opts = options,
    .n_opts = sizeof(options) / sizeof(options[0]),
    .notes = "Exit status: 0 reached, 1 run-time error, 2 usage, 3 bad scenario/map,\n"
             "4 bad start/goal, 5 unreachable, 7 stopped (all candidates blocked),\n"
             "8 timed out, 130 interrupted.",
    .examples = examples,
    .n_examples = sizeof(examples) / sizeof(examples[0]),
};

static double wrap(double a)
{
    return atan2(sin(a), cos(a));
}

/* The commander's senders, one E2E state per message. */
typedef struct {
    sock_t *can;
    uint8_t node;
    e2e_tx_t nmt, mode, sp_pos, sp_head, hb, ack;
    share_tx_t share;
    uint8_t setpoint_id;
    double sp[3];
    int have_sp;
} cmd_t;

static void tx_init(cmd_t *c, sock_t *can, uint8_t node)
{
    memset(c, 0, sizeof(*c));
    c->can = can;
    c->node = node;
    (void)e2e_tx_init(&c->nmt, OWMR_NMT_DATA_ID, OWMR_NMT_LENGTH);
    (void)e2e_tx_init(&c->mode, OWMR_MODE_CMD_DATA_ID(node), OWMR_MODE_CMD_LENGTH);
    (void)e2e_tx_init(&c->sp_pos, OWMR_POSE_SP_POS_DATA_ID(node), OWMR_POSE_SP_POS_LENGTH);
    (void)e2e_tx_init(&c->sp_head, OWMR_POSE_SP_HEAD_DATA_ID(node), OWMR_POSE_SP_HEAD_LENGTH);
    (void)e2e_tx_init(&c->hb, OWMR_HB_CMD_DATA_ID(node), OWMR_HB_CMD_LENGTH);
    (void)e2e_tx_init(&c->ack, OWMR_CMD_ACK_DATA_ID(node), OWMR_CMD_ACK_LENGTH);
    (void)share_tx_init(&c->share, node);
    /* A fresh id, so a firmware that saw an earlier run's id latches ours. */
    c->setpoint_id = (uint8_t)(mono_ms() % 255u + 1u);
}

static void tx_send(cmd_t *c, e2e_tx_t *tx, uint32_t id, uint8_t *data, uint8_t dlc)
{
    (void)e2e_tx_protect(tx, data);
    (void)sock_send(c->can, (uint16_t)id, data, dlc);
}

static void tx_frame(cmd_t *c, const share_frame_t *f)
{
    (void)sock_send(c->can, f->id, f->data, f->dlc);
}

/* Event messages go out twice with consecutive counters: a receiver that
 * remembers an earlier sender's counter accepts at least one of them. */
static void send_nmt_start(cmd_t *c)
{
    for (int k = 0; k < 2; k++) {
        uint8_t d[8] = {0};
        struct owmr_nmt_t m = {.command = OWMR_NMT_COMMAND_START, .node_id = c->node};
        (void)owmr_nmt_pack(d, &m, sizeof(d));
        tx_send(c, &c->nmt, OWMR_NMT_ID, d, OWMR_NMT_LENGTH);
    }
}

static void send_mode(cmd_t *c, uint8_t controller)
{
    for (int k = 0; k < 2; k++) {
        uint8_t d[8] = {0};
        struct owmr_mode_cmd_t m = {.controller = controller, .enable = 1};
        (void)owmr_mode_cmd_pack(d, &m, sizeof(d));
        tx_send(c, &c->mode, OWMR_MODE_CMD_ID(c->node), d, OWMR_MODE_CMD_LENGTH);
    }
}

static void send_hb(cmd_t *c)
{
    uint8_t d[8] = {0};
    struct owmr_hb_cmd_t m = {.nmt_state = OWMR_NMT_STATE_OPERATIONAL, .node_state = 0};
    (void)owmr_hb_cmd_pack(d, &m, sizeof(d));
    tx_send(c, &c->hb, OWMR_HB_CMD_ID(c->node), d, OWMR_HB_CMD_LENGTH);
}

/* The commander has finished with the Sync of this counter. */
static void send_ack(cmd_t *c, uint8_t sync_counter, int finish)
{
    uint8_t d[8] = {0};
    struct owmr_cmd_ack_t m = {.sync_counter = sync_counter, .finish = (uint8_t)(finish ? 1 : 0)};
    (void)owmr_cmd_ack_pack(d, &m, sizeof(d));
    tx_send(c, &c->ack, OWMR_CMD_ACK_ID(c->node), d, OWMR_CMD_ACK_LENGTH);
}

/* Notes in *seen the sync_counter of the firmware's last WheelCmd of a Sync
 * (motor channel 4); returns whether f was one. */
static bool fw_step_of(uint8_t node, const sock_frame_t *f, int *seen)
{
    struct owmr_wheel_cmd4_t m;
    if (f->id != OWMR_WHEEL_CMD4_ID(node) || f->dlc != OWMR_WHEEL_CMD4_LENGTH ||
        owmr_wheel_cmd4_unpack(&m, f->data, f->dlc) != 0) {
        return false;
    }
    *seen = m.sync_counter;
    return true;
}

/*
 * In lockstep, waits until the firmware of `node` has stepped on the Sync
 * with `counter`: its last WheelCmd of that Sync (motor channel 4, whose
 * sync_counter is the Sync's). Frames of different senders can reach the
 * sockets of one bus in different orders, so a setpoint sent on receiving
 * Sync k could otherwise reach the firmware before Sync k does, and take
 * effect a step early. The robot shares and the firmware's heartbeats that
 * arrive meanwhile are read (counted in *rejected when refused); nothing
 * else can come before this Sync's ack. *seen is the sync_counter of the
 * latest such WheelCmd read (-1: none), kept by the caller too: for the
 * same reason the answer may be read before the Sync. Returns 0, or
 * -ETIMEDOUT (after FW_STEP_TIMEOUT_S) or a socket error.
 */
static int wait_fw_step(sock_t *can, uint8_t node, uint8_t counter, share_rx_t *shares,
                        e2e_rx_t *rx_hb, uint32_t *rejected, int *seen)
{
    const double until = mono_s() + FW_STEP_TIMEOUT_S;
    while (*seen != (int)counter) {
        const double left = until - mono_s();
        if (left <= 0.0) {
            return -ETIMEDOUT;
        }
        sock_frame_t f;
        const int rc = sock_recv(can, &f, (int)ceil(left * 1e3));
        if (rc < 0) {
            return rc;
        }
        if (rc == 0 || f.is_error) {
            continue;
        }
        const int sh = share_rx_frame(shares, f.id, f.data, f.dlc, mono_ms());
        if (sh != 0) {
            *rejected += sh < 0;
            continue;
        }
        if (f.id == OWMR_HB_FW_ID(node)) {
            *rejected += e2e_rx_check(rx_hb, f.data, f.dlc, mono_ms()) < 0;
            continue;
        }
        (void)fw_step_of(node, &f, seen);
    }
    return 0;
}

/* Both halves of the current setpoint, under its id. */
static void send_setpoint(cmd_t *c)
{
    uint8_t d[8] = {0};
    struct owmr_pose_sp_pos_t mp = {
        .x = raw_field(c->sp[0], OWMR_POSE_SP_POS_X_SCALE, OWMR_POSE_SP_POS_X_RAW_MIN,
                       OWMR_POSE_SP_POS_X_RAW_MAX),
        .y = raw_field(c->sp[1], OWMR_POSE_SP_POS_Y_SCALE, OWMR_POSE_SP_POS_Y_RAW_MIN,
                       OWMR_POSE_SP_POS_Y_RAW_MAX),
        .setpoint_id = c->setpoint_id,
    };
    (void)owmr_pose_sp_pos_pack(d, &mp, sizeof(d));
    tx_send(c, &c->sp_pos, OWMR_POSE_SP_POS_ID(c->node), d, OWMR_POSE_SP_POS_LENGTH);
    uint8_t h[8] = {0};
    struct owmr_pose_sp_head_t mh = {
        .theta =
            (int16_t)raw_field(wrap(c->sp[2]), OWMR_POSE_SP_HEAD_THETA_SCALE,
                               OWMR_POSE_SP_HEAD_THETA_RAW_MIN, OWMR_POSE_SP_HEAD_THETA_RAW_MAX),
        .setpoint_id = c->setpoint_id,
    };
    (void)owmr_pose_sp_head_pack(h, &mh, sizeof(h));
    tx_send(c, &c->sp_head, OWMR_POSE_SP_HEAD_ID(c->node), h, OWMR_POSE_SP_HEAD_LENGTH);
}

/* The current sub-goal as RobotShareGoal, under the setpoint's id. */
static void send_share_goal(cmd_t *c)
{
    share_frame_t f;
    share_tx_goal(&c->share, c->sp[0], c->sp[1], c->setpoint_id, &f);
    tx_frame(c, &f);
}

static void new_setpoint(cmd_t *c, double x, double y, double theta)
{
    c->setpoint_id = (uint8_t)(c->setpoint_id % 255u + 1u);
    c->sp[0] = x;
    c->sp[1] = y;
    c->sp[2] = theta;
    c->have_sp = 1;
    send_setpoint(c);
    send_setpoint(c);
    send_share_goal(c);
}

static void publish_plan(lcm_t *lcm, const char *channel, const hyb_planner_t *h,
                         const hyb_plan_t *p, int64_t seq, const double goal[3])
{
    if (lcm == NULL) {
        return;
    }
    const plan_path_t *path = hyb_path(h);
    size_t n = (p->status == PLAN_OK && path != NULL) ? path->n : 0;
    size_t step = n > 2000 ? (n + 1999) / 2000 : 1;
    size_t m = n == 0 ? 0 : (n - 1) / step + 1 + ((n - 1) % step != 0);
    owmr_subgoal_t *sg = calloc(m ? m : 1, sizeof(*sg));
    if (sg == NULL) {
        return;
    }
    size_t k = 0;
    for (size_t i = 0; i < n && k < m; i += step) {
        sg[k++] = (owmr_subgoal_t){path->xy[2 * i], path->xy[2 * i + 1], goal[2], 0.0, 0.0};
    }
    if (n > 0 && k < m) {
        sg[k++] =
            (owmr_subgoal_t){path->xy[2 * (n - 1)], path->xy[2 * (n - 1) + 1], goal[2], 0.0, 0.0};
    }
    owmr_plan_t msg = {
        .seq = seq,
        .t = p->t,
        .start = {p->x, p->y, 0.0},
        .goal = {goal[0], goal[1], goal[2]},
        .status = (int8_t)(p->status == PLAN_OK ? 0 : (p->status == PLAN_ENOPATH ? 1 : 2)),
        .cost = p->length_m,
        .n = (int32_t)k,
        .subgoals = sg,
    };
    (void)owmr_plan_t_publish(lcm, channel, &msg);
    free(sg);
}

static void publish_subgoal(lcm_t *lcm, const char *channel, double x, double y, double theta,
                            double tol)
{
    if (lcm != NULL) {
        owmr_subgoal_t m = {x, y, theta, tol, 0.0};
        (void)owmr_subgoal_t_publish(lcm, channel, &m);
    }
}

/* "R1, R2, ..." of the scenario's robots into buf. */
static const char *robot_names(const scenario_t *s, char *buf, size_t len)
{
    buf[0] = '\0';
    for (size_t i = 0; i < s->n_robots; i++) {
        const size_t at = strlen(buf);
        snprintf(buf + at, len - at, "%s%s", i ? ", " : "", s->robots[i].name);
    }
    return buf;
}

/* The scenario's entry of the robot this planner drives: --robot NAME for a
 * scenario with robots:, the one robot otherwise; NULL after an error line. */
static const scenario_robot_t *pick_robot(const scenario_t *s, const char *name)
{
    char names[SCN_NAME_MAX * 40 + 64];
    if (!s->has_robots) {
        if (name != NULL) {
            fprintf(stderr,
                    "owmr-planner: error: %s has one robot (a top-level start and goal): "
                    "--robot %s is for scenarios with robots:\n",
                    s->source, name);
            return NULL;
        }
        return &s->robots[0];
    }
    if (name == NULL) {
        fprintf(stderr, "owmr-planner: error: %s lists robots (%s): give --robot NAME\n", s->source,
                robot_names(s, names, sizeof(names)));
        return NULL;
    }
    for (size_t i = 0; i < s->n_robots; i++) {
        if (strcmp(s->robots[i].name, name) == 0) {
            return &s->robots[i];
        }
    }
    fprintf(stderr, "owmr-planner: error: %s has no robot '%s' (its robots: %s)\n", s->source, name,
            robot_names(s, names, sizeof(names)));
    return NULL;
}

/* The other robots of this robot's bus, by node id. */
typedef struct {
    const scenario_robot_t *robot[SHARE_NODES]; /* NULL: no robot of the scenario */
    size_t offer_slot[SHARE_NODES];             /* its offers in the LCM link */
} mates_t;

/* What this planner knows of the fleet for one decision at step k. */
typedef struct {
    const scenario_t *s;
    const scenario_robot_t *me;
    const mates_t *mates;
    const share_rx_t *shares;
    bool own_prev;         /* this robot shared step k - 1 */
    double own_x, own_y;   /* ... at this position (as sent) */
    bool own_goal;         /* it had shared a sub-goal by then */
    double own_gx, own_gy; /* ... this one (as sent) */
    double reach;          /* a sub-goal within this is reached (--reach, alike in every planner) */
} fleet_view_t;

/* The other robots at step k as hyb_other_t, all that are known (`partner`,
 * 0 for none, marked as deciding jointly with this one), into o; returns the
 * count. A robot whose planner no longer shares (it stopped, or ended) is
 * taken to stand where it last was: an obstacle of the known map, its LiDAR
 * returns no longer left out as those of a robot passing by. */
static size_t others_of(const fleet_view_t *v, uint8_t partner, int64_t k, hyb_other_t *o)
{
    size_t n = 0;
    for (uint8_t id = 1; id < SHARE_NODES; id++) {
        const share_peer_t *p = &v->shares->peer[id];
        if (v->mates->robot[id] == NULL || !p->known) {
            continue;
        }
        const bool moves = share_rx_fresh(v->shares, id, k);
        o[n++] = (hyb_other_t){.x = p->x,
                               .y = p->y,
                               .vx = moves ? p->vx : 0.0,
                               .vy = moves ? p->vy : 0.0,
                               .gx = moves && p->have_goal ? p->gx : p->x,
                               .gy = moves && p->have_goal ? p->gy : p->y,
                               .radius = v->mates->robot[id]->radius,
                               .joint = id == partner};
    }
    return n;
}

/* Whether a robot at (x, y) needs a new sub-goal: it has none, or it is
 * within reach of the one it has (a robot holding has its position). */
static bool needs_subgoal(const fleet_view_t *v, bool have_goal, double x, double y, double gx,
                          double gy)
{
    return !have_goal || hypot(gx - x, gy - y) <= v->reach;
}

static double pair_radius(const scenario_t *s, const scenario_robot_t *r)
{
    return pair_reach_radius(s->planner.r_s, r->radius, s->planner.safety_margin);
}

/* The partner of a joint decision at step k (node id), or 0 for none: a
 * pair decides when either of the two needs a new sub-goal, the other then
 * re-deciding too (as in the fleet run), both judged from the shares of
 * step k - 1. */
static uint8_t partner_at(const fleet_view_t *v, int64_t k)
{
    pair_robot_t r[SHARE_NODES];
    uint8_t node[SHARE_NODES];
    bool need[SHARE_NODES];
    const double tol = v->s->planner.goal_tol;
    const scenario_robot_t *me = v->me;
    need[0] = needs_subgoal(v, v->own_goal, v->own_x, v->own_y, v->own_gx, v->own_gy);
    r[0] =
        (pair_robot_t){me->name, v->own_x, v->own_y, pair_radius(v->s, me),
                       v->own_prev && hypot(v->own_x - me->goal[0], v->own_y - me->goal[1]) > tol};
    node[0] = (uint8_t)me->node_id;
    size_t n = 1;
    for (uint8_t id = 1; id < SHARE_NODES; id++) {
        const scenario_robot_t *o = v->mates->robot[id];
        if (o == NULL) {
            continue;
        }
        const share_peer_t *p = &v->shares->peer[id];
        r[n] = (pair_robot_t){o->name, p->x, p->y, pair_radius(v->s, o),
                              share_rx_fresh(v->shares, id, k) &&
                                  hypot(p->x - o->goal[0], p->y - o->goal[1]) > tol};
        need[n] = needs_subgoal(v, p->have_goal, p->x, p->y, p->gx, p->gy);
        node[n++] = id;
    }
    const size_t j = pair_partner(r, n, 0);
    return j == PAIR_NONE || !(need[0] || need[j]) ? 0 : node[j];
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"channel", required_argument, NULL, 'c'},
        {"scenario", required_argument, NULL, 's'},
        {"robot", required_argument, NULL, 'N'},
        {"controller", required_argument, NULL, 'C'},
        {"lockstep", no_argument, NULL, 'L'},
        {"dt", required_argument, NULL, 'd'},
        {"rate", required_argument, NULL, 'r'},
        {"ack", no_argument, NULL, 'A'},
        {"reach", required_argument, NULL, 'R'},
        {"timeout", required_argument, NULL, 'T'},
        {"lcm-url", required_argument, NULL, 'u'},
        {"scan-url", required_argument, NULL, 'U'},
        {"scan-timeout", required_argument, NULL, 'W'},
        {"offer-timeout", required_argument, NULL, 'O'},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    char env_channel[SOCK_IFNAME_LEN + 1];
    const char *channel = cli_default_channel(env_channel, sizeof(env_channel));
    const char *scenario_path = NULL, *lcm_url = NULL, *scan_url = LINK_DEFAULT_URL;
    const char *robot_name = NULL;
    double dt = 0.01, rate = 1000.0 / OWMR_HB_CMD_CYCLE_MS, reach = -1.0, timeout = 600.0;
    int64_t scan_timeout = DEFAULT_WAIT_MS, offer_timeout = DEFAULT_WAIT_MS;
    int lockstep = 0, ack = 0, quiet = 0, c;
    uint8_t controller = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "qh", opts, NULL)) != -1) {
        double *num = NULL;
        int64_t *ms = NULL;
        const char *name = NULL;
        switch (c) {
        case 'c':
            channel = optarg;
            break;
        case 's':
            scenario_path = optarg;
            break;
        case 'N':
            robot_name = optarg;
            break;
        case 'u':
            lcm_url = optarg;
            break;
        case 'U':
            scan_url = optarg;
            break;
        case 'L':
            lockstep = 1;
            break;
        case 'A':
            ack = 1;
            break;
        case 'q':
            quiet = 1;
            break;
        case 'C':
            if (strcmp(optarg, "bls") == 0) {
                controller = 0;
            } else if (strcmp(optarg, "pid") == 0) {
                controller = 1;
            } else {
                return cli_usage_error(&usage, "--controller must be bls or pid, not '%s'", optarg);
            }
            break;
        case 'd':
            num = &dt;
            name = "--dt";
            break;
        case 'r':
            num = &rate;
            name = "--rate";
            break;
        case 'R':
            num = &reach;
            name = "--reach";
            break;
        case 'T':
            num = &timeout;
            name = "--timeout";
            break;
        case 'W':
            ms = &scan_timeout;
            name = "--scan-timeout";
            break;
        case 'O':
            ms = &offer_timeout;
            name = "--offer-timeout";
            break;
        case 'h':
            cli_print_usage(stdout, &usage);
            return 0;
        default:
            return cli_usage_error(&usage, "unknown or incomplete option '%s'", argv[optind - 1]);
        }
        if (num != NULL && cli_parse_positive(optarg, HUGE_VAL, num) != 0) {
            return cli_usage_error(&usage, "%s must be a number > 0, not '%s'", name, optarg);
        }
        if (ms != NULL && cli_parse_i64(optarg, 1, 3600000, ms) != 0) {
            return cli_usage_error(
                &usage, "%s must be a whole number of ms in 1..3600000, not '%s'", name, optarg);
        }
    }
    if (scenario_path == NULL) {
        return cli_usage_error(&usage, "no --scenario given");
    }
    if (optind != argc) {
        return cli_usage_error(&usage, "unexpected argument '%s'", argv[optind]);
    }
    if (ack && !lockstep) {
        return cli_usage_error(&usage, "--ack needs --lockstep");
    }
    if (channel[0] == '\0' || strlen(channel) >= SOCK_IFNAME_LEN) {
        return cli_usage_error(&usage,
                               "--channel needs an interface name of 1..%d characters, not '%s'",
                               SOCK_IFNAME_LEN - 1, channel);
    }

    scenario_t s;
    char err[PLAN_DETAIL_LEN];
    if (scenario_load(scenario_path, &s, err) != PLAN_OK) {
        fprintf(stderr, "owmr-planner: error: %s\n", err);
        return EXIT_INPUT;
    }
    const scenario_robot_t *me = pick_robot(&s, robot_name);
    if (me == NULL) {
        scenario_free(&s);
        return EXIT_USAGE;
    }
    const uint8_t node = (uint8_t)me->node_id;
    const bool interacting = s.interaction == SCN_INTERACTING;
    if (reach <= 0.0) {
        reach = s.planner.r_s / 3.0;
    }
    grid_t map;
    char merr[PLAN_DETAIL_LEN];
    if (map_load(s.map_path, &map, merr) != PLAN_OK) {
        fprintf(stderr, "owmr-planner: error: %s: map: %s\n", scenario_path, merr);
        scenario_free(&s);
        return EXIT_INPUT;
    }
    if (scenario_check_map(&s, &map, err) != PLAN_OK) {
        fprintf(stderr, "owmr-planner: error: %s\n", err);
        grid_free(&map);
        scenario_free(&s);
        return EXIT_INPUT;
    }
    const double *goal = me->goal;
    hyb_params_t params = s.planner;
    params.robot_radius = me->radius;
    int status = 0;
    hyb_planner_t *h;
    int st = hyb_create(&map, &params, goal[0], goal[1], &h);
    if (st != PLAN_OK) {
        fprintf(stderr, "owmr-planner: error: %s: goal (%g, %g): %s\n", scenario_path, goal[0],
                goal[1], plan_strerror(st));
        grid_free(&map);
        scenario_free(&s);
        return st == PLAN_EINVAL ? EXIT_INPUT : EXIT_ENDPOINT;
    }
    /* The other robots of this bus; their shares are read when the fleet interacts. */
    mates_t mates;
    memset(&mates, 0, sizeof(mates));
    share_rx_t shares;
    (void)share_rx_init(&shares, node);
    for (size_t i = 0; i < s.n_robots; i++) {
        const scenario_robot_t *o = &s.robots[i];
        if (o != me && o->bus == me->bus) {
            mates.robot[o->node_id] = o;
            if (interacting) {
                (void)share_rx_listen(&shares, (uint8_t)o->node_id);
            }
        }
    }
    uint16_t ids[5 + SHARE_IDS_PER_NODE * SHARE_NODES] = {
        OWMR_SYNC_ID, OWMR_POSE_FB_POS_ID(node), OWMR_POSE_FB_HEAD_ID(node), OWMR_HB_FW_ID(node),
        OWMR_WHEEL_CMD4_ID(node)};
    const size_t n_ids = 5 + share_rx_ids(&shares, ids + 5, sizeof(ids) / sizeof(ids[0]) - 5);
    sock_t can;
    char cmsg[SOCK_MSG_LEN];
    if (sock_open(&can, channel, ids, n_ids, cmsg, sizeof(cmsg)) != 0) {
        fprintf(stderr, "owmr-planner: error: %s\n", cmsg);
        hyb_destroy(h);
        grid_free(&map);
        scenario_free(&s);
        return EXIT_RUNTIME;
    }
    /* Without --ack the world and the firmware do not wait for the planner: a
     * large receive buffer lets it think for a while without losing frames. */
    (void)sock_set_rcvbuf(&can, 4 << 20);
    char plan_channel[LINK_CHANNEL_LEN], subgoal_channel[LINK_CHANNEL_LEN];
    char offer_channel[LINK_CHANNEL_LEN];
    link_channel(plan_channel, sizeof(plan_channel), PLAN_CHANNEL, me->name);
    link_channel(subgoal_channel, sizeof(subgoal_channel), SUBGOAL_CHANNEL, me->name);
    link_channel(offer_channel, sizeof(offer_channel), LINK_OFFER_CHANNEL, me->name);
    lcm_t *lcm = NULL;
    link_t link;
    memset(&link, 0, sizeof(link));
    coop_offer_t *offer = malloc(sizeof(*offer));
    double *rays = malloc(s.lidar_rays * sizeof(*rays));
    if (offer == NULL || rays == NULL) {
        fprintf(stderr, "owmr-planner: error: out of memory\n");
        status = EXIT_RUNTIME;
    }
    if (status == 0 && (lcm_url == NULL || strcmp(lcm_url, "none") != 0)) {
        lcm = lcm_create(lcm_url);
        if (lcm == NULL) {
            fprintf(stderr, "owmr-planner: error: cannot open LCM '%s'\n",
                    lcm_url ? lcm_url : "(default)");
            status = EXIT_RUNTIME;
        }
    }
    if (status == 0 && link_open(&link, scan_url, me->name) != 0) {
        fprintf(stderr, "owmr-planner: error: cannot open the scans' LCM '%s'%s\n", scan_url,
                link_route_hint(scan_url));
        status = EXIT_RUNTIME;
    }
    /* Joint decisions need the steps: lockstep, a fleet that interacts. */
    const bool cooperate = status == 0 && lockstep && interacting;
    for (uint8_t id = 1; cooperate && id < SHARE_NODES && status == 0; id++) {
        if (mates.robot[id] != NULL &&
            link_listen_offers(&link, mates.robot[id]->name, &mates.offer_slot[id]) != 0) {
            fprintf(stderr, "owmr-planner: error: cannot subscribe to the offers on '%s'\n",
                    scan_url);
            status = EXIT_RUNTIME;
        }
    }
    (void)sig_install();

    e2e_rx_t rx_pos, rx_head, rx_hb;
    e2e_cfg_t cfg = {OWMR_POSE_FB_POS_DATA_ID(node), OWMR_POSE_FB_POS_LENGTH, OWMR_E2E_MAX_DELTA,
                     OWMR_E2E_RESYNC_MS, OWMR_E2E_SYNC_COUNTER};
    (void)e2e_rx_init(&rx_pos, &cfg);
    cfg.data_id = OWMR_POSE_FB_HEAD_DATA_ID(node);
    cfg.dlc = OWMR_POSE_FB_HEAD_LENGTH;
    (void)e2e_rx_init(&rx_head, &cfg);
    cfg.data_id = OWMR_HB_FW_DATA_ID(node);
    cfg.dlc = OWMR_HB_FW_LENGTH;
    (void)e2e_rx_init(&rx_hb, &cfg);

    cmd_t cmd;
    tx_init(&cmd, &can, node);
    if (status != 0) {
        sig_running = 0;
    }
    hyb_other_t others[SHARE_NODES];
    fleet_view_t view = {&s, me, &mates, &shares, false, 0.0, 0.0, false, 0.0, 0.0, 0.0};
    view.reach = reach;
    int fw_seen = 0, pose_valid = 0, pos_id = -1, head_id = -2, done = 0, have_rays = 0;
    int holding = 0;
    /* Since when its own decisions have been blocked or without a path. */
    double stuck_since = -1.0;
    int fw_step_seen = -1; /* sync_counter of the firmware's latest answer (wait_fw_step()) */
    double pose[3] = {0, 0, 0}, pend_xy[2] = {0, 0}, pend_th = 0.0;
    double hist[VEL_WINDOW + 1][3]; /* the last poses shared: t, x, y */
    size_t n_hist = 0;
    int64_t scan_every = 0, scan_seen = -1, n_scans = 0, n_joint = 0, n_waits = 0;
    uint8_t share_step = 0;
    uint32_t syncs = 0, rejected = 0;
    size_t plans_published = 0, n_subgoals = 0;
    double t0 = mono_s(), next_hb = t0, next_rep = t0, t_fw = t0;
    const double period = 1.0 / rate;
    /* Syncs per heartbeat in lockstep: the DBC's cycle time in simulated time. */
    const long hb_steps = lround(OWMR_HB_CMD_CYCLE_MS * 1e-3 / dt);
    const uint32_t hb_syncs = hb_steps < 1 ? 1u : (uint32_t)hb_steps;
    size_t n_plans;
    while (sig_running && !done) {
        double now = mono_s();
        if (now - t0 > timeout) {
            fprintf(stderr, "owmr-planner: error: %s after %.0f s (%s)\n",
                    fw_seen ? "goal not reached" : "no firmware heartbeat", timeout, channel);
            status = EXIT_TIMEOUT;
            break;
        }
        /* The heartbeat and the repeated RobotShareGoal: in lockstep, once the
         * Syncs run, in simulated time (below), so the firmware's T_cmd never
         * depends on the wall clock. */
        if (!(lockstep && syncs > 0) && now >= next_hb) {
            send_hb(&cmd);
            if (cmd.have_sp) {
                send_share_goal(&cmd);
            }
            next_hb = now + OWMR_HB_CMD_CYCLE_MS * 1e-3;
        }
        /* With --ack the setpoint goes out on decisions only (and is repeated
         * until the world's first Sync, for a world that started late). */
        if (cmd.have_sp && (!ack || syncs == 0) && now >= next_rep) {
            send_setpoint(&cmd);
            next_rep = now + period;
        }
        /* Without lockstep the scans are taken as they come. */
        if (!lockstep && link_poll(&link, 0) < 0) {
            fprintf(stderr, "owmr-planner: error: reading LCM '%s' failed\n", scan_url);
            status = EXIT_RUNTIME;
            break;
        }
        sock_frame_t f;
        int rc = sock_recv(&can, &f, 20);
        if (rc < 0) {
            fprintf(stderr, "owmr-planner: error: %s: %s\n", channel, strerror(-rc));
            status = EXIT_RUNTIME;
            break;
        }
        if (rc == 0 || f.is_error) {
            if (!lockstep && fw_seen && !link.scan.have &&
                now - t_fw > (double)scan_timeout * 1e-3) {
                fprintf(stderr, "owmr-planner: error: no scan on %s of %s within %lld ms%s\n",
                        link.scan_channel, scan_url, (long long)scan_timeout,
                        link_route_hint(scan_url));
                status = EXIT_TIMEOUT;
                break;
            }
            continue;
        }
        uint32_t id = f.id;
        if (fw_step_of(node, &f, &fw_step_seen)) {
            continue; /* the firmware's answer, read before its Sync */
        }
        int decide = 0, is_sync = 0;
        uint8_t ack_counter = 0;
        int sh = share_rx_frame(&shares, f.id, f.data, f.dlc, mono_ms());
        if (sh != 0) {
            rejected += sh < 0;
            continue;
        }
        if (id == OWMR_HB_FW_ID(node)) {
            if (e2e_rx_check(&rx_hb, f.data, f.dlc, mono_ms()) < 0) {
                rejected++;
                continue;
            }
            if (!fw_seen) {
                fw_seen = 1;
                t_fw = now;
                send_nmt_start(&cmd);
                send_mode(&cmd, controller);
                /* Hold at the start until the first decision, which needs a
                 * scan: the world waits for a setpoint before its first step. */
                pose[0] = me->start[0];
                pose[1] = me->start[1];
                pose[2] = me->start[2];
                new_setpoint(&cmd, pose[0], pose[1], pose[2]);
                next_rep = now + period;
            }
        } else if (id == OWMR_POSE_FB_POS_ID(node)) {
            if (e2e_rx_check(&rx_pos, f.data, f.dlc, mono_ms()) < 0) {
                rejected++;
                continue;
            }
            struct owmr_pose_fb_pos_t m;
            (void)owmr_pose_fb_pos_unpack(&m, f.data, f.dlc);
            pend_xy[0] = m.x * OWMR_POSE_FB_POS_X_SCALE;
            pend_xy[1] = m.y * OWMR_POSE_FB_POS_Y_SCALE;
            pos_id = m.sample_id;
        } else if (id == OWMR_POSE_FB_HEAD_ID(node)) {
            if (e2e_rx_check(&rx_head, f.data, f.dlc, mono_ms()) < 0) {
                rejected++;
                continue;
            }
            struct owmr_pose_fb_head_t m;
            (void)owmr_pose_fb_head_unpack(&m, f.data, f.dlc);
            pend_th = m.theta * OWMR_POSE_FB_HEAD_THETA_SCALE;
            head_id = m.sample_id;
        } else if (id == OWMR_SYNC_ID) {
            const uint32_t this_sync = syncs;
            syncs++;
            /* The shares latched from now on are of the step of this Sync
             * (those read while waiting for the firmware too). */
            share_rx_set_epoch(&shares, (int64_t)syncs);
            if (lockstep && ack && f.dlc == OWMR_SYNC_LENGTH) {
                /* Everything this Sync is answered with reaches the
                 * firmware after its step (wait_fw_step()). */
                const int wr =
                    wait_fw_step(&can, node, f.data[0], &shares, &rx_hb, &rejected, &fw_step_seen);
                if (wr != 0) {
                    fprintf(stderr,
                            "owmr-planner: error: step %lu: no WheelCmd4 of node %u answering "
                            "Sync %u on %s within %.0f s%s%s\n",
                            (unsigned long)this_sync, (unsigned)node, (unsigned)f.data[0], channel,
                            FW_STEP_TIMEOUT_S, wr == -ETIMEDOUT ? "" : ": ",
                            wr == -ETIMEDOUT ? "" : strerror(-wr));
                    status = wr == -ETIMEDOUT ? EXIT_TIMEOUT : EXIT_RUNTIME;
                    break;
                }
            }
            if (lockstep && this_sync % hb_syncs == 0u) {
                /* before this Sync's ack, so before the next Sync */
                send_hb(&cmd);
                if (cmd.have_sp) {
                    send_share_goal(&cmd);
                }
            }
            decide = lockstep;
            is_sync = 1;
            if (ack && f.dlc == OWMR_SYNC_LENGTH) {
                ack_counter = f.data[0];
            }
        }
        int latched = 0;
        if (pos_id == head_id) {
            /* Both halves of one sample: the pose is latched. */
            pose[0] = pend_xy[0];
            pose[1] = pend_xy[1];
            pose[2] = pend_th;
            pose_valid = 1;
            pos_id = -1;
            head_id = -2;
            latched = 1;
            decide = decide || !lockstep;
        }
        /* The step this decision belongs to: the Sync's in lockstep. */
        const int64_t k = lockstep ? (int64_t)syncs - 1 : (int64_t)share_step;
        if (!(fw_seen && pose_valid && (lockstep ? is_sync : latched))) {
            if (ack_counter != 0) {
                send_ack(&cmd, ack_counter, done);
            }
            continue;
        }
        /* The scan: in lockstep the one of step k on a scan step (every step
         * until the period is known from the first scan), else the latest. */
        if (lockstep && (scan_every == 0 || k % scan_every == 0)) {
            int wr = link_wait_scan(&link, k, (int)scan_timeout);
            if (wr != 0) {
                fprintf(stderr, "owmr-planner: error: step %lld: %s %s of %s within %lld ms%s\n",
                        (long long)k, wr == -ETIMEDOUT ? "no scan of this step on" : "reading",
                        link.scan_channel, scan_url, (long long)scan_timeout,
                        link_route_hint(scan_url));
                status = wr == -ETIMEDOUT ? EXIT_TIMEOUT : EXIT_RUNTIME;
                done = 1;
            }
        }
        /* Joint decision steps: the scan steps after the first, with a partner. */
        uint8_t partner = 0;
        if (!done && cooperate && scan_every > 0 && k >= 1 && k % scan_every == 0) {
            partner = partner_at(&view, k);
        }
        /* The other robots before the scan: the planner leaves their returns
         * out of the known map. */
        const size_t n_others = interacting ? others_of(&view, partner, k, others) : 0;
        if (interacting && hyb_set_others(h, others, n_others) != PLAN_OK) {
            fprintf(stderr, "owmr-planner: error: step %lld: a robot share out of range\n",
                    (long long)k);
            status = EXIT_RUNTIME;
            done = 1;
        }
        if (!done && link.scan.have && link.scan.step != scan_seen) {
            const link_scan_t *sc = &link.scan;
            if (scan_frame_to_map(sc->ranges, sc->n, sc->angle_min, sc->angle_increment,
                                  sc->range_max, pose[2], rays, s.lidar_rays) != 0) {
                fprintf(stderr, "owmr-planner: error: step %lld: a malformed scan on %s\n",
                        (long long)sc->step, link.scan_channel);
                status = EXIT_RUNTIME;
                done = 1;
            } else {
                if (scan_every == 0 && lockstep) {
                    const long every = lround(sc->scan_time / dt);
                    scan_every = every < 1 ? 1 : every;
                }
                (void)hyb_observe(h, pose[0], pose[1], rays, s.lidar_rays, sc->range_max);
                scan_seen = sc->step;
                have_rays = 1;
                n_scans++;
            }
        }
        const double range_max = link.scan.range_max;
        partner = have_rays ? partner : 0;
        const int reached =
            !(cmd.have_sp && hypot(cmd.sp[0] - pose[0], cmd.sp[1] - pose[1]) > reach &&
              !(cmd.sp[0] == goal[0] && cmd.sp[1] == goal[1]));
        /* In lockstep a decision waits for a scan step: the rays are then
         * those of this very step, taken from the pose the decision is made
         * from (between scans the latest scan is from an older pose, and
         * its returns would be misplaced by the distance driven since). */
        const int fresh = !lockstep || (link.scan.have && link.scan.step == k);
        if (!done && decide && have_rays && fresh && (partner != 0 || reached)) {
            double t = lockstep ? syncs * dt : now - t0;
            double gx = pose[0], gy = pose[1];
            hyb_next_t nx;
            bool joint_wait = false; /* the joint choice has this robot wait */
            if (partner != 0) {
                /* Joint: this robot's offer out, the partner's in, the pair. */
                st = hyb_offer(h, pose[0], pose[1], t, rays, s.lidar_rays, range_max, offer);
                snprintf(offer->name, sizeof(offer->name), "%s", me->name);
                offer->step = k;
                const size_t slot = mates.offer_slot[partner];
                const link_peer_t *pp = &link.peer[slot];
                int wr = st == PLAN_OK ? link_publish_offer(link.lcm, offer_channel, offer) : 0;
                if (st == PLAN_OK && lcm != NULL) {
                    (void)link_publish_offer(lcm, offer_channel, offer);
                }
                if (st == PLAN_OK && wr == 0) {
                    wr = link_wait_offer(&link, slot, k, (int)offer_timeout);
                }
                size_t mine = COOP_WAIT, theirs = COOP_WAIT;
                if (st == PLAN_OK && wr == 0) {
                    st = coop_choose(offer, &pp->offer, s.planner.safety_margin, &mine, &theirs);
                    st = st == PLAN_EBLOCKED ? PLAN_OK : st;
                }
                nx = offer->what;
                if (st == PLAN_OK && wr == 0 && (nx == HYB_NEXT_OK || nx == HYB_NEXT_BLOCKED)) {
                    st = hyb_commit(h, offer, mine, &gx, &gy);
                    joint_wait = nx == HYB_NEXT_OK && mine == COOP_WAIT;
                    nx = mine == COOP_WAIT ? HYB_NEXT_BLOCKED : HYB_NEXT_OK;
                }
                if (wr != 0) {
                    fprintf(stderr,
                            "owmr-planner: error: step %lld: no offer of %s for the joint "
                            "decision on %s of %s within %lld ms%s\n",
                            (long long)k, mates.robot[partner]->name, pp->channel, scan_url,
                            (long long)offer_timeout, link_route_hint(scan_url));
                    status = wr == -ETIMEDOUT ? EXIT_TIMEOUT : EXIT_RUNTIME;
                    done = 1;
                }
                n_joint++;
            } else {
                st = hyb_next(h, pose[0], pose[1], t, rays, s.lidar_rays, range_max, &nx, &gx, &gy);
            }
            const hyb_plan_t *plans = hyb_plans(h, &n_plans);
            for (; plans_published < n_plans; plans_published++) {
                publish_plan(lcm, plan_channel, h, &plans[plans_published],
                             (int64_t)plans_published, goal);
            }
            if (done) {
                /* the error is told */
            } else if (st != PLAN_OK) {
                fprintf(stderr, "owmr-planner: error: planning failed: %s\n", plan_strerror(st));
                status = EXIT_RUNTIME;
                done = 1;
            }
            /* Among other robots, a robot whose own decision is blocked or
             * without a path waits for them to move, and stops only after
             * FLEET_PATIENCE_S of it, as in the fleet run (pairing.h); a
             * wait of the joint choice is no such decision. */
            const bool moved_on = nx == HYB_NEXT_OK || nx == HYB_NEXT_AT_GOAL || joint_wait;
            if (moved_on) {
                stuck_since = -1.0;
            } else if (stuck_since < 0.0) {
                stuck_since = t;
            }
            const bool among_others = partner != 0 || n_others > 0;
            const bool waits =
                among_others && (joint_wait || (!moved_on && t - stuck_since < FLEET_PATIENCE_S));
            if (done || st != PLAN_OK) {
                /* told above */
            } else if (waits) {
                /* Held by another robot (or waiting in a joint decision):
                 * stay where it is and decide again. */
                if (!holding) {
                    new_setpoint(&cmd, pose[0], pose[1], goal[2]);
                    next_rep = now + period;
                    holding = 1;
                }
                n_waits++;
            } else
                switch (nx) {
                case HYB_NEXT_AT_GOAL:
                    done = 1;
                    break;
                case HYB_NEXT_OK:
                    holding = 0;
                    if (cmd.have_sp && cmd.sp[0] == gx && cmd.sp[1] == gy) {
                        break; /* the goal itself, already sent */
                    }
                    new_setpoint(&cmd, gx, gy, goal[2]);
                    next_rep = now + period;
                    publish_subgoal(lcm, subgoal_channel, gx, gy, goal[2], reach);
                    n_subgoals++;
                    break;
                case HYB_NEXT_BLOCKED:
                    fprintf(
                        stderr,
                        "owmr-planner: error: stopped at (%g, %g): every candidate is blocked\n",
                        pose[0], pose[1]);
                    status = EXIT_BLOCKED;
                    done = 1;
                    break;
                default:
                    fprintf(stderr,
                            "owmr-planner: error: goal (%g, %g) is unreachable from (%g, %g) on "
                            "the map as known\n",
                            goal[0], goal[1], pose[0], pose[1]);
                    status = EXIT_NOPATH;
                    done = 1;
                    break;
                }
        }
        /* The robot share of this step, after the decision and before the ack:
         * the fed-back pose, and the velocity over the last VEL_WINDOW poses. */
        {
            const double t_now = lockstep ? (double)syncs * dt : now;
            const size_t oldest = n_hist < VEL_WINDOW ? 0 : (n_hist + 1) % (VEL_WINDOW + 1);
            double v[2] = {0.0, 0.0};
            if (n_hist > 0 && t_now > hist[oldest][0]) {
                v[0] = (pose[0] - hist[oldest][1]) / (t_now - hist[oldest][0]);
                v[1] = (pose[1] - hist[oldest][2]) / (t_now - hist[oldest][0]);
            }
            hist[n_hist % (VEL_WINDOW + 1)][0] = t_now;
            hist[n_hist % (VEL_WINDOW + 1)][1] = pose[0];
            hist[n_hist % (VEL_WINDOW + 1)][2] = pose[1];
            n_hist++;
            share_frame_t sf[2];
            share_step = (uint8_t)(lockstep ? k : share_step + 1);
            share_tx_state(&cmd.share, pose[0], pose[1], v[0], v[1], share_step, sf, &view.own_x,
                           &view.own_y);
            tx_frame(&cmd, &sf[0]);
            tx_frame(&cmd, &sf[1]);
            view.own_prev = true;
            /* The sub-goal as the others have it from RobotShareGoal. */
            view.own_goal = cmd.have_sp;
            view.own_gx =
                raw_field(cmd.sp[0], OWMR_ROBOT_SHARE_GOAL_X_SCALE, OWMR_ROBOT_SHARE_GOAL_X_RAW_MIN,
                          OWMR_ROBOT_SHARE_GOAL_X_RAW_MAX) *
                OWMR_ROBOT_SHARE_GOAL_X_SCALE;
            view.own_gy =
                raw_field(cmd.sp[1], OWMR_ROBOT_SHARE_GOAL_Y_SCALE, OWMR_ROBOT_SHARE_GOAL_Y_RAW_MIN,
                          OWMR_ROBOT_SHARE_GOAL_Y_RAW_MAX) *
                OWMR_ROBOT_SHARE_GOAL_Y_SCALE;
        }
        if (ack_counter != 0) {
            send_ack(&cmd, ack_counter, done);
        }
        if (lcm != NULL) {
            lcm_handle_timeout(lcm, 0);
        }
    }
    if (!sig_running && status == 0 && !done) {
        status = EXIT_INTR;
    }
    if (!quiet) {
        (void)hyb_plans(h, &n_plans);
        const e2e_rx_t *rxs[3] = {&rx_pos, &rx_head, &rx_hb};
        uint32_t n_crc = 0, n_dlc = 0, n_rep = 0, n_jump = 0, n_lost = 0;
        for (int i = 0; i < 3; i++) {
            n_crc += rxs[i]->n_crc;
            n_dlc += rxs[i]->n_dlc;
            n_rep += rxs[i]->n_repeated;
            n_jump += rxs[i]->n_jump;
            n_lost += rxs[i]->n_lost;
        }
        fprintf(stderr,
                "owmr-planner: %s%s%s at (%.3f, %.3f) after %u syncs, %lld scans, %zu sub-goals, "
                "%zu plans, %lld joint decisions, %lld waits, %u rejected frames (crc %u, dlc %u, "
                "repeated %u, jump %u; robot share %u), %u lost\n",
                me->name, me->name[0] ? ": " : "", status == 0 ? "goal reached" : "stopped",
                pose[0], pose[1], syncs, (long long)n_scans, n_subgoals, n_plans,
                (long long)n_joint, (long long)n_waits, rejected, n_crc, n_dlc, n_rep, n_jump,
                shares.rejected, n_lost);
    }
    free(rays);
    free(offer);
    link_close(&link);
    if (lcm != NULL) {
        lcm_destroy(lcm);
    }
    sock_close(&can);
    hyb_destroy(h);
    grid_free(&map);
    scenario_free(&s);
    return status;
}
