/*
 * Kinematics of the four-omni-wheel robot; see kin.h. All set-up arithmetic
 * is integer: J+ = r D^-1 (B^T B)^-1 B^T with B rows [-sin a, cos a, 1] and
 * D = diag(1, 1, R), the inverse by cofactors in 64 bits, and the final
 * scalings by a 128-bit multiply-divide done in 32-bit limbs (init only).
 */
#include "kin.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw_err.h"
#include "fx.h"

typedef struct {
    uint64_t hi;
    uint64_t lo;
} u128_t;

static u128_t mul64x64(uint64_t a, uint64_t b)
{
    uint64_t a0 = (uint32_t)a;
    uint64_t a1 = a >> 32;
    uint64_t b0 = (uint32_t)b;
    uint64_t b1 = b >> 32;
    uint64_t p00 = a0 * b0;
    uint64_t p01 = a0 * b1;
    uint64_t p10 = a1 * b0;
    uint64_t p11 = a1 * b1;
    uint64_t mid = (p00 >> 32) + (uint32_t)p01 + (uint32_t)p10;
    u128_t r;
    r.lo = (mid << 32) | (uint32_t)p00;
    r.hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
    return r;
}

/*
 * round(a * b * 2^sh / d), half away from zero, for d in (0, 2^62] and
 * a * b * 2^(sh + 1) < 2^128; saturates at INT64_MAX. Bit-serial long
 * division: only kin_init uses it.
 */
static int64_t muldiv(uint64_t a, uint64_t b, uint64_t d, int sh)
{
    u128_t n = mul64x64(a, b);
    int s = sh + 1; /* one extra bit for the rounding */
    for (int i = 0; i < s; i++) {
        n.hi = (n.hi << 1) | (n.lo >> 63);
        n.lo <<= 1;
    }
    uint64_t rem = 0;
    uint64_t qhi = 0;
    uint64_t qlo = 0;
    for (int i = 127; i >= 0; i--) {
        uint64_t bit = i >= 64 ? (n.hi >> (i - 64)) & 1u : (n.lo >> i) & 1u;
        rem = (rem << 1) | bit;
        qhi = (qhi << 1) | (qlo >> 63);
        qlo <<= 1;
        if (rem >= d) {
            rem -= d;
            qlo |= 1u;
        }
    }
    if (qhi != 0u || qlo >= UINT64_MAX - 1u) {
        return INT64_MAX;
    }
    uint64_t q = (qlo + 1u) >> 1;
    return q > (uint64_t)INT64_MAX ? INT64_MAX : (int64_t)q;
}

static uint64_t mag64(int64_t v)
{
    return v < 0 ? 0u - (uint64_t)v : (uint64_t)v;
}

static int64_t with_sign(int64_t m, bool neg)
{
    return neg ? -m : m;
}

/* Rounded arithmetic right shift, s >= 1. */
static int64_t rshr(int64_t v, int s)
{
    return (v + ((int64_t)1 << (s - 1))) >> s;
}

/* The largest fraction-bit count f <= KIN_FRAC_MAX (31, so the output
 * shifts stay 32-bit) with every entry of x (Q40) rounded to f bits below
 * 2^30 in magnitude. */
static int pick_frac(const int64_t *x, int n)
{
    uint64_t m = 0;
    for (int i = 0; i < n; i++) {
        uint64_t a = mag64(x[i]);
        m = a > m ? a : m;
    }
    int f = KIN_FRAC_MAX;
    while (f > 0 && (m >> (40 - f)) >= ((uint64_t)1 << 30) - 1u) {
        f--;
    }
    return f;
}

void kin_default_params(kin_params_t *p)
{
    if (p == NULL) {
        return;
    }
    p->alpha[0] = FX(0.78539816339744831); /* 45 deg */
    p->alpha[1] = FX(2.35619449019234492); /* 135 deg */
    p->alpha[2] = FX(3.92699081698724155); /* 225 deg */
    p->alpha[3] = FX(5.49778714378213817); /* 315 deg */
    p->mount_radius_m = KIN_DEFAULT_MOUNT_RADIUS;
    p->wheel_radius_m = KIN_DEFAULT_WHEEL_RADIUS;
}

static void kin_zero(kin_t *k)
{
    kin_t z = {0};
    *k = z;
}

