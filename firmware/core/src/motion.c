/* Motion controller: pose error -> wheel speeds. See motion.h and
 * docs/controller.md. */
#include "motion.h"

#include <stddef.h>

#include "fw_err.h"

#define MOVE_LIMIT ((fx_t)0x40000000) /* 16384 m */
#define HALF_RANGE ((fx_t)0x40000000) /* 16384 m/s */

/* Errors and measurement changes handed to a controller. */
typedef struct {
    fx_t dist;    /* d [m] */
    fx_t heading; /* e_theta [rad] */
    fx_t dx;      /* target - pose, x [m] */
    fx_t dy;      /* target - pose, y [m] */
    fx_t mx;      /* pose - previous pose, x [m], clamped to +-MOVE_LIMIT */
    fx_t my;      /* pose - previous pose, y [m], clamped to +-MOVE_LIMIT */
    fx_t dth;     /* heading change since the last step [rad] */
} ctrl_in_t;

typedef struct {
    void (*reset)(motion_t *m);
    void (*step)(motion_t *m, const ctrl_in_t *in, fx_t out[MOTION_CH_COUNT],
                 motion_telemetry_t *tm);
} ctrl_ops_t;

/* round(n / d) for d > 0, saturated to [-FX_MAX, FX_MAX]. */
static fx_t div_sat(int64_t n, int64_t d)
{
    int64_t q = n >= 0 ? (n + d / 2) / d : -((-n + d / 2) / d);
    if (q > FX_MAX) {
        return FX_MAX;
    }
    if (q < -FX_MAX) {
        return -FX_MAX;
    }
    return (fx_t)q;
}

