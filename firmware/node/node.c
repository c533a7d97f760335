/* The firmware's CAN node: state machine, watchdogs and frame handling.
 * docs/firmware-node.md describes the behaviour implemented here. */
#include "node.h"

#include <stddef.h>

#include "fw_err.h"
#include "owmr.h"
#include "owmr_protocol.h"

#define TELEM_STATUS_EVERY_MAX 1000u

/* The Sync counter's cycle, 1..240, as unsigned bytes like the counter. */
#define SYNC_MIN ((uint8_t)OWMR_SYNC_COUNTER_RAW_MIN)
#define SYNC_MAX ((uint8_t)OWMR_SYNC_COUNTER_RAW_MAX)

/* The identifiers of node n's frames, by the DBC's rule (build/gen/owmr_protocol.h). */
#define RX_SLOT(msg, node)                                                                         \
    {                                                                                              \
        msg##_ID(node), msg##_DLC, msg##_DATA_ID(node)                                             \
    }
#define RX_FIXED(msg)                                                                              \
    {                                                                                              \
        msg##_ID, msg##_DLC, msg##_DATA_ID                                                         \
    }

/* One slot: identifier, DLC, Data ID. */
typedef struct {
    uint16_t id;
    uint8_t dlc;
    uint16_t data_id;
} slot_desc_t;

static slot_desc_t rx_desc(node_rx_slot_t slot, uint8_t node)
{
    const slot_desc_t d[NODE_RX_COUNT] = {
        [NODE_RX_NMT] = RX_FIXED(OWMR_NMT),
        [NODE_RX_MODE] = RX_SLOT(OWMR_MODE_CMD, node),
        [NODE_RX_CONFIG] = RX_SLOT(OWMR_CONFIG_CMD, node),
        [NODE_RX_SP_POS] = RX_SLOT(OWMR_POSE_SP_POS, node),
        [NODE_RX_SP_HEAD] = RX_SLOT(OWMR_POSE_SP_HEAD, node),
        [NODE_RX_VEL_FF] = RX_SLOT(OWMR_VEL_FF, node),
        [NODE_RX_WHEEL_FB1] = RX_SLOT(OWMR_WHEEL_FB1, node),
        [NODE_RX_WHEEL_FB2] = RX_SLOT(OWMR_WHEEL_FB2, node),
        [NODE_RX_WHEEL_FB3] = RX_SLOT(OWMR_WHEEL_FB3, node),
        [NODE_RX_WHEEL_FB4] = RX_SLOT(OWMR_WHEEL_FB4, node),
        [NODE_RX_POSE_POS] = RX_SLOT(OWMR_POSE_FB_POS, node),
        [NODE_RX_POSE_HEAD] = RX_SLOT(OWMR_POSE_FB_HEAD, node),
        [NODE_RX_HB_CMD] = RX_SLOT(OWMR_HB_CMD, node),
        [NODE_RX_NMT_ALL] = RX_FIXED(OWMR_NMT),
    };
    return d[slot];
}

static slot_desc_t tx_desc(node_tx_slot_t slot, uint8_t node)
{
    const slot_desc_t d[NODE_TX_COUNT] = {
        [NODE_TX_WHEEL1] = RX_SLOT(OWMR_WHEEL_CMD1, node),
        [NODE_TX_WHEEL2] = RX_SLOT(OWMR_WHEEL_CMD2, node),
        [NODE_TX_WHEEL3] = RX_SLOT(OWMR_WHEEL_CMD3, node),
        [NODE_TX_WHEEL4] = RX_SLOT(OWMR_WHEEL_CMD4, node),
        [NODE_TX_STATUS] = RX_SLOT(OWMR_FW_STATUS, node),
        [NODE_TX_DIAG] = RX_SLOT(OWMR_FW_DIAG, node),
        [NODE_TX_TELEM_ERR] = RX_SLOT(OWMR_TELEM_ERR, node),
        [NODE_TX_TELEM_V] = RX_SLOT(OWMR_TELEM_V, node),
        [NODE_TX_TELEM_W] = RX_SLOT(OWMR_TELEM_W, node),
        [NODE_TX_HB] = RX_SLOT(OWMR_HB_FW, node),
        [NODE_TX_EMCY] = RX_SLOT(OWMR_EMCY_FW, node),
    };
    return d[slot];
}

/* ---- arithmetic helpers ------------------------------------------------------- */

static uint32_t sat_inc(uint32_t v)
{
    return v == UINT32_MAX ? v : v + 1u;
}

static uint32_t sat_add(uint32_t v, uint32_t d)
{
    return v > UINT32_MAX - d ? UINT32_MAX : v + d;
}

static uint8_t sat_u8(uint32_t v)
{
    return v > 255u ? 255u : (uint8_t)v;
}

/* a / b rounded half away from zero, b > 0. */
static int64_t div_round(int64_t a, int64_t b)
{
    return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b);
}

