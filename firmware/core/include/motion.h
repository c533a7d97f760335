/**
 * @file motion.h
 * @brief Motion controller: world-frame pose error to four wheel speeds.
 *
 * One step, at the fixed period dt:
 *  1. errors: (dx, dy) = target - pose, d = |(dx, dy)|,
 *     e_theta = wrap(theta_target - theta);
 *  2. the selected controller (BLS or PID, chosen at run time through a table
 *     indexed by motion_ctrl_t) turns d into a speed s in [0, s_max] and
 *     e_theta into a yaw rate omega;
 *  3. s is applied along the direction to the target, (dx, dy) / d, in the
 *     world frame, and the optional world-frame feed-forward twist is added;
 *  4. velocity limits: |v| <= v_max (the vector is scaled, its direction
 *     kept), |omega| <= w_max;
 *  5. acceleration limits against the previous command: |dv| <= a_max dt
 *     (the change is scaled as a vector), |d omega| <= alpha_max dt;
 *  6. v is rotated into the body frame by -theta;
 *  7. inverse kinematics (kin.h) to the four wheel speeds;
 *  8. wheel saturation: if max |w_i| > wheel_max, all four are scaled by
 *     wheel_max / max |w_i|, so the direction of motion is kept; the stored
 *     previous command is scaled with them.
 *
 * The PID's derivative term is taken on the measurement: for translation the
 * robot's displacement since the last step projected on the direction to the
 * target, for rotation the wrapped heading change, so a new target never
 * kicks it. Switching the controller resets the newly selected one; the
 * acceleration limit keeps the command continuous across the switch.
 *
 * Scaling and overflow: every ratio (direction, limit and wheel scaling) is
 * one 64-bit division to a Q32 factor (rounded down, so a scaled value never
 * exceeds its limit) and products rounded once; all sums saturate. Poses are
 * metres and radians (|x|, |y| < 16384 m keep the differences exact);
 * angles may be unwrapped (|theta| < 16384 rad).
 *
 * Error against the double model (tests/reference/motion.py): 40 steps from a
 * fresh state at random poses, targets and feed-forward, wheel speeds within
 * MOTION_WHEEL_ERR_BOUND rad/s.
 * Closed loop on the ideal plant (0,0,0) -> (12 m, 11 m, 2 pi / 3):
 * trajectory within MOTION_TRAJ_ERR_BOUND m of the double run, and the final
 * position error below MOTION_FINAL_ERR_BOUND m, for BLS and for PID
 * (tests/firmware/core/test_control_reference.py).
 */
#ifndef OWMR_MOTION_H
#define OWMR_MOTION_H

#include <stdint.h>

#include "bls.h"
#include "fx.h"
#include "kin.h"
#include "pid.h"

/** Largest wheel-speed difference to the double model [rad/s] (measured 0.0072: the
 * controllers' output error times 1/r = 20). */
#define MOTION_WHEEL_ERR_BOUND FX(0.02)
/** Largest position [m] and heading [rad] difference along a closed-loop run to the
 * double run (measured 1.8e-4 m, 3.0e-5 rad). */
#define MOTION_TRAJ_ERR_BOUND FX(0.002)
/** Largest final position [m] and heading [rad] error of the closed-loop runs after 20 s:
 * the PID's dither around the target, i_max dt / ((1 - kp dt) 0.9) = 2.24e-4 m (measured
 * 3.3e-5 m fixed point, 1.7e-4 m for the double PID). */
#define MOTION_FINAL_ERR_BOUND FX(0.000225)

/** The controllers, in the order of the dispatch table. */
typedef enum {
    MOTION_CTRL_BLS = 0, /**< Brain-limbic-system controller (bls.h). */
    MOTION_CTRL_PID,     /**< PID baseline (pid.h). */
    MOTION_CTRL_COUNT
} motion_ctrl_t;

/** The two control channels. */
typedef enum {
    MOTION_CH_TRANS = 0, /**< Distance -> speed along the direction to the target. */
    MOTION_CH_ROT,       /**< Heading error -> yaw rate. */
    MOTION_CH_COUNT
} motion_channel_t;

/** Bits of motion_telemetry_t.flags. */
#define MOTION_FLAG_VEL_LIMIT 0x01u   /**< Velocity limit (v or omega) applied. */
#define MOTION_FLAG_ACC_LIMIT 0x02u   /**< Acceleration limit applied. */
#define MOTION_FLAG_WHEEL_SCALE 0x04u /**< Wheel speeds scaled down together. */
#define MOTION_FLAG_KIN_ERROR 0x08u   /**< Kinematics failed; wheels set to 0. */

