"""The linearised cascade of the crazyflie profile, analysed: the poles, the stability margins at the motor input,
the disturbance estimate's loops, the attitude layer's, and the linear predictions (the figure-eight's drag, the
accelerometer's noise) that vehicles/design.py chooses the gains by and tests/test_core_gains.py checks. The model
and the criteria are in vehicles/design.py's docstring.

Run `python -m flatquat.vehicles.loops` to print the tables.
"""
from __future__ import annotations

import numpy as np

from flatquat.vehicles.design import (ATT_POLES, CF_J, DOB_BW, DOB_BWS, DOB_EDD, EDD_SOURCES, G, INT_Q_TORQUE,
    PAPER_K_DRAG, TAU_NOMINAL, TAU_WORST, axis_gains, design, gains_alone, lead_of, old_attitude, pd_from_poles,
    worst_torque)


def _check_edd(edd: str) -> None:
    if edd not in EDD_SOURCES:
        raise ValueError(f"edd must be one of {EDD_SOURCES}, not {edd!r}")


def _cascade(pos, att, tau_m: float, feedforward: bool = True, dob_bw: float = 0.0, edd: str = DOB_EDD,
             dob_frozen: bool = False, lead: tuple | None = None, tdob_bw: float = 0.0):
    """Linear forms of the cascade for one horizontal axis.

    State z = [x, v, int e, q, q', int e_q, r] (r: the lagged q'' command), then d (the disturbance estimate)
    when dob_bw > 0, y (the lead's low pass) with a lead, and d_t (a rate-based torque estimate) when tdob_bw > 0;
    inputs xr, vr, ar, jr, sr (the reference and its derivatives); exogenous w (a disturbance acceleration acting on
    v: drag, push), b (an error of the acceleration measurement: accelerometer noise or bias, g times a
    tilt-estimate error) and c (a disturbance torque in units of q'', tau_d / (2 J), acting on q'). Returns (rows
    of dz/dt over [state, inputs] with the lag state driven by the command u, the command u over [state, inputs,
    w, b, c], the columns of dz/dt over [w, b, c]).
    dob_frozen: the estimate at its clamp dob_max (constant: d' = 0, and the core's raw, clamped to the same
    range, equals d).
    lead: (tau_l, alpha), the core's lead (design note 'Attitude layer') on the attitude feedback:
    u = u_ref + L(s) u_fb with u_ref = qr'' + K_p,q qr + K_d,q qr' (the reference part) and
    u_fb = -K_p,q q - K_d,q q' + K_i,q int e_q,
    L = (tau_l s + 1) / (alpha tau_l s + 1), y' = (u_fb - y) / (alpha tau_l), L u_fb = y + (u_fb - y) / alpha.
    The attitude integrator is the same in the chart and in the body frame here (at hover Q(qv) = 2 I).
    tdob_bw: the angular analogue of the acceleration feedback (not in the core; the comparison of the module
    docstring): d_t' = tdob_bw (raw_t - d_t) with raw_t the measured q'' minus the last command (no motor model,
    as the disturbance estimate uses the last thrust), and the command u - d_t."""
    _check_edd(edd)
    kp, kd, ki = pos
    kpq, kdq, kiq = att
    dob = dob_bw > 0
    il = 7 + int(dob)                           # index of y
    it = il + int(lead is not None)             # index of d_t
    n, m = it + int(tdob_bw > 0), 5
    N = n + m + 3
    Z = np.eye(N)
    x, v, ie, q, qd, iq, r = (Z[k] for k in range(7))
    xr, vr, ar, jr, sr = (Z[n + k] for k in range(m))
    w, b, cq = Z[n + m], Z[n + m + 1], Z[n + m + 2]
    e, ed = xr - x, vr - v
    fb = kp * e + kd * ed + ki * ie              # (20) feedback part
    acc = 2 * G * q + w                          # the plant's v' (hover, small angles)
    if dob:
        d = Z[7]
        raw = (acc + b) - 2 * G * q              # measured minus what the thrust along the measured axis explains
        dd = np.zeros(N) if dob_frozen else dob_bw * (raw - d)   # d' of the first-order estimate
        a = ar + fb - d                          # (20) - d
        if edd == "measured":
            e2 = ar - (acc + b)
        elif edd == "command":
            e2 = ar - (a + raw)
        else:
            e2 = -fb
    else:
        d = dd = np.zeros(N)
        a = ar + fb
        e2 = -fb                                 # model (23): xi_ddot = xi_ddot*
    ad_fb = kp * ed + kd * e2 + ki * e
    ad = jr + ad_fb - dd
    e3 = -ad_fb                                  # e''' from the model; d'' taken as 0
    add = sr + kp * e2 + kd * e3 + ki * ed
    s = 1.0 if feedforward else 0.0
    qr, qrd, qrdd = a / (2 * G), s * ad / (2 * G), s * add / (2 * G)
    u_fb = -kpq * q - kdq * qd + kiq * iq
    u = qrdd + kpq * qr + kdq * qrd + u_fb       # (27): commanded qv''
    M = np.zeros((n, N))
    M[0], M[1], M[2], M[3], M[5] = v, acc, e, qd, qr - q
    if lead is not None:
        tl, al = lead
        y = Z[il]
        M[il] = (u_fb - y) / (al * tl)
        u = u - u_fb + y + (u_fb - y) / al
    if tdob_bw > 0:
        dt_ = Z[it]
        u = u - dt_
        M[it] = tdob_bw * ((r + cq) - u - dt_)
    if tau_m > 0:
        M[4], M[6] = r + cq, (u - r) / tau_m
    else:
        M[4], M[6] = u + cq, -r
    if dob:
        M[7] = dd
    return M[:, :n + m], u, M[:, n + m:]