static int64_t clamp64(int64_t v, int64_t lo, int64_t hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* A raw signal value of per_unit counts per unit to Q16.16, rounded, saturated. */
static fx_t raw_to_fx(int32_t raw, int64_t per_unit)
{
    return (fx_t)clamp64(div_round((int64_t)raw * 65536, per_unit), INT32_MIN, INT32_MAX);
}

/* Q16.16 to a raw integer of per_unit counts per unit, rounded, saturated to [lo, hi]. */
static int32_t fx_to_raw(fx_t v, int64_t per_unit, int64_t lo, int64_t hi)
{
    return (int32_t)clamp64(div_round((int64_t)v * per_unit, 65536), lo, hi);
}

/* ---- outbox ------------------------------------------------------------------- */

static void out_push(node_t *n, uint16_t id, uint8_t dlc, const uint8_t *data)
{
    if (n->out_len >= NODE_OUTBOX_LEN) {
        n->tx_drops = sat_inc(n->tx_drops);
        n->faults |= NODE_FAULT_TX_DROP;
        n->dropped = true;
        return;
    }
    node_frame_t *f = &n->out[(n->out_head + n->out_len) % NODE_OUTBOX_LEN];
    f->id = id;
    f->dlc = dlc;
    for (uint8_t i = 0; i < 8u; i++) {
        f->data[i] = i < dlc ? data[i] : 0u;
    }
    n->out_len++;
}

/* Protects buf (payload packed) with the slot's E2E sender and queues it. */
static void out_e2e(node_t *n, node_tx_slot_t slot, uint16_t id, uint8_t *buf, int packed)
{
    if (packed != (int)n->tx[slot].dlc) {
        n->faults |= NODE_FAULT_INTERNAL;
        return;
    }
    (void)e2e_tx_protect(&n->tx[slot], buf);
    out_push(n, id, n->tx[slot].dlc, buf);
}

static uint8_t nmt_state_of(node_state_t s)
{
    switch (s) {
    case NODE_BOOT:
        return OWMR_NMT_STATE_BOOT_UP;
    case NODE_OPERATIONAL:
        return OWMR_NMT_STATE_OPERATIONAL;
    case NODE_STOPPED:
    case NODE_ESTOP:
        return OWMR_NMT_STATE_STOPPED;
    case NODE_PRE_OPERATIONAL:
    case NODE_FAULT:
    default:
        return OWMR_NMT_STATE_PRE_OPERATIONAL;
    }
}

static void send_heartbeat(node_t *n, uint32_t now_ms)
{
    struct owmr_hb_fw_t m = {0};
    uint8_t buf[8] = {0};
    m.nmt_state = nmt_state_of(n->state);
    m.node_state = (uint8_t)n->state;
    out_e2e(n, NODE_TX_HB, OWMR_HB_FW_ID(n->cfg.node_id), buf,
            owmr_hb_fw_pack(buf, &m, sizeof buf));
    n->last_hb_ms = now_ms;
}

static void send_emcy(node_t *n, uint16_t code)
{
    struct owmr_emcy_fw_t m = {0};
    uint8_t buf[8] = {0};
    m.error_code = code;
    /* CANopen: communication errors are the 0x8xxx codes. */
    m.error_register =
        code == NODE_EMCY_RESET
            ? 0u
            : (uint8_t)(OWMR_ERROR_REGISTER_BIT_GENERIC |
                        ((code & 0xF000u) == 0x8000u ? OWMR_ERROR_REGISTER_BIT_COMMUNICATION : 0u));
    m.faults = n->faults;
    m.node_state = (uint8_t)n->state;
    out_e2e(n, NODE_TX_EMCY, OWMR_EMCY_FW_ID(n->cfg.node_id), buf,
            owmr_emcy_fw_pack(buf, &m, sizeof buf));
}

static void send_status(node_t *n)
{
    struct owmr_fw_status_t m = {0};
    uint8_t buf[8] = {0};
    m.node_state = (uint8_t)n->state;
    m.controller = (uint8_t)n->motion.ctrl;
    m.enabled = n->enabled ? 1u : 0u;
    m.setpoint_valid = n->sp_valid ? 1u : 0u;
    m.faults = n->faults;
    m.overruns = (uint16_t)(n->overruns > 0xFFFFu ? 0xFFFFu : n->overruns);
    m.tx_drops = sat_u8(n->tx_drops);
    m.version_minor = NODE_VERSION_MINOR;
    m.version_major = NODE_VERSION_MAJOR;
    m.stopping = n->stopping ? 1u : 0u;
    m.lockstep = n->cfg.lockstep ? 1u : 0u;
    out_e2e(n, NODE_TX_STATUS, OWMR_FW_STATUS_ID(n->cfg.node_id), buf,
            owmr_fw_status_pack(buf, &m, sizeof buf));
}

static void send_diag(node_t *n, uint32_t now_ms)
{
    struct owmr_fw_diag_t m = {0};
    uint8_t buf[8] = {0};
    m.rej_crc = sat_u8(n->rej[NODE_REJ_CRC]);
    m.rej_repeat = sat_u8(n->rej[NODE_REJ_REPEAT]);
    m.rej_jump = sat_u8(n->rej[NODE_REJ_JUMP]);
    m.rej_dlc = sat_u8(n->rej[NODE_REJ_DLC]);
    m.rej_invalid = sat_u8(n->rej[NODE_REJ_INVALID]);
    m.can_errors = sat_u8(n->can_errors);
    out_e2e(n, NODE_TX_DIAG, OWMR_FW_DIAG_ID(n->cfg.node_id), buf,
            owmr_fw_diag_pack(buf, &m, sizeof buf));
    n->last_diag_ms = now_ms;
}

static void send_telemetry(node_t *n)
{
    uint8_t buf[8] = {0};
    struct owmr_telem_err_t e = {0};
    e.dist = (uint32_t)fx_to_raw(n->tm.dist_err, OWMR_TELEM_ERR_DIST_PER_UNIT,
                                 OWMR_TELEM_ERR_DIST_RAW_MIN, OWMR_TELEM_ERR_DIST_RAW_MAX);
    e.heading = (int16_t)fx_to_raw(n->tm.heading_err, OWMR_TELEM_ERR_HEADING_PER_UNIT,
                                   OWMR_TELEM_ERR_HEADING_RAW_MIN, OWMR_TELEM_ERR_HEADING_RAW_MAX);
    e.sync_counter = n->sync_counter;
    out_e2e(n, NODE_TX_TELEM_ERR, OWMR_TELEM_ERR_ID(n->cfg.node_id), buf,
            owmr_telem_err_pack(buf, &e, sizeof buf));
    for (int ch = 0; ch < (int)MOTION_CH_COUNT; ch++) {
        struct owmr_telem_v_t t = {0};
        uint8_t b[8] = {0};
        t.si = (uint16_t)fx_to_raw(n->tm.si[ch], OWMR_TELEM_V_SI_PER_UNIT, OWMR_TELEM_V_SI_RAW_MIN,
                                   OWMR_TELEM_V_SI_RAW_MAX);
        t.reward = (int16_t)fx_to_raw(n->tm.rew[ch], OWMR_TELEM_V_REWARD_PER_UNIT,
                                      OWMR_TELEM_V_REWARD_RAW_MIN, OWMR_TELEM_V_REWARD_RAW_MAX);
        t.mo = (int16_t)fx_to_raw(n->tm.mo[ch], OWMR_TELEM_V_MO_PER_UNIT, OWMR_TELEM_V_MO_RAW_MIN,
                                  OWMR_TELEM_V_MO_RAW_MAX);
        /* TelemV and TelemW share one layout. */
        int packed = owmr_telem_v_pack(b, &t, sizeof b);
        if (ch == (int)MOTION_CH_TRANS) {
            out_e2e(n, NODE_TX_TELEM_V, OWMR_TELEM_V_ID(n->cfg.node_id), b, packed);
        } else {
            out_e2e(n, NODE_TX_TELEM_W, OWMR_TELEM_W_ID(n->cfg.node_id), b, packed);
        }
    }
}

static void send_wheels(node_t *n)
{
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        struct owmr_wheel_cmd1_t m = {0};
        uint8_t buf[8] = {0};
        m.speed = (int16_t)fx_to_raw(n->wheels[i], OWMR_WHEEL_CMD1_SPEED_PER_UNIT,
                                     OWMR_WHEEL_CMD1_SPEED_RAW_MIN, OWMR_WHEEL_CMD1_SPEED_RAW_MAX);
        m.sync_counter = n->sync_counter;
        m.node_state = (uint8_t)n->state;
        /* The four channels share one layout. */
        const int slot = (int)NODE_TX_WHEEL1 + i;
        out_e2e(n, (node_tx_slot_t)slot, n->tx_id[slot], buf,
                owmr_wheel_cmd1_pack(buf, &m, sizeof buf));
    }
}

