"""The one list of every exported C function: name, SymPy source, inputs, outputs, documentation.

Each entry's `build()` returns the SymPy expressions of its outputs (and of its flag word, for functions that
return one) in terms of the input symbols the entry declares. The C signature, the cffi declarations, the
header documentation and the test references are all derived from this list.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Callable

import sympy as sp

from flatquat.symbolic import control, dynamics, flat, quaternion, steps
from flatquat.symbolic.program import Program, recording

from flatquat.codegen import types


@dataclass(frozen=True)
class Arg:
    name: str
    size: int               # 1 with scalar=True is a by-value scalar (input) or a pointer to one (output)
    doc: str
    scalar: bool = False
    struct: str | None = None   # an input: a pointer to this struct of codegen/types.py (size: its real fields)

    def fields(self) -> list[tuple[str, int, str]]:
        """(field, index or -1 for a scalar field, C access) of each real element of a struct argument."""
        st = types.by_name(self.struct)
        return [(f.name, i if f.size > 1 else -1, f"{self.name}->{f.name}" + (f"[{i}]" if f.size > 1 else ""))
                for f in st.fields if f.real for i in range(f.size)]

    def symbols(self) -> list[sp.Symbol]:
        if self.struct:
            return [sp.Symbol(f"{self.name}_{f}" + (f"_{i}" if i >= 0 else ""), real=True) for f, i, _ in self.fields()]
        if self.scalar:
            return [sp.Symbol(self.name, real=True)]
        return [sp.Symbol(f"{self.name}_{i}", real=True) for i in range(self.size)]

    def value(self, syms: list[sp.Symbol]):
        """What a builder receives: a Symbol, a Matrix, or for a struct a namespace of its fields."""
        if self.struct:
            ns, k = {}, 0
            for f in types.by_name(self.struct).fields:
                if not f.real:
                    continue
                ns[f.name] = syms[k] if f.size == 1 else sp.Matrix(syms[k:k + f.size])
                k += f.size
            return SimpleNamespace(**ns)
        return syms[0] if self.scalar else sp.Matrix(syms)

    @property
    def n(self) -> int:
        """The number of real elements (a struct's real fields)."""
        return len(self.fields()) if self.struct else self.size

    def access(self, nz: int) -> str:
        """The C expression of element nz of this argument."""
        if self.struct:
            return self.fields()[nz][2]
        return self.name if self.scalar else f"{self.name}[{nz}]"


@dataclass(frozen=True)
class Spec:
    name: str
    doc: str
    equations: str
    source: str                 # symbolic module function(s) it is derived from
    inputs: tuple[Arg, ...]
    outputs: tuple[Arg, ...]
    build: Callable[..., dict]  # build(**{arg name: symbols}) -> {output name: [exprs], "flag": [(bit, lhs, rhs)],
                                #   optionally "finite": [exprs] finite only when every output is (the finite
                                #   test of a flagged function then reads these instead of every output)}
    fallback: dict = field(default_factory=dict)   # output name -> values written when flag != 0 (numbers, or
                                                   # "=input" for a copy of that input: state left unchanged)
    flag_doc: str = ""

    @property
    def has_flag(self) -> bool:
        return bool(self.fallback)

    def symbols(self) -> dict[str, list[sp.Symbol]]:
        return {a.name: a.symbols() for a in self.inputs}

    def program(self) -> tuple[dict, Program]:
        """The runtime form: outputs in terms of the recorded intermediates of the returned Program."""
        syms = self.symbols()
        prog = Program(f"_{self.name[3:]}_")
        with recording(prog):
            ex = self.build(**{a.name: a.value(syms[a.name]) for a in self.inputs})
        return ex, prog

    def expressions(self) -> dict:
        """Plain SymPy expressions of every output (and flag condition) in the input symbols."""
        ex, prog = self.program()
        out = {}
        for k, v in ex.items():
            if k == "finite":
                continue
            if k == "flag":
                out[k] = [(b, prog.expand(lhs), prog.expand(rhs)) for b, lhs, rhs in v]
            else:
                out[k] = [prog.expand(e) for e in v]
        return out


def _mat_entries(M) -> list:
    return [M[i, j] for i in range(M.rows) for j in range(M.cols)]   # row-major


def _floor_q0(exprs, qv):
    """Keep q0 = sqrt(1 - |qv|^2) finite for |qv| -> 1 in the void functions: the radicand is floored at
    Q0_MIN_SQ (exact wherever q0 >= 1e-3, the flagged domain of the other functions)."""
    r = 1 - (qv[0] ** 2 + qv[1] ** 2 + qv[2] ** 2)
    return [sp.sympify(e).xreplace({r: sp.Max(r, flat.Q0_MIN_SQ)}) for e in exprs]


def _rotation(q):
    return {"R": _mat_entries(quaternion.rotation(q))}


def _Q(qv):
    return {"Q": _floor_q0(_mat_entries(quaternion.Q(qv)), qv)}


def _Q_inv(qv):
    return {"Qinv": _floor_q0(_mat_entries(quaternion.Q_inv(qv)), qv)}


def _dq_term(qv, qv_dot):
    return {"out": _floor_q0(list(quaternion.dq_term(qv, qv_dot)), qv)}


def _euler(q):
    return {"rpy": list(quaternion.euler(q))}


def _quat_mul(p, q):
    return {"pq": list(quaternion.quat_mul(p, q))}


def _flat_map(acc, q3, mass, g):
    fm = flat.flat_map(acc, q3, g, mass)
    return {"q": list(fm.q), "thrust": [fm.thrust], "flag": list(fm.conditions)}


def _flat_map_rates(acc, acc_dot, acc_ddot, q3, q3_dot, q3_ddot, g):
    fm, d1, d2 = flat.flat_map_with_rates(acc, acc_dot, acc_ddot, q3, q3_dot, q3_ddot, g)
    return {"qv_dot": list(d1), "qv_ddot": list(d2), "flag": list(fm.conditions)}


def _flat_map_full(acc, acc_dot, acc_ddot, q3, q3_dot, q3_ddot, mass, g):
    fm, d1, d2 = flat.flat_map_with_rates(acc, acc_dot, acc_ddot, q3, q3_dot, q3_ddot, g, mass)
    return {"q": list(fm.q), "thrust": [fm.thrust], "qv_dot": list(d1), "qv_ddot": list(d2),
            "flag": list(fm.conditions)}


def _position_law(pos_err, vel_err, int_err, acc_ref, kp, kd, ki):
    return {"acc_cmd": list(control.position_law(pos_err, vel_err, int_err, acc_ref, kp, kd, ki))}


def _drag_accel(vel, k_drag):
    return {"acc": list(dynamics.drag_acceleration(vel, k_drag))}


def _ctc_torque(qv, omega, qv_ref, qv_ref_dot, qv_ref_ddot, int_err, kp, kd, ki, J):
    tau = control.ctc_torque(qv, omega, qv_ref, qv_ref_dot, qv_ref_ddot, int_err, kp, kd, ki, J)
    r = 1 - (qv[0] * qv[0] + qv[1] * qv[1] + qv[2] * qv[2])
    return {"tau": list(tau), "flag": [(flat.FLAG_QV_NORM, r, flat.Q0_MIN_SQ)]}


V3 = "3-vector"
FLAT_FLAGS = ("FQ_FLAG_FREEFALL, FQ_FLAG_DOWNWARD, FQ_FLAG_Q3 (q0_r^2 < FQ_Q0_MIN_SQ), FQ_FLAG_NONFINITE")

REGISTRY: tuple[Spec, ...] = (
    Spec("fq_rotation", "Rotation matrix R(q), body to world, row-major.", "(2)", "symbolic.quaternion.rotation",
         (Arg("q", 4, "unit quaternion [q0, q1, q2, q3]"),), (Arg("R", 9, "3x3 row-major"),), _rotation),
    Spec("fq_Q", "Q(qv) with omega = Q qv_dot, q0 = sqrt(1 - |qv|^2) (radicand floored at FQ_Q0_MIN_SQ).",
         "(4)-(6)", "symbolic.quaternion.Q",
         (Arg("qv", 3, "quaternion vector part [q1, q2, q3]"),), (Arg("Q", 9, "3x3 row-major, 1"),), _Q),
    Spec("fq_Q_inv", "Closed-form Q(qv)^-1 = 1/2 (q0 I + [qv]x): qv_dot = Qinv omega.", "(3)-(6)",
         "symbolic.quaternion.Q_inv",
         (Arg("qv", 3, "quaternion vector part"),), (Arg("Qinv", 9, "3x3 row-major, 1"),), _Q_inv),
    Spec("fq_dq_term", "D_q[Q(qv) qv_dot] qv_dot, the Jacobian of Q(qv) qv_dot w.r.t. qv times qv_dot.",
         "(18), (26)", "symbolic.quaternion.dq_term",
         (Arg("qv", 3, "quaternion vector part"), Arg("qv_dot", 3, "d/dt qv in 1/s")),
         (Arg("out", 3, "rad/s^2"),), _dq_term),
    Spec("fq_euler", "Roll, pitch, yaw in rad (atan2 form; arcsin argument clipped to [-1, 1]).", "(11)",
         "symbolic.quaternion.euler", (Arg("q", 4, "unit quaternion"),), (Arg("rpy", 3, "rad"),), _euler),
    Spec("fq_quat_mul", "Quaternion product p (x) q, scalar first.", "(3)", "symbolic.quaternion.quat_mul",
         (Arg("p", 4, "quaternion"), Arg("q", 4, "quaternion")), (Arg("pq", 4, "p (x) q"),), _quat_mul),
    Spec("fq_flat_map",
         "Reference quaternion and thrust from the commanded acceleration (gravity not included) and q3.",
         "(16)-(17), (A.3), (A.5), (A.7), (A.8a)", "symbolic.flat.flat_map, symbolic.flat.domain_flags",
         (Arg("acc", 3, "commanded acceleration [xdd, ydd, zdd] in m/s^2"), Arg("q3", 1, "flat output q3", True),
          Arg("mass", 1, "kg", True), Arg("g", 1, "gravity in m/s^2, > 0", True)),
         (Arg("q", 4, "reference quaternion [q0, q1, q2, q3], q0 >= 0"), Arg("thrust", 1, "N", True)),
         _flat_map, fallback={"q": [1, 0, 0, 0], "thrust": [0]}, flag_doc=FLAT_FLAGS),
    Spec("fq_flat_map_rates",
         "Exact first and second time derivatives of the reference vector part qv_r = [q1, q2, q3] of (16).",
         "d/dt of (A.5)-(A.8)", "symbolic.flat.flat_map_rates (second-order jets through the flat maps)",
         (Arg("acc", 3, "m/s^2"), Arg("acc_dot", 3, "m/s^3"), Arg("acc_ddot", 3, "m/s^4"),
          Arg("q3", 1, "", True), Arg("q3_dot", 1, "1/s", True), Arg("q3_ddot", 1, "1/s^2", True),
          Arg("g", 1, "m/s^2", True)),
         (Arg("qv_dot", 3, "1/s"), Arg("qv_ddot", 3, "1/s^2")),
         _flat_map_rates, fallback={"qv_dot": [0, 0, 0], "qv_ddot": [0, 0, 0]}, flag_doc=FLAT_FLAGS),
    Spec("fq_flat_map_full",
         "fq_flat_map and fq_flat_map_rates in one call, sharing every intermediate (what the core runs).",
         "(16)-(17), (A.3)-(A.8) and their time derivatives", "symbolic.flat.flat_map, symbolic.flat.flat_map_rates",
         (Arg("acc", 3, "m/s^2"), Arg("acc_dot", 3, "m/s^3"), Arg("acc_ddot", 3, "m/s^4"),
          Arg("q3", 1, "", True), Arg("q3_dot", 1, "1/s", True), Arg("q3_ddot", 1, "1/s^2", True),
          Arg("mass", 1, "kg", True), Arg("g", 1, "m/s^2", True)),
         (Arg("q", 4, "reference quaternion, q0 >= 0"), Arg("thrust", 1, "N", True),
          Arg("qv_dot", 3, "1/s"), Arg("qv_ddot", 3, "1/s^2")),
         _flat_map_full, fallback={"q": [1, 0, 0, 0], "thrust": [0], "qv_dot": [0, 0, 0], "qv_ddot": [0, 0, 0]},
         flag_doc=FLAT_FLAGS),
    Spec("fq_position_law", "Commanded acceleration of the PID position law; err = ref - actual.", "(20)",
         "symbolic.control.position_law",
         (Arg("pos_err", 3, "m"), Arg("vel_err", 3, "m/s"), Arg("int_err", 3, "m s"),
          Arg("acc_ref", 3, "m/s^2"), Arg("kp", 3, "1/s^2"), Arg("kd", 3, "1/s"), Arg("ki", 3, "1/s^3")),
         (Arg("acc_cmd", 3, "m/s^2"),), _position_law),
    Spec("fq_drag_accel", "Drag acceleration -k |v| v, k = rho C_D A / (2 m) (feed-forward, beyond the paper).",
         "(30) / m", "symbolic.dynamics.drag_acceleration",
         (Arg("vel", 3, "m/s"), Arg("k_drag", 1, "1/m", True)), (Arg("acc", 3, "m/s^2"),), _drag_accel),
    Spec("fq_ctc_torque",
         "Computed-torque attitude law; qv_dot = Q^-1 omega from the measured body rate.",
         "(26)-(27)", "symbolic.control.ctc_torque (= ctc_torque_literal, proven)",
         (Arg("qv", 3, "measured vector part, hemisphere q0 >= 0"), Arg("omega", 3, "body rate in rad/s"),
          Arg("qv_ref", 3, ""), Arg("qv_ref_dot", 3, "1/s"), Arg("qv_ref_ddot", 3, "1/s^2"),
          Arg("int_err", 3, "integral of qv_ref - qv in s"), Arg("kp", 3, "1/s^2"), Arg("kd", 3, "1/s"),
          Arg("ki", 3, "1/s^3"), Arg("J", 3, "diagonal inertia in kg m^2")),
         (Arg("tau", 3, "body torque in N m"),),
         _ctc_torque, fallback={"tau": [0, 0, 0]}, flag_doc="FQ_FLAG_QV_NORM (1 - |qv|^2 < FQ_Q0_MIN_SQ), FQ_FLAG_NONFINITE"),
)


# The controller's steps (symbolic/steps.py): the arithmetic of fqc_position_step and fqc_attitude_step, generated
# whole so that common subexpressions are shared across each; the core keeps state, modes, validation and the rare
# paths. Written into generated_c/ like the functions above, with the structs of codegen/types.py as arguments.

def _law_step(drag: bool):
    def build(p, ref, err, x, est, analytic=None):
        r = steps.position_law_step(p, err.e, err.ed, ref.acc, ref.jerk, ref.snap, ref.vel, x.int_xi, est.dist_used,
                                    est.dist_rate, analytic, drag)
        return {"cmd": r["acc_cmd"] + r["acc_dot"] + r["acc_ddot"], "x_next": r["int_new"]}
    return build


def _estimate_step(p, k, m, est, **kw):
    u = kw["in"]
    r = steps.disturbance_update(p, k, m.q, m.acc, u.drag, u.thrust, est.dist, est.dist_var, est.dist_slow,
                                 est.dist_used, est.dist_n, u.slow_hold, u.shift)
    return {"est_next": [e for key in ("dist", "dist_var", "dist_slow", "dist_used", "rate", "dist_n")
                         for e in r[key]]}


def _mass_step(p, k, m, thrust, on, mass):
    r = steps.mass_update(p, k, m.q, m.vel, thrust, on, mass.k, mass.n, mass.vz_prev, mass.primed)
    return {"mass_next": [r[key] for key in ("k", "inv_k", "n", "learning", "vz_prev", "primed")],
            "shift": [r["shift"]]}


def _velocity_update(m, c, n, x):
    nxt, n_next = steps.velocity_update(m, c, n, x)
    return {"x_next": [e for key in ("corr", "var", "pos_prev") for e in nxt[key]], "n_next": [n_next]}


def _flat_step(p, cmd, heading):
    h = heading
    fm, d1, d2 = steps.position_flat_step(cmd.acc, cmd.acc_dot, cmd.acc_ddot, h.chart_c, h.chart_s, h.sh, h.ch,
                                          h.psi_dot, h.psi_ddot, p.mass, p.g)
    # every input enters qv_r_ddot or T, and q_r and qv_r_dot are computed from what they are: these are finite only
    # when every output is (tests/test_steps.py tries a NaN and an Inf in each input)
    return {"out": list(fm.q) + [fm.thrust] + list(d1) + list(d2), "flag": list(fm.conditions),
            "finite": list(d2) + [fm.thrust]}


def _att_step(body):
    def build(p, k, m, ref, x, **kw):
        u = kw["in"]
        # the chart-frame variant's lead acts only with lead_tau > 0; the body variant's always (lead_tau = 0 makes
        # it the identity to rounding)
        lead_on = None if body else p.lead_tau > 0
        r = steps.attitude_step(p, k, m.q, u.n2, m.omega, u.chart_c, u.chart_s, ref.q, ref.qv_dot, ref.qv_ddot,
                                u.t_since, u.t_max, x.int_q, x.lead_y, lead_on, body)
        return {"x_next": r["int_q"] + r["lead_y"],
                "out": [e for key in ("torque", "qv_err", "sat", "e_int") for e in r[key]],
                "flag": [(flat.FLAG_QV_NORM, r["q0"] * r["q0"], flat.Q0_MIN_SQ)],   # q0^2 = 1 - |qv|^2
                # every input enters the torque before the limit, the integrator's next value or (lead_on: the lead
                # may hold) the lead's, and every other output is computed from what they are (or bounded): these
                # are finite only when every output is (tests/test_steps.py tries a NaN and an Inf in each input)
                "finite": r["before_limit"] + r["int_q"] + ([] if body else r["lead_y"])}
    return build


P_ARG = Arg("p", 0, "the parameter set", struct="fq_params_t")
K_ARG = Arg("k", 0, "the step constants (fq_step_constants)", struct="fq_step_constants_t")
_LAW_IN = (P_ARG, Arg("ref", 0, "the reference (clamped): vel, acc, jerk and snap are read", struct="fq_reference_t"),
           Arg("err", 0, "the errors (clamped)", struct="fq_position_err_t"),
           Arg("x", 0, "the state: the integrator of (20)", struct="fq_position_state_t"),
           Arg("est", 0, "the disturbance estimate: dist_used and dist_rate are read", struct="fq_estimate_t"))
_LAW_DRAG = (Arg("analytic", 1, "1: FQC_RATES_ANALYTIC, 0: the reference's jerk and snap", True),)
_LAW_OUT = (Arg("cmd", 0, "xi_ddot* of (20) (before the guard) and its derivatives", struct="fq_command_t"),
            Arg("x_next", 0, "the integrator's candidate (the core keeps it unless the guard acted or the vehicle is "
                "on the ground)", struct="fq_position_state_t"))
_EST_IN = (P_ARG, K_ARG, Arg("m", 0, "measurement: q and acc are read", struct="fq_measurement_t"),
           Arg("in", 0, "the drag compensated, the last thrust, whether the slow part holds",
               struct="fq_estimate_in_t"),
           Arg("est", 0, "the estimate before the step", struct="fq_estimate_t"))
_EST_OUT = (Arg("est_next", 0, "the estimate after the step", struct="fq_estimate_t"),)
_ATT_IN = (P_ARG, K_ARG,
           Arg("m", 0, "the measurement, checked (omega clamped): q (any hemisphere) and omega are read",
               struct="fq_measurement_t"),
           Arg("in", 0, "|q|^2, the chart, the time since the reference", struct="fq_attitude_in_t"),
           Arg("ref", 0, "q_r and its rates from the last position step (chart frame)", struct="fq_attitude_ref_t"),
           Arg("x", 0, "the state: the integrator of (27), the lead", struct="fq_attitude_state_t"))
_ATT_OUT = (Arg("x_next", 0, "the state after the step (the integrator steps on every axis not at its torque limit; "
                "on the ground the core resets it)", struct="fq_attitude_state_t"),
            Arg("out", 0, "the torque, qv_r - qv, the number of saturated axes, the integrand",
                struct="fq_attitude_out_t"))
_ATT_FALLBACK = {"x_next": "=x", "out": ["torque=0", "qv_err=0", "sat=0", "e_int=0"]}
_ATT_FLAGS = "FQ_FLAG_QV_NORM (the measurement upside down: q0^2 < FQ_Q0_MIN_SQ in the chart), FQ_FLAG_NONFINITE"


def _law_spec(drag: bool) -> Spec:
    return Spec("fq_position_law_step" + ("_drag" if drag else ""),
                "The position step from the errors up to the domain guard: (20)" + (" with the drag feed-forward"
                if drag else "") + " minus the disturbance estimate's used part, the derivatives of the command ("
                + ("analytic or the reference's" if drag else "analytic; the core takes the reference's jerk and "
                "snap itself for FQC_RATES_REFERENCE") + "), the integrator's candidate (the core keeps it unless "
                "the guard acted or the vehicle is on the ground).",
                "(20), (23)" + (", (30)" if drag else "") + "; fq_controller.c, design notes 'Reference rates', "
                "'Integrators'" + (", 'Drag feed-forward'" if drag else ""),
                "symbolic.steps.position_law_step", _LAW_IN + (_LAW_DRAG if drag else ()), _LAW_OUT, _law_step(drag))


STEPS: tuple[Spec, ...] = (
    Spec("fq_step_constants", "The constants of the steps, from a parameter set (once, not per step).",
         "fq_controller.c, design notes 'Disturbance estimate', 'Attitude layer'", "symbolic.steps.step_constants",
         (P_ARG,),
         (Arg("k", 0, "the step constants", struct="fq_step_constants_t"),),
         lambda p: {"k": [e for v in steps.step_constants(p).values() for e in v]}),
    Spec("fq_position_check",
         "The position errors and the one-test input check: the sum of (value / limit)^2 over the clamped inputs "
         "(NaN when any input is not finite).", "fq_controller.c, design note 'Cost'",
         "symbolic.steps.position_check",
         (Arg("ref", 0, "the reference", struct="fq_reference_t"),
          Arg("m", 0, "the measurement: pos and vel are read", struct="fq_measurement_t"),
          Arg("klim", 8, "1 / limit^2: pos_err, vel_err, vel_ref, acc_ref, jerk_ref, snap_ref, omega, yaw_acc")),
         (Arg("out", 0, "the errors and the test's value", struct="fq_position_check_t"),),
         lambda ref, m, klim: {"out": [x for v in steps.position_check(ref, m, klim).values() for x in v]}),
    Spec("fq_estimate_step",
         "One step of the disturbance estimate from the measured acceleration: the estimate, its noise, its slow "
         "part, the part the command subtracts and that part's rate.",
         "(2), (9); fq_controller.c, design note 'Disturbance estimate'",
         "symbolic.steps.disturbance_update", _EST_IN, _EST_OUT, _estimate_step),
    Spec("fq_mass_step",
         "One step of the mass estimate from the vertical channel: the thrust scale m / m_hat, a running mean from "
         "the seed while it learns, then a first-order filter; what it took over of the explained acceleration.",
         "(2), (9); fq_controller.c, design note 'Mass estimate'", "symbolic.steps.mass_update",
         (P_ARG, K_ARG, Arg("m", 0, "measurement: q and vel are read", struct="fq_measurement_t"),
          Arg("thrust", 1, "T [N] of the last command", True),
          Arg("on", 1, "1: the estimate steps (a thrust commanded, off the ground, the motors not limited)", True),
          Arg("mass", 0, "the estimate before the step", struct="fq_mass_t")),
         (Arg("mass_next", 0, "the estimate after the step", struct="fq_mass_t"),
          Arg("shift", 1, "[m/s^2] (T / m) (k_next - k): for the disturbance estimate (fq_estimate_in_t.shift)", True)),
         _mass_step),
    _law_spec(False), _law_spec(True),
    Spec("fq_velocity_update",
         "The velocity correction's next state: the state estimate's inconsistency with its own position's rate, "
         "low-passed, and the variance of its innovation.",
         "fq_app_velocity.c, design note 'Velocity from the position'", "symbolic.steps.velocity_update",
         (Arg("m", 0, "the measurement (the state estimate): pos, vel and acc are read", struct="fq_measurement_t"),
          Arg("c", 0, "the settings", struct="fq_velocity_set_t"),
          Arg("n", 1, "samples since the reset while var is a running mean", scalar=True),
          Arg("x", 0, "the correction's state before the step", struct="fq_velocity_t")),
         (Arg("x_next", 0, "the correction's state after the step", struct="fq_velocity_t"),
          Arg("n_next", 1, "n after the step", scalar=True)),
         _velocity_update),
    Spec("fq_motor_gain_step",
         "One step of each motor's effectiveness estimate from the torque the body-frame attitude integrator holds, "
         "through the firmware's motor mixing; normalised to a mean of 1.",
         "(27); fq_app_motors.c, design note 'Motor effectiveness'", "symbolic.steps.motor_gain_update",
         (Arg("p", 0, "the parameter set: J, ki_q, dt_pos and thrust_ground are read", struct="fq_params_t"),
          Arg("int_q", 3, "the body-frame integrator of (27) (fqc_state_t int_q)"),
          Arg("thrust", 1, "T [N] of the last command", True),
          Arg("eta", 4, "the estimate before the step, motors M1..M4"),
          Arg("on", 1, "1: the estimate steps", True),
          Arg("arm", 1, "[m] the firmware's ARM_LENGTH (motor to centre)", True),
          Arg("t2t", 1, "[m] the firmware's THRUST2TORQUE (yaw torque per thrust)", True),
          Arg("tau", 1, "[s] the estimate's time constant (> 0)", True)),
         (Arg("eta_next", 4, "the estimate after the step"),),
         lambda p, int_q, thrust, eta, on, arm, t2t, tau: {
             "eta_next": steps.motor_gain_update(p, int_q, thrust, eta, on, arm, t2t, tau)}),
    Spec("fq_velocity_used",
         "The velocity the position law reads: the state estimate's plus the part of its inconsistency that stands "
         "out of its noise.", "(19)-(20) read it; fq_app_velocity.c, design note 'Velocity from the position'",
         "symbolic.steps.velocity_used",
         (Arg("c", 0, "the settings", struct="fq_velocity_set_t"),
          Arg("x", 0, "the correction's state", struct="fq_velocity_t"),
          Arg("vel", 3, "[m/s] the estimate's velocity, world")),
         (Arg("vel_used", 3, "[m/s] the velocity the position law reads, world"),),
         lambda c, x, vel: {"vel_used": steps.velocity_used(c, x, vel)}),
    Spec("fq_position_flat_step",
         "Chart rotation, yaw -> q3 (swing-twist) and the flat map with its exact rates, one program of jets.",
         "(16)-(17), (A.3)-(A.8) and their time derivatives; fq_controller.c, design notes 'Chart frame', "
         "'Yaw to q3'", "symbolic.steps.position_flat_step",
         (Arg("p", 0, "the parameter set: mass and g are read", struct="fq_params_t"),
          Arg("cmd", 0, "the guarded command and its derivatives, world frame", struct="fq_command_t"),
          Arg("heading", 0, "the chart and the heading relative to it, with its rates", struct="fq_heading_t")),
         (Arg("out", 0, "q_r, T and the rates of qv_r, chart frame", struct="fq_flat_out_t"),),
         _flat_step, fallback={"out": ["q=1,0,0,0", "thrust=0", "qv_dot=0", "qv_ddot=0"]}, flag_doc=FLAT_FLAGS),
    Spec("fq_attitude_step_body",
         "The attitude step, integrator in the body frame: measurement in the chart, the reference extrapolated, "
         "(26)-(27), the integral and the lead (always on: lead_tau = 0 makes it the identity to rounding), the torque "
         "limit and the integrator update.",
         "(1), (6), (26)-(27); fq_controller.c, design notes 'Chart frame', 'Integrators', 'Reference extrapolation', "
         "'Attitude layer'", "symbolic.steps.attitude_step", _ATT_IN, _ATT_OUT,
         _att_step(True), fallback=_ATT_FALLBACK, flag_doc=_ATT_FLAGS),
    Spec("fq_attitude_step_chart",
         "fq_attitude_step_body with the integrator of (27) in the chart frame's qv coordinates (the paper's).",
         "(1), (6), (26)-(27); fq_controller.c, design notes 'Chart frame', 'Integrators', 'Reference extrapolation', "
         "'Attitude layer'", "symbolic.steps.attitude_step", _ATT_IN, _ATT_OUT,
         _att_step(False), fallback=_ATT_FALLBACK, flag_doc=_ATT_FLAGS),
)


def by_name(name: str) -> Spec:
    for s in REGISTRY + STEPS:
        if s.name == name:
            return s
    raise KeyError(name)


FLAGS = (
    ("FQ_OK", 0, "inside the domain"),
    ("FQ_FLAG_FREEFALL", flat.FLAG_FREEFALL, "|acc + g e_z|^2 < FQ_A_MIN_SQ: no thrust direction"),
    ("FQ_FLAG_DOWNWARD", flat.FLAG_DOWNWARD, "acc + g e_z points (within 0.08 deg of) straight down"),
    ("FQ_FLAG_Q3", flat.FLAG_Q3, "q3 infeasible: q0_r^2 = (1 + (zdd+g)/|a|)/2 - q3^2 < FQ_Q0_MIN_SQ"),
    ("FQ_FLAG_QV_NORM", flat.FLAG_QV_NORM, "1 - |qv|^2 < FQ_Q0_MIN_SQ (|qv| -> 1, q0 -> 0)"),
    ("FQ_FLAG_NONFINITE", flat.FLAG_NONFINITE, "an output was NaN or Inf (non-finite input)"),
)

CONSTANTS = (
    ("FQ_A_MIN_SQ", flat.A_MIN_SQ, "(m/s^2)^2"),
    ("FQ_DOWN_EPS", flat.DOWN_EPS, "1 + cos(angle of a from +z) below this is straight down"),
    ("FQ_Q0_MIN_SQ", flat.Q0_MIN_SQ, "smallest q0^2 inside the domain (q0 >= 1e-3)"),
)
