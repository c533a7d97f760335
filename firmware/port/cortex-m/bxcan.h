/**
 * @file bxcan.h
 * @brief Register-level driver for the STM32F4 bxCAN controller (RM0090,
 *        chapter 32), implementing hal_can.h.
 *
 * The driver only touches the controller through a pointer to a
 * bxcan_regs_t register block, so the same code runs against the real
 * peripheral at BXCAN1_BASE and, on the host, against a plain struct whose
 * hardware reactions a test models (tests/firmware/port/cortex-m/test_bxcan.c).
 *
 * Register semantics the driver relies on (RM0090 32.9):
 *  - TSR.RQCPx/TXOKx/ALSTx/TERRx and RFxR.FULL/FOVR are cleared by writing 1;
 *    the driver therefore WRITES only the bits it means to clear, never a
 *    read-modify-write that would clear other pending flags.
 *  - RFxR.RFOM releases the FIFO's output mailbox.
 *  - Entering and leaving initialisation mode are acknowledged by MSR.INAK;
 *    leaving needs 11 recessive bits on the bus, so without a transceiver
 *    the acknowledgement never comes. Every wait is bounded by
 *    bxcan_config_t.timeout_polls and ends in FW_ETIMEDOUT.
 *
 * No dynamic memory, no interrupts required (all functions can be polled);
 * one bxcan_t instance per controller, passed first.
 */
#ifndef OWMR_BXCAN_H
#define OWMR_BXCAN_H

#include <stddef.h>
#include <stdint.h>

#include "hal_can.h"

/** A transmit mailbox. */
typedef struct {
    volatile uint32_t TIR;  /**< identifier, IDE, RTR, TXRQ */
    volatile uint32_t TDTR; /**< DLC, time stamp */
    volatile uint32_t TDLR; /**< data bytes 0..3 */
    volatile uint32_t TDHR; /**< data bytes 4..7 */
} bxcan_tx_mailbox_t;

/** The output mailbox of a receive FIFO. */
typedef struct {
    volatile uint32_t RIR;  /**< identifier, IDE, RTR */
    volatile uint32_t RDTR; /**< DLC, filter match index, time stamp */
    volatile uint32_t RDLR; /**< data bytes 0..3 */
    volatile uint32_t RDHR; /**< data bytes 4..7 */
} bxcan_rx_mailbox_t;

/** A filter bank: two 32-bit registers. */
typedef struct {
    volatile uint32_t FR1;
    volatile uint32_t FR2;
} bxcan_filter_bank_t;

#define BXCAN_TX_MAILBOXES 3u
#define BXCAN_RX_FIFOS 2u
#define BXCAN_FILTER_BANKS 28u

/** The bxCAN register block, laid out as in RM0090 table 184. */
typedef struct {
    volatile uint32_t MCR;                     /**< 0x000 master control */
    volatile uint32_t MSR;                     /**< 0x004 master status */
    volatile uint32_t TSR;                     /**< 0x008 transmit status */
    volatile uint32_t RFR[BXCAN_RX_FIFOS];     /**< 0x00C RF0R, 0x010 RF1R */
    volatile uint32_t IER;                     /**< 0x014 interrupt enable */
    volatile uint32_t ESR;                     /**< 0x018 error status */
    volatile uint32_t BTR;                     /**< 0x01C bit timing */
    uint32_t reserved0[88];                    /**< 0x020..0x17F */
    bxcan_tx_mailbox_t tx[BXCAN_TX_MAILBOXES]; /**< 0x180..0x1AF */
    bxcan_rx_mailbox_t rx[BXCAN_RX_FIFOS];     /**< 0x1B0..0x1CF */
    uint32_t reserved1[12];                    /**< 0x1D0..0x1FF */
    volatile uint32_t FMR;                     /**< 0x200 filter master */
    volatile uint32_t FM1R;                    /**< 0x204 filter mode: 1 = list */
    uint32_t reserved2;
    volatile uint32_t FS1R; /**< 0x20C filter scale: 1 = single 32-bit */
    uint32_t reserved3;
    volatile uint32_t FFA1R; /**< 0x214 filter FIFO assignment: 1 = FIFO 1 */
    uint32_t reserved4;
    volatile uint32_t FA1R; /**< 0x21C filter activation */
    uint32_t reserved5[8];
    bxcan_filter_bank_t filter[BXCAN_FILTER_BANKS]; /**< 0x240..0x31C */
} bxcan_regs_t;

