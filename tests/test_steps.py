"""The generated steps (codegen/registry.py STEPS, from symbolic/steps.py) against the SymPy programs they were
generated from, and the identities they use.

Numeric: each step's C (double and float builds, through the bindings) on seeded samples, the struct arguments
filled field by field, against the SymPy program evaluated in float64 (sympy.lambdify of the program's own
assignments, so the reference is the derivation itself, not the generated code). Error per output: max |c - r|
over the output's elements relative to max(max |r|, 1e-6): double <= 1e-12, float <= 2e-5 (2e-4 for the velocity
update, TOL_FLOAT; the float build's inputs are the float32-rounded samples). Flags: a non-finite input makes a flagged step return FQ_FLAG_NONFINITE
and write its documented fallback (state outputs unchanged). Symbolic: the closed form of Q(qv) v / 2 used by the
attitude step, and that the flat step's q3 from the heading gives a reference attitude whose twist is that
heading.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from flatquat.codegen import bindings, types
from flatquat.codegen.registry import STEPS
from flatquat.symbolic import quaternion, steps

N = 200
TOL = {"double": 1e-12, "float": 2e-5}
# fq_velocity_step differences positions over one position step and compares the result with velocities: a float
# position of 1 m is known to 1.2e-7 m, its 10 ms difference to 1e-5 m/s, which the comparison with the velocity and
# the soft threshold leave in outputs of a few cm/s (a relative error of up to ~1e-4 that no float program avoids)
TOL_FLOAT = {"fq_velocity_update": 2e-4}


def _reference(spec):
    """f(values of the input symbols) -> {output: [floats]}: the spec's SymPy program, lambdified."""
    ex, prog = spec.program()
    syms = [s for a in spec.inputs for s in a.symbols()]
    names = [o.name for o in spec.outputs]
    outs = [e for o in names for e in ex[o]]
    f = sp.lambdify(syms, outs, modules="math", cse=lambda e: (list(prog.steps), e))
    sizes = [len(ex[o]) for o in names]

    def evaluate(vals):
        r = f(*vals)
        res, k = {}, 0
        for o, n in zip(names, sizes):
            res[o] = [float(x) for x in r[k:k + n]]
            k += n
        return res
    return evaluate


