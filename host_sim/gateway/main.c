/*
 * owmr-gateway: the fault-injecting gateway between two SocketCAN buses.
 *
 * Every frame of the protocol (the DBC's identifiers of robot 1) that comes
 * from one bus goes through the core (gateway.h) on its way to the other:
 * lost, duplicated, reordered, delayed, flipped, replayed or forwarded as the
 * seeded SPEC decides. The core's windows take a bus off (`ip link set IFACE
 * down` and up again, done here with SIOCSIFFLAGS) or make a babbling node
 * talk on it. One epoll loop over the two sockets and a timer (1 ms with a
 * babbler, else 10 ms); the counts go to an LCM event log (gateway_stats_t) and to stderr at the
 * end. docs/faults.md describes the SPEC.
 */
#include <errno.h>
#include <getopt.h>
#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <lcm/eventlog.h>
#include <owmr_gateway_stats_t.h>

#include "cli.h"
#include "clock.h"
#include "gateway.h"
#include "owmr.h"
#include "owmr_protocol.h"
#include "signals.h"
#include "socketcan.h"

#define BABBLE_TICK_NS 1000000L /* the clock with a babbler: about 9 frames a tick */
#define TICK_NS 10000000L       /* the windows' and the records' clock otherwise */
#define RECORD_EVERY_US 1000000u
#define MAX_RX_BATCH 64
#define LOG_CHANNEL "OWMR_GATEWAY"

static const cli_opt_t options[] = {
    {0, "fw-channel", "IFACE", "the firmware's bus (required)"},
    {0, "plant-channel", "IFACE", "the plant's and the commander's bus (required)"},
    {'i', "inject", "SPEC", "the faults, e.g. loss=0.2,dup=0.01,seed=3 (docs/faults.md)"},
    {0, "log", "FILE", "write the counts as an LCM event log (channel OWMR_GATEWAY)"},
    {0, "bitrate", "BPS", "the buses' bit rate, for the babbler (default the DBC's, 1000000)"},
    {0, "check", NULL, "only check the SPEC, print what it does, exit 0 (or 2)"},
    {'q', "quiet", NULL, "no summary at the end"},
    {'h', "help", NULL, "this text"},
};

static const char *const examples[] = {
    "--fw-channel vcan0 --plant-channel vcan1 --inject loss=0.2,dup=0.01,seed=3",
    "--fw-channel vcan0 --plant-channel vcan1 --inject busoff=fw@2+1 --log gateway.lcmlog",
    "--check --inject flip=0.05,replay=0.05,dir=fw,seed=7",
};

static const cli_usage_t usage = {
    .prog = "owmr-gateway",
    .synopsis = "--fw-channel IFACE --plant-channel IFACE --inject SPEC [options]",
    .summary = "Forwards the owmr protocol's frames between two CAN buses, injecting the\n"
               "faults SPEC names, seeded, and counts what it did.",
    .opts = options,
    .n_opts = sizeof options / sizeof options[0],
    .notes = "Exit status: 0 after SIGINT/SIGTERM, 1 on a bus or log error, 2 on a bad\n"
             "command line or SPEC. Bus-off (busoff=) needs the right to set interfaces\n"
             "down (CAP_NET_ADMIN), as inside `owmr vcan`.",
    .examples = examples,
    .n_examples = sizeof examples / sizeof examples[0],
};

