/* fq_oot_controller.c - the flatquat controller as a Crazyflie out-of-tree controller (stabilizer.controller = 6).
 *
 * The controller itself is firmware_shim/core (fq_controller.c) on top of generated_c/; this file is the thin
 * firmware wrapper: the single global instance, the tick gating, the setpoint modes, the PARAM/LOG groups, and
 * every unit and convention conversion between the firmware's structs and the core (here and only here):
 *   state->attitudeQuaternion is {x, y, z, w} (q0 aliases x!)  -> core q = [w, x, y, z] (scalar first)
 *   sensors->gyro in deg/s (body)                              -> omega in rad/s
 *   state->position, state->velocity (world, m, m/s)           -> as is (state->attitude, legacy Euler with
 *                                                                  pitch inverted, is not used)
 *   setpoint->attitude.* and attitudeRate.* in deg, deg/s      -> rad, rad/s; setpoint pitch is legacy
 *                                                                  (inverted): pitch = -setpoint->attitude.pitch
 *   setpoint->thrust legacy 0..65535                           -> N: thrust / 65535 * 4 * THRUST_MAX
 *   output: controlModeForceTorque, thrustSi in N, torque[3] in N m (body), every field set.
 *
 * Rates (stabilizer loop 1 kHz, RATE_DO_EXECUTE): attitude step on ATTITUDE_RATE ticks (even ticks, 500 Hz),
 * position step on POSITION_RATE ticks shifted by one (ticks 1 mod 10, 100 Hz), so no tick runs both; control
 * is written only by the attitude step and left untouched on every other tick.
 *
 * Setpoint modes (setpoint->mode, per axis):
 *   position    x, y, z all enabled. Per axis: modeAbs takes position, velocity, acceleration, jerk (the
 *               high-level commander's; full-state setpoints carry jerk 0); modeVelocity takes the velocity
 *               (world frame, or the yaw frame when velocity_body) and integrates the position reference from
 *               the position where the mode began; a disabled axis while z is enabled holds the position where
 *               the mode began (altitude-hold packets: their roll/pitch are ignored).
 *   manual      z disabled, roll and pitch modeAbs: q_ref from roll, pitch (legacy sign) and yaw (ZYX, as the
 *               firmware's rpy2quat), thrust from setpoint->thrust; roll/pitch rate mode flies level.
 *   off         nothing enabled, or manual thrust below 1000/65535: motors off (thrust and torque 0), the
 *               controller is reset.
 *   Yaw: modeAbs -> attitude.yaw (deg) with attitudeRate.yaw as the rate feed-forward; modeVelocity ->
 *   attitudeRate.yaw integrated from the heading where the mode began; otherwise mode.quat == modeAbs ->
 *   the twist yaw 2 atan2(z, w) of attitudeQuaternion (full-state setpoints); otherwise the heading where the
 *   mode began is held.
 *   yaw -> q3: the core turns the heading psi into the flat output q3 = sqrt((1 + a_z/|a|)/2) sin(psi/2) of the
 *   commanded thrust direction a/|a| (swing-twist; fq_controller.c, item 2), in its chart frame.
 *   Any change of setpoint->mode resets the integrators (through the core's mode tag).
 */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "autoconf.h" /* first: controller.h declares the OOT hooks only when CONFIG_CONTROLLER_OOT is set */
#include "controller.h"
#include "log.h"
#include "param.h"
#include "platform_defaults.h"

#include "fq_controller.h"

#if defined(__GNUC__)
#define FQA_NOINLINE __attribute__((noinline))
#else
#define FQA_NOINLINE
#endif

#define FQA_DEG2RAD 0.017453292519943295f
#define FQA_MANUAL_THRUST_OFF 1000.0f /* legacy units: below this the manual mode stops the motors */
#define FQA_THRUST_SHARE 0.8333f      /* share of 4 * THRUST_MAX the position loop may command */
#define FQA_TORQUE_SHARE 0.25f        /* share of THRUST_MAX per motor for each torque axis */
#define FQA_CARROT_MAX 1.0f           /* [m] velocity-mode position reference kept this close to the vehicle */

enum { FQA_OFF = 0, FQA_POSITION = 1, FQA_MANUAL = 2 };