/* ---- state machine ------------------------------------------------------------ */

static void zero_wheels(node_t *n)
{
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        n->wheels[i] = 0;
    }
}

static void discard_setpoint(node_t *n)
{
    n->sp_valid = false;
    n->ff = (motion_twist_t){0};
    n->sp_latch.have_pos = false;
    n->sp_latch.have_head = false;
}

/* Every state change: setpoint, pending halves and feed-forward go, and the
 * Sync window restarts (the next Sync is taken whatever its counter). */
static void state_changed(node_t *n)
{
    discard_setpoint(n);
    n->sync_any = true;
}

static void enter_operational(node_t *n)
{
    n->state = NODE_OPERATIONAL;
    state_changed(n);
    n->pose_valid = false;
    n->wheel_seen = 0u;
    n->pose_age = 0u;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        n->wheel_age[i] = 0u;
    }
    n->fb_latch.have_pos = false;
    n->fb_latch.have_head = false;
}

static void set_state(node_t *n, node_state_t s)
{
    if (s == n->state) {
        return;
    }
    if (s == NODE_OPERATIONAL) {
        enter_operational(n);
    } else {
        n->state = s;
        state_changed(n);
    }
}

static void enter_estop(node_t *n)
{
    if (n->state != NODE_ESTOP) {
        n->state = NODE_ESTOP;
        n->faults |= NODE_FAULT_ESTOP;
        state_changed(n);
        n->stopping = false;
        zero_wheels(n);
        send_emcy(n, NODE_EMCY_ESTOP);
        /* Real time: the zeros go out at once; lockstep: in the step of the next Sync. */
        if (!n->cfg.lockstep) {
            send_wheels(n);
        }
    }
}

static void enter_fault(node_t *n, uint8_t bits, uint16_t code)
{
    n->faults |= bits;
    if (n->state == NODE_FAULT || n->state == NODE_ESTOP) {
        return;
    }
    n->state = NODE_FAULT;
    state_changed(n);
    n->stopping = false;
    zero_wheels(n);
    send_emcy(n, code);
}

static void clear_latch(node_t *n)
{
    if (n->state != NODE_FAULT && n->state != NODE_ESTOP) {
        return;
    }
    n->faults &= (uint8_t) ~(NODE_FAULT_ESTOP | NODE_FAULT_POSE_TIMEOUT | NODE_FAULT_WHEEL_TIMEOUT |
                             NODE_FAULT_CMD_TIMEOUT | NODE_FAULT_CAN_ERROR | NODE_FAULT_OVERRUN |
                             NODE_FAULT_TX_DROP);
    /* Always PRE-OPERATIONAL: driving again needs an NMT start and a new setpoint. */
    n->state = NODE_PRE_OPERATIONAL;
    state_changed(n);
    n->stopping = false;
    motion_reset(&n->motion);
    n->driving = false;
    send_emcy(n, NODE_EMCY_RESET);
}

static void reset_comm(node_t *n, uint32_t now_ms)
{
    for (int i = 0; i < (int)NODE_RX_COUNT; i++) {
        e2e_rx_resync(&n->rx[i]);
    }
    node_state_t s = n->state;
    n->state = NODE_BOOT;
    send_heartbeat(n, now_ms);
    if (s == NODE_FAULT || s == NODE_ESTOP) {
        n->state = s; /* communication reset does not clear a latched fault */
        state_changed(n);
    } else if (n->cfg.autostart) {
        enter_operational(n);
    } else {
        n->state = NODE_PRE_OPERATIONAL;
        state_changed(n);
    }
}

/* ---- configuration ---------------------------------------------------------------- */

void node_default_config(node_config_t *c)
{
    if (c == NULL) {
        return;
    }
    c->node_id = OWMR_NODE_ID_FW;
    c->lockstep = false;
    c->autostart = false;
    c->rate_hz = 100u;
    c->cmd_timeout_ms = 500u;
    c->fb_timeout_steps = 20u;
    c->heartbeat_ms = OWMR_HB_FW_CYCLE_MS;
    c->diag_ms = OWMR_FW_DIAG_CYCLE_MS;
    c->e2e_resync_ms = OWMR_E2E_RESYNC_MS;
    c->status_every = 1u;
    c->telemetry_every = 1u;
    c->stop_decel = FX(40.0);
    motion_default_params(&c->motion);
}

/* The documented range of ConfigCmd parameter id (node.h). @return false for an unknown id. */
static bool param_range(uint8_t id, fx_t *lo, fx_t *hi)
{
    switch (id) {
    case NODE_PARAM_PID_TRANS_KP:
    case NODE_PARAM_PID_TRANS_KI:
    case NODE_PARAM_PID_TRANS_KD:
    case NODE_PARAM_PID_ROT_KP:
    case NODE_PARAM_PID_ROT_KI:
    case NODE_PARAM_PID_ROT_KD:
        *lo = NODE_CFG_GAIN_MIN;
        *hi = NODE_CFG_GAIN_MAX;
        return true;
    case NODE_PARAM_BLS_TRANS_ALPHA:
    case NODE_PARAM_BLS_ROT_ALPHA:
        *lo = NODE_CFG_BLS_ALPHA_MIN;
        *hi = NODE_CFG_BLS_ALPHA_MAX;
        return true;
    case NODE_PARAM_BLS_TRANS_BETA:
    case NODE_PARAM_BLS_ROT_BETA:
        *lo = NODE_CFG_BLS_BETA_MIN;
        *hi = NODE_CFG_BLS_BETA_MAX;
        return true;
    case NODE_PARAM_BLS_TRANS_OUT_GAIN:
    case NODE_PARAM_BLS_ROT_OUT_GAIN:
        *lo = NODE_CFG_BLS_OUT_GAIN_MIN;
        *hi = NODE_CFG_BLS_OUT_GAIN_MAX;
        return true;
    case NODE_PARAM_BLS_TRANS_ERR_NORM:
    case NODE_PARAM_BLS_ROT_ERR_NORM:
        *lo = NODE_CFG_BLS_ERR_NORM_MIN;
        *hi = NODE_CFG_BLS_ERR_NORM_MAX;
        return true;
    case NODE_PARAM_V_MAX:
        *lo = NODE_CFG_V_MAX_MIN;
        *hi = NODE_CFG_V_MAX_MAX;
        return true;
    case NODE_PARAM_W_MAX:
        *lo = NODE_CFG_W_MAX_MIN;
        *hi = NODE_CFG_W_MAX_MAX;
        return true;
    case NODE_PARAM_A_MAX:
        *lo = NODE_CFG_A_MAX_MIN;
        *hi = NODE_CFG_A_MAX_MAX;
        return true;
    case NODE_PARAM_ALPHA_MAX:
        *lo = NODE_CFG_ALPHA_MAX_MIN;
        *hi = NODE_CFG_ALPHA_MAX_MAX;
        return true;
    case NODE_PARAM_WHEEL_MAX:
        *lo = NODE_CFG_WHEEL_MAX_MIN;
        *hi = NODE_CFG_WHEEL_MAX_MAX;
        return true;
    default:
        return false;
    }
}

