"""Quaternion kinematics of the paper, Section 2.1, eqs. (1)-(6) and (11), as exact SymPy expressions.

Conventions (the paper's, used everywhere inside flatquat): q = [q0, q1, q2, q3], scalar first, q0 >= 0;
qv = [q1, q2, q3] is the vector part and q0 = sqrt(1 - |qv|^2) (6). omega is the body angular rate in rad/s.

Every function builds and returns expressions; nothing is evaluated at import.
"""
from __future__ import annotations

import sympy as sp


def vec(*xs) -> sp.Matrix:
    """A column vector."""
    return sp.Matrix(list(xs))


def skew(v: sp.Matrix) -> sp.Matrix:
    """[v]x, so that skew(a) * b = a x b."""
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def q0_of(qv: sp.Matrix) -> sp.Expr:
    """(6): q0 = sqrt(1 - (q1^2 + q2^2 + q3^2)), the non-negative root of the unit norm (1)."""
    return sp.sqrt(1 - (qv[0] ** 2 + qv[1] ** 2 + qv[2] ** 2))


def rotation(q: sp.Matrix) -> sp.Matrix:
    """(2): rotation matrix from body to world frame."""
    q0, q1, q2, q3 = q
    return sp.Matrix([
        [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q0 * q2 + q1 * q3)],
        [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
        [2 * (q1 * q3 - q0 * q2), 2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1**2 + q2**2)],
    ])


def quat_mul(p: sp.Matrix, q: sp.Matrix) -> sp.Matrix:
    """The quaternion (Hamilton) product p (x) q used in (3), scalar first."""
    p0, pv = p[0], sp.Matrix(p[1:4])
    q0, qv = q[0], sp.Matrix(q[1:4])
    s = p0 * q0 - pv.dot(qv)
    v = p0 * qv + q0 * pv + pv.cross(qv)
    return sp.Matrix([s, v[0], v[1], v[2]])


def kinematics(q: sp.Matrix, omega: sp.Matrix) -> sp.Matrix:
    """(3): q_dot = 1/2 q (x) [0, omega]."""
    return sp.Rational(1, 2) * quat_mul(q, sp.Matrix([0, omega[0], omega[1], omega[2]]))


def inverse_kinematics_matrix(q: sp.Matrix) -> sp.Matrix:
    """The 4x4 matrix of (4): [0, omega] = 2 M(q) q_dot."""
    q0, q1, q2, q3 = q
    return sp.Matrix([
        [q0, q1, q2, q3],
        [-q1, q0, q3, -q2],
        [-q2, -q3, q0, q1],
        [-q3, q2, -q1, q0],
    ])


def Q(qv: sp.Matrix, q0: sp.Expr | None = None) -> sp.Matrix:
    """(4)-(6): the 3x3 matrix with omega = Q(qv) qv_dot.

    Derived, not typed in: the last three rows of (4) give omega as a function of q_dot; q0_dot follows from
    differentiating (1) (q0 q0_dot + qv . qv_dot = 0), and Q is the Jacobian of omega w.r.t. qv_dot.
    Closed form: Q = 2 (q0 I + qv qv^T / q0 - [qv]x).
    `q0` may be given as a symbol (for proofs modulo (1)); by default it is (6).
    """
    if q0 is None:
        q0 = q0_of(qv)
    qd = sp.Matrix(sp.symbols("_qd1:4"))
    q0_dot = -(qv.dot(qd)) / q0
    M = inverse_kinematics_matrix(sp.Matrix([q0, qv[0], qv[1], qv[2]]))
    omega_hat = 2 * M * sp.Matrix([q0_dot, qd[0], qd[1], qd[2]])
    omega = sp.Matrix(omega_hat[1:4])
    return sp.Matrix(3, 3, lambda i, j: sp.expand(omega[i]).coeff(qd[j]))


def Q_inv(qv: sp.Matrix, q0: sp.Expr | None = None) -> sp.Matrix:
    """Closed-form inverse of Q: qv_dot = Q^-1 omega = 1/2 (q0 I + [qv]x) omega.

    It is the vector part of (3); tests/test_symbolic_proofs.py proves Q^-1 Q = I modulo (1).
    """
    if q0 is None:
        q0 = q0_of(qv)
    return sp.Rational(1, 2) * (q0 * sp.eye(3) + skew(qv))


def dq_term(qv: sp.Matrix, qv_dot: sp.Matrix, q0: sp.Expr | None = None) -> sp.Matrix:
    """(18)/(26): D_q[Q(qv) qv_dot] qv_dot, the Jacobian of Q(qv) qv_dot w.r.t. qv (qv_dot held) times qv_dot.

    Literal form; `dq_term_from_rate` is the equivalent cheap form used at run time.
    """
    if q0 is not None:
        raise ValueError("dq_term differentiates through q0(qv); pass q0=None")
    v = sp.Matrix(sp.symbols("_v1:4"))          # qv_dot held fixed while differentiating w.r.t. qv
    w = Q(qv) * v
    return (w.jacobian(qv) * v).xreplace(dict(zip(v, qv_dot)))


def dq_term_from_rate(qv: sp.Matrix, omega: sp.Matrix, q0: sp.Expr | None = None) -> sp.Matrix:
    """D_q[Q(qv) qv_dot] qv_dot = qv |omega|^2 / (2 q0) with omega = Q(qv) qv_dot (proven in the tests)."""
    if q0 is None:
        q0 = q0_of(qv)
    return qv * (omega.dot(omega) / (2 * q0))


def euler(q: sp.Matrix) -> sp.Matrix:
    """(11): roll, pitch, yaw in rad; the paper's arctan of a ratio is written as atan2 (full range).

    The arcsin argument is clipped to [-1, 1] so that a quaternion rounded slightly off the unit sphere still
    gives a finite pitch (a departure from (11) only outside its domain).
    """
    q0, q1, q2, q3 = q
    s = 2 * (q0 * q2 - q1 * q3)
    return sp.Matrix([
        sp.atan2(2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1**2 + q2**2)),
        sp.asin(sp.Max(-1, sp.Min(1, s))),
        sp.atan2(2 * (q0 * q3 + q1 * q2), 1 - 2 * (q2**2 + q3**2)),
    ])
