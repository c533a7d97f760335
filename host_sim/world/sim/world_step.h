/*
 * The world's step without a transport: what owmr-world does in one step for
 * its fleet, with frames out through a small I/O interface and frames in
 * through ws_rx(), as the firmware node takes them (firmware/node/node.h).
 * owmr-world (main.c) drives it on SocketCAN; the SIL (host_sim/sil/) on an
 * in-memory bus. One lockstep step k:
 *
 *   ws_begin(r)           the plant heartbeat (every 0.1 s simulated), each
 *                         robot's wheel and pose feedback, the scans of a scan
 *                         step, then SYNC k on every bus;
 *   ws_rx(r, bus, f, ms)  for every frame received until ws_complete(r): the
 *                         four WheelCmd answering SYNC k (and FwStatus with
 *                         wait_status), the commanders' CmdAck;
 *   ws_end(r, &done)      the states published and logged, collisions,
 *                         every robot integrated dt; done when every
 *                         commander has finished.
 *
 * When the waits of a step cannot be met (the transport gave up waiting),
 * ws_incomplete() says why and gives the exit status. The real-time loop uses
 * the same pieces (ws_send_heartbeats, ws_send_all_feedback, ws_publish_all,
 * ws_step_all). The LCM log gets every state and scan with the event time of
 * its step in simulated microseconds, so a run's log is a function of the
 * run, byte for byte.
 */
#ifndef OWMR_WORLD_STEP_H
#define OWMR_WORLD_STEP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "fleet.h"
#include "proto.h"
#include "surroundings.h"

#define WS_EXIT_TIMEOUT 3 /* a step's waits were not met */
/* Half the SYNC counter's period: within the window every counter is unique. */
#define WS_ACK_WINDOW_MAX ((OWMR_SYNC_COUNTER_RAW_MAX - OWMR_SYNC_COUNTER_RAW_MIN + 1) / 2)
#define WS_STATE_CHANNEL "OWMR_PLANT_STATE"
#define WS_SCAN_CHANNEL "OWMR_SCAN"

/** What the world waits for before its first step. */
typedef enum { WS_WAIT_NONE, WS_WAIT_FW, WS_WAIT_OPERATIONAL, WS_WAIT_SETPOINT } ws_wait_t;

/** The transport: sends one frame on a bus. */
typedef struct {
    void *ctx;
    /** 0; -ENOBUFS: not sent, counted, the run goes on; another negative errno:
     *  the run stops (the transport has said why). */
    int (*send)(void *ctx, int bus, const proto_frame_t *f);
} ws_io_t;

typedef struct {
    const char *prog;            /**< the program, the first word of every message */
    bool lockstep;               /**< false: real time (the firmware sends SYNC) */
    int64_t pose_every;          /**< pose feedback every N steps, >= 1 */
    int64_t scan_every;          /**< a scan every N steps, >= 1 */
    bool wait_commander;         /**< lockstep: also wait for each commander's CmdAck */
    int ack_window;              /**< 1..WS_ACK_WINDOW_MAX */
    bool wait_status;            /**< lockstep: also wait for the FwStatus after the commands */
    ws_wait_t wait;              /**< before the first step */
    int timeout_ms;              /**< for messages: the wait for a step's commands */
    int commander_timeout_ms;    /**< for messages: the wait for a CmdAck */
    int64_t wheel_timeout_steps; /**< lockstep: a wheel whose last command is this many steps
                                      old stops (the motor driver's watchdog); 0 = hold */
    bool quiet;                  /**< no collision messages */
    const char *bus_name[FLEET_MAX_BUSES]; /**< each bus's name, for messages */
    lcm_t *live;                           /**< live LCM, or NULL */
    const char *live_url;                  /**< its URL, for messages */
    lcm_eventlog_t *log;                   /**< the run's event log, or NULL */
    const char *log_path;                  /**< its path, for messages */
} ws_cfg_t;

typedef struct {
    ws_cfg_t cfg;
    ws_io_t io;
    fleet_t *fleet;
    surroundings_t *surr;
    float *scan;  /* the scan being published, surr->lidar_rays */
    uint8_t *enc; /* encoding buffer of the messages */
    size_t enc_len;
    int64_t k;            /* the step in progress (lockstep) */
    int64_t step;         /* steps integrated so far (the same for every robot) */
    uint8_t sync_counter; /* last SYNC sent, 1..240 */
    int32_t overruns;
    int64_t hb_every; /* steps between plant heartbeats */
    uint32_t tx_errors;
    bool finished;                        /* every commander asked to end the run */
    unsigned all;                         /* the "have" bits a step waits for */
    uint8_t step_sync[WS_ACK_WINDOW_MAX]; /* the SYNC counter of step k, at k % WS_ACK_WINDOW_MAX */
    /* Lockstep: each robot's setpoint as it stood when SYNC k went out, the
     * one its firmware steps on (frames sent before the commander's ack of
     * step k-1 precede that SYNC); step k logs it, not what came since. */
    proto_bus_state_t at_sync[FLEET_MAX_ROBOTS];
} ws_t;

/**
 * Sets up the step of fleet (fleet_init done) in surr (surr_set_robots done)
 * with heartbeats every heartbeat_s of simulated time. Returns 0, or -1 (out
 * of memory).
 */
int ws_init(ws_t *r, const ws_cfg_t *cfg, const ws_io_t *io, fleet_t *fleet, surroundings_t *surr,
            double heartbeat_s);
void ws_free(ws_t *r);

/** Checks and decodes a frame received on bus at now_ms (monotonic ms, for
 *  E2E resynchronisation); returns its kind, with *robot (FLEET_NO_ROBOT for a
 *  frame of no robot) and, for a wheel command, *wheel. In lockstep a frame
 *  that answers the step in progress counts towards its waits. */
proto_rx_kind_t ws_rx(ws_t *r, int bus, const proto_frame_t *f, uint32_t now_ms, int *robot,
                      int *wheel);

/** Before the first step: is robot i's firmware as cfg.wait asks (seen: its
 *  heartbeat has been received)? */
bool ws_ready(const ws_t *r, size_t i, bool seen);
/** Messages for every robot not ready after wait_timeout_s; returns WS_EXIT_TIMEOUT. */
int ws_not_ready(const ws_t *r, const bool *seen, double wait_timeout_s);

/** Lockstep step r->k: heartbeat, feedback, scans, SYNC. Returns 0 or -1. */
int ws_begin(ws_t *r);
/** Are the waits of step r->k met? */
bool ws_complete(const ws_t *r);
/** Has every robot sent its step's commands (what is left is commanders' acks)? */
bool ws_commands_in(const ws_t *r);
/** The waits of step r->k were not met in time: the message for the first
 *  robot short of something, and the exit status (0: go on, commands held). */
int ws_incomplete(ws_t *r, int max_missing);
/** Ends step r->k: publish, collisions, integrate. *done: every commander
 *  has finished. Returns 0 or -1. */
int ws_end(ws_t *r, bool *done);

/* The pieces, for the real-time loop and the wait before the first step. */
int ws_send_heartbeats(ws_t *r);
int ws_send_all_feedback(ws_t *r, bool draw);
int ws_publish_scans(ws_t *r, int64_t k);
int ws_publish_all(ws_t *r);
void ws_check_collisions(ws_t *r, int64_t k);
void ws_step_all(ws_t *r);

/** " (robot NAME, node K on BUS)" for messages about a robot of a named fleet, else "". */
const char *ws_robot_text(const ws_t *r, const fleet_robot_t *rb);

#endif
