/**
 * @file node.h
 * @brief The firmware's CAN node: state machine, watchdogs, frame handling.
 *
 * Portable node logic between a CAN driver (a port) and the motion controller
 * (firmware/core motion.h). It follows the core's rules: no heap, no floating
 * point, no OS header, one instance struct. Frames are packed and unpacked with
 * the codec generated from can_protocol/owmr.dbc (build/gen/owmr.h) and
 * protected with e2e.h. docs/firmware-node.md describes the behaviour; this
 * header is the interface a port uses:
 *
 *   node_init()            once, at boot;
 *   node_rx()              for every received data frame;
 *   node_can_error()       for every CAN error frame / controller error;
 *   node_tick()            real-time mode: once per control period (sends Sync);
 *   node_poll()            often (at least every 10 ms): wall-clock timers;
 *   node_overrun()         real-time mode: missed control periods;
 *   node_tx_pop()          drain the outbox after each of the above;
 *   node_tx_dropped()      a frame the port could not send.
 *
 * Times are a free-running millisecond clock (now_ms, monotonic, wraps).
 * In lockstep mode a control step runs inside node_rx() for each Sync.
 */
#ifndef OWMR_NODE_H
#define OWMR_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "e2e.h"
#include "fx.h"
#include "motion.h"
#include "owmr_protocol.h"

#define NODE_VERSION_MAJOR 1u
#define NODE_VERSION_MINOR 0u

#define NODE_OUTBOX_LEN 32u

/**
 * Sync counter window (lockstep): a Sync whose counter is 1..NODE_SYNC_AHEAD_MAX
 * ahead of the last accepted one (modulo the counter's cycle 1..240) runs a
 * step; the same counter (a duplicate) or one behind (a stale Sync) runs none
 * and is counted as rej_repeat. Half the cycle: ahead and behind are told apart.
 */
#define NODE_SYNC_AHEAD_MAX 120u

/**
 * Sustained transmit failure: frames dropped (outbox full or reported by the
 * port through node_tx_dropped()) in each of this many consecutive control
 * periods make the node FAULT (faults bit TX_DROP, wheels 0).
 */
#define NODE_TX_FAIL_PERIODS 10u

/*
 * ConfigCmd value ranges, Q16.16, inclusive (docs/firmware-node.md). A value
 * outside its parameter's range is refused (rej_invalid); motion_init()'s own
 * cross checks (BLS alpha < beta) still apply to the set as a whole.
 */
#define NODE_CFG_GAIN_MIN 0                  /**< PID kp, ki, kd. */
#define NODE_CFG_GAIN_MAX FX(1000.0)         /**< = PIDC_PARAM_MAX. */
#define NODE_CFG_BLS_ALPHA_MIN 0             /**< BLS alpha (per step). */
#define NODE_CFG_BLS_ALPHA_MAX (FX_ONE - 1)  /**< Below 1: alpha < beta <= 1. */
#define NODE_CFG_BLS_BETA_MIN 1              /**< BLS beta (per step), > 0. */
#define NODE_CFG_BLS_BETA_MAX FX_ONE         /**< At most 1. */
#define NODE_CFG_BLS_OUT_GAIN_MIN 0          /**< BLS out_gain (m/s or rad/s per MO unit). */
#define NODE_CFG_BLS_OUT_GAIN_MAX FX(1000.0) /**< = BLS_PARAM_MAX. */
#define NODE_CFG_BLS_ERR_NORM_MIN FX(0.001)  /**< BLS err_norm (m or rad). */
#define NODE_CFG_BLS_ERR_NORM_MAX FX(1000.0) /**< = BLS_PARAM_MAX. */
#define NODE_CFG_V_MAX_MIN FX(0.001)         /**< v_max [m/s]. */
#define NODE_CFG_V_MAX_MAX FX(10.0)          /**< v_max [m/s]. */
#define NODE_CFG_W_MAX_MIN FX(0.001)         /**< w_max [rad/s]. */
#define NODE_CFG_W_MAX_MAX FX(20.0)          /**< w_max [rad/s]. */
#define NODE_CFG_A_MAX_MIN FX(0.001)         /**< a_max [m/s^2]. */
#define NODE_CFG_A_MAX_MAX FX(50.0)          /**< a_max [m/s^2]. */
#define NODE_CFG_ALPHA_MAX_MIN FX(0.001)     /**< alpha_max [rad/s^2]. */
#define NODE_CFG_ALPHA_MAX_MAX FX(100.0)     /**< alpha_max [rad/s^2]. */
#define NODE_CFG_WHEEL_MAX_MIN FX(0.001)     /**< wheel_max [rad/s]. */
#define NODE_CFG_WHEEL_MAX_MAX FX(65.0) /**< wheel_max [rad/s]: within WheelCmd.speed's range. */