def cascade_matrix(pos, att, tau_m: float, feedforward: bool = True, dob_bw: float = 0.0,
                   edd: str = DOB_EDD, lead: tuple | None = None, tdob_bw: float = 0.0) -> np.ndarray:
    """State matrix of the linearised cascade for one horizontal axis (regulation, reference 0).

    State: x, v, int e, q, q', int e_q, r (the lagged q'' command; unused when tau_m = 0), d when dob_bw > 0,
    the lead's y with a lead, d_t when tdob_bw > 0 (_cascade)."""
    M = _cascade(pos, att, tau_m, feedforward, dob_bw, edd, lead=lead, tdob_bw=tdob_bw)[0]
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
                      b: float = 0.0, d_clamp: float | None = None, lead: tuple | None = None) -> tuple[float, float]:
    """(q, q_r) in the quasi-steady state of the linear cascade (reference 0, the attitude integrator off) under
    a constant disturbance acceleration w and a constant error b of the acceleration measurement; d_clamp: the
    estimate held at that value (its clamp dob_max, below w + b)."""
    kpq, kdq = att[0], att[1]
    frozen = d_clamp is not None
    M, u, E = _cascade(pos, (kpq, kdq, 0.0), tau_m, True, dob_bw, edd, dob_frozen=frozen, lead=lead)
    n = M.shape[0]
    A, c = M[:, :n], E[:, :2] @ np.array([w, b])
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
                edd: str = DOB_EDD, lead: tuple | None = None, tdob_bw: float = 0.0) -> tuple[float, float]:
    """(smallest damping ratio, largest real part in 1/s) of the cascade's poles."""
    return _damping(np.linalg.eigvals(cascade_matrix(pos, att, tau_m, feedforward, dob_bw, edd, lead, tdob_bw)))


def _damping(ev: np.ndarray) -> tuple[float, float]:
    ev = ev[np.abs(ev) > 1e-9]
    return float(np.min(-ev.real / np.abs(ev))), float(np.max(ev.real))


