/* Memory map of QEMU's mps2-an386 (Cortex-M4F): code, data and heap in the 4 MiB SSRAM
 * at 0x00000000 (RAM in the emulator, loaded from the ELF), the stack at the top of the
 * 4 MiB SRAM at 0x20000000.  Symbols as newlib's crt0 and sbrk expect them. */
ENTRY(Reset_Handler)

MEMORY
{
    SSRAM (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
    SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

__stack = ORIGIN(SRAM) + LENGTH(SRAM);
_stack = __stack;

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text*)
        KEEP(*(.init))
        KEEP(*(.fini))
        *(.rodata*)
        . = ALIGN(4);
    } > SSRAM

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > SSRAM
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > SSRAM

    .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array*)); PROVIDE_HIDDEN(__preinit_array_end = .); } > SSRAM
    .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))); KEEP(*(.init_array*)); PROVIDE_HIDDEN(__init_array_end = .); } > SSRAM
    .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))); KEEP(*(.fini_array*)); PROVIDE_HIDDEN(__fini_array_end = .); } > SSRAM

    .data : { *(.data*) . = ALIGN(8); } > SSRAM

    .bss (NOLOAD) :
    {
        __bss_start__ = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > SSRAM

    end = .;
    _end = .;
    __end__ = .;
    __HeapLimit = ORIGIN(SSRAM) + LENGTH(SSRAM);
}
