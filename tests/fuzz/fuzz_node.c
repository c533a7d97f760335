/* libFuzzer harness: the CAN node (firmware/node/node.h) over sequences of
 * frames with time steps, a lockstep node and a real-time node fed the same
 * input, with the node's documented invariants checked after every record.
 *
 * Input: one options byte (bit 0 autostart, bit 1 PID instead of BLS), then
 * records of 11 bytes:
 *
 *   dt     milliseconds the clock advances before the record (0..249), or
 *          1..6 s for 250..255, so silences and timeouts are reachable;
 *   sel    bits 0..3: the receive identifier (0 Sync, 1.. the node's slots in
 *          node_rx_ids() order), 14 any identifier (from dlc's high nibble
 *          and data[0]), 15 a CAN error report (flags = data[0]);
 *          bit 4: protect the frame as its genuine sender would (the slot's
 *          Data ID, DLC and next counter; Sync: the next counter 1..240);
 *          bit 5: the real-time node's control period expires (node_tick);
 *          bit 6: the port reports an overrun; bit 7: a dropped frame;
 *   dlc    low nibble: the DLC, 0..15 (a protected frame uses the slot's);
 *   data   8 bytes.
 *
 * After every record, node_poll() runs and the outbox is drained. Invariants
 * (docs/firmware-node.md): the state is one of PRE-OPERATIONAL, OPERATIONAL,
 * STOPPED, FAULT, E-STOP; every wheel command |w| <= the current wheel_max
 * (a ConfigCmd is refused while the wheels turn, so a lowered limit never
 * finds the ramp to zero above it); wheels 0 in FAULT and E-STOP; the controller run by a step only
 * in OPERATIONAL; the outbox within NODE_OUTBOX_LEN and every frame sent a classic frame (11-bit
 * identifier, DLC <= 8); and the safety paths' transitions: a setpoint latched only in OPERATIONAL
 * and never kept across a state change, FAULT and E-STOP left only by a ModeCmd reset to
 * PRE-OPERATIONAL, bus-off and error passive latching FAULT, a ConfigCmd applied only in
 * PRE-OPERATIONAL or STOPPED with the wheels at rest. A violation aborts, which libFuzzer reports
 * as a crash with its input. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "e2e.h"
#include "fw_err.h"
#include "node.h"

#define REC_LEN 11u
#define RX_IDS_MAX (NODE_RX_COUNT + 1u)

typedef struct {
    node_t node;
    const char *name;
    uint16_t ids[RX_IDS_MAX];
    uint8_t n_ids;
    e2e_tx_t sender[NODE_RX_COUNT]; /* the genuine sender of each receive slot */
    uint8_t sync_counter;
} rig_t;

static void violated(const rig_t *r, const char *what, long value)
{
    fprintf(stderr, "invariant violated (%s node): %s (%ld), state %s\n", r->name, what, value,
            node_state_name(r->node.state));
    abort();
}

static void check_invariants(rig_t *r, uint32_t steps_before)
{
    const node_t *n = &r->node;
    switch (n->state) {
    case NODE_PRE_OPERATIONAL:
    case NODE_OPERATIONAL:
    case NODE_STOPPED:
    case NODE_FAULT:
    case NODE_ESTOP:
        break;
    default:
        violated(r, "illegal node state", (long)n->state);
    }
    const fx_t max = n->cfg.motion.wheel_max;
    for (int i = 0; i < (int)KIN_NUM_WHEELS; i++) {
        if (n->wheels[i] > max || n->wheels[i] < -max) {
            violated(r, "wheel command beyond wheel_max", (long)n->wheels[i]);
        }
        if ((n->state == NODE_FAULT || n->state == NODE_ESTOP) && n->wheels[i] != 0) {
            violated(r, "wheel command not 0 in FAULT/E-STOP", (long)n->wheels[i]);
        }
    }
    /* driving says the controller ran in the last step: checked after a step. */
    if (n->steps != steps_before && n->driving && n->state != NODE_OPERATIONAL) {
        violated(r, "the controller ran outside OPERATIONAL", (long)n->state);
    }
    if (n->out_len > NODE_OUTBOX_LEN) {
        violated(r, "outbox overfull", (long)n->out_len);
    }
    node_frame_t f;
    while (node_tx_pop(&r->node, &f)) {
        if (f.id > 0x7FFu || f.dlc > 8u) {
            violated(r, "malformed frame sent", (long)f.id << 8 | f.dlc);
        }
    }
}

static bool latched(node_state_t s)
{
    return s == NODE_FAULT || s == NODE_ESTOP;
}

/* The transitions docs/firmware-node.md allows ("Safety paths", "Bus faults"),
 * from the state before a record: `rx_id` the identifier it delivered (-1:
 * none), `canerr` the CAN error flags it reported (0: none). */
