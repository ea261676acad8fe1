/* Benchmark main loop: for every case and input vector, run the call between the two marks and print one line
 *   R <case> <vector> <systick ticks> <stack bytes of the call> <output words in hex...>
 * then "DONE <stack high-water bytes>". SysTick counts the processor clock (168 MHz); under -icount shift=N one
 * instruction is 2^N ns, so ticks / (0.168 * 2^N) is the number of instructions between the two reads. */
#include "harness.h"

#include "semihost.h"

/* main and the marks are traced (they sit in the measured window); the stack tools and printing are not. */
#define HARNESS_CALL __attribute__((section(".text.harness.call.main")))
#define HARNESS_IO __attribute__((section(".text.harness.io.main"), noinline))

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

extern uint32_t __stack_limit, __stack_top;

volatile uint32_t tick_begin, tick_end; /* written by bench_mark_begin / bench_mark_end (markers.S) */
volatile uint32_t bench_sp_at_call; /* set by each thunk right before its call (bench_record_sp) */

#define PAINT_BYTES 2048u /* painted below the current stack pointer before every call */

HARNESS_IO static void paint_below_sp(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    /* A leaf without a frame of its own: everything below sp is free, up to the thunk's frame. */
    uint32_t *p = (uint32_t *)((sp - PAINT_BYTES) & ~3u);
    if (p < &__stack_limit) {
        p = &__stack_limit;
    }
    for (; (uint32_t)p < sp; ++p) {
        *p = BENCH_STACK_PAINT;
    }
}

/* Bytes of stack the call used below the thunk's stack pointer at the call. */
HARNESS_IO static uint32_t call_stack_bytes(void)
{
    const uint32_t *p = &__stack_limit;
    while ((uint32_t)p < bench_sp_at_call && *p == BENCH_STACK_PAINT) {
        ++p;
    }
    return bench_sp_at_call - (uint32_t)p;
}

HARNESS_IO static uint32_t stack_high_water_bytes(void)
{
    const uint32_t *p = &__stack_limit;
    while (p < &__stack_top && *p == BENCH_STACK_PAINT) {
        ++p;
    }
    return (uint32_t)((const char *)&__stack_top - (const char *)p);
}

HARNESS_CALL int main(void)
{
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enable, processor clock, no interrupt */
    sh_puts("BEGIN");
    sh_line_end();
    for (uint32_t c = 0; c < bench_n_cases; ++c) {
        const bench_case_t *bc = &bench_cases[c];
        for (uint32_t i = 0; i < bc->n_vectors; ++i) {
            if (bc->prepare != 0) {
                bc->prepare(i);
            }
            paint_below_sp();
            bench_sp_at_call = 0u;
            bench_mark_begin();
            bc->run(i);
            bench_mark_end();
            /* SysTick counts down; 24-bit wrap. */
            uint32_t ticks = (tick_begin - tick_end) & 0x00FFFFFFu;
            uint32_t stack_bytes = call_stack_bytes(); /* before any printing touches the stack */
            sh_puts("R");
            sh_put_u32(c);
            sh_put_u32(i);
            sh_put_u32(ticks);
            sh_put_u32(stack_bytes);
            bc->print(i);
            sh_line_end();
        }
    }
    sh_puts("DONE");
    sh_put_u32(stack_high_water_bytes());
    sh_line_end();
    return 0;
}
