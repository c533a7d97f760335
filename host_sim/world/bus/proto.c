#include "proto.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "e2e.h"
#include "owmr.h" /* generated from can_protocol/owmr.dbc by cantools */
#include "owmr_protocol.h"
#include "plant.h"

enum { TX_WHEEL_FB1 = 0, TX_POSE_FB_POS = 4, TX_POSE_FB_HEAD = 5, TX_HB_PLANT = 6 };
enum {
    RX_WHEEL_CMD1 = 0,
    RX_POSE_SP_POS = 4,
    RX_POSE_SP_HEAD = 5,
    RX_VEL_FF = 6,
    RX_FW_STATUS = 7,
    RX_FW_DIAG = 8,
    RX_HB_FW = 9,
    RX_EMCY_FW = 10,
    RX_CMD_ACK = 11,
};

/* One message of the plant's side: identifier, DLC, Data ID, for robot `node`. */
typedef struct {
    uint16_t id;
    uint8_t dlc;
    uint16_t data_id;
} msg_def_t;

#define MSG(name, node)                                                                            \
    {                                                                                              \
        name##_ID(node), name##_DLC, name##_DATA_ID(node)                                          \
    }

static msg_def_t tx_def(int i, uint8_t node)
{
    const msg_def_t d[PROTO_NUM_TX] = {
        MSG(OWMR_WHEEL_FB1, node),
        MSG(OWMR_WHEEL_FB2, node),
        MSG(OWMR_WHEEL_FB3, node),
        MSG(OWMR_WHEEL_FB4, node),
        MSG(OWMR_POSE_FB_POS, node),
        MSG(OWMR_POSE_FB_HEAD, node),
        {OWMR_HB_PLANT_ID, OWMR_HB_PLANT_DLC, OWMR_HB_PLANT_DATA_ID},
    };
    return d[i];
}

static msg_def_t rx_def(int i, uint8_t node)
{
    const msg_def_t d[PROTO_NUM_RX] = {
        MSG(OWMR_WHEEL_CMD1, node), MSG(OWMR_WHEEL_CMD2, node),  MSG(OWMR_WHEEL_CMD3, node),
        MSG(OWMR_WHEEL_CMD4, node), MSG(OWMR_POSE_SP_POS, node), MSG(OWMR_POSE_SP_HEAD, node),
        MSG(OWMR_VEL_FF, node),     MSG(OWMR_FW_STATUS, node),   MSG(OWMR_FW_DIAG, node),
        MSG(OWMR_HB_FW, node),      MSG(OWMR_EMCY_FW, node),     MSG(OWMR_CMD_ACK, node),
    };
    return d[i];
}

int proto_init(proto_t *p, uint8_t node)
{
    memset(p, 0, sizeof(*p));
    if (node < OWMR_NODE_ID_MIN || node > OWMR_NODE_ID_MAX) {
        return -EINVAL;
    }
    p->node = node;
    p->bus.fw_state = -1;
    p->bus.hb_node_state = -1;
    p->bus.fw_controller = -1;
    p->bus.fw_nmt_state = -1;
    for (int i = 0; i < PROTO_NUM_TX; i++) {
        const msg_def_t d = tx_def(i, node);
        p->tx_id[i] = d.id;
        const int rc = e2e_tx_init(&p->tx[i], d.data_id, d.dlc);
        if (rc != 0) {
            return rc;
        }
    }
    for (int i = 0; i < PROTO_NUM_RX; i++) {
        const msg_def_t d = rx_def(i, node);
        const e2e_cfg_t cfg = {
            .data_id = d.data_id,
            .dlc = d.dlc,
            .max_delta = OWMR_E2E_MAX_DELTA,
            .resync_ms = OWMR_E2E_RESYNC_MS,
        };
        p->rx_id[i] = d.id;
        const int rc = e2e_rx_init(&p->rx[i], &cfg);
        if (rc != 0) {
            return rc;
        }
    }
    return 0;
}

