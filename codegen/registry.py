"""The one list of every exported C function: name, SymPy source, inputs, outputs, documentation.

Each entry's `build()` returns the SymPy expressions of its outputs (and of its flag word, for functions that
return one) in terms of the input symbols the entry declares. The C signature, the cffi declarations, the
header documentation and the test references are all derived from this list.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import sympy as sp

from flatquat.symbolic import control, dynamics, flat, quaternion
from flatquat.symbolic.program import Program, recording


@dataclass(frozen=True)
class Arg:
    name: str
    size: int               # 1 with scalar=True is a by-value scalar (input) or a pointer to one (output)
    doc: str
    scalar: bool = False

    def symbols(self) -> list[sp.Symbol]:
        if self.scalar:
            return [sp.Symbol(self.name, real=True)]
        return [sp.Symbol(f"{self.name}_{i}", real=True) for i in range(self.size)]


@dataclass(frozen=True)
class Spec:
    name: str
    doc: str
    equations: str
    source: str                 # symbolic module function(s) it is derived from
    inputs: tuple[Arg, ...]
    outputs: tuple[Arg, ...]
    build: Callable[..., dict]  # build(**{arg name: symbols}) -> {output name: [exprs], "flag": [(bit, lhs, rhs)]}
    fallback: dict = field(default_factory=dict)   # output name -> values written when flag != 0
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
            ex = self.build(**{k: (v[0] if a.scalar else sp.Matrix(v)) for (k, v), a in zip(syms.items(), self.inputs)})
        return ex, prog

    def expressions(self) -> dict:
        """Plain SymPy expressions of every output (and flag condition) in the input symbols."""
        ex, prog = self.program()
        out = {}
        for k, v in ex.items():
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


def by_name(name: str) -> Spec:
    for s in REGISTRY:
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
