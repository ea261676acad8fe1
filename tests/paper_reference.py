"""Independent plain-NumPy transcription of the paper
"Trajectory Tracking for a Multicopter under a Quaternion Representation"
(shared/paper/trajectory-tracking-multicopter-quaternion.md, beside the repository).

Purpose: a reference implementation, derived from the paper text alone, used by
the test-suite to cross-check generated code.  No symbolic maths: everything is
either a literal transcription of an equation or a numerical method that is
exact to rounding (complex step, Taylor jets, numerical matrix inverse).

Conventions
-----------
* quaternion q = [q0, q1, q2, q3], scalar first, q0 >= 0, unit norm (1);
  qv = [q1, q2, q3] is the "vector part" the paper calls bold q.
* Hamilton product.  With it, (3) q_dot = 1/2 q (x) [0, omega] (omega in the
  body frame) is exactly consistent with the explicit inverse (4) and with the
  body->world rotation matrix (2) (R v = vec(q (x) [0, v] (x) q*)).
* SI units; gravity g > 0 acts along -z (7); all 3x3 matrices are numpy arrays;
  diagonal gain / inertia matrices are passed as 3-vectors of their diagonals.
"""

import numpy as np

__all__ = [
    "rotation", "quat_mul", "quat_conj", "quat_kinematics", "q0_of", "Q",
    "Q_inv", "dq_term", "euler", "flat_map", "flat_map_rates",
    "position_law", "ctc_torque", "translational_dynamics",
    "rotational_dynamics", "Jet", "PAPER_PARAMS", "PAPER_GAINS", "G_DEFAULT",
]

# --------------------------------------------------------------------------
# Constants
# --------------------------------------------------------------------------
# Section 4.1, simulation model parameters (transcribed literally; note the
# inertia values are those printed in the paper, they are large for a 25 g
# Crazyflie but that is what the paper uses).
PAPER_PARAMS = {
    "m": 0.025,        # [kg]      mass
    "Jx": 4.856e-3,    # [kg m^2]  inertia about body x
    "Jy": 4.856e-3,    # [kg m^2]  inertia about body y
    "Jz": 8.801e-3,    # [kg m^2]  inertia about body z
    "CD": 0.8,         # [-]       drag coefficient, (30)
    "rho": 1.225,      # [kg/m^3]  air density, (30)
    "A": 0.01425,      # [m^2]     cross-section, (30)
}

# The paper never states a numerical value for g; this is NOT from the paper.
G_DEFAULT = 9.81       # [m/s^2]

# Table 1, control gains for the simulation (diagonals of the gain matrices).
PAPER_GAINS = {
    "Kp_xi": np.array([60.0, 60.0, 60.0]),        # [s^-2] position P, (20)
    "Kd_xi": np.array([6.0, 6.0, 6.0]),           # [s^-1] position D, (20)
    "Ki_xi": np.array([0.1, 0.1, 0.1]),           # [s^-3] position I, (20)
    "Kp_q": np.array([2000.0, 2000.0, 2000.0]),   # [s^-2] attitude P, (27)
    "Kd_q": np.array([10.0, 10.0, 10.0]),         # [s^-1] attitude D, (27)
    "Ki_q": np.array([10.0, 10.0, 5.0]),          # [s^-3] attitude I, (27)
}


# --------------------------------------------------------------------------
# Quaternion kinematics, Section 2.1
# --------------------------------------------------------------------------
def rotation(q):
    """Rotation matrix R (body -> world) of the unit quaternion q, eq. (2)."""
    q0, q1, q2, q3 = np.asarray(q)
    return np.array([                                                # (2)
        [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q0 * q2 + q1 * q3)],
        [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
        [2 * (q1 * q3 - q0 * q2), 2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1**2 + q2**2)],
    ])


def quat_mul(p, q):
    """Hamilton product p (x) q (the product used in (3); consistent with (4)).

    scalar: p0 q0 - pv.qv ; vector: p0 qv + q0 pv + pv x qv
    """
    p = np.asarray(p)
    q = np.asarray(q)
    p0, pv = p[0], p[1:]
    q0, qv = q[0], q[1:]
    s = p0 * q0 - np.dot(pv, qv)
    v = p0 * qv + q0 * pv + np.cross(pv, qv)
    return np.concatenate(([s], v))


def quat_conj(q):
    """Quaternion conjugate q* = [q0, -qv] (inverse of a unit quaternion)."""
    q = np.asarray(q)
    return np.concatenate(([q[0]], -q[1:]))


