/* fq_controller.c - the flatquat controller core. See fq_controller.h for the API and the list of additions.
 *
 * The laws, restated once (paper numbering; diagonal gains; err = reference - actual):
 *   position (20):   xi_ddot* = xi_r_ddot + K_p,xi eps + K_d,xi eps_dot + K_i,xi int(eps) dt,   eps = xi_r - xi
 *   flat map (16)-(17): (xi_ddot*, q3_r) -> q_r = [q0_r, q1_r, q2_r, q3_r], T = m |xi_ddot* + g e_z|
 *   attitude (27):   tau' = qv_r_ddot + K_p,q eps_q + K_d,q (qv_r_dot - qv_dot) + K_i,q int(eps_q) dt,
 *                    eps_q = qv_r - qv, qv_dot = Q(qv)^-1 omega (5)
 *   torque (26):     tau = J Q(qv) tau' + J D_q[Q qv_dot] qv_dot + (Q qv_dot) x (J Q qv_dot)
 *                    (crazyflie profile: the integral term in the body frame and a lead on the feedback, 11.)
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
 *               eps_dddot = -(K_p eps_dot + K_d eps_ddot + K_i eps); then the rate outputs of fq_flat_map_full.
 *               Default.
 *     REFERENCE acc_dot = jerk_r, acc_ddot = snap_r, then the rate outputs of fq_flat_map_full.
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
 *     Invalid parameters (fqc_params_valid, checked once by fqc_init / fqc_set_params): FQC_ST_BAD_PARAMS from
 *     every step, zero thrust and torque, state untouched.
 *  8. Between position steps the attitude step extrapolates q_r to second order with its rates (crazyflie
 *     profile; the paper profile holds it, as the paper runs both laws at one rate).
 *  9. Cost (the steps run at 100 and 500 Hz on a Cortex-M4F): the parameters are validated once and the
 *     constants the steps need are derived then (fqc_derived_t: tan(tilt_max), thrust_max / m, 1/limit^2 of the
 *     clamps, ...). Each step first runs one test that proves all its inputs finite and inside their clamps: the
 *     sum of (value / limit)^2 over the clamped inputs plus 0 * each unclamped one is <= 0.99 (NaN and Inf fail
 *     every comparison). Only when it fails (a bad value, or values close to their limits) does the exact
 *     per-element check and clamp run, with the result it always gives (tests/test_core.py flies both paths side
 *     by side). Likewise the guard and the torque and integrator limits first test whether they act, and the
 *     chart test compares twist quaternions (no angle). q_r and its rates come from one call, fq_flat_map_full.
 *     No libm call on the flying path: the half-angle sin/cos of the heading is a polynomial (sincos_half),
 *     other angles use fqc_sincos, and atan2 (re-centring, manual mode, the adapter's heading hold) fqc_atan2.
 * 10. Acceleration feedback, beyond the paper (dob_bw > 0; crazyflie profile). The laws above assume the model (9):
 *     a disturbance acceleration d (the drag (30) the paper's controller does not model, a push, a mass or thrust
 *     error, the motors' lag) is left to the integral term of (20), which rejects it only slowly, and the
 *     analytic rates of 4., built on the model (23) eps_ddot = -(K_p eps + K_d eps_dot + K_i int eps), are then
 *     wrong by K_d d. The position step therefore estimates d from the measured acceleration (the Crazyflie's
 *     state->acc, world frame, gravity removed), as the incremental (INDI-type) controllers do:
 *         raw = xi_ddot_meas - ((T/m) R(q_meas) e_z - g e_z)         (9) with T the thrust commanded last
 *         d  <- d + alpha (raw - d),  alpha = dob_bw dt / (1 + dob_bw dt)   (first-order filter, backward Euler)
 *     (with the drag feed-forward on, raw also subtracts the drag it compensates: d is the rest), each component
 *     clamped to +-dob_max; d is reset with the integrators and not updated before the first reference, "on the
 *     ground", or while the caller says the motors are limited (motors_limited: the app, when the firmware's cap
 *     will act; the shortfall is not a disturbance, and cancelling it winds the estimate up).
 *     What it trusts (issue 11 item 2): raw carries the accelerometer's noise, and at 0.3 m/s^2 after the
 *     firmware's 30 Hz filter the whole estimate doubled the hover error (1.0 -> 4.1 mm, 0.74 -> 1.5 deg) while it
 *     helped the figure-eight only by 1.4 mm. So the command subtracts only the part of d that stands out of its
 *     own noise, measured in flight: v, the variance of the innovation raw - d (backward Euler, time constant
 *     dob_var_tau, bounded by dob_var0; a running mean over the first samples after a reset), gives d's noise
 *     sigma_d = sqrt(alpha / (2 - alpha) v) (a first-order filter's output variance for white input). The slow
 *     part s of d (d low-passed at dob_washout; a running mean over the first samples, so that an offset present
 *     from the start is slow at once; not moved while the guard holds the command) is left to the integral term
 *     of (20), which has the position to tell a bias from a real disturbance; the fast part is used beyond
 *     dob_k sigma_d:
 *         s <- s + gamma (d - s),  h = d - s
 *         d_used = h - clamp(h, -dob_k sigma_d, dob_k sigma_d)        (soft threshold of the fast part)
 *         d_dot  = (d_used - d_used_before) / dt                     (the rate of what is subtracted)
 *     The command becomes xi_ddot* = (20) - d_used and the analytic rates subtract d_dot (its own derivative is
 *     taken as zero). With no disturbance the fast part stays within its noise and the law is the paper's; a
 *     fast disturbance (a push, a fault, drag on the figure-eight) is used less dob_k sigma_d. An accelerometer
 *     bias or a constant disturbance ends up in s and is not subtracted (with the threshold on d itself a
 *     0.5 m/s^2 bias sat above it and let all the noise through: 3.7 instead of 1.0 mm in hover; using s whole, or
 *     handing it to the integrator's state, let its low-frequency noise through: up to 2.5x the hover error at
 *     2 m/s^2). The cost: a constant disturbance is the integrator's (a mass error from the start settles as with
 *     the estimate off). The threshold rises with the noise, so the estimate switches itself off on a noisy
 *     accelerometer (sim/studies.py dob_noise_sweep: on / off over noise 0.1-2 m/s^2 and bias 0-0.5 m/s^2;
 *     tests/test_dob_noise.py: never worse than off). Using the measured eps_ddot = xi_r_ddot - xi_ddot_meas in
 *     the analytic rates instead of the model (23) was tried: it feeds the attitude loop's own lag back through
 *     the feed-forward and left a 3 Hz mode with almost no damping at 50 ms of motor lag. A non-finite
 *     acceleration or a non-unit quaternion is a bad input while dob_bw > 0.
 * 11. Attitude layer for steady torques, beyond the paper (crazyflie profile; the paper profile keeps (26)-(27) as
 *     they are: int_q_frame = FQC_INT_Q_CHART, lead_tau = 0). A centre of gravity off the rotors' centre
 *     (c x T e_z) and unequal motors are constant torques in the body frame. (27) integrates eps_q = qv_r - qv in
 *     the chart frame's qv coordinates and (26) applies K_i,q int through J Q(qv): at hover Q = 2 I and that is a
 *     torque bias, but as the vehicle tilts Q(qv) turns it (by ~|qv|, 0.26 at 30 deg), so the integrator has to
 *     move with every tilt to hold a body-fixed torque (on the figure-eight with a 5 mm CG offset and a weak motor
 *     that left ~7 deg of yaw error). With int_q_frame = FQC_INT_Q_BODY the integrator integrates the body-frame
 *     error Q(qv) eps_q / 2 (= eps_q at hover; half_q) and its torque 2 J K_i,q int is added to (26) as a body
 *     torque instead of through Q(qv) (fq_ctc_torque is called with a zero integral); it is not rotated on a
 *     re-centring (1.). Its clamp int_q_max is sized in flatquat/design.py so that 2 J K_i,q int_q_max covers the
 *     worst steady torque expected (5 mm of CG offset plus one motor 15 % weak) with margin; the integral gain
 *     removes such a torque in about a second.
 *     The motors lag the commanded torque (first order, 20 ms nominal, 50 ms the worst the design takes): with
 *     the lag the PD part of (27) is stable only for K_p,q < K_d,q / tau_m, and an attitude loop stiff enough for
 *     those torques has no margin left at 50 ms. With lead_tau > 0 the torque of (26) is split into its reference
 *     part J Q(qv) (qv_r'' + K_p,q qv_r + K_d,q qv_r_dot) and the rest (the feedback on the measured qv and omega,
 *     the D_q and gyroscopic terms, the integral), and the rest goes through the lead (lead_tau s + 1) /
 *     (FQC_LEAD_ALPHA lead_tau s + 1), which cancels a motor lag of lead_tau and leaves one of 0.3 lead_tau. The
 *     reference part is not led: it carries the position loop's noise (the disturbance estimate's rate, 10.),
 *     which the lead's high-frequency gain 1/0.3 would amplify. The lead's low pass runs by backward Euler at
 *     dt_att (lead_y, body frame), is not updated while fq_ctc_torque flags its domain, and is reset with the
 *     state (fqc_reset), not with the integrators (that would kick the torque). A rate-based disturbance-torque
 *     estimate (the angular analogue of 10., from the gyro and the commanded torque) was modelled in design.py
 *     and not built: for a constant torque it costs the 50 ms margins more than the integrator does.
 */
