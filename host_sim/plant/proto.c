#include "proto.h"

#include <math.h>
#include <string.h>

#include "e2e.h"
#include "owmr.h" /* generated from can_protocol/owmr.dbc by cantools */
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

typedef struct {
    uint32_t id;
    uint8_t dlc;
} msg_def_t;

static const msg_def_t k_tx[PROTO_NUM_TX] = {
    {PROTO_ID_WHEEL_FB1, OWMR_WHEEL_FB1_LENGTH},     {PROTO_ID_WHEEL_FB1 + 1, OWMR_WHEEL_FB2_LENGTH},
    {PROTO_ID_WHEEL_FB1 + 2, OWMR_WHEEL_FB3_LENGTH}, {PROTO_ID_WHEEL_FB1 + 3, OWMR_WHEEL_FB4_LENGTH},
    {PROTO_ID_POSE_FB_POS, OWMR_POSE_FB_POS_LENGTH}, {PROTO_ID_POSE_FB_HEAD, OWMR_POSE_FB_HEAD_LENGTH},
    {PROTO_ID_HB_PLANT, OWMR_HB_PLANT_LENGTH},
};

static const msg_def_t k_rx[PROTO_NUM_RX] = {
    {PROTO_ID_WHEEL_CMD1, OWMR_WHEEL_CMD1_LENGTH},     {PROTO_ID_WHEEL_CMD1 + 1, OWMR_WHEEL_CMD2_LENGTH},
    {PROTO_ID_WHEEL_CMD1 + 2, OWMR_WHEEL_CMD3_LENGTH}, {PROTO_ID_WHEEL_CMD1 + 3, OWMR_WHEEL_CMD4_LENGTH},
    {PROTO_ID_POSE_SP_POS, OWMR_POSE_SP_POS_LENGTH},   {PROTO_ID_POSE_SP_HEAD, OWMR_POSE_SP_HEAD_LENGTH},
    {PROTO_ID_VEL_FF, OWMR_VEL_FF_LENGTH},             {PROTO_ID_FW_STATUS, OWMR_FW_STATUS_LENGTH},
    {PROTO_ID_FW_DIAG, OWMR_FW_DIAG_LENGTH},           {PROTO_ID_HB_FW, OWMR_HB_FW_LENGTH},
    {PROTO_ID_EMCY_FW, OWMR_EMCY_FW_LENGTH},         {PROTO_ID_CMD_ACK, OWMR_CMD_ACK_LENGTH},
};

int proto_init(proto_t *p)
{
    memset(p, 0, sizeof(*p));
    p->bus.fw_state = -1;
    p->bus.hb_node_state = -1;
    p->bus.fw_controller = -1;
    p->bus.fw_nmt_state = -1;
    for (int i = 0; i < PROTO_NUM_TX; i++) {
        const int rc = e2e_tx_init(&p->tx[i], PROTO_E2E_DATA_ID(k_tx[i].id), k_tx[i].dlc);
        if (rc != 0) {
            return rc;
        }
    }
    for (int i = 0; i < PROTO_NUM_RX; i++) {
        const e2e_cfg_t cfg = {
            .data_id = PROTO_E2E_DATA_ID(k_rx[i].id),
            .dlc = k_rx[i].dlc,
            .max_delta = E2E_MAX_DELTA_DEFAULT,
            .resync_ms = E2E_RESYNC_MS_DEFAULT,
        };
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
        .speed = (int16_t)to_raw(speed, 0.002, -32767, 32767),
        .encoder = (uint16_t)((uint64_t)encoder & 0xFFFFu),
        .counter = 0,
        .crc = 0,
    };
    memset(f, 0, sizeof(*f));
    f->id = PROTO_ID_WHEEL_FB1 + (uint32_t)wheel;
    f->dlc = OWMR_WHEEL_FB1_LENGTH;
    (void)owmr_wheel_fb1_pack(f->data, &m, sizeof(f->data));
    seal(p, TX_WHEEL_FB1 + wheel, f);
}

void proto_pack_pose_fb(proto_t *p, const double pose[3], uint8_t sample_id, proto_frame_t *pos, proto_frame_t *head)
{
    struct owmr_pose_fb_pos_t mp = {
        .x = to_raw(pose[0], 0.001, -524288, 524287),
        .y = to_raw(pose[1], 0.001, -524288, 524287),
        .sample_id = sample_id,
        .counter = 0,
        .crc = 0,
    };
    memset(pos, 0, sizeof(*pos));
    pos->id = PROTO_ID_POSE_FB_POS;
    pos->dlc = OWMR_POSE_FB_POS_LENGTH;
    (void)owmr_pose_fb_pos_pack(pos->data, &mp, sizeof(pos->data));
    seal(p, TX_POSE_FB_POS, pos);

    struct owmr_pose_fb_head_t mh = {
        .theta = (int16_t)to_raw(plant_wrap_angle(pose[2]), 0.001, -3142, 3142),
        .sample_id = sample_id,
        .counter = 0,
        .crc = 0,
    };
    memset(head, 0, sizeof(*head));
    head->id = PROTO_ID_POSE_FB_HEAD;
    head->dlc = OWMR_POSE_FB_HEAD_LENGTH;
    (void)owmr_pose_fb_head_pack(head->data, &mh, sizeof(head->data));
    seal(p, TX_POSE_FB_HEAD, head);
}

