"""How the crazyflie profile's gains and integrator limits (fq_controller.c, fqc_params_crazyflie) were chosen:
pole placement on the linearised cascade, checked for stability margins with a first-order motor lag of 20 ms
(nominal) and 50 ms (the worst case issue 3 asks for).

Run `python firmware_shim/core/gain_design.py` to print the tables; tests/test_core_gains.py checks that the C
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
the loop takes). The vertical axis is the position PID alone through the motor lag.

Criterion.
  (i)   at the nominal lag tau_m = 20 ms: modulus margin >= 0.5 and every closed-loop pole damped >= 0.45;
  (ii)  at tau_m = 50 ms: modulus margin >= 0.35 and every pole damped >= 0.25;
  (iii) the position integrator pole at >= 1 rad/s, so a constant disturbance (a 20 % mass error is 0.2 g on
        the vertical axis) is absorbed within a few seconds, not the ~20 s of a slow integrator;
  (iv)  steady realisation r >= 0.15 (dc_realisation below): with FQC_RATES_ANALYTIC the derivatives of the
        feedback terms come from the model (23), which is wrong under a constant disturbance d (a mass error,
        wind, drag at constant speed): the integrator holds a feedback acceleration -d, the model then predicts
        e'' = d, and the feed-forward rates it produces make the attitude loop realise only the fraction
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
  bandwidths above ~15 rad/s.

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

What gains alone cannot do (figure8_drag_rms; sim/studies.py measures it). The drag of the paper's model at the
benchmark's 2 m/s is ~1 m/s^2; feedback rejects it by 1/|s^2 + K_d s + K_p + K_i/s| at 1.6-3.1 rad/s, and the
motor lag bounds K_d and K_p. Under (i)-(iv) the best is ~60 mm RMS; even with the 50 ms requirement dropped
(margins at 20 ms only) the linear optimum is ~17 mm. The <= 10 mm of issue 4 needs the drag feed-forward
(k_drag of fqc_params_t) with a coefficient known to better than +-15 %, or a structure beyond the paper's laws
(acceleration feedback / disturbance observer).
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

# The paper drag (30) on the Crazyflie's mass: what the simulation's plant uses (not an identified value).
PAPER_K_DRAG = 0.5 * 1.225 * 0.8 * 0.01425 / 0.029   # rho C_D A / (2 m) [1/m]


def pid_from_poles(w: float, zeta: float, p: float) -> tuple[float, float, float]:
    """(K_p, K_d, K_i) with s^3 + K_d s^2 + K_p s + K_i = (s^2 + 2 zeta w s + w^2)(s + p)."""
    return (w * w + 2 * zeta * w * p, 2 * zeta * w + p, w * w * p)


def pd_from_poles(w: float, zeta: float) -> tuple[float, float]:
    """(K_p, K_d) with s^2 + K_d s + K_p = s^2 + 2 zeta w s + w^2."""
    return (w * w, 2 * zeta * w)


def design() -> dict[str, list[float] | float]:
    """The crazyflie profile's gains (diagonals; x, y, z for position; roll, pitch, yaw for attitude) and the
    limits derived from them."""
    kp, kd, ki = pid_from_poles(*POS_POLES)
    kpq, kdq = pd_from_poles(*ATT_POLES)
    kpy, kdy = pd_from_poles(*YAW_POLES)
    return {
        "kp_xi": [kp] * 3, "kd_xi": [kd] * 3, "ki_xi": [ki] * 3,
        "kp_q": [kpq, kpq, kpy], "kd_q": [kdq, kdq, kdy], "ki_q": list(KI_Q),
        "int_xi_max": [A_INT_MAX / ki] * 3, "int_xi_band": INT_XI_BAND, "tilt_max": TILT_MAX,
        "pos_err_max": POS_ERR_MAX,
    }


def axis_gains(d: dict | None = None) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(position (K_p, K_d, K_i), attitude (K_p,q, K_d,q, K_i,q)) of the x axis (roll loop)."""
    d = d or design()
    return ((d["kp_xi"][0], d["kd_xi"][0], d["ki_xi"][0]), (d["kp_q"][0], d["kd_q"][0], d["ki_q"][0]))