#include "fq_controller.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#if defined(__GNUC__)
#define FQC_NOINLINE __attribute__((noinline))
#define FQC_INLINE __attribute__((always_inline)) inline
#define FQC_NO_MEMCPY __attribute__((optimize("no-tree-loop-distribute-patterns"))) /* no libc memcpy call */
#else
#define FQC_NOINLINE
#define FQC_INLINE inline
#define FQC_NO_MEMCPY
#endif

#define FQC_PI FQ_C(3.14159265358979323846)
#define FQC_HALF_PI FQ_C(1.57079632679489661923)
#define FQC_TWO_PI FQ_C(6.28318530717958647692)
#define FQC_QUAT_NORM_TOL FQ_C(0.1)   /* accepted | |q|^2 - 1 | of a measured or commanded quaternion */
#define FQC_QV_EXTRAP_MAX FQ_C(0.9999) /* |qv_r|^2 above which the extrapolation is not used */
#define FQC_Q3_MARGIN FQ_C(1e-4)       /* FQC_Q3_DIRECT: q0_r^2 kept >= this */
#define FQC_YAW_MAX FQ_C(1e6)          /* [rad] reference yaw clamp before wrapping */
#define FQC_FAST_MAX FQ_C(0.99)        /* bound of the one-test input check (sum of (value / limit)^2) */
#define FQC_LEAD_ALPHA FQ_C(0.3)       /* item 11: the lead's pole at lead_tau * this (high-frequency gain 1/0.3) */
#define FQC_LEAD_TAU_MAX FQ_C(1.0)     /* [s] largest lead_tau accepted */
#ifdef FQ_DOUBLE
#define FQC_REAL_MAX 1.7976931348623157e308
#else
#define FQC_REAL_MAX 3.40282347e38f
#endif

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

/* 1 when the n consecutive fq_real members of a struct, from base, are all finite (read through memcpy: no pointer
 * past a member array). x * 0 is +-0 for every finite x and NaN for NaN and Inf, so the sum is exact. */
static int fin_block(const void *base, int n)
{
  const unsigned char *b = (const unsigned char *)base;
  fq_real z = FQ_C(0.0);
  for (int i = 0; i < n; i++) {
    fq_real x;
    memcpy(&x, b + (size_t)i * sizeof(fq_real), sizeof(x));
    z += x * FQ_C(0.0);
  }
  return (z == FQ_C(0.0)) ? 1 : 0;
}

/* Clamp a finite value to +-lim (lim >= 0) in place; 1 when it changed. */
static int clamp1(fq_real *v, fq_real lim)
{
  const fq_real x = *v;
  if (FQ_FABS(x) <= lim) {
    return 0;
  }
  *v = (x > FQ_C(0.0)) ? lim : -lim;
  return 1;
}

static fq_real clampf_(fq_real x, fq_real lo, fq_real hi)
{
  return x < lo ? lo : (x > hi ? hi : x);
}

static FQC_INLINE fq_real sq3(const fq_real *v) { return v[0] * v[0] + v[1] * v[1] + v[2] * v[2]; }

/* Angle wrapped into [-pi, pi] when it is not already there; 0 for a non-finite angle (no libm call). */
FQC_NOINLINE static fq_real wrap_pi_slow(fq_real a)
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

static FQC_INLINE fq_real wrap_pi(fq_real a)
{
  return (FQ_FABS(a) <= FQC_PI) ? a : wrap_pi_slow(a); /* false for NaN */
}

/* sin and cos of an angle wrapped into [-pi, pi]: quadrant reduction, then polynomials on [-pi/4, pi/4]. Float:
 * the minimax coefficients of Cephes' sinf/cosf (S. L. Moshier), ~1 ulp; double: Taylor to degree 15/16, below
 * 1e-15. Used instead of libm's sinf/cosf, whose large-argument reduction (__kernel_rem_pio2f) alone needs ~420
 * bytes of stack and 1.7 KB of flash and is never needed here. */
void fqc_sincos(fq_real x, fq_real *s_out, fq_real *c_out)
{
  x = wrap_pi(x);
  const fq_real t = x * FQ_C(0.63661977236758134308); /* 2/pi */
  const int k = (int)(t < FQ_C(0.0) ? t - FQ_C(0.5) : t + FQ_C(0.5));
  const fq_real kf = (fq_real)k;
  /* r = x - k pi/2, pi/2 split in parts that k (|k| <= 2) multiplies exactly */
#ifdef FQ_DOUBLE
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
#else
  const fq_real r = ((x - kf * 1.5703125f) - kf * 4.837512969970703125e-4f) - kf * 7.54978995489188216e-8f;
  const fq_real r2 = r * r;
  const fq_real sp = r + r * r2 * (-1.6666654611e-1f + r2 * (8.3321608736e-3f + r2 * -1.9515295891e-4f));
  const fq_real cp = 1.0f - 0.5f * r2 +
                     r2 * r2 * (4.166664568298827e-2f + r2 * (-1.388731625493765e-3f + r2 * 2.443315711809948e-5f));
#endif
  const int q = k & 3;
  *s_out = (q == 0) ? sp : (q == 1) ? cp : (q == 2) ? -sp : -cp;
  *c_out = (q == 0) ? cp : (q == 1) ? -sp : (q == 2) ? -cp : sp;
}

/* sin and cos of x in [-pi/2, pi/2] (a half angle), without reduction. Float: near-minimax polynomials of
 * degree 9 and 10 on that interval (fitted for this file), |error| < 2e-7; double: fqc_sincos. */
static FQC_INLINE void sincos_half(fq_real x, fq_real *s_out, fq_real *c_out)
{
#ifdef FQ_DOUBLE
  fqc_sincos(x, s_out, c_out);
#else
  const fq_real z = x * x;
  *s_out = x * (0.99999997659f + z * (-0.16666647634f + z * (8.3328998199e-3f + z * (-1.9800897553e-4f +
                                                                                       z * 2.5904880787e-6f))));
  *c_out = 0.99999999978f +
           z * (-0.49999999358f + z * (4.1666636258e-2f + z * (-1.3888361396e-3f + z * (2.4760161157e-5f +
                                                                                       z * -2.6051491731e-7f))));
#endif
}

/* atan2(y, x) in [-pi, pi], 0 for (0, 0) or a NaN. Float: octant reduction, then the minimax polynomial of
 * Cephes' atanf (S. L. Moshier) on |t| <= tan(pi/8), ~2e-7 rad; double (host builds only): libm. */
