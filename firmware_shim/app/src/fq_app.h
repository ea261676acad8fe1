/* fq_app.h - what the files of the Crazyflie app share (not a public interface): its one instance, its settings,
 * its stages and the conversions every tick uses. fq_oot_controller.c's header says what the app is; each file's
 * header what it does. */
#ifndef FQ_APP_H
#define FQ_APP_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "autoconf.h" /* first: controller.h declares the OOT hooks only when CONFIG_CONTROLLER_OOT is set */
#include "controller.h"
#include "log.h"
#include "param.h"
#include "platform_defaults.h"

#include "fq_controller.h"
#include "fq_platform.h" /* generated: the vehicle of this platform (vehicles/), after autoconf.h */

#ifndef PARAM_ADD_WITH_CALLBACK /* a firmware stand-in without parameter callbacks (the bench's) */
#define PARAM_ADD_WITH_CALLBACK(TYPE, NAME, ADDRESS, CALLBACK) PARAM_ADD(TYPE, NAME, ADDRESS)
#endif

#if defined(__GNUC__)
#define FQA_NOINLINE __attribute__((noinline))
#define FQA_TICK __attribute__((noinline, noclone)) /* same arguments as controllerOutOfTree: called by a jump */
#define FQA_MAYBE_UNUSED __attribute__((unused))
#else
#define FQA_NOINLINE
#define FQA_TICK
#define FQA_MAYBE_UNUSED
#endif

#define FQA_DEG2RAD 0.017453292519943295f
#define FQA_G_MPS2 9.81f              /* m/s^2 per G of state->acc: the firmware's GRAVITY_MAGNITUDE */
#define FQA_MANUAL_THRUST_OFF 1000.0f /* legacy units: below this the manual mode stops the motors */
#define FQA_CARROT_MAX 1.0f           /* [m] velocity-mode position reference kept this close to the vehicle */
/* A velocity-mode step is followed as the firmware's own velocity mode follows one (position_controller_pid.c,
 * platform_defaults_cf2.h): its proportional gain PID_VEL_X_KP 25 deg of tilt per m/s is a first-order response
 * of time constant 1 / (g 25 pi / 180) = 0.234 s, its tilt limit PID_VEL_ROLL_MAX 20 deg an acceleration of
 * g tan(20 deg) = 3.57 m/s^2. */
#define FQA_VEL_TAU 0.234f            /* [s] */
#define FQA_VEL_ACC_MAX 3.57f         /* [m/s^2] */
/* Velocity from the position (fq_app_velocity.c): the correction's low-pass at five times the position loop's natural
 * frequency (vehicles/design.py POS_POLES, 6 rad/s), so that the velocity it corrects reaches the law with little
 * phase lag at the loop's crossover; the threshold at 2 of its noise's standard deviations (Gaussian noise passes
 * 11 % of its RMS: with the truth plus white noise the figures are those without the correction), its variance over
 * 1 s (the disturbance estimate's DOB_VAR_TAU); one step's inconsistency clamped at 0.5 m/s, twice the largest the
 * filter showed (0.23 m/s RMS on the figure-eight T = 4 s). */
#define FQA_VEL_BW 30.0f              /* [rad/s] */
#define FQA_VEL_K 2.0f                /* [-] */
#define FQA_VEL_VAR_TAU 1.0f          /* [s] */
#define FQA_VEL_CORR_MAX 0.5f         /* [m/s] */
#define FQA_POS_LAW_TICK 3u           /* the position step's law, this many ticks after POSITION_RATE's (fq_oot_controller.c) */
#define FQA_POS_END_TICK 5u           /* its end */
#define FQA_HEADING_TICK 9u           /* the vehicle's heading for the next position tick, when the heading is given up */
#define FQA_YAW_RATE_MAX 12.0f        /* [rad/s] the yaw gives way up to this yaw rate, then the thrust does: a 0.5 s
                                       * fault of one motor at 50 % turns the heading at 21 rad/s^2 (design.py
                                       * motor_fault_budget), 10.6 rad/s at its end, and is flown without losing
                                       * thrust; a third of the gyro's range (35 rad/s) */

