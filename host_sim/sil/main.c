/*
 * owmr-sil: one robot's lockstep run in one process, software in the loop.
 * The world's step (host_sim/world/sim/world_step.h), the firmware node
 * (firmware/node/node.h with the control core) and the scripted commander
 * (commander.h) exchange their frames over an in-memory bus (membus.h) that
 * keeps the order of the bus, in one thread: the world sends its feedback
 * and SYNC, the firmware and the commander answer, the world takes their
 * frames, logs the step and integrates it. Nothing leaves the process but the
 * LCM log (and live LCM if --lcm-url asks for it, e.g. memq://).
 *
 * The wall clock is never read for the run: what the firmware and the world
 * time on the wall clock on a bus (heartbeats, FwDiag, E2E resynchronisation,
 * the wait before the first step) runs on a virtual millisecond clock, 10 ms
 * a tick while waiting and the simulated time during the run.
 * docs/sil.md describes the run and what it shares with the bus.
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "cli.h"
#include "clock.h"
#include "commander.h"
#include "fleet.h"
#include "fw_err.h"
#include "membus.h"
#include "node.h"
#include "plant.h"
#include "plant_opts.h"
#include "proto.h"
#include "surroundings.h"
#include "world_step.h"

#define PROG "owmr-sil"
#define EXIT_USAGE CLI_EXIT_USAGE
#define EXIT_SCRIPT 4
#define TICK_MS 10u /* the virtual clock's step while waiting: owmr-fw's housekeeping period */
#define HEARTBEAT_PERIOD (OWMR_HB_PLANT_CYCLE_MS / 1000.0) /* s, the DBC's cycle time */
#define FW_FB_TIMEOUT_MS 200                               /* owmr-fw's default --fb-timeout */
#define BUS_NAME "in-memory bus"

typedef struct {
    const char *script;
    int64_t steps;
    double wait_timeout; /* virtual s */
    int ack_window;
    int telemetry_every;
    int controller; /* MOTION_CTRL_* */
    const char *log_path;
    const char *lcm_url; /* NULL: none */
    bool quiet;
    plant_params_t plant;
} options_t;

static const cli_opt_t options[] = {
    {0, "script", "FILE", "the commander's frames, as `owmr run --transport sil` writes them"},
    {0, "steps", "N", "steps to run (required)"},
    {0, "dt", "S", "step, s (default 0.01; 1/dt a whole rate of 1..1000 Hz)"},
    {0, "controller", "NAME", "bls (default) or pid: the firmware's initial controller"},
    {0, "ack-window", "N", "SYNC k waits for the commander's CmdAck of SYNC k-N (default 1)"},
    {0, "telemetry-every", "N", "the firmware's telemetry every N steps (default 10, 0 = off)"},
    {0, "start", "X,Y,THETA", "start pose, m and rad (default 0,0,0)"},
    {0, "wait-timeout", "S", "virtual seconds to wait for the firmware and setpoint (default 10)"},
    {0, "log", "FILE", "write the run's LCM event log to FILE"},
    {0, "lcm-url", "URL", "also publish live on LCM (e.g. memq://; default: none)"},
    {0, NULL, NULL, "Model (owmr-world's options):"},
    PLANT_OPT_HELP,
    {0, NULL, NULL, "Output:"},
    {'q', "quiet", NULL, "no summary on stderr"},
    {'h', "help", NULL, "this text"},
};

static const char *const examples[] = {
    "--script out/run/script.txt --steps 2000 --log out/run/run.lcmlog",
};

static const cli_usage_t usage = {
    .prog = PROG,
    .synopsis = "--script FILE --steps N [options]",
    .summary = "One robot's lockstep run in one process: the world, the firmware node and the\n"
               "scripted commander on an in-memory CAN bus (docs/sil.md).",
    .opts = options,
    .n_opts = sizeof(options) / sizeof(options[0]),
    .notes = "Exit status: 0 done, 1 run-time error, 2 bad argument, 3 a wait of the run\n"
             "cannot be met, 4 bad script.",
    .examples = examples,
    .n_examples = sizeof(examples) / sizeof(examples[0]),
};

