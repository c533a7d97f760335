/**
 * @file boot_config.h
 * @brief The boot configuration sector: the node's options in flash.
 *
 * The image reads its options at boot from BOOT_CONFIG_ADDR (0x080E0000,
 * the STM32F405's last 128 KiB sector, 11), written by a flasher or by
 * qemu's `-device loader` (tools/owmr/mcu.py config_blob()). Layout, all
 * little-endian:
 *
 *   offset  size  field
 *   0       4     magic 0x434D574F ("OWMC")
 *   4       2     layout version, 1
 *   6       2     payload length L (30 for version 1)
 *   8       L     payload, the options as owmr-fw takes them:
 *                   +0  u8   node id, 1..15
 *                   +1  u8   mode: 0 realtime, 1 lockstep
 *                   +2  u16  rate, 1..1000 Hz
 *                   +4  u8   controller: 0 bls, 1 pid
 *                   +5  u8   autostart: 0 or 1
 *                   +6  u32  cmd-timeout ms, 1..3600000
 *                   +10 u32  fb-timeout ms, 1..3600000
 *                   +14 u32  heartbeat ms, 1..65535
 *                   +18 u32  e2e-resync ms, 0..3600000
 *                   +22 i32  stop-decel, Q16.16 rad/s^2, (0, 1000]
 *                   +26 i16  telemetry-every, 0..1000 or -1 (default)
 *                   +28 i16  status-every, 1..1000 or -1 (default)
 *   8+L     4     CRC-32 (IEEE 802.3, reflected, init and xorout 0xFFFFFFFF)
 *                 over bytes 0 .. 8+L-1
 *
 * Any mismatch (erased flash reads 0xFF: no magic; another version or length;
 * a CRC error; an option out of range) gives node_default_options() and a
 * status saying why (boot_config_status_t), which main.c keeps in a variable
 * and reports with an EMCY at boot (docs/firmware-image.md).
 */
#ifndef OWMR_BOOT_CONFIG_H
#define OWMR_BOOT_CONFIG_H

#include <stddef.h>
#include <stdint.h>

#include "node.h"

#define BOOT_CONFIG_ADDR 0x080E0000u
#define BOOT_CONFIG_MAGIC 0x434D574Fu
#define BOOT_CONFIG_VERSION 1u
#define BOOT_CONFIG_PAYLOAD_LEN 30u
#define BOOT_CONFIG_HEADER_LEN 8u
#define BOOT_CONFIG_LEN (BOOT_CONFIG_HEADER_LEN + BOOT_CONFIG_PAYLOAD_LEN + 4u)

/** Outcome of reading the sector. */
typedef enum {
    BOOT_CONFIG_OK = 0,     /**< Options taken from the sector. */
    BOOT_CONFIG_NONE,       /**< No magic (erased or never written): defaults. */
    BOOT_CONFIG_BAD_LAYOUT, /**< Unknown layout version or payload length: defaults. */
    BOOT_CONFIG_CRC,        /**< CRC mismatch: defaults. */
    BOOT_CONFIG_RANGE,      /**< An option out of range: defaults. */
} boot_config_status_t;

/** CRC-32 (IEEE) of len bytes. */
uint32_t boot_config_crc32(const uint8_t *data, size_t len);

/**
 * Decodes a blob of len bytes (at most the sector) into *o. On anything but
 * BOOT_CONFIG_OK *o holds node_default_options().
 */
boot_config_status_t boot_config_parse(const uint8_t *blob, size_t len, node_options_t *o);

#endif /* OWMR_BOOT_CONFIG_H */