int kin_init(kin_t *k, const kin_params_t *p)
{
    if (k == NULL) {
        return FW_EFAULT;
    }
    kin_zero(k);
    if (p == NULL) {
        return FW_EFAULT;
    }
    fx_t r = p->wheel_radius_m;
    fx_t rr = p->mount_radius_m;
    if (r < KIN_WHEEL_RADIUS_MIN || r > KIN_WHEEL_RADIUS_MAX || rr < KIN_MOUNT_RADIUS_MIN ||
        rr > KIN_MOUNT_RADIUS_MAX) {
        return FW_EINVAL;
    }

    /* B in Q30: rows [-sin a, cos a, 1]. */
    int32_t b[KIN_NUM_WHEELS][3];
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        int32_t s;
        int32_t c;
        fx_sincos_q30(p->alpha[i], &s, &c);
        b[i][0] = -s;
        b[i][1] = c;
        b[i][2] = (int32_t)1 << 30;
    }

    /*
     * M = B^T B in Q29. Its entries are bounded: m00 + m11 = 4, |m01| <= 2,
     * |m02|, |m12| <= 4, m22 = 4; M is positive semi-definite, so is its
     * adjugate, and every cofactor is at most 16 in magnitude (each product
     * below at most 16, each difference at most 24).
     */
    int64_t m[3][3];
    for (int u = 0; u < 3; u++) {
        for (int v = 0; v < 3; v++) {
            int64_t acc = 0;
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                acc += (int64_t)b[i][u] * b[i][v]; /* Q60, sum <= 2^62 */
            }
            m[u][v] = rshr(acc, 31);
        }
    }

    /* Cofactors in Q58, the adjugate of the symmetric M. */
    int64_t cof[3][3];
    for (int u = 0; u < 3; u++) {
        for (int v = 0; v < 3; v++) {
            int u1 = (u + 1) % 3;
            int u2 = (u + 2) % 3;
            int v1 = (v + 1) % 3;
            int v2 = (v + 2) % 3;
            cof[u][v] = m[u1][v1] * m[u2][v2] - m[u1][v2] * m[u2][v1];
        }
    }

    /* det(M) <= 64 in Q55, from cofactors in Q26 (terms <= 64, 32, 32). */
    int64_t det = 0;
    for (int v = 0; v < 3; v++) {
        det += m[0][v] * rshr(cof[0][v], 32);
    }
    k->det_q30 = rshr(det, 25);
    if (k->det_q30 < KIN_DET_MIN_Q30) {
        kin_zero(k);
        return FW_EINVAL;
    }

    /* J in Q40: [-sin a, cos a, R] / r (entries <= 4000). */
    int64_t j40[KIN_NUM_WHEELS * 3];
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        for (int v = 0; v < 2; v++) {
            int64_t x = muldiv(mag64(b[i][v]), 1u, (uint64_t)r, 26);
            j40[i * 3 + v] = with_sign(x, b[i][v] < 0);
        }
        j40[i * 3 + 2] = muldiv((uint64_t)rr, 1u, (uint64_t)r, 40);
    }

    /*
     * N = adj(M) B^T in Q57 (cofactors in Q27; three terms of at most 16
     * each), so B+ = N / det = 4 N_raw / det_raw; then J+ = r D^-1 B+ in Q40.
     * r <= 2 and |B+| <= 16 keep every intermediate below 2^62.
     */
    int64_t jp40[3 * KIN_NUM_WHEELS];
    for (int u = 0; u < 3; u++) {
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            int64_t n = 0;
            for (int v = 0; v < 3; v++) {
                n += rshr(cof[u][v], 31) * b[i][v];
            }
            uint64_t an = mag64(n);
            int64_t x;
            if (u < 2) {
                x = muldiv((uint64_t)r, an, (uint64_t)det, 40 - 16 - 2);
            } else {
                int64_t y =
                    muldiv((uint64_t)r, an, (uint64_t)det, 56 - 16 - 2); /* (r N/det) 2^56 */
                x = muldiv((uint64_t)y, 1u, (uint64_t)rr, 0);
            }
            jp40[u * KIN_NUM_WHEELS + i] = with_sign(x, n < 0);
        }
    }

    k->j_frac = pick_frac(j40, KIN_NUM_WHEELS * 3);
    k->jp_frac = pick_frac(jp40, 3 * KIN_NUM_WHEELS);
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        for (int v = 0; v < 3; v++) {
            k->j[i][v] = (int32_t)rshr(j40[i * 3 + v], 40 - k->j_frac);
            k->jp[v][i] = (int32_t)rshr(jp40[v * KIN_NUM_WHEELS + i], 40 - k->jp_frac);
        }
    }
    k->p = *p;
    return FW_OK;
}

/*
 * round(acc / 2^f), half up, saturated to fx_t, for f in 1..31, with 32-bit
 * shifts only; counts saturations in *sat.
 */
static fx_t out_round(int64_t acc, int f, unsigned *sat)
{
    const int64_t a = acc + ((int64_t)1 << (f - 1));
    uint32_t lo = (uint32_t)a;
    int32_t hi = (int32_t)(a >> 32);
    fx_t r = (fx_t)((lo >> f) | ((uint32_t)hi << (32 - f)));
    if ((hi >> f) != (r < 0 ? -1 : 0)) { /* bits 63..31+f not all equal: overflow */
        *sat += 1u;
        r = hi < 0 ? FX_MIN : FX_MAX;
    }
    return r;
}

int kin_inverse(const kin_t *k, fx_t vx, fx_t vy, fx_t wz, fx_t w[KIN_NUM_WHEELS])
{
    if (k == NULL || w == NULL) {
        return FW_EFAULT;
    }
    int f = k->j_frac;
    if (f <= 0) {
        return FW_EINVAL; /* not initialised, or kin_init failed */
    }
    unsigned sat = 0;
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        int64_t acc =
            (int64_t)k->j[i][0] * vx + (int64_t)k->j[i][1] * vy + (int64_t)k->j[i][2] * wz;
        w[i] = out_round(acc, f, &sat);
    }
    return sat != 0u ? FW_ERANGE : FW_OK;
}

int kin_forward(const kin_t *k, const fx_t w[KIN_NUM_WHEELS], fx_t *vx, fx_t *vy, fx_t *wz)
{
    if (k == NULL || w == NULL || vx == NULL || vy == NULL || wz == NULL) {
        return FW_EFAULT;
    }
    int f = k->jp_frac;
    if (f <= 0) {
        return FW_EINVAL;
    }
    unsigned sat = 0;
    fx_t out[3];
    for (int u = 0; u < 3; u++) {
        int64_t acc = 0;
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            acc += (int64_t)k->jp[u][i] * w[i];
        }
        out[u] = out_round(acc, f, &sat);
    }
    *vx = out[0];
    *vy = out[1];
    *wz = out[2];
    return sat != 0u ? FW_ERANGE : FW_OK;
}