def _cascade(pos, att, tau_m: float, feedforward: bool = True):
    """Linear forms of the cascade for one horizontal axis.

    State z = [x, v, int e, q, q', int e_q, r] (r: the lagged q'' command), inputs xr, vr, ar, jr, sr (the
    reference and its derivatives). Returns (rows of dz/dt over [state, inputs] with the lag state driven by the
    command u, the command u, the disturbance column)."""
    kp, kd, ki = pos
    kpq, kdq, kiq = att
    n, m = 7, 5
    Z = np.eye(n + m)
    x, v, ie, q, qd, iq, r = (Z[k] for k in range(n))
    xr, vr, ar, jr, sr = (Z[n + k] for k in range(m))
    e, ed = xr - x, vr - v
    fb = kp * e + kd * ed + ki * ie              # (20) feedback part
    a = ar + fb
    edd = -fb                                    # model (23): xi_ddot = xi_ddot*
    ad_fb = kp * ed + kd * edd + ki * e
    ad = jr + ad_fb
    eddd = -ad_fb
    add = sr + kp * edd + kd * eddd + ki * ed
    s = 1.0 if feedforward else 0.0
    qr, qrd, qrdd = a / (2 * G), s * ad / (2 * G), s * add / (2 * G)
    u = qrdd + kpq * (qr - q) + kdq * (qrd - qd) + kiq * iq   # (27): commanded qv''
    M = np.zeros((n, n + m))
    M[0], M[1], M[2], M[3], M[5] = v, 2 * G * q, e, qd, qr - q
    if tau_m > 0:
        M[4], M[6] = r, (u - r) / tau_m
    else:
        M[4], M[6] = u, -r
    d = np.zeros(n)
    d[1] = 1.0                                   # a disturbance acceleration (drag, push) acts on v
    return M, u, d


def dc_realisation(pos, att) -> float:
    """r: the fraction of a constant feedback acceleration that the attitude loop realises in the quasi-steady
    state of a constant disturbance, before the attitude integrator acts (FQC_RATES_ANALYTIC; see criterion
    (iv)): r = 1 - (K_d,q K_d,xi - K_d,xi^2 + K_p,xi) / K_p,q."""
    kp, kd, _ = pos
    kpq, kdq = att[0], att[1]
    return 1.0 - (kdq * kd - kd * kd + kp) / kpq


def cascade_matrix(pos, att, tau_m: float, feedforward: bool = True) -> np.ndarray:
    """State matrix of the linearised cascade for one horizontal axis (regulation, reference 0).

    State: x, v, int e, q, q', int e_q, r (the lagged q'' command; unused when tau_m = 0)."""
    return _cascade(pos, att, tau_m, feedforward)[0][:, :7]


def min_damping(pos, att, tau_m: float, feedforward: bool = True) -> tuple[float, float]:
    """(smallest damping ratio, largest real part in 1/s) of the cascade's poles."""
    ev = np.linalg.eigvals(cascade_matrix(pos, att, tau_m, feedforward))
    ev = ev[np.abs(ev) > 1e-9]
    return float(np.min(-ev.real / np.abs(ev))), float(np.max(ev.real))


def attitude_loop_poles(kp: float, kd: float, tau_m: float) -> np.ndarray:
    """Poles of tau_m s^3 + s^2 + K_d s + K_p (PD attitude loop through a first-order motor lag)."""
    return np.roots([tau_m, 1.0, kd, kp]) if tau_m > 0 else np.roots([1.0, kd, kp])


W = np.logspace(-2, 3, 6000)   # rad/s, frequency grid of the margins


def loop_gain(pos, att, tau_m: float, w: np.ndarray = W) -> np.ndarray:
    """L(jw) of one horizontal axis, the loop broken at the motor input (negative-feedback convention: the
    closed loop is 1 + L = 0). tau_m > 0."""
    M, u, _ = _cascade(pos, att, tau_m)
    A = M[:, :7].copy()
    A[6] = 0.0
    A[6, 6] = -1.0 / tau_m                       # r' = (w_in - r) / tau_m, w_in the broken input
    B = np.zeros(7)
    B[6] = 1.0 / tau_m
    C = u[:7]
    R = np.linalg.inv(1j * w[:, None, None] * np.eye(7)[None] - A[None])
    return -(R @ B) @ C


def z_loop_gain(pos, tau_m: float, w: np.ndarray = W) -> np.ndarray:
    """L(jw) of the vertical axis: PID (20) on z'' = (lagged commanded acceleration), broken at the motor input."""
    kp, kd, ki = pos
    s = 1j * w
    return (kd * s + kp + ki / s) / (s * s * (tau_m * s + 1.0))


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


