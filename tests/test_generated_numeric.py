"""Generated C (float and double builds) against two references on seeded samples of the flight envelope:
the SymPy expressions the C was generated from, and the independent NumPy transcription of the paper
(tests/paper_reference.py, written from the paper alone).

Error measure (PX4 style): for each output vector, max_i |c_i - r_i| / max(max_i |r_i|, FLOOR), FLOOR = 1e-6
(all outputs here are O(1e-3) or larger in this envelope, so the floor only guards exact zeros). Double build:
<= 1e-12 against SymPy (both float64, different operation order), <= 1e-10 against the NumPy reference (it
inverts Q numerically and differentiates by complex step). Float build: inputs rounded to float32 first, the
references evaluated in float64 at those rounded inputs, tolerance 1e-5. Failures name the worst sample.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import paper_reference as pr
from flatquat.codegen.bindings import Buffers
from flatquat.codegen.registry import REGISTRY, by_name
from envelope import G, call_c, sample

N_SAMPLES = 1000
FLOOR = 1e-6
TOL = {("double", "sympy"): 1e-12, ("double", "numpy"): 1e-10, ("float", "sympy"): 1e-5, ("float", "numpy"): 1e-5}
SEED = {s.name: 1000 + k for k, s in enumerate(REGISTRY)}


def _sympy_reference(spec):
    """A vectorised float64 evaluator of the spec's SymPy outputs: f(args dict) -> {output: (n, size)}."""
    ex = spec.expressions()
    syms = [s for a in spec.inputs for s in a.symbols()]
    outs = [e for o in spec.outputs for e in ex[o.name]]
    f = sp.lambdify(syms, outs, modules="numpy", cse=True)

    def evaluate(args):
        cols = [args[a.name][:, i] for a in spec.inputs for i in range(a.size)]
        vals = [np.broadcast_to(np.asarray(v, dtype=float), cols[0].shape) for v in f(*cols)]
        res, k = {}, 0
        for o in spec.outputs:
            res[o.name] = np.stack(vals[k:k + o.size], -1)
            k += o.size
        return res

    return evaluate


def _numpy_reference(name, a):
    """The independent transcription, one sample at a time."""
    if name == "fq_rotation":
        return {"R": pr.rotation(a["q"]).ravel()}
    if name == "fq_Q":
        return {"Q": pr.Q(a["qv"]).ravel()}
    if name == "fq_Q_inv":
        return {"Qinv": pr.Q_inv(a["qv"]).ravel()}
    if name == "fq_dq_term":
        return {"out": pr.dq_term(a["qv"], a["qv_dot"])}
    if name == "fq_euler":
        return {"rpy": pr.euler(a["q"])}
    if name == "fq_quat_mul":
        return {"pq": pr.quat_mul(a["p"], a["q"])}
    if name == "fq_flat_map":
        q, T = pr.flat_map(a["acc"], a["q3"][0], a["mass"][0], a["g"][0])
        return {"q": q, "thrust": np.array([T])}
    if name == "fq_flat_map_rates":
        d1, d2 = pr.flat_map_rates(a["acc"], a["acc_dot"], a["acc_ddot"], a["q3"][0], a["q3_dot"][0],
                                   a["q3_ddot"][0], a["g"][0])
        return {"qv_dot": d1, "qv_ddot": d2}
    if name == "fq_flat_map_full":
        return _numpy_reference("fq_flat_map", a) | _numpy_reference("fq_flat_map_rates", a)
    if name == "fq_position_law":
        return {"acc_cmd": pr.position_law(a["pos_err"], a["vel_err"], a["int_err"], a["acc_ref"], a["kp"],
                                           a["kd"], a["ki"])}
    if name == "fq_drag_accel":
        # (29)-(30) with T = 0, g = 0, m = 1 and rho C_D A = 2 k: the drag acceleration alone
        drag = {"rho": 1.0, "CD": 1.0, "A": 2 * a["k_drag"][0]}
        return {"acc": pr.translational_dynamics(np.array([1.0, 0, 0, 0]), 0.0, 1.0, 0.0, a["vel"], drag)}
    if name == "fq_ctc_torque":
        return {"tau": pr.ctc_torque(*(a[k] for k in ("qv", "omega", "qv_ref", "qv_ref_dot", "qv_ref_ddot",
                                                     "int_err", "kp", "kd", "ki", "J")))}
    raise KeyError(name)


def rel_err(c, r):
    return np.max(np.abs(c - r), axis=-1) / np.maximum(np.max(np.abs(r), axis=-1), FLOOR)