/* The identifiers forwarded: every message of the DBC, for robot 1. */
static const uint16_t forwarded_ids[] = {
    OWMR_NMT_FRAME_ID,
    OWMR_SYNC_FRAME_ID,
    OWMR_EMCY_FW_FRAME_ID,
    OWMR_MODE_CMD_FRAME_ID,
    OWMR_CONFIG_CMD_FRAME_ID,
    OWMR_POSE_SP_POS_FRAME_ID,
    OWMR_POSE_SP_HEAD_FRAME_ID,
    OWMR_VEL_FF_FRAME_ID,
    OWMR_CMD_ACK_FRAME_ID,
    OWMR_WHEEL_CMD1_FRAME_ID,
    OWMR_WHEEL_CMD2_FRAME_ID,
    OWMR_WHEEL_CMD3_FRAME_ID,
    OWMR_WHEEL_CMD4_FRAME_ID,
    OWMR_WHEEL_FB1_FRAME_ID,
    OWMR_WHEEL_FB2_FRAME_ID,
    OWMR_WHEEL_FB3_FRAME_ID,
    OWMR_WHEEL_FB4_FRAME_ID,
    OWMR_POSE_FB_POS_FRAME_ID,
    OWMR_POSE_FB_HEAD_FRAME_ID,
    OWMR_FW_STATUS_FRAME_ID,
    OWMR_FW_DIAG_FRAME_ID,
    OWMR_TELEM_ERR_FRAME_ID,
    OWMR_TELEM_V_FRAME_ID,
    OWMR_TELEM_W_FRAME_ID,
    OWMR_ROBOT_SHARE_POSE_FRAME_ID,
    OWMR_ROBOT_SHARE_VEL_FRAME_ID,
    OWMR_ROBOT_SHARE_GOAL_FRAME_ID,
    OWMR_HB_FW_FRAME_ID,
    OWMR_HB_CMD_FRAME_ID,
    OWMR_HB_PLANT_FRAME_ID,
};
_Static_assert(OWMR_SYNC_FRAME_ID == GW_SYNC_ID, "the core's SYNC is the DBC's");

typedef struct {
    gw_t gw;
    sock_t sock[GW_DIRS]; /* indexed by the side: GW_TO_FW is the firmware's bus */
    const char *ifname[GW_DIRS];
    lcm_eventlog_t *log;
    const char *log_path;
    const char *spec_text;
    bool off[GW_DIRS];
    bool babbling;
    uint64_t last_record_us;
} run_t;

