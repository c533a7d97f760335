/* Unity tests of the firmware node's logic (firmware/node/node.c), without a bus:
 * frames are built with the generated codec and E2E-protected like a peer's. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "e2e.h"
#include "fw_err.h"
#include "node.h"
#include "owmr.h"
#include "owmr_protocol.h"
#include "unity.h"

/* When set, every frame a peer sends also reaches this node: a second receiver on the bus. */
static node_t *tap;

void setUp(void) {}
void tearDown(void)
{
    tap = NULL;
}

#define MAXF 256
/* The node the tests talk to unless they say otherwise; identifiers and Data
 * IDs come from the generated header (the vector suite checks the rule itself). */
#define N1 OWMR_NODE_ID_FW

static const uint16_t WHEEL_CMD_FC[4] = {OWMR_WHEEL_CMD1_FC, OWMR_WHEEL_CMD2_FC, OWMR_WHEEL_CMD3_FC,
                                         OWMR_WHEEL_CMD4_FC};

static uint16_t wheel_fb_id(uint8_t node, uint16_t i)
{
    const uint16_t ids[4] = {OWMR_WHEEL_FB1_ID(node), OWMR_WHEEL_FB2_ID(node),
                             OWMR_WHEEL_FB3_ID(node), OWMR_WHEEL_FB4_ID(node)};
    return ids[i];
}

static uint16_t wheel_fb_data_id(uint8_t node, uint16_t i)
{
    const uint16_t ids[4] = {OWMR_WHEEL_FB1_DATA_ID(node), OWMR_WHEEL_FB2_DATA_ID(node),
                             OWMR_WHEEL_FB3_DATA_ID(node), OWMR_WHEEL_FB4_DATA_ID(node)};
    return ids[i];
}

/* ---- a peer: one E2E sender per message ------------------------------------------ */

typedef struct {
    e2e_tx_t nmt, mode, config, sp_pos, sp_head, ff, wfb[4], pfb_pos, pfb_head, hb;
    uint8_t sync;
    uint8_t sample;
    uint8_t node;      /* the robot the peer's frames are for */
    uint32_t syncs;    /* Syncs sent */
    uint32_t hb_every; /* a lockstep commander's heartbeat, every N Syncs (0: none) */
} peer_t;

static void peer_init_node(peer_t *p, uint8_t node)
{
    memset(p, 0, sizeof *p);
    p->node = node;
    p->hb_every = 10; /* 100 ms of simulated time at 100 Hz, as a lockstep commander sends it */
    (void)e2e_tx_init(&p->nmt, OWMR_NMT_DATA_ID, OWMR_NMT_LENGTH);
    (void)e2e_tx_init(&p->mode, OWMR_MODE_CMD_DATA_ID(node), OWMR_MODE_CMD_LENGTH);
    (void)e2e_tx_init(&p->config, OWMR_CONFIG_CMD_DATA_ID(node), OWMR_CONFIG_CMD_LENGTH);
    (void)e2e_tx_init(&p->sp_pos, OWMR_POSE_SP_POS_DATA_ID(node), OWMR_POSE_SP_POS_LENGTH);
    (void)e2e_tx_init(&p->sp_head, OWMR_POSE_SP_HEAD_DATA_ID(node), OWMR_POSE_SP_HEAD_LENGTH);
    (void)e2e_tx_init(&p->ff, OWMR_VEL_FF_DATA_ID(node), OWMR_VEL_FF_LENGTH);
    for (uint16_t i = 0; i < 4; i++) {
        (void)e2e_tx_init(&p->wfb[i], wheel_fb_data_id(node, i), OWMR_WHEEL_FB1_LENGTH);
    }
    (void)e2e_tx_init(&p->pfb_pos, OWMR_POSE_FB_POS_DATA_ID(node), OWMR_POSE_FB_POS_LENGTH);
    (void)e2e_tx_init(&p->pfb_head, OWMR_POSE_FB_HEAD_DATA_ID(node), OWMR_POSE_FB_HEAD_LENGTH);
    (void)e2e_tx_init(&p->hb, OWMR_HB_CMD_DATA_ID(node), OWMR_HB_CMD_LENGTH);
}

static void peer_init(peer_t *p)
{
    peer_init_node(p, N1);
}

static node_frame_t out[MAXF];
static int nout;

static void drain(node_t *n)
{
    nout = 0;
    node_frame_t f;
    while (node_tx_pop(n, &f)) {
        TEST_ASSERT_TRUE(nout < MAXF);
        out[nout++] = f;
    }
}

static int count_id(uint16_t id)
{
    int c = 0;
    for (int i = 0; i < nout; i++) {
        c += out[i].id == id;
    }
    return c;
}

static const node_frame_t *find_id(uint16_t id)
{
    for (int i = 0; i < nout; i++) {
        if (out[i].id == id) {
            return &out[i];
        }
    }
    return NULL;
}

static void send(node_t *n, e2e_tx_t *tx, uint16_t id, uint8_t *buf, uint32_t now)
{
    (void)e2e_tx_protect(tx, buf);
    node_rx(n, id, tx->dlc, buf, now);
    if (tap != NULL) {
        node_rx(tap, id, tx->dlc, buf, now);
    }
}

static void send_nmt(node_t *n, peer_t *p, uint8_t cmd, uint8_t node, uint32_t now)
{
    struct owmr_nmt_t m = {.command = cmd, .node_id = node};
    uint8_t b[8];
    (void)owmr_nmt_pack(b, &m, sizeof b);
    send(n, &p->nmt, OWMR_NMT_ID, b, now);
}

static void send_mode(node_t *n, peer_t *p, uint8_t ctrl, uint8_t enable, uint8_t estop,
                      uint8_t reset, uint32_t now)
{
    struct owmr_mode_cmd_t m = {
        .controller = ctrl, .enable = enable, .estop = estop, .reset = reset};
    uint8_t b[8];
    (void)owmr_mode_cmd_pack(b, &m, sizeof b);
    send(n, &p->mode, OWMR_MODE_CMD_ID(p->node), b, now);
}

static void send_setpoint(node_t *n, peer_t *p, int32_t x_mm, int32_t y_mm, int16_t th_mrad,
                          uint8_t id, uint32_t now)
{
    struct owmr_pose_sp_pos_t a = {.x = x_mm, .y = y_mm, .setpoint_id = id};
    struct owmr_pose_sp_head_t h = {.theta = th_mrad, .setpoint_id = id};
    uint8_t b[8];
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    send(n, &p->sp_pos, OWMR_POSE_SP_POS_ID(p->node), b, now);
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    send(n, &p->sp_head, OWMR_POSE_SP_HEAD_ID(p->node), b, now);
}

static void send_hb(node_t *n, peer_t *p, uint32_t now)
{
    struct owmr_hb_cmd_t m = {.nmt_state = 5};
    uint8_t b[8];
    (void)owmr_hb_cmd_pack(b, &m, sizeof b);
    send(n, &p->hb, OWMR_HB_CMD_ID(p->node), b, now);
}

static void send_wheel_fb(node_t *n, peer_t *p, uint32_t now)
{
    for (uint16_t i = 0; i < 4; i++) {
        struct owmr_wheel_fb1_t m = {.speed = 0, .encoder = 100};
        uint8_t b[8];
        (void)owmr_wheel_fb1_pack(b, &m, sizeof b);
        send(n, &p->wfb[i], wheel_fb_id(p->node, i), b, now);
    }
}

static void send_pose_fb(node_t *n, peer_t *p, int32_t x_mm, int32_t y_mm, int16_t th, uint32_t now)
{
    struct owmr_pose_fb_pos_t a = {.x = x_mm, .y = y_mm, .sample_id = p->sample};
    struct owmr_pose_fb_head_t h = {.theta = th, .sample_id = p->sample};
    p->sample++;
    uint8_t b[8];
    (void)owmr_pose_fb_pos_pack(b, &a, sizeof b);
    send(n, &p->pfb_pos, OWMR_POSE_FB_POS_ID(p->node), b, now);
    (void)owmr_pose_fb_head_pack(b, &h, sizeof b);
    send(n, &p->pfb_head, OWMR_POSE_FB_HEAD_ID(p->node), b, now);
}

static void send_sync(node_t *n, peer_t *p)
{
    if (p->hb_every != 0u && p->syncs % p->hb_every == 0u) {
        send_hb(n, p, 0);
    }
    p->syncs++;
    p->sync = p->sync >= 240 ? 1 : (uint8_t)(p->sync + 1);
    node_rx(n, OWMR_SYNC_ID, 1, &p->sync, 0);
}

/* One lockstep period as the plant runs it: feedback, then Sync; the node's
 * answer is drained into out[]. */
static void plant_step(node_t *n, peer_t *p, bool pose, bool wheels, uint32_t now)
{
    if (wheels) {
        send_wheel_fb(n, p, now);
    }
    if (pose) {
        send_pose_fb(n, p, 0, 0, 0, now);
    }
    send_sync(n, p);
    drain(n);
}

/* Decoded wheel commands of the drained outbox (the last set). */
static int wheel_cmds(int16_t speed[4], uint8_t *sync, uint8_t *state)
{
    int found = 0;
    for (int i = 0; i < nout; i++) {
        const node_frame_t *f = &out[i];
        int ch = -1;
        for (int w = 0; w < 4; w++) {
            ch = f->id < 0x700u && OWMR_FRAME_FC(f->id) == WHEEL_CMD_FC[w] ? w : ch;
        }
        if (ch >= 0) {
            const uint8_t node = OWMR_FRAME_NODE(f->id);
            const uint16_t data_id[4] = {
                OWMR_WHEEL_CMD1_DATA_ID(node), OWMR_WHEEL_CMD2_DATA_ID(node),
                OWMR_WHEEL_CMD3_DATA_ID(node), OWMR_WHEEL_CMD4_DATA_ID(node)};
            TEST_ASSERT_EQUAL_UINT8(OWMR_WHEEL_CMD1_LENGTH, f->dlc);
            TEST_ASSERT_EQUAL_HEX8(e2e_frame_crc(data_id[ch], f->data, f->dlc),
                                   f->data[f->dlc - 1]);
            struct owmr_wheel_cmd4_t m;
            TEST_ASSERT_EQUAL_INT(0, owmr_wheel_cmd4_unpack(&m, f->data, f->dlc));
            speed[ch] = m.speed;
            *sync = m.sync_counter;
            *state = m.node_state;
            found++;
        }
    }
    return found > 0 && found % 4 == 0 ? 4 : found;
}

static struct owmr_fw_status_t last_status(void)
{
    struct owmr_fw_status_t s;
    memset(&s, 0xFF, sizeof s);
    for (int i = 0; i < nout; i++) {
        if (OWMR_FRAME_FC(out[i].id) == OWMR_FW_STATUS_FC) {
            const uint16_t data_id = OWMR_FW_STATUS_DATA_ID(OWMR_FRAME_NODE(out[i].id));
            TEST_ASSERT_EQUAL_HEX8(e2e_frame_crc(data_id, out[i].data, 8), out[i].data[7]);
            TEST_ASSERT_EQUAL_INT(0, owmr_fw_status_unpack(&s, out[i].data, 8));
        }
    }
    return s;
}

static node_config_t cfg_lockstep(void)
{
    node_config_t c;
    node_default_config(&c);
    c.lockstep = true;
    c.autostart = true;
    return c;
}

static int peak_abs(const int16_t s[4])
{
    int m = 0;
    for (int i = 0; i < 4; i++) {
        int a = s[i] < 0 ? -s[i] : s[i];
        m = a > m ? a : m;
    }
    return m;
}

/* A lockstep node driving towards (1 m, 0, 0) from the origin. */
static void start_driving(node_t *n, peer_t *p, node_config_t c)
{
    peer_init_node(p, c.node_id);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(n, &c, 0));
    send_setpoint(n, p, 1000, 0, 0, 1, 0);
    for (int k = 0; k < 20; k++) {
        plant_step(n, p, true, true, 0);
    }
    drain(n);
}

static bool wheels_turn(const node_t *n)
{
    return (n->wheels[0] | n->wheels[1] | n->wheels[2] | n->wheels[3]) != 0;
}

/* Lockstep periods until the ramp to zero has stopped the wheels (ConfigCmd waits
 * for it). */
static void ramp_to_rest(node_t *n, peer_t *p)
{
    for (int k = 0; k < 400 && wheels_turn(n); k++) {
        plant_step(n, p, true, true, 0);
    }
    TEST_ASSERT_FALSE(wheels_turn(n));
}

/* ---- tests ---------------------------------------------------------------------- */

static void test_boot_without_autostart_waits_in_preop(void)
{
    node_config_t c;
    node_default_config(&c);
    node_t n;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n);
    const node_frame_t *hb = find_id(OWMR_HB_FW_ID(N1));
    TEST_ASSERT_NOT_NULL(hb);
    TEST_ASSERT_EQUAL_UINT8(4, hb->dlc);
    TEST_ASSERT_EQUAL_HEX8(0x00, hb->data[0]); /* boot-up */
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    peer_t p;
    peer_init(&p);
    send_nmt(&n, &p, 0x01, 5, 1); /* another node: ignored */
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    send_nmt(&n, &p, 0x01, 1, 2);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    send_nmt(&n, &p, 0x02, 0, 3); /* broadcast stop */
    TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
    send_nmt(&n, &p, 0x80, 1, 4);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    node_poll(&n, 100);
    drain(&n);
    hb = find_id(OWMR_HB_FW_ID(N1));
    TEST_ASSERT_NOT_NULL(hb);
    TEST_ASSERT_EQUAL_HEX8(0x7F, hb->data[0]);
    TEST_ASSERT_EQUAL_UINT8(NODE_PRE_OPERATIONAL, hb->data[1]);
}

static void test_config_is_checked(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.rate_hz = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    c.rate_hz = 1001;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    node_default_config(&c);
    c.node_id = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    node_default_config(&c);
    c.node_id = OWMR_NODE_ID_MAX + 1u;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    node_default_config(&c);
    c.fb_timeout_steps = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    node_default_config(&c);
    c.motion.v_max = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, node_init(NULL, &c, 0));
    node_default_config(&c);
    c.rate_hz = 1000;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_INT32(FX(0.001), n.cfg.motion.dt);
}

static void test_first_setpoint_is_confirmed_by_fw_status_at_once(void)
{
    /* A lockstep plant sends Sync 0 only on this confirmation: no step may run before the
     * firmware holds the setpoint (docs/can-protocol.md). Later setpoints wait for the
     * cyclic status. */
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n);
    send_setpoint(&n, &p, 1000, 0, 0, 1, 0);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(1, count_id(OWMR_FW_STATUS_ID(N1)));
    TEST_ASSERT_EQUAL_UINT8(1, last_status().setpoint_valid);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_WHEEL_CMD1_ID(N1))); /* no step without a Sync */
    send_setpoint(&n, &p, 2000, 0, 0, 2, 0);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, nout);
    /* Half a setpoint latches nothing and confirms nothing. */
    node_t m;
    peer_t q;
    peer_init(&q);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&m, &c, 0));
    drain(&m);
    struct owmr_pose_sp_pos_t a = {.x = 1000, .y = 0, .setpoint_id = 1};
    uint8_t b[8];
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    send(&m, &q.sp_pos, OWMR_POSE_SP_POS_ID(q.node), b, 0);
    drain(&m);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_FW_STATUS_ID(N1)));
}

static void test_lockstep_answers_every_sync_with_four_commands(void)
{
    node_config_t c = cfg_lockstep();
    c.autostart = false;
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n);
    for (int k = 1; k <= 250; k++) {
        send_sync(&n, &p);
        drain(&n);
        int16_t s[4] = {1, 1, 1, 1};
        uint8_t sync = 0, state = 0;
        TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
        TEST_ASSERT_EQUAL_UINT8(p.sync, sync);
        TEST_ASSERT_EQUAL_UINT8(NODE_PRE_OPERATIONAL, state);
        TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
        TEST_ASSERT_EQUAL_INT(1, count_id(OWMR_FW_STATUS_ID(N1)));
        TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_SYNC_ID)); /* lockstep: never a Sync producer */
        /* Order: the four commands first, channel order. */
        for (int i = 0; i < 4; i++) {
            TEST_ASSERT_EQUAL_HEX16(OWMR_FRAME_ID(WHEEL_CMD_FC[i], N1), out[i].id);
        }
    }
    TEST_ASSERT_EQUAL_INT(FW_EPERM, node_tick(&n, 0));
}

static void test_drives_towards_setpoint_like_the_motion_controller(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 1000, 0, 0, 1, 0);
    /* Without feedback the robot does not move. */
    send_sync(&n, &p);
    drain(&n);
    int16_t s[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    /* With feedback: the same first step as the controller itself. */
    motion_t ref;
    motion_params_t mp = n.cfg.motion;
    TEST_ASSERT_EQUAL_INT(FW_OK, motion_init(&ref, &mp));
    const motion_pose_t pose = {0, 0, 0}, target = {FX_ONE, 0, 0};
    fx_t w[4];
    motion_step(&ref, &pose, &target, NULL, w, NULL);
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_UINT8(NODE_OPERATIONAL, state);
    for (int i = 0; i < 4; i++) {
        int32_t expect = (int32_t)(((int64_t)w[i] * 500 + (w[i] >= 0 ? 32768 : -32768)) / 65536);
        TEST_ASSERT_INT32_WITHIN(1, expect, s[i]);
    }
    /* A few steps on: +x in the body frame gives wheels 1, 2 < 0 and 3, 4 > 0 (alpha 45..315 deg).
     */
    for (int k = 0; k < 30; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_TRUE(s[0] < 0 && s[1] < 0 && s[2] > 0 && s[3] > 0);
    struct owmr_fw_status_t st = last_status();
    TEST_ASSERT_EQUAL_UINT8(1, st.setpoint_valid);
    TEST_ASSERT_EQUAL_UINT8(1, st.lockstep);
    TEST_ASSERT_EQUAL_UINT8(NODE_VERSION_MAJOR, st.version_major);
    /* Telemetry: distance error about 1 m (the pose stays at 0 in this test). */
    const node_frame_t *te = find_id(OWMR_TELEM_ERR_ID(N1));
    TEST_ASSERT_NOT_NULL(te);
    struct owmr_telem_err_t e;
    TEST_ASSERT_EQUAL_INT(0, owmr_telem_err_unpack(&e, te->data, te->dlc));
    TEST_ASSERT_UINT32_WITHIN(1, 1000, e.dist);
    TEST_ASSERT_EQUAL_UINT8(p.sync, e.sync_counter);
}

static void test_setpoint_latched_only_when_both_halves_match(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    struct owmr_pose_sp_pos_t a = {.x = 12000, .y = 11000, .setpoint_id = 7};
    struct owmr_pose_sp_head_t h = {.theta = 2094, .setpoint_id = 8};
    uint8_t b[8];
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    send(&n, &p.sp_pos, OWMR_POSE_SP_POS_ID(N1), b, 0);
    TEST_ASSERT_FALSE(n.sp_valid);
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    send(&n, &p.sp_head, OWMR_POSE_SP_HEAD_ID(N1), b, 0);
    TEST_ASSERT_FALSE(n.sp_valid); /* ids differ */
    a.setpoint_id = 8;             /* heading first, then the matching position */
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    send(&n, &p.sp_pos, OWMR_POSE_SP_POS_ID(N1), b, 0);
    TEST_ASSERT_TRUE(n.sp_valid);
    TEST_ASSERT_INT32_WITHIN(1, FX(12.0), n.sp.x);
    TEST_ASSERT_INT32_WITHIN(1, FX(11.0), n.sp.y);
    TEST_ASSERT_INT32_WITHIN(1, FX(2.094), n.sp.theta);
    /* A position half alone does not change the latched setpoint. */
    a.x = -5000;
    a.setpoint_id = 9;
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    send(&n, &p.sp_pos, OWMR_POSE_SP_POS_ID(N1), b, 0);
    TEST_ASSERT_INT32_WITHIN(1, FX(12.0), n.sp.x);
}

static void test_commander_timeout_ramps_wheels_to_zero(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    /* Lockstep: a commander heartbeating in simulated time keeps the robot
     * going however much (or little) wall time passes between the steps. */
    for (uint32_t k = 0; k < 500; k++) {
        plant_step(&n, &p, true, true, k * 1000u);
        node_poll(&n, k * 1000u);
    }
    TEST_ASSERT_FALSE(n.stopping);
    /* Without it, T_cmd counts control periods: ceil(500 ms * 100 Hz) = 50. */
    TEST_ASSERT_EQUAL_UINT32(50, n.cmd_timeout_steps);
    p.hb_every = 0;
    send_hb(&n, &p, 0);
    const uint32_t last = n.steps;
    for (int k = 0; k < 49; k++) {
        plant_step(&n, &p, true, true, 0);
        node_poll(&n, 1000000u); /* the wall clock never trips it in lockstep */
        TEST_ASSERT_FALSE(n.stopping);
    }
    /* The 50th period without a refresh stops the robot, under control, at
     * that very step. */
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_EQUAL_UINT32(last + 50u, n.steps);
    const node_frame_t *em = find_id(OWMR_EMCY_FW_ID(N1));
    TEST_ASSERT_NOT_NULL(em);
    struct owmr_emcy_fw_t e;
    TEST_ASSERT_EQUAL_INT(0, owmr_emcy_fw_unpack(&e, em->data, em->dlc));
    TEST_ASSERT_EQUAL_HEX16(NODE_EMCY_HEARTBEAT, e.error_code);
    int16_t s[4];
    uint8_t sync, state;
    int prev = -1, steps = 0;
    const int dec = (int)(c.stop_decel / 65536.0 * 0.01 / 0.002 + 0.5); /* per step, raw */
    TEST_ASSERT_EQUAL_INT(200, dec);                                    /* 40 rad/s^2 default */
    for (;;) {
        plant_step(&n, &p, true, true, 2100);
        TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
        int pk = peak_abs(s);
        if (prev >= 0) {
            TEST_ASSERT_TRUE(pk <= prev);
            TEST_ASSERT_TRUE(prev - pk <= dec + 1); /* a ramp, not a jump */
        }
        prev = pk;
        steps++;
        TEST_ASSERT_TRUE(steps < 1000);
        if (pk == 0) {
            break;
        }
    }
    TEST_ASSERT_TRUE(steps > 2);
    struct owmr_fw_status_t st = last_status();
    TEST_ASSERT_EQUAL_UINT8(NODE_OPERATIONAL, st.node_state);
    TEST_ASSERT_EQUAL_UINT8(1, st.stopping);
    TEST_ASSERT_EQUAL_UINT8(0, st.setpoint_valid);
    TEST_ASSERT_TRUE((st.faults & NODE_FAULT_CMD_TIMEOUT) != 0);
    /* The heartbeat returning alone does not restart; a new setpoint does. */
    send_hb(&n, &p, 2200);
    plant_step(&n, &p, true, true, 2200);
    (void)wheel_cmds(s, &sync, &state);
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    send_setpoint(&n, &p, 1000, 0, 0, 2, 2300);
    plant_step(&n, &p, true, true, 2300);
    plant_step(&n, &p, true, true, 2300);
    (void)wheel_cmds(s, &sync, &state);
    TEST_ASSERT_TRUE(peak_abs(s) > 0);
    TEST_ASSERT_FALSE(n.stopping);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_CMD_TIMEOUT) == 0);
}

