/*
 * Boot configuration sector: see boot_config.h for the layout.
 */
#include "boot_config.h"

#include "fw_err.h"

uint32_t boot_config_crc32(const uint8_t *data, size_t len)
{
    /* Bitwise, reflected polynomial 0xEDB88320: 60 bytes of code, no table. */
    uint32_t crc = 0xFFFFFFFFu;
    for (size_t i = 0; i < len; i++) {
        crc ^= data[i];
        for (int b = 0; b < 8; b++) {
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
        }
    }
    return crc ^ 0xFFFFFFFFu;
}

static uint32_t le(const uint8_t *p, int n)
{
    uint32_t v = 0u;
    for (int i = n - 1; i >= 0; i--) {
        v = (v << 8) | p[i];
    }
    return v;
}

static boot_config_status_t defaults(node_options_t *o, boot_config_status_t st)
{
    node_default_options(o);
    return st;
}

boot_config_status_t boot_config_parse(const uint8_t *blob, size_t len, node_options_t *o)
{
    if (blob == NULL || len < BOOT_CONFIG_HEADER_LEN || le(blob, 4) != BOOT_CONFIG_MAGIC) {
        return defaults(o, BOOT_CONFIG_NONE);
    }
    if (le(&blob[4], 2) != BOOT_CONFIG_VERSION || le(&blob[6], 2) != BOOT_CONFIG_PAYLOAD_LEN ||
        len < BOOT_CONFIG_LEN) {
        return defaults(o, BOOT_CONFIG_BAD_LAYOUT);
    }
    const size_t body = BOOT_CONFIG_HEADER_LEN + BOOT_CONFIG_PAYLOAD_LEN;
    if (boot_config_crc32(blob, body) != le(&blob[body], 4)) {
        return defaults(o, BOOT_CONFIG_CRC);
    }
    const uint8_t *p = &blob[BOOT_CONFIG_HEADER_LEN];
    const uint8_t mode = p[1];
    const uint8_t ctrl = p[4];
    const uint8_t autostart = p[5];
    node_options_t v = {
        .node_id = p[0],
        .lockstep = mode == 1u,
        .rate_hz = (uint16_t)le(&p[2], 2),
        .controller = ctrl == 1u ? MOTION_CTRL_PID : MOTION_CTRL_BLS,
        .autostart = autostart == 1u,
        .cmd_timeout_ms = le(&p[6], 4),
        .fb_timeout_ms = le(&p[10], 4),
        .heartbeat_ms = le(&p[14], 4),
        .e2e_resync_ms = le(&p[18], 4),
        .stop_decel = (fx_t)le(&p[22], 4),
        .telemetry_every = (int16_t)le(&p[26], 2),
        .status_every = (int16_t)le(&p[28], 2),
    };
    node_config_t c;
    if (mode > 1u || ctrl > 1u || autostart > 1u || node_config_from_options(&c, &v) != FW_OK) {
        return defaults(o, BOOT_CONFIG_RANGE);
    }
    *o = v;
    return BOOT_CONFIG_OK;
}