void proto_pack_sync(uint8_t counter, proto_frame_t *f)
{
    const struct owmr_sync_t m = {.counter = counter};
    memset(f, 0, sizeof(*f));
    f->id = PROTO_ID_SYNC;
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
    f->id = PROTO_ID_HB_PLANT;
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
    if (id >= PROTO_ID_WHEEL_CMD1 && id < PROTO_ID_WHEEL_CMD1 + PROTO_NUM_WHEELS) {
        const int w = (int)(id - PROTO_ID_WHEEL_CMD1);
        if (!e2e_check(p, f, RX_WHEEL_CMD1 + w, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_wheel_cmd1_t m;
        (void)owmr_wheel_cmd1_unpack(&m, f->data, f->dlc);
        p->bus.wheel_cmd[w] = m.speed * 0.002;
        p->bus.wheel_cmd_sync[w] = m.sync_counter;
        p->bus.fw_state = (int8_t)m.node_state;
        *wheel = w;
        return PROTO_RX_WHEEL_CMD;
    }
    switch (id) {
    case PROTO_ID_POSE_SP_POS: {
        if (!e2e_check(p, f, RX_POSE_SP_POS, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_pose_sp_pos_t m;
        (void)owmr_pose_sp_pos_unpack(&m, f->data, f->dlc);
        p->sp_pending[0] = m.x * 0.001;
        p->sp_pending[1] = m.y * 0.001;
        p->sp_id_pos = m.setpoint_id;
        p->sp_have_pos = true;
        return latch_setpoint(p);
    }
    case PROTO_ID_POSE_SP_HEAD: {
        if (!e2e_check(p, f, RX_POSE_SP_HEAD, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_pose_sp_head_t m;
        (void)owmr_pose_sp_head_unpack(&m, f->data, f->dlc);
        p->sp_pending[2] = m.theta * 0.001;
        p->sp_id_head = m.setpoint_id;
        p->sp_have_head = true;
        return latch_setpoint(p);
    }
    case PROTO_ID_VEL_FF: {
        if (!e2e_check(p, f, RX_VEL_FF, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_vel_ff_t m;
        (void)owmr_vel_ff_unpack(&m, f->data, f->dlc);
        p->bus.setpoint_vel[0] = m.vx * 0.001;
        p->bus.setpoint_vel[1] = m.vy * 0.001;
        p->bus.setpoint_vel[2] = m.omega * 0.001;
        return PROTO_RX_VEL_FF;
    }
    case PROTO_ID_FW_STATUS: {
        if (!e2e_check(p, f, RX_FW_STATUS, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_fw_status_t m;
        (void)owmr_fw_status_unpack(&m, f->data, f->dlc);
        p->bus.fw_state = (int8_t)m.node_state;
        p->bus.fw_controller = (int8_t)m.controller;
        p->bus.fw_faults = m.faults;
        return PROTO_RX_FW_STATUS;
    }
    case PROTO_ID_FW_DIAG: {
        if (!e2e_check(p, f, RX_FW_DIAG, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_fw_diag_t m;
        (void)owmr_fw_diag_unpack(&m, f->data, f->dlc);
        p->bus.fw_rejected = (int32_t)m.rej_crc + m.rej_repeat + m.rej_jump + m.rej_dlc + m.rej_invalid;
        return PROTO_RX_FW_DIAG;
    }
    case PROTO_ID_HB_FW: {
        if (!e2e_check(p, f, RX_HB_FW, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_hb_fw_t m;
        (void)owmr_hb_fw_unpack(&m, f->data, f->dlc);
        p->bus.fw_nmt_state = (int8_t)m.nmt_state;
        p->bus.hb_node_state = (int8_t)m.node_state;
        return PROTO_RX_HB_FW;
    }
    case PROTO_ID_EMCY_FW: {
        if (!e2e_check(p, f, RX_EMCY_FW, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_emcy_fw_t m;
        (void)owmr_emcy_fw_unpack(&m, f->data, f->dlc);
        p->bus.fw_state = (int8_t)m.node_state;
        p->bus.fw_faults = m.faults;
        return PROTO_RX_EMCY_FW;
    }
    case PROTO_ID_CMD_ACK: {
        if (!e2e_check(p, f, RX_CMD_ACK, now_ms)) {
            return PROTO_RX_REJECTED;
        }
        struct owmr_cmd_ack_t m;
        (void)owmr_cmd_ack_unpack(&m, f->data, f->dlc);
        p->bus.cmd_ack_sync = m.sync_counter;
        p->bus.cmd_ack_finish = m.finish != 0;
        return PROTO_RX_CMD_ACK;
    }
    case PROTO_ID_SYNC: {
        if (f->dlc != OWMR_SYNC_LENGTH) {
            p->bus.rejected_dlc++;
            return PROTO_RX_REJECTED;
        }
        p->bus.sync_counter = f->data[0];
        return PROTO_RX_SYNC;
    }
    default:
        return PROTO_RX_IGNORED;
    }
}

size_t proto_rx_ids(uint32_t *ids, size_t max)
{
    static const uint32_t k_ids[] = {
        PROTO_ID_WHEEL_CMD1,     PROTO_ID_WHEEL_CMD1 + 1, PROTO_ID_WHEEL_CMD1 + 2, PROTO_ID_WHEEL_CMD1 + 3,
        PROTO_ID_POSE_SP_POS,    PROTO_ID_POSE_SP_HEAD,   PROTO_ID_VEL_FF,         PROTO_ID_FW_STATUS,
        PROTO_ID_FW_DIAG,        PROTO_ID_HB_FW,          PROTO_ID_EMCY_FW,        PROTO_ID_SYNC,
        PROTO_ID_CMD_ACK,
    };
    size_t n = sizeof(k_ids) / sizeof(k_ids[0]);
    if (n > max) {
        n = max;
    }
    memcpy(ids, k_ids, n * sizeof(ids[0]));
    return n;
}
