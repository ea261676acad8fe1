"""How the crazyflie profile's gains (fq_controller.c, fqc_params_crazyflie) were chosen: pole placement on the
linearised cascade, checked for a first-order motor lag of up to 50 ms.

Run `python firmware_shim/core/gain_design.py` to print the table; tests/test_core_gains.py checks that the C
profile holds exactly these gains and that the claims below hold.

Model (one horizontal axis, small angles, hover). Through the flat map (16) a horizontal acceleration a needs
qv ~ a / (2 g), and the CTC law (26)-(27) with Q(qv) ~ 2 I makes the attitude error obey
    e_q'' + K_d,q e_q' + K_p,q e_q + K_i,q int e_q = 0        (e_q = qv_r - qv)
when the torque acts at once. The motors are a first-order lag 1/(tau_m s + 1) between the commanded and the
applied torque. The position law (20) closes
    e'' + K_d,xi e' + K_p,xi e + K_i,xi int e = (disturbance from e_q).
The feed-forward qv_r', qv_r'' come from the default rate source (FQC_RATES_ANALYTIC: derivatives of (20) with
the model's acceleration (23)).

Choice.
  Position: characteristic polynomial (s^2 + 2 zeta w s + w^2)(s + p) with w = 2.5 rad/s, zeta = 0.9 and an
  integrator pole p = 0.3 rad/s. The integrator integrates the error clamped to +-int_xi_band = 5 cm, so that a
  large initial error does not wind it up (without the band a 0.2 m step overshot by 35 % in the closed-loop
  simulation, with it by 11 %); int_xi_max = 2 m s lets it cancel a 35 % thrust error.
  Attitude (roll, pitch): s^2 + 2 zeta w s + w^2 with w = 9 rad/s, zeta = 0.9, 3.6 times the position bandwidth
  (Remark 2 of the paper asks the attitude error to converge faster than the position error). A motor lag
  tau_m adds the pole -1/tau_m; the loop tau_m s^3 + s^2 + K_d s + K_p is stable for K_p < K_d / tau_m, and the
  bandwidth 9 rad/s is the largest that keeps the cascade's smallest damping ratio near 0.45 at tau_m = 50 ms
  while staying >= 0.88 up to 20 ms. Table 1's K_p,q = 2000, K_d,q = 10 (damping 0.11) violate K_p < K_d/tau_m
  for any lag above 5 ms.
  Yaw: w = 5 rad/s, zeta = 0.9 (the yaw torque authority is 5 times smaller than roll/pitch).
  Attitude integrators: K_i,q = 1 (roll, pitch), 0.5 (yaw) 1/s^3: slow, for a torque bias (unequal motors);
  K_i,q = 5 doubled the overshoot after a 0.2 m step (the rates of FQC_RATES_ANALYTIC make the attitude error
  dynamics autonomous, and their integrator tail feeds straight into the position).
  Limits: the closed-loop tests fly the paper's trajectory, a 720 deg spin and a disturbed start with motors of
  0.12 N and the firmware's power distribution, without the motor cap acting on the trajectory.
"""
from __future__ import annotations

import numpy as np

G = 9.81  # m/s^2


def pid_from_poles(w: float, zeta: float, p: float) -> tuple[float, float, float]:
    """(K_p, K_d, K_i) with s^3 + K_d s^2 + K_p s + K_i = (s^2 + 2 zeta w s + w^2)(s + p)."""
    return (w * w + 2 * zeta * w * p, 2 * zeta * w + p, w * w * p)


def pd_from_poles(w: float, zeta: float) -> tuple[float, float]:
    """(K_p, K_d) with s^2 + K_d s + K_p = s^2 + 2 zeta w s + w^2."""
    return (w * w, 2 * zeta * w)


def design() -> dict[str, list[float]]:
    """The crazyflie profile's gains (diagonals; x, y, z for position; roll, pitch, yaw for attitude)."""
    kp, kd, ki = pid_from_poles(2.5, 0.9, 0.3)
    kpq, kdq = pd_from_poles(9.0, 0.9)
    kpy, kdy = pd_from_poles(5.0, 0.9)
    return {
        "kp_xi": [kp] * 3, "kd_xi": [kd] * 3, "ki_xi": [ki] * 3,
        "kp_q": [kpq, kpq, kpy], "kd_q": [kdq, kdq, kdy], "ki_q": [1.0, 1.0, 0.5],
    }


def cascade_matrix(pos: tuple[float, float, float], att: tuple[float, float, float], tau_m: float,
                   feedforward: bool = True) -> np.ndarray:
    """State matrix of the linearised cascade for one horizontal axis.

    State: x, v, int e, q, q', int e_q, r (the lagged q'' command; unused when tau_m = 0).
    """
    kp, kd, ki = pos
    kpq, kdq, kiq = att
    n = 7
    X = np.eye(n)
    x, v, ie, q, qd, iq, r = (X[k] for k in range(n))
    e, ed = -x, -v                               # regulation: reference 0
    a = kp * e + kd * ed + ki * ie               # (20) feedback part
    edd = -a                                     # model (23)
    ad = kp * ed + kd * edd + ki * e
    eddd = -ad
    add = kp * edd + kd * eddd + ki * ed
    s = 1.0 if feedforward else 0.0
    qr, qrd, qrdd = a / (2 * G), s * ad / (2 * G), s * add / (2 * G)
    u = qrdd + kpq * (qr - q) + kdq * (qrd - qd) + kiq * iq   # (27): commanded qv''
    A = np.zeros((n, n))
    A[0], A[1], A[2], A[3] = v, 2 * G * q, e, qd
    if tau_m > 0:
        A[4], A[6] = r, (u - r) / tau_m
    else:
        A[4], A[6] = u, -r
    A[5] = qr - q
    return A


def min_damping(pos, att, tau_m: float, feedforward: bool = True) -> tuple[float, float]:
    """(smallest damping ratio, largest real part in 1/s) of the cascade's poles."""
    ev = np.linalg.eigvals(cascade_matrix(pos, att, tau_m, feedforward))
    ev = ev[np.abs(ev) > 1e-9]
    return float(np.min(-ev.real / np.abs(ev))), float(np.max(ev.real))


def attitude_loop_poles(kp: float, kd: float, tau_m: float) -> np.ndarray:
    """Poles of tau_m s^3 + s^2 + K_d s + K_p (PD attitude loop through a first-order motor lag)."""
    return np.roots([tau_m, 1.0, kd, kp]) if tau_m > 0 else np.roots([1.0, kd, kp])


def table() -> list[tuple[float, float, float]]:
    d = design()
    pos = (d["kp_xi"][0], d["kd_xi"][0], d["ki_xi"][0])
    att = (d["kp_q"][0], d["kd_q"][0], d["ki_q"][0])
    return [(tau, *min_damping(pos, att, tau)) for tau in (0.0, 0.01, 0.02, 0.03, 0.04, 0.05)]


if __name__ == "__main__":
    for k, v in design().items():
        print(f"{k:6s} {v}")
    print("motor lag [s]   min damping   max Re [1/s]")
    for tau, z, re in table():
        print(f"{tau:10.3f} {z:13.3f} {re:14.3f}")
    print("Table 1 attitude loop, max Re of the poles [1/s] at lag 0, 2, 5, 10 ms:",
          [round(float(np.max(attitude_loop_poles(2000.0, 10.0, t).real)), 2) for t in (0.0, 0.002, 0.005, 0.01)])
