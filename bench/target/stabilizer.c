/* A stand-in of the firmware around an out-of-tree controller, for the size of what the controller adds to a
 * linked image (bench/image.py): the bench's startup and linker script, the stabilizer's calls of the three OOT
 * hooks (controller.c: init, test; stabilizer.c: the 1 kHz call with the static control, setpoint, sensor and
 * state structs) and the param and log subsystems' use of the registered tables.
 *
 * The firmware keeps every PARAM and LOG table (sections .param.* / .log.*, KEEP in its linker script) because
 * its param and log tasks walk them; the stand-in headers (firmware_shim/standin) put each group in a table
 * reached through fq_standin_param_group_<g>() / fq_standin_log_group_<g>(), so this file walks those. The
 * groups come from the build: -DSTANDIN_PARAM_GROUPS='G(a) G(b)' and -DSTANDIN_LOG_GROUPS=... (the groups the
 * app registers). They are weak references: linked with the empty controller (oot_empty.c) they are null and
 * pull nothing in, so this one object serves both images and the difference is the controller alone. */
#include <stdint.h>

#include "autoconf.h"
#include "controller.h"
#include "log.h"
#include "param.h"
#include "semihost.h"

#ifndef STANDIN_PARAM_GROUPS
#define STANDIN_PARAM_GROUPS
#endif
#ifndef STANDIN_LOG_GROUPS
#define STANDIN_LOG_GROUPS
#endif
#ifndef STANDIN_TICKS
#define STANDIN_TICKS 1000u
#endif

typedef const fq_standin_var_t *(*standin_group_fn)(void);

#define G(NAME) extern const fq_standin_var_t *fq_standin_param_group_##NAME(void) __attribute__((weak));
STANDIN_PARAM_GROUPS
#undef G
#define G(NAME) extern const fq_standin_var_t *fq_standin_log_group_##NAME(void) __attribute__((weak));
STANDIN_LOG_GROUPS
#undef G

#define G(NAME) fq_standin_param_group_##NAME,
static const standin_group_fn param_groups[] = {STANDIN_PARAM_GROUPS 0};
#undef G
#define G(NAME) fq_standin_log_group_##NAME,
static const standin_group_fn log_groups[] = {STANDIN_LOG_GROUPS 0};
#undef G

volatile uint32_t standin_toc_entries; /* what the param/log tasks would serve: the size of the TOC */
volatile uintptr_t standin_toc_sum;    /* every registered address, so nothing in the tables is dead */

static void standin_walk(const standin_group_fn *groups, uint32_t n)
{
    for (uint32_t g = 0; g < n; g++) {
        if (groups[g] == 0) {
            continue;
        }
        for (const fq_standin_var_t *v = groups[g](); v->group == 0; v++) {
            standin_toc_entries = standin_toc_entries + 1u;
            standin_toc_sum = standin_toc_sum + (uintptr_t)v->name + (uintptr_t)v->address +
                              (uintptr_t)v->callback + (uintptr_t)v->type;
        }
    }
}

static setpoint_t setpoint;
static state_t state;
static sensorData_t sensors;
static control_t control;

int main(void)
{
    standin_walk(param_groups, sizeof param_groups / sizeof param_groups[0]);
    standin_walk(log_groups, sizeof log_groups / sizeof log_groups[0]);
    controllerOutOfTreeInit();
    if (!controllerOutOfTreeTest()) {
        sh_puts("FAULT controllerOutOfTreeTest");
        sh_line_end();
        return 1;
    }
    for (uint32_t tick = 1u; tick <= STANDIN_TICKS; tick++) {
        controllerOutOfTree(&control, &setpoint, &sensors, &state, tick);
    }
    sh_puts("DONE 0");
    sh_line_end();
    return 0;
}
