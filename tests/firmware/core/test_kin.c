/*
 * Unity tests of the kinematics (kin.h): the default layout against the
 * paper's Eq. 3, random layouts against a double-precision pseudo-inverse
 * computed here by Gauss-Jordan elimination (independent of kin.c's integer
 * cofactors), the error bounds of kin.h, rank-deficient and ill-conditioned
 * layouts, bad radii, NULL pointers and saturation.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fw_err.h"
#include "fx.h"
#include "kin.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

#define LSB (1.0 / 65536.0)
#define PI_D 3.14159265358979323846

static uint32_t rng_state = 0xC0FFEEu;

static uint32_t rng(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

/* Uniform in [lo, hi), quantised to Q16.16. */
static fx_t rng_fx(double lo, double hi)
{
    double u = (double)rng() / 4294967296.0;
    double x = lo + (hi - lo) * u;
    return (fx_t)lround(x * 65536.0);
}

static double d(fx_t a)
{
    return (double)a * LSB;
}

typedef struct {
    double j[KIN_NUM_WHEELS][3];
    double jp[3][KIN_NUM_WHEELS];
    double det_btb;
    double r;
    double jp_max;
} ref_t;

/* J, J+ = (J^T J)^-1 J^T and det(B^T B) in double, for the layout p holds. */
static void reference(const kin_params_t *p, ref_t *ref)
{
    double r = d(p->wheel_radius_m);
    double rr = d(p->mount_radius_m);
    double b[KIN_NUM_WHEELS][3];
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        double a = d(p->alpha[i]);
        b[i][0] = -sin(a);
        b[i][1] = cos(a);
        b[i][2] = 1.0;
        ref->j[i][0] = b[i][0] / r;
        ref->j[i][1] = b[i][1] / r;
        ref->j[i][2] = rr / r;
    }
    /* Augmented [J^T J | J^T], Gauss-Jordan with partial pivoting. */
    double m[3][3 + KIN_NUM_WHEELS];
    double btb[3][3];
    for (int u = 0; u < 3; u++) {
        for (int v = 0; v < 3; v++) {
            double s = 0.0;
            double t = 0.0;
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                s += ref->j[i][u] * ref->j[i][v];
                t += b[i][u] * b[i][v];
            }
            m[u][v] = s;
            btb[u][v] = t;
        }
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            m[u][3 + i] = ref->j[i][u];
        }
    }
    ref->det_btb = btb[0][0] * (btb[1][1] * btb[2][2] - btb[1][2] * btb[2][1]) -
                   btb[0][1] * (btb[1][0] * btb[2][2] - btb[1][2] * btb[2][0]) +
                   btb[0][2] * (btb[1][0] * btb[2][1] - btb[1][1] * btb[2][0]);
    for (int c = 0; c < 3; c++) {
        int piv = c;
        for (int u = c + 1; u < 3; u++) {
            if (fabs(m[u][c]) > fabs(m[piv][c])) {
                piv = u;
            }
        }
        for (int v = 0; v < 3 + KIN_NUM_WHEELS; v++) {
            double t = m[c][v];
            m[c][v] = m[piv][v];
            m[piv][v] = t;
        }
        double f = m[c][c];
        for (int v = 0; v < 3 + KIN_NUM_WHEELS; v++) {
            m[c][v] /= f;
        }
        for (int u = 0; u < 3; u++) {
            if (u != c) {
                double g = m[u][c];
                for (int v = 0; v < 3 + KIN_NUM_WHEELS; v++) {
                    m[u][v] -= g * m[c][v];
                }
            }
        }
    }
    ref->jp_max = 0.0;
    for (int u = 0; u < 3; u++) {
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            ref->jp[u][i] = m[u][3 + i];
            ref->jp_max = fmax(ref->jp_max, fabs(m[u][3 + i]));
        }
    }
    ref->r = r;
}

/* The per-entry bounds of kin.h. */
static double e_j(const kin_t *k, const ref_t *ref)
{
    return ldexp(1.0, -(k->j_frac + 1)) + 4e-9 / ref->r;
}

