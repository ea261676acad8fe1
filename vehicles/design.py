"""How the crazyflie profile's gains, integrator limits, disturbance estimate and attitude layer (fq_controller.c,
fqc_params_crazyflie) were chosen: pole placement on the linearised cascade, checked for stability margins with a
first-order motor lag of 20 ms (nominal) and 50 ms (the slowest motors the design must stay stable with: the
vehicle file's motor_lag_worst).

The analysis is vehicles/loops.py (`python -m flatquat.vehicles.loops` prints the tables), the rule that makes
these choices any vehicle's profile vehicles/profiles.py; tests/test_core_gains.py checks that the C
profile holds exactly these values and that the claims below hold.

Model (one horizontal axis, small angles, hover). Through the flat map (16) a horizontal acceleration a needs
qv ~ a / (2 g), and the CTC law (26)-(27) with Q(qv) ~ 2 I makes the attitude error obey
    e_q'' + K_d,q e_q' + K_p,q e_q + K_i,q int e_q = c        (e_q = qv_r - qv, c = tau_d / (2 J) a torque)
when the torque acts at once. The motors are a first-order lag 1/(tau_m s + 1) between the commanded and the
applied torque (and thrust); the profile's lead on the attitude feedback (below; fq_controller.c, design note
'Attitude layer') sits before it. The position law (20) closes
    e'' + K_d,xi e' + K_p,xi e + K_i,xi int e = -(disturbance, e.g. the drag (30)/m) + (error of the inner loop).
The feed-forward qv_r', qv_r'' come from the default rate source (FQC_RATES_ANALYTIC: derivatives of (20) with
the model's acceleration (23)). Margins are taken with the loop broken at the motor input (the one actuator of
an axis, so they cover the position and the attitude loop together): modulus margin min |1 + L(jw)| (a
modulus margin M guarantees a gain margin of at least 1/(1 - M) and a phase margin of at least 2 asin(M/2)),
phase margin, and delay margin (phase margin / crossover frequency: how much extra dead time, e.g. sampling,
the loop takes). The vertical axis is the position PID through the motor lag (and the estimate's loop below).

Disturbance estimate (dob_bw > 0, fq_controller.c, design note 'Disturbance estimate'; modelled in continuous
time, d' = dob_bw (raw - d) for the core's backward-Euler filter). raw = xi_ddot_meas - ((T/m) R(q_meas) e_z -
g e_z), the command xi_ddot* = (20) - d, and the analytic rates subtract d' from acc_dot (d'' taken as 0).
  Horizontal axis: v' = 2 g q + w (w: drag, push), so raw = w exactly (the thrust's lag enters only at second
  order in the tilt): the estimate closes no loop, it feeds the disturbance forward through dob_bw / (s + dob_bw),
  and the residual the feedback sees is w s / (s + dob_bw). The margins and poles are those without it (plus
  the pole -dob_bw) as long as the rates keep the model's e'' (below).
  Vertical axis: z'' = a_act + w, a_act' = (a_c - a_act) / tau_m, raw = z'' - a_c: the estimate integrates the
  error of the realised acceleration, d' = dob_bw (a_act + w - v) with v = a_r + PID, and closes a loop around
  the motor lag, a_act / v = (s + dob_bw) / (tau_m s^2 + s + dob_bw) (damping 1 / (2 sqrt(dob_bw tau_m))); the
  characteristic polynomial of the axis is s^3 (tau_m s^2 + s + dob_bw) + (s + dob_bw)(K_d s^2 + K_p s + K_i)
  and the loop gain at the motor input [(s + dob_bw)(K_d s^2 + K_p s + K_i) + dob_bw s^3] / [s^4 (tau_m s + 1)]
  (the estimate adds dob_bw to K_d at high frequency: it raises the crossover).
  The error's second derivative in the analytic rates (EDD_SOURCES): the core keeps the model's,
  e'' = -(K_p e + K_d e' + K_i int e) (the model xi_ddot = xi_ddot* + d, exact once d has taken the
  disturbance). The measured one, e'' = a_r - xi_ddot_meas, was tried: its tilt part 2 g q feeds the vehicle's
  own tilt back through K_d,xi e'' in acc_dot and K_p,xi e'' - K_d,xi^2 e'' in acc_ddot, i.e. the attitude loop
  acts on q_r - q with K_p,q + K_d,q K_d,xi + K_p,xi - K_d,xi^2 instead of K_p,q (exactly: the same loop gain).
  With the earlier PD attitude layer (old_attitude) that was 407 instead of 225, close to the lag's limit
  K_d,q / tau_m = 540 at 50 ms: modulus margin 0.05, damping 0.03 (a 3 Hz mode) at 50 ms, unstable beyond
  54 ms, although it predicted 2.8 mm on the benchmark. With the profile's (1581 instead of 1140): 0.75 / 0.51
  at 20 ms, 0.30 / 0.18 (a 5.4 Hz mode) at 50 ms, unstable beyond 78 ms, 2.7 mm predicted. A third source,
  e'' = a_r - (xi_ddot* + raw) (the measured e'' with the commanded tilt in place of the vehicle's, "command"),
  keeps the margins of the model's exactly and predicts 3.1 mm (the model's: 3.5 mm).

Criterion.
  (i)   at the nominal lag tau_m = 20 ms: modulus margin >= 0.5 and every closed-loop pole damped >= 0.45;
  (ii)  at tau_m = 50 ms: modulus margin >= 0.35 and every pole damped >= 0.25;
  (iii) the position integrator pole at >= 1 rad/s, so a constant disturbance (a 20 % mass error is 0.2 g on
        the vertical axis) is absorbed within a few seconds, not the ~20 s of a slow integrator;
  (iv)  steady realisation r >= 0.15 (dc_realisation below): with FQC_RATES_ANALYTIC the derivatives of the
        feedback terms come from the model (23), which is wrong under a constant disturbance w (a mass error,
        wind, drag at constant speed): the integrator holds a feedback acceleration -w, the model then predicts
        e'' = w, and the feed-forward rates it produces make the attitude loop realise only the fraction
        r = 1 - (K_d,q K_d,xi - K_d,xi^2 + K_p,xi) / K_p,q of the commanded tilt until the attitude
        integrator catches up (q_ref shows ~1/r times the tilt the vehicle has). As r -> 0 this runs away
        through the integrator clamps: with K_d,q = 30 (r = 0.10) the closed-loop simulation drifts by up to
        60 mm in hover with a 20-30 % lighter vehicle, with K_d,q = 27 (r = 0.19) by less than 0.1 mm (the
        earlier PD attitude layer, old_attitude; the profile's has r = 0.61);
  (v)   within (i)-(iv), the largest rejection of the drag on the aggressive benchmark (figure-eight, T = 4 s,
        figure8_drag_rms below), checked in the closed-loop simulation (studies/results.py) and by the closed-loop
        tests (paper trajectory within the motor limits with 0, 20 and 50 ms of lag, disturbed start 0.2 m /
        10 deg / spinning with the firmware's motor cap acting for less than 0.1 s, 720 deg spin, circles at
        yaw 0 and 180 deg);
  (vi)  a steady body torque up to the worst expected (worst_torque: 5 mm of CG offset, one motor
        15 % weak, +-5 % motor spread on one axis) is held by the attitude integrator with margin, removed
        without a limit cycle, and within (i)-(ii) on the cascade and on each attitude axis alone (yaw); the
        delay margin stays above 10 ms at 20 and at 50 ms (the 5 ms estimate delay, the gyro's 80 Hz filter and
        the 500 Hz sampling come on top of the modelled lag).
  A search over the pole families below (position w_p, zeta_p, p; attitude w_a, zeta_a) under (i)-(iv) had its
  optimum on the boundary of (ii); the disturbed start with 50 ms of lag (motor cap) then ruled out attitude
  bandwidths above ~15 rad/s (without the attitude layer's lead: the attitude layer below replaces that
  choice). The gains were chosen without the estimate and hold (i)-(iv) with dob_bw = 0.
  With the estimate (dob_bw = 20 rad/s, the model's e'') and the profile's attitude layer:
  (i)   holds: horizontal unchanged (modulus 0.76, phase 54 deg, delay 15 ms, damping 0.48), vertical modulus
        0.70 (0.72 without), phase 48 deg, delay 35 ms (90 ms without), damping 0.52 (0.47 without);
  (ii)  holds: horizontal unchanged (0.46, 26 deg, 12 ms, damping 0.31), vertical 0.42 (0.49 without), 25 deg,
        23 ms (64 ms without), damping 0.31 (0.35 without);
  (iii) holds (the integrator is unchanged; the estimate takes a disturbance within ~3 / dob_bw = 0.15 s);
  (iv)  changes meaning. In the quasi-steady state of a constant disturbance w with |w| <= dob_max the estimate
        holds all of it (d = w), the integrator nothing, the model's e'' = -(feedback) is then 0 and true, and
        r = 1 whatever the gains (quasi_steady_tilt). What the integrator still holds is realised with the old
        fraction r_0 = 0.61 (0.19 with the earlier PD layer): the excess of a disturbance over dob_max (the
        estimate clamped), and the opposite of an error b of the acceleration measurement (accelerometer bias,
        g times a tilt-estimate error: the estimate takes w + b), which leaves q_r - q = (1 - r_0) b / (2 g r_0) = 0.032 b
        [1 per m/s^2] (0.22 b before; bias_tilt_offset) until the attitude integrator takes it. So (iv) now
        bounds those, and still holds (r_0 >= 0.15).

Choice.
  Position (x, y, z): s^3 + K_d s^2 + K_p s + K_i = (s^2 + 2 zeta w s + w^2)(s + p) with w = 6 rad/s,
  zeta = 0.5, p = 1 rad/s: K_p = 42 1/s^2, K_d = 7 1/s, K_i = 36 1/s^3. The low damping of the pair buys
  proportional gain at the benchmark's frequencies (1.6 and 3.1 rad/s) for a given K_d (the bandwidth the
  lagged attitude loop can carry); a step in the setpoint overshoots by up to 25 % (smooth trajectories, as the
  firmware's high-level commander sends, are fed forward and do not excite it).
  Attitude: the attitude layer below. A motor lag tau_m adds the pole -1/tau_m; a PD loop
  tau_m s^3 + s^2 + K_d s + K_p alone is stable for K_p < K_d / tau_m. Table 1's K_p,q = 2000, K_d,q = 10
  (damping 0.11) violate it for any lag above 5 ms.
  Integrator limits: the position integrator integrates the error clamped to +-int_xi_band = 5 cm, i.e. at
  most K_i * 5 cm = 1.8 m/s^2 of correction per second (no windup from a large initial error), and its
  correction K_i * int is clamped to 0.5 g (int_xi_max = 0.5 g / K_i = 0.13625 m s: a 50 % mass or thrust
  error). A 20 % mass error is then back within 5 mm after ~2.5 s (it was ~21 s with K_i = 1.875).
  Tilt and thrust limits (THRUST_RESERVE, THRUST_LIMIT, TILT_MAX below): from the vehicle,
  thrust_max = 4 (0.12 N - the worst steady torque's share per motor) = 0.409 N and tilt_max = acos(m g /
  thrust_max) = 46 deg. They were 0.40 N and 0.6 rad (34 deg), chosen when, with 40 deg, the recovery from the
  disturbed start (0.2 m off) climbed to 0.37 N and left the motors no headroom for stopping the spin (the cap
  acted ~0.1 s at 50 ms of lag); with the app's yaw yield and the estimate's hold while the motors are limited,
  the same start stays within the closed-loop tests' bounds at 46 deg, and feasible flights as the figure-eight
  T = 3 s (44 deg) are flown (13 mm instead of 0.47 m).
  Error clamp: pos_err_max = 0.15 m (POS_ERR_MAX below, from a raw step's overshoot). With the error unclamped,
  a far setpoint (0.8 m) saturated the guard and the proportional term, the velocity built up past what the
  limited tilt can brake before K_d e' takes over (braking starts at e ~ (K_d / K_p) e' = e'/6 s), and the
  vehicle overshot by 0.8 m; with the clamp it approaches at ~K_p 0.15 m / K_d = 0.9 m/s and overshoots by
  0.30 of the clamp (45 mm). Errors of normal flight stay far below.
  Disturbance estimate: dob_bw = 20 rad/s, dob_max = 0.5 g (as the integrator's clamp: a 50 % mass or thrust
  error, gusts). The bandwidth is bounded from below by the benchmark and from above by the vertical margins
  and the noise (dob_table, the core's e''; chosen with the earlier PD attitude layer, whose figures are
  these, the profile's in brackets):
      dob_bw [rad/s]                             0         10        20        30        40
      figure-eight [mm], 20 / 50 ms lag         67/68     16/16    8.7/8.2   6.0/5.5   4.7/4.1
        (the profile's attitude layer)         (19/19)   (4.2/4.2) (3.5/3.4) (3.6/3.6) (3.8/3.7)
      vertical damping / modulus at 50 ms     0.35/0.49 0.41/0.45 0.31/0.42 0.26/0.38 0.22/0.36
      |noise to qv''| [1/s^2 per m/s^2]          0         14        28        41        55
        (the profile's attitude layer)           0        (33)      (65)      (98)     (131)
  <= 10 mm needed dob_bw >= 17 rad/s (3.5 rad/s with the profile's attitude layer); (ii) on the vertical axis
  holds up to 32 rad/s (damping 0.25; the inner pair tau_m s^2 + s + dob_bw loses damping as sqrt(dob_bw tau_m)
  grows). The accelerometer noise enters the
  command through d (low-passed: the thrust, and q_r through d / (2 g)) and unfiltered through d' = dob_bw
  (raw - d) in acc_dot: K_d,q dob_bw / (2 g) of qv'' per m/s^2 straight into the torque (acc_noise_feedthrough;
  the measured or the "command" e'' add K_d,q K_d,xi + K_p,xi - K_d,xi^2 through K_d,xi e''), so the torque
  noise grows in proportion to dob_bw while the position noise does not (it comes from the low-frequency part
  of d: 1.3 mm RMS horizontally, 0.4 mm vertically at 0.1 m/s^2 white noise read at 100 Hz, for any dob_bw;
  acc_noise_rms). 20 rad/s is the low end of that window, with a margin on the benchmark (8.7 mm linear;
  fq_controller.c quotes ~6 mm from the closed-loop simulation) and on the vertical damping (0.31), at half
  the torque noise of 40 rad/s (2.9 1/s^2 RMS of qv'' at 0.1 m/s^2, ~2.5 % of the torque limit).

Attitude layer (fq_controller.c, design note 'Attitude layer'). The earlier PD layer (PD poles 15 rad/s / 0.9,
yaw 5 rad/s / 0.9, K_i,q = 1 / 1 / 0.5, int_q_max = 5 s: old_attitude) had the stiffness 2 J K_p,q = 7.5 mN m
per unit of qv (3.7 mN m per rad) and an integrator that could hold 2 J K_i,q int_q_max = 0.17 / 0.17 / 0.29 mN m,
against steady torques of 0.64 mN m (the crazyflie21 vehicle's 2.24 mm CG offset) to 2.29 mN m (worst_torque at
hover: 5 mm of CG offset 1.42, one motor 15 % weak 0.41, the +-5 % spread 0.46 mN m on one axis; yaw 0.19 mN m). The
rest needs a steady attitude error, which the position integrator can only produce through q_r, and with the
analytic rates q_r must then lead the vehicle by 1/r_0 = 5.2 times that error (criterion (iv)): the worst case
asks the position integrator for 29 m/s^2 (its clamp is 4.9), and already 0.64 mN m drives it into its clamp,
the hover limit cycle at ~1.3 Hz the earlier layer showed. What the layer does instead:
  - the attitude integrator holds the torque. Its authority 2 J K_i,q int_q_max = 3.0 / 3.0 / 0.4 mN m
    (INT_Q_TORQUE) is 1.31 / 1.31 / 2.1 times worst_torque at hover, 1.13 times at the figure-eight's 0.33 N of
    thrust, 77 / 77 / 48 % of the torque limits (the feedback keeps the rest);
  - it integrates in the body frame (FQC_INT_Q_BODY): a CG offset or a weak motor is a body-fixed torque, which
    (27)'s chart-frame integrator can hold only at hover (its torque J Q(qv) K_i,q int turns with the tilt; on
    the figure-eight, ideal vehicle, 5 mm offset along x and motor 1 at 85 %: 7.6 deg of attitude error and
    14 mm with it, 1.1 deg and 5.4 mm with the body frame). At hover both are the same (the linear model);
  - PID poles (s^2 + 2 zeta w s + w^2)(s + p): roll and pitch w = 30 rad/s, zeta = 1, p = 4 rad/s (K_p,q = 1140,
    K_d,q = 64, K_i,q = 3600); yaw 10 rad/s, 1, 3 rad/s (160, 23, 300). A 2.29 mN m step (the worst case from a
    take-off with the integrators at 0, torque_step) peaks at 9.0 deg of attitude error and 25 mm of position
    error and is back within 3 mm after 1.45 s (20 ms lag; 12.6 deg, 26 mm, 1.40 s at 50 ms). p = 6 rad/s
    removes it faster (1.25 s) but rings longer at 50 ms: the disturbed start of the closed-loop tests (spinning
    at 3 / -2 / 5 rad/s) then keeps the firmware's motor cap acting until 1.5 s (1.0 s with p = 4);
  - the lead (LEAD_TAU s + 1) / (LEAD_ALPHA LEAD_TAU s + 1), LEAD_TAU = 20 ms, LEAD_ALPHA = 0.3, on the attitude
    feedback: without it an integrator of any use costs (ii) (the PD loop of 15 rad/s was on its boundary; any
    K_i,q above ~100 breaks it, the profile's gains are unstable at 50 ms without it), with it the cascade has
    0.76 / 0.48 (delay 15 ms) at 20 ms and 0.46 / 0.31 (12 ms) at 50 ms, unstable beyond 106 ms; roll alone
    0.76 / 0.84 and 0.46 / 0.28, yaw alone 0.90 / 1.0 and 0.65 / 0.49. The lead acts only on the feedback (the reference part
    qr'' + K_p,q qr + K_d,q qr' is not led): on the firmware path a lead on the whole torque amplified the noise
    the position loop's estimate puts into qr' (design note 'Disturbance estimate': K_d,q dob_bw / (2 g) per
    m/s^2) 1/0.3 times, and stiffer gains then saturated a weak motor on the figure-eight;
  - no rate-based disturbance-torque estimate (the angular analogue of the disturbance estimate, tdob_bw of
    _cascade: d_t from the measured angular acceleration minus the last command). For a constant torque it
    rejects only a little faster than the integrator and costs the 50 ms margins more: with the profile's gains and
    lead, 5 / 10 / 20 rad/s leave 0.35 / 0.23, 0.27 / 0.17, 0.15 / 0.09 at 50 ms (a PD loop with it instead of the
    integrator, 0.41 / 0.26 at 5 rad/s, has only 0.42 of damping at 20 ms and a slower rejection, 28 mm and 2.2 s);
    it would also need three more states and two parameters, and the controller's static RAM is at its 1 KiB.
  The stiffer loop costs: the unfiltered noise path of the estimate's rate into the torque (acc_noise_feedthrough)
  grows with K_d,q (65 1/s^2 per m/s^2 at 20 rad/s, 27 before); on crazyflie21 it is most of the torque's jitter
  (1.1 of 1.2 mN m RMS in hover), so the estimate's noise threshold (dob_k, DOB_K below) matters more with it.

What the estimate does (figure8_drag_rms; studies/results.py measures it). The drag of the paper's model at the
benchmark's 2 m/s is ~1 m/s^2; feedback alone rejects it by 1/|s^2 + K_d s + K_p + K_i/s| at 1.6-3.1 rad/s, and
the motor lag bounds K_d and K_p: under (i)-(iv) the best by gains alone is ~60 mm RMS (67 mm predicted for the
profile with the earlier PD attitude layer, 19 mm with the profile's: its attitude loop realises the
command better); even with the 50 ms requirement dropped the linear optimum was ~17 mm. The estimate takes the drag out
before the feedback sees it: the residual is the drag times s / (s + dob_bw) (0.08-0.15 at the benchmark's
frequencies for 20 rad/s) plus what the rates miss, 8.7 mm predicted at 20 ms and 8.2 mm at 50 ms (3.5 / 3.4 mm
with the profile's attitude layer), with no drag coefficient and no change to the horizontal margins. The drag
feed-forward (k_drag of fqc_params_t, a coefficient known to better than +-15 %) got lower (0.9 mm predicted; with
the profile's attitude layer 4.2 mm, the lag error of its unled reference part); with both on, raw subtracts the
fed-forward drag and d takes what the coefficient misses. The linearisation leaves out what the estimate does at
large tilt (the thrust's lag then enters the horizontal raw, and d closes the vertical loop's kind of inner loop
there too) and the discrete filter (backward Euler at 100 Hz).
"""
from __future__ import annotations

