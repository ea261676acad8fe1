"""Symbolic proofs of the paper's identities, on the very expressions the generator exports.

Each identity is reduced to exactly zero. Square roots are handled by naming them (N = |a|, S = sqrt of the
(A.5) radicand, P = q0) and reducing polynomials modulo their defining relations N^2 = ..., S^2 = ..., P^2 = ...:
this proves the identity wherever the expressions are real and finite, i.e. on the domain, without `simplify`.
"""
from __future__ import annotations

import sympy as sp

from flatquat.symbolic import control, dynamics, flat, quaternion as qu

R = dict(real=True)


def vanishes(expr, relations) -> bool:
    """True if `expr` is identically 0 given sym**2 == value for each (sym, value), in order.

    The numerator, a polynomial in the first sym, is reduced to A + B sym; both A and B must vanish
    (recursively modulo the remaining relations), a sufficient condition.
    """
    num, _ = sp.fraction(sp.together(sp.expand(expr)))
    num = sp.expand(num)
    if num == 0:
        return True
    if not relations:
        return False
    (s, val), rest = relations[0], relations[1:]
    poly = sp.Poly(num, s)
    a = b = sp.Integer(0)
    for (k,), c in poly.terms():
        term = c * val ** (k // 2)
        if k % 2:
            b += term
        else:
            a += term
    return vanishes(a, rest) and vanishes(b, rest)


def _flat_symbols():
    ax, ay, az, q3 = sp.symbols("ax ay az q3", **R)
    g, m = sp.symbols("g m", positive=True)
    return ax, ay, az, q3, g, m


def name_root(expr, base, sym):
    """Replace every base**(k/2) in expr by sym**k (sym names sqrt(base))."""
    return sp.sympify(expr).replace(lambda x: x.is_Pow and x.base == base and x.exp.is_Rational and x.exp.q == 2,
                                    lambda x: sym ** (2 * x.exp))


def _named_flat(acc, q3, g, m):
    """The exported flat map with its two square roots named: (FlatMap, relations)."""
    fm = flat.flat_map(acc, q3, g, m)
    N, S = sp.symbols("N S", positive=True)
    n2 = fm.norm_a.base
    q0n = name_root(fm.q0, n2, N)
    (rad,) = {p.base for p in q0n.atoms(sp.Pow) if p.exp.is_Rational and p.exp.q == 2 and p.base.has(N)}

    def name(e):
        return name_root(name_root(e, n2, N), rad, S)

    named = flat.FlatMap(*(name(getattr(fm, k)) for k in ("q0", "q1", "q2", "q3", "thrust", "norm_a")))
    relations = [(S, rad), (N, n2)]
    return named, relations


def test_flat_maps_satisfy_A1():
    ax, ay, az, q3, g, m = _flat_symbols()
    fm, rel = _named_flat([ax, ay, az], q3, g, m)
    T = fm.thrust
    a1 = [m * ax / T - 2 * (fm.q0 * fm.q2 + fm.q1 * fm.q3),                              # (A.1a)
          m * ay / T - 2 * (fm.q2 * fm.q3 - fm.q0 * fm.q1),                              # (A.1b)
          m * (az + g) / T - (fm.q0**2 - fm.q1**2 - fm.q2**2 + fm.q3**2),                # (A.1c)
          1 - (fm.q0**2 + fm.q1**2 + fm.q2**2 + fm.q3**2)]                               # (A.1d)
    for k, e in enumerate(a1):
        assert vanishes(e, rel), f"(A.1{'abcd'[k]}) does not hold"


def test_q1_is_the_papers_A8a_and_thrust_is_A3():
    ax, ay, az, q3, g, m = _flat_symbols()
    fm = flat.flat_map([ax, ay, az], q3, g, m)
    n = sp.sqrt(ax**2 + ay**2 + (az + g) ** 2)
    a5 = sp.sqrt((az + g) / n - 2 * q3**2 + 1) / sp.sqrt(2)
    a8a = (ax * q3 - ay * a5) / ((az + g) + n)
    assert sp.expand(fm.q0 - a5) == 0
    assert sp.expand(fm.q1 - a8a) == 0
    assert sp.expand(fm.thrust - m * n) == 0


def test_flat_map_inverts_the_translational_dynamics_9():
    ax, ay, az, q3, g, m = _flat_symbols()
    fm, rel = _named_flat([ax, ay, az], q3, g, m)
    xi_dd = dynamics.translational(fm.q, fm.thrust, m, g)
    for i, a in enumerate((ax, ay, az)):
        assert vanishes(xi_dd[i] - a, rel)


def test_position_law_in_9_gives_21():
    """(19)-(20) substituted into (9): eps_dd + Kp eps + Kd eps_d + Ki int(eps) = 0 (21), exactly."""
    e, ed, ei, ar, kp, kd, ki = (sp.Matrix(sp.symbols(f"{n}0:3", **R)) for n in ("e", "ed", "ei", "ar", "kp", "kd", "ki"))
    q3 = sp.Symbol("q3", **R)
    g, m = sp.symbols("g m", positive=True)
    acc = control.position_law(e, ed, ei, ar, kp, kd, ki)
    fm, rel = _named_flat(list(acc), q3, g, m)
    xi_dd = dynamics.translational(fm.q, fm.thrust, m, g)
    for i in range(3):
        eps_dd = ar[i] - xi_dd[i]                     # xi_r_dd - xi_dd
        assert vanishes(eps_dd + kp[i] * e[i] + kd[i] * ed[i] + ki[i] * ei[i], rel)


def _qv_named():
    qv = sp.Matrix(sp.symbols("q1:4", **R))
    P = sp.Symbol("P", positive=True)       # q0
    return qv, P, [(P, 1 - qv.dot(qv))]


def test_Q_is_the_vector_part_of_3_with_unit_norm():
    qv, P, rel = _qv_named()
    v = sp.Matrix(sp.symbols("v1:4", **R))          # qv_dot
    omega = qu.Q(qv, P) * v
    q_dot = qu.kinematics(sp.Matrix([P, *qv]), omega)   # (3)
    assert vanishes(q_dot[0] + qv.dot(v) / P, rel)        # q0_dot from d/dt of (1)
    for i in range(3):
        assert vanishes(q_dot[i + 1] - v[i], rel)


def test_Q_closed_form_matches_derivation():
    qv, P, rel = _qv_named()
    closed = 2 * (P * sp.eye(3) + qv * qv.T / P - qu.skew(qv))
    for e in qu.Q(qv, P) - closed:
        assert vanishes(e, rel)


def test_Q_inv_times_Q_is_identity_both_ways():
    qv, P, rel = _qv_named()
    Qm, Qi = qu.Q(qv, P), qu.Q_inv(qv, P)
    for M in (Qi * Qm - sp.eye(3), Qm * Qi - sp.eye(3)):
        for e in M:
            assert vanishes(e, rel)


def _with_q0_named(expr, qv, P):
    return name_root(expr, 1 - qv.dot(qv), P)


def test_dq_term_identity():
    """D_q[Q(qv) v] v = qv |Q(qv) v|^2 / (2 q0) for any v (so with v = Q^-1 omega it is qv |omega|^2/(2 q0))."""
    qv, P, rel = _qv_named()
    v = sp.Matrix(sp.symbols("v1:4", **R))
    lit = qu.dq_term(qv, v)
    simple = qu.dq_term_from_rate(qv, qu.Q(qv) * v)
    for i in range(3):
        assert vanishes(_with_q0_named(lit[i] - simple[i], qv, P), rel)


def _ctc_symbols():
    names = ("qr", "qrd", "qrdd", "ie", "kp", "kd", "ki")
    qr, qrd, qrdd, ie, kp, kd, ki = (sp.Matrix(sp.symbols(f"{n}0:3", **R)) for n in names)
    J = sp.Matrix(sp.symbols("J0:3", positive=True))
    omega = sp.Matrix(sp.symbols("w0:3", **R))
    return omega, qr, qrd, qrdd, ie, kp, kd, ki, J


def test_ctc_runtime_form_equals_26_27_literal():
    qv, P, rel = _qv_named()
    omega, *rest = _ctc_symbols()
    lit = control.ctc_torque_literal(qv, omega, *rest)
    fast = control.ctc_torque(qv, omega, *rest)
    for i in range(3):
        assert vanishes(_with_q0_named(lit[i] - fast[i], qv, P), rel)


def test_ctc_in_10_gives_qv_ddot_equal_tau_prime():
    """(26) into (10), then qv_ddot = d/dt (Q^-1(qv) omega) along the motion equals tau' of (27)."""
    qv, P, rel = _qv_named()
    omega, qr, qrd, qrdd, ie, kp, kd, ki, J = _ctc_symbols()
    tau = control.ctc_torque(qv, omega, qr, qrd, qrdd, ie, kp, kd, ki, J)
    omega_dot = dynamics.rotational(omega, tau, J)                         # (10)
    Qi = qu.Q_inv(qv)                                                      # q0 = q0(qv), differentiable
    qv_dot = Qi * omega
    qv_ddot = (Qi * omega).jacobian(qv) * qv_dot + Qi * omega_dot          # chain rule in time
    tp = control.ctc_corrective(qv, qv_dot, qr, qrd, qrdd, ie, kp, kd, ki)  # (27)
    for i in range(3):
        assert vanishes(_with_q0_named(qv_ddot[i] - tp[i], qv, P), rel)


def test_jet_primitives_are_the_chain_rule():
    t = sp.Symbol("t", real=True)
    f, h = sp.Function("f")(t), sp.Function("h")(t)
    F, H = flat.Jet(f, f.diff(t), f.diff(t, 2)), flat.Jet(h, h.diff(t), h.diff(t, 2))
    cases = {"mul": (F * H, f * h), "div": (F / H, f / h), "sqrt": (F.sqrt(), sp.sqrt(f)),
             "add": (F + H, f + h), "sub": (F - H, f - h), "rdiv": (1 / H, 1 / h), "scale": (F * 3, 3 * f)}
    for name, (jet, ref) in cases.items():
        for got, want in ((jet.v, ref), (jet.d, ref.diff(t)), (jet.dd, ref.diff(t, 2))):
            assert sp.simplify(got - want) == 0, name


def test_flat_map_rates_equal_time_derivatives_at_exact_points():
    """The jets through the whole map equal sympy.diff of the map along a(t), q3(t), in exact arithmetic."""
    t = sp.Symbol("t", real=True)
    g = sp.Rational(981, 100)
    rng = [(sp.Rational(3, 2), -sp.Rational(7, 10), sp.Rational(1, 5), sp.Rational(1, 10)),
           (-sp.Rational(2, 1), sp.Rational(1, 3), sp.Rational(9, 2), -sp.Rational(3, 10))]
    for ax, ay, az, q3 in rng:
        acc0 = [ax, ay, az]
        acc1 = [sp.Rational(1, 2), -1, sp.Rational(3, 4)]
        acc2 = [2, sp.Rational(1, 7), -3]
        q31, q32 = sp.Rational(1, 5), -sp.Rational(1, 3)
        path = [acc0[i] + acc1[i] * t + acc2[i] * t**2 / 2 for i in range(3)]
        fm = flat.flat_map(path, q3 + q31 * t + q32 * t**2 / 2, g, 1)
        d1, d2 = flat.flat_map_rates(acc0, acc1, acc2, q3, q31, q32, g)
        for i, qi in enumerate((fm.q1, fm.q2, fm.q3)):
            want1 = qi.diff(t).subs(t, 0)
            want2 = qi.diff(t, 2).subs(t, 0)
            assert sp.N(d1[i] - want1, 50) == 0 or abs(sp.N(d1[i] - want1, 50)) < sp.Float(1e-45)
            assert abs(sp.N(d2[i] - want2, 50)) < sp.Float(1e-45)


def test_the_prover_rejects_false_identities():
    """`vanishes` must be able to fail: perturbed identities are not proven."""
    ax, ay, az, q3, g, m = _flat_symbols()
    fm, rel = _named_flat([ax, ay, az], q3, g, m)
    assert not vanishes(1 - (fm.q0**2 + fm.q1**2 + fm.q2**2 + fm.q3**2) + sp.Rational(1, 10**9), rel)
    assert not vanishes(m * ax / fm.thrust - 2 * (fm.q0 * fm.q2 - fm.q1 * fm.q3), rel)   # sign flipped
    qv, P, qrel = _qv_named()
    assert not vanishes(qu.Q_inv(qv, P)[0, 1] * 2 - qv[2], qrel)                           # [qv]x sign flipped
