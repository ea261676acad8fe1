/* fq_app_velocity.c - velocity from the position: the velocity the Crazyflie app's position law reads.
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
 */
#include "fq_app.h"

/* Its settings, and its two steps. */
static const fq_velocity_set_t vel_set = {.dt = 1.0f / (float)POSITION_RATE, /* s: between two FQA_VEL_TICK ticks */
                                          .bw = FQA_VEL_BW,
                                          .k = FQA_VEL_K,
                                          .var_tau = FQA_VEL_VAR_TAU,
                                          .corr_max = FQA_VEL_CORR_MAX};

/* The position tick: m->vel (the estimate's) becomes the velocity the law reads (PARAM velSrc 0, or no state yet:
 * as it is). Not inlined: its work vector is not on the position step's stack path. */
FQA_NOINLINE void fqa_velocity_apply(fqc_measurement_t *m)
{
  if (fqa_app.vel_src && fqa_app.vel_primed) {
    for (int i = 0; i < 3; i++) {
      m->vel[i] += fqa_app.vel_add[i]; /* fq_velocity_used, whose part from vel_x the velocity tick took */
    }
  }
}

/* Ticks FQA_VEL_TICK mod 10 (7: 4 ms before the position tick): the correction's state from this tick's estimate
 * (the same phase of the filter's 100 Hz period on every call, so the position's difference spans whole periods;
 * the inconsistency moves slowly, FQA_VEL_BW, so the next tick's law reads it as of now). The first call after
 * init, after velSrc 0, or after a non-finite state only records the position. */
FQA_NOINLINE void fqa_velocity_tick(const state_t *state)
{
  fq_velocity_t *x = &fqa_app.vel_x;
  fqc_measurement_t m;
  copy3(m.pos, &state->position.x);      /* m, world */
  copy3(m.vel, &state->velocity.x);      /* m/s, world */
  m.acc[0] = FQA_G_MPS2 * state->acc.x; /* G -> m/s^2, world, gravity removed */
  m.acc[1] = FQA_G_MPS2 * state->acc.y;
  m.acc[2] = FQA_G_MPS2 * state->acc.z;
  if (!isfinite(m.pos[0] + m.pos[1] + m.pos[2] + m.vel[0] + m.vel[1] + m.vel[2] + m.acc[0] + m.acc[1] + m.acc[2])) {
    fqa_app.vel_primed = 0; /* a non-finite estimate must not stick (the clamp of the step would hold it at its limit) */
    return;
  }
  if (!fqa_app.vel_src || !fqa_app.vel_primed) {
    memset(x, 0, sizeof(*x));
    memset(fqa_app.vel_add, 0, sizeof(fqa_app.vel_add));
    copy3(x->pos_prev, m.pos);
    fqa_app.vel_n = 0;
    fqa_app.vel_primed = fqa_app.vel_src;
    return;
  }
  fq_velocity_t next;
  fq_real n_next;
  fqa_velocity_update(&m, &vel_set, (fq_real)fqa_app.vel_n, x, &next, &n_next);
  if (isfinite(next.corr[0] + next.corr[1] + next.corr[2] + next.var)) {
    *x = next;
    fqa_app.vel_n = (uint8_t)n_next; /* at most (dt + FQA_VEL_VAR_TAU) / dt = 101 */
    /* fq_velocity_used is v + (a function of the state alone): that part now, so the position tick adds three
     * numbers (its begin is the app's worst tick) and reads exactly what fq_velocity_used of its v gives */
    const fq_real zero[3] = {FQ_C(0.0), FQ_C(0.0), FQ_C(0.0)};
    fqa_velocity_used(&vel_set, x, zero, fqa_app.vel_add);
  } else {
    fqa_app.vel_primed = 0;
  }
}
