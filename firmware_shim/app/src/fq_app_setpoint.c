/* fq_app_setpoint.c - the setpoint modes of the Crazyflie app: the position step's reference from setpoint_t, the manual mode's
 * attitude.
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
 */
#include "fq_app.h"

/* The heading reference [rad] and its rate [rad/s] for this position tick. */
static void yaw_reference(const setpoint_t *sp, fq_real dt, fq_real *yaw, fq_real *rate)
{
  const setpoint_mode_t *md = &sp->mode;
  *rate = 0.0f;
  if (md->yaw == modeAbs) {
    fqa_app.yaw_des = FQA_DEG2RAD * sp->attitude.yaw;
    *rate = FQA_DEG2RAD * sp->attitudeRate.yaw;
  } else if (md->yaw == modeVelocity) {
    *rate = FQA_DEG2RAD * sp->attitudeRate.yaw;
    fqa_app.yaw_des += *rate * dt;
    if (fqa_app.yaw_des > 3.14159265f) {
      fqa_app.yaw_des -= 6.28318531f;
    } else if (fqa_app.yaw_des < -3.14159265f) {
      fqa_app.yaw_des += 6.28318531f;
    }
  } else if (md->quat == modeAbs) {
    const quaternion_t *sq = &sp->attitudeQuaternion;
    const fq_real q[4] = {sq->w, sq->x, sq->y, sq->z};
    fqa_app.yaw_des = fqc_twist_yaw(q);
    *rate = FQA_DEG2RAD * sp->attitudeRate.yaw;
  }
  if (!isfinite(fqa_app.yaw_des)) {
    fqa_app.yaw_des = fqc_twist_yaw(fqa_app.meas.q); /* a non-finite setpoint must not stick (0 if q is bad too) */
  }
  *yaw = fqa_app.yaw_des;
}

static float axis_of(const struct vec3_s *v, int i) { return i == 0 ? v->x : (i == 1 ? v->y : v->z); }

static stab_mode_t axis_mode(const setpoint_mode_t *md, int i) { return i == 0 ? md->x : (i == 1 ? md->y : md->z); }

/* ref.jerk and ref.snap of this position tick from the commander's jerk (world) on the modeAbs axes: snap =
 * (jerk - jerk_prev) / dt_pos with the previous position tick's jerk, still in ref.jerk ('Snap' above); 0 on a
 * mode's first position tick and when not finite. The other axes carry no jerk: jerk and snap 0. (Not inlined,
 * and given only sp: keeps position_tick's frame, on the worst stack path, as it was.) */
FQA_NOINLINE static void jerk_and_snap(const setpoint_t *sp)
{
  fqc_reference_t *r = &fqa_app.ref;
  const fq_real dt = fqa_app.core.p.dt_pos;
  const int have_prev = fqa_app.jerk_tag == fqa_app.mode_tag;
  for (int i = 0; i < 3; i++) {
    /* an axis without jerk has jerk 0 since its mode began: its snap is 0 - 0 */
    const fq_real j = (axis_mode(&sp->mode, i) == modeAbs) ? (fq_real)axis_of(&sp->jerk, i) : (fq_real)0.0f;
    const fq_real snap = (j - r->jerk[i]) / dt;
    r->snap[i] = (have_prev && isfinite(snap)) ? snap : (fq_real)0.0f;
    r->jerk[i] = j;
  }
  fqa_app.jerk_tag = fqa_app.mode_tag; /* ref.jerk is this mode's from now on */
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
      const float dv = vel[i] - fqa_app.vel_ref[i];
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
      acc[i] = k * (vel[i] - fqa_app.vel_ref[i]) / FQA_VEL_TAU;
      fqa_app.vel_ref[i] += acc[i] * dt;
      vel[i] = fqa_app.vel_ref[i];
    }
  }
}

/* Not inlined, and without local arrays: keeps the stabilizer task's worst stack path short. */
FQA_NOINLINE void fqa_position_tick(const setpoint_t *sp)
{
  fqc_reference_t *r = &fqa_app.ref;
  const float dt = fqa_app.core.p.dt_pos;
  const setpoint_mode_t *md = &sp->mode;
  yaw_reference(sp, dt, &r->yaw, &r->yaw_rate);
  if (fqa_app.stage_seen != FQA_STAGE_NOMINAL) {
    fqa_app.stage_ticks = FQA_STAGE_HOLD;
  } else if (fqa_app.stage_ticks > 0u) {
    fqa_app.stage_ticks--;
  }
  fqa_app.stage_seen = FQA_STAGE_NOMINAL;
  if (fqa_app.stage_ticks > 0u) {
    /* the heading is given up (a stage of yaw_yield above nominal within the last FQA_STAGE_HOLD position ticks):
     * the heading reference within chart_band of the vehicle's heading, so that the yaw law asks for a bounded
     * turn back, not for a heading error that a spin wraps around (and that turns the chart every step); the
     * heading from heading_tick, 2 ms before (its atan2 kept off this tick) */
    const fq_real psi = fqa_app.psi_meas;
    fq_real e = r->yaw - psi;
    e = (e > 3.14159265f) ? e - 6.28318531f : ((e < -3.14159265f) ? e + 6.28318531f : e);
    const fq_real band = fqa_app.core.p.chart_band;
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
      fqc_sincos(fqc_twist_yaw(fqa_app.meas.q), &s, &c);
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
        const float c = clampf_app(fqa_app.carrot[i] + r->vel[i] * dt, fqa_app.meas.pos[i] - FQA_CARROT_MAX,
                                   fqa_app.meas.pos[i] + FQA_CARROT_MAX);
        if (isfinite(c)) {
          fqa_app.carrot[i] = c; /* a non-finite velocity or position must not stick */
        }
        r->pos[i] = fqa_app.carrot[i];
      }
    }
  }
  jerk_and_snap(sp);
  fqa_app.status = fqc_position_begin(&fqa_app.core, r, &fqa_app.meas) | FQA_STAGE_BITS(); /* _law, _end on their ticks */
}

FQA_NOINLINE void fqa_manual_tick(const setpoint_t *sp)
{
  fq_real yaw;
  fq_real yaw_rate;
  yaw_reference(sp, fqa_app.core.p.dt_pos, &yaw, &yaw_rate);
  const float roll = (sp->mode.roll == modeAbs) ? FQA_DEG2RAD * sp->attitude.roll : 0.0f;
  const float pitch = (sp->mode.pitch == modeAbs) ? -FQA_DEG2RAD * sp->attitude.pitch : 0.0f; /* legacy sign */
  fq_real q[4];
  fqc_quat_from_rpy(roll, pitch, yaw, q); /* ZYX, as the firmware's rpy2quat */
  const float thrust = sp->thrust / 65535.0f * (4.0f * THRUST_MAX); /* legacy units -> N */
  fqa_app.status = fqc_set_attitude_reference(&fqa_app.core, q, thrust, &fqa_app.meas);
}
