/*
 * Host tests of the bxCAN driver against a simulated register block.
 *
 * The register block is a plain bxcan_regs_t in memory. The controller's
 * reactions that the driver waits for (INAK/SLAK following INRQ/SLEEP) are
 * modelled in sim_poll(), which the driver calls on every polling iteration.
 * Registers whose bits clear on a written 1 (TSR, RFxR) keep, in plain memory,
 * the last value written, so a test can see exactly which bits the driver
 * wrote: a read-modify-write that would clear other pending flags on the real
 * peripheral shows up as extra bits.
 *
 * Expected register values come from RM0090 (bit positions, reset values,
 * filter numbering) and hand calculation, not from the driver.
 */
#include <string.h>

#include "bxcan.h"
#include "fw_err.h"
#include "unity.h"

typedef struct {
    bxcan_regs_t regs;
    uint32_t polls;     /* Times the driver polled. */
    uint32_t ack_delay; /* Polls before MSR follows MCR. */
    uint32_t pending;   /* Polls left of the current delay. */
    bool stuck;         /* Controller never acknowledges (no clock, held in reset). */
    bool bus_idle;      /* 11 recessive bits seen: init mode can be left. */
} sim_t;

static sim_t sim;
static bxcan_t dev;

/* Reset values, RM0090 32.9. */
static void sim_reset(sim_t *s) {
    memset(s, 0, sizeof(*s));
    s->regs.MCR = 0x00010002u;
    s->regs.MSR = 0x00000C02u;
    s->regs.TSR = 0x1C000000u;
    s->regs.BTR = 0x01230000u;
    s->regs.FMR = 0x2A1C0E01u;
    s->ack_delay = 2;
    s->bus_idle = true;
}

static void sim_poll(void *ctx) {
    sim_t *s = ctx;
    s->polls++;
    if (s->stuck) {
        return;
    }
    if (s->pending > 0) {
        s->pending--;
        return;
    }
    s->pending = s->ack_delay;
    uint32_t mcr = s->regs.MCR;
    uint32_t msr = s->regs.MSR & ~(BXCAN_MSR_INAK | BXCAN_MSR_SLAK);
    if (mcr & BXCAN_MCR_INRQ) {
        msr |= BXCAN_MSR_INAK;
    } else if (mcr & BXCAN_MCR_SLEEP) {
        msr |= BXCAN_MSR_SLAK;
    } else if (!s->bus_idle) {
        msr |= s->regs.MSR & BXCAN_MSR_INAK; /* Still waiting for a recessive bus. */
    }
    s->regs.MSR = msr;
}

static bxcan_config_t config(void) {
    return (bxcan_config_t){
        .pclk_hz = 42000000u,
        .bitrate = 500000u,
        .sample_permille = 875u,
        .sjw = 1u,
        .timeout_polls = 1000u,
        .poll = sim_poll,
        .poll_ctx = &sim,
    };
}

static void start_device(void) {
    bxcan_config_t cfg = config();
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_init(&dev, &sim.regs, &cfg));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_start(&dev));
}

void setUp(void) {
    sim_reset(&sim);
    memset(&dev, 0, sizeof(dev));
}

void tearDown(void) {}

/* Fields of a BTR value, decoded here independently of the driver. */
static uint32_t btr_brp(uint32_t btr) { return (btr & 0x3FFu) + 1u; }
static uint32_t btr_ts1(uint32_t btr) { return ((btr >> 16) & 0xFu) + 1u; }
static uint32_t btr_ts2(uint32_t btr) { return ((btr >> 20) & 0x7u) + 1u; }
static uint32_t btr_sjw(uint32_t btr) { return ((btr >> 24) & 0x3u) + 1u; }

/* ---- bit timing ---- */

static void test_bit_timing_500k_at_42mhz(void) {
    uint32_t btr = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_bit_timing(42000000u, 500000u, 875u, 1u, &btr));
    /* 42 MHz / 500 kbit/s = 84 = BRP * quanta, quanta in 8..25: 12, 14 or 21.
     * 21 quanta would need TS1 = 17 for 85.7 % (TS1 <= 16), leaving 17/21 =
     * 81.0 %; 14 quanta give 12/14 = 85.7 %, 12 quanta 10/12 = 83.3 %. So
     * BRP 6, TS1 11, TS2 2 is the nearest to 87.5 %. */
    TEST_ASSERT_EQUAL_UINT32(6u, btr_brp(btr));
    TEST_ASSERT_EQUAL_UINT32(11u, btr_ts1(btr));
    TEST_ASSERT_EQUAL_UINT32(2u, btr_ts2(btr));
    TEST_ASSERT_EQUAL_UINT32(1u, btr_sjw(btr));
    TEST_ASSERT_EQUAL_UINT32(500000u, bxcan_btr_bitrate(42000000u, btr));
    TEST_ASSERT_EQUAL_UINT16(857u, bxcan_btr_sample_permille(btr));
}