/** Node states (FwStatus.node_state). */
typedef enum {
    NODE_BOOT = OWMR_NODE_STATE_BOOT,
    NODE_PRE_OPERATIONAL = OWMR_NODE_STATE_PRE_OPERATIONAL,
    NODE_OPERATIONAL = OWMR_NODE_STATE_OPERATIONAL,
    NODE_STOPPED = OWMR_NODE_STATE_STOPPED,
    NODE_FAULT = OWMR_NODE_STATE_FAULT,
    NODE_ESTOP = OWMR_NODE_STATE_ESTOP
} node_state_t;

/** FwStatus.faults bits. */
#define NODE_FAULT_POSE_TIMEOUT OWMR_FAULT_BIT_POSE_TIMEOUT
#define NODE_FAULT_WHEEL_TIMEOUT OWMR_FAULT_BIT_WHEEL_TIMEOUT
#define NODE_FAULT_CMD_TIMEOUT OWMR_FAULT_BIT_CMD_TIMEOUT
#define NODE_FAULT_ESTOP OWMR_FAULT_BIT_ESTOP
#define NODE_FAULT_CAN_ERROR OWMR_FAULT_BIT_CAN_ERROR
#define NODE_FAULT_OVERRUN OWMR_FAULT_BIT_OVERRUN
#define NODE_FAULT_TX_DROP OWMR_FAULT_BIT_TX_DROP
#define NODE_FAULT_INTERNAL OWMR_FAULT_BIT_INTERNAL

/** node_can_error() flags. */
#define NODE_CANERR_OTHER 0x01u   /**< Any error frame (bit, stuff, form, ack, ...). */
#define NODE_CANERR_PASSIVE 0x02u /**< Controller entered error passive. */
#define NODE_CANERR_BUSOFF 0x04u  /**< Controller went bus-off. */
#define NODE_CANERR_RESTART 0x08u /**< Controller restarted after bus-off. */

/** EMCY error codes. */
#define NODE_EMCY_RESET OWMR_EMCY_CODE_ERROR_RESET
#define NODE_EMCY_CAN_PASSIVE OWMR_EMCY_CODE_CAN_ERROR_PASSIVE
#define NODE_EMCY_HEARTBEAT OWMR_EMCY_CODE_HEARTBEAT_LOST
#define NODE_EMCY_BUSOFF OWMR_EMCY_CODE_BUS_OFF_RECOVERED
#define NODE_EMCY_POSE_TIMEOUT OWMR_EMCY_CODE_POSE_TIMEOUT
#define NODE_EMCY_WHEEL_TIMEOUT OWMR_EMCY_CODE_WHEEL_TIMEOUT
#define NODE_EMCY_ESTOP OWMR_EMCY_CODE_ESTOP

/** ConfigCmd parameter ids (value Q16.16). */
typedef enum {
    NODE_PARAM_PID_TRANS_KP = OWMR_CONFIG_PARAM_PID_TRANS_KP,
    NODE_PARAM_PID_TRANS_KI = OWMR_CONFIG_PARAM_PID_TRANS_KI,
    NODE_PARAM_PID_TRANS_KD = OWMR_CONFIG_PARAM_PID_TRANS_KD,
    NODE_PARAM_PID_ROT_KP = OWMR_CONFIG_PARAM_PID_ROT_KP,
    NODE_PARAM_PID_ROT_KI = OWMR_CONFIG_PARAM_PID_ROT_KI,
    NODE_PARAM_PID_ROT_KD = OWMR_CONFIG_PARAM_PID_ROT_KD,
    NODE_PARAM_BLS_TRANS_ALPHA = OWMR_CONFIG_PARAM_BLS_TRANS_ALPHA,
    NODE_PARAM_BLS_TRANS_BETA = OWMR_CONFIG_PARAM_BLS_TRANS_BETA,
    NODE_PARAM_BLS_TRANS_OUT_GAIN = OWMR_CONFIG_PARAM_BLS_TRANS_OUT_GAIN,
    NODE_PARAM_BLS_TRANS_ERR_NORM = OWMR_CONFIG_PARAM_BLS_TRANS_ERR_NORM,
    NODE_PARAM_BLS_ROT_ALPHA = OWMR_CONFIG_PARAM_BLS_ROT_ALPHA,
    NODE_PARAM_BLS_ROT_BETA = OWMR_CONFIG_PARAM_BLS_ROT_BETA,
    NODE_PARAM_BLS_ROT_OUT_GAIN = OWMR_CONFIG_PARAM_BLS_ROT_OUT_GAIN,
    NODE_PARAM_BLS_ROT_ERR_NORM = OWMR_CONFIG_PARAM_BLS_ROT_ERR_NORM,
    NODE_PARAM_V_MAX = OWMR_CONFIG_PARAM_V_MAX,
    NODE_PARAM_W_MAX = OWMR_CONFIG_PARAM_W_MAX,
    NODE_PARAM_A_MAX = OWMR_CONFIG_PARAM_A_MAX,
    NODE_PARAM_ALPHA_MAX = OWMR_CONFIG_PARAM_ALPHA_MAX,
    NODE_PARAM_WHEEL_MAX = OWMR_CONFIG_PARAM_WHEEL_MAX
} node_param_t;

