/*
 * The world's step without a transport (world_step.h).
 */
#include "world_step.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "owmr_laser_scan_t.h"
#include "owmr_plant_state_t.h"

int ws_init(ws_t *r, const ws_cfg_t *cfg, const ws_io_t *io, fleet_t *fleet, surroundings_t *surr,
            double heartbeat_s)
{
    memset(r, 0, sizeof(*r));
    r->cfg = *cfg;
    r->io = *io;
    r->fleet = fleet;
    r->surr = surr;
    /* have: bits 0..3 the wheel commands, bit 4 the FwStatus after them. */
    r->all = cfg->wait_status ? 0x1Fu : 0xFu;
    r->hb_every = llround(heartbeat_s / fleet->robot[0].plant.p.dt);
    if (r->hb_every < 1) {
        r->hb_every = 1;
    }
    if (surr->loaded && (r->scan = calloc(surr->lidar_rays, sizeof(*r->scan))) == NULL) {
        return -1;
    }
    return 0;
}

void ws_free(ws_t *r)
{
    free(r->scan);
    free(r->enc);
    r->scan = NULL;
    r->enc = NULL;
}

const char *ws_robot_text(const ws_t *r, const fleet_robot_t *rb)
{
    static char buf[96];
    if (rb->name[0] == '\0') {
        return "";
    }
    snprintf(buf, sizeof(buf), " (robot %s, node %u on '%s')", rb->name, (unsigned)rb->node,
             r->cfg.bus_name[rb->bus]);
    return buf;
}

static int send_frame(ws_t *r, int bus, const proto_frame_t *f)
{
    const int rc = r->io.send(r->io.ctx, bus, f);
    if (rc == -ENOBUFS) {
        r->tx_errors++;
        return 0;
    }
    return rc < 0 ? rc : 0;
}

proto_rx_kind_t ws_rx(ws_t *r, int bus, const proto_frame_t *f, uint32_t now_ms, int *robot,
                      int *wheel)
{
    *robot = fleet_route(r->fleet, bus, f->id);
    if (*robot == FLEET_NO_ROBOT) {
        return PROTO_RX_IGNORED;
    }
    fleet_robot_t *rb = &r->fleet->robot[*robot];
    const proto_rx_kind_t kind = proto_decode(&rb->proto, f, now_ms, wheel);
    if (!r->cfg.lockstep) {
        return kind;
    }
    if (kind == PROTO_RX_WHEEL_CMD && rb->proto.bus.wheel_cmd_sync[*wheel] == r->sync_counter) {
        rb->have |= 1u << *wheel;
        rb->cmd[*wheel] = rb->proto.bus.wheel_cmd[*wheel];
        rb->cmd_step[*wheel] = r->k;
    } else if (kind == PROTO_RX_FW_STATUS && (r->all & 0x10u) != 0u && (rb->have & 0xFu) == 0xFu) {
        /* only a step that waits for FwStatus (--wait-status) counts it: without it
         * the bit would make `have` pass `all` and the step never end */
        rb->have |= 0x10u;
    } else if (kind == PROTO_RX_CMD_ACK) {
        /* The step it acknowledges is the one in the window whose SYNC counter
         * it names. A finish ends the robot's part after the last step the
         * window lets through before it, so the end does not depend on when
         * the ack arrives. */
        for (int64_t j = rb->acked + 1; j <= r->k; j++) {
            if (j >= 0 && r->k - j < WS_ACK_WINDOW_MAX &&
                r->step_sync[j % WS_ACK_WINDOW_MAX] == rb->proto.bus.cmd_ack_sync) {
                rb->acked = j;
                if (rb->proto.bus.cmd_ack_finish && rb->finish_step < 0) {
                    rb->finish_step = j + r->cfg.ack_window - 1;
                }
                break;
            }
        }
    }
    return kind;
}

bool ws_ready(const ws_t *r, size_t i, bool seen)
{
    const proto_bus_state_t *b = &r->fleet->robot[i].proto.bus;
    const ws_wait_t w = r->cfg.wait;
    const bool operational = b->hb_node_state == PROTO_FW_OPERATIONAL;
    return w == WS_WAIT_NONE || (w == WS_WAIT_FW && seen) ||
           (w == WS_WAIT_OPERATIONAL && operational) ||
           /* the setpoint as this process heard it, and the firmware's FwStatus saying it
            * has latched one: frames of two senders can reach two sockets in either order */
           (w == WS_WAIT_SETPOINT && operational && b->setpoint_valid && b->fw_setpoint_valid);
}

