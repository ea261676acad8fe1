/* fq_controller.c - the flatquat controller core: its design notes (below, each named), the parameter profiles,
 * their validation and the lifecycle. See fq_controller.h for the API; fq_core_internal.h lists the other files.
 *
 * The laws, restated once (paper numbering; diagonal gains; err = reference - actual):
 *   position (20):   xi_ddot* = xi_r_ddot + K_p,xi eps + K_d,xi eps_dot + K_i,xi int(eps) dt,   eps = xi_r - xi
 *   flat map (16)-(17): (xi_ddot*, q3_r) -> q_r = [q0_r, q1_r, q2_r, q3_r], T = m |xi_ddot* + g e_z|
 *   attitude (27):   tau' = qv_r_ddot + K_p,q eps_q + K_d,q (qv_r_dot - qv_dot) + K_i,q int(eps_q) dt,
 *                    eps_q = qv_r - qv, qv_dot = Q(qv)^-1 omega (5)
 *   torque (26):     tau = J Q(qv) tau' + J D_q[Q qv_dot] qv_dot + (Q qv_dot) x (J Q qv_dot)
 *                    (crazyflie profile: the integral term in the body frame and a lead on the feedback, note
 *                    'Attitude layer')
 * Every one of these, and all the arithmetic of the additions below, is generated code (generated_c/, from
 * symbolic/steps.py): per position step fq_position_check (the errors and the one-test input check), fq_estimate_step
 * ('Disturbance estimate'), fq_position_law_step ((20), 'Reference rates', 'Drag feed-forward', 'Integrators': the
 * integrator's candidate), fq_position_flat_step ('Chart frame', 'Yaw to q3', (16)-(17) and their rates as one
 * program of jets); per attitude step fq_attitude_step_body ('Chart frame', 'Reference extrapolation', (26)-(27),
 * 'Attitude layer', the torque limit and the integrator of (27)); the constants they use once per parameter set
 * (fq_step_constants). Each step takes small structs (fq_steps.h: its inputs, its state, its outputs) and returns
 * its next state in a struct of its own, which the core then copies into place; beside each call the law it
 * computes is restated with its equation numbers. The core's files hold what is not arithmetic: state, modes and
 * resets, validation and the rare paths (bad input, clamps of out-of-range values, the domain guard, re-centring,
 * manual mode, numerical rates). The additions, each a design note under its name (the other files cite the notes
 * by name):
 *
 *  1. Chart frame: the chart yaw, any heading. The coordinates qv with q0 = sqrt(1 - |qv|^2) (6) are singular at
 *     q0 = 0, i.e. at a level vehicle with yaw 180 deg, and the hemisphere rule q0 >= 0 makes qv jump there. The laws
 *     therefore run in a "chart" frame: the world frame rotated about z by chart_yaw. Positions, velocities and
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
 *  2. Yaw to q3: q3 is not the yaw. With the swing-twist decomposition q_r = swing(n) (x) twist(psi), where n is
 *     the unit thrust direction a/|a| (a = xi_ddot* + g e_z, chart frame), swing the shortest rotation from e_z to
 *     n and twist(psi) = [cos(psi/2), 0, 0, sin(psi/2)], the z component of the vector part is exactly
 *         q3_r = sqrt((1 + a_z/|a|) / 2) * sin(psi/2)          (fqc_yaw_to_q3)
 *     and then (16) returns exactly this quaternion, with q0_r = sqrt((1 + a_z/|a|)/2) cos(psi/2) > 0 for
 *     |psi| < 180 deg. psi is the chart-relative heading (reference yaw - chart_yaw). Because swing(n) commutes
 *     with the chart rotation, the world-frame reference attitude does not change when the chart is re-centred.
 *     It equals the ZYX Euler yaw (11) for a level vehicle and differs from it by a term of second order in the
 *     tilt otherwise.
 *  3. Domain guard: after (20), vertical specific thrust a_z in [acc_z_min, a_max], tilt of a from e_z at most
 *     tilt_max, |a| <= a_max by shrinking the horizontal part (altitude first), a_max = thrust_max / m_hat ('Mass
 *     estimate'). Altitude first, but not all of it: a_z is capped at sqrt(a_max^2 - min(h^2, (h_reserve a_max)^2))
 *     (h the horizontal command), so that the horizontal keeps up to h_reserve a_max of the thrust while the
 *     altitude needs the rest: a vehicle near its thrust limit climbing back would otherwise leave the horizontal
 *     nothing, and the tilt a steady torque leaves before the attitude integrator holds it (h_reserve's size,
 *     vehicles/profiles.py h_reserve) drifted it sideways (55 mm; 13 mm with the reserve). The altitude loses at most
 *     1 - sqrt(1 - h_reserve^2) of a_max (0.7 % at 0.12). The result is always inside
 *     the flat maps' domain (a_z > 0: no free fall, not downward, every |q3| < 1 feasible via 'Yaw to q3'). While the
 *     guard is active the feed-forward rates are zero (the command is no longer the reference's).
 *  4. Reference rates: the rates of q_r (the qv_r_dot, qv_r_ddot of (27)), three sources (FQC_RATES_*):
 *     ANALYTIC  acc_dot, acc_ddot of xi_ddot* differentiated through (20), the error's derivatives taken from the
 *               linearised model (23) xi_ddot = xi_ddot*, i.e. eps_ddot = -(K_p eps + K_d eps_dot + K_i int eps),
 *               eps_dddot = -(K_p eps_dot + K_d eps_ddot + K_i eps); then the rate outputs of fq_flat_map_full.
 *               Default.
 *     REFERENCE acc_dot = jerk_r, acc_ddot = snap_r, then the rate outputs of fq_flat_map_full.
 *     NUMERICAL backward differences of qv_r at the position period (Section 4.2; chatters, as the paper notes).
 *     The q3 rates follow from 'Yaw to q3' by the chain rule (with the same acc derivatives).
 *  5. Drag feed-forward: beyond the paper, the position law adds k |v_r| v_r (the negative of (30)/m evaluated at
 *     the reference velocity, fq_drag_accel), k = rho C_D A / (2 m); its derivatives enter the analytic rates.
 *  6. Integrators: forward Euler; no integration on a step where the output is limited (guard active for the
 *     position integrator, torque saturated on that axis for the attitude integrator; the vertical one also while
 *     the caller says the motors cannot give the command, motors_limited, and while 'Mass estimate' learns; the yaw
 *     one while the caller lowered the yaw torque to fit the motors, yaw_limited) and clamped to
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
 *  8. Reference extrapolation: between position steps the attitude step extrapolates q_r to second order with
 *     its rates (crazyflie profile; the paper profile holds it, as the paper runs both laws at one rate).
 *  9. Cost: the steps run at 100 and 500 Hz on a Cortex-M4F, so the parameters are validated once and the
 *     constants the steps need are derived then (fqc_derived_t: tan(tilt_max), thrust_max / m, 1/limit^2 of the
 *     clamps, ...). Each step first runs one test that proves all its inputs finite and inside their clamps
 *     (position_inputs_in_range, attitude_inputs_in_range): the sum of (value / limit)^2 over the clamped inputs
 *     is <= 0.99 (NaN and Inf fail every comparison) and the few unclamped ones are finite. Only when it fails (a
 *     bad value, or values close to their limits) does the exact per-element check and clamp run, with the result
 *     it always gives (tests/test_core.py flies both paths side by side). Likewise the guard and the torque and
 *     integrator limits first test whether they act, and the chart test compares twist quaternions (no angle).
 *     q_r and its rates come from one call, fq_position_flat_step. No libm call on the flying path: sin and cos
 *     are fqc_sincos's polynomials (Cephes'; the half angle of the heading, which is within 90 deg of the chart's
 *     except when the reference turns that far in one step, takes them without the reduction: sincos_small),
 *     atan2 (re-centring, manual mode, the adapter's heading hold) is fqc_i_atan2.
 * 10. Disturbance estimate: acceleration feedback, beyond the paper (dob_bw > 0; crazyflie profile). The laws above
 *     assume the model (9): a disturbance acceleration d (the drag (30) the paper's controller does not model, a
 *     push, a mass or thrust error, the motors' lag) is left to the integral term of (20), which rejects it only
 *     slowly, and the analytic rates ('Reference rates'), built on the model (23)
 *     eps_ddot = -(K_p eps + K_d eps_dot + K_i int eps), are then wrong by K_d d. The position step therefore
 *     estimates d from the measured acceleration (the Crazyflie's state->acc, world frame, gravity removed), as the
 *     incremental (INDI-type) controllers do:
 *         raw = xi_ddot_meas - ((T/m) R(q_meas) e_z - g e_z)         (9) with T the thrust commanded last
 *         d  <- d + alpha (raw - d),  alpha = dob_bw dt / (1 + dob_bw dt)   (first-order filter, backward Euler)
 *     (with the drag feed-forward on, raw also subtracts the drag it compensates: d is the rest), each component
 *     clamped to +-dob_max; d is reset with the integrators and not updated before the first reference, "on the
 *     ground", or while the caller says the motors are limited (motors_limited: the app, when the firmware's cap
 *     will act; the shortfall is not a disturbance, and cancelling it winds the estimate up).
 *     What it trusts: raw carries the accelerometer's noise, and at 0.3 m/s^2 after the firmware's 30 Hz filter the
 *     whole estimate doubled the hover error in position and attitude (0.74 -> 1.5 deg) while it helped the
 *     figure-eight only a little. So the command subtracts only the part of d that stands out of its own noise,
 *     measured in flight: v, the variance of the innovation raw - d (backward Euler, time constant dob_var_tau,
 *     bounded by dob_var0; a running mean over the first samples after a reset), gives d's noise
 *     sigma_d = sqrt(alpha / (2 - alpha) v) (a first-order filter's output variance for white input). The slow
 *     part s of d (d low-passed at dob_washout; a running mean over the first samples, so that an offset present
 *     from the start is slow at once; not moved while the guard holds the command) is left to the integral term of
 *     (20), which has the position to tell a bias from a real disturbance; the fast part is used beyond
 *     dob_k sigma_d:
 *         s <- s + gamma (d - s),  h = d - s
 *         d_used = h - clamp(h, -dob_k sigma_d, dob_k sigma_d)        (soft threshold of the fast part)
 *         d_dot  = (d_used - d_used_before) / dt                     (the rate of what is subtracted)
 *     The command becomes xi_ddot* = (20) - d_used and the analytic rates subtract d_dot (its own derivative is taken
 *     as zero). With no disturbance the fast part stays within its noise and the law is the paper's; a fast
 *     disturbance (a push, a fault, drag on the figure-eight) is used less dob_k sigma_d. An accelerometer bias or a
 *     constant disturbance ends up in s and is not subtracted (with the threshold on d itself a 0.5 m/s^2 bias sat
 *     above it and let all the noise through in hover; using s whole, or handing it to the integrator's state, let
 *     its low-frequency noise through: up to 2.5x the hover error at 2 m/s^2). The cost: a constant disturbance is
 *     the integrator's (a mass error from the start settles as with the estimate off). The threshold rises with the
 *     noise, so the estimate switches itself off on a noisy accelerometer (studies/results.py dob_noise_sweep: on /
 *     off over noise 0.1-2 m/s^2 and bias 0-0.5 m/s^2; tests/test_dob_noise.py: never worse than off). The analytic
 *     rates keep the model's eps_ddot (23): the measured eps_ddot = xi_r_ddot - xi_ddot_meas was tried there and
 *     dropped, as it feeds the attitude loop's own lag back through the feed-forward and left a 3 Hz mode with almost
 *     no damping at 50 ms of motor lag (the worst motor lag the design takes; vehicles/design.py). A non-finite
 *     acceleration or a non-unit quaternion is a bad input while dob_bw > 0.
 * 11. Attitude layer: for steady torques, beyond the paper (crazyflie profile; the paper profile keeps (26)-(27) as
 *     they are: int_q_frame = FQC_INT_Q_CHART, lead_tau = 0). A centre of gravity off the rotors' centre
 *     (c x T e_z) and unequal motors are constant torques in the body frame. (27) integrates eps_q = qv_r - qv in
 *     the chart frame's qv coordinates and (26) applies K_i,q int through J Q(qv): at hover Q = 2 I and that is a
 *     torque bias, but as the vehicle tilts Q(qv) turns it (by ~|qv|, 0.26 at 30 deg), so the integrator has to
 *     move with every tilt to hold a body-fixed torque (on the figure-eight with a 5 mm CG offset and a weak motor
 *     that left ~7 deg of yaw error). With int_q_frame = FQC_INT_Q_BODY the integrator integrates the body-frame
 *     error Q(qv) eps_q / 2 (= eps_q at hover; half_q) and its torque 2 J K_i,q int is added to (26) as a body
 *     torque instead of through Q(qv) (fq_ctc_torque is called with a zero integral); it is not rotated on a
 *     re-centring ('Chart frame'). Its clamp int_q_max is sized in vehicles/design.py so that 2 J K_i,q int_q_max
 *     covers the worst steady torque expected (5 mm of CG offset plus one motor 15 % weak) with margin; the integral
 *     gain removes such a torque in about a second.
 *     The motors lag the commanded torque (first order, 20 ms nominal, 50 ms the worst the design takes): with
 *     the lag the PD part of (27) is stable only for K_p,q < K_d,q / tau_m, and an attitude loop stiff enough for
 *     those torques has no margin left at 50 ms. With lead_tau > 0 the torque of (26) is split into its reference
 *     part J Q(qv) (qv_r'' + K_p,q qv_r + K_d,q qv_r_dot) and the rest (the feedback on the measured qv and omega,
 *     the D_q and gyroscopic terms, the integral), and the rest goes through the lead (lead_tau s + 1) /
 *     (FQC_LEAD_ALPHA lead_tau s + 1), which cancels a motor lag of lead_tau and leaves one of 0.3 lead_tau. The
 *     reference part is not led: it carries the position loop's noise (the disturbance estimate's rate), which the
 *     lead's high-frequency gain 1/0.3 would amplify. The lead's low pass runs by backward Euler at dt_att (lead_y,
 *     body frame), is not updated while fq_ctc_torque flags its domain, and is reset with the state (fqc_reset), not
 *     with the integrators (that would kick the torque). A rate-based disturbance-torque estimate (the angular
 *     analogue of 'Disturbance estimate', from the gyro and the commanded torque) was modelled in design.py and not
 *     built: for a constant torque it costs the 50 ms margins more than the integrator does.
 * 12. Schedule: fqc_position_step is three parts that can run on three ticks: fqc_position_begin (the input check and
 *     the mode rule), fqc_position_law (the estimate's step, (20), the guard, the integrator) and fqc_position_end
 *     (the rate clamp, the chart, q_r, T and their rates); called in that order with the same reference and
 *     measurement they compute exactly what fqc_position_step computes (tests/test_core_equivalence.py). The
 *     Crazyflie app runs them on the odd ticks 1, 3 and 5 of each position period, between its attitude steps, so
 *     that no tick carries a whole position step; q_r then takes effect 4 ms after the inputs it was computed from,
 *     and the attitude steps extrapolate it from the end part ('Reference extrapolation'; att_phase = 1 ms: from the
 *     time of its inputs, 5 ms, was measured worse, fq_oot_controller.c). What one part hands to the next is kept in
 *     s->w (fq_controller.h: the work area lists what lives how long).
 * 13. Mass estimate: beyond the paper (mass_tau > 0; crazyflie profile). (17) gives T = m |xi_ddot* + g e_z| with the
 *     model's m; a payload (a deck, a bigger battery) or a thrust loss makes the vehicle's m_true differ, and the
 *     error k = m / m_true - 1 of the thrust is a vertical disturbance g (k - 1) that the integral term of (20) takes
 *     only at its slow pole (~1 rad/s), and that 'Disturbance estimate' by design hands it too (its slow part): a
 *     +-35 % mass settled within 5 mm only after 3.4-3.6 s. The position step therefore estimates the thrust scale
 *     k = m / m_hat from the vertical channel of (9), zdd + g = k (T/m) (R(q) e_z)_z, and flies T = m_hat |a|:
 *         phi = (T/m) (R(q) e_z)_z,   raw = clamp(((vz - vz_prev) / dt + g) / phi, 0.5, 2)
 *         k  <- clamp(k + gain (raw - k), 0.5, 2),   gain = 1 / (n + 1 + n_0) for the first MASS_LEARN_N samples
 *               (a running mean from the seed m / (m + payload), weighted as n_0 samples), then dt / (dt + mass_tau)
 *     with T the thrust commanded last, stepping only when 'Disturbance estimate' does (a thrust commanded, off the
 *     ground, the motors not limited), phi > acc_z_min, and the last attitude step at no torque limit (in a violent
 *     transient, a tilted and spinning start, the motors' lag lets the velocity follow the thrust only late: two such
 *     samples made the estimate 24 % heavier and the firmware's cap then acted 0.26 s instead of 0.14 s). Its uses: the thrust of (17) times 1/k, the guard's
 *     a_max = k thrust_max / m, and the disturbance estimate's explained acceleration (T k / m) R(q) e_z.
 *     The vertical acceleration comes from the measured velocity's differences, not from the accelerometer
 *     (state->acc): an accelerometer bias b is indistinguishable from a mass error (k off by b / g), and the
 *     estimate turned it into a real thrust error that the integrator then had to hold (0.5 m/s^2 of bias: the
 *     hover 11 % and the figure-eight 11 % worse than without the estimate; 2 m/s^2 of noise: the hover 45 %
 *     worse); the velocity's differences have no bias, and in a running mean they telescope, so its error falls
 *     as 1/n (the velocity's noise over the whole window) instead of 1/sqrt(n).
 *     Not fighting the other two: the disturbance estimate moves what k took over, (T/m) dk R(q) e_z, out of its
 *     estimate and its slow part alike (its used part d - s is unchanged by it), and the vertical integrator of
 *     (20) holds while the running mean lasts (learning), so that it does not take the same error at the same time
 *     and then unwind it at its slow pole. After learning the gain is small (mass_tau, vehicles/design.py): the
 *     integrator keeps what is left (an offset of the estimate, a slow change), the estimate follows slow changes
 *     (a sagging battery). k and n are seeded by fqc_reset and by a new payload (the app's PARAM payload), not by
 *     the integrators' reset (a mode change in flight keeps what was learnt).
 */
