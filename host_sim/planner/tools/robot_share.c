/* robot_share: the robot share frames of owmr-planner (robot_share.h). */
#include "robot_share.h"

#include <errno.h>
#include <string.h>

#include "owmr.h"
#include "raw_field.h"

int share_tx_init(share_tx_t *t, uint8_t node)
{
    if (t == NULL || node < 1u || node > OWMR_NODE_ID_MAX) {
        return -EINVAL;
    }
    memset(t, 0, sizeof(*t));
    t->node = node;
    (void)e2e_tx_init(&t->pose, OWMR_ROBOT_SHARE_POSE_DATA_ID(node), OWMR_ROBOT_SHARE_POSE_LENGTH);
    (void)e2e_tx_init(&t->vel, OWMR_ROBOT_SHARE_VEL_DATA_ID(node), OWMR_ROBOT_SHARE_VEL_LENGTH);
    (void)e2e_tx_init(&t->goal, OWMR_ROBOT_SHARE_GOAL_DATA_ID(node), OWMR_ROBOT_SHARE_GOAL_LENGTH);
    return 0;
}

void share_tx_state(share_tx_t *t, double x, double y, double vx, double vy, uint8_t step,
                    share_frame_t f[2], double *qx, double *qy)
{
    memset(f, 0, 2 * sizeof(*f));
    struct owmr_robot_share_pose_t mp = {
        .x = raw_field(x, OWMR_ROBOT_SHARE_POSE_X_SCALE, OWMR_ROBOT_SHARE_POSE_X_RAW_MIN,
                       OWMR_ROBOT_SHARE_POSE_X_RAW_MAX),
        .y = raw_field(y, OWMR_ROBOT_SHARE_POSE_Y_SCALE, OWMR_ROBOT_SHARE_POSE_Y_RAW_MIN,
                       OWMR_ROBOT_SHARE_POSE_Y_RAW_MAX),
        .step = step,
    };
    f[0].id = OWMR_ROBOT_SHARE_POSE_ID(t->node);
    f[0].dlc = OWMR_ROBOT_SHARE_POSE_LENGTH;
    (void)owmr_robot_share_pose_pack(f[0].data, &mp, sizeof(f[0].data));
    (void)e2e_tx_protect(&t->pose, f[0].data);
    struct owmr_robot_share_vel_t mv = {
        .vx = (int16_t)raw_field(vx, OWMR_ROBOT_SHARE_VEL_VX_SCALE, OWMR_ROBOT_SHARE_VEL_VX_RAW_MIN,
                                 OWMR_ROBOT_SHARE_VEL_VX_RAW_MAX),
        .vy = (int16_t)raw_field(vy, OWMR_ROBOT_SHARE_VEL_VY_SCALE, OWMR_ROBOT_SHARE_VEL_VY_RAW_MIN,
                                 OWMR_ROBOT_SHARE_VEL_VY_RAW_MAX),
        .step = step,
    };
    f[1].id = OWMR_ROBOT_SHARE_VEL_ID(t->node);
    f[1].dlc = OWMR_ROBOT_SHARE_VEL_LENGTH;
    (void)owmr_robot_share_vel_pack(f[1].data, &mv, sizeof(f[1].data));
    (void)e2e_tx_protect(&t->vel, f[1].data);
    if (qx != NULL) {
        *qx = mp.x * OWMR_ROBOT_SHARE_POSE_X_SCALE;
    }
    if (qy != NULL) {
        *qy = mp.y * OWMR_ROBOT_SHARE_POSE_Y_SCALE;
    }
}

void share_tx_goal(share_tx_t *t, double gx, double gy, uint8_t goal_id, share_frame_t *f)
{
    memset(f, 0, sizeof(*f));
    struct owmr_robot_share_goal_t m = {
        .x = raw_field(gx, OWMR_ROBOT_SHARE_GOAL_X_SCALE, OWMR_ROBOT_SHARE_GOAL_X_RAW_MIN,
                       OWMR_ROBOT_SHARE_GOAL_X_RAW_MAX),
        .y = raw_field(gy, OWMR_ROBOT_SHARE_GOAL_Y_SCALE, OWMR_ROBOT_SHARE_GOAL_Y_RAW_MIN,
                       OWMR_ROBOT_SHARE_GOAL_Y_RAW_MAX),
        .goal_id = goal_id,
    };
    f->id = OWMR_ROBOT_SHARE_GOAL_ID(t->node);
    f->dlc = OWMR_ROBOT_SHARE_GOAL_LENGTH;
    (void)owmr_robot_share_goal_pack(f->data, &m, sizeof(f->data));
    (void)e2e_tx_protect(&t->goal, f->data);
}

