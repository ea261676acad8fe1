/* Linker script for the STM32F405RG (the Crazyflie 2.x MCU) as emulated by QEMU's netduinoplus2 machine:
 * 1 MB flash at 0x08000000 (aliased at 0), 128 KB main SRAM at 0x20000000 (the 64 KB CCM is not used).
 * Harness code comes first: .text.harness.io (startup, printing, stack painting: never traced), then
 * .text.harness.call (main, the marks, the call thunks: traced but not counted), then the code under test.
 * The exec log is filtered to start at __traced_start; instructions below __harness_end are not counted. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

_stack_size = 8K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    . = ALIGN(4);
    *(.text.harness.io .text.harness.io.*)
    . = ALIGN(4);
    __traced_start = .;
    *(.text.harness.call .text.harness.call.*)
    . = ALIGN(4);
    __harness_end = .;
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  . = ALIGN(4);
  __data_load = .;
  .data : AT(__data_load)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM

  .bss (NOLOAD) :
  {
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  /* Stack at the top of SRAM, painted with a pattern at reset so its high-water mark can be measured. */
  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_limit = .;
    . = . + _stack_size;
    . = ALIGN(8);
    __stack_top = .;
  } > RAM

}
