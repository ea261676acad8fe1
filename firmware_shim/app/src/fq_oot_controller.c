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
 *   setpoint->jerk (m/s^3, world), no snap field               -> snap (m/s^4, world) derived here, below
 *   output: controlModeForceTorque, thrustSi in N, torque[3] in N m (body), every field set.
 *
 * Rates (stabilizer loop 1 kHz, RATE_DO_EXECUTE): attitude step on ATTITUDE_RATE ticks (even ticks, 500 Hz), position
 * step (100 Hz) in three parts on three of the odd ticks between them, so no tick runs two steps: its begin
 * (parameters, setpoint, measurement, the input check) on POSITION_RATE ticks shifted by one (ticks 1 mod 10), its
 * law (the disturbance estimate, (20), guard, integrator) on ticks 3 mod 10, its end (chart, q_r, T and their rates)
 * on ticks 5 mod 10 (fqc_position_begin / _law / _end; a tick carries one part, not a whole position step, which
 * keeps the worst tick short); the velocity correction's state on ticks 7 mod 10 ('Velocity from the position'
 * below). The reference is computed from the begin tick's inputs and takes effect on the first attitude tick after
 * the end; the attitude ticks extrapolate it from the end (att_phase = 1 ms, as when the whole
 * step ran on one tick). Extrapolating it from the time of its inputs instead (att_phase = 5 ms, the consistent
 * choice on paper) was measured worse: figure-eight T = 4 s on crazyflie21, seed 1, 20 ms motor lag (`flatquat
 * simulate --profile crazyflie --seed 1 --vehicle crazyflie21 --motor-lag 0.02 --scenario figure8 --period 4`; the
 * figures are in firmware_shim/README.md). PARAM posSplit = 0 runs the whole step on the begin tick instead (its
 * reference 4 ms sooner: the disturbance cases recover faster, the tick is the whole step's; docs/figures/results.md
 * and the README give both). The manual mode sets its reference on the begin tick. control is written only by the
 * attitude step and left untouched on every other tick.
 *
 *
 * The app's files, one concept each (fq_app.h holds what they share):
 *   fq_oot_controller.c  this: the firmware's hooks, the tick gating, the parameters, the PARAM/LOG groups
 *   fq_app_setpoint.c    the setpoint modes: the position step's reference, the manual mode's attitude, the snap
 *   fq_app_velocity.c    velocity from the position (the firmware filter's inconsistency, corrected)
 *   fq_app_motors.c      the motors' share: the stages of degradation, each motor's effectiveness
 *   fq_core_unity.c      the controller core and the generated steps, compiled into the app
 *
 * Parameters: the PARAM variables are a copy of the core's (fqa_app.user); every one has a callback (run by the
 * firmware's param task after a write) that bumps a counter, and the next position tick hands the copy to
 * fqc_set_params(), which validates it once and derives the step constants. So the core never runs on a
 * value that has not been validated, and no step validates anything. An invalid set: FQC_ST_BAD_PARAMS, zero
 * thrust and torque, until a valid one is written.
 *
 * Attitude layer (the core's design note 'Attitude layer'): PARAM iQFrame (1: the attitude integrator in the body
 * frame, 0: the paper's (27)) and leadTau (s, the motors' time constant the lead on the attitude feedback
 * compensates; 0 = off; measure it on the vehicle, e.g. from a thrust step, before raising the attitude gains).
 *
 * Acceleration: state->acc (G, world frame, z without gravity; filled as a full vector by the Kalman estimator,
 * the one position flight uses) is the measurement of the core's acceleration feedback (fq_controller.c, design
 * note 'Disturbance estimate'; PARAM dobBw = 0 turns it off, e.g. with the complementary estimator, which fills
 * only z).
 *
 * Cost: each tick copies only what its step reads (position tick: position, velocity, acceleration, quaternion;
 * attitude tick: quaternion, gyro), the reference fields the setpoint never sets (yaw acceleration, q3) are
 * zeroed once, and the all-axes-modeAbs setpoint of the high-level commander is copied without per-axis branches
 * (but its jerk and snap: one loop of three).
 */
#include "fq_app.h"

fq_app_t fqa_app;

