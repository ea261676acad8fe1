/* Stand-in for the firmware's src/modules/interface/controller/controller.h (the OOT part). Like the
 * firmware's, it declares the out-of-tree hooks only when CONFIG_CONTROLLER_OOT is defined (autoconf.h). */
#ifndef FQ_STANDIN_CONTROLLER_H
#define FQ_STANDIN_CONTROLLER_H

#include "stabilizer_types.h"

#ifdef CONFIG_CONTROLLER_OOT
/* CDEF-BEGIN */
void controllerOutOfTreeInit(void);
bool controllerOutOfTreeTest(void);
void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep);
/* CDEF-END */
#endif

#endif
