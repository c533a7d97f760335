/*
 * bxCAN driver: see bxcan.h for the interface and the register semantics it
 * relies on.
 */
#include "bxcan.h"

#include "fw_err.h"

#define DEFAULT_TIMEOUT_POLLS 100000u
#define ISO_BITRATE_MAX 1000000u

/* Polls until (reg & mask) == want, at most dev->timeout_polls times. */
static int wait_bits(const bxcan_t *dev, volatile const uint32_t *reg, uint32_t mask, uint32_t want)
{
    for (uint32_t i = 0; i < dev->timeout_polls; i++) {
        if ((*reg & mask) == want) {
            return FW_OK;
        }
        if (dev->poll != NULL) {
            dev->poll(dev->poll_ctx);
        }
    }
    return ((*reg & mask) == want) ? FW_OK : FW_ETIMEDOUT;
}

int bxcan_bit_timing(uint32_t pclk_hz, uint32_t bitrate, uint16_t sample_permille, uint8_t sjw,
                     uint32_t *btr)
{
    if (btr == NULL) {
        return FW_EFAULT;
    }
    if (pclk_hz == 0u || bitrate == 0u || bitrate > ISO_BITRATE_MAX || sample_permille < 500u ||
        sample_permille > 900u || sjw > 4u) {
        return FW_EINVAL;
    }
    uint32_t sjw_tq = sjw;
    if (sjw_tq == 0u) {
        sjw_tq = 1u;
    }
    uint32_t best = 0u;
    uint32_t best_err = UINT32_MAX;
    /* More quanta first, so a tie keeps the finer resolution. */
    for (uint32_t tq = BXCAN_TQ_MAX; tq >= BXCAN_TQ_MIN; tq--) {
        uint64_t per_bit = (uint64_t)bitrate * tq;
        if ((uint64_t)pclk_hz % per_bit != 0u) {
            continue;
        }
        uint64_t brp = (uint64_t)pclk_hz / per_bit;
        if (brp < 1u || brp > BXCAN_BRP_MAX) {
            continue;
        }
        /* Phase segment 2 of at least 2 quanta (information processing time). */
        for (uint32_t ts2 = 2u; ts2 <= BXCAN_TS2_MAX; ts2++) {
            if (ts2 + 2u > tq) {
                break;
            }
            uint32_t ts1 = tq - 1u - ts2;
            if (ts1 < 1u || ts1 > BXCAN_TS1_MAX) {
                continue;
            }
            uint32_t sp = (1000u * (1u + ts1)) / tq;
            uint32_t err = sp > sample_permille ? sp - sample_permille : sample_permille - sp;
            if (err < best_err) {
                uint32_t j = sjw_tq < ts2 ? sjw_tq : ts2;
                best_err = err;
                best = ((uint32_t)(brp - 1u) & BXCAN_BTR_BRP_MASK) |
                       ((ts1 - 1u) << BXCAN_BTR_TS1_SHIFT) | ((ts2 - 1u) << BXCAN_BTR_TS2_SHIFT) |
                       ((j - 1u) << BXCAN_BTR_SJW_SHIFT);
            }
        }
    }
    if (best_err == UINT32_MAX) {
        return FW_EINVAL;
    }
    *btr = best;
    return FW_OK;
}

static uint32_t btr_tq(uint32_t btr)
{
    return 1u + (((btr >> BXCAN_BTR_TS1_SHIFT) & 0xFu) + 1u) +
           (((btr >> BXCAN_BTR_TS2_SHIFT) & 0x7u) + 1u);
}

uint16_t bxcan_btr_sample_permille(uint32_t btr)
{
    uint32_t ts1 = ((btr >> BXCAN_BTR_TS1_SHIFT) & 0xFu) + 1u;
    return (uint16_t)((1000u * (1u + ts1)) / btr_tq(btr));
}

uint32_t bxcan_btr_bitrate(uint32_t pclk_hz, uint32_t btr)
{
    uint32_t brp = (btr & BXCAN_BTR_BRP_MASK) + 1u;
    return pclk_hz / (brp * btr_tq(btr));
}

