/*
 * The fleet of the world simulator: N robots on B CAN buses, each robot one
 * plant (its motor channels, kinematics and localisation) and one protocol
 * side (its frames, E2E state and what it has seen on its bus).
 *
 * Node ids by rule: the robots, in the order given, are split over the buses
 * in contiguous blocks of ceil(N / B); robot j of a bus (0-based) is node
 * j + 1, so every bus numbers its robots 1, 2, ... and the identifiers
 * (function code << 4 | node) never collide on a bus.
 *
 * No I/O: the world process (main.c) owns the sockets and LCM; this module
 * says which robot a received frame belongs to and keeps each robot's step
 * bookkeeping.
 */
#ifndef OWMR_WORLD_FLEET_H
#define OWMR_WORLD_FLEET_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "plant.h"
#include "proto.h"

#define FLEET_MAX_BUSES 8
#define FLEET_MAX_PER_BUS 15 /* node ids 1..15: the identifier's 4-bit node field */
#define FLEET_MAX_ROBOTS (FLEET_MAX_BUSES * FLEET_MAX_PER_BUS)
#define FLEET_NAME_LEN 16   /* a robot's name: 1..16 of [A-Za-z0-9_] */
#define FLEET_ID_SPACE 2048 /* 11-bit identifiers */
#define FLEET_NO_ROBOT (-1)

/** One robot as the command line or the scenario gives it. */
typedef struct {
    char name[FLEET_NAME_LEN + 1]; /**< "" only for the single unnamed robot. */
    double start[3];               /**< x, y, theta. */
    double radius;                 /**< footprint radius, m (0: a point). */
} fleet_robot_cfg_t;

typedef struct {
    char name[FLEET_NAME_LEN + 1];
    double radius;
    int bus;      /**< 0..n_buses-1 */
    uint8_t node; /**< node id on its bus, 1..15 */
    plant_t plant;
    proto_t proto;
    uint8_t sample_id; /**< pose feedback sample id, the next one to send */
    double cmd[PLANT_NUM_WHEELS];
    double wheel_meas[PLANT_NUM_WHEELS];
    double wheel_actual[PLANT_NUM_WHEELS];
    int32_t encoder[PLANT_NUM_WHEELS];
    int32_t cmd_missing;
    int64_t cmd_step[PLANT_NUM_WHEELS]; /**< the step of each wheel's last command */
    int32_t cmd_expired;                /**< wheel commands zeroed by the wheel-command timeout */
    unsigned have;       /**< this step: bits 0..3 wheel commands, bit 4 the FwStatus after them */
    int64_t acked;       /**< last step its commander acknowledged, -1 before any */
    int64_t finish_step; /**< the step after which its commander's finish ends its part, -1 */
    bool finished;       /**< its commander is done: its acks are no longer waited for */
} fleet_robot_t;

typedef struct {
    size_t n_robots;
    int n_buses;
    fleet_robot_t robot[FLEET_MAX_ROBOTS];
    int16_t route[FLEET_MAX_BUSES][FLEET_ID_SPACE]; /**< identifier -> robot, FLEET_NO_ROBOT */
} fleet_t;

/** Why fleet_init refused a fleet. */
typedef enum {
    FLEET_OK = 0,
    FLEET_E_COUNT,     /**< no robot, or more than FLEET_MAX_ROBOTS */
    FLEET_E_BUSES,     /**< n_buses outside 1..FLEET_MAX_BUSES */
    FLEET_E_PER_BUS,   /**< more than 15 robots would share a bus */
    FLEET_E_NAME,      /**< a name that is not 1..16 of [A-Za-z0-9_] (or "" with N > 1) */
    FLEET_E_DUPLICATE, /**< two robots with one name */
    FLEET_E_MODEL,     /**< plant_init refused the parameters */
} fleet_status_t;

/** Blocks of ceil(n / buses): robot i's bus and node id (the rule above). */
void fleet_assign(size_t n_robots, int n_buses, size_t i, int *bus, uint8_t *node);

/**
 * Sets up the fleet: robot i gets the model parameters p with its start pose
 * and seed p->seed + i (robot 0 keeps the seed, so a one-robot world is the
 * one-robot plant). On an error, *bad is the robot concerned (or 0).
 */
fleet_status_t fleet_init(fleet_t *f, const fleet_robot_cfg_t *robots, size_t n_robots, int n_buses,
                          const plant_params_t *p, size_t *bad);

/** A sentence for a status. */
const char *fleet_status_text(fleet_status_t s);

/** The robot a frame on bus `bus` with identifier `id` belongs to, or FLEET_NO_ROBOT. */
int fleet_route(const fleet_t *f, int bus, uint32_t id);

/** The identifiers the world reads on bus `bus` (for the kernel filters); returns how many. */
size_t fleet_rx_ids(const fleet_t *f, int bus, uint16_t *ids, size_t max);

/** The first robot on bus `bus` (its protocol side sends the bus's plant heartbeat), or -1. */
int fleet_first_on_bus(const fleet_t *f, int bus);

#endif