def _struct_values(rng, struct: str, ffi, lib):
    """Random values for the real fields of a struct (dict field -> list), in the envelope the core feeds."""
    st = types.by_name(struct)
    if struct == "fq_params_t":
        p = ffi.new("fqc_params_t *")
        lib.fqc_params_crazyflie(p)
        out = {}
        for f in st.fields:
            if f.real:
                v = getattr(p, f.name)
                vals = [float(v)] if f.size == 1 else [float(v[i]) for i in range(f.size)]
                out[f.name] = [x * rng.uniform(0.7, 1.4) for x in vals]   # around the profile, all positive
        return out
    if struct == "fq_step_constants_t":
        return {f.name: list(rng.uniform(0.01, 1.0, f.size)) for f in st.fields}
    if struct == "fq_estimate_t":
        out = {f.name: list(rng.normal(0, 0.5, f.size)) for f in st.fields}
        out["dist_var"] = list(rng.uniform(0.01, 2.0, 3))
        out["dist_n"] = [float(rng.choice([0.0, 3.0, 200.0]))]
        return out
    if struct == "fq_measurement_t":
        out = {f.name: list(rng.normal(0, 1.0, f.size)) for f in st.fields}
        q = rng.normal(0, 1, 4)
        q = q / np.linalg.norm(q) * rng.uniform(0.97, 1.03)
        out["q"] = list(q)
        return out
    if struct == "fq_reference_t":
        return {f.name: list(rng.normal(0, 1.0, f.size)) for f in st.fields if f.real}
    if struct == "fq_position_err_t":
        return {"e": list(rng.normal(0, 1.0, 3)), "ed": list(rng.normal(0, 1.0, 3))}
    if struct == "fq_position_state_t":
        return {"int_xi": list(rng.normal(0, 0.02, 3))}
    if struct == "fq_estimate_in_t":
        return {"drag": list(rng.normal(0, 1.0, 3)), "thrust": [rng.uniform(0.05, 0.4)],
                "slow_hold": [float(rng.integers(0, 2))], "shift": [rng.normal(0, 0.5)]}
    if struct == "fq_mass_t":   # k in [0.5, 2], its inverse, n in the running mean or after it, a velocity
        k = rng.uniform(0.5, 2.0)
        return {"k": [k], "inv_k": [1.0 / k], "n": [float(rng.choice([0.0, 3.0, 49.0, 50.0]))],
                "learning": [float(rng.integers(0, 2))], "vz_prev": [rng.normal(0, 1.0)],
                "primed": [float(rng.integers(0, 2))]}
    if struct == "fq_velocity_set_t":   # the app's settings around its defaults
        return {"dt": [rng.uniform(0.005, 0.02)], "bw": [rng.uniform(5.0, 60.0)], "k": [rng.uniform(0.0, 4.0)],
                "var_tau": [rng.uniform(0.0, 2.0)], "corr_max": [rng.uniform(0.1, 1.0)]}
    if struct == "fq_velocity_t":
        # var: the innovation's variance as flown (its RMS 11-55 mm/s on the figure-eight with the firmware's filter)
        return {"corr": list(rng.normal(0, 0.2, 3)), "var": [rng.uniform(0.0, 3e-3)],
                "pos_prev": list(rng.normal(0, 1.0, 3))}   # pos_prev: set from `in` in _sample
    if struct == "fq_command_t":
        # what the guard lets through (the crazyflie profile): zdd + g in [2, 14] m/s^2, tilt <= 46 deg
        a = rng.normal(0, 3.0, 3)
        w = rng.uniform(2.0, 14.0)
        h = math.hypot(a[0], a[1])
        k = min(1.0, w * math.tan(math.radians(46.0)) / h) if h > 0 else 1.0
        return {"acc": [a[0] * k, a[1] * k, w - 9.81], "acc_dot": list(rng.normal(0, 1.0, 3)),
                "acc_ddot": list(rng.normal(0, 1.0, 3))}
    if struct == "fq_heading_t":
        # the chart's yaw: any; the heading relative to it within +-90 deg (the core re-centres the chart beyond its
        # band, and halfway when the vehicle is more than 90 deg away: fq_controller.c, design note 'Chart frame')
        chart, psi = rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi / 2, math.pi / 2)
        return {"chart_c": [math.cos(chart / 2)], "chart_s": [-math.sin(chart / 2)], "sh": [math.sin(psi / 2)],
                "ch": [math.cos(psi / 2)], "psi_dot": [rng.normal(0, 1.0)], "psi_ddot": [rng.normal(0, 1.0)]}
    if struct == "fq_attitude_in_t":   # n2 is set from the measurement's q in _sample
        ang = rng.uniform(-math.pi, math.pi)   # the chart's yaw: any
        return {"n2": [1.0], "chart_c": [math.cos(ang / 2)], "chart_s": [-math.sin(ang / 2)],
                "t_since": [rng.uniform(0.0, 0.03)], "t_max": [float(rng.choice([0.0, 0.02]))]}
    if struct == "fq_attitude_ref_t":
        q = rng.normal(0, 1, 4)
        q = q / np.linalg.norm(q)
        q[1:] *= 0.5
        return {"q": list(q), "qv_dot": list(rng.normal(0, 1.0, 3)), "qv_ddot": list(rng.normal(0, 1.0, 3))}
    if struct == "fq_attitude_state_t":
        return {"int_q": list(rng.normal(0, 0.02, 3)), "lead_y": list(rng.normal(0, 1.0, 3))}
    raise KeyError(struct)


def _flat(arg, vals: dict) -> list:
    """A struct argument's values field by field, in the symbols' order."""
    return [vals[f][max(i, 0)] for f, i, _ in arg.fields()]