import math

from flatquat.symbolic import steps
from flatquat.vehicles import crazyflie21
from flatquat.vehicles.model import Vehicle

# The analyses below are of the crazyflie21 vehicle unless a function takes another (profile(vehicle) does).
CF = crazyflie21.VEHICLE
G = 9.81  # m/s^2 (the paper gives no value; the firmware's GRAVITY_MAGNITUDE is 9.81)
TAU_NOMINAL = CF.motor_lag        # s: the first-order motor lag of the benchmark
TAU_WORST = CF.motor_lag_worst    # s: the largest lag the profile must stay stable with
A_INT_MAX = 0.5 * G  # m/s^2: largest correction of the position integrator, K_i * int_xi_max

# Pole placement choices (see the module docstring).
POS_POLES = (6.0, 0.5, 1.0)   # w [rad/s], zeta, p [rad/s]: (s^2 + 2 zeta w s + w^2)(s + p), x, y and z
ATT_POLES = (30.0, 1.0, 4.0)  # w [rad/s], zeta, p [rad/s]: (s^2 + 2 zeta w s + w^2)(s + p), roll and pitch (PID)
YAW_POLES = (10.0, 1.0, 3.0)  # the same for yaw
INT_XI_BAND = 0.05            # m
# TILT_MAX and THRUST_LIMIT: from the vehicle's capacity, below worst_torque.
# The position error's clamp: a raw step (no feed-forward) is flown at the clamp's terminal speed K_p e_max / K_d
# and enters the linear loop there; from that state the closed loop (23) with POS_POLES overshoots by
# step_overshoot_ratio() = 0.30 of e_max (the integrator frozen while at the clamp). The robust profile's step
# target (studies/targets.py: an undershoot <= 50 mm on a 2 m raw step) gives e_max <= 0.17 m; 0.15 m (45 mm
# predicted). It was 0.25 m (75 mm predicted).
POS_ERR_MAX = 0.15            # m
STEP_UNDERSHOOT_MAX = 0.05    # m