int ws_not_ready(const ws_t *r, const bool *seen, double wait_timeout_s)
{
    static const char *what[] = {"", "a firmware heartbeat", "the firmware in OPERATIONAL",
                                 "OPERATIONAL firmware and a pose setpoint it confirms"};
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        const fleet_robot_t *rb = &r->fleet->robot[i];
        const proto_bus_state_t *b = &rb->proto.bus;
        if (ws_ready(r, i, seen[i])) {
            continue;
        }
        fprintf(stderr, "%s: no %s on '%s' within %.1f s (firmware state %d%s)%s\n", r->cfg.prog,
                what[r->cfg.wait], r->cfg.bus_name[rb->bus], wait_timeout_s, b->hb_node_state,
                b->setpoint_valid ? ", setpoint seen" : "", ws_robot_text(r, rb));
    }
    return WS_EXIT_TIMEOUT;
}

/* The plant's heartbeat, once on every bus that carries a robot. */
int ws_send_heartbeats(ws_t *r)
{
    for (int b = 0; b < r->fleet->n_buses; b++) {
        const int first = fleet_first_on_bus(r->fleet, b);
        if (first < 0) {
            continue;
        }
        proto_frame_t f;
        proto_pack_hb_plant(&r->fleet->robot[first].proto, PROTO_NMT_OPERATIONAL, &f);
        if (send_frame(r, b, &f) < 0) {
            return -1;
        }
    }
    return 0;
}

/* Sends a robot's four wheel feedback frames and, every pose_every steps,
 * a new pose measurement. */
static int send_feedback(ws_t *r, fleet_robot_t *rb, bool draw)
{
    plant_t *s = &rb->plant;
    for (int i = 0; i < PLANT_NUM_WHEELS; i++) {
        rb->wheel_meas[i] = s->motor[i].omega_meas;
        rb->wheel_actual[i] = s->motor[i].omega;
        rb->encoder[i] = (int32_t)(uint32_t)((uint64_t)s->motor[i].count & 0xFFFFFFFFu);
        proto_frame_t f;
        proto_pack_wheel_fb(&rb->proto, i, s->motor[i].omega_meas, s->motor[i].count, &f);
        if (send_frame(r, rb->bus, &f) < 0) {
            return -1;
        }
    }
    if (s->step % r->cfg.pose_every != 0) {
        return 0;
    }
    if (draw) {
        plant_measure(s);
    }
    proto_frame_t pos, head;
    proto_pack_pose_fb(&rb->proto, s->pose_meas, rb->sample_id++, &pos, &head);
    if (send_frame(r, rb->bus, &pos) < 0 || send_frame(r, rb->bus, &head) < 0) {
        return -1;
    }
    return 0;
}

int ws_send_all_feedback(ws_t *r, bool draw)
{
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        if (send_feedback(r, &r->fleet->robot[i], draw) < 0) {
            return -1;
        }
    }
    return 0;
}

static void channel_name(char *buf, size_t len, const char *base, const fleet_robot_t *rb)
{
    snprintf(buf, len, "%s%s%s", base, rb->name[0] ? "_" : "", rb->name);
}

/* An encoding buffer of at least n bytes. */
static uint8_t *enc_buffer(ws_t *r, size_t n)
{
    if (n > r->enc_len) {
        uint8_t *p = realloc(r->enc, n);
        if (p == NULL) {
            return NULL;
        }
        r->enc = p;
        r->enc_len = n;
    }
    return r->enc;
}

/* One encoded message to the live LCM and to the log, the log's event time
 * the simulated time of step `step` in microseconds. */