static double e_jp(const kin_t *k, const ref_t *ref)
{
    return ldexp(1.0, -(k->jp_frac + 1)) + 1.6e-7 / ref->det_btb * ref->jp_max;
}

/* Checks J, J+, inverse and forward of an initialised k against ref. */
static void check_layout(const kin_t *k, const ref_t *ref, int inputs)
{
    char msg[96];
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        for (int v = 0; v < 3; v++) {
            double jq = ldexp((double)k->j[i][v], -k->j_frac);
            double jpq = ldexp((double)k->jp[v][i], -k->jp_frac);
            TEST_ASSERT_DOUBLE_WITHIN(e_j(k, ref), ref->j[i][v], jq);
            TEST_ASSERT_DOUBLE_WITHIN(e_jp(k, ref), ref->jp[v][i], jpq);
        }
    }
    for (int n = 0; n < inputs; n++) {
        fx_t v[3] = {rng_fx(-5.0, 5.0), rng_fx(-5.0, 5.0), rng_fx(-10.0, 10.0)};
        fx_t w[KIN_NUM_WHEELS];
        TEST_ASSERT_EQUAL_INT(FW_OK, kin_inverse(k, v[0], v[1], v[2], w));
        double sum_v = fabs(d(v[0])) + fabs(d(v[1])) + fabs(d(v[2]));
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            double e = ref->j[i][0] * d(v[0]) + ref->j[i][1] * d(v[1]) + ref->j[i][2] * d(v[2]);
            snprintf(msg, sizeof msg, "inverse wheel %d", i);
            TEST_ASSERT_DOUBLE_WITHIN_MESSAGE(0.5 * LSB + e_j(k, ref) * sum_v + 1e-12, e, d(w[i]), msg);
        }
        fx_t wi[KIN_NUM_WHEELS];
        double sum_w = 0.0;
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            wi[i] = rng_fx(-200.0, 200.0);
            sum_w += fabs(d(wi[i]));
        }
        fx_t out[3];
        TEST_ASSERT_EQUAL_INT(FW_OK, kin_forward(k, wi, &out[0], &out[1], &out[2]));
        for (int u = 0; u < 3; u++) {
            double e = 0.0;
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                e += ref->jp[u][i] * d(wi[i]);
            }
            snprintf(msg, sizeof msg, "forward component %d", u);
            TEST_ASSERT_DOUBLE_WITHIN_MESSAGE(0.5 * LSB + e_jp(k, ref) * sum_w + 1e-12, e, d(out[u]), msg);
        }
    }
}

static void test_default_layout_matches_eq3(void)
{
    kin_params_t p;
    kin_t k;
    kin_default_params(&p);
    TEST_ASSERT_EQUAL_INT32(FX(0.78539816339744831), p.alpha[0]);
    TEST_ASSERT_EQUAL_INT32(FX(5.49778714378213817), p.alpha[3]);
    TEST_ASSERT_EQUAL_INT32(FX(0.20), p.mount_radius_m);
    TEST_ASSERT_EQUAL_INT32(FX(0.05), p.wheel_radius_m);
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &p));
    TEST_ASSERT_EQUAL_INT(26, k.j_frac);
    TEST_ASSERT_EQUAL_INT(31, k.jp_frac);
    TEST_ASSERT_DOUBLE_WITHIN(1e-6, 16.0, ldexp((double)k.det_q30, -30));
    /* Eq. 3: J+ = r/2 [-sin a; cos a; 1/(2R)] for this symmetric layout. */
    double r = d(p.wheel_radius_m);
    double rr = d(p.mount_radius_m);
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        double a = d(p.alpha[i]);
        TEST_ASSERT_DOUBLE_WITHIN(1e-6, -r / 2 * sin(a), ldexp((double)k.jp[0][i], -k.jp_frac));
        TEST_ASSERT_DOUBLE_WITHIN(1e-6, r / 2 * cos(a), ldexp((double)k.jp[1][i], -k.jp_frac));
        TEST_ASSERT_DOUBLE_WITHIN(1e-6, r / (4 * rr), ldexp((double)k.jp[2][i], -k.jp_frac));
    }
    ref_t ref;
    reference(&p, &ref);
    check_layout(&k, &ref, 500);
}