static inline fx_t clampv(fx_t v, fx_t lo, fx_t hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* a * c + b * d for |c|, |d| <= 1 (sine and cosine), rounded once, saturated.
 */
static inline fx_t dot_unit(fx_t a, fx_t c, fx_t b, fx_t d)
{
    int64_t v = ((int64_t)a * c + (int64_t)b * d + 0x8000) >> 16;
    return v > FX_MAX ? FX_MAX : (v < FX_MIN ? FX_MIN : (fx_t)v);
}

static inline uint64_t sq(fx_t a)
{
    return (uint64_t)((int64_t)a * a); /* <= 2^62 */
}

static inline uint64_t norm2(fx_t a, fx_t b)
{
    return sq(a) + sq(b); /* <= 2^63 */
}

/* The ratio num / den in Q32 for 0 <= num < den: in [0, 2^32). */
static uint32_t ratio_q32(fx_t num, fx_t den)
{
    return fx_frac_q32((uint32_t)num, (uint32_t)den);
}

static void bls_ctrl_reset(motion_t *m)
{
    bls_reset(&m->bls[MOTION_CH_TRANS]);
    bls_reset(&m->bls[MOTION_CH_ROT]);
}

static void bls_ctrl_step(motion_t *m, const ctrl_in_t *in, fx_t out[MOTION_CH_COUNT],
                          motion_telemetry_t *tm)
{
    out[MOTION_CH_TRANS] = bls_step(&m->bls[MOTION_CH_TRANS], in->dist);
    out[MOTION_CH_ROT] = bls_step(&m->bls[MOTION_CH_ROT], in->heading);
    for (int c = 0; c < (int)MOTION_CH_COUNT; c++) {
        tm->si[c] = m->bls[c].si;
        tm->rew[c] = m->bls[c].rew;
        tm->mo[c] = m->bls[c].mo;
    }
}

static void pid_ctrl_reset(motion_t *m)
{
    pidc_reset(&m->pid[MOTION_CH_TRANS]);
    pidc_reset(&m->pid[MOTION_CH_ROT]);
}

static void pid_ctrl_step(motion_t *m, const ctrl_in_t *in, fx_t out[MOTION_CH_COUNT],
                          motion_telemetry_t *tm)
{
    /* The measurement change for translation: the displacement projected on
     * the direction to the target, (m . d) / |d|. |m| <= 2^30 and |d| < 2^31,
     * so the dot product stays within 2^62. */
    fx_t progress = 0;
    if (in->dist > 0) {
        progress = div_sat((int64_t)in->mx * in->dx + (int64_t)in->my * in->dy, in->dist);
    }
    out[MOTION_CH_TRANS] = pidc_step(&m->pid[MOTION_CH_TRANS], in->dist, progress);
    out[MOTION_CH_ROT] = pidc_step(&m->pid[MOTION_CH_ROT], in->heading, in->dth);
    for (int c = 0; c < (int)MOTION_CH_COUNT; c++) {
        tm->si[c] = 0;
        tm->rew[c] = 0;
        tm->mo[c] = out[c];
    }
}

/* Indexed by motion_ctrl_t. */
static const ctrl_ops_t ctrl_table[MOTION_CTRL_COUNT] = {
    [MOTION_CTRL_BLS] = {bls_ctrl_reset, bls_ctrl_step},
    [MOTION_CTRL_PID] = {pid_ctrl_reset, pid_ctrl_step},
};

void motion_default_params(motion_params_t *p)
{
    if (p == NULL) {
        return;
    }
    kin_default_params(&p->kin);
    bls_default_params(&p->bls[MOTION_CH_TRANS], BLS_CH_TRANS);
    bls_default_params(&p->bls[MOTION_CH_ROT], BLS_CH_ROT);
    pidc_default_params(&p->pid[MOTION_CH_TRANS], PIDC_CH_TRANS);
    pidc_default_params(&p->pid[MOTION_CH_ROT], PIDC_CH_ROT);
    p->ctrl = MOTION_CTRL_BLS;
    p->dt = FX(0.01);
    p->v_max = FX(2.0);
    p->w_max = FX(1.5);
    p->a_max = FX(2.0);
    p->alpha_max = FX(4.0);
    p->wheel_max = FX(50.0);
}

int motion_init(motion_t *m, const motion_params_t *p)
{
    if (m == NULL || p == NULL) {
        return FW_EFAULT;
    }
    if ((unsigned)p->ctrl >= (unsigned)MOTION_CTRL_COUNT || p->dt <= 0 || p->dt > FX_ONE ||
        p->v_max <= 0 || p->w_max <= 0 || p->a_max <= 0 || p->alpha_max <= 0 || p->wheel_max <= 0) {
        return FW_EINVAL;
    }
    m->p = *p;
    int rc = kin_init(&m->kin, &p->kin);
    if (rc != FW_OK) {
        return rc;
    }
    for (int c = 0; c < (int)MOTION_CH_COUNT; c++) {
        bls_params_t bp = p->bls[c];
        pidc_params_t pp = p->pid[c];
        bp.dt = p->dt;
        pp.dt = p->dt;
        m->p.bls[c] = bp;
        m->p.pid[c] = pp;
        rc = bls_init(&m->bls[c], &bp);
        if (rc != FW_OK) {
            return rc;
        }
        rc = pidc_init(&m->pid[c], &pp);
        if (rc != FW_OK) {
            return rc;
        }
    }
    m->dv_max = fx_mul(p->a_max, p->dt);
    m->dw_max = fx_mul(p->alpha_max, p->dt);
    m->ctrl = p->ctrl;
    motion_reset(m);
    return FW_OK;
}

void motion_reset(motion_t *m)
{
    if (m == NULL) {
        return;
    }
    for (int c = 0; c < (int)MOTION_CTRL_COUNT; c++) {
        ctrl_table[c].reset(m);
    }
    m->prev_pose.x = 0;
    m->prev_pose.y = 0;
    m->prev_pose.theta = 0;
    m->prev_cmd.vx = 0;
    m->prev_cmd.vy = 0;
    m->prev_cmd.wz = 0;
    m->have_prev = 0;
}

int motion_set_controller(motion_t *m, motion_ctrl_t c)
{
    if (m == NULL) {
        return FW_EFAULT;
    }
    if ((unsigned)c >= (unsigned)MOTION_CTRL_COUNT) {
        return FW_EINVAL;
    }
    if (c != m->ctrl) {
        ctrl_table[c].reset(m);
        m->ctrl = c;
    }
    return FW_OK;
}

void motion_step(motion_t *m, const motion_pose_t *pose, const motion_pose_t *target,
                 const motion_twist_t *ff, fx_t wheels[KIN_NUM_WHEELS], motion_telemetry_t *tm)
{
    if (wheels == NULL) {
        return;
    }
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        wheels[i] = 0;
    }
    if (m == NULL || pose == NULL || target == NULL) {
        return;
    }
    motion_telemetry_t local;
    motion_telemetry_t *t = tm;
    if (t == NULL) {
        t = &local;
    }
    uint32_t flags = 0;

    /* 1. Errors. */
    fx_t dx = fx_sub(target->x, pose->x);
    fx_t dy = fx_sub(target->y, pose->y);
    ctrl_in_t in;
    in.dist = fx_hypot(dx, dy);
    in.heading = fx_wrap_angle(fx_sub(target->theta, pose->theta));
    in.dx = dx;
    in.dy = dy;
    in.mx = 0;
    in.my = 0;
    in.dth = 0;
    if (m->have_prev != 0u) {
        in.mx = clampv(fx_sub(pose->x, m->prev_pose.x), -MOVE_LIMIT, MOVE_LIMIT);
        in.my = clampv(fx_sub(pose->y, m->prev_pose.y), -MOVE_LIMIT, MOVE_LIMIT);
        in.dth = fx_wrap_angle(fx_sub(pose->theta, m->prev_pose.theta));
    }

    /* 2. Controller. */
    fx_t out[MOTION_CH_COUNT];
    ctrl_table[m->ctrl].step(m, &in, out, t);
    fx_t s = out[MOTION_CH_TRANS] > 0 ? out[MOTION_CH_TRANS] : 0;
    fx_t w = out[MOTION_CH_ROT];

    /* 3. Along the direction to the target, plus feed-forward. */
    fx_t vx = 0;
    fx_t vy = 0;
    if (in.dist > 0 && s > 0) {
        /* k = s / d = kh + kl / 2^32 (one division and one fraction), and
         * round(dx k) = dx kh + round(dx kl / 2^32) exactly. |dx| <= d, so
         * |dx kh| <= s and |dx k| <= s: nothing overflows. */
        uint32_t kh = (uint32_t)s / (uint32_t)in.dist;
        uint32_t kl = fx_frac_q32((uint32_t)s - kh * (uint32_t)in.dist, (uint32_t)in.dist);
        vx = dx * (fx_t)kh + fx_scale_q32(dx, kl);
        vy = dy * (fx_t)kh + fx_scale_q32(dy, kl);
    }
    if (ff != NULL) {
        vx = fx_add(vx, ff->vx);
        vy = fx_add(vy, ff->vy);
        w = fx_add(w, ff->wz);
    }

    /* 4. Velocity limits. The components are first kept within +-2^30
     * (16384 m/s, only an absurd feed-forward gets there) so that the norm
     * below cannot saturate. Squared norms in 64 bits: the square root only
     * when a limit acts. */
    vx = clampv(vx, -HALF_RANGE, HALF_RANGE);
    vy = clampv(vy, -HALF_RANGE, HALF_RANGE);
    uint64_t nv = norm2(vx, vy);
    if (nv > sq(m->p.v_max)) {
        fx_t n = fx_hypot_sq(nv); /* >= v_max; ratio_q32 needs it above */
        if (n > m->p.v_max) {
            uint32_t k = ratio_q32(m->p.v_max, n);
            vx = fx_scale_q32(vx, k);
            vy = fx_scale_q32(vy, k);
        }
        flags |= MOTION_FLAG_VEL_LIMIT;
    }
    if (w > m->p.w_max || w < -m->p.w_max) {
        w = clampv(w, -m->p.w_max, m->p.w_max);
        flags |= MOTION_FLAG_VEL_LIMIT;
    }

    /* 5. Acceleration limits. */
    fx_t ddx = fx_sub(vx, m->prev_cmd.vx);
    fx_t ddy = fx_sub(vy, m->prev_cmd.vy);
    uint64_t nd = norm2(ddx, ddy);
    if (nd > sq(m->dv_max)) {
        fx_t n = fx_hypot_sq(nd);
        if (n > m->dv_max) {
            uint32_t k = ratio_q32(m->dv_max, n);
            vx = fx_add(m->prev_cmd.vx, fx_scale_q32(ddx, k));
            vy = fx_add(m->prev_cmd.vy, fx_scale_q32(ddy, k));
        }
        flags |= MOTION_FLAG_ACC_LIMIT;
    }
    fx_t wlo = fx_sub(m->prev_cmd.wz, m->dw_max);
    fx_t whi = fx_add(m->prev_cmd.wz, m->dw_max);
    if (w > whi || w < wlo) {
        w = clampv(w, wlo, whi);
        flags |= MOTION_FLAG_ACC_LIMIT;
    }

    /* 6. World -> body frame: rotation by -theta. */
    fx_t sn;
    fx_t c;
    fx_sincos(pose->theta, &sn, &c);
    fx_t bx = dot_unit(vx, c, vy, sn);
    fx_t by = dot_unit(vy, c, vx, -sn);

    /* 7. Inverse kinematics. */
    if (kin_inverse(&m->kin, bx, by, w, wheels) != FW_OK) {
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            wheels[i] = 0;
        }
        vx = 0;
        vy = 0;
        w = 0;
        bx = 0;
        by = 0;
        flags |= MOTION_FLAG_KIN_ERROR;
    }

    /* 8. Wheel saturation, all four together. */
    fx_t wmax = 0;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        fx_t a = wheels[i] < 0 ? (wheels[i] == FX_MIN ? FX_MAX : -wheels[i]) : wheels[i];
        wmax = a > wmax ? a : wmax;
    }
    if (wmax > m->p.wheel_max) {
        uint32_t k = ratio_q32(m->p.wheel_max, wmax);
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            wheels[i] = fx_scale_q32(wheels[i], k);
        }
        vx = fx_scale_q32(vx, k);
        vy = fx_scale_q32(vy, k);
        w = fx_scale_q32(w, k);
        bx = fx_scale_q32(bx, k);
        by = fx_scale_q32(by, k);
        flags |= MOTION_FLAG_WHEEL_SCALE;
    }

    m->prev_cmd.vx = vx;
    m->prev_cmd.vy = vy;
    m->prev_cmd.wz = w;
    m->prev_pose = *pose;
    m->have_prev = 1;

    t->ctrl = m->ctrl;
    t->dist_err = in.dist;
    t->heading_err = in.heading;
    t->cmd[MOTION_CH_TRANS] = s;
    t->cmd[MOTION_CH_ROT] = out[MOTION_CH_ROT];
    t->body.vx = bx;
    t->body.vy = by;
    t->body.wz = w;
    t->flags = flags;
}