/* The status bits of each stage (the position ticks report the last attitude tick's too). */
const uint32_t fqa_stage_bits[3] = {0u, FQC_ST_YAW_YIELD, FQC_ST_DESCENT};

static void params_for_platform(fqc_params_t *p)
{
  /* the vehicle of this platform (vehicles/<name>.py through vehicles/design.py), then what the firmware's own
   * platform constants give: this build's CF_MASS (the thrust-upgrade kit and menuconfig's mass are honoured),
   * THRUST_MAX, ARM_LENGTH and THRUST2TORQUE */
  fqc_params_vehicle(p, &FQ_PLATFORM_PROFILE);
  p->mass = CF_MASS;                                                       /* kg */
  /* each motor keeps FQ_PLATFORM_THRUST_RESERVE of THRUST_MAX for the worst steady torque at hover; the position
   * loop may command the rest */
  p->thrust_max = 4.0f * (1.0f - FQ_PLATFORM_THRUST_RESERVE) * THRUST_MAX; /* N */
  {
    /* the tilt at which that thrust just holds the weight, acos(m g / thrust_max) (design.py profile) */
    const float w = CF_MASS * FQA_G_MPS2;
    const float h2 = p->thrust_max * p->thrust_max - w * w;
    /* atan2(sqrt(h2), w) as half the twist angle of [w, 0, 0, sqrt(h2)] (the core's atan2, no libm) */
    const fq_real q[4] = {w, 0.0f, 0.0f, (h2 > 0.0f) ? sqrtf(h2) : 0.0f};
    p->tilt_max = (h2 > 0.0f) ? 0.5f * fqc_twist_yaw(q) : 0.1f; /* a vehicle that cannot hover: a token limit */
  }
  const float df = FQ_VEHICLE_TORQUE_SHARE * THRUST_MAX;              /* N per motor per torque axis */
  p->torque_max[0] = 4.0f * (0.707106781f * ARM_LENGTH) * df;        /* N m, power_distribution geometry */
  p->torque_max[1] = p->torque_max[0];
  p->torque_max[2] = 4.0f * THRUST2TORQUE * df;
  p->dt_pos = 1.0f / (float)POSITION_RATE;                              /* s */
  p->dt_att = 1.0f / (float)ATTITUDE_RATE;                              /* s */
  p->att_phase = 1.0f / (float)RATE_MAIN_LOOP; /* s: from the position step's end to the next attitude tick (see
                                                * the header: measured against 5 ms, the age of its inputs) */
}

/* PARAM callback (the param task, after a write): the stabilizer hands the copy to the core on its next position
 * tick.
 * (Unused only with a stand-in that has no callbacks.) */
FQA_MAYBE_UNUSED static void params_changed(void) { fqa_app.param_gen++; }

void controllerOutOfTreeInit(void)
{
  memset(&fqa_app, 0, sizeof(fqa_app)); /* also the reference fields no setpoint sets: yaw_acc, q3 */
  params_for_platform(&fqa_app.user);
  fqa_app.vel_src = 1; /* PARAM velSrc: before the stored one is copied in */
  fqa_app.eta_tau = FQA_ETA_TAU; /* PARAM etaTau: likewise */
  for (int i = 0; i < 4; i++) {
    fqa_app.eta[i] = 1.0f;
  }
  /* The parameters stored on the vehicle (PARAM_PERSISTENT, cflib's param.persistent_store): the param task copied
   * them into fqa_app.user at boot (param_task.c paramInit), before the stabilizer's init (system.c) runs this one,
   * whose memset and platform defaults replaced them; copy them again (param_logic.c: a copy, no callbacks). */
  paramLogicStorageInit();
  fqc_init(&fqa_app.core, &fqa_app.user);
  fqa_app.param_seen = fqa_app.param_gen; /* the core has fqa_app.user */
  fqa_app.fresh = 1;
  fqa_app.pos_split = 1;
  fqa_app.q_ref_world[0] = 1.0f;
}

bool controllerOutOfTreeTest(void) { return fqc_params_valid(&fqa_app.user) == 1; }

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

