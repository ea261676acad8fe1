/* fq_app_motors.c - the motors' share of the Crazyflie app's command: the stages of degradation, each motor's
 * effectiveness.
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
 */
#include "fq_app.h"

/* One step of each motor's effectiveness estimate (design note 'Motor effectiveness'), from the attitude integrator
 * after the period's attitude ticks (their stages in stage_seen). */
FQA_NOINLINE void fqa_motor_gain_tick(void)
{
  const fqc_state_t *c = &fqa_app.core;
  if (fqa_app.kind == FQA_OFF || !(fqa_app.eta_tau > 0.0f) || c->p.int_q_frame != FQC_INT_Q_BODY ||
      !(fqa_app.out.thrust >= c->p.thrust_ground) || fqa_app.stage_seen != FQA_STAGE_NOMINAL ||
      (c->status_att & FQC_ST_TORQUE_SAT)) {
    return;
  }
  fq_real next[4];
  fqa_motor_gain_step(&c->p, c->int_q, fqa_app.out.thrust, fqa_app.eta, ARM_LENGTH, THRUST2TORQUE, fqa_app.eta_tau, next);
  if (isfinite(next[0] + next[1] + next[2] + next[3])) { /* (an inf etaTau gives gain 0: finite) */
    memcpy(fqa_app.eta, next, sizeof(next));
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
FQA_NOINLINE float fqa_yaw_yield(float thrust, float tau_x, float tau_y, float tau_z, float wz, uint8_t *limited,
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
    const float y_max = 0.25f * fqa_app.core.p.torque_max[2] / THRUST2TORQUE;
    const float y_hold = clampf_app(-0.25f * fqa_app.core.p.J[2] * fqa_app.core.p.kd_q[2] * ((wz > 0.0f) ? over : -over) /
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