def attitude_loop_poles(kp: float, kd: float, tau_m: float) -> np.ndarray:
    """Poles of tau_m s^3 + s^2 + K_d s + K_p (PD attitude loop through a first-order motor lag)."""
    return np.roots([tau_m, 1.0, kd, kp]) if tau_m > 0 else np.roots([1.0, kd, kp])


def attitude_char_poly(kp: float, kd: float, ki: float, tau_m: float, lead: tuple | None = None) -> np.ndarray:
    """Characteristic polynomial of one attitude axis alone (the reference held, q'' = the lagged command): the
    PID of (27) with the lead L = (tau_l s + 1) / (alpha tau_l s + 1) on its feedback, through 1 / (tau_m s + 1):
    s^3 (tau_m s + 1)(alpha tau_l s + 1) + (tau_l s + 1)(K_d s^2 + K_p s + K_i)."""
    tl, al = lead if lead is not None else (0.0, 1.0)
    den = np.polymul([1.0, 0.0, 0.0, 0.0], np.polymul([tau_m, 1.0], [al * tl, 1.0]))
    return np.trim_zeros(np.polyadd(den, np.polymul([tl, 1.0], [kd, kp, ki])), "f")


def attitude_loop_gain(kp: float, kd: float, ki: float, tau_m: float, lead: tuple | None = None,
                       w: np.ndarray = None) -> np.ndarray:
    """L(jw) of one attitude axis alone, broken at the motor input: L (K_d s^2 + K_p s + K_i) / (s^3 (tau_m s + 1))."""
    w = W if w is None else w
    tl, al = lead if lead is not None else (0.0, 1.0)
    s = 1j * w
    return (tl * s + 1.0) / (al * tl * s + 1.0) * (kd * s * s + kp * s + ki) / (s**3 * (tau_m * s + 1.0))


def torque_step(pos, att, tau_m: float, torque: float, J: float = CF_J[0], lead: tuple | None = None,
                dob_bw: float = DOB_BW, tdob_bw: float = 0.0, t_end: float = 6.0, dt: float = 1e-3,
                band: float = 3e-3) -> dict:
    """A constant disturbance torque [N m] switched on at t = 0 on one horizontal axis of the linear cascade (hover,
    the reference held; the integrators start at 0, as at take-off): the largest attitude error 2 |q_r - q| [rad],
    the largest position error [m], the time after which the position error stays within `band` [s], and the
    attitude error left at t_end [rad]."""
    from scipy.linalg import expm
    M, _, E = _cascade(pos, att, tau_m, True, dob_bw, lead=lead, tdob_bw=tdob_bw)
    n = M.shape[0]
    A, bc = M[:, :n], E[:, 2] * torque / (2.0 * J)
    Ab = np.zeros((n + 1, n + 1))
    Ab[:n, :n], Ab[:n, n] = A, bc
    Eb = expm(Ab * dt)                           # exact zero-order-hold step (A may be singular)
    Ad, Bd = Eb[:n, :n], Eb[:n, n]
    z = np.zeros(n)
    ks = int(round(t_end / dt))
    X = np.empty((ks, n))
    for k in range(ks):
        z = Ad @ z + Bd
        X[k] = z
    att_err = 2.0 * np.abs(X @ M[5, :n])
    x = np.abs(X[:, 0])
    out = np.nonzero(x > band)[0]
    return {"peak_att_rad": float(att_err.max()), "peak_pos_m": float(x.max()),
            "settle_s": float((out[-1] + 1) * dt) if len(out) else 0.0, "final_att_rad": float(att_err[-1])}


def measured_edd_stiffness(pos, att) -> float:
    """K_p,q + K_d,q K_d,xi + K_p,xi - K_d,xi^2 = K_p,q (2 - r_0): the proportional gain the attitude loop has on
    q_r - q with the measured e'' in the analytic rates (the rates then feed back the tilt the vehicle has)."""
    kp, kd, _ = pos
    kpq, kdq = att[0], att[1]
    return kpq + kdq * kd + kp - kd * kd


