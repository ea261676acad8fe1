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
 *   commanded thrust direction a/|a| (swing-twist; fq_controller.c, design note 'Yaw to q3'), in its chart frame.
 *   Any change of setpoint->mode resets the integrators (through the core's mode tag).
 *
 * Snap: whatever the core needs that setpoint_t does not carry (snap), the adapter derives on board. The core's
 * analytic reference rates (fq_flat_map_full, FQC_RATES_ANALYTIC) take the reference snap, setpoint_t has no
 * snap field, and with snap 0 the figure-eight's error doubles. So every
 * position tick gives each modeAbs axis snap = (jerk - jerk_prev) / dt_pos (world frame, float) from the
 * high-level commander's jerk of this and of the previous position tick (100 Hz). The previous jerk is still in
 * the reference, so the only state is one byte (jerk_tag: the mode tag of that jerk; no heap). The snap is 0 on
 * the first position tick after init or a mode change (no previous jerk of this mode), on axes that carry no
 * jerk (modeVelocity, held), and when the difference is not finite (a bad jerk makes one step BAD_INPUT, not
 * two); full-state setpoints carry jerk 0, so snap 0. A backward difference: the snap of 5 ms (half a position
 * period) ago. LOG ctrlFq.snapX..Z shows it.
 *
 * Parameters: the PARAM variables are a copy of the core's (g_app.user); every one has a callback (run by the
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
 * Velocity from the position: the firmware's extended Kalman filter (kalman_core.c) predicts with the thrust along
 * body z alone and, on a Crazyflie 2.x, no drag (platform_defaults.h DRAG_B_X/Y/Z 0), so on a fast trajectory its
 * velocity errs by what the drag and the lateral acceleration it does not model accumulate, and its pose updates
 * move its position at a rate its velocity does not explain. Measured on the figure-eight T = 4 s, EKF + mocap
 * (docs/crazyflie.md): the velocity errs by 231 mm/s RMS, the 10 ms difference of the position by 80 mm/s, and the
 * velocity error is what costs (the true velocity in its place: 68.7 -> 32.0 mm). So the position step reads
 *     v_used = v + c - clamp(c, +-FQA_VEL_K sigma_c)
 * with c the filter's inconsistency (p - p_prev) / dt_pos - (v - a dt_pos / 2) (v half a step back, a = state->acc:
 * an estimate that agrees with itself shows none, however it accelerates) low-passed at FQA_VEL_BW, sigma_c its
 * noise measured in flight (the rule of the core's design note 'Disturbance estimate'; generated: fq_velocity_update
 * on ticks 7 mod 10, a tick of its own that keeps the worst tick short, from that tick's estimate, and
 * fq_velocity_used on the position tick; symbolic/steps.py). An estimate whose position and velocity agree (the
 * truth plus white noise, or a filter whose model fits) leaves c within its noise, and the law reads v unchanged.
 * The state restarts from the estimate at init and whenever the estimate or the state is not finite; one step's
 * inconsistency is clamped to FQA_VEL_CORR_MAX (a larger one is a jump of the position: an estimator reset, a new
 * origin). PARAM velSrc = 0 reads v as it is.
 *
 * Motor effectiveness: each motor's thrust per command, M1..M4 (LOG ctrlFq.eta1..eta4, mean 1; the common factor
 * is the mass estimate's, LOG ctrlFq.mass), estimated from the torque the body-frame attitude integrator holds
 * (generated: fq_motor_gain_step, symbolic/steps.py motor_gain_update): through the firmware's mixing that torque
 * is a change of each motor's thrust, and the motors balance only when each gives the same, so the estimate is
 * proportional to 1 / (the motor's share of the command). It steps on the heading's tick (9 mod 10) with time
 * constant PARAM etaTau (s; 0: held), only while the thrust is commanded off the ground, every attitude tick of
 * the period was nominal (no motor at its limit, the yaw not lowered) and no torque at its limit, and is clamped to
 * 0.5-1.5: it follows the integrator, it is not fed back, so it cannot run away on noise. It is a diagnosis, not a
 * compensation: the integrator already holds a worn motor's torque (a motor at 70 % from take-off flies without a
 * limit cycle, tests/test_motor_fault.py), and the held torque cannot tell a worn motor from a CG offset at one
 * operating point (three torques, four gains and two CG coordinates). A CG offset shows as the two motors on its
 * side lower with no yaw torque, a worn motor as that motor lower with its yaw torque (which only the motors
 * make). Kept from init (1) through flights and mode changes: the vehicle's, not the flight's.
 *
 * Cost: each tick copies only what its step reads (position tick: position, velocity, acceleration, quaternion;
 * attitude tick: quaternion, gyro), the reference fields the setpoint never sets (yaw acceleration, q3) are
 * zeroed once, and the all-axes-modeAbs setpoint of the high-level commander is copied without per-axis branches
 * (but its jerk and snap: one loop of three).
 */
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
/* Velocity from the position (the header): the correction's low-pass at five times the position loop's natural
 * frequency (vehicles/design.py POS_POLES, 6 rad/s), so that the velocity it corrects reaches the law with little
 * phase lag at the loop's crossover; the threshold at 2 of its noise's standard deviations (Gaussian noise passes
 * 11 % of its RMS: with the truth plus white noise the figures are those without the correction), its variance over
 * 1 s (the disturbance estimate's DOB_VAR_TAU); one step's inconsistency clamped at 0.5 m/s, twice the largest the
 * filter showed (0.23 m/s RMS on the figure-eight T = 4 s). */
