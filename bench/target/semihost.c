/* ARM semihosting for the bare-metal benchmark harness (harness code: placed in .text.harness). */
#include "semihost.h"

#define SH_SYS_WRITE0 0x04
#define SH_SYS_EXIT 0x18
#define SH_ADP_STOPPED_APPLICATION_EXIT 0x20026
#define SH_ADP_STOPPED_RUN_TIME_ERROR 0x20023

#define HARNESS __attribute__((section(".text.harness.io.semihost"), noinline))

static char line_buf[256];
static uint32_t line_len;

HARNESS static int sh_call(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

HARNESS void sh_write0(const char *s) { (void)sh_call(SH_SYS_WRITE0, s); }

HARNESS void sh_exit(int status)
{
    /* On 32-bit ARM the SYS_EXIT parameter is the reason code itself. */
    (void)sh_call(SH_SYS_EXIT, (const void *)(status == 0 ? SH_ADP_STOPPED_APPLICATION_EXIT
                                                           : SH_ADP_STOPPED_RUN_TIME_ERROR));
    for (;;) {
    }
}

HARNESS static void put_char(char c)
{
    if (line_len + 2u >= sizeof line_buf) {
        line_buf[line_len] = '\0';
        sh_write0(line_buf);
        line_len = 0;
    }
    line_buf[line_len++] = c;
}

HARNESS void sh_puts(const char *s)
{
    while (*s != '\0') {
        put_char(*s++);
    }
}

HARNESS void sh_put_hex32(uint32_t w)
{
    static const char digits[] = "0123456789abcdef";
    put_char(' ');
    for (int shift = 28; shift >= 0; shift -= 4) {
        put_char(digits[(w >> shift) & 0xFu]);
    }
}

HARNESS void sh_put_u32(uint32_t v)
{
    char tmp[11];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0u);
    put_char(' ');
    while (n > 0) {
        put_char(tmp[--n]);
    }
}

HARNESS void sh_line_end(void)
{
    put_char('\n');
    line_buf[line_len] = '\0';
    sh_write0(line_buf);
    line_len = 0;
}