def _arg_values(rng, spec, arg, ffi, lib):
    """Values of one input argument: a list of floats (struct: field by field, in the symbols' order)."""
    if arg.struct:
        return _flat(arg, _struct_values(rng, arg.struct, ffi, lib))
    n = arg.size
    name = arg.name
    if name in ("dob_on", "slow_hold", "analytic", "lead_on", "on"):
        return [float(rng.integers(0, 2))]
    if name == "n":   # the velocity update's sample count: at the start, early, settled
        return [float(rng.choice([0.0, 3.0, 200.0]))]
    if name == "thrust":
        return [rng.uniform(0.05, 0.4)]
    if name in ("mass",):
        return [rng.uniform(0.02, 0.04)]
    if name == "g":
        return [9.81]
    if name in ("chart_c", "chart_s", "sh", "ch"):
        return None   # set in pairs below
    if name in ("t_since",):
        return [rng.uniform(0.0, 0.03)]
    if name in ("t_max",):
        return [float(rng.choice([0.0, 0.02]))]
    if name == "acc":
        # what the guard lets through (the crazyflie profile): zdd + g in [2, 14] m/s^2, tilt <= 46 deg
        a = rng.normal(0, 3.0, 3)
        w = rng.uniform(2.0, 14.0)
        h = math.hypot(a[0], a[1])
        k = min(1.0, w * math.tan(math.radians(46.0)) / h) if h > 0 else 1.0
        return [a[0] * k, a[1] * k, w - 9.81]
    if name == "q_ref":
        q = rng.normal(0, 1, 4)
        q = q / np.linalg.norm(q)
        q[1:] *= 0.5
        return list(q)
    if name == "klim":
        return list(rng.uniform(0.0, 2.0, 8))
    if name in ("int_q", "int_xi"):
        return list(rng.normal(0, 0.02, n))
    # the motor effectiveness step: the firmware's ARM_LENGTH and THRUST2TORQUE around a Crazyflie's (0.046 m,
    # 0.00699 m), its time constant around the app's, an estimate inside its clamp
    if name == "arm":
        return [rng.uniform(0.03, 0.06)]
    if name == "t2t":
        return [rng.uniform(0.003, 0.009)]
    if name == "tau":
        return [rng.uniform(0.2, 5.0)]
    if name == "eta":
        return list(rng.uniform(0.6, 1.4, n))
    return list(rng.normal(0, 1.0, n))


def _sample(rng, spec, ffi, lib):
    vals = {}
    for a in spec.inputs:
        vals[a.name] = _arg_values(rng, spec, a, ffi, lib)
    for c, s in (("chart_c", "chart_s"), ("ch", "sh")):
        if c in vals:
            # the chart's yaw is any; the heading relative to it within +-90 deg (the core re-centres the chart
            # beyond its band, and halfway when the vehicle is more than 90 deg away: fq_controller.c, design
            # note 'Chart frame')
            ang = rng.uniform(-math.pi, math.pi) if c == "chart_c" else rng.uniform(-math.pi / 2, math.pi / 2)
            vals[c], vals[s] = [math.cos(ang / 2)], [-math.sin(ang / 2) if c == "chart_c" else math.sin(ang / 2)]
    if "n2" in vals:
        vals["n2"] = [sum(x * x for x in vals["q"])]
    names = {a.name: a for a in spec.inputs}
    if "c" in names and names["c"].struct == "fq_velocity_set_t" and "m" in names:
        # the last position step's position: where the estimate's velocity, give or take 0.3 m/s, took it (a
        # flight's; unrelated positions would make the 10 ms difference hundreds of m/s)
        m = dict(zip([(f, i) for f, i, _ in names["m"].fields()], vals["m"]))
        dt = vals["c"][[f for f, _, _ in names["c"].fields()].index("dt")]
        vals["x"] = [m[("pos", i)] - dt * (m[("vel", i)] + 0.3 * rng.normal()) if f == "pos_prev" else v
                     for (f, i, _), v in zip(names["x"].fields(), vals["x"])]
    if "in" in names and names["in"].struct == "fq_attitude_in_t":   # n2 = |m.q|^2 of the measurement
        m = dict(zip([f"{f}{i}" for f, i, _ in names["m"].fields()], vals["m"]))
        n2 = sum(m[f"q{i}"] ** 2 for i in range(4))
        vals["in"] = [n2 if f == "n2" else x for (f, _, _), x in zip(names["in"].fields(), vals["in"])]
    if "mass" in names and names["mass"].struct == "fq_mass_t":
        # 1 / m of a Crazyflie-sized vehicle, so that the explained vertical specific force (T / m) (R e_z)_z is on
        # both sides of acc_z_min (the estimate steps or holds)
        vals["k"] = [rng.uniform(10.0, 40.0) if f == "inv_mass" else x
                     for (f, _, _), x in zip(names["k"].fields(), vals["k"])]
    return vals


def _call(ffi, lib, spec, vals):
    """Call the generated C with the sample; returns (flag or None, {output: [floats]})."""
    args, keep = [], []
    for a in spec.inputs:
        v = vals[a.name]
        if a.struct:
            buf = ffi.new(f"{a.struct} *")
            for (f, i, _), x in zip(a.fields(), v):
                if i < 0:
                    setattr(buf, f, x)
                else:
                    getattr(buf, f)[i] = x
            args.append(buf)
        elif a.scalar:
            args.append(v[0])
        else:
            args.append(ffi.new(f"fq_real[{a.size}]", v))
        keep.append(args[-1])
    outs = []
    for o in spec.outputs:
        outs.append(ffi.new(f"{o.struct} *") if o.struct else ffi.new("fq_real *") if o.scalar else
                    ffi.new(f"fq_real[{o.size}]"))
    r = getattr(lib, spec.name)(*args, *outs)
    res = {}
    for o, buf in zip(spec.outputs, outs):
        if o.struct:
            res[o.name] = [float(getattr(buf, f)) if i < 0 else float(getattr(buf, f)[i]) for f, i, _ in o.fields()]
        elif o.scalar:
            res[o.name] = [float(buf[0])]
        else:
            res[o.name] = [float(buf[i]) for i in range(o.size)]
    return r, res


