#include "systick.h"

#include "cortex_m4.h"
#include "fw_err.h"

uint32_t systick_reload(uint32_t core_hz, uint32_t tick_hz)
{
    if (tick_hz == 0u || core_hz / tick_hz == 0u || core_hz / tick_hz - 1u > SYSTICK_RVR_MAX) {
        return 0u;
    }
    return core_hz / tick_hz - 1u;
}

int systick_init(uint32_t core_hz, uint32_t tick_hz)
{
    uint32_t reload = systick_reload(core_hz, tick_hz);
    if (reload == 0u) {
        return FW_EINVAL;
    }
    SYSTICK->CSR = 0u;
    SYSTICK->RVR = reload;
    SYSTICK->CVR = 0u;
    SCB->SHPR[SCB_SHPR_SYSTICK] = 0xF0u;
    SYSTICK->CSR = SYSTICK_CSR_CLKSOURCE | SYSTICK_CSR_TICKINT | SYSTICK_CSR_ENABLE;
    return FW_OK;
}