static void test_realtime_commander_timeout_is_wall_clock(void)
{
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 1000, 0, 0, 1, 100);
    TEST_ASSERT_TRUE(n.sp_valid);
    /* Real time: steps do not count, the wall clock does (T_cmd 500 ms). */
    for (int k = 0; k < 200; k++) {
        (void)node_tick(&n, 100);
        drain(&n);
    }
    node_poll(&n, 599);
    TEST_ASSERT_FALSE(n.stopping);
    node_poll(&n, 600);
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_CMD_TIMEOUT) != 0);
}

static void test_feedback_timeout_faults_with_zero_wheels(void)
{
    node_config_t c = cfg_lockstep();
    c.fb_timeout_steps = 10;
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    int16_t s[4];
    uint8_t sync, state;
    /* The step right after the last pose sample and 9 more still drive... */
    for (int k = 0; k < 10; k++) {
        plant_step(&n, &p, k == 0, true, 0);
        TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
        TEST_ASSERT_EQUAL_UINT8(NODE_OPERATIONAL, state);
        TEST_ASSERT_TRUE(peak_abs(s) > 0);
    }
    /* ...the 10th period without a sample is FAULT, with wheels 0 at once. */
    plant_step(&n, &p, false, true, 0);
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_UINT8(NODE_FAULT, state);
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    const node_frame_t *em = find_id(OWMR_EMCY_FW_ID(N1));
    TEST_ASSERT_NOT_NULL(em);
    struct owmr_emcy_fw_t e;
    TEST_ASSERT_EQUAL_INT(0, owmr_emcy_fw_unpack(&e, em->data, em->dlc));
    TEST_ASSERT_EQUAL_HEX16(NODE_EMCY_POSE_TIMEOUT, e.error_code);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_POSE_TIMEOUT) != 0);
    /* FAULT holds with feedback back, until a reset. */
    for (int k = 0; k < 5; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state); /* never straight back to driving */
    TEST_ASSERT_EQUAL_UINT8(0, n.faults & NODE_FAULT_POSE_TIMEOUT);
    TEST_ASSERT_FALSE(n.sp_valid);

    /* A wheel channel going silent faults too. */
    start_driving(&n, &p, c);
    for (int k = 0; k < 10; k++) {
        send_pose_fb(&n, &p, 0, 0, 0, 0);
        for (uint16_t i = 0; i < 3; i++) { /* channel 4 silent */
            struct owmr_wheel_fb1_t m = {.speed = 0, .encoder = 1};
            uint8_t b[8];
            (void)owmr_wheel_fb1_pack(b, &m, sizeof b);
            send(&n, &p.wfb[i], wheel_fb_id(N1, (uint16_t)i), b, 0);
        }
        send_sync(&n, &p);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_WHEEL_TIMEOUT) != 0);
}

static void test_estop_zero_at_once_and_latched_until_reset(void)
{
    node_config_t c;
    node_default_config(&c);
    c.autostart = true; /* real-time mode */
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 2000, 1000, 500, 1, 0);
    for (int k = 0; k < 20; k++) {
        send_wheel_fb(&n, &p, 0);
        send_pose_fb(&n, &p, 0, 0, 0, 0);
        drain(&n);
        TEST_ASSERT_EQUAL_INT(FW_OK, node_tick(&n, 0));
    }
    drain(&n);
    TEST_ASSERT_EQUAL_HEX16(OWMR_SYNC_ID, out[0].id); /* real time: the node is the Sync producer */
    TEST_ASSERT_EQUAL_UINT8(1, out[0].dlc);
    int16_t s[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_TRUE(peak_abs(s) > 0);
    TEST_ASSERT_EQUAL_UINT8(20, sync);
    /* E-stop: four zero commands go out before the next tick. */
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    TEST_ASSERT_EQUAL_UINT8(NODE_ESTOP, state);
    /* Latched: ticks keep zeros, a setpoint and an NMT start do nothing. */
    send_setpoint(&n, &p, 3000, 0, 0, 2, 0);
    send_nmt(&n, &p, 0x01, 1, 0);
    send_mode(&n, &p, 0, 1, 0, 0, 0); /* no reset bit */
    for (int k = 0; k < 5; k++) {
        send_wheel_fb(&n, &p, 0);
        send_pose_fb(&n, &p, 0, 0, 0, 0);
        drain(&n);
        (void)node_tick(&n, 0);
    }
    drain(&n);
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    TEST_ASSERT_FALSE(n.sp_valid);
    TEST_ASSERT_EQUAL_UINT32(3, n.rej[NODE_REJ_INVALID]); /* the two halves, the NMT start */
    node_poll(&n, 100);
    drain(&n);
    TEST_ASSERT_EQUAL_HEX8(0x04, find_id(OWMR_HB_FW_ID(N1))->data[0]);
    TEST_ASSERT_EQUAL_UINT8(NODE_ESTOP, find_id(OWMR_HB_FW_ID(N1))->data[1]);
    /* Reset: back to PRE-OPERATIONAL without a setpoint; an NMT start and a new one
     * drive again. */
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT8(0, n.faults & NODE_FAULT_ESTOP);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START, N1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    send_setpoint(&n, &p, 3000, 0, 0, 3, 0);
    for (int k = 0; k < 5; k++) {
        send_wheel_fb(&n, &p, 0);
        send_pose_fb(&n, &p, 0, 0, 0, 0);
        drain(&n);
        (void)node_tick(&n, 0);
    }
    drain(&n);
    (void)wheel_cmds(s, &sync, &state);
    TEST_ASSERT_TRUE(peak_abs(s) > 0);
}

static void test_estop_is_fail_safe_on_a_rejected_counter(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    struct owmr_mode_cmd_t m = {.controller = 0, .enable = 1};
    uint8_t b[8];
    (void)owmr_mode_cmd_pack(b, &m, sizeof b);
    send(&n, &p.mode, OWMR_MODE_CMD_ID(N1), b, 0);
    /* An e-stop frame that reuses the counter of the last frame. */
    p.mode.counter = (uint8_t)((p.mode.counter + 15u) % 16u);
    m.estop = 1;
    (void)owmr_mode_cmd_pack(b, &m, sizeof b);
    send(&n, &p.mode, OWMR_MODE_CMD_ID(N1), b, 0);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_REPEAT]);
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    /* Lockstep: the zeros go out in the step of the next Sync. */
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_WHEEL_CMD1_ID(N1)));
    plant_step(&n, &p, true, true, 0);
    int16_t s[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    /* But an e-stop with a bad CRC is not a valid frame. */
    node_t n2;
    start_driving(&n2, &p, c);
    (void)owmr_mode_cmd_pack(b, &m, sizeof b);
    (void)e2e_tx_protect(&p.mode, b);
    b[3] ^= 0x01;
    node_rx(&n2, OWMR_MODE_CMD_ID(N1), 4, b, 0);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n2.state);
    TEST_ASSERT_EQUAL_UINT32(1, n2.rej[NODE_REJ_CRC]);
}

static void test_rejected_frames_are_counted_and_the_robot_keeps_going(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    uint8_t b[8];
    struct owmr_pose_sp_pos_t a = {.x = -3000, .y = 0, .setpoint_id = 9};
    struct owmr_pose_sp_head_t h = {.theta = 0, .setpoint_id = 9};
    /* Bad CRC. */
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    (void)e2e_tx_protect(&p.sp_pos, b);
    b[7] ^= 0x80;
    node_rx(&n, OWMR_POSE_SP_POS_ID(N1), 8, b, 0);
    /* Repeated counter: the same valid frame twice. */
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    (void)e2e_tx_protect(&p.sp_head, b);
    node_rx(&n, OWMR_POSE_SP_HEAD_ID(N1), 5, b, 0);
    node_rx(&n, OWMR_POSE_SP_HEAD_ID(N1), 5, b, 0);
    /* Jump: counter advanced by 5. */
    p.sp_head.counter = (uint8_t)((p.sp_head.counter + 4u) % 16u);
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    (void)e2e_tx_protect(&p.sp_head, b);
    node_rx(&n, OWMR_POSE_SP_HEAD_ID(N1), 5, b, 0);
    /* Wrong DLC (a valid 8-byte frame cut to 7). */
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    (void)e2e_tx_protect(&p.sp_pos, b);
    node_rx(&n, OWMR_POSE_SP_POS_ID(N1), 7, b, 0);
    /* Out of range: x = 301 m fits the 20 bits but not the DBC's range (counter
     * right after the last accepted one, so only the value is wrong). */
    a.x = 301000;
    p.sp_pos.counter = 1;
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    (void)e2e_tx_protect(&p.sp_pos, b);
    node_rx(&n, OWMR_POSE_SP_POS_ID(N1), 8, b, 0);
    /* Sync with a wrong DLC and with counter 0. */
    uint8_t z = 0;
    node_rx(&n, OWMR_SYNC_ID, 0, NULL, 0);
    node_rx(&n, OWMR_SYNC_ID, 1, &z, 0);
    /* Unknown NMT command and unknown config parameter. */
    send_nmt(&n, &p, 0x55, 1, 0);
    struct owmr_config_cmd_t cc = {.param = 99, .value = 1};
    (void)owmr_config_cmd_pack(b, &cc, sizeof b);
    send(&n, &p.config, OWMR_CONFIG_CMD_ID(N1), b, 0);

    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_CRC]);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_REPEAT]);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_JUMP]);
    TEST_ASSERT_EQUAL_UINT32(2, n.rej[NODE_REJ_DLC]);
    TEST_ASSERT_EQUAL_UINT32(4, n.rej[NODE_REJ_INVALID]);
    /* The setpoint (1 m, 0, 0) is unchanged and the robot keeps going. */
    TEST_ASSERT_TRUE(n.sp_valid);
    TEST_ASSERT_INT32_WITHIN(1, FX_ONE, n.sp.x);
    plant_step(&n, &p, true, true, 0);
    int16_t s[4];
    uint8_t sync, state;
    (void)wheel_cmds(s, &sync, &state);
    TEST_ASSERT_TRUE(peak_abs(s) > 0);
    TEST_ASSERT_EQUAL_UINT8(NODE_OPERATIONAL, state);
    /* FwDiag reports the counters. */
    node_poll(&n, 100);
    drain(&n);
    const node_frame_t *d = find_id(OWMR_FW_DIAG_ID(N1));
    TEST_ASSERT_NOT_NULL(d);
    TEST_ASSERT_EQUAL_HEX8(e2e_frame_crc(OWMR_FW_DIAG_DATA_ID(N1), d->data, 8), d->data[7]);
    struct owmr_fw_diag_t dg;
    TEST_ASSERT_EQUAL_INT(0, owmr_fw_diag_unpack(&dg, d->data, 8));
    TEST_ASSERT_EQUAL_UINT8(1, dg.rej_crc);
    TEST_ASSERT_EQUAL_UINT8(1, dg.rej_repeat);
    TEST_ASSERT_EQUAL_UINT8(1, dg.rej_jump);
    TEST_ASSERT_EQUAL_UINT8(2, dg.rej_dlc);
    TEST_ASSERT_EQUAL_UINT8(4, dg.rej_invalid);
    /* Saturation at 255 on the bus, exact inside. */
    for (int k = 0; k < 300; k++) {
        node_rx(&n, OWMR_SYNC_ID, 2, b, 0);
    }
    node_poll(&n, 200);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, owmr_fw_diag_unpack(&dg, find_id(OWMR_FW_DIAG_ID(N1))->data, 8));
    TEST_ASSERT_EQUAL_UINT8(255, dg.rej_dlc);
    TEST_ASSERT_EQUAL_UINT32(302, n.rej[NODE_REJ_DLC]);
}

static void test_config_and_controller_switch(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    uint8_t b[8];
    struct owmr_config_cmd_t cc = {.param = NODE_PARAM_V_MAX, .value = FX(0.5)};
    /* Refused while OPERATIONAL (counted, nothing changes); applied in STOPPED. */
    (void)owmr_config_cmd_pack(b, &cc, sizeof b);
    send(&n, &p.config, OWMR_CONFIG_CMD_ID(N1), b, 0);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), n.cfg.motion.v_max);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_INVALID]);
    n.rej[NODE_REJ_INVALID] = 0;
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP, N1, 0);
    ramp_to_rest(&n, &p);
    (void)owmr_config_cmd_pack(b, &cc, sizeof b);
    send(&n, &p.config, OWMR_CONFIG_CMD_ID(N1), b, 0);
    TEST_ASSERT_EQUAL_INT32(FX(0.5), n.cfg.motion.v_max);
    TEST_ASSERT_EQUAL_INT32(FX(0.5), n.motion.p.v_max);
    cc.value = -FX_ONE; /* v_max must be > 0: rejected, unchanged */
    (void)owmr_config_cmd_pack(b, &cc, sizeof b);
    send(&n, &p.config, OWMR_CONFIG_CMD_ID(N1), b, 0);
    TEST_ASSERT_EQUAL_INT32(FX(0.5), n.motion.p.v_max);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_INVALID]);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START, N1, 0);
    send_setpoint(&n, &p, 1000, 0, 0, 2, 0);
    send_mode(&n, &p, 1, 1, 0, 0, 0);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, n.motion.ctrl);
    send_mode(&n, &p, 2, 1, 0, 0, 0); /* no controller 2 */
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, n.motion.ctrl);
    TEST_ASSERT_EQUAL_UINT32(2, n.rej[NODE_REJ_INVALID]);
    for (int k = 0; k < 5; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_EQUAL_UINT8(MOTION_CTRL_PID, last_status().controller);
    /* Disable: the wheels ramp to 0 and stay there. */
    send_mode(&n, &p, 1, 0, 0, 0, 0);
    for (int k = 0; k < 500; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    int16_t s[4];
    uint8_t sync, state;
    (void)wheel_cmds(s, &sync, &state);
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    TEST_ASSERT_EQUAL_UINT8(0, last_status().enabled);
    /* Not driving, the telemetry still reports the error to the latched setpoint. */
    const node_frame_t *te = find_id(OWMR_TELEM_ERR_ID(N1));
    TEST_ASSERT_NOT_NULL(te);
    struct owmr_telem_err_t e;
    TEST_ASSERT_EQUAL_INT(0, owmr_telem_err_unpack(&e, te->data, te->dlc));
    TEST_ASSERT_UINT32_WITHIN(1, 1000, e.dist);
}

/* ---- ConfigCmd: every parameter of the DBC's value table ConfigParam ------------ */

/* One row per parameter of VAL_TABLE_ ConfigParam in can_protocol/owmr.dbc. id is
 * the number typed from the DBC, gen the generated name (checked to agree). value
 * is the physical value sent and raw its Q16.16 worked out by hand: the DBC's
 * scale of ConfigCmd.value is 1.52587890625E-005 = 2^-16, so raw = round(value *
 * 65536). Every value differs from its default and from every other row's, so a
 * frame applied to the wrong field changes one that must stay.
 * lo_ok is the lowest value the controller accepts, lo_bad the highest below it
 * that it refuses; hi_ok / hi_bad the same at the top (hi_bad 0: no top). The
 * edges are node.h's ranges (docs/firmware-node.md), with motion.h, pid.h and
 * bls.h against the defaults: PID gains in [0, 1000]; BLS alpha in [0, beta),
 * beta 0.1 = 6554 LSB; beta in (alpha, 1], alpha 0.05 = 3277 LSB; out_gain in
 * [0, 1000]; err_norm in [0.001, 1000]; the five limits from 0.001 to each
 * one's top. */
typedef struct {
    uint8_t id;       /* the DBC's number */
    unsigned gen;     /* OWMR_CONFIG_PARAM_* */
    const char *name; /* the DBC's name */
    double value;     /* physical value sent */
    int32_t raw;      /* round(value * 2^16), by hand */
    size_t off;       /* the field it names in motion_params_t */
    int32_t lo_ok, lo_bad, hi_ok, hi_bad;
} cfg_case_t;

#define MP_OFF(field) offsetof(motion_params_t, field)
#define PID_MAX_RAW 65536000 /* 1000.0 */
#define BLS_MAX_RAW 65536000 /* 1000.0 */
#define ERR_NORM_MIN_RAW 66  /* 0.001 * 65536 = 65.536 */

static const cfg_case_t CFG_CASES[] = {
    {1, OWMR_CONFIG_PARAM_PID_TRANS_KP, "pid_trans_kp", 0.8, 52429, MP_OFF(pid[0].kp), 0, -1,
     PID_MAX_RAW, PID_MAX_RAW + 1},
    {2, OWMR_CONFIG_PARAM_PID_TRANS_KI, "pid_trans_ki", 0.125, 8192, MP_OFF(pid[0].ki), 0, -1,
     PID_MAX_RAW, PID_MAX_RAW + 1},
    {3, OWMR_CONFIG_PARAM_PID_TRANS_KD, "pid_trans_kd", 0.3, 19661, MP_OFF(pid[0].kd), 0, -1,
     PID_MAX_RAW, PID_MAX_RAW + 1},
    {4, OWMR_CONFIG_PARAM_PID_ROT_KP, "pid_rot_kp", 3.0, 196608, MP_OFF(pid[1].kp), 0, -1,
     PID_MAX_RAW, PID_MAX_RAW + 1},
    {5, OWMR_CONFIG_PARAM_PID_ROT_KI, "pid_rot_ki", 0.6, 39322, MP_OFF(pid[1].ki), 0, -1,
     PID_MAX_RAW, PID_MAX_RAW + 1},
    {6, OWMR_CONFIG_PARAM_PID_ROT_KD, "pid_rot_kd", 0.45, 29491, MP_OFF(pid[1].kd), 0, -1,
     PID_MAX_RAW, PID_MAX_RAW + 1},
    {16, OWMR_CONFIG_PARAM_BLS_TRANS_ALPHA, "bls_trans_alpha", 0.03125, 2048, MP_OFF(bls[0].alpha),
     0, -1, 6553, 6554},
    {17, OWMR_CONFIG_PARAM_BLS_TRANS_BETA, "bls_trans_beta", 0.375, 24576, MP_OFF(bls[0].beta),
     3278, 3277, 65536, 65537},
    {18, OWMR_CONFIG_PARAM_BLS_TRANS_OUT_GAIN, "bls_trans_out_gain", 1.2, 78643,
     MP_OFF(bls[0].out_gain), 0, -1, BLS_MAX_RAW, BLS_MAX_RAW + 1},
    {19, OWMR_CONFIG_PARAM_BLS_TRANS_ERR_NORM, "bls_trans_err_norm", 4.5, 294912,
     MP_OFF(bls[0].err_norm), ERR_NORM_MIN_RAW, ERR_NORM_MIN_RAW - 1, BLS_MAX_RAW, BLS_MAX_RAW + 1},
    {20, OWMR_CONFIG_PARAM_BLS_ROT_ALPHA, "bls_rot_alpha", 0.0625, 4096, MP_OFF(bls[1].alpha), 0,
     -1, 6553, 6554},
    {21, OWMR_CONFIG_PARAM_BLS_ROT_BETA, "bls_rot_beta", 0.5, 32768, MP_OFF(bls[1].beta), 3278,
     3277, 65536, 65537},
    {22, OWMR_CONFIG_PARAM_BLS_ROT_OUT_GAIN, "bls_rot_out_gain", 1.1, 72090,
     MP_OFF(bls[1].out_gain), 0, -1, BLS_MAX_RAW, BLS_MAX_RAW + 1},
    {23, OWMR_CONFIG_PARAM_BLS_ROT_ERR_NORM, "bls_rot_err_norm", 2.75, 180224,
     MP_OFF(bls[1].err_norm), ERR_NORM_MIN_RAW, ERR_NORM_MIN_RAW - 1, BLS_MAX_RAW, BLS_MAX_RAW + 1},
    /* The limits: at least 0.001 (66 LSB), at most 10 m/s, 20 rad/s, 50 m/s^2,
     * 100 rad/s^2 and 65 rad/s (WheelCmd.speed reaches 65.534). */
    {32, OWMR_CONFIG_PARAM_V_MAX, "v_max", 1.25, 81920, MP_OFF(v_max), 66, 65, 655360, 655361},
    {33, OWMR_CONFIG_PARAM_W_MAX, "w_max", 0.875, 57344, MP_OFF(w_max), 66, 65, 1310720, 1310721},
    {34, OWMR_CONFIG_PARAM_A_MAX, "a_max", 1.5, 98304, MP_OFF(a_max), 66, 65, 3276800, 3276801},
    {35, OWMR_CONFIG_PARAM_ALPHA_MAX, "alpha_max", 3.25, 212992, MP_OFF(alpha_max), 66, 65, 6553600,
     6553601},
    {36, OWMR_CONFIG_PARAM_WHEEL_MAX, "wheel_max", 40.5, 2654208, MP_OFF(wheel_max), 66, 65,
     4259840, 4259841},
};
#define N_CFG_CASES (sizeof CFG_CASES / sizeof CFG_CASES[0])

/* Every member of motion_params_t is a 4-byte fx_t, or the enum ctrl in a word
 * of its own (4 bytes on the host; 1 byte and 3 of padding on arm-none-eabi,
 * whose ABI has short enums), so it compares word by word once the ctrl word
 * holds the enum's value alone. */
_Static_assert(sizeof(motion_params_t) % sizeof(fx_t) == 0, "motion_params_t has padding");
_Static_assert(offsetof(motion_params_t, ctrl) % sizeof(fx_t) == 0 &&
                   offsetof(motion_params_t, dt) == offsetof(motion_params_t, ctrl) + sizeof(fx_t),
               "motion_params_t.ctrl is not a word of its own");
#define MP_WORDS (sizeof(motion_params_t) / sizeof(fx_t))

/* got must equal base with the word at byte offset off replaced by raw. */
static void assert_params_but(const char *what, const char *name, const motion_params_t *base,
                              size_t off, int32_t raw, const motion_params_t *got)
{
    int32_t want[MP_WORDS];
    int32_t have[MP_WORDS];
    memcpy(want, base, sizeof want);
    memcpy(have, got, sizeof have);
    want[offsetof(motion_params_t, ctrl) / sizeof(fx_t)] = (int32_t)base->ctrl;
    have[offsetof(motion_params_t, ctrl) / sizeof(fx_t)] = (int32_t)got->ctrl;
    want[off / sizeof(fx_t)] = raw;
    for (size_t w = 0; w < MP_WORDS; w++) {
        char msg[96];
        snprintf(msg, sizeof msg, "%s %s: word %u (byte %u)", name, what, (unsigned)w,
                 (unsigned)(w * sizeof(fx_t)));
        TEST_ASSERT_EQUAL_INT32_MESSAGE(want[w], have[w], msg);
    }
}

static void send_config(node_t *n, peer_t *p, uint8_t param, int32_t raw)
{
    struct owmr_config_cmd_t m = {.param = param, .value = raw};
    uint8_t b[8];
    TEST_ASSERT_EQUAL_INT(OWMR_CONFIG_CMD_LENGTH, owmr_config_cmd_pack(b, &m, sizeof b));
    send(n, &p->config, OWMR_CONFIG_CMD_ID(p->node), b, 0);
}

/* FwDiag.rej_invalid as the commander reads it on the bus. */
static uint8_t diag_rej_invalid(node_t *n, uint32_t *now)
{
    *now += OWMR_FW_DIAG_CYCLE_MS;
    node_poll(n, *now);
    drain(n);
    const node_frame_t *d = find_id(OWMR_FW_DIAG_ID(N1));
    TEST_ASSERT_NOT_NULL(d);
    TEST_ASSERT_EQUAL_HEX8(e2e_frame_crc(OWMR_FW_DIAG_DATA_ID(N1), d->data, d->dlc),
                           d->data[d->dlc - 1]);
    struct owmr_fw_diag_t dg;
    TEST_ASSERT_EQUAL_INT(0, owmr_fw_diag_unpack(&dg, d->data, d->dlc));
    return dg.rej_invalid;
}

/* A value the controller refuses: counted as rej_invalid, reported by FwDiag,
 * and nothing changes, not even the controllers' learnt state. */
static void assert_config_refused(node_t *n, peer_t *p, const cfg_case_t *c, int32_t raw,
                                  uint32_t *now)
{
    static motion_t before_motion;
    static motion_params_t before_cfg;
    memcpy(&before_motion, &n->motion, sizeof before_motion);
    memcpy(&before_cfg, &n->cfg.motion, sizeof before_cfg);
    const uint32_t rej = n->rej[NODE_REJ_INVALID];
    send_config(n, p, c->id, raw);
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(rej + 1u, n->rej[NODE_REJ_INVALID], c->name);
    TEST_ASSERT_EQUAL_MEMORY_MESSAGE(&before_cfg, &n->cfg.motion, sizeof before_cfg, c->name);
    TEST_ASSERT_EQUAL_MEMORY_MESSAGE(&before_motion, &n->motion, sizeof before_motion, c->name);
    TEST_ASSERT_EQUAL_UINT8_MESSAGE(rej + 1u, diag_rej_invalid(n, now), c->name);
}

/* A value the controller accepts: exactly the named field changes, in the stored
 * configuration, in the running controller's copy and in the channel's own
 * controller, and the controllers restart (motion_init). */
static void assert_config_applied(node_t *n, peer_t *p, const cfg_case_t *c, int32_t raw,
                                  uint32_t *now)
{
    motion_params_t before_cfg, before_run;
    memcpy(&before_cfg, &n->cfg.motion, sizeof before_cfg);
    memcpy(&before_run, &n->motion.p, sizeof before_run);
    const uint32_t rej = n->rej[NODE_REJ_INVALID];
    send_config(n, p, c->id, raw);
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(rej, n->rej[NODE_REJ_INVALID], c->name);
    assert_params_but("stored", c->name, &before_cfg, c->off, raw, &n->cfg.motion);
    assert_params_but("running", c->name, &before_run, c->off, raw, &n->motion.p);
    for (int ch = 0; ch < (int)MOTION_CH_COUNT; ch++) {
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(&n->motion.p.bls[ch], &n->motion.bls[ch].p,
                                         sizeof(bls_params_t), c->name);
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(&n->motion.p.pid[ch], &n->motion.pid[ch].p,
                                         sizeof(pidc_params_t), c->name);
        TEST_ASSERT_EQUAL_INT32_MESSAGE(0, n->motion.bls[ch].mo_int, c->name);
        TEST_ASSERT_EQUAL_INT32_MESSAGE(n->motion.bls[ch].p.g_a_init, n->motion.bls[ch].g_a,
                                        c->name);
    }
    TEST_ASSERT_EQUAL_UINT8_MESSAGE(rej, diag_rej_invalid(n, now), c->name);
}

static void test_config_every_parameter_sets_its_field(void)
{
    TEST_ASSERT_EQUAL_UINT(19, N_CFG_CASES);
    for (size_t i = 0; i < N_CFG_CASES; i++) {
        const cfg_case_t *c = &CFG_CASES[i];
        /* The table against the generated names and the DBC's scale. */
        TEST_ASSERT_EQUAL_UINT_MESSAGE(c->id, c->gen, c->name);
        TEST_ASSERT_EQUAL_INT32_MESSAGE((int32_t)lround(c->value / OWMR_CONFIG_CMD_VALUE_SCALE),
                                        c->raw, c->name);
        for (size_t j = 0; j < i; j++) {
            TEST_ASSERT_TRUE_MESSAGE(CFG_CASES[j].off != c->off, c->name);
            TEST_ASSERT_TRUE_MESSAGE(CFG_CASES[j].raw != c->raw, c->name);
        }
        /* A node that has been driving, so its controllers have learnt something. */
        node_t n;
        peer_t p;
        start_driving(&n, &p, cfg_lockstep());
        TEST_ASSERT_TRUE(n.motion.bls[MOTION_CH_TRANS].mo_int > 0);
        int32_t def;
        memcpy(&def, (const char *)&n.cfg.motion + c->off, sizeof def);
        TEST_ASSERT_TRUE_MESSAGE(def != c->raw, c->name);
        uint32_t now = 0;
        /* Refused while OPERATIONAL; parameters change in STOPPED. */
        assert_config_refused(&n, &p, c, c->raw, &now);
        send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP, N1, 0);
        ramp_to_rest(&n, &p);
        assert_config_applied(&n, &p, c, c->raw, &now);
        /* Out of range: refused, counted, reported, and the value above stays. */
        plant_step(&n, &p, true, true, 0); /* learn again, so a restart would show */
        assert_config_refused(&n, &p, c, c->lo_bad, &now);
        if (c->hi_bad != 0) {
            assert_config_refused(&n, &p, c, c->hi_bad, &now);
        }
        int32_t kept;
        memcpy(&kept, (const char *)&n.cfg.motion + c->off, sizeof kept);
        TEST_ASSERT_EQUAL_INT32_MESSAGE(c->raw, kept, c->name);
        /* The edges themselves are accepted. */
        const uint32_t refused = n.rej[NODE_REJ_INVALID];
        assert_config_applied(&n, &p, c, c->lo_ok, &now);
        if (c->hi_bad != 0) {
            assert_config_applied(&n, &p, c, c->hi_ok, &now);
        }
        TEST_ASSERT_EQUAL_UINT32(refused, n.rej[NODE_REJ_INVALID]);
        TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
    }
}