typedef struct fq_app_s {
  fqc_state_t core;
  fqc_reference_t ref;
  fqc_measurement_t meas;
  fqc_output_t out;
  float carrot[3];            /* [m] position reference of velocity-mode / held axes */
  float yaw_des;              /* [rad] integrated or held heading */
  setpoint_mode_t last_mode;
  uint8_t kind;               /* FQA_* */
  uint8_t mode_tag;           /* incremented on every setpoint mode change (the core resets its integrators) */
  uint8_t reset_request;      /* PARAM: write 1 to reset the integrators */
  uint8_t fresh;              /* 1 until the first position tick after init or a mode change */
  fq_real q_manual[4];        /* manual mode reference attitude, world */
  /* logging */
  float q_ref_world[4];
  uint32_t status;
} fq_app_t;

static fq_app_t g_app;

static float clampf_app(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

static void params_for_platform(fqc_params_t *p)
{
  fqc_params_crazyflie(p);
  p->mass = CF_MASS;                                                    /* kg (thrust-upgrade kit aware) */
  p->thrust_max = FQA_THRUST_SHARE * 4.0f * THRUST_MAX;                 /* N */
  const float df = FQA_TORQUE_SHARE * THRUST_MAX;                        /* N per motor per axis */
  p->torque_max[0] = 4.0f * (0.707106781f * ARM_LENGTH) * df;           /* N m, power_distribution geometry */
  p->torque_max[1] = p->torque_max[0];
  p->torque_max[2] = 4.0f * THRUST2TORQUE * df;
  p->dt_pos = 1.0f / (float)POSITION_RATE;                              /* s */
  p->dt_att = 1.0f / (float)ATTITUDE_RATE;                              /* s */
  p->att_phase = 1.0f / (float)RATE_MAIN_LOOP;                          /* s: attitude tick follows one later */
}

void controllerOutOfTreeInit(void)
{
  memset(&g_app, 0, sizeof(g_app));
  fqc_params_t *p = &g_app.core.p;
  params_for_platform(p);
  fqc_init(&g_app.core, p);
  g_app.fresh = 1;
  g_app.q_ref_world[0] = 1.0f;
}

bool controllerOutOfTreeTest(void) { return fqc_params_valid(&g_app.core.p) == 1; }

/* state and sensors -> core measurement (the conversions) */
static void read_measurement(const sensorData_t *sensors, const state_t *state)
{
  fqc_measurement_t *m = &g_app.meas;
  m->pos[0] = state->position.x;
  m->pos[1] = state->position.y;
  m->pos[2] = state->position.z;
  m->vel[0] = state->velocity.x;
  m->vel[1] = state->velocity.y;
  m->vel[2] = state->velocity.z;
  m->q[0] = state->attitudeQuaternion.w; /* scalar last in the firmware, first in the core */
  m->q[1] = state->attitudeQuaternion.x;
  m->q[2] = state->attitudeQuaternion.y;
  m->q[3] = state->attitudeQuaternion.z;
  m->omega[0] = FQA_DEG2RAD * sensors->gyro.x; /* deg/s -> rad/s */
  m->omega[1] = FQA_DEG2RAD * sensors->gyro.y;
  m->omega[2] = FQA_DEG2RAD * sensors->gyro.z;
}

static uint8_t classify(const setpoint_t *sp)
{
  const setpoint_mode_t *md = &sp->mode;
  if (md->z != modeDisable) {
    return FQA_POSITION;
  }
  if (md->x == modeDisable && md->y == modeDisable && (md->roll != modeDisable || md->pitch != modeDisable) &&
      sp->thrust >= FQA_MANUAL_THRUST_OFF) {
    return FQA_MANUAL;
  }
  return FQA_OFF;
}

/* On a mode change: re-start the integrated references from where the vehicle is. */
static void begin_mode(void)
{
  for (int i = 0; i < 3; i++) {
    g_app.carrot[i] = g_app.meas.pos[i];
  }
  g_app.yaw_des = fqc_twist_yaw(g_app.meas.q);
  g_app.mode_tag++;
  fqc_reset_integrators(&g_app.core);
}

/* The heading reference [rad] and its rate [rad/s] for this position tick. */
static void yaw_reference(const setpoint_t *sp, fq_real dt, fq_real *yaw, fq_real *rate)
{
  const setpoint_mode_t *md = &sp->mode;
  *rate = 0.0f;
  if (md->yaw == modeAbs) {
    g_app.yaw_des = FQA_DEG2RAD * sp->attitude.yaw;
    *rate = FQA_DEG2RAD * sp->attitudeRate.yaw;
  } else if (md->yaw == modeVelocity) {
    *rate = FQA_DEG2RAD * sp->attitudeRate.yaw;
    g_app.yaw_des += *rate * dt;
    if (g_app.yaw_des > 3.14159265f) {
      g_app.yaw_des -= 6.28318531f;
    } else if (g_app.yaw_des < -3.14159265f) {
      g_app.yaw_des += 6.28318531f;
    }
  } else if (md->quat == modeAbs) {
    const quaternion_t *sq = &sp->attitudeQuaternion;
    const fq_real q[4] = {sq->w, sq->x, sq->y, sq->z};
    g_app.yaw_des = fqc_twist_yaw(q);
    *rate = FQA_DEG2RAD * sp->attitudeRate.yaw;
  }
  if (!isfinite(g_app.yaw_des)) {
    g_app.yaw_des = fqc_twist_yaw(g_app.meas.q); /* a non-finite setpoint must not stick (0 if q is bad too) */
  }
  *yaw = g_app.yaw_des;
}

static float axis_of(const struct vec3_s *v, int i) { return i == 0 ? v->x : (i == 1 ? v->y : v->z); }

static stab_mode_t axis_mode(const setpoint_mode_t *md, int i) { return i == 0 ? md->x : (i == 1 ? md->y : md->z); }

/* Not inlined, and without local arrays: keeps the stabilizer task's worst stack path short. */
FQA_NOINLINE static void position_tick(const setpoint_t *sp)
{
  fqc_reference_t *r = &g_app.ref;
  const float dt = g_app.core.p.dt_pos;
  yaw_reference(sp, dt, &r->yaw, &r->yaw_rate);
  for (int i = 0; i < 3; i++) {
    r->vel[i] = axis_of(&sp->velocity, i);
  }
  if (sp->velocity_body) {
    /* body (yaw) frame -> world, by the measured heading */
    fq_real s;
    fq_real c;
    fqc_sincos(fqc_twist_yaw(g_app.meas.q), &s, &c);
    const float vx = r->vel[0];
    r->vel[0] = c * vx - s * r->vel[1];
    r->vel[1] = s * vx + c * r->vel[1];
  }
  for (int i = 0; i < 3; i++) {
    const stab_mode_t md = axis_mode(&sp->mode, i);
    r->snap[i] = 0.0f; /* the firmware's setpoint has no snap */
    if (md == modeAbs) {
      r->pos[i] = axis_of(&sp->position, i);
      r->acc[i] = axis_of(&sp->acceleration, i);
      r->jerk[i] = axis_of(&sp->jerk, i);
      if (isfinite(r->pos[i])) {
        g_app.carrot[i] = r->pos[i];
      }
    } else {
      if (md != modeVelocity) {
        r->vel[i] = 0.0f; /* disabled axis: hold */
      }
      const float c = clampf_app(g_app.carrot[i] + r->vel[i] * dt, g_app.meas.pos[i] - FQA_CARROT_MAX,
                                 g_app.meas.pos[i] + FQA_CARROT_MAX);
      if (isfinite(c)) {
        g_app.carrot[i] = c; /* a non-finite velocity or position must not stick */
      }
      r->pos[i] = g_app.carrot[i];
      r->acc[i] = 0.0f;
      r->jerk[i] = 0.0f;
    }
  }
  r->yaw_acc = 0.0f;
  r->q3 = 0.0f;
  r->q3_dot = 0.0f;
  r->q3_ddot = 0.0f;
  r->mode = g_app.mode_tag;
  g_app.status = fqc_position_step(&g_app.core, r, &g_app.meas);
}

FQA_NOINLINE static void manual_tick(const setpoint_t *sp)
{
  fq_real yaw;
  fq_real yaw_rate;
  yaw_reference(sp, g_app.core.p.dt_pos, &yaw, &yaw_rate);
  const float roll = (sp->mode.roll == modeAbs) ? FQA_DEG2RAD * sp->attitude.roll : 0.0f;
  const float pitch = (sp->mode.pitch == modeAbs) ? -FQA_DEG2RAD * sp->attitude.pitch : 0.0f; /* legacy sign */
  fq_real *q = g_app.q_manual;
  fqc_quat_from_rpy(roll, pitch, yaw, q); /* ZYX, as the firmware's rpy2quat */
  const float thrust = sp->thrust / 65535.0f * (4.0f * THRUST_MAX); /* legacy units -> N */
  g_app.status = fqc_set_attitude_reference(&g_app.core, q, thrust, &g_app.meas);
}

static void motors_off(control_t *control)
{
  control->controlMode = controlModeForceTorque;
  control->thrustSi = 0.0f;
  control->torque[0] = 0.0f;
  control->torque[1] = 0.0f;
  control->torque[2] = 0.0f;
}

void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep)
{
  const stabilizerStep_t shifted = stabilizerStep - 1u; /* RATE_DO_EXECUTE does not parenthesise its TICK */
  const bool do_position = RATE_DO_EXECUTE(POSITION_RATE, shifted);
  const bool do_attitude = RATE_DO_EXECUTE(ATTITUDE_RATE, stabilizerStep);
  if (!do_position && !do_attitude) {
    return; /* control untouched */
  }
  read_measurement(sensors, state);

  if (do_position) {
    if (g_app.reset_request) {
      fqc_reset_integrators(&g_app.core);
      g_app.reset_request = 0;
    }
    const uint8_t kind = classify(setpoint);
    if (g_app.fresh || kind != g_app.kind || memcmp(&setpoint->mode, &g_app.last_mode, sizeof(setpoint_mode_t))) {
      if (kind == FQA_OFF) {
        fqc_reset(&g_app.core);
      }
      begin_mode();
      g_app.last_mode = setpoint->mode;
      g_app.kind = kind;
      g_app.fresh = 0;
    }
    if (kind == FQA_POSITION) {
      position_tick(setpoint);
    } else if (kind == FQA_MANUAL) {
      manual_tick(setpoint);
    } else {
      g_app.status = 0;
    }
    fqc_reference_world(&g_app.core, g_app.q_ref_world);
    return; /* the position step does not write control */
  }

  if (g_app.kind == FQA_OFF || g_app.fresh) {
    motors_off(control);
    return;
  }
  fqc_attitude_step(&g_app.core, &g_app.meas, &g_app.out);
  control->controlMode = controlModeForceTorque;
  control->thrustSi = g_app.out.thrust;     /* N */
  control->torque[0] = g_app.out.torque[0]; /* N m */
  control->torque[1] = g_app.out.torque[1];
  control->torque[2] = g_app.out.torque[2];
  g_app.status = g_app.out.status;
}

