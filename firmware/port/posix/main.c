/*
 * owmr-fw: the owmr firmware node as a Linux process on SocketCAN.
 *
 * The same core (firmware/core) and node logic (firmware/node) as the
 * microcontroller build, driven by one epoll loop over the CAN socket, the
 * control timer (real-time mode) and a 10 ms housekeeping timer.
 * docs/firmware-node.md describes the options and the behaviour.
 */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include "cli.h"
#include "clock.h"
#include "fw_err.h"
#include "node.h"
#include "signals.h"
#include "socketcan.h"

#define HOUSEKEEPING_NS 10000000L
#define MAX_RX_BATCH 64

static const cli_opt_t options[] = {
    {'c', "channel", "IFACE", "CAN interface (default: first of $OWMR_CAN_CHANNEL, else vcan0)"},
    {'n', "node-id", "N", "node id = robot, 1..15 (default 1); every identifier follows it"},
    {'m', "mode", "MODE",
     "lockstep (one step per received SYNC) or realtime\n(own timer, SYNC producer) (default "
     "realtime)"},
    {'r', "rate", "HZ", "control rate, 1..1000 (default 100); dt = 1/HZ in both modes"},
    {0, "controller", "C", "bls or pid (default bls)"},
    {'a', "autostart", NULL, "enter OPERATIONAL at boot, without an NMT start"},
    {0, "cmd-timeout", "MS",
     "T_cmd: commander heartbeat/setpoint timeout, wall clock (default 500)"},
    {0, "fb-timeout", "MS",
     "T_fb: feedback timeout, counted in control periods of\n1/rate (default 200 ms = 20 periods "
     "at 100 Hz)"},
    {0, "heartbeat", "MS", "heartbeat period (default 100)"},
    {0, "e2e-resync", "MS", "E2E resynchronisation after silence, 0 = never (default 1000)"},
    {0, "stop-decel", "RADS2", "controlled-stop ramp of the fastest wheel, rad/s^2 (default 40)"},
    {0, "telemetry-every", "N", "telemetry every N control steps, 0 = off (default rate/100)"},
    {0, "status-every", "N", "FwStatus every N steps in real-time mode (default rate/100)"},
    {'v', "verbose", NULL, "log state changes to stderr"},
    {'h', "help", NULL, "this text"},
};

static const char *const examples[] = {
    "-c vcan0 --mode lockstep --autostart",
    "-c can0 --mode realtime --rate 1000 --controller pid",
};

static const cli_usage_t usage = {
    .prog = "owmr-fw",
    .synopsis = "[options]",
    .summary = "The owmr motion-controller firmware as a CAN node on SocketCAN.",
    .opts = options,
    .n_opts = sizeof options / sizeof options[0],
    .examples = examples,
    .n_examples = sizeof examples / sizeof examples[0],
};

/* NODE_CANERR_* of an error frame: every one counts, some say more. */
static uint8_t node_error_flags(const sock_frame_t *f)
{
    uint8_t flags = NODE_CANERR_OTHER;
    if ((f->err_flags & SOCK_ERR_PASSIVE) != 0u) {
        flags |= NODE_CANERR_PASSIVE;
    }
    if ((f->err_flags & SOCK_ERR_BUSOFF) != 0u) {
        flags |= NODE_CANERR_BUSOFF;
    }
    if ((f->err_flags & SOCK_ERR_RESTARTED) != 0u) {
        flags |= NODE_CANERR_RESTART;
    }
    return flags;
}