static fq_real fqc_atan2(fq_real y, fq_real x)
{
#ifdef FQ_DOUBLE
  return (x == 0.0 && y == 0.0) || !(x == x && y == y) ? 0.0 : FQ_ATAN2(y, x);
#else
  const fq_real ax = FQ_FABS(x);
  const fq_real ay = FQ_FABS(y);
  const fq_real mx = ax > ay ? ax : ay;
  const fq_real mn = ax > ay ? ay : ax;
  if (!(mx > 0.0f) || !(mx <= FQC_REAL_MAX)) {
    return 0.0f; /* (0, 0), NaN or Inf */
  }
  fq_real a = mn / mx; /* [0, 1] */
  fq_real base = 0.0f;
  if (a > 0.41421356237309505f) { /* tan(pi/8) */
    a = (a - 1.0f) / (a + 1.0f);
    base = 0.78539816339744831f;
  }
  const fq_real z = a * a;
  fq_real r = base + a + a * z * (-3.33329491539e-1f + z * (1.99777106478e-1f + z * (-1.38776856032e-1f +
                                                                                      z * 8.05374449538e-2f)));
  if (ay > ax) {
    r = FQC_HALF_PI - r;
  }
  if (x < 0.0f) {
    r = FQC_PI - r;
  }
  return (y < 0.0f) ? -r : r;
#endif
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

/* A quaternion with | |q|^2 - 1 | <= tol (which a NaN or Inf fails), normalised into out; 0 otherwise (out
 * untouched). */
static int quat_normalise(const fq_real *q, fq_real *out)
{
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

static int quat_ok(const fq_real *q)
{
  const fq_real n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  return (FQ_FABS(n2 - FQ_C(1.0)) <= FQC_QUAT_NORM_TOL) ? 1 : 0;
}

static void hemisphere(fq_real *q)
{
  if (q[0] < FQ_C(0.0)) {
    for (int i = 0; i < 4; i++) {
      q[i] = -q[i];
    }
  }
}

/* out = qz (x) q for qz = [c, 0, 0, s] (a rotation about z), (3) with two zero components; then q0 >= 0. */
static void zrot_mul(fq_real c, fq_real s, const fq_real *q, fq_real *out)
{
  const fq_real q0 = q[0];
  const fq_real q1 = q[1];
  const fq_real q2 = q[2];
  const fq_real q3 = q[3];
  out[0] = c * q0 - s * q3;
  out[1] = c * q1 - s * q2;
  out[2] = c * q2 + s * q1;
  out[3] = c * q3 + s * q0;
  hemisphere(out);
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
  p->dob_bw = FQ_C(0.0); /* the paper's laws only: no acceleration feedback */
  p->dob_max = FQ_C(0.0);
  p->dob_k = FQ_C(0.0);
  p->dob_var0 = FQ_C(9.0);   /* (m/s^2)^2 (3 m/s^2 RMS) */
  p->dob_var_tau = FQ_C(1.0); /* s */
  p->dob_washout = FQ_C(0.0); /* rad/s */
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
  /* Gains: flatquat/design.py (pole placement on the linearised cascade, margins taken at the
   * motor input with a first-order motor lag). Position (x, y, z): s^3 + Kd s^2 + Kp s + Ki =
   * (s^2 + 2 0.5 6 s + 6^2)(s + 1). Attitude (item 11): the same PID form with (30 rad/s, 1, 4 rad/s) for roll and
   * pitch, (10 rad/s, 1, 3 rad/s) for yaw, the integrator in the body frame, the lead on the feedback (motor lag
   * 20 ms). Horizontal: modulus margin 0.76 (phase margin 54 deg, delay margin 15 ms) and smallest damping ratio
   * 0.48 at 20 ms of lag; 0.46 (26 deg, 12 ms) and 0.31 at 50 ms (the acceleration feedback closes no horizontal
   * loop). Vertical, with it: 0.70 (48 deg, 35 ms), damping 0.52 at 20 ms; 0.42 (25 deg, 23 ms), 0.31 at 50 ms.
   * Yaw alone: 0.90 (65 deg, 49 ms) at 20 ms, 0.65 (40 deg, 38 ms) at 50 ms. */
  fill3(p->kp_xi, FQ_C(42.0), FQ_C(42.0), FQ_C(42.0));     /* 1/s^2 */
  fill3(p->kd_xi, FQ_C(7.0), FQ_C(7.0), FQ_C(7.0));        /* 1/s */
  fill3(p->ki_xi, FQ_C(36.0), FQ_C(36.0), FQ_C(36.0));     /* 1/s^3 */
  fill3(p->kp_q, FQ_C(1140.0), FQ_C(1140.0), FQ_C(160.0)); /* 1/s^2 */
  fill3(p->kd_q, FQ_C(64.0), FQ_C(64.0), FQ_C(23.0));      /* 1/s */
  fill3(p->ki_q, FQ_C(3600.0), FQ_C(3600.0), FQ_C(300.0)); /* 1/s^3 */
  /* Attitude integrator (item 11): body frame, its torque 2 J K_i,q int_q_max clamped to 3.0 / 3.0 / 0.4 mN m,
   * 1.3 times the worst steady torque at hover (5 mm CG offset, one motor 15 % weak, +-5 % motor spread: 2.29 /
   * 2.29 / 0.19 mN m) and 77 / 77 / 48 % of the torque limits below. */
  fill3(p->int_q_max, FQ_C(0.0251432512), FQ_C(0.0250166080), FQ_C(0.0227829470)); /* s */
  p->int_q_frame = FQC_INT_Q_BODY;
  p->lead_tau = FQ_C(0.02); /* s: the motors' first-order lag the attitude feedback's lead compensates */
  /* Drag feed-forward off: no drag coefficient has been identified for the Crazyflie. The paper's model (30)
   * with C_D = 0.8, rho = 1.225 kg/m^3, A = 0.01425 m^2 on this mass gives rho C_D A / (2 m) = 0.2407 1/m (what
   * the simulation's plant uses; sim --drag-feedforward sets it). */
  p->k_drag = FQ_C(0.0); /* 1/m */
  /* Acceleration feedback (10. above, gain_design.py): a 20 rad/s (50 ms time constant) estimate of the
   * disturbance acceleration, at most 0.5 g per axis. */
  p->dob_bw = FQ_C(20.0);  /* rad/s */
  p->dob_max = FQ_C(4.905); /* m/s^2 */
  p->dob_k = FQ_C(4.0);     /* -: acts beyond 4 standard deviations of its noise (10.; design.py DOB_K) */
  p->dob_var0 = FQ_C(9.0);   /* (m/s^2)^2: 3 m/s^2 RMS, above the noisiest accelerometer considered (2 m/s^2) */
  p->dob_var_tau = FQ_C(1.0); /* s */
  p->dob_washout = FQ_C(0.3); /* rad/s: the slow part is left to the integral term (design.py DOB_WASHOUT) */
  /* Per-axis torque limits: 0.03 N of a motor's thrust per axis, roll/pitch arm 0.046 / sqrt(2) m, yaw 0.0069929 m
   * thrust-to-torque. */
  /* Limits from the vehicle (issue 11 item 3, design.py THRUST_LIMIT, TILT_MAX): each motor keeps 17.6 mN of its
   * 120 for the worst steady torque at hover (5 mm CG offset, a motor 15 % weak, +-5 % spread), the position loop
   * commands at most the rest, 4 (0.12 - 0.0176) N; the tilt limit is where that thrust just holds the weight,
   * acos(m g / thrust_max) = 46.0 deg. The guard keeps the altitude first within them. */
  p->thrust_max = FQ_C(0.40949299053761967); /* N */
  p->acc_z_min = FQ_C(2.0);            /* m/s^2 (0.058 N, above the motors' minimum) */
  p->tilt_max = FQ_C(0.8027419105581401); /* rad (46.0 deg) */
  fill3(p->torque_max, FQ_C(0.0039), FQ_C(0.0039), FQ_C(0.00084)); /* N m */
  /* Position integrator: its correction Ki int is clamped to 0.5 g (a 50 % mass or thrust error), and it
   * integrates the error clamped to 5 cm (at most Ki 5 cm = 1.8 m/s^2 per second: no windup from a large error;
   * a 20 % mass error is absorbed in ~2.5 s). */
  fill3(p->int_xi_max, FQ_C(0.13625), FQ_C(0.13625), FQ_C(0.13625)); /* m s: 0.5 g / Ki */
  p->int_xi_band = FQ_C(0.05);                            /* m */
  p->pos_err_max = FQ_C(0.15);         /* m: a far setpoint is approached at ~Kp 0.15 m / Kd = 0.9 m/s and
                                        * overshot by 0.30 of it (design.py POS_ERR_MAX: a raw step <= 50 mm) */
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

/* The fq_real fields of fqc_params_t, mass .. att_phase, are checked in one loop: each must be finite and >= 0,
 * and those of FQC_POSITIVE > 0. */
#define FQC_N_REAL ((int)(offsetof(fqc_params_t, att_phase) / sizeof(fq_real)) + 1)
#define FQC_BITS(f, n) (((UINT64_C(1) << (n)) - 1u) << (offsetof(fqc_params_t, f) / sizeof(fq_real)))
#define FQC_POSITIVE                                                                                            \
  (FQC_BITS(mass, 1) | FQC_BITS(g, 1) | FQC_BITS(J, 3) | FQC_BITS(thrust_max, 1) | FQC_BITS(acc_z_min, 1) |    \
   FQC_BITS(tilt_max, 1) | FQC_BITS(torque_max, 3) | FQC_BITS(pos_err_max, 1) | FQC_BITS(vel_err_max, 1) |     \
   FQC_BITS(omega_max, 1) | FQC_BITS(chart_band, 1) | FQC_BITS(dt_pos, 1) | FQC_BITS(dt_att, 1) |          \
   FQC_BITS(dob_var_tau, 1))
_Static_assert(FQC_N_REAL == 57 && offsetof(fqc_params_t, rate_source) == 57 * sizeof(fq_real),
               "fqc_params_t: 57 fq_real fields, then the uint8_t options");

int fqc_params_valid(const fqc_params_t *p)
{
  const unsigned char *base = (const unsigned char *)p;
  uint64_t positive = FQC_POSITIVE;
  for (int i = 0; i < FQC_N_REAL; i++) {
    fq_real x;
    memcpy(&x, base + (size_t)i * sizeof(fq_real), sizeof(x));
    if (!fin(x) || !(x >= FQ_C(0.0)) || ((positive & 1u) && !(x > FQ_C(0.0)))) {
      return 0;
    }
    positive >>= 1;
  }
  if (!(p->tilt_max <= FQ_C(1.5)) || !(p->chart_band <= FQC_HALF_PI)) return 0;
  if (p->rate_source > FQC_RATES_NUMERICAL || p->q3_source > FQC_Q3_DIRECT) return 0;
  if (p->int_q_frame > FQC_INT_Q_BODY || !(p->lead_tau <= FQC_LEAD_TAU_MAX)) return 0;
  if (!(p->dob_bw <= FQ_C(1e4)) || !(p->dob_washout <= FQ_C(1e4))) return 0; /* rad/s: keeps dob_bw dt_pos finite */
  /* features this build does not have (fq_controller.h, compile-time options) */
#ifndef FQC_OPT_DRAG
  if (p->k_drag > FQ_C(0.0)) return 0;
#endif
#ifndef FQC_OPT_NUMERICAL
  if (p->rate_source == FQC_RATES_NUMERICAL) return 0;
#endif
#ifndef FQC_OPT_Q3_DIRECT
  if (p->q3_source == FQC_Q3_DIRECT) return 0;
#endif
#ifndef FQC_OPT_CHART_INT
  if (p->int_q_frame != FQC_INT_Q_BODY) return 0;
#endif
  /* the guard needs room between its vertical bounds */
  return (p->acc_z_min * p->mass < p->thrust_max) ? 1 : 0;
}

/* 1 / lim^2 for the one-test input check; a limit whose 1 / lim^2 is not finite (0 or tiny) turns the test off. */
static fq_real inv_sq(fq_real lim, fq_real *fast_max)
{
  const fq_real q = lim * lim;
  const fq_real k = FQ_C(1.0) / q;
  if (!(q > FQ_C(0.0)) || !fin(k)) {
    *fast_max = FQ_C(-1.0);
    return FQ_C(0.0);
  }
  return k;
}

_Static_assert(sizeof(fqc_params_t) % 4u == 0u, "fqc_params_t: whole words");
_Static_assert(offsetof(fqc_params_t, yaw_acc_max) - offsetof(fqc_params_t, pos_err_max) == 7 * sizeof(fq_real) &&
                   FQC_K_YA == 7,
               "the eight clamp limits are consecutive, in the order of k_lim");

FQC_NO_MEMCPY static void copy_params(fqc_params_t *dst, const fqc_params_t *src)
{
  const unsigned char *a = (const unsigned char *)src;
  unsigned char *b = (unsigned char *)dst;
  for (size_t i = 0; i < sizeof(fqc_params_t); i += 4u) {
    uint32_t word;
    memcpy(&word, a + i, 4u);
    memcpy(b + i, &word, 4u);
  }
}

uint32_t fqc_set_params(fqc_state_t *s, const fqc_params_t *p)
{
  if (p != &s->p) { /* p may be the state's own parameters, changed in place */
    copy_params(&s->p, p);
  }
  p = &s->p;
  fqc_derived_t *d = &s->d;
  if (p->rate_source != d->rate_source) {
    s->n_hist = 0; /* the differences restart with a new rate source */
  }
  d->rate_source = p->rate_source;
  d->params_ok = (uint8_t)fqc_params_valid(p);
  if (!d->params_ok) {
    return FQC_ST_BAD_PARAMS;
  }
  d->a_max = p->thrust_max / p->mass;
  fq_real st;
  fq_real ct;
  fqc_sincos(p->tilt_max, &st, &ct); /* tilt_max in (0, 1.5]: ct > 0 */
  d->tan_tilt = st / ct;
  d->fast_max = FQC_FAST_MAX;
  {
    const unsigned char *lim = (const unsigned char *)p + offsetof(fqc_params_t, pos_err_max);
    for (int i = 0; i < 8; i++) { /* k_lim[FQC_K_E] = 1/pos_err_max^2, ..., k_lim[FQC_K_YA] = 1/yaw_acc_max^2 */
      fq_real x;
      memcpy(&x, lim + (size_t)i * sizeof(fq_real), sizeof(x));
      d->k_lim[i] = inv_sq(x, &d->fast_max);
    }
  }
  fq_step_constants(p, &d->k);
  const fq_real om2 = p->omega_max * p->omega_max;
  d->omega_max_sq = fin(om2) ? om2 : FQC_REAL_MAX; /* Inf must fail the test w^2 <= omega_max^2 */
  if (s->thrust > p->thrust_max) {
    s->thrust = p->thrust_max; /* the held thrust stays inside the (new) limit */
  }
  for (int i = 0; i < 3; i++) { /* so does the disturbance estimate */
    if (!(FQ_FABS(s->est.dist[i]) <= p->dob_max)) {
      s->est.dist[i] = (s->est.dist[i] > FQ_C(0.0)) ? p->dob_max : -p->dob_max;
    }
    if (!(FQ_FABS(s->est.dist_slow[i]) <= p->dob_max)) {
      s->est.dist_slow[i] = (s->est.dist_slow[i] > FQ_C(0.0)) ? p->dob_max : -p->dob_max;
    }
    if (!(FQ_FABS(s->est.dist_used[i]) <= FQ_C(2.0) * p->dob_max)) { /* slow part + fast part */
      s->est.dist_used[i] = s->est.dist[i];
    }
    if (!(s->est.dist_var[i] <= p->dob_var0)) {
      s->est.dist_var[i] = p->dob_var0;
    }
  }
  return 0;
}

/* ------------------------------------------------------------------------------------------------------------ */
/* lifecycle                                                                                                     */

void fqc_reset_integrators(fqc_state_t *s)
{
  for (int i = 0; i < 3; i++) {
    s->int_xi[i] = FQ_C(0.0);
    s->int_q[i] = FQ_C(0.0);
    s->est.dist[i] = FQ_C(0.0);
    s->est.dist_used[i] = FQ_C(0.0);
    s->est.dist_slow[i] = FQ_C(0.0);
    s->est.dist_var[i] = s->p.dob_var0; /* nothing measured yet: trusted only beyond a large noise */
  }
  s->est.dist_n = FQ_C(0.0);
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
  /* everything after the parameters and their derived constants (no copy of them on the stack) */
  memset((char *)s + offsetof(fqc_state_t, int_xi), 0, sizeof(*s) - offsetof(fqc_state_t, int_xi));
  set_chart(s, FQ_C(0.0));
  s->q_ref[0] = FQ_C(1.0);
  s->mode = 0;
  fqc_reset_integrators(s); /* and the disturbance estimate's noise: dob_var0 */
}

void fqc_init(fqc_state_t *s, const fqc_params_t *p)
{
  (void)fqc_set_params(s, p);
  fqc_reset(s);
}

/* ------------------------------------------------------------------------------------------------------------ */
/* chart                                                                                                         */

fq_real fqc_twist_yaw(const fq_real q[4])
{
  /* q = swing (x) twist with twist = [cos(psi/2), 0, 0, sin(psi/2)]: psi = 2 atan2(q3, q0) */
  return wrap_pi(FQ_C(2.0) * fqc_atan2(q[3], q[0]));
}

static void zero_rates(fqc_state_t *s)
{
  for (int i = 0; i < 3; i++) {
    s->qv_ref_dot[i] = FQ_C(0.0);
    s->qv_ref_ddot[i] = FQ_C(0.0);
  }
}

/* Move the chart to yaw_new; re-express what is stored in chart coordinates. */
static void recentre(fqc_state_t *s, fq_real yaw_new)
{
  const fq_real d = wrap_pi(yaw_new - s->chart_yaw);
  fq_real sn;
  fq_real c;
  fqc_sincos(FQ_C(0.5) * d, &sn, &c); /* qz(-d) = [c, 0, 0, -sn]: old chart -> new chart */
  zrot_mul(c, -sn, s->q_ref, s->q_ref);
  for (int k = 0; k < 2; k++) {
    zrot_mul(c, -sn, s->q_hist[k], s->q_hist[k]);
  }
  /* linearisation of the change of eps_q: c eps - s e_z x eps (the q0 part is second order); the body-frame
   * integrator (item 11) does not depend on the chart */
  if (s->p.int_q_frame != FQC_INT_Q_BODY) {
    const fq_real ix = s->int_q[0];
    const fq_real iy = s->int_q[1];
    s->int_q[0] = c * ix + sn * iy;
    s->int_q[1] = c * iy - sn * ix;
    s->int_q[2] = c * s->int_q[2];
  }
  zero_rates(s); /* the rates are recomputed by the caller for the new chart */
  set_chart(s, wrap_pi(s->chart_yaw + d));
}

/* Chart target: the reference heading, or halfway to the measured heading when they are > 90 deg apart (q_meas:
 * a quaternion that passed quat_ok, its twist does not depend on its norm). */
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
  zrot_mul(s->chart_q[0], -s->chart_q[3], s->q_ref, q_world); /* chart_q^-1 (x) q_ref */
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
  fq_real sh;
  fq_real ch;
  fqc_sincos(FQ_C(0.5) * wrap_pi(yaw), &sh, &ch);
  return FQ_SQRT(c2 > FQ_C(0.0) ? c2 : FQ_C(0.0)) * sh;
}

/* ------------------------------------------------------------------------------------------------------------ */
/* position step                                                                                                 */

/* Domain guard on the world-frame commanded acceleration (gravity not included), when the quick test in
 * position_law found it acting (or on a boundary). Returns 1 when it acted. */
FQC_NOINLINE static int guard(const fqc_state_t *s, fq_real *acc)
{
  const fqc_params_t *p = &s->p;
  const fq_real a_max = s->d.a_max;
  int lim = 0;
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
  fq_real h_lim = az * s->d.tan_tilt;                       /* tilt */
  const fq_real rest2 = s->d.a_max * s->d.a_max - az * az;            /* thrust magnitude, altitude first */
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

_Static_assert(offsetof(fqc_reference_t, q3_ddot) == 20 * sizeof(fq_real) &&
                   offsetof(fqc_measurement_t, vel) == 3 * sizeof(fq_real),
               "fqc_reference_t: 21 fq_real from pos; fqc_measurement_t: pos, vel consecutive");

/* The exact input check and clamps, when the one-test check of position_begin failed (a value not finite, or near or
 * beyond its limit): BAD_INPUT, or CLAMPED_INPUT / 0 with the clamped errors in s->pos_err, s->vel_err, the
 * clamped reference in s->w and (FQC_Q3_FROM_YAW) the clamped yaw rate and acceleration in w->q3_dot, q3_ddot. */
FQC_NOINLINE static uint32_t inputs_slow(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  if (!fin_block(ref, 21) || !fin_block(m, 6)) { /* every reference field, measured pos and vel */
    return FQC_ST_BAD_INPUT;
  }
  int clamped = 0;
  for (int i = 0; i < 3; i++) {
    s->pos_err[i] = ref->pos[i] - m->pos[i]; /* eps = xi_r - xi */
    s->vel_err[i] = ref->vel[i] - m->vel[i];
    w->a_r[i] = ref->acc[i];
    w->j_r[i] = ref->jerk[i];
    w->s_r[i] = ref->snap[i];
    w->v_r[i] = ref->vel[i];
    clamped |= clamp1(&s->pos_err[i], p->pos_err_max) | clamp1(&s->vel_err[i], p->vel_err_max) |
               clamp1(&w->a_r[i], p->acc_ref_max) | clamp1(&w->j_r[i], p->jerk_ref_max) |
               clamp1(&w->s_r[i], p->snap_ref_max) | clamp1(&w->v_r[i], p->vel_ref_max);
  }
  if (p->q3_source == FQC_Q3_FROM_YAW) {
    w->q3_dot = ref->yaw_rate;
    w->q3_ddot = ref->yaw_acc;
    clamped |= clamp1(&w->q3_dot, p->omega_max) | clamp1(&w->q3_ddot, p->yaw_acc_max);
  }
  return clamped ? FQC_ST_CLAMPED_INPUT : 0;
}

/* The exact clamp of the command's derivatives to jerk_ref_max, snap_ref_max: CLAMPED_INPUT or 0. */
FQC_NOINLINE static uint32_t clamp_rates(fqc_state_t *s)
{
  int c = 0;
  for (int i = 0; i < 3; i++) {
    c |= clamp1(&s->w.acc_dot[i], s->p.jerk_ref_max) | clamp1(&s->w.acc_ddot[i], s->p.snap_ref_max);
  }
  return c ? FQC_ST_CLAMPED_INPUT : 0u;
}

/* The references the law reads: the caller's, or the clamped copies inputs_slow made (s->ref_clamped). */
static FQC_INLINE void law_refs(const fqc_state_t *s, const fqc_reference_t *ref, const fq_real **r)
{
  const fqc_work_t *w = &s->w;
  r[0] = s->ref_clamped ? w->a_r : ref->acc;
  r[1] = s->ref_clamped ? w->j_r : ref->jerk;
  r[2] = s->ref_clamped ? w->s_r : ref->snap;
  r[3] = s->ref_clamped ? w->v_r : ref->vel;
}

/* The first part of the position step: the input check (errors into s->pos_err, s->vel_err; out-of-range
 * references clamped into s->w) and the mode rule. Returns the status bits (BAD_INPUT: nothing changed). */
FQC_NOINLINE static uint32_t position_begin(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  const fqc_derived_t *d = &s->d;
  fqc_work_t *w = &s->w;
  uint32_t st = 0;
  {
    /* One test for every input: finite and inside its clamp (the generated sum of (value / limit)^2, with the
     * errors eps = xi_r - xi, eps_dot into s->pos_err, s->vel_err). NaN and Inf fail it; so does a value within
     * 1 % of its limit (then the exact check decides and writes the errors again). */
    fq_real chk;
    fq_position_check(ref, m, d->k_lim, w->e, w->ed, &chk);
    chk += (ref->yaw + ref->q3) * FQ_C(0.0); /* NaN for a NaN or Inf yaw or q3 (not clamped, but read) */
    if (chk <= d->fast_max) {
      for (int i = 0; i < 3; i++) { /* (a bad input leaves the last step's errors) */
        s->pos_err[i] = w->e[i];
        s->vel_err[i] = w->ed[i];
      }
      w->q3_dot = ref->yaw_rate; /* psi_dot, psi_ddot for the flat step */
      w->q3_ddot = ref->yaw_acc;
      s->ref_clamped = 0;
    } else {
      st = inputs_slow(s, ref, m);
      if (st & FQC_ST_BAD_INPUT) {
        return st;
      }
      s->ref_clamped = 1;
    }
  }
  const int dob = (p->dob_bw > FQ_C(0.0)) ? 1 : 0;
  if (dob) { /* 10. reads the acceleration and the attitude: both must be valid (x * 0 is NaN for NaN, Inf) */
    const fq_real *q = m->q;
    const fq_real *a = m->acc;
    const fq_real n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (!(FQ_FABS(n2 - FQ_C(1.0)) <= FQC_QUAT_NORM_TOL) ||
        !((a[0] * FQ_C(0.0) + a[1] * FQ_C(0.0) + a[2] * FQ_C(0.0)) == FQ_C(0.0))) {
      return st | FQC_ST_BAD_INPUT;
    }
  }
  if (ref->mode != s->mode) {
    fqc_reset_integrators(s);
    s->mode = ref->mode;
    st |= FQC_ST_INT_RESET;
  }
  return st;
}

/* 10.: one step of the disturbance estimate (generated fq_estimate_step; m validated by position_begin). */
static void estimate(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  const fqc_derived_t *d = &s->d;
  const int dob = (p->dob_bw > FQ_C(0.0)) ? 1 : 0;
#ifndef FQC_OPT_DRAG
  (void)ref; /* the drag feed-forward's reference velocity */
#endif
  /* 10.: the estimate steps only with a thrust commanded, off the ground, and while the motors give the command
   * (the shortfall at a motor's limit is not a disturbance: cancelling it would wind the estimate up); else it
   * holds, and the command subtracts what it has */
  if (dob && s->have_ref && s->thrust >= p->thrust_ground && !s->motors_limited) {
    static const fq_real zero3[3] = {FQ_C(0.0), FQ_C(0.0), FQ_C(0.0)};
    const fq_real *drag = zero3;
#ifdef FQC_OPT_DRAG
    fq_real dr[3];
    if (p->k_drag > FQ_C(0.0)) { /* the drag the feed-forward compensates (5.): the estimate is the rest */
      const fq_real *r[4];
      law_refs(s, ref, r);
      fq_drag_accel(r[3], p->k_drag, dr);
      drag = dr;
    }
#endif
    const fq_real slow_hold = s->limited ? FQ_C(1.0) : FQ_C(0.0); /* the guard held the last command (10.) */
    fq_estimate_step(p, &d->k, m, drag, s->thrust, slow_hold, &s->est, &s->est);
  } else {
    s->est.dist_rate[0] = s->est.dist_rate[1] = s->est.dist_rate[2] = FQ_C(0.0);
  }
}

/* The second part: one step of the disturbance estimate, then the generated law step ((20) minus the estimate's
 * used part, with the drag feed-forward, the derivatives of the command, the integrator's candidate), then what is
 * not arithmetic: the ground rule, the domain guard and whether the integrator takes its step. Returns status bits (BAD_INPUT with
 * DOMAIN: the command was not finite). */
FQC_NOINLINE static uint32_t position_law(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  const fqc_derived_t *d = &s->d;
  fqc_work_t *w = &s->w;
  uint32_t st = 0;
  estimate(s, ref, m);
  const fq_real *r[4];
  law_refs(s, ref, r);
  fq_real *acc = s->acc_cmd;
#ifdef FQC_OPT_DRAG
  if (p->k_drag > FQ_C(0.0)) {
    const fq_real analytic = (p->rate_source == FQC_RATES_ANALYTIC) ? FQ_C(1.0) : FQ_C(0.0);
    fq_position_law_step_drag(p, s->pos_err, s->vel_err, r[0], r[1], r[2], s->int_xi, &s->est, analytic, r[3], acc,
                              w->acc_dot, w->acc_ddot, w->int_new);
  } else
#endif
  {
    fq_position_law_step(p, s->pos_err, s->vel_err, r[0], r[1], r[2], s->int_xi, &s->est, acc, w->acc_dot,
                         w->acc_ddot, w->int_new);
    if (p->rate_source != FQC_RATES_ANALYTIC) { /* FQC_RATES_REFERENCE (NUMERICAL does not read them) */
      for (int i = 0; i < 3; i++) {
        w->acc_dot[i] = r[1][i];
        w->acc_ddot[i] = r[2][i];
      }
    }
  }
  const fq_real sa = acc[0] + acc[1] + acc[2];
  if (!(sa - sa == FQ_C(0.0)) && !fin_n(acc, 3)) { /* only with extreme finite gains */
    for (int i = 0; i < 3; i++) {
      acc[i] = FQ_C(0.0);
    }
    return FQC_ST_BAD_INPUT | FQC_ST_DOMAIN;
  }

  /* "on the ground": the law asks for (almost) no upward thrust, m (zdd* + g) < thrust_ground */
  const fq_real az = acc[2] + p->g;
  const int ground = (p->mass * az < p->thrust_ground) ? 1 : 0;
  /* domain guard: quick test (vertical bounds, tilt, thrust magnitude), the exact one when it may act */
  const fq_real h2 = acc[0] * acc[0] + acc[1] * acc[1];
  const fq_real az2 = az * az;
  int lim = 0;
  const fq_real tt = d->tan_tilt;
  const fq_real am = d->a_max;
  if (!(az >= p->acc_z_min && az <= am && h2 <= az2 * (tt * tt) && h2 + az2 <= am * am)) {
    lim = guard(s, acc);
  }
  s->limited = (uint8_t)lim;
  if (lim) {
    st |= FQC_ST_ACC_LIMITED;
  }
  /* the integrator of (20) takes its step unless the guard acts (anti-windup) or the vehicle is on the ground (the
   * per-axis rules, error at its clamp, band and clamp, are in the generated candidate) */
  if (ground) {
    fqc_reset_integrators(s);
    st |= FQC_ST_INT_RESET;
  } else if (!lim) {
    for (int i = 0; i < 3; i++) {
      s->int_xi[i] = w->int_new[i];
    }
  }
  return st;
}

#ifdef FQC_OPT_Q3_DIRECT
/* The paper's flat output q3 given directly (FQC_Q3_DIRECT; the chart stays at yaw 0, so the chart frame is the
 * world frame), kept feasible: q3^2 <= (1 + a_z/|a|)/2 - margin, (A.4)-(A.5). Into s->w: ac, ac_dot, ac_ddot and
 * q3 with its rates. */
FQC_NOINLINE static uint32_t q3_direct(fqc_state_t *s, const fqc_reference_t *ref)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  for (int i = 0; i < 3; i++) {
    w->ac[i] = s->acc_cmd[i];
    w->ac_dot[i] = w->acc_dot[i];
    w->ac_ddot[i] = w->acc_ddot[i];
  }
  const fq_real az = w->ac[2] + p->g;
  const fq_real n = FQ_SQRT(w->ac[0] * w->ac[0] + w->ac[1] * w->ac[1] + az * az);
  const fq_real c2 = FQ_C(0.5) * (FQ_C(1.0) + az / n) - FQC_Q3_MARGIN;
  const fq_real q3max = FQ_SQRT(c2 > FQ_C(0.0) ? c2 : FQ_C(0.0));
  w->q3 = clampf_(ref->q3, -q3max, q3max);
  w->q3_dot = clampf_(ref->q3_dot, -p->omega_max, p->omega_max);
  w->q3_ddot = clampf_(ref->q3_ddot, -p->yaw_acc_max, p->yaw_acc_max);
  if (w->q3 != ref->q3 || w->q3_dot != ref->q3_dot || w->q3_ddot != ref->q3_ddot) {
    return FQC_ST_CLAMPED_INPUT;
  }
  return 0;
}
#endif

/* Chart update (the rare re-centring), then the generated flat step: rotation into the chart, q3_r from the yaw
 * with its rates, (16)-(17) with their rates, into s->w (q, thrust) and s->qv_ref_dot, s->qv_ref_ddot. Returns
 * status bits; the flags of the flat step in *ff. */
FQC_NOINLINE static uint32_t stage_chart_flat(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m,
                                              int *ff)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  uint32_t st = 0;
#ifdef FQC_OPT_Q3_DIRECT
  if (p->q3_source == FQC_Q3_DIRECT) {
    if (s->chart_yaw != FQ_C(0.0)) {
      recentre(s, FQ_C(0.0));
      st |= FQC_ST_RECENTRED;
    }
    st |= q3_direct(s, ref);
    *ff = fq_flat_map_full(w->ac, w->ac_dot, w->ac_ddot, w->q3, w->q3_dot, w->q3_ddot, p->mass, p->g, w->q,
                           &w->thrust, s->qv_ref_dot, s->qv_ref_ddot);
    return st;
  }
#endif
  fq_real sh;
  fq_real ch;
  const fq_real yaw_ref = wrap_pi(ref->yaw);
  fq_real psi = wrap_pi(yaw_ref - s->chart_yaw); /* chart-relative heading */
  sincos_half(FQ_C(0.5) * psi, &sh, &ch);
  /* Does the chart move? When |psi| > chart_band, or when the measured heading is more than 90 deg from the
   * reference: |cos(half their difference)| < cos(45 deg), from the twists [q0, q3] (chart frame) of the
   * measured attitude and [ch, sh] of the reference, without an angle. An invalid quaternion (norm test of
   * quat_ok) is ignored. */
  const fq_real *q = m->q;
  fq_real q0 = q[0];
  const fq_real q3 = q[3];
  const fq_real tw2 = q0 * q0 + q3 * q3;
  const fq_real n2 = tw2 + q[1] * q[1] + q[2] * q[2];
  const int qm_ok = (FQ_FABS(n2 - FQ_C(1.0)) <= FQC_QUAT_NORM_TOL) ? 1 : 0;
  if (!(tw2 > FQ_C(0.0))) {
    q0 = FQ_C(1.0); /* no twist (atan2(0, 0) = 0) */
  }
  const fq_real c0 = s->chart_q[0] * q0 - s->chart_q[3] * q3;
  const fq_real c3 = s->chart_q[0] * q3 + s->chart_q[3] * q0;
  const fq_real x = c0 * ch + c3 * sh;
  const int away = (qm_ok && x * x < FQ_C(0.5) * (c0 * c0 + c3 * c3)) ? 1 : 0;
  if (away || FQ_FABS(psi) > p->chart_band) {
    const uint32_t rc = chart_update(s, yaw_ref, qm_ok ? q : 0);
    if (rc) {
      st |= rc;
      psi = wrap_pi(yaw_ref - s->chart_yaw);
      fqc_sincos(FQ_C(0.5) * psi, &sh, &ch); /* (out of line: a rare path) */
    }
  }
  /* psi_dot, psi_ddot: the (clamped) yaw rate and acceleration from position_begin */
  *ff = fq_position_flat_step(s->acc_cmd, w->acc_dot, w->acc_ddot, s->chart_q[0], s->chart_q[3], sh, ch, w->q3_dot,
                              w->q3_ddot, p->mass, p->g, w->q, &w->thrust, s->qv_ref_dot, s->qv_ref_ddot);
  w->sh = sh;
  w->ch = ch;
  return st;
}

/* Bad input or an unusable command: keep q_ref and thrust, no feed-forward, restart the differences. */
static uint32_t hold_reference(fqc_state_t *s, uint32_t st)
{
  zero_rates(s);
  s->n_hist = 0;
  s->t_since_pos = s->p.att_phase;
  s->status_pos = st;
  return st;
}

#ifdef FQC_OPT_NUMERICAL
/* qv_r_dot, qv_r_ddot by backward differences over dt_pos (the paper's method, Section 4.2). */
FQC_NOINLINE static uint32_t numerical_rates(fqc_state_t *s)
{
  const fq_real inv = FQ_C(1.0) / s->p.dt_pos;
  for (int i = 0; i < 3; i++) {
    const fq_real q = s->q_ref[i + 1];
    const fq_real h0 = s->q_hist[0][i + 1];
    const fq_real h1 = s->q_hist[1][i + 1];
    s->qv_ref_dot[i] = (s->n_hist >= 1) ? (q - h0) * inv : FQ_C(0.0);
    s->qv_ref_ddot[i] = (s->n_hist >= 2) ? (q - FQ_C(2.0) * h0 + h1) * inv * inv : FQ_C(0.0);
  }
  for (int i = 0; i < 4; i++) {
    s->q_hist[1][i] = s->q_hist[0][i];
    s->q_hist[0][i] = s->q_ref[i];
  }
  if (s->n_hist < 2) {
    s->n_hist++;
  }
  if (!fin_n(s->qv_ref_dot, 3) || !fin_n(s->qv_ref_ddot, 3)) {
    zero_rates(s);
    return FQC_ST_DOMAIN;
  }
  return 0;
}
#endif

/* The flat step flagged: its fallback zeroed q_r, T and the rates. Are q_r and T themselves usable? The same
 * step without rates gives the flags of the flat map (16)-(17) alone. Returns BAD_INPUT when they are not (the
 * caller keeps the last reference), else DOMAIN when the rates were what failed (no feed-forward), or 0. */
FQC_NOINLINE static uint32_t flat_map_alone(fqc_state_t *s)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  static const fq_real zero3[3] = {FQ_C(0.0), FQ_C(0.0), FQ_C(0.0)};
  int ff;
#ifdef FQC_OPT_Q3_DIRECT
  if (p->q3_source == FQC_Q3_DIRECT) {
    ff = fq_flat_map_full(w->ac, zero3, zero3, w->q3, FQ_C(0.0), FQ_C(0.0), p->mass, p->g, w->q, &w->thrust,
                          s->qv_ref_dot, s->qv_ref_ddot);
  } else
#endif
  {
    ff = fq_position_flat_step(s->acc_cmd, zero3, zero3, s->chart_q[0], s->chart_q[3], w->sh, w->ch, FQ_C(0.0),
                               FQ_C(0.0), p->mass, p->g, w->q, &w->thrust, s->qv_ref_dot, s->qv_ref_ddot);
  }
  s->flags_flat = (int8_t)ff;
  if (ff != 0) {
    return FQC_ST_BAD_INPUT;
  }
  zero_rates(s);
  return (p->rate_source != FQC_RATES_NUMERICAL && !s->limited) ? FQC_ST_DOMAIN : 0u;
}

