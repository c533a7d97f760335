/* Brain-limbic-system controller, one channel. See bls.h and docs/controller.md. */
#include "bls.h"

#include <stddef.h>

#include "fw_err.h"

/* Bracket of the sine/sigmoid crossing that the paper means (Eq. 9/10):
 * the sine is above at 0.5, the sigmoid above at 0.75. */
#define RHO_C_LO FX(0.5)
#define RHO_C_HI FX(0.75)
#define SIG_SLOPE 12

void bls_default_params(bls_params_t *p, bls_channel_t ch)
{
    if (p == NULL) {
        return;
    }
    p->dt = FX(0.01);
    p->alpha = FX(0.05);
    p->beta = FX(0.1);
    p->g_a_init = 0;
    p->g_ofc_init = 0;
    p->g_a_max = FX(20.0);
    p->g_ofc_max = FX(20.0);
    p->rew_max = FX(10.0);
    p->rew_zero = FX(1.0);
    p->int_max = FX(1000.0);
    if (ch == BLS_CH_ROT) {
        p->err_norm = FX_PI;
        p->out_gain = FX(1.5);
        p->out_max = FX(1.5);
    } else {
        p->err_norm = FX(5.0);
        p->out_gain = FX(1.8);
        p->out_max = FX(1.8);
    }
}

/* round(a * b * c / 2^32) for a, b in [0, 1] (Q16.16) and |c| < 2^28
 * (4096.0): a * b <= 2^32, so the triple product stays below 2^60. */
static fx_t mul3_unit(fx_t a, fx_t b, fx_t c)
{
    int64_t ab = (int64_t)a * (int64_t)b;
    int64_t p = ab * (int64_t)c;
    int64_t r = p >= 0 ? (p + ((int64_t)1 << 31)) >> 32 : -((-p + ((int64_t)1 << 31)) >> 32);
    if (r > FX_MAX) {
        return FX_MAX;
    }
    if (r < -FX_MAX) {
        return -FX_MAX;
    }
    return (fx_t)r;
}

static fx_t sig_curve(fx_t rho)
{
    /* 12 (rho - 0.5), rho in [0, 1], so the argument is in [-6, 6]. */
    return fx_sigmoid((fx_t)(SIG_SLOPE * (rho - FX_HALF)));
}

static fx_t sin_curve(fx_t rho) { return fx_sin(fx_mul(FX_HALF_PI, rho)); }

fx_t bls_rho_c(void)
{
    fx_t lo = RHO_C_LO;
    fx_t hi = RHO_C_HI;
    /* Invariant: sigmoid(lo) <= sin(lo), sigmoid(hi) > sin(hi). 2^14 LSB wide. */
    while (hi - lo > 1) {
        fx_t mid = lo + (hi - lo) / 2;
        if (sig_curve(mid) <= sin_curve(mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

fx_t bls_si(fx_t rho, fx_t rho_c)
{
    if (rho <= 0) {
        return 0;
    }
    if (rho > FX_ONE) {
        rho = FX_ONE;
    }
    fx_t si = rho <= rho_c ? sin_curve(rho) : sig_curve(rho);
    return fx_clamp(si, 0, FX_ONE);
}

static int param_ok(const bls_params_t *p)
{
    if (p->dt <= 0 || p->dt > FX_ONE || p->err_norm <= 0) {
        return 0;
    }
    if (p->alpha < 0 || p->beta > FX_ONE || p->alpha >= p->beta) {
        return 0;
    }
    if (p->g_a_max < 0 || p->g_a_max > BLS_PARAM_MAX || p->g_ofc_max < 0 ||
            p->g_ofc_max > BLS_PARAM_MAX) {
        return 0;
    }
    if (p->g_a_init < 0 || p->g_a_init > p->g_a_max || p->g_ofc_init < -p->g_ofc_max ||
            p->g_ofc_init > p->g_ofc_max) {
        return 0;
    }
    if (p->rew_max <= 0 || p->rew_max > BLS_PARAM_MAX || p->rew_zero <= 0 ||
            p->rew_zero > p->rew_max) {
        return 0;
    }
    if (p->int_max <= 0 || p->out_gain < 0 || p->out_max < 0) {
        return 0;
    }
    return 1;
}

int bls_init(bls_t *s, const bls_params_t *p)
{
    if (s == NULL || p == NULL) {
        return FW_EFAULT;
    }
    if (!param_ok(p)) {
        return FW_EINVAL;
    }
    s->p = *p;
    s->inv_norm = fx_div(FX_ONE, p->err_norm);
    s->rho_c = bls_rho_c();
    bls_reset(s);
    return FW_OK;
}

void bls_reset(bls_t *s)
{
    if (s == NULL) {
        return;
    }
    s->g_a = s->p.g_a_init;
    s->g_ofc = s->p.g_ofc_init;
    s->mo_int = 0;
    s->si = 0;
    s->rew = 0;
    s->mo = 0;
    s->u = 0;
}

/* Eq. 11/12 with the guard of bls.h: 1/(SI I) is only formed when it is
 * below rew_max, i.e. when SI I > 1/rew_max. SI and I are Q16.16, so
 * SI * I is Q32 and 2^48 / (SI * I) is 1/(SI I) in Q16.16. */
static fx_t reward(const bls_t *s, fx_t si)
{
    if (si <= 0) {
        return s->p.rew_zero;
    }
    int64_t q = (int64_t)si * (int64_t)s->mo_int;
    fx_t room = s->p.rew_max - si; /* rew_max - 1 <= room < rew_max. */
    if (q <= 0 || room <= 0) {
        return s->p.rew_max;
    }
    /* q <= 2^16 * 2^31, so recip <= 2^48 fits; it is compared with room
   * before it is narrowed. */
    int64_t recip = (((int64_t)1 << 48) + q / 2) / q;
    if (recip >= (int64_t)room) {
        return s->p.rew_max;
    }
    return si + (fx_t)recip; /* < si + room = rew_max. */
}

fx_t bls_step(bls_t *s, fx_t err)
{
    if (s == NULL) {
        return 0;
    }
    const bls_params_t *p = &s->p;
    fx_t mag = fx_abs(err);
    fx_t rho = fx_mul(mag, s->inv_norm);
    fx_t si = bls_si(rho, s->rho_c);

    fx_t a = fx_mul(s->g_a, si);
    fx_t ofc = fx_mul(s->g_ofc, si);
    fx_t mo = fx_sub(a, ofc);
    fx_t rew = reward(s, si);

    /* Eq. 7: monotonic amygdala learning. alpha <= 1, si <= 1 and the
   * differences are bounded by 3 * BLS_PARAM_MAX, as mul3_unit requires. */
    fx_t da = rew - a;
    if (da > 0) {
        s->g_a = fx_min(fx_add(s->g_a, mul3_unit(p->alpha, si, da)), p->g_a_max);
    }
    /* Eq. 8: inhibitory OFC learning. */
    fx_t dofc = mo - rew;
    s->g_ofc = fx_clamp(fx_add(s->g_ofc, mul3_unit(p->beta, si, dofc)), -p->g_ofc_max, p->g_ofc_max);

    s->mo_int = fx_clamp(fx_add(s->mo_int, fx_mul(mo, p->dt)), 0, p->int_max);

    fx_t u = fx_clamp(fx_mul(p->out_gain, mo), -p->out_max, p->out_max);
    if (err < 0) {
        u = -u;
    }
    s->si = si;
    s->rew = rew;
    s->mo = mo;
    s->u = u;
    return u;
}