static void test_bit_timing_1m_and_125k(void) {
    uint32_t btr = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_bit_timing(42000000u, 1000000u, 750u, 4u, &btr));
    /* 42 = 2 * 21: 16/21 = 76.2 % is the closest to 75 %. */
    TEST_ASSERT_EQUAL_UINT32(2u, btr_brp(btr));
    TEST_ASSERT_EQUAL_UINT32(15u, btr_ts1(btr));
    TEST_ASSERT_EQUAL_UINT32(5u, btr_ts2(btr));
    TEST_ASSERT_EQUAL_UINT32(4u, btr_sjw(btr));
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_bit_timing(42000000u, 125000u, 875u, 0u, &btr));
    TEST_ASSERT_EQUAL_UINT64(42000000u, (uint64_t)125000u * btr_brp(btr) * (1u + btr_ts1(btr) + btr_ts2(btr)));
    TEST_ASSERT_EQUAL_UINT32(1u, btr_sjw(btr)); /* sjw 0 means 1 */
}

static void test_bit_timing_rejects_impossible(void) {
    uint32_t btr = 0xDEADBEEFu;
    /* 42 MHz / 33333 is not an integer number of quanta. */
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(42000000u, 33333u, 875u, 1u, &btr));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(42000000u, 0u, 875u, 1u, &btr));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(0u, 500000u, 875u, 1u, &btr));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(42000000u, 500000u, 950u, 1u, &btr));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(42000000u, 500000u, 875u, 5u, &btr));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(42000000u, 2000000u, 875u, 1u, &btr));
    /* 10 kbit/s at 168 MHz would need a prescaler above 1024. */
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_bit_timing(168000000u, 5000u, 875u, 1u, &btr));
    TEST_ASSERT_EQUAL_HEX32(0xDEADBEEFu, btr);
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, bxcan_bit_timing(42000000u, 500000u, 875u, 1u, NULL));
}

/* ---- init, start, stop ---- */

static void test_init_leaves_sleep_and_configures(void) {
    bxcan_config_t cfg = config();
    cfg.loopback = 1;
    cfg.auto_bus_off = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_init(&dev, &sim.regs, &cfg));
    TEST_ASSERT_BITS_LOW(BXCAN_MCR_SLEEP, sim.regs.MCR);
    TEST_ASSERT_BITS_HIGH(BXCAN_MCR_INRQ | BXCAN_MCR_ABOM, sim.regs.MCR);
    TEST_ASSERT_BITS_HIGH(BXCAN_MSR_INAK, sim.regs.MSR);
    TEST_ASSERT_BITS_HIGH(BXCAN_BTR_LBKM, sim.regs.BTR);
    TEST_ASSERT_BITS_LOW(BXCAN_BTR_SILM, sim.regs.BTR);
    TEST_ASSERT_EQUAL_UINT32(6u, btr_brp(sim.regs.BTR));
    /* All 28 banks for CAN1, none active, filter init mode left. */
    TEST_ASSERT_EQUAL_UINT32(28u, (sim.regs.FMR >> 8) & 0x3Fu);
    TEST_ASSERT_BITS_LOW(BXCAN_FMR_FINIT, sim.regs.FMR);
    TEST_ASSERT_EQUAL_HEX32(0u, sim.regs.FA1R);
    TEST_ASSERT_GREATER_THAN_UINT32(0u, sim.polls);
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_start(&dev));
    TEST_ASSERT_BITS_LOW(BXCAN_MCR_INRQ, sim.regs.MCR);
    TEST_ASSERT_BITS_LOW(BXCAN_MSR_INAK, sim.regs.MSR);
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_stop(&dev));
    TEST_ASSERT_BITS_HIGH(BXCAN_MSR_INAK, sim.regs.MSR);
}

static void test_init_timeout_returns_instead_of_hanging(void) {
    bxcan_config_t cfg = config();
    sim.stuck = true;
    TEST_ASSERT_EQUAL_INT(FW_ETIMEDOUT, bxcan_init(&dev, &sim.regs, &cfg));
    /* Bounded: exactly the configured number of polls. */
    TEST_ASSERT_EQUAL_UINT32(cfg.timeout_polls, sim.polls);
}

static void test_start_timeout_without_bus(void) {
    bxcan_config_t cfg = config();
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_init(&dev, &sim.regs, &cfg));
    sim.bus_idle = false;
    sim.polls = 0;
    TEST_ASSERT_EQUAL_INT(FW_ETIMEDOUT, hal_can_start(&dev));
    TEST_ASSERT_EQUAL_UINT32(cfg.timeout_polls, sim.polls);
    hal_can_frame_t f = {.id = 0x100, .dlc = 0};
    TEST_ASSERT_EQUAL_INT(FW_EPERM, hal_can_send(&dev, &f, NULL));
}

static void test_init_rejects_bad_arguments(void) {
    bxcan_config_t cfg = config();
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, bxcan_init(NULL, &sim.regs, &cfg));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, bxcan_init(&dev, NULL, &cfg));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, bxcan_init(&dev, &sim.regs, NULL));
    cfg.bitrate = 33333u;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_init(&dev, &sim.regs, &cfg));
    /* Rejected before touching the hardware. */
    TEST_ASSERT_EQUAL_HEX32(0x00010002u, sim.regs.MCR);
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, hal_can_start(NULL));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, hal_can_send(NULL, NULL, NULL));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, hal_can_recv(NULL, 0, NULL, NULL));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, hal_can_status(NULL, NULL));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, hal_can_tx_poll(NULL, NULL, NULL));
}

/* ---- filters ---- */

