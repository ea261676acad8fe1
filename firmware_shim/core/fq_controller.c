/* fq_controller.c - the flatquat controller core. See fq_controller.h for the API and the list of additions.
 *
 * The laws, restated once (paper numbering; diagonal gains; err = reference - actual):
 *   position (20):   xi_ddot* = xi_r_ddot + K_p,xi eps + K_d,xi eps_dot + K_i,xi int(eps) dt,   eps = xi_r - xi
 *   flat map (16)-(17): (xi_ddot*, q3_r) -> q_r = [q0_r, q1_r, q2_r, q3_r], T = m |xi_ddot* + g e_z|
 *   attitude (27):   tau' = qv_r_ddot + K_p,q eps_q + K_d,q (qv_r_dot - qv_dot) + K_i,q int(eps_q) dt,
 *                    eps_q = qv_r - qv, qv_dot = Q(qv)^-1 omega (5)
 *   torque (26):     tau = J Q(qv) tau' + J D_q[Q qv_dot] qv_dot + (Q qv_dot) x (J Q qv_dot)
 * Every one of these is evaluated by a generated function (generated_c/); this file adds what a flying
 * controller needs around them:
 *
 *  1. Chart yaw (any heading). The coordinates qv with q0 = sqrt(1 - |qv|^2) (6) are singular at q0 = 0, i.e. at
 *     a level vehicle with yaw 180 deg, and the hemisphere rule q0 >= 0 makes qv jump there. The laws therefore
 *     run in a "chart" frame: the world frame rotated about z by chart_yaw. Positions, velocities and
 *     accelerations are rotated into it (v_c = Rz(-chart_yaw) v_w), quaternions are left-multiplied by
 *     chart_q = qz(-chart_yaw); body rates, body torques and the thrust are the same in every such frame. The
 *     chart yaw is piecewise constant (so the paper's inertial-frame laws hold exactly between changes) and is
 *     re-centred on the reference heading whenever that leaves +-chart_band (default 30 deg). When the vehicle's
 *     heading is more than 90 deg from the reference (a spinning start), the chart is centred halfway between the
 *     two, so neither the measured nor the reference attitude comes near q0 = 0 in the chart. On a re-centring
 *     the stored reference history is rotated exactly and the attitude integrator by the linearisation of the
 *     change (int' = cos(d/2) int - sin(d/2) e_z x int, d = change of chart yaw). The CTC law in qv coordinates
 *     is not invariant under a change of chart: at a re-centring the torque changes by a term of the order of
 *     the attitude error times d (small, as the chart moves only while the errors are small).
 *  2. Yaw -> q3. q3 is not the yaw. With the swing-twist decomposition q_r = swing(n) (x) twist(psi), where n is
 *     the unit thrust direction a/|a| (a = xi_ddot* + g e_z, chart frame), swing the shortest rotation from e_z to
 *     n and twist(psi) = [cos(psi/2), 0, 0, sin(psi/2)], the z component of the vector part is exactly
 *         q3_r = sqrt((1 + a_z/|a|) / 2) * sin(psi/2)          (fqc_yaw_to_q3)
 *     and then (16) returns exactly this quaternion, with q0_r = sqrt((1 + a_z/|a|)/2) cos(psi/2) > 0 for
 *     |psi| < 180 deg. psi is the chart-relative heading (reference yaw - chart_yaw). Because swing(n) commutes
 *     with the chart rotation, the world-frame reference attitude does not change when the chart is re-centred.
 *     It equals the ZYX Euler yaw (11) for a level vehicle and differs from it by a term of second order in the
 *     tilt otherwise.
 *  3. Domain guard (after (20)): vertical specific thrust a_z in [acc_z_min, thrust_max/m], tilt of a from e_z at
 *     most tilt_max, |a| <= thrust_max/m by shrinking the horizontal part (altitude first). The result is always
 *     inside the flat maps' domain (a_z > 0: no free fall, not downward, every |q3| < 1 feasible via 2.).
 *     While the guard is active the feed-forward rates are zero (the command is no longer the reference's).
 *  4. Rates of q_r (the qv_r_dot, qv_r_ddot of (27)), three sources (FQC_RATES_*):
 *     ANALYTIC  acc_dot, acc_ddot of xi_ddot* differentiated through (20), the error's derivatives taken from the
 *               linearised model (23) xi_ddot = xi_ddot*, i.e. eps_ddot = -(K_p eps + K_d eps_dot + K_i int eps),
 *               eps_dddot = -(K_p eps_dot + K_d eps_ddot + K_i eps); then fq_flat_map_rates. Default.
 *     REFERENCE acc_dot = jerk_r, acc_ddot = snap_r, then fq_flat_map_rates.
 *     NUMERICAL backward differences of qv_r at the position period (Section 4.2; chatters, as the paper notes).
 *     The q3 rates follow from 2. by the chain rule (with the same acc derivatives).
 *  5. Drag feed-forward, beyond the paper: the position law adds k |v_r| v_r (the negative of (30)/m evaluated at
 *     the reference velocity, fq_drag_accel), k = rho C_D A / (2 m); its derivatives enter the analytic rates.
 *  6. Integrators: forward Euler; no integration on a step where the output is limited (guard active for the
 *     position integrator, torque saturated on that axis for the attitude integrator) and clamped to
 *     +-int_*_max; reset on a mode change (reference mode tag, manual/position switch), when the commanded
 *     vertical thrust m (zdd* + g) (position step) or the manual thrust is below thrust_ground ("on the
 *     ground", motors idle), and on request (fqc_reset_integrators).
 *  7. Bad input: any non-finite input or a quaternion whose squared norm is off by more than 0.1 sets
 *     FQC_ST_BAD_INPUT and changes no integrator or history. Position step: the last valid q_r and thrust are
 *     kept and the rate feed-forward is zeroed. Attitude step: zero torque and the last valid thrust (zero if
 *     there never was a valid reference). Finite but huge inputs are clamped (errors, reference derivatives,
 *     body rates; FQC_ST_CLAMPED_INPUT). Every output is finite and within its limits.
 *  8. Between position steps the attitude step extrapolates q_r to second order with its rates (crazyflie
 *     profile; the paper profile holds it, as the paper runs both laws at one rate).
 */
#include "fq_controller.h"

#include <math.h>
#include <stddef.h>
#include <string.h>


#if defined(__GNUC__)
#define FQC_NOINLINE __attribute__((noinline))
#else
#define FQC_NOINLINE
#endif

