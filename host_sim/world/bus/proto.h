/**
 * @file proto.h
 * @brief The plant's side of the owmr CAN protocol (can_protocol/owmr.dbc):
 * packs the frames the plant sends and checks and decodes the frames it
 * reads, with the E2E protection. Bit layouts come from the C codec cantools
 * generates from the DBC; physical scaling is done here in double precision.
 *
 * E2E (docs/can-protocol.md): crc = CRC-8/SAE-J1850 over the message's
 * 16-bit data ID (low byte first) and every payload byte
 * but the last, which holds the CRC; a 4-bit alive counter in the low nibble
 * of the byte before it. Sync carries no E2E. Senders and receivers use the
 * protocol's e2e library, so the plant accepts exactly what the firmware
 * accepts.
 */
#ifndef OWMR_PLANT_PROTO_H
#define OWMR_PLANT_PROTO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "ctypes_layout.h"
#include "e2e.h"
#include "owmr_protocol.h"

#define PROTO_NUM_WHEELS 4

/* Identifiers, Data IDs, scales and value tables come from the DBC through
 * build/gen/owmr_protocol.h; every frame of a robot carries its node id. */
#define PROTO_NMT_OPERATIONAL OWMR_NMT_STATE_OPERATIONAL
#define PROTO_FW_OPERATIONAL OWMR_NODE_STATE_OPERATIONAL

/** One frame: ID, length, payload. */
typedef struct {
    uint32_t id;
    uint8_t dlc;
    uint8_t data[8];
} proto_frame_t;

typedef enum {
    PROTO_RX_IGNORED = 0, /**< not a frame the plant reads. */
    PROTO_RX_REJECTED,    /**< failed DLC, CRC or counter check. */
    PROTO_RX_WHEEL_CMD,
    PROTO_RX_POSE_SP,      /**< both halves of a pose setpoint: setpoint valid. */
    PROTO_RX_POSE_SP_HALF, /**< one half, waiting for the other. */
    PROTO_RX_VEL_FF,
    PROTO_RX_FW_STATUS,
    PROTO_RX_FW_DIAG,
    PROTO_RX_HB_FW,
    PROTO_RX_EMCY_FW,
    PROTO_RX_SYNC,    /**< a Sync from another producer (real-time mode). */
    PROTO_RX_CMD_ACK, /**< the commander has finished with a Sync (--wait-commander). */
} proto_rx_kind_t;

/** What the plant knows from the bus. */
typedef struct {
    double wheel_cmd[PROTO_NUM_WHEELS];       /**< latest wheel commands, rad/s. */
    uint8_t wheel_cmd_sync[PROTO_NUM_WHEELS]; /**< their sync_counter. */
    bool setpoint_valid;
    double setpoint[3];     /**< x, y, theta. */
    double setpoint_vel[3]; /**< vx, vy, wz. */
    int8_t fw_state;        /**< node_state of the last WheelCmd/FwStatus/EmcyFw, -1 before any. */
    int8_t hb_node_state;   /**< HbFw.node_state (wall-clock heartbeat), -1 before any. */
    int8_t fw_controller;   /**< FwStatus.controller, -1 before any. */
    bool fw_setpoint_valid; /**< FwStatus.setpoint_valid: the firmware has latched a setpoint. */
    int8_t fw_nmt_state;    /**< HbFw.nmt_state, -1 before any. */
    int32_t fw_faults;      /**< FwStatus.faults. */
    int32_t fw_rejected;    /**< sum of FwDiag's rejection counters. */
    uint8_t sync_counter;   /**< counter of the last Sync received. */
    uint8_t cmd_ack_sync;   /**< CmdAck.sync_counter of the last accepted CmdAck, 0 before any. */
    bool cmd_ack_finish;    /**< its finish bit. */
    uint32_t rejected_dlc;  /**< frames the plant rejected, per reason. */
    uint32_t rejected_crc;
    uint32_t rejected_counter;
} proto_bus_state_t;

#define PROTO_NUM_TX 7
#define PROTO_NUM_RX 12

typedef struct {
    uint8_t node;                  /**< the robot (firmware node id) this plant drives. */
    e2e_tx_t tx[PROTO_NUM_TX];     /**< senders: WheelFb1..4, PoseFbPos, PoseFbHead, HbPlant. */
    uint16_t tx_id[PROTO_NUM_TX];  /**< their identifiers. */
    e2e_rx_t rx[PROTO_NUM_RX];     /**< receivers, see proto.c. */
    uint16_t rx_id[PROTO_NUM_RX];  /**< their identifiers. */
    uint8_t sp_id_pos, sp_id_head; /**< setpoint_id of the pending halves. */
    bool sp_have_pos, sp_have_head;
    double sp_pending[3];
    proto_bus_state_t bus;
} proto_t;

/**
 * Sets up the plant's side for robot `node` (OWMR_NODE_ID_MIN..MAX).
 * Returns 0, -EINVAL for a node id out of range, or a negative error if the
 * E2E set-up fails (it cannot with the DBC's DLCs).
 */
int proto_init(proto_t *p, uint8_t node);

/** sizeof(proto_t), for tests that load the plant through ctypes. */
size_t proto_sizeof(void);

/** The layout table of proto_frame_t for ctypes bindings (a layout_fn, ctypes_layout.h). */
const layout_entry_t *proto_layout(size_t *count);

/** Frames the plant sends. Values are rounded and clamped to the signal ranges. */
void proto_pack_wheel_fb(proto_t *p, int wheel, double speed, int64_t encoder, proto_frame_t *f);
void proto_pack_pose_fb(proto_t *p, const double pose[3], uint8_t sample_id, proto_frame_t *pos,
                        proto_frame_t *head);
void proto_pack_sync(uint8_t counter, proto_frame_t *f);
void proto_pack_hb_plant(proto_t *p, uint8_t nmt_state, proto_frame_t *f);

/**
 * Checks (DLC, CRC, alive counter at now_ms on a monotonic ms clock) and
 * decodes a received frame into p->bus. Returns its kind; for a wheel
 * command, *wheel is its channel index 0..3.
 */
proto_rx_kind_t proto_decode(proto_t *p, const proto_frame_t *f, uint32_t now_ms, int *wheel);

/** The IDs the plant reads, for the kernel filters. Returns how many (<= max). */
size_t proto_rx_ids(const proto_t *p, uint32_t *ids, size_t max);

#endif