#define FQA_VEL_BW 30.0f              /* [rad/s] */
#define FQA_VEL_K 2.0f                /* [-] */
#define FQA_VEL_VAR_TAU 1.0f          /* [s] */
#define FQA_VEL_CORR_MAX 0.5f         /* [m/s] */
#define FQA_POS_LAW_TICK 3u           /* the position step's law, this many ticks after POSITION_RATE's (see above) */
#define FQA_POS_END_TICK 5u           /* its end */
#define FQA_HEADING_TICK 9u           /* the vehicle's heading for the next position tick, when the heading is given up */
#define FQA_YAW_RATE_MAX 12.0f        /* [rad/s] the yaw gives way up to this yaw rate, then the thrust does: a 0.5 s
                                       * fault of one motor at 50 % turns the heading at 21 rad/s^2 (design.py
                                       * motor_fault_budget), 10.6 rad/s at its end, and is flown without losing
                                       * thrust; a third of the gyro's range (35 rad/s) */

/* Motor effectiveness (the header): its time constant, four times the slowest attitude integrator's (the yaw's,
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
  fq_velocity_t vel_x;        /* velocity from the position (the header): its state */
  fq_real vel_add[3];         /* [m/s] what it adds to the estimate's velocity (fq_velocity_used of vel_x: additive) */
  fq_real eta[4];             /* each motor's effectiveness estimate, M1..M4 (design note 'Motor effectiveness') */
  float eta_tau;              /* PARAM: [s] the motor effectiveness estimate's time constant (design note 'Motor
                               * effectiveness'); not > 0 (0, NaN): the estimate holds */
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
                               * its position's rate (velocity from the position, the header), 0 the estimate's */
  uint8_t jerk_tag;           /* mode_tag of the jerk in ref.jerk (the previous position tick's): snap needs it */
  volatile uint8_t param_gen; /* bumped by the PARAM callback (param task) */
  uint8_t param_seen;         /* param_gen when user was last handed to the core (stabilizer task) */
  /* logging */
  float q_ref_world[4];
  uint32_t status;
} fq_app_t;

static fq_app_t g_app;

/* The stages of degradation at the motors, in their order (LOG ctrlFq.stage, status bits FQC_ST_YAW_YIELD and
 * FQC_ST_DESCENT): */
enum { FQA_STAGE_NOMINAL = 0, /* the motors give the command */
       FQA_STAGE_YAW = 1,     /* the yaw torque gives way: the heading drifts, the yaw rate stays within its bound */
       FQA_STAGE_DESCENT = 2  /* the thrust gives way: the yaw rate is held at its bound, the attitude kept */
};

/* The status bits of each stage (the position ticks report the last attitude tick's too). */
static const uint32_t k_stage_bits[3] = {0u, FQC_ST_YAW_YIELD, FQC_ST_DESCENT};
#define FQA_STAGE_BITS() (k_stage_bits[g_app.stage])

/* fq_core_unity.c: the generated fq_velocity_update, fq_velocity_used and fq_motor_gain_step, static there */
void fqa_velocity_update(const fq_measurement_t *m, const fq_velocity_set_t *c, fq_real n, const fq_velocity_t *x,
                         fq_velocity_t *x_next, fq_real *n_next);
void fqa_velocity_used(const fq_velocity_set_t *c, const fq_velocity_t *x, const fq_real vel[3], fq_real vel_used[3]);
void fqa_motor_gain_step(const fq_params_t *p, const fq_real int_q[3], fq_real thrust, const fq_real eta[4], fq_real arm,
                         fq_real t2t, fq_real tau, fq_real eta_next[4]);

static float clampf_app(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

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
FQA_MAYBE_UNUSED static void params_changed(void) { g_app.param_gen++; }

void controllerOutOfTreeInit(void)
{
  memset(&g_app, 0, sizeof(g_app)); /* also the reference fields no setpoint sets: yaw_acc, q3 */
  params_for_platform(&g_app.user);
  g_app.vel_src = 1; /* PARAM velSrc: before the stored one is copied in */
  g_app.eta_tau = FQA_ETA_TAU; /* PARAM etaTau: likewise */
  for (int i = 0; i < 4; i++) {
    g_app.eta[i] = 1.0f;
  }
  /* The parameters stored on the vehicle (PARAM_PERSISTENT, cflib's param.persistent_store): the param task copied
   * them into g_app.user at boot (param_task.c paramInit), before the stabilizer's init (system.c) runs this one,
   * whose memset and platform defaults replaced them; copy them again (param_logic.c: a copy, no callbacks). */
  paramLogicStorageInit();
  fqc_init(&g_app.core, &g_app.user);
  g_app.param_seen = g_app.param_gen; /* the core has g_app.user */
  g_app.fresh = 1;
  g_app.pos_split = 1;
  g_app.q_ref_world[0] = 1.0f;
}

bool controllerOutOfTreeTest(void) { return fqc_params_valid(&g_app.user) == 1; }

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
    g_app.carrot[i] = g_app.meas.pos[i];
    g_app.vel_ref[i] = isfinite(g_app.meas.vel[i]) ? g_app.meas.vel[i] : 0.0f; /* the ramp starts bumpless */
  }
  g_app.yaw_des = fqc_twist_yaw(g_app.meas.q);
  g_app.jerk_tag = g_app.mode_tag++; /* ref.jerk is the old mode's: no snap on this mode's first tick (also after
                                      * 256 mode changes without a position tick) */
  g_app.ref.mode = g_app.mode_tag;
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