/* The hardware's acceptance rule for one 32-bit bank, written from RM0090
 * 32.7.4: mask mode compares the bits set in FR2, list mode compares all. */
static bool bank_accepts(const sim_t *s, uint32_t bank, uint32_t rir) {
    uint32_t bit = 1u << bank;
    if (!(s->regs.FA1R & bit)) {
        return false;
    }
    uint32_t fr1 = s->regs.filter[bank].FR1, fr2 = s->regs.filter[bank].FR2;
    rir &= ~1u; /* bit 0 is not part of the identifier */
    if (s->regs.FM1R & bit) {
        return rir == (fr1 & ~1u) || rir == (fr2 & ~1u);
    }
    return ((rir ^ fr1) & fr2 & ~1u) == 0u;
}

static uint32_t std_rir(uint32_t id, bool rtr) { return (id << 21) | (rtr ? 2u : 0u); }
static uint32_t ext_rir(uint32_t id, bool rtr) { return (id << 3) | 4u | (rtr ? 2u : 0u); }

static void test_filter_mask_registers_and_acceptance(void) {
    start_device();
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 3, 0x123, 0x7F0, 0, false, 1));
    TEST_ASSERT_EQUAL_HEX32(0x123u << 21, sim.regs.filter[3].FR1);
    TEST_ASSERT_EQUAL_HEX32((0x7F0u << 21) | 4u, sim.regs.filter[3].FR2);
    TEST_ASSERT_BITS(1u << 3, 0u, sim.regs.FM1R);
    TEST_ASSERT_BITS(1u << 3, 1u << 3, sim.regs.FS1R);
    TEST_ASSERT_BITS(1u << 3, 1u << 3, sim.regs.FFA1R);
    TEST_ASSERT_EQUAL_HEX32(1u << 3, sim.regs.FA1R);
    TEST_ASSERT_BITS_LOW(BXCAN_FMR_FINIT, sim.regs.FMR);

    TEST_ASSERT_TRUE(bank_accepts(&sim, 3, std_rir(0x123, false)));
    TEST_ASSERT_TRUE(bank_accepts(&sim, 3, std_rir(0x12F, false)));
    TEST_ASSERT_TRUE(bank_accepts(&sim, 3, std_rir(0x120, true))); /* RTR not compared */
    TEST_ASSERT_FALSE(bank_accepts(&sim, 3, std_rir(0x133, false)));
    TEST_ASSERT_FALSE(bank_accepts(&sim, 3, std_rir(0x523, false)));
    /* An extended frame whose bits happen to line up must not pass. */
    TEST_ASSERT_FALSE(bank_accepts(&sim, 3, ext_rir(0x123u << 18, false)));
}

static void test_filter_extended_with_rtr(void) {
    start_device();
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 27, 0x18FF0000u, 0x1FFF0000u, HAL_CAN_FLAG_EXT, true, 0));
    TEST_ASSERT_TRUE(bank_accepts(&sim, 27, ext_rir(0x18FF1234u, false)));
    TEST_ASSERT_FALSE(bank_accepts(&sim, 27, ext_rir(0x18FF1234u, true)));
    TEST_ASSERT_FALSE(bank_accepts(&sim, 27, ext_rir(0x18FE1234u, false)));
    TEST_ASSERT_FALSE(bank_accepts(&sim, 27, std_rir(0x18FF1234u >> 18, false)));
    TEST_ASSERT_BITS(1u << 27, 0u, sim.regs.FFA1R);
}

static void test_filter_list(void) {
    start_device();
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_list(&dev, 0, 0x080, 0x701, 0, 0));
    TEST_ASSERT_BITS(1u, 1u, sim.regs.FM1R);
    TEST_ASSERT_TRUE(bank_accepts(&sim, 0, std_rir(0x080, false)));
    TEST_ASSERT_TRUE(bank_accepts(&sim, 0, std_rir(0x701, false)));
    TEST_ASSERT_FALSE(bank_accepts(&sim, 0, std_rir(0x081, false)));
    TEST_ASSERT_FALSE(bank_accepts(&sim, 0, std_rir(0x080, true)));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_disable(&dev, 0));
    TEST_ASSERT_FALSE(bank_accepts(&sim, 0, std_rir(0x080, false)));
}

static void test_filter_rejects_bad_arguments(void) {
    start_device();
    bxcan_regs_t before = sim.regs;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_mask(&dev, 28, 0x1, 0x7FF, 0, false, 0));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_mask(&dev, 0, 0x1, 0x7FF, 0, false, 2));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_mask(&dev, 0, 0x800, 0x7FF, 0, false, 0));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_mask(&dev, 0, 0x1, 0xFFF, 0, false, 0));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_mask(&dev, 0, 0x20000000u, 0, HAL_CAN_FLAG_EXT, false, 0));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_mask(&dev, 0, 0x1, 0x7FF, 0x80, false, 0));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_list(&dev, 0, 0x1, 0x800, 0, 0));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_list(&dev, 0, 0x1, 0x2, HAL_CAN_FLAG_RTR, 0));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_filter_disable(&dev, 40));
    TEST_ASSERT_EQUAL_MEMORY(&before, &sim.regs, sizeof(before));
}