/* Parameters: the core's, named after the paper's symbols (x, y, z; roll, pitch, yaw for the attitude). */
PARAM_GROUP_START(ctrlFq)
PARAM_ADD(PARAM_FLOAT, KpXi_x, &g_app.core.p.kp_xi[0])
PARAM_ADD(PARAM_FLOAT, KpXi_y, &g_app.core.p.kp_xi[1])
PARAM_ADD(PARAM_FLOAT, KpXi_z, &g_app.core.p.kp_xi[2])
PARAM_ADD(PARAM_FLOAT, KdXi_x, &g_app.core.p.kd_xi[0])
PARAM_ADD(PARAM_FLOAT, KdXi_y, &g_app.core.p.kd_xi[1])
PARAM_ADD(PARAM_FLOAT, KdXi_z, &g_app.core.p.kd_xi[2])
PARAM_ADD(PARAM_FLOAT, KiXi_x, &g_app.core.p.ki_xi[0])
PARAM_ADD(PARAM_FLOAT, KiXi_y, &g_app.core.p.ki_xi[1])
PARAM_ADD(PARAM_FLOAT, KiXi_z, &g_app.core.p.ki_xi[2])
PARAM_ADD(PARAM_FLOAT, KpQ_x, &g_app.core.p.kp_q[0])
PARAM_ADD(PARAM_FLOAT, KpQ_y, &g_app.core.p.kp_q[1])
PARAM_ADD(PARAM_FLOAT, KpQ_z, &g_app.core.p.kp_q[2])
PARAM_ADD(PARAM_FLOAT, KdQ_x, &g_app.core.p.kd_q[0])
PARAM_ADD(PARAM_FLOAT, KdQ_y, &g_app.core.p.kd_q[1])
PARAM_ADD(PARAM_FLOAT, KdQ_z, &g_app.core.p.kd_q[2])
PARAM_ADD(PARAM_FLOAT, KiQ_x, &g_app.core.p.ki_q[0])
PARAM_ADD(PARAM_FLOAT, KiQ_y, &g_app.core.p.ki_q[1])
PARAM_ADD(PARAM_FLOAT, KiQ_z, &g_app.core.p.ki_q[2])
PARAM_ADD(PARAM_FLOAT, mass, &g_app.core.p.mass)
PARAM_ADD(PARAM_FLOAT, J_x, &g_app.core.p.J[0])
PARAM_ADD(PARAM_FLOAT, J_y, &g_app.core.p.J[1])
PARAM_ADD(PARAM_FLOAT, J_z, &g_app.core.p.J[2])
PARAM_ADD(PARAM_FLOAT, dragK, &g_app.core.p.k_drag)
PARAM_ADD(PARAM_FLOAT, thrustMax, &g_app.core.p.thrust_max)
PARAM_ADD(PARAM_FLOAT, accZMin, &g_app.core.p.acc_z_min)
PARAM_ADD(PARAM_FLOAT, tiltMax, &g_app.core.p.tilt_max)
PARAM_ADD(PARAM_FLOAT, tauMax_x, &g_app.core.p.torque_max[0])
PARAM_ADD(PARAM_FLOAT, tauMax_y, &g_app.core.p.torque_max[1])
PARAM_ADD(PARAM_FLOAT, tauMax_z, &g_app.core.p.torque_max[2])
PARAM_ADD(PARAM_FLOAT, iXiMax_x, &g_app.core.p.int_xi_max[0])
PARAM_ADD(PARAM_FLOAT, iXiMax_y, &g_app.core.p.int_xi_max[1])
PARAM_ADD(PARAM_FLOAT, iXiMax_z, &g_app.core.p.int_xi_max[2])
PARAM_ADD(PARAM_FLOAT, iXiBand, &g_app.core.p.int_xi_band)
PARAM_ADD(PARAM_FLOAT, iQMax_x, &g_app.core.p.int_q_max[0])
PARAM_ADD(PARAM_FLOAT, iQMax_y, &g_app.core.p.int_q_max[1])
PARAM_ADD(PARAM_FLOAT, iQMax_z, &g_app.core.p.int_q_max[2])
PARAM_ADD(PARAM_FLOAT, posErrMax, &g_app.core.p.pos_err_max)
PARAM_ADD(PARAM_FLOAT, velErrMax, &g_app.core.p.vel_err_max)
PARAM_ADD(PARAM_FLOAT, chartBand, &g_app.core.p.chart_band)
PARAM_ADD(PARAM_UINT8, rateSrc, &g_app.core.p.rate_source)
PARAM_ADD(PARAM_UINT8, q3Src, &g_app.core.p.q3_source)
PARAM_ADD(PARAM_UINT8, extrap, &g_app.core.p.extrapolate)
PARAM_ADD(PARAM_UINT8, reset, &g_app.reset_request)
PARAM_GROUP_STOP(ctrlFq)

