/* fq_core_unity.c - compiles the controller core and the generated functions it calls into this app.
 *
 * The firmware's Kbuild compiles only files inside the app folder, so this file includes the repository's C
 * (firmware_shim/core, all its files, and generated_c; the Makefile puts both folders on the include path for their
 * headers).
 * The generated steps (static here) are all included, the library functions (generated_c/flatquat.h) only where
 * the core calls them; a missing one is a build error. (fq_drag_accel and fq_flat_map_full are called only under
 * options this build leaves out: FQC_DRAG_ON and FQC_Q3_DIRECT_ON are 0, and the compiler drops those calls.)
 *
 * The app's choice of the core's compile-time options (fq_controller.h): FQC_LEAN, then
 *   FQC_OPT_MANUAL     kept: the adapter flies the firmware's attitude setpoints (cfclient's manual mode, a
 *                      setpoint with absolute roll and pitch) through fqc_set_attitude_reference.
 * and without, as the crazyflie profile uses none of them (a parameter set that asks for one is refused):
 *   FQC_OPT_DRAG       no drag coefficient has been identified for the Crazyflie (k_drag = 0);
 *   FQC_OPT_NUMERICAL  the analytic rates (FQC_RATES_ANALYTIC) are what flies; the numerical ones chatter;
 *   FQC_OPT_Q3_DIRECT  the heading comes as a yaw (FQC_Q3_FROM_YAW); q3 is the paper's simulation's input;
 *   FQC_OPT_CHART_INT  the integrator of (27) runs in the body frame (FQC_INT_Q_BODY, the core's design note
 *                      'Attitude layer').
 * The host build (bindings, tests, simulation) keeps them all. */
#define FQC_LEAN
#define FQC_OPT_MANUAL
#define FQC_UNITY /* one translation unit: the core's internal functions are static */
/* and the generated steps (fq_steps.h): the compiler may inline each into its call; the ones the options above
 * leave out are compiled and dropped (unused: no warning) */
#define FQ_STEP_LINKAGE static __attribute__((unused))
#include "../../core/fq_controller.c"
#include "../../core/fq_core_attitude.c"
#include "../../core/fq_core_chart.c"
#include "../../core/fq_core_math.c"
#include "../../core/fq_core_position.c"
#include "../../../generated_c/fq_attitude_step_body.c"
#include "../../../generated_c/fq_position_flat_step.c"
#include "../../../generated_c/fq_estimate_step.c"
#include "../../../generated_c/fq_mass_step.c"
#include "../../../generated_c/fq_position_check.c"
#include "../../../generated_c/fq_position_law_step.c"
#include "../../../generated_c/fq_position_law_step_drag.c"
#include "../../../generated_c/fq_attitude_step_chart.c"
#include "../../../generated_c/fq_step_constants.c"
#include "../../../generated_c/fq_velocity_update.c"
#include "../../../generated_c/fq_velocity_used.c"
#include "../../../generated_c/fq_motor_gain_step.c"
#include "../../../generated_c/fq_vehicles.c"
#include "../../../generated_c/fq_quat_mul.c"

/* The adapter's velocity correction (fq_app_velocity.c): the generated
 * steps are static in this unit, and the adapter is another, so it calls them through these. */
void fqa_velocity_update(const fq_measurement_t *m, const fq_velocity_set_t *c, fq_real n, const fq_velocity_t *x,
                         fq_velocity_t *x_next, fq_real *n_next);
void fqa_velocity_update(const fq_measurement_t *m, const fq_velocity_set_t *c, fq_real n, const fq_velocity_t *x,
                         fq_velocity_t *x_next, fq_real *n_next)
{
  fq_velocity_update(m, c, n, x, x_next, n_next);
}

void fqa_velocity_used(const fq_velocity_set_t *c, const fq_velocity_t *x, const fq_real vel[3], fq_real vel_used[3]);
void fqa_velocity_used(const fq_velocity_set_t *c, const fq_velocity_t *x, const fq_real vel[3], fq_real vel_used[3])
{
  fq_velocity_used(c, x, vel, vel_used);
}

/* The adapter's motor effectiveness estimate (fq_app_motors.c). */
void fqa_motor_gain_step(const fq_params_t *p, const fq_real int_q[3], fq_real thrust, const fq_real eta[4], fq_real arm,
                         fq_real t2t, fq_real tau, fq_real eta_next[4]);
void fqa_motor_gain_step(const fq_params_t *p, const fq_real int_q[3], fq_real thrust, const fq_real eta[4], fq_real arm,
                         fq_real t2t, fq_real tau, fq_real eta_next[4])
{
  fq_motor_gain_step(p, int_q, thrust, eta, FQ_C(1.0), arm, t2t, tau, eta_next);
}