static fx_t *param_ref(motion_params_t *p, uint8_t id)
{
    switch (id) {
    case NODE_PARAM_PID_TRANS_KP:
        return &p->pid[MOTION_CH_TRANS].kp;
    case NODE_PARAM_PID_TRANS_KI:
        return &p->pid[MOTION_CH_TRANS].ki;
    case NODE_PARAM_PID_TRANS_KD:
        return &p->pid[MOTION_CH_TRANS].kd;
    case NODE_PARAM_PID_ROT_KP:
        return &p->pid[MOTION_CH_ROT].kp;
    case NODE_PARAM_PID_ROT_KI:
        return &p->pid[MOTION_CH_ROT].ki;
    case NODE_PARAM_PID_ROT_KD:
        return &p->pid[MOTION_CH_ROT].kd;
    case NODE_PARAM_BLS_TRANS_ALPHA:
        return &p->bls[MOTION_CH_TRANS].alpha;
    case NODE_PARAM_BLS_TRANS_BETA:
        return &p->bls[MOTION_CH_TRANS].beta;
    case NODE_PARAM_BLS_TRANS_OUT_GAIN:
        return &p->bls[MOTION_CH_TRANS].out_gain;
    case NODE_PARAM_BLS_TRANS_ERR_NORM:
        return &p->bls[MOTION_CH_TRANS].err_norm;
    case NODE_PARAM_BLS_ROT_ALPHA:
        return &p->bls[MOTION_CH_ROT].alpha;
    case NODE_PARAM_BLS_ROT_BETA:
        return &p->bls[MOTION_CH_ROT].beta;
    case NODE_PARAM_BLS_ROT_OUT_GAIN:
        return &p->bls[MOTION_CH_ROT].out_gain;
    case NODE_PARAM_BLS_ROT_ERR_NORM:
        return &p->bls[MOTION_CH_ROT].err_norm;
    case NODE_PARAM_V_MAX:
        return &p->v_max;
    case NODE_PARAM_W_MAX:
        return &p->w_max;
    case NODE_PARAM_A_MAX:
        return &p->a_max;
    case NODE_PARAM_ALPHA_MAX:
        return &p->alpha_max;
    case NODE_PARAM_WHEEL_MAX:
        return &p->wheel_max;
    default:
        return NULL;
    }
}

void node_default_options(node_options_t *o)
{
    if (o == NULL) {
        return;
    }
    *o = (node_options_t){
        .node_id = OWMR_NODE_ID_FW,
        .lockstep = false,
        .rate_hz = 100u,
        .controller = MOTION_CTRL_BLS,
        .autostart = false,
        .cmd_timeout_ms = 500u,
        .fb_timeout_ms = 200u,
        .heartbeat_ms = OWMR_HB_FW_CYCLE_MS,
        .e2e_resync_ms = OWMR_E2E_RESYNC_MS,
        .stop_decel = FX(40.0),
        .telemetry_every = -1,
        .status_every = -1,
    };
}

static bool options_valid(const node_options_t *o)
{
    return o->node_id >= OWMR_NODE_ID_MIN && o->node_id <= OWMR_NODE_ID_MAX && o->rate_hz >= 1u &&
           o->rate_hz <= 1000u &&
           (o->controller == MOTION_CTRL_BLS || o->controller == MOTION_CTRL_PID) &&
           o->cmd_timeout_ms >= 1u && o->cmd_timeout_ms <= NODE_OPT_TIMEOUT_MAX_MS &&
           o->fb_timeout_ms >= 1u && o->fb_timeout_ms <= NODE_OPT_TIMEOUT_MAX_MS &&
           o->heartbeat_ms >= 1u && o->heartbeat_ms <= NODE_OPT_HEARTBEAT_MAX_MS &&
           o->e2e_resync_ms <= NODE_OPT_TIMEOUT_MAX_MS && o->stop_decel > 0 &&
           o->stop_decel <= NODE_OPT_STOP_DECEL_MAX && o->telemetry_every >= -1 &&
           o->telemetry_every <= NODE_OPT_EVERY_MAX &&
           (o->status_every == -1 ||
            (o->status_every >= 1 && o->status_every <= NODE_OPT_EVERY_MAX));
}

int node_config_from_options(node_config_t *c, const node_options_t *o)
{
    if (c == NULL || o == NULL) {
        return FW_EFAULT;
    }
    if (!options_valid(o)) {
        return FW_EINVAL;
    }
    node_default_config(c);
    c->node_id = o->node_id;
    c->lockstep = o->lockstep;
    c->rate_hz = o->rate_hz;
    c->motion.ctrl = o->controller;
    c->autostart = o->autostart;
    c->cmd_timeout_ms = o->cmd_timeout_ms;
    c->heartbeat_ms = o->heartbeat_ms;
    c->e2e_resync_ms = o->e2e_resync_ms;
    c->stop_decel = o->stop_decel;
    /* T_fb in control periods, rounded up. */
    const uint64_t steps = ((uint64_t)o->fb_timeout_ms * o->rate_hz + 999u) / 1000u;
    c->fb_timeout_steps = (uint16_t)(steps > 65535u ? 65535u : steps);
    const uint16_t per_100hz = (uint16_t)(o->rate_hz > 100u ? o->rate_hz / 100u : 1u);
    c->status_every = o->status_every > 0 ? (uint16_t)o->status_every : per_100hz;
    c->telemetry_every = o->telemetry_every >= 0 ? (uint16_t)o->telemetry_every : per_100hz;
    return FW_OK;
}

