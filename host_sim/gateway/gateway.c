/* The fault-injecting gateway's core (gateway.h, docs/faults.md). */
#include "gateway.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const char *const kind_names[GW_KINDS] = {
    "forwarded", "lost",    "duplicated", "reordered", "delayed", "flipped",
    "replayed",  "flooded", "babbled",    "starved",   "busoff",
};

static const char *const dir_names[GW_DIRS] = {"to_fw", "to_plant"};

const char *gw_kind_name(gw_kind_t k)
{
    return (unsigned)k < GW_KINDS ? kind_names[k] : "?";
}

const char *gw_dir_name(gw_dir_t d)
{
    return (unsigned)d < GW_DIRS ? dir_names[d] : "?";
}

/* ---- SPEC ------------------------------------------------------------------- */

static int fail(char *msg, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

static int fail(char *msg, size_t len, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
    return -EINVAL;
}

/* A decimal number with at most `digits` fraction digits, scaled by 10^digits,
 * in [0, max]: "0.25" with digits 6 is 250000. The whole of [s, end) or -1. */
static int64_t parse_fixed(const char *s, const char *end, unsigned digits, int64_t max)
{
    int64_t v = 0;
    unsigned frac = 0;
    bool point = false, any = false;
    for (const char *c = s; c < end; c++) {
        if (*c == '.' && !point) {
            point = true;
            continue;
        }
        if (*c < '0' || *c > '9' || (point && frac == digits)) {
            return -1;
        }
        v = v * 10 + (*c - '0');
        frac += point ? 1u : 0u;
        any = true;
        if (v > max * 10) { /* stops before overflow; the exact check is below */
            return -1;
        }
    }
    if (!any || (point && frac == 0)) {
        return -1;
    }
    for (; frac < digits; frac++) {
        v *= 10;
    }
    return v <= max ? v : -1;
}

static int64_t parse_uint(const char *s, const char *end, int64_t max)
{
    int64_t v = 0;
    if (s == end) {
        return -1;
    }
    for (const char *c = s; c < end; c++) {
        if (*c < '0' || *c > '9') {
            return -1;
        }
        v = v * 10 + (*c - '0');
        if (v > max) {
            return -1;
        }
    }
    return v;
}

static int parse_side(const char *s, const char *end, uint8_t *side)
{
    const size_t n = (size_t)(end - s);
    if (n == 2 && memcmp(s, "fw", 2) == 0) {
        *side = GW_TO_FW;
    } else if (n == 5 && memcmp(s, "plant", 5) == 0) {
        *side = GW_TO_PLANT;
    } else {
        return -1;
    }
    return 0;
}

/* SIDE@T+D, T and D in seconds (at most 3 fraction digits), D > 0. */
static int parse_window(const char *key, const char *v, const char *end, gw_window_t *w, char *msg,
                        size_t len)
{
    const char *at = memchr(v, '@', (size_t)(end - v));
    const char *plus = at == NULL ? NULL : memchr(at, '+', (size_t)(end - at));
    int64_t start = -1, dur = -1;
    if (at != NULL && plus != NULL) {
        start = parse_fixed(at + 1, plus, 3, (int64_t)GW_MAX_SECONDS * 1000);
        dur = parse_fixed(plus + 1, end, 3, (int64_t)GW_MAX_SECONDS * 1000);
    }
    if (at == NULL || plus == NULL || parse_side(v, at, &w->side) < 0 || start < 0 || dur <= 0) {
        return fail(msg, len,
                    "%s=%.*s: expected SIDE@START+LENGTH, SIDE fw or plant, seconds "
                    "0..%u with at most 3 decimals, LENGTH > 0 (e.g. %s=fw@2+0.5)",
                    key, (int)(end - v), v, GW_MAX_SECONDS, key);
    }
    w->start_ms = (uint32_t)start;
    w->len_ms = (uint32_t)dur;
    return 0;
}

static int parse_prob(const char *key, const char *v, const char *end, uint32_t *ppm, char *msg,
                      size_t len)
{
    const int64_t p = parse_fixed(v, end, 6, GW_PPM);
    if (p < 0) {
        return fail(msg, len,
                    "%s=%.*s: expected a probability 0..1 with at most 6 decimals (e.g. %s=0.2)",
                    key, (int)(end - v), v, key);
    }
    *ppm = (uint32_t)p;
    return 0;
}

/* ID/ID/...: identifiers 0..0x7FF, decimal or 0x hexadecimal. */
static int parse_ids(gw_spec_t *s, const char *v, const char *end, char *msg, size_t len)
{
    const char *item = v;
    for (;;) {
        const char *stop = memchr(item, '/', (size_t)(end - item));
        if (stop == NULL) {
            stop = end;
        }
        int64_t id = -1;
        if (stop - item > 2 && item[0] == '0' && (item[1] == 'x' || item[1] == 'X')) {
            id = 0;
            for (const char *c = item + 2; c < stop && id >= 0; c++) {
                const int d = (*c >= '0' && *c <= '9')   ? *c - '0'
                              : (*c >= 'a' && *c <= 'f') ? *c - 'a' + 10
                              : (*c >= 'A' && *c <= 'F') ? *c - 'A' + 10
                                                         : -1;
                id = d < 0 || id * 16 + d > 0x7FF ? -1 : id * 16 + d;
            }
        } else {
            id = parse_uint(item, stop, 0x7FF);
        }
        if (id < 0 || s->n_ids == GW_MAX_IDS) {
            return fail(msg, len,
                        "ids=%.*s: expected up to %d identifiers 0..0x7FF separated by '/' "
                        "(e.g. ids=0x191/0x1a1)",
                        (int)(end - v), v, GW_MAX_IDS);
        }
        s->ids[s->n_ids++] = (uint16_t)id;
        if (stop == end) {
            return 0;
        }
        item = stop + 1;
    }
}

/* One KEY=VALUE; bit is set in *seen so that a key comes once. */
static int parse_item(gw_spec_t *s, const char *item, const char *end, uint32_t *seen, char *msg,
                      size_t len)
{
    static const char *const keys[] = {"loss",      "dup",    "reorder", "delay", "flip", "replay",
                                       "syncflood", "busoff", "babble",  "dir",   "seed", "ids"};
    const size_t n_keys = sizeof keys / sizeof keys[0];
    const char *eq = memchr(item, '=', (size_t)(end - item));
    if (eq == NULL || eq == item) {
        return fail(msg, len, "'%.*s': expected KEY=VALUE", (int)(end - item), item);
    }
    const size_t klen = (size_t)(eq - item);
    size_t k = 0;
    while (k < n_keys && !(strlen(keys[k]) == klen && memcmp(keys[k], item, klen) == 0)) {
        k++;
    }
    if (k == n_keys) {
        return fail(msg, len,
                    "unknown fault '%.*s' (known: loss, dup, reorder, delay, flip, replay, "
                    "syncflood, busoff, babble, dir, seed, ids)",
                    (int)klen, item);
    }
    if ((*seen & (1u << k)) != 0u) {
        return fail(msg, len, "'%s' given twice", keys[k]);
    }
    *seen |= 1u << k;
    const char *key = keys[k];
    const char *v = eq + 1;
    switch (k) {
    case 0:
        return parse_prob(key, v, end, &s->loss_ppm, msg, len);
    case 1:
        return parse_prob(key, v, end, &s->dup_ppm, msg, len);
    case 2:
        return parse_prob(key, v, end, &s->reorder_ppm, msg, len);
    case 3: {
        const char *colon = memchr(v, ':', (size_t)(end - v));
        const int64_t n = colon == NULL ? -1 : parse_uint(colon + 1, end, GW_MAX_DELAY_SYNCS);
        if (colon == NULL || n < 1 || parse_prob(key, v, colon, &s->delay_ppm, msg, len) < 0) {
            return fail(msg, len,
                        "delay=%.*s: expected P:N, a probability 0..1 and 1..%d SYNCs "
                        "(e.g. delay=0.1:3)",
                        (int)(end - v), v, GW_MAX_DELAY_SYNCS);
        }
        s->delay_syncs = (uint32_t)n;
        return 0;
    }
    case 4:
        return parse_prob(key, v, end, &s->flip_ppm, msg, len);
    case 5:
        return parse_prob(key, v, end, &s->replay_ppm, msg, len);
    case 6: {
        const int64_t n = parse_uint(v, end, GW_MAX_FLOOD);
        if (n < 1) {
            return fail(msg, len,
                        "syncflood=%.*s: expected 1..%d extra SYNCs per SYNC (e.g. syncflood=5)",
                        (int)(end - v), v, GW_MAX_FLOOD);
        }
        s->flood = (uint32_t)n;
        return 0;
    }
    case 7:
        return parse_window(key, v, end, &s->busoff, msg, len);
    case 8:
        return parse_window(key, v, end, &s->babble, msg, len);
    case 9: {
        uint8_t side;
        const size_t n = (size_t)(end - v);
        if (n == 4 && memcmp(v, "both", 4) == 0) {
            s->dirs = (1u << GW_TO_FW) | (1u << GW_TO_PLANT);
        } else if (parse_side(v, end, &side) == 0) {
            s->dirs = (uint8_t)(1u << side);
        } else {
            return fail(msg, len,
                        "dir=%.*s: expected fw (frames to the firmware), plant (frames to the "
                        "plant) or both",
                        (int)n, v);
        }
        return 0;
    }
    case 11:
        return parse_ids(s, v, end, msg, len);
    default: {
        uint64_t seed = 0;
        const char *c = v;
        for (; c < end && *c >= '0' && *c <= '9'; c++) {
            const uint64_t d = (uint64_t)(*c - '0');
            if (seed > (UINT64_MAX - d) / 10u) {
                break;
            }
            seed = seed * 10u + d;
        }
        if (c == v || c != end) {
            return fail(msg, len, "seed=%.*s: expected a whole number 0..%llu", (int)(end - v), v,
                        (unsigned long long)UINT64_MAX);
        }
        s->seed = seed;
        return 0;
    }
    }
}

int gw_spec_parse(gw_spec_t *s, const char *text, char *msg, size_t msg_len)
{
    memset(s, 0, sizeof *s);
    s->dirs = (1u << GW_TO_FW) | (1u << GW_TO_PLANT);
    const size_t n = strlen(text);
    if (n == 0) {
        return fail(msg, msg_len, "empty SPEC (e.g. loss=0.2,seed=3)");
    }
    if (n > GW_SPEC_LEN) {
        return fail(msg, msg_len, "SPEC is %zu characters long, at most %d", n, GW_SPEC_LEN);
    }
    uint32_t seen = 0;
    const char *item = text;
    for (;;) {
        const char *end = strchr(item, ',');
        if (end == NULL) {
            end = text + n;
        }
        if (end == item) {
            return fail(msg, msg_len, "empty item in SPEC '%s'", text);
        }
        const int rc = parse_item(s, item, end, &seen, msg, msg_len);
        if (rc < 0) {
            return rc;
        }
        if (*end == '\0') {
            break;
        }
        item = end + 1;
    }
    if (s->busoff.len_ms > 0 && s->babble.len_ms > 0 && s->busoff.side == s->babble.side) {
        return fail(msg, msg_len, "busoff= and babble= act on the same side; give them one each");
    }
    return 0;
}

/* ---- the gateway -------------------------------------------------------------- */

/* splitmix64: a full-period 64-bit generator with no state but one word. */
static uint64_t next_u64(gw_t *g)
{
    uint64_t z = (g->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A draw that is true with probability ppm / GW_PPM (always drawn, so that one
 * fault's setting does not change the draws of the others). */
static bool chance(gw_t *g, uint32_t ppm)
{
    return (uint32_t)(next_u64(g) % GW_PPM) < ppm;
}

static uint32_t below(gw_t *g, uint32_t n)
{
    return (uint32_t)(next_u64(g) % n);
}

void gw_init(gw_t *g, const gw_spec_t *s, uint32_t bitrate)
{
    memset(g, 0, sizeof *g);
    g->spec = *s;
    g->rng = s->seed;
    g->bitrate = bitrate;
}

static void push(gw_t *g, const gw_frame_t *f, gw_dir_t to, gw_kind_t kind)
{
    if (g->out_len == 0) {
        g->out_head = 0;
    }
    const size_t at = g->out_head + g->out_len;
    if (at >= GW_OUTBOX) {
        g->count[to][GW_LOST]++; /* cannot happen with GW_OUTBOX's margin; counted if it does */
        return;
    }
    g->out[at] = *f;
    g->out_dir[at] = (uint8_t)to;
    g->out_len++;
    g->count[to][kind]++;
}

bool gw_tx_pop(gw_t *g, gw_frame_t *f, gw_dir_t *to)
{
    if (g->out_len == 0) {
        return false;
    }
    *f = g->out[g->out_head];
    *to = (gw_dir_t)g->out_dir[g->out_head];
    g->out_head++;
    g->out_len--;
    return true;
}

static bool in_window(const gw_t *g, const gw_window_t *w, gw_dir_t side)
{
    if (!g->started || w->len_ms == 0 || w->side != side) {
        return false;
    }
    const uint64_t t = (g->now_us - g->t0_us) / 1000u;
    return t >= w->start_ms && t < (uint64_t)w->start_ms + w->len_ms;
}

bool gw_side_off(const gw_t *g, gw_dir_t side)
{
    return in_window(g, &g->spec.busoff, side);
}

bool gw_babbling(const gw_t *g, gw_dir_t side)
{
    return in_window(g, &g->spec.babble, side);
}

uint32_t gw_babble_rate(const gw_t *g)
{
    return g->bitrate / GW_BABBLE_BITS;
}

static void set_time(gw_t *g, uint64_t now_us)
{
    if (now_us > g->now_us) {
        g->now_us = now_us;
    }
}

void gw_tick(gw_t *g, uint64_t now_us)
{
    set_time(g, now_us);
    const gw_window_t *w = &g->spec.babble;
    if (!gw_babbling(g, (gw_dir_t)w->side)) {
        return;
    }
    /* Frames due since the window opened, at the bit rate: the bus is never idle. */
    const uint64_t since_us = g->now_us - g->t0_us - (uint64_t)w->start_ms * 1000u;
    const uint64_t due = since_us * gw_babble_rate(g) / 1000000u;
    const gw_frame_t f = {.id = GW_BABBLE_ID,
                          .dlc = GW_BABBLE_DLC,
                          .data = {GW_BABBLE_BYTE, GW_BABBLE_BYTE, GW_BABBLE_BYTE, GW_BABBLE_BYTE,
                                   GW_BABBLE_BYTE, GW_BABBLE_BYTE, GW_BABBLE_BYTE, GW_BABBLE_BYTE}};
    while (g->babble_sent < due && g->out_head + g->out_len < GW_OUTBOX) {
        push(g, &f, (gw_dir_t)w->side, GW_BABBLED);
        g->babble_sent++;
    }
    g->babble_sent = due; /* what the outbox had no room for is not sent later */
}

static void record(gw_t *g, gw_dir_t to, const gw_frame_t *f)
{
    g->recorded[to][g->rec_next[to]] = *f;
    g->rec_next[to] = (g->rec_next[to] + 1u) % GW_REPLAY_DEPTH;
    if (g->n_recorded[to] < GW_REPLAY_DEPTH) {
        g->n_recorded[to]++;
    }
}

/* Held frames whose SYNCs have come, in arrival order. */
static void release_held(gw_t *g)
{
    size_t keep = 0;
    for (size_t i = 0; i < g->n_held; i++) {
        if (g->held[i].release <= g->syncs) {
            push(g, &g->held[i].f, (gw_dir_t)g->held[i].dir, GW_FORWARDED);
        } else {
            g->held[keep++] = g->held[i];
        }
    }
    g->n_held = keep;
}

void gw_rx(gw_t *g, gw_dir_t to, const gw_frame_t *in, uint64_t now_us)
{
    const gw_spec_t *s = &g->spec;
    const gw_dir_t from = to == GW_TO_FW ? GW_TO_PLANT : GW_TO_FW;
    const bool sync = in->id == GW_SYNC_ID;
    set_time(g, now_us);
    if (sync && !g->started) {
        g->started = true;
        g->t0_us = g->now_us;
    }
    if (sync) {
        g->syncs++;
    }
    gw_frame_t f = *in;
    /* Every decision is drawn for every frame, in one order. */
    const bool lose = chance(g, s->loss_ppm);
    const bool flip = chance(g, s->flip_ppm) && f.dlc > 0 && !sync;
    const uint32_t bit = below(g, 8u * (f.dlc > 0 ? f.dlc : 1u));
    const bool delay = chance(g, s->delay_ppm);
    const bool reorder = chance(g, s->reorder_ppm);
    const bool dup = chance(g, s->dup_ppm);
    const bool replay = chance(g, s->replay_ppm);
    const uint32_t old = below(g, GW_REPLAY_DEPTH);
    bool faults = (s->dirs & (1u << to)) != 0u && s->n_ids == 0;
    for (size_t i = 0; i < s->n_ids && !faults; i++) {
        faults = s->ids[i] == f.id && (s->dirs & (1u << to)) != 0u;
    }

    if (gw_side_off(g, to) || gw_side_off(g, from)) {
        g->count[to][GW_BUSOFF]++;
    } else if (gw_babbling(g, to) || gw_babbling(g, from)) {
        g->count[to][GW_STARVED]++;
    } else if (faults && lose) {
        g->count[to][GW_LOST]++;
    } else {
        if (faults && !sync) {
            record(g, to, &f); /* replay= sends again only frames the faults act on */
        }
        if (faults && flip) {
            f.data[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
            g->count[to][GW_FLIPPED]++;
        }
        if (faults && delay && s->delay_syncs > 0 && g->n_held < GW_MAX_HELD) {
            g->held[g->n_held++] =
                (gw_held_t){.f = f, .dir = (uint8_t)to, .release = g->syncs + s->delay_syncs};
            g->count[to][GW_DELAYED]++;
        } else if (faults && reorder && !g->slot_full[to]) {
            g->slot[to] = f;
            g->slot_full[to] = true;
            g->count[to][GW_REORDERED]++;
        } else {
            push(g, &f, to, GW_FORWARDED);
            if (g->slot_full[to]) {
                g->slot_full[to] = false;
                push(g, &g->slot[to], to, GW_FORWARDED);
            }
            if (faults && dup) {
                push(g, &f, to, GW_DUPLICATED);
            }
            if (faults && replay && g->n_recorded[to] > 1) {
                /* an earlier frame: the one just recorded is left out */
                const size_t n = g->n_recorded[to] - 1u;
                const size_t back = 1u + old % n;
                const size_t i = (g->rec_next[to] + GW_REPLAY_DEPTH - 1u - back) % GW_REPLAY_DEPTH;
                push(g, &g->recorded[to][i], to, GW_REPLAYED);
            }
            for (uint32_t i = 0; sync && i < s->flood; i++) {
                push(g, &f, to, GW_FLOODED);
            }
        }
    }
    if (sync) {
        release_held(g);
    }
}