#define FQC_PI FQ_C(3.14159265358979323846)
#define FQC_HALF_PI FQ_C(1.57079632679489661923)
#define FQC_TWO_PI FQ_C(6.28318530717958647692)
#define FQC_QUAT_NORM_TOL FQ_C(0.1)   /* accepted | |q|^2 - 1 | of a measured or commanded quaternion */
#define FQC_QV_EXTRAP_MAX FQ_C(0.9999) /* |qv_r|^2 above which the extrapolation is not used */
#define FQC_Q3_MARGIN FQ_C(1e-4)       /* FQC_Q3_DIRECT: q0_r^2 kept >= this */
#define FQC_YAW_MAX FQ_C(1e6)          /* [rad] reference yaw clamp before wrapping */

/* ------------------------------------------------------------------------------------------------------------ */
/* small helpers                                                                                                 */

static int fin(fq_real x) { return isfinite(x) ? 1 : 0; }

static int fin_n(const fq_real *x, int n)
{
  int ok = 1;
  for (int i = 0; i < n; i++) {
    ok &= fin(x[i]);
  }
  return ok;
}

static fq_real clampf_(fq_real x, fq_real lo, fq_real hi)
{
  return x < lo ? lo : (x > hi ? hi : x);
}

/* Clamp each component to +-lim; returns 1 when one was changed. */
static int clamp_vec(const fq_real *in, fq_real *out, fq_real lim, int n)
{
  int c = 0;
  for (int i = 0; i < n; i++) {
    const fq_real v = clampf_(in[i], -lim, lim);
    c |= (v != in[i]) ? 1 : 0;
    out[i] = v;
  }
  return c;
}

/* Angle wrapped into [-pi, pi]; 0 for a non-finite angle (a leaf: no libm call). */
static fq_real wrap_pi(fq_real a)
{
  if (!fin(a)) {
    return FQ_C(0.0);
  }
  a = clampf_(a, -FQC_YAW_MAX, FQC_YAW_MAX);
  const fq_real t = (a + FQC_PI) / FQC_TWO_PI;
  int k = (int)t; /* |t| < 2e5: fits */
  if ((fq_real)k > t) {
    k -= 1;       /* floor for negative t */
  }
  a = a - FQC_TWO_PI * (fq_real)k;
  return clampf_(a, -FQC_PI, FQC_PI);
}

/* sin and cos of an angle wrapped into [-pi, pi] (quadrant reduction, then Taylor polynomials on [-pi/4, pi/4]
 * to degree 15/16: below 1e-15 in double, rounding-limited in float). Used instead of libm's sinf/cosf, whose
 * large-argument reduction (__kernel_rem_pio2f) alone needs ~420 bytes of stack and is never needed here. */
void fqc_sincos(fq_real x, fq_real *s_out, fq_real *c_out)
{
  x = wrap_pi(x);
  const fq_real t = x * FQ_C(0.63661977236758134308); /* 2/pi */
  const int k = (int)(t < FQ_C(0.0) ? t - FQ_C(0.5) : t + FQ_C(0.5));
  const fq_real kf = (fq_real)k;
  /* r = x - k pi/2, with pi/2 split in two for the subtraction */
  const fq_real r = (x - kf * FQ_C(1.5707963267341256)) - kf * FQ_C(6.0771005065061922e-11);
  const fq_real r2 = r * r;
  const fq_real sp =
      r * (FQ_C(1.0) +
           r2 * (FQ_C(-1.6666666666666666e-1) +
                 r2 * (FQ_C(8.3333333333333333e-3) +
                       r2 * (FQ_C(-1.9841269841269841e-4) +
                             r2 * (FQ_C(2.7557319223985891e-6) +
                                   r2 * (FQ_C(-2.5052108385441719e-8) +
                                         r2 * (FQ_C(1.6059043836821615e-10) + r2 * FQ_C(-7.6471637318198165e-13))))))));
  const fq_real cp =
      FQ_C(1.0) +
      r2 * (FQ_C(-0.5) +
            r2 * (FQ_C(4.1666666666666667e-2) +
                  r2 * (FQ_C(-1.3888888888888889e-3) +
                        r2 * (FQ_C(2.4801587301587302e-5) +
                              r2 * (FQ_C(-2.7557319223985891e-7) +
                                    r2 * (FQ_C(2.0876756987868099e-9) +
                                          r2 * (FQ_C(-1.1470745597729725e-11) + r2 * FQ_C(4.7794773323873853e-14))))))));
  const int q = k & 3;
  *s_out = (q == 0) ? sp : (q == 1) ? cp : (q == 2) ? -sp : -cp;
  *c_out = (q == 0) ? cp : (q == 1) ? -sp : (q == 2) ? -cp : sp;
}

void fqc_quat_from_rpy(fq_real roll, fq_real pitch, fq_real yaw, fq_real q[4])
{
  /* ZYX: q = qz(yaw) (x) qy(pitch) (x) qx(roll), consistent with (11) */
  fq_real sr, cr, sp, cp, sy, cy;
  fqc_sincos(FQ_C(0.5) * roll, &sr, &cr);
  fqc_sincos(FQ_C(0.5) * pitch, &sp, &cp);
  fqc_sincos(FQ_C(0.5) * yaw, &sy, &cy);
  q[0] = cy * cp * cr + sy * sp * sr;
  q[1] = cy * cp * sr - sy * sp * cr;
  q[2] = cy * sp * cr + sy * cp * sr;
  q[3] = sy * cp * cr - cy * sp * sr;
}

static fq_real sin_(fq_real x)
{
  fq_real s;
  fq_real c;
  fqc_sincos(x, &s, &c);
  return s;
}

