/**
 * @file slcan.h
 * @brief Serial-line CAN (LAWICEL / slcan ASCII): the codec, without I/O.
 *
 * A byte stream from the host goes through slcan_rx_byte() one byte at a
 * time; a line ends in '\r'. Frames travel as `tIIIL` followed by L data
 * bytes in hex (11-bit identifier IIL, DLC L 0..8), both ways; slcan_format()
 * writes such a line. Commands the Linux slcand sends are understood:
 *
 *   O      open the channel (frames pass only while open)   -> '\r'
 *   C      close it                                          -> '\r'
 *   S0..S8 CAN bit rate code, only while closed              -> '\r'
 *
 * Everything else is answered with '\a' (error) and counted: extended and
 * remote frames (`T`, `R`, `r`) are refused, a frame while closed, an unknown
 * or untimely command, and a line that is corrupt (bad hex, wrong length,
 * identifier above 0x7FF, DLC above 8) or overlong (more than
 * SLCAN_LINE_MAX characters before its '\r'). The line buffer is bounded: an
 * overlong line is discarded up to the next '\r', where decoding starts
 * afresh, so no input can stall or overflow the decoder. Empty lines and '\n'
 * are ignored (terminals send "\r\n"). Accepted frames are not acknowledged
 * (LAWICEL's "z\r"): the kernel's slcan driver does not wait for it.
 */
#ifndef OWMR_SLCAN_H
#define OWMR_SLCAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal_can.h"

/** Longest line kept, without its '\r' (an extended frame needs 26). */
#define SLCAN_LINE_MAX 32u
/** Longest line slcan_format() writes, with its '\r'. */
#define SLCAN_FRAME_LINE_MAX 22u
/** Reply bytes. */
#define SLCAN_OK '\r'
#define SLCAN_ERROR '\a'

/** What a byte completed. */
typedef enum {
    SLCAN_EV_NONE = 0, /**< Inside a line, or an empty line. */
    SLCAN_EV_FRAME,    /**< A data frame, written to *frame (only while open). */
    SLCAN_EV_OK,       /**< A command was carried out: answer SLCAN_OK. */
    SLCAN_EV_ERROR     /**< A line was refused or dropped and counted: answer SLCAN_ERROR. */
} slcan_event_t;

/** Why a line was dropped, indexes of slcan_t.err. */
typedef enum {
    SLCAN_ERR_CORRUPT = 0, /**< Bad character, length, identifier or DLC. */
    SLCAN_ERR_OVERLONG,    /**< More than SLCAN_LINE_MAX characters before '\r'. */
    SLCAN_ERR_REFUSED,     /**< Extended (`T`) or remote (`r`, `R`) frame. */
    SLCAN_ERR_CLOSED,      /**< A frame while the channel is closed. */
    SLCAN_ERR_COMMAND,     /**< Unknown command, or O/S while open. */
    SLCAN_ERR_COUNT
} slcan_err_t;

/** Decoder state. */
typedef struct {
    char line[SLCAN_LINE_MAX];     /**< The line so far. */
    uint8_t len;                   /**< Characters in line. */
    bool overlong;                 /**< Discarding up to the next '\r'. */
    bool open;                     /**< Channel open (O). */
    uint8_t bitrate_code;          /**< Last S code (0..8); 8 (1 Mbit/s) until set. */
    uint32_t frames;               /**< Frames decoded. */
    uint32_t err[SLCAN_ERR_COUNT]; /**< Dropped lines per reason, saturating. */
} slcan_t;

/** Closed channel, empty line, counters 0. */
void slcan_init(slcan_t *s);

/**
 * Feeds one received byte.
 * @param frame Receives the frame on SLCAN_EV_FRAME (flags 0, data past dlc 0).
 */
slcan_event_t slcan_rx_byte(slcan_t *s, uint8_t c, hal_can_frame_t *frame);

/** Sum of the drop counters. */
uint32_t slcan_errors(const slcan_t *s);

/**
 * Writes frame as `tIIIL<data>\r` (upper-case hex) into out.
 * @return its length, or 0 if the frame is extended, remote, wider than 11
 *         bits or longer than 8 bytes, or cap < SLCAN_FRAME_LINE_MAX.
 */
size_t slcan_format(const hal_can_frame_t *frame, char *out, size_t cap);

#endif /* OWMR_SLCAN_H */