/* The last part: the rate clamp, the chart and the generated flat step, then q_r, T and the rates into the
 * state. */
FQC_NOINLINE static uint32_t position_end(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m,
                                          uint32_t st)
{
  const fqc_params_t *p = &s->p;
  const fqc_derived_t *d = &s->d;
  fqc_work_t *w = &s->w;
  /* the command's derivatives inside their clamps (the one test, then the exact clamp) */
  if (!(d->k_lim[FQC_K_J] * sq3(w->acc_dot) + d->k_lim[FQC_K_S] * sq3(w->acc_ddot) <= d->fast_max)) {
    st |= clamp_rates(s);
  }
  /* (16)-(17) and their time derivatives: q_r, T, qv_r_dot, qv_r_ddot in one generated step */
  int ff = 0;
  st |= stage_chart_flat(s, ref, m, &ff);
  s->flags_rates = (int8_t)ff;
  s->flags_flat = (int8_t)ff;
  if (ff != 0) {
    const uint32_t fs = flat_map_alone(s);
    if (fs & FQC_ST_BAD_INPUT) {
      return hold_reference(s, st | FQC_ST_DOMAIN); /* unreachable after the guard */
    }
    st |= fs;
  }
  for (int i = 0; i < 4; i++) {
    s->q_ref[i] = w->q[i];
  }
  s->thrust = clampf_(w->thrust, FQ_C(0.0), p->thrust_max);
  s->have_ref = 1;
#ifdef FQC_OPT_NUMERICAL
  if (p->rate_source == FQC_RATES_NUMERICAL) {
    st |= numerical_rates(s);
  } else
#endif
  if (s->limited) {
    zero_rates(s); /* the guard acts: the command is not the reference's, no feed-forward */
  }
  s->t_since_pos = p->att_phase;
  s->status_pos = st;
  return st;
}

