"""How the crazyflie profile's gains, integrator limits and disturbance estimate (fq_controller.c,
fqc_params_crazyflie) were chosen: pole placement on the linearised cascade, checked for stability margins with a
first-order motor lag of 20 ms (nominal) and 50 ms (the worst case issue 3 asks for).

Run `python -m flatquat.design` to print the tables; tests/test_core_gains.py checks that the C
profile holds exactly these values and that the claims below hold.

Model (one horizontal axis, small angles, hover). Through the flat map (16) a horizontal acceleration a needs
qv ~ a / (2 g), and the CTC law (26)-(27) with Q(qv) ~ 2 I makes the attitude error obey
    e_q'' + K_d,q e_q' + K_p,q e_q + K_i,q int e_q = 0        (e_q = qv_r - qv)
when the torque acts at once. The motors are a first-order lag 1/(tau_m s + 1) between the commanded and the
applied torque (and thrust). The position law (20) closes
    e'' + K_d,xi e' + K_p,xi e + K_i,xi int e = -(disturbance, e.g. the drag (30)/m) + (error of the inner loop).
The feed-forward qv_r', qv_r'' come from the default rate source (FQC_RATES_ANALYTIC: derivatives of (20) with
the model's acceleration (23)). Margins are taken with the loop broken at the motor input (the one actuator of
an axis, so they cover the position and the attitude loop together): modulus margin min |1 + L(jw)| (a
modulus margin M guarantees a gain margin of at least 1/(1 - M) and a phase margin of at least 2 asin(M/2)),
phase margin, and delay margin (phase margin / crossover frequency: how much extra dead time, e.g. sampling,
the loop takes). The vertical axis is the position PID through the motor lag (and the estimate's loop below).

Disturbance estimate (dob_bw > 0, fq_controller.c 10.; modelled in continuous time, d' = dob_bw (raw - d) for
the core's backward-Euler filter). raw = xi_ddot_meas - ((T/m) R(q_meas) e_z - g e_z), the command
xi_ddot* = (20) - d, and the analytic rates subtract d' from acc_dot (d'' taken as 0).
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
  acts on q_r - q with K_p,q + K_d,q K_d,xi + K_p,xi - K_d,xi^2 = 407 instead of 225 (exactly: the same loop
  gain), close to the lag's limit K_d,q / tau_m = 540 at 50 ms: modulus margin 0.05, phase 2.6 deg, delay
  2 ms, damping 0.03 (a 3 Hz mode) at 50 ms, unstable beyond 54 ms (0.50, 29 deg, 21 ms, 0.47 at 20 ms),
  although it predicts 2.8 mm on the benchmark. A third source, e'' = a_r - (xi_ddot* + raw) (the measured
  e'' with the commanded tilt in place of the vehicle's, "command"), keeps the margins of the model's exactly
  and predicts 4.4 mm.

Criterion.
  (i)   at the nominal lag tau_m = 20 ms: modulus margin >= 0.5 and every closed-loop pole damped >= 0.45;
  (ii)  at tau_m = 50 ms: modulus margin >= 0.35 and every pole damped >= 0.25;
  (iii) the position integrator pole at >= 1 rad/s, so a constant disturbance (a 20 % mass error is 0.2 g on
        the vertical axis) is absorbed within a few seconds, not the ~20 s of a slow integrator;
  (iv)  steady realisation r >= 0.15 (dc_realisation below): with FQC_RATES_ANALYTIC the derivatives of the
        feedback terms come from the model (23), which is wrong under a constant disturbance w (a mass error,
        wind, drag at constant speed): the integrator holds a feedback acceleration -w, the model then predicts
        e'' = w, and the feed-forward rates it produces make the attitude loop realise only the fraction
        r = 1 - (K_d,q K_d,xi - K_d,xi^2 + K_p,xi) / K_p,q of the commanded tilt until the slow attitude
        integrator catches up (q_ref shows ~1/r times the tilt the vehicle has). As r -> 0 this runs away
        through the integrator clamps: with K_d,q = 30 (r = 0.10) the closed-loop simulation drifts by up to
        60 mm in hover with a 20-30 % lighter vehicle, with K_d,q = 27 (r = 0.19) by less than 0.1 mm;
  (v)   within (i)-(iv), the largest rejection of the drag on the aggressive benchmark (figure-eight, T = 4 s,
        figure8_drag_rms below), checked in the closed-loop simulation (sim/studies.py) and by the closed-loop
        tests (paper trajectory within the motor limits with 0, 20 and 50 ms of lag, disturbed start 0.2 m /
        10 deg / spinning with the firmware's motor cap acting for less than 0.1 s, 720 deg spin, circles at
        yaw 0 and 180 deg).
  A search over the pole families below (position w_p, zeta_p, p; attitude w_a, zeta_a) under (i)-(iv) has its
  optimum on the boundary of (ii); the disturbed start with 50 ms of lag (motor cap) then rules out attitude
  bandwidths above ~15 rad/s. The gains were chosen without the estimate and hold (i)-(iv) with dob_bw = 0.
  With the estimate (dob_bw = 20 rad/s, the model's e''):
  (i)   holds: horizontal unchanged (modulus 0.67, phase 44 deg, delay 32 ms, damping 0.53), vertical modulus
        0.70 (0.72 without), phase 48 deg, delay 35 ms (90 ms without), damping 0.52 (0.47 without);
  (ii)  holds: horizontal unchanged (0.35, 21 deg, 19 ms, damping 0.26: on the boundary, as before), vertical
        0.42 (0.49 without), 25 deg, 23 ms (64 ms without), damping 0.31 (0.35 without);
  (iii) holds (the integrator is unchanged; the estimate takes a disturbance within ~3 / dob_bw = 0.15 s);
  (iv)  changes meaning. In the quasi-steady state of a constant disturbance w with |w| <= dob_max the estimate
        holds all of it (d = w), the integrator nothing, the model's e'' = -(feedback) is then 0 and true, and
        r = 1 whatever the gains (quasi_steady_tilt). What the integrator still holds is realised with the old
        fraction r_0 = 0.19: the excess of a disturbance over dob_max (the estimate clamped), and the opposite
        of an error b of the acceleration measurement (accelerometer bias, g times a tilt-estimate error: the
        estimate takes w + b), which leaves q_r - q = (1 - r_0) b / (2 g r_0) = 0.22 b [1 per m/s^2]
        (bias_tilt_offset) until the attitude integrator takes it. So (iv) now bounds those, and still holds
        (r_0 >= 0.15).

Choice.
  Position (x, y, z): s^3 + K_d s^2 + K_p s + K_i = (s^2 + 2 zeta w s + w^2)(s + p) with w = 6 rad/s,
  zeta = 0.5, p = 1 rad/s: K_p = 42 1/s^2, K_d = 7 1/s, K_i = 36 1/s^3. The low damping of the pair buys
  proportional gain at the benchmark's frequencies (1.6 and 3.1 rad/s) for a given K_d (the bandwidth the
  lagged attitude loop can carry); a step in the setpoint overshoots by up to 25 % (smooth trajectories, as the
  firmware's high-level commander sends, are fed forward and do not excite it).
  Attitude (roll, pitch): s^2 + 2 zeta w s + w^2 with w = 15 rad/s, zeta = 0.9: K_p,q = 225, K_d,q = 27. A motor
  lag tau_m adds the pole -1/tau_m; the loop tau_m s^3 + s^2 + K_d s + K_p alone is stable for
  K_p < K_d / tau_m (540 at 50 ms). Table 1's K_p,q = 2000, K_d,q = 10 (damping 0.11) violate it for any lag
  above 5 ms.
  Yaw: w = 5 rad/s, zeta = 0.9 (the yaw torque authority is 5 times smaller than roll/pitch).
  Attitude integrators: K_i,q = 1 (roll, pitch), 0.5 (yaw) 1/s^3: slow, for a torque bias (unequal motors);
  the strong position integrator absorbs what a torque bias does to the position.
  Integrator limits: the position integrator integrates the error clamped to +-int_xi_band = 5 cm, i.e. at
  most K_i * 5 cm = 1.8 m/s^2 of correction per second (no windup from a large initial error), and its
  correction K_i * int is clamped to 0.5 g (int_xi_max = 0.5 g / K_i = 0.13625 m s: a 50 % mass or thrust
  error). A 20 % mass error is then back within 5 mm after ~2.5 s (it was ~21 s with K_i = 1.875).
  Tilt limit: tilt_max = 0.6 rad (34 deg; the figure-eight T = 4 s needs 29 deg). With 40 deg, the guard let the
  recovery from the disturbed start (0.2 m off: K_p 0.2 m = 8.4 m/s^2 asked) climb to 0.37 N of thrust, leaving
  the motors no headroom for the torque of stopping the spin, and with 50 ms of lag the firmware's motor cap
  acted for ~0.1 s; at 34 deg the guard's thrust at the tilt limit is m g / cos(34 deg) = 0.34 N and the cap
  acts for 0.06 s.
  Error clamp: pos_err_max = 0.25 m. With the error unclamped, a far setpoint (0.8 m) saturated the guard and
  the proportional term, the velocity built up past what the limited tilt can brake before K_d e' takes over
  (braking starts at e ~ (K_d / K_p) e' = e'/6 s), and the vehicle overshot by 0.8 m; with the clamp it
  approaches at ~K_p 0.25 m / K_d = 1.5 m/s and overshoots by < 0.1 m. Errors of normal flight stay far below.
  Disturbance estimate: dob_bw = 20 rad/s, dob_max = 0.5 g (as the integrator's clamp: a 50 % mass or thrust
  error, gusts). The bandwidth is bounded from below by the benchmark and from above by the vertical margins
  and the noise (dob_table, the core's e''):
      dob_bw [rad/s]                             0         10        20        30        40
      figure-eight [mm], 20 / 50 ms lag         67/68     16/16    8.7/8.2   6.0/5.5   4.7/4.1
      vertical damping / modulus at 50 ms     0.35/0.49 0.41/0.45 0.31/0.42 0.26/0.38 0.22/0.36
      |noise to qv''| [1/s^2 per m/s^2]          0         14        28        41        55
  <= 10 mm needs dob_bw >= 17 rad/s; (ii) on the vertical axis holds up to 32 rad/s (damping 0.25; the inner
  pair tau_m s^2 + s + dob_bw loses damping as sqrt(dob_bw tau_m) grows). The accelerometer noise enters the
  command through d (low-passed: the thrust, and q_r through d / (2 g)) and unfiltered through d' = dob_bw
  (raw - d) in acc_dot: K_d,q dob_bw / (2 g) of qv'' per m/s^2 straight into the torque (acc_noise_feedthrough;
  the measured or the "command" e'' add K_d,q K_d,xi + K_p,xi - K_d,xi^2 through K_d,xi e''), so the torque
  noise grows in proportion to dob_bw while the position noise does not (it comes from the low-frequency part
  of d: 1.3 mm RMS horizontally, 0.4 mm vertically at 0.1 m/s^2 white noise read at 100 Hz, for any dob_bw;
  acc_noise_rms). 20 rad/s is the low end of that window, with a margin on the benchmark (8.7 mm linear;
  fq_controller.c quotes ~6 mm from the closed-loop simulation) and on the vertical damping (0.31), at half
  the torque noise of 40 rad/s (2.9 1/s^2 RMS of qv'' at 0.1 m/s^2, ~2.5 % of the torque limit).

What the estimate does (figure8_drag_rms; sim/studies.py measures it). The drag of the paper's model at the
benchmark's 2 m/s is ~1 m/s^2; feedback alone rejects it by 1/|s^2 + K_d s + K_p + K_i/s| at 1.6-3.1 rad/s, and
the motor lag bounds K_d and K_p: under (i)-(iv) the best by gains alone is ~60 mm RMS (67 mm predicted for the
profile); even with the 50 ms requirement dropped the linear optimum is ~17 mm. The estimate takes the drag out
before the feedback sees it: the residual is the drag times s / (s + dob_bw) (0.08-0.15 at the benchmark's
frequencies for 20 rad/s) plus what the rates miss, 8.7 mm predicted at 20 ms and 8.2 mm at 50 ms, with no drag
coefficient and no change to the horizontal margins. The drag feed-forward (k_drag of fqc_params_t, a
coefficient known to better than +-15 %) still gets lower (0.9 mm predicted); with both on, raw subtracts the
fed-forward drag and d takes what the coefficient misses. The linearisation leaves out what the estimate does at
large tilt (the thrust's lag then enters the horizontal raw, and d closes the vertical loop's kind of inner loop
there too) and the discrete filter (backward Euler at 100 Hz).
"""
from __future__ import annotations

