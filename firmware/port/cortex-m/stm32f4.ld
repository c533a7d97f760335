/*
 * Firmware image for an STM32F405/407-class Cortex-M4 (1 MiB flash at
 * 0x08000000, 128 KiB SRAM1+SRAM2 at 0x20000000; the 64 KiB CCM RAM is not
 * used). Flash is aliased at 0 on boot from main flash, so the vector table
 * at the start of flash is the one the core fetches.
 *
 * The stack is placed at the BOTTOM of RAM: an overflow runs below
 * 0x20000000 into reserved address space and faults, instead of silently
 * overwriting .data/.bss. There is no heap: no `end` symbol is defined and
 * nothing provides _sbrk, so a malloc() anywhere fails the link.
 *
 * The last 128 KiB sector (11, at 0x080E0000) holds the boot configuration
 * record (boot_config.h), never code: FLASH ends before it, so an image that
 * would reach into it fails the link.
 */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 896K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

__stack_size = DEFINED(__stack_size) ? __stack_size : 2K;

SECTIONS
{
    .isr_vector : ALIGN(4) { KEEP(*(.isr_vector)) } > FLASH

    .text : ALIGN(4)
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    .stack (NOLOAD) : ALIGN(8)
    {
        . = . + __stack_size;
        . = ALIGN(8);
        _estack = .;
    } > RAM

    _sidata = LOADADDR(.data);
    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    /* Not zeroed by Reset_Handler: survives a software or watchdog reset
     * (random after power-up; users guard it with a magic value). */
    .noinit (NOLOAD) : ALIGN(4)
    {
        *(.noinit .noinit.*)
        . = ALIGN(4);
    } > RAM

}