uint32_t fqc_position_step(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  s->pos_phase = 0;
  if (!s->d.params_ok) {
    s->status_pos = FQC_ST_BAD_PARAMS;
    return s->status_pos;
  }
  uint32_t st = position_begin(s, ref, m);
  if (!(st & FQC_ST_BAD_INPUT)) {
    st |= position_law(s, ref, m);
  }
  if (st & FQC_ST_BAD_INPUT) {
    return hold_reference(s, st);
  }
  return position_end(s, ref, m, st);
}

/* The same step in three calls on three ticks (12.: the app's schedule), the same ref and m passed to each. */
uint32_t fqc_position_begin(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  s->pos_phase = 0;
  if (!s->d.params_ok) {
    s->status_pos = FQC_ST_BAD_PARAMS;
    return s->status_pos;
  }
  const uint32_t st = position_begin(s, ref, m);
  if (st & FQC_ST_BAD_INPUT) {
    return hold_reference(s, st);
  }
  s->pos_phase = 1;
  s->status_pos = st; /* the parts' bits so far (the attitude steps in between report them) */
  return st;
}

uint32_t fqc_position_law(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  if (s->pos_phase != 1) {
    return s->status_pos; /* nothing due (no begin, or it failed) */
  }
  const uint32_t st = s->status_pos | position_law(s, ref, m);
  if (st & FQC_ST_BAD_INPUT) {
    s->pos_phase = 0;
    return hold_reference(s, st);
  }
  s->pos_phase = 2;
  s->status_pos = st;
  return st;
}