#include "fq_core_internal.h"

/* ------------------------------------------------------------------------------------------------------------ */
/* parameters                                                                                                    */

void fqc_params_paper(fqc_params_t *p)
{
  /* Section 4.1 and Table 1, limits that never act on its trajectory, both laws at 1 kHz (vehicles/paper.py,
   * generated_c/fq_vehicles.c), flown as Section 4.2 does: */
  *p = fq_profile_paper;
  p->rate_source = FQC_RATES_NUMERICAL; /* the paper differentiates q_r numerically */
  p->q3_source = FQC_Q3_DIRECT;         /* q3_r given (0 in Section 4.2) */
  p->extrapolate = 0;                   /* q_r held between position steps */
  p->int_q_frame = FQC_INT_Q_CHART;     /* (27)'s integrator, as printed */
}

void fqc_params_vehicle(fqc_params_t *p, const fqc_params_t *vehicle)
{
  /* The model, gains, limits and rates of a vehicle of vehicles/ (generated_c/fq_vehicles.c: the vehicle file's
   * numbers through vehicles/profiles.py profile()), flown with: */
  *p = *vehicle;
  p->rate_source = FQC_RATES_ANALYTIC; /* the exact reference rates of the flat map */
  p->q3_source = FQC_Q3_FROM_YAW;      /* q3 from the setpoint's yaw (the chart) */
  p->extrapolate = 1;                  /* q_ref extrapolated between position steps */
  p->int_q_frame = FQC_INT_Q_BODY;     /* the attitude integrator in the body frame */
}