int node_init(node_t *n, const node_config_t *c, uint32_t now_ms)
{
    if (n == NULL || c == NULL) {
        return FW_EFAULT;
    }
    if (c->node_id < OWMR_NODE_ID_MIN || c->node_id > OWMR_NODE_ID_MAX || c->rate_hz < 1u ||
        c->rate_hz > 1000u || c->cmd_timeout_ms < 1u || c->fb_timeout_steps < 1u ||
        c->heartbeat_ms < 1u || c->diag_ms < 1u || c->status_every < 1u ||
        c->status_every > TELEM_STATUS_EVERY_MAX || c->telemetry_every > TELEM_STATUS_EVERY_MAX ||
        c->stop_decel <= 0) {
        return FW_EINVAL;
    }
    *n = (node_t){0};
    n->cfg = *c;
    if (n->cfg.lockstep) {
        n->cfg.status_every = 1u;
    }
    n->cfg.motion.dt = (fx_t)div_round(65536, (int64_t)c->rate_hz);
    n->cmd_timeout_steps = (uint32_t)(((uint64_t)c->cmd_timeout_ms * c->rate_hz + 999u) / 1000u);
    int rc = motion_init(&n->motion, &n->cfg.motion);
    if (rc != FW_OK) {
        return rc;
    }
    for (int i = 0; i < (int)NODE_RX_COUNT; i++) {
        const slot_desc_t d = rx_desc((node_rx_slot_t)i, c->node_id);
        const e2e_cfg_t ec = {.data_id = d.data_id,
                              .dlc = d.dlc,
                              .max_delta = OWMR_E2E_MAX_DELTA,
                              .resync_ms = c->e2e_resync_ms};
        n->rx_id[i] = d.id;
        rc = e2e_rx_init(&n->rx[i], &ec);
        if (rc != FW_OK) {
            return rc;
        }
    }
    for (int i = 0; i < (int)NODE_TX_COUNT; i++) {
        const slot_desc_t d = tx_desc((node_tx_slot_t)i, c->node_id);
        n->tx_id[i] = d.id;
        rc = e2e_tx_init(&n->tx[i], d.data_id, d.dlc);
        if (rc != FW_OK) {
            return rc;
        }
    }
    n->enabled = true;
    n->state = NODE_BOOT;
    n->sync_any = true;
    send_heartbeat(n, now_ms); /* boot-up: nmt_state 0 */
    n->last_diag_ms = now_ms;
    if (c->autostart) {
        enter_operational(n);
    } else {
        n->state = NODE_PRE_OPERATIONAL;
    }
    return FW_OK;
}

/* ---- receive ------------------------------------------------------------------------ */

/* The E2E check let the frame through (OK, OK_LOST, OK_INITIAL). */
static bool accepted(e2e_status_t st)
{
    return (int)st >= 0;
}

static void reject(node_t *n, node_rej_t why)
{
    n->rej[why] = sat_inc(n->rej[why]);
}

/* E2E check of one slot; counts a rejection. Returns the status. */
static e2e_status_t check(node_t *n, node_rx_slot_t slot, const uint8_t *data, uint8_t dlc,
                          uint32_t now_ms)
{
    e2e_rx_t *rx = &n->rx[slot];
    uint32_t lost_before = rx->n_lost;
    e2e_status_t st = e2e_rx_check(rx, data, dlc, now_ms);
    switch (st) {
    case E2E_ERR_DLC:
        reject(n, NODE_REJ_DLC);
        break;
    case E2E_ERR_CRC:
        reject(n, NODE_REJ_CRC);
        break;
    case E2E_ERR_REPEATED:
        reject(n, NODE_REJ_REPEAT);
        break;
    case E2E_ERR_JUMP:
        reject(n, NODE_REJ_JUMP);
        break;
    case E2E_OK_LOST:
        n->lost_frames = sat_add(n->lost_frames, rx->n_lost - lost_before);
        break;
    case E2E_OK:
    case E2E_OK_INITIAL:
    default:
        break;
    }
    return st;
}

static void latch_setpoint(node_t *n, uint32_t now_ms)
{
    node_latch_t *l = &n->sp_latch;
    if (!(l->have_pos && l->have_head && l->pos_id == l->head_id)) {
        return;
    }
    const bool first = !n->sp_valid;
    l->have_pos = false;
    l->have_head = false;
    n->sp.x = l->x;
    n->sp.y = l->y;
    n->sp.theta = l->theta;
    n->sp_valid = true;
    n->last_cmd_ms = now_ms;
    n->last_cmd_step = n->steps;
    if (n->stopping) {
        n->stopping = false;
        n->faults &= (uint8_t)~NODE_FAULT_CMD_TIMEOUT;
    }
    if (first) {
        /* The first setpoint is confirmed at once: a lockstep plant sends its first Sync
         * only on this FwStatus, so the setpoint is in force from step 0 however the bus
         * orders the frames of different senders (docs/can-protocol.md). */
        send_status(n);
    }
}

static void latch_pose(node_t *n)
{
    node_latch_t *l = &n->fb_latch;
    if (!(l->have_pos && l->have_head && l->pos_id == l->head_id)) {
        return;
    }
    l->have_pos = false;
    l->have_head = false;
    n->pose.x = l->x;
    n->pose.y = l->y;
    n->pose.theta = l->theta;
    n->pose_valid = true;
    n->pose_age = 0u;
}

static void handle_nmt(node_t *n, const uint8_t *data, uint32_t now_ms)
{
    struct owmr_nmt_t m;
    if (owmr_nmt_unpack(&m, data, OWMR_NMT_LENGTH) != 0) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    if (m.node_id != 0u && m.node_id != n->cfg.node_id) {
        return; /* addressed to another node */
    }
    bool latched = n->state == NODE_FAULT || n->state == NODE_ESTOP;
    switch (m.command) {
    case OWMR_NMT_COMMAND_START:
        if (latched) {
            reject(n, NODE_REJ_INVALID);
        } else {
            set_state(n, NODE_OPERATIONAL);
        }
        break;
    case OWMR_NMT_COMMAND_STOP:
        if (latched) {
            reject(n, NODE_REJ_INVALID);
        } else {
            set_state(n, NODE_STOPPED);
        }
        break;
    case OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL:
        if (latched) {
            reject(n, NODE_REJ_INVALID);
        } else {
            set_state(n, NODE_PRE_OPERATIONAL);
        }
        break;
    case OWMR_NMT_COMMAND_RESET_NODE: {
        /* The application restarts: counters and the setpoint go. A latched
         * FAULT/E-STOP stays (with its fault bits): only a ModeCmd reset clears it. */
        node_config_t cfg = n->cfg;
        const node_state_t was = n->state;
        const uint8_t faults = n->faults;
        if (node_init(n, &cfg, now_ms) != FW_OK) {
            n->faults |= NODE_FAULT_INTERNAL;
        }
        if (latched) {
            n->state = was;
            n->faults |= faults;
        }
        break;
    }
    case OWMR_NMT_COMMAND_RESET_COMMUNICATION:
        reset_comm(n, now_ms);
        break;
    default:
        reject(n, NODE_REJ_INVALID);
        break;
    }
}

static void handle_mode(node_t *n, const uint8_t *data, e2e_status_t st)
{
    struct owmr_mode_cmd_t m;
    if (owmr_mode_cmd_unpack(&m, data, OWMR_MODE_CMD_LENGTH) != 0) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    if (m.estop != 0u) {
        /* Fail-safe: honoured with a valid DLC and CRC even if the counter was rejected. */
        enter_estop(n);
        return;
    }
    if (!accepted(st)) {
        return;
    }
    if (!owmr_mode_cmd_controller_is_in_range(m.controller)) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    if ((motion_ctrl_t)m.controller != n->motion.ctrl) {
        (void)motion_set_controller(&n->motion, (motion_ctrl_t)m.controller);
        n->cfg.motion.ctrl = (motion_ctrl_t)m.controller;
    }
    n->enabled = m.enable != 0u;
    if (m.reset != 0u) {
        /* Sticky report bits clear in any state; a latched FAULT/E-STOP is left. */
        n->faults &= (uint8_t) ~(NODE_FAULT_CAN_ERROR | NODE_FAULT_OVERRUN | NODE_FAULT_TX_DROP);
        clear_latch(n);
    }
}