/* ref.jerk and ref.snap of this position tick from the commander's jerk (world) on the modeAbs axes: snap =
 * (jerk - jerk_prev) / dt_pos with the previous position tick's jerk, still in ref.jerk (see the header); 0 on a
 * mode's first position tick and when not finite. The other axes carry no jerk: jerk and snap 0. (Not inlined,
 * and given only sp: keeps position_tick's frame, on the worst stack path, as it was.) */
FQA_NOINLINE static void jerk_and_snap(const setpoint_t *sp)
{
  fqc_reference_t *r = &g_app.ref;
  const fq_real dt = g_app.core.p.dt_pos;
  const int have_prev = g_app.jerk_tag == g_app.mode_tag;
  for (int i = 0; i < 3; i++) {
    /* an axis without jerk has jerk 0 since its mode began: its snap is 0 - 0 */
    const fq_real j = (axis_mode(&sp->mode, i) == modeAbs) ? (fq_real)axis_of(&sp->jerk, i) : (fq_real)0.0f;
    const fq_real snap = (j - r->jerk[i]) / dt;
    r->snap[i] = (have_prev && isfinite(snap)) ? snap : (fq_real)0.0f;
    r->jerk[i] = j;
  }
  g_app.jerk_tag = g_app.mode_tag; /* ref.jerk is this mode's from now on */
}

/* Velocity mode: the setpoint's velocity (a step, as cflib's MotionCommander and the hover setpoints send it)
 * through a first-order reference model (time constant FQA_VEL_TAU, acceleration at most FQA_VEL_ACC_MAX, the
 * change of the velocity-mode axes as one vector), whose acceleration is the reference's: the reference stays one
 * the vehicle can follow, as (19)-(20) assume, instead of the step reaching the thrust direction through K_d at once
 * (a 0.8 m/s step tilted the vehicle 39 deg). A non-finite velocity is left as it is (the core's input check
 * refuses it) and does not stick. */
FQA_NOINLINE static void velocity_ramp(const setpoint_mode_t *md, fq_real vel[3], fq_real acc[3], fq_real dt)
{
  float n2 = 0.0f; /* |v_setpoint - v_ref|^2 over the velocity-mode axes [m^2/s^2] */
  for (int i = 0; i < 3; i++) {
    if (axis_mode(md, i) == modeVelocity) {
      const float dv = vel[i] - g_app.vel_ref[i];
      n2 += dv * dv;
    }
  }
  if (!isfinite(n2)) {
    return;
  }
  const float a2 = n2 / (FQA_VEL_TAU * FQA_VEL_TAU);
  const float k = (a2 > FQA_VEL_ACC_MAX * FQA_VEL_ACC_MAX) ? FQA_VEL_ACC_MAX / sqrtf(a2) : 1.0f;
  for (int i = 0; i < 3; i++) {
    if (axis_mode(md, i) == modeVelocity) {
      acc[i] = k * (vel[i] - g_app.vel_ref[i]) / FQA_VEL_TAU;
      g_app.vel_ref[i] += acc[i] * dt;
      vel[i] = g_app.vel_ref[i];
    }
  }
}