import numpy as np

G = 9.81  # m/s^2
TAU_NOMINAL = 0.02  # s: the first-order motor lag of the benchmark
TAU_WORST = 0.05    # s: the largest lag the profile must stay stable with (issue 3)
A_INT_MAX = 0.5 * G  # m/s^2: largest correction of the position integrator, K_i * int_xi_max

# Pole placement choices (see the module docstring).
POS_POLES = (6.0, 0.5, 1.0)   # w [rad/s], zeta, p [rad/s]: (s^2 + 2 zeta w s + w^2)(s + p), x, y and z
ATT_POLES = (15.0, 0.9)       # w [rad/s], zeta: roll and pitch
YAW_POLES = (5.0, 0.9)        # w [rad/s], zeta
KI_Q = (1.0, 1.0, 0.5)        # 1/s^3
INT_XI_BAND = 0.05            # m
TILT_MAX = 0.6                # rad
POS_ERR_MAX = 0.25            # m

# Acceleration feedback (disturbance observer, fq_controller.c 10.).
DOB_BW = 20.0                 # rad/s: bandwidth of the disturbance estimate (0 = off, the paper's laws)
DOB_MAX = 0.5 * G             # m/s^2: clamp of each component of the estimate
DOB_BWS = (0.0, 10.0, 20.0, 30.0, 40.0)   # rad/s: the bandwidths the tables compare
# Where the analytic rates take the error's second derivative from while the estimate is on (EDD_SOURCES):
#   "model"     e'' = -(K_p e + K_d e' + K_i int e): (23) with xi_ddot = xi_ddot* + d (the core)
#   "command"   e'' = a_r - (xi_ddot* + raw): the same with the unfiltered raw (raw unclamped)
#   "measured"  e'' = a_r - xi_ddot_meas (tried in the core and dropped: it feeds the tilt back, see the docstring)
EDD_SOURCES = ("model", "command", "measured")
DOB_EDD = "model"

