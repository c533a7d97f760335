/*
 * owmr-world: the kinematic plant of a fleet on SocketCAN buses. For every
 * robot it plays the four motor channels and the localisation for that
 * robot's firmware node, and publishes the robot's full state on LCM every
 * step.
 *
 * Lockstep mode: the plant is the SYNC master of every bus. Each step it
 * sends every robot's wheel and pose feedback, then SYNC on each bus, waits
 * for the four wheel commands of every robot answering that SYNC, publishes
 * the states and integrates dt; a run goes as fast as the processes allow.
 * Real-time mode: the same step on a wall-clock timer, with the latest wheel
 * commands; each robot's firmware is the SYNC producer of its bus, so a bus
 * carries one robot.
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "cli.h"
#include "clock.h"
#include "fleet.h"
#include "plant.h"
#include "plant_opts.h"
#include "proto.h"
#include "signals.h"
#include "socketcan.h"
#include "surroundings.h"
#include "world_step.h"

#define EXIT_USAGE CLI_EXIT_USAGE
#define EXIT_TIMEOUT WS_EXIT_TIMEOUT
#define EXIT_SCENARIO 4 /* the scenario or its map cannot be read */
#define ACK_WINDOW_MAX WS_ACK_WINDOW_MAX
#define DEFAULT_LCM_URL "udpm://239.255.76.67:7667?ttl=0"
#define STATE_CHANNEL WS_STATE_CHANNEL
#define SCAN_CHANNEL WS_SCAN_CHANNEL
#define SCAN_PERIOD 0.1                                    /* s: the default LiDAR rate, 10 Hz */
#define HEARTBEAT_PERIOD (OWMR_HB_PLANT_CYCLE_MS / 1000.0) /* s, the DBC's cycle time */
#define MAX_CATCH_UP 1000u /* real-time mode: missed periods integrated at most per tick */

typedef enum { MODE_LOCKSTEP, MODE_REALTIME } mode_t_;

typedef struct {
    const char *channel;                   /* the --channel text, for messages */
    char env_channel[SOCK_IFNAME_LEN + 1]; /* the default channel, from the environment */
    char channels[FLEET_MAX_BUSES][SOCK_IFNAME_LEN];
    int n_buses;
    fleet_robot_cfg_t robots[FLEET_MAX_ROBOTS];
    size_t n_robots; /* 0: one unnamed robot at --start */
    mode_t_ mode;
    int64_t steps;        /* 0: until a signal */
    double duration;      /* used when steps < 0 */
    const char *lcm_url;  /* "none": no live publishing */
    const char *log_path; /* NULL: no log */
    int timeout_ms;       /* lockstep: wait for the wheel commands of a step */
    int max_missing;      /* lockstep: steps allowed to miss commands before giving up */
    int wheel_timeout_ms; /* a wheel command older than this is zeroed (lockstep: simulated time); 0
                             = never */
    bool wait_commander;  /* lockstep: also wait for the commander's CmdAck of each Sync */
    int ack_window; /* lockstep: Syncs the commander's CmdAcks may lag behind, 1..ACK_WINDOW_MAX */
    bool wait_status; /* lockstep: a step also waits for the firmware's FwStatus after its commands
                       */
    int commander_timeout_ms;
    int64_t pose_every; /* pose feedback every N steps */
    ws_wait_t wait;
    double wait_timeout; /* s */
    bool quiet;
    plant_params_t plant;
    const char *scenario; /* NULL: no map, no obstacles, no scans */
    int64_t scan_every;   /* steps between scans; 0: SCAN_PERIOD */
    double lidar_range;   /* 0: the scenario's */
    int64_t lidar_rays;   /* 0: the scenario's */
    bool start_given;
} options_t;