int bxcan_init(bxcan_t *dev, volatile bxcan_regs_t *regs, const bxcan_config_t *cfg)
{
    if (dev == NULL || regs == NULL || cfg == NULL) {
        return FW_EFAULT;
    }
    uint32_t btr;
    int rc = bxcan_bit_timing(cfg->pclk_hz, cfg->bitrate, cfg->sample_permille, cfg->sjw, &btr);
    if (rc != FW_OK) {
        return rc;
    }
    *dev = (bxcan_t){
        .regs = regs,
        .timeout_polls = cfg->timeout_polls != 0u ? cfg->timeout_polls : DEFAULT_TIMEOUT_POLLS,
        .poll = cfg->poll,
        .poll_ctx = cfg->poll_ctx,
    };

    /* Out of sleep (the reset state) into initialisation mode. */
    regs->MCR = (regs->MCR & ~BXCAN_MCR_SLEEP) | BXCAN_MCR_INRQ;
    rc = wait_bits(dev, &regs->MSR, BXCAN_MSR_INAK | BXCAN_MSR_SLAK, BXCAN_MSR_INAK);
    if (rc != FW_OK) {
        return rc;
    }

    uint32_t mcr = BXCAN_MCR_INRQ;
    if (cfg->auto_bus_off != 0u) {
        mcr |= BXCAN_MCR_ABOM;
    }
    if (cfg->no_retransmit != 0u) {
        mcr |= BXCAN_MCR_NART;
    }
    if (cfg->tx_fifo_order != 0u) {
        mcr |= BXCAN_MCR_TXFP;
    }
    regs->MCR = mcr; /* DBF cleared: keep running while a debugger halts the core. */
    if (cfg->loopback != 0u) {
        btr |= BXCAN_BTR_LBKM;
    }
    if (cfg->silent != 0u) {
        btr |= BXCAN_BTR_SILM;
    }
    regs->BTR = btr;
    regs->IER = 0u;

    /* All 28 banks to this controller, all inactive, 32-bit mask, FIFO 0. */
    regs->FMR = (regs->FMR & ~BXCAN_FMR_CAN2SB_MASK) |
                (BXCAN_FILTER_BANKS << BXCAN_FMR_CAN2SB_SHIFT) | BXCAN_FMR_FINIT;
    regs->FA1R = 0u;
    regs->FM1R = 0u;
    regs->FS1R = 0x0FFFFFFFu;
    regs->FFA1R = 0u;
    regs->FMR &= ~BXCAN_FMR_FINIT;
    return FW_OK;
}

int hal_can_start(bxcan_t *dev)
{
    if (dev == NULL || dev->regs == NULL) {
        return FW_EFAULT;
    }
    dev->regs->MCR &= ~BXCAN_MCR_INRQ;
    int rc = wait_bits(dev, &dev->regs->MSR, BXCAN_MSR_INAK, 0u);
    dev->started = rc == FW_OK ? 1u : 0u;
    return rc;
}

int hal_can_stop(bxcan_t *dev)
{
    if (dev == NULL || dev->regs == NULL) {
        return FW_EFAULT;
    }
    dev->started = 0u;
    dev->regs->MCR |= BXCAN_MCR_INRQ;
    return wait_bits(dev, &dev->regs->MSR, BXCAN_MSR_INAK, BXCAN_MSR_INAK);
}

/* Identifier in the TIR/RIR/filter register layout. */
static uint32_t id_reg(uint32_t id, uint8_t flags)
{
    if ((flags & HAL_CAN_FLAG_EXT) != 0u) {
        return (id << BXCAN_ID_EXID_SHIFT) | BXCAN_ID_IDE |
               (((flags & HAL_CAN_FLAG_RTR) != 0u) ? BXCAN_ID_RTR : 0u);
    }
    return (id << BXCAN_ID_STID_SHIFT) | (((flags & HAL_CAN_FLAG_RTR) != 0u) ? BXCAN_ID_RTR : 0u);
}

static bool id_fits(uint32_t id, uint8_t flags)
{
    return id <= ((flags & HAL_CAN_FLAG_EXT) ? HAL_CAN_EXT_ID_MAX : HAL_CAN_STD_ID_MAX);
}