# The paper drag (30) on the Crazyflie's mass: what the simulation's plant uses (not an identified value).
PAPER_K_DRAG = 0.5 * 1.225 * 0.8 * 0.01425 / 0.029   # rho C_D A / (2 m) [1/m]


def pid_from_poles(w: float, zeta: float, p: float) -> tuple[float, float, float]:
    """(K_p, K_d, K_i) with s^3 + K_d s^2 + K_p s + K_i = (s^2 + 2 zeta w s + w^2)(s + p)."""
    return (w * w + 2 * zeta * w * p, 2 * zeta * w + p, w * w * p)


def pd_from_poles(w: float, zeta: float) -> tuple[float, float]:
    """(K_p, K_d) with s^2 + K_d s + K_p = s^2 + 2 zeta w s + w^2."""
    return (w * w, 2 * zeta * w)


def design() -> dict[str, list[float] | float]:
    """The crazyflie profile's gains (diagonals; x, y, z for position; roll, pitch, yaw for attitude), the limits
    derived from them, and the disturbance estimate."""
    kp, kd, ki = pid_from_poles(*POS_POLES)
    kpq, kdq = pd_from_poles(*ATT_POLES)
    kpy, kdy = pd_from_poles(*YAW_POLES)
    return {
        "kp_xi": [kp] * 3, "kd_xi": [kd] * 3, "ki_xi": [ki] * 3,
        "kp_q": [kpq, kpq, kpy], "kd_q": [kdq, kdq, kdy], "ki_q": list(KI_Q),
        "int_xi_max": [A_INT_MAX / ki] * 3, "int_xi_band": INT_XI_BAND, "tilt_max": TILT_MAX,
        "pos_err_max": POS_ERR_MAX, "dob_bw": DOB_BW, "dob_max": DOB_MAX,
    }