static void test_pure_motions_and_round_trip(void)
{
    kin_params_t p;
    kin_t k;
    kin_default_params(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &p));
    fx_t w[KIN_NUM_WHEELS];
    /* Pure rotation: every wheel at R/r * wz. */
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_inverse(&k, 0, 0, FX(1.0), w));
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        TEST_ASSERT_INT32_WITHIN(1, fx_div(p.mount_radius_m, p.wheel_radius_m), w[i]);
    }
    /* Zero in, zero out. */
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_inverse(&k, 0, 0, 0, w));
    for (int i = 0; i < KIN_NUM_WHEELS; i++) {
        TEST_ASSERT_EQUAL_INT32(0, w[i]);
    }
    /* forward(inverse(v)) == v up to one LSB. */
    for (int n = 0; n < 1000; n++) {
        fx_t v[3] = {rng_fx(-3.0, 3.0), rng_fx(-3.0, 3.0), rng_fx(-6.0, 6.0)};
        fx_t out[3];
        TEST_ASSERT_EQUAL_INT(FW_OK, kin_inverse(&k, v[0], v[1], v[2], w));
        TEST_ASSERT_EQUAL_INT(FW_OK, kin_forward(&k, w, &out[0], &out[1], &out[2]));
        for (int u = 0; u < 3; u++) {
            TEST_ASSERT_INT32_WITHIN(1, v[u], out[u]);
        }
    }
}

static void test_random_layouts_within_bounds(void)
{
    int accepted = 0;
    int rejected = 0;
    for (int t = 0; t < 120; t++) {
        kin_params_t p;
        for (int i = 0; i < KIN_NUM_WHEELS; i++) {
            p.alpha[i] = rng_fx(-8.0, 8.0);
        }
        p.mount_radius_m = rng_fx(0.02, 3.0);
        p.wheel_radius_m = rng_fx(0.01, 0.5);
        ref_t ref;
        reference(&p, &ref);
        kin_t k;
        int rc = kin_init(&k, &p);
        if (ref.det_btb < (1.0 / 16.0) * (1.0 - 1e-5)) {
            TEST_ASSERT_EQUAL_INT(FW_EINVAL, rc);
        } else if (ref.det_btb > (1.0 / 16.0) * (1.0 + 1e-5)) {
            TEST_ASSERT_EQUAL_INT(FW_OK, rc);
        }
        if (rc != FW_OK) {
            rejected++;
            continue;
        }
        accepted++;
        check_layout(&k, &ref, 20);
    }
    TEST_ASSERT_TRUE(accepted > 80);
    (void)rejected;
}

static void expect_rejected(double a0, double a1, double a2, double a3)
{
    kin_params_t p;
    kin_default_params(&p);
    p.alpha[0] = (fx_t)lround(a0 * 65536.0);
    p.alpha[1] = (fx_t)lround(a1 * 65536.0);
    p.alpha[2] = (fx_t)lround(a2 * 65536.0);
    p.alpha[3] = (fx_t)lround(a3 * 65536.0);
    kin_t k;
    memset(&k, 0x5A, sizeof k);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &p));
    /* kin.h: on error k is zeroed. */
    TEST_ASSERT_EQUAL_INT32(0, k.det_q30);
    TEST_ASSERT_EQUAL_INT(0, k.j_frac);
    /* A failed instance is unusable, not half-initialised. */
    fx_t w[KIN_NUM_WHEELS];
    fx_t vx;
    fx_t vy;
    fx_t wz;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_inverse(&k, FX(1.0), 0, 0, w));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_forward(&k, w, &vx, &vy, &wz));
}