static void test_config_unknown_parameter_is_refused(void)
{
    node_t n;
    peer_t p;
    start_driving(&n, &p, cfg_lockstep());
    static motion_t before_motion;
    motion_params_t before_cfg;
    memcpy(&before_motion, &n.motion, sizeof before_motion);
    memcpy(&before_cfg, &n.cfg.motion, sizeof before_cfg);
    /* Every id outside the value table, 0 and 255 included, with a value that any
     * parameter would accept (0.0625). */
    uint32_t unknown = 0;
    for (unsigned id = 0; id < 256u; id++) {
        bool known = false;
        for (size_t i = 0; i < N_CFG_CASES; i++) {
            known = known || CFG_CASES[i].id == id;
        }
        if (known) {
            continue;
        }
        send_config(&n, &p, (uint8_t)id, 4096);
        unknown++;
        TEST_ASSERT_EQUAL_UINT32(unknown, n.rej[NODE_REJ_INVALID]);
    }
    TEST_ASSERT_EQUAL_UINT32(256u - 19u, unknown);
    TEST_ASSERT_EQUAL_MEMORY(&before_cfg, &n.cfg.motion, sizeof before_cfg);
    TEST_ASSERT_EQUAL_MEMORY(&before_motion, &n.motion, sizeof before_motion);
    uint32_t now = 0;
    TEST_ASSERT_EQUAL_UINT8(unknown, diag_rej_invalid(&n, &now));
    /* A known parameter in a frame with a bad CRC is not applied either. */
    struct owmr_config_cmd_t m = {.param = OWMR_CONFIG_PARAM_V_MAX, .value = 81920};
    uint8_t b[8];
    (void)owmr_config_cmd_pack(b, &m, sizeof b);
    (void)e2e_tx_protect(&p.config, b);
    b[OWMR_CONFIG_CMD_LENGTH - 1u] ^= 0x01u;
    node_rx(&n, OWMR_CONFIG_CMD_ID(N1), OWMR_CONFIG_CMD_LENGTH, b, 0);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_CRC]);
    TEST_ASSERT_EQUAL_MEMORY(&before_cfg, &n.cfg.motion, sizeof before_cfg);
    /* The robot keeps going. */
    plant_step(&n, &p, true, true, 0);
    int16_t s[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_TRUE(peak_abs(s) > 0);
}

/* ---- VelFf: feed-forward latch and the commander timeout ---------------------- */

static void pack_vel_ff(uint8_t b[8], int16_t vx, int16_t vy, int16_t omega)
{
    struct owmr_vel_ff_t m = {.vx = vx, .vy = vy, .omega = omega};
    TEST_ASSERT_EQUAL_INT(OWMR_VEL_FF_LENGTH, owmr_vel_ff_pack(b, &m, 8));
}

/* Raw units of the DBC: 0.001 m/s and 0.001 rad/s. */
static void send_vel_ff(node_t *n, peer_t *p, int16_t vx, int16_t vy, int16_t omega, uint32_t now)
{
    uint8_t b[8];
    pack_vel_ff(b, vx, vy, omega);
    send(n, &p->ff, OWMR_VEL_FF_ID(p->node), b, now);
}

static void assert_ff(fx_t vx, fx_t vy, fx_t wz, const node_t *n)
{
    TEST_ASSERT_EQUAL_INT32(vx, n->ff.vx);
    TEST_ASSERT_EQUAL_INT32(vy, n->ff.vy);
    TEST_ASSERT_EQUAL_INT32(wz, n->ff.wz);
}

/* With the setpoint at the pose (0, 0, 0) the controllers output 0, so the wheels
 * carry the feed-forward vx = 0.25 m/s alone. The default layout has the wheels at
 * 45, 135, 225, 315 degrees, r = 0.05 m: w_i = -sin(alpha_i) vx / r =
 * -+0.70711 * 5 = -+3.5355 rad/s = -+1767.8 raw of 0.002 rad/s. Within 2 raw: the
 * Q16.16 kinematics (MOTION_WHEEL_ERR_BOUND allows 10) and the WheelCmd rounding. */
static void assert_wheels_carry_ff(const char *when)
{
    int16_t s[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    const int16_t want[4] = {-1768, -1768, 1768, 1768};
    for (int i = 0; i < 4; i++) {
        TEST_ASSERT_INT16_WITHIN_MESSAGE(2, want[i], s[i], when);
    }
}

static void assert_wheels_zero(const char *when)
{
    int16_t s[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_INT_MESSAGE(0, peak_abs(s), when);
}

static void steps(node_t *n, peer_t *p, int k)
{
    for (int i = 0; i < k; i++) {
        plant_step(n, p, true, true, 0);
    }
}

/* The feed-forward is latched until replaced, and discarded with the setpoint by
 * a commander timeout and by every state change (docs/firmware-node.md). So it
 * stays through a disable and enable and a new setpoint, and goes with an NMT
 * stop: after the start it is 0 until a VelFf brings it again. */
static void test_vel_ff_latched_until_replaced(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 0, 0, 0, 1, 0);
    /* World units to Q16.16 by the DBC's scale 0.001: 250 -> 0.25 * 65536 = 16384;
     * -100 -> -6553.6 -> -6554; 300 -> 19660.8 -> 19661 (rounded half away). */
    send_vel_ff(&n, &p, 250, -100, 300, 0);
    assert_ff(16384, -6554, 19661, &n);
    send_vel_ff(&n, &p, 250, 0, 0, 0);
    assert_ff(16384, 0, 0, &n);
    steps(&n, &p, 40); /* 13 steps of the 2 m/s^2 limit to 0.25 m/s */
    assert_wheels_carry_ff("driving");
    /* NMT stop: wheels ramped to 0, the feed-forward and setpoint discarded... */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP, N1, 0);
    assert_ff(0, 0, 0, &n);
    TEST_ASSERT_FALSE(n.sp_valid);
    /* ...and refused while STOPPED (counted), so nothing waits for the start. */
    send_vel_ff(&n, &p, 250, 0, 0, 0);
    assert_ff(0, 0, 0, &n);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_INVALID]);
    n.rej[NODE_REJ_INVALID] = 0;
    steps(&n, &p, 100);
    TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
    assert_wheels_zero("stopped");
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START, N1, 0);
    steps(&n, &p, 40);
    assert_wheels_zero("after NMT start, nothing latched");
    send_setpoint(&n, &p, 0, 0, 0, 5, 0);
    send_vel_ff(&n, &p, 250, 0, 0, 0);
    steps(&n, &p, 40);
    assert_wheels_carry_ff("after NMT start, a new setpoint and VelFf");
    /* The same across a disable and enable. */
    send_mode(&n, &p, 0, 0, 0, 0, 0);
    steps(&n, &p, 100);
    assert_wheels_zero("disabled");
    send_mode(&n, &p, 0, 1, 0, 0, 0);
    steps(&n, &p, 40);
    assert_wheels_carry_ff("enabled again");
    /* A new setpoint does not replace it. */
    send_setpoint(&n, &p, 0, 0, 0, 2, 0);
    steps(&n, &p, 5);
    assert_ff(16384, 0, 0, &n);
    assert_wheels_carry_ff("new setpoint");
    /* A VelFf does. */
    send_vel_ff(&n, &p, 0, 0, 0, 0);
    assert_ff(0, 0, 0, &n);
    steps(&n, &p, 40);
    assert_wheels_zero("replaced by 0");
    TEST_ASSERT_FALSE(n.stopping);
    TEST_ASSERT_EQUAL_UINT32(0, n.rej[NODE_REJ_INVALID]);
}

/* The commander timeout discards the feed-forward with the setpoint; the new
 * setpoint that resumes does not bring it back. So does an e-stop. */
static void test_vel_ff_zeroed_by_commander_timeout(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 0, 0, 0, 1, 0);
    send_vel_ff(&n, &p, 250, 0, 0, 0);
    steps(&n, &p, 40);
    assert_wheels_carry_ff("driving");
    p.hb_every = 0;
    int k = 0;
    while (!n.stopping) {
        plant_step(&n, &p, true, true, 0);
        TEST_ASSERT_TRUE(++k <= 50);
    }
    assert_ff(0, 0, 0, &n);
    TEST_ASSERT_FALSE(n.sp_valid);
    steps(&n, &p, 100);
    assert_wheels_zero("controlled stop");
    send_setpoint(&n, &p, 0, 0, 0, 2, 0);
    TEST_ASSERT_FALSE(n.stopping);
    steps(&n, &p, 40);
    assert_ff(0, 0, 0, &n);
    assert_wheels_zero("resumed without the old feed-forward");
    /* An e-stop discards it too; after the reset a new setpoint drives without it. */
    p.hb_every = 10;
    send_vel_ff(&n, &p, 250, 0, 0, 0);
    steps(&n, &p, 40);
    assert_wheels_carry_ff("before the e-stop");
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    assert_ff(0, 0, 0, &n);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START, N1, 0);
    send_setpoint(&n, &p, 0, 0, 0, 3, 0);
    steps(&n, &p, 40);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    assert_wheels_zero("after e-stop and reset");
}

/* Lockstep: only a latched setpoint or a heartbeat refreshes T_cmd (50 control
 * periods); a valid VelFf every 10 periods does not keep the robot alive. */
static void test_vel_ff_does_not_refresh_the_commander_timeout(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    p.hb_every = 0;
    send_hb(&n, &p, 0);
    const uint32_t last = n.steps;
    for (int k = 0; k < 49; k++) {
        if (k % 10 == 0) {
            send_vel_ff(&n, &p, 0, 0, 0, 0);
        }
        plant_step(&n, &p, true, true, 0);
        TEST_ASSERT_FALSE(n.stopping);
    }
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_EQUAL_UINT32(last + 50u, n.steps);
    /* A latched setpoint does refresh it. */
    send_setpoint(&n, &p, 1000, 0, 0, 7, 0);
    TEST_ASSERT_FALSE(n.stopping);
    const uint32_t latched = n.steps;
    for (int k = 0; k < 49; k++) {
        plant_step(&n, &p, true, true, 0);
        TEST_ASSERT_FALSE(n.stopping);
    }
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_EQUAL_UINT32(latched + 50u, n.steps);
}

/* Lockstep: VelFf frames with a bad CRC, a repeated counter, a wrong DLC, a jump
 * and each value out of the DBC's range (-32768 raw, below -32.767) are refused,
 * counted and change no feed-forward; T_cmd trips exactly 50 periods after the
 * last heartbeat. */
static void test_invalid_vel_ff_is_refused_and_does_not_refresh(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    p.hb_every = 0;
    uint8_t good[8];
    pack_vel_ff(good, 100, 0, 0);
    (void)e2e_tx_protect(&p.ff, good);
    send_hb(&n, &p, 0);
    node_rx(&n, OWMR_VEL_FF_ID(N1), OWMR_VEL_FF_LENGTH, good, 0);
    const uint32_t last = n.steps;
    const uint8_t c0 = (uint8_t)((p.ff.counter + 15u) % 16u); /* the accepted counter */
    const fx_t ff_vx = 6554;                                  /* 100 * 65.536 = 6553.6 */
    assert_ff(ff_vx, 0, 0, &n);
    uint8_t b[8];
    for (int k = 1; k < 50; k++) {
        switch (k) {
        case 5: /* bad CRC */
            pack_vel_ff(b, 2000, 0, 0);
            (void)e2e_tx_protect(&p.ff, b);
            b[OWMR_VEL_FF_LENGTH - 1u] ^= 0x10u;
            node_rx(&n, OWMR_VEL_FF_ID(N1), OWMR_VEL_FF_LENGTH, b, 0);
            break;
        case 10: /* the accepted frame again */
            node_rx(&n, OWMR_VEL_FF_ID(N1), OWMR_VEL_FF_LENGTH, good, 0);
            break;
        case 15: /* a valid frame cut to 7 bytes */
            pack_vel_ff(b, 2000, 0, 0);
            (void)e2e_tx_protect(&p.ff, b);
            node_rx(&n, OWMR_VEL_FF_ID(N1), OWMR_VEL_FF_LENGTH - 1u, b, 0);
            break;
        case 20: /* counter 5 past the accepted one */
            p.ff.counter = (uint8_t)((c0 + 5u) % 16u);
            send_vel_ff(&n, &p, 2000, 0, 0, 0);
            break;
        case 25: /* E2E valid (consecutive to the jump), values out of range */
            send_vel_ff(&n, &p, -32768, 0, 0, 0);
            break;
        case 30:
            send_vel_ff(&n, &p, 0, -32768, 0, 0);
            break;
        case 35:
            send_vel_ff(&n, &p, 0, 0, -32768, 0);
            break;
        default:
            break;
        }
        assert_ff(ff_vx, 0, 0, &n);
        plant_step(&n, &p, true, true, 0);
        TEST_ASSERT_FALSE(n.stopping);
    }
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_EQUAL_UINT32(last + 50u, n.steps);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_CRC]);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_REPEAT]);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_DLC]);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_JUMP]);
    TEST_ASSERT_EQUAL_UINT32(3, n.rej[NODE_REJ_INVALID]);
}

/* Real time: T_cmd (500 ms of wall clock) runs from the latched setpoint; a valid
 * VelFf does not move it, nor does one with a bad CRC or a value out of range. */
static void test_realtime_vel_ff_does_not_refresh_the_commander_timeout(void)
{
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 1000, 0, 0, 1, 300);
    send_vel_ff(&n, &p, 100, 0, 0, 500); /* no refresh: the stop comes at 800 */
    node_poll(&n, 600);
    TEST_ASSERT_FALSE(n.stopping);
    uint8_t b[8];
    pack_vel_ff(b, 100, 0, 0);
    (void)e2e_tx_protect(&p.ff, b);
    b[OWMR_VEL_FF_LENGTH - 1u] ^= 0x01u;
    node_rx(&n, OWMR_VEL_FF_ID(N1), OWMR_VEL_FF_LENGTH, b, 700);
    p.ff.counter = (uint8_t)((p.ff.counter + 15u) % 16u); /* the next valid counter */
    send_vel_ff(&n, &p, 0, -32768, 0, 750);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_CRC]);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_INVALID]);
    node_poll(&n, 799);
    TEST_ASSERT_FALSE(n.stopping);
    node_poll(&n, 800);
    TEST_ASSERT_TRUE(n.stopping);
    assert_ff(0, 0, 0, &n);
}

/* docs/firmware-node.md: T_cmd is refreshed by a *valid* setpoint half, and a
 * rejected frame changes nothing. A half with x out of the DBC's range (301 m)
 * is refused and must not keep the watchdog alive. */