/* Writes one bank under FINIT, with the bank inactive while it changes. */
static void filter_write(volatile bxcan_regs_t *r, uint8_t bank, bool list, uint8_t fifo,
                         uint32_t fr1, uint32_t fr2)
{
    uint32_t bit = 1u << bank;
    r->FMR |= BXCAN_FMR_FINIT;
    r->FA1R &= ~bit;
    r->FS1R |= bit;
    if (list) {
        r->FM1R |= bit;
    } else {
        r->FM1R &= ~bit;
    }
    if (fifo != 0u) {
        r->FFA1R |= bit;
    } else {
        r->FFA1R &= ~bit;
    }
    r->filter[bank].FR1 = fr1;
    r->filter[bank].FR2 = fr2;
    r->FA1R |= bit;
    r->FMR &= ~BXCAN_FMR_FINIT;
}

int hal_can_filter_mask(bxcan_t *dev, uint8_t bank, uint32_t id, uint32_t mask, uint8_t flags,
                        bool match_rtr, uint8_t fifo)
{
    if (dev == NULL || dev->regs == NULL) {
        return FW_EFAULT;
    }
    if (bank >= BXCAN_FILTER_BANKS || fifo >= BXCAN_RX_FIFOS ||
        (flags & ~(HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_RTR)) || !id_fits(id, flags) ||
        !id_fits(mask, flags)) {
        return FW_EINVAL;
    }
    uint32_t fr1 = id_reg(id, flags);
    uint32_t fr2 = id_reg(mask, (uint8_t)(flags & HAL_CAN_FLAG_EXT)) | BXCAN_ID_IDE |
                   (match_rtr ? BXCAN_ID_RTR : 0u);
    filter_write(dev->regs, bank, false, fifo, fr1, fr2);
    return FW_OK;
}

int hal_can_filter_list(bxcan_t *dev, uint8_t bank, uint32_t id1, uint32_t id2, uint8_t flags,
                        uint8_t fifo)
{
    if (dev == NULL || dev->regs == NULL) {
        return FW_EFAULT;
    }
    if (bank >= BXCAN_FILTER_BANKS || fifo >= BXCAN_RX_FIFOS || (flags & ~HAL_CAN_FLAG_EXT) ||
        !id_fits(id1, flags) || !id_fits(id2, flags)) {
        return FW_EINVAL;
    }
    filter_write(dev->regs, bank, true, fifo, id_reg(id1, flags), id_reg(id2, flags));
    return FW_OK;
}

int hal_can_filter_disable(bxcan_t *dev, uint8_t bank)
{
    if (dev == NULL || dev->regs == NULL) {
        return FW_EFAULT;
    }
    if (bank >= BXCAN_FILTER_BANKS) {
        return FW_EINVAL;
    }
    dev->regs->FMR |= BXCAN_FMR_FINIT;
    dev->regs->FA1R &= ~(1u << bank);
    dev->regs->FMR &= ~BXCAN_FMR_FINIT;
    return FW_OK;
}

int bxcan_fmi_to_bank(const bxcan_t *dev, uint8_t fifo, uint8_t fmi, uint8_t *bank, uint8_t *entry)
{
    if (dev == NULL || dev->regs == NULL || bank == NULL || entry == NULL) {
        return FW_EFAULT;
    }
    if (fifo >= BXCAN_RX_FIFOS) {
        return FW_EINVAL;
    }
    const volatile bxcan_regs_t *r = dev->regs;
    uint32_t ffa = r->FFA1R;
    uint32_t fs = r->FS1R;
    uint32_t fm = r->FM1R;
    uint32_t banks = (r->FMR & BXCAN_FMR_CAN2SB_MASK) >> BXCAN_FMR_CAN2SB_SHIFT;
    if (banks > BXCAN_FILTER_BANKS) {
        banks = BXCAN_FILTER_BANKS;
    }
    uint32_t first = 0u;
    for (uint32_t b = 0; b < banks; b++) {
        if (((ffa >> b) & 1u) != fifo) {
            continue;
        }
        /* Numbers per bank: 32-bit mask 1, 32-bit list 2, 16-bit mask 2, 16-bit list 4. */
        uint32_t n = ((fs >> b) & 1u) ? 1u : 2u;
        if (((fm >> b) & 1u) != 0u) {
            n *= 2u;
        }
        if (fmi < first + n) {
            *bank = (uint8_t)b;
            *entry = (uint8_t)(fmi - first);
            return FW_OK;
        }
        first += n;
    }
    return FW_ENOENT;
}