static void test_rank_deficient_layouts_rejected(void)
{
    expect_rejected(0.0, 0.0, 0.0, 0.0);                       /* rank 1 */
    expect_rejected(1.0, 1.0, 1.0, 1.0 + 2.0 * PI_D);          /* the same mod 2 pi */
    expect_rejected(0.0, 0.0, PI_D / 2, PI_D / 2);             /* two coincident pairs */
    expect_rejected(0.0, PI_D, 0.0, PI_D);                     /* opposite pairs */
    expect_rejected(0.3, 0.3, 0.3, 2.0);                       /* three coincident */
    expect_rejected(0.0, 0.01, 0.02, 0.03);                    /* ill-conditioned */
    expect_rejected(-32768.0, -32768.0, -32768.0, -32768.0);   /* FX_MIN angles */
}

static void test_bad_radii_and_null_rejected(void)
{
    kin_params_t p;
    kin_t k;
    kin_default_params(&p);
    kin_params_t q = p;
    q.wheel_radius_m = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    q.wheel_radius_m = FX(-0.05);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    /* A refused radius leaves no earlier layout usable either. */
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &p));
    TEST_ASSERT_EQUAL_INT32(p.wheel_radius_m, k.p.wheel_radius_m);
    TEST_ASSERT_EQUAL_INT32(p.mount_radius_m, k.p.mount_radius_m);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    fx_t wz[KIN_NUM_WHEELS];
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_inverse(&k, FX(1.0), 0, 0, wz));
    q.wheel_radius_m = KIN_WHEEL_RADIUS_MIN - 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    q.wheel_radius_m = KIN_WHEEL_RADIUS_MAX + 1;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    q.wheel_radius_m = FX_MIN;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    q = p;
    q.mount_radius_m = 0;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    q.mount_radius_m = FX_MAX;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, kin_init(&k, &q));
    /* The extremes of the accepted ranges work. */
    q = p;
    q.wheel_radius_m = KIN_WHEEL_RADIUS_MAX;
    q.mount_radius_m = KIN_MOUNT_RADIUS_MIN;
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &q));
    ref_t ref;
    reference(&q, &ref);
    check_layout(&k, &ref, 50);
    q.wheel_radius_m = KIN_WHEEL_RADIUS_MIN;
    q.mount_radius_m = KIN_MOUNT_RADIUS_MAX;
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &q));
    reference(&q, &ref);
    check_layout(&k, &ref, 0); /* entries only: 4000 rad/m saturates 5 m/s inputs */

    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_init(NULL, &p));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_init(&k, NULL));
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &p));
    fx_t w[KIN_NUM_WHEELS] = {0};
    fx_t v;
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_inverse(NULL, 0, 0, 0, w));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_inverse(&k, 0, 0, 0, NULL));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_forward(&k, NULL, &v, &v, &v));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_forward(&k, w, NULL, &v, &v));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_forward(&k, w, &v, NULL, &v));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_forward(&k, w, &v, &v, NULL));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, kin_forward(NULL, w, &v, &v, &v));
    kin_default_params(NULL); /* no crash */
}

static void test_saturation_reported(void)
{
    kin_params_t p;
    kin_t k;
    kin_default_params(&p);
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &p));
    fx_t w[KIN_NUM_WHEELS];
    /* wheel 1 (45 deg): -sin/r * vx + cos/r * vy + R/r * wz, all terms of one sign. */
    TEST_ASSERT_EQUAL_INT(FW_ERANGE, kin_inverse(&k, FX_MIN, FX_MAX, FX_MAX, w));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, w[0]);
    TEST_ASSERT_EQUAL_INT(FW_ERANGE, kin_inverse(&k, FX_MAX, FX_MIN, FX_MIN, w));
    TEST_ASSERT_EQUAL_INT32(FX_MIN, w[0]);
    /* Extreme wheel speeds stay in range through J+ (entries <= 0.0625). */
    fx_t wi[KIN_NUM_WHEELS] = {FX_MIN, FX_MIN, FX_MIN, FX_MIN};
    fx_t vx;
    fx_t vy;
    fx_t wz;
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_forward(&k, wi, &vx, &vy, &wz));
    TEST_ASSERT_DOUBLE_WITHIN(0.01, -4.0 * 32768.0 * d(p.wheel_radius_m) / (4.0 * d(p.mount_radius_m)), d(wz));
    TEST_ASSERT_INT32_WITHIN(2, 0, vx);
    TEST_ASSERT_INT32_WITHIN(2, 0, vy);
    /* A layout with large J+ entries saturates and says so. */
    kin_params_t q = p;
    q.wheel_radius_m = KIN_WHEEL_RADIUS_MAX;
    q.mount_radius_m = KIN_MOUNT_RADIUS_MIN;
    TEST_ASSERT_EQUAL_INT(FW_OK, kin_init(&k, &q));
    fx_t wmax[KIN_NUM_WHEELS] = {FX_MAX, FX_MAX, FX_MAX, FX_MAX};
    TEST_ASSERT_EQUAL_INT(FW_ERANGE, kin_forward(&k, wmax, &vx, &vy, &wz));
    TEST_ASSERT_EQUAL_INT32(FX_MAX, wz);
}

