#include "iwdg.h"

#include "stm32f4.h"

#define IWDG_PR_DIV32 3u
#define IWDG_SR_BUSY 0x3u /* PVU | RVU: a prescaler or reload update in progress */
#define IWDG_UPDATE_POLLS 100000u

void iwdg_start(uint32_t timeout_ms)
{
    stm32_iwdg_t *w = STM32_IWDG;
    uint32_t reload = timeout_ms == 0u ? 1u : timeout_ms;
    if (reload > IWDG_RLR_MAX) {
        reload = IWDG_RLR_MAX;
    }
    w->KR = IWDG_KEY_START; /* the LSI starts with it */
    w->KR = IWDG_KEY_ACCESS;
    w->PR = IWDG_PR_DIV32;
    w->RLR = reload;
    for (uint32_t i = 0; i < IWDG_UPDATE_POLLS && (w->SR & IWDG_SR_BUSY) != 0u; i++) {
    }
    w->KR = IWDG_KEY_RELOAD;
}

void iwdg_refresh(void)
{
    STM32_IWDG->KR = IWDG_KEY_RELOAD;
}