# Acceleration feedback (disturbance observer, fq_controller.c, design note 'Disturbance estimate').
DOB_BW = 20.0                 # rad/s: bandwidth of the disturbance estimate (0 = off, the paper's laws)
DOB_MAX = 0.5 * G             # m/s^2: clamp of each component of the estimate
DOB_BWS = (0.0, 10.0, 20.0, 30.0, 40.0)   # rad/s: the bandwidths the tables compare
# What the estimate trusts (design note 'Disturbance estimate'): the command subtracts only the part of the
# estimate beyond DOB_K standard deviations of its own noise, the noise measured in flight from the innovation's
# variance (time constant DOB_VAR_TAU, starting at and bounded by DOB_VAR0). The linear analysis below holds with the
# threshold inactive (the paper's laws: dob_bw = 0) or fully active (dob_bw); the threshold itself is sized by the
# noise sweep of studies/results.py dob_noise_sweep on the firmware path: dob_k = 3 left the hover 10-20 % worse than
# the estimate off at 0.3 m/s^2 of accelerometer noise (a 3-sigma excursion of a 20 rad/s filter sampled at 100 Hz
# passes every few seconds), dob_k = 4 within a few per cent at every noise from 0.1 to 2 m/s^2 (a Gaussian 4-sigma
# excursion: 6e-5 of the samples), at 1 mm less benefit on the figure-eight.
DOB_K = 4.0                   # -
DOB_VAR0 = 9.0                # (m/s^2)^2: 3 m/s^2 RMS, above the noisiest accelerometer considered (2 m/s^2)
DOB_VAR_TAU = 1.0             # s
# The threshold acts on the estimate's fast part d - s only; its slow part s (d low-passed at DOB_WASHOUT) is left
# to the integral term of (20), which tells a bias from a disturbance by the position. Without that, a 0.5 m/s^2
# bias sat above the threshold and let all the estimate's noise through (hover 3.7 instead of 1.0 mm); using s whole
# or moving it into the integrator's state let its low-frequency noise through (hover up to 2.5x at 2 m/s^2). The
# price: a constant disturbance is handed back to the integrator as a ramp of rate ~DOB_WASHOUT d (a 20 % mass
# error: 30 instead of 10 mm, 3-4 s to settle within 5 mm; the PID alone 50 mm, 2.5 s).
DOB_WASHOUT = 0.3             # rad/s
# The mass estimate (fq_controller.c, design note 'Mass estimate'): a running mean of the measured thrust scale
# (from the measured velocity's differences) from the seed, weighted as steps.MASS_PRIOR_N samples, over the first
# steps.MASS_LEARN_N samples (0.5 s; the vertical integrator holds meanwhile), then a first-order filter of MASS_TAU.
#   MASS_PRIOR_N = 1: the seed's weight in samples, sigma_raw^2 / sigma_prior^2 with one sample's noise sigma_raw =
#     sqrt(2) 10 mm/s / (dt g) = 0.14 (the realistic velocity estimate's noise, sim/params.py) and the prior's
#     sigma_prior = 0.2 (a payload anywhere in +-35 %: 0.35 / sqrt(3)), 0.5, rounded up; 2 and 4 settled the +-35 %
#     hover slower (seed 1: x1.35 0.57 / 0.66 s, x0.65 0.49 / 1.20 s against 0.54 / 0.47 s).
#   MASS_LEARN_N = 50: the running mean's error, which falls as 1/n (the velocity's differences telescope), is then
#     0.3 % of the thrust; a longer hold of the vertical integrator let an accelerometer-free but real vertical bias
#     stand longer (2 s: hover 1.17 instead of 1.05 mm, when the estimate still read the accelerometer).
#   MASS_TAU = 30 s: after learning the estimate only follows slow changes (a battery sags 10 % in 300 s, vehicles/);
#     what is left is the integrator's. Measured on the figure-eight and the hover with 2 m/s^2 of accelerometer noise
#     (`flatquat simulate --profile crazyflie --set motor_lag=0.02 --scenario hover --set acc_noise=2 --seed 1`): the
#     estimate does not read it, the hover equals the estimate off to 1 %.
MASS_TAU = 30.0                # s
MASS_PRIOR_N = int(steps.MASS_PRIOR_N)   # samples: the generated step's (symbolic/steps.py), one source
# Where the analytic rates take the error's second derivative from while the estimate is on (EDD_SOURCES):
#   "model"     e'' = -(K_p e + K_d e' + K_i int e): (23) with xi_ddot = xi_ddot* + d (the core)
#   "command"   e'' = a_r - (xi_ddot* + raw): the same with the unfiltered raw (raw unclamped)
#   "measured"  e'' = a_r - xi_ddot_meas (tried in the core and dropped: it feeds the tilt back, see the docstring)
EDD_SOURCES = ("model", "command", "measured")
DOB_EDD = "model"