static int bad_arg(const char *opt, const char *val)
{
    return cli_usage_error(&usage, "invalid value for --%s: '%s'", opt, val);
}

/* Returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, options_t *o)
{
    memset(o, 0, sizeof(*o));
    o->steps = -1;
    o->wait_timeout = 10.0;
    o->ack_window = 1;
    o->telemetry_every = 10;
    o->controller = MOTION_CTRL_BLS;
    plant_default_params(&o->plant);
    enum {
        O_SCRIPT = 256,
        O_STEPS,
        O_DT,
        O_CONTROLLER,
        O_ACK_WINDOW,
        O_TELEMETRY,
        O_START,
        O_WAIT_TIMEOUT,
        O_LOG,
        O_LCM_URL,
    };
    static const struct option longopts[] = {
        {"script", required_argument, NULL, O_SCRIPT},
        {"steps", required_argument, NULL, O_STEPS},
        {"dt", required_argument, NULL, O_DT},
        {"controller", required_argument, NULL, O_CONTROLLER},
        {"ack-window", required_argument, NULL, O_ACK_WINDOW},
        {"telemetry-every", required_argument, NULL, O_TELEMETRY},
        PLANT_OPT_LONGOPTS,
        {"start", required_argument, NULL, O_START},
        {"wait-timeout", required_argument, NULL, O_WAIT_TIMEOUT},
        {"log", required_argument, NULL, O_LOG},
        {"lcm-url", required_argument, NULL, O_LCM_URL},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    int c;
    int64_t i64;
    double d, v[3];
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":qh", longopts, NULL)) != -1) {
        const int model = plant_opt_apply(c, optarg, &o->plant);
        if (model < 0) {
            return bad_arg(plant_opt_name(c), optarg);
        }
        if (model > 0) {
            continue;
        }
        switch (c) {
        case O_SCRIPT:
            if (optarg[0] == '\0') {
                return bad_arg("script", optarg);
            }
            o->script = optarg;
            break;
        case O_STEPS:
            if (cli_parse_i64(optarg, 1, INT64_C(1) << 40, &i64) != 0) {
                return bad_arg("steps", optarg);
            }
            o->steps = i64;
            break;
        case O_DT:
            if (cli_parse_double(optarg, 1e-3, 1.0, &d) != 0 ||
                fabs(1.0 / d - (double)llround(1.0 / d)) > 1e-6) {
                return bad_arg("dt", optarg);
            }
            o->plant.dt = d;
            break;
        case O_CONTROLLER:
            if (strcmp(optarg, "bls") == 0) {
                o->controller = MOTION_CTRL_BLS;
            } else if (strcmp(optarg, "pid") == 0) {
                o->controller = MOTION_CTRL_PID;
            } else {
                return bad_arg("controller", optarg);
            }
            break;
        case O_ACK_WINDOW:
            if (cli_parse_i64(optarg, 1, WS_ACK_WINDOW_MAX, &i64) != 0) {
                return bad_arg("ack-window", optarg);
            }
            o->ack_window = (int)i64;
            break;
        case O_TELEMETRY:
            if (cli_parse_i64(optarg, 0, 1000, &i64) != 0) {
                return bad_arg("telemetry-every", optarg);
            }
            o->telemetry_every = (int)i64;
            break;
        case O_START:
            if (cli_parse_doubles(optarg, v, 3) != 0) {
                return bad_arg("start", optarg);
            }
            memcpy(o->plant.pose0, v, sizeof(o->plant.pose0));
            break;
        case O_WAIT_TIMEOUT:
            if (cli_parse_positive(optarg, 3600.0, &d) != 0) {
                return bad_arg("wait-timeout", optarg);
            }
            o->wait_timeout = d;
            break;
        case O_LOG:
            if (optarg[0] == '\0') {
                return bad_arg("log", optarg);
            }
            o->log_path = optarg;
            break;
        case O_LCM_URL:
            o->lcm_url = strcmp(optarg, "none") == 0 ? NULL : optarg;
            break;
        case 'q':
            o->quiet = true;
            break;
        case 'h':
            cli_print_usage(stdout, &usage);
            return 0;
        case ':':
            return cli_usage_error(&usage, "option '%s' needs a value", argv[optind - 1]);
        default:
            return cli_usage_error(&usage, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind < argc) {
        return cli_usage_error(&usage, "unexpected argument '%s'", argv[optind]);
    }
    if (o->script == NULL) {
        return cli_usage_error(&usage, "--script is required");
    }
    if (o->steps < 0) {
        return cli_usage_error(&usage, "--steps is required");
    }
    return -1;
}

/* ---- the run ---------------------------------------------------------------- */