/** Rejection reasons, indexes of node_t.rej. */
typedef enum {
    NODE_REJ_CRC = 0,
    NODE_REJ_REPEAT,
    NODE_REJ_JUMP,
    NODE_REJ_DLC,
    NODE_REJ_INVALID,
    NODE_REJ_COUNT
} node_rej_t;

/** Receive slots, one E2E receiver each. */
typedef enum {
    NODE_RX_NMT = 0,
    NODE_RX_MODE,
    NODE_RX_CONFIG,
    NODE_RX_SP_POS,
    NODE_RX_SP_HEAD,
    NODE_RX_VEL_FF,
    NODE_RX_WHEEL_FB1,
    NODE_RX_WHEEL_FB2,
    NODE_RX_WHEEL_FB3,
    NODE_RX_WHEEL_FB4,
    NODE_RX_POSE_POS,
    NODE_RX_POSE_HEAD,
    NODE_RX_HB_CMD,
    NODE_RX_NMT_ALL, /**< Broadcast NMT (node id 0): 0x000 like NODE_RX_NMT, its own window. */
    NODE_RX_COUNT
} node_rx_slot_t;

/** Identifiers received besides Sync: the two NMT receivers share 0x000. */
#define NODE_RX_ID_COUNT ((uint8_t)NODE_RX_COUNT - 1u)

/** Transmit slots, one E2E sender each. */
typedef enum {
    NODE_TX_WHEEL1 = 0,
    NODE_TX_WHEEL2,
    NODE_TX_WHEEL3,
    NODE_TX_WHEEL4,
    NODE_TX_STATUS,
    NODE_TX_DIAG,
    NODE_TX_TELEM_ERR,
    NODE_TX_TELEM_V,
    NODE_TX_TELEM_W,
    NODE_TX_HB,
    NODE_TX_EMCY,
    NODE_TX_COUNT
} node_tx_slot_t;

/** One classic CAN data frame. */
typedef struct {
    uint16_t id;     /**< 11-bit identifier. */
    uint8_t dlc;     /**< 0..8. */
    uint8_t data[8]; /**< Payload. */
} node_frame_t;

/** Configuration; node_default_config() fills the documented defaults. */
typedef struct {
    uint8_t node_id;  /**< Node id = robot, OWMR_NODE_ID_MIN..MAX; every identifier follows it. */
    bool lockstep;    /**< true: one step per received Sync; false: node_tick(). */
    bool autostart;   /**< Enter OPERATIONAL after boot without an NMT start. */
    uint16_t rate_hz; /**< Control rate, 1..1000; dt = 1 / rate_hz. */
    uint32_t cmd_timeout_ms;   /**< T_cmd, wall clock, >= 1. */
    uint16_t fb_timeout_steps; /**< T_fb in control periods, >= 1. */
    uint32_t heartbeat_ms;     /**< Producer heartbeat period, >= 1. */
    uint32_t diag_ms;          /**< FwDiag period, >= 1. */
    uint32_t e2e_resync_ms;    /**< E2E resynchronisation after silence, 0 = never. */
    uint16_t status_every;     /**< FwStatus every N steps (lockstep: forced to 1), >= 1. */
    uint16_t telemetry_every;  /**< Telemetry every N steps, 0 = never. */
    fx_t stop_decel;        /**< Controlled-stop ramp of the largest wheel speed [rad/s^2], > 0. */
    motion_params_t motion; /**< Controller parameters (dt is set from rate_hz). */
} node_config_t;