static void check_transition(rig_t *r, node_state_t was, const motion_params_t *was_motion,
                             bool was_turning, int rx_id, uint8_t canerr)
{
    const node_t *n = &r->node;
    if (n->sp_valid && n->state != NODE_OPERATIONAL) {
        violated(r, "a setpoint latched outside OPERATIONAL", (long)n->state);
    }
    if (n->sp_valid && n->state != was) {
        violated(r, "a setpoint kept across a state change", (long)was);
    }
    if (latched(was) && !latched(n->state) &&
        (rx_id != (int)n->rx_id[NODE_RX_MODE] || n->state != NODE_PRE_OPERATIONAL)) {
        violated(r, "FAULT/E-STOP left other than by a ModeCmd reset to PRE-OPERATIONAL",
                 (long)was);
    }
    if ((canerr & (NODE_CANERR_BUSOFF | NODE_CANERR_PASSIVE)) != 0u && !latched(n->state)) {
        violated(r, "bus-off or error passive did not latch FAULT", (long)canerr);
    }
    if (rx_id == (int)n->rx_id[NODE_RX_CONFIG] && was != NODE_PRE_OPERATIONAL &&
        was != NODE_STOPPED && memcmp(&n->cfg.motion, was_motion, sizeof *was_motion) != 0) {
        violated(r, "ConfigCmd applied outside PRE-OPERATIONAL/STOPPED", (long)was);
    }
    if (rx_id == (int)n->rx_id[NODE_RX_CONFIG] && was_turning &&
        memcmp(&n->cfg.motion, was_motion, sizeof *was_motion) != 0) {
        violated(r, "ConfigCmd applied while the wheels turn", (long)was);
    }
}

static void rig_init(rig_t *r, const char *name, bool lockstep, uint8_t options)
{
    memset(r, 0, sizeof *r);
    r->name = name;
    node_config_t c;
    node_default_config(&c);
    c.lockstep = lockstep;
    c.autostart = (options & 1u) != 0u;
    c.motion.ctrl = (options & 2u) != 0u ? MOTION_CTRL_PID : MOTION_CTRL_BLS;
    if (node_init(&r->node, &c, 0u) != FW_OK) {
        fprintf(stderr, "node_init refused the default configuration\n");
        abort();
    }
    r->n_ids = node_rx_ids(&r->node, r->ids, (uint8_t)RX_IDS_MAX);
    for (int i = 0; i < (int)NODE_RX_COUNT; i++) {
        (void)e2e_tx_init(&r->sender[i], r->node.rx[i].cfg.data_id, r->node.rx[i].cfg.dlc);
    }
    check_invariants(r, r->node.steps);
}

/* Wheels commanded, or a controlled stop under way. */
static bool turning(const node_t *n)
{
    bool any = n->stopping;
    for (int i = 0; i < (int)KIN_NUM_WHEELS; i++) {
        any = any || n->wheels[i] != 0;
    }
    return any;
}

static void rig_record(rig_t *r, const uint8_t *rec, uint32_t now)
{
    const uint32_t steps_before = r->node.steps;
    const node_state_t was = r->node.state;
    const motion_params_t was_motion = r->node.cfg.motion;
    const bool was_turning = turning(&r->node);
    int rx_id = -1;
    uint8_t canerr = 0u;
    const uint8_t sel = rec[1], which = sel & 0x0Fu;
    uint8_t dlc = rec[2] & 0x0Fu, data[8];
    memcpy(data, rec + 3, sizeof data);
    if (which == 15u) {
        canerr = data[0];
        node_can_error(&r->node, canerr, now);
    } else {
        uint16_t id;
        if (which == 14u) {
            id = (uint16_t)(((rec[2] >> 4) & 0x7u) << 8 | data[0]);
        } else {
            id = r->ids[which % r->n_ids];
        }
        const int slot =
            (which == 14u || which % r->n_ids == 0u) ? -1 : (int)(which % r->n_ids) - 1;
        if ((sel & 0x10u) != 0u) {
            if (id == OWMR_SYNC_ID) {
                r->sync_counter = (uint8_t)(r->sync_counter % 240u + 1u);
                data[0] = r->sync_counter;
                dlc = OWMR_SYNC_DLC;
            } else if (slot >= 0) {
                dlc = r->sender[slot].dlc;
                (void)e2e_tx_protect(&r->sender[slot], data);
            }
        }
        rx_id = id;
        node_rx(&r->node, id, dlc, data, now);
    }
    if ((sel & 0x20u) != 0u && !r->node.cfg.lockstep) {
        (void)node_tick(&r->node, now);
    }
    if ((sel & 0x40u) != 0u) {
        node_overrun(&r->node, (uint32_t)data[1] + 1u);
    }
    if ((sel & 0x80u) != 0u) {
        node_tx_dropped(&r->node, (uint32_t)data[2] + 1u);
    }
    node_poll(&r->node, now);
    check_invariants(r, steps_before);
    check_transition(r, was, &was_motion, was_turning, rx_id, canerr);
}

int LLVMFuzzerTestOneInput(const uint8_t *in, size_t size)
{
    static rig_t rigs[2];
    if (size < 1u) {
        return 0;
    }
    rig_init(&rigs[0], "lockstep", true, in[0]);
    rig_init(&rigs[1], "realtime", false, in[0]);
    uint32_t now = 0u;
    for (size_t off = 1u; off + REC_LEN <= size; off += REC_LEN) {
        const uint8_t *rec = in + off;
        now += rec[0] < 250u ? rec[0] : (uint32_t)(rec[0] - 249u) * 1000u;
        rig_record(&rigs[0], rec, now);
        rig_record(&rigs[1], rec, now);
    }
    return 0;
}