enum { PORT_WORLD, PORT_FW, PORT_CMD };

typedef struct {
    const options_t *o;
    membus_t bus;
    node_t node;
    cmdr_t cmdr;
    ws_t ws;
    fleet_t fleet;
    surroundings_t surr;
    uint32_t now_ms;     /* the virtual clock */
    int64_t syncs;       /* SYNCs the commander has received */
    bool cmd_seen_fw;    /* the commander has heard the firmware's heartbeat */
    bool cmd_seen_plant; /* and the plant's */
    bool cmd_started;    /* its frames before the first SYNC are out */
    bool world_seen_fw;  /* the world has heard the firmware's heartbeat */
    bool failed;         /* a frame could not be queued */
} sil_t;

static int bus_send(sil_t *s, int from, uint16_t id, uint8_t dlc, const uint8_t *data)
{
    const int rc = membus_send(&s->bus, from, id, dlc, data);
    if (rc < 0) {
        static const char *who[] = {"world", "firmware", "commander"};
        fprintf(stderr, PROG ": error: the %s's frame 0x%03X could not be queued on the %s (%s)\n",
                who[from], (unsigned)id, BUS_NAME,
                rc == -ENOBUFS ? "a receiver's queue is full" : strerror(-rc));
        s->failed = true;
        return -EIO;
    }
    return 0;
}

/* The world step's transport. */
static int world_send(void *ctx, int bus, const proto_frame_t *f)
{
    (void)bus;
    return bus_send(ctx, PORT_WORLD, (uint16_t)f->id, f->dlc, f->data);
}

static void fw_flush(sil_t *s)
{
    node_frame_t f;
    while (node_tx_pop(&s->node, &f)) {
        (void)bus_send(s, PORT_FW, f.id, f.dlc, f.data);
    }
}

static void cmd_send_step(sil_t *s, int64_t step)
{
    const cmdr_frame_t *f = NULL;
    const size_t n = cmdr_frames(&s->cmdr, step, &f);
    for (size_t i = 0; i < n; i++) {
        (void)bus_send(s, PORT_CMD, f[i].id, f[i].dlc, f[i].data);
    }
}

/* The commander reads what `owmr run` reads: SYNC answered from the script,
 * and the heartbeats it waits for before its first frames. */
static void cmd_rx(sil_t *s, const membus_frame_t *f)
{
    if (f->id == OWMR_SYNC_ID && f->dlc == 1) {
        cmd_send_step(s, s->syncs++);
    } else if (f->id == OWMR_HB_FW_ID(OWMR_NODE_ID_FW)) {
        s->cmd_seen_fw = true;
    } else if (f->id == OWMR_HB_PLANT_ID) {
        s->cmd_seen_plant = true;
    }
    if (!s->cmd_started && s->cmd_seen_fw && s->cmd_seen_plant) {
        s->cmd_started = true;
        cmd_send_step(s, CMDR_START);
    }
}

/* Delivers every queued frame, and every frame sent in answer, until the
 * bus is quiet. Returns 0, or -1 when a frame could not be queued. */