def gains_alone() -> dict[str, list[float] | float]:
    """design() with the disturbance estimate off (dob_bw = 0): the paper's laws with the profile's gains."""
    return {**design(), "dob_bw": 0.0}


def axis_gains(d: dict | None = None) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(position (K_p, K_d, K_i), attitude (K_p,q, K_d,q, K_i,q)) of the x axis (roll loop)."""
    d = d or design()
    return ((d["kp_xi"][0], d["kd_xi"][0], d["ki_xi"][0]), (d["kp_q"][0], d["kd_q"][0], d["ki_q"][0]))


def _check_edd(edd: str) -> None:
    if edd not in EDD_SOURCES:
        raise ValueError(f"edd must be one of {EDD_SOURCES}, not {edd!r}")


def _cascade(pos, att, tau_m: float, feedforward: bool = True, dob_bw: float = 0.0, edd: str = DOB_EDD,
             dob_frozen: bool = False):
    """Linear forms of the cascade for one horizontal axis.

    State z = [x, v, int e, q, q', int e_q, r] (r: the lagged q'' command), and d (the disturbance estimate)
    when dob_bw > 0; inputs xr, vr, ar, jr, sr (the reference and its derivatives); exogenous w (a disturbance
    acceleration acting on v: drag, push) and b (an error of the acceleration measurement: accelerometer noise or
    bias, g times a tilt-estimate error). Returns (rows of dz/dt over [state, inputs] with the lag state driven
    by the command u, the command u over [state, inputs, w, b], the columns of dz/dt over [w, b]).
    dob_frozen: the estimate at its clamp dob_max (constant: d' = 0, and the core's raw, clamped to the same
    range, equals d)."""
    _check_edd(edd)
    kp, kd, ki = pos
    kpq, kdq, kiq = att
    dob = dob_bw > 0
    n, m = (8 if dob else 7), 5
    Z = np.eye(n + m + 2)
    x, v, ie, q, qd, iq, r = (Z[k] for k in range(7))
    xr, vr, ar, jr, sr = (Z[n + k] for k in range(m))
    w, b = Z[n + m], Z[n + m + 1]
    e, ed = xr - x, vr - v
    fb = kp * e + kd * ed + ki * ie              # (20) feedback part
    acc = 2 * G * q + w                          # the plant's v' (hover, small angles)
    if dob:
        d = Z[7]
        raw = (acc + b) - 2 * G * q              # measured minus what the thrust along the measured axis explains
        dd = np.zeros(n + m + 2) if dob_frozen else dob_bw * (raw - d)   # d' of the first-order estimate
        a = ar + fb - d                          # (20) - d
        if edd == "measured":
            e2 = ar - (acc + b)
        elif edd == "command":
            e2 = ar - (a + raw)
        else:
            e2 = -fb
    else:
        d = dd = np.zeros(n + m + 2)
        a = ar + fb
        e2 = -fb                                 # model (23): xi_ddot = xi_ddot*
    ad_fb = kp * ed + kd * e2 + ki * e
    ad = jr + ad_fb - dd
    e3 = -ad_fb                                  # e''' from the model; d'' taken as 0
    add = sr + kp * e2 + kd * e3 + ki * ed
    s = 1.0 if feedforward else 0.0
    qr, qrd, qrdd = a / (2 * G), s * ad / (2 * G), s * add / (2 * G)
    u = qrdd + kpq * (qr - q) + kdq * (qrd - qd) + kiq * iq   # (27): commanded qv''
    M = np.zeros((n, n + m + 2))
    M[0], M[1], M[2], M[3], M[5] = v, acc, e, qd, qr - q
    if tau_m > 0:
        M[4], M[6] = r, (u - r) / tau_m
    else:
        M[4], M[6] = u, -r
    if dob:
        M[7] = dd
    return M[:, :n + m], u, M[:, n + m:]


def cascade_matrix(pos, att, tau_m: float, feedforward: bool = True, dob_bw: float = 0.0,
                   edd: str = DOB_EDD) -> np.ndarray:
    """State matrix of the linearised cascade for one horizontal axis (regulation, reference 0).

    State: x, v, int e, q, q', int e_q, r (the lagged q'' command; unused when tau_m = 0), and d when
    dob_bw > 0."""
    M = _cascade(pos, att, tau_m, feedforward, dob_bw, edd)[0]
    return M[:, :M.shape[0]]


def dc_realisation(pos, att, dob_bw: float = 0.0) -> float:
    """r: the fraction of a constant feedback acceleration that the attitude loop realises in the quasi-steady
    state of a constant disturbance, before the attitude integrator acts (FQC_RATES_ANALYTIC; see criterion
    (iv)): without the estimate r = 1 - (K_d,q K_d,xi - K_d,xi^2 + K_p,xi) / K_p,q; with it (dob_bw > 0, any
    EDD_SOURCES, the estimate not clamped) r = 1."""
    if dob_bw > 0:
        return 1.0
    kp, kd, _ = pos
    kpq, kdq = att[0], att[1]
    return 1.0 - (kdq * kd - kd * kd + kp) / kpq


def quasi_steady_tilt(pos, att, tau_m: float, dob_bw: float = 0.0, edd: str = DOB_EDD, w: float = 1.0,
                      b: float = 0.0, d_clamp: float | None = None) -> tuple[float, float]:
    """(q, q_r) in the quasi-steady state of the linear cascade (reference 0, the attitude integrator off) under
    a constant disturbance acceleration w and a constant error b of the acceleration measurement; d_clamp: the
    estimate held at that value (its clamp dob_max, below w + b)."""
    kpq, kdq = att[0], att[1]
    frozen = d_clamp is not None
    M, u, E = _cascade(pos, (kpq, kdq, 0.0), tau_m, True, dob_bw, edd, dob_frozen=frozen)
    n = M.shape[0]
    A, c = M[:, :n], E @ np.array([w, b])
    z = np.zeros(n)
    fixed = [5] + ([7] if frozen else [])        # the free attitude integrator; the held estimate
    if frozen:
        z[7] = d_clamp
    keep = [k for k in range(n) if k not in fixed]
    rhs = -(c[keep] + A[np.ix_(keep, fixed)] @ z[fixed])
    z[keep] = np.linalg.solve(A[np.ix_(keep, keep)], rhs)
    q = z[3]
    return float(q), float(q + A[5] @ z + c[5])      # row 5 is q_r - q


def bias_tilt_offset(pos, att, edd: str = DOB_EDD) -> float:
    """(q_r - q) / b [rad per m/s^2]: the quasi-steady offset between the commanded and the realised tilt
    (vector part) that a constant error b of the acceleration measurement leaves with the estimate on, until the
    attitude integrator takes it: (1 - r_0) / (2 g) with the measured e'' (r_0 = dc_realisation without the
    estimate), (1 - r_0) / (2 g r_0) with the commanded or the model's e''."""
    _check_edd(edd)
    r0 = dc_realisation(pos, att)
    return (1.0 - r0) / (2 * G) if edd == "measured" else (1.0 - r0) / (2 * G * r0)


def min_damping(pos, att, tau_m: float, feedforward: bool = True, dob_bw: float = 0.0,
                edd: str = DOB_EDD) -> tuple[float, float]:
    """(smallest damping ratio, largest real part in 1/s) of the cascade's poles."""
    return _damping(np.linalg.eigvals(cascade_matrix(pos, att, tau_m, feedforward, dob_bw, edd)))


def _damping(ev: np.ndarray) -> tuple[float, float]:
    ev = ev[np.abs(ev) > 1e-9]
    return float(np.min(-ev.real / np.abs(ev))), float(np.max(ev.real))


def attitude_loop_poles(kp: float, kd: float, tau_m: float) -> np.ndarray:
    """Poles of tau_m s^3 + s^2 + K_d s + K_p (PD attitude loop through a first-order motor lag)."""
    return np.roots([tau_m, 1.0, kd, kp]) if tau_m > 0 else np.roots([1.0, kd, kp])


def measured_edd_stiffness(pos, att) -> float:
    """K_p,q + K_d,q K_d,xi + K_p,xi - K_d,xi^2 = K_p,q (2 - r_0): the proportional gain the attitude loop has on
    q_r - q with the measured e'' in the analytic rates (the rates then feed back the tilt the vehicle has)."""
    kp, kd, _ = pos
    kpq, kdq = att[0], att[1]
    return kpq + kdq * kd + kp - kd * kd


W = np.logspace(-2, 3, 6000)   # rad/s, frequency grid of the margins


def loop_gain(pos, att, tau_m: float, w: np.ndarray = W, dob_bw: float = 0.0, edd: str = DOB_EDD) -> np.ndarray:
    """L(jw) of one horizontal axis, the loop broken at the motor input (negative-feedback convention: the
    closed loop is 1 + L = 0). tau_m > 0."""
    M, u, _ = _cascade(pos, att, tau_m, True, dob_bw, edd)
    n = M.shape[0]
    A = M[:, :n].copy()
    A[6] = 0.0
    A[6, 6] = -1.0 / tau_m                       # r' = (w_in - r) / tau_m, w_in the broken input
    B = np.zeros(n)
    B[6] = 1.0 / tau_m
    return _freq(A, B, u[:n], w)


def _freq(A, B, C, w, D=0.0):
    """-(C (jw - A)^-1 B + D), the loop gain of a state-space loop broken at its input B."""
    R = np.linalg.inv(1j * w[:, None, None] * np.eye(A.shape[0])[None] - A[None])
    return -((R @ B) @ C + D)


def _vertical(pos, tau_m: float, dob_bw: float = 0.0):
    """Linear forms of the vertical axis: z'' = T_act/m - g + w, T_act' = (T_cmd - T_act) / tau_m,
    T_cmd = m (g + a_c), a_c = a_r + PID (20) - d, d' = dob_bw (raw - d), raw = z''_meas - (T_cmd/m - g).

    State [z, z', int e, a_act = T_act/m - g] and d when dob_bw > 0; inputs zr, vr, ar; exogenous w (disturbance
    acceleration) and b (error of the measured z''). tau_m > 0. Returns (rows of dz/dt over [state, inputs]
    with the lag driven by the command, the command a_c over [state, inputs, w, b], the columns over [w, b])."""
    kp, kd, ki = pos
    dob = dob_bw > 0
    n, m = (5 if dob else 4), 3
    Z = np.eye(n + m + 2)
    z, vz, ie, aa = (Z[k] for k in range(4))
    zr, vr, ar = (Z[n + k] for k in range(m))
    w, b = Z[n + m], Z[n + m + 1]
    d = Z[4] if dob else np.zeros(n + m + 2)
    ac = ar + kp * (zr - z) + kd * (vr - vz) + ki * ie - d
    M = np.zeros((n, n + m + 2))
    M[0], M[1], M[2], M[3] = vz, aa + w, zr - z, (ac - aa) / tau_m
    if dob:
        raw = (aa + w + b) - ac                  # measured z'' minus what the commanded thrust explains
        M[4] = dob_bw * (raw - d)
    return M[:, :n + m], ac, M[:, n + m:]


def vertical_matrix(pos, tau_m: float, dob_bw: float = 0.0) -> np.ndarray:
    """State matrix of the vertical axis (regulation): z, z', int e, a_act, and d when dob_bw > 0."""
    M = _vertical(pos, tau_m, dob_bw)[0]
    return M[:, :M.shape[0]]


def vertical_min_damping(pos, tau_m: float, dob_bw: float = 0.0) -> tuple[float, float]:
    """(smallest damping ratio, largest real part in 1/s) of the vertical axis' poles."""
    return _damping(np.linalg.eigvals(vertical_matrix(pos, tau_m, dob_bw)))


def vertical_char_poly(pos, tau_m: float, dob_bw: float = 0.0) -> np.ndarray:
    """Characteristic polynomial of the vertical axis, derived by hand (coefficients, highest power first).
    Without the estimate: tau s^4 + s^3 + K_d s^2 + K_p s + K_i. With it, the inner loop (a_act, d) driven by
    v = a_r + PID has d' = dob_bw (a_act - v) (w = 0): the estimate integrates the error of the realised
    acceleration, and a_act = v (s + dob_bw) / (tau s^2 + s + dob_bw); closing z'' = a_act, v = -PID z gives
    s^3 (tau s^2 + s + dob_bw) + (s + dob_bw)(K_d s^2 + K_p s + K_i)."""
    kp, kd, ki = pos
    if dob_bw <= 0:
        return np.array([tau_m, 1.0, kd, kp, ki])
    bw = dob_bw
    return np.array([tau_m, 1.0, bw + kd, kp + bw * kd, ki + bw * kp, bw * ki])


def dob_inner_poly(tau_m: float, dob_bw: float) -> np.ndarray:
    """tau s^2 + s + dob_bw: the vertical estimate's loop around the motor lag (natural frequency
    sqrt(dob_bw / tau), damping 1 / (2 sqrt(dob_bw tau)))."""
    return np.array([tau_m, 1.0, dob_bw])


def z_loop_gain(pos, tau_m: float, w: np.ndarray = W, dob_bw: float = 0.0) -> np.ndarray:
    """L(jw) of the vertical axis, broken at the motor input (the controller keeps its own last thrust command
    for the estimate): PID (20) on z'' = (lagged commanded acceleration), with the estimate
    L = [(s + dob_bw)(K_d s^2 + K_p s + K_i) + dob_bw s^3] / [s^4 (tau s + 1)] (dob_bw = 0: the PID alone)."""
    kp, kd, ki = pos
    s = 1j * w
    return ((s + dob_bw) * (kd * s * s + kp * s + ki) + dob_bw * s**3) / (s**4 * (tau_m * s + 1.0))


def z_loop_gain_ss(pos, tau_m: float, w: np.ndarray = W, dob_bw: float = 0.0) -> np.ndarray:
    """z_loop_gain from the state model _vertical (an independent check of the closed form)."""
    M, ac, _ = _vertical(pos, tau_m, dob_bw)
    n = M.shape[0]
    A = M[:, :n].copy()
    A[3] = 0.0
    A[3, 3] = -1.0 / tau_m
    B = np.zeros(n)
    B[3] = 1.0 / tau_m
    return _freq(A, B, ac[:n], w)


def margins(L: np.ndarray, w: np.ndarray = W) -> dict[str, float]:
    """Modulus margin, phase margin [deg] and its crossover [rad/s], delay margin [s], upper and lower gain
    margins (factors by which the loop gain may rise or fall before instability; inf if none) of L(jw)."""
    mag = np.abs(L)
    out = {"modulus": float(np.min(np.abs(1.0 + L))), "phase_deg": np.inf, "crossover_rad_s": np.nan,
           "delay_s": np.inf, "gain_up": np.inf, "gain_down": np.inf}
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)))[0]:
        pm = float((np.degrees(np.angle(L[i])) + 360.0) % 360.0 - 180.0)
        if pm < out["phase_deg"]:
            out["phase_deg"], out["crossover_rad_s"] = pm, float(w[i])
        out["delay_s"] = min(out["delay_s"], np.radians(pm) / w[i])
    for i in np.nonzero(np.diff(np.sign(L.imag)))[0]:
        if L[i].real < 0:
            g = 1.0 / abs(L[i].real)
            if g > 1.0:
                out["gain_up"] = min(out["gain_up"], g)
            else:
                out["gain_down"] = min(out["gain_down"], 1.0 / g)
    return out