@pytest.fixture(scope="module", params=["double", "float"])
def buffers(request):
    return Buffers(request.param)


@pytest.mark.parametrize("name", [s.name for s in REGISTRY])
def test_c_matches_sympy_and_paper_reference(buffers, name):
    spec = by_name(name)
    prec = buffers.precision
    args = sample(name, N_SAMPLES, SEED[name])
    if prec == "float":
        args = {k: v.astype(np.float32).astype(np.float64) for k, v in args.items()}
    ref_sym = _sympy_reference(spec)(args)
    worst = {"sympy": (0.0, None, None), "numpy": (0.0, None, None)}
    for i in range(N_SAMPLES):
        ai = {k: v[i] for k, v in args.items()}
        out, flag = call_c(buffers, spec, ai)
        if spec.has_flag:
            assert flag == 0, f"{name} flagged {flag} inside the envelope at sample {i}: {ai}"
        ref_np = _numpy_reference(name, ai)
        for o in spec.outputs:
            for which, ref in (("sympy", ref_sym[o.name][i]), ("numpy", ref_np[o.name])):
                e = float(rel_err(out[o.name], np.asarray(ref, dtype=float)))
                if e > worst[which][0] or np.isnan(e):
                    worst[which] = (e, i, o.name)
    for which, (e, i, oname) in worst.items():
        tol = TOL[(prec, which)]
        assert e <= tol, (f"{prec} {name} vs {which}: worst relative error {e:.3g} > {tol:g} at sample {i} "
                          f"(output {oname}); inputs {({k: v[i].tolist() for k, v in args.items()})}")


# ---- edge cases: finite outputs and documented flags -------------------------------------------------------

PRECISIONS = ["float", "double"]


def flat(b, acc, q3, mass=0.03, g=G):
    out, flag = call_c(b, by_name("fq_flat_map"), {"acc": np.array(acc, float), "q3": [q3], "mass": [mass], "g": [g]})
    return out["q"], out["thrust"][0], flag


def q3_bound(acc, g=G):
    a = np.array(acc, float) + [0, 0, g]
    return np.sqrt((1 + a[2] / np.linalg.norm(a)) / 2)


@pytest.mark.parametrize("prec", PRECISIONS)
def test_hover_is_level_with_weight_thrust(prec):
    b = Buffers(prec)
    q, T, flag = flat(b, [0, 0, 0], 0.0)
    assert flag == 0
    np.testing.assert_allclose(q, [1, 0, 0, 0], atol=1e-7)
    assert T == pytest.approx(0.03 * G, rel=1e-6)


@pytest.mark.parametrize("prec", PRECISIONS)
def test_q3_just_inside_and_just_outside_its_bound_at_60_deg(prec):
    b = Buffers(prec)
    tilt = np.radians(60)
    acc = np.array([G * np.tan(tilt), 0, 0])           # level flight at 60 deg tilt
    bound = np.sqrt(q3_bound(acc) ** 2 - 1e-6)          # the flagged domain asks q0_r^2 >= 1e-6
    q, T, flag = flat(b, acc, bound * (1 - 1e-3))
    assert flag == 0 and np.all(np.isfinite(q))
    assert np.linalg.norm(q) == pytest.approx(1, abs=1e-5)
    q, T, flag = flat(b, acc, q3_bound(acc) * (1 + 1e-3))
    assert flag == 4 and np.all(np.isfinite(q)) and np.isfinite(T)
    np.testing.assert_array_equal(q, [1, 0, 0, 0])


@pytest.mark.parametrize("prec", PRECISIONS)
@pytest.mark.parametrize("acc,expected", [([0, 0, -G], 1), ([0, 0, -2 * G], 2 | 4), ([1e-9, 0, -3 * G], 2 | 4),
                                          ([0, 0, -G + 1e-4], 1), ([0.0, 1e-3, -G - 5], 2 | 4)])
def test_free_fall_and_straight_down_are_flagged(prec, acc, expected):
    """Free fall sets FQ_FLAG_FREEFALL; straight down sets FQ_FLAG_DOWNWARD and, since no q3 is feasible
    there, FQ_FLAG_Q3."""
    b = Buffers(prec)
    q, T, flag = flat(b, acc, 0.0)
    assert flag == expected
    assert np.all(np.isfinite(q)) and np.isfinite(T)
    rate_args = {"acc": np.array(acc, float), "acc_dot": np.ones(3), "acc_ddot": np.ones(3), "q3": [0.0],
                 "q3_dot": [0.0], "q3_ddot": [0.0], "g": [G], "mass": [0.03]}
    for name in ("fq_flat_map_rates", "fq_flat_map_full"):
        spec = by_name(name)
        out, flag2 = call_c(b, spec, rate_args)
        assert flag2 == expected
        for o in spec.outputs:
            np.testing.assert_array_equal(out[o.name], np.ravel(spec.fallback[o.name]))