W = np.logspace(-2, 3, 6000)   # rad/s, frequency grid of the margins


def loop_gain(pos, att, tau_m: float, w: np.ndarray = W, dob_bw: float = 0.0, edd: str = DOB_EDD,
              lead: tuple | None = None, tdob_bw: float = 0.0) -> np.ndarray:
    """L(jw) of one horizontal axis, the loop broken at the motor input (negative-feedback convention: the
    closed loop is 1 + L = 0). tau_m > 0."""
    M, u, _ = _cascade(pos, att, tau_m, True, dob_bw, edd, lead=lead, tdob_bw=tdob_bw)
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


def dob_of(d: dict | None) -> float:
    return float((d or design()).get("dob_bw", 0.0))


def horizontal_margins(tau_m: float, d: dict | None = None, edd: str = DOB_EDD) -> dict[str, float]:
    """margins() of the x axis with the gains, the estimate and the lead of d (default design())."""
    pos, att = axis_gains(d)
    return margins(loop_gain(pos, att, tau_m, dob_bw=dob_of(d), edd=edd, lead=lead_of(d)))


def horizontal_damping(tau_m: float, d: dict | None = None, edd: str = DOB_EDD) -> tuple[float, float]:
    """min_damping of the x axis with the gains, the estimate and the lead of d (default design())."""
    pos, att = axis_gains(d)
    return min_damping(pos, att, tau_m, dob_bw=dob_of(d), edd=edd, lead=lead_of(d))


def attitude_margins(axis: int, tau_m: float, d: dict | None = None) -> dict[str, float]:
    """margins() of one attitude axis alone (0 roll, 2 yaw) with the gains and the lead of d."""
    d = d or design()
    return margins(attitude_loop_gain(d["kp_q"][axis], d["kd_q"][axis], d["ki_q"][axis], tau_m, lead_of(d)))


def attitude_damping(axis: int, tau_m: float, d: dict | None = None) -> tuple[float, float]:
    """(smallest damping ratio, largest real part) of one attitude axis alone (attitude_char_poly)."""
    d = d or design()
    return _damping(np.roots(attitude_char_poly(d["kp_q"][axis], d["kd_q"][axis], d["ki_q"][axis], tau_m,
                                                lead_of(d))))


def vertical_margins(tau_m: float, d: dict | None = None) -> dict[str, float]:
    d = d or design()
    return margins(z_loop_gain((d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2]), tau_m, dob_bw=dob_of(d)))


def figure8_drag_rms(pos, att, tau_m: float, period: float = 4.0, k_drag: float = PAPER_K_DRAG,
                     feedforward_drag: bool = False, n: int = 1024, harmonics: int = 40, dob_bw: float = 0.0,
                     edd: str = DOB_EDD, lead: tuple | None = None) -> float:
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
    M, _, E = _cascade(pos, att, tau_m, True, dob_bw, edd, lead=lead)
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


def acc_noise_feedthrough(pos, att, dob_bw: float, edd: str = DOB_EDD, lead: tuple | None = None) -> float:
    """Direct gain [1/s^2 per m/s^2] from an error of the measured acceleration to the commanded qv'' (27), i.e.
    what reaches the torque unfiltered: -(K_d,q (K_d,xi + dob_bw) + K_p,xi - K_d,xi^2) / (2 g) with the measured
    or the commanded e'' (K_d,xi e'' in acc_dot and acc_ddot, d' = dob_bw (raw - d) in acc_dot),
    -K_d,q dob_bw / (2 g) with the model's; 0 without the estimate."""
    M, u, E = _cascade(pos, att, TAU_NOMINAL, True, dob_bw, edd, lead=lead)
    return float(u[-2])                           # the column of b (then c)