def _dob(d: dict | None) -> float:
    return float((d or design()).get("dob_bw", 0.0))


def horizontal_margins(tau_m: float, d: dict | None = None, edd: str = DOB_EDD) -> dict[str, float]:
    """margins() of the x axis with the gains and the estimate of d (default design(): the estimate on)."""
    pos, att = axis_gains(d)
    return margins(loop_gain(pos, att, tau_m, dob_bw=_dob(d), edd=edd))


def vertical_margins(tau_m: float, d: dict | None = None) -> dict[str, float]:
    d = d or design()
    return margins(z_loop_gain((d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2]), tau_m, dob_bw=_dob(d)))


def figure8_drag_rms(pos, att, tau_m: float, period: float = 4.0, k_drag: float = PAPER_K_DRAG,
                     feedforward_drag: bool = False, n: int = 1024, harmonics: int = 40, dob_bw: float = 0.0,
                     edd: str = DOB_EDD) -> float:
    """Linear prediction [m] of the periodic RMS position error (norm of x and y) on the figure-eight
    x = sin(2 pi t/T), y = 0.5 sin(4 pi t/T) with the drag -k_drag |v| v of the reference velocity as the
    disturbance (zero when it is fed forward: an exact cancellation; with the estimate on this presumes that the
    estimate sees only what the feed-forward leaves), through the cascade with a motor lag tau_m; the reference
    enters as in (20) and the analytic rates, so the inner loop's lag error is included."""
    t = np.arange(n) * period / n
    w0 = 2 * np.pi / period
    refs = (np.sin(w0 * t), 0.5 * np.sin(2 * w0 * t))
    vel = (w0 * np.cos(w0 * t), w0 * np.cos(2 * w0 * t))
    speed = np.hypot(*vel)
    M, _, E = _cascade(pos, att, tau_m, True, dob_bw, edd)
    ns = M.shape[0]
    A, Bref, dcol = M[:, :ns], M[:, ns:], E[:, 0]
    wk = w0 * np.arange(1, harmonics + 1)
    R = np.linalg.inv(1j * wk[:, None, None] * np.eye(ns)[None] - A[None])
    s = 1j * wk
    S = np.stack([np.ones_like(s), s, s**2, s**3, s**4], 1)
    total = 0.0
    for r, v in zip(refs, vel):
        X = np.fft.rfft(r)[1:harmonics + 1]
        D = np.zeros_like(X) if feedforward_drag else np.fft.rfft(-k_drag * speed * v)[1:harmonics + 1]
        u = (S * X[:, None]) @ Bref.T + dcol[None] * D[:, None]
        E_ = X - np.einsum("hj,hj->h", R[:, 0, :], u)
        total += 2.0 * np.sum(np.abs(E_) ** 2) / n**2     # Parseval over the harmonics
    return float(np.sqrt(total))