/* Not inlined, and without local arrays: keeps the stabilizer task's worst stack path short. */
FQA_NOINLINE static void position_tick(const setpoint_t *sp)
{
  fqc_reference_t *r = &g_app.ref;
  const float dt = g_app.core.p.dt_pos;
  const setpoint_mode_t *md = &sp->mode;
  yaw_reference(sp, dt, &r->yaw, &r->yaw_rate);
  if (g_app.stage_seen != FQA_STAGE_NOMINAL) {
    g_app.stage_ticks = FQA_STAGE_HOLD;
  } else if (g_app.stage_ticks > 0u) {
    g_app.stage_ticks--;
  }
  g_app.stage_seen = FQA_STAGE_NOMINAL;
  if (g_app.stage_ticks > 0u) {
    /* the heading is given up (a stage of yaw_yield above nominal within the last FQA_STAGE_HOLD position ticks):
     * the heading reference within chart_band of the vehicle's heading, so that the yaw law asks for a bounded
     * turn back, not for a heading error that a spin wraps around (and that turns the chart every step); the
     * heading from heading_tick, 2 ms before (its atan2 kept off this tick) */
    const fq_real psi = g_app.psi_meas;
    fq_real e = r->yaw - psi;
    e = (e > 3.14159265f) ? e - 6.28318531f : ((e < -3.14159265f) ? e + 6.28318531f : e);
    const fq_real band = g_app.core.p.chart_band;
    if (e > band || e < -band) {
      r->yaw = psi + ((e > 0.0f) ? band : -band);
      r->yaw_rate = 0.0f;
    }
  }
  if (md->x == modeAbs && md->y == modeAbs && md->z == modeAbs && !sp->velocity_body) {
    /* the high-level commander's full reference */
    copy3(r->pos, &sp->position.x);
    copy3(r->vel, &sp->velocity.x);
    copy3(r->acc, &sp->acceleration.x);
  } else {
    copy3(r->vel, &sp->velocity.x);
    if (sp->velocity_body) {
      /* body (yaw) frame -> world, by the measured heading */
      fq_real s;
      fq_real c;
      fqc_sincos(fqc_twist_yaw(g_app.meas.q), &s, &c);
      const float vx = r->vel[0];
      r->vel[0] = c * vx - s * r->vel[1];
      r->vel[1] = s * vx + c * r->vel[1];
    }
    velocity_ramp(md, r->vel, r->acc, dt);
    for (int i = 0; i < 3; i++) {
      const stab_mode_t mi = axis_mode(md, i);
      if (mi == modeAbs) {
        r->pos[i] = axis_of(&sp->position, i);
        r->acc[i] = axis_of(&sp->acceleration, i);
      } else {
        /* velocity mode integrates the reference (its velocity and acceleration: the ramp's); a disabled axis
         * holds it (the carrot is set where the mode began, begin_mode, and is only read by such axes) */
        if (mi != modeVelocity) {
          r->vel[i] = 0.0f;
          r->acc[i] = 0.0f;
        }
        const float c = clampf_app(g_app.carrot[i] + r->vel[i] * dt, g_app.meas.pos[i] - FQA_CARROT_MAX,
                                   g_app.meas.pos[i] + FQA_CARROT_MAX);
        if (isfinite(c)) {
          g_app.carrot[i] = c; /* a non-finite velocity or position must not stick */
        }
        r->pos[i] = g_app.carrot[i];
      }
    }
  }
  jerk_and_snap(sp);
  g_app.status = fqc_position_begin(&g_app.core, r, &g_app.meas) | FQA_STAGE_BITS(); /* _law, _end on their ticks */
}

