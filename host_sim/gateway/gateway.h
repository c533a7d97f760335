/*
 * The fault-injecting gateway's core: what happens to each frame that crosses
 * from one CAN bus to the other (docs/faults.md). No transport, no clock, no
 * heap: frames go in through gw_rx with the direction they travel and the
 * time, time through gw_tick, and the frames to send come out of an outbox
 * through gw_tx_pop, in the shape of firmware/node. Every decision is drawn
 * from a generator seeded by the SPEC, so one SPEC and one sequence of inputs
 * give one sequence of outputs.
 *
 * The two sides are the firmware's bus and the plant's bus (where the plant
 * and the commander sit). A direction is named by the side it goes to.
 */
#ifndef OWMR_GATEWAY_H
#define OWMR_GATEWAY_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define GW_PPM 1000000u        /* probabilities are parts per million */
#define GW_MAX_HELD 128        /* frames held for a delay, both directions together */
#define GW_MAX_DELAY_SYNCS 100 /* the longest delay, in SYNCs */
#define GW_MAX_FLOOD 64        /* extra SYNCs per SYNC */
#define GW_REPLAY_DEPTH 32     /* genuine frames recorded per direction for replay */
#define GW_MAX_SECONDS 86400u  /* the latest start and the longest length of a window, s */
#define GW_MAX_IDS 16          /* identifiers ids= may list */
#define GW_OUTBOX (GW_MAX_HELD + GW_MAX_FLOOD + 8)
#define GW_SPEC_LEN 256     /* the longest SPEC, characters */
#define GW_MSG_LEN 160      /* a buffer that holds any gw_spec_parse message */
#define GW_SYNC_ID 0x080u   /* the SYNC's identifier (the DBC's Sync) */
#define GW_BABBLE_ID 0x001u /* the babbling node's identifier (docs/faults.md) */
#define GW_BABBLE_DLC 8u
#define GW_BABBLE_BYTE 0x55u /* its payload bytes: alternating bits, no stuff bits */
#define GW_BABBLE_BITS 111u  /* its length on the wire: 47 + 8 x 8 bits */

typedef enum {
    GW_TO_FW = 0,    /* from the plant's bus to the firmware's */
    GW_TO_PLANT = 1, /* from the firmware's bus to the plant's */
    GW_DIRS = 2
} gw_dir_t;

/* What the gateway counts, per direction (the direction of the frame sent or lost). */
typedef enum {
    GW_FORWARDED = 0, /* genuine frames sent on (a flipped one too) */
    GW_LOST,          /* dropped by loss= */
    GW_DUPLICATED,    /* second copies sent by dup= */
    GW_REORDERED,     /* held back behind the next frame by reorder= */
    GW_DELAYED,       /* held for SYNCs by delay= */
    GW_FLIPPED,       /* sent with one payload bit inverted by flip= */
    GW_REPLAYED,      /* earlier frames sent again by replay= */
    GW_FLOODED,       /* extra SYNCs sent by syncflood= */
    GW_BABBLED,       /* frames of the babbling node (babble=) */
    GW_STARVED,       /* frames lost to the babbler, which wins every arbitration */
    GW_BUSOFF,        /* frames lost because one side was off the bus (busoff=) */
    GW_KINDS
} gw_kind_t;

/* A time window, from the gateway's first SYNC: [start_ms, start_ms + len_ms). */
typedef struct {
    uint8_t side;      /* gw_dir_t of the bus it acts on */
    uint32_t start_ms; /* ms after the first SYNC */
    uint32_t len_ms;   /* 0: no window */
} gw_window_t;

