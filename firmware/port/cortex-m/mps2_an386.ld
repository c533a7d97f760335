/*
 * Semihosting test image for qemu-system-arm -M mps2-an386 (Cortex-M4).
 * Code and read-only data in the 4 MiB SSRAM at 0x00000000 (qemu loads the
 * ELF there and the core fetches its vectors from 0), data, heap and stack in
 * the RAM at 0x20000000. newlib's semihosting _sbrk grows the heap from `end`
 * towards the stack pointer, so the stack sits at the top of RAM.
 */
ENTRY(Reset_Handler)

MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 2M
}

_estack = ORIGIN(RAM) + LENGTH(RAM);
__stack_size = 16K;

SECTIONS
{
    .isr_vector : ALIGN(4) { KEEP(*(.isr_vector)) } > CODE

    .text : ALIGN(4)
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
    } > CODE

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
    .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > CODE

    .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array)) PROVIDE_HIDDEN(__preinit_array_end = .); } > CODE
    .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) PROVIDE_HIDDEN(__init_array_end = .); } > CODE
    .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array)) PROVIDE_HIDDEN(__fini_array_end = .); } > CODE

    _sidata = LOADADDR(.data);
    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > CODE

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        __bss_start__ = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
        __bss_end__ = .;
    } > RAM

    . = ALIGN(8);
    end = .;
    PROVIDE(_end = .);

    ASSERT(end + __stack_size <= _estack, "mps2-an386 image: no room left for heap and stack")
}