FQA_NOINLINE static void manual_tick(const setpoint_t *sp)
{
  fq_real yaw;
  fq_real yaw_rate;
  yaw_reference(sp, g_app.core.p.dt_pos, &yaw, &yaw_rate);
  const float roll = (sp->mode.roll == modeAbs) ? FQA_DEG2RAD * sp->attitude.roll : 0.0f;
  const float pitch = (sp->mode.pitch == modeAbs) ? -FQA_DEG2RAD * sp->attitude.pitch : 0.0f; /* legacy sign */
  fq_real q[4];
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

/* state -> core measurement, the part both steps read: the firmware's quaternion is scalar last */
static inline __attribute__((always_inline)) void read_attitude(const state_t *state, fqc_measurement_t *m)
{
  m->q[0] = state->attitudeQuaternion.w;
  copy3(&m->q[1], &state->attitudeQuaternion.x);
}

/* Velocity from the position (the header): its settings, and its two steps. */
static const fq_velocity_set_t vel_set = {.dt = 1.0f / (float)POSITION_RATE, /* s: between two FQA_VEL_TICK ticks */
                                          .bw = FQA_VEL_BW,
                                          .k = FQA_VEL_K,
                                          .var_tau = FQA_VEL_VAR_TAU,
                                          .corr_max = FQA_VEL_CORR_MAX};

/* The position tick: m->vel (the estimate's) becomes the velocity the law reads (PARAM velSrc 0, or no state yet:
 * as it is). Not inlined: its work vector is not on the position step's stack path. */
FQA_NOINLINE static void velocity_used(fqc_measurement_t *m)
{
  if (g_app.vel_src && g_app.vel_primed) {
    for (int i = 0; i < 3; i++) {
      m->vel[i] += g_app.vel_add[i]; /* fq_velocity_used, whose part from vel_x the velocity tick took */
    }
  }
}

/* Ticks FQA_VEL_TICK mod 10 (7: 4 ms before the position tick): the correction's state from this tick's estimate
 * (the same phase of the filter's 100 Hz period on every call, so the position's difference spans whole periods;
 * the inconsistency moves slowly, FQA_VEL_BW, so the next tick's law reads it as of now). The first call after
 * init, after velSrc 0, or after a non-finite state only records the position. */
FQA_NOINLINE static void velocity_tick(const state_t *state)
{
  fq_velocity_t *x = &g_app.vel_x;
  fqc_measurement_t m;
  copy3(m.pos, &state->position.x);      /* m, world */
  copy3(m.vel, &state->velocity.x);      /* m/s, world */
  m.acc[0] = FQA_G_MPS2 * state->acc.x; /* G -> m/s^2, world, gravity removed */
  m.acc[1] = FQA_G_MPS2 * state->acc.y;
  m.acc[2] = FQA_G_MPS2 * state->acc.z;
  if (!isfinite(m.pos[0] + m.pos[1] + m.pos[2] + m.vel[0] + m.vel[1] + m.vel[2] + m.acc[0] + m.acc[1] + m.acc[2])) {
    g_app.vel_primed = 0; /* a non-finite estimate must not stick (the clamp of the step would hold it at its limit) */
    return;
  }
  if (!g_app.vel_src || !g_app.vel_primed) {
    memset(x, 0, sizeof(*x));
    memset(g_app.vel_add, 0, sizeof(g_app.vel_add));
    copy3(x->pos_prev, m.pos);
    g_app.vel_n = 0;
    g_app.vel_primed = g_app.vel_src;
    return;
  }
  fq_velocity_t next;
  fq_real n_next;
  fqa_velocity_update(&m, &vel_set, (fq_real)g_app.vel_n, x, &next, &n_next);
  if (isfinite(next.corr[0] + next.corr[1] + next.corr[2] + next.var)) {
    *x = next;
    g_app.vel_n = (uint8_t)n_next; /* at most (dt + FQA_VEL_VAR_TAU) / dt = 101 */
    /* fq_velocity_used is v + (a function of the state alone): that part now, so the position tick adds three
     * numbers (its begin is the app's worst tick) and reads exactly what fq_velocity_used of its v gives */
    const fq_real zero[3] = {FQ_C(0.0), FQ_C(0.0), FQ_C(0.0)};
    fqa_velocity_used(&vel_set, x, zero, g_app.vel_add);
  } else {
    g_app.vel_primed = 0;
  }
}

/* The two kinds of tick take controllerOutOfTree's arguments unchanged (its calls are then plain jumps). */

/* A POSITION_RATE tick: parameters, setpoint mode, the position step (or the manual reference); no control. */
FQA_TICK static void position_rate_tick(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                                        const state_t *state)
{
  (void)control;
  (void)sensors;
  fqc_measurement_t *m = &g_app.meas;
  if (g_app.param_gen != g_app.param_seen) {
    /* a PARAM write since the last position tick: validated once here (the attitude ticks in between ran on the
     * previous, valid set) */
    g_app.param_seen = g_app.param_gen;
    (void)fqc_set_params(&g_app.core, &g_app.user); /* invalid: the steps return FQC_ST_BAD_PARAMS */
  }
  read_attitude(state, m);
  copy3(m->pos, &state->position.x); /* m, world */
  copy3(m->vel, &state->velocity.x); /* m/s, world */
  m->acc[0] = FQA_G_MPS2 * state->acc.x; /* G -> m/s^2, world, gravity removed (the Kalman estimator's) */
  m->acc[1] = FQA_G_MPS2 * state->acc.y;
  m->acc[2] = FQA_G_MPS2 * state->acc.z;
  velocity_used(m);
  if (g_app.reset_request) {
    fqc_reset_integrators(&g_app.core);
    g_app.reset_request = 0;
  }
  const uint8_t kind = classify(setpoint);
  if (g_app.fresh || kind != g_app.kind || mode_differs(&setpoint->mode, &g_app.last_mode)) {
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
    fqc_reference_world(&g_app.core, g_app.q_ref_world);
  } else {
    g_app.status = 0;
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
  if (g_app.stage_ticks == 0u && g_app.stage_seen == FQA_STAGE_NOMINAL) {
    return;
  }
  const fq_real q[4] = {state->attitudeQuaternion.w, state->attitudeQuaternion.x, state->attitudeQuaternion.y,
                        state->attitudeQuaternion.z};
  g_app.psi_meas = fqc_twist_yaw(q);
}

/* One step of each motor's effectiveness estimate (design note 'Motor effectiveness'), from the attitude integrator
 * after the period's attitude ticks (their stages in stage_seen). */
FQA_NOINLINE static void motor_gain_tick(void)
{
  const fqc_state_t *c = &g_app.core;
  if (g_app.kind == FQA_OFF || !(g_app.eta_tau > 0.0f) || c->p.int_q_frame != FQC_INT_Q_BODY ||
      !(g_app.out.thrust >= c->p.thrust_ground) || g_app.stage_seen != FQA_STAGE_NOMINAL ||
      (c->status_att & FQC_ST_TORQUE_SAT)) {
    return;
  }
  fq_real next[4];
  fqa_motor_gain_step(&c->p, c->int_q, g_app.out.thrust, g_app.eta, ARM_LENGTH, THRUST2TORQUE, g_app.eta_tau, next);
  if (isfinite(next[0] + next[1] + next[2] + next[3])) { /* (an inf etaTau gives gain 0: finite) */
    memcpy(g_app.eta, next, sizeof(next));
  }
}

/* The later parts of the position step (each does nothing unless its predecessor ran: manual mode, bad input). */
FQA_NOINLINE static void position_law_tick(void)
{
  if (g_app.kind == FQA_POSITION) {
    g_app.status = fqc_position_law(&g_app.core, &g_app.ref, &g_app.meas) | FQA_STAGE_BITS();
  }
}

FQA_NOINLINE static void position_end_tick(void)
{
  if (g_app.kind == FQA_POSITION) {
    g_app.status = fqc_position_end(&g_app.core, &g_app.ref, &g_app.meas) | FQA_STAGE_BITS();
    fqc_reference_world(&g_app.core, g_app.q_ref_world);
  }
}

/* The motors' share of the command, in the stated order: yaw first, then the thrust (altitude); roll and pitch
 * never (the attitude keeps the thrust pointing up). The horizontal position is the guard's to give up before the
 * altitude (the core's design note 'Domain guard'). The firmware's powerDistributionForceTorque turns (thrust,
 * torque) into the four motor thrusts
 *   f0 = t - r - p - y, f1 = t - r + p + y, f2 = t + r + p - y, f3 = t + r - p + y
 * (t = T/4, r = tau_x / (4 a), p = tau_y / (4 a), a = ARM_LENGTH / sqrt(2), y = tau_z / (4 THRUST2TORQUE)), floors
 * each at 0, and when one exceeds THRUST_MAX its powerDistributionCap lowers all four by the excess: it keeps the
 * torque and gives up thrust. The diagonal pairs (f0, f2) and (f1, f3) balance roll and pitch by themselves, and
 * their difference only turns the vehicle about z, so
 *   stage yaw:     y is moved into the interval where every motor stays in [0, THRUST_MAX] with t, r, p unchanged
 *                  (0 <= f_i <= THRUST_MAX is linear in y); when no y fits (t, r, p alone exceed a motor), y takes
 *                  the middle of the two pairs' bounds and the firmware's cap takes the excess from the thrust;
 *   stage descent: past the yaw-rate bound FQA_YAW_RATE_MAX the yaw torque is at least the one that brakes the yaw
 *                  rate back to it, -J_z K_d,q (w_z - sign(w_z) FQA_YAW_RATE_MAX) (the yaw law's own rate gain), even
 *                  where it does not fit: the firmware's cap then takes what it lacks from the thrust, and the
 *                  vehicle descends, level, by the shortfall of thrust alone (a vehicle too heavy for a weak motor:
 *                  the weight cannot be carried with the yaw held). Before, the whole yaw law's torque was commanded
 *                  there (saturated by a heading error that a spin makes meaningless), and the cap gave up much
 *                  more thrust than the hold needs: a fall at 1.4-2.5 m/s.
 * *limited tells the core that the cap will act (its disturbance and mass estimates and the vertical integrator
 * hold), *yaw_lowered that the yaw torque was lowered (its yaw integrator holds). Float, as the power distribution
 * computes it. */
FQA_NOINLINE static float yaw_yield(float thrust, float tau_x, float tau_y, float tau_z, float wz, uint8_t *limited,
                                    uint8_t *yaw_lowered, uint8_t *stage)
{
  const float arm = 0.707106781f * ARM_LENGTH;
  const float r = 0.25f / arm * tau_x;
  const float p = 0.25f / arm * tau_y;
  const float t = 0.25f * thrust;
  const float y = 0.25f * tau_z / THRUST2TORQUE;
  const float u0 = t - r - p; /* the motors without yaw: y enters f0, f2 with -1 and f1, f3 with +1 */
  const float u1 = t - r + p;
  const float u2 = t + r + p;
  const float u3 = t + r - p;
  const float fm = THRUST_MAX;
  /* 0 <= u0 - y, u2 - y <= fm and 0 <= u1 + y, u3 + y <= fm: each pair's larger and smaller motor bound y. One
   * comparison per pair (max(a, b) - c == max(a - c, b - c) in floats too: rounding is monotone). */
  const int c02 = (u0 > u2) ? 1 : 0;
  const float max02 = c02 ? u0 : u2;
  const float min02 = c02 ? u2 : u0;
  const int c13 = (u1 > u3) ? 1 : 0;
  const float max13 = c13 ? u1 : u3;
  const float min13 = c13 ? u3 : u1;
  const float lo = (max02 - fm > -min13) ? max02 - fm : -min13;
  const float hi = (fm - max13 < min02) ? fm - max13 : min02;
  const int room = (lo <= hi) ? 1 : 0; /* some yaw keeps every motor in [0, THRUST_MAX] */
  const float over = fabsf(wz) - FQA_YAW_RATE_MAX;
  if (room && y >= lo && y <= hi && !(over > 0.0f)) {
    *limited = 0; /* the commanded yaw fits: nominal (the common path) */
    *yaw_lowered = 0;
    *stage = FQA_STAGE_NOMINAL;
    return tau_z;
  }
  float yy = y;
  if (!room) {
    yy = 0.5f * (lo + hi);
  } else if (y < lo) {
    yy = lo;
  } else if (y > hi) {
    yy = hi;
  }
  if (over > 0.0f) {
    /* brake the spin back to the bound at least (y > 0 is a positive yaw torque) */
    /* within the core's yaw torque limit, as every torque it commands (a gyro far past any spin, e.g. a corrupted
     * reading, asked for 4e33 N m: the fuzz campaign) */
    const float y_max = 0.25f * g_app.core.p.torque_max[2] / THRUST2TORQUE;
    const float y_hold = clampf_app(-0.25f * g_app.core.p.J[2] * g_app.core.p.kd_q[2] * ((wz > 0.0f) ? over : -over) /
                                        THRUST2TORQUE,
                                    -y_max, y_max);
    if ((wz > 0.0f) ? (yy > y_hold) : (yy < y_hold)) {
      yy = y_hold;
    }
  }
  const int fits = (room && yy >= lo && yy <= hi) ? 1 : 0;
  *limited = (uint8_t)(fits ? 0 : 1);
  *yaw_lowered = (uint8_t)((yy != y) ? 1 : 0);
  *stage = (uint8_t)(fits ? ((yy != y) ? FQA_STAGE_YAW : FQA_STAGE_NOMINAL) : FQA_STAGE_DESCENT);
  return (yy == y) ? tau_z : 4.0f * THRUST2TORQUE * yy;
}

/* An ATTITUDE_RATE tick: the attitude step and the control output. */
FQA_TICK static void attitude_rate_tick(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                                        const state_t *state)
{
  (void)setpoint;
  if (g_app.kind == FQA_OFF || g_app.fresh) {
    motors_off(control);
    g_app.stage = FQA_STAGE_NOMINAL;
    g_app.stage_ticks = 0u;
    g_app.stage_seen = FQA_STAGE_NOMINAL;
    return;
  }
  fqc_measurement_t *m = &g_app.meas_att;
  read_attitude(state, m);
  m->omega[0] = FQA_DEG2RAD * sensors->gyro.x; /* deg/s -> rad/s */
  m->omega[1] = FQA_DEG2RAD * sensors->gyro.y;
  m->omega[2] = FQA_DEG2RAD * sensors->gyro.z;
  fqc_attitude_step(&g_app.core, m, &g_app.out);
  control->controlMode = controlModeForceTorque;
  control->thrustSi = (float)g_app.out.thrust;     /* N */
  control->torque[0] = (float)g_app.out.torque[0]; /* N m */
  control->torque[1] = (float)g_app.out.torque[1];
  control->torque[2] = yaw_yield((float)g_app.out.thrust, (float)g_app.out.torque[0], (float)g_app.out.torque[1],
                                 (float)g_app.out.torque[2], (float)m->omega[2], &g_app.core.motors_limited,
                                 &g_app.core.yaw_limited, &g_app.stage); /* yaw first, then the thrust */
  g_app.stage_seen |= g_app.stage; /* NOMINAL 0, YAW 1, DESCENT 2: a set */
  g_app.status = g_app.out.status | FQA_STAGE_BITS();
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
    if (!g_app.pos_split || !g_app.core.have_ref) {
      /* the whole step on this tick (PARAM posSplit 0), or the first reference after a reset (take-off, the
       * controller switched in: else no thrust for 4 ms; once). Called from here, not from the position tick:
       * the stack stays that of the end tick. */
      position_law_tick();
      position_end_tick();
    }
  } else if (phase == FQA_POS_LAW_TICK && g_app.pos_split) {
    position_law_tick();
  } else if (phase == FQA_POS_END_TICK && g_app.pos_split) {
    position_end_tick();
  } else if (phase == FQA_HEADING_TICK && !do_attitude) {
    heading_tick(control, setpoint, sensors, state);
    motor_gain_tick();
  } else if (phase == FQA_VEL_TICK && !do_attitude) {
    velocity_tick(state); /* for the next position tick */
  } else if (do_attitude) {
    attitude_rate_tick(control, setpoint, sensors, state);
  }
  /* else: control untouched */
}

/* Parameters: the core's, named after the paper's symbols (x, y, z; roll, pitch, yaw for the attitude). Those of
 * the design are PARAM_PERSISTENT (a tuned gain or a deck's mass stored on the vehicle survives a reboot); reset and
 * posSplit act now and are not stored. */
PARAM_GROUP_START(ctrlFq)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpXi_x, &g_app.user.kp_xi[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpXi_y, &g_app.user.kp_xi[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpXi_z, &g_app.user.kp_xi[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdXi_x, &g_app.user.kd_xi[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdXi_y, &g_app.user.kd_xi[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdXi_z, &g_app.user.kd_xi[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiXi_x, &g_app.user.ki_xi[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiXi_y, &g_app.user.ki_xi[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiXi_z, &g_app.user.ki_xi[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpQ_x, &g_app.user.kp_q[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpQ_y, &g_app.user.kp_q[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KpQ_z, &g_app.user.kp_q[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdQ_x, &g_app.user.kd_q[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdQ_y, &g_app.user.kd_q[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KdQ_z, &g_app.user.kd_q[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiQ_x, &g_app.user.ki_q[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiQ_y, &g_app.user.ki_q[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, KiQ_z, &g_app.user.ki_q[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, mass, &g_app.user.mass, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, J_x, &g_app.user.J[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, J_y, &g_app.user.J[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, J_z, &g_app.user.J[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dragK, &g_app.user.k_drag, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobBw, &g_app.user.dob_bw, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobMax, &g_app.user.dob_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobK, &g_app.user.dob_k, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, dobWash, &g_app.user.dob_washout, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, thrustMax, &g_app.user.thrust_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, accZMin, &g_app.user.acc_z_min, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tiltMax, &g_app.user.tilt_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, hReserve, &g_app.user.h_reserve, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tauMax_x, &g_app.user.torque_max[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tauMax_y, &g_app.user.torque_max[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, tauMax_z, &g_app.user.torque_max[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiMax_x, &g_app.user.int_xi_max[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiMax_y, &g_app.user.int_xi_max[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiMax_z, &g_app.user.int_xi_max[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iXiBand, &g_app.user.int_xi_band, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iQMax_x, &g_app.user.int_q_max[0], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iQMax_y, &g_app.user.int_q_max[1], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, iQMax_z, &g_app.user.int_q_max[2], params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, iQFrame, &g_app.user.int_q_frame, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, leadTau, &g_app.user.lead_tau, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, massTau, &g_app.user.mass_tau, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, payload, &g_app.user.payload, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, posErrMax, &g_app.user.pos_err_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, velErrMax, &g_app.user.vel_err_max, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_FLOAT | PARAM_PERSISTENT, chartBand, &g_app.user.chart_band, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, rateSrc, &g_app.user.rate_source, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, q3Src, &g_app.user.q3_source, params_changed)
PARAM_ADD_WITH_CALLBACK(PARAM_UINT8 | PARAM_PERSISTENT, extrap, &g_app.user.extrapolate, params_changed)
PARAM_ADD(PARAM_UINT8 | PARAM_PERSISTENT, velSrc, &g_app.vel_src)
PARAM_ADD(PARAM_FLOAT | PARAM_PERSISTENT, etaTau, &g_app.eta_tau)
PARAM_ADD(PARAM_UINT8, reset, &g_app.reset_request)
PARAM_ADD(PARAM_UINT8, posSplit, &g_app.pos_split)
PARAM_GROUP_STOP(ctrlFq)

LOG_GROUP_START(ctrlFq)
LOG_ADD(LOG_FLOAT, errX, &g_app.core.pos_err[0])
LOG_ADD(LOG_FLOAT, errY, &g_app.core.pos_err[1])
LOG_ADD(LOG_FLOAT, errZ, &g_app.core.pos_err[2])
LOG_ADD(LOG_FLOAT, verrX, &g_app.core.vel_err[0])
LOG_ADD(LOG_FLOAT, verrY, &g_app.core.vel_err[1])
LOG_ADD(LOG_FLOAT, verrZ, &g_app.core.vel_err[2])
LOG_ADD(LOG_FLOAT, accX, &g_app.core.cmd.acc[0])
LOG_ADD(LOG_FLOAT, accY, &g_app.core.cmd.acc[1])
LOG_ADD(LOG_FLOAT, accZ, &g_app.core.cmd.acc[2])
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
LOG_ADD(LOG_FLOAT, distX, &g_app.core.est.dist[0])
LOG_ADD(LOG_FLOAT, distY, &g_app.core.est.dist[1])
LOG_ADD(LOG_FLOAT, distZ, &g_app.core.est.dist[2])
LOG_ADD(LOG_FLOAT, mass, &g_app.core.mass_est) /* the mass estimate m_hat (kg; the core's 'Mass estimate') */
LOG_ADD(LOG_FLOAT, eta1, &g_app.eta[0]) /* each motor's effectiveness, mean 1 (design note 'Motor effectiveness') */
LOG_ADD(LOG_FLOAT, eta2, &g_app.eta[1])
LOG_ADD(LOG_FLOAT, eta3, &g_app.eta[2])
LOG_ADD(LOG_FLOAT, eta4, &g_app.eta[3])
LOG_ADD(LOG_FLOAT, snapX, &g_app.ref.snap[0]) /* the snap derived from the commander's jerk (m/s^4, world) */
LOG_ADD(LOG_FLOAT, snapY, &g_app.ref.snap[1])
LOG_ADD(LOG_FLOAT, snapZ, &g_app.ref.snap[2])
LOG_ADD(LOG_FLOAT, thrust, &g_app.out.thrust)
LOG_ADD(LOG_FLOAT, tauX, &g_app.out.torque[0])
LOG_ADD(LOG_FLOAT, tauY, &g_app.out.torque[1])
LOG_ADD(LOG_FLOAT, tauZ, &g_app.out.torque[2])
LOG_ADD(LOG_UINT32, status, &g_app.status)
LOG_ADD(LOG_UINT8, kind, &g_app.kind)
LOG_ADD(LOG_UINT8, stage, &g_app.stage) /* FQA_STAGE_*: 0 nominal, 1 the yaw gives way, 2 the thrust does */
LOG_GROUP_STOP(ctrlFq)