static fq_real dot3(const fq_real *a, const fq_real *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* A finite quaternion with | |q|^2 - 1 | <= tol, normalised into out; 0 otherwise (out untouched). */
static int quat_normalise(const fq_real *q, fq_real *out)
{
  if (!fin_n(q, 4)) {
    return 0;
  }
  const fq_real n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (!(FQ_FABS(n2 - FQ_C(1.0)) <= FQC_QUAT_NORM_TOL)) {
    return 0;
  }
  const fq_real k = FQ_C(1.0) / FQ_SQRT(n2);
  for (int i = 0; i < 4; i++) {
    out[i] = q[i] * k;
  }
  return 1;
}

static void hemisphere(fq_real *q)
{
  if (q[0] < FQ_C(0.0)) {
    for (int i = 0; i < 4; i++) {
      q[i] = -q[i];
    }
  }
}

/* v_chart = Rz(-chart_yaw) v_world, with cos/sin of chart_yaw from chart_q (half angles). */
static void to_chart(const fqc_state_t *s, const fq_real *v, fq_real *out)
{
  const fq_real c = s->chart_q[0];
  const fq_real sn = -s->chart_q[3];
  const fq_real cy = c * c - sn * sn;
  const fq_real sy = FQ_C(2.0) * c * sn;
  const fq_real x = v[0];
  const fq_real y = v[1];
  out[0] = cy * x + sy * y;
  out[1] = -sy * x + cy * y;
  out[2] = v[2];
}

/* ------------------------------------------------------------------------------------------------------------ */
/* parameters                                                                                                    */

static void fill3(fq_real *d, fq_real a, fq_real b, fq_real c)
{
  d[0] = a;
  d[1] = b;
  d[2] = c;
}

void fqc_params_paper(fqc_params_t *p)
{
  memset(p, 0, sizeof(*p));
  /* Section 4.1 */
  p->mass = FQ_C(0.025);                               /* kg */
  p->g = FQ_C(9.81);                                   /* m/s^2 (the paper gives no value) */
  fill3(p->J, FQ_C(4.856e-3), FQ_C(4.856e-3), FQ_C(8.801e-3)); /* kg m^2 */
  /* Table 1 */
  fill3(p->kp_xi, FQ_C(60.0), FQ_C(60.0), FQ_C(60.0));     /* 1/s^2 */
  fill3(p->kd_xi, FQ_C(6.0), FQ_C(6.0), FQ_C(6.0));        /* 1/s */
  fill3(p->ki_xi, FQ_C(0.1), FQ_C(0.1), FQ_C(0.1));        /* 1/s^3 */
  fill3(p->kp_q, FQ_C(2000.0), FQ_C(2000.0), FQ_C(2000.0)); /* 1/s^2 */
  fill3(p->kd_q, FQ_C(10.0), FQ_C(10.0), FQ_C(10.0));      /* 1/s */
  fill3(p->ki_q, FQ_C(10.0), FQ_C(10.0), FQ_C(5.0));       /* 1/s^3 */
  p->k_drag = FQ_C(0.0); /* the paper's controller ignores the drag (30) of its simulation model */
  /* The paper states no limits: these are wide enough never to act on its trajectory. */
  p->thrust_max = FQ_C(10.0);          /* N (40 g) */
  p->acc_z_min = FQ_C(0.1);            /* m/s^2 */
  p->tilt_max = FQ_C(1.5);             /* rad */
  fill3(p->torque_max, FQ_C(10.0), FQ_C(10.0), FQ_C(10.0)); /* N m */
  fill3(p->int_xi_max, FQ_C(1e3), FQ_C(1e3), FQ_C(1e3));    /* m s */
  p->int_xi_band = FQ_C(1e3);                                /* m */
  fill3(p->int_q_max, FQ_C(1e3), FQ_C(1e3), FQ_C(1e3));     /* s */
  p->pos_err_max = FQ_C(1e3);          /* m */
  p->vel_err_max = FQ_C(1e3);          /* m/s */
  p->vel_ref_max = FQ_C(1e3);          /* m/s */
  p->acc_ref_max = FQ_C(1e3);          /* m/s^2 */
  p->jerk_ref_max = FQ_C(1e4);         /* m/s^3 */
  p->snap_ref_max = FQ_C(1e5);         /* m/s^4 */
  p->omega_max = FQ_C(100.0);          /* rad/s */
  p->yaw_acc_max = FQ_C(1e3);          /* rad/s^2 */
  p->thrust_ground = FQ_C(0.0);        /* N: never */
  p->chart_band = FQ_C(0.5235987755982988); /* rad (30 deg), unused with FQC_Q3_DIRECT */
  /* Section 4.2: q3_r = 0, numerical differentiation of q_r, one loop for both laws. The paper's Simulink model
   * (ode4, 0.01 s) evaluates its continuous controller at every solver stage; a zero-order hold of 10 ms would
   * destabilise Table 1's attitude loop (damping 0.11), so both laws run at 1 kHz here. */
  p->dt_pos = FQ_C(0.001);
  p->dt_att = FQ_C(0.001);
  p->att_phase = FQ_C(0.0);
  p->rate_source = FQC_RATES_NUMERICAL;
  p->q3_source = FQC_Q3_DIRECT;
  p->extrapolate = 0;
}

void fqc_params_crazyflie(fqc_params_t *p)
{
  memset(p, 0, sizeof(*p));
  /* Crazyflie 2.1 (firmware platform_defaults_cf2.h; J: Foerster, ETH Zurich system identification) */
  p->mass = FQ_C(0.029);                                          /* kg */
  p->g = FQ_C(9.81);                                              /* m/s^2 */
  fill3(p->J, FQ_C(16.571710e-6), FQ_C(16.655602e-6), FQ_C(29.261652e-6)); /* kg m^2 */
  /* Gains: firmware_shim/core/gain_design.py (pole placement on the linearised cascade). Position:
   * s^3 + Kd s^2 + Kp s + Ki = (s^2 + 2 0.9 2.5 s + 2.5^2)(s + 0.3). Attitude: s^2 + Kd s + Kp with wn = 9 rad/s
   * (roll, pitch) and 5 rad/s (yaw), damping 0.9; slow integrators. With a first-order motor lag the cascade's
   * smallest damping ratio is 0.90 at 0 ms, 0.88 at 20 ms, 0.46 at 50 ms. */
  fill3(p->kp_xi, FQ_C(7.6), FQ_C(7.6), FQ_C(7.6));        /* 1/s^2 */
  fill3(p->kd_xi, FQ_C(4.8), FQ_C(4.8), FQ_C(4.8));        /* 1/s */
  fill3(p->ki_xi, FQ_C(1.875), FQ_C(1.875), FQ_C(1.875));  /* 1/s^3 */
  fill3(p->kp_q, FQ_C(81.0), FQ_C(81.0), FQ_C(25.0));      /* 1/s^2 */
  fill3(p->kd_q, FQ_C(16.2), FQ_C(16.2), FQ_C(9.0));       /* 1/s */
  fill3(p->ki_q, FQ_C(1.0), FQ_C(1.0), FQ_C(0.5));         /* 1/s^3 */
  p->k_drag = FQ_C(0.0); /* not identified for the Crazyflie; set it (1/m) to feed the drag forward */
  /* Limits from the motors: 4 x 0.12 N; keep ~17 % for the attitude loop. Per-axis torque: 0.03 N of a motor's
   * 0.049 N headroom at hover, roll/pitch arm 0.046 / sqrt(2) m, yaw 0.0069929 m thrust-to-torque. */
  p->thrust_max = FQ_C(0.40);          /* N */
  p->acc_z_min = FQ_C(2.0);            /* m/s^2 (0.058 N, above the motors' minimum) */
  p->tilt_max = FQ_C(0.7);             /* rad (40 deg) */
  fill3(p->torque_max, FQ_C(0.0039), FQ_C(0.0039), FQ_C(0.00084)); /* N m */
  fill3(p->int_xi_max, FQ_C(2.0), FQ_C(2.0), FQ_C(2.0));  /* m s */
  p->int_xi_band = FQ_C(0.05);                            /* m */
  fill3(p->int_q_max, FQ_C(5.0), FQ_C(5.0), FQ_C(5.0));   /* s */
  p->pos_err_max = FQ_C(1.0);          /* m */
  p->vel_err_max = FQ_C(2.0);          /* m/s */
  p->vel_ref_max = FQ_C(5.0);          /* m/s */
  p->acc_ref_max = FQ_C(20.0);         /* m/s^2 */
  p->jerk_ref_max = FQ_C(200.0);       /* m/s^3 */
  p->snap_ref_max = FQ_C(2000.0);      /* m/s^4 */
  p->omega_max = FQ_C(35.0);           /* rad/s (the gyro's 2000 deg/s) */
  p->yaw_acc_max = FQ_C(100.0);        /* rad/s^2 */
  p->thrust_ground = FQ_C(0.01);       /* N (as the firmware's Lee controller) */
  p->chart_band = FQ_C(0.5235987755982988); /* rad (30 deg) */
  p->dt_pos = FQ_C(0.01);              /* s: POSITION_RATE 100 Hz */
  p->dt_att = FQ_C(0.002);             /* s: ATTITUDE_RATE 500 Hz */
  p->att_phase = FQ_C(0.0);            /* s (the firmware adapter sets its stagger) */
  p->rate_source = FQC_RATES_ANALYTIC;
  p->q3_source = FQC_Q3_FROM_YAW;
  p->extrapolate = 1;
}

static int vec_ok(const fq_real *v, int strict)
{
  for (int i = 0; i < 3; i++) {
    if (!fin(v[i]) || v[i] < FQ_C(0.0) || (strict && !(v[i] > FQ_C(0.0)))) {
      return 0;
    }
  }
  return 1;
}

static int positive(fq_real x) { return (fin(x) && x > FQ_C(0.0)) ? 1 : 0; }
static int nonneg(fq_real x) { return (fin(x) && x >= FQ_C(0.0)) ? 1 : 0; }

int fqc_params_valid(const fqc_params_t *p)
{
  /* one check at a time (small stack frame) */
  if (!positive(p->mass) || !positive(p->g) || !vec_ok(p->J, 1)) return 0;
  if (!vec_ok(p->kp_xi, 0) || !vec_ok(p->kd_xi, 0) || !vec_ok(p->ki_xi, 0)) return 0;
  if (!vec_ok(p->kp_q, 0) || !vec_ok(p->kd_q, 0) || !vec_ok(p->ki_q, 0)) return 0;
  if (!nonneg(p->k_drag) || !positive(p->thrust_max) || !positive(p->acc_z_min)) return 0;
  if (!positive(p->tilt_max) || !(p->tilt_max <= FQ_C(1.5))) return 0;
  if (!vec_ok(p->torque_max, 1) || !vec_ok(p->int_xi_max, 0) || !vec_ok(p->int_q_max, 0)) return 0;
  if (!nonneg(p->int_xi_band)) return 0;
  if (!positive(p->pos_err_max) || !positive(p->vel_err_max) || !nonneg(p->vel_ref_max)) return 0;
  if (!nonneg(p->acc_ref_max) || !nonneg(p->jerk_ref_max) || !nonneg(p->snap_ref_max)) return 0;
  if (!positive(p->omega_max) || !nonneg(p->yaw_acc_max) || !nonneg(p->thrust_ground)) return 0;
  if (!positive(p->chart_band) || !(p->chart_band <= FQC_HALF_PI)) return 0;
  if (!positive(p->dt_pos) || !positive(p->dt_att) || !nonneg(p->att_phase)) return 0;
  if (p->rate_source > FQC_RATES_NUMERICAL || p->q3_source > FQC_Q3_DIRECT) return 0;
  /* the guard needs room between its vertical bounds */
  return (p->acc_z_min * p->mass < p->thrust_max) ? 1 : 0;
}

/* ------------------------------------------------------------------------------------------------------------ */
/* lifecycle                                                                                                     */

void fqc_reset_integrators(fqc_state_t *s)
{
  for (int i = 0; i < 3; i++) {
    s->int_xi[i] = FQ_C(0.0);
    s->int_q[i] = FQ_C(0.0);
  }
}

static void set_chart(fqc_state_t *s, fq_real yaw)
{
  fq_real sh;
  fq_real ch;
  fqc_sincos(FQ_C(0.5) * yaw, &sh, &ch);
  s->chart_yaw = yaw;
  s->chart_q[0] = ch;
  s->chart_q[1] = FQ_C(0.0);
  s->chart_q[2] = FQ_C(0.0);
  s->chart_q[3] = -sh;
}

void fqc_reset(fqc_state_t *s)
{
  /* everything after the parameters (no copy of them on the stack) */
  memset((char *)s + offsetof(fqc_state_t, int_xi), 0, sizeof(*s) - offsetof(fqc_state_t, int_xi));
  set_chart(s, FQ_C(0.0));
  s->q_ref[0] = FQ_C(1.0);
  s->mode = 0;
}

void fqc_init(fqc_state_t *s, const fqc_params_t *p)
{
  if (p != &s->p) { /* p may be the state's own parameters (the firmware adapter fills them in place) */
    s->p = *p;
  }
  fqc_reset(s);
}

/* ------------------------------------------------------------------------------------------------------------ */
/* chart                                                                                                         */

fq_real fqc_twist_yaw(const fq_real q[4])
{
  /* q = swing (x) twist with twist = [cos(psi/2), 0, 0, sin(psi/2)]: psi = 2 atan2(q3, q0) */
  return wrap_pi(FQ_C(2.0) * FQ_ATAN2(q[3], q[0]));
}

/* Move the chart to yaw_new; re-express what is stored in chart coordinates. */
static void recentre(fqc_state_t *s, fq_real yaw_new)
{
  const fq_real d = wrap_pi(yaw_new - s->chart_yaw);
  fq_real *p = s->w.qr;                       /* qz(-d): old chart -> new chart */
  fqc_sincos(FQ_C(0.5) * d, &p[3], &p[0]);
  p[1] = FQ_C(0.0);
  p[2] = FQ_C(0.0);
  p[3] = -p[3];
  const fq_real c = p[0];
  const fq_real sn = -p[3];
  fq_quat_mul(p, s->q_ref, s->q_ref);
  hemisphere(s->q_ref);
  for (int k = 0; k < 2; k++) {
    fq_quat_mul(p, s->q_hist[k], s->q_hist[k]);
    hemisphere(s->q_hist[k]);
  }
  /* linearisation of the change of eps_q: c eps - s e_z x eps (the q0 part is second order) */
  const fq_real ix = s->int_q[0];
  const fq_real iy = s->int_q[1];
  s->int_q[0] = c * ix + sn * iy;
  s->int_q[1] = c * iy - sn * ix;
  s->int_q[2] = c * s->int_q[2];
  /* the rates are recomputed by the caller for the new chart */
  for (int i = 0; i < 3; i++) {
    s->qv_ref_dot[i] = FQ_C(0.0);
    s->qv_ref_ddot[i] = FQ_C(0.0);
  }
  set_chart(s, wrap_pi(s->chart_yaw + d));
}

/* Chart target: the reference heading, or halfway to the measured heading when they are > 90 deg apart. */
static uint32_t chart_update(fqc_state_t *s, fq_real yaw_ref, const fq_real *q_meas_or_null)
{
  fq_real target = yaw_ref;
  if (q_meas_or_null != 0) {
    const fq_real d = wrap_pi(fqc_twist_yaw(q_meas_or_null) - yaw_ref);
    if (FQ_FABS(d) > FQC_HALF_PI) {
      target = wrap_pi(yaw_ref + FQ_C(0.5) * d);
    }
  }
  if (FQ_FABS(wrap_pi(target - s->chart_yaw)) > s->p.chart_band) {
    recentre(s, target);
    return FQC_ST_RECENTRED;
  }
  return 0;
}

void fqc_reference_world(const fqc_state_t *s, fq_real q_world[4])
{
  const fq_real inv[4] = {s->chart_q[0], FQ_C(0.0), FQ_C(0.0), -s->chart_q[3]};
  fq_quat_mul(inv, s->q_ref, q_world);
  hemisphere(q_world);
}

/* ------------------------------------------------------------------------------------------------------------ */
/* yaw -> q3 and its time derivatives                                                                            */

fq_real fqc_yaw_to_q3(fq_real yaw, const fq_real acc[3], fq_real g)
{
  const fq_real w = acc[2] + g;
  const fq_real n = FQ_SQRT(acc[0] * acc[0] + acc[1] * acc[1] + w * w);
  if (!(n > FQ_C(0.0)) || !fin(n)) {
    return FQ_C(0.0);
  }
  const fq_real c2 = FQ_C(0.5) * (FQ_C(1.0) + w / n);   /* q0_r^2 + q3_r^2, (A.4) */
  return FQ_SQRT(c2 > FQ_C(0.0) ? c2 : FQ_C(0.0)) * sin_(FQ_C(0.5) * wrap_pi(yaw));
}

/* q3 = c(a) sin(psi/2), c = sqrt((1 + w/n)/2), w = a_z + g, n = |a|; derivatives by the chain rule.
 * Needs w > 0 (guaranteed by the guard), then c >= 1/sqrt(2). */
FQC_NOINLINE static void q3_rates(const fq_real *a, const fq_real *ad, const fq_real *add, fq_real g, fq_real psi,
                     fq_real psid, fq_real psidd, fq_real *q3, fq_real *q3d, fq_real *q3dd)
{
  const fq_real w = a[2] + g;
  const fq_real n2 = a[0] * a[0] + a[1] * a[1] + w * w;
  const fq_real n = FQ_SQRT(n2);
  const fq_real av[3] = {a[0], a[1], w};
  const fq_real nd = dot3(av, ad) / n;                                 /* d|a|/dt */
  const fq_real ndd = (dot3(ad, ad) + dot3(av, add) - nd * nd) / n;    /* d2|a|/dt2 */
  const fq_real u = w / n;
  const fq_real ud = (ad[2] - u * nd) / n;
  const fq_real udd = (add[2] - FQ_C(2.0) * ud * nd - u * ndd) / n;
  const fq_real c = FQ_SQRT(FQ_C(0.5) * (FQ_C(1.0) + u));
  const fq_real cd = ud / (FQ_C(4.0) * c);
  const fq_real cdd = udd / (FQ_C(4.0) * c) - cd * cd / c;
  fq_real sh;
  fq_real ch;
  fqc_sincos(FQ_C(0.5) * psi, &sh, &ch);
  const fq_real sd = FQ_C(0.5) * ch * psid;
  const fq_real sdd = FQ_C(0.5) * ch * psidd - FQ_C(0.25) * sh * psid * psid;
  *q3 = c * sh;
  *q3d = cd * sh + c * sd;
  *q3dd = cdd * sh + FQ_C(2.0) * cd * sd + c * sdd;
}

/* ------------------------------------------------------------------------------------------------------------ */
/* position step                                                                                                 */

/* Domain guard on the world-frame commanded acceleration (gravity not included). Returns 1 when it acted. */
static int guard(const fqc_params_t *p, fq_real *acc)
{
  int lim = 0;
  const fq_real a_max = p->thrust_max / p->mass;
  fq_real az = acc[2] + p->g;
  if (az < p->acc_z_min) {
    az = p->acc_z_min;
    lim = 1;
  }
  if (az > a_max) {
    az = a_max;
    lim = 1;
  }
  const fq_real h2 = acc[0] * acc[0] + acc[1] * acc[1];
  fq_real st;
  fq_real ct;
  fqc_sincos(p->tilt_max, &st, &ct);                          /* tilt_max in (0, 1.5]: ct > 0 */
  fq_real h_lim = az * st / ct;                            /* tilt */
  const fq_real rest2 = a_max * a_max - az * az;           /* thrust magnitude, altitude first */
  const fq_real h_thr = FQ_SQRT(rest2 > FQ_C(0.0) ? rest2 : FQ_C(0.0));
  if (h_thr < h_lim) {
    h_lim = h_thr;
  }
  if (h2 > h_lim * h_lim) {
    const fq_real h = FQ_SQRT(h2);
    const fq_real k = (fin(h) && h > FQ_C(0.0)) ? h_lim / h : FQ_C(0.0);
    acc[0] *= k;
    acc[1] *= k;
    lim = 1;
  }
  acc[2] = az - p->g;
  return lim;
}

/* d/dt and d2/dt2 of the drag feed-forward k |v| v (v = v_r, a = a_r, j = j_r), added to ad, add. */
static void drag_rates(fq_real k, const fq_real *v, const fq_real *a, const fq_real *j, fq_real *ad, fq_real *add)
{
  const fq_real sp = FQ_SQRT(dot3(v, v));
  if (!(k > FQ_C(0.0)) || !(sp > FQ_C(1e-6))) {
    return;
  }
  const fq_real va = dot3(v, a) / sp;
  const fq_real cv = (dot3(a, a) + dot3(v, j)) / sp - va * va / sp;
  for (int i = 0; i < 3; i++) {
    ad[i] += k * (sp * a[i] + va * v[i]);
    add[i] += k * (sp * j[i] + FQ_C(2.0) * va * a[i] + cv * v[i]);
  }
}

static void zero_rates(fqc_state_t *s)
{
  for (int i = 0; i < 3; i++) {
    s->qv_ref_dot[i] = FQ_C(0.0);
    s->qv_ref_ddot[i] = FQ_C(0.0);
  }
}

static int reference_finite(const fqc_reference_t *r)
{
  return fin_n(r->pos, 3) & fin_n(r->vel, 3) & fin_n(r->acc, 3) & fin_n(r->jerk, 3) & fin_n(r->snap, 3) &
         fin(r->yaw) & fin(r->yaw_rate) & fin(r->yaw_acc) & fin(r->q3) & fin(r->q3_dot) & fin(r->q3_ddot);
}

static void push_history(fqc_state_t *s)
{
  memcpy(s->q_hist[1], s->q_hist[0], sizeof(s->q_hist[0]));
  memcpy(s->q_hist[0], s->q_ref, sizeof(s->q_ref));
  if (s->n_hist < 2) {
    s->n_hist++;
  }
}

/* The position step runs in stages that are not inlined, so that the deepest call chain (stage -> generated
 * function) carries one small frame, not the sum of every stage's locals; vectors live in s->w. */

/* Bad input or an unusable command: keep q_ref and thrust, no feed-forward, restart the differences. */
static uint32_t hold_reference(fqc_state_t *s, uint32_t st)
{
  zero_rates(s);
  s->n_hist = 0;
  s->t_since_pos = s->p.att_phase;
  s->status_pos = st;
  return st;
}

/* Errors, clamps, (20) and the drag feed-forward into s->acc_cmd. Returns CLAMPED_INPUT or 0, or BAD_INPUT
 * when the command is not finite (only with extreme finite gains). */
FQC_NOINLINE static uint32_t stage_law(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  int clamped = 0;
  for (int i = 0; i < 3; i++) {
    w->e[i] = ref->pos[i] - m->pos[i];      /* eps = xi_r - xi */
    w->e_dot[i] = ref->vel[i] - m->vel[i];
  }
  clamped |= clamp_vec(w->e, w->e, p->pos_err_max, 3);
  clamped |= clamp_vec(w->e_dot, w->e_dot, p->vel_err_max, 3);
  clamped |= clamp_vec(ref->acc, w->a_r, p->acc_ref_max, 3);
  clamped |= clamp_vec(ref->jerk, w->j_r, p->jerk_ref_max, 3);
  clamped |= clamp_vec(ref->snap, w->s_r, p->snap_ref_max, 3);
  clamped |= clamp_vec(ref->vel, w->v_r, p->vel_ref_max, 3);
  memcpy(s->pos_err, w->e, sizeof(s->pos_err));
  memcpy(s->vel_err, w->e_dot, sizeof(s->vel_err));

  /* (20): xi_ddot* = xi_r_ddot + Kp eps + Kd eps_dot + Ki int eps */
  fq_real *acc = s->acc_cmd;
  fq_position_law(w->e, w->e_dot, s->int_xi, w->a_r, p->kp_xi, p->kd_xi, p->ki_xi, acc);
  /* drag feed-forward: minus the drag acceleration (30)/m at the reference velocity */
  if (p->k_drag > FQ_C(0.0)) {
    fq_drag_accel(w->v_r, p->k_drag, w->drag); /* -k |v_r| v_r */
    for (int i = 0; i < 3; i++) {
      acc[i] -= w->drag[i];
    }
  }
  if (!fin_n(acc, 3)) {
    for (int i = 0; i < 3; i++) {
      acc[i] = FQ_C(0.0);
    }
    return FQC_ST_BAD_INPUT | FQC_ST_DOMAIN;
  }
  return clamped ? FQC_ST_CLAMPED_INPUT : 0;
}

/* Time derivatives of the commanded acceleration (world frame) for the analytic rate sources, computed with
 * the integrator value the law used. */
FQC_NOINLINE static uint32_t stage_acc_rates(fqc_state_t *s)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  if (p->rate_source == FQC_RATES_ANALYTIC) {
    for (int i = 0; i < 3; i++) {
      const fq_real kp = p->kp_xi[i];
      const fq_real kd = p->kd_xi[i];
      const fq_real ki = p->ki_xi[i];
      const fq_real e = w->e[i];
      const fq_real ed = w->e_dot[i];
      const fq_real edd = -(kp * e + kd * ed + ki * s->int_xi[i]); /* model (23): xi_ddot = xi_ddot* */
      const fq_real ad_fb = kp * ed + kd * edd + ki * e;          /* d/dt of the feedback part of (20) */
      const fq_real eddd = -ad_fb;
      w->acc_dot[i] = w->j_r[i] + ad_fb;
      w->acc_ddot[i] = w->s_r[i] + kp * edd + kd * eddd + ki * ed;
    }
  } else {
    memcpy(w->acc_dot, w->j_r, sizeof(w->acc_dot));
    memcpy(w->acc_ddot, w->s_r, sizeof(w->acc_ddot));
  }
  drag_rates(p->k_drag, w->v_r, w->a_r, w->j_r, w->acc_dot, w->acc_ddot);
  int clamped = clamp_vec(w->acc_dot, w->acc_dot, p->jerk_ref_max, 3);
  clamped |= clamp_vec(w->acc_ddot, w->acc_ddot, p->snap_ref_max, 3);
  return clamped ? FQC_ST_CLAMPED_INPUT : 0;
}