static int make_timer(long period_ns)
{
    int fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (fd < 0) {
        return -1;
    }
    struct itimerspec it;
    memset(&it, 0, sizeof it);
    it.it_interval.tv_nsec = period_ns;
    it.it_value = it.it_interval;
    if (timerfd_settime(fd, 0, &it, NULL) < 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* `ip link set IFACE up|down`. Returns 0 or -errno. */
static int set_link(const char *ifname, bool up)
{
    int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        return -errno;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    int rc = ioctl(fd, SIOCGIFFLAGS, &ifr);
    if (rc == 0) {
        ifr.ifr_flags = (short)(up ? (ifr.ifr_flags | IFF_UP) : (ifr.ifr_flags & ~IFF_UP));
        rc = ioctl(fd, SIOCSIFFLAGS, &ifr);
    }
    const int e = errno;
    close(fd);
    return rc == 0 ? 0 : -e;
}

static int write_record(run_t *r, bool final)
{
    if (r->log == NULL) {
        return 0;
    }
    const gw_t *g = &r->gw;
    char *kinds[GW_KINDS];
    int64_t to_fw[GW_KINDS], to_plant[GW_KINDS];
    for (int k = 0; k < GW_KINDS; k++) {
        kinds[k] = (char *)gw_kind_name((gw_kind_t)k);
        to_fw[k] = g->count[GW_TO_FW][k];
        to_plant[k] = g->count[GW_TO_PLANT][k];
    }
    const int64_t t = g->started ? (int64_t)(g->now_us - g->t0_us) : 0;
    owmr_gateway_stats_t m = {
        .t_us = t,
        .spec = (char *)r->spec_text,
        .seed = (int64_t)g->spec.seed,
        .syncs = (int32_t)g->syncs,
        .fw_off = r->off[GW_TO_FW],
        .plant_off = r->off[GW_TO_PLANT],
        .babbling = r->babbling,
        .final = final,
        .n_kinds = GW_KINDS,
        .kinds = kinds,
        .to_fw = to_fw,
        .to_plant = to_plant,
    };
    const int len = owmr_gateway_stats_t_encoded_size(&m);
    uint8_t buf[2048];
    if (len < 0 || (size_t)len > sizeof buf || owmr_gateway_stats_t_encode(buf, 0, len, &m) < 0) {
        fprintf(stderr, "owmr-gateway: error: a record does not encode\n");
        return -1;
    }
    lcm_eventlog_event_t ev = {
        .timestamp = t,
        .channellen = (int32_t)strlen(LOG_CHANNEL),
        .datalen = len,
        .channel = (char *)LOG_CHANNEL,
        .data = buf,
    };
    if (lcm_eventlog_write_event(r->log, &ev) != 0) {
        fprintf(stderr, "owmr-gateway: error: writing the LCM log '%s' failed\n", r->log_path);
        return -1;
    }
    r->last_record_us = g->now_us;
    return 0;
}

/* Sends the core's outbox. A frame to a bus that is down is lost with it. */
static void flush(run_t *r)
{
    gw_frame_t f;
    gw_dir_t to;
    while (gw_tx_pop(&r->gw, &f, &to)) {
        (void)sock_send(&r->sock[to], f.id, f.data, f.dlc); /* drops are counted in tx_drops */
    }
}

/* Bus-off and babbler edges: interfaces down or up, and a record of the moment. */
static int follow_windows(run_t *r)
{
    bool edge = false;
    for (int s = 0; s < GW_DIRS; s++) {
        const bool off = gw_side_off(&r->gw, (gw_dir_t)s);
        if (off != r->off[s]) {
            const int rc = set_link(r->ifname[s], !off);
            if (rc < 0) {
                fprintf(stderr, "owmr-gateway: error: ip link set %s %s: %s\n", r->ifname[s],
                        off ? "down" : "up", strerror(-rc));
                return -1;
            }
            r->off[s] = off;
            edge = true;
        }
    }
    const bool b = gw_babbling(&r->gw, (gw_dir_t)r->gw.spec.babble.side);
    edge = edge || b != r->babbling;
    r->babbling = b;
    if (edge || r->gw.now_us - r->last_record_us >= RECORD_EVERY_US) {
        return write_record(r, false);
    }
    return 0;
}

/* Reads what waits on side s's socket and passes it through the core. */
static int receive(run_t *r, int s)
{
    const gw_dir_t to = s == GW_TO_FW ? GW_TO_PLANT : GW_TO_FW;
    for (int b = 0; b < MAX_RX_BATCH; b++) {
        sock_frame_t f;
        const int rc = sock_recv(&r->sock[s], &f, 0);
        if (rc == 0) {
            return 0;
        }
        if (rc == -ENETDOWN) {
            continue; /* our own bus-off: the socket reports it once */
        }
        if (rc < 0) {
            fprintf(stderr, "owmr-gateway: error: read from CAN interface '%s': %s\n", r->ifname[s],
                    strerror(-rc));
            return -1;
        }
        if (f.is_error) {
            continue;
        }
        gw_frame_t in = {.id = f.id, .dlc = f.dlc};
        memcpy(in.data, f.data, sizeof in.data);
        gw_rx(&r->gw, to, &in, mono_us());
        flush(r);
    }
    return 0;
}

static void print_spec(FILE *out, const gw_spec_t *s, uint32_t bitrate)
{
    const struct {
        const char *name;
        uint32_t ppm;
    } probs[] = {{"loss", s->loss_ppm},   {"dup", s->dup_ppm},   {"reorder", s->reorder_ppm},
                 {"delay", s->delay_ppm}, {"flip", s->flip_ppm}, {"replay", s->replay_ppm}};
    fprintf(out, "owmr-gateway: seed %llu;", (unsigned long long)s->seed);
    int n = 0;
    for (size_t i = 0; i < sizeof probs / sizeof probs[0]; i++) {
        if (probs[i].ppm > 0) {
            fprintf(out, " %s %.6g", probs[i].name, probs[i].ppm / 1e6);
            if (i == 3) { /* delay= has its SYNCs */
                fprintf(out, " for %u SYNCs", s->delay_syncs);
            }
            n++;
        }
    }
    if (n > 0) {
        fprintf(out, " of the frames %s",
                s->dirs == 3 ? "both ways" : (s->dirs == 1 ? "to fw" : "to plant"));
        for (size_t i = 0; i < s->n_ids; i++) {
            fprintf(out, "%s0x%03X", i == 0 ? " with ids " : "/", s->ids[i]);
        }
        fprintf(out, ";");
    }
    if (s->flood > 0) {
        fprintf(out, " %u extra SYNCs per SYNC;", s->flood);
        n++;
    }
    const gw_window_t *w[2] = {&s->busoff, &s->babble};
    const char *what[2] = {"bus-off", "babbler"};
    for (int i = 0; i < 2; i++) {
        if (w[i]->len_ms > 0) {
            fprintf(out, " %s on the %s bus from %.3f s for %.3f s after the first SYNC", what[i],
                    w[i]->side == GW_TO_FW ? "fw" : "plant", w[i]->start_ms / 1e3,
                    w[i]->len_ms / 1e3);
            if (i == 1) {
                fprintf(out, " (id 0x%03X, %u frames/s at %u bit/s)", GW_BABBLE_ID,
                        bitrate / GW_BABBLE_BITS, bitrate);
            }
            fprintf(out, ";");
            n++;
        }
    }
    fprintf(out, "%s\n", n == 0 ? " no fault, every frame forwarded" : "");
}

static void print_counts(const gw_t *g)
{
    for (int d = 0; d < GW_DIRS; d++) {
        fprintf(stderr, "owmr-gateway: %s:", gw_dir_name((gw_dir_t)d));
        for (int k = 0; k < GW_KINDS; k++) {
            fprintf(stderr, " %s %u", gw_kind_name((gw_kind_t)k), g->count[d][k]);
        }
        fprintf(stderr, "\n");
    }
}

static int run(run_t *r)
{
    int ep = epoll_create1(EPOLL_CLOEXEC);
    int tick = make_timer(r->gw.spec.babble.len_ms > 0 ? BABBLE_TICK_NS : TICK_NS);
    if (ep < 0 || tick < 0) {
        perror("owmr-gateway: epoll/timerfd");
        return 1;
    }
    struct epoll_event ev = {.events = EPOLLIN};
    for (int s = 0; s < GW_DIRS; s++) {
        ev.data.fd = r->sock[s].fd;
        epoll_ctl(ep, EPOLL_CTL_ADD, r->sock[s].fd, &ev);
    }
    ev.data.fd = tick;
    epoll_ctl(ep, EPOLL_CTL_ADD, tick, &ev);
    int status = 0;
    while (sig_running && status == 0) {
        struct epoll_event events[3];
        const int n = epoll_wait(ep, events, 3, -1);
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            perror("owmr-gateway: epoll_wait");
            status = 1;
            break;
        }
        for (int i = 0; i < n && status == 0; i++) {
            const int fd = events[i].data.fd;
            if (fd == tick) {
                uint64_t expired;
                (void)!read(tick, &expired, sizeof expired);
                gw_tick(&r->gw, mono_us());
                flush(r);
                status = follow_windows(r) < 0 ? 1 : 0;
            } else {
                status = receive(r, fd == r->sock[GW_TO_FW].fd ? GW_TO_FW : GW_TO_PLANT) < 0;
            }
        }
    }
    close(tick);
    close(ep);
    return status;
}

int main(int argc, char **argv)
{
    static run_t r;
    const char *spec_text = NULL;
    bool check = false, quiet = false;
    int64_t bitrate = OWMR_BITRATE;
    enum { OPT_FW = 256, OPT_PLANT, OPT_LOG, OPT_BITRATE, OPT_CHECK };
    static const struct option opts[] = {
        {"fw-channel", required_argument, NULL, OPT_FW},
        {"plant-channel", required_argument, NULL, OPT_PLANT},
        {"inject", required_argument, NULL, 'i'},
        {"log", required_argument, NULL, OPT_LOG},
        {"bitrate", required_argument, NULL, OPT_BITRATE},
        {"check", no_argument, NULL, OPT_CHECK},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    opterr = 0;
    for (;;) {
        const int opt = getopt_long(argc, argv, ":i:qh", opts, NULL);
        if (opt == -1) {
            break;
        }
        switch (opt) {
        case OPT_FW:
        case OPT_PLANT: {
            const int s = opt == OPT_FW ? GW_TO_FW : GW_TO_PLANT;
            if (*optarg == '\0' || strlen(optarg) >= SOCK_IFNAME_LEN) {
                return cli_usage_error(&usage, "--%s needs an interface name of 1..15 characters",
                                       opts[s].name);
            }
            r.ifname[s] = optarg;
            break;
        }
        case 'i':
            spec_text = optarg;
            break;
        case OPT_LOG:
            r.log_path = optarg;
            break;
        case OPT_BITRATE:
            if (cli_parse_i64(optarg, 10000, 1000000, &bitrate) != 0) {
                return cli_usage_error(&usage, "--bitrate must be 10000..1000000 (got '%s')",
                                       optarg);
            }
            break;
        case OPT_CHECK:
            check = true;
            break;
        case 'q':
            quiet = true;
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
    if (spec_text == NULL) {
        return cli_usage_error(&usage, "--inject SPEC is required");
    }
    gw_spec_t spec;
    char msg[GW_MSG_LEN];
    if (gw_spec_parse(&spec, spec_text, msg, sizeof msg) != 0) {
        fprintf(stderr, "owmr-gateway: error: --inject: %s\n", msg);
        return CLI_EXIT_USAGE;
    }
    if (check) {
        print_spec(stdout, &spec, (uint32_t)bitrate);
        return 0;
    }
    if (r.ifname[GW_TO_FW] == NULL || r.ifname[GW_TO_PLANT] == NULL) {
        return cli_usage_error(&usage, "--fw-channel and --plant-channel are required");
    }
    if (strcmp(r.ifname[GW_TO_FW], r.ifname[GW_TO_PLANT]) == 0) {
        return cli_usage_error(&usage, "--fw-channel and --plant-channel must differ (both '%s')",
                               r.ifname[GW_TO_FW]);
    }
    r.spec_text = spec_text;
    gw_init(&r.gw, &spec, (uint32_t)bitrate);
    for (int s = 0; s < GW_DIRS; s++) {
        char smsg[SOCK_MSG_LEN];
        const int rc = sock_open(&r.sock[s], r.ifname[s], forwarded_ids,
                                 sizeof forwarded_ids / sizeof forwarded_ids[0], smsg, sizeof smsg);
        if (rc < 0) {
            fprintf(stderr, "owmr-gateway: error: %s\n", smsg);
            return 1;
        }
        (void)sock_set_rcvbuf(&r.sock[s], 1 << 20);
    }
    if (r.log_path != NULL && (r.log = lcm_eventlog_create(r.log_path, "w")) == NULL) {
        fprintf(stderr, "owmr-gateway: error: cannot write the log '%s': %s\n", r.log_path,
                strerror(errno));
        return 1;
    }
    (void)sig_install();
    if (!quiet) {
        fprintf(stderr, "owmr-gateway: %s (fw) <-> %s (plant), SPEC %s\n", r.ifname[GW_TO_FW],
                r.ifname[GW_TO_PLANT], spec_text);
        print_spec(stderr, &spec, (uint32_t)bitrate);
    }
    int status = run(&r);
    for (int s = 0; s < GW_DIRS; s++) {
        if (r.off[s]) {
            (void)set_link(r.ifname[s], true); /* a run ended inside the window: back up */
        }
    }
    if (write_record(&r, true) < 0) {
        status = 1;
    }
    if (r.log != NULL) {
        lcm_eventlog_destroy(r.log);
    }
    if (!quiet) {
        print_counts(&r.gw);
    }
    for (int s = 0; s < GW_DIRS; s++) {
        sock_close(&r.sock[s]);
    }
    return status;
}
