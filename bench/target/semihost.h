/* ARM semihosting (bkpt 0xAB) for output and exit under QEMU: -semihosting-config enable=on,target=native. */
#ifndef BENCH_SEMIHOST_H
#define BENCH_SEMIHOST_H
#include <stdint.h>

void sh_write0(const char *s);                       /* SYS_WRITE0: NUL-terminated string to the host's stdout */
void sh_exit(int status) __attribute__((noreturn));  /* SYS_EXIT: 0 = application exit, else failure */

/* A line buffer: text and 32-bit words in hex, flushed with sh_line_end(). */
void sh_puts(const char *s);
void sh_put_hex32(uint32_t w);
void sh_put_u32(uint32_t v);
void sh_line_end(void);

#endif
