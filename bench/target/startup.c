/* Reset and vector table for the STM32F405 benchmark harness (QEMU netduinoplus2).
 * Reset: enable the FPU (CPACR CP10/CP11 full access), copy .data, zero .bss, paint the stack, run main, exit
 * over semihosting. Any fault prints its name and exits with failure, so a crash can never pass as a result. */
#include <stdint.h>

#include "harness.h"
#include "semihost.h"

#define HARNESS __attribute__((section(".text.harness.io.startup")))

extern uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end;
extern uint32_t __stack_limit, __stack_top;

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)

int main(void);

HARNESS __attribute__((noreturn, naked)) void Reset_Handler(void)
{
    __asm__ volatile("ldr sp, =__stack_top\n\t"
                     "b reset_c\n\t");
}

HARNESS __attribute__((noreturn, used)) void reset_c(void)
{
    SCB_CPACR |= (0xFu << 20); /* CP10, CP11: full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    const uint32_t *src = &__data_load;
    for (uint32_t *dst = &__data_start; dst < &__data_end;) {
        *dst++ = *src++;
    }
    for (uint32_t *dst = &__bss_start; dst < &__bss_end;) {
        *dst++ = 0u;
    }
    /* Paint the stack below the current frame (keep 64 B of margin for this function's own frame). */
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (uint32_t *p = &__stack_limit; (uint32_t)p < sp - 64u; ++p) {
        *p = BENCH_STACK_PAINT;
    }
    sh_exit(main());
}

HARNESS static void fault(const char *name)
{
    sh_puts("FAULT ");
    sh_puts(name);
    sh_line_end();
    sh_exit(1);
}

HARNESS void NMI_Handler(void) { fault("NMI"); }
HARNESS void HardFault_Handler(void) { fault("HardFault"); }
HARNESS void MemManage_Handler(void) { fault("MemManage"); }
HARNESS void BusFault_Handler(void) { fault("BusFault"); }
HARNESS void UsageFault_Handler(void) { fault("UsageFault"); }
HARNESS void Default_Handler(void) { fault("unexpected exception"); }

__attribute__((section(".isr_vector"), used)) static void *const vector_table[16] = {
    &__stack_top,       Reset_Handler,     NMI_Handler,     HardFault_Handler,
    MemManage_Handler,  BusFault_Handler,  UsageFault_Handler, 0,
    0,                  0,                 0,               Default_Handler, /* SVCall */
    Default_Handler,    0,                 Default_Handler, Default_Handler, /* DebugMon, -, PendSV, SysTick */
};
