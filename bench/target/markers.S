/* The two marks around every measured call (traced harness code, not counted). Each reads the SysTick current
 * value into tick_begin / tick_end; the global labels bench_read_begin / bench_read_end sit on the two reads, so
 * the exec-log window "after the first read, up to and including the second" is exactly what the SysTick delta
 * measures under -icount. */
    .syntax unified
    .thumb
    .section .text.harness.call.markers, "ax", %progbits

    .global bench_mark_begin
    .type bench_mark_begin, %function
    .thumb_func
bench_mark_begin:
    ldr r1, =0xE000E018
    .global bench_read_begin
bench_read_begin:
    ldr r0, [r1]
    ldr r1, =tick_begin
    str r0, [r1]
    bx lr
    .size bench_mark_begin, . - bench_mark_begin

    .global bench_mark_end
    .type bench_mark_end, %function
    .thumb_func
bench_mark_end:
    ldr r1, =0xE000E018
    .global bench_read_end
bench_read_end:
    ldr r0, [r1]
    ldr r1, =tick_end
    str r0, [r1]
    bx lr
    .size bench_mark_end, . - bench_mark_end

    .ltorg