/* Motor effectiveness (fq_app_motors.c): its time constant, four times the slowest attitude integrator's (the yaw's,
 * K_p,q / K_i,q = 160 / 300 = 0.53 s, vehicles/design.py), whose held torque it reads: it follows the integrator's
 * settled value, not its transient. Noise does not set it: in 20-40 s of hover with 2 m/s^2 of accelerometer noise
 * and 0.5 m/s^2 of bias (crazyflie21-white, seed 1, the CG centred) the estimate stayed within 0.004-0.005 of the
 * drawn motor gains at 0.5, 2 and 5 s alike (tests/test_motor_effectiveness.py flies the minute). */
#define FQA_ETA_TAU 2.0f              /* [s] */
#define FQA_STAGE_HOLD 50u           /* position ticks (0.5 s) a stage above nominal holds the heading given up */
#define FQA_VEL_TICK 7u               /* velocity from the position: its state, for the next position tick (a tick of
                                       * its own: tick 9 carries the heading's, FQA_HEADING_TICK) */

enum { FQA_OFF = 0, FQA_POSITION = 1, FQA_MANUAL = 2 };

typedef struct fq_app_s {
  /* what every attitude tick touches first (small offsets: single load/store instructions) */
  fqc_measurement_t meas_att; /* the attitude step's (q, omega): the attitude ticks between the position step's
                               * parts do not touch the position step's measurement */
  fqc_output_t out;
  fqc_state_t core;
  fqc_params_t user;          /* the PARAM variables; validated into core.p by fqc_set_params after a change */
  fqc_reference_t ref;
  fqc_measurement_t meas;     /* the position step's (its three parts read it; filled on its begin tick) */
  fq_velocity_t vel_x;        /* velocity from the position (fq_app_velocity.c) */
  fq_real vel_add[3];         /* [m/s] what it adds to the estimate's velocity (fq_velocity_used of vel_x: additive) */
  fq_real eta[4];             /* each motor's effectiveness estimate, M1..M4 (fq_app_motors.c) */
  float eta_tau;              /* PARAM: [s] the motor effectiveness estimate's time constant (fq_app_motors.c);
                               * not > 0 (0, NaN): the estimate holds */
  float carrot[3];            /* [m] position reference of velocity-mode / held axes */
  float vel_ref[3];           /* [m/s] velocity-mode reference: the setpoint's velocity along the ramp */
  float yaw_des;              /* [rad] integrated or held heading */
  setpoint_mode_t last_mode;
  uint8_t kind;               /* FQA_* */
  uint8_t stage;              /* FQA_STAGE_* of the last attitude tick (LOG ctrlFq.stage) */
  float psi_meas;             /* [rad] the vehicle's heading (twist about z) on the last FQA_HEADING_TICK */
  uint8_t stage_seen;         /* the OR of the stages of the attitude ticks since the last position tick */
  uint8_t stage_ticks;        /* position ticks left of the hold after a stage above nominal: the heading is given
                               * up while not 0 */
  uint8_t mode_tag;           /* incremented on every setpoint mode change (the core resets its integrators) */
  uint8_t reset_request;      /* PARAM: write 1 to reset the integrators */
  uint8_t pos_split;          /* PARAM: not 0 (default 1): the position step in three parts on ticks 1, 3, 5 mod 10
                               * (no tick carries a whole step); 0: whole on ticks 1 mod 10 (its reference 4 ms
                               * sooner) */
  uint8_t fresh;              /* 1 until the first position tick after init or a mode change */
  uint8_t vel_primed;         /* velocity from the position: 1 once vel_x holds a previous position */
  uint8_t vel_n;              /* its samples while the variance is a running mean */
  uint8_t vel_src;            /* PARAM: the velocity the position law reads: 1 (default) the estimate's corrected by
                               * its position's rate (velocity from the position, fq_app_velocity.c), 0 the estimate's */
  uint8_t jerk_tag;           /* mode_tag of the jerk in ref.jerk (the previous position tick's): snap needs it */
  volatile uint8_t param_gen; /* bumped by the PARAM callback (param task) */
  uint8_t param_seen;         /* param_gen when user was last handed to the core (stabilizer task) */
  /* logging */
  float q_ref_world[4];
  uint32_t status;
} fq_app_t;