def horizontal_margins(tau_m: float, d: dict | None = None) -> dict[str, float]:
    pos, att = axis_gains(d)
    return margins(loop_gain(pos, att, tau_m))


def vertical_margins(tau_m: float, d: dict | None = None) -> dict[str, float]:
    d = d or design()
    return margins(z_loop_gain((d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2]), tau_m))


def figure8_drag_rms(pos, att, tau_m: float, period: float = 4.0, k_drag: float = PAPER_K_DRAG,
                     feedforward_drag: bool = False, n: int = 1024, harmonics: int = 40) -> float:
    """Linear prediction [m] of the periodic RMS position error (norm of x and y) on the figure-eight
    x = sin(2 pi t/T), y = 0.5 sin(4 pi t/T) with the drag -k_drag |v| v of the reference velocity as the
    disturbance (zero when it is fed forward), through the cascade with a motor lag tau_m; the reference enters
    as in (20) and the analytic rates, so the inner loop's lag error is included."""
    t = np.arange(n) * period / n
    w0 = 2 * np.pi / period
    refs = (np.sin(w0 * t), 0.5 * np.sin(2 * w0 * t))
    vel = (w0 * np.cos(w0 * t), w0 * np.cos(2 * w0 * t))
    speed = np.hypot(*vel)
    M, _, dcol = _cascade(pos, att, tau_m)
    A, Bref = M[:, :7], M[:, 7:]
    wk = w0 * np.arange(1, harmonics + 1)
    R = np.linalg.inv(1j * wk[:, None, None] * np.eye(7)[None] - A[None])
    s = 1j * wk
    S = np.stack([np.ones_like(s), s, s**2, s**3, s**4], 1)
    total = 0.0
    for r, v in zip(refs, vel):
        X = np.fft.rfft(r)[1:harmonics + 1]
        D = 0.0 if feedforward_drag else np.fft.rfft(-k_drag * speed * v)[1:harmonics + 1]
        u = (S * X[:, None]) @ Bref.T + dcol[None] * np.asarray(D)[..., None] if not feedforward_drag else \
            (S * X[:, None]) @ Bref.T
        E = X - np.einsum("hj,hj->h", R[:, 0, :], u)
        total += 2.0 * np.sum(np.abs(E) ** 2) / n**2     # Parseval over the harmonics
    return float(np.sqrt(total))


def table() -> list[tuple[float, float, float, dict, dict]]:
    """(lag, min damping, max Re, horizontal margins, vertical margins) for 0-80 ms of motor lag."""
    pos, att = axis_gains()
    rows = []
    for tau in (0.002, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08):
        z, re = min_damping(pos, att, tau)
        rows.append((tau, z, re, horizontal_margins(tau), vertical_margins(tau)))
    return rows


if __name__ == "__main__":
    for k, v in design().items():
        print(f"{k:12s} {v}")
    pos, att = axis_gains()
    print("position poles", np.round(np.roots([1.0, pos[1], pos[0], pos[2]]), 3),
          f"  steady realisation r = {dc_realisation(pos, att):.3f}")
    print("motor lag [s]  min damping  max Re [1/s]  | horizontal: modulus  PM [deg] at [rad/s]  delay [ms]  GM down"
          "  | vertical: modulus  PM [deg]  delay [ms]")
    for tau, z, re, h, v in table():
        print(f"{tau:9.3f} {z:12.3f} {re:13.3f}   | {h['modulus']:15.3f} {h['phase_deg']:9.1f} "
              f"{h['crossover_rad_s']:8.1f} {1e3 * h['delay_s']:11.1f} {h['gain_down']:8.2f}  | {v['modulus']:13.3f} "
              f"{v['phase_deg']:9.1f} {1e3 * v['delay_s']:11.1f}")
    for tau in (TAU_NOMINAL, TAU_WORST):
        print(f"figure-8 T = 4 s, paper drag, lag {1e3 * tau:.0f} ms, linear prediction: RMS "
              f"{1e3 * figure8_drag_rms(pos, att, tau):.1f} mm without, "
              f"{1e3 * figure8_drag_rms(pos, att, tau, feedforward_drag=True):.2f} mm with the drag feed-forward")
    print("Table 1 attitude loop, max Re of the poles [1/s] at lag 0, 2, 5, 10 ms:",
          [round(float(np.max(attitude_loop_poles(2000.0, 10.0, t).real)), 2) for t in (0.0, 0.002, 0.005, 0.01)])