static int pump(sil_t *s)
{
    bool moved = true;
    while (moved && !s->failed) {
        moved = false;
        membus_frame_t f;
        while (membus_recv(&s->bus, PORT_FW, &f)) {
            node_rx(&s->node, f.id, f.dlc, f.data, s->now_ms);
            fw_flush(s);
            moved = true;
        }
        while (membus_recv(&s->bus, PORT_CMD, &f)) {
            cmd_rx(s, &f);
            moved = true;
        }
        while (membus_recv(&s->bus, PORT_WORLD, &f)) {
            proto_frame_t pf = {.id = f.id, .dlc = f.dlc};
            memcpy(pf.data, f.data, sizeof(pf.data));
            int robot = FLEET_NO_ROBOT, wheel = 0;
            if (ws_rx(&s->ws, 0, &pf, s->now_ms, &robot, &wheel) == PROTO_RX_HB_FW &&
                robot != FLEET_NO_ROBOT) {
                s->world_seen_fw = true;
            }
            moved = true;
        }
    }
    return s->failed ? -1 : 0;
}

/* Before the first step, on the virtual clock: the firmware boots, the
 * commander starts it and sends its setpoint once it has heard the
 * firmware and the plant, the world waits for the firmware in OPERATIONAL
 * with a setpoint (owmr run's --wait setpoint). Returns 0 or the exit status. */
static int wait_for_start(sil_t *s)
{
    uint32_t next_hb = 0;
    const uint32_t limit = (uint32_t)llround(s->o->wait_timeout * 1000.0);
    for (;;) {
        node_poll(&s->node, s->now_ms);
        fw_flush(s);
        if (s->now_ms >= next_hb) {
            if (ws_send_heartbeats(&s->ws) < 0) {
                return 1;
            }
            next_hb += (uint32_t)llround(HEARTBEAT_PERIOD * 1000.0);
        }
        if (pump(s) < 0) {
            return 1;
        }
        if (ws_ready(&s->ws, 0, s->world_seen_fw)) {
            return 0;
        }
        if (s->now_ms >= limit) {
            const bool seen = s->world_seen_fw;
            return ws_not_ready(&s->ws, &seen, s->o->wait_timeout);
        }
        s->now_ms += TICK_MS;
    }
}

static int run(sil_t *s)
{
    const options_t *o = s->o;
    const uint32_t t0 = s->now_ms;
    const double dt = s->fleet.robot[0].plant.p.dt;
    while (s->ws.k < o->steps) {
        s->now_ms = t0 + (uint32_t)llround((double)s->ws.k * dt * 1000.0);
        node_poll(&s->node, s->now_ms);
        fw_flush(s);
        if (ws_begin(&s->ws) < 0 || pump(s) < 0) {
            return 1;
        }
        /* The bus is quiet: what has not come will not come. */
        if (!ws_complete(&s->ws)) {
            const int st = ws_incomplete(&s->ws, 0);
            if (st != 0) {
                return st;
            }
        }
        bool done = false;
        if (ws_end(&s->ws, &done) < 0) {
            return 1;
        }
        if (done) {
            break;
        }
    }
    return 0;
}