/* Chart update, rotation into the chart, q3_r and its derivatives. */
FQC_NOINLINE static uint32_t stage_chart_q3(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  uint32_t st = 0;
  fq_real psi = FQ_C(0.0);
  fq_real psid = FQ_C(0.0);
  fq_real psidd = FQ_C(0.0);
  if (p->q3_source == FQC_Q3_FROM_YAW) {
    const fq_real yaw_ref = wrap_pi(ref->yaw);
    const int qm_ok = quat_normalise(m->q, w->qm);
    st |= chart_update(s, yaw_ref, qm_ok ? w->qm : 0);
    psi = wrap_pi(yaw_ref - s->chart_yaw);                       /* chart-relative heading */
    psid = clampf_(ref->yaw_rate, -p->omega_max, p->omega_max);
    psidd = clampf_(ref->yaw_acc, -p->yaw_acc_max, p->yaw_acc_max);
    if (psid != ref->yaw_rate || psidd != ref->yaw_acc) {
      st |= FQC_ST_CLAMPED_INPUT;
    }
  } else if (s->chart_yaw != FQ_C(0.0)) {
    recentre(s, FQ_C(0.0));
    st |= FQC_ST_RECENTRED;
  }
  to_chart(s, s->acc_cmd, w->ac);
  to_chart(s, w->acc_dot, w->ac_dot);
  to_chart(s, w->acc_ddot, w->ac_ddot);
  if (p->q3_source == FQC_Q3_FROM_YAW) {
    q3_rates(w->ac, w->ac_dot, w->ac_ddot, p->g, psi, psid, psidd, &w->q3, &w->q3_dot, &w->q3_ddot);
  } else {
    /* the paper's flat output, kept feasible: q3^2 <= (1 + a_z/|a|)/2 - margin, (A.4)-(A.5) */
    const fq_real az = w->ac[2] + p->g;
    const fq_real n = FQ_SQRT(w->ac[0] * w->ac[0] + w->ac[1] * w->ac[1] + az * az);
    const fq_real c2 = FQ_C(0.5) * (FQ_C(1.0) + az / n) - FQC_Q3_MARGIN;
    const fq_real q3max = FQ_SQRT(c2 > FQ_C(0.0) ? c2 : FQ_C(0.0));
    w->q3 = clampf_(ref->q3, -q3max, q3max);
    w->q3_dot = clampf_(ref->q3_dot, -p->omega_max, p->omega_max);
    w->q3_ddot = clampf_(ref->q3_ddot, -p->yaw_acc_max, p->yaw_acc_max);
    if (w->q3 != ref->q3 || w->q3_dot != ref->q3_dot || w->q3_ddot != ref->q3_ddot) {
      st |= FQC_ST_CLAMPED_INPUT;
    }
  }
  return st;
}