/**
 * The node's options as a person gives them (owmr-fw's command line, the
 * image's boot configuration sector), before the conversions into a
 * node_config_t: T_fb in ms instead of control periods, -1 for the per-rate
 * defaults of the FwStatus and telemetry decimation. One conversion,
 * node_config_from_options(), serves every port.
 */
typedef struct {
    uint8_t node_id;          /**< 1..15. */
    bool lockstep;            /**< One step per Sync (true) or own timer. */
    uint16_t rate_hz;         /**< 1..1000. */
    motion_ctrl_t controller; /**< MOTION_CTRL_BLS or MOTION_CTRL_PID. */
    bool autostart;           /**< OPERATIONAL at boot. */
    uint32_t cmd_timeout_ms;  /**< 1..3600000. */
    uint32_t fb_timeout_ms;   /**< 1..3600000; ceil(ms * rate / 1000) periods, at most 65535. */
    uint32_t heartbeat_ms;    /**< 1..65535. */
    uint32_t e2e_resync_ms;   /**< 0..3600000, 0 = never. */
    fx_t stop_decel;          /**< (0, 1000] rad/s^2, Q16.16. */
    int32_t telemetry_every;  /**< 0..1000, or -1: max(1, rate / 100). */
    int32_t status_every;     /**< 1..1000, or -1: max(1, rate / 100). */
} node_options_t;

#define NODE_OPT_TIMEOUT_MAX_MS 3600000u
#define NODE_OPT_HEARTBEAT_MAX_MS 65535u
#define NODE_OPT_EVERY_MAX 1000
#define NODE_OPT_STOP_DECEL_MAX FX(1000.0)

/** owmr-fw's defaults (docs/firmware-node.md): node 1, realtime, 100 Hz, BLS, ... */
void node_default_options(node_options_t *o);

/**
 * Checks every option against its range and fills c: node_default_config()
 * with the options applied, T_fb converted to control periods (rounded up),
 * the -1 decimations replaced by max(1, rate / 100).
 * @return FW_OK, FW_EFAULT, or FW_EINVAL (an option out of range; c untouched).
 */
int node_config_from_options(node_config_t *c, const node_options_t *o);

/**
 * Latch of a value sent in two halves tied by an id. A pending half pairs only
 * with the other half arriving at most one control period later (lockstep: at
 * most one Sync in between; real time: at most ceil(1000 / rate_hz) ms of the
 * clock); an older one is dropped when the other half arrives.
 */
typedef struct {
    bool have_pos;    /**< Position half pending. */
    bool have_head;   /**< Heading half pending. */
    uint8_t pos_id;   /**< Its id. */
    uint8_t head_id;  /**< Its id. */
    uint32_t pos_at;  /**< Arrival of the position half (lockstep: steps; real time: ms). */
    uint32_t head_at; /**< Arrival of the heading half (same clock). */
    fx_t x;           /**< Pending x [m]. */
    fx_t y;           /**< Pending y [m]. */
    fx_t theta;       /**< Pending theta [rad]. */
} node_latch_t;

