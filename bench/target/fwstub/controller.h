/* Bench stand-in for the firmware's controller.h (see README.md): the out-of-tree hooks. */
#ifndef BENCH_FW_CONTROLLER_H
#define BENCH_FW_CONTROLLER_H
#include <stdbool.h>

#include "stabilizer_types.h"

#ifdef CONFIG_CONTROLLER_OOT
void controllerOutOfTreeInit(void);
bool controllerOutOfTreeTest(void);
void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep);
#endif
#endif
