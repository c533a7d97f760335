/*
 * Startup code and vector table for the Cortex-M4 port.
 *
 * One source serves two images, chosen by a define:
 *  - the STM32F4-class firmware image (stm32f4.ld): Reset_Handler copies
 *    .data, zeroes .bss, calls main() and parks the core if main returns;
 *  - the semihosting test image for qemu's mps2-an386 (OWMR_SEMIHOST,
 *    mps2_an386.ld): Reset_Handler additionally opens the semihosting handles
 *    and ends with exit(main()), so the emulator's exit status is the test's.
 *
 * The vector table holds the 16 Cortex-M system entries and the 82 STM32F40x
 * interrupt lines. Every unhandled exception lands in Default_Handler; in the
 * semihosting image it reports which one and exits with status 3, so a fault
 * ends the emulator instead of hanging it.
 */
#include <stdint.h>

#include "cortex_m4.h"

extern uint32_t _sidata[]; /* .data image in flash (linker script). */
extern uint32_t _sdata[];
extern uint32_t _edata[];
extern uint32_t _sbss[];
extern uint32_t _ebss[];
extern uint32_t _estack[];

int main(void);
void Reset_Handler(void);
void Default_Handler(void);

#ifdef OWMR_SEMIHOST
#include <stdio.h>
#include <stdlib.h>
extern void initialise_monitor_handles(void);

/* newlib's exit() runs __libc_fini_array, which calls _fini; the image has
 * no C++ constructors or destructors, so both hooks are empty. */
void _init(void);
void _fini(void);
__attribute__((used)) void _init(void) {}
__attribute__((used)) void _fini(void) {}
#endif

/* Weak aliases: a port module defines the handler it needs by name. */
#define WEAK_DEFAULT __attribute__((weak, alias("Default_Handler")))
void NMI_Handler(void) WEAK_DEFAULT;
void HardFault_Handler(void) WEAK_DEFAULT;
void MemManage_Handler(void) WEAK_DEFAULT;
void BusFault_Handler(void) WEAK_DEFAULT;
void UsageFault_Handler(void) WEAK_DEFAULT;
void SVC_Handler(void) WEAK_DEFAULT;
void DebugMon_Handler(void) WEAK_DEFAULT;
void PendSV_Handler(void) WEAK_DEFAULT;
void SysTick_Handler(void) WEAK_DEFAULT;
void CAN1_TX_IRQHandler(void) WEAK_DEFAULT;
void CAN1_RX0_IRQHandler(void) WEAK_DEFAULT;
void CAN1_RX1_IRQHandler(void) WEAK_DEFAULT;
void CAN1_SCE_IRQHandler(void) WEAK_DEFAULT;
void USART1_IRQHandler(void) WEAK_DEFAULT;

typedef void (*vector_t)(void);

#define STM32F40X_IRQ_COUNT 82
#define CAN1_TX_IRQN 19
#define CAN1_RX0_IRQN 20
#define CAN1_RX1_IRQN 21
#define CAN1_SCE_IRQN 22
#define USART1_IRQN 37

/* Entry 0 is the initial stack pointer, the rest are handlers. Every IRQ
 * line first gets Default_Handler (a stray interrupt must not jump to 0), then
 * the named ones override it; reserved system entries (7..10, 13) stay 0. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Woverride-init"
__attribute__((section(".isr_vector"), used))
const vector_t owmr_vector_table[16 + STM32F40X_IRQ_COUNT] = {
    [16 ... 16 + STM32F40X_IRQ_COUNT - 1] = Default_Handler,
    [0] = (vector_t)(uintptr_t)_estack,
    [1] = Reset_Handler,
    [2] = NMI_Handler,
    [3] = HardFault_Handler,
    [4] = MemManage_Handler,
    [5] = BusFault_Handler,
    [6] = UsageFault_Handler,
    [11] = SVC_Handler,
    [12] = DebugMon_Handler,
    [14] = PendSV_Handler,
    [15] = SysTick_Handler,
    [16 + CAN1_TX_IRQN] = CAN1_TX_IRQHandler,
    [16 + CAN1_RX0_IRQN] = CAN1_RX0_IRQHandler,
    [16 + CAN1_RX1_IRQN] = CAN1_RX1_IRQHandler,
    [16 + CAN1_SCE_IRQN] = CAN1_SCE_IRQHandler,
    [16 + USART1_IRQN] = USART1_IRQHandler,
};
#pragma GCC diagnostic pop

__attribute__((noreturn)) void Reset_Handler(void)
{
    /* The linker's section bounds are distinct symbols: count words by address. */
    const uint32_t n_data = (uint32_t)((uintptr_t)_edata - (uintptr_t)_sdata) / 4u;
    const uint32_t n_bss = (uint32_t)((uintptr_t)_ebss - (uintptr_t)_sbss) / 4u;
    for (uint32_t i = 0u; i < n_data; i++) {
        _sdata[i] = _sidata[i];
    }
    for (uint32_t i = 0u; i < n_bss; i++) {
        _sbss[i] = 0u;
    }
    /* Point VTOR at our table (on the STM32F4 flash is aliased at 0, but a
     * bootloader may have moved it). */
    SCB->VTOR = (uint32_t)(uintptr_t)owmr_vector_table;
#ifdef OWMR_SEMIHOST
    initialise_monitor_handles();
    exit(main());
#else
    (void)main();
    for (;;) {
        __asm volatile("wfi");
    }
#endif
}

void Default_Handler(void)
{
#ifdef OWMR_SEMIHOST
    uint32_t ipsr;
    __asm volatile("mrs %0, ipsr" : "=r"(ipsr));
    (void)printf("FAULT: unhandled exception %lu\n", (unsigned long)(ipsr & 0x1ffu));
    (void)fflush(stdout);
    _Exit(3);
#else
    for (;;) {
    }
#endif
}
