/*
 * System clock set-up for the STM32F4 image: 8 MHz crystal (HSE) through the
 * PLL to 168 MHz, APB1 42 MHz, APB2 84 MHz, five flash wait states. If the
 * crystal or the PLL does not report ready within a bounded number of polls
 * the core stays on the 16 MHz internal oscillator and clock_init() says so.
 * 168 MHz needs the regulator in scale 1, which is the reset value of
 * PWR_CR.VOS on the STM32F405/407, so it is not written.
 *
 * The frequencies clock_init() reports are read back from the RCC registers
 * (clock_from_regs()), not assumed from the path taken: a partly applied set-up
 * (prescalers written, switch to the PLL refused) is described as it is, so
 * the CAN bit timing and the USART baud rate follow the real bus clocks.
 *
 * An RCC whose CR reads 0 is no STM32F4: on the chip HSION and HSIRDY are 1
 * from reset on (RM0090 7.3.1, reset value 0x0000 XX83), because the core
 * runs from HSI. qemu's netduinoplus2 has no RCC model (its registers read 0)
 * and clocks the core and SysTick at 168 MHz; clock_init() recognises that
 * case (CLOCK_SRC_EMULATED) and reports the machine's 168 MHz, so SysTick
 * and the millisecond clock are right under the emulator too.
 */
#ifndef OWMR_CLOCK_H
#define OWMR_CLOCK_H

#include <stdint.h>

#define CLOCK_HSE_HZ 8000000u
#define CLOCK_HSI_HZ 16000000u
#define CLOCK_SYSCLK_HZ 168000000u
#define CLOCK_READY_POLLS 200000u

/** Where SYSCLK comes from. */
typedef enum {
    CLOCK_SRC_HSI = 0,  /**< Internal 16 MHz oscillator (reset state, fallback). */
    CLOCK_SRC_HSE,      /**< Crystal directly. */
    CLOCK_SRC_PLL,      /**< PLL (168 MHz from the 8 MHz crystal). */
    CLOCK_SRC_EMULATED, /**< RCC reads 0: an emulator without an RCC model at 168 MHz. */
} clock_src_t;

typedef struct {
    clock_src_t source;
    uint32_t sysclk_hz; /* core and SysTick clock */
    uint32_t pclk1_hz;  /* APB1: bxCAN */
    uint32_t pclk2_hz;  /* APB2: USART1 */
} clock_info_t;

/**
 * The clocks the RCC registers select (HSE taken as CLOCK_HSE_HZ); an all-zero
 * CR is the emulated case above.
 */
void clock_from_regs(uint32_t cr, uint32_t pllcfgr, uint32_t cfgr, clock_info_t *info);

/**
 * @return FW_OK on 168 MHz (or on the emulator); FW_ETIMEDOUT when HSE or the
 *         PLL did not become ready (then *info describes what runs, the HSI).
 */
int clock_init(clock_info_t *info);

/** Enables the CAN1 clock and routes PB8 (RX) / PB9 (TX) to CAN1 (AF9). */
void clock_enable_can1(void);

/** Enables the USART1 clock and routes PA9 (TX) / PA10 (RX) to USART1 (AF7). */
void clock_enable_usart1(void);

#endif /* OWMR_CLOCK_H */