/* No wheel commanded and no controlled stop under way. */
static bool wheels_at_rest(const node_t *n)
{
    bool rest = !n->stopping;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        rest = rest && n->wheels[i] == 0;
    }
    return rest;
}

static void handle_config(node_t *n, const uint8_t *data)
{
    struct owmr_config_cmd_t m;
    if (owmr_config_cmd_unpack(&m, data, OWMR_CONFIG_CMD_LENGTH) != 0) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    /* Parameters change only while the node cannot drive and its wheels are at rest: the
     * ramp to zero after a stop runs on the old limits, and a lowered wheel_max must not
     * find wheels still turning faster than it allows. */
    if ((n->state != NODE_PRE_OPERATIONAL && n->state != NODE_STOPPED) || !wheels_at_rest(n)) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    motion_params_t p;
    p = n->cfg.motion;
    fx_t *ref = param_ref(&p, m.param);
    fx_t lo = 0;
    fx_t hi = 0;
    if (ref == NULL || !param_range(m.param, &lo, &hi) || (fx_t)m.value < lo ||
        (fx_t)m.value > hi) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    *ref = (fx_t)m.value;
    p.ctrl = n->motion.ctrl;
    motion_t trial;
    if (motion_init(&trial, &p) != FW_OK) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    /* Accepted: the controllers restart with the new parameters; the previous
     * command and pose carry over, so the rate limits continue from them. */
    trial.prev_cmd = n->motion.prev_cmd;
    trial.prev_pose = n->motion.prev_pose;
    trial.have_prev = n->motion.have_prev;
    n->cfg.motion = p;
    n->motion = trial;
}

/* The clock of the pending halves: control periods in lockstep, ms in real time. */
static uint32_t half_clock(const node_t *n, uint32_t now_ms)
{
    return n->cfg.lockstep ? n->steps : now_ms;
}

/* A half that arrived at `at` may still pair: at most one control period old
 * (lockstep: one Sync; real time: ceil(1000 / rate_hz) ms). Wrap-aware. */
static bool half_fresh(const node_t *n, uint32_t at, uint32_t now)
{
    const uint32_t period =
        n->cfg.lockstep ? 1u : (1000u + (uint32_t)n->cfg.rate_hz - 1u) / n->cfg.rate_hz;
    return (uint32_t)(now - at) <= period;
}

/* Stores one half in l, dropping the other half if it is too old to pair.
 * @return false if it was refused (counted). */
static bool handle_pose_half(node_t *n, node_latch_t *l, bool pos, const uint8_t *data,
                             bool setpoint, uint32_t now_ms)
{
    const uint32_t now = half_clock(n, now_ms);
    if (pos) {
        struct owmr_pose_sp_pos_t m; /* PoseSpPos and PoseFbPos share one layout. */
        if (owmr_pose_sp_pos_unpack(&m, data, OWMR_POSE_SP_POS_LENGTH) != 0 ||
            (setpoint &&
             !(owmr_pose_sp_pos_x_is_in_range(m.x) && owmr_pose_sp_pos_y_is_in_range(m.y)))) {
            reject(n, NODE_REJ_INVALID);
            return false;
        }
        if (l->have_head && !half_fresh(n, l->head_at, now)) {
            l->have_head = false;
        }
        l->have_pos = true;
        l->pos_at = now;
        l->pos_id = m.setpoint_id;
        l->x = raw_to_fx(m.x, OWMR_POSE_SP_POS_X_PER_UNIT);
        l->y = raw_to_fx(m.y, OWMR_POSE_SP_POS_Y_PER_UNIT);
    } else {
        struct owmr_pose_sp_head_t m; /* PoseSpHead and PoseFbHead share one layout. */
        if (owmr_pose_sp_head_unpack(&m, data, OWMR_POSE_SP_HEAD_LENGTH) != 0 ||
            !owmr_pose_sp_head_theta_is_in_range(m.theta)) {
            reject(n, NODE_REJ_INVALID);
            return false;
        }
        if (l->have_pos && !half_fresh(n, l->pos_at, now)) {
            l->have_pos = false;
        }
        l->have_head = true;
        l->head_at = now;
        l->head_id = m.setpoint_id;
        l->theta = raw_to_fx(m.theta, OWMR_POSE_SP_HEAD_THETA_PER_UNIT);
    }
    return true;
}

static void handle_vel_ff(node_t *n, const uint8_t *data)
{
    struct owmr_vel_ff_t m;
    if (n->state != NODE_OPERATIONAL || owmr_vel_ff_unpack(&m, data, OWMR_VEL_FF_LENGTH) != 0 ||
        !owmr_vel_ff_vx_is_in_range(m.vx) || !owmr_vel_ff_vy_is_in_range(m.vy) ||
        !owmr_vel_ff_omega_is_in_range(m.omega)) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    n->ff.vx = raw_to_fx(m.vx, OWMR_VEL_FF_VX_PER_UNIT);
    n->ff.vy = raw_to_fx(m.vy, OWMR_VEL_FF_VY_PER_UNIT);
    n->ff.wz = raw_to_fx(m.omega, OWMR_VEL_FF_OMEGA_PER_UNIT);
}

static void handle_wheel_fb(node_t *n, int i, const uint8_t *data)
{
    struct owmr_wheel_fb1_t m; /* The four channels share one layout. */
    if (owmr_wheel_fb1_unpack(&m, data, OWMR_WHEEL_FB1_LENGTH) != 0 ||
        !owmr_wheel_fb1_speed_is_in_range(m.speed)) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    n->wheel_fb[i] = raw_to_fx(m.speed, OWMR_WHEEL_FB1_SPEED_PER_UNIT);
    n->encoder[i] = m.encoder;
    n->wheel_seen |= (uint8_t)(1u << (uint32_t)i);
    n->wheel_age[i] = 0u;
}

static void step(node_t *n);

/* T_cmd watches the commander while a setpoint is latched in OPERATIONAL. */
static bool cmd_watch_armed(const node_t *n)
{
    return n->state == NODE_OPERATIONAL && n->sp_valid && !n->stopping;
}

/* T_cmd expired: controlled stop, setpoint discarded, EMCY. */
static void cmd_timeout(node_t *n)
{
    n->stopping = true;
    n->faults |= NODE_FAULT_CMD_TIMEOUT;
    discard_setpoint(n);
    send_emcy(n, NODE_EMCY_HEARTBEAT);
}