int hal_can_send(bxcan_t *dev, const hal_can_frame_t *frame, uint8_t *mailbox)
{
    if (dev == NULL || dev->regs == NULL || frame == NULL) {
        return FW_EFAULT;
    }
    if (frame->dlc > HAL_CAN_MAX_DLC || (frame->flags & ~(HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_RTR)) ||
        !id_fits(frame->id, frame->flags)) {
        return FW_EINVAL;
    }
    if (!dev->started) {
        return FW_EPERM;
    }
    volatile bxcan_regs_t *r = dev->regs;
    if ((r->ESR & BXCAN_ESR_BOFF) != 0u) {
        return FW_EIO;
    }
    uint32_t tsr = r->TSR;
    uint8_t m = 0;
    while (m < BXCAN_TX_MAILBOXES && !(tsr & BXCAN_TSR_TME(m))) {
        m++;
    }
    if (m == BXCAN_TX_MAILBOXES) {
        return FW_EAGAIN;
    }
    const uint8_t *d = frame->data;
    r->tx[m].TDTR = frame->dlc;
    r->tx[m].TDLR =
        (uint32_t)d[0] | ((uint32_t)d[1] << 8) | ((uint32_t)d[2] << 16) | ((uint32_t)d[3] << 24);
    r->tx[m].TDHR =
        (uint32_t)d[4] | ((uint32_t)d[5] << 8) | ((uint32_t)d[6] << 16) | ((uint32_t)d[7] << 24);
    /* The request bit goes last, with the identifier, in one write. */
    r->tx[m].TIR = id_reg(frame->id, frame->flags) | BXCAN_ID_TXRQ;
    if (mailbox != NULL) {
        *mailbox = m;
    }
    return FW_OK;
}

int hal_can_tx_poll(bxcan_t *dev, uint8_t *done_mask, uint8_t *failed_mask)
{
    if (dev == NULL || dev->regs == NULL) {
        return FW_EFAULT;
    }
    uint32_t tsr = dev->regs->TSR;
    uint8_t done = 0;
    uint8_t failed = 0;
    uint32_t clear = 0;
    for (uint8_t m = 0; m < BXCAN_TX_MAILBOXES; m++) {
        if (!(tsr & BXCAN_TSR_RQCP(m))) {
            continue;
        }
        if ((tsr & BXCAN_TSR_TXOK(m)) != 0u) {
            done |= (uint8_t)(1u << m);
            dev->tx_ok++;
        } else {
            failed |= (uint8_t)(1u << m);
            dev->tx_failed++;
        }
        /* Writing RQCP clears RQCP, TXOK, ALST and TERR of that mailbox. */
        clear |= BXCAN_TSR_RQCP(m);
    }
    if (clear != 0u) {
        dev->regs->TSR = clear;
    }
    if (done_mask != NULL) {
        *done_mask = done;
    }
    if (failed_mask != NULL) {
        *failed_mask = failed;
    }
    return FW_OK;
}

int hal_can_tx_abort(bxcan_t *dev, uint8_t mailbox)
{
    if (dev == NULL || dev->regs == NULL) {
        return FW_EFAULT;
    }
    if (mailbox >= BXCAN_TX_MAILBOXES) {
        return FW_EINVAL;
    }
    if ((dev->regs->TSR & BXCAN_TSR_TME(mailbox)) != 0u) {
        return FW_EALREADY;
    }
    dev->regs->TSR = BXCAN_TSR_ABRQ(mailbox);
    return FW_OK;
}

