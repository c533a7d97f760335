/* Brain-limbic-system controller, one channel. See bls.h and
 * docs/controller.md. */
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

/* round(a * b * c / 2^32) for a, b in [0, 1] (Q16.16): a * b <= 2^32, and
 * below 2^32 it is a Q32 fraction, so the product is fx_scale_q32 (one
 * SMMLAR on the M4); a * b = 2^32 (both 1.0) gives c. The result is at most
 * |c|. */
static fx_t mul3_unit(fx_t a, fx_t b, fx_t c)
{
    uint64_t ab = (uint64_t)(uint32_t)a * (uint32_t)b; /* <= 2^32 */
    return (ab >> 32) != 0u ? c : fx_scale_q32(c, (uint32_t)ab);
}

static fx_t sig_curve(fx_t rho)
{
    /* 12 (rho - 0.5), rho in [0, 1], so the argument is in [-6, 6]. */
    return fx_sigmoid((fx_t)(SIG_SLOPE * (rho - FX_HALF)));
}

static fx_t sin_curve(fx_t rho)
{
    return fx_sin(fx_mul(FX_HALF_PI, rho));
}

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
    fx_t r = rho > FX_ONE ? FX_ONE : rho;
    fx_t si = r <= rho_c ? sin_curve(r) : sig_curve(r);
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

/* Eq. 11/12 with the guard of bls.h: 1/(SI I) is only used when it is
 * below rew_max - SI, so SI I > 1/rew_max; otherwise Rew = rew_max. SI and I
 * are Q16.16, so q = SI * I is Q32 and 1/(SI I) in Q16.16 is 2^48 / q, formed
 * as a normalised reciprocal (no division): q = D 2^(64 - sh) with D in
 * [0.5, 1), so 2^48 / q = (1/D) 2^(sh - 16). Error < 1 LSB for any result
 * below 2^26 (BLS_PARAM_MAX). */
static fx_t reward(const bls_t *s, fx_t si)
{
    if (si <= 0) {
        return s->p.rew_zero;
    }
    uint64_t q = (uint64_t)(uint32_t)si * (uint32_t)s->mo_int; /* <= 2^16 * 2^31 */
    fx_t room = s->p.rew_max - si;                             /* rew_max - 1 <= room < rew_max */
    if (q == 0u || room <= 0) {
        return s->p.rew_max;
    }
    int sh = __builtin_clzll(q); /* >= 17 */
    if (sh >= 46) {
        return s->p.rew_max; /* q < 2^18: 1/(SI I) > 2^30 > room */
    }
    uint32_t d = (uint32_t)((q << sh) >> 32);
    uint32_t r = fx_recip_q30(d); /* 2^30 / D, in [2^30, 2^31] */
    int down = 46 - sh;           /* 1..29 */
    uint32_t recip = (r + (1u << (down - 1))) >> down;
    if (recip >= (uint32_t)room) {
        return s->p.rew_max;
    }
    return si + (fx_t)recip; /* < si + room = rew_max */
}

/* Rounded Q16.16 product for operands whose product is known to fit. */
static inline fx_t qmul(fx_t a, fx_t b)
{
    return (fx_t)(((int64_t)a * b + 0x8000) >> 16);
}

static inline fx_t clamp_q(int64_t v, fx_t lo, fx_t hi)
{
    return v < lo ? lo : (v > hi ? hi : (fx_t)v);
}

fx_t bls_step(bls_t *s, fx_t err)
{
    if (s == NULL) {
        return 0;
    }
    const bls_params_t *p = &s->p;
    /* rho = |err| / err_norm, clamped to 1 before it can overflow. */
    uint32_t mag = err < 0 ? 0u - (uint32_t)err : (uint32_t)err;
    uint64_t rho64 = ((uint64_t)mag * (uint32_t)s->inv_norm + 0x8000u) >> 16;
    fx_t rho = rho64 > (uint64_t)FX_ONE ? FX_ONE : (fx_t)rho64;
    fx_t si = 0;
    if (rho > 0) {
        si = fx_clamp(rho <= s->rho_c ? sin_curve(rho) : sig_curve(rho), 0, FX_ONE);
    }

    /* |G| <= BLS_PARAM_MAX and SI <= 1: the products and their difference
     * fit easily; so do the sums below (|delta G| <= 3 BLS_PARAM_MAX). */
    fx_t a = qmul(s->g_a, si);
    fx_t ofc = qmul(s->g_ofc, si);
    fx_t mo = a - ofc;
    fx_t rew = reward(s, si);

    /* Eq. 7: monotonic amygdala learning (alpha, SI <= 1, |Rew - A| <= 2
     * BLS_PARAM_MAX). */
    fx_t da = rew - a;
    if (da > 0) {
        fx_t g = s->g_a + mul3_unit(p->alpha, si, da);
        s->g_a = g < p->g_a_max ? g : p->g_a_max;
    }
    /* Eq. 8: inhibitory OFC learning (|MO - Rew| <= 3 BLS_PARAM_MAX). */
    fx_t go = s->g_ofc + mul3_unit(p->beta, si, mo - rew);
    s->g_ofc = go < -p->g_ofc_max ? -p->g_ofc_max : (go > p->g_ofc_max ? p->g_ofc_max : go);

    s->mo_int = clamp_q((int64_t)s->mo_int + qmul(mo, p->dt), 0, p->int_max);

    fx_t u = clamp_q(((int64_t)p->out_gain * mo + 0x8000) >> 16, -p->out_max, p->out_max);
    if (err < 0) {
        u = -u;
    }
    s->si = si;
    s->rew = rew;
    s->mo = mo;
    s->u = u;
    return u;
}