def acc_noise_feedthrough(pos, att, dob_bw: float, edd: str = DOB_EDD) -> float:
    """Direct gain [1/s^2 per m/s^2] from an error of the measured acceleration to the commanded qv'' (27), i.e.
    what reaches the torque unfiltered: -(K_d,q (K_d,xi + dob_bw) + K_p,xi - K_d,xi^2) / (2 g) with the measured
    or the commanded e'' (K_d,xi e'' in acc_dot and acc_ddot, d' = dob_bw (raw - d) in acc_dot),
    -K_d,q dob_bw / (2 g) with the model's; 0 without the estimate."""
    M, u, _ = _cascade(pos, att, TAU_NOMINAL, True, dob_bw, edd)
    return float(u[-1])


def acc_noise_rms(pos, att, tau_m: float, dob_bw: float, edd: str = DOB_EDD, sigma: float = 0.1,
                  dt: float = 0.01) -> dict[str, float]:
    """RMS responses to white noise of standard deviation sigma [m/s^2] on the measured acceleration, sampled
    every dt (flat spectrum up to pi/dt rad/s; the simulation's TYPICAL_NOISE has 0.1 m/s^2, read at 100 Hz):
    horizontal position x [m], tilt 2 q [rad] and commanded qv'' u [1/s^2]; vertical position z [m] and
    commanded acceleration a_c [m/s^2]."""
    wk = np.linspace(0.0, np.pi / dt, 20001)[1:]
    psd = sigma**2 * dt / np.pi                   # one-sided, per rad/s
    out = {}
    M, u, E = _cascade(pos, att, tau_m, True, dob_bw, edd)
    n = M.shape[0]
    R = np.linalg.inv(1j * wk[:, None, None] * np.eye(n)[None] - M[None, :, :n])
    X = R @ E[:, 1]                               # states per unit b
    U = X @ u[:n] + u[-1]
    for key, h in (("x", X[:, 0]), ("tilt", 2 * X[:, 3]), ("u", U)):
        out[key] = float(np.sqrt(np.trapezoid(np.abs(h) ** 2, wk) * psd))
    Mz, ac, Ez = _vertical((pos[0], pos[1], pos[2]), tau_m, dob_bw)
    nz = Mz.shape[0]
    Rz = np.linalg.inv(1j * wk[:, None, None] * np.eye(nz)[None] - Mz[None, :, :nz])
    Xz = Rz @ Ez[:, 1]
    for key, h in (("z", Xz[:, 0]), ("a_c", Xz @ ac[:nz] + ac[-1])):
        out[key] = float(np.sqrt(np.trapezoid(np.abs(h) ** 2, wk) * psd))
    return out


