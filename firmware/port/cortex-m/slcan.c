/*
 * Serial-line CAN codec: see slcan.h for the protocol subset and the rules
 * for dropped lines.
 */
#include "slcan.h"

#define STD_FRAME_HEADER 5u /* 't', three identifier digits, DLC */
#define BITRATE_CODE_MAX 8u

static const char hex_digits[16] = {'0', '1', '2', '3', '4', '5', '6', '7',
                                    '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

void slcan_init(slcan_t *s)
{
    if (s != NULL) {
        *s = (slcan_t){.bitrate_code = BITRATE_CODE_MAX};
    }
}

static int hex_value(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

/* n hex digits of p as a number, or -1. */
static int32_t hex_field(const char *p, uint8_t n)
{
    int32_t v = 0;
    for (uint8_t i = 0; i < n; i++) {
        int d = hex_value(p[i]);
        if (d < 0) {
            return -1;
        }
        v = (v << 4) | d;
    }
    return v;
}

static slcan_event_t drop(slcan_t *s, slcan_err_t why)
{
    if (s->err[why] != UINT32_MAX) {
        s->err[why]++;
    }
    return SLCAN_EV_ERROR;
}

static slcan_event_t decode_frame(slcan_t *s, hal_can_frame_t *frame)
{
    if (s->len < STD_FRAME_HEADER) {
        return drop(s, SLCAN_ERR_CORRUPT);
    }
    const int32_t id = hex_field(&s->line[1], 3u);
    const int32_t dlc = hex_field(&s->line[4], 1u);
    if (id < 0 || id > (int32_t)HAL_CAN_STD_ID_MAX || dlc < 0 || dlc > (int32_t)HAL_CAN_MAX_DLC ||
        s->len != STD_FRAME_HEADER + 2u * (uint32_t)dlc) {
        return drop(s, SLCAN_ERR_CORRUPT);
    }
    hal_can_frame_t f = {.id = (uint32_t)id, .dlc = (uint8_t)dlc};
    for (uint8_t i = 0; i < (uint8_t)dlc; i++) {
        const int32_t b = hex_field(&s->line[STD_FRAME_HEADER + 2u * i], 2u);
        if (b < 0) {
            return drop(s, SLCAN_ERR_CORRUPT);
        }
        f.data[i] = (uint8_t)b;
    }
    if (!s->open) {
        return drop(s, SLCAN_ERR_CLOSED);
    }
    if (frame != NULL) {
        *frame = f;
    }
    s->frames++;
    return SLCAN_EV_FRAME;
}

static slcan_event_t decode_line(slcan_t *s, hal_can_frame_t *frame)
{
    const char cmd = s->line[0];
    switch (cmd) {
    case 't':
        return decode_frame(s, frame);
    case 'T':
    case 'r':
    case 'R':
        return drop(s, SLCAN_ERR_REFUSED);
    case 'O':
        if (s->len != 1u) {
            return drop(s, SLCAN_ERR_CORRUPT);
        }
        if (s->open) {
            return drop(s, SLCAN_ERR_COMMAND);
        }
        s->open = true;
        return SLCAN_EV_OK;
    case 'C':
        if (s->len != 1u) {
            return drop(s, SLCAN_ERR_CORRUPT);
        }
        s->open = false;
        return SLCAN_EV_OK;
    case 'S':
        if (s->len != 2u || s->line[1] < '0' || s->line[1] > (char)('0' + BITRATE_CODE_MAX)) {
            return drop(s, SLCAN_ERR_CORRUPT);
        }
        if (s->open) {
            return drop(s, SLCAN_ERR_COMMAND);
        }
        s->bitrate_code = (uint8_t)(s->line[1] - '0');
        return SLCAN_EV_OK;
    default:
        return drop(s, SLCAN_ERR_COMMAND);
    }
}

slcan_event_t slcan_rx_byte(slcan_t *s, uint8_t c, hal_can_frame_t *frame)
{
    if (s == NULL) {
        return SLCAN_EV_NONE;
    }
    if (c == (uint8_t)'\n') {
        return SLCAN_EV_NONE;
    }
    if (c != (uint8_t)'\r') {
        if (s->len < SLCAN_LINE_MAX) {
            s->line[s->len] = (char)c;
            s->len++;
        } else {
            s->overlong = true;
        }
        return SLCAN_EV_NONE;
    }
    slcan_event_t ev = SLCAN_EV_NONE;
    if (s->overlong) {
        ev = drop(s, SLCAN_ERR_OVERLONG);
    } else if (s->len > 0u) {
        ev = decode_line(s, frame);
    } else {
        /* an empty line: nothing */
    }
    s->len = 0u;
    s->overlong = false;
    return ev;
}

uint32_t slcan_errors(const slcan_t *s)
{
    if (s == NULL) {
        return 0u;
    }
    uint32_t sum = 0u;
    for (int i = 0; i < (int)SLCAN_ERR_COUNT; i++) {
        sum = s->err[i] > UINT32_MAX - sum ? UINT32_MAX : sum + s->err[i];
    }
    return sum;
}

size_t slcan_format(const hal_can_frame_t *frame, char *out, size_t cap)
{
    if (frame == NULL || out == NULL || cap < SLCAN_FRAME_LINE_MAX || frame->flags != 0u ||
        frame->id > HAL_CAN_STD_ID_MAX || frame->dlc > HAL_CAN_MAX_DLC) {
        return 0u;
    }
    size_t k = 0u;
    out[k] = 't';
    k++;
    out[k] = hex_digits[(frame->id >> 8) & 0xFu];
    k++;
    out[k] = hex_digits[(frame->id >> 4) & 0xFu];
    k++;
    out[k] = hex_digits[frame->id & 0xFu];
    k++;
    out[k] = (char)('0' + frame->dlc);
    k++;
    for (uint8_t i = 0; i < frame->dlc; i++) {
        out[k] = hex_digits[frame->data[i] >> 4];
        k++;
        out[k] = hex_digits[frame->data[i] & 0xFu];
        k++;
    }
    out[k] = '\r';
    k++;
    return k;
}