static const cli_opt_t options[] = {
    {0, NULL, NULL, "Bus and stepping:"},
    {0, "channel", "IF[,IF...]",
     "CAN interface, or one per bus (default: first of\n"
     "$OWMR_CAN_CHANNEL, else vcan0)"},
    {0, "mode", "MODE", "lockstep (plant sends SYNC, default) or realtime (wall clock)"},
    {0, "dt", "S", "step, s (default 0.01)"},
    {0, "duration", "S", "simulated seconds to run (default 30)"},
    {0, "steps", "N", "steps to run instead; 0 = until SIGINT/SIGTERM"},
    {0, "timeout", "MS", "lockstep: wait for a step's wheel commands (default 1000)"},
    {0, "max-missing", "N",
     "lockstep: steps that may miss commands (held) before exit 3 (default 0)"},
    {0, "wheel-timeout", "MS",
     "a wheel whose last command is older than MS stops, as a motor\n"
     "driver's watchdog stops it (default 250; 0 = hold; lockstep: MS of\n"
     "simulated time, ceil(MS / dt) steps)"},
    {0, "wait-commander", NULL,
     "lockstep: each step also waits for the commander's CmdAck of its\n"
     "SYNC (a planner in the loop); CmdAck finish = 1 ends the run"},
    {0, "wait-status", NULL,
     "lockstep: each step also waits for the firmware's FwStatus, sent after\n"
     "its wheel commands, so the logged firmware state is that step's"},
    {0, "ack-window", "N",
     "with --wait-commander: SYNC k is sent once SYNC k-N is acknowledged\n"
     "(default 1: every step waits for its own CmdAck; at most half\n"
     "the SYNC counter's period, 120)"},
    {0, "commander-timeout", "MS", "wait for a CmdAck at most MS ms, then exit 3 (default 5000)"},
    {0, "pose-every", "N", "send the pose feedback every N steps (default 1; e.g. 10 at 1 kHz)"},
    {0, "wait", "WHAT",
     "before stepping, wait for: none, fw (firmware heartbeat,\n"
     "default), operational (firmware OPERATIONAL), setpoint\n"
     "(OPERATIONAL, a pose setpoint seen and the firmware's\n"
     "FwStatus saying it holds one)"},
    {0, "wait-timeout", "S", "give up waiting after S seconds, exit 3 (default 10)"},
    {0, NULL, NULL, "Model:"},
    PLANT_OPT_HELP,
    {0, "start", "X,Y,THETA", "start pose of the one robot, m and rad (default 0,0,0)"},
    {0, NULL, NULL, "Fleet:"},
    {0, "robot", "NAME:X,Y,THETA[:R]",
     "a named robot, its start pose and footprint radius R\n"
     "(default 0); repeat for each. They are split over the\n"
     "buses of --channel in blocks, node ids 1, 2, ... per bus;\n"
     "robot i's noise seed is --seed + i"},
    {0, NULL, NULL, "World:"},
    {0, "scenario", "FILE",
     "the scenario's map and obstacles: each robot's LiDAR scans\n"
     "them and the other robots, and every robot is checked for\n"
     "collisions (docs/fahp-hybrid.md for the format)"},
    {0, "scan-every", "N", "a scan every N steps (default: 0.1 s, 10 Hz)"},
    {0, "lidar-rays", "N", "rays per scan (default: the scenario's)"},
    {0, "lidar-range", "M", "range_max of the scans (default: the scenario's)"},
    {0, NULL, NULL, "Output:"},
    {0, "lcm-url", "URL", "live LCM (default " DEFAULT_LCM_URL "; none = off)"},
    {0, "log", "FILE", "write the run's LCM event log to FILE"},
    {'q', "quiet", NULL, "no summary on stderr"},
    {'h', "help", NULL, "this text"},
};

static const char *const examples[] = {
    "--channel vcan0 --duration 20 --log out/run.lcmlog",
    "--mode realtime --dt 0.001 --noise 0 --lcm-url none",
    "--channel vcan0,vcan1 --robot R1:0,0,0 --robot R2:5,0,0 --robot R3:10,0,0",
};

static const cli_usage_t usage = {
    .prog = "owmr-world",
    .synopsis = "[options]",
    .summary = "The owmr kinematic plant: four motor channels and the localisation of each\n"
               "robot of a fleet on CAN buses, their states published on LCM every step.",
    .opts = options,
    .n_opts = sizeof(options) / sizeof(options[0]),
    .notes =
        "LCM channels: " STATE_CHANNEL " (owmr.plant_state_t) and, with --scenario,\n" SCAN_CHANNEL
        " (owmr.laser_scan_t); a named robot's end in _NAME.\n"
        "Exit status: 0 done,\n"
        "1 run-time error, 2 bad argument, 3 firmware or wheel commands timed out,\n"
        "4 bad scenario or map.",
    .examples = examples,
    .n_examples = sizeof(examples) / sizeof(examples[0]),
};

/* ---- argument parsing --------------------------------------------------- */

static int bad_arg(const char *opt, const char *val)
{
    return cli_usage_error(&usage, "invalid value for --%s: '%s'", opt, val);
}

/* "IF" or "IF,IF,...": one interface per bus. */
static int parse_channels(const char *s, options_t *o)
{
    int n = 0;
    const char *p = s;
    for (;;) {
        const char *end = strchr(p, ',');
        const size_t len = end != NULL ? (size_t)(end - p) : strlen(p);
        if (len == 0 || len >= SOCK_IFNAME_LEN || n >= FLEET_MAX_BUSES) {
            return -1;
        }
        memcpy(o->channels[n], p, len);
        o->channels[n][len] = '\0';
        n++;
        if (end == NULL) {
            break;
        }
        p = end + 1;
    }
    o->n_buses = n;
    return 0;
}

/* "NAME:X,Y,THETA" or "NAME:X,Y,THETA:R". The name itself is checked by fleet_init. */
static int parse_robot(const char *s, fleet_robot_cfg_t *r)
{
    memset(r, 0, sizeof(*r));
    const char *colon = strchr(s, ':');
    if (colon == NULL || colon == s || (size_t)(colon - s) > FLEET_NAME_LEN) {
        return -1;
    }
    memcpy(r->name, s, (size_t)(colon - s));
    char pose[256];
    const char *rad = strchr(colon + 1, ':');
    const size_t len = rad != NULL ? (size_t)(rad - colon - 1) : strlen(colon + 1);
    if (len >= sizeof(pose)) {
        return -1;
    }
    memcpy(pose, colon + 1, len);
    pose[len] = '\0';
    if (cli_parse_doubles(pose, r->start, 3) != 0) {
        return -1;
    }
    if (rad != NULL && cli_parse_double(rad + 1, 0.0, 100.0, &r->radius) != 0) {
        return -1;
    }
    return 0;
}

/* Returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, options_t *o)
{
    memset(o, 0, sizeof(*o));
    o->channel = cli_default_channel(o->env_channel, sizeof(o->env_channel));
    if (parse_channels(o->channel, o) != 0) {
        snprintf(o->channels[0], sizeof(o->channels[0]), "%s", o->channel);
        o->n_buses = 1;
    }
    o->mode = MODE_LOCKSTEP;
    o->steps = -1;
    o->duration = 30.0;
    o->lcm_url = DEFAULT_LCM_URL;
    o->timeout_ms = 1000;
    o->wheel_timeout_ms = 250;
    o->commander_timeout_ms = 5000;
    o->ack_window = 1;
    o->pose_every = 1;
    o->wait = WS_WAIT_FW;
    o->wait_timeout = 10.0;
    plant_default_params(&o->plant);

    enum {
        O_CHANNEL = 256,
        O_MODE,
        O_DT,
        O_DURATION,
        O_STEPS,
        O_TIMEOUT,
        O_MAX_MISSING,
        O_WAIT,
        O_WAIT_TIMEOUT,
        O_START,
        O_LCM_URL,
        O_LOG,
        O_POSE_EVERY,
        O_WAIT_COMMANDER,
        O_COMMANDER_TIMEOUT,
        O_ACK_WINDOW,
        O_WAIT_STATUS,
        O_ROBOT,
        O_SCENARIO,
        O_SCAN_EVERY,
        O_LIDAR_RAYS,
        O_LIDAR_RANGE,
        O_WHEEL_TIMEOUT,
    };
    static const struct option longopts[] = {
        {"channel", required_argument, NULL, O_CHANNEL},
        {"mode", required_argument, NULL, O_MODE},
        {"dt", required_argument, NULL, O_DT},
        {"duration", required_argument, NULL, O_DURATION},
        {"steps", required_argument, NULL, O_STEPS},
        {"timeout", required_argument, NULL, O_TIMEOUT},
        {"max-missing", required_argument, NULL, O_MAX_MISSING},
        {"wheel-timeout", required_argument, NULL, O_WHEEL_TIMEOUT},
        {"pose-every", required_argument, NULL, O_POSE_EVERY},
        {"wait-commander", no_argument, NULL, O_WAIT_COMMANDER},
        {"commander-timeout", required_argument, NULL, O_COMMANDER_TIMEOUT},
        {"ack-window", required_argument, NULL, O_ACK_WINDOW},
        {"wait-status", no_argument, NULL, O_WAIT_STATUS},
        {"wait", required_argument, NULL, O_WAIT},
        {"wait-timeout", required_argument, NULL, O_WAIT_TIMEOUT},
        PLANT_OPT_LONGOPTS,
        {"start", required_argument, NULL, O_START},
        {"robot", required_argument, NULL, O_ROBOT},
        {"scenario", required_argument, NULL, O_SCENARIO},
        {"scan-every", required_argument, NULL, O_SCAN_EVERY},
        {"lidar-rays", required_argument, NULL, O_LIDAR_RAYS},
        {"lidar-range", required_argument, NULL, O_LIDAR_RANGE},
        {"lcm-url", required_argument, NULL, O_LCM_URL},
        {"log", required_argument, NULL, O_LOG},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    plant_params_t *p = &o->plant;
    int c;
    bool start_given = false;
    int64_t i64;
    double d, v[4];
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":qh", longopts, NULL)) != -1) {
        const int model = plant_opt_apply(c, optarg, p);
        if (model < 0) {
            return bad_arg(plant_opt_name(c), optarg);
        }
        if (model > 0) {
            continue;
        }
        switch (c) {
        case O_CHANNEL:
            if (parse_channels(optarg, o) != 0) {
                return bad_arg("channel", optarg);
            }
            o->channel = optarg;
            break;
        case O_MODE:
            if (strcmp(optarg, "lockstep") == 0) {
                o->mode = MODE_LOCKSTEP;
            } else if (strcmp(optarg, "realtime") == 0) {
                o->mode = MODE_REALTIME;
            } else {
                return bad_arg("mode", optarg);
            }
            break;
        case O_DT:
            if (cli_parse_double(optarg, 1e-5, 1.0, &d) != 0) {
                return bad_arg("dt", optarg);
            }
            p->dt = d;
            break;
        case O_DURATION:
            if (cli_parse_positive(optarg, 1e7, &d) != 0) {
                return bad_arg("duration", optarg);
            }
            o->duration = d;
            o->steps = -1;
            break;
        case O_STEPS:
            if (cli_parse_i64(optarg, 0, INT64_C(1) << 40, &i64) != 0) {
                return bad_arg("steps", optarg);
            }
            o->steps = i64;
            break;
        case O_TIMEOUT:
            if (cli_parse_i64(optarg, 1, 3600000, &i64) != 0) {
                return bad_arg("timeout", optarg);
            }
            o->timeout_ms = (int)i64;
            break;
        case O_MAX_MISSING:
            if (cli_parse_i64(optarg, 0, INT32_MAX, &i64) != 0) {
                return bad_arg("max-missing", optarg);
            }
            o->max_missing = (int)i64;
            break;
        case O_WHEEL_TIMEOUT:
            if (cli_parse_i64(optarg, 0, 3600000, &i64) != 0) {
                return bad_arg("wheel-timeout", optarg);
            }
            o->wheel_timeout_ms = (int)i64;
            break;
        case O_WAIT_COMMANDER:
            o->wait_commander = true;
            break;
        case O_WAIT_STATUS:
            o->wait_status = true;
            break;
        case O_ACK_WINDOW:
            if (cli_parse_i64(optarg, 1, ACK_WINDOW_MAX, &i64) != 0) {
                return bad_arg("ack-window", optarg);
            }
            o->ack_window = (int)i64;
            break;
        case O_COMMANDER_TIMEOUT:
            if (cli_parse_i64(optarg, 1, 3600000, &i64) != 0) {
                return bad_arg("commander-timeout", optarg);
            }
            o->commander_timeout_ms = (int)i64;
            break;
        case O_POSE_EVERY:
            if (cli_parse_i64(optarg, 1, 1000000, &i64) != 0) {
                return bad_arg("pose-every", optarg);
            }
            o->pose_every = i64;
            break;
        case O_WAIT:
            if (strcmp(optarg, "none") == 0) {
                o->wait = WS_WAIT_NONE;
            } else if (strcmp(optarg, "fw") == 0) {
                o->wait = WS_WAIT_FW;
            } else if (strcmp(optarg, "operational") == 0) {
                o->wait = WS_WAIT_OPERATIONAL;
            } else if (strcmp(optarg, "setpoint") == 0) {
                o->wait = WS_WAIT_SETPOINT;
            } else {
                return bad_arg("wait", optarg);
            }
            break;
        case O_WAIT_TIMEOUT:
            if (cli_parse_positive(optarg, 3600.0, &d) != 0) {
                return bad_arg("wait-timeout", optarg);
            }
            o->wait_timeout = d;
            break;
        case O_START:
            if (cli_parse_doubles(optarg, v, 3) != 0) {
                return bad_arg("start", optarg);
            }
            memcpy(p->pose0, v, sizeof(p->pose0));
            start_given = true;
            break;
        case O_ROBOT:
            if (o->n_robots >= FLEET_MAX_ROBOTS) {
                return cli_usage_error(&usage, "at most %d robots", FLEET_MAX_ROBOTS);
            }
            if (parse_robot(optarg, &o->robots[o->n_robots]) != 0) {
                return bad_arg("robot", optarg);
            }
            o->n_robots++;
            break;
        case O_SCENARIO:
            if (optarg[0] == '\0') {
                return bad_arg("scenario", optarg);
            }
            o->scenario = optarg;
            break;
        case O_SCAN_EVERY:
            if (cli_parse_i64(optarg, 1, 1000000, &i64) != 0) {
                return bad_arg("scan-every", optarg);
            }
            o->scan_every = i64;
            break;
        case O_LIDAR_RAYS:
            if (cli_parse_i64(optarg, 1, 100000, &i64) != 0) {
                return bad_arg("lidar-rays", optarg);
            }
            o->lidar_rays = i64;
            break;
        case O_LIDAR_RANGE:
            if (cli_parse_positive(optarg, 1000.0, &d) != 0) {
                return bad_arg("lidar-range", optarg);
            }
            o->lidar_range = d;
            break;
        case O_LCM_URL:
            o->lcm_url = optarg;
            break;
        case O_LOG:
            if (optarg[0] == '\0') {
                return bad_arg("log", optarg);
            }
            o->log_path = optarg;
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
    if (o->n_robots > 0 && start_given) {
        return cli_usage_error(&usage,
                               "--start is the one robot's; with --robot, each robot has its own");
    }
    o->start_given = start_given;
    if (o->scan_every == 0) {
        o->scan_every = llround(SCAN_PERIOD / p->dt);
        if (o->scan_every < 1) {
            o->scan_every = 1;
        }
    }
    if (o->steps < 0) {
        o->steps = (int64_t)llround(o->duration / p->dt);
        if (o->steps < 1) {
            o->steps = 1;
        }
    }
    return -1;
}

/* ---- run-time state ------------------------------------------------------- */

