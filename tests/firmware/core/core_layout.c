/*
 * The layout table of the core's structures, for the ctypes bindings of the
 * pytest comparisons (corelib_control.py, test_kin_reference.py). Compiled
 * into build/host/libowmr_core.so only: the firmware itself carries no table.
 */
#include "bls.h"
#include "ctypes_layout.h"
#include "kin.h"
#include "motion.h"
#include "pid.h"

static const layout_entry_t core_rows[] = {
    /* bls_params_t: bls.h */
    LAYOUT_TYPE(bls_params_t),
    LAYOUT_FIELD(bls_params_t, dt),
    LAYOUT_FIELD(bls_params_t, err_norm),
    LAYOUT_FIELD(bls_params_t, alpha),
    LAYOUT_FIELD(bls_params_t, beta),
    LAYOUT_FIELD(bls_params_t, g_a_init),
    LAYOUT_FIELD(bls_params_t, g_ofc_init),
    LAYOUT_FIELD(bls_params_t, g_a_max),
    LAYOUT_FIELD(bls_params_t, g_ofc_max),
    LAYOUT_FIELD(bls_params_t, rew_max),
    LAYOUT_FIELD(bls_params_t, rew_zero),
    LAYOUT_FIELD(bls_params_t, int_max),
    LAYOUT_FIELD(bls_params_t, out_gain),
    LAYOUT_FIELD(bls_params_t, out_max),

    /* bls_t: bls.h */
    LAYOUT_TYPE(bls_t),
    LAYOUT_FIELD(bls_t, p),
    LAYOUT_FIELD(bls_t, inv_norm),
    LAYOUT_FIELD(bls_t, rho_c),
    LAYOUT_FIELD(bls_t, g_a),
    LAYOUT_FIELD(bls_t, g_ofc),
    LAYOUT_FIELD(bls_t, mo_int),
    LAYOUT_FIELD(bls_t, si),
    LAYOUT_FIELD(bls_t, rew),
    LAYOUT_FIELD(bls_t, mo),
    LAYOUT_FIELD(bls_t, u),

    /* pidc_params_t: pid.h */
    LAYOUT_TYPE(pidc_params_t),
    LAYOUT_FIELD(pidc_params_t, dt),
    LAYOUT_FIELD(pidc_params_t, kp),
    LAYOUT_FIELD(pidc_params_t, ki),
    LAYOUT_FIELD(pidc_params_t, kd),
    LAYOUT_FIELD(pidc_params_t, d_tf),
    LAYOUT_FIELD(pidc_params_t, i_max),
    LAYOUT_FIELD(pidc_params_t, out_min),
    LAYOUT_FIELD(pidc_params_t, out_max),

    /* pidc_t: pid.h */
    LAYOUT_TYPE(pidc_t),
    LAYOUT_FIELD(pidc_t, p),
    LAYOUT_FIELD(pidc_t, kd_over_dt),
    LAYOUT_FIELD(pidc_t, d_alpha),
    LAYOUT_FIELD(pidc_t, ie),
    LAYOUT_FIELD(pidc_t, ie_max),
    LAYOUT_FIELD(pidc_t, p_term),
    LAYOUT_FIELD(pidc_t, i_term),
    LAYOUT_FIELD(pidc_t, d_term),
    LAYOUT_FIELD(pidc_t, u),

    /* kin_params_t: kin.h */
    LAYOUT_TYPE(kin_params_t),
    LAYOUT_FIELD(kin_params_t, alpha),
    LAYOUT_FIELD(kin_params_t, mount_radius_m),
    LAYOUT_FIELD(kin_params_t, wheel_radius_m),

    /* kin_t: kin.h */
    LAYOUT_TYPE(kin_t),
    LAYOUT_FIELD(kin_t, p),
    LAYOUT_FIELD(kin_t, j),
    LAYOUT_FIELD(kin_t, jp),
    LAYOUT_FIELD(kin_t, j_frac),
    LAYOUT_FIELD(kin_t, jp_frac),
    LAYOUT_FIELD(kin_t, det_q30),

    /* motion_pose_t: motion.h */
    LAYOUT_TYPE(motion_pose_t),
    LAYOUT_FIELD(motion_pose_t, x),
    LAYOUT_FIELD(motion_pose_t, y),
    LAYOUT_FIELD(motion_pose_t, theta),

    /* motion_twist_t: motion.h */
    LAYOUT_TYPE(motion_twist_t),
    LAYOUT_FIELD(motion_twist_t, vx),
    LAYOUT_FIELD(motion_twist_t, vy),
    LAYOUT_FIELD(motion_twist_t, wz),

    /* motion_params_t: motion.h */
    LAYOUT_TYPE(motion_params_t),
    LAYOUT_FIELD(motion_params_t, kin),
    LAYOUT_FIELD(motion_params_t, bls),
    LAYOUT_FIELD(motion_params_t, pid),
    LAYOUT_FIELD(motion_params_t, ctrl),
    LAYOUT_FIELD(motion_params_t, dt),
    LAYOUT_FIELD(motion_params_t, v_max),
    LAYOUT_FIELD(motion_params_t, w_max),
    LAYOUT_FIELD(motion_params_t, a_max),
    LAYOUT_FIELD(motion_params_t, alpha_max),
    LAYOUT_FIELD(motion_params_t, wheel_max),

    /* motion_telemetry_t: motion.h */
    LAYOUT_TYPE(motion_telemetry_t),
    LAYOUT_FIELD(motion_telemetry_t, ctrl),
    LAYOUT_FIELD(motion_telemetry_t, dist_err),
    LAYOUT_FIELD(motion_telemetry_t, heading_err),
    LAYOUT_FIELD(motion_telemetry_t, si),
    LAYOUT_FIELD(motion_telemetry_t, rew),
    LAYOUT_FIELD(motion_telemetry_t, mo),
    LAYOUT_FIELD(motion_telemetry_t, cmd),
    LAYOUT_FIELD(motion_telemetry_t, body),
    LAYOUT_FIELD(motion_telemetry_t, flags),

    /* motion_t: motion.h */
    LAYOUT_TYPE(motion_t),
    LAYOUT_FIELD(motion_t, p),
    LAYOUT_FIELD(motion_t, kin),
    LAYOUT_FIELD(motion_t, bls),
    LAYOUT_FIELD(motion_t, pid),
    LAYOUT_FIELD(motion_t, ctrl),
    LAYOUT_FIELD(motion_t, dv_max),
    LAYOUT_FIELD(motion_t, dw_max),
    LAYOUT_FIELD(motion_t, prev_pose),
    LAYOUT_FIELD(motion_t, prev_cmd),
    LAYOUT_FIELD(motion_t, have_prev),
};

/* The table above; *count is its number of rows (a layout_fn, ctypes_layout.h). */
const layout_entry_t *core_layout(size_t *count);

const layout_entry_t *core_layout(size_t *count)
{
    *count = LAYOUT_COUNT(core_rows);
    return core_rows;
}