def acc_noise_rms(pos, att, tau_m: float, dob_bw: float, edd: str = DOB_EDD, sigma: float = 0.1,
                  dt: float = 0.01, lead: tuple | None = None) -> dict[str, float]:
    """RMS responses to white noise of standard deviation sigma [m/s^2] on the measured acceleration, sampled
    every dt (flat spectrum up to pi/dt rad/s; the simulation's TYPICAL_NOISE has 0.1 m/s^2, read at 100 Hz):
    horizontal position x [m], tilt 2 q [rad] and commanded qv'' u [1/s^2]; vertical position z [m] and
    commanded acceleration a_c [m/s^2]."""
    wk = np.linspace(0.0, np.pi / dt, 20001)[1:]
    psd = sigma**2 * dt / np.pi                   # one-sided, per rad/s
    out = {}
    M, u, E = _cascade(pos, att, tau_m, True, dob_bw, edd, lead=lead)
    n = M.shape[0]
    R = np.linalg.inv(1j * wk[:, None, None] * np.eye(n)[None] - M[None, :, :n])
    X = R @ E[:, 1]                               # states per unit b
    U = X @ u[:n] + u[-2]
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
        z, re = min_damping(pos, att, tau, dob_bw=dob_of(d), lead=lead_of(d))
        rows.append((tau, z, re, horizontal_margins(tau, d), vertical_margins(tau, d)))
    return rows


def dob_table(edd: str = DOB_EDD, bws=DOB_BWS, lags=(TAU_NOMINAL, TAU_WORST)) -> list[dict]:
    """For each estimate bandwidth and motor lag: horizontal and vertical margins and damping, the figure-eight
    prediction, the noise feed-through, with the profile's gains."""
    d = design()
    pos, att = axis_gains(d)
    ld = lead_of(d)
    zpos = (d["kp_xi"][2], d["kd_xi"][2], d["ki_xi"][2])
    rows = []
    for bw in bws:
        for tau in lags:
            rows.append({
                "dob_bw": bw, "tau_m": tau,
                "h": margins(loop_gain(pos, att, tau, dob_bw=bw, edd=edd, lead=ld)),
                "h_damping": min_damping(pos, att, tau, dob_bw=bw, edd=edd, lead=ld)[0],
                "v": margins(z_loop_gain(zpos, tau, dob_bw=bw)),
                "v_damping": vertical_min_damping(zpos, tau, bw)[0],
                "figure8_m": figure8_drag_rms(pos, att, tau, dob_bw=bw, edd=edd, lead=ld),
                "noise_u": acc_noise_feedthrough(pos, att, bw, edd, lead=ld) if bw > 0 else 0.0,
            })
    return rows