def quat_kinematics(q, omega):
    """q_dot = 1/2 q (x) [0, omega], eq. (3) (omega = body angular rate)."""
    omega_hat = np.concatenate(([0.0], np.asarray(omega)))           # (3)
    return 0.5 * quat_mul(q, omega_hat)                              # (3)


def q0_of(qv):
    """Scalar part from the vector part, q0 = sqrt(1 - |qv|^2), eq. (6).

    Works for complex input (no abs / conj), which the complex step needs.
    """
    qv = np.asarray(qv)
    rad = 1 - (qv[0] ** 2 + qv[1] ** 2 + qv[2] ** 2)                 # (6)
    if not np.iscomplexobj(rad) and rad < 0:
        raise ValueError("|qv| > 1: no real q0 in (6)")
    return np.sqrt(rad)                                              # (6)


def _M4(q0, q1, q2, q3):
    """The 4x4 matrix of eq. (4): [0; omega] = 2 M(q) q_dot."""
    return np.array([                                                # (4)
        [q0, q1, q2, q3],
        [-q1, q0, q3, -q2],
        [-q2, -q3, q0, q1],
        [-q3, q2, -q1, q0],
    ])


def Q(qv):
    """3x3 matrix Q(qv) of eq. (5), omega = Q(qv) qv_dot.

    Built literally from (4) with q0 eliminated through (6): differentiating
    the unit norm (1) gives q0_dot = -(qv . qv_dot)/q0, i.e.
    q_dot = L qv_dot with L = [-qv^T/q0 ; I3] (4x3).  Then
    [0; omega] = 2 M(q) L qv_dot, whose first row is identically zero and
    whose last three rows are Q.  Works with complex qv (complex step).
    """
    qv = np.asarray(qv)
    if not np.iscomplexobj(qv):
        qv = qv.astype(float)
    q0 = q0_of(qv)                                                   # (6)
    M = _M4(q0, qv[0], qv[1], qv[2])                                 # (4)
    L = np.vstack((-qv[np.newaxis, :] / q0, np.eye(3, dtype=qv.dtype)))
    full = 2 * M @ L                                                 # (4)+(6)
    return full[1:, :]                                               # (5)


def Q_inv(qv):
    """Numerical inverse of Q(qv) (deliberately independent of a closed form)."""
    return np.linalg.inv(Q(qv))


def dq_term(qv, qv_dot, h=1e-30):
    """D_q[Q(q) q_dot] q_dot of (18)/(26).

    Jacobian with respect to qv of the vector Q(qv) qv_dot (qv_dot held
    fixed), multiplied by qv_dot.  Jacobian by the complex-step method:
    column k = Im(Q(qv + i h e_k) qv_dot) / h  (exact to rounding).
    """
    qv = np.asarray(qv, dtype=float)
    qv_dot = np.asarray(qv_dot, dtype=float)
    jac = np.empty((3, 3))
    for k in range(3):
        qc = qv.astype(complex)
        qc[k] += 1j * h
        jac[:, k] = np.imag(Q(qc) @ qv_dot) / h
    return jac @ qv_dot                                              # (18),(26)


def euler(q):
    """[roll, pitch, yaw] in rad from the quaternion, eq. (11)."""
    q0, q1, q2, q3 = np.asarray(q)
    phi = np.arctan2(2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1**2 + q2**2))      # (11)
    theta = np.arcsin(np.clip(2 * (q0 * q2 - q1 * q3), -1.0, 1.0))           # (11)
    psi = np.arctan2(2 * (q0 * q3 + q1 * q2), 1 - 2 * (q2**2 + q3**2))      # (11)
    return np.array([phi, theta, psi])


# --------------------------------------------------------------------------
# Flat map, Section 2.3 / Appendix A
# --------------------------------------------------------------------------
def _sqrt(x):
    return x.sqrt() if isinstance(x, Jet) else np.sqrt(x)


def _flat_core(xdd, ydd, zdd, q3, g):
    """Appendix A formulas, pure arithmetic (works on floats, complex, Jets).

    Returns (q0, q1, q2, q3, norm_a) with norm_a = |[xdd, ydd, zdd + g]|,
    so T = m * norm_a.
    """
    az = zdd + g
    norm_a = _sqrt(xdd * xdd + ydd * ydd + az * az)                  # (A.3)/m
    # (A.5): q0 = 1/sqrt(2) * sqrt((zdd+g)/|a| - 2 q3^2 + 1)
    q0 = _sqrt(az / norm_a - 2 * q3 * q3 + 1) * (1 / np.sqrt(2.0))    # (A.5)
    # (A.7): [q1; q2] = m/(2T) * 1/(q0^2+q3^2) * [[q3, -q0], [q0, q3]] [xdd; ydd]
    # which is the inverse of the 2x2 matrix of (A.6); m/(2T) = 1/(2|a|).
    k = 1 / (2 * norm_a * (q0 * q0 + q3 * q3))                       # (A.7)
    q1 = k * (q3 * xdd - q0 * ydd)                                   # (A.7)
    q2 = k * (q0 * xdd + q3 * ydd)                                   # (A.7)
    return q0, q1, q2, q3, norm_a