# The paper drag (30) on the Crazyflie's mass: what the simulation's plant uses (not an identified value).
PAPER_K_DRAG = 0.5 * CF.drag[1] * CF.drag[0] * CF.drag[2] / CF.mass   # rho C_D A / (2 m) [1/m]

# The attitude layer (fq_controller.c, design note 'Attitude layer'). The vehicle (firmware_shim/core's profile
# and the platform defaults the app uses): mass, inertia, the allocation's arms, the per-axis torque limits.
CF_MASS = CF.mass                                   # kg
CF_J = CF.J                                         # kg m^2
ARM_XY = CF.arm_xy                                  # m: roll/pitch arm of each motor (power_distribution)
THRUST2TORQUE = CF.thrust2torque                    # m: yaw torque per N of motor thrust
# Each torque axis may use TORQUE_SHARE of a motor's THRUST_MAX (the app's FQA_TORQUE_SHARE); the host profile
# rounds the limits this gives to two significant digits (the app computes them from the firmware's constants).
TORQUE_SHARE = 0.25


def torque_limits(v: Vehicle) -> tuple[float, float, float]:
    """N m per axis (roll, pitch, yaw): TORQUE_SHARE of every motor's THRUST_MAX through the allocation."""
    df = TORQUE_SHARE * v.thrust_max
    return tuple(float(f"{x:.2g}") for x in (4 * v.arm_xy * df, 4 * v.arm_xy * df, 4 * v.thrust2torque * df))