uint32_t fqc_position_end(fqc_state_t *s, const fqc_reference_t *ref, const fqc_measurement_t *m)
{
  if (s->pos_phase != 2) {
    return s->status_pos;
  }
  s->pos_phase = 0;
  return position_end(s, ref, m, s->status_pos);
}

/* ------------------------------------------------------------------------------------------------------------ */
/* manual attitude reference                                                                                     */

#define FQC_MODE_MANUAL 255u

#ifdef FQC_OPT_MANUAL
uint32_t fqc_set_attitude_reference(fqc_state_t *s, const fq_real q_world[4], fq_real thrust,
                                    const fqc_measurement_t *m)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  fq_real *q = w->q;
  uint32_t st = 0;
  if (!s->d.params_ok) {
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
  fq_real sw[4];
  fq_quat_mul(q, tw_inv, sw);
  hemisphere(sw);
  const fq_real sin_half = FQ_SQRT(sw[1] * sw[1] + sw[2] * sw[2] + sw[3] * sw[3]);
  fq_real s_hm;
  fq_real c_hm;
  fqc_sincos(FQ_C(0.5) * p->tilt_max, &s_hm, &c_hm); /* sin, cos of half the tilt limit */
  if (sin_half > s_hm) {
    const fq_real k = s_hm / sin_half;
    sw[0] = c_hm;
    sw[1] *= k;
    sw[2] *= k;
    sw[3] *= k;
    fq_quat_mul(sw, tw, q);
    st |= FQC_ST_ACC_LIMITED;
  }
  st |= chart_update(s, psi, quat_ok(m->q) ? m->q : 0);

  const fq_real t = clampf_(thrust, FQ_C(0.0), p->thrust_max);
  if (t != thrust) {
    st |= FQC_ST_CLAMPED_INPUT;
  }
  if (t < p->thrust_ground) {
    fqc_reset_integrators(s);
    st |= FQC_ST_INT_RESET;
  }
  zrot_mul(s->chart_q[0], s->chart_q[3], q, s->q_ref); /* chart_q (x) q */
  s->thrust = t;
  s->have_ref = 1;
  zero_rates(s);
  s->n_hist = 0;
  s->t_since_pos = p->att_phase;
  s->limited = 0;
  s->status_pos = st;
  return st;
}
#endif /* FQC_OPT_MANUAL */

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