size_t proto_sizeof(void)
{
    return sizeof(proto_t);
}

static const layout_entry_t proto_rows[] = {
    /* proto_frame_t: proto.h */
    LAYOUT_TYPE(proto_frame_t),
    LAYOUT_FIELD(proto_frame_t, id),
    LAYOUT_FIELD(proto_frame_t, dlc),
    LAYOUT_FIELD(proto_frame_t, data),
};

const layout_entry_t *proto_layout(size_t *count)
{
    *count = LAYOUT_COUNT(proto_rows);
    return proto_rows;
}

/* Rounds phys / scale to the nearest integer, clamped to [lo, hi]. */
static int32_t to_raw(double phys, double scale, int32_t lo, int32_t hi)
{
    const double r = phys / scale;
    if (!(r > (double)lo)) { /* also NaN */
        return lo;
    }
    if (r >= (double)hi) {
        return hi;
    }
    return (int32_t)lround(r);
}

static void seal(proto_t *p, int tx, proto_frame_t *f)
{
    (void)e2e_tx_protect(&p->tx[tx], f->data);
}

void proto_pack_wheel_fb(proto_t *p, int wheel, double speed, int64_t encoder, proto_frame_t *f)
{
    /* The four feedback messages have the same layout; WheelFb1's codec packs all. */
    struct owmr_wheel_fb1_t m = {
        .speed = (int16_t)to_raw(speed, OWMR_WHEEL_FB1_SPEED_SCALE, OWMR_WHEEL_FB1_SPEED_RAW_MIN,
                                 OWMR_WHEEL_FB1_SPEED_RAW_MAX),
        .encoder = (uint16_t)((uint64_t)encoder &
                              (uint64_t)OWMR_WHEEL_FB1_ENCODER_RAW_MAX), /* modulo 2^16 */
        .counter = 0,
        .crc = 0,
    };
    memset(f, 0, sizeof(*f));
    f->id = p->tx_id[TX_WHEEL_FB1 + wheel];
    f->dlc = OWMR_WHEEL_FB1_LENGTH;
    (void)owmr_wheel_fb1_pack(f->data, &m, sizeof(f->data));
    seal(p, TX_WHEEL_FB1 + wheel, f);
}

void proto_pack_pose_fb(proto_t *p, const double pose[3], uint8_t sample_id, proto_frame_t *pos,
                        proto_frame_t *head)
{
    struct owmr_pose_fb_pos_t mp = {
        .x = to_raw(pose[0], OWMR_POSE_FB_POS_X_SCALE, OWMR_POSE_FB_POS_X_RAW_MIN,
                    OWMR_POSE_FB_POS_X_RAW_MAX),
        .y = to_raw(pose[1], OWMR_POSE_FB_POS_Y_SCALE, OWMR_POSE_FB_POS_Y_RAW_MIN,
                    OWMR_POSE_FB_POS_Y_RAW_MAX),
        .sample_id = sample_id,
        .counter = 0,
        .crc = 0,
    };
    memset(pos, 0, sizeof(*pos));
    pos->id = p->tx_id[TX_POSE_FB_POS];
    pos->dlc = OWMR_POSE_FB_POS_LENGTH;
    (void)owmr_pose_fb_pos_pack(pos->data, &mp, sizeof(pos->data));
    seal(p, TX_POSE_FB_POS, pos);

    struct owmr_pose_fb_head_t mh = {
        .theta = (int16_t)to_raw(plant_wrap_angle(pose[2]), OWMR_POSE_FB_HEAD_THETA_SCALE,
                                 OWMR_POSE_FB_HEAD_THETA_RAW_MIN, OWMR_POSE_FB_HEAD_THETA_RAW_MAX),
        .sample_id = sample_id,
        .counter = 0,
        .crc = 0,
    };
    memset(head, 0, sizeof(*head));
    head->id = p->tx_id[TX_POSE_FB_HEAD];
    head->dlc = OWMR_POSE_FB_HEAD_LENGTH;
    (void)owmr_pose_fb_head_pack(head->data, &mh, sizeof(head->data));
    seal(p, TX_POSE_FB_HEAD, head);
}