TORQUE_MAX = torque_limits(CF)                      # N m: (0.0039, 0.0039, 0.00084)
# The worst steady torque to expect: the centre of gravity 5 mm off centre, one motor 15 % weak, and
# the motors' +-5 % spread (sim.params.VehicleParams) all adding up on one axis.
CG_WORST = 0.005                                    # m
MOTOR_WEAK = 0.85                                   # thrust factor of the weak motor
MOTOR_SPREAD = 0.05                                 # +- per motor
# The integrator's authority 2 J K_i,q int_q_max per axis [N m]: 1.3 times the worst case at hover (2.29 mN m roll
# and pitch, 0.19 mN m yaw: worst_torque), 77 % / 48 % of the torque limits, so that the feedback keeps a quarter.
INT_Q_TORQUE = (3.0e-3, 3.0e-3, 0.4e-3)
# Lead on the attitude feedback torque, (LEAD_TAU s + 1) / (LEAD_ALPHA LEAD_TAU s + 1): cancels a first-order motor
# lag of LEAD_TAU (the nominal) and leaves one of LEAD_ALPHA LEAD_TAU.
LEAD_TAU = TAU_NOMINAL                              # s
LEAD_ALPHA = float(steps.LEAD_ALPHA)   # the generated attitude step's (symbolic/steps.py): one source
INT_Q_BODY = 1                                      # FQC_INT_Q_BODY: the attitude integrator in the body frame