static void test_refused_setpoint_half_does_not_refresh(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    p.hb_every = 0;
    send_hb(&n, &p, 0);
    const uint32_t last = n.steps;
    struct owmr_pose_sp_pos_t a = {.x = 301000, .y = 0, .setpoint_id = 5};
    uint8_t b[8];
    for (int k = 1; k < 50; k++) {
        if (k % 10 == 0) {
            (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
            send(&n, &p.sp_pos, OWMR_POSE_SP_POS_ID(N1), b, 0);
        }
        plant_step(&n, &p, true, true, 0);
        TEST_ASSERT_FALSE(n.stopping);
    }
    TEST_ASSERT_EQUAL_UINT32(4, n.rej[NODE_REJ_INVALID]);
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_EQUAL_UINT32(last + 50u, n.steps);
}

/* An e-stop is cleared only by a ModeCmd reset, never by NMT alone: a broadcast
 * NMT reset node restarts the application (boot-up heartbeat) but the E-STOP and
 * its fault bit stay, even with autostart; the reset goes to PRE-OPERATIONAL. */
static void test_nmt_reset_node_keeps_estop(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    send_nmt(&n, &p, 0x82, 1, 0); /* reset communication keeps the latch */
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    drain(&n);
    send_nmt(&n, &p, 0x81, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_ESTOP) != 0);
    TEST_ASSERT_EQUAL_UINT32(0, n.steps); /* the application did restart */
    drain(&n);
    TEST_ASSERT_EQUAL_HEX8(0x00, find_id(OWMR_HB_FW_ID(N1))->data[0]); /* boot-up heartbeat */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    plant_step(&n, &p, true, true, 0);
    int16_t s[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    TEST_ASSERT_EQUAL_UINT8(NODE_ESTOP, state);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT8(0, n.faults & NODE_FAULT_ESTOP);
}

static void test_realtime_sync_counter_overruns_and_errors(void)
{
    node_config_t c;
    node_default_config(&c);
    c.node_id = 5;
    node_t n;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n);
    TEST_ASSERT_EQUAL_INT(1, count_id(OWMR_HB_FW_ID(5)));
    for (int k = 1; k <= 481; k++) {
        (void)node_tick(&n, 0);
        drain(&n);
        TEST_ASSERT_EQUAL_HEX16(OWMR_SYNC_ID, out[0].id);
        TEST_ASSERT_EQUAL_UINT8((uint8_t)((k - 1) % 240 + 1), out[0].data[0]);
    }
    /* A foreign Sync in real-time mode runs no step. */
    uint8_t s7 = 7;
    node_rx(&n, OWMR_SYNC_ID, 1, &s7, 0);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, nout);
    node_overrun(&n, 3);
    node_tx_dropped(&n, 2);
    node_can_error(&n, NODE_CANERR_BUSOFF, 0);
    (void)node_tick(&n, 0);
    drain(&n);
    struct owmr_fw_status_t st = last_status();
    TEST_ASSERT_EQUAL_UINT16(3, st.overruns);
    TEST_ASSERT_EQUAL_UINT8(2, st.tx_drops);
    TEST_ASSERT_EQUAL_UINT8(NODE_FAULT_OVERRUN | NODE_FAULT_TX_DROP | NODE_FAULT_CAN_ERROR,
                            st.faults);
    TEST_ASSERT_EQUAL_UINT32(1, n.can_errors);
    TEST_ASSERT_EQUAL_INT(1, count_id(OWMR_EMCY_FW_ID(5))); /* EMCY of node 5 */
    /* A reset clears the sticky report bits (the counters stay). */
    peer_t p;
    peer_init(&p); /* node 1's frames: node 5 ignores them */
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_NOT_EQUAL(0, n.faults);
    peer_init_node(&p, 5);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_EQUAL_UINT8(0, n.faults);
    TEST_ASSERT_EQUAL_UINT32(3, n.overruns);
    /* Every received identifier follows the node id, the consumed heartbeat too. */
    uint16_t ids[32];
    uint8_t k = node_rx_ids(&n, ids, 32);
    TEST_ASSERT_EQUAL_UINT8(NODE_RX_ID_COUNT + 1, k);
    int seen = 0;
    for (int i = 0; i < k; i++) {
        seen += ids[i] == OWMR_HB_CMD_ID(5);
        TEST_ASSERT_NOT_EQUAL(OWMR_HB_CMD_ID(N1), ids[i]);
        TEST_ASSERT_TRUE(ids[i] == OWMR_SYNC_ID || ids[i] == OWMR_NMT_ID ||
                         OWMR_FRAME_NODE(ids[i]) == 5u);
    }
    TEST_ASSERT_EQUAL_INT(1, seen);
}

static void test_outbox_overflow_is_counted(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    for (int k = 0; k < 10; k++) { /* 9+ frames per step, never drained */
        send_sync(&n, &p);
    }
    TEST_ASSERT_EQUAL_UINT8(NODE_OUTBOX_LEN, n.out_len);
    TEST_ASSERT_TRUE(n.tx_drops > 0);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_TX_DROP) != 0);
}

/* The whole path, frames in and out, against a double-precision kinematic
 * plant written here: (0,0,0) -> (12 m, 11 m, 2 pi / 3), as in the paper. */
static void closed_loop(motion_ctrl_t ctrl, double *pos_err, double *head_err)
{
    node_config_t c = cfg_lockstep();
    c.motion.ctrl = ctrl;
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    const double r = n.cfg.motion.kin.wheel_radius_m / 65536.0,
                 R = n.cfg.motion.kin.mount_radius_m / 65536.0;
    double al[4];
    for (int i = 0; i < 4; i++) {
        al[i] = n.cfg.motion.kin.alpha[i] / 65536.0;
    }
    send_setpoint(&n, &p, 12000, 11000, 2094, 1, 0);
    double x = 0, y = 0, th = 0;
    const double dt = 0.01;
    for (int k = 0; k < 4000; k++) {
        send_wheel_fb(&n, &p, 0);
        send_pose_fb(&n, &p, (int32_t)lround(x * 1000), (int32_t)lround(y * 1000),
                     (int16_t)lround(atan2(sin(th), cos(th)) * 1000), 0);
        send_sync(&n, &p);
        drain(&n);
        int16_t s[4];
        uint8_t sync, state;
        TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
        TEST_ASSERT_EQUAL_UINT8(p.sync, sync);
        double vxb = 0, vyb = 0, wz = 0;
        for (int i = 0; i < 4; i++) {
            double w = s[i] * 0.002;
            vxb += -sin(al[i]) * w * r / 2;
            vyb += cos(al[i]) * w * r / 2;
            wz += w * r / (4 * R);
        }
        x += (cos(th) * vxb - sin(th) * vyb) * dt;
        y += (sin(th) * vxb + cos(th) * vyb) * dt;
        th += wz * dt;
    }
    printf("closed loop %s: final (%.4f, %.4f, %.4f)\n", ctrl == MOTION_CTRL_BLS ? "bls" : "pid", x,
           y, th);
    *pos_err = hypot(12.0 - x, 11.0 - y);
    *head_err = fabs(atan2(sin(2.0943951 - th), cos(2.0943951 - th)));
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT32(0, n.rej[NODE_REJ_CRC] + n.rej[NODE_REJ_REPEAT] +
                                    n.rej[NODE_REJ_JUMP] + n.rej[NODE_REJ_DLC] +
                                    n.rej[NODE_REJ_INVALID]);
}

/* ---- the API's edges ----------------------------------------------------------- */

static const struct owmr_emcy_fw_t *last_emcy(struct owmr_emcy_fw_t *e)
{
    const node_frame_t *em = NULL;
    for (int i = 0; i < nout; i++) {
        em = out[i].id == OWMR_EMCY_FW_ID(N1) ? &out[i] : em;
    }
    TEST_ASSERT_NOT_NULL(em);
    TEST_ASSERT_EQUAL_INT(0, owmr_emcy_fw_unpack(e, em->data, em->dlc));
    return e;
}

/* Every bound of node.h's configuration: one past it is refused, the bound
 * itself accepted. */
static void test_config_bounds(void)
{
    node_t n;
    node_config_t c;
    uint32_t *u32[] = {&c.cmd_timeout_ms, &c.heartbeat_ms, &c.diag_ms};
    for (unsigned i = 0; i < sizeof u32 / sizeof u32[0]; i++) {
        node_default_config(&c);
        *u32[i] = 0;
        TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
        *u32[i] = 1;
        TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    }
    node_default_config(&c);
    c.fb_timeout_steps = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    node_default_config(&c);
    c.rate_hz = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_INT32(FX_ONE, n.cfg.motion.dt);
    node_default_config(&c);
    c.status_every = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    c.status_every = 1000;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    c.status_every = 1001;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    node_default_config(&c);
    c.telemetry_every = 1000;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    c.telemetry_every = 1001;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    node_default_config(&c);
    c.stop_decel = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
    c.stop_decel = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, node_init(&n, NULL, 0));
    /* T_cmd in control periods rounds up: 500 ms at 100 Hz is 50, 1 ms one
     * period, 15 ms two. */
    node_default_config(&c);
    c.cmd_timeout_ms = 500;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_UINT32(50, n.cmd_timeout_steps);
    c.cmd_timeout_ms = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_UINT32(1, n.cmd_timeout_steps);
    c.cmd_timeout_ms = 15;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_UINT32(2, n.cmd_timeout_steps);
    /* FwStatus every N steps, forced to every step in lockstep only. */
    c.status_every = 5;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_UINT16(5, n.cfg.status_every);
    c.lockstep = true;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_UINT16(1, n.cfg.status_every);
}

/* In real time, FwStatus and the telemetry come every status_every and
 * telemetry_every steps, and each tick sends a Sync counting 1..240. */
static void test_realtime_status_and_telemetry_periods(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    c.status_every = 5;
    c.telemetry_every = 3;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n);
    for (uint32_t k = 1; k <= 30; k++) {
        TEST_ASSERT_EQUAL_INT(FW_OK, node_tick(&n, 10u * k));
        drain(&n);
        TEST_ASSERT_EQUAL_INT(k % 5u == 0u ? 1 : 0, count_id(OWMR_FW_STATUS_ID(N1)));
        TEST_ASSERT_EQUAL_INT(k % 3u == 0u ? 1 : 0, count_id(OWMR_TELEM_ERR_ID(N1)));
        const node_frame_t *sy = find_id(OWMR_SYNC_ID);
        TEST_ASSERT_NOT_NULL(sy);
        TEST_ASSERT_EQUAL_UINT8(k, sy->data[0]);
    }
    /* The Sync counter wraps from 240 to 1. */
    n.sync_counter = OWMR_SYNC_COUNTER_RAW_MAX;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_tick(&n, 400));
    drain(&n);
    TEST_ASSERT_EQUAL_UINT8(OWMR_SYNC_COUNTER_RAW_MIN, find_id(OWMR_SYNC_ID)->data[0]);
    /* No telemetry when telemetry_every is 0. */
    c.telemetry_every = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    for (uint32_t k = 1; k <= 10; k++) {
        TEST_ASSERT_EQUAL_INT(FW_OK, node_tick(&n, 10u * k));
    }
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_TELEM_ERR_ID(N1)));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, node_tick(NULL, 0));
    c.lockstep = true;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_INT(FW_EPERM, node_tick(&n, 0));
}

/* FwDiag goes out every diag_ms, the heartbeat every heartbeat_ms, both
 * on the wall clock of node_poll. */
static void test_poll_diag_and_heartbeat_periods(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.diag_ms = 200;
    c.heartbeat_ms = 300;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 1000));
    drain(&n);
    node_poll(&n, 1199);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_FW_DIAG_ID(N1)));
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_HB_FW_ID(N1)));
    node_poll(&n, 1200);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(1, count_id(OWMR_FW_DIAG_ID(N1)));
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_HB_FW_ID(N1)));
    node_poll(&n, 1300);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_FW_DIAG_ID(N1)));
    TEST_ASSERT_EQUAL_INT(1, count_id(OWMR_HB_FW_ID(N1)));
    node_poll(&n, 1400);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(1, count_id(OWMR_FW_DIAG_ID(N1)));
    node_poll(NULL, 0);
}

/* CANopen's error register: generic for every error, plus the
 * communication bit for the 0x8xxx codes, nothing for the reset. */
static void test_emcy_error_register(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n);
    peer_t p;
    peer_init(&p);
    struct owmr_emcy_fw_t e;
    node_can_error(&n, NODE_CANERR_PASSIVE, 1);
    drain(&n);
    last_emcy(&e);
    TEST_ASSERT_EQUAL_HEX16(0x8120, e.error_code);
    TEST_ASSERT_EQUAL_HEX8(OWMR_ERROR_REGISTER_BIT_GENERIC | OWMR_ERROR_REGISTER_BIT_COMMUNICATION,
                           e.error_register);
    TEST_ASSERT_EQUAL_UINT32(1, n.can_errors);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_CAN_ERROR) != 0);
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state); /* error passive latches FAULT */
    send_mode(&n, &p, 0, 1, 0, 1, 2);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    drain(&n);
    node_can_error(&n, NODE_CANERR_BUSOFF | NODE_CANERR_PASSIVE, 2);
    drain(&n);
    last_emcy(&e);
    TEST_ASSERT_EQUAL_HEX16(0x8140, e.error_code);
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    node_can_error(&n, NODE_CANERR_OTHER, 3);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_EMCY_FW_ID(N1)));
    TEST_ASSERT_EQUAL_UINT32(3, n.can_errors);
    /* No flags: nothing happened. */
    node_can_error(&n, 0, 4);
    TEST_ASSERT_EQUAL_UINT32(3, n.can_errors);
    node_can_error(NULL, NODE_CANERR_BUSOFF, 5);
    send_mode(&n, &p, 0, 1, 0, 1, 5);
    drain(&n);

    /* An e-stop (0xFF20) is a generic error only; its reset is 0x0000 with
     * an empty register. */
    send_mode(&n, &p, 0, 1, 1, 0, 6);
    drain(&n);
    last_emcy(&e);
    TEST_ASSERT_EQUAL_HEX16(0xFF20, e.error_code);
    TEST_ASSERT_EQUAL_HEX8(OWMR_ERROR_REGISTER_BIT_GENERIC, e.error_register);
    send_mode(&n, &p, 0, 1, 0, 1, 7);
    drain(&n);
    last_emcy(&e);
    TEST_ASSERT_EQUAL_HEX16(0x0000, e.error_code);
    TEST_ASSERT_EQUAL_HEX8(0, e.error_register);
}

/* What the node listens to: Sync first, then each receive slot's
 * identifier, cut at max; no counts without a node or a buffer. */
static void test_rx_ids(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    uint16_t ids[NODE_RX_ID_COUNT + 4];
    memset(ids, 0, sizeof ids);
    TEST_ASSERT_EQUAL_UINT8(NODE_RX_ID_COUNT + 1u,
                            node_rx_ids(&n, ids, (uint8_t)(NODE_RX_ID_COUNT + 4u)));
    TEST_ASSERT_EQUAL_HEX16(OWMR_SYNC_ID, ids[0]);
    for (unsigned i = 0; i < NODE_RX_ID_COUNT; i++) {
        TEST_ASSERT_EQUAL_HEX16(n.rx_id[i], ids[i + 1u]);
    }
    TEST_ASSERT_EQUAL_HEX16(0, ids[NODE_RX_ID_COUNT + 1u]);
    TEST_ASSERT_EQUAL_UINT8(1, node_rx_ids(&n, ids, 1));
    TEST_ASSERT_EQUAL_UINT8(0, node_rx_ids(&n, ids, 0));
    TEST_ASSERT_EQUAL_UINT8(0, node_rx_ids(NULL, ids, 8));
    TEST_ASSERT_EQUAL_UINT8(0, node_rx_ids(&n, NULL, 8));
    /* Frames to no node are ignored without a crash. */
    const uint8_t sync = 1;
    node_rx(NULL, OWMR_SYNC_ID, 1, &sync, 0);
}

/* The state names of docs/firmware-node.md's table. */
static void test_state_names(void)
{
    TEST_ASSERT_EQUAL_STRING("BOOT", node_state_name(NODE_BOOT));
    TEST_ASSERT_EQUAL_STRING("PRE-OPERATIONAL", node_state_name(NODE_PRE_OPERATIONAL));
    TEST_ASSERT_EQUAL_STRING("OPERATIONAL", node_state_name(NODE_OPERATIONAL));
    TEST_ASSERT_EQUAL_STRING("STOPPED", node_state_name(NODE_STOPPED));
    TEST_ASSERT_EQUAL_STRING("FAULT", node_state_name(NODE_FAULT));
    TEST_ASSERT_EQUAL_STRING("E-STOP", node_state_name(NODE_ESTOP));
}

/* FwStatus reports the enable flag as it is, and overruns or drops of
 * zero change nothing. */
static void test_status_reports_enable(void)
{
    node_t n;
    peer_t p;
    node_config_t c = cfg_lockstep();
    start_driving(&n, &p, c);
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_EQUAL_UINT8(1, last_status().enabled);
    TEST_ASSERT_EQUAL_UINT8(1, last_status().setpoint_valid);
    send_mode(&n, &p, 0, 0, 0, 0, 0);
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_EQUAL_UINT8(0, last_status().enabled);
    node_overrun(&n, 0);
    node_tx_dropped(&n, 0);
    TEST_ASSERT_EQUAL_UINT8(0, n.faults & (NODE_FAULT_OVERRUN | NODE_FAULT_TX_DROP));
}

/* ---- latches, NMT and the step's conditions ------------------------------------------- */

static void send_sp_pos(node_t *n, peer_t *p, int32_t x_mm, uint8_t id)
{
    struct owmr_pose_sp_pos_t a = {.x = x_mm, .y = 0, .setpoint_id = id};
    uint8_t b[8];
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    send(n, &p->sp_pos, OWMR_POSE_SP_POS_ID(p->node), b, 0);
}

static void send_sp_head(node_t *n, peer_t *p, uint8_t id)
{
    struct owmr_pose_sp_head_t h = {.theta = 0, .setpoint_id = id};
    uint8_t b[8];
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    send(n, &p->sp_head, OWMR_POSE_SP_HEAD_ID(p->node), b, 0);
}

/* A half is used once: after a setpoint latched, a lone half with the same
 * id waits for its partner; a half pending when an e-stop discards the
 * setpoint is gone with it. */
static void test_setpoint_halves_are_used_once(void)
{
    node_t n;
    peer_t p;
    node_config_t c = cfg_lockstep();
    start_driving(&n, &p, c);
    TEST_ASSERT_TRUE(n.sp_valid);
    TEST_ASSERT_EQUAL_INT32(FX(1.0), n.sp.x);
    send_sp_pos(&n, &p, 2000, 1);
    TEST_ASSERT_EQUAL_INT32(FX(1.0), n.sp.x);
    send_sp_head(&n, &p, 1);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), n.sp.x);

    send_sp_pos(&n, &p, 3000, 2);
    send_mode(&n, &p, 0, 1, 1, 0, 0); /* e-stop */
    send_mode(&n, &p, 0, 1, 0, 1, 0); /* reset */
    TEST_ASSERT_FALSE(n.sp_valid);
    send_sp_head(&n, &p, 2);
    TEST_ASSERT_FALSE(n.sp_valid);
    send_sp_head(&n, &p, 3);
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    send_sp_pos(&n, &p, 3000, 3);
    TEST_ASSERT_FALSE(n.sp_valid);
}

/* The pose feedback latches only when both halves carry one sample id. */
static void test_pose_feedback_needs_both_halves(void)
{
    node_t n;
    node_config_t c = cfg_lockstep();
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    struct owmr_pose_fb_pos_t a = {.x = 1500, .y = -250, .sample_id = 7};
    struct owmr_pose_fb_head_t h = {.theta = 100, .sample_id = 8};
    uint8_t b[8];
    (void)owmr_pose_fb_pos_pack(b, &a, sizeof b);
    send(&n, &p.pfb_pos, OWMR_POSE_FB_POS_ID(N1), b, 0);
    TEST_ASSERT_FALSE(n.pose_valid);
    (void)owmr_pose_fb_head_pack(b, &h, sizeof b);
    send(&n, &p.pfb_head, OWMR_POSE_FB_HEAD_ID(N1), b, 0);
    TEST_ASSERT_FALSE(n.pose_valid);
    h.sample_id = 7;
    (void)owmr_pose_fb_head_pack(b, &h, sizeof b);
    send(&n, &p.pfb_head, OWMR_POSE_FB_HEAD_ID(N1), b, 0);
    TEST_ASSERT_TRUE(n.pose_valid);
    TEST_ASSERT_INT32_WITHIN(1, FX(1.5), n.pose.x);
    TEST_ASSERT_INT32_WITHIN(1, FX(-0.25), n.pose.y);
    TEST_ASSERT_INT32_WITHIN(1, FX(0.1), n.pose.theta);
    /* Wheel feedback keeps each channel's encoder count. */
    send_wheel_fb(&n, &p, 0);
    for (int i = 0; i < 4; i++) {
        TEST_ASSERT_EQUAL_UINT32(100, n.encoder[i]);
    }
}

/* NMT to another node id, lower or higher, is ignored; while latched,
 * start, stop and pre-operational are refused. */
static void test_nmt_addressing_and_latched_refusals(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.node_id = 5;
    peer_t p;
    peer_init_node(&p, 5);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 4, 1);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 6, 2);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 5, 3);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    send_mode(&n, &p, 0, 1, 1, 0, 4);
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    const uint32_t before = n.rej[NODE_REJ_INVALID];
    const uint8_t cmds[] = {OWMR_NMT_COMMAND_START_CHOICE, OWMR_NMT_COMMAND_STOP_CHOICE,
                            OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL_CHOICE};
    for (unsigned i = 0; i < sizeof cmds; i++) {
        send_nmt(&n, &p, cmds[i], 5, 5u + i);
        TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
        TEST_ASSERT_EQUAL_UINT32(before + i + 1u, n.rej[NODE_REJ_INVALID]);
    }
}

/* NMT reset communication: a boot-up heartbeat, then OPERATIONAL with
 * autostart and PRE-OPERATIONAL without; not a refusal. */
