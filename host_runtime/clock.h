/*
 * Monotonic time for the owmr host programs: CLOCK_MONOTONIC, which neither
 * jumps with the wall clock nor stops while the process is scheduled out.
 * The zero is arbitrary (boot); only differences mean something.
 */
#ifndef OWMR_HOST_CLOCK_H
#define OWMR_HOST_CLOCK_H

#include <stdint.h>

/* Microseconds. */
uint64_t mono_us(void);

/* Milliseconds, modulo 2^32 (wraps after 49.7 days, as the nodes' uint32_t timestamps). */
uint32_t mono_ms(void);

/* Seconds, with nanosecond resolution. */
double mono_s(void);

#endif /* OWMR_HOST_CLOCK_H */