/* (16)-(17): q_r and T. Returns 1 on success. */
FQC_NOINLINE static int stage_flat_map(fqc_state_t *s)
{
  fqc_work_t *w = &s->w;
  const int ff = fq_flat_map(w->ac, w->q3, s->p.mass, s->p.g, w->q, &w->thrust);
  s->flags_flat = (int16_t)ff;
  if (ff != 0 || !fin(w->thrust) || !fin_n(w->q, 4)) {
    return 0;
  }
  memcpy(s->q_ref, w->q, sizeof(s->q_ref));
  s->thrust = clampf_(w->thrust, FQ_C(0.0), s->p.thrust_max);
  s->have_ref = 1;
  return 1;
}

/* qv_r_dot, qv_r_ddot from the selected source. */
FQC_NOINLINE static uint32_t stage_q_rates(fqc_state_t *s, int lim)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  uint32_t st = 0;
  if (p->rate_source == FQC_RATES_NUMERICAL) {
    /* backward differences over dt_pos (the paper's method) */
    const fq_real inv = FQ_C(1.0) / p->dt_pos;
    for (int i = 0; i < 3; i++) {
      const fq_real q = s->q_ref[i + 1];
      const fq_real h0 = s->q_hist[0][i + 1];
      const fq_real h1 = s->q_hist[1][i + 1];
      s->qv_ref_dot[i] = (s->n_hist >= 1) ? (q - h0) * inv : FQ_C(0.0);
      s->qv_ref_ddot[i] = (s->n_hist >= 2) ? (q - FQ_C(2.0) * h0 + h1) * inv * inv : FQ_C(0.0);
    }
  } else if (lim) {
    zero_rates(s); /* the guard acts: the command is not the reference's, no feed-forward */
  } else {
    const int fr = fq_flat_map_rates(w->ac, w->ac_dot, w->ac_ddot, w->q3, w->q3_dot, w->q3_ddot, p->g,
                                     s->qv_ref_dot, s->qv_ref_ddot);
    s->flags_rates = (int16_t)fr;
    if (fr != 0) {
      st |= FQC_ST_DOMAIN;
    }
  }
  if (!fin_n(s->qv_ref_dot, 3) || !fin_n(s->qv_ref_ddot, 3)) {
    zero_rates(s);
    st |= FQC_ST_DOMAIN;
  }
  return st;
}