_Static_assert(offsetof(bxcan_regs_t, BTR) == 0x01Cu, "bxCAN BTR offset");
_Static_assert(offsetof(bxcan_regs_t, tx) == 0x180u, "bxCAN TX mailbox offset");
_Static_assert(offsetof(bxcan_regs_t, rx) == 0x1B0u, "bxCAN RX mailbox offset");
_Static_assert(offsetof(bxcan_regs_t, FMR) == 0x200u, "bxCAN FMR offset");
_Static_assert(offsetof(bxcan_regs_t, FA1R) == 0x21Cu, "bxCAN FA1R offset");
_Static_assert(offsetof(bxcan_regs_t, filter) == 0x240u, "bxCAN filter bank offset");
_Static_assert(sizeof(bxcan_regs_t) == 0x320u, "bxCAN register block size");

#define BXCAN1_BASE 0x40006400u

/* MCR */
#define BXCAN_MCR_INRQ (1u << 0)
#define BXCAN_MCR_SLEEP (1u << 1)
#define BXCAN_MCR_TXFP (1u << 2)
#define BXCAN_MCR_RFLM (1u << 3)
#define BXCAN_MCR_NART (1u << 4)
#define BXCAN_MCR_AWUM (1u << 5)
#define BXCAN_MCR_ABOM (1u << 6)
#define BXCAN_MCR_TTCM (1u << 7)
#define BXCAN_MCR_RESET (1u << 15)
#define BXCAN_MCR_DBF (1u << 16)
/* MSR */
#define BXCAN_MSR_INAK (1u << 0)
#define BXCAN_MSR_SLAK (1u << 1)
#define BXCAN_MSR_ERRI (1u << 2)
/* TSR: per-mailbox status bits sit 8 bits apart. */
#define BXCAN_TSR_RQCP(m) (1u << (8u * (m)))
#define BXCAN_TSR_TXOK(m) (1u << (8u * (m) + 1u))
#define BXCAN_TSR_ALST(m) (1u << (8u * (m) + 2u))
#define BXCAN_TSR_TERR(m) (1u << (8u * (m) + 3u))
#define BXCAN_TSR_ABRQ(m) (1u << (8u * (m) + 7u))
#define BXCAN_TSR_TME(m) (1u << (26u + (m)))
/* RFxR */
#define BXCAN_RFR_FMP_MASK 0x3u
#define BXCAN_RFR_FULL (1u << 3)
#define BXCAN_RFR_FOVR (1u << 4)
#define BXCAN_RFR_RFOM (1u << 5)
/* ESR */
#define BXCAN_ESR_EWGF (1u << 0)
#define BXCAN_ESR_EPVF (1u << 1)
#define BXCAN_ESR_BOFF (1u << 2)
#define BXCAN_ESR_LEC_SHIFT 4u
#define BXCAN_ESR_LEC_MASK (7u << BXCAN_ESR_LEC_SHIFT)
#define BXCAN_ESR_TEC_SHIFT 16u
#define BXCAN_ESR_REC_SHIFT 24u
/* BTR */
#define BXCAN_BTR_BRP_MASK 0x3FFu
#define BXCAN_BTR_TS1_SHIFT 16u
#define BXCAN_BTR_TS2_SHIFT 20u
#define BXCAN_BTR_SJW_SHIFT 24u
#define BXCAN_BTR_LBKM (1u << 30)
#define BXCAN_BTR_SILM (1u << 31)
/* TIR / RIR / filter registers (same identifier layout) */
#define BXCAN_ID_TXRQ (1u << 0)
#define BXCAN_ID_RTR (1u << 1)
#define BXCAN_ID_IDE (1u << 2)
#define BXCAN_ID_EXID_SHIFT 3u
#define BXCAN_ID_STID_SHIFT 21u
/* TDTR / RDTR */
#define BXCAN_DTR_DLC_MASK 0xFu
#define BXCAN_RDTR_FMI_SHIFT 8u
#define BXCAN_RDTR_FMI_MASK (0xFFu << BXCAN_RDTR_FMI_SHIFT)
/* FMR */
#define BXCAN_FMR_FINIT (1u << 0)
#define BXCAN_FMR_CAN2SB_SHIFT 8u
#define BXCAN_FMR_CAN2SB_MASK (0x3Fu << BXCAN_FMR_CAN2SB_SHIFT)

