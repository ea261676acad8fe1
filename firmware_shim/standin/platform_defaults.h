/* Stand-in for the firmware's platform_defaults.h with the Crazyflie 2.1+ values of platform_defaults_cf2.h. */
#ifndef FQ_STANDIN_PLATFORM_DEFAULTS_H
#define FQ_STANDIN_PLATFORM_DEFAULTS_H
#include "autoconf.h"
#define ARM_LENGTH 0.046f               /* m */
#define CF_MASS 0.029f                  /* kg */
#define THRUST_MIN 0.012817578393224994f /* N per motor */
#define THRUST_MAX 0.12f                /* N per motor */
#define THRUST2TORQUE 0.0069928948992470565f /* m */
#endif