/* Ground rule, domain guard, derivatives of the command, and the integrator of (20). Returns 1 when the guard
 * acted. */
FQC_NOINLINE static int stage_guard_integrate(fqc_state_t *s, uint32_t *st)
{
  const fqc_params_t *p = &s->p;
  /* "on the ground": the law asks for (almost) no upward thrust, m (zdd* + g) < thrust_ground */
  const int ground = (p->mass * (s->acc_cmd[2] + p->g) < p->thrust_ground) ? 1 : 0;
  /* domain guard */
  const int lim = guard(p, s->acc_cmd);
  s->limited = (uint8_t)lim;
  if (lim) {
    *st |= FQC_ST_ACC_LIMITED;
  }
  *st |= stage_acc_rates(s);
  /* integrator of (20): anti-windup (not while the guard acts), band, clamp, ground reset */
  if (ground) {
    fqc_reset_integrators(s);
    *st |= FQC_ST_INT_RESET;
  } else if (!lim) {
    for (int i = 0; i < 3; i++) {
      const fq_real v = s->int_xi[i] + clampf_(s->w.e[i], -p->int_xi_band, p->int_xi_band) * p->dt_pos;
      s->int_xi[i] = clampf_(v, -p->int_xi_max[i], p->int_xi_max[i]);
    }
  }
  return lim;
}

