/* Host build of a benchmark cases file (-DBENCH_HOST): runs every case like the target harness and prints the
 * same "R <case> <vector> 0 0 <words...>" lines with printf, so the host's outputs of the same call sequence can
 * be compared with the target's. */
#include <stdio.h>
#include <stdlib.h>

#include "harness.h"
#include "semihost.h"

static char line_buf[4096];
static unsigned line_len;

void sh_write0(const char *s) { fputs(s, stdout); }

void sh_exit(int status)
{
    fflush(stdout);
    exit(status);
}

void sh_puts(const char *s)
{
    line_len += (unsigned)snprintf(line_buf + line_len, sizeof line_buf - line_len, "%s", s);
}

void sh_put_hex32(uint32_t w)
{
    line_len += (unsigned)snprintf(line_buf + line_len, sizeof line_buf - line_len, " %08x", (unsigned)w);
}

void sh_put_u32(uint32_t v)
{
    line_len += (unsigned)snprintf(line_buf + line_len, sizeof line_buf - line_len, " %u", (unsigned)v);
}

void sh_line_end(void)
{
    puts(line_buf);
    line_len = 0;
    line_buf[0] = '\0';
}

void bench_mark_begin(void) {}
void bench_mark_end(void) {}

int main(void)
{
    puts("BEGIN");
    for (uint32_t c = 0; c < bench_n_cases; ++c) {
        const bench_case_t *bc = &bench_cases[c];
        for (uint32_t i = 0; i < bc->n_vectors; ++i) {
            if (bc->prepare != 0) {
                bc->prepare(i);
            }
            bc->run(i);
            sh_puts("R");
            sh_put_u32(c);
            sh_put_u32(i);
            sh_put_u32(0);
            sh_put_u32(0);
            bc->print(i);
            sh_line_end();
        }
    }
    puts("DONE 0");
    return 0;
}