void fqc_params_crazyflie(fqc_params_t *p)
{
  fqc_params_vehicle(p, &fq_vehicle_crazyflie21);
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
_Static_assert(FQC_N_REAL == 60 && offsetof(fqc_params_t, rate_source) == 60 * sizeof(fq_real),
               "fqc_params_t: 60 fq_real fields, then the uint8_t options");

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
  if (!(p->tilt_max <= FQ_C(1.5)) || !(p->chart_band <= FQC_HALF_PI) || !(p->h_reserve <= FQ_C(0.5))) return 0;
  if (!(p->payload <= p->mass)) return 0; /* the seed m / (m + payload) inside the estimate's bounds [0.5, 2] */
  if (p->rate_source > FQC_RATES_NUMERICAL || p->q3_source > FQC_Q3_DIRECT) return 0;
  if (p->int_q_frame > FQC_INT_Q_BODY || !(p->lead_tau <= FQC_LEAD_TAU_MAX)) return 0;
  /* s: a step period past a second is no controller's; with the bounds on the rates (rad/s) it keeps dob_bw dt_pos
   * and the filter gains b dt / (1 + b dt) finite (dt_pos = FLT_MAX made them NaN: the fuzz campaign) */
  if (!(p->dt_pos <= FQ_C(1.0)) || !(p->dt_att <= FQ_C(1.0))) return 0;
  if (!(p->dob_bw <= FQ_C(1e4)) || !(p->dob_washout <= FQ_C(1e4))) return 0;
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

/* The two views of each state in fqc_state_t (fq_controller.h) name the same memory. */
#define FQC_SAME(whole, type, wf, field) \
  (offsetof(fqc_state_t, whole) + offsetof(type, wf) == offsetof(fqc_state_t, field))
_Static_assert(FQC_SAME(pos, fq_position_state_t, int_xi, int_xi) && FQC_SAME(att, fq_attitude_state_t, int_q, int_q) &&
                   FQC_SAME(att, fq_attitude_state_t, lead_y, lead_y) &&
                   FQC_SAME(att_ref, fq_attitude_ref_t, q, q_ref) &&
                   FQC_SAME(att_ref, fq_attitude_ref_t, qv_dot, qv_ref_dot) &&
                   FQC_SAME(att_ref, fq_attitude_ref_t, qv_ddot, qv_ref_ddot) &&
                   FQC_SAME(err, fq_position_err_t, e, pos_err) && FQC_SAME(err, fq_position_err_t, ed, vel_err),
               "fqc_state_t: the whole and the by-field views of a state agree");
#undef FQC_SAME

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
  d->h_reserve2 = p->h_reserve * p->h_reserve;
  d->fast_max = FQC_FAST_MAX;
  {
    const unsigned char *lim = (const unsigned char *)p + offsetof(fqc_params_t, pos_err_max);
    for (int i = 0; i < 8; i++) { /* k_lim[FQC_K_E] = 1/pos_err_max^2, ..., k_lim[FQC_K_YA] = 1/yaw_acc_max^2 */
      fq_real x;
      memcpy(&x, lim + (size_t)i * sizeof(fq_real), sizeof(x));
      d->k_lim[i] = inv_sq(x, &d->fast_max);
    }
  }
  /* the steps' constants: 1/m, the estimate's filter gains b dt / (1 + b dt), ..., the lead's dt / (0.3 tau + dt),
   * 2 J and 2 J K_i,q, the mass estimate's seed m / (m + payload) ('Disturbance estimate', 'Attitude layer', 'Mass
   * estimate') */
  const fq_real k0_before = d->k.mass_k0;
  fq_step_constants(p, &d->k);
  if (d->k.mass_k0 != k0_before) {
    fqc_i_mass_seed(s); /* a new payload (or mass): the estimate learns again from it */
  }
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
  s->est.dist_rate[0] = s->est.dist_rate[1] = s->est.dist_rate[2] = FQ_C(0.0);
}