static void handle_sync(node_t *n, uint8_t dlc, const uint8_t *data)
{
    if (dlc != OWMR_SYNC_LENGTH) {
        reject(n, NODE_REJ_DLC);
        return;
    }
    if (data[0] < SYNC_MIN || data[0] > SYNC_MAX) {
        reject(n, NODE_REJ_INVALID);
        return;
    }
    if (!n->cfg.lockstep) {
        return; /* real-time mode: this node is the Sync producer; a foreign Sync is ignored */
    }
    /* How far ahead of the last accepted Sync, in the counter's cycle 1..240. */
    const uint32_t cycle = (uint32_t)SYNC_MAX - SYNC_MIN + 1u;
    const uint32_t ahead = (data[0] + cycle - n->sync_counter) % cycle;
    if (!n->sync_any && (ahead == 0u || ahead > NODE_SYNC_AHEAD_MAX)) {
        reject(n, NODE_REJ_REPEAT); /* a duplicate or stale Sync runs no step */
        return;
    }
    if (!n->sync_any && ahead > 1u) {
        n->lost_frames = sat_add(n->lost_frames, ahead - 1u);
    }
    n->sync_any = false;
    n->sync_counter = data[0];
    step(n);
}

static int slot_of(const node_t *n, uint16_t id)
{
    for (int i = 0; i < (int)NODE_RX_COUNT; i++) {
        if (n->rx_id[i] == id) {
            return i;
        }
    }
    return -1;
}

/* The receiver of an NMT frame. Every robot's commander sends on 0x000 with its own
 * counter, so the frames of one identifier interleave several sequences: a frame with a
 * valid CRC addressed to another node is ignored (-1) before its counter is looked at,
 * a broadcast (node id 0) goes to its own receiver, and this node's receiver sees only
 * its commander's sequence. A frame with a bad DLC or CRC is checked (and counted) on
 * the addressed receiver, whose window a rejected frame does not move. */
static int nmt_slot(const node_t *n, const uint8_t *data, uint8_t dlc)
{
    struct owmr_nmt_t m;
    if (dlc != OWMR_NMT_LENGTH ||
        data[dlc - 1u] != e2e_frame_crc(n->rx[NODE_RX_NMT].cfg.data_id, data, dlc) ||
        owmr_nmt_unpack(&m, data, OWMR_NMT_LENGTH) != 0) {
        return (int)NODE_RX_NMT;
    }
    if (m.node_id == 0u) {
        return (int)NODE_RX_NMT_ALL;
    }
    return m.node_id == n->cfg.node_id ? (int)NODE_RX_NMT : -1;
}

void node_rx(node_t *n, uint16_t id, uint8_t dlc, const uint8_t *data, uint32_t now_ms)
{
    if (n == NULL) {
        return;
    }
    if ((data == NULL && dlc != 0u) || dlc > 8u) {
        reject(n, NODE_REJ_DLC);
        return;
    }
    if (id == OWMR_SYNC_ID) {
        handle_sync(n, dlc, data);
        return;
    }
    int slot = slot_of(n, id);
    if (slot == (int)NODE_RX_NMT) {
        slot = nmt_slot(n, data, dlc);
    }
    if (slot < 0) {
        return;
    }
    e2e_status_t st = check(n, (node_rx_slot_t)slot, data, dlc, now_ms);
    if (slot == (int)NODE_RX_MODE &&
        (accepted(st) || st == E2E_ERR_REPEATED || st == E2E_ERR_JUMP)) {
        handle_mode(n, data, st);
        return;
    }
    if (!accepted(st)) {
        return;
    }
    switch ((node_rx_slot_t)slot) {
    case NODE_RX_NMT:
    case NODE_RX_NMT_ALL:
        handle_nmt(n, data, now_ms);
        break;
    case NODE_RX_CONFIG:
        handle_config(n, data);
        break;
    case NODE_RX_SP_POS:
    case NODE_RX_SP_HEAD:
        /* Setpoints only in OPERATIONAL; a refused half changes nothing, T_cmd included.
         * Only a latched setpoint refreshes T_cmd (latch_setpoint). */
        if (n->state != NODE_OPERATIONAL) {
            reject(n, NODE_REJ_INVALID);
        } else {
            if (handle_pose_half(n, &n->sp_latch, slot == (int)NODE_RX_SP_POS, data, true,
                                 now_ms)) {
                latch_setpoint(n, now_ms);
            }
        }
        break;
    case NODE_RX_VEL_FF:
        handle_vel_ff(n, data);
        break;
    case NODE_RX_WHEEL_FB1:
    case NODE_RX_WHEEL_FB2:
    case NODE_RX_WHEEL_FB3:
    case NODE_RX_WHEEL_FB4:
        handle_wheel_fb(n, slot - (int)NODE_RX_WHEEL_FB1, data);
        break;
    case NODE_RX_POSE_POS:
    case NODE_RX_POSE_HEAD:
        if (handle_pose_half(n, &n->fb_latch, slot == (int)NODE_RX_POSE_POS, data, false, now_ms)) {
            latch_pose(n);
        }
        break;
    case NODE_RX_HB_CMD:
        n->last_cmd_ms = now_ms;
        n->last_cmd_step = n->steps;
        break;
    case NODE_RX_MODE:
    case NODE_RX_COUNT:
    default:
        break;
    }
}

void node_can_error(node_t *n, uint8_t flags, uint32_t now_ms)
{
    (void)now_ms;
    if (n == NULL || flags == 0u) {
        return;
    }
    n->can_errors = sat_inc(n->can_errors);
    n->faults |= NODE_FAULT_CAN_ERROR;
    /* Bus-off and error passive latch FAULT (wheels 0) until a ModeCmd reset. */
    if ((flags & NODE_CANERR_BUSOFF) != 0u) {
        enter_fault(n, NODE_FAULT_CAN_ERROR, NODE_EMCY_BUSOFF);
    } else if ((flags & NODE_CANERR_PASSIVE) != 0u) {
        enter_fault(n, NODE_FAULT_CAN_ERROR, NODE_EMCY_CAN_PASSIVE);
    } else {
        /* another error frame: counted and reported (the sticky fault bit) only */
    }
    if ((flags & NODE_CANERR_RESTART) != 0u) {
        send_emcy(n, NODE_EMCY_BUSOFF); /* back on the bus: recovered, FAULT stays latched */
    }
}

/* ---- the control step ------------------------------------------------------------------ */

/* Scales the wheel vector so its largest component drops by stop_decel * dt. */
static void ramp_down(node_t *n)
{
    fx_t peak = 0;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        peak = fx_max(peak, fx_abs(n->wheels[i]));
    }
    fx_t dec = fx_mul(n->cfg.stop_decel, n->cfg.motion.dt);
    if (dec < FX_EPS) {
        dec = FX_EPS;
    }
    if (peak <= dec) {
        zero_wheels(n);
        return;
    }
    const int64_t keep = (int64_t)peak - dec;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        n->wheels[i] = (fx_t)div_round((int64_t)n->wheels[i] * keep, peak);
    }
}