uint32_t fqc_position_step(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  uint32_t st = 0;

  if (!fqc_params_valid(p)) {
    s->status_pos = FQC_ST_BAD_PARAMS;
    return s->status_pos;
  }
  if (!reference_finite(ref) || !fin_n(m->pos, 3) || !fin_n(m->vel, 3)) {
    return hold_reference(s, FQC_ST_BAD_INPUT);
  }
  if (ref->mode != s->mode) {
    fqc_reset_integrators(s);
    s->mode = ref->mode;
    st |= FQC_ST_INT_RESET;
  }
  st |= stage_law(s, ref, m);
  if (st & FQC_ST_BAD_INPUT) {
    return hold_reference(s, st);
  }
  const int lim = stage_guard_integrate(s, &st);
  st |= stage_chart_q3(s, ref, m);
  if (!stage_flat_map(s)) {
    return hold_reference(s, st | FQC_ST_DOMAIN); /* unreachable after the guard */
  }
  st |= stage_q_rates(s, lim);
  push_history(s);
  s->t_since_pos = p->att_phase;
  s->status_pos = st;
  return st;
}

/* ------------------------------------------------------------------------------------------------------------ */
/* manual attitude reference                                                                                     */

#define FQC_MODE_MANUAL 255u

uint32_t fqc_set_attitude_reference(fqc_state_t *s, const fq_real q_world[4], fq_real thrust,
                                    const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  fq_real *q = w->q;
  uint32_t st = 0;
  if (!fqc_params_valid(p)) {
    s->status_pos = FQC_ST_BAD_PARAMS;
    return s->status_pos;
  }
  if (!quat_normalise(q_world, q) || !fin(thrust)) {
    zero_rates(s);
    s->status_pos = FQC_ST_BAD_INPUT;
    return s->status_pos;
  }
  if (s->mode != FQC_MODE_MANUAL) {
    fqc_reset_integrators(s);
    s->mode = FQC_MODE_MANUAL;
    st |= FQC_ST_INT_RESET;
  }
  hemisphere(q);
  /* tilt limit: q = swing (x) twist; shrink the swing angle to tilt_max */
  const fq_real psi = fqc_twist_yaw(q);
  fq_real tw[4] = {FQ_C(1.0), FQ_C(0.0), FQ_C(0.0), FQ_C(0.0)};
  fqc_sincos(FQ_C(0.5) * psi, &tw[3], &tw[0]);
  const fq_real tw_inv[4] = {tw[0], FQ_C(0.0), FQ_C(0.0), -tw[3]};
  fq_real *sw = w->qc;
  fq_quat_mul(q, tw_inv, sw);
  hemisphere(sw);
  const fq_real sin_half = FQ_SQRT(sw[1] * sw[1] + sw[2] * sw[2] + sw[3] * sw[3]);
  const fq_real half_max = FQ_C(0.5) * p->tilt_max;
  fq_real s_hm;
  fq_real c_hm;
  fqc_sincos(half_max, &s_hm, &c_hm);
  if (sin_half > s_hm) {
    const fq_real k = s_hm / sin_half;
    sw[0] = c_hm;
    sw[1] *= k;
    sw[2] *= k;
    sw[3] *= k;
    fq_quat_mul(sw, tw, q);
    st |= FQC_ST_ACC_LIMITED;
  }
  const int qm_ok = quat_normalise(m->q, w->qm);
  st |= chart_update(s, psi, qm_ok ? w->qm : 0);

  const fq_real t = clampf_(thrust, FQ_C(0.0), p->thrust_max);
  if (t != thrust) {
    st |= FQC_ST_CLAMPED_INPUT;
  }
  if (t < p->thrust_ground) {
    fqc_reset_integrators(s);
    st |= FQC_ST_INT_RESET;
  }
  fq_quat_mul(s->chart_q, q, s->q_ref);
  hemisphere(s->q_ref);
  s->thrust = t;
  s->have_ref = 1;
  zero_rates(s);
  s->n_hist = 0;
  s->t_since_pos = p->att_phase;
  s->limited = 0;
  s->status_pos = st;
  return st;
}