static void test_nmt_reset_communication(void)
{
    for (int autostart = 0; autostart < 2; autostart++) {
        node_t n;
        node_config_t c;
        node_default_config(&c);
        c.autostart = autostart != 0;
        peer_t p;
        peer_init(&p);
        TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
        send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 1);
        TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
        drain(&n);
        send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE, 0, 2);
        drain(&n);
        const node_frame_t *hb = find_id(OWMR_HB_FW_ID(N1));
        TEST_ASSERT_NOT_NULL(hb);
        TEST_ASSERT_EQUAL_HEX8(0x00, hb->data[0]);
        TEST_ASSERT_EQUAL_INT(autostart ? NODE_OPERATIONAL : NODE_PRE_OPERATIONAL, n.state);
        TEST_ASSERT_EQUAL_UINT32(0, n.rej[NODE_REJ_INVALID]);
    }
}

/* Frames lost between two accepted ones add up in lost_frames. */
static void test_lost_frames_add_up(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_hb(&n, &p, 0);
    p.hb.counter = (uint8_t)((p.hb.counter + 1u) % 16u); /* one lost */
    send_hb(&n, &p, 1);
    TEST_ASSERT_EQUAL_UINT32(1, n.lost_frames);
    p.hb.counter = (uint8_t)((p.hb.counter + 1u) % 16u); /* one more */
    send_hb(&n, &p, 2);
    TEST_ASSERT_EQUAL_UINT32(2, n.lost_frames);
}

/* T_cmd is armed only in OPERATIONAL: a latched setpoint with a silent
 * commander does not time out while STOPPED, and times out at the first
 * step back in OPERATIONAL. */
static void test_commander_timeout_only_in_operational(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    p.hb_every = 0;
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 0);
    for (uint32_t k = 0; k < 2u * n.cmd_timeout_steps; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_FALSE(n.stopping);
    TEST_ASSERT_EQUAL_UINT8(0, n.faults & NODE_FAULT_CMD_TIMEOUT);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL_CHOICE, 0, 0);
    for (uint32_t k = 0; k < 2u * n.cmd_timeout_steps; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_FALSE(n.stopping);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 0, 0);
    TEST_ASSERT_FALSE(n.sp_valid); /* the stop discarded the setpoint: nothing to watch */
    for (uint32_t k = 0; k < 2u * n.cmd_timeout_steps; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_FALSE(n.stopping);
    send_setpoint(&n, &p, 1000, 0, 0, 3, 0);
    for (uint32_t k = 0; k < n.cmd_timeout_steps; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_CMD_TIMEOUT) != 0);
    /* An e-stop while stopping ends the controlled stop: the wheels are 0. */
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    TEST_ASSERT_FALSE(n.stopping);
    for (int i = 0; i < 4; i++) {
        TEST_ASSERT_EQUAL_INT32(0, n.wheels[i]);
    }
}

/* The node drives only in OPERATIONAL with every feedback source seen; a
 * wheel never heard of, or PRE-OPERATIONAL, keeps the wheels at 0, and the
 * controller's outputs are not reported then. */
static void test_drives_only_operational_with_all_feedback(void)
{
    int16_t s[4];
    uint8_t sync, state;
    for (int mode = 0; mode < 2; mode++) {
        node_config_t c = cfg_lockstep();
        c.autostart = mode == 0;
        node_t n;
        peer_t p;
        peer_init(&p);
        TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
        send_setpoint(&n, &p, 1000, 0, 0, 1, 0);
        for (int k = 0; k < 20; k++) {
            send_pose_fb(&n, &p, 0, 0, 0, 0);
            for (uint16_t i = 0; i < (mode == 0 ? 3u : 4u); i++) {
                struct owmr_wheel_fb1_t m = {.speed = 0, .encoder = 1};
                uint8_t b[8];
                (void)owmr_wheel_fb1_pack(b, &m, sizeof b);
                send(&n, &p.wfb[i], wheel_fb_id(N1, i), b, 0);
            }
            send_sync(&n, &p);
            drain(&n);
            TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
            TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
            TEST_ASSERT_EQUAL_INT32(0, n.tm.cmd[MOTION_CH_TRANS]);
        }
    }
    /* Driving, then disabled: the outputs go back to 0 in the telemetry. */
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    TEST_ASSERT_TRUE(n.tm.cmd[MOTION_CH_TRANS] > 0);
    /* NMT start while OPERATIONAL changes nothing: the feedback stays. */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 0, 0);
    TEST_ASSERT_TRUE(n.pose_valid);
    send_mode(&n, &p, 0, 0, 0, 0, 0);
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_EQUAL_INT32(0, n.tm.cmd[MOTION_CH_TRANS]);
    TEST_ASSERT_EQUAL_INT32(0, n.tm.mo[MOTION_CH_TRANS]);
    TEST_ASSERT_EQUAL_UINT32(0, n.tm.flags);
}

/* An e-stop needs a valid DLC: a short ModeCmd is refused, however it
 * reads. The default configuration resynchronises E2E after the protocol's
 * silence. */
static void test_estop_needs_the_dlc(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    TEST_ASSERT_EQUAL_UINT32(OWMR_E2E_RESYNC_MS, c.e2e_resync_ms);
    c.autostart = true;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    struct owmr_mode_cmd_t m = {.controller = 0, .enable = 1, .estop = 1, .reset = 0};
    uint8_t b[8];
    (void)owmr_mode_cmd_pack(b, &m, sizeof b);
    (void)e2e_tx_protect(&p.mode, b);
    node_rx(&n, OWMR_MODE_CMD_ID(N1), (uint8_t)(p.mode.dlc - 1u), b, 0);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_DLC]);
}

/* ---- defaults, refusals and telemetry ------------------------------------------- */

/* docs/firmware-node.md's defaults: node 1, 100 Hz, T_cmd 500 ms, T_fb
 * 200 ms = 20 periods, heartbeat 100 ms, E2E resync 1000 ms, stop ramp
 * 40 rad/s^2, status and telemetry every step, PRE-OPERATIONAL at boot. */
static void test_default_config(void)
{
    node_config_t c;
    node_default_config(&c);
    TEST_ASSERT_EQUAL_UINT8(1, c.node_id);
    TEST_ASSERT_FALSE(c.lockstep);
    TEST_ASSERT_FALSE(c.autostart);
    TEST_ASSERT_EQUAL_UINT32(100, c.rate_hz);
    TEST_ASSERT_EQUAL_UINT32(500, c.cmd_timeout_ms);
    TEST_ASSERT_EQUAL_UINT16(20, c.fb_timeout_steps);
    TEST_ASSERT_EQUAL_UINT32(100, c.heartbeat_ms);
    TEST_ASSERT_EQUAL_UINT32(1000, c.e2e_resync_ms);
    TEST_ASSERT_EQUAL_UINT16(1, c.status_every);
    TEST_ASSERT_EQUAL_UINT16(1, c.telemetry_every);
    TEST_ASSERT_EQUAL_INT32(FX(40.0), c.stop_decel);
    node_default_config(NULL);
}

/* A heading half out of its range, or a wheel speed of -32768 (outside
 * +-32767), is refused and counted; the half does not latch. */
static void test_out_of_range_halves_and_wheel_speeds_refused(void)
{
    node_t n;
    node_config_t c = cfg_lockstep();
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_sp_pos(&n, &p, 1000, 4);
    struct owmr_pose_sp_head_t h = {.theta = 4000, .setpoint_id = 4};
    uint8_t b[8];
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    send(&n, &p.sp_head, OWMR_POSE_SP_HEAD_ID(N1), b, 0);
    TEST_ASSERT_FALSE(n.sp_valid);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_INVALID]);
    struct owmr_pose_fb_head_t fh = {.theta = -4000, .sample_id = 0};
    (void)owmr_pose_fb_head_pack(b, &fh, sizeof b);
    send(&n, &p.pfb_head, OWMR_POSE_FB_HEAD_ID(N1), b, 0);
    TEST_ASSERT_EQUAL_UINT32(2, n.rej[NODE_REJ_INVALID]);
    struct owmr_wheel_fb1_t w = {.speed = -32768, .encoder = 5};
    (void)owmr_wheel_fb1_pack(b, &w, sizeof b);
    send(&n, &p.wfb[2], wheel_fb_id(N1, 2), b, 0);
    TEST_ASSERT_EQUAL_UINT32(3, n.rej[NODE_REJ_INVALID]);
    TEST_ASSERT_EQUAL_UINT8(0, n.wheel_seen);
    TEST_ASSERT_EQUAL_UINT32(0, n.encoder[2]);
}

/* In PRE-OPERATIONAL and STOPPED a setpoint latches too (to be driven
 * after an NMT start); a ModeCmd reset outside FAULT/E-STOP keeps it and
 * sends no EMCY. */
/* A setpoint sent in PRE-OPERATIONAL or STOPPED is refused (counted) and never
 * driven to after an NMT start; one latched in OPERATIONAL survives a ModeCmd
 * reset outside FAULT/E-STOP (which only clears report bits). */
static void test_setpoint_refused_before_start_never_driven_to(void)
{
    node_t n;
    node_config_t c = cfg_lockstep();
    c.autostart = false;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    send_setpoint(&n, &p, 500, 0, 0, 1, 0);
    TEST_ASSERT_FALSE(n.sp_valid);
    TEST_ASSERT_FALSE(n.sp_latch.have_pos || n.sp_latch.have_head);
    TEST_ASSERT_EQUAL_UINT32(2, n.rej[NODE_REJ_INVALID]);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 0);
    send_setpoint(&n, &p, 500, 0, 0, 2, 0);
    TEST_ASSERT_EQUAL_UINT32(4, n.rej[NODE_REJ_INVALID]);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 0, 0);
    TEST_ASSERT_FALSE(n.sp_valid);
    for (int k = 0; k < 30; k++) {
        plant_step(&n, &p, true, true, 0);
        int16_t s[4];
        uint8_t sync, state;
        TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
        TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    }
    send_setpoint(&n, &p, 500, 0, 0, 3, 0);
    TEST_ASSERT_TRUE(n.sp_valid);
    drain(&n);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    drain(&n);
    TEST_ASSERT_TRUE(n.sp_valid);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_EMCY_FW_ID(N1)));
}

/* A lone setpoint half that never latches does not refresh T_cmd: 40 periods
 * after the latch a half arrives, and T_cmd still trips 50 periods after the
 * latch. */
static void test_lone_setpoint_half_does_not_refresh_the_commander_timeout(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    p.hb_every = 0;
    send_setpoint(&n, &p, 1000, 0, 0, 2, 0);
    for (int k = 0; k < 40; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    send_sp_pos(&n, &p, 1000, 9); /* no partner: nothing latches */
    for (int k = 0; k < 9; k++) {
        plant_step(&n, &p, true, true, 0);
        TEST_ASSERT_FALSE(n.stopping);
    }
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.stopping);
}

/* A wheel channel going silent alone sends EMCY 0xFF11; a reset of
 * communication leaves a latched FAULT as it is. */
static void test_wheel_timeout_emcy_and_reset_communication_in_fault(void)
{
    node_config_t c = cfg_lockstep();
    c.fb_timeout_steps = 5;
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    for (int k = 0; k < 10 && n.state == NODE_OPERATIONAL; k++) {
        send_pose_fb(&n, &p, 0, 0, 0, 0);
        for (uint16_t i = 1; i < 4; i++) { /* channel 1 silent */
            struct owmr_wheel_fb1_t m = {.speed = 0, .encoder = 1};
            uint8_t b[8];
            (void)owmr_wheel_fb1_pack(b, &m, sizeof b);
            send(&n, &p.wfb[i], wheel_fb_id(N1, i), b, 0);
        }
        send_sync(&n, &p);
        drain(&n);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    struct owmr_emcy_fw_t e;
    last_emcy(&e);
    TEST_ASSERT_EQUAL_HEX16(0xFF11, e.error_code);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
}

/* TelemV carries the translation channel and TelemW the rotation: driving
 * straight along x at heading 0, SI is 0 for rotation only. With no setpoint
 * the errors read 0 even with a pose. */
static void test_telemetry_channels(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    plant_step(&n, &p, true, true, 0);
    const node_frame_t *v = find_id(OWMR_TELEM_V_ID(N1));
    const node_frame_t *w = find_id(OWMR_TELEM_W_ID(N1));
    TEST_ASSERT_NOT_NULL(v);
    TEST_ASSERT_NOT_NULL(w);
    struct owmr_telem_v_t tv;
    struct owmr_telem_w_t tw;
    TEST_ASSERT_EQUAL_INT(0, owmr_telem_v_unpack(&tv, v->data, v->dlc));
    TEST_ASSERT_EQUAL_INT(0, owmr_telem_w_unpack(&tw, w->data, w->dlc));
    TEST_ASSERT_TRUE(tv.si > 0);
    TEST_ASSERT_EQUAL_UINT16(0, tw.si);

    node_t q;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&q, &c, 0));
    peer_init(&p);
    send_pose_fb(&q, &p, 300, 400, 0, 0);
    send_sync(&q, &p);
    TEST_ASSERT_TRUE(q.pose_valid);
    TEST_ASSERT_EQUAL_INT32(0, q.tm.dist_err);
}

/* ---- reports, re-entries and the controlled stop ------------------------------------- */

/* The heartbeat's NMT state in STOPPED is 0x04 (CANopen), the EMCY carries
 * the node state, FwDiag the CAN error count, and the E-STOP fault bit is
 * set with the others kept. */
static void test_reports_carry_states_and_counts(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n); /* the boot-up message */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 1);
    node_poll(&n, 1000);
    drain(&n);
    const node_frame_t *hb = find_id(OWMR_HB_FW_ID(N1));
    TEST_ASSERT_NOT_NULL(hb);
    TEST_ASSERT_EQUAL_HEX8(OWMR_NMT_STATE_STOPPED, hb->data[0]);
    TEST_ASSERT_EQUAL_UINT8(NODE_STOPPED, hb->data[1]);
    node_can_error(&n, NODE_CANERR_OTHER, 1001);
    node_can_error(&n, NODE_CANERR_OTHER, 1002);
    send_mode(&n, &p, 0, 1, 1, 0, 1003);
    drain(&n);
    struct owmr_emcy_fw_t e;
    last_emcy(&e);
    TEST_ASSERT_EQUAL_UINT8(NODE_ESTOP, e.node_state);
    TEST_ASSERT_EQUAL_UINT8(NODE_FAULT_ESTOP | NODE_FAULT_CAN_ERROR, n.faults);
    node_poll(&n, 5000);
    drain(&n);
    const node_frame_t *dg = find_id(OWMR_FW_DIAG_ID(N1));
    TEST_ASSERT_NOT_NULL(dg);
    struct owmr_fw_diag_t d;
    TEST_ASSERT_EQUAL_INT(0, owmr_fw_diag_unpack(&d, dg->data, dg->dlc));
    TEST_ASSERT_EQUAL_UINT8(2, d.can_errors);
    node_frame_t f;
    TEST_ASSERT_FALSE(node_tx_pop(NULL, &f));
    node_poll(&n, 9000);
    TEST_ASSERT_FALSE(node_tx_pop(&n, NULL));
    TEST_ASSERT_TRUE(node_tx_pop(&n, &f));
}

/* Entering OPERATIONAL again forgets the feedback: after NMT stop and start
 * the pose must be heard again, and a pose half from before the start does
 * not pair with one after it. */
static void test_feedback_forgotten_on_reentering_operational(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    TEST_ASSERT_TRUE(n.pose_valid);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 0);
    struct owmr_pose_fb_pos_t a = {.x = 100, .y = 0, .sample_id = 77};
    uint8_t b[8];
    (void)owmr_pose_fb_pos_pack(b, &a, sizeof b);
    send(&n, &p.pfb_pos, OWMR_POSE_FB_POS_ID(N1), b, 0);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 0, 0);
    TEST_ASSERT_FALSE(n.pose_valid);
    struct owmr_pose_fb_head_t h = {.theta = 0, .sample_id = 77};
    (void)owmr_pose_fb_head_pack(b, &h, sizeof b);
    send(&n, &p.pfb_head, OWMR_POSE_FB_HEAD_ID(N1), b, 0);
    TEST_ASSERT_FALSE(n.pose_valid);
}

/* An e-stop in FAULT: OPERATIONAL -> FAULT (feedback silent) -> E-STOP; the reset
 * goes to PRE-OPERATIONAL, never straight back to OPERATIONAL. */
static void test_estop_in_fault_resets_to_preoperational(void)
{
    node_config_t c = cfg_lockstep();
    c.fb_timeout_steps = 3;
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    for (int k = 0; k < 5; k++) {
        plant_step(&n, &p, false, true, 0);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
}

/* A reset of communication resynchronises the receivers and keeps the
 * identifiers; a frame too long for CAN to an unknown identifier is still
 * counted as a DLC error. */
static void test_reset_communication_keeps_ids_and_dlc_checked_first(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    uint16_t before[NODE_RX_ID_COUNT + 1];
    uint16_t after[NODE_RX_ID_COUNT + 1];
    TEST_ASSERT_EQUAL_UINT8(NODE_RX_ID_COUNT + 1u, node_rx_ids(&n, before, NODE_RX_ID_COUNT + 1u));
    const node_t copy = n;
    send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE, 0, 1);
    TEST_ASSERT_EQUAL_UINT8(NODE_RX_ID_COUNT + 1u, node_rx_ids(&n, after, NODE_RX_ID_COUNT + 1u));
    TEST_ASSERT_EQUAL_HEX16_ARRAY(before, after, NODE_RX_ID_COUNT + 1u);
    TEST_ASSERT_EQUAL_HEX16_ARRAY(copy.tx_id, n.tx_id, NODE_TX_COUNT);
    for (unsigned i = 0; i < NODE_TX_COUNT; i++) {
        TEST_ASSERT_EQUAL_HEX16(copy.tx[i].data_id, n.tx[i].data_id);
        TEST_ASSERT_EQUAL_UINT8(copy.tx[i].dlc, n.tx[i].dlc);
    }
    const uint8_t nine[9] = {0};
    node_rx(&n, 0x123, 9, nine, 2);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_DLC]);
    node_rx(&n, 0x123, 4, NULL, 3);
    TEST_ASSERT_EQUAL_UINT32(2, n.rej[NODE_REJ_DLC]);
}

/* The controlled stop scales all four wheels together so the largest drops
 * by stop_decel dt: 10 rad/s at 40 rad/s^2 and dt = 655 LSB (10 ms) drops
 * by 40 * 655 LSB and keeps (10 - 40 * 655 / 65536) / 10 of every wheel. A
 * ramp too small for one LSB per period still takes one. */
static void test_ramp_down_scales_all_wheels(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    const fx_t w0[4] = {FX(10.0), FX(-3.0), FX(2.0), FX(1.0)};
    for (int i = 0; i < 4; i++) {
        n.wheels[i] = w0[i];
    }
    send_sync(&n, &p); /* OPERATIONAL without a setpoint: ramped */
    TEST_ASSERT_EQUAL_INT32(655, n.cfg.motion.dt);
    for (int i = 0; i < 4; i++) {
        const int64_t keep = FX(10.0) - 40 * 655;
        TEST_ASSERT_INT32_WITHIN(1, (fx_t)((int64_t)w0[i] * keep / FX(10.0)), n.wheels[i]);
    }
    c.stop_decel = 1; /* 1 LSB/s^2 * 10 ms rounds to 0 */
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    peer_init(&p);
    n.wheels[0] = 2;
    n.wheels[1] = -1;
    send_sync(&n, &p);
    send_sync(&n, &p);
    for (int i = 0; i < 4; i++) {
        TEST_ASSERT_EQUAL_INT32(0, n.wheels[i]);
    }
}

/* With a setpoint but no pose yet, the errors are not reported. */
static void test_no_errors_without_a_pose(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 1500, 0, 0, 1, 0);
    send_sync(&n, &p);
    TEST_ASSERT_TRUE(n.sp_valid);
    TEST_ASSERT_EQUAL_INT32(0, n.tm.dist_err);
}

/* ---- more of the state machine's edges ---------------------------------------------- */

static void send_pose_halves(node_t *n, peer_t *p, int32_t x_mm, int16_t th, uint8_t pos_id,
                             uint8_t head_id, bool pos, bool head)
{
    uint8_t b[8];
    if (pos) {
        struct owmr_pose_fb_pos_t a = {.x = x_mm, .y = 0, .sample_id = pos_id};
        (void)owmr_pose_fb_pos_pack(b, &a, sizeof b);
        send(n, &p->pfb_pos, OWMR_POSE_FB_POS_ID(p->node), b, 0);
    }
    if (head) {
        struct owmr_pose_fb_head_t h = {.theta = th, .sample_id = head_id};
        (void)owmr_pose_fb_head_pack(b, &h, sizeof b);
        send(n, &p->pfb_head, OWMR_POSE_FB_HEAD_ID(p->node), b, 0);
    }
}

/* Halves pair only on equal ids, and a half is used once, for setpoints and
 * pose feedback alike. */
static void test_halves_pair_on_equal_ids_once(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_sp_pos(&n, &p, 1000, 5);
    send_sp_head(&n, &p, 3);
    TEST_ASSERT_FALSE(n.sp_valid);
    send_sp_pos(&n, &p, 1000, 3);
    TEST_ASSERT_TRUE(n.sp_valid);
    struct owmr_pose_sp_head_t h = {.theta = 500, .setpoint_id = 3};
    uint8_t b[8];
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    send(&n, &p.sp_head, OWMR_POSE_SP_HEAD_ID(N1), b, 0);
    TEST_ASSERT_EQUAL_INT32(0, n.sp.theta); /* a lone half: not latched */

    send_pose_halves(&n, &p, 1000, 0, 9, 8, false, true);
    send_pose_halves(&n, &p, 1000, 0, 9, 8, true, false);
    TEST_ASSERT_FALSE(n.pose_valid);
    send_pose_halves(&n, &p, 1500, 100, 7, 7, true, true);
    TEST_ASSERT_TRUE(n.pose_valid);
    send_pose_halves(&n, &p, 2500, 300, 7, 7, true, false);
    TEST_ASSERT_INT32_WITHIN(1, FX(1.5), n.pose.x);
    send_pose_halves(&n, &p, 2500, 300, 7, 7, false, true);
    TEST_ASSERT_INT32_WITHIN(1, FX(2.5), n.pose.x); /* now both halves of sample 7 again */
    n.pose_valid = false;
    send_pose_halves(&n, &p, 2500, 300, 7, 7, false, true);
    TEST_ASSERT_FALSE(n.pose_valid);
}