void proto_pack_sync(uint8_t counter, proto_frame_t *f)
{
    const struct owmr_sync_t m = {.counter = counter};
    memset(f, 0, sizeof(*f));
    f->id = OWMR_SYNC_ID;
    f->dlc = OWMR_SYNC_LENGTH;
    (void)owmr_sync_pack(f->data, &m, sizeof(f->data));
}

void proto_pack_hb_plant(proto_t *p, uint8_t nmt_state, proto_frame_t *f)
{
    const struct owmr_hb_plant_t m = {
        .nmt_state = nmt_state,
        .node_state = 0,
        .counter = 0,
        .crc = 0,
    };
    memset(f, 0, sizeof(*f));
    f->id = p->tx_id[TX_HB_PLANT];
    f->dlc = OWMR_HB_PLANT_LENGTH;
    (void)owmr_hb_plant_pack(f->data, &m, sizeof(f->data));
    seal(p, TX_HB_PLANT, f);
}

/* DLC, CRC and alive-counter check of an E2E-protected frame. */
static bool e2e_check(proto_t *p, const proto_frame_t *f, int rx_index, uint32_t now_ms)
{
    const e2e_status_t st = e2e_rx_check(&p->rx[rx_index], f->data, f->dlc, now_ms);
    switch (st) {
    case E2E_ERR_DLC:
        p->bus.rejected_dlc++;
        return false;
    case E2E_ERR_CRC:
        p->bus.rejected_crc++;
        return false;
    case E2E_ERR_REPEATED:
    case E2E_ERR_JUMP:
        p->bus.rejected_counter++;
        return false;
    default:
        return true;
    }
}

static proto_rx_kind_t latch_setpoint(proto_t *p)
{
    if (p->sp_have_pos && p->sp_have_head && p->sp_id_pos == p->sp_id_head) {
        memcpy(p->bus.setpoint, p->sp_pending, sizeof(p->bus.setpoint));
        p->bus.setpoint_valid = true;
        p->sp_have_pos = p->sp_have_head = false;
        return PROTO_RX_POSE_SP;
    }
    return PROTO_RX_POSE_SP_HALF;
}