static void check_feedback(node_t *n)
{
    if (n->state != NODE_OPERATIONAL) {
        return;
    }
    uint8_t bits = 0u;
    uint16_t code = 0u;
    if (n->pose_valid && n->pose_age >= n->cfg.fb_timeout_steps) {
        bits |= NODE_FAULT_POSE_TIMEOUT;
        code = NODE_EMCY_POSE_TIMEOUT;
    }
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        if ((n->wheel_seen & (1u << (uint32_t)i)) != 0u &&
            n->wheel_age[i] >= n->cfg.fb_timeout_steps) {
            bits |= NODE_FAULT_WHEEL_TIMEOUT;
            if (code == 0u) {
                code = NODE_EMCY_WHEEL_TIMEOUT;
            }
        }
    }
    if (bits != 0u) {
        enter_fault(n, bits, code);
    }
}

/* Sustained transmit failure: drops in NODE_TX_FAIL_PERIODS consecutive periods. */
static void check_tx_failure(node_t *n)
{
    n->drop_periods =
        n->dropped ? (uint8_t)(n->drop_periods < 255u ? n->drop_periods + 1u : 255u) : 0u;
    n->dropped = false;
    if (n->drop_periods >= NODE_TX_FAIL_PERIODS) {
        enter_fault(n, NODE_FAULT_TX_DROP, NODE_EMCY_CAN_PASSIVE);
    }
}

static void step(node_t *n)
{
    n->steps++; /* wraps: every use is a wrap-aware difference or a phase */
    check_tx_failure(n);
    /* Consumer heartbeat, lockstep: T_cmd in control periods of simulated
     * time, checked at the step itself, so the step it trips on depends on the
     * frames received, never on the wall clock. */
    if (n->cfg.lockstep && cmd_watch_armed(n) &&
        n->steps - n->last_cmd_step >= n->cmd_timeout_steps) {
        cmd_timeout(n);
    }
    check_feedback(n);
    const bool all_fb = n->pose_valid && n->wheel_seen == (uint8_t)((1u << KIN_NUM_WHEELS) - 1u);
    const bool drive =
        n->state == NODE_OPERATIONAL && n->enabled && n->sp_valid && !n->stopping && all_fb;
    if (drive) {
        if (!n->driving) {
            motion_reset(&n->motion); /* start from rest: acceleration limit from 0 */
        }
        motion_step(&n->motion, &n->pose, &n->sp, &n->ff, n->wheels, &n->tm);
        if ((n->tm.flags & MOTION_FLAG_KIN_ERROR) != 0u) {
            n->faults |= NODE_FAULT_INTERNAL;
        }
    } else if (n->state == NODE_FAULT || n->state == NODE_ESTOP || n->state == NODE_BOOT) {
        zero_wheels(n);
    } else {
        ramp_down(n);
    }
    n->driving = drive;
    if (!drive) {
        /* Not driving: no controller outputs, but the errors to a latched setpoint. */
        n->tm = (motion_telemetry_t){0};
        n->tm.ctrl = n->motion.ctrl;
        if (n->sp_valid && n->pose_valid) {
            n->tm.dist_err = fx_hypot(fx_sub(n->sp.x, n->pose.x), fx_sub(n->sp.y, n->pose.y));
            n->tm.heading_err = fx_wrap_angle(fx_sub(n->sp.theta, n->pose.theta));
        }
    }
    send_wheels(n);
    if (n->steps % n->cfg.status_every == 0u) {
        send_status(n);
    }
    if (n->cfg.telemetry_every != 0u && n->steps % n->cfg.telemetry_every == 0u) {
        send_telemetry(n);
    }
    /* Ages count the periods since each source's last frame. */
    n->pose_age = sat_inc(n->pose_age);
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        n->wheel_age[i] = sat_inc(n->wheel_age[i]);
    }
}

int node_tick(node_t *n, uint32_t now_ms)
{
    (void)now_ms;
    if (n == NULL) {
        return FW_EFAULT;
    }
    if (n->cfg.lockstep) {
        return FW_EPERM;
    }
    n->sync_counter = n->sync_counter >= SYNC_MAX ? SYNC_MIN : (uint8_t)(n->sync_counter + 1u);
    out_push(n, OWMR_SYNC_ID, OWMR_SYNC_LENGTH, &n->sync_counter);
    step(n);
    return FW_OK;
}

void node_poll(node_t *n, uint32_t now_ms)
{
    if (n == NULL) {
        return;
    }
    if ((uint32_t)(now_ms - n->last_hb_ms) >= n->cfg.heartbeat_ms) {
        send_heartbeat(n, now_ms);
    }
    if ((uint32_t)(now_ms - n->last_diag_ms) >= n->cfg.diag_ms) {
        send_diag(n, now_ms);
    }
    /* Consumer heartbeat, real-time mode: a latched setpoint needs the
     * commander alive on the wall clock. Lockstep counts steps instead (step()). */
    if (!n->cfg.lockstep && cmd_watch_armed(n) &&
        (uint32_t)(now_ms - n->last_cmd_ms) >= n->cfg.cmd_timeout_ms) {
        cmd_timeout(n);
    }
}

void node_overrun(node_t *n, uint32_t missed)
{
    if (n == NULL || missed == 0u) {
        return;
    }
    n->overruns = sat_add(n->overruns, missed);
    n->faults |= NODE_FAULT_OVERRUN;
}

void node_tx_dropped(node_t *n, uint32_t count)
{
    if (n == NULL || count == 0u) {
        return;
    }
    n->tx_drops = sat_add(n->tx_drops, count);
    n->faults |= NODE_FAULT_TX_DROP;
    n->dropped = true;
}

bool node_tx_pop(node_t *n, node_frame_t *f)
{
    if (n == NULL || f == NULL || n->out_len == 0u) {
        return false;
    }
    *f = n->out[n->out_head];
    n->out_head = (uint8_t)((n->out_head + 1u) % NODE_OUTBOX_LEN);
    n->out_len--;
    return true;
}

uint8_t node_rx_ids(const node_t *n, uint16_t *ids, uint8_t max)
{
    if (n == NULL || ids == NULL) {
        return 0u;
    }
    uint8_t k = 0u;
    if (k < max) {
        ids[k] = OWMR_SYNC_ID;
        k++;
    }
    for (int i = 0; i < (int)NODE_RX_COUNT && k < max; i++) {
        if (i != (int)NODE_RX_NMT_ALL) {
            ids[k] = n->rx_id[i];
            k++;
        }
    }
    return k;
}

const char *node_state_name(node_state_t s)
{
    switch (s) {
    case NODE_BOOT:
        return "BOOT";
    case NODE_PRE_OPERATIONAL:
        return "PRE-OPERATIONAL";
    case NODE_OPERATIONAL:
        return "OPERATIONAL";
    case NODE_STOPPED:
        return "STOPPED";
    case NODE_FAULT:
        return "FAULT";
    case NODE_ESTOP:
        return "E-STOP";
    default:
        return "?";
    }
}
