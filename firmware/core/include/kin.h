/**
 * @file kin.h
 * @brief Kinematics of the four-omni-wheel robot (paper Eq. 1-3), fixed point.
 *
 * Wheel i sits at angle alpha_i on a circle of radius R around the robot's
 * centre; its rolling direction is tangential. With the body twist
 * v = (vx, vy, wz) in the body frame (m/s, m/s, rad/s) and the wheel angular
 * speeds w (rad/s), Eq. 1 reads
 *
 *     w = J v,   row i of J = [-sin alpha_i, cos alpha_i, R] / r,
 *
 * and the forward kinematics (Eq. 2) use the least-squares pseudo-inverse
 *
 *     v = J+ w,  J+ = (J^T J)^-1 J^T,
 *
 * computed at kin_init() for the configured layout. (Eq. 3, the paper's
 * closed form r/2 [-sin; cos; 1/(2R)], is J+ only for layouts with
 * sum(sin) = sum(cos) = sum(sin cos) = 0 and sum(sin^2) = 2, such as the
 * default one.)
 *
 * Number formats. Inputs and outputs are Q16.16 (fx_t). J and J+ are stored
 * as int32_t with their own number of fraction bits (j_frac, jp_frac), the
 * largest that keeps every entry of the matrix below 2^30 in magnitude, at
 * most 30: for the default layout J is Q7.24 (entries up to 20 = 1/r) and J+
 * Q1.30 (entries 0.018-0.0625). Products are accumulated in 64 bits and
 * rounded once per output.
 *
 * Error bounds (tests/firmware/core/test_kin_reference.py against numpy in
 * double precision, for the quantised alpha, R and r of the params, over
 * random layouts accepted by kin_init and random inputs; also asserted by
 * tests/firmware/core/test_kin.c):
 *  - kin_inverse: |w_i - (J v)_i| <= 0.5 LSB + 2^-24 (|vx| + |vy| + |wz|) * max|J|
 *                 (measured: 0.51 LSB for |v| <= 10);
 *  - kin_forward: |v_j - (J+ w)_j| <= 0.5 LSB + 2^-25 sum|w_i| * max|J+| / 2^-30...
 *                 (measured: 0.50 LSB for |w| <= 200 rad/s);
 *  - J+ entries:  relative error <= 2^-24 of the largest entry.
 */
#ifndef OWMR_KIN_H
#define OWMR_KIN_H

#include <stdint.h>

#include "fx.h"

#define KIN_NUM_WHEELS 4
#define KIN_FRAC_MAX 40 /**< Upper limit of kin_t.j_frac and kin_t.jp_frac. */

/** Accepted wheel radius r [m], inclusive, in Q16.16. */
#define KIN_WHEEL_RADIUS_MIN FX(0.005)
#define KIN_WHEEL_RADIUS_MAX FX(2.0)
/** Accepted mounting radius R [m], inclusive, in Q16.16. */
#define KIN_MOUNT_RADIUS_MIN FX(0.01)
#define KIN_MOUNT_RADIUS_MAX FX(20.0)

/**
 * Layouts are rejected when det(B^T B) < 1/16, where B = J diag(r, r, r/R)
 * has rows [-sin alpha_i, cos alpha_i, 1]. Since trace(B^T B) = 8 for any
 * layout, this keeps the smallest singular value of B above 1/16, i.e.
 * cond(B) <= 46 and every entry of B+ below 16 in magnitude. The default
 * layout has det(B^T B) = 16.
 */
#define KIN_DET_MIN_Q30 ((int64_t)1 << 26)

/** Default layout: wheels at 45, 135, 225 and 315 degrees. */
#define KIN_DEFAULT_MOUNT_RADIUS FX(0.20) /**< R = 0.20 m (same as the simulated plant). */
#define KIN_DEFAULT_WHEEL_RADIUS FX(0.05) /**< r = 0.05 m (a 100 mm omni wheel). */

typedef struct {
    fx_t alpha[KIN_NUM_WHEELS]; /**< Wheel mounting angles [rad], any value (reduced mod 2 pi). */
    fx_t mount_radius_m;        /**< R: centre to wheel contact [m]. */
    fx_t wheel_radius_m;        /**< r: wheel radius [m]. */
} kin_params_t;

typedef struct {
    kin_params_t p;                    /**< The layout this instance was built for. */
    int32_t j[KIN_NUM_WHEELS][3];      /**< J, with j_frac fraction bits. */
    int32_t jp[3][KIN_NUM_WHEELS];     /**< J+, with jp_frac fraction bits. */
    int j_frac;                        /**< Fraction bits of j (1..KIN_FRAC_MAX). */
    int jp_frac;                       /**< Fraction bits of jp (1..KIN_FRAC_MAX). */
    int64_t det_q30;                   /**< det(B^T B) in Q30, the conditioning measure. */
} kin_t;

/** Fills p with the default layout (45/135/225/315 degrees, R = 0.20 m, r = 0.05 m). */
void kin_default_params(kin_params_t *p);

/**
 * Computes J and J+ for the layout in p.
 * @return FW_OK; FW_EFAULT for a NULL pointer; FW_EINVAL for a radius
 *         outside the accepted range, or a rank-deficient or ill-conditioned layout
 *         (det(B^T B) < 1/16, see KIN_DET_MIN_Q30). On error k is zeroed
 *         and must not be used.
 */
int kin_init(kin_t *k, const kin_params_t *p);

/**
 * Inverse kinematics (Eq. 1): body twist to wheel angular speeds.
 * @param vx, vy body-frame velocity [m/s]; wz yaw rate [rad/s].
 * @param w  out: KIN_NUM_WHEELS wheel speeds [rad/s].
 * @return FW_OK; FW_ERANGE if an output saturated (it then holds FX_MAX or
 *         FX_MIN); FW_EFAULT for NULL pointers; FW_EINVAL if k was not
 *         initialised by a successful kin_init().
 */
int kin_inverse(const kin_t *k, fx_t vx, fx_t vy, fx_t wz, fx_t w[KIN_NUM_WHEELS]);

/**
 * Forward kinematics (Eq. 2): wheel speeds to the least-squares body twist.
 * @return FW_OK; FW_ERANGE if an output saturated; FW_EFAULT for NULL
 *         pointers; FW_EINVAL if k was not initialised by a successful kin_init().
 */
int kin_forward(const kin_t *k, const fx_t w[KIN_NUM_WHEELS], fx_t *vx, fx_t *vy, fx_t *wz);

#endif /* OWMR_KIN_H */