static int make_timer(long period_ns)
{
    int fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (fd < 0) {
        return -1;
    }
    struct itimerspec it;
    (void)memset(&it, 0, sizeof it);
    it.it_interval.tv_sec = period_ns / 1000000000L;
    it.it_interval.tv_nsec = period_ns % 1000000000L;
    it.it_value = it.it_interval;
    if (timerfd_settime(fd, 0, &it, NULL) < 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* The interface is down (`ip link set down`, a controller off the bus): the
 * errors that say so on a write or a read. */
static bool link_down_error(int rc)
{
    return rc == -ENETDOWN || rc == -ENXIO || rc == -ENODEV;
}

/* The link went down: the node hears bus-off (FAULT, latched); the loop goes on
 * and tries every frame again, so it notices when the link comes back. */
static void link_lost(node_t *n, const sock_t *s, int *down, int rc)
{
    if (!*down) {
        (void)fprintf(stderr, "owmr-fw: CAN interface '%s' is down (%s): bus-off, retrying\n",
                      s->ifname, strerror(-rc));
        node_can_error(n, NODE_CANERR_BUSOFF, mono_ms());
        *down = 1;
    }
}

/* Sends everything the node queued; drops are reported back to it. A link that
 * is down is bus-off for the node, not the end of the process; the first frame
 * sent after it reports the restart. */
static void flush(node_t *n, sock_t *s, int *fatal, int *down)
{
    node_frame_t f;
    while (node_tx_pop(n, &f)) {
        int rc = sock_send(s, f.id, f.data, f.dlc);
        if (rc == 0 && *down) {
            *down = 0;
            (void)fprintf(stderr, "owmr-fw: CAN interface '%s' is up again\n", s->ifname);
            node_can_error(n, NODE_CANERR_RESTART, mono_ms());
        }
        if (rc == -ENOBUFS) {
            node_tx_dropped(n, 1);
        } else if (link_down_error(rc)) {
            link_lost(n, s, down, rc);
            node_tx_dropped(n, 1);
        } else if (rc < 0) {
            (void)fprintf(stderr, "owmr-fw: error: write to CAN interface '%s': %s\n", s->ifname,
                          strerror(-rc));
            *fatal = 1;
            return;
        } else {
            /* sent */
        }
    }
}

int main(int argc, char **argv)
{
    const char *prog = usage.prog;
    node_options_t o;
    node_default_options(&o);
    char env_channel[SOCK_IFNAME_LEN + 1];
    const char *channel = cli_default_channel(env_channel, sizeof env_channel);
    int verbose = 0;

    enum {
        OPT_CONTROLLER = 256,
        OPT_CMD_TO,
        OPT_FB_TO,
        OPT_HB,
        OPT_RESYNC,
        OPT_DECEL,
        OPT_TELEM,
        OPT_STATUS
    };
    static const struct option opts[] = {
        {"channel", required_argument, NULL, 'c'},
        {"node-id", required_argument, NULL, 'n'},
        {"mode", required_argument, NULL, 'm'},
        {"rate", required_argument, NULL, 'r'},
        {"controller", required_argument, NULL, OPT_CONTROLLER},
        {"autostart", no_argument, NULL, 'a'},
        {"cmd-timeout", required_argument, NULL, OPT_CMD_TO},
        {"fb-timeout", required_argument, NULL, OPT_FB_TO},
        {"heartbeat", required_argument, NULL, OPT_HB},
        {"e2e-resync", required_argument, NULL, OPT_RESYNC},
        {"stop-decel", required_argument, NULL, OPT_DECEL},
        {"telemetry-every", required_argument, NULL, OPT_TELEM},
        {"status-every", required_argument, NULL, OPT_STATUS},
        {"verbose", no_argument, NULL, 'v'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    opterr = 0;
    for (;;) {
        int opt = getopt_long(argc, argv, ":c:n:m:r:avh", opts, NULL);
        if (opt == -1) {
            break;
        }
        int64_t v = 0;
        bool bad = false;
        const char *what = NULL;
        switch (opt) {
        case 'c':
            channel = optarg;
            if (*channel == '\0' || strlen(channel) >= (size_t)SOCK_IFNAME_LEN) {
                bad = true;
                what = "--channel needs an interface name of 1..15 characters";
            }
            break;
        case 'n':
            bad = cli_parse_i64(optarg, OWMR_NODE_ID_MIN, OWMR_NODE_ID_MAX, &v) != 0;
            what = "--node-id must be 1..15";
            o.node_id = (uint8_t)v;
            break;
        case 'm':
            if (strcmp(optarg, "lockstep") == 0) {
                o.lockstep = true;
            } else if (strcmp(optarg, "realtime") == 0) {
                o.lockstep = false;
            } else {
                bad = true;
                what = "--mode must be lockstep or realtime";
            }
            break;
        case 'r':
            bad = cli_parse_i64(optarg, 1, 1000, &v) != 0;
            what = "--rate must be 1..1000 Hz";
            o.rate_hz = (uint16_t)v;
            break;
        case OPT_CONTROLLER:
            if (strcmp(optarg, "bls") == 0) {
                o.controller = MOTION_CTRL_BLS;
            } else if (strcmp(optarg, "pid") == 0) {
                o.controller = MOTION_CTRL_PID;
            } else {
                bad = true;
                what = "--controller must be bls or pid";
            }
            break;
        case 'a':
            o.autostart = true;
            break;
        case OPT_CMD_TO:
            bad = cli_parse_i64(optarg, 1, 3600000, &v) != 0;
            what = "--cmd-timeout must be 1..3600000 ms";
            o.cmd_timeout_ms = (uint32_t)v;
            break;
        case OPT_FB_TO:
            bad = cli_parse_i64(optarg, 1, 3600000, &v) != 0;
            what = "--fb-timeout must be 1..3600000 ms";
            o.fb_timeout_ms = (uint32_t)v;
            break;
        case OPT_HB:
            bad = cli_parse_i64(optarg, 1, 65535, &v) != 0;
            what = "--heartbeat must be 1..65535 ms";
            o.heartbeat_ms = (uint32_t)v;
            break;
        case OPT_RESYNC:
            bad = cli_parse_i64(optarg, 0, 3600000, &v) != 0;
            what = "--e2e-resync must be 0..3600000 ms";
            o.e2e_resync_ms = (uint32_t)v;
            break;
        case OPT_DECEL:
            bad = cli_parse_q16(optarg, 1000, &o.stop_decel) != 0;
            what = "--stop-decel must be a number in (0, 1000] rad/s^2";
            break;
        case OPT_TELEM:
            bad = cli_parse_i64(optarg, 0, 1000, &v) != 0;
            what = "--telemetry-every must be 0..1000";
            o.telemetry_every = (int32_t)v;
            break;
        case OPT_STATUS:
            bad = cli_parse_i64(optarg, 1, 1000, &v) != 0;
            what = "--status-every must be 1..1000";
            o.status_every = (int32_t)v;
            break;
        case 'v':
            verbose = 1;
            break;
        case 'h':
            cli_print_usage(stdout, &usage);
            return 0;
        case ':':
            return cli_usage_error(&usage, "option '%s' needs a value", argv[optind - 1]);
        default:
            return cli_usage_error(&usage, "unknown option '%s'", argv[optind - 1]);
        }
        if (bad) {
            return cli_usage_error(&usage, "%s (got '%s')", what, optarg ? optarg : "");
        }
    }
    if (optind < argc) {
        return cli_usage_error(&usage, "unexpected argument '%s'", argv[optind]);
    }
    node_config_t cfg;
    static node_t node;
    int rc = node_config_from_options(&cfg, &o);
    if (rc == FW_OK) {
        rc = node_init(&node, &cfg, mono_ms());
    }
    if (rc != FW_OK) {
        (void)fprintf(stderr, "%s: error: bad configuration (node_init: %d)\n", prog, rc);
        return 2;
    }

    uint16_t ids[NODE_RX_ID_COUNT + 1u];
    uint8_t n_ids = node_rx_ids(&node, ids, (uint8_t)(sizeof ids / sizeof ids[0]));
    sock_t sock;
    char msg[SOCK_MSG_LEN];
    rc = sock_open(&sock, channel, ids, n_ids, msg, sizeof msg);
    if (rc < 0) {
        (void)fprintf(stderr, "%s: error: %s\n", prog, msg);
        return 1;
    }

    (void)sig_install(); /* no SA_RESTART: epoll_wait returns EINTR */

    int ep = epoll_create1(EPOLL_CLOEXEC);
    int hk = make_timer(HOUSEKEEPING_NS);
    int ctl = cfg.lockstep ? -1 : make_timer(1000000000L / (long)cfg.rate_hz);
    if (ep < 0 || hk < 0 || (!cfg.lockstep && ctl < 0)) {
        perror("owmr-fw: epoll/timerfd");
        sock_close(&sock);
        return 1;
    }
    struct epoll_event ev = {.events = EPOLLIN};
    ev.data.fd = sock.fd;
    epoll_ctl(ep, EPOLL_CTL_ADD, sock.fd, &ev);
    ev.data.fd = hk;
    epoll_ctl(ep, EPOLL_CTL_ADD, hk, &ev);
    if (ctl >= 0) {
        ev.data.fd = ctl;
        epoll_ctl(ep, EPOLL_CTL_ADD, ctl, &ev);
    }
    (void)fprintf(stderr, "%s: node %u on %s, %s, %u Hz, %s, %s\n", prog, cfg.node_id, channel,
                  cfg.lockstep ? "lockstep" : "realtime", cfg.rate_hz,
                  cfg.motion.ctrl == MOTION_CTRL_PID ? "pid" : "bls", node_state_name(node.state));

    int fatal = 0;
    int down = 0;
    node_state_t logged = node.state;
    flush(&node, &sock, &fatal, &down);
    while (sig_running && !fatal) {
        struct epoll_event events[4];
        int k = epoll_wait(ep, events, 4, -1);
        if (k < 0) {
            if (errno == EINTR) {
                continue;
            }
            perror("owmr-fw: epoll_wait");
            fatal = 1;
            break;
        }
        for (int i = 0; i < k && !fatal; i++) {
            int fd = events[i].data.fd;
            if (fd == sock.fd) {
                for (int b = 0; b < MAX_RX_BATCH; b++) {
                    sock_frame_t f;
                    int r = sock_recv(&sock, &f, 0);
                    if (r == 0) {
                        break;
                    }
                    if (r < 0 && link_down_error(r)) {
                        link_lost(&node, &sock, &down, r);
                        break;
                    }
                    if (r < 0) {
                        (void)fprintf(stderr, "%s: error: read from CAN interface '%s': %s\n", prog,
                                      channel, strerror(-r));
                        fatal = 1;
                        break;
                    }
                    uint32_t t = mono_ms();
                    if (f.is_error) {
                        node_can_error(&node, node_error_flags(&f), t);
                    } else {
                        node_rx(&node, f.id, f.dlc, f.data, t);
                    }
                    flush(&node, &sock, &fatal, &down); /* lockstep: answer a Sync at once */
                }
            } else if (fd == ctl || fd == hk) {
                uint64_t expirations = 0;
                if (read(fd, &expirations, sizeof expirations) != (ssize_t)sizeof expirations) {
                    continue;
                }
                if (fd == ctl) {
                    if (expirations > 1u) {
                        node_overrun(&node, (uint32_t)(expirations - 1u));
                    }
                    (void)node_tick(&node, mono_ms());
                }
            } else {
                /* no other descriptor is registered */
            }
        }
        node_poll(&node, mono_ms());
        flush(&node, &sock, &fatal, &down);
        if (verbose && node.state != logged) {
            (void)fprintf(stderr, "%s: state %s -> %s (faults 0x%02X)\n", prog,
                          node_state_name(logged), node_state_name(node.state), node.faults);
            logged = node.state;
        }
    }
    (void)fprintf(
        stderr,
        "%s: exit: %u steps, state %s, faults 0x%02X, overruns %u, tx drops %u (retries %u), "
        "rejected crc %u repeat %u jump %u dlc %u invalid %u, can errors %u\n",
        prog, node.steps, node_state_name(node.state), node.faults, node.overruns, node.tx_drops,
        sock.tx_retries, node.rej[NODE_REJ_CRC], node.rej[NODE_REJ_REPEAT], node.rej[NODE_REJ_JUMP],
        node.rej[NODE_REJ_DLC], node.rej[NODE_REJ_INVALID], node.can_errors);
    if (ctl >= 0) {
        close(ctl);
    }
    close(hk);
    close(ep);
    sock_close(&sock);
    return fatal ? 1 : 0;
}