/* Negative millimetres round to the nearest LSB too: -2 mm is -131.07 LSB. */
static void test_negative_setpoint_rounds(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, -2, -3, 0, 1, 0);
    TEST_ASSERT_EQUAL_INT32(-131, n.sp.x);
    TEST_ASSERT_EQUAL_INT32(-197, n.sp.y); /* -196.61 */
}

/* Frames carry zeros past their DLC; FwStatus saturates the overrun count
 * and reports stopping and lockstep as they are; the heartbeat says 0x05 in
 * OPERATIONAL; EMCY carries the fault bits. */
static void test_frame_fields(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    drain(&n);
    node_overrun(&n, 70000u);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_tick(&n, 10));
    drain(&n);
    const node_frame_t *sy = find_id(OWMR_SYNC_ID);
    TEST_ASSERT_NOT_NULL(sy);
    for (int i = sy->dlc; i < 8; i++) {
        TEST_ASSERT_EQUAL_HEX8(0, sy->data[i]);
    }
    struct owmr_fw_status_t st = last_status();
    TEST_ASSERT_EQUAL_UINT16(0xFFFF, st.overruns);
    TEST_ASSERT_EQUAL_UINT8(0, st.stopping);
    TEST_ASSERT_EQUAL_UINT8(0, st.lockstep);
    node_poll(&n, 1000);
    drain(&n);
    const node_frame_t *hb = find_id(OWMR_HB_FW_ID(N1));
    TEST_ASSERT_NOT_NULL(hb);
    TEST_ASSERT_EQUAL_HEX8(OWMR_NMT_STATE_OPERATIONAL, hb->data[0]);
    peer_t p;
    peer_init(&p);
    send_mode(&n, &p, 0, 1, 1, 0, 1001);
    drain(&n);
    struct owmr_emcy_fw_t e;
    last_emcy(&e);
    TEST_ASSERT_EQUAL_UINT8(n.faults, e.faults);
    TEST_ASSERT_TRUE((e.faults & NODE_FAULT_OVERRUN) != 0);
    node_overrun(NULL, 1);
    node_tx_dropped(NULL, 1);
    /* Counts saturate rather than wrap. */
    n.rej[NODE_REJ_DLC] = UINT32_MAX;
    node_rx(&n, 0x123, 9, sy->data, 1002);
    TEST_ASSERT_EQUAL_UINT32(UINT32_MAX, n.rej[NODE_REJ_DLC]);
    /* In lockstep FwStatus says so. */
    node_config_t l = cfg_lockstep();
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &l, 0));
    peer_init(&p);
    send_sync(&n, &p);
    drain(&n);
    TEST_ASSERT_EQUAL_UINT8(1, last_status().lockstep);
}

/* A second e-stop changes nothing (no second EMCY); a VelFf in E-STOP is
 * refused; the reset clears the T_cmd bit and goes to PRE-OPERATIONAL. */
static void test_second_estop_and_reset_clears(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    p.hb_every = 0;
    for (uint32_t k = 0; k <= n.cmd_timeout_steps; k++) {
        plant_step(&n, &p, true, true, 0);
    }
    TEST_ASSERT_TRUE(n.stopping);
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    TEST_ASSERT_FALSE(n.stopping);
    drain(&n);
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, count_id(OWMR_EMCY_FW_ID(N1)));
    send_vel_ff(&n, &p, 500, 0, 0, 0);
    TEST_ASSERT_EQUAL_INT32(0, n.ff.vx);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT8(0, n.faults & NODE_FAULT_CMD_TIMEOUT);
    TEST_ASSERT_EQUAL_INT32(0, n.ff.vx);
}

/* A feedback FAULT discards the setpoint and ends a controlled stop at
 * once; NMT start, stop and pre-operational are refused in FAULT; the pose
 * timeout's code wins over a wheel timeout in the same period. */
static void test_fault_discards_and_refuses(void)
{
    node_config_t c = cfg_lockstep();
    c.fb_timeout_steps = 3;
    node_t n;
    peer_t p;
    start_driving(&n, &p, c);
    p.hb_every = 0;
    n.stopping = true;
    for (int k = 0; k < 4 && n.state == NODE_OPERATIONAL; k++) {
        send_sync(&n, &p); /* pose and wheels silent */
        drain(&n);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    TEST_ASSERT_FALSE(n.sp_valid);
    TEST_ASSERT_FALSE(n.stopping);
    struct owmr_emcy_fw_t e;
    last_emcy(&e);
    TEST_ASSERT_EQUAL_HEX16(0xFF10, e.error_code);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 0, 0);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
}

/* After a reset of communication every receiver accepts a counter it saw
 * before as a fresh start, the NMT slot included. */
static void test_reset_communication_resynchronises(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_hb(&n, &p, 0);
    p.hb.counter = (uint8_t)((p.hb.counter + 15u) % 16u); /* the same counter again */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE, 0, 1);
    p.nmt.counter = (uint8_t)((p.nmt.counter + 15u) % 16u);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE, 0, 2);
    send_hb(&n, &p, 3);
    TEST_ASSERT_EQUAL_UINT32(0, n.rej[NODE_REJ_REPEAT]);
}

/* More configuration bounds: the highest node id is valid, a negative stop
 * ramp is not. */
static void test_config_more_bounds(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.node_id = OWMR_NODE_ID_MAX;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    node_default_config(&c);
    c.stop_decel = -1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, node_init(&n, &c, 0));
}

/* ModeCmd switches back from PID to BLS; a switch is kept by an NMT reset
 * node. */
static void test_controller_switch_both_ways(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_mode(&n, &p, MOTION_CTRL_PID, 1, 0, 0, 0);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, n.motion.ctrl);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_NODE_CHOICE, 0, 1);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, n.motion.ctrl);
    peer_init(&p);
    send_mode(&n, &p, MOTION_CTRL_BLS, 1, 0, 0, 2);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_BLS, n.motion.ctrl);
}

/* Wheel feedback keeps the measured speed; a silent wheel faults in the
 * period after fb_timeout_steps periods without its frame, and one never
 * heard of does not. */
static void test_wheel_feedback_speed_and_timeout(void)
{
    node_config_t c = cfg_lockstep();
    c.fb_timeout_steps = 4;
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    struct owmr_wheel_fb1_t w = {.speed = 1234, .encoder = 1};
    uint8_t b[8];
    (void)owmr_wheel_fb1_pack(b, &w, sizeof b);
    send(&n, &p.wfb[1], wheel_fb_id(N1, 1), b, 0);
    TEST_ASSERT_INT32_WITHIN(1, (fx_t)((int64_t)1234 * 65536 / 500), n.wheel_fb[1]);
    /* The period of the frame and the next three still drive; the fourth
     * period without a frame is FAULT (as for the pose). */
    for (int k = 0; k < 4; k++) {
        send_sync(&n, &p);
        TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    }
    send_sync(&n, &p);
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    /* Wheels 2..4 only, for longer than T_fb: no fault for wheel 1. */
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    peer_init(&p);
    for (int k = 0; k < 12; k++) {
        for (uint16_t i = 1; i < 4; i++) {
            (void)owmr_wheel_fb1_pack(b, &w, sizeof b);
            send(&n, &p.wfb[i], wheel_fb_id(N1, i), b, 0);
        }
        send_sync(&n, &p);
    }
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
}

/* Without a setpoint T_cmd is not armed; feedback is only watched in
 * OPERATIONAL (not in PRE-OPERATIONAL or STOPPED); a setpoint is refused in
 * STOPPED; not driving (disabled), the telemetry keeps the selected controller
 * and the heading error to the setpoint. */
static void test_watches_only_where_they_apply(void)
{
    node_config_t c = cfg_lockstep();
    c.fb_timeout_steps = 3;
    node_t n;
    peer_t p;
    peer_init(&p);
    p.hb_every = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    for (uint32_t k = 0; k < 2u * n.cmd_timeout_steps; k++) {
        send_sync(&n, &p);
    }
    TEST_ASSERT_FALSE(n.stopping);
    for (int autostart = 0; autostart < 2; autostart++) {
        c.autostart = autostart != 0;
        TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
        peer_init(&p);
        if (autostart) {
            send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 0);
        }
        send_pose_fb(&n, &p, 0, 0, 0, 0);
        send_wheel_fb(&n, &p, 0);
        for (int k = 0; k < 10; k++) {
            send_sync(&n, &p);
        }
        TEST_ASSERT_EQUAL_INT(autostart ? NODE_STOPPED : NODE_PRE_OPERATIONAL, n.state);
    }
    send_mode(&n, &p, MOTION_CTRL_PID, 0, 0, 0, 0);
    send_setpoint(&n, &p, 0, 0, 500, 1, 0);
    TEST_ASSERT_FALSE(n.sp_valid);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 0, 0);
    send_setpoint(&n, &p, 0, 0, 500, 2, 0);
    TEST_ASSERT_TRUE(n.sp_valid);
    send_pose_fb(&n, &p, 0, 0, 0, 0);
    send_sync(&n, &p);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, n.tm.ctrl);
    TEST_ASSERT_INT32_WITHIN(2, FX(0.5), n.tm.heading_err);
}

/* Frames to an identifier the node does not use are ignored, whatever they
 * hold; an empty one too. A Sync counter outside 1..240 is refused and does
 * not step. A frame longer than 8 to a known identifier is one DLC
 * rejection. An e-stop is honoured with a jumped counter. */
static void test_receive_edges(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    struct owmr_nmt_t m = {.command = OWMR_NMT_COMMAND_STOP_CHOICE, .node_id = 0};
    uint8_t b[9] = {0};
    (void)owmr_nmt_pack(b, &m, 8);
    (void)e2e_tx_protect(&p.nmt, b);
    node_rx(&n, 0x7F0, p.nmt.dlc, b, 0);
    node_rx(&n, 0x7F0, 0, NULL, 0);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    for (int r = 0; r < NODE_REJ_COUNT; r++) {
        TEST_ASSERT_EQUAL_UINT32(0, n.rej[r]);
    }
    const uint8_t bad = 241;
    const uint32_t steps = n.steps;
    node_rx(&n, OWMR_SYNC_ID, 1, &bad, 0);
    TEST_ASSERT_EQUAL_UINT32(steps, n.steps);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_INVALID]);
    node_rx(&n, OWMR_NMT_ID, 9, b, 0);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_DLC]);
    p.mode.counter = (uint8_t)((p.mode.counter + 7u) % 16u);
    send_mode(&n, &p, 0, 1, 0, 0, 0); /* first: INITIAL */
    p.mode.counter = (uint8_t)((p.mode.counter + 7u) % 16u);
    send_mode(&n, &p, 0, 1, 1, 0, 0); /* a jump */
    TEST_ASSERT_EQUAL_INT(NODE_ESTOP, n.state);
}

/* Real time: T_cmd trips at the first poll at or after it, even when no
 * poll falls on it exactly. */
static void test_realtime_commander_timeout_late_poll(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_setpoint(&n, &p, 1000, 0, 0, 1, 0);
    node_poll(&n, 499);
    TEST_ASSERT_FALSE(n.stopping);
    node_poll(&n, 503);
    TEST_ASSERT_TRUE(n.stopping);
}

static void test_closed_loop_reaches_the_paper_goal_bls(void)
{
    double e, h;
    closed_loop(MOTION_CTRL_BLS, &e, &h);
    TEST_ASSERT_TRUE_MESSAGE(e < 0.02, "BLS: position error >= 2 cm");
    TEST_ASSERT_TRUE_MESSAGE(h < 0.01745, "BLS: heading error >= 1 degree");
}

static void test_closed_loop_reaches_the_paper_goal_pid(void)
{
    double e, h;
    closed_loop(MOTION_CTRL_PID, &e, &h);
    TEST_ASSERT_TRUE_MESSAGE(e < 0.02, "PID: position error >= 2 cm");
    TEST_ASSERT_TRUE_MESSAGE(h < 0.01745, "PID: heading error >= 1 degree");
}

/* ---- node-id isolation: another robot's traffic on the same bus ------------------- */

/* The frames of robot k that are not for its firmware: what its firmware reports and what its
 * commander sends besides commands (step acknowledgement, robot share). One E2E sender each. */
typedef struct {
    uint16_t id;
    e2e_tx_t tx;
} other_msg_t;

#define OTHER_MSGS 15

static void other_msgs_init(other_msg_t m[OTHER_MSGS], uint8_t k)
{
    const struct {
        uint16_t id, data_id;
        uint8_t dlc;
    } d[OTHER_MSGS] = {
        {OWMR_EMCY_FW_ID(k), OWMR_EMCY_FW_DATA_ID(k), OWMR_EMCY_FW_LENGTH},
        {OWMR_WHEEL_CMD1_ID(k), OWMR_WHEEL_CMD1_DATA_ID(k), OWMR_WHEEL_CMD1_LENGTH},
        {OWMR_WHEEL_CMD2_ID(k), OWMR_WHEEL_CMD2_DATA_ID(k), OWMR_WHEEL_CMD2_LENGTH},
        {OWMR_WHEEL_CMD3_ID(k), OWMR_WHEEL_CMD3_DATA_ID(k), OWMR_WHEEL_CMD3_LENGTH},
        {OWMR_WHEEL_CMD4_ID(k), OWMR_WHEEL_CMD4_DATA_ID(k), OWMR_WHEEL_CMD4_LENGTH},
        {OWMR_CMD_ACK_ID(k), OWMR_CMD_ACK_DATA_ID(k), OWMR_CMD_ACK_LENGTH},
        {OWMR_FW_STATUS_ID(k), OWMR_FW_STATUS_DATA_ID(k), OWMR_FW_STATUS_LENGTH},
        {OWMR_FW_DIAG_ID(k), OWMR_FW_DIAG_DATA_ID(k), OWMR_FW_DIAG_LENGTH},
        {OWMR_TELEM_ERR_ID(k), OWMR_TELEM_ERR_DATA_ID(k), OWMR_TELEM_ERR_LENGTH},
        {OWMR_TELEM_V_ID(k), OWMR_TELEM_V_DATA_ID(k), OWMR_TELEM_V_LENGTH},
        {OWMR_TELEM_W_ID(k), OWMR_TELEM_W_DATA_ID(k), OWMR_TELEM_W_LENGTH},
        {OWMR_ROBOT_SHARE_POSE_ID(k), OWMR_ROBOT_SHARE_POSE_DATA_ID(k),
         OWMR_ROBOT_SHARE_POSE_LENGTH},
        {OWMR_ROBOT_SHARE_VEL_ID(k), OWMR_ROBOT_SHARE_VEL_DATA_ID(k), OWMR_ROBOT_SHARE_VEL_LENGTH},
        {OWMR_ROBOT_SHARE_GOAL_ID(k), OWMR_ROBOT_SHARE_GOAL_DATA_ID(k),
         OWMR_ROBOT_SHARE_GOAL_LENGTH},
        {OWMR_HB_FW_ID(k), OWMR_HB_FW_DATA_ID(k), OWMR_HB_FW_LENGTH},
    };
    for (int i = 0; i < OTHER_MSGS; i++) {
        m[i].id = d[i].id;
        (void)e2e_tx_init(&m[i].tx, d[i].data_id, d[i].dlc);
    }
}

/* Everything robot k's firmware would receive but an e-stop, valid for robot k (its Data IDs,
 * consecutive counters), with values none of robot 1's defaults have; then robot k's other
 * frames. */
static void send_robot_traffic(node_t *n, peer_t *k, other_msg_t other[OTHER_MSGS], uint32_t now)
{
    send_config(n, k, NODE_PARAM_V_MAX, FX(1.25));
    send_mode(n, k, MOTION_CTRL_PID, 0, 0, 1, now);
    send_setpoint(n, k, 5000, -3000, 500, (uint8_t)(40u + k->sync), now);
    send_vel_ff(n, k, 250, -125, 50, now);
    for (uint16_t i = 0; i < 4; i++) {
        struct owmr_wheel_fb1_t m = {.speed = (int16_t)(100 * (i + 1)), .encoder = 4242};
        uint8_t b[8];
        (void)owmr_wheel_fb1_pack(b, &m, sizeof b);
        send(n, &k->wfb[i], wheel_fb_id(k->node, i), b, now);
    }
    send_pose_fb(n, k, 7000, 6000, -1000, now);
    send_hb(n, k, now);
    for (int i = 0; i < OTHER_MSGS; i++) {
        uint8_t b[8] = {0};
        send(n, &other[i].tx, other[i].id, b, now);
    }
}

/* Node `self` driving gets every frame of robot `other` before each of its steps; a twin that
 * gets none is the reference: both stay byte for byte the same, outbox included, and node `self`
 * keeps driving. A node `other` given the same frames shows they are valid and take effect. */
static void check_isolation(uint8_t self, uint8_t other)
{
    static node_t a, b, w;
    node_config_t c = cfg_lockstep();
    c.node_id = self;
    peer_t pa, pb, po;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    start_driving(&a, &pa, c);
    start_driving(&b, &pb, c);
    TEST_ASSERT_EQUAL_MEMORY(&b, &a, sizeof a);

    c.node_id = other;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&w, &c, 0));
    drain(&w);
    peer_init_node(&po, other);
    other_msg_t om[OTHER_MSGS];
    other_msgs_init(om, other);

    for (int round = 0; round < 12; round++) {
        tap = round == 0 ? &w : NULL;
        send_robot_traffic(&a, &po, om, 0);
        if (round == 0) {
            /* The same frames reached node `other` and took effect there; its
             * ConfigCmd was refused there for the state (OPERATIONAL), counted. */
            TEST_ASSERT_EQUAL_UINT32(1, w.rej[NODE_REJ_INVALID]);
            w.rej[NODE_REJ_INVALID] = 0;
            TEST_ASSERT_EQUAL_INT(MOTION_CTRL_PID, w.motion.ctrl);
            TEST_ASSERT_FALSE(w.enabled);
            TEST_ASSERT_TRUE(w.sp_valid);
            TEST_ASSERT_EQUAL_INT32(FX(5.0), w.sp.x);
            TEST_ASSERT_EQUAL_INT32(FX(0.25), w.ff.vx);
            TEST_ASSERT_EQUAL_INT32(FX(7.0), w.pose.x);
            TEST_ASSERT_EQUAL_UINT16(4242, w.encoder[3]);
        }
        send_mode(&a, &po, MOTION_CTRL_BLS, 1, 1, 0, 0); /* an e-stop, for robot `other` only */
        if (round == 0) {
            TEST_ASSERT_EQUAL_INT(NODE_ESTOP, w.state);
            for (int r = 0; r < (int)NODE_REJ_COUNT; r++) {
                TEST_ASSERT_EQUAL_UINT32(0, w.rej[r]);
            }
        }
        tap = NULL;
        drain(&a);
        TEST_ASSERT_EQUAL_INT_MESSAGE(0, nout, "another robot's frame made this node send");
        TEST_ASSERT_EQUAL_MEMORY_MESSAGE(&b, &a, sizeof a,
                                         "another robot's frame changed the node");
        plant_step(&a, &pa, true, true, 0);
        node_frame_t got[MAXF];
        const int ngot = nout;
        memcpy(got, out, sizeof got);
        plant_step(&b, &pb, true, true, 0);
        TEST_ASSERT_EQUAL_INT(nout, ngot);
        for (int i = 0; i < nout; i++) {
            TEST_ASSERT_EQUAL_HEX16(out[i].id, got[i].id);
            TEST_ASSERT_EQUAL_UINT8(out[i].dlc, got[i].dlc);
            TEST_ASSERT_EQUAL_HEX8_ARRAY(out[i].data, got[i].data, 8);
        }
        TEST_ASSERT_EQUAL_MEMORY(&b, &a, sizeof a);
    }
    /* Node `self` is still driving to its own setpoint with its own limits, nothing rejected. */
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, a.state);
    TEST_ASSERT_TRUE(a.driving && a.sp_valid && a.enabled);
    TEST_ASSERT_EQUAL_INT32(FX(1.0), a.sp.x);
    TEST_ASSERT_EQUAL_INT(MOTION_CTRL_BLS, a.motion.ctrl);
    TEST_ASSERT_NOT_EQUAL(FX(1.25), a.cfg.motion.v_max);
    TEST_ASSERT_EQUAL_UINT16(100, a.encoder[3]);
    for (int r = 0; r < (int)NODE_REJ_COUNT; r++) {
        TEST_ASSERT_EQUAL_UINT32(0, a.rej[r]);
    }
    int16_t speed[4];
    uint8_t sync, state;
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(speed, &sync, &state));
    TEST_ASSERT_TRUE(peak_abs(speed) > 0);
    TEST_ASSERT_EQUAL_UINT8(NODE_OPERATIONAL, state);
    TEST_ASSERT_EQUAL_UINT8(pa.sync, sync);
}

/* "A frame for node 2 is ignored by node 1", and the other way round, and at the ends of the
 * node-id range. */
static void test_frames_of_robot_2_are_ignored_by_node_1(void)
{
    check_isolation(1, 2);
}

static void test_frames_of_robot_1_are_ignored_by_node_2(void)
{
    check_isolation(2, 1);
}

static void test_frames_of_robot_1_are_ignored_by_node_15(void)
{
    check_isolation(OWMR_NODE_ID_MAX, 1);
}

/* NMT addressed to another node (robot 2, robot 1's commander, the plant) changes nothing in
 * node 1, not even a reset; NMT to node id 0 reaches it. */
/* Two robots on one bus: each commander addresses its own robot on 0x000 with its
 * own NMT counter, and both firmwares see every frame. The sequences interleave
 * (commander 2's counter runs 5 ahead), yet every command reaches its node, with
 * no rejection and no lost frame on either. */
