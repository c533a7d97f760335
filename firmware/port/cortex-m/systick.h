/*
 * SysTick as the control timer: an interrupt every 1 / tick_hz seconds from
 * the processor clock, at the lowest exception priority so CAN interrupts,
 * if enabled, preempt it.
 */
#ifndef OWMR_SYSTICK_H
#define OWMR_SYSTICK_H

#include <stdint.h>

/** Reload value for a tick rate, or 0 if it does not fit SysTick's 24 bits. */
uint32_t systick_reload(uint32_t core_hz, uint32_t tick_hz);

/** Starts SysTick. FW_OK, or FW_EINVAL if the rate is 0 or does not fit. */
int systick_init(uint32_t core_hz, uint32_t tick_hz);

#endif /* OWMR_SYSTICK_H */
