/*
 * The independent watchdog (IWDG, 0x40003000), clocked by the ~32 kHz LSI.
 * Once started it cannot be stopped; only a reset does. iwdg_start() picks
 * prescaler /32 (about 1 ms per count) and a reload of timeout_ms, clamped
 * to 1..4095 ms. The LSI spreads 17..47 kHz over parts and temperature, so
 * the real timeout is 0.68 to 1.9 times the nominal one: callers choose a
 * nominal timeout whose lower end still covers several refresh periods.
 * On qemu's netduinoplus2 the IWDG is an unimplemented device: writes are
 * ignored and nothing resets.
 */
#ifndef OWMR_IWDG_H
#define OWMR_IWDG_H

#include <stdint.h>

/** Starts the watchdog with a nominal timeout; bounded waits only. */
void iwdg_start(uint32_t timeout_ms);

/** Reloads the counter. */
void iwdg_refresh(void);

#endif /* OWMR_IWDG_H */