typedef struct {
    options_t *o;
    fleet_t *fleet;
    surroundings_t surr;
    sock_t can[FLEET_MAX_BUSES];
    lcm_t *lcm_live;
    lcm_eventlog_t *lcm_log;
    ws_t ws; /* the step, on the sockets */
} run_t;

/* The world step's transport: a frame on bus b's socket. */
static int send_frame(void *ctx, int bus, const proto_frame_t *f)
{
    run_t *r = ctx;
    sock_t *s = &r->can[bus];
    const int rc = sock_send(s, (uint16_t)f->id, f->data, f->dlc);
    if (rc < 0 && rc != -ENOBUFS) {
        fprintf(stderr, "owmr-world: write to CAN interface '%s': %s\n", s->ifname, strerror(-rc));
    }
    return rc < 0 ? rc : 0;
}

/* Reads one frame from any bus, waiting at most timeout_ms, and hands it to
 * the step (ws_rx). Returns 1 with the robot it belongs to in *robot
 * (FLEET_NO_ROBOT if none), its kind in *kind and the wheel index in *wheel;
 * 0 if no frame came; -1 on an I/O error. */
static int receive(run_t *r, int timeout_ms, int *robot, int *kind, int *wheel)
{
    const int nb = r->fleet->n_buses;
    struct pollfd pf[FLEET_MAX_BUSES];
    for (int b = 0; b < nb; b++) {
        pf[b] = (struct pollfd){.fd = r->can[b].fd, .events = POLLIN};
    }
    int bus = 0;
    if (nb > 1) {
        const int n = poll(pf, (nfds_t)nb, timeout_ms);
        if (n < 0 && errno != EINTR) {
            perror("owmr-world: poll");
            return -1;
        }
        if (n <= 0) {
            return 0;
        }
        while (bus < nb && !(pf[bus].revents & POLLIN)) {
            bus++;
        }
        if (bus == nb) {
            bus = 0;
        }
        timeout_ms = 0;
    }
    sock_frame_t cf;
    const int rc = sock_recv(&r->can[bus], &cf, timeout_ms);
    if (rc < 0) {
        fprintf(stderr, "owmr-world: read from CAN interface '%s': %s\n", r->can[bus].ifname,
                strerror(-rc));
        return -1;
    }
    if (rc == 0) {
        return 0;
    }
    *kind = PROTO_RX_IGNORED;
    *robot = FLEET_NO_ROBOT;
    if (cf.is_error) {
        return 1;
    }
    proto_frame_t f = {.id = cf.id, .dlc = cf.dlc};
    memcpy(f.data, cf.data, sizeof(f.data));
    *kind = (int)ws_rx(&r->ws, bus, &f, mono_ms(), robot, wheel);
    return 1;
}