def pid_from_poles(w: float, zeta: float, p: float) -> tuple[float, float, float]:
    """(K_p, K_d, K_i) with s^3 + K_d s^2 + K_p s + K_i = (s^2 + 2 zeta w s + w^2)(s + p)."""
    return (w * w + 2 * zeta * w * p, 2 * zeta * w + p, w * w * p)


def pd_from_poles(w: float, zeta: float) -> tuple[float, float]:
    """(K_p, K_d) with s^2 + K_d s + K_p = s^2 + 2 zeta w s + w^2."""
    return (w * w, 2 * zeta * w)


def design() -> dict[str, list[float] | float]:
    """The crazyflie profile's gains (diagonals; x, y, z for position; roll, pitch, yaw for attitude), the limits
    derived from them, the disturbance estimate and the attitude layer's integrator frame and lead."""
    kp, kd, ki = pid_from_poles(*POS_POLES)
    kpq, kdq, kiq = pid_from_poles(*ATT_POLES)
    kpy, kdy, kiy = pid_from_poles(*YAW_POLES)
    ki_q = [kiq, kiq, kiy]
    return {
        "kp_xi": [kp] * 3, "kd_xi": [kd] * 3, "ki_xi": [ki] * 3,
        "kp_q": [kpq, kpq, kpy], "kd_q": [kdq, kdq, kdy], "ki_q": ki_q,
        "int_q_max": [INT_Q_TORQUE[i] / (2.0 * CF_J[i] * ki_q[i]) for i in range(3)],
        "int_xi_max": [A_INT_MAX / ki] * 3, "int_xi_band": INT_XI_BAND, "tilt_max": TILT_MAX,
        "thrust_max": THRUST_LIMIT,
        "pos_err_max": POS_ERR_MAX, "dob_bw": DOB_BW, "dob_max": DOB_MAX,
        "dob_k": DOB_K, "dob_var0": DOB_VAR0, "dob_var_tau": DOB_VAR_TAU, "dob_washout": DOB_WASHOUT,
        "lead_tau": LEAD_TAU, "int_q_frame": INT_Q_BODY,
    }


