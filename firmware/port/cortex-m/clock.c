#include "clock.h"

#include "fw_err.h"
#include "stm32f4.h"

static int wait_set(volatile const uint32_t *reg, uint32_t mask, uint32_t want)
{
    for (uint32_t i = 0; i < CLOCK_READY_POLLS; i++) {
        if ((*reg & mask) == want) {
            return FW_OK;
        }
    }
    return FW_ETIMEDOUT;
}

int clock_init(clock_info_t *info)
{
    stm32_rcc_t *rcc = STM32_RCC;
    info->sysclk_hz = CLOCK_HSI_HZ;
    info->pclk1_hz = CLOCK_HSI_HZ;

    rcc->CR |= RCC_CR_HSEON;
    if (wait_set(&rcc->CR, RCC_CR_HSERDY, RCC_CR_HSERDY) != FW_OK) {
        rcc->CR &= ~RCC_CR_HSEON;
        return FW_ETIMEDOUT;
    }
    /* VCO in = 8 MHz / M(8) = 1 MHz; VCO = 1 MHz * N(336); SYSCLK = VCO / P(2)
     * = 168 MHz; 48 MHz domain = VCO / Q(7). */
    rcc->PLLCFGR = 8u | (336u << 6) | RCC_PLLCFGR_SRC_HSE | (7u << 24); /* PLLP field 0: P = 2 */
    rcc->CR |= RCC_CR_PLLON;
    if (wait_set(&rcc->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY) != FW_OK) {
        rcc->CR &= ~(RCC_CR_PLLON | RCC_CR_HSEON);
        return FW_ETIMEDOUT;
    }
    /* 168 MHz at 2.7..3.6 V needs 5 wait states (RM0090 table 10). */
    STM32_FLASH->ACR = 5u | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    /* Bus prescalers first (APB1 <= 42 MHz, APB2 <= 84 MHz), then the switch. */
    rcc->CFGR |= RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2;
    rcc->CFGR = (rcc->CFGR & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_PLL;
    if (wait_set(&rcc->CFGR, RCC_CFGR_SWS_MASK, RCC_CFGR_SWS_PLL) != FW_OK) {
        return FW_ETIMEDOUT;
    }
    info->sysclk_hz = CLOCK_SYSCLK_HZ;
    info->pclk1_hz = CLOCK_SYSCLK_HZ / 4u;
    return FW_OK;
}

void clock_enable_can1(void)
{
    stm32_rcc_t *rcc = STM32_RCC;
    rcc->AHB1ENR |= RCC_AHB1ENR_GPIOBEN;
    rcc->APB1ENR |= RCC_APB1ENR_CAN1EN;
    rcc->APB1RSTR |= RCC_APB1RSTR_CAN1RST;
    rcc->APB1RSTR &= ~RCC_APB1RSTR_CAN1RST;
    stm32_gpio_t *gpio = STM32_GPIOB;
    gpio->MODER =
        (gpio->MODER & ~((3u << 16) | (3u << 18))) | (GPIO_MODE_AF << 16) | (GPIO_MODE_AF << 18);
    gpio->AFR[1] = (gpio->AFR[1] & ~0xFFu) | GPIO_AF9_CAN1 | (GPIO_AF9_CAN1 << 4);
}