static void test_nmt_two_commanders_interleaved_both_accepted(void)
{
    static node_t n1, n2;
    node_config_t c1, c2;
    node_default_config(&c1);
    node_default_config(&c2);
    c2.node_id = 2;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n1, &c1, 0));
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n2, &c2, 0));
    peer_t p1, p2;
    peer_init_node(&p1, N1);
    peer_init_node(&p2, 2);
    p2.nmt.counter = 5;
    const uint8_t cmds[] = {OWMR_NMT_COMMAND_START_CHOICE, OWMR_NMT_COMMAND_STOP_CHOICE,
                            OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL_CHOICE,
                            OWMR_NMT_COMMAND_START_CHOICE};
    const node_state_t want[] = {NODE_OPERATIONAL, NODE_STOPPED, NODE_PRE_OPERATIONAL,
                                 NODE_OPERATIONAL};
    tap = &n2;
    for (unsigned i = 0; i < sizeof cmds; i++) {
        send_nmt(&n1, &p1, cmds[i], N1, 10u * i);
        TEST_ASSERT_EQUAL_INT(want[i], n1.state);
        send_nmt(&n1, &p2, cmds[i], 2, 10u * i + 5u);
        TEST_ASSERT_EQUAL_INT(want[i], n2.state);
    }
    tap = NULL;
    const node_t *both[] = {&n1, &n2};
    for (unsigned k = 0; k < 2u; k++) {
        for (int r = 0; r < (int)NODE_REJ_COUNT; r++) {
            TEST_ASSERT_EQUAL_UINT32(0, both[k]->rej[r]);
        }
        TEST_ASSERT_EQUAL_UINT32(0, both[k]->lost_frames);
        TEST_ASSERT_EQUAL_UINT32(sizeof cmds, both[k]->rx[NODE_RX_NMT].n_ok);
        TEST_ASSERT_EQUAL_UINT32(0, both[k]->rx[NODE_RX_NMT_ALL].n_ok);
    }
}

/* A CRC-valid NMT frame for another node is ignored before the counter check: neither
 * NMT receiver moves, so this node's commander's next frame follows on (E2E_OK, no
 * frame lost). A corrupted frame is counted as a CRC rejection, window unmoved. */
static void test_nmt_for_another_node_leaves_the_window(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    peer_t own, other;
    peer_init_node(&own, N1);
    peer_init_node(&other, 2);
    other.nmt.counter = 9;
    send_nmt(&n, &own, OWMR_NMT_COMMAND_STOP_CHOICE, N1, 0);
    TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
    const e2e_rx_t addressed = n.rx[NODE_RX_NMT];
    const e2e_rx_t broadcast = n.rx[NODE_RX_NMT_ALL];
    for (uint32_t i = 0; i < 6u; i++) {
        send_nmt(&n, &other, OWMR_NMT_COMMAND_START_CHOICE, 2, 1u + i);
    }
    TEST_ASSERT_EQUAL_MEMORY(&addressed, &n.rx[NODE_RX_NMT], sizeof addressed);
    TEST_ASSERT_EQUAL_MEMORY(&broadcast, &n.rx[NODE_RX_NMT_ALL], sizeof broadcast);
    TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
    struct owmr_nmt_t m = {.command = OWMR_NMT_COMMAND_START_CHOICE, .node_id = 2};
    uint8_t b[8];
    (void)owmr_nmt_pack(b, &m, sizeof b);
    (void)e2e_tx_protect(&other.nmt, b);
    b[OWMR_NMT_LENGTH - 1u] ^= 0x5Au;
    node_rx(&n, OWMR_NMT_ID, OWMR_NMT_LENGTH, b, 8);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_CRC]);
    TEST_ASSERT_EQUAL_UINT8(addressed.last_counter, n.rx[NODE_RX_NMT].last_counter);
    TEST_ASSERT_FALSE(n.rx[NODE_RX_NMT].cand);
    send_nmt(&n, &own, OWMR_NMT_COMMAND_START_CHOICE, N1, 9);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT32(addressed.n_ok + 1u, n.rx[NODE_RX_NMT].n_ok);
    TEST_ASSERT_EQUAL_UINT32(0, n.rx[NODE_RX_NMT].n_lost);
    TEST_ASSERT_EQUAL_UINT32(0, n.rej[NODE_REJ_JUMP] + n.rej[NODE_REJ_REPEAT]);
}

/* Broadcast NMT (node id 0) has its own receiver: its sender's counter and this
 * commander's addressed one interleave without disturbing each other, and a replayed
 * broadcast is a repeat on the broadcast receiver only. */
static void test_nmt_broadcast_has_its_own_receiver(void)
{
    node_t n;
    node_config_t c;
    node_default_config(&c);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    peer_t own, bcast;
    peer_init_node(&own, N1);
    peer_init_node(&bcast, N1);
    bcast.nmt.counter = 11;
    send_nmt(&n, &own, OWMR_NMT_COMMAND_START_CHOICE, N1, 0);
    send_nmt(&n, &bcast, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 1);
    TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
    send_nmt(&n, &own, OWMR_NMT_COMMAND_START_CHOICE, N1, 2);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    send_nmt(&n, &bcast, OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL_CHOICE, 0, 3);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT32(2, n.rx[NODE_RX_NMT].n_ok);
    TEST_ASSERT_EQUAL_UINT32(2, n.rx[NODE_RX_NMT_ALL].n_ok);
    TEST_ASSERT_EQUAL_UINT8(1, n.rx[NODE_RX_NMT].last_counter);
    TEST_ASSERT_EQUAL_UINT8(12, n.rx[NODE_RX_NMT_ALL].last_counter);
    for (int r = 0; r < (int)NODE_REJ_COUNT; r++) {
        TEST_ASSERT_EQUAL_UINT32(0, n.rej[r]);
    }
    /* The last broadcast again, as a replay: refused on its own receiver. */
    bcast.nmt.counter = 12;
    send_nmt(&n, &bcast, OWMR_NMT_COMMAND_START_CHOICE, 0, 4);
    TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_REPEAT]);
    TEST_ASSERT_EQUAL_UINT32(1, n.rx[NODE_RX_NMT_ALL].n_repeated);
    TEST_ASSERT_EQUAL_UINT32(0, n.rx[NODE_RX_NMT].n_repeated);
    send_nmt(&n, &own, OWMR_NMT_COMMAND_START_CHOICE, N1, 5);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
}

static void test_nmt_for_other_nodes_is_ignored_and_broadcast_reaches_node_1(void)
{
    node_t n;
    peer_t p;
    start_driving(&n, &p, cfg_lockstep());
    const uint32_t steps = n.steps;
    const uint8_t others[] = {2, N1 + OWMR_COMMANDER_NODE_OFFSET, OWMR_NODE_ID_PLANT};
    const uint8_t cmds[] = {
        OWMR_NMT_COMMAND_STOP_CHOICE, OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL_CHOICE,
        OWMR_NMT_COMMAND_RESET_NODE_CHOICE, OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE,
        OWMR_NMT_COMMAND_START_CHOICE};
    for (unsigned o = 0; o < sizeof others; o++) {
        for (unsigned i = 0; i < sizeof cmds; i++) {
            send_nmt(&n, &p, cmds[i], others[o], 0);
            drain(&n);
            TEST_ASSERT_EQUAL_INT(0, nout); /* no boot-up heartbeat either */
            TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
            TEST_ASSERT_TRUE(n.sp_valid && n.pose_valid);
            TEST_ASSERT_EQUAL_UINT32(steps, n.steps);
            for (int r = 0; r < (int)NODE_REJ_COUNT; r++) {
                TEST_ASSERT_EQUAL_UINT32(0, n.rej[r]);
            }
        }
    }
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.driving);
    /* Broadcast: stop, start, reset communication (a boot-up heartbeat), reset node. */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_STOPPED, n.state);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, 0, 0);
    TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    TEST_ASSERT_FALSE(n.sp_valid); /* discarded by the state change */
    send_setpoint(&n, &p, 1000, 0, 0, 9, 0);
    TEST_ASSERT_TRUE(n.sp_valid);
    drain(&n);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE, 0, 0);
    drain(&n);
    TEST_ASSERT_NOT_NULL(find_id(OWMR_HB_FW_ID(N1)));
    TEST_ASSERT_EQUAL_HEX8(0x00, find_id(OWMR_HB_FW_ID(N1))->data[0]);
    TEST_ASSERT_FALSE(n.sp_valid); /* reset communication is a state change too */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_RESET_NODE_CHOICE, 0, 0);
    TEST_ASSERT_FALSE(n.sp_valid); /* the application restarted */
    TEST_ASSERT_EQUAL_UINT32(0, n.steps);
}

/* The robot share of every robot, robot 1's own included, is no command: valid frames change
 * nothing, and a share's payload (RobotShareGoal has PoseSpPos's layout, RobotSharePose
 * PoseFbPos's) presented as a setpoint or feedback half fails the CRC, its Data ID being the
 * share's. The node's acceptance filter lists no share. */
static void test_robot_share_frames_are_never_commands(void)
{
    static node_t n, before;
    peer_t p;
    memset(&n, 0, sizeof n);
    start_driving(&n, &p, cfg_lockstep());
    before = n;
    for (uint8_t k = OWMR_NODE_ID_MIN; k <= OWMR_NODE_ID_MAX; k++) {
        e2e_tx_t pose, vel, goal;
        (void)e2e_tx_init(&pose, OWMR_ROBOT_SHARE_POSE_DATA_ID(k), OWMR_ROBOT_SHARE_POSE_LENGTH);
        (void)e2e_tx_init(&vel, OWMR_ROBOT_SHARE_VEL_DATA_ID(k), OWMR_ROBOT_SHARE_VEL_LENGTH);
        (void)e2e_tx_init(&goal, OWMR_ROBOT_SHARE_GOAL_DATA_ID(k), OWMR_ROBOT_SHARE_GOAL_LENGTH);
        for (uint8_t step = 0; step < 3; step++) {
            uint8_t b[8];
            struct owmr_robot_share_pose_t sp = {.x = 5000, .y = 2000, .step = step};
            (void)owmr_robot_share_pose_pack(b, &sp, sizeof b);
            send(&n, &pose, OWMR_ROBOT_SHARE_POSE_ID(k), b, 0);
            struct owmr_robot_share_vel_t sv = {.vx = 1000, .vy = -500, .step = step};
            (void)owmr_robot_share_vel_pack(b, &sv, sizeof b);
            send(&n, &vel, OWMR_ROBOT_SHARE_VEL_ID(k), b, 0);
            struct owmr_robot_share_goal_t sg = {.x = 5000, .y = 2000, .goal_id = 9};
            (void)owmr_robot_share_goal_pack(b, &sg, sizeof b);
            send(&n, &goal, OWMR_ROBOT_SHARE_GOAL_ID(k), b, 0);
        }
    }
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, nout);
    TEST_ASSERT_EQUAL_MEMORY(&before, &n, sizeof n);

    /* Robot 1's share payloads replayed on its setpoint and feedback identifiers. */
    e2e_tx_t goal, pose;
    (void)e2e_tx_init(&goal, OWMR_ROBOT_SHARE_GOAL_DATA_ID(N1), OWMR_ROBOT_SHARE_GOAL_LENGTH);
    (void)e2e_tx_init(&pose, OWMR_ROBOT_SHARE_POSE_DATA_ID(N1), OWMR_ROBOT_SHARE_POSE_LENGTH);
    uint8_t b[8];
    struct owmr_robot_share_goal_t sg = {.x = 5000, .y = 2000, .goal_id = 9};
    (void)owmr_robot_share_goal_pack(b, &sg, sizeof b);
    TEST_ASSERT_EQUAL_UINT8(OWMR_POSE_SP_POS_LENGTH, goal.dlc);
    send(&n, &goal, OWMR_POSE_SP_POS_ID(N1), b, 0);
    struct owmr_pose_sp_head_t h = {.theta = 0, .setpoint_id = 9};
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    send(&n, &p.sp_head, OWMR_POSE_SP_HEAD_ID(N1), b, 0); /* a valid heading half with id 9 */
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_CRC]);
    TEST_ASSERT_EQUAL_INT32(FX(1.0), n.sp.x); /* the setpoint stays (1 m, 0) */
    TEST_ASSERT_EQUAL_INT32(0, n.sp.y);
    struct owmr_robot_share_pose_t sp = {.x = 5000, .y = 2000, .step = p.sample};
    (void)owmr_robot_share_pose_pack(b, &sp, sizeof b);
    send(&n, &pose, OWMR_POSE_FB_POS_ID(N1), b, 0);
    TEST_ASSERT_EQUAL_UINT32(2, n.rej[NODE_REJ_CRC]);
    TEST_ASSERT_EQUAL_INT32(0, n.pose.x);

    uint16_t ids[32];
    const uint8_t k = node_rx_ids(&n, ids, 32);
    TEST_ASSERT_EQUAL_UINT8(NODE_RX_ID_COUNT + 1, k);
    for (int i = 0; i < k; i++) {
        const uint16_t fc = OWMR_FRAME_FC(ids[i]);
        TEST_ASSERT_TRUE(fc != OWMR_ROBOT_SHARE_POSE_FC && fc != OWMR_ROBOT_SHARE_VEL_FC &&
                         fc != OWMR_ROBOT_SHARE_GOAL_FC);
    }
}

/* ---- options -> configuration (node_config_from_options, shared by every port) ------ */

static void test_options_defaults_are_owmr_fw_defaults(void)
{
    node_options_t o;
    node_default_options(&o);
    node_config_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_config_from_options(&c, &o));
    /* docs/firmware-node.md: node 1, realtime, 100 Hz, bls, T_cmd 500 ms,
     * T_fb 200 ms = 20 periods at 100 Hz, heartbeat 100 ms, resync 1000 ms,
     * stop-decel 40 rad/s^2, telemetry and status every rate/100 = 1 step */
    TEST_ASSERT_EQUAL_UINT8(1u, c.node_id);
    TEST_ASSERT_FALSE(c.lockstep);
    TEST_ASSERT_FALSE(c.autostart);
    TEST_ASSERT_EQUAL_UINT16(100u, c.rate_hz);
    TEST_ASSERT_EQUAL(MOTION_CTRL_BLS, c.motion.ctrl);
    TEST_ASSERT_EQUAL_UINT32(500u, c.cmd_timeout_ms);
    TEST_ASSERT_EQUAL_UINT16(20u, c.fb_timeout_steps);
    TEST_ASSERT_EQUAL_UINT32(100u, c.heartbeat_ms);
    TEST_ASSERT_EQUAL_UINT32(1000u, c.e2e_resync_ms);
    TEST_ASSERT_EQUAL_INT32(40 * 65536, c.stop_decel);
    TEST_ASSERT_EQUAL_UINT16(1u, c.telemetry_every);
    TEST_ASSERT_EQUAL_UINT16(1u, c.status_every);
    node_t n;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0u));
}

static void test_options_fb_timeout_rounds_up_to_periods(void)
{
    /* (ms, rate) -> ceil(ms * rate / 1000), at least 1, at most 65535 */
    const struct {
        uint32_t ms;
        uint16_t rate;
        uint16_t steps;
    } cases[] = {
        {200u, 100u, 20u},       {201u, 100u, 21u}, {1u, 1u, 1u},    {1u, 1000u, 1u},
        {50u, 250u, 13u},        {999u, 1u, 1u},    {1001u, 1u, 2u}, {3600000u, 1000u, 65535u},
        {65535u, 1000u, 65535u}, {65u, 1000u, 65u},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        node_options_t o;
        node_default_options(&o);
        o.fb_timeout_ms = cases[k].ms;
        o.rate_hz = cases[k].rate;
        node_config_t c;
        TEST_ASSERT_EQUAL_INT(FW_OK, node_config_from_options(&c, &o));
        TEST_ASSERT_EQUAL_UINT16(cases[k].steps, c.fb_timeout_steps);
    }
}

static void test_options_per_rate_decimation_defaults(void)
{
    /* -1: max(1, rate / 100); an explicit value is kept (telemetry 0 = off) */
    const uint16_t rates[] = {1u, 99u, 100u, 199u, 200u, 250u, 1000u};
    const uint16_t every[] = {1u, 1u, 1u, 1u, 2u, 2u, 10u};
    for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
        node_options_t o;
        node_default_options(&o);
        o.rate_hz = rates[k];
        node_config_t c;
        TEST_ASSERT_EQUAL_INT(FW_OK, node_config_from_options(&c, &o));
        TEST_ASSERT_EQUAL_UINT16(every[k], c.status_every);
        TEST_ASSERT_EQUAL_UINT16(every[k], c.telemetry_every);
    }
    node_options_t o;
    node_default_options(&o);
    o.rate_hz = 1000u;
    o.telemetry_every = 0;
    o.status_every = 7;
    node_config_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_config_from_options(&c, &o));
    TEST_ASSERT_EQUAL_UINT16(0u, c.telemetry_every);
    TEST_ASSERT_EQUAL_UINT16(7u, c.status_every);
}

static void test_options_out_of_range_refused(void)
{
    node_options_t good;
    node_default_options(&good);
    node_options_t bad[18];
    for (size_t k = 0; k < 18u; k++) {
        bad[k] = good;
    }
    bad[0].node_id = 0u;
    bad[1].node_id = 16u;
    bad[2].rate_hz = 0u;
    bad[3].rate_hz = 1001u;
    bad[4].controller = MOTION_CTRL_COUNT;
    bad[5].cmd_timeout_ms = 0u;
    bad[6].cmd_timeout_ms = 3600001u;
    bad[7].fb_timeout_ms = 0u;
    bad[8].fb_timeout_ms = 3600001u;
    bad[9].heartbeat_ms = 0u;
    bad[10].heartbeat_ms = 65536u;
    bad[11].e2e_resync_ms = 3600001u;
    bad[12].stop_decel = 0;
    bad[13].stop_decel = FX(1000.0) + 1;
    bad[14].telemetry_every = -2;
    bad[15].telemetry_every = 1001;
    bad[16].status_every = 0;
    bad[17].status_every = 1001;
    for (size_t k = 0; k < 18u; k++) {
        node_config_t c;
        memset(&c, 0xA5, sizeof c);
        TEST_ASSERT_EQUAL_INT_MESSAGE(FW_EINVAL, node_config_from_options(&c, &bad[k]),
                                      "an out-of-range option was accepted");
        TEST_ASSERT_EQUAL_HEX8(0xA5u, c.node_id); /* untouched */
    }
    /* the edges themselves are accepted */
    node_options_t edge = good;
    edge.node_id = 15u;
    edge.rate_hz = 1000u;
    edge.cmd_timeout_ms = 3600000u;
    edge.heartbeat_ms = 65535u;
    edge.e2e_resync_ms = 0u;
    edge.stop_decel = FX(1000.0);
    edge.telemetry_every = 1000;
    edge.status_every = 1000;
    node_config_t c;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_config_from_options(&c, &edge));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, node_config_from_options(NULL, &edge));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, node_config_from_options(&c, NULL));
}

/* ---- safety paths (docs/firmware-node.md "Safety paths") -------------------------- */

static void send_sp_pos_at(node_t *n, peer_t *p, int32_t x_mm, uint8_t id, uint32_t now)
{
    struct owmr_pose_sp_pos_t a = {.x = x_mm, .y = 0, .setpoint_id = id};
    uint8_t b[8];
    (void)owmr_pose_sp_pos_pack(b, &a, sizeof b);
    send(n, &p->sp_pos, OWMR_POSE_SP_POS_ID(p->node), b, now);
}

static void send_sp_head_at(node_t *n, peer_t *p, int16_t th_mrad, uint8_t id, uint32_t now)
{
    struct owmr_pose_sp_head_t h = {.theta = th_mrad, .setpoint_id = id};
    uint8_t b[8];
    (void)owmr_pose_sp_head_pack(b, &h, sizeof b);
    send(n, &p->sp_head, OWMR_POSE_SP_HEAD_ID(p->node), b, now);
}

/* Lockstep: a pending half pairs with the other half at most one Sync later. A
 * stale heading half (an old session's, id 5) never combines with a position half
 * of the same id two Syncs later; one Sync between the halves still latches. */
static void test_pending_setpoint_half_expires_after_one_sync(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_sp_head_at(&n, &p, 1500, 5, 0);
    send_sync(&n, &p);
    send_sync(&n, &p);
    send_sp_pos_at(&n, &p, 2000, 5, 0);
    TEST_ASSERT_FALSE(n.sp_valid);
    TEST_ASSERT_FALSE(n.sp_latch.have_head); /* dropped as too old */
    TEST_ASSERT_TRUE(n.sp_latch.have_pos);
    /* Its own partner, one Sync later, latches: x from this half, theta from that. */
    send_sync(&n, &p);
    send_sp_head_at(&n, &p, -700, 5, 0);
    TEST_ASSERT_TRUE(n.sp_valid);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), n.sp.x);
    TEST_ASSERT_INT32_WITHIN(1, FX(-0.7), n.sp.theta);
    /* Two Syncs between the halves: nothing latches, the setpoint stays. */
    send_sp_pos_at(&n, &p, 3000, 6, 0);
    send_sync(&n, &p);
    send_sync(&n, &p);
    send_sp_head_at(&n, &p, 0, 6, 0);
    TEST_ASSERT_EQUAL_INT32(FX(2.0), n.sp.x);
    TEST_ASSERT_FALSE(n.sp_latch.have_pos);
}

/* Real time: one period is ceil(1000 / rate_hz) ms of the clock (10 ms at 100 Hz,
 * 4 ms at 300 Hz); a half older than that is dropped when the other arrives. The
 * same holds for the pose feedback halves. */
static void test_pending_halves_expire_after_one_period_realtime(void)
{
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_sp_head_at(&n, &p, 0, 9, 1000);
    send_sp_pos_at(&n, &p, 1000, 9, 1011);
    TEST_ASSERT_FALSE(n.sp_valid);
    send_sp_head_at(&n, &p, 0, 9, 1021); /* exactly one period after the position half */
    TEST_ASSERT_TRUE(n.sp_valid);
    /* Across the clock's wrap. */
    send_sp_pos_at(&n, &p, 500, 10, UINT32_MAX - 4u);
    send_sp_head_at(&n, &p, 0, 10, 5u);
    TEST_ASSERT_EQUAL_INT32(FX(0.5), n.sp.x);
    c.rate_hz = 300;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    peer_init(&p);
    send_sp_pos_at(&n, &p, 1000, 1, 0);
    send_sp_head_at(&n, &p, 0, 1, 5);
    TEST_ASSERT_FALSE(n.sp_valid);
    /* Pose feedback: halves 11 ms apart at 100 Hz never make a pose. */
    c.rate_hz = 100;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    peer_init(&p);
    struct owmr_pose_fb_pos_t a = {.x = 1000, .y = 0, .sample_id = 3};
    struct owmr_pose_fb_head_t h = {.theta = 0, .sample_id = 3};
    uint8_t b[8];
    (void)owmr_pose_fb_head_pack(b, &h, sizeof b);
    send(&n, &p.pfb_head, OWMR_POSE_FB_HEAD_ID(N1), b, 0);
    (void)owmr_pose_fb_pos_pack(b, &a, sizeof b);
    send(&n, &p.pfb_pos, OWMR_POSE_FB_POS_ID(N1), b, 11);
    TEST_ASSERT_FALSE(n.pose_valid);
    (void)owmr_pose_fb_head_pack(b, &h, sizeof b);
    send(&n, &p.pfb_head, OWMR_POSE_FB_HEAD_ID(N1), b, 20);
    TEST_ASSERT_TRUE(n.pose_valid);
}