/** Bit timing limits of the controller. */
#define BXCAN_BRP_MAX 1024u
#define BXCAN_TS1_MAX 16u
#define BXCAN_TS2_MAX 8u
#define BXCAN_TQ_MIN 8u  /**< Fewest time quanta per bit the search accepts. */
#define BXCAN_TQ_MAX 25u /**< 1 + 16 + 8. */

/** Called once per polling iteration of every bounded wait. */
typedef void (*bxcan_poll_fn)(void *ctx);

/** Settings for bxcan_init(). */
typedef struct {
    uint32_t pclk_hz;         /**< APB1 clock feeding the controller. */
    uint32_t bitrate;         /**< Bits per second, e.g. 500000. */
    uint16_t sample_permille; /**< Desired sample point, 500..900 (875 = 87.5 %). */
    uint8_t sjw;              /**< Resynchronisation jump width 1..4 (0 means 1). */
    uint8_t loopback;         /**< Non-zero: internal loopback (BTR.LBKM). */
    uint8_t silent;           /**< Non-zero: listen-only (BTR.SILM). */
    uint8_t auto_bus_off;     /**< Non-zero: hardware leaves bus-off by itself (MCR.ABOM). */
    uint8_t no_retransmit;    /**< Non-zero: one attempt per frame (MCR.NART). */
    uint8_t tx_fifo_order;    /**< Non-zero: send in request order, not by identifier (MCR.TXFP). */
    uint32_t
        timeout_polls;  /**< Bound of every wait, in polls of the status register (0: 100000). */
    bxcan_poll_fn poll; /**< Optional; e.g. a watchdog kick. NULL for none. */
    void *poll_ctx;     /**< Passed to poll. */
} bxcan_config_t;

/** One controller instance. */
typedef struct {
    volatile bxcan_regs_t *regs; /**< The register block. */
    uint32_t timeout_polls;      /**< Bound of every wait. */
    bxcan_poll_fn poll;          /**< See bxcan_config_t. */
    void *poll_ctx;
    uint32_t tx_ok;       /**< Completed transmissions. */
    uint32_t tx_failed;   /**< Lost arbitration, error or aborted. */
    uint32_t rx_frames;   /**< Frames read out. */
    uint32_t rx_overruns; /**< FIFO overruns seen (both FIFOs). */
    uint8_t started;      /**< 1 between hal_can_start() and hal_can_stop(). */
} bxcan_t;

typedef bxcan_t hal_can_t;

/**
 * Bit timing register value for a bit rate: searches prescaler, TS1 and TS2
 * for an exact bit rate with 8..25 time quanta per bit and the sample point
 * nearest to @p sample_permille (ties: more quanta). SJW is min(sjw, TS2).
 * @return FW_OK, FW_EFAULT (btr NULL) or FW_EINVAL (zero clock or bit rate,
 *         sample point outside 500..900, sjw > 4, or no exact setting).
 */
int bxcan_bit_timing(uint32_t pclk_hz, uint32_t bitrate, uint16_t sample_permille, uint8_t sjw,
                     uint32_t *btr);

/** Sample point of a BTR value in per mille of the bit time, rounded down. */
uint16_t bxcan_btr_sample_permille(uint32_t btr);

/** Bit rate of a BTR value for a clock, rounded down. */
uint32_t bxcan_btr_bitrate(uint32_t pclk_hz, uint32_t btr);

/**
 * Wakes the controller, enters initialisation mode and writes MCR options
 * and bit timing. All filter banks are given to this controller (CAN2SB = 28)
 * and deactivated. The controller stays in initialisation mode until
 * hal_can_start().
 * @return FW_OK; FW_EFAULT (NULL); FW_EINVAL (bad timing); FW_ETIMEDOUT when
 *         the controller does not acknowledge sleep exit or init mode.
 */
int bxcan_init(bxcan_t *dev, volatile bxcan_regs_t *regs, const bxcan_config_t *cfg);

/**
 * Leaves initialisation mode: the controller joins the bus after 11
 * recessive bits.
 * @return FW_OK, FW_EFAULT, or FW_ETIMEDOUT (no bus: INAK stays set).
 */