def lead_of(d: dict | None = None) -> tuple[float, float] | None:
    """(lead_tau, LEAD_ALPHA) of a design dict (default design()), None when its lead is off."""
    tau = float((d or design()).get("lead_tau", 0.0))
    return (tau, LEAD_ALPHA) if tau > 0 else None


def worst_torque(thrust: float | None = None, cg: float = CG_WORST, weak: float = MOTOR_WEAK,
                 spread: float = MOTOR_SPREAD, v: Vehicle = CF) -> tuple[float, float, float]:
    """The largest steady body torque per axis (roll, pitch, yaw) [N m] at a total thrust `thrust`: the CG offset
    c x (T e_z) (|c| T on the axis perpendicular to c, no yaw), one motor at `weak` of its command (the controller
    commands it T/4 / weak, so it lacks (1 - weak) / weak T/4: on roll and pitch through ARM_XY, on yaw through
    THRUST2TORQUE), and the +-spread of every motor (T/4 spread each, all four adding up on one axis)."""
    thrust = v.mass * G if thrust is None else thrust
    f = thrust / 4.0
    lack = (1.0 - weak) / weak * f
    rp = cg * thrust + (lack + 4.0 * spread * f) * v.arm_xy
    return (rp, rp, (lack + 4.0 * spread * f) * v.thrust2torque)