/** A pose in the world frame. */
typedef struct {
    fx_t x;     /**< [m] */
    fx_t y;     /**< [m] */
    fx_t theta; /**< [rad] */
} motion_pose_t;

/** A twist (velocity) in the world frame. */
typedef struct {
    fx_t vx; /**< [m/s] */
    fx_t vy; /**< [m/s] */
    fx_t wz; /**< [rad/s] */
} motion_twist_t;

/** Parameters of the motion controller. */
typedef struct {
    kin_params_t kin;                   /**< Wheel layout. */
    bls_params_t bls[MOTION_CH_COUNT];  /**< BLS, per channel. */
    pidc_params_t pid[MOTION_CH_COUNT]; /**< PID, per channel. */
    motion_ctrl_t ctrl;                 /**< Controller selected at init. */
    fx_t dt;                            /**< Control period [s]; copied into bls/pid. */
    fx_t v_max;                         /**< Translation speed limit [m/s], > 0. */
    fx_t w_max;                         /**< Yaw-rate limit [rad/s], > 0. */
    fx_t a_max;                         /**< Translation acceleration limit [m/s^2], > 0. */
    fx_t alpha_max;                     /**< Yaw acceleration limit [rad/s^2], > 0. */
    fx_t wheel_max;                     /**< Wheel speed limit [rad/s], > 0. */
} motion_params_t;

/** What one step computed, for the CAN node's telemetry. */
typedef struct {
    motion_ctrl_t ctrl;        /**< Controller that ran. */
    fx_t dist_err;             /**< d [m]. */
    fx_t heading_err;          /**< e_theta [rad], wrapped. */
    fx_t si[MOTION_CH_COUNT];  /**< BLS sensory inputs (0 under PID). */
    fx_t rew[MOTION_CH_COUNT]; /**< BLS rewards (0 under PID). */
    fx_t mo[MOTION_CH_COUNT];  /**< BLS MO, or the PID output, per channel. */
    fx_t cmd[MOTION_CH_COUNT]; /**< Controller outputs s [m/s] and omega [rad/s]. */
    motion_twist_t body;       /**< Commanded body twist after all limits. */
    uint32_t flags;            /**< MOTION_FLAG_* bits. */
} motion_telemetry_t;

/** Motion controller state. */
typedef struct {
    motion_params_t p;           /**< Copy of the parameters. */
    kin_t kin;                   /**< Kinematics. */
    bls_t bls[MOTION_CH_COUNT];  /**< BLS channels. */
    pidc_t pid[MOTION_CH_COUNT]; /**< PID channels. */
    motion_ctrl_t ctrl;          /**< Selected controller. */
    fx_t dv_max;                 /**< a_max * dt. */
    fx_t dw_max;                 /**< alpha_max * dt. */
    motion_pose_t prev_pose;     /**< Pose at the previous step. */
    motion_twist_t prev_cmd;     /**< World-frame command of the previous step. */
    uint8_t have_prev;           /**< prev_pose is valid. */
} motion_t;

/** Fills p with the documented defaults (docs/controller.md), dt = 10 ms. */
void motion_default_params(motion_params_t *p);

/**
 * Checks p, initialises kinematics and both controllers of both channels
 * (with p->dt), selects p->ctrl.
 * @return FW_OK, FW_EFAULT on NULL, FW_EINVAL on a bad parameter or
 *         controller, or the kinematics' error for a rank-deficient layout.
 */
int motion_init(motion_t *m, const motion_params_t *p);

/** Resets both controllers, the previous command and pose. */
void motion_reset(motion_t *m);

/**
 * Selects the controller; the newly selected one is reset.
 * @return FW_OK, FW_EFAULT, or FW_EINVAL if c >= MOTION_CTRL_COUNT.
 */
int motion_set_controller(motion_t *m, motion_ctrl_t c);

/**
 * One control step. ff (world-frame feed-forward twist) and tm may be NULL.
 * wheels receives KIN_NUM_WHEELS wheel speeds [rad/s], |w_i| <= wheel_max.
 */
void motion_step(motion_t *m, const motion_pose_t *pose, const motion_pose_t *target,
                 const motion_twist_t *ff, fx_t wheels[KIN_NUM_WHEELS], motion_telemetry_t *tm);

#endif /* OWMR_MOTION_H */
