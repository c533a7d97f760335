/**
 * @file pid.h
 * @brief PID controller, the paper's baseline, one channel per instance.
 *
 * Names carry the prefix pidc_ (pidc_t, pidc_params_t) so that they never
 * clash with POSIX pid_t when the core is built into a Linux process.
 *
 *     P = kp e
 *     I = ki * integral(e dt)            clamped to [-i_max, i_max]
 *     D = low-pass(-kd dy / dt)          derivative on measurement
 *     u = clamp(P + I + D, out_min, out_max)
 *
 * - e is the channel error (setpoint - measurement); dy is the change of the
 *   measurement since the last step, given by the caller (the motion
 *   controller passes the robot's progress towards the target, or its
 *   wrapped heading change), so a jump of the setpoint never kicks D.
 * - D is filtered by a first-order low pass with time constant d_tf:
 *   D += a (D_raw - D), a = dt / (d_tf + dt).
 * - Anti-windup by clamping (conditional integration): the integral does not
 *   move while the unclamped output is beyond a limit and the error pushes
 *   further out; it is also bounded so that |I| <= i_max.
 *
 * Scaling and overflow: integral(e dt) is kept exactly, as the sum of the
 * Q32 products e * dt in 64 bits, bounded to i_max / ki; I is formed from it
 * with one rounding (0.5 LSB). P, D and the sum P + I + D are formed in 64
 * bits without intermediate saturation (each product rounded once); the
 * stored D is saturated to Q16.16 and the output clamped.
 * Any input, FX_MIN included, gives an output in [out_min, out_max].
 *
 * Error against the double-precision model (tests/reference/pid.py) over
 * randomised 2000-step sequences: |u| error <= PIDC_OUT_ERR_BOUND.
 */
#ifndef OWMR_PID_H
#define OWMR_PID_H

#include <stdint.h>

#include "fx.h"

/** Largest |u| difference to the double model, output units (measured 7.6e-5). */
#define PIDC_OUT_ERR_BOUND FX(0.0005)

/** Parameter limit checked by pidc_init() for gains and i_max. */
#define PIDC_PARAM_MAX FX(1000.0)

/** Which channel a default parameter set is for. */
typedef enum {
    PIDC_CH_TRANS = 0, /**< Distance error [m] -> speed [m/s], output in [0, v]. */
    PIDC_CH_ROT,       /**< Heading error [rad] -> yaw rate [rad/s]. */
    PIDC_CH_COUNT
} pidc_channel_t;

/** PID parameters. All Q16.16. */
typedef struct {
    fx_t dt;      /**< Control period [s], 0 < dt <= 1. */
    fx_t kp;      /**< Proportional gain, 0 <= kp <= PIDC_PARAM_MAX. */
    fx_t ki;      /**< Integral gain [1/s], 0 <= ki <= PIDC_PARAM_MAX. */
    fx_t kd;      /**< Derivative gain [s], 0 <= kd <= PIDC_PARAM_MAX. */
    fx_t d_tf;    /**< Derivative filter time constant [s], >= 0 (0: unfiltered). */
    fx_t i_max;   /**< Bound of |I|, 0 <= i_max <= PIDC_PARAM_MAX. */
    fx_t out_min; /**< Lower output limit. */
    fx_t out_max; /**< Upper output limit, >= out_min. */
} pidc_params_t;

/** PID state. Read the fields for telemetry; write none. */
typedef struct {
    pidc_params_t p; /**< Copy of the parameters. */
    fx_t kd_over_dt; /**< kd / dt, computed at init. */
    fx_t d_alpha;    /**< Filter coefficient dt / (d_tf + dt). */
    int64_t ie;      /**< integral(e dt), Q32 (2^-32 units). */
    int64_t ie_max;  /**< Bound of |ie|: i_max / ki in Q32. */
    fx_t p_term;     /**< Last P. */
    fx_t i_term;     /**< Last I. */
    fx_t d_term;     /**< Filtered D. */
    fx_t u;          /**< Last output. */
} pidc_t;

/** Fills p with the documented defaults of channel ch (docs/controller.md). */
void pidc_default_params(pidc_params_t *p, pidc_channel_t ch);

/**
 * Checks and copies p, resets the state.
 * @return FW_OK, FW_EFAULT on NULL, FW_EINVAL if a parameter is out of range.
 */
int pidc_init(pidc_t *c, const pidc_params_t *p);

/** Zeroes the integral, the filter and the telemetry. */
void pidc_reset(pidc_t *c);

/**
 * One step: e = setpoint - measurement, dy = measurement change since the
 * previous step (0 on the first step). @return u in [out_min, out_max].
 */
fx_t pidc_step(pidc_t *c, fx_t e, fx_t dy);

#endif /* OWMR_PID_H */