def table(d: dict | None = None) -> list[tuple[float, float, float, dict, dict]]:
    """(lag, min damping, max Re, horizontal margins, vertical margins) for 0-80 ms of motor lag, with the gains
    and the estimate of d (default design())."""
    d = d or design()
    pos, att = axis_gains(d)
    rows = []
    for tau in (0.002, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08):
        z, re = min_damping(pos, att, tau, dob_bw=_dob(d))
        rows.append((tau, z, re, horizontal_margins(tau, d), vertical_margins(tau, d)))
    return rows


def dob_table(edd: str = DOB_EDD, bws=DOB_BWS, lags=(TAU_NOMINAL, TAU_WORST)) -> list[dict]:
    """For each estimate bandwidth and motor lag: horizontal and vertical margins and damping, the figure-eight
    prediction, the noise feed-through, with the profile's gains."""
    d = design()
    pos, att = axis_gains(d)
    zpos = (d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2])
    rows = []
    for bw in bws:
        for tau in lags:
            rows.append({
                "dob_bw": bw, "tau_m": tau,
                "h": margins(loop_gain(pos, att, tau, dob_bw=bw, edd=edd)),
                "h_damping": min_damping(pos, att, tau, dob_bw=bw, edd=edd)[0],
                "v": margins(z_loop_gain(zpos, tau, dob_bw=bw)),
                "v_damping": vertical_min_damping(zpos, tau, bw)[0],
                "figure8_m": figure8_drag_rms(pos, att, tau, dob_bw=bw, edd=edd),
                "noise_u": acc_noise_feedthrough(pos, att, bw, edd) if bw > 0 else 0.0,
            })
    return rows