/* Waits for every robot's firmware as --wait asks; heartbeats meanwhile. */
static int wait_for_firmware(run_t *r)
{
    const options_t *o = r->o;
    fleet_t *fl = r->fleet;
    if (o->wait == WS_WAIT_NONE) {
        return 0;
    }
    bool seen[FLEET_MAX_ROBOTS] = {false};
    const double t0 = mono_s();
    double next_hb = t0, next_fb = t0;
    for (;;) {
        size_t waiting = fl->n_robots;
        for (size_t i = 0; i < fl->n_robots; i++) {
            if (ws_ready(&r->ws, i, seen[i])) {
                waiting--;
            }
        }
        if (waiting == 0) {
            return 0;
        }
        if (!sig_running) {
            return 1;
        }
        const double now = mono_s();
        if (now - t0 > o->wait_timeout) {
            return ws_not_ready(&r->ws, seen, o->wait_timeout);
        }
        if (now >= next_hb) {
            if (ws_send_heartbeats(&r->ws) < 0) {
                return 1;
            }
            next_hb += HEARTBEAT_PERIOD;
        }
        /* Real-time firmware watches its feedback from the start: keep it fed
         * with the start state (no new noise draw) while waiting. */
        if (o->mode == MODE_REALTIME && now >= next_fb) {
            if (ws_send_all_feedback(&r->ws, false) < 0) {
                return 1;
            }
            next_fb = now + fl->robot[0].plant.p.dt;
        }
        int robot = FLEET_NO_ROBOT, wheel, kind = PROTO_RX_IGNORED;
        const int got = receive(r, o->mode == MODE_REALTIME ? 1 : 10, &robot, &kind, &wheel);
        if (got < 0) {
            return 1;
        }
        if (got > 0 && kind == PROTO_RX_HB_FW && robot != FLEET_NO_ROBOT) {
            seen[robot] = true;
        }
    }
}

/* Lockstep on the sockets: the world step (world_step.h), each step's waits
 * met by the frames read here. Every wait is for a frame, and a wall-clock
 * limit only ends the run with an error. */
static int run_lockstep(run_t *r)
{
    const options_t *o = r->o;
    ws_t *ws = &r->ws;
    while ((o->steps == 0 || ws->k < o->steps) && sig_running) {
        if (ws_begin(ws) < 0) {
            return 1;
        }
        const double t_sync = mono_s();
        const double deadline = t_sync + o->timeout_ms * 1e-3;
        const double deadline_ack = t_sync + o->commander_timeout_ms * 1e-3;
        bool cmds_in = false;
        while (!ws_complete(ws) && sig_running) {
            const double now = mono_s();
            const double until = cmds_in ? deadline_ack : deadline;
            if (now >= until) {
                break;
            }
            int robot = FLEET_NO_ROBOT, wheel = 0, kind = PROTO_RX_IGNORED;
            if (receive(r, (int)ceil((until - now) * 1e3), &robot, &kind, &wheel) < 0) {
                return 1;
            }
            cmds_in = cmds_in || ws_commands_in(ws);
        }
        if (!sig_running) {
            break;
        }
        if (!ws_complete(ws)) {
            const int st = ws_incomplete(ws, o->max_missing);
            if (st != 0) {
                return st;
            }
        }
        bool done = false;
        if (ws_end(ws, &done) < 0) {
            return 1;
        }
        if (done) {
            break;
        }
    }
    return 0;
}