static int publish(ws_t *r, const char *channel, const uint8_t *data, int len, int64_t step)
{
    if (r->cfg.live != NULL && lcm_publish(r->cfg.live, channel, data, (unsigned)len) != 0) {
        fprintf(stderr, "%s: LCM publish to %s failed\n", r->cfg.prog, r->cfg.live_url);
        return -1;
    }
    if (r->cfg.log != NULL) {
        const double dt = r->fleet->robot[0].plant.p.dt;
        lcm_eventlog_event_t ev = {
            .timestamp = llround((double)step * dt * 1e6),
            .channellen = (int32_t)strlen(channel),
            .datalen = len,
            .channel = (char *)channel,
            .data = (void *)data,
        };
        if (lcm_eventlog_write_event(r->cfg.log, &ev) != 0) {
            fprintf(stderr, "%s: writing the LCM log %s failed\n", r->cfg.prog, r->cfg.log_path);
            return -1;
        }
    }
    return 0;
}

static int publish_state(ws_t *r, const fleet_robot_t *rb)
{
    const plant_t *s = &rb->plant;
    const proto_bus_state_t *b = &rb->proto.bus;
    const proto_bus_state_t *sp = r->cfg.lockstep ? &r->at_sync[rb - r->fleet->robot] : b;
    owmr_plant_state_t m;
    memset(&m, 0, sizeof(m));
    m.step = s->step;
    m.t = s->t;
    m.dt = s->p.dt;
    for (int a = 0; a < 3; a++) {
        m.pose[a] = s->pose[a];
        m.pose_meas[a] = s->pose_meas[a];
        m.vel_body[a] = s->vel_body[a];
        m.setpoint[a] = sp->setpoint[a];
        m.setpoint_vel[a] = sp->setpoint_vel[a];
    }
    for (int i = 0; i < PLANT_NUM_WHEELS; i++) {
        m.wheel_cmd[i] = rb->cmd[i];
        m.wheel_actual[i] = rb->wheel_actual[i];
        m.wheel_meas[i] = rb->wheel_meas[i];
        m.encoder[i] = rb->encoder[i];
    }
    m.setpoint_valid = sp->setpoint_valid ? 1 : 0;
    m.fw_state = b->fw_state;
    m.fw_nmt_state = b->fw_nmt_state;
    m.fw_controller = b->fw_controller;
    m.fw_faults = b->fw_faults;
    m.fw_rejected = b->fw_rejected;
    m.sync_counter = r->cfg.lockstep ? r->sync_counter : b->sync_counter;
    m.cmd_missing = rb->cmd_missing;
    m.rx_rejected = (int32_t)(b->rejected_dlc + b->rejected_crc + b->rejected_counter);
    m.overruns = r->overruns;
    char channel[sizeof(WS_STATE_CHANNEL) + 1 + FLEET_NAME_LEN];
    channel_name(channel, sizeof(channel), WS_STATE_CHANNEL, rb);
    const int n = owmr_plant_state_t_encoded_size(&m);
    uint8_t *buf = enc_buffer(r, (size_t)n);
    if (buf == NULL || owmr_plant_state_t_encode(buf, 0, n, &m) != n) {
        fprintf(stderr, "%s: cannot encode the state of step %lld\n", r->cfg.prog,
                (long long)s->step);
        return -1;
    }
    return publish(r, channel, buf, n, s->step);
}

int ws_publish_all(ws_t *r)
{
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        if (publish_state(r, &r->fleet->robot[i]) < 0) {
            return -1;
        }
    }
    return 0;
}

/* Step k's scans, if k is a scan step: every robot's, from its true pose,
 * before the step's Sync (a planner deciding on that Sync has it). */
int ws_publish_scans(ws_t *r, int64_t k)
{
    surroundings_t *su = r->surr;
    if (!su->loaded || k % r->cfg.scan_every != 0) {
        return 0;
    }
    const double dt = r->fleet->robot[0].plant.p.dt;
    owmr_laser_scan_t m = {
        .step = k,
        .t = (double)k * dt,
        .angle_min = 0.0f,
        .angle_increment = (float)(2.0 * M_PI / (double)su->lidar_rays),
        .scan_time = (float)((double)r->cfg.scan_every * dt),
        .range_min = 0.0f,
        .range_max = (float)su->lidar_range,
        .n = (int32_t)su->lidar_rays,
        .ranges = r->scan,
    };
    m.angle_max = (float)(2.0 * M_PI * (double)(su->lidar_rays - 1) / (double)su->lidar_rays);
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        if (surr_scan(su, i) != 0) {
            fprintf(stderr, "%s: scan of robot %zu failed\n", r->cfg.prog, i + 1);
            return -1;
        }
        for (size_t j = 0; j < su->lidar_rays; j++) {
            r->scan[j] = (float)su->ranges[j];
        }
        char channel[sizeof(WS_SCAN_CHANNEL) + 1 + FLEET_NAME_LEN];
        channel_name(channel, sizeof(channel), WS_SCAN_CHANNEL, &r->fleet->robot[i]);
        const int n = owmr_laser_scan_t_encoded_size(&m);
        uint8_t *buf = enc_buffer(r, (size_t)n);
        if (buf == NULL || owmr_laser_scan_t_encode(buf, 0, n, &m) != n) {
            fprintf(stderr, "%s: cannot encode the scan of step %lld\n", r->cfg.prog, (long long)k);
            return -1;
        }
        if (publish(r, channel, buf, n, k) < 0) {
            return -1;
        }
    }
    return 0;
}

