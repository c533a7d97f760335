/* PID baseline, one channel. See pid.h and docs/controller.md. */
#include "pid.h"

#include <stdbool.h>
#include <stddef.h>

#include "fw_err.h"

void pidc_default_params(pidc_params_t *p, pidc_channel_t ch)
{
    if (p == NULL) {
        return;
    }
    p->dt = FX(0.01);
    p->d_tf = FX(0.05);
    if (ch == PIDC_CH_ROT) {
        p->kp = FX(2.0);
        p->ki = FX(1.0);
        p->kd = FX(0.2);
        p->i_max = FX(0.3);
        p->out_min = FX(-1.5);
        p->out_max = FX(1.5);
    } else {
        p->kp = FX(1.0);
        p->ki = FX(0.05);
        p->kd = FX(0.1);
        p->i_max = FX(0.02);
        p->out_min = 0;
        p->out_max = FX(1.8);
    }
}

static int in_range(fx_t v, fx_t lo, fx_t hi)
{
    return v >= lo && v <= hi;
}

int pidc_init(pidc_t *c, const pidc_params_t *p)
{
    if (c == NULL || p == NULL) {
        return FW_EFAULT;
    }
    if (!in_range(p->dt, 1, FX_ONE) || !in_range(p->kp, 0, PIDC_PARAM_MAX) ||
        !in_range(p->ki, 0, PIDC_PARAM_MAX) || !in_range(p->kd, 0, PIDC_PARAM_MAX) ||
        !in_range(p->i_max, 0, PIDC_PARAM_MAX) || !in_range(p->d_tf, 0, PIDC_PARAM_MAX) ||
        p->out_min > p->out_max) {
        return FW_EINVAL;
    }
    c->p = *p;
    c->kd_over_dt = fx_div(p->kd, p->dt);
    c->d_alpha = fx_div(p->dt, fx_add(p->d_tf, p->dt));
    /* i_max * 2^16 * 2^16 <= 2^58 / ki: the Q32 integral whose I is i_max. */
    c->ie_max = p->ki > 0 ? ((int64_t)p->i_max << 32) / (int64_t)p->ki : 0;
    pidc_reset(c);
    return FW_OK;
}

void pidc_reset(pidc_t *c)
{
    if (c == NULL) {
        return;
    }
    c->ie = 0;
    c->p_term = 0;
    c->i_term = 0;
    c->d_term = 0;
    c->u = 0;
}

/* ki * ie / 2^32, rounded; |ki * ie| <= i_max * 2^32 <= 2^58. */
static fx_t i_of(const pidc_t *c)
{
    return (fx_t)(((int64_t)c->p.ki * c->ie + ((int64_t)1 << 31)) >> 32);
}

static inline fx_t sat32(int64_t v)
{
    return v > FX_MAX ? FX_MAX : (v < FX_MIN ? FX_MIN : (fx_t)v);
}

/* round(a * b / 2^16) in 64 bits: |a|, |b| <= 2^31, so |result| <= 2^46. */
static inline int64_t mul64(fx_t a, fx_t b)
{
    return ((int64_t)a * b + 0x8000) >> 16;
}

fx_t pidc_step(pidc_t *c, fx_t e, fx_t dy)
{
    if (c == NULL) {
        return 0;
    }
    const pidc_params_t *p = &c->p;
    /* P, D and their sums are formed in 64 bits (no intermediate
     * saturation); only the stored terms and the output are narrowed. */
    int64_t pt = mul64(p->kp, e);
    fx_t d_raw = sat32(-mul64(c->kd_over_dt, dy));
    fx_t dterm = sat32(c->d_term + mul64(c->d_alpha, sat32((int64_t)d_raw - c->d_term)));

    /* Conditional integration: hold the integral while the output is past a
     * limit and the error would push it further. */
    int64_t pre = pt + c->i_term + dterm;
    bool hold = (pre > p->out_max && e > 0) || (pre < p->out_min && e < 0);
    if (!hold && p->ki > 0) {
        int64_t ie = c->ie + (int64_t)e * (int64_t)p->dt;
        if (ie > c->ie_max) {
            ie = c->ie_max;
        } else if (ie < -c->ie_max) {
            ie = -c->ie_max;
        } else {
            /* inside the limits */
        }
        c->ie = ie;
    }
    fx_t it = i_of(c);
    int64_t sum = pt + it + dterm;
    fx_t u = sum < p->out_min ? p->out_min : (sum > p->out_max ? p->out_max : (fx_t)sum);
    c->p_term = sat32(pt);
    c->i_term = it;
    c->d_term = dterm;
    c->u = u;
    return u;
}