def _check_flat_domain(acc, q3, g):
    xdd, ydd, zdd = (float(v) for v in acc)
    az = zdd + g
    norm_a = np.sqrt(xdd**2 + ydd**2 + az**2)
    if not norm_a > 0.0:
        raise ValueError("flat map undefined: |a| = 0 (free fall, T = 0)")
    if az + norm_a <= 1e-12 * norm_a:
        # q0^2 + q3^2 = (1 + az/|a|)/2 = 0 -> the 2x2 system (A.6) is singular
        raise ValueError("flat map undefined: thrust direction points straight down")
    rad = az / norm_a - 2 * q3**2 + 1                                # (A.5)
    if rad < 0:
        raise ValueError("flat map undefined: radicand of (A.5) negative "
                         "(q3^2 > (1 + (zdd+g)/|a|)/2)")


def flat_map(acc, q3, mass, g):
    """Flat map (16)-(17): (acc = [xdd, ydd, zdd], q3) -> (q (4,), T).

    acc is the commanded acceleration WITHOUT gravity (g > 0, gravity along
    -z as in (7)/(9)).  T from (A.3), q0 from (A.5), [q1, q2] from (A.7) (the
    solution of the 2x2 linear system (A.6)), q3 passed through.
    Raises ValueError outside the real domain.
    """
    acc = np.asarray(acc, dtype=float)
    q3 = float(q3)
    _check_flat_domain(acc, q3, g)
    q0, q1, q2, q3, norm_a = _flat_core(acc[0], acc[1], acc[2], q3, g)
    T = mass * norm_a                                                # (17),(A.3)
    return np.array([q0, q1, q2, q3]), T


class Jet:
    """Second-order Taylor jet: (value v, first derivative d1, second d2)
    of a scalar function of time.  Supports +, -, *, /, unary -, sqrt.
    Plain scalars are treated as constants.  Works with complex values too.
    """

    __slots__ = ("v", "d1", "d2")

    def __init__(self, v, d1=0.0, d2=0.0):
        self.v, self.d1, self.d2 = v, d1, d2

    @staticmethod
    def _lift(x):
        return x if isinstance(x, Jet) else Jet(x, 0.0, 0.0)

    def __add__(self, o):
        o = Jet._lift(o)
        return Jet(self.v + o.v, self.d1 + o.d1, self.d2 + o.d2)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.v, -self.d1, -self.d2)

    def __sub__(self, o):
        return self + (-Jet._lift(o))

    def __rsub__(self, o):
        return Jet._lift(o) + (-self)

    def __mul__(self, o):
        o = Jet._lift(o)
        # (uv)' = u'v + uv' ; (uv)'' = u''v + 2u'v' + uv''
        return Jet(self.v * o.v,
                   self.d1 * o.v + self.v * o.d1,
                   self.d2 * o.v + 2 * self.d1 * o.d1 + self.v * o.d2)

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = Jet._lift(o)
        w = self.v / o.v
        w1 = (self.d1 - w * o.d1) / o.v
        w2 = (self.d2 - 2 * w1 * o.d1 - w * o.d2) / o.v
        return Jet(w, w1, w2)

    def __rtruediv__(self, o):
        return Jet._lift(o) / self

    def sqrt(self):
        s = np.sqrt(self.v)
        s1 = self.d1 / (2 * s)                  # 2 s s' = u'
        s2 = (self.d2 - 2 * s1 * s1) / (2 * s)  # 2 s'^2 + 2 s s'' = u''
        return Jet(s, s1, s2)

    def __repr__(self):
        return f"Jet({self.v!r}, {self.d1!r}, {self.d2!r})"