@pytest.fixture(scope="module")
def refs():
    return {s.name: _reference(s) for s in STEPS}


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("spec", STEPS, ids=lambda s: s.name)
def test_generated_step_equals_its_sympy_program(refs, spec, precision):
    ffi, lib = bindings.load(precision)
    rng = np.random.default_rng(1200 + [s.name for s in STEPS].index(spec.name))
    ref = refs[spec.name]
    worst = (0.0, None)
    for k in range(N):
        vals = _sample(rng, spec, ffi, lib)
        if precision == "float":
            vals = {n: [float(np.float32(x)) for x in v] for n, v in vals.items()}
        flag, got = _call(ffi, lib, spec, vals)
        want = ref([x for a in spec.inputs for x in vals[a.name]])
        if spec.has_flag and flag != 0:
            continue   # outside the domain for this sample (rare): the fallback is checked below
        for o in spec.outputs:
            w = np.asarray(want[o.name])
            g = np.asarray(got[o.name])
            err = float(np.max(np.abs(g - w)) / max(float(np.max(np.abs(w))), 1e-6))
            if err > worst[0]:
                worst = (err, (k, o.name))
    tol = TOL_FLOAT.get(spec.name, TOL["float"]) if precision == "float" else TOL[precision]
    assert worst[0] <= tol, f"{spec.name} ({precision}): {worst[0]:.2e} at sample/output {worst[1]}"


@pytest.mark.parametrize("spec", [s for s in STEPS if s.has_flag], ids=lambda s: s.name)
def test_a_non_finite_input_gives_the_fallback(spec):
    ffi, lib = bindings.load("double")
    rng = np.random.default_rng(7)
    vals = _sample(rng, spec, ffi, lib)
    first = "m" if spec.name.startswith("fq_attitude_step") else "cmd"   # the measured q, the commanded acc
    at = [f for f, _, _ in next(a for a in spec.inputs if a.name == first).fields()].index(
        "q" if first == "m" else "acc")
    vals[first] = vals[first][:at] + [float("nan")] + vals[first][at + 1:]
    flag, got = _call(ffi, lib, spec, vals)
    assert flag & lib.FQ_FLAG_NONFINITE
    for o in spec.outputs:
        assert all(math.isfinite(x) for x in got[o.name]), o.name
    if spec.name.startswith("fq_attitude_step"):
        assert got["x_next"] == vals["x"]   # the state left as it was
        assert got["out"][:3] == [0.0, 0.0, 0.0]   # zero torque


def _inside_the_torque_limits(rng, spec, vals, ffi, lib):
    """An attitude step's sample with small torques: the step constants of its parameters (fq_step_constants), a
    reference near level, the measured attitude near it (q = chart_q^-1 (x) q_r, slightly turned), small rates, a
    small state."""
    args = {a.name: a for a in spec.inputs}
    pc, kc = ffi.new("fq_params_t *"), ffi.new("fq_step_constants_t *")
    for (f, i, _), x in zip(args["p"].fields(), vals["p"]):
        if i < 0:
            setattr(pc, f, x)
        else:
            getattr(pc, f)[i] = x
    lib.fq_step_constants(pc, kc)
    vals = {name: list(v) for name, v in vals.items()}
    vals["k"] = [float(getattr(kc, f)) if i < 0 else float(getattr(kc, f)[i]) for f, i, _ in args["k"].fields()]

    def fields(name):   # (field, index) -> position in the argument's values
        return {(f, i): n for n, (f, i, _) in enumerate(args[name].fields())}

    fi, fr, fm, fx = fields("in"), fields("ref"), fields("m"), fields("x")
    c, s = vals["in"][fi[("chart_c", -1)]], vals["in"][fi[("chart_s", -1)]]
    qr = [1.0] + list(0.02 * rng.normal(size=3))   # near level: the lead's first step sees a small feedback
    qr = [x / math.sqrt(sum(y * y for y in qr)) for x in qr]
    for i in range(4):
        vals["ref"][fr[("q", i)]] = qr[i]
    qw = quaternion_mul([c, 0.0, 0.0, -s], qr)   # chart_q^-1 (x) q_r
    qw = quaternion_mul(qw, [math.cos(0.01), math.sin(0.01), 0.0, 0.0])
    for i in range(4):
        vals["m"][fm[("q", i)]] = qw[i]
    for i in range(3):
        vals["m"][fm[("omega", i)]] = 0.01 * rng.normal()
        vals["ref"][fr[("qv_dot", i)]] = 0.01 * rng.normal()
        vals["ref"][fr[("qv_ddot", i)]] = 0.01 * rng.normal()
        vals["x"][fx[("int_q", i)]] = 1e-4 * rng.normal()
        vals["x"][fx[("lead_y", i)]] = 1e-6 * rng.normal()
    vals["in"][fi[("n2", -1)]] = sum(x * x for x in qw)
    return vals