/* Every state change discards the latched setpoint, the pending halves and the
 * feed-forward: NMT stop, pre-operational, start, reset communication, E-STOP,
 * FAULT. */
static void test_setpoint_discarded_on_every_state_change(void)
{
    const uint8_t nmt[] = {OWMR_NMT_COMMAND_STOP_CHOICE,
                           OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL_CHOICE,
                           OWMR_NMT_COMMAND_RESET_COMMUNICATION_CHOICE, 0xFF, 0xFE};
    for (unsigned i = 0; i < sizeof nmt; i++) {
        node_t n;
        peer_t p;
        node_config_t c = cfg_lockstep();
        c.fb_timeout_steps = 3;
        start_driving(&n, &p, c);
        send_vel_ff(&n, &p, 100, 0, 0, 0);
        send_sp_pos_at(&n, &p, 4000, 77, 0); /* pending */
        TEST_ASSERT_TRUE(n.sp_valid && n.sp_latch.have_pos && n.ff.vx != 0);
        if (nmt[i] == 0xFF) {
            send_mode(&n, &p, 0, 1, 1, 0, 0); /* E-STOP */
        } else if (nmt[i] == 0xFE) {
            for (int k = 0; k < 4; k++) {
                plant_step(&n, &p, false, true, 0); /* FAULT: pose silent */
            }
            TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
        } else {
            send_nmt(&n, &p, nmt[i], N1, 0);
        }
        TEST_ASSERT_FALSE(n.sp_valid);
        TEST_ASSERT_FALSE(n.sp_latch.have_pos || n.sp_latch.have_head);
        assert_ff(0, 0, 0, &n);
    }
    /* Back from STOPPED: the head half of the pending id 77 latches nothing. */
    node_t n;
    peer_t p;
    start_driving(&n, &p, cfg_lockstep());
    send_sp_pos_at(&n, &p, 4000, 77, 0);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, N1, 0);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, N1, 0);
    send_sp_head_at(&n, &p, 0, 77, 0);
    TEST_ASSERT_FALSE(n.sp_valid);
}

/* Lockstep: a duplicate or stale Sync (the same counter, or one behind in the
 * 1..240 cycle) runs no step and is counted as rej_repeat; one ahead by up to 120
 * runs one step, the Syncs it skipped counted as lost; the cycle wraps 240 -> 1;
 * after a state change the next Sync is taken whatever its counter. */
static void test_sync_duplicate_or_stale_runs_no_step(void)
{
    node_config_t c = cfg_lockstep();
    node_t n;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    uint8_t k = 17;
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    TEST_ASSERT_EQUAL_UINT32(1, n.steps);
    drain(&n);
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0); /* duplicate */
    drain(&n);
    TEST_ASSERT_EQUAL_INT(0, nout); /* no answer at all */
    TEST_ASSERT_EQUAL_UINT32(1, n.steps);
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_REPEAT]);
    k = 16; /* stale */
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    k = (uint8_t)(17 + 121); /* 121 ahead = 119 behind */
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    TEST_ASSERT_EQUAL_UINT32(1, n.steps);
    TEST_ASSERT_EQUAL_UINT32(3, n.rej[NODE_REJ_REPEAT]);
    k = (uint8_t)(17 + 120); /* the farthest ahead */
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    TEST_ASSERT_EQUAL_UINT32(2, n.steps);
    TEST_ASSERT_EQUAL_UINT32(119, n.lost_frames);
    k = 240;
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    k = 1; /* wraps */
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    TEST_ASSERT_EQUAL_UINT32(4, n.steps);
    TEST_ASSERT_EQUAL_UINT8(1, n.sync_counter);
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    TEST_ASSERT_EQUAL_UINT32(4, n.steps);
    peer_t p;
    peer_init(&p);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, N1, 0);
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0); /* a new plant session may start anywhere */
    TEST_ASSERT_EQUAL_UINT32(5, n.steps);
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    TEST_ASSERT_EQUAL_UINT32(5, n.steps);
    TEST_ASSERT_EQUAL_UINT32(5, n.rej[NODE_REJ_REPEAT]);
    /* Real time: a foreign Sync is ignored, not counted. */
    node_default_config(&c);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    node_rx(&n, OWMR_SYNC_ID, 1, &k, 0);
    TEST_ASSERT_EQUAL_UINT32(0, n.steps);
    TEST_ASSERT_EQUAL_UINT32(0, n.rej[NODE_REJ_REPEAT]);
}

/* ConfigCmd is applied only in PRE-OPERATIONAL and STOPPED; in OPERATIONAL, FAULT
 * and E-STOP it is refused and counted (rej_invalid), the parameters unchanged. */
static void test_config_refused_unless_stopped_or_preoperational(void)
{
    node_config_t c = cfg_lockstep();
    c.autostart = false;
    c.fb_timeout_steps = 3;
    node_t n;
    peer_t p;
    peer_init(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    send_config(&n, &p, NODE_PARAM_V_MAX, FX(1.0));
    TEST_ASSERT_EQUAL_INT32(FX(1.0), n.cfg.motion.v_max); /* PRE-OPERATIONAL */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, N1, 0);
    send_config(&n, &p, NODE_PARAM_V_MAX, FX(1.5));
    TEST_ASSERT_EQUAL_INT32(FX(1.5), n.cfg.motion.v_max); /* STOPPED */
    send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, N1, 0);
    send_config(&n, &p, NODE_PARAM_V_MAX, FX(0.5));
    TEST_ASSERT_EQUAL_UINT32(1, n.rej[NODE_REJ_INVALID]); /* OPERATIONAL */
    send_wheel_fb(&n, &p, 0);
    for (int k = 0; k < 4; k++) {
        send_sync(&n, &p);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    send_config(&n, &p, NODE_PARAM_V_MAX, FX(0.5));
    TEST_ASSERT_EQUAL_UINT32(2, n.rej[NODE_REJ_INVALID]); /* FAULT */
    send_mode(&n, &p, 0, 1, 1, 0, 0);
    send_config(&n, &p, NODE_PARAM_V_MAX, FX(0.5));
    TEST_ASSERT_EQUAL_UINT32(3, n.rej[NODE_REJ_INVALID]); /* E-STOP */
    TEST_ASSERT_EQUAL_INT32(FX(1.5), n.cfg.motion.v_max);
    TEST_ASSERT_EQUAL_INT32(FX(1.5), n.motion.p.v_max);
    send_mode(&n, &p, 0, 1, 0, 1, 0);
    send_config(&n, &p, NODE_PARAM_V_MAX, FX(0.5));
    TEST_ASSERT_EQUAL_INT32(FX(0.5), n.motion.p.v_max); /* PRE-OPERATIONAL after the reset */
    TEST_ASSERT_EQUAL_UINT32(3, n.rej[NODE_REJ_INVALID]);
}

/* Driving, then NMT stop or pre-operational: the ramp to zero still turns the
 * wheels, so a ConfigCmd (here a wheel_max below the wheels' speed) is refused and
 * counted (rej_invalid) until every wheel is 0; the ramp runs on the old limits.
 * Once at rest, the same frame is taken. */
static void test_config_refused_while_the_wheels_turn(void)
{
    const uint8_t cmds[] = {OWMR_NMT_COMMAND_STOP_CHOICE,
                            OWMR_NMT_COMMAND_ENTER_PREOPERATIONAL_CHOICE};
    const int32_t low = 0x500; /* 0.0195 rad/s */
    for (unsigned i = 0; i < sizeof cmds; i++) {
        node_t n;
        peer_t p;
        start_driving(&n, &p, cfg_lockstep());
        send_nmt(&n, &p, cmds[i], N1, 0);
        plant_step(&n, &p, true, true, 0);
        const fx_t wheel_max = n.cfg.motion.wheel_max;
        fx_t peak = 0;
        for (int w = 0; w < 4; w++) {
            peak = fx_max(peak, fx_abs(n.wheels[w]));
        }
        TEST_ASSERT_TRUE(peak > low); /* the finding: turning faster than the new limit */
        uint32_t refused = 0;
        int k = 0;
        for (; k < 400 && wheels_turn(&n); k++) {
            send_config(&n, &p, NODE_PARAM_WHEEL_MAX, low);
            refused++;
            TEST_ASSERT_EQUAL_UINT32(refused, n.rej[NODE_REJ_INVALID]);
            TEST_ASSERT_EQUAL_INT32(wheel_max, n.cfg.motion.wheel_max);
            TEST_ASSERT_EQUAL_INT32(wheel_max, n.motion.p.wheel_max);
            plant_step(&n, &p, true, true, 0);
        }
        TEST_ASSERT_TRUE(refused > 1u); /* the ramp took several periods */
        TEST_ASSERT_TRUE(k < 400);
        send_config(&n, &p, NODE_PARAM_WHEEL_MAX, low);
        TEST_ASSERT_EQUAL_UINT32(refused, n.rej[NODE_REJ_INVALID]);
        TEST_ASSERT_EQUAL_INT32(low, n.cfg.motion.wheel_max);
    }
}

/* An applied ConfigCmd keeps the controller's previous command and pose, so the
 * rate limits go on from them: no step in the commanded velocity. */
static void test_config_keeps_the_previous_command(void)
{
    node_t n;
    peer_t p;
    start_driving(&n, &p, cfg_lockstep());
    TEST_ASSERT_TRUE(n.motion.prev_cmd.vx != 0 && n.motion.have_prev != 0);
    send_nmt(&n, &p, OWMR_NMT_COMMAND_STOP_CHOICE, N1, 0);
    ramp_to_rest(&n, &p);
    const motion_twist_t prev = n.motion.prev_cmd;
    const motion_pose_t pose = n.motion.prev_pose;
    send_config(&n, &p, NODE_PARAM_A_MAX, FX(1.0));
    TEST_ASSERT_EQUAL_INT32(FX(1.0), n.motion.p.a_max);
    TEST_ASSERT_EQUAL_INT32(prev.vx, n.motion.prev_cmd.vx);
    TEST_ASSERT_EQUAL_INT32(prev.vy, n.motion.prev_cmd.vy);
    TEST_ASSERT_EQUAL_INT32(prev.wz, n.motion.prev_cmd.wz);
    TEST_ASSERT_EQUAL_INT32(pose.x, n.motion.prev_pose.x);
    TEST_ASSERT_EQUAL_UINT8(1, n.motion.have_prev);
    TEST_ASSERT_EQUAL_INT32(fx_mul(FX(1.0), n.motion.p.dt), n.motion.dv_max);
}

/* Bus-off and error passive are FAULT with zero wheels in the next step (lockstep)
 * or at once (real time, via FAULT's zero commands every tick); a restart report
 * sends EMCY 0x8140 and the FAULT stays latched until a ModeCmd reset, which goes
 * to PRE-OPERATIONAL. */
static void test_bus_off_and_error_passive_fault_with_zero_wheels(void)
{
    const uint8_t flags[] = {NODE_CANERR_BUSOFF, NODE_CANERR_PASSIVE};
    for (unsigned i = 0; i < sizeof flags; i++) {
        node_t n;
        peer_t p;
        start_driving(&n, &p, cfg_lockstep());
        node_can_error(&n, NODE_CANERR_OTHER, 0);
        TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state); /* a lone error frame: counted only */
        node_can_error(&n, flags[i], 0);
        TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
        TEST_ASSERT_FALSE(n.sp_valid);
        plant_step(&n, &p, true, true, 0);
        int16_t s[4];
        uint8_t sync, state;
        TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
        TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
        TEST_ASSERT_EQUAL_UINT8(NODE_FAULT, state);
        node_can_error(&n, NODE_CANERR_RESTART, 0);
        drain(&n);
        struct owmr_emcy_fw_t e;
        last_emcy(&e);
        TEST_ASSERT_EQUAL_HEX16(NODE_EMCY_BUSOFF, e.error_code);
        TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
        send_nmt(&n, &p, OWMR_NMT_COMMAND_START_CHOICE, N1, 0);
        TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
        send_mode(&n, &p, 0, 1, 0, 1, 0);
        TEST_ASSERT_EQUAL_INT(NODE_PRE_OPERATIONAL, n.state);
        TEST_ASSERT_EQUAL_UINT8(0, n.faults & NODE_FAULT_CAN_ERROR);
    }
}

/* Sustained transmit failure: drops in NODE_TX_FAIL_PERIODS (10) consecutive
 * control periods are FAULT; 9, or drops with a clean period between, are not. */
static void test_sustained_tx_drops_fault(void)
{
    node_config_t c;
    node_default_config(&c);
    c.autostart = true;
    node_t n;
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    for (int round = 0; round < 3; round++) {
        for (uint32_t k = 0; k + 1u < NODE_TX_FAIL_PERIODS; k++) {
            node_tx_dropped(&n, 1);
            (void)node_tick(&n, 0);
            drain(&n);
        }
        (void)node_tick(&n, 0); /* a period without a drop */
        drain(&n);
        TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
    }
    for (uint32_t k = 0; k < NODE_TX_FAIL_PERIODS; k++) {
        TEST_ASSERT_EQUAL_INT(NODE_OPERATIONAL, n.state);
        node_tx_dropped(&n, 1);
        (void)node_tick(&n, 0);
        drain(&n);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
    TEST_ASSERT_TRUE((n.faults & NODE_FAULT_TX_DROP) != 0);
    int16_t s[4];
    uint8_t sync, state;
    (void)node_tick(&n, 0);
    drain(&n);
    TEST_ASSERT_EQUAL_INT(4, wheel_cmds(s, &sync, &state));
    TEST_ASSERT_EQUAL_INT(0, peak_abs(s));
    /* A full outbox that nobody drains is the same failure. */
    TEST_ASSERT_EQUAL_INT(FW_OK, node_init(&n, &c, 0));
    for (int k = 0; k < 40 && n.state == NODE_OPERATIONAL; k++) {
        (void)node_tick(&n, 0);
    }
    TEST_ASSERT_EQUAL_INT(NODE_FAULT, n.state);
}

/* steps wraps at 2^32; the lockstep T_cmd check is a wrap-aware difference, so
 * it still trips exactly ceil(T_cmd * rate) = 50 steps after the refresh. */
static void test_steps_wrap_keeps_the_lockstep_commander_timeout(void)
{
    node_t n;
    peer_t p;
    start_driving(&n, &p, cfg_lockstep());
    p.hb_every = 0;
    n.steps = UINT32_MAX - 20u;
    send_hb(&n, &p, 0);
    for (int k = 0; k < 49; k++) {
        plant_step(&n, &p, true, true, 0);
        TEST_ASSERT_FALSE(n.stopping);
    }
    TEST_ASSERT_TRUE(n.steps < 100u); /* wrapped */
    plant_step(&n, &p, true, true, 0);
    TEST_ASSERT_TRUE(n.stopping);
    TEST_ASSERT_EQUAL_UINT32((uint32_t)(UINT32_MAX - 20u + 50u), n.steps);
}

/* A frame with a DLC of 9..15 is rejected as rej_dlc on every identifier the node
 * takes, Sync included, never read as 8 bytes. */
static void test_dlc_9_to_15_rejected(void)
{
    static node_t n, before;
    peer_t p;
    memset(&n, 0, sizeof n);
    start_driving(&n, &p, cfg_lockstep());
    uint16_t ids[NODE_RX_ID_COUNT + 1];
    const uint8_t m = node_rx_ids(&n, ids, (uint8_t)(sizeof ids / sizeof ids[0]));
    uint8_t b[16];
    memset(b, 0, sizeof b);
    b[0] = (uint8_t)(p.sync + 1u); /* a Sync counter that would step */
    before = n;
    uint32_t want = 0;
    for (uint8_t dlc = 9; dlc <= 15; dlc++) {
        for (uint8_t i = 0; i < m; i++) {
            node_rx(&n, ids[i], dlc, b, 0);
            want++;
        }
    }
    TEST_ASSERT_EQUAL_UINT32(want, n.rej[NODE_REJ_DLC]);
    n.rej[NODE_REJ_DLC] = 0;
    TEST_ASSERT_EQUAL_MEMORY(&before, &n, sizeof n);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_config_bounds);
    RUN_TEST(test_realtime_status_and_telemetry_periods);
    RUN_TEST(test_poll_diag_and_heartbeat_periods);
    RUN_TEST(test_emcy_error_register);
    RUN_TEST(test_rx_ids);
    RUN_TEST(test_state_names);
    RUN_TEST(test_status_reports_enable);
    RUN_TEST(test_setpoint_halves_are_used_once);
    RUN_TEST(test_pose_feedback_needs_both_halves);
    RUN_TEST(test_nmt_addressing_and_latched_refusals);
    RUN_TEST(test_nmt_reset_communication);
    RUN_TEST(test_lost_frames_add_up);
    RUN_TEST(test_commander_timeout_only_in_operational);
    RUN_TEST(test_drives_only_operational_with_all_feedback);
    RUN_TEST(test_estop_needs_the_dlc);
    RUN_TEST(test_default_config);
    RUN_TEST(test_out_of_range_halves_and_wheel_speeds_refused);
    RUN_TEST(test_setpoint_refused_before_start_never_driven_to);
    RUN_TEST(test_lone_setpoint_half_does_not_refresh_the_commander_timeout);
    RUN_TEST(test_wheel_timeout_emcy_and_reset_communication_in_fault);
    RUN_TEST(test_telemetry_channels);
    RUN_TEST(test_reports_carry_states_and_counts);
    RUN_TEST(test_feedback_forgotten_on_reentering_operational);
    RUN_TEST(test_estop_in_fault_resets_to_preoperational);
    RUN_TEST(test_reset_communication_keeps_ids_and_dlc_checked_first);
    RUN_TEST(test_ramp_down_scales_all_wheels);
    RUN_TEST(test_no_errors_without_a_pose);
    RUN_TEST(test_halves_pair_on_equal_ids_once);
    RUN_TEST(test_negative_setpoint_rounds);
    RUN_TEST(test_frame_fields);
    RUN_TEST(test_second_estop_and_reset_clears);
    RUN_TEST(test_fault_discards_and_refuses);
    RUN_TEST(test_reset_communication_resynchronises);
    RUN_TEST(test_config_more_bounds);
    RUN_TEST(test_controller_switch_both_ways);
    RUN_TEST(test_wheel_feedback_speed_and_timeout);
    RUN_TEST(test_watches_only_where_they_apply);
    RUN_TEST(test_receive_edges);
    RUN_TEST(test_realtime_commander_timeout_late_poll);
    RUN_TEST(test_boot_without_autostart_waits_in_preop);
    RUN_TEST(test_config_is_checked);
    RUN_TEST(test_first_setpoint_is_confirmed_by_fw_status_at_once);
    RUN_TEST(test_lockstep_answers_every_sync_with_four_commands);
    RUN_TEST(test_drives_towards_setpoint_like_the_motion_controller);
    RUN_TEST(test_setpoint_latched_only_when_both_halves_match);
    RUN_TEST(test_commander_timeout_ramps_wheels_to_zero);
    RUN_TEST(test_realtime_commander_timeout_is_wall_clock);
    RUN_TEST(test_feedback_timeout_faults_with_zero_wheels);
    RUN_TEST(test_estop_zero_at_once_and_latched_until_reset);
    RUN_TEST(test_estop_is_fail_safe_on_a_rejected_counter);
    RUN_TEST(test_rejected_frames_are_counted_and_the_robot_keeps_going);
    RUN_TEST(test_config_and_controller_switch);
    RUN_TEST(test_config_every_parameter_sets_its_field);
    RUN_TEST(test_config_unknown_parameter_is_refused);
    RUN_TEST(test_vel_ff_latched_until_replaced);
    RUN_TEST(test_vel_ff_zeroed_by_commander_timeout);
    RUN_TEST(test_vel_ff_does_not_refresh_the_commander_timeout);
    RUN_TEST(test_invalid_vel_ff_is_refused_and_does_not_refresh);
    RUN_TEST(test_realtime_vel_ff_does_not_refresh_the_commander_timeout);
    RUN_TEST(test_refused_setpoint_half_does_not_refresh);
    RUN_TEST(test_nmt_reset_node_keeps_estop);
    RUN_TEST(test_realtime_sync_counter_overruns_and_errors);
    RUN_TEST(test_outbox_overflow_is_counted);
    RUN_TEST(test_closed_loop_reaches_the_paper_goal_bls);
    RUN_TEST(test_closed_loop_reaches_the_paper_goal_pid);
    RUN_TEST(test_frames_of_robot_2_are_ignored_by_node_1);
    RUN_TEST(test_frames_of_robot_1_are_ignored_by_node_2);
    RUN_TEST(test_frames_of_robot_1_are_ignored_by_node_15);
    RUN_TEST(test_nmt_for_other_nodes_is_ignored_and_broadcast_reaches_node_1);
    RUN_TEST(test_nmt_two_commanders_interleaved_both_accepted);
    RUN_TEST(test_nmt_for_another_node_leaves_the_window);
    RUN_TEST(test_nmt_broadcast_has_its_own_receiver);
    RUN_TEST(test_robot_share_frames_are_never_commands);
    RUN_TEST(test_options_defaults_are_owmr_fw_defaults);
    RUN_TEST(test_options_fb_timeout_rounds_up_to_periods);
    RUN_TEST(test_options_per_rate_decimation_defaults);
    RUN_TEST(test_options_out_of_range_refused);
    RUN_TEST(test_pending_setpoint_half_expires_after_one_sync);
    RUN_TEST(test_pending_halves_expire_after_one_period_realtime);
    RUN_TEST(test_setpoint_discarded_on_every_state_change);
    RUN_TEST(test_sync_duplicate_or_stale_runs_no_step);
    RUN_TEST(test_config_refused_unless_stopped_or_preoperational);
    RUN_TEST(test_config_keeps_the_previous_command);
    RUN_TEST(test_config_refused_while_the_wheels_turn);
    RUN_TEST(test_bus_off_and_error_passive_fault_with_zero_wheels);
    RUN_TEST(test_sustained_tx_drops_fault);
    RUN_TEST(test_steps_wrap_keeps_the_lockstep_commander_timeout);
    RUN_TEST(test_dlc_9_to_15_rejected);
    return UNITY_END();
}