static void test_filter_match_index_numbering(void) {
    start_device();
    /* After init every bank is 32-bit mask, FIFO 0. Rebuild a layout:
     * bank 0 list/FIFO0, bank 1 mask/FIFO1, bank 2 mask/FIFO0, bank 3 left
     * inactive (FIFO0), bank 4 16-bit list/FIFO0, bank 5 mask/FIFO0. */
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_list(&dev, 0, 0x10, 0x11, 0, 0));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 1, 0x20, 0x7F0, 0, false, 1));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 2, 0x30, 0x7F0, 0, false, 0));
    sim.regs.FS1R &= ~(1u << 4); /* 16-bit scale, which the driver never sets itself */
    sim.regs.FM1R |= 1u << 4;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 5, 0x50, 0x7F0, 0, false, 0));
    /* FIFO 0 numbers by hand: bank0 -> 0,1; bank2 -> 2; bank3 -> 3 (inactive
     * banks are numbered too); bank4 -> 4..7; bank5 -> 8. FIFO 1: bank1 -> 0. */
    struct {
        uint8_t fifo, fmi, bank, entry;
    } cases[] = {{0, 0, 0, 0}, {0, 1, 0, 1}, {0, 2, 2, 0}, {0, 3, 3, 0}, {0, 4, 4, 0},
                 {0, 7, 4, 3}, {0, 8, 5, 0}, {0, 9, 6, 0}, {1, 0, 1, 0}};
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        uint8_t bank = 0xFF, entry = 0xFF;
        TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_fmi_to_bank(&dev, cases[i].fifo, cases[i].fmi, &bank, &entry));
        TEST_ASSERT_EQUAL_UINT8(cases[i].bank, bank);
        TEST_ASSERT_EQUAL_UINT8(cases[i].entry, entry);
    }
    uint8_t bank, entry;
    TEST_ASSERT_EQUAL_INT(FW_ENOENT, bxcan_fmi_to_bank(&dev, 1, 1, &bank, &entry));
    /* FIFO 0: 2+1+1+4+1 = 9 numbers for banks 0..5, then 22 more banks of 1. */
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_fmi_to_bank(&dev, 0, 30, &bank, &entry));
    TEST_ASSERT_EQUAL_UINT8(27, bank);
    TEST_ASSERT_EQUAL_INT(FW_ENOENT, bxcan_fmi_to_bank(&dev, 0, 31, &bank, &entry));
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, bxcan_fmi_to_bank(&dev, 2, 0, &bank, &entry));
}

/* ---- transmit ---- */

static void test_send_fills_lowest_free_mailbox_until_full(void) {
    start_device();
    hal_can_frame_t f = {.id = 0x123, .dlc = 6, .data = {1, 2, 3, 4, 5, 6, 0xEE, 0xEE}};
    uint8_t m = 0xFF;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_send(&dev, &f, &m));
    TEST_ASSERT_EQUAL_UINT8(0, m);
    TEST_ASSERT_EQUAL_HEX32((0x123u << 21) | 1u, sim.regs.tx[0].TIR);
    TEST_ASSERT_EQUAL_HEX32(6u, sim.regs.tx[0].TDTR & 0xFu);
    TEST_ASSERT_EQUAL_HEX32(0x04030201u, sim.regs.tx[0].TDLR);
    TEST_ASSERT_EQUAL_HEX32(0xEEEE0605u, sim.regs.tx[0].TDHR);
    sim.regs.TSR &= ~BXCAN_TSR_TME(0); /* the hardware marks it pending */

    f.id = 0x1ABCDEFu;
    f.flags = HAL_CAN_FLAG_EXT;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_send(&dev, &f, &m));
    TEST_ASSERT_EQUAL_UINT8(1, m);
    TEST_ASSERT_EQUAL_HEX32((0x1ABCDEFu << 3) | 4u | 1u, sim.regs.tx[1].TIR);
    sim.regs.TSR &= ~BXCAN_TSR_TME(1);

    f.flags = HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_RTR;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_send(&dev, &f, &m));
    TEST_ASSERT_EQUAL_UINT8(2, m);
    TEST_ASSERT_EQUAL_HEX32((0x1ABCDEFu << 3) | 4u | 2u | 1u, sim.regs.tx[2].TIR);
    sim.regs.TSR &= ~BXCAN_TSR_TME(2);

    /* All three pending: refused, and no mailbox register touched. */
    bxcan_regs_t before = sim.regs;
    m = 0xFF;
    TEST_ASSERT_EQUAL_INT(FW_EAGAIN, hal_can_send(&dev, &f, &m));
    TEST_ASSERT_EQUAL_UINT8(0xFF, m);
    TEST_ASSERT_EQUAL_MEMORY(&before, &sim.regs, sizeof(before));

    /* Mailbox 1 finishes: the next frame goes there. */
    sim.regs.TSR |= BXCAN_TSR_TME(1);
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_send(&dev, &f, &m));
    TEST_ASSERT_EQUAL_UINT8(1, m);
}

static void test_send_rejects_bad_frames(void) {
    start_device();
    hal_can_frame_t f = {.id = 0x100, .dlc = 9};
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_send(&dev, &f, NULL));
    f.dlc = 8;
    f.id = 0x800;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_send(&dev, &f, NULL));
    f.id = 0x20000000u;
    f.flags = HAL_CAN_FLAG_EXT;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_send(&dev, &f, NULL));
    f.id = 0x1;
    f.flags = 0x40;
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_send(&dev, &f, NULL));
    TEST_ASSERT_EQUAL_HEX32(0u, sim.regs.tx[0].TIR);
}