/* setpoint->mode changed? (7 one-byte enums on the target: two overlapping word loads per side) */
static int mode_differs(const setpoint_mode_t *a, const setpoint_mode_t *b)
{
  if (sizeof(setpoint_mode_t) == 7u) {
    uint32_t a0, a1, b0, b1;
    memcpy(&a0, a, 4);
    memcpy(&a1, (const char *)a + 3, 4);
    memcpy(&b0, b, 4);
    memcpy(&b1, (const char *)b + 3, 4);
    return ((a0 ^ b0) | (a1 ^ b1)) != 0u;
  }
  return memcmp(a, b, sizeof(setpoint_mode_t)) != 0;
}

/* On a mode change: re-start the integrated references from where the vehicle is. */
static void begin_mode(void)
{
  for (int i = 0; i < 3; i++) {
    fqa_app.carrot[i] = fqa_app.meas.pos[i];
    fqa_app.vel_ref[i] = isfinite(fqa_app.meas.vel[i]) ? fqa_app.meas.vel[i] : 0.0f; /* the ramp starts bumpless */
  }
  fqa_app.yaw_des = fqc_twist_yaw(fqa_app.meas.q);
  fqa_app.jerk_tag = fqa_app.mode_tag++; /* ref.jerk is the old mode's: no snap on this mode's first tick (also after
                                      * 256 mode changes without a position tick) */
  fqa_app.ref.mode = fqa_app.mode_tag;
  fqc_reset_integrators(&fqa_app.core);
}

static void motors_off(control_t *control)
{
  control->controlMode = controlModeForceTorque;
  control->thrustSi = 0.0f;
  control->torque[0] = 0.0f;
  control->torque[1] = 0.0f;
  control->torque[2] = 0.0f;
}

/* The two kinds of tick take controllerOutOfTree's arguments unchanged (its calls are then plain jumps). */

/* A POSITION_RATE tick: parameters, setpoint mode, the position step (or the manual reference); no control. */
FQA_TICK static void position_rate_tick(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                                        const state_t *state)
{
  (void)control;
  (void)sensors;
  fqc_measurement_t *m = &fqa_app.meas;
  if (fqa_app.param_gen != fqa_app.param_seen) {
    /* a PARAM write since the last position tick: validated once here (the attitude ticks in between ran on the
     * previous, valid set) */
    fqa_app.param_seen = fqa_app.param_gen;
    (void)fqc_set_params(&fqa_app.core, &fqa_app.user); /* invalid: the steps return FQC_ST_BAD_PARAMS */
  }
  read_attitude(state, m);
  copy3(m->pos, &state->position.x); /* m, world */
  copy3(m->vel, &state->velocity.x); /* m/s, world */
  m->acc[0] = FQA_G_MPS2 * state->acc.x; /* G -> m/s^2, world, gravity removed (the Kalman estimator's) */
  m->acc[1] = FQA_G_MPS2 * state->acc.y;
  m->acc[2] = FQA_G_MPS2 * state->acc.z;
  fqa_velocity_apply(m);
  if (fqa_app.reset_request) {
    fqc_reset_integrators(&fqa_app.core);
    fqa_app.reset_request = 0;
  }
  const uint8_t kind = classify(setpoint);
  if (fqa_app.fresh || kind != fqa_app.kind || mode_differs(&setpoint->mode, &fqa_app.last_mode)) {
    if (kind == FQA_OFF) {
      fqc_reset(&fqa_app.core);
    }
    begin_mode();
    fqa_app.last_mode = setpoint->mode;
    fqa_app.kind = kind;
    fqa_app.fresh = 0;
  }
  if (kind == FQA_POSITION) {
    fqa_position_tick(setpoint);
  } else if (kind == FQA_MANUAL) {
    fqa_manual_tick(setpoint);
    fqc_reference_world(&fqa_app.core, fqa_app.q_ref_world);
  } else {
    fqa_app.status = 0;
  }
}

/* The vehicle's heading, on a tick without a step, while the heading is given up or a stage above nominal has just
 * been seen (the next position tick reads it). */