/* The mass estimate back to its seed, m + payload ('Mass estimate'): learning, as a running mean from the seed, when
 * the estimate is on. */
FQC_INTERNAL void fqc_i_mass_seed(fqc_state_t *s)
{
  const fq_real k0 = s->d.params_ok ? s->d.k.mass_k0 : FQ_C(1.0);
  s->mass.k = k0;
  s->mass.inv_k = FQ_C(1.0) / k0;
  s->mass.n = FQ_C(0.0);
  s->mass.learning = (s->p.mass_tau > FQ_C(0.0)) ? FQ_C(1.0) : FQ_C(0.0);
  s->mass.vz_prev = FQ_C(0.0);
  s->mass.primed = FQ_C(0.0); /* no velocity of a step before yet */
  s->mass_est = s->p.mass * s->mass.inv_k;
}

void fqc_reset(fqc_state_t *s)
{
  /* everything after the parameters and their derived constants (no copy of them on the stack) */
  memset((char *)s + offsetof(fqc_state_t, int_xi), 0, sizeof(*s) - offsetof(fqc_state_t, int_xi));
  fqc_i_mass_seed(s);
  fqc_i_set_chart(s, FQ_C(0.0));
  s->q_ref[0] = FQ_C(1.0);
  s->mode = 0;
  fqc_reset_integrators(s); /* and the disturbance estimate's noise: dob_var0 */
}

void fqc_init(fqc_state_t *s, const fqc_params_t *p)
{
  (void)fqc_set_params(s, p);
  fqc_reset(s);
}