LOG_GROUP_START(ctrlFq)
LOG_ADD(LOG_FLOAT, errX, &g_app.core.pos_err[0])
LOG_ADD(LOG_FLOAT, errY, &g_app.core.pos_err[1])
LOG_ADD(LOG_FLOAT, errZ, &g_app.core.pos_err[2])
LOG_ADD(LOG_FLOAT, verrX, &g_app.core.vel_err[0])
LOG_ADD(LOG_FLOAT, verrY, &g_app.core.vel_err[1])
LOG_ADD(LOG_FLOAT, verrZ, &g_app.core.vel_err[2])
LOG_ADD(LOG_FLOAT, accX, &g_app.core.acc_cmd[0])
LOG_ADD(LOG_FLOAT, accY, &g_app.core.acc_cmd[1])
LOG_ADD(LOG_FLOAT, accZ, &g_app.core.acc_cmd[2])
LOG_ADD(LOG_FLOAT, qr0, &g_app.q_ref_world[0])
LOG_ADD(LOG_FLOAT, qr1, &g_app.q_ref_world[1])
LOG_ADD(LOG_FLOAT, qr2, &g_app.q_ref_world[2])
LOG_ADD(LOG_FLOAT, qr3, &g_app.q_ref_world[3])
LOG_ADD(LOG_FLOAT, qerrX, &g_app.core.qv_err[0])
LOG_ADD(LOG_FLOAT, qerrY, &g_app.core.qv_err[1])
LOG_ADD(LOG_FLOAT, qerrZ, &g_app.core.qv_err[2])
LOG_ADD(LOG_FLOAT, intX, &g_app.core.int_xi[0])
LOG_ADD(LOG_FLOAT, intY, &g_app.core.int_xi[1])
LOG_ADD(LOG_FLOAT, intZ, &g_app.core.int_xi[2])
LOG_ADD(LOG_FLOAT, chartYaw, &g_app.core.chart_yaw)
LOG_ADD(LOG_FLOAT, thrust, &g_app.out.thrust)
LOG_ADD(LOG_FLOAT, tauX, &g_app.out.torque[0])
LOG_ADD(LOG_FLOAT, tauY, &g_app.out.torque[1])
LOG_ADD(LOG_FLOAT, tauZ, &g_app.out.torque[2])
LOG_ADD(LOG_UINT32, status, &g_app.status)
LOG_ADD(LOG_UINT8, kind, &g_app.kind)
LOG_GROUP_STOP(ctrlFq)