def quaternion_mul(p, q):
    """p (x) q, (3)."""
    return [p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
            p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
            p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
            p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]]


@pytest.mark.parametrize("spec", [s for s in STEPS if s.has_flag], ids=lambda s: s.name)
def test_no_non_finite_input_reaches_an_output(spec):
    """A NaN or an Inf in any one input element: the step either flags it and writes its fallback (finite, but a
    state it leaves as it was), or computes finite outputs all the same. -Inf is not tried in the parameters, which
    are all >= 0 (fqc_params_valid). These steps test only some values for finiteness (their spec's "finite",
    codegen/registry.py): this is what shows those enough."""
    ffi, lib = bindings.load("double")
    rng = np.random.default_rng(11)
    base = _sample(rng, spec, ffi, lib)
    if spec.name.startswith("fq_attitude_step"):
        base = _inside_the_torque_limits(rng, spec, base, ffi, lib)
    flag, got = _call(ffi, lib, spec, base)
    assert flag == 0
    if spec.name.startswith("fq_attitude_step"):   # every axis inside its limit: the integrator steps
        assert got["out"][[f for f, _, _ in spec.outputs[-1].fields()].index("sat")] == 0.0
    same = lambda a, b: all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))  # noqa: E731
    tried = 0
    for a in spec.inputs:
        for j in range(len(base[a.name])):
            for bad in (math.nan, math.inf) if a.name == "p" else (math.nan, math.inf, -math.inf):
                vals = dict(base)
                vals[a.name] = base[a.name][:j] + [bad] + base[a.name][j + 1:]
                flag, got = _call(ffi, lib, spec, vals)
                for o in spec.outputs:
                    keep = spec.fallback.get(o.name) if flag else None
                    if isinstance(keep, str):   # the fallback leaves this state as it was
                        assert same(got[o.name], vals[keep[1:]]), (a.name, j, bad, o.name, flag)
                    else:
                        assert all(math.isfinite(x) for x in got[o.name]), (a.name, j, bad, o.name, flag)
                tried += 1
    assert tried > 40


def test_half_q_is_Q_times_v_over_2():
    """The attitude step's closed form c0 v - qv x v + qv (qv . v) / c0 is Q(qv) v / 2 of (4)-(6), c0 = q0."""
    qv = sp.Matrix(sp.symbols("a b c", real=True))
    v = sp.Matrix(sp.symbols("v0:3", real=True))
    q0 = sp.sqrt(1 - qv.dot(qv))
    got = sp.Matrix(steps.half_q(q0, 1 / q0, qv, v))
    want = quaternion.Q(qv) * v / 2
    assert sp.simplify(got - want) == sp.zeros(3, 1)


def test_flat_step_q3_keeps_the_heading():
    """q3 = sqrt((1 + a_z/|a|) / 2) sin(psi/2) makes (A.5)'s q0 = sqrt((1 + a_z/|a|)/2) cos(psi/2): the reference
    attitude's twist angle 2 atan2(q3, q0) is the heading psi (the core's design note 'Yaw to q3'), for any thrust
    direction."""
    u, psi = sp.symbols("u psi", real=True)          # u = a_z / |a| in (-1, 1]
    c = sp.sqrt((1 + u) / 2)
    q3 = c * sp.sin(psi / 2)
    q0_sq = (1 + u) / 2 - q3 ** 2                      # (A.5): 2 q0^2 = 1 + a_z/|a| - 2 q3^2
    assert sp.simplify(q0_sq - (c * sp.cos(psi / 2)) ** 2) == 0
