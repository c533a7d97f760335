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

/* APB prescaler field (PPRE1/PPRE2, 3 bits): 0xx = /1, 100 = /2 ... 111 = /16. */
static uint32_t apb_div(uint32_t ppre)
{
    return (ppre & 4u) != 0u ? 2u << (ppre & 3u) : 1u;
}

/* AHB prescaler field (HPRE, 4 bits): 0xxx = /1, 1000 = /2 ... 1111 = /512 (no /32). */
static uint32_t ahb_div(uint32_t hpre)
{
    if ((hpre & 8u) == 0u) {
        return 1u;
    }
    const uint32_t k = hpre & 7u;
    return k < 4u ? 2u << k : 4u << k;
}

void clock_from_regs(uint32_t cr, uint32_t pllcfgr, uint32_t cfgr, clock_info_t *info)
{
    if (cr == 0u) {
        info->source = CLOCK_SRC_EMULATED;
        info->sysclk_hz = CLOCK_SYSCLK_HZ;
        info->pclk1_hz = CLOCK_SYSCLK_HZ / 4u;
        info->pclk2_hz = CLOCK_SYSCLK_HZ / 2u;
        return;
    }
    uint32_t sys = CLOCK_HSI_HZ;
    info->source = CLOCK_SRC_HSI;
    switch ((cfgr & RCC_CFGR_SWS_MASK) >> 2) {
    case 1u:
        sys = CLOCK_HSE_HZ;
        info->source = CLOCK_SRC_HSE;
        break;
    case 2u: {
        const uint32_t in = (pllcfgr & RCC_PLLCFGR_SRC_HSE) != 0u ? CLOCK_HSE_HZ : CLOCK_HSI_HZ;
        const uint32_t m = pllcfgr & 0x3Fu;
        const uint32_t n = (pllcfgr >> 6) & 0x1FFu;
        const uint32_t p = 2u * (((pllcfgr >> 16) & 3u) + 1u);
        sys = m != 0u ? (uint32_t)((uint64_t)in / m * n / p) : 0u;
        info->source = CLOCK_SRC_PLL;
        break;
    }
    default:
        break;
    }
    const uint32_t hclk = sys / ahb_div((cfgr >> 4) & 0xFu);
    info->sysclk_hz = hclk;
    info->pclk1_hz = hclk / apb_div((cfgr >> 10) & 7u);
    info->pclk2_hz = hclk / apb_div((cfgr >> 13) & 7u);
}

static int read_back(stm32_rcc_t *rcc, clock_info_t *info, int rc)
{
    clock_from_regs(rcc->CR, rcc->PLLCFGR, rcc->CFGR, info);
    return rc;
}

int clock_init(clock_info_t *info)
{
    stm32_rcc_t *rcc = STM32_RCC;
    if (rcc->CR == 0u) {
        return read_back(rcc, info, FW_OK);
    }
    rcc->CR |= RCC_CR_HSEON;
    if (wait_set(&rcc->CR, RCC_CR_HSERDY, RCC_CR_HSERDY) != FW_OK) {
        rcc->CR &= ~RCC_CR_HSEON;
        return read_back(rcc, info, FW_ETIMEDOUT);
    }
    /* VCO in = 8 MHz / M(8) = 1 MHz; VCO = 1 MHz * N(336); SYSCLK = VCO / P(2)
     * = 168 MHz; 48 MHz domain = VCO / Q(7). */
    rcc->PLLCFGR = 8u | (336u << 6) | RCC_PLLCFGR_SRC_HSE | (7u << 24); /* PLLP field 0: P = 2 */
    rcc->CR |= RCC_CR_PLLON;
    if (wait_set(&rcc->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY) != FW_OK) {
        rcc->CR &= ~(RCC_CR_PLLON | RCC_CR_HSEON);
        return read_back(rcc, info, FW_ETIMEDOUT);
    }
    /* 168 MHz at 2.7..3.6 V needs 5 wait states (RM0090 table 10). */
    STM32_FLASH->ACR = 5u | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    /* Bus prescalers first (APB1 <= 42 MHz, APB2 <= 84 MHz), then the switch. */
    rcc->CFGR |= RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2;
    rcc->CFGR = (rcc->CFGR & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_PLL;
    if (wait_set(&rcc->CFGR, RCC_CFGR_SWS_MASK, RCC_CFGR_SWS_PLL) != FW_OK) {
        /* Still on HSI: undo the prescalers, which would otherwise divide
         * the 16 MHz as if it were 168 MHz (APB1 4 MHz). */
        rcc->CFGR &= ~(RCC_CFGR_SW_MASK | RCC_CFGR_PPRE1_MASK | RCC_CFGR_PPRE2_MASK);
        return read_back(rcc, info, FW_ETIMEDOUT);
    }
    return read_back(rcc, info, FW_OK);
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

void clock_enable_usart1(void)
{
    stm32_rcc_t *rcc = STM32_RCC;
    rcc->AHB1ENR |= RCC_AHB1ENR_GPIOAEN;
    rcc->APB2ENR |= RCC_APB2ENR_USART1EN;
    stm32_gpio_t *gpio = STM32_GPIOA;
    gpio->MODER =
        (gpio->MODER & ~((3u << 18) | (3u << 20))) | (GPIO_MODE_AF << 18) | (GPIO_MODE_AF << 20);
    /* PA10 (RX) with a pull-up, so an unconnected line idles high instead of framing noise. */
    gpio->PUPDR = (gpio->PUPDR & ~(3u << 20)) | (GPIO_PUPD_UP << 20);
    gpio->AFR[1] = (gpio->AFR[1] & ~0xFF0u) | (GPIO_AF7_USART1 << 4) | (GPIO_AF7_USART1 << 8);
}
