/*
 * robot_share: the robot share on the CAN bus (docs/can-protocol.md):
 * RobotSharePose + RobotShareVel of every step, tied by `step`, and
 * RobotShareGoal of every decision. The sender side packs this robot's frames
 * (E2E-protected); the receiver side checks the other robots' frames with
 * e2e_rx_check() (one receiver per message and node), pairs the pose and
 * velocity halves of equal `step` and keeps the latest state per node.
 * No transport: frames go in and out as bytes.
 */
#ifndef OWMR_PLANNER_ROBOT_SHARE_H
#define OWMR_PLANNER_ROBOT_SHARE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "e2e.h"
#include "owmr_protocol.h"

#define SHARE_NODES (OWMR_NODE_ID_MAX + 1u) /* indexed by node id 1..15 */
#define SHARE_IDS_PER_NODE 3u               /* pose, velocity, goal */

/* One frame to send. */
typedef struct {
    uint16_t id;
    uint8_t dlc;
    uint8_t data[8];
} share_frame_t;

/* This robot's senders. */
typedef struct {
    uint8_t node;
    e2e_tx_t pose, vel, goal;
} share_tx_t;

/* What is known of another robot. */
typedef struct {
    bool known;          /* a pose and velocity pair has been latched */
    uint8_t step;        /* its `step` */
    int64_t epoch;       /* the receiver's epoch (share_rx_set_epoch()) when it was latched */
    double x, y, vx, vy; /* m, m/s */
    bool have_goal;      /* a RobotShareGoal has been accepted */
    uint8_t goal_id;
    double gx, gy; /* its sub-goal, m */
    /* The half waiting for its partner (-1: none). */
    int pend_pose_step, pend_vel_step;
    double px, py, pvx, pvy;
    e2e_rx_t rx_pose, rx_vel, rx_goal;
} share_peer_t;

/* The other robots' shares, by node id. */
typedef struct {
    uint8_t self;                   /* this robot's node: its frames are not read */
    bool listen[SHARE_NODES];       /* nodes whose shares are read */
    share_peer_t peer[SHARE_NODES]; /* by node id */
    int64_t epoch;                  /* stamped on each latched pair */
    uint32_t rejected;              /* frames refused (E2E, range) */
} share_rx_t;

/* Sets up this robot's senders (node 1..15). Returns 0 or -EINVAL. */
int share_tx_init(share_tx_t *t, uint8_t node);

/*
 * RobotSharePose and RobotShareVel of one step into f[0], f[1]. The pose
 * actually sent (x, y rounded to the frame's 1 mm, saturated) goes to
 * *qx, *qy when not NULL, so this robot judges itself as the others see it.
 */
void share_tx_state(share_tx_t *t, double x, double y, double vx, double vy, uint8_t step,
                    share_frame_t f[2], double *qx, double *qy);

/* RobotShareGoal of a decision (goal_id: the setpoint id of the sub-goal) into *f. */
void share_tx_goal(share_tx_t *t, double gx, double gy, uint8_t goal_id, share_frame_t *f);

/* Sets up the receivers; listens to no node yet. Returns 0 or -EINVAL. */
int share_rx_init(share_rx_t *r, uint8_t self);

/* Reads the shares of node (1..15, not self). Returns 0 or -EINVAL. */
int share_rx_listen(share_rx_t *r, uint8_t node);

/* The identifiers of the shares listened to, into ids (room for max); returns the count. */
size_t share_rx_ids(const share_rx_t *r, uint16_t *ids, size_t max);

/* The epoch stamped on the pairs latched from now on (the caller's step count). */
void share_rx_set_epoch(share_rx_t *r, int64_t epoch);

/*
 * Whether node's share of step k - 1 (`step` modulo 256) was latched while
 * the epoch was k. In lockstep every robot shares every step, so a robot
 * whose share is not fresh has stopped sharing (its planner stopped or
 * ended). False for a node never heard or out of range.
 */
bool share_rx_fresh(const share_rx_t *r, uint8_t node, int64_t k);

/*
 * One received frame. Returns 1 (a share frame of a node listened to,
 * accepted), 0 (not such a frame: the caller's), or -1 (such a frame,
 * refused by its E2E check or out of range; counted in r->rejected).
 */
int share_rx_frame(share_rx_t *r, uint16_t id, const uint8_t *data, uint8_t dlc, uint32_t now_ms);

#endif /* OWMR_PLANNER_ROBOT_SHARE_H */