FQA_TICK static void heading_tick(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                                  const state_t *state)
{
  (void)control;
  (void)setpoint;
  (void)sensors;
  if (fqa_app.stage_ticks == 0u && fqa_app.stage_seen == FQA_STAGE_NOMINAL) {
    return;
  }
  const fq_real q[4] = {state->attitudeQuaternion.w, state->attitudeQuaternion.x, state->attitudeQuaternion.y,
                        state->attitudeQuaternion.z};
  fqa_app.psi_meas = fqc_twist_yaw(q);
}

/* The later parts of the position step (each does nothing unless its predecessor ran: manual mode, bad input). */
FQA_NOINLINE static void position_law_tick(void)
{
  if (fqa_app.kind == FQA_POSITION) {
    fqa_app.status = fqc_position_law(&fqa_app.core, &fqa_app.ref, &fqa_app.meas) | FQA_STAGE_BITS();
  }
}

FQA_NOINLINE static void position_end_tick(void)
{
  if (fqa_app.kind == FQA_POSITION) {
    fqa_app.status = fqc_position_end(&fqa_app.core, &fqa_app.ref, &fqa_app.meas) | FQA_STAGE_BITS();
    fqc_reference_world(&fqa_app.core, fqa_app.q_ref_world);
  }
}

/* An ATTITUDE_RATE tick: the attitude step and the control output. */
FQA_TICK static void attitude_rate_tick(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                                        const state_t *state)
{
  (void)setpoint;
  if (fqa_app.kind == FQA_OFF || fqa_app.fresh) {
    motors_off(control);
    fqa_app.stage = FQA_STAGE_NOMINAL;
    fqa_app.stage_ticks = 0u;
    fqa_app.stage_seen = FQA_STAGE_NOMINAL;
    return;
  }
  fqc_measurement_t *m = &fqa_app.meas_att;
  read_attitude(state, m);
  m->omega[0] = FQA_DEG2RAD * sensors->gyro.x; /* deg/s -> rad/s */
  m->omega[1] = FQA_DEG2RAD * sensors->gyro.y;
  m->omega[2] = FQA_DEG2RAD * sensors->gyro.z;
  fqc_attitude_step(&fqa_app.core, m, &fqa_app.out);
  control->controlMode = controlModeForceTorque;
  control->thrustSi = (float)fqa_app.out.thrust;     /* N */
  control->torque[0] = (float)fqa_app.out.torque[0]; /* N m */
  control->torque[1] = (float)fqa_app.out.torque[1];
  control->torque[2] = fqa_yaw_yield((float)fqa_app.out.thrust, (float)fqa_app.out.torque[0], (float)fqa_app.out.torque[1],
                                 (float)fqa_app.out.torque[2], (float)m->omega[2], &fqa_app.core.motors_limited,
                                 &fqa_app.core.yaw_limited, &fqa_app.stage); /* yaw first, then the thrust */
  fqa_app.stage_seen |= fqa_app.stage; /* NOMINAL 0, YAW 1, DESCENT 2: a set */
  fqa_app.status = fqa_app.out.status | FQA_STAGE_BITS();
}

/* With the firmware's rates the attitude ticks (even) and the shifted position ticks (1 mod 10, odd) never meet:
 * an attitude tick needs no position test. Otherwise a tick with both runs the position step only. */
#define FQA_RATES_DISJOINT (RATE_MAIN_LOOP / ATTITUDE_RATE == 2 && (RATE_MAIN_LOOP / POSITION_RATE) % 2 == 0)

void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep)
{
  const bool do_attitude = RATE_DO_EXECUTE(ATTITUDE_RATE, stabilizerStep);
  if (FQA_RATES_DISJOINT && do_attitude) {
    attitude_rate_tick(control, setpoint, sensors, state);
    return;
  }
  /* the tick within the position period (RATE_DO_EXECUTE(POSITION_RATE, stabilizerStep - k) is phase == k) */
  const uint32_t phase = (uint32_t)(stabilizerStep % (RATE_MAIN_LOOP / POSITION_RATE));
  if (phase == 1u) {
    position_rate_tick(control, setpoint, sensors, state); /* the position step does not write control */
    if (!fqa_app.pos_split || !fqa_app.core.have_ref) {
      /* the whole step on this tick (PARAM posSplit 0), or the first reference after a reset (take-off, the
       * controller switched in: else no thrust for 4 ms; once). Called from here, not from the position tick:
       * the stack stays that of the end tick. */
      position_law_tick();
      position_end_tick();
    }
  } else if (phase == FQA_POS_LAW_TICK && fqa_app.pos_split) {
    position_law_tick();
  } else if (phase == FQA_POS_END_TICK && fqa_app.pos_split) {
    position_end_tick();
  } else if (phase == FQA_HEADING_TICK && !do_attitude) {
    heading_tick(control, setpoint, sensors, state);
    fqa_motor_gain_tick();
  } else if (phase == FQA_VEL_TICK && !do_attitude) {
    fqa_velocity_tick(state); /* for the next position tick */
  } else if (do_attitude) {
    attitude_rate_tick(control, setpoint, sensors, state);
  }
  /* else: control untouched */
}

