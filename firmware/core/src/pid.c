/* PID baseline, one channel. See pid.h and docs/controller.md. */
#include "pid.h"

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

static int in_range(fx_t v, fx_t lo, fx_t hi) { return v >= lo && v <= hi; }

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
    int64_t prod = (int64_t)c->p.ki * c->ie;
    int64_t r = prod >= 0 ? (prod + ((int64_t)1 << 31)) >> 32 : -((-prod + ((int64_t)1 << 31)) >> 32);
    return (fx_t)r;
}

fx_t pidc_step(pidc_t *c, fx_t e, fx_t dy)
{
    if (c == NULL) {
        return 0;
    }
    const pidc_params_t *p = &c->p;
    fx_t pt = fx_mul(p->kp, e);
    fx_t d_raw = fx_neg(fx_mul(c->kd_over_dt, dy));
    fx_t dterm = fx_add(c->d_term, fx_mul(c->d_alpha, fx_sub(d_raw, c->d_term)));

    /* Conditional integration: hold the integral while the output is past a
   * limit and the error would push it further. */
    fx_t pre = fx_add(fx_add(pt, c->i_term), dterm);
    int hold = (pre > p->out_max && e > 0) || (pre < p->out_min && e < 0);
    if (!hold && p->ki > 0) {
        int64_t ie = c->ie + (int64_t)e * (int64_t)p->dt;
        if (ie > c->ie_max) {
            ie = c->ie_max;
        } else if (ie < -c->ie_max) {
            ie = -c->ie_max;
        }
        c->ie = ie;
    }
    fx_t it = i_of(c);
    fx_t u = fx_clamp(fx_add(fx_add(pt, it), dterm), p->out_min, p->out_max);
    c->p_term = pt;
    c->i_term = it;
    c->d_term = dterm;
    c->u = u;
    return u;
}