/* ------------------------------------------------------------------------------------------------------------ */
/* attitude step                                                                                                 */

static void zero_out(fqc_output_t *out, fq_real thrust, uint32_t st)
{
  out->thrust = thrust;
  out->torque[0] = FQ_C(0.0);
  out->torque[1] = FQ_C(0.0);
  out->torque[2] = FQ_C(0.0);
  out->status = st;
}

uint32_t fqc_attitude_step(fqc_state_t *s, const fqc_measurement_t *m, fqc_output_t *out)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  uint32_t st = 0;
  if (!fqc_params_valid(p)) {
    s->status_att = FQC_ST_BAD_PARAMS;
    zero_out(out, FQ_C(0.0), s->status_att);
    return s->status_att;
  }
  const fq_real thrust = s->have_ref ? clampf_(s->thrust, FQ_C(0.0), p->thrust_max) : FQ_C(0.0);
  if (!quat_normalise(m->q, w->qa) || !fin_n(m->omega, 3)) {
    s->status_att = FQC_ST_BAD_INPUT;
    zero_out(out, thrust, s->status_att | s->status_pos);
    return s->status_att;
  }
  if (!s->have_ref) {
    s->status_att = FQC_ST_NO_REFERENCE;
    zero_out(out, FQ_C(0.0), s->status_att | s->status_pos);
    return s->status_att;
  }
  if (clamp_vec(m->omega, w->omega, p->omega_max, 3)) {
    st |= FQC_ST_CLAMPED_INPUT;
  }
  /* chart frame, and the hemisphere q0 >= 0 of (1), (6) */
  fq_quat_mul(s->chart_q, w->qa, w->qc);
  hemisphere(w->qc);
  const fq_real *qv = &w->qc[1];

  /* the reference at this instant: extrapolated from the last position step (second order), or held */
  const fq_real t = p->extrapolate ? clampf_(s->t_since_pos, FQ_C(0.0), FQ_C(2.0) * p->dt_pos) : FQ_C(0.0);
  for (int i = 0; i < 3; i++) {
    w->qv_r[i] = s->q_ref[i + 1] + t * s->qv_ref_dot[i] + FQ_C(0.5) * t * t * s->qv_ref_ddot[i];
    w->qv_r_dot[i] = s->qv_ref_dot[i] + t * s->qv_ref_ddot[i];
  }
  if (!(dot3(w->qv_r, w->qv_r) < FQC_QV_EXTRAP_MAX) || !fin_n(w->qv_r_dot, 3)) {
    for (int i = 0; i < 3; i++) {
      w->qv_r[i] = s->q_ref[i + 1];
      w->qv_r_dot[i] = s->qv_ref_dot[i];
    }
  }
  s->t_since_pos += p->dt_att;

  /* (26)-(27) */
  const int fc = fq_ctc_torque(qv, w->omega, w->qv_r, w->qv_r_dot, s->qv_ref_ddot, s->int_q, p->kp_q, p->kd_q,
                               p->ki_q, p->J, w->tau);
  s->flags_ctc = (int16_t)fc;
  if (fc != 0) {
    st |= FQC_ST_DOMAIN;
  }
  /* torque limit; the attitude integrator of (27) with anti-windup and the ground reset */
  const int ground = (thrust < p->thrust_ground) ? 1 : 0;
  if (ground) {
    for (int i = 0; i < 3; i++) {
      s->int_q[i] = FQ_C(0.0);
    }
    st |= FQC_ST_INT_RESET;
  }
  for (int i = 0; i < 3; i++) {
    const fq_real lim = p->torque_max[i];
    fq_real v = fin(w->tau[i]) ? w->tau[i] : FQ_C(0.0);
    int sat = 0;
    if (v > lim || v < -lim) {
      v = clampf_(v, -lim, lim);
      sat = 1;
      st |= FQC_ST_TORQUE_SAT;
    }
    const fq_real err = w->qv_r[i] - qv[i];
    s->qv_err[i] = err;
    if (!sat && !ground && fc == 0) {
      const fq_real nv = s->int_q[i] + err * p->dt_att;
      s->int_q[i] = clampf_(nv, -p->int_q_max[i], p->int_q_max[i]);
    }
    out->torque[i] = v;
    s->torque[i] = v;
  }
  out->thrust = thrust;
  s->status_att = st;
  out->status = st | s->status_pos;
  return st;
}