int share_rx_init(share_rx_t *r, uint8_t self)
{
    if (r == NULL || self < 1u || self > OWMR_NODE_ID_MAX) {
        return -EINVAL;
    }
    memset(r, 0, sizeof(*r));
    r->self = self;
    for (uint8_t n = 1; n < SHARE_NODES; n++) {
        share_peer_t *p = &r->peer[n];
        p->pend_pose_step = -1;
        p->pend_vel_step = -1;
        e2e_cfg_t cfg = {OWMR_ROBOT_SHARE_POSE_DATA_ID(n), OWMR_ROBOT_SHARE_POSE_LENGTH,
                         OWMR_E2E_MAX_DELTA, OWMR_E2E_RESYNC_MS, OWMR_E2E_SYNC_COUNTER};
        (void)e2e_rx_init(&p->rx_pose, &cfg);
        cfg.data_id = OWMR_ROBOT_SHARE_VEL_DATA_ID(n);
        cfg.dlc = OWMR_ROBOT_SHARE_VEL_LENGTH;
        (void)e2e_rx_init(&p->rx_vel, &cfg);
        cfg.data_id = OWMR_ROBOT_SHARE_GOAL_DATA_ID(n);
        cfg.dlc = OWMR_ROBOT_SHARE_GOAL_LENGTH;
        (void)e2e_rx_init(&p->rx_goal, &cfg);
    }
    return 0;
}

int share_rx_listen(share_rx_t *r, uint8_t node)
{
    if (r == NULL || node < 1u || node > OWMR_NODE_ID_MAX || node == r->self) {
        return -EINVAL;
    }
    r->listen[node] = true;
    return 0;
}

size_t share_rx_ids(const share_rx_t *r, uint16_t *ids, size_t max)
{
    size_t k = 0;
    for (uint8_t n = 1; n < SHARE_NODES; n++) {
        if (!r->listen[n] || k + SHARE_IDS_PER_NODE > max) {
            continue;
        }
        ids[k++] = OWMR_ROBOT_SHARE_POSE_ID(n);
        ids[k++] = OWMR_ROBOT_SHARE_VEL_ID(n);
        ids[k++] = OWMR_ROBOT_SHARE_GOAL_ID(n);
    }
    return k;
}

void share_rx_set_epoch(share_rx_t *r, int64_t epoch)
{
    r->epoch = epoch;
}

bool share_rx_fresh(const share_rx_t *r, uint8_t node, int64_t k)
{
    if (r == NULL || node == 0 || node >= SHARE_NODES) {
        return false;
    }
    const share_peer_t *p = &r->peer[node];
    return p->known && p->epoch == k && p->step == (uint8_t)(k - 1);
}

/* Both halves of one step: the pair is latched. */
static void latch(share_rx_t *r, share_peer_t *p)
{
    if (p->pend_pose_step < 0 || p->pend_pose_step != p->pend_vel_step) {
        return;
    }
    p->known = true;
    p->step = (uint8_t)p->pend_pose_step;
    p->epoch = r->epoch;
    p->x = p->px;
    p->y = p->py;
    p->vx = p->pvx;
    p->vy = p->pvy;
    p->pend_pose_step = -1;
    p->pend_vel_step = -1;
}

int share_rx_frame(share_rx_t *r, uint16_t id, const uint8_t *data, uint8_t dlc, uint32_t now_ms)
{
    const uint8_t n = OWMR_FRAME_NODE(id);
    if (n == 0u || !r->listen[n]) {
        return 0;
    }
    share_peer_t *p = &r->peer[n];
    if (id == OWMR_ROBOT_SHARE_POSE_ID(n)) {
        struct owmr_robot_share_pose_t m;
        if (e2e_rx_check(&p->rx_pose, data, dlc, now_ms) < 0 ||
            owmr_robot_share_pose_unpack(&m, data, dlc) != 0) {
            r->rejected++;
            return -1;
        }
        p->px = m.x * OWMR_ROBOT_SHARE_POSE_X_SCALE;
        p->py = m.y * OWMR_ROBOT_SHARE_POSE_Y_SCALE;
        p->pend_pose_step = m.step;
    } else if (id == OWMR_ROBOT_SHARE_VEL_ID(n)) {
        struct owmr_robot_share_vel_t m;
        if (e2e_rx_check(&p->rx_vel, data, dlc, now_ms) < 0 ||
            owmr_robot_share_vel_unpack(&m, data, dlc) != 0 ||
            !owmr_robot_share_vel_vx_is_in_range(m.vx) ||
            !owmr_robot_share_vel_vy_is_in_range(m.vy)) {
            r->rejected++;
            return -1;
        }
        p->pvx = m.vx * OWMR_ROBOT_SHARE_VEL_VX_SCALE;
        p->pvy = m.vy * OWMR_ROBOT_SHARE_VEL_VY_SCALE;
        p->pend_vel_step = m.step;
    } else if (id == OWMR_ROBOT_SHARE_GOAL_ID(n)) {
        struct owmr_robot_share_goal_t m;
        if (e2e_rx_check(&p->rx_goal, data, dlc, now_ms) < 0 ||
            owmr_robot_share_goal_unpack(&m, data, dlc) != 0) {
            r->rejected++;
            return -1;
        }
        p->have_goal = true;
        p->goal_id = m.goal_id;
        p->gx = m.x * OWMR_ROBOT_SHARE_GOAL_X_SCALE;
        p->gy = m.y * OWMR_ROBOT_SHARE_GOAL_Y_SCALE;
        return 1;
    } else {
        return 0;
    }
    latch(r, p);
    return 1;
}
