/**
 * @file bls.h
 * @brief Brain-limbic-system (BLS) controller, one sensing stream per instance.
 *
 * The controller of Kim, Suh & Han (2020), section 3.2, Eq. 4-12, for one
 * channel (translation or rotation); the motion controller runs two of them.
 * With one sensory input SI per channel the sums of Eq. 4, 7 and 8 have one
 * term each:
 *
 *     rho   = min(|err| / err_norm, 1)                       normalised error
 *     SI    = sin(pi/2 rho)             if rho <= rho_c      Eq. 9/10
 *           = 1 / (1 + e^(-12 (rho - 0.5)))  otherwise
 *     A     = G_A SI,  OFC = G_OFC SI,  MO = A - OFC          Eq. 4-6
 *     Rew   = SI + 1 / (SI * I)         if SI > 0             Eq. 11/12
 *           = rew_zero                  if SI = 0
 *     G_A   += alpha SI max(0, Rew - A)                       Eq. 7
 *     G_OFC += beta SI (A - OFC - Rew)                        Eq. 8
 *     I     += MO dt                    (I = integral of MO)
 *     u     = sign(err) clamp(out_gain MO, -out_max, out_max)
 *
 * One step computes SI, A, OFC and MO with the gains learnt so far, the
 * reward from the integral up to the previous step, then learns and adds
 * MO dt to the integral. rho_c is not a parameter: bls_rho_c() computes it
 * by bisection as the crossing of the two curves where the sigmoid overtakes
 * the sine (see docs/controller.md for the three crossings and the choice).
 *
 * A signed error (the heading error) enters SI through its magnitude, and
 * the sign is applied to the output, so SI and the learning stay in the
 * paper's rho in [0, 1].
 *
 * Bounds (every one enforced, none can overflow):
 * - SI in [0, 1];  G_A in [g_a_init, g_a_max], never decreasing;
 *   G_OFC in [-g_ofc_max, g_ofc_max];  I in [0, int_max];
 *   Rew = min(SI + 1 / (SI I), rew_max) in [0, rew_max]: the reciprocal is
 *   only formed when it is below rew_max - SI (so SI I > 1 / rew_max), which
 *   covers SI -> 0 and I -> 0 (the I = 0 of the first step) without an
 *   epsilon; |MO| <= g_a_max + g_ofc_max; |u| <= out_max.
 * - The learning products alpha SI (Rew - A) and beta SI (A - OFC - Rew)
 *   are formed in 64 bits and rounded once (error <= 0.5 LSB per step).
 *
 * Error against the double-precision model (tests/reference/bls.py), over
 * randomised error sequences of 2000 steps with the default parameters:
 * |SI| error <= BLS_SI_ERR_BOUND, |u| error <= BLS_OUT_ERR_BOUND
 * (tests/firmware/core/test_control_reference.py).
 *
 * Per step: one sine or one sigmoid and a normalised Newton reciprocal for
 * 1/(SI I) (no division instruction); about 200 Cortex-M4 instructions plus
 * the sine or sigmoid (make bench-firmware).
 */
#ifndef OWMR_BLS_H
#define OWMR_BLS_H

#include <stdint.h>

#include "fx.h"

/** Which of the two channels a parameter set is meant for (defaults only). */
typedef enum {
    BLS_CH_TRANS = 0, /**< Translation: distance error [m] -> speed [m/s]. */
    BLS_CH_ROT,       /**< Rotation: heading error [rad] -> yaw rate [rad/s]. */
    BLS_CH_COUNT
} bls_channel_t;

/** Largest |SI| difference to the double model: 2 LSB, the whole LSB above the 1.29 LSB
 * of the sine branch (pi/2 rounded, one product, fx_sin); measured 1.01 LSB. */
#define BLS_SI_ERR_BOUND FX(0.0000305)
/** Largest |u| difference to the double model over 2000-step sequences, output units
 * (measured 3.8e-4: the gains drift apart by the learning products' rounding, <= 6.4e-4). */
#define BLS_OUT_ERR_BOUND FX(0.002)

/** Parameter limits checked by bls_init() (they keep every product in range). */
#define BLS_PARAM_MAX FX(1000.0)

/** Parameters of one BLS channel. All Q16.16. */
typedef struct {
    fx_t dt;         /**< Control period [s], > 0, for the integral of MO. */
    fx_t err_norm;   /**< Error at which rho reaches 1 (m or rad), > 0. */
    fx_t alpha;      /**< Amygdala learning rate per step, 0 <= alpha < beta. */
    fx_t beta;       /**< OFC learning rate per step, alpha < beta <= 1. */
    fx_t g_a_init;   /**< Initial amygdala gain, 0 <= g_a_init <= g_a_max. */
    fx_t g_ofc_init; /**< Initial OFC gain, |g_ofc_init| <= g_ofc_max. */
    fx_t g_a_max;    /**< Upper bound of G_A, <= BLS_PARAM_MAX. */
    fx_t g_ofc_max;  /**< Bound of |G_OFC|, <= BLS_PARAM_MAX. */
    fx_t rew_max;    /**< Upper bound of Rew, > 0, <= BLS_PARAM_MAX. */
    fx_t rew_zero;   /**< Rew when SI = 0 (the paper's c_v / c_omega), > 0, <= rew_max. */
    fx_t int_max;    /**< Upper bound of the integral of MO [s], > 0. */
    fx_t out_gain;   /**< Output units per unit of MO (m/s or rad/s), >= 0. */
    fx_t out_max;    /**< Bound of |u| (m/s or rad/s), >= 0. */
} bls_params_t;

/** State of one BLS channel. Read the fields for telemetry; write none. */
typedef struct {
    bls_params_t p; /**< Copy of the parameters. */
    fx_t inv_norm;  /**< 1 / err_norm, computed at init. */
    fx_t rho_c;     /**< Sine/sigmoid crossing, computed at init. */
    fx_t g_a;       /**< Amygdala gain G_A. */
    fx_t g_ofc;     /**< OFC gain G_OFC. */
    fx_t mo_int;    /**< Integral of MO, I [s]. */
    fx_t si;        /**< Last sensory input SI. */
    fx_t rew;       /**< Last reward Rew. */
    fx_t mo;        /**< Last output MO = A - OFC (unsigned domain). */
    fx_t u;         /**< Last signed, bounded output. */
} bls_t;

/** Fills p with the documented defaults of channel ch (docs/controller.md). */
void bls_default_params(bls_params_t *p, bls_channel_t ch);

/**
 * Checks p, copies it, computes rho_c and 1/err_norm and resets the state.
 * @return FW_OK, FW_EFAULT on NULL, FW_EINVAL if a parameter is out of its range.
 */
int bls_init(bls_t *s, const bls_params_t *p);

/** Restores the initial gains, zeroes the integral and the telemetry. */
void bls_reset(bls_t *s);

/**
 * One control step. err is the channel's error (distance >= 0, or signed
 * heading error); any value including FX_MIN is accepted.
 * @return the signed output u, |u| <= out_max.
 */
fx_t bls_step(bls_t *s, fx_t err);

/** SI design function of Eq. 9/10 for rho (clamped into [0, 1]). */
fx_t bls_si(fx_t rho, fx_t rho_c);

/**
 * The crossing of sin(pi/2 rho) and 1/(1+e^(-12(rho-0.5))) in [0.5, 0.75]
 * (about 0.6419), by bisection on the fixed-point functions: 14 halvings of
 * the bracket, so it is the last LSB where the sine is still above.
 */
fx_t bls_rho_c(void);

#endif /* OWMR_BLS_H */