/* The discs at the state of step k, their collisions: the first of each robot is reported. */
void ws_check_collisions(ws_t *r, int64_t k)
{
    if (r->fleet->n_robots < 2 && !r->surr->loaded) {
        return;
    }
    size_t before[FLEET_MAX_ROBOTS];
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        before[i] = r->surr->rec[i].collisions;
    }
    if (surr_check(r->surr, k) == 0 || r->cfg.quiet) {
        return;
    }
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        const surr_record_t *rec = &r->surr->rec[i];
        if (before[i] == 0 && rec->collisions > 0) {
            const fleet_robot_t *rb = &r->fleet->robot[i];
            const bool robot = rec->first_hit.kind == WORLD_HIT_ROBOT;
            fprintf(stderr, "%s: step %lld: robot %s collides with %s%s%s (overlap %.3f m)\n",
                    r->cfg.prog, (long long)k, rb->name[0] ? rb->name : "1",
                    world_hit_name(rec->first_hit.kind), robot ? " " : "",
                    robot ? r->fleet->robot[rec->first_hit.index].name : "", -rec->first_hit.gap);
        }
    }
}

void ws_step_all(ws_t *r)
{
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        fleet_robot_t *rb = &r->fleet->robot[i];
        plant_step(&rb->plant, rb->cmd);
    }
    r->step++;
}

int ws_begin(ws_t *r)
{
    fleet_t *fl = r->fleet;
    const int64_t k = r->k;
    if (k % r->hb_every == 0 && ws_send_heartbeats(r) < 0) {
        return -1;
    }
    surr_update(r->surr, fl, fl->robot[0].plant.t);
    if (ws_send_all_feedback(r, true) < 0 || ws_publish_scans(r, k) < 0) {
        return -1;
    }
    r->sync_counter =
        (uint8_t)(r->sync_counter >= OWMR_SYNC_COUNTER_RAW_MAX ? OWMR_SYNC_COUNTER_RAW_MIN
                                                               : r->sync_counter + 1);
    proto_frame_t sync;
    proto_pack_sync(r->sync_counter, &sync);
    for (size_t i = 0; i < fl->n_robots; i++) {
        r->at_sync[i] = fl->robot[i].proto.bus;
    }
    for (int b = 0; b < fl->n_buses; b++) {
        if (fleet_first_on_bus(fl, b) >= 0 && send_frame(r, b, &sync) < 0) {
            return -1;
        }
    }
    r->step_sync[k % WS_ACK_WINDOW_MAX] = r->sync_counter;
    for (size_t i = 0; i < fl->n_robots; i++) {
        fl->robot[i].have = 0;
    }
    return 0;
}

bool ws_commands_in(const ws_t *r)
{
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        if (r->fleet->robot[i].have != r->all) {
            return false;
        }
    }
    return true;
}

/* Step k's waits: every robot's four commands (and FwStatus with
 * wait_status), and with wait_commander the acknowledgement of SYNC k-N+1
 * from every commander that has not finished. */
bool ws_complete(const ws_t *r)
{
    const fleet_t *fl = r->fleet;
    const int64_t need = r->k - r->cfg.ack_window + 1;
    for (size_t i = 0; i < fl->n_robots; i++) {
        const fleet_robot_t *rb = &fl->robot[i];
        if (rb->have != r->all || (r->cfg.wait_commander && !rb->finished && rb->acked < need)) {
            return false;
        }
    }
    return true;
}

