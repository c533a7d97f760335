/**
 * @file hal_can.h
 * @brief The CAN interface of the Cortex-M port, implemented by the bxCAN
 *        driver (bxcan.h).
 *
 * Classic CAN 2.0 frames only. Every function returns FW_OK (0) or a negative
 * FW_E* code from fw_err.h; none of them blocks longer than the polling limit
 * given at init, so a missing transceiver or a dead bus ends in
 * FW_ETIMEDOUT instead of a hang.
 */
#ifndef OWMR_HAL_CAN_H
#define OWMR_HAL_CAN_H

#include <stdbool.h>
#include <stdint.h>

#define HAL_CAN_MAX_DLC 8u
#define HAL_CAN_STD_ID_MAX 0x7FFu
#define HAL_CAN_EXT_ID_MAX 0x1FFFFFFFu

#define HAL_CAN_FLAG_EXT 0x01u /**< 29-bit identifier. */
#define HAL_CAN_FLAG_RTR 0x02u /**< Remote frame (no data bytes are sent). */

/** One classic CAN frame. */
typedef struct {
    uint32_t id;     /**< 11-bit or, with HAL_CAN_FLAG_EXT, 29-bit identifier. */
    uint8_t dlc;     /**< 0..8 data bytes. */
    uint8_t flags;   /**< HAL_CAN_FLAG_* bits. */
    uint8_t data[8]; /**< Payload; bytes past dlc are 0 on receive. */
} hal_can_frame_t;

/** Fault confinement state (ISO 11898-1). */
typedef enum {
    HAL_CAN_ERROR_ACTIVE = 0, /**< TEC and REC < 96. */
    HAL_CAN_ERROR_WARNING,    /**< TEC or REC >= 96. */
    HAL_CAN_ERROR_PASSIVE,    /**< TEC or REC > 127. */
    HAL_CAN_BUS_OFF,          /**< TEC > 255: the node no longer takes part in bus traffic. */
    HAL_CAN_STATE_COUNT
} hal_can_state_t;

/** Last error code as the controller reports it (bxCAN ESR.LEC). */
typedef enum {
    HAL_CAN_LEC_NONE = 0,
    HAL_CAN_LEC_STUFF,
    HAL_CAN_LEC_FORM,
    HAL_CAN_LEC_ACK,
    HAL_CAN_LEC_BIT_RECESSIVE,
    HAL_CAN_LEC_BIT_DOMINANT,
    HAL_CAN_LEC_CRC,
    HAL_CAN_LEC_UNCHANGED /**< No new error since the last hal_can_status() call. */
} hal_can_lec_t;

/** Error counters and driver statistics. */
typedef struct {
    hal_can_state_t state; /**< Fault confinement state. */
    uint8_t tec;           /**< Transmit error counter (bus-off holds it at its last value). */
    uint8_t rec;           /**< Receive error counter. */
    hal_can_lec_t lec;     /**< Last error code since the previous call. */
    uint32_t tx_ok;        /**< Frames whose transmission completed. */
    uint32_t tx_failed;    /**< Requests that ended in arbitration loss, error or abort. */
    uint32_t rx_frames;    /**< Frames read out of the receive FIFOs. */
    uint32_t rx_overruns;  /**< Frames the hardware dropped because a FIFO was full. */
} hal_can_status_t;

#endif /* OWMR_HAL_CAN_H */