def step_overshoot_ratio(pos=None) -> float:
    """The overshoot of the closed loop (23), e''' + K_d e'' + K_p e' + K_i e = 0 in the integral's form, entered
    from the clamp's terminal state (e, e') = (1, -K_p / K_d) with the integral 0, as a fraction of e (z axis;
    POS_POLES by default)."""
    from scipy.integrate import solve_ivp
    kp, kd, ki = pos if pos is not None else pid_from_poles(*POS_POLES)

    def f(_t, x):
        return [x[1], -(kp * x[0] + kd * x[1] + ki * x[2]), x[0]]
    sol = solve_ivp(f, (0.0, 10.0), [1.0, -kp / kd, 0.0], max_step=1e-3, rtol=1e-9, atol=1e-12)
    return float(-sol.y[0].min())


MOTOR_THRUST_MAX = CF.thrust_max                    # N per motor (the firmware's THRUST_MAX, full battery)
# Limits from the vehicle. Each motor keeps THRUST_RESERVE for the attitude loop: the worst steady
# roll or pitch torque at hover (worst_torque: 5 mm CG offset, a motor 15 % weak, +-5 % spread; 2.29 mN m) over the
# four motors' arms, 17.6 mN of the 120; the position loop may command the rest of the four motors' thrust,
# THRUST_LIMIT = 4 (0.12 - 0.0176) = 0.409 N (it was 0.40 N, a round 83 %). The tilt limit is the tilt at which that
# thrust just holds the weight, acos(m g / THRUST_LIMIT) = 46.0 deg (it was 34 deg, which made feasible flights
# such as the figure-eight T = 3 s, 44 deg, untrackable: 0.33-0.47 m RMS); any steeper and the altitude is lost.
# The domain guard keeps the altitude first within them: it shrinks the horizontal part of the command.
THRUST_RESERVE = worst_torque()[0] / (4.0 * ARM_XY)   # N per motor
THRUST_LIMIT = 4.0 * (MOTOR_THRUST_MAX - THRUST_RESERVE)   # N
TILT_MAX = math.acos(CF_MASS * G / THRUST_LIMIT)    # rad




def motor_fault_budget(gain: float, thrust: float = CF_MASS * G, f_max: float = MOTOR_THRUST_MAX) -> dict:
    """The app's yaw yield (fq_app_motors.c fqa_yaw_yield): one motor at `gain` of its thrust.
    Roll and pitch need the weak motor's diagonal partner at the weak motor's thrust (the pair's difference is
    the torque about one axis), so the pair gives at most 2 gain f_max, and the other pair at most 2 f_max, with
    roll and pitch still balanced. The thrust `thrust` [N] (default: hover) is kept when it fits in that sum; then
    the weak pair gives min(thrust / 4, gain f_max) each and the other pair the rest, and their difference is a yaw
    torque THRUST2TORQUE (f_other - f_weak) x 4 that the heading has to give way to (countering it would need
    more of the weak pair, which is at its limit). Returns the motors' thrusts [N], whether the thrust is kept, the yaw torque [N m] and the
    heading's angular acceleration [rad/s^2] it causes."""
    f_weak = min(thrust / 4.0, gain * f_max)
    f_other = thrust / 2.0 - f_weak
    kept = f_other <= f_max
    f_other = min(f_other, f_max)
    tau_z = 2.0 * THRUST2TORQUE * (f_other - f_weak) * 2.0
    return {"f_weak_pair": f_weak, "f_other_pair": f_other, "thrust_kept": bool(kept),
            "capacity_n": 2.0 * (min(gain, 1.0) * f_max + f_max), "yaw_torque_nm": tau_z,
            "yaw_limit_nm": TORQUE_MAX[2], "yaw_acc_rad_s2": tau_z / CF_J[2]}


def old_attitude() -> dict:
    """The earlier PD attitude layer (PD poles 15 rad/s / 0.9, yaw 5 rad/s / 0.9, K_i,q = 1, 1, 0.5,
    int_q_max = 5 s, chart-frame integrator, no lead): design() with these, for comparisons."""
    kpq, kdq = pd_from_poles(15.0, 0.9)
    kpy, kdy = pd_from_poles(5.0, 0.9)
    return {**design(), "kp_q": [kpq, kpq, kpy], "kd_q": [kdq, kdq, kdy], "ki_q": [1.0, 1.0, 0.5],
            "int_q_max": [5.0] * 3, "lead_tau": 0.0, "int_q_frame": 0}


def gains_alone() -> dict[str, list[float] | float]:
    """design() with the disturbance estimate off (dob_bw = 0): the paper's laws with the profile's gains."""
    return {**design(), "dob_bw": 0.0}


def axis_gains(d: dict | None = None) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(position (K_p, K_d, K_i), attitude (K_p,q, K_d,q, K_i,q)) of the x axis (roll loop)."""
    d = d or design()
    return ((d["kp_xi"][0], d["kd_xi"][0], d["ki_xi"][0]), (d["kp_q"][0], d["kd_q"][0], d["ki_q"][0]))