static void test_tx_poll_clears_only_finished_mailboxes(void) {
    start_device();
    /* Mailbox 0 sent, mailbox 1 still pending, mailbox 2 failed with an error. */
    sim.regs.TSR = BXCAN_TSR_TME(0) | BXCAN_TSR_TME(2) | BXCAN_TSR_RQCP(0) | BXCAN_TSR_TXOK(0) |
                   BXCAN_TSR_RQCP(2) | BXCAN_TSR_TERR(2);
    uint8_t done = 0, failed = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_tx_poll(&dev, &done, &failed));
    TEST_ASSERT_EQUAL_HEX8(0x1, done);
    TEST_ASSERT_EQUAL_HEX8(0x4, failed);
    /* Exactly the two RQCP bits were written (write-1-to-clear). */
    TEST_ASSERT_EQUAL_HEX32(BXCAN_TSR_RQCP(0) | BXCAN_TSR_RQCP(2), sim.regs.TSR);
    hal_can_status_t st;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_status(&dev, &st));
    TEST_ASSERT_EQUAL_UINT32(1, st.tx_ok);
    TEST_ASSERT_EQUAL_UINT32(1, st.tx_failed);

    /* Nothing finished: nothing written. */
    sim.regs.TSR = BXCAN_TSR_TME(0) | BXCAN_TSR_TME(1) | BXCAN_TSR_TME(2);
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_tx_poll(&dev, &done, &failed));
    TEST_ASSERT_EQUAL_HEX8(0, done | failed);
    TEST_ASSERT_EQUAL_HEX32(BXCAN_TSR_TME(0) | BXCAN_TSR_TME(1) | BXCAN_TSR_TME(2), sim.regs.TSR);
}

static void test_tx_abort(void) {
    start_device();
    TEST_ASSERT_EQUAL_INT(FW_EALREADY, hal_can_tx_abort(&dev, 0));
    sim.regs.TSR = BXCAN_TSR_TME(0) | BXCAN_TSR_TME(2); /* mailbox 1 pending */
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_tx_abort(&dev, 1));
    TEST_ASSERT_EQUAL_HEX32(1u << 15, sim.regs.TSR);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_tx_abort(&dev, 3));
}

/* ---- receive ---- */

static void test_recv_reads_and_releases_fifo(void) {
    start_device();
    sim.regs.rx[1].RIR = 0x321u << 21;
    sim.regs.rx[1].RDTR = 3u | (5u << 8) | (0xBEEFu << 16);
    sim.regs.rx[1].RDLR = 0x99CCBBAAu; /* byte 3 is beyond the DLC */
    sim.regs.rx[1].RDHR = 0x11111111u;
    sim.regs.RFR[1] = 1u;
    hal_can_frame_t f;
    memset(&f, 0x5A, sizeof(f));
    uint8_t fmi = 0xFF;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_recv(&dev, 1, &f, &fmi));
    TEST_ASSERT_EQUAL_HEX32(0x321u, f.id);
    TEST_ASSERT_EQUAL_UINT8(0, f.flags);
    TEST_ASSERT_EQUAL_UINT8(3, f.dlc);
    const uint8_t want[8] = {0xAA, 0xBB, 0xCC, 0, 0, 0, 0, 0};
    TEST_ASSERT_EQUAL_HEX8_ARRAY(want, f.data, 8);
    TEST_ASSERT_EQUAL_UINT8(5, fmi);
    /* Only RFOM written: FULL/FOVR would clear on a written 1. */
    TEST_ASSERT_EQUAL_HEX32(BXCAN_RFR_RFOM, sim.regs.RFR[1]);
    TEST_ASSERT_EQUAL_HEX32(0u, sim.regs.RFR[0]);
}

static void test_recv_empty_fifo(void) {
    start_device();
    hal_can_frame_t f;
    TEST_ASSERT_EQUAL_INT(FW_EAGAIN, hal_can_recv(&dev, 0, &f, NULL));
    TEST_ASSERT_EQUAL_HEX32(0u, sim.regs.RFR[0]); /* nothing released */
    /* An overrun flag left on an empty FIFO is counted and cleared alone. */
    sim.regs.RFR[1] = BXCAN_RFR_FOVR;
    TEST_ASSERT_EQUAL_INT(FW_EAGAIN, hal_can_recv(&dev, 1, &f, NULL));
    TEST_ASSERT_EQUAL_HEX32(BXCAN_RFR_FOVR, sim.regs.RFR[1]);
    TEST_ASSERT_EQUAL_UINT32(1, dev.rx_overruns);
    TEST_ASSERT_EQUAL_INT(FW_EINVAL, hal_can_recv(&dev, 2, &f, NULL));
    TEST_ASSERT_EQUAL_INT(FW_EFAULT, hal_can_recv(&dev, 0, NULL, NULL));
}

