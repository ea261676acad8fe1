/* An empty out-of-tree controller: the three hooks with nothing in them (bench/image.py links the stand-in
 * stabilizer with it for the image without the app). */
#include "autoconf.h"
#include "controller.h"

void controllerOutOfTreeInit(void) {}

bool controllerOutOfTreeTest(void) { return true; }

void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep)
{
    (void)control;
    (void)setpoint;
    (void)sensors;
    (void)state;
    (void)stabilizerStep;
}