extern fq_app_t fqa_app; /* the one instance (fq_oot_controller.c) */

/* The stages of degradation at the motors, in their order (LOG ctrlFq.stage, status bits FQC_ST_YAW_YIELD and
 * FQC_ST_DESCENT): */
enum { FQA_STAGE_NOMINAL = 0, /* the motors give the command */
       FQA_STAGE_YAW = 1,     /* the yaw torque gives way: the heading drifts, the yaw rate stays within its bound */
       FQA_STAGE_DESCENT = 2  /* the thrust gives way: the yaw rate is held at its bound, the attitude kept */
};

/* The status bits of each stage (the position ticks report the last attitude tick's too). */
extern const uint32_t fqa_stage_bits[3]; /* 0u, FQC_ST_YAW_YIELD, FQC_ST_DESCENT */
#define FQA_STAGE_BITS() (fqa_stage_bits[fqa_app.stage])

/* fq_core_unity.c: the generated fq_velocity_update, fq_velocity_used and fq_motor_gain_step, static there */
void fqa_velocity_update(const fq_measurement_t *m, const fq_velocity_set_t *c, fq_real n, const fq_velocity_t *x,
                         fq_velocity_t *x_next, fq_real *n_next);
void fqa_velocity_used(const fq_velocity_set_t *c, const fq_velocity_t *x, const fq_real vel[3], fq_real vel_used[3]);
void fqa_motor_gain_step(const fq_params_t *p, const fq_real int_q[3], fq_real thrust, const fq_real eta[4], fq_real arm,
                         fq_real t2t, fq_real tau, fq_real eta_next[4]);

static inline float clampf_app(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* Three consecutive floats of a firmware struct (x, y, z) into the core's vector. */
static inline __attribute__((always_inline)) void copy3(fq_real *dst, const float *src)
{
#ifdef FQ_DOUBLE
  for (int i = 0; i < 3; i++) {
    dst[i] = src[i];
  }
#else
  memcpy(dst, src, 3 * sizeof(float));
#endif
}

_Static_assert(offsetof(struct vec3_s, y) == offsetof(struct vec3_s, x) + sizeof(float) &&
                   offsetof(struct vec3_s, z) == offsetof(struct vec3_s, x) + 2 * sizeof(float),
               "vec3_s: x, y, z consecutive");
_Static_assert(offsetof(quaternion_t, y) == offsetof(quaternion_t, x) + sizeof(float) &&
                   offsetof(quaternion_t, z) == offsetof(quaternion_t, x) + 2 * sizeof(float),
               "quaternion_t: x, y, z consecutive");
_Static_assert(offsetof(Axis3f, y) == offsetof(Axis3f, x) + sizeof(float) &&
                   offsetof(Axis3f, z) == offsetof(Axis3f, x) + 2 * sizeof(float),
               "Axis3f: x, y, z consecutive");

/* state -> core measurement, the part both steps read: the firmware's quaternion is scalar last */
static inline __attribute__((always_inline)) void read_attitude(const state_t *state, fqc_measurement_t *m)
{
  m->q[0] = state->attitudeQuaternion.w;
  copy3(&m->q[1], &state->attitudeQuaternion.x);
}

/* Between the app's files (what each does: its file's header): */
/* fq_app_setpoint.c: the position tick's reference from the setpoint, the manual mode's attitude */
void fqa_position_tick(const setpoint_t *sp);
void fqa_manual_tick(const setpoint_t *sp);
/* fq_app_velocity.c: velocity from the position */
void fqa_velocity_apply(fqc_measurement_t *m);
void fqa_velocity_tick(const state_t *state);
/* fq_app_motors.c: the motors' share (the stages of degradation) and each motor's effectiveness */
float fqa_yaw_yield(float thrust, float tau_x, float tau_y, float tau_z, float wz, uint8_t *limited,
                    uint8_t *yaw_lowered, uint8_t *stage);
void fqa_motor_gain_tick(void);

#endif /* FQ_APP_H */