typedef struct {
    uint32_t loss_ppm;        /* each frame dropped with this probability */
    uint32_t dup_ppm;         /* each frame sent twice */
    uint32_t reorder_ppm;     /* each frame sent after the next one of its direction */
    uint32_t delay_ppm;       /* each frame held for delay_syncs SYNCs */
    uint32_t delay_syncs;     /* 1..GW_MAX_DELAY_SYNCS */
    uint32_t flip_ppm;        /* one payload bit of each frame but SYNC inverted */
    uint32_t replay_ppm;      /* after each frame, an earlier one (not a SYNC) sent again */
    uint32_t flood;           /* extra copies of every SYNC, 0..GW_MAX_FLOOD */
    uint8_t dirs;             /* directions the per-frame faults act on: bit (1 << gw_dir_t) */
    uint16_t ids[GW_MAX_IDS]; /* identifiers the per-frame faults act on (ids=) */
    uint8_t n_ids;            /* 0: every identifier */
    gw_window_t busoff;       /* one side off the bus */
    gw_window_t babble;       /* a babbling node on one side */
    uint64_t seed;            /* the generator's seed */
} gw_spec_t;

/* A standard data frame. */
typedef struct {
    uint16_t id;     /* 11-bit identifier */
    uint8_t dlc;     /* 0..8 */
    uint8_t data[8]; /* payload; bytes from dlc on are 0 */
} gw_frame_t;

typedef struct {
    gw_frame_t f;
    uint8_t dir;
    uint32_t release; /* sent once this many SYNCs have come */
} gw_held_t;

typedef struct {
    gw_spec_t spec;
    uint64_t rng;                /* generator state (splitmix64) */
    uint32_t bitrate;            /* bit/s of the buses, for the babbler's rate */
    bool started;                /* a SYNC has come: the windows' clock runs */
    uint64_t t0_us;              /* when the first SYNC came */
    uint64_t now_us;             /* the latest time given */
    uint32_t syncs;              /* SYNCs that came, either direction */
    uint64_t babble_sent;        /* frames of the babbler so far */
    gw_held_t held[GW_MAX_HELD]; /* delayed frames, in arrival order */
    size_t n_held;
    gw_frame_t slot[GW_DIRS]; /* a frame held back by reorder= */
    bool slot_full[GW_DIRS];
    gw_frame_t recorded[GW_DIRS][GW_REPLAY_DEPTH]; /* the latest genuine frames the faults act
                                                     on (dir=, ids=), a ring */
    size_t n_recorded[GW_DIRS];
    size_t rec_next[GW_DIRS];
    gw_frame_t out[GW_OUTBOX]; /* frames to send, in order */
    uint8_t out_dir[GW_OUTBOX];
    size_t out_head, out_len;
    uint32_t count[GW_DIRS][GW_KINDS];
} gw_t;

/*
 * Parses a SPEC (docs/faults.md), e.g. "loss=0.2,dup=0.01,seed=3", into *s.
 * Returns 0, or -EINVAL with a sentence naming the bad part in msg
 * (GW_MSG_LEN bytes are enough); *s is then unspecified.
 */
int gw_spec_parse(gw_spec_t *s, const char *text, char *msg, size_t msg_len);

/* Starts the gateway with a parsed SPEC and the buses' bit rate (bit/s, > 0). */
void gw_init(gw_t *g, const gw_spec_t *s, uint32_t bitrate);

/* A frame that came from the bus opposite to `to`, at now_us (a monotonic clock). */
void gw_rx(gw_t *g, gw_dir_t to, const gw_frame_t *f, uint64_t now_us);

/* Time passing: the babbler's frames due by now_us go to the outbox. */
void gw_tick(gw_t *g, uint64_t now_us);

/* Takes the next frame to send and the direction it goes; false when none waits. */
bool gw_tx_pop(gw_t *g, gw_frame_t *f, gw_dir_t *to);

/* Whether the bus of `side` is off (busoff=) at the latest time given. */
bool gw_side_off(const gw_t *g, gw_dir_t side);

/* Whether the babbler talks on the bus of `side` at the latest time given. */
bool gw_babbling(const gw_t *g, gw_dir_t side);

/* The babbler's frames per second at the gateway's bit rate: bitrate / GW_BABBLE_BITS. */
uint32_t gw_babble_rate(const gw_t *g);

/* The name of a count ("lost", ...) and of a direction ("to_fw", "to_plant"). */
const char *gw_kind_name(gw_kind_t k);
const char *gw_dir_name(gw_dir_t d);

#endif /* OWMR_GATEWAY_H */