static void test_recv_extended_rtr_long_dlc_and_overrun(void) {
    start_device();
    sim.regs.rx[0].RIR = ext_rir(0x1FFFFFFFu, true);
    sim.regs.rx[0].RDTR = 15u; /* DLC 9..15 means 8 bytes in CAN 2.0 */
    sim.regs.rx[0].RDLR = 0xFFFFFFFFu;
    sim.regs.RFR[0] = 3u | BXCAN_RFR_FULL | BXCAN_RFR_FOVR;
    hal_can_frame_t f;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_recv(&dev, 0, &f, NULL));
    TEST_ASSERT_EQUAL_HEX32(0x1FFFFFFFu, f.id);
    TEST_ASSERT_EQUAL_UINT8(HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_RTR, f.flags);
    TEST_ASSERT_EQUAL_UINT8(8, f.dlc);
    TEST_ASSERT_EACH_EQUAL_HEX8(0, f.data, 8); /* remote frames carry no data */
    hal_can_status_t st;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_status(&dev, &st));
    TEST_ASSERT_EQUAL_UINT32(1, st.rx_overruns);
    TEST_ASSERT_EQUAL_UINT32(1, st.rx_frames);
    /* One write: release and clear the overrun, FULL not written. */
    TEST_ASSERT_EQUAL_HEX32(BXCAN_RFR_RFOM | BXCAN_RFR_FOVR, sim.regs.RFR[0]);
}

/* ---- error counters ---- */

static void test_status_error_warning_with_counters(void) {
    start_device();
    sim.regs.ESR = (5u << 24) | (96u << 16) | (3u << 4) | BXCAN_ESR_EWGF;
    hal_can_status_t st;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_status(&dev, &st));
    TEST_ASSERT_EQUAL_INT(HAL_CAN_ERROR_WARNING, st.state);
    TEST_ASSERT_EQUAL_UINT8(96, st.tec);
    TEST_ASSERT_EQUAL_UINT8(5, st.rec);
    TEST_ASSERT_EQUAL_INT(HAL_CAN_LEC_ACK, st.lec);
    /* LEC re-armed to 7 ("no new error"); the rest of ESR is read-only. */
    TEST_ASSERT_EQUAL_HEX32(7u << 4, sim.regs.ESR);
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_status(&dev, &st));
    TEST_ASSERT_EQUAL_INT(HAL_CAN_LEC_UNCHANGED, st.lec);
    TEST_ASSERT_EQUAL_INT(HAL_CAN_ERROR_ACTIVE, st.state);
}

static void test_status_passive_and_bus_off(void) {
    start_device();
    hal_can_status_t st;
    sim.regs.ESR = (130u << 16) | BXCAN_ESR_EPVF | BXCAN_ESR_EWGF;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_status(&dev, &st));
    TEST_ASSERT_EQUAL_INT(HAL_CAN_ERROR_PASSIVE, st.state);
    TEST_ASSERT_EQUAL_UINT8(130, st.tec);

    sim.regs.ESR = (248u << 16) | (1u << 4) | BXCAN_ESR_BOFF | BXCAN_ESR_EPVF | BXCAN_ESR_EWGF;
    hal_can_frame_t f = {.id = 0x100, .dlc = 1};
    TEST_ASSERT_EQUAL_INT(FW_EIO, hal_can_send(&dev, &f, NULL));
    TEST_ASSERT_EQUAL_HEX32(0u, sim.regs.tx[0].TIR);
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_status(&dev, &st));
    TEST_ASSERT_EQUAL_INT(HAL_CAN_BUS_OFF, st.state);
    TEST_ASSERT_EQUAL_INT(HAL_CAN_LEC_STUFF, st.lec);
}

/* ---- end to end in loopback, against a model of the controller ---- */

/* A model of the bxCAN data path in loopback mode (BTR.LBKM), written from
 * RM0090 32.7: a requested mailbox is "sent" and fed back to the receiver,
 * the active 32-bit filter banks decide acceptance (list banks before mask
 * banks, then the lowest bank), the frame is queued in its 3-deep FIFO with
 * the filter match index counted the hardware's way, a full FIFO overwrites
 * its newest entry and flags an overrun (RFLM = 0). hw_step() runs after each
 * driver call: register values that differ from what the model published are
 * the driver's writes. */
typedef struct {
    uint32_t rir, rdtr, rdlr, rdhr;
} hw_frame_t;

typedef struct {
    hw_frame_t q[2][3];
    uint8_t count[2];
    bool fovr[2];
    uint32_t tx_status; /* RQCP/TXOK bits of finished mailboxes */
    uint32_t pub_rfr[2];
    uint32_t pub_tsr;
    uint32_t dropped; /* frames no filter accepted */
} hw_t;

static hw_t hw;

static bool hw_bank_match(uint32_t bank, uint32_t rir) {
    return bank_accepts(&sim, bank, rir);
}

/* Filter match index: numbers of every bank assigned to the FIFO before this
 * one (active or not), plus the entry within the bank. */
static uint32_t hw_fmi(uint32_t bank, uint32_t fifo, uint32_t entry) {
    uint32_t n = 0;
    for (uint32_t b = 0; b < bank; b++) {
        if (((sim.regs.FFA1R >> b) & 1u) != fifo) {
            continue;
        }
        uint32_t k = ((sim.regs.FS1R >> b) & 1u) ? 1u : 2u;
        n += ((sim.regs.FM1R >> b) & 1u) ? 2u * k : k;
    }
    return n + entry;
}