/* The motor driver's watchdog: a wheel whose last command is timeout_steps
 * or more steps old stops (its command becomes 0), as a real driver stops
 * when its commands stop. */
static void expire_commands(fleet_t *fl, int64_t k, int64_t timeout_steps)
{
    if (timeout_steps <= 0) {
        return;
    }
    for (size_t i = 0; i < fl->n_robots; i++) {
        fleet_robot_t *rb = &fl->robot[i];
        for (int w = 0; w < PLANT_NUM_WHEELS; w++) {
            if (rb->cmd[w] != 0.0 && k - rb->cmd_step[w] >= timeout_steps) {
                rb->cmd[w] = 0.0;
                rb->cmd_expired++;
            }
        }
    }
}

static int run_realtime(run_t *r)
{
    const options_t *o = r->o;
    fleet_t *fl = r->fleet;
    const int tfd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
    if (tfd < 0) {
        perror("owmr-world: timerfd_create");
        return 1;
    }
    const long long period_ns = llround(fl->robot[0].plant.p.dt * 1e9);
    struct itimerspec its = {
        .it_interval = {.tv_sec = (time_t)(period_ns / 1000000000LL),
                        .tv_nsec = (long)(period_ns % 1000000000LL)},
        .it_value = {.tv_sec = 0, .tv_nsec = 1},
    };
    if (timerfd_settime(tfd, 0, &its, NULL) < 0) {
        perror("owmr-world: timerfd_settime");
        close(tfd);
        return 1;
    }
    int status = 0;
    int64_t k = 0, next_hb = 0;
    const int64_t wheel_timeout_steps =
        o->wheel_timeout_ms == 0 ? 0 : (int64_t)ceil(o->wheel_timeout_ms * 1e6 / (double)period_ns);
    while ((o->steps == 0 || k < o->steps) && sig_running) {
        struct pollfd pf[1 + FLEET_MAX_BUSES] = {{.fd = tfd, .events = POLLIN}};
        for (int b = 0; b < fl->n_buses; b++) {
            pf[1 + b] = (struct pollfd){.fd = r->can[b].fd, .events = POLLIN};
        }
        const int n = poll(pf, (nfds_t)(1 + fl->n_buses), -1);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            perror("owmr-world: poll");
            status = 1;
            break;
        }
        bool readable = false;
        for (int b = 0; b < fl->n_buses; b++) {
            readable = readable || (pf[1 + b].revents & POLLIN);
        }
        if (readable) {
            int robot = FLEET_NO_ROBOT, wheel = 0, kind = PROTO_RX_IGNORED, got;
            while ((got = receive(r, 0, &robot, &kind, &wheel)) != 0) {
                if (got < 0) {
                    status = 1;
                    goto done;
                }
                if (kind == PROTO_RX_WHEEL_CMD && robot != FLEET_NO_ROBOT) {
                    fleet_robot_t *rb = &fl->robot[robot];
                    rb->cmd[wheel] = rb->proto.bus.wheel_cmd[wheel];
                    rb->cmd_step[wheel] = k;
                }
            }
        }
        if (pf[0].revents & POLLIN) {
            uint64_t expirations = 0;
            if (read(tfd, &expirations, sizeof(expirations)) != (ssize_t)sizeof(expirations)) {
                continue;
            }
            if (expirations > 1) {
                r->ws.overruns += (int32_t)(expirations - 1);
            }
            /* The robots move on while the plant was late: the missed periods
             * are integrated (and logged) with the same commands, and the
             * feedback goes out once, for the latest state. */
            uint64_t catch_up = expirations > 0 ? expirations - 1 : 0;
            if (catch_up > MAX_CATCH_UP) {
                catch_up = MAX_CATCH_UP;
            }
            for (uint64_t j = 0; j < catch_up && (o->steps == 0 || k < o->steps); j++) {
                if (ws_publish_all(&r->ws) < 0) {
                    status = 1;
                    goto done;
                }
                expire_commands(fl, k, wheel_timeout_steps);
                ws_step_all(&r->ws);
                k++;
            }
            if (o->steps != 0 && k >= o->steps) {
                break;
            }
            if (k >= next_hb) {
                if (ws_send_heartbeats(&r->ws) < 0) {
                    status = 1;
                    break;
                }
                next_hb = k + r->ws.hb_every;
            }
            surr_update(&r->surr, fl, fl->robot[0].plant.t);
            if (ws_send_all_feedback(&r->ws, true) < 0 || ws_publish_scans(&r->ws, k) < 0 ||
                ws_publish_all(&r->ws) < 0) {
                status = 1;
                break;
            }
            ws_check_collisions(&r->ws, k);
            expire_commands(fl, k, wheel_timeout_steps);
            ws_step_all(&r->ws);
            k++;
        }
    }