/* Parameters: the core's, named after the paper's symbols (x, y, z; roll, pitch, yaw for the attitude). Those of
 * the design are PARAM_PERSISTENT (a tuned gain or a deck's mass stored on the vehicle survives a reboot); reset and
 * posSplit act now and are not stored. */
PARAM_GROUP_START(ctrlFq)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpXi_x, &fqa_app.user.kp_xi[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpXi_y, &fqa_app.user.kp_xi[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpXi_z, &fqa_app.user.kp_xi[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdXi_x, &fqa_app.user.kd_xi[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdXi_y, &fqa_app.user.kd_xi[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdXi_z, &fqa_app.user.kd_xi[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiXi_x, &fqa_app.user.ki_xi[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiXi_y, &fqa_app.user.ki_xi[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiXi_z, &fqa_app.user.ki_xi[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpQ_x, &fqa_app.user.kp_q[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpQ_y, &fqa_app.user.kp_q[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpQ_z, &fqa_app.user.kp_q[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdQ_x, &fqa_app.user.kd_q[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdQ_y, &fqa_app.user.kd_q[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdQ_z, &fqa_app.user.kd_q[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiQ_x, &fqa_app.user.ki_q[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiQ_y, &fqa_app.user.ki_q[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiQ_z, &fqa_app.user.ki_q[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, mass, &fqa_app.user.mass, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, J_x, &fqa_app.user.J[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, J_y, &fqa_app.user.J[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, J_z, &fqa_app.user.J[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dragK, &fqa_app.user.k_drag, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobBw, &fqa_app.user.dob_bw, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobMax, &fqa_app.user.dob_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobK, &fqa_app.user.dob_k, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobWash, &fqa_app.user.dob_washout, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, thrustMax, &fqa_app.user.thrust_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, accZMin, &fqa_app.user.acc_z_min, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tiltMax, &fqa_app.user.tilt_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, hReserve, &fqa_app.user.h_reserve, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tauMax_x, &fqa_app.user.torque_max[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tauMax_y, &fqa_app.user.torque_max[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tauMax_z, &fqa_app.user.torque_max[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiMax_x, &fqa_app.user.int_xi_max[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiMax_y, &fqa_app.user.int_xi_max[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiMax_z, &fqa_app.user.int_xi_max[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiBand, &fqa_app.user.int_xi_band, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iQMax_x, &fqa_app.user.int_q_max[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iQMax_y, &fqa_app.user.int_q_max[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iQMax_z, &fqa_app.user.int_q_max[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, iQFrame, &fqa_app.user.int_q_frame, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, leadTau, &fqa_app.user.lead_tau, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, massTau, &fqa_app.user.mass_tau, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, payload, &fqa_app.user.payload, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, posErrMax, &fqa_app.user.pos_err_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, velErrMax, &fqa_app.user.vel_err_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, chartBand, &fqa_app.user.chart_band, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, rateSrc, &fqa_app.user.rate_source, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, q3Src, &fqa_app.user.q3_source, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, extrap, &fqa_app.user.extrapolate, params_changed)
PARAM_ADD(PARAM_UINT8 | PARAM_PERSISTENT, velSrc, &fqa_app.vel_src)
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, etaTau, &fqa_app.eta_tau)
PARAM_ADD(PARAM_UINT8, reset, &fqa_app.reset_request)
PARAM_ADD(PARAM_UINT8, posSplit, &fqa_app.pos_split)
PARAM_GROUP_STOP(ctrlFq)

LOG_GROUP_START(ctrlFq)
LOG_ADD(LOG_FLOAT, errX, &fqa_app.core.pos_err[0])
LOG_ADD(LOG_FLOAT, errY, &fqa_app.core.pos_err[1])
LOG_ADD(LOG_FLOAT, errZ, &fqa_app.core.pos_err[2])
LOG_ADD(LOG_FLOAT, verrX, &fqa_app.core.vel_err[0])
LOG_ADD(LOG_FLOAT, verrY, &fqa_app.core.vel_err[1])
LOG_ADD(LOG_FLOAT, verrZ, &fqa_app.core.vel_err[2])
LOG_ADD(LOG_FLOAT, accX, &fqa_app.core.cmd.acc[0])
LOG_ADD(LOG_FLOAT, accY, &fqa_app.core.cmd.acc[1])
LOG_ADD(LOG_FLOAT, accZ, &fqa_app.core.cmd.acc[2])
LOG_ADD(LOG_FLOAT, qr0, &fqa_app.q_ref_world[0])
LOG_ADD(LOG_FLOAT, qr1, &fqa_app.q_ref_world[1])
LOG_ADD(LOG_FLOAT, qr2, &fqa_app.q_ref_world[2])
LOG_ADD(LOG_FLOAT, qr3, &fqa_app.q_ref_world[3])
LOG_ADD(LOG_FLOAT, qerrX, &fqa_app.core.qv_err[0])
LOG_ADD(LOG_FLOAT, qerrY, &fqa_app.core.qv_err[1])
LOG_ADD(LOG_FLOAT, qerrZ, &fqa_app.core.qv_err[2])
LOG_ADD(LOG_FLOAT, intX, &fqa_app.core.int_xi[0])
LOG_ADD(LOG_FLOAT, intY, &fqa_app.core.int_xi[1])
LOG_ADD(LOG_FLOAT, intZ, &fqa_app.core.int_xi[2])
LOG_ADD(LOG_FLOAT, chartYaw, &fqa_app.core.chart_yaw)
LOG_ADD(LOG_FLOAT, distX, &fqa_app.core.est.dist[0])
LOG_ADD(LOG_FLOAT, distY, &fqa_app.core.est.dist[1])
LOG_ADD(LOG_FLOAT, distZ, &fqa_app.core.est.dist[2])
LOG_ADD(LOG_FLOAT, mass, &fqa_app.core.mass_est) /* the mass estimate m_hat (kg; the core's 'Mass estimate') */
LOG_ADD(LOG_FLOAT, eta1, &fqa_app.eta[0]) /* each motor's effectiveness, mean 1 (fq_app_motors.c) */
LOG_ADD(LOG_FLOAT, eta2, &fqa_app.eta[1])
LOG_ADD(LOG_FLOAT, eta3, &fqa_app.eta[2])
LOG_ADD(LOG_FLOAT, eta4, &fqa_app.eta[3])
LOG_ADD(LOG_FLOAT, snapX, &fqa_app.ref.snap[0]) /* the snap derived from the commander's jerk (m/s^4, world) */
LOG_ADD(LOG_FLOAT, snapY, &fqa_app.ref.snap[1])
LOG_ADD(LOG_FLOAT, snapZ, &fqa_app.ref.snap[2])
LOG_ADD(LOG_FLOAT, thrust, &fqa_app.out.thrust)
LOG_ADD(LOG_FLOAT, tauX, &fqa_app.out.torque[0])
LOG_ADD(LOG_FLOAT, tauY, &fqa_app.out.torque[1])
LOG_ADD(LOG_FLOAT, tauZ, &fqa_app.out.torque[2])
LOG_ADD(LOG_UINT32, status, &fqa_app.status)
LOG_ADD(LOG_UINT8, kind, &fqa_app.kind)
LOG_ADD(LOG_UINT8, stage, &fqa_app.stage) /* FQA_STAGE_*: 0 nominal, 1 the yaw gives way, 2 the thrust does */
LOG_GROUP_STOP(ctrlFq)