static void hw_publish(void) {
    for (uint32_t f = 0; f < 2; f++) {
        uint32_t v = hw.count[f] | (hw.count[f] == 3 ? BXCAN_RFR_FULL : 0u) | (hw.fovr[f] ? BXCAN_RFR_FOVR : 0u);
        sim.regs.RFR[f] = v;
        hw.pub_rfr[f] = v;
        hw_frame_t head = hw.count[f] ? hw.q[f][0] : (hw_frame_t){0};
        sim.regs.rx[f].RIR = head.rir;
        sim.regs.rx[f].RDTR = head.rdtr;
        sim.regs.rx[f].RDLR = head.rdlr;
        sim.regs.rx[f].RDHR = head.rdhr;
    }
    uint32_t tsr = hw.tx_status;
    for (uint32_t m = 0; m < 3; m++) {
        if (!(sim.regs.tx[m].TIR & BXCAN_ID_TXRQ)) {
            tsr |= BXCAN_TSR_TME(m);
        }
    }
    sim.regs.TSR = tsr;
    hw.pub_tsr = tsr;
}

static void hw_deliver(uint32_t m) {
    uint32_t rir = sim.regs.tx[m].TIR & ~BXCAN_ID_TXRQ;
    int best = -1;
    for (int pass = 0; pass < 2 && best < 0; pass++) { /* list banks first */
        for (uint32_t b = 0; b < BXCAN_FILTER_BANKS; b++) {
            bool list = (sim.regs.FM1R >> b) & 1u;
            if (list == (pass == 0) && hw_bank_match(b, rir)) {
                best = (int)b;
                break;
            }
        }
    }
    if (best < 0) {
        hw.dropped++;
        return;
    }
    uint32_t b = (uint32_t)best;
    uint32_t fifo = (sim.regs.FFA1R >> b) & 1u;
    uint32_t entry = 0;
    if ((sim.regs.FM1R >> b) & 1u) {
        entry = (rir & ~1u) == (sim.regs.filter[b].FR1 & ~1u) ? 0u : 1u;
    }
    hw_frame_t fr = {
        .rir = rir,
        .rdtr = (sim.regs.tx[m].TDTR & 0xFu) | (hw_fmi(b, fifo, entry) << 8),
        .rdlr = sim.regs.tx[m].TDLR,
        .rdhr = sim.regs.tx[m].TDHR,
    };
    if (hw.count[fifo] == 3) {
        hw.q[fifo][2] = fr; /* RFLM = 0: the newest entry is overwritten */
        hw.fovr[fifo] = true;
    } else {
        hw.q[fifo][hw.count[fifo]++] = fr;
    }
}

static void hw_step(void) {
    for (uint32_t f = 0; f < 2; f++) {
        uint32_t w = sim.regs.RFR[f];
        if (w != hw.pub_rfr[f]) {
            if ((w & BXCAN_RFR_RFOM) && hw.count[f] > 0) {
                memmove(&hw.q[f][0], &hw.q[f][1], 2 * sizeof(hw_frame_t));
                hw.count[f]--;
            }
            if (w & BXCAN_RFR_FOVR) {
                hw.fovr[f] = false;
            }
        }
    }
    uint32_t w = sim.regs.TSR;
    if (w != hw.pub_tsr) {
        for (uint32_t m = 0; m < 3; m++) {
            if (w & BXCAN_TSR_RQCP(m)) {
                hw.tx_status &= ~(BXCAN_TSR_RQCP(m) | BXCAN_TSR_TXOK(m));
            }
        }
    }
    for (uint32_t m = 0; m < 3; m++) {
        if (sim.regs.tx[m].TIR & BXCAN_ID_TXRQ) {
            hw_deliver(m);
            sim.regs.tx[m].TIR &= ~BXCAN_ID_TXRQ;
            hw.tx_status |= BXCAN_TSR_RQCP(m) | BXCAN_TSR_TXOK(m);
        }
    }
    hw_publish();
}

static void loopback_device(void) {
    memset(&hw, 0, sizeof(hw));
    bxcan_config_t cfg = config();
    cfg.loopback = 1;
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_init(&dev, &sim.regs, &cfg));
    TEST_ASSERT_BITS_HIGH(BXCAN_BTR_LBKM, sim.regs.BTR);
    /* The DBC's layout: NMT and SYNC, commands to FIFO 0; feedback and an
     * extended range to FIFO 1. */
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_list(&dev, 0, 0x000, 0x080, 0, 0));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 1, 0x100, 0x7E0, 0, false, 0));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 2, 0x130, 0x7F0, 0, false, 1));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_filter_mask(&dev, 5, 0x18FF0000u, 0x1FFF0000u, HAL_CAN_FLAG_EXT, false, 1));
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_start(&dev));
    hw_publish();
}

static void send_one(uint32_t id, uint8_t flags, uint8_t tag) {
    hal_can_frame_t f = {.id = id, .dlc = 3, .flags = flags, .data = {tag, (uint8_t)(tag + 1), (uint8_t)(tag + 2)}};
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_send(&dev, &f, NULL));
    hw_step();
}

