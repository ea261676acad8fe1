/* A hand-countable loop to validate the instruction counters: bench_loop(n) with n >= 1 executes
 * exactly 2 n + 1 instructions (n x {subs, bne}, then bx lr). */
    .syntax unified
    .thumb
    .section .text.bench_loop, "ax", %progbits
    .global bench_loop
    .type bench_loop, %function
    .thumb_func
bench_loop:
1:  subs r0, r0, #1
    bne 1b
    bx lr
    .size bench_loop, . - bench_loop