/** The node. */
typedef struct {
    node_config_t cfg;             /**< Copy of the configuration. */
    motion_t motion;               /**< Motion controller. */
    node_state_t state;            /**< Current state. */
    e2e_rx_t rx[NODE_RX_COUNT];    /**< E2E receivers. */
    e2e_tx_t tx[NODE_TX_COUNT];    /**< E2E senders. */
    uint16_t rx_id[NODE_RX_COUNT]; /**< Identifier of each receive slot (from node_id). */
    uint16_t tx_id[NODE_TX_COUNT]; /**< Identifier of each transmit slot (from node_id). */
    node_latch_t sp_latch;         /**< Setpoint halves. */
    node_latch_t fb_latch;         /**< Pose feedback halves. */
    bool sp_valid;                 /**< A setpoint is latched. */
    motion_pose_t sp;              /**< Latched setpoint. */
    motion_twist_t ff;             /**< Latched feed-forward. */
    bool pose_valid;               /**< A pose sample arrived since entering OPERATIONAL. */
    motion_pose_t pose;            /**< Latest pose sample. */
    uint8_t wheel_seen; /**< Bit i: wheel i feedback arrived since entering OPERATIONAL. */
    fx_t wheel_fb[KIN_NUM_WHEELS];      /**< Latest measured wheel speeds [rad/s]. */
    uint16_t encoder[KIN_NUM_WHEELS];   /**< Latest encoder counts. */
    uint32_t pose_age;                  /**< Control periods since the last pose sample. */
    uint32_t wheel_age[KIN_NUM_WHEELS]; /**< Control periods since each wheel's feedback. */
    bool enabled;                       /**< Drive enabled (ModeCmd.enable). */
    bool stopping;                      /**< Controlled stop after a commander timeout. */
    bool driving;                       /**< The controller ran in the last step. */
    uint32_t last_cmd_ms;               /**< Last valid commander heartbeat or latched setpoint. */
    uint32_t last_cmd_step;             /**< steps at that moment (lockstep T_cmd). */
    uint32_t cmd_timeout_steps;         /**< T_cmd in control periods, ceil(T_cmd * rate). */
    fx_t wheels[KIN_NUM_WHEELS];        /**< Last commanded wheel speeds [rad/s]. */
    uint8_t sync_counter;               /**< Counter of the last Sync (0: none yet). */
    bool sync_any;                /**< Lockstep: the next Sync is taken whatever its counter. */
    uint32_t steps;               /**< Control steps run, wraps (differences are wrap-aware). */
    bool dropped;                 /**< A frame was dropped since the last step. */
    uint8_t drop_periods;         /**< Consecutive periods with a dropped frame. */
    uint8_t faults;               /**< NODE_FAULT_* bits. */
    uint32_t rej[NODE_REJ_COUNT]; /**< Rejected frames per reason, saturating. */
    uint32_t can_errors;          /**< CAN error frames, saturating. */
    uint32_t tx_drops;            /**< Frames dropped (outbox full or port), saturating. */
    uint32_t overruns;            /**< Missed control periods, saturating. */
    uint32_t lost_frames;         /**< Frames lost as seen from E2E counter steps. */
    uint32_t last_hb_ms;          /**< Time of the last heartbeat sent. */
    uint32_t last_diag_ms;        /**< Time of the last FwDiag sent. */
    motion_telemetry_t tm;        /**< Telemetry of the last step. */
    node_frame_t out[NODE_OUTBOX_LEN]; /**< Outbox ring. */
    uint8_t out_head;                  /**< Index of the oldest frame. */
    uint8_t out_len;                   /**< Frames in the outbox. */
} node_t;

/** The documented defaults (docs/firmware-node.md). */
void node_default_config(node_config_t *c);

/**
 * Checks c and boots the node: BOOT, boot-up heartbeat, then PRE-OPERATIONAL,
 * or OPERATIONAL with autostart.
 * @return FW_OK, FW_EFAULT, FW_EINVAL (bad configuration) or motion_init()'s error.
 */
int node_init(node_t *n, const node_config_t *c, uint32_t now_ms);

/** Handles one received data frame (any identifier; foreign ones are ignored). */
void node_rx(node_t *n, uint16_t id, uint8_t dlc, const uint8_t *data, uint32_t now_ms);

/**
 * Reports a CAN error (NODE_CANERR_* flags). Bus-off and error passive latch
 * FAULT (wheels 0) until a ModeCmd reset; RESTART (the controller is back on
 * the bus) sends EMCY 0x8140 and leaves the latch to the commander's reset.
 */
void node_can_error(node_t *n, uint8_t flags, uint32_t now_ms);

/**
 * Real-time mode: one control period: sends Sync, runs one step.
 * @return FW_OK, FW_EFAULT, or FW_EPERM in lockstep mode.
 */
int node_tick(node_t *n, uint32_t now_ms);

/** Wall-clock housekeeping: heartbeat, FwDiag, commander timeout. */
void node_poll(node_t *n, uint32_t now_ms);

/** Real-time mode: the port missed `missed` control periods. */
void node_overrun(node_t *n, uint32_t missed);

/**
 * The port dropped `count` frames (e.g. ENOBUFS after its bounded retries).
 * Drops in NODE_TX_FAIL_PERIODS consecutive control periods latch FAULT.
 */
void node_tx_dropped(node_t *n, uint32_t count);

/** Takes the oldest frame of the outbox. @return true if one was taken. */
bool node_tx_pop(node_t *n, node_frame_t *f);

/**
 * The identifiers the node receives, for the port's acceptance filters.
 * @return the number written (at most max).
 */
uint8_t node_rx_ids(const node_t *n, uint16_t *ids, uint8_t max);

/** Name of a state ("OPERATIONAL", ...). */
const char *node_state_name(node_state_t s);

#endif /* OWMR_NODE_H */