def _ctc_args(qv):
    return {"qv": np.array(qv, float), "omega": np.array([1.0, -2.0, 3.0]), "qv_ref": np.array([0.0, 0.0, 0.1]),
            "qv_ref_dot": np.zeros(3), "qv_ref_ddot": np.zeros(3), "int_err": np.zeros(3),
            "kp": np.full(3, 2000.0), "kd": np.full(3, 10.0), "ki": np.full(3, 10.0), "J": np.full(3, 1e-5)}


@pytest.mark.parametrize("prec", PRECISIONS)
@pytest.mark.parametrize("norm", [1.0, 1.0 + 1e-7, 1.5, 1e30])
def test_qv_norm_at_or_beyond_one_is_flagged_with_zero_torque(prec, norm):
    b = Buffers(prec)
    out, flag = call_c(b, by_name("fq_ctc_torque"), _ctc_args(np.array([0.6, 0.0, 0.8]) * norm))
    assert flag & 8
    np.testing.assert_array_equal(out["tau"], 0)


@pytest.mark.parametrize("prec", PRECISIONS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_are_flagged_with_finite_fallbacks(prec, bad):
    b = Buffers(prec)
    for name in ("fq_flat_map", "fq_flat_map_rates", "fq_flat_map_full", "fq_ctc_torque"):
        spec = by_name(name)
        for a in spec.inputs:
            args = sample(name, 1, 7)
            args = {k: v[0].copy() for k, v in args.items()}
            args[a.name] = args[a.name].copy()
            args[a.name][0] = bad
            out, flag = call_c(b, spec, args)
            assert flag != 0, f"{name}: {bad} in {a.name} not flagged"
            for o in spec.outputs:
                np.testing.assert_array_equal(out[o.name], np.ravel(spec.fallback[o.name]),
                                              err_msg=f"{name} {a.name}={bad}")


@pytest.mark.parametrize("prec", PRECISIONS)
def test_approach_to_q0_zero_yaw_180(prec):
    """Level at yaw -> 180 deg: q0 -> 0. Q grows like 1/q0 and the D_q term like 1/q0^3; the C stays accurate
    (relative to the growing outputs) down to q0 = 1e-2 and finite below, and the CTC flags q0 < 1e-3."""
    b = Buffers(prec)
    tol = 1e-9 if prec == "double" else 2e-3
    for q0 in (1e-1, 3e-2, 1e-2):
        qv = np.array([0.0, 0.0, np.sqrt(1 - q0**2)])
        if prec == "float":
            qv = qv.astype(np.float32).astype(float)
        qv_dot = np.array([0.3, -0.2, 0.1])
        out, _ = call_c(b, by_name("fq_Q"), {"qv": qv})
        assert rel_err(out["Q"], pr.Q(qv).ravel()) <= tol
        out, _ = call_c(b, by_name("fq_dq_term"), {"qv": qv, "qv_dot": qv_dot})
        assert rel_err(out["out"], pr.dq_term(qv, qv_dot)) <= tol
        out, flag = call_c(b, by_name("fq_ctc_torque"), _ctc_args(qv))
        assert flag == 0 and np.all(np.isfinite(out["tau"]))
    for q0 in (1e-4, 0.0):
        qv = np.array([0.0, 0.0, np.sqrt(1 - q0**2)])
        for name, args in (("fq_Q", {"qv": qv}), ("fq_dq_term", {"qv": qv, "qv_dot": np.ones(3)}),
                           ("fq_Q_inv", {"qv": qv})):
            out, _ = call_c(b, by_name(name), args)
            assert all(np.all(np.isfinite(v)) for v in out.values()), name
        out, flag = call_c(b, by_name("fq_ctc_torque"), _ctc_args(qv))
        assert flag == 8


@pytest.mark.parametrize("prec", PRECISIONS)
def test_euler_is_finite_slightly_off_the_unit_sphere(prec):
    b = Buffers(prec)
    q = np.array([np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0]) * (1 + 1e-6)    # pitch 90 deg, |q| > 1
    out, _ = call_c(b, by_name("fq_euler"), {"q": q})
    assert np.all(np.isfinite(out["rpy"]))
    assert out["rpy"][1] == pytest.approx(np.pi / 2, abs=1e-3)