proto_rx_kind_t proto_decode(proto_t *p, const proto_frame_t *f, uint32_t now_ms, int *wheel)
{
    const uint32_t id = f->id;
    if (id == OWMR_SYNC_ID) {
        if (f->dlc != OWMR_SYNC_LENGTH) {
            p->bus.rejected_dlc++;
            return PROTO_RX_REJECTED;
        }
        p->bus.sync_counter = f->data[0];
        return PROTO_RX_SYNC;
    }
    int slot = -1;
    for (int i = 0; i < PROTO_NUM_RX && slot < 0; i++) {
        slot = p->rx_id[i] == id ? i : -1;
    }
    if (slot >= RX_WHEEL_CMD1 && slot < RX_WHEEL_CMD1 + PROTO_NUM_WHEELS) {
        const int w = slot - RX_WHEEL_CMD1;
        if (!e2e_check(p, f, RX_WHEEL_CMD1 + w, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_wheel_cmd1_t m;
        (void)owmr_wheel_cmd1_unpack(&m, f->data, f->dlc);
        p->bus.wheel_cmd[w] = m.speed * OWMR_WHEEL_CMD1_SPEED_SCALE;
        p->bus.wheel_cmd_sync[w] = m.sync_counter;
        p->bus.fw_state = (int8_t)m.node_state;
        *wheel = w;
        return PROTO_RX_WHEEL_CMD;
    }
    switch (slot) {
    case RX_POSE_SP_POS: {
        if (!e2e_check(p, f, RX_POSE_SP_POS, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_pose_sp_pos_t m;
        (void)owmr_pose_sp_pos_unpack(&m, f->data, f->dlc);
        p->sp_pending[0] = m.x * OWMR_POSE_SP_POS_X_SCALE;
        p->sp_pending[1] = m.y * OWMR_POSE_SP_POS_Y_SCALE;
        p->sp_id_pos = m.setpoint_id;
        p->sp_have_pos = true;
        return latch_setpoint(p);
    }
    case RX_POSE_SP_HEAD: {
        if (!e2e_check(p, f, RX_POSE_SP_HEAD, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_pose_sp_head_t m;
        (void)owmr_pose_sp_head_unpack(&m, f->data, f->dlc);
        p->sp_pending[2] = m.theta * OWMR_POSE_SP_HEAD_THETA_SCALE;
        p->sp_id_head = m.setpoint_id;
        p->sp_have_head = true;
        return latch_setpoint(p);
    }
    case RX_VEL_FF: {
        if (!e2e_check(p, f, RX_VEL_FF, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_vel_ff_t m;
        (void)owmr_vel_ff_unpack(&m, f->data, f->dlc);
        p->bus.setpoint_vel[0] = m.vx * OWMR_VEL_FF_VX_SCALE;
        p->bus.setpoint_vel[1] = m.vy * OWMR_VEL_FF_VY_SCALE;
        p->bus.setpoint_vel[2] = m.omega * OWMR_VEL_FF_OMEGA_SCALE;
        return PROTO_RX_VEL_FF;
    }
    case RX_FW_STATUS: {
        if (!e2e_check(p, f, RX_FW_STATUS, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_fw_status_t m;
        (void)owmr_fw_status_unpack(&m, f->data, f->dlc);
        p->bus.fw_state = (int8_t)m.node_state;
        p->bus.fw_controller = (int8_t)m.controller;
        p->bus.fw_setpoint_valid = m.setpoint_valid != 0u;
        p->bus.fw_faults = m.faults;
        return PROTO_RX_FW_STATUS;
    }
    case RX_FW_DIAG: {
        if (!e2e_check(p, f, RX_FW_DIAG, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_fw_diag_t m;
        (void)owmr_fw_diag_unpack(&m, f->data, f->dlc);
        p->bus.fw_rejected =
            (int32_t)m.rej_crc + m.rej_repeat + m.rej_jump + m.rej_dlc + m.rej_invalid;
        return PROTO_RX_FW_DIAG;
    }
    case RX_HB_FW: {
        if (!e2e_check(p, f, RX_HB_FW, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_hb_fw_t m;
        (void)owmr_hb_fw_unpack(&m, f->data, f->dlc);
        p->bus.fw_nmt_state = (int8_t)m.nmt_state;
        p->bus.hb_node_state = (int8_t)m.node_state;
        return PROTO_RX_HB_FW;
    }
    case RX_EMCY_FW: {
        if (!e2e_check(p, f, RX_EMCY_FW, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_emcy_fw_t m;
        (void)owmr_emcy_fw_unpack(&m, f->data, f->dlc);
        p->bus.fw_state = (int8_t)m.node_state;
        p->bus.fw_faults = m.faults;
        return PROTO_RX_EMCY_FW;
    }
    case RX_CMD_ACK: {
        if (!e2e_check(p, f, RX_CMD_ACK, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_cmd_ack_t m;
        (void)owmr_cmd_ack_unpack(&m, f->data, f->dlc);
        p->bus.cmd_ack_sync = m.sync_counter;
        p->bus.cmd_ack_finish = m.finish != 0;
        return PROTO_RX_CMD_ACK;
    }
    default:
        return PROTO_RX_IGNORED;
    }
}

size_t proto_rx_ids(const proto_t *p, uint32_t *ids, size_t max)
{
    size_t n = 0;
    if (n < max) {
        ids[n++] = OWMR_SYNC_ID;
    }
    for (int i = 0; i < PROTO_NUM_RX && n < max; i++) {
        ids[n++] = p->rx_id[i];
    }
    return n;
}
