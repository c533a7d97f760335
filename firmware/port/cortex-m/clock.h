/*
 * System clock set-up for the STM32F4 image: 8 MHz crystal (HSE) through the
 * PLL to 168 MHz, APB1 42 MHz, APB2 84 MHz, five flash wait states. If the
 * crystal or the PLL does not report ready within a bounded number of polls
 * the core stays on the 16 MHz internal oscillator and clock_init() says so.
 * 168 MHz needs the regulator in scale 1, which is the reset value of
 * PWR_CR.VOS on the STM32F405/407, so it is not written.
 */
#ifndef OWMR_CLOCK_H
#define OWMR_CLOCK_H

#include <stdint.h>

#define CLOCK_HSE_HZ 8000000u
#define CLOCK_HSI_HZ 16000000u
#define CLOCK_SYSCLK_HZ 168000000u
#define CLOCK_READY_POLLS 200000u

typedef struct {
    uint32_t sysclk_hz; /* core and SysTick clock */
    uint32_t pclk1_hz;  /* APB1: bxCAN */
} clock_info_t;

/**
 * @return FW_OK on 168 MHz; FW_ETIMEDOUT when HSE or the PLL did not become
 *         ready (then *info describes the 16 MHz HSI fallback).
 */
int clock_init(clock_info_t *info);

/** Enables the CAN1 clock and routes PB8 (RX) / PB9 (TX) to CAN1 (AF9). */
void clock_enable_can1(void);

#endif /* OWMR_CLOCK_H */