done:
    close(tfd);
    return status;
}

static lcm_t *open_lcm(const char *url, const char *what)
{
    lcm_t *l = lcm_create(url);
    if (l == NULL) {
        fprintf(stderr, "owmr-world: cannot open LCM %s '%s'%s\n", what, url,
                strncmp(url, "udpm://", 7) == 0
                    ? " (multicast on loopback needs a route: "
                      "ip route add 224.0.0.0/4 dev lo; or --lcm-url none)"
                    : "");
    }
    return l;
}

static void print_summary(const run_t *r, double wall)
{
    const options_t *o = r->o;
    const fleet_t *fl = r->fleet;
    const double t = fl->robot[0].plant.t;
    fprintf(stderr,
            "owmr-world: %s, %lld steps, %.3f s simulated in %.3f s wall (%.1fx real time)%s\n",
            o->mode == MODE_LOCKSTEP ? "lockstep" : "realtime", (long long)r->ws.step, t, wall,
            wall > 0 ? t / wall : 0.0,
            !sig_running ? ", stopped by signal"
                         : (r->ws.finished ? ", finished by the commander" : ""));
    for (size_t i = 0; i < fl->n_robots; i++) {
        const fleet_robot_t *rb = &fl->robot[i];
        const plant_t *s = &rb->plant;
        const proto_bus_state_t *b = &rb->proto.bus;
        char who[48] = "";
        if (rb->name[0] != '\0') {
            snprintf(who, sizeof(who), "%s (bus %d node %u): ", rb->name, rb->bus,
                     (unsigned)rb->node);
        }
        fprintf(stderr,
                "owmr-world: %sfinal pose x %.4f m, y %.4f m, theta %.4f rad; steps missing "
                "commands %d, wheel commands expired %d, frames rejected %u (dlc %u, crc %u, "
                "counter %u)\n",
                who, s->pose[0], s->pose[1], s->pose[2], rb->cmd_missing, rb->cmd_expired,
                b->rejected_dlc + b->rejected_crc + b->rejected_counter, b->rejected_dlc,
                b->rejected_crc, b->rejected_counter);
        const surr_record_t *rec = &r->surr.rec[i];
        if (r->surr.loaded || fl->n_robots > 1) {
            char sep[64] = "alone";
            if (rec->closest != WORLD_NO_ROBOT) {
                snprintf(sep, sizeof(sep), "%.3f m (centres, to %s)", rec->min_separation,
                         fl->robot[rec->closest].name);
            }
            fprintf(stderr,
                    "owmr-world: %sminimum clearance %.3f m, minimum separation %s, steps in "
                    "collision %u\n",
                    who, rec->min_clearance, sep, rec->collisions);
        }
    }
    uint32_t drops = 0;
    for (int b = 0; b < fl->n_buses; b++) {
        drops += r->can[b].tx_drops;
    }
    fprintf(stderr, "owmr-world: tx dropped %u, overruns %d\n", drops, r->ws.overruns);
}

/* The run's LCM event log; its event times are simulated (world_step.h). */
static int open_log(run_t *r, const char *path)
{
    r->lcm_log = lcm_eventlog_create(path, "w");
    if (r->lcm_log == NULL) {
        fprintf(stderr, "owmr-world: cannot write the log '%s': %s\n", path, strerror(errno));
        return -1;
    }
    return 0;
}

/* The fleet: --robot's, else the scenario's robots: list, else the one
 * unnamed robot at --start. Returns -1 to go on, else the exit status. */
static int resolve_robots(options_t *o, const surroundings_t *su)
{
    const scenario_t *sc = &su->sc;
    if (o->n_robots == 0 && su->loaded && sc->has_robots) {
        if (o->start_given) {
            return cli_usage_error(&usage, "--start: the scenario '%s' gives every robot's start",
                                   o->scenario);
        }
        if (sc->n_robots > FLEET_MAX_ROBOTS) {
            return cli_usage_error(&usage, "the scenario has %zu robots, at most %d", sc->n_robots,
                                   FLEET_MAX_ROBOTS);
        }
        for (size_t i = 0; i < sc->n_robots; i++) {
            fleet_robot_cfg_t *c = &o->robots[i];
            memset(c, 0, sizeof(*c));
            snprintf(c->name, sizeof(c->name), "%s", sc->robots[i].name);
            memcpy(c->start, sc->robots[i].start, sizeof(c->start));
            c->radius = sc->robots[i].radius;
        }
        o->n_robots = sc->n_robots;
        if (o->n_buses != sc->buses) {
            return cli_usage_error(&usage,
                                   "the scenario '%s' splits its %zu robots over %d bus(es): give "
                                   "--channel one interface per bus (%d given)",
                                   o->scenario, sc->n_robots, sc->buses, o->n_buses);
        }
    } else if (o->n_robots == 0) {
        memcpy(o->robots[0].start, o->plant.pose0, sizeof(o->plant.pose0));
        o->robots[0].radius = su->loaded ? sc->planner.robot_radius : 0.0;
        o->n_robots = 1;
    }
    if (o->mode == MODE_REALTIME && o->n_robots > (size_t)o->n_buses) {
        return cli_usage_error(
            &usage,
            "real-time mode carries one robot per bus (each firmware is the SYNC "
            "producer of its bus): %zu robots on %d bus(es)",
            o->n_robots, o->n_buses);
    }
    return -1;
}

