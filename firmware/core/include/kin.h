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
 * as int32_t with their own number of fraction bits (j_frac, jp_frac): the
 * largest, up to KIN_FRAC_MAX = 31, that keeps every entry below 2^30 in
 * magnitude. For the default layout J has 26 fraction bits (entries up to
 * 14.1 = sin 45 deg / r) and J+ 31 (entries 0.0177 and 0.0625). kin_init computes
 * both from sin/cos in Q30 with 64-bit cofactors and a 128-bit
 * multiply-divide into Q40 before rounding to those formats. kin_inverse and
 * kin_forward accumulate the products in 64 bits (no overflow: |entry| <
 * 2^30, |input| <= 2^31, at most 4 terms) and round once per output, half
 * up; they cost 12 multiply-accumulates each.
 *
 * Error bounds, against J and J+ = pinv(J) evaluated in double precision
 * for the quantised alpha, R and r that the params hold:
 *  - entries of J:   |dJ|  <= E_J  = 2^-(j_frac+1) + 4e-9 / r
 *  - entries of J+:  |dJ+| <= E_J+ = 2^-(jp_frac+1) + 1.6e-7 / det(B^T B) * max|J+|
 *    (the second term is the Q30 sin/cos error carried through the inverse;
 *    for the default layout it is 1e-8 * max|J+|)
 *  - kin_inverse:    |w_i - (J v)_i|  <= 0.5 LSB + E_J  (|vx| + |vy| + |wz|)
 *  - kin_forward:    |v_j - (J+ w)_j| <= 0.5 LSB + E_J+ sum|w_i|
 * Measured (tests/firmware/core/test_kin_reference.py, 386 random accepted
 * layouts with R in [0.02, 3] m, r in [0.01, 0.5] m, 10 inputs each): worst
 * error / bound 0.71 (J), 0.71 (J+), 0.995 (inverse), 0.985 (forward). For the
 * default layout: 0.508 LSB (inverse, |v| <= 3) and 0.504 LSB (forward,
 * |w_i| <= 200 rad/s), and kin_forward(kin_inverse(v)) returned v exactly in
 * 3000 of 3000 trials. tests/firmware/core/test_kin.c asserts the same bounds.
 */
#ifndef OWMR_KIN_H
#define OWMR_KIN_H

#include <stdint.h>

#include "fx.h"

#define KIN_NUM_WHEELS 4
#define KIN_FRAC_MAX                                                                               \
    31 /**< Upper limit of kin_t.j_frac and kin_t.jp_frac (32-bit output shifts). */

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
    kin_params_t p;                /**< The layout this instance was built for. */
    int32_t j[KIN_NUM_WHEELS][3];  /**< J, with j_frac fraction bits. */
    int32_t jp[3][KIN_NUM_WHEELS]; /**< J+, with jp_frac fraction bits. */
    int j_frac;                    /**< Fraction bits of j (1..KIN_FRAC_MAX). */
    int jp_frac;                   /**< Fraction bits of jp (1..KIN_FRAC_MAX). */
    int64_t det_q30;               /**< det(B^T B) in Q30, the conditioning measure. */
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