def flat_map_rates(acc, acc_dot, acc_ddot, q3, q3_dot, q3_ddot, g):
    """First and second time derivatives of the reference vector part
    [q1, q2, q3] of the flat map (16), when acc(t) = [xdd, ydd, zdd](t) and
    q3(t) move with the given first and second time derivatives.

    Computed by evaluating exactly the same Appendix-A formulas as flat_map on
    second-order Taylor jets (forward-mode automatic differentiation), hence
    exact to rounding.  Mass is irrelevant (T cancels in q).
    Returns (qv_dot (3,), qv_ddot (3,)).
    """
    acc = np.asarray(acc, dtype=float)
    acc_dot = np.asarray(acc_dot, dtype=float)
    acc_ddot = np.asarray(acc_ddot, dtype=float)
    _check_flat_domain(acc, float(q3), g)
    jx = Jet(acc[0], acc_dot[0], acc_ddot[0])
    jy = Jet(acc[1], acc_dot[1], acc_ddot[1])
    jz = Jet(acc[2], acc_dot[2], acc_ddot[2])
    j3 = Jet(float(q3), float(q3_dot), float(q3_ddot))
    _, j1, j2, j3, _ = _flat_core(jx, jy, jz, j3, g)
    qv_dot = np.array([j1.d1, j2.d1, j3.d1], dtype=float)
    qv_ddot = np.array([j1.d2, j2.d2, j3.d2], dtype=float)
    return qv_dot, qv_ddot


# --------------------------------------------------------------------------
# Controllers, Section 3
# --------------------------------------------------------------------------
def position_law(pos_err, vel_err, int_err, acc_ref, kp, kd, ki):
    """Feedback-linearising position corrective term, eq. (20):
    xi_ddot* = xi_ddot_r + Kp eps + Kd eps_dot + Ki int(eps),
    eps = xi_r - xi; gains are the diagonals (3-vectors)."""
    return (np.asarray(acc_ref, dtype=float)
            + np.asarray(kp) * np.asarray(pos_err)
            + np.asarray(kd) * np.asarray(vel_err)
            + np.asarray(ki) * np.asarray(int_err))                  # (20)


def ctc_torque(qv, omega, qv_ref, qv_ref_dot, qv_ref_ddot, int_err, kp, kd, ki, J):
    """Computed-torque attitude law (26)-(27) in the paper's general form.

    qv_dot = Q(qv)^-1 omega (measured body rate as quaternion rate, from (5));
    tau' = qv_r_ddot + Kp (qv_r - qv) + Kd (qv_r_dot - qv_dot) + Ki int_err  (27)
    (the paper prints "K_dq q_dot_q"; read as Kd times the derivative of the
    error eps_q = qv_r - qv);
    tau = J Q tau' + J D_q[Q qv_dot] qv_dot + (Q qv_dot) x (J Q qv_dot)        (26)
    """
    qv = np.asarray(qv, dtype=float)
    J = np.asarray(J, dtype=float)
    Qm = Q(qv)                                                       # (5)
    qv_dot = Q_inv(qv) @ np.asarray(omega, dtype=float)              # (5)
    tau_p = (np.asarray(qv_ref_ddot, dtype=float)
             + np.asarray(kp) * (np.asarray(qv_ref) - qv)
             + np.asarray(kd) * (np.asarray(qv_ref_dot) - qv_dot)
             + np.asarray(ki) * np.asarray(int_err))                 # (27)
    w = Qm @ qv_dot                                                  # (5)
    return (J * (Qm @ tau_p)
            + J * dq_term(qv, qv_dot)
            + np.cross(w, J * w))                                    # (26)


# --------------------------------------------------------------------------
# Plant, Section 2.2 and 4.1
# --------------------------------------------------------------------------
def translational_dynamics(q, T, mass, g, vel=None, drag=None):
    """xi_ddot from (9) (equivalently (7)); with vel and drag={rho, CD, A}
    the drag force (29)-(30) F_D = -1/2 rho CD A |v| v is added."""
    q0, q1, q2, q3 = np.asarray(q, dtype=float)
    acc = np.array([0.0, 0.0, -g]) + (T / mass) * np.array([         # (9)
        2 * (q0 * q2 + q1 * q3),
        2 * (q2 * q3 - q0 * q1),
        q0**2 - q1**2 - q2**2 + q3**2,
    ])
    if drag is not None and vel is not None:
        v = np.asarray(vel, dtype=float)
        F_D = -0.5 * drag["rho"] * drag["CD"] * drag["A"] * np.linalg.norm(v) * v  # (30)
        acc = acc + F_D / mass                                       # (29)
    return acc


def rotational_dynamics(omega, tau, J):
    """omega_dot from eq. (10) (Euler's equation (8), J diagonal 3-vector)."""
    wx, wy, wz = np.asarray(omega, dtype=float)
    Jx, Jy, Jz = np.asarray(J, dtype=float)
    tx, ty, tz = np.asarray(tau, dtype=float)
    return np.array([
        (Jy - Jz) / Jx * wy * wz + tx / Jx,                          # (10)
        (Jz - Jx) / Jy * wz * wx + ty / Jy,                          # (10)
        (Jx - Jy) / Jz * wx * wy + tz / Jz,                          # (10)
    ])