static void expect_frame(uint8_t fifo, uint32_t id, uint8_t flags, uint8_t tag, uint8_t bank) {
    hal_can_frame_t f;
    uint8_t fmi = 0xFF, got_bank = 0xFF, entry = 0xFF;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_recv(&dev, fifo, &f, &fmi));
    hw_step();
    TEST_ASSERT_EQUAL_HEX32(id, f.id);
    TEST_ASSERT_EQUAL_UINT8(flags, f.flags);
    TEST_ASSERT_EQUAL_UINT8(3, f.dlc);
    TEST_ASSERT_EQUAL_UINT8(tag, f.data[0]);
    TEST_ASSERT_EQUAL_UINT8(tag + 2, f.data[2]);
    TEST_ASSERT_EQUAL_INT(FW_OK, bxcan_fmi_to_bank(&dev, fifo, fmi, &got_bank, &entry));
    TEST_ASSERT_EQUAL_UINT8(bank, got_bank);
}

static void test_loopback_filters_route_frames_to_fifos(void) {
    loopback_device();
    send_one(0x080, 0, 10);                  /* SYNC: bank 0, FIFO 0 */
    send_one(0x105, 0, 20);                  /* command: bank 1, FIFO 0 */
    send_one(0x135, 0, 30);                  /* feedback: bank 2, FIFO 1 */
    send_one(0x200, 0, 40);                  /* no filter: dropped */
    send_one(0x18FF0001u, HAL_CAN_FLAG_EXT, 50); /* bank 5, FIFO 1 */
    send_one(0x105, HAL_CAN_FLAG_EXT, 60);   /* extended 0x105 is not the command */
    TEST_ASSERT_EQUAL_UINT32(2, hw.dropped);
    expect_frame(0, 0x080, 0, 10, 0);
    expect_frame(0, 0x105, 0, 20, 1);
    expect_frame(1, 0x135, 0, 30, 2);
    expect_frame(1, 0x18FF0001u, HAL_CAN_FLAG_EXT, 50, 5);
    hal_can_frame_t f;
    TEST_ASSERT_EQUAL_INT(FW_EAGAIN, hal_can_recv(&dev, 0, &f, NULL));
    TEST_ASSERT_EQUAL_INT(FW_EAGAIN, hal_can_recv(&dev, 1, &f, NULL));
    uint8_t done = 0, failed = 0;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_tx_poll(&dev, &done, &failed));
    hw_step();
    TEST_ASSERT_EQUAL_HEX8(0x1, done); /* every frame used mailbox 0, finished at once */
    TEST_ASSERT_EQUAL_HEX8(0, failed);
    TEST_ASSERT_EQUAL_HEX32(BXCAN_TSR_TME(0) | BXCAN_TSR_TME(1) | BXCAN_TSR_TME(2), sim.regs.TSR);
}

static void test_loopback_fifo_overrun(void) {
    loopback_device();
    for (uint8_t i = 0; i < 4; i++) {
        send_one(0x110 + i, 0, (uint8_t)(10 * i));
    }
    TEST_ASSERT_BITS_HIGH(BXCAN_RFR_FULL | BXCAN_RFR_FOVR, sim.regs.RFR[0]);
    expect_frame(0, 0x110, 0, 0, 1);
    expect_frame(0, 0x111, 0, 10, 1);
    expect_frame(0, 0x113, 0, 30, 1); /* the fourth overwrote the third */
    hal_can_frame_t f;
    TEST_ASSERT_EQUAL_INT(FW_EAGAIN, hal_can_recv(&dev, 0, &f, NULL));
    hal_can_status_t st;
    TEST_ASSERT_EQUAL_INT(FW_OK, hal_can_status(&dev, &st));
    TEST_ASSERT_EQUAL_UINT32(1, st.rx_overruns);
    TEST_ASSERT_EQUAL_UINT32(3, st.rx_frames);
    TEST_ASSERT_FALSE(hw.fovr[0]); /* the driver cleared the overrun flag */
}

int main(void) {
    UNITY_BEGIN();
    RUN_TEST(test_bit_timing_500k_at_42mhz);
    RUN_TEST(test_bit_timing_1m_and_125k);
    RUN_TEST(test_bit_timing_rejects_impossible);
    RUN_TEST(test_init_leaves_sleep_and_configures);
    RUN_TEST(test_init_timeout_returns_instead_of_hanging);
    RUN_TEST(test_start_timeout_without_bus);
    RUN_TEST(test_init_rejects_bad_arguments);
    RUN_TEST(test_filter_mask_registers_and_acceptance);
    RUN_TEST(test_filter_extended_with_rtr);
    RUN_TEST(test_filter_list);
    RUN_TEST(test_filter_rejects_bad_arguments);
    RUN_TEST(test_filter_match_index_numbering);
    RUN_TEST(test_send_fills_lowest_free_mailbox_until_full);
    RUN_TEST(test_send_rejects_bad_frames);
    RUN_TEST(test_tx_poll_clears_only_finished_mailboxes);
    RUN_TEST(test_tx_abort);
    RUN_TEST(test_recv_reads_and_releases_fifo);
    RUN_TEST(test_recv_empty_fifo);
    RUN_TEST(test_recv_extended_rtr_long_dlc_and_overrun);
    RUN_TEST(test_status_error_warning_with_counters);
    RUN_TEST(test_status_passive_and_bus_off);
    RUN_TEST(test_loopback_filters_route_frames_to_fifos);
    RUN_TEST(test_loopback_fifo_overrun);
    return UNITY_END();
}