def attitude_table(lags=(TAU_NOMINAL, TAU_WORST)) -> list[dict]:
    """The attitude layers the module docstring compares, on the x axis with the profile's position gains and
    estimate: per layer its margins and smallest damping at each lag (cascade at the motor input) and the response
    to the worst steady torque switched on (torque_step at the nominal lag). Layers: the profile's; its gains
    without the lead; the earlier PD layer (old_attitude); a PD loop of the profile's bandwidth with the lead and a
    rate-based torque estimate instead of the integrator; the profile's with that estimate added."""
    d = design()
    pos = axis_gains(d)[0]
    ld = lead_of(d)
    prof = (d["kp_q"][0], d["kd_q"][0], d["ki_q"][0])
    old = axis_gains(old_attitude())[1]
    pd = pd_from_poles(*ATT_POLES[:2]) + (0.0,)
    layers = [("profile", prof, ld, 0.0), ("profile gains, no lead", prof, None, 0.0),
              ("earlier PD layer", old, None, 0.0)]
    layers += [(f"PD + lead + torque estimate {bw:g} rad/s", pd, ld, bw) for bw in (5.0, 10.0, 20.0)]
    layers += [(f"profile + torque estimate {bw:g} rad/s", prof, ld, bw) for bw in (5.0, 10.0, 20.0)]
    rows = []
    for name, att, lead, tb in layers:
        row = {"layer": name, "att": att, "lead": lead, "tdob_bw": tb}
        for tau in lags:
            row[tau] = (margins(loop_gain(pos, att, tau, dob_bw=dob_of(d), lead=lead, tdob_bw=tb)),
                        min_damping(pos, att, tau, dob_bw=dob_of(d), lead=lead, tdob_bw=tb))
        row["step"] = torque_step(pos, att, TAU_NOMINAL, worst_torque()[0], lead=lead, tdob_bw=tb)
        rows.append(row)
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
    ld = lead_of()
    print(f"worst steady torque at hover [mN m] {np.round(1e3 * np.array(worst_torque()), 3)}, at 0.33 N "
          f"{np.round(1e3 * np.array(worst_torque(0.33)), 3)}; integrator authority {1e3 * np.array(INT_Q_TORQUE)}")
    print("attitude layer | modulus / damping / delay [ms] at 20 ms | at 50 ms | worst-torque step: peak attitude "
          "error [deg], peak position error [mm], within 3 mm after [s]")
    for r in attitude_table():
        cells = [f"{r[t][0]['modulus']:.2f} / {r[t][1][0] if r[t][1][1] < 0 else -r[t][1][0]:.2f} / "
                 f"{1e3 * r[t][0]['delay_s']:.0f}" for t in (TAU_NOMINAL, TAU_WORST)]
        st = r["step"]
        print(f"{r['layer']:38s} | {cells[0]:18s} | {cells[1]:18s} | {np.degrees(st['peak_att_rad']):6.1f} "
              f"{1e3 * st['peak_pos_m']:7.0f} {st['settle_s']:6.2f}")
    for ax, name in ((0, "roll"), (2, "yaw")):
        print(f"{name} alone: " + ", ".join(
            f"{1e3 * t:.0f} ms modulus {attitude_margins(ax, t)['modulus']:.2f} damping {attitude_damping(ax, t)[0]:.2f}"
            for t in (TAU_NOMINAL, TAU_WORST)))
    nz = acc_noise_rms(pos, att, TAU_NOMINAL, DOB_BW, lead=ld)
    print(f"0.1 m/s^2 white acceleration noise at 100 Hz, dob_bw {DOB_BW:g}, 20 ms: RMS x {1e3 * nz['x']:.2f} mm, "
          f"tilt {1e3 * nz['tilt']:.2f} mrad, qv'' command {nz['u']:.2f} 1/s^2, z {1e3 * nz['z']:.2f} mm, "
          f"a_c {nz['a_c']:.3f} m/s^2")
    print(f"quasi-steady q_r - q per m/s^2 of acceleration-measurement bias: {bias_tilt_offset(pos, att):.4f}; "
          f"measured e'' would make the attitude gain {measured_edd_stiffness(pos, att):.0f} instead of {att[0]:.0f}")
    for tau in (TAU_NOMINAL, TAU_WORST):
        print(f"figure-8 T = 4 s, paper drag, lag {1e3 * tau:.0f} ms, linear prediction: RMS "
              f"{1e3 * figure8_drag_rms(pos, att, tau, lead=ld):.1f} mm by gains alone, "
              f"{1e3 * figure8_drag_rms(pos, att, tau, dob_bw=DOB_BW, lead=ld):.1f} mm with the estimate, "
              f"{1e3 * figure8_drag_rms(pos, att, tau, feedforward_drag=True, lead=ld):.2f} mm with the drag "
              "feed-forward")
    print("Table 1 attitude loop, max Re of the poles [1/s] at lag 0, 2, 5, 10 ms:",
          [round(float(np.max(attitude_loop_poles(2000.0, 10.0, t).real)), 2) for t in (0.0, 0.002, 0.005, 0.01)])