/* The largest magnitude of n entries. */
static int64_t max_abs(const int32_t *x, int n)
{
    int64_t m = 0;
    for (int i = 0; i < n; i++) {
        int64_t a = x[i] < 0 ? -(int64_t)x[i] : x[i];
        m = a > m ? a : m;
    }
    return m;
}

/* kin.h: j_frac and jp_frac are the most fraction bits (up to
 * KIN_FRAC_MAX) that keep every entry below 2^30 - 1; one bit more would
 * double the largest entry past it. Checked for the default layout and
 * random ones, over J and J+ alike. */
static void test_fraction_bits_are_the_most_that_fit(void)
{
    const int64_t lim = ((int64_t)1 << 30) - 1;
    int checked = 0;
    for (int t = 0; t < 200; t++) {
        kin_params_t p;
        kin_default_params(&p);
        if (t == 1) {
            p.alpha[3] = 0;
        } else if (t == 2) {
            /* R / r = 4000, the largest J entries the ranges allow. */
            p.mount_radius_m = KIN_MOUNT_RADIUS_MAX;
            p.wheel_radius_m = KIN_WHEEL_RADIUS_MIN;
        } else if (t > 2) {
            for (int i = 0; i < KIN_NUM_WHEELS; i++) {
                p.alpha[i] = rng_fx(-8.0, 8.0);
            }
            p.mount_radius_m = rng_fx(0.02, 3.0);
            p.wheel_radius_m = rng_fx(0.01, 0.5);
        }
        kin_t k;
        if (kin_init(&k, &p) != FW_OK) {
            continue;
        }
        int64_t mj = max_abs(&k.j[0][0], KIN_NUM_WHEELS * 3);
        if (t == 1) {
            /* Wheels 1 and 2 at 45 and 135 degrees, wheel 4 at 0: its
             * 1/r = 20 is the largest entry, more than the others' 14.1. */
            TEST_ASSERT_TRUE(mj > 0);
        }
        int64_t mp = max_abs(&k.jp[0][0], 3 * KIN_NUM_WHEELS);
        TEST_ASSERT_TRUE(mj <= lim);
        TEST_ASSERT_TRUE(mp <= lim);
        TEST_ASSERT_TRUE(k.j_frac == KIN_FRAC_MAX || 2 * mj + 1 >= lim);
        TEST_ASSERT_TRUE(k.jp_frac == KIN_FRAC_MAX || 2 * mp + 1 >= lim);
        checked++;
    }
    TEST_ASSERT_TRUE(checked > 100);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_default_layout_matches_eq3);
    RUN_TEST(test_pure_motions_and_round_trip);
    RUN_TEST(test_random_layouts_within_bounds);
    RUN_TEST(test_rank_deficient_layouts_rejected);
    RUN_TEST(test_bad_radii_and_null_rejected);
    RUN_TEST(test_saturation_reported);
    RUN_TEST(test_fraction_bits_are_the_most_that_fit);
    return UNITY_END();
}