int hal_can_recv(bxcan_t *dev, uint8_t fifo, hal_can_frame_t *frame, uint8_t *filter_index)
{
    if (dev == NULL || dev->regs == NULL || frame == NULL) {
        return FW_EFAULT;
    }
    if (fifo >= BXCAN_RX_FIFOS) {
        return FW_EINVAL;
    }
    volatile bxcan_regs_t *r = dev->regs;
    uint32_t rfr = r->RFR[fifo];
    uint32_t clear_ovr = rfr & BXCAN_RFR_FOVR;
    if (clear_ovr != 0u) {
        dev->rx_overruns++;
    }
    if ((rfr & BXCAN_RFR_FMP_MASK) == 0u) {
        if (clear_ovr != 0u) {
            r->RFR[fifo] = BXCAN_RFR_FOVR;
        }
        return FW_EAGAIN;
    }
    uint32_t rir = r->rx[fifo].RIR;
    uint32_t rdtr = r->rx[fifo].RDTR;
    uint32_t lo = r->rx[fifo].RDLR;
    uint32_t hi = r->rx[fifo].RDHR;
    /* Release the output mailbox and clear a seen overrun in one write; FULL
     * is written 0 so it is left alone (it clears on a written 1). */
    r->RFR[fifo] = BXCAN_RFR_RFOM | clear_ovr;

    uint8_t flags = 0;
    if ((rir & BXCAN_ID_IDE) != 0u) {
        flags |= HAL_CAN_FLAG_EXT;
        frame->id = rir >> BXCAN_ID_EXID_SHIFT;
    } else {
        frame->id = rir >> BXCAN_ID_STID_SHIFT;
    }
    if ((rir & BXCAN_ID_RTR) != 0u) {
        flags |= HAL_CAN_FLAG_RTR;
    }
    frame->flags = flags;
    uint8_t dlc = (uint8_t)(rdtr & BXCAN_DTR_DLC_MASK);
    frame->dlc = dlc > HAL_CAN_MAX_DLC ? (uint8_t)HAL_CAN_MAX_DLC : dlc;
    uint8_t n = (flags & HAL_CAN_FLAG_RTR) ? 0u : frame->dlc;
    for (uint8_t i = 0; i < 8u; i++) {
        uint32_t word = i < 4u ? lo : hi;
        frame->data[i] = (uint8_t)(i < n ? word >> (8u * (i & 3u)) : 0u);
    }
    if (filter_index != NULL) {
        *filter_index = (uint8_t)((rdtr & BXCAN_RDTR_FMI_MASK) >> BXCAN_RDTR_FMI_SHIFT);
    }
    dev->rx_frames++;
    return FW_OK;
}

int hal_can_status(bxcan_t *dev, hal_can_status_t *status)
{
    if (dev == NULL || dev->regs == NULL || status == NULL) {
        return FW_EFAULT;
    }
    uint32_t esr = dev->regs->ESR;
    hal_can_state_t state = HAL_CAN_ERROR_ACTIVE;
    if ((esr & BXCAN_ESR_BOFF) != 0u) {
        state = HAL_CAN_BUS_OFF;
    } else if ((esr & BXCAN_ESR_EPVF) != 0u) {
        state = HAL_CAN_ERROR_PASSIVE;
    } else if ((esr & BXCAN_ESR_EWGF) != 0u) {
        state = HAL_CAN_ERROR_WARNING;
    } else {
        /* error-active */
    }
    *status = (hal_can_status_t){
        .state = state,
        .tec = (uint8_t)(esr >> BXCAN_ESR_TEC_SHIFT),
        .rec = (uint8_t)(esr >> BXCAN_ESR_REC_SHIFT),
        .lec = (hal_can_lec_t)((esr & BXCAN_ESR_LEC_MASK) >> BXCAN_ESR_LEC_SHIFT),
        .tx_ok = dev->tx_ok,
        .tx_failed = dev->tx_failed,
        .rx_frames = dev->rx_frames,
        .rx_overruns = dev->rx_overruns,
    };
    /* Re-arm: LEC is the only writable field of ESR. */
    dev->regs->ESR = BXCAN_ESR_LEC_MASK;
    return FW_OK;
}
