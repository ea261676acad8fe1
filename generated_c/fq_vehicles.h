/* GENERATED FILE - DO NOT EDIT. Regenerate with `make codegen`.
 * Generator: flatquat codegen (codegen/generate.py), sympy 1.14.0, casadi 3.8.2, cffi 2.1.1.
 * The vehicles of vehicles/: controller profiles and platform constants (codegen/vehicles.py).
 */
#ifndef FQ_VEHICLES_H
#define FQ_VEHICLES_H

#include "fq_steps.h"

/* The vehicles of vehicles/ (one module each, every number with its source). */
/* CDEF-BEGIN */
#define FQ_VEHICLE_CRAZYFLIE21 0 /* Crazyflie 2.1: vehicles/crazyflie21.py, firmware platform cf2 */
#define FQ_VEHICLE_CF21BL 1 /* Crazyflie 2.1 Brushless: vehicles/cf21bl.py, firmware platform cf21bl */
#define FQ_VEHICLE_COUNT 2
/* CDEF-END */

/* Each vehicle's firmware platform constants (platform_defaults_<platform>.h; the host stand-in's)
 * and the share of THRUST_MAX each motor keeps for the attitude loop (the worst steady torque at hover
 * over the arms, vehicles/profiles.py). */
#define FQ_VEHICLE_CRAZYFLIE21_CF_MASS 0.029f /* kg */
#define FQ_VEHICLE_CRAZYFLIE21_ARM_LENGTH 0.046f /* m */
#define FQ_VEHICLE_CRAZYFLIE21_THRUST_MIN 0.012817578393224994f /* N per motor */
#define FQ_VEHICLE_CRAZYFLIE21_THRUST_MAX 0.12f /* N per motor */
#define FQ_VEHICLE_CRAZYFLIE21_THRUST2TORQUE 0.0069928948992470565f /* m */
#define FQ_VEHICLE_CRAZYFLIE21_THRUST_RESERVE 0.14688960304662568f /* of THRUST_MAX */
#define FQ_VEHICLE_CF21BL_CF_MASS 0.0393f /* kg */
#define FQ_VEHICLE_CF21BL_ARM_LENGTH 0.05f /* m */
#define FQ_VEHICLE_CF21BL_THRUST_MIN 0.02136263065537499f /* N per motor */
#define FQ_VEHICLE_CF21BL_THRUST_MAX 0.2f /* N per motor */
#define FQ_VEHICLE_CF21BL_THRUST2TORQUE 0.00569278844371417f /* m */
#define FQ_VEHICLE_CF21BL_THRUST_RESERVE 0.11351007321519012f /* of THRUST_MAX */
#define FQ_VEHICLE_TORQUE_SHARE 0.25f /* of THRUST_MAX per motor per torque axis */

/* The controller profiles (the options are fqc_params_vehicle's); a firmware image keeps only the one
 * its platform uses (the firmware links with --gc-sections). */
/* CDEF-BEGIN */
extern const fq_params_t fq_vehicle_crazyflie21;
extern const fq_params_t fq_vehicle_cf21bl;
extern const fq_params_t *const fq_vehicle_params[FQ_VEHICLE_COUNT]; /* by FQ_VEHICLE_* */
extern const fq_params_t fq_profile_paper; /* the paper's Section 4.1 and Table 1 (vehicles/paper.py) */
/* CDEF-END */

#endif /* FQ_VEHICLES_H */