def _fmt_margins(h: dict) -> str:
    return f"{h['modulus']:7.3f} {h['phase_deg']:6.1f} {h['crossover_rad_s']:6.1f} {1e3 * h['delay_s']:6.1f}"


if __name__ == "__main__":
    for k, v in design().items():
        print(f"{k:12s} {v}")
    pos, att = axis_gains()
    print("position poles", np.round(np.roots([1.0, pos[1], pos[0], pos[2]]), 3),
          f"  steady realisation r = {dc_realisation(pos, att):.3f} (gains alone), "
          f"{dc_realisation(pos, att, DOB_BW):.3f} (with the estimate)")
    for label, d in (("gains alone (dob_bw = 0)", gains_alone()),
                     (f"with the estimate (dob_bw = {DOB_BW:g})", design())):
        print(label)
        print("motor lag [s]  min damping  max Re [1/s]  | horizontal: modulus  PM [deg] at [rad/s]  delay [ms]  "
              "GM down  | vertical: modulus  PM [deg]  delay [ms]")
        for tau, z, re, h, v in table(d):
            print(f"{tau:9.3f} {z:12.3f} {re:13.3f}   | {h['modulus']:15.3f} {h['phase_deg']:9.1f} "
                  f"{h['crossover_rad_s']:8.1f} {1e3 * h['delay_s']:11.1f} {h['gain_down']:8.2f}  | "
                  f"{v['modulus']:13.3f} {v['phase_deg']:9.1f} {1e3 * v['delay_s']:11.1f}")
    for edd in EDD_SOURCES:
        print(f"disturbance estimate, e'' of the rates: {edd}" + (" (the core)" if edd == DOB_EDD else ""))
        print("dob_bw  lag [ms] | horizontal: modulus  PM  at  delay [ms]  damping | vertical: modulus  PM  at  "
              "delay [ms]  damping | figure-8 [mm]  noise to qv'' [1/s^2 per m/s^2]")
        for r in dob_table(edd):
            print(f"{r['dob_bw']:6.0f} {1e3 * r['tau_m']:8.0f}  | {_fmt_margins(r['h'])} {r['h_damping']:8.3f} | "
                  f"{_fmt_margins(r['v'])} {r['v_damping']:8.3f} | {1e3 * r['figure8_m']:9.2f} {r['noise_u']:10.1f}")
    nz = acc_noise_rms(pos, att, TAU_NOMINAL, DOB_BW)
    print(f"0.1 m/s^2 white acceleration noise at 100 Hz, dob_bw {DOB_BW:g}, 20 ms: RMS x {1e3 * nz['x']:.2f} mm, "
          f"tilt {1e3 * nz['tilt']:.2f} mrad, qv'' command {nz['u']:.2f} 1/s^2, z {1e3 * nz['z']:.2f} mm, "
          f"a_c {nz['a_c']:.3f} m/s^2")
    print(f"quasi-steady q_r - q per m/s^2 of acceleration-measurement bias: {bias_tilt_offset(pos, att):.4f}; "
          f"measured e'' would make the attitude gain {measured_edd_stiffness(pos, att):.0f} (limit at 50 ms: "
          f"{att[1] / TAU_WORST:.0f})")
    for tau in (TAU_NOMINAL, TAU_WORST):
        print(f"figure-8 T = 4 s, paper drag, lag {1e3 * tau:.0f} ms, linear prediction: RMS "
              f"{1e3 * figure8_drag_rms(pos, att, tau):.1f} mm by gains alone, "
              f"{1e3 * figure8_drag_rms(pos, att, tau, dob_bw=DOB_BW):.1f} mm with the estimate, "
              f"{1e3 * figure8_drag_rms(pos, att, tau, feedforward_drag=True):.2f} mm with the drag feed-forward")
    print("Table 1 attitude loop, max Re of the poles [1/s] at lag 0, 2, 5, 10 ms:",
          [round(float(np.max(attitude_loop_poles(2000.0, 10.0, t).real)), 2) for t in (0.0, 0.002, 0.005, 0.01)])