/* The exact check of the measurement when the quick one failed: BAD_INPUT, or CLAMPED_INPUT / 0 with the body
 * rate clamped into s->w.omega. */
FQC_NOINLINE static uint32_t attitude_inputs_slow(fqc_state_t *s, const fqc_measurement_t *m)
{
  if (!quat_ok(m->q) || !fin_n(m->omega, 3)) {
    return FQC_ST_BAD_INPUT;
  }
  int c = 0;
  for (int i = 0; i < 3; i++) {
    s->w.omega[i] = m->omega[i];
    c |= clamp1(&s->w.omega[i], s->p.omega_max);
  }
  return c ? FQC_ST_CLAMPED_INPUT : 0;
}

uint32_t fqc_attitude_step(fqc_state_t *s, const fqc_measurement_t *m, fqc_output_t *out)
{
  const fqc_params_t *p = &s->p;
  fqc_work_t *w = &s->w;
  if (!s->d.params_ok) {
    s->status_att = FQC_ST_BAD_PARAMS;
    zero_out(out, FQ_C(0.0), s->status_att);
    return s->status_att;
  }
  const fq_real thrust = s->thrust; /* in [0, thrust_max], 0 before the first reference */
  const fq_real *q = m->q;
  const fq_real n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  const fq_real *omega = m->omega;
  uint32_t st = 0;
  /* quick test: a unit quaternion and |omega| <= omega_max (NaN and Inf fail both) */
  if (!(FQ_FABS(n2 - FQ_C(1.0)) <= FQC_QUAT_NORM_TOL) || !(sq3(omega) <= s->d.omega_max_sq)) {
    st = attitude_inputs_slow(s, m);
    if (st & FQC_ST_BAD_INPUT) {
      s->status_att = FQC_ST_BAD_INPUT;
      zero_out(out, thrust, s->status_att | s->status_pos);
      return s->status_att;
    }
    omega = w->omega;
  }
  if (!s->have_ref) {
    s->status_att = FQC_ST_NO_REFERENCE;
    zero_out(out, FQ_C(0.0), s->status_att | s->status_pos);
    return s->status_att;
  }
  /* the reference at this instant is extrapolated over at most t_max since the last position step (8.) */
  const fq_real t_max = p->extrapolate ? FQ_C(2.0) * p->dt_pos : FQ_C(0.0); /* [s] */
  const fq_real t_since = s->t_since_pos;
  s->t_since_pos += p->dt_att;
  /* "on the ground" (motors idle): the integrator of (27) is reset (after the step, which moved it) */
  const int ground = (thrust < p->thrust_ground) ? 1 : 0;
  int fc;
#ifdef FQC_OPT_CHART_INT
  if (p->int_q_frame != FQC_INT_Q_BODY) {
    /* (27) as printed: its integral term is part of (26) (through J Q(qv)), evaluated before the reset */
    const fq_real lead_on = (p->lead_tau > FQ_C(0.0)) ? FQ_C(1.0) : FQ_C(0.0);
    fc = fq_attitude_step_chart(p, &s->d.k, q, n2, omega, s->chart_q[0], s->chart_q[3], s->q_ref, s->qv_ref_dot,
                                s->qv_ref_ddot, t_since, t_max, s->int_q, s->lead_y, lead_on, &w->att);
  } else
#endif
  {
    if (ground) { /* item 11: the body-frame term is a torque of its own, after the reset */
      s->int_q[0] = s->int_q[1] = s->int_q[2] = FQ_C(0.0);
    }
    fc = fq_attitude_step_body(p, &s->d.k, q, n2, omega, s->chart_q[0], s->chart_q[3], s->q_ref, s->qv_ref_dot,
                               s->qv_ref_ddot, t_since, t_max, s->int_q, s->lead_y, &w->att);
  }
  const fq_attitude_out_t *a = &w->att;
  for (int i = 0; i < 3; i++) {
    s->int_q[i] = a->int_q[i];
    s->lead_y[i] = a->lead_y[i];
    out->torque[i] = a->torque[i];
  }
  if (ground) {
    s->int_q[0] = s->int_q[1] = s->int_q[2] = FQ_C(0.0);
  }
  s->flags_ctc = (int8_t)fc;
  if (fc != 0) {
    st |= FQC_ST_DOMAIN; /* the step's fallback: zero torque, integrator and lead unchanged */
  }
  if (ground) {
    st |= FQC_ST_INT_RESET;
  }
  if (a->sat > FQ_C(0.0)) {
    st |= FQC_ST_TORQUE_SAT;
  }
  out->thrust = thrust;
  s->status_att = st;
  out->status = st | s->status_pos;
  return st;
}