int ws_incomplete(ws_t *r, int max_missing)
{
    const ws_cfg_t *o = &r->cfg;
    fleet_t *fl = r->fleet;
    const int64_t k = r->k;
    const int64_t need = k - o->ack_window + 1;
    for (size_t i = 0; i < fl->n_robots; i++) {
        fleet_robot_t *rb = &fl->robot[i];
        const char *ifname = o->bus_name[rb->bus];
        if (rb->have == r->all && o->wait_commander && !rb->finished && rb->acked < need) {
            fprintf(stderr,
                    "%s: step %lld: no commander acknowledgement (CmdAck) of SYNC %u "
                    "from node %u within %d ms on '%s' "
                    "(is the commander running in lockstep with acknowledgements?)%s\n",
                    r->cfg.prog, (long long)need, r->step_sync[need % WS_ACK_WINDOW_MAX],
                    (unsigned)(rb->node + OWMR_COMMANDER_NODE_OFFSET), o->commander_timeout_ms,
                    ifname, ws_robot_text(r, rb));
            return WS_EXIT_TIMEOUT;
        }
        if ((rb->have & 0xFu) != 0xFu) {
            rb->cmd_missing++;
            if (rb->cmd_missing > max_missing) {
                char missing[16] = "";
                for (int w = 0; w < PLANT_NUM_WHEELS; w++) {
                    if (!(rb->have & (1u << w))) {
                        char c[4];
                        snprintf(c, sizeof(c), "%s%d", missing[0] ? "," : "", w + 1);
                        strncat(missing, c, sizeof(missing) - strlen(missing) - 1);
                    }
                }
                fprintf(stderr,
                        "%s: step %lld: no wheel command for SYNC %u from motor "
                        "channel(s) %s within %d ms on '%s' (is the firmware running in lockstep "
                        "mode?)%s\n",
                        r->cfg.prog, (long long)k, r->sync_counter, missing, o->timeout_ms, ifname,
                        ws_robot_text(r, rb));
                return WS_EXIT_TIMEOUT;
            }
            /* the missing channels keep their last command */
        } else if (rb->have != r->all) {
            fprintf(stderr,
                    "%s: step %lld: no FwStatus from node %u after the wheel commands of "
                    "SYNC %u within %d ms on '%s' (--wait-status needs the firmware in "
                    "lockstep)%s\n",
                    r->cfg.prog, (long long)k, (unsigned)rb->node, r->sync_counter, o->timeout_ms,
                    ifname, ws_robot_text(r, rb));
            return WS_EXIT_TIMEOUT;
        }
    }
    return 0;
}

/* Lockstep: the motor driver's watchdog in simulated time. A wheel whose last
 * command (for this step's SYNC or an earlier one) is wheel_timeout_steps or
 * more steps old stops, as a real driver stops when its commands stop; a
 * shorter gap holds the last command. */
static void ws_expire_commands(ws_t *r)
{
    const int64_t t = r->cfg.wheel_timeout_steps;
    if (t <= 0) {
        return;
    }
    for (size_t i = 0; i < r->fleet->n_robots; i++) {
        fleet_robot_t *rb = &r->fleet->robot[i];
        for (int w = 0; w < PLANT_NUM_WHEELS; w++) {
            if (rb->cmd[w] != 0.0 && r->k - rb->cmd_step[w] >= t) {
                rb->cmd[w] = 0.0;
                rb->cmd_expired++;
            }
        }
    }
}

int ws_end(ws_t *r, bool *done)
{
    fleet_t *fl = r->fleet;
    const int64_t k = r->k;
    ws_expire_commands(r);
    if (ws_publish_all(r) < 0) {
        return -1;
    }
    ws_check_collisions(r, k);
    ws_step_all(r);
    bool all_done = true;
    for (size_t i = 0; i < fl->n_robots; i++) {
        fleet_robot_t *rb = &fl->robot[i];
        if (rb->finish_step >= 0 && k >= rb->finish_step) {
            rb->finished = true;
        }
        all_done = all_done && rb->finished;
    }
    r->finished = all_done;
    *done = all_done;
    r->k++;
    return 0;
}
