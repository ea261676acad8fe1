/* Bench stand-in for the firmware's platform defaults (see README.md): Crazyflie 2.1, no thrust upgrade. */
#ifndef BENCH_FW_PLATFORM_DEFAULTS_H
#define BENCH_FW_PLATFORM_DEFAULTS_H
#define CF_MASS 0.029f            /* kg */
#define ARM_LENGTH 0.046f         /* m */
#define THRUST_MAX 0.12f          /* N per motor */
#define THRUST_MIN 0.0128f        /* N per motor */
#define THRUST2TORQUE 0.0069929f  /* m */
#endif
