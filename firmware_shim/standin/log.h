/* Stand-in for the firmware's src/modules/interface/log.h: same macro names; each group becomes a table the
 * host tests read through fq_standin_log_group_<group>(). */
#ifndef FQ_STANDIN_LOG_H
#define FQ_STANDIN_LOG_H

#include "param.h"

/* CDEF-BEGIN */
#define LOG_UINT8 1
#define LOG_UINT16 2
#define LOG_UINT32 3
#define LOG_INT16 5
#define LOG_FLOAT 7
/* CDEF-END */

#define LOG_GROUP_START(NAME) static const fq_standin_var_t fq_standin_logs_##NAME[] = {
#define LOG_ADD(TYPE, NAME, ADDRESS) {0, #NAME, (TYPE), (void *)(ADDRESS), 0},
#define LOG_GROUP_STOP(NAME)                                                                               \
  {#NAME, 0, 0, 0, 0}};                                                                                    \
  const fq_standin_var_t *fq_standin_log_group_##NAME(void);                                               \
  const fq_standin_var_t *fq_standin_log_group_##NAME(void) { return fq_standin_logs_##NAME; }

#endif
