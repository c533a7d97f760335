/* Monotonic time for the owmr host programs. */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE
#endif
#include "clock.h"

#include <time.h>

static struct timespec now(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts;
}

uint64_t mono_us(void)
{
    const struct timespec ts = now();
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

uint32_t mono_ms(void)
{
    const struct timespec ts = now();
    return (uint32_t)((uint64_t)ts.tv_sec * 1000u + (uint64_t)ts.tv_nsec / 1000000u);
}

double mono_s(void)
{
    const struct timespec ts = now();
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}
