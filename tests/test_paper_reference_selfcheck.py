"""Self-consistency checks of tests/paper_reference.py against the paper's own
identities, at seeded random points (tilt <= 70 deg, yaw within +-150 deg,
accelerations up to 3 g)."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np
import pytest

import paper_reference as pr

G = 9.81
M = pr.PAPER_PARAMS["m"]
JD = np.array([pr.PAPER_PARAMS["Jx"], pr.PAPER_PARAMS["Jy"], pr.PAPER_PARAMS["Jz"]])
GAINS = pr.PAPER_GAINS
N = 200  # random samples per test

TILT_MAX = np.deg2rad(70.0)
YAW_MAX = np.deg2rad(150.0)


# ----------------------------------------------------------------- helpers
def axis_quat(axis, angle):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate(([np.cos(angle / 2)], np.sin(angle / 2) * axis))


def random_attitude(rng):
    """q = q_z(yaw) (x) q_n(tilt), n horizontal: tilt <= 70 deg, |yaw| <= 150 deg,
    q0 = cos(yaw/2) cos(tilt/2) > 0."""
    yaw = rng.uniform(-YAW_MAX, YAW_MAX)
    tilt = rng.uniform(0.0, TILT_MAX)
    beta = rng.uniform(0.0, 2 * np.pi)
    q = pr.quat_mul(axis_quat([0, 0, 1], yaw),
                    axis_quat([np.cos(beta), np.sin(beta), 0.0], tilt))
    assert q[0] > 0
    return q


def random_acc(rng):
    """Commanded acceleration (gravity excluded), |acc| <= 3 g, thrust
    direction a = acc + g e_z tilted at most 70 deg; plus a feasible q3
    = sin(yaw/2) cos(tilt/2), |yaw| <= 150 deg."""
    while True:
        d = rng.normal(size=3)
        acc = d / np.linalg.norm(d) * 3 * G * rng.uniform(0, 1) ** (1 / 3)
        a = acc + np.array([0, 0, G])
        na = np.linalg.norm(a)
        if na < 0.05 * G:
            continue
        tilt = np.arccos(np.clip(a[2] / na, -1, 1))
        if tilt <= TILT_MAX:
            break
    yaw = rng.uniform(-YAW_MAX, YAW_MAX)
    q3 = np.sin(yaw / 2) * np.cos(tilt / 2)
    return acc, q3


def rel_err(x, ref, floor=1e-12):
    x = np.asarray(x)
    ref = np.asarray(ref)
    return np.max(np.abs(x - ref)) / max(np.max(np.abs(ref)), floor)


def Rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


# ------------------------------------------------------- (2), (3), (11)
def test_rotation_is_hamilton_rotation():
    rng = np.random.default_rng(1)
    for _ in range(N):
        q = random_attitude(rng)
        R = pr.rotation(q)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert np.isclose(np.linalg.det(R), 1.0, atol=1e-14)
        v = rng.normal(size=3)
        rv = pr.quat_mul(pr.quat_mul(q, np.concatenate(([0.0], v))), pr.quat_conj(q))
        assert abs(rv[0]) < 1e-14
        assert np.allclose(R @ v, rv[1:], atol=1e-14)


def test_rotation_and_euler_zyx():
    rng = np.random.default_rng(2)
    for _ in range(N):
        phi, theta = rng.uniform(-np.deg2rad(60), np.deg2rad(60), size=2)
        psi = rng.uniform(-YAW_MAX, YAW_MAX)
        q = pr.quat_mul(pr.quat_mul(axis_quat([0, 0, 1], psi), axis_quat([0, 1, 0], theta)),
                        axis_quat([1, 0, 0], phi))
        assert np.allclose(pr.rotation(q), Rz(psi) @ Ry(theta) @ Rx(phi), atol=1e-14)
        assert np.allclose(pr.euler(q), [phi, theta, psi], atol=1e-12)


# ------------------------------------------------------- (7)/(9), (8)/(10), (29)-(30)
def test_translational_dynamics_eq9_equals_eq7():
    rng = np.random.default_rng(3)
    for _ in range(N):
        q = random_attitude(rng)
        T = rng.uniform(0, 4 * M * G)
        acc = pr.translational_dynamics(q, T, M, G)
        ref = np.array([0, 0, -G]) + pr.rotation(q) @ np.array([0, 0, 1.0]) * T / M  # (7)
        assert np.allclose(acc, ref, atol=1e-12)


def test_drag():
    q = np.array([1.0, 0, 0, 0])
    drag = {k: pr.PAPER_PARAMS[k] for k in ("rho", "CD", "A")}
    v = np.array([1.0, -2.0, 0.5])
    acc = pr.translational_dynamics(q, M * G, M, G, vel=v, drag=drag)
    F = -0.5 * 1.225 * 0.8 * 0.01425 * np.linalg.norm(v) * v
    assert np.allclose(acc, F / M, atol=1e-14)
    assert np.allclose(pr.translational_dynamics(q, M * G, M, G), 0, atol=1e-15)


def test_rotational_dynamics_eq10_equals_eq8():
    rng = np.random.default_rng(4)
    for _ in range(N):
        w = rng.normal(size=3) * 5
        tau = rng.normal(size=3) * 1e-2
        wd = pr.rotational_dynamics(w, tau, JD)
        assert np.allclose(JD * wd + np.cross(w, JD * w), tau, atol=1e-15)


# ------------------------------------------------------- (4)-(6)
def test_Q_matches_quaternion_kinematics():
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(N):
        q = random_attitude(rng)
        qv = q[1:]
        assert np.isclose(pr.q0_of(qv), q[0], atol=1e-15)
        # forward: omega -> q_dot by (3); Q maps its vector part back to omega
        w = rng.normal(size=3) * 5
        qd = pr.quat_kinematics(q, w)
        assert np.isclose(qd[0], -np.dot(qv, qd[1:]) / q[0], atol=1e-12)
        worst = max(worst, rel_err(pr.Q(qv) @ qd[1:], w))
        # inverse relation (4): [0, omega] = 2 q* (x) q_dot with q0_dot from (1)
        qvd = rng.normal(size=3)
        qdot = np.concatenate(([-np.dot(qv, qvd) / q[0]], qvd))
        lhs = 2 * pr.quat_mul(pr.quat_conj(q), qdot)
        assert abs(lhs[0]) < 1e-12
        worst = max(worst, rel_err(pr.Q(qv) @ qvd, lhs[1:]))
        # Q_inv Q = I
        assert np.allclose(pr.Q_inv(qv) @ pr.Q(qv), np.eye(3), atol=1e-12)
    assert worst < 1e-12


def test_dq_term_vs_finite_differences():
    rng = np.random.default_rng(6)
    for _ in range(50):
        qv = random_attitude(rng)[1:]
        qvd = rng.normal(size=3)
        # Jacobian by central differences
        h = 1e-6
        jac = np.column_stack([(pr.Q(qv + h * e) @ qvd - pr.Q(qv - h * e) @ qvd) / (2 * h)
                               for e in np.eye(3)])
        assert rel_err(pr.dq_term(qv, qvd), jac @ qvd) < 1e-7
    # along a motion: d/dt [Q(qv(t)) qv_dot(t)] = Q qv_ddot + D_q[Q qv_dot] qv_dot
    for _ in range(20):
        qv0 = random_attitude(rng)[1:]
        c1, c2 = rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.3
        qv_t = lambda t: qv0 + c1 * t + c2 * t**2
        qvd_t = lambda t: c1 + 2 * c2 * t
        w_t = lambda t: pr.Q(qv_t(t)) @ qvd_t(t)
        h = 1e-5
        wdot_fd = (w_t(h) - w_t(-h)) / (2 * h)
        wdot = pr.Q(qv0) @ (2 * c2) + pr.dq_term(qv0, c1)
        assert rel_err(wdot, wdot_fd) < 1e-7


# ------------------------------------------------------- flat map (16)-(17), App. A
def test_flat_map_satisfies_A1():
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(N):
        acc, q3 = random_acc(rng)
        q, T = pr.flat_map(acc, q3, M, G)
        assert q[0] >= 0 and q[3] == q3
        assert np.isclose(np.dot(q, q), 1.0, atol=1e-14)                     # (A.1d)
        assert np.isclose(T, M * np.linalg.norm(acc + [0, 0, G]), rtol=1e-14)  # (A.3)
        worst = max(worst, rel_err(pr.translational_dynamics(q, T, M, G), acc, 1.0))  # (A.1a-c)
        # (A.6) residual
        A6 = np.array([[q[3], q[0]], [-q[0], q[3]]]) @ q[1:3]
        assert np.allclose(A6, M / (2 * T) * acc[:2], atol=1e-14)
    assert worst < 1e-13


def test_flat_map_recovers_attitude():
    rng = np.random.default_rng(8)
    for _ in range(N):
        q = random_attitude(rng)
        T = M * G * rng.uniform(0.3, 3.0)
        acc = pr.translational_dynamics(q, T, M, G)
        q_fm, T_fm = pr.flat_map(acc, q[3], M, G)
        assert np.allclose(q_fm, q, atol=1e-13)
        assert np.isclose(T_fm, T, rtol=1e-13)


def test_flat_map_yaw_only_and_euler():
    for psi in np.deg2rad([-150, -45, 0, 30, 150]):
        q, T = pr.flat_map([0, 0, 0], np.sin(psi / 2), M, G)
        assert np.allclose(q, [np.cos(psi / 2), 0, 0, np.sin(psi / 2)], atol=1e-15)
        assert np.allclose(pr.euler(q), [0, 0, psi], atol=1e-14)
        assert np.isclose(T, M * G)


def test_flat_map_domain_errors():
    with pytest.raises(ValueError):
        pr.flat_map([0, 0, -G], 0.0, M, G)          # |a| = 0
    with pytest.raises(ValueError):
        pr.flat_map([0, 0, -2 * G], 0.0, M, G)      # a straight down
    with pytest.raises(ValueError):
        pr.flat_map([G, 0, 0], 0.95, M, G)          # radicand of (A.5) < 0
    with pytest.raises(ValueError):
        pr.flat_map_rates([0, 0, -G], [0, 0, 0], [0, 0, 0], 0, 0, 0, G)


def _poly_path(rng):
    acc0, q30 = random_acc(rng)
    a1, a2, a3 = (rng.normal(size=3) * G for _ in range(3))
    b1, b2, b3 = rng.normal(size=3) * 0.3
    acc_t = lambda t: acc0 + a1 * t + a2 * t**2 + a3 * t**3
    accd_t = lambda t: a1 + 2 * a2 * t + 3 * a3 * t**2
    q3_t = lambda t: q30 + b1 * t + b2 * t**2 + b3 * t**3
    q3d_t = lambda t: b1 + 2 * b2 * t + 3 * b3 * t**2
    return acc0, q30, (a1, 2 * a2), (b1, 2 * b2), acc_t, accd_t, q3_t, q3d_t


def test_flat_map_rates_vs_central_differences():
    rng = np.random.default_rng(9)
    worst1 = worst2 = 0.0
    for _ in range(N):
        acc0, q30, (ad, add), (qd, qdd), acc_t, _, q3_t, _ = _poly_path(rng)
        v1, v2 = pr.flat_map_rates(acc0, ad, add, q30, qd, qdd, G)
        f = lambda t: pr.flat_map(acc_t(t), q3_t(t), M, G)[0][1:]
        # fourth-order central differences
        h = 1e-3
        f2p, fp, f0, fm, f2m = f(2 * h), f(h), f(0.0), f(-h), f(-2 * h)
        d1 = (-f2p + 8 * fp - 8 * fm + f2m) / (12 * h)
        d2 = (-f2p + 16 * fp - 30 * f0 + 16 * fm - f2m) / (12 * h**2)
        assert v1[2] == qd and v2[2] == qdd
        worst1 = max(worst1, rel_err(v1, d1, 1e-3))
        worst2 = max(worst2, rel_err(v2, d2, 1e-3))
    assert worst1 < 1e-5 and worst2 < 1e-5


def test_flat_map_rates_vs_complex_step():
    """Machine-precision check: qv_dot against the complex step of the flat map
    along the path, qv_ddot against the complex step of the jet's first
    derivative along the path (uses only the first-order jet rules)."""
    rng = np.random.default_rng(10)
    h = 1e-30
    worst1 = worst2 = 0.0
    for _ in range(N):
        acc0, q30, (ad, add), (qd, qdd), acc_t, accd_t, q3_t, q3d_t = _poly_path(rng)
        v1, v2 = pr.flat_map_rates(acc0, ad, add, q30, qd, qdd, G)
        tc = 1j * h
        ac, q3c = acc_t(tc), q3_t(tc)
        _, c1, c2, _, _ = pr._flat_core(ac[0], ac[1], ac[2], q3c, G)
        cs1 = np.array([c1.imag, c2.imag]) / h
        adc, q3dc = accd_t(tc), q3d_t(tc)
        jets = [pr.Jet(ac[i], adc[i], 0.0) for i in range(3)]
        _, j1, j2, _, _ = pr._flat_core(jets[0], jets[1], jets[2], pr.Jet(q3c, q3dc, 0.0), G)
        cs2 = np.array([j1.d1.imag, j2.d1.imag]) / h
        worst1 = max(worst1, rel_err(v1[:2], cs1, 1e-3))
        worst2 = max(worst2, rel_err(v2[:2], cs2, 1e-3))
    assert worst1 < 1e-12 and worst2 < 1e-12


# ------------------------------------------------------- (20), (26)-(27)
def test_position_law():
    e, ed, ei, ar = (np.array([1.0, -2.0, 3.0]) * k for k in (1, 2, 3, 4))
    out = pr.position_law(e, ed, ei, ar, GAINS["Kp_xi"], GAINS["Kd_xi"], GAINS["Ki_xi"])
    assert np.allclose(out, ar + 60 * e + 6 * ed + 0.1 * ei)


def test_ctc_linearises_attitude_dynamics():
    """tau from (26) in (10) gives qv_ddot = tau' exactly, where qv_ddot is
    obtained by differentiating qv_dot = Q^-1(qv) omega along the motion."""
    rng = np.random.default_rng(11)
    kp, kd, ki = GAINS["Kp_q"], GAINS["Kd_q"], GAINS["Ki_q"]
    worst = 0.0
    for _ in range(N):
        qv = random_attitude(rng)[1:]
        qv_ref = random_attitude(rng)[1:]
        w = rng.normal(size=3) * 3
        qr_d, qr_dd, ie = rng.normal(size=3), rng.normal(size=3) * 10, rng.normal(size=3) * 0.1
        tau = pr.ctc_torque(qv, w, qv_ref, qr_d, qr_dd, ie, kp, kd, ki, JD)
        wdot = pr.rotational_dynamics(w, tau, JD)
        qvd = pr.Q_inv(qv) @ w
        qvdd = pr.Q_inv(qv) @ (wdot - pr.dq_term(qv, qvd))
        tau_p = qr_dd + kp * (qv_ref - qv) + kd * (qr_d - qvd) + ki * ie   # (27)
        worst = max(worst, rel_err(qvdd, tau_p))
    assert worst < 1e-9


def test_ctc_closed_loop_simulation_matches_linear_error_dynamics():
    """Integrate the full nonlinear loop (3) + (10) + (26)-(27) with the 4-D
    quaternion, and in parallel the linear error dynamics (21)-type
    e'' + Kd e' + Kp e + Ki int e = 0, e = qv_r - qv (constant reference)."""
    rng = np.random.default_rng(12)
    kp, kd, ki = GAINS["Kp_q"], GAINS["Kd_q"], GAINS["Ki_q"]
    q_ref = random_attitude(rng)
    qv_ref = q_ref[1:]
    q = q_ref + np.concatenate(([0.0], rng.normal(size=3) * 0.03))
    q[0] = 0.0
    q[0] = np.sqrt(1 - np.dot(q[1:], q[1:]))
    w = rng.normal(size=3) * 0.5
    z = np.zeros(3)
    zero = np.zeros(3)

    def f_nl(s):
        q, w, z = s[:4], s[4:7], s[7:]
        qv = q[1:]
        tau = pr.ctc_torque(qv, w, qv_ref, zero, zero, z, kp, kd, ki, JD)
        return np.concatenate((pr.quat_kinematics(q, w), pr.rotational_dynamics(w, tau, JD),
                               qv_ref - qv))

    def f_lin(s):
        e, ed, z = s[:3], s[3:6], s[6:]
        return np.concatenate((ed, -(kp * e + kd * ed + ki * z), e))

    def rk4(f, s, dt):
        k1 = f(s)
        k2 = f(s + dt / 2 * k1)
        k3 = f(s + dt / 2 * k2)
        k4 = f(s + dt * k3)
        return s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    s_nl = np.concatenate((q, w, z))
    s_lin = np.concatenate((qv_ref - q[1:], -pr.Q_inv(q[1:]) @ w, z))
    dt = 1e-3
    worst = 0.0
    for _ in range(300):
        s_nl = rk4(f_nl, s_nl, dt)
        s_lin = rk4(f_lin, s_lin, dt)
        worst = max(worst, np.max(np.abs((qv_ref - s_nl[1:4]) - s_lin[:3])))
    print("closed-loop sim: worst |e_nl - e_lin| =", worst)
    assert worst < 1e-8
    assert abs(np.dot(s_nl[:4], s_nl[:4]) - 1) < 1e-8