static int setup_node(sil_t *s)
{
    const options_t *o = s->o;
    node_config_t cfg;
    node_default_config(&cfg);
    cfg.lockstep = true;
    cfg.rate_hz = (uint16_t)llround(1.0 / o->plant.dt);
    cfg.motion.ctrl = (motion_ctrl_t)o->controller;
    cfg.telemetry_every = (uint16_t)o->telemetry_every;
    /* T_fb in control periods, rounded up, as owmr-fw converts its --fb-timeout. */
    cfg.fb_timeout_steps = (uint16_t)((FW_FB_TIMEOUT_MS * cfg.rate_hz + 999) / 1000);
    const int rc = node_init(&s->node, &cfg, s->now_ms);
    if (rc != FW_OK) {
        fprintf(stderr, PROG ": error: bad firmware configuration (node_init: %d)\n", rc);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static options_t o;
    const int prc = parse_args(argc, argv, &o);
    if (prc >= 0) {
        return prc;
    }
    static sil_t s;
    s.o = &o;
    char err[CMDR_ERR_LEN];
    if (cmdr_load(&s.cmdr, o.script, err) != 0) {
        fprintf(stderr, PROG ": error: %s\n", err);
        return EXIT_SCRIPT;
    }
    int status = 1;
    lcm_eventlog_t *log = NULL;
    lcm_t *live = NULL;
    fleet_robot_cfg_t robot = {.name = "", .radius = 0.0};
    memcpy(robot.start, o.plant.pose0, sizeof(robot.start));
    size_t bad = 0;
    const fleet_status_t fst = fleet_init(&s.fleet, &robot, 1, 1, &o.plant, &bad);
    if (fst != FLEET_OK) {
        fprintf(stderr, PROG ": error: %s\n", fleet_status_text(fst));
        status = EXIT_USAGE;
        goto out;
    }
    if (surr_set_robots(&s.surr, 1, false) != 0) {
        fprintf(stderr, PROG ": error: out of memory\n");
        goto out;
    }
    if (o.log_path != NULL && (log = lcm_eventlog_create(o.log_path, "w")) == NULL) {
        fprintf(stderr, PROG ": error: cannot write the log '%s': %s\n", o.log_path,
                strerror(errno));
        goto out;
    }
    if (o.lcm_url != NULL && (live = lcm_create(o.lcm_url)) == NULL) {
        fprintf(stderr, PROG ": error: cannot open LCM '%s'\n", o.lcm_url);
        goto out;
    }
    membus_init(&s.bus);
    if (setup_node(&s) != 0) {
        goto out;
    }
    /* The ports, with the filters of the bus run's sockets. */
    uint16_t ids[64];
    const size_t n_world = fleet_rx_ids(&s.fleet, 0, ids, 64);
    const int pw = membus_attach(&s.bus, ids, n_world);
    const uint8_t n_fw = node_rx_ids(&s.node, ids, 64);
    const int pf = membus_attach(&s.bus, ids, n_fw);
    const uint16_t cmd_ids[] = {OWMR_SYNC_ID, OWMR_TELEM_ERR_ID(OWMR_NODE_ID_FW),
                                OWMR_HB_FW_ID(OWMR_NODE_ID_FW), OWMR_HB_PLANT_ID};
    const int pc = membus_attach(&s.bus, cmd_ids, sizeof(cmd_ids) / sizeof(cmd_ids[0]));
    if (pw != PORT_WORLD || pf != PORT_FW || pc != PORT_CMD) {
        fprintf(stderr, PROG ": error: cannot attach the nodes to the %s\n", BUS_NAME);
        goto out;
    }
    ws_cfg_t wc = {
        .prog = PROG,
        .lockstep = true,
        .pose_every = 1,
        .scan_every = 1,
        .wait_commander = true,
        .ack_window = o.ack_window,
        .wait_status = true,
        .wait = WS_WAIT_SETPOINT,
        .quiet = o.quiet,
        .bus_name = {BUS_NAME},
        .live = live,
        .live_url = o.lcm_url,
        .log = log,
        .log_path = o.log_path,
    };
    const ws_io_t io = {.ctx = &s, .send = world_send};
    if (ws_init(&s.ws, &wc, &io, &s.fleet, &s.surr, HEARTBEAT_PERIOD) != 0) {
        fprintf(stderr, PROG ": error: out of memory\n");
        goto out;
    }
    fw_flush(&s); /* the boot-up heartbeat */
    status = wait_for_start(&s);
    if (status == 0) {
        const double w0 = mono_s();
        status = run(&s);
        const double wall = mono_s() - w0;
        const double t = s.fleet.robot[0].plant.t;
        if (!o.quiet) {
            const plant_t *p = &s.fleet.robot[0].plant;
            fprintf(stderr,
                    PROG ": %lld steps, %.3f s simulated in %.6f s wall (%.0fx real time, "
                         "%.0f steps/s), %llu frames\n",
                    (long long)s.ws.step, t, wall, wall > 0 ? t / wall : 0.0,
                    wall > 0 ? (double)s.ws.step / wall : 0.0, (unsigned long long)s.bus.sent);
            fprintf(stderr, PROG ": final pose x %.4f m, y %.4f m, theta %.4f rad\n", p->pose[0],
                    p->pose[1], p->pose[2]);
        }
    }
out:
    ws_free(&s.ws);
    if (log != NULL) {
        lcm_eventlog_destroy(log);
    }
    if (live != NULL) {
        lcm_destroy(live);
    }
    surr_free(&s.surr);
    cmdr_free(&s.cmdr);
    return status;
}
