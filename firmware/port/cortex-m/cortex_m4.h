/*
 * Cortex-M4 core peripherals used by the port: SCB (VTOR), SysTick and the
 * NVIC, as register-block structs at their architectural addresses
 * (ARMv7-M Architecture Reference Manual, B3.2).
 */
#ifndef OWMR_CORTEX_M4_H
#define OWMR_CORTEX_M4_H

#include <stdint.h>

typedef struct {
    volatile uint32_t CPUID;   /* 0x00 */
    volatile uint32_t ICSR;    /* 0x04 */
    volatile uint32_t VTOR;    /* 0x08 */
    volatile uint32_t AIRCR;   /* 0x0C */
    volatile uint32_t SCR;     /* 0x10 */
    volatile uint32_t CCR;     /* 0x14 */
    volatile uint8_t SHPR[12]; /* 0x18: system handler priorities, exceptions 4..15 */
    volatile uint32_t SHCSR;   /* 0x24 */
} scb_regs_t;

typedef struct {
    volatile uint32_t CSR;   /* 0x00 control and status */
    volatile uint32_t RVR;   /* 0x04 reload value (24 bits) */
    volatile uint32_t CVR;   /* 0x08 current value */
    volatile uint32_t CALIB; /* 0x0C calibration */
} systick_regs_t;

typedef struct {
    volatile uint32_t ISER[8]; /* 0x000 set-enable */
    uint32_t reserved0[24];
    volatile uint32_t ICER[8]; /* 0x080 clear-enable */
    uint32_t reserved1[24];
    volatile uint32_t ISPR[8]; /* 0x100 set-pending */
    uint32_t reserved2[24];
    volatile uint32_t ICPR[8]; /* 0x180 clear-pending */
    uint32_t reserved3[56];
    volatile uint8_t IPR[240]; /* 0x300 priorities, one byte per line */
} nvic_regs_t;

#define SCB ((scb_regs_t *)0xE000ED00u)
#define SYSTICK ((systick_regs_t *)0xE000E010u)
#define NVIC ((nvic_regs_t *)0xE000E100u)

#define SYSTICK_CSR_ENABLE (1u << 0)
#define SYSTICK_CSR_TICKINT (1u << 1)
#define SYSTICK_CSR_CLKSOURCE (1u << 2) /* 1 = processor clock */
#define SYSTICK_CSR_COUNTFLAG (1u << 16)
#define SYSTICK_RVR_MAX 0x00FFFFFFu

/* Exception 15 (SysTick) priority sits in SHPR[15 - 4]. */
#define SCB_SHPR_SYSTICK 11

static inline void nvic_enable_irq(uint32_t irqn)
{
    NVIC->ISER[irqn >> 5] = 1u << (irqn & 31u);
}
static inline void nvic_set_priority(uint32_t irqn, uint8_t prio)
{
    NVIC->IPR[irqn] = prio;
}

#endif /* OWMR_CORTEX_M4_H */