int main(int argc, char **argv)
{
    static options_t o;
    const int prc = parse_args(argc, argv, &o);
    if (prc >= 0) {
        return prc;
    }
    run_t r;
    memset(&r, 0, sizeof(r));
    r.o = &o;
    for (int b = 0; b < FLEET_MAX_BUSES; b++) {
        r.can[b].fd = -1;
    }
    static fleet_t fleet;
    r.fleet = &fleet;
    char err[PLAN_DETAIL_LEN] = "";
    if (o.scenario != NULL &&
        surr_load(&r.surr, o.scenario, o.lidar_range, (size_t)o.lidar_rays, err) != 0) {
        fprintf(stderr, "owmr-world: error: %s\n", err);
        surr_free(&r.surr);
        return EXIT_SCENARIO;
    }
    const int rrc = resolve_robots(&o, &r.surr);
    if (rrc >= 0) {
        surr_free(&r.surr);
        return rrc;
    }
    size_t bad = 0;
    const fleet_status_t fst = fleet_init(&fleet, o.robots, o.n_robots, o.n_buses, &o.plant, &bad);
    if (fst != FLEET_OK) {
        surr_free(&r.surr);
        if (o.n_robots > 1 || o.robots[0].name[0] != '\0') {
            return cli_usage_error(&usage, "robot %zu ('%s'): %s", bad + 1, o.robots[bad].name,
                                   fleet_status_text(fst));
        }
        fprintf(stderr, "owmr-world: %s\n", fleet_status_text(fst));
        cli_print_usage(stderr, &usage);
        return EXIT_USAGE;
    }
    const bool alone = r.surr.loaded && r.surr.sc.interaction == SCN_ALONE;
    if (surr_set_robots(&r.surr, fleet.n_robots, alone) != 0) {
        fprintf(stderr, "owmr-world: out of memory\n");
        surr_free(&r.surr);
        return 1;
    }

    int status = 1;
    for (int b = 0; b < fleet.n_buses; b++) {
        uint16_t ids[SOCK_MAX_FILTERS];
        const size_t n_ids = fleet_rx_ids(&fleet, b, ids, SOCK_MAX_FILTERS);
        char msg[SOCK_MSG_LEN];
        if (sock_open(&r.can[b], o.channels[b], ids, n_ids, msg, sizeof(msg)) != 0) {
            fprintf(stderr, "owmr-world: %s\n", msg);
            goto out;
        }
    }
    if (strcmp(o.lcm_url, "none") != 0 && (r.lcm_live = open_lcm(o.lcm_url, "URL")) == NULL) {
        goto out;
    }
    if (o.log_path != NULL && open_log(&r, o.log_path) != 0) {
        goto out;
    }
    ws_cfg_t wc = {
        .prog = "owmr-world",
        .lockstep = o.mode == MODE_LOCKSTEP,
        .pose_every = o.pose_every,
        .scan_every = o.scan_every,
        .wait_commander = o.wait_commander,
        .ack_window = o.ack_window,
        .wait_status = o.wait_status,
        .wait = o.wait,
        .timeout_ms = o.timeout_ms,
        .commander_timeout_ms = o.commander_timeout_ms,
        .wheel_timeout_steps =
            o.wheel_timeout_ms == 0
                ? 0
                : (int64_t)ceil(o.wheel_timeout_ms * 1e-3 / fleet.robot[0].plant.p.dt - 1e-9),
        .quiet = o.quiet,
        .live = r.lcm_live,
        .live_url = o.lcm_url,
        .log = r.lcm_log,
        .log_path = o.log_path,
    };
    for (int b = 0; b < fleet.n_buses; b++) {
        wc.bus_name[b] = o.channels[b];
    }
    const ws_io_t io = {.ctx = &r, .send = send_frame};
    if (ws_init(&r.ws, &wc, &io, &fleet, &r.surr, HEARTBEAT_PERIOD) != 0) {
        fprintf(stderr, "owmr-world: out of memory\n");
        goto out;
    }

    (void)sig_install();

    status = wait_for_firmware(&r);
    if (status == 0) {
        const double w0 = mono_s();
        status = o.mode == MODE_LOCKSTEP ? run_lockstep(&r) : run_realtime(&r);
        if (!o.quiet) {
            print_summary(&r, mono_s() - w0);
        }
    } else if (status == 1 && !sig_running) {
        status = 0;
    }
out:
    if (r.lcm_log != NULL) {
        lcm_eventlog_destroy(r.lcm_log);
    }
    if (r.lcm_live != NULL) {
        lcm_destroy(r.lcm_live);
    }
    for (int b = 0; b < FLEET_MAX_BUSES; b++) {
        sock_close(&r.can[b]);
    }
    ws_free(&r.ws);
    surr_free(&r.surr);
    return status;
}
