/* Start-up for the emulated Cortex-M4F board (QEMU -M mps2-an386), used by the tests and
 * benchmarks that run generated controllers on it (docs/embedded.md).
 *
 * The vector table's reset entry turns the single-precision FPU on (CPACR: full access
 * to CP10 and CP11) and enters newlib's _start (rdimon crt0: zeroes .bss, opens the
 * semihosting console, calls main, exits through semihosting with main's status).  A
 * fault exits through semihosting too, so a crash ends QEMU instead of hanging it. */
#include <stdint.h>

extern void _start(void);
extern uint32_t __stack;

void Reset_Handler(void);
void Fault_Handler(void);

#define HANDLER(f) ((uintptr_t)(f))
__attribute__((section(".vectors"), used))
static const uintptr_t vectors[16] = {
    (uintptr_t)&__stack, HANDLER(Reset_Handler), HANDLER(Fault_Handler), HANDLER(Fault_Handler),
    HANDLER(Fault_Handler), HANDLER(Fault_Handler), HANDLER(Fault_Handler), 0, 0, 0, 0,
    HANDLER(Fault_Handler), HANDLER(Fault_Handler), 0, HANDLER(Fault_Handler), HANDLER(Fault_Handler),
};

void Reset_Handler(void)
{
    volatile uint32_t *const cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _start();
    for (;;) {
    }
}

void Fault_Handler(void)
{
    /* SYS_EXIT with ADP_Stopped_RunTimeErrorUnknown: QEMU exits with status 1. */
    __asm__ volatile("mov r0, #0x18\n\tldr r1, =0x20023\n\tbkpt 0xAB" ::: "r0", "r1", "memory");
    for (;;) {
    }
}