int hal_can_start(bxcan_t *dev);

/** Back into initialisation mode (stops bus traffic). FW_OK, FW_EFAULT or FW_ETIMEDOUT. */
int hal_can_stop(bxcan_t *dev);

/**
 * Identifier/mask filter in 32-bit scale on bank @p bank: a frame passes
 * when (frame_id ^ id) & mask == 0 over the identifier bits; the IDE bit
 * always has to match (flags HAL_CAN_FLAG_EXT), the RTR bit only when
 * @p match_rtr is true. Matching frames go to receive FIFO @p fifo.
 * @return FW_OK, FW_EFAULT, FW_EINVAL (bank >= 28, fifo > 1, id or mask
 *         wider than the identifier).
 */
int hal_can_filter_mask(bxcan_t *dev, uint8_t bank, uint32_t id, uint32_t mask, uint8_t flags,
                        bool match_rtr, uint8_t fifo);

/**
 * Identifier-list filter in 32-bit scale: exactly two identifiers of the same
 * kind (flags), data frames only. Same returns as hal_can_filter_mask().
 */
int hal_can_filter_list(bxcan_t *dev, uint8_t bank, uint32_t id1, uint32_t id2, uint8_t flags,
                        uint8_t fifo);

/** Deactivates bank @p bank. FW_OK, FW_EFAULT or FW_EINVAL. */
int hal_can_filter_disable(bxcan_t *dev, uint8_t bank);

/**
 * Filter bank and entry for a received frame's filter match index, using
 * the hardware numbering (RM0090 32.7.4): indices count every bank assigned
 * to that FIFO, active or not, in bank order, each bank contributing 1
 * (32-bit mask), 2 (32-bit list, 16-bit mask) or 4 (16-bit list) numbers.
 * @return FW_OK, FW_EFAULT, FW_EINVAL (fifo > 1) or FW_ENOENT (no such index).
 */
int bxcan_fmi_to_bank(const bxcan_t *dev, uint8_t fifo, uint8_t fmi, uint8_t *bank, uint8_t *entry);

/**
 * Queues a frame in the lowest-numbered empty transmit mailbox.
 * @param mailbox Optional; receives the mailbox used.
 * @return FW_OK; FW_EFAULT; FW_EINVAL (dlc > 8, identifier too wide, unknown
 *         flags); FW_EPERM (not started); FW_EIO (bus-off); FW_EAGAIN (all
 *         three mailboxes pending).
 */
int hal_can_send(bxcan_t *dev, const hal_can_frame_t *frame, uint8_t *mailbox);

/**
 * Collects finished transmissions: for every mailbox whose request completed,
 * counts success or failure and clears its status bits.
 * @param done_mask Optional; bit m set if mailbox m finished successfully.
 * @param failed_mask Optional; bit m set if mailbox m finished with an error,
 *        lost arbitration (with NART) or was aborted.
 * @return FW_OK or FW_EFAULT.
 */
int hal_can_tx_poll(bxcan_t *dev, uint8_t *done_mask, uint8_t *failed_mask);

/** Requests abort of a pending mailbox. FW_OK, FW_EFAULT, FW_EINVAL (m > 2) or FW_EALREADY (empty).
 */
int hal_can_tx_abort(bxcan_t *dev, uint8_t mailbox);

/**
 * Reads one frame from receive FIFO @p fifo and releases its output mailbox.
 * A DLC above 8 on the wire (legal in CAN 2.0) is reported as 8. A FIFO
 * overrun seen on the way is counted and cleared.
 * @param filter_index Optional; receives the filter match index.
 * @return FW_OK, FW_EFAULT, FW_EINVAL (fifo > 1), FW_EAGAIN (FIFO empty).
 */
int hal_can_recv(bxcan_t *dev, uint8_t fifo, hal_can_frame_t *frame, uint8_t *filter_index);

/**
 * Error counters, fault confinement state, last error code and counts. The
 * last error code is re-armed (ESR.LEC set to 7), so the next call reports
 * only errors that happened in between.
 * @return FW_OK or FW_EFAULT.
 */
int hal_can_status(bxcan_t *dev, hal_can_status_t *status);

#endif /* OWMR_BXCAN_H */
