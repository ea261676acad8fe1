"""The Python reference controller: the paper's two layers evaluated from the lead's SymPy expressions (symbolic/),
lambdified once, in double precision. It exists to check the C controller core in the same closed loop.

Position layer (100 Hz in firmware mode):
  eps = xi_r - xi, eps_dot = xi_r_dot - xi_dot                               (20)
  xi_dd* = xi_dd_r + K_p eps + K_d eps_dot + K_i int eps                     (20)
  [drag feed-forward, beyond the paper: the flat maps get xi_dd* - F_D(xi_dot_r)/m, (29)-(30)]
  q_r, T = Gamma(xi_dd*, q3_r)                                               (19), (16)-(17)
  q_r_dot, q_r_ddot from one of three sources:
    "analytic"  exact chain rule through the flat maps (symbolic.flat.flat_map_rates) with
                d/dt xi_dd*  = jerk_r + K_p eps_dot + K_d eps_dd + K_i eps,
                d2/dt2 xi_dd* = snap_r + K_p eps_dd + K_d eps_ddd + K_i eps_dot,
                where eps_dd = xi_dd_r - a_model and eps_ddd = jerk_r - j_model use the model (9) at the measured
                attitude with the thrust just commanded: a_model = R e_z T/m - g e_z,
                j_model = R (omega x e_z) T/m + R e_z T_dot/m, T_dot = m (a . a_dot)/|a|.
    "jerksnap"  the same chain rule fed with the reference's jerk and snap only
    "numeric"   backward differences of q_r over the position period (the paper's method)
Attitude layer (500 Hz): hemisphere q0 >= 0, then the computed-torque law (26)-(27) (symbolic.control.ctc_torque),
qv_dot = Q^-1 omega from the measured rate.

The C core (firmware_shim/core) adds guards and limits; `sim.core` documents where it departs from this file.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from .params import PAPER_GAINS, PlantParams

RATE_SOURCES = ("analytic", "jerksnap", "numeric")


@lru_cache(maxsize=None)
def lambdified():
    """The symbolic/ expressions as plain Python functions on floats (math module, CSE)."""
    from symbolic import control, flat

    vec = lambda name: sp.Matrix(sp.symbols(f"{name}1:4"))   # noqa: E731
    a, ad, add = vec("a"), vec("ad"), vec("add")
    q3, q3d, q3dd, g, m = sp.symbols("q3 q3d q3dd g m")
    fm = flat.flat_map(a, q3, g, m)
    f_flat = sp.lambdify([*a, q3, m, g], [fm.q0, fm.q1, fm.q2, fm.thrust], modules="math", cse=True)
    f_flags = sp.lambdify([*a, q3, g], flat.domain_flags(a, q3, g), modules="math")
    qd, qdd = flat.flat_map_rates(a, ad, add, q3, q3d, q3dd, g)
    f_rates = sp.lambdify([*a, *ad, *add, q3, q3d, q3dd, g], [*qd, *qdd], modules="math", cse=True)
    qv, w, qr, qrd, qrdd, ie = vec("qv"), vec("w"), vec("qr"), vec("qrd"), vec("qrdd"), vec("ie")
    kp, kd, ki, J = vec("kp"), vec("kd"), vec("ki"), vec("J")
    tau = control.ctc_torque(qv, w, qr, qrd, qrdd, ie, kp, kd, ki, J)
    f_ctc = sp.lambdify([*qv, *w, *qr, *qrd, *qrdd, *ie, *kp, *kd, *ki, *J], list(tau), modules="math", cse=True)
    pe, ve, pie, ar = vec("pe"), vec("ve"), vec("pie"), vec("ar")
    acc_cmd = control.position_law(pe, ve, pie, ar, kp, kd, ki)
    f_pos = sp.lambdify([*pe, *ve, *pie, *ar, *kp, *kd, *ki], list(acc_cmd), modules="math")
    return {"flat": f_flat, "flags": f_flags, "rates": f_rates, "ctc": f_ctc, "pos": f_pos}


@dataclass
class ControllerConfig:
    """The controller's model and gains (what the controller believes; the plant may differ)."""
    mass: float = 0.025                             # kg
    J: tuple = (4.856e-3, 4.856e-3, 8.801e-3)       # kg m^2
    g: float = 9.81                                 # m/s^2
    kp_pos: tuple = PAPER_GAINS["kp_pos"]           # 1/s^2
    kd_pos: tuple = PAPER_GAINS["kd_pos"]           # 1/s
    ki_pos: tuple = PAPER_GAINS["ki_pos"]           # 1/s^3
    kp_att: tuple = PAPER_GAINS["kp_att"]           # 1/s^2
    kd_att: tuple = PAPER_GAINS["kd_att"]           # 1/s
    ki_att: tuple = PAPER_GAINS["ki_att"]           # 1/s^3
    rate_source: str = "analytic"
    k_drag_ff: float = 0.0                          # 1/m: rho C_D A / (2 m) of the feed-forward; 0 = off
    dt_pos: float = 0.01                            # s (100 Hz)
    dt_att: float = 0.002                           # s (500 Hz)

    @classmethod
    def paper(cls, **kw) -> "ControllerConfig":
        return cls(**kw)

    @classmethod
    def from_plant(cls, p: PlantParams, **kw) -> "ControllerConfig":
        c = cls(mass=p.mass, J=tuple(p.J), g=p.g)
        for k, v in kw.items():
            setattr(c, k, v)
        return c


@dataclass
class PosOut:
    """Output of the position layer."""
    q_ref: tuple = (1.0, 0.0, 0.0, 0.0)
    thrust: float = 0.0                 # N
    qv_ref_dot: tuple = (0.0, 0.0, 0.0)     # 1/s
    qv_ref_ddot: tuple = (0.0, 0.0, 0.0)    # 1/s^2
    acc_cmd: tuple = (0.0, 0.0, 0.0)    # m/s^2
    pos_err: tuple = (0.0, 0.0, 0.0)    # m
    flags: int = 0


def yaw_to_q3(yaw, yaw_dot, yaw_ddot):
    """q3_r = sin(yaw/2) (exact for a level vehicle, q = [cos(yaw/2), 0, 0, sin(yaw/2)]) and its derivatives."""
    s, c = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    return s, 0.5 * c * yaw_dot, -0.25 * s * yaw_dot**2 + 0.5 * c * yaw_ddot


@dataclass
class ReferenceController:
    cfg: ControllerConfig = field(default_factory=ControllerConfig)

    def __post_init__(self):
        self.f = lambdified()
        self.reset()

    # -- state ---------------------------------------------------------------------------------------------
    def reset(self):
        self.int_pos = [0.0, 0.0, 0.0]    # m s
        self.int_att = [0.0, 0.0, 0.0]    # s
        self.out = PosOut(thrust=self.cfg.mass * self.cfg.g)
        self._prev_qv = None
        self._prev_qv_dot = (0.0, 0.0, 0.0)
        self.tau = (0.0, 0.0, 0.0)

    # -- pure laws -----------------------------------------------------------------------------------------
    def position_law(self, ref, meas, int_pos, prev=None) -> PosOut:
        """ref: dict pos, vel, acc, jerk, snap (3-seq), yaw (3: rad, rad/s, rad/s^2); meas: dict pos, vel, q, omega."""
        c, f = self.cfg, self.f
        pr, vr, ar, jr, sr = ref["pos"], ref["vel"], ref["acc"], ref["jerk"], ref["snap"]
        p, v = meas["pos"], meas["vel"]
        e = [pr[i] - p[i] for i in range(3)]
        ed = [vr[i] - v[i] for i in range(3)]
        acc = f["pos"](*e, *ed, *int_pos, *ar, *c.kp_pos, *c.kd_pos, *c.ki_pos)      # (20)
        acc_fm = list(acc)
        if c.k_drag_ff > 0.0:
            sp_ = math.sqrt(vr[0] ** 2 + vr[1] ** 2 + vr[2] ** 2)
            acc_fm = [acc[i] + c.k_drag_ff * sp_ * vr[i] for i in range(3)]          # -(30)/m at xi_dot_r
        q3, q3d, q3dd = yaw_to_q3(*ref["yaw"])
        flags = int(f["flags"](*acc_fm, q3, c.g))
        if flags:
            return PosOut(thrust=c.mass * c.g, acc_cmd=tuple(acc), pos_err=tuple(e), flags=flags)
        q0, q1, q2, T = f["flat"](*acc_fm, q3, c.mass, c.g)                         # (16)-(17)
        if c.rate_source == "numeric":
            return PosOut((q0, q1, q2, q3), T, acc_cmd=tuple(acc), pos_err=tuple(e))   # rates set by the caller
        if c.rate_source == "jerksnap":
            acc_d, acc_dd = jr, sr
        else:
            qm = meas["q"]
            wm = meas["omega"]
            r13, r23, r33 = _rez(qm)
            Tm = T / c.mass
            a_model = (r13 * Tm, r23 * Tm, r33 * Tm - c.g)                           # (9)
            edd = [ar[i] - a_model[i] for i in range(3)]
            acc_d = [jr[i] + c.kp_pos[i] * ed[i] + c.kd_pos[i] * edd[i] + c.ki_pos[i] * e[i] for i in range(3)]
            a_full = (acc[0], acc[1], acc[2] + c.g)
            na = math.sqrt(a_full[0] ** 2 + a_full[1] ** 2 + a_full[2] ** 2)
            Tdot_m = (a_full[0] * acc_d[0] + a_full[1] * acc_d[1] + a_full[2] * acc_d[2]) / na   # T_dot / m
            R = _rot(qm)
            wxez = (wm[1], -wm[0], 0.0)                                             # omega x e_z
            j_model = [Tm * (R[i][0] * wxez[0] + R[i][1] * wxez[1]) + R[i][2] * Tdot_m for i in range(3)]
            eddd = [jr[i] - j_model[i] for i in range(3)]
            acc_dd = [sr[i] + c.kp_pos[i] * edd[i] + c.kd_pos[i] * eddd[i] + c.ki_pos[i] * ed[i] for i in range(3)]
            if c.k_drag_ff > 0.0:
                acc_d, acc_dd = _add_drag_rates(acc_d, acc_dd, vr, ar, jr, c.k_drag_ff)
        r = f["rates"](*acc_fm, *acc_d, *acc_dd, q3, q3d, q3dd, c.g)
        return PosOut((q0, q1, q2, q3), T, tuple(r[0:3]), tuple(r[3:6]), tuple(acc), tuple(e))

    def attitude_law(self, po: PosOut, meas, int_att):
        """(26)-(27): body torque (N m) and the attitude error qv_r - qv."""
        c = self.cfg
        q = meas["q"]
        if q[0] < 0.0:                       # hemisphere q0 >= 0
            q = (-q[0], -q[1], -q[2], -q[3])
        qv = q[1:4]
        qr = po.q_ref[1:4]
        eq = [qr[i] - qv[i] for i in range(3)]
        tau = self.f["ctc"](*qv, *meas["omega"], *qr, *po.qv_ref_dot, *po.qv_ref_ddot, *int_att,
                            *c.kp_att, *c.kd_att, *c.ki_att, *c.J)
        return tuple(tau), eq

    # -- continuous mode: pure evaluation with the integrators as ODE states ---------------------------------
    def evaluate(self, ref, meas, int_pos, int_att):
        po = self.position_law(ref, meas, int_pos)
        tau, eq = self.attitude_law(po, meas, int_att)
        return (po.thrust, *tau), po.pos_err, eq, po

    # -- firmware mode: stepped ----------------------------------------------------------------------------
    def position_step(self, ref, meas):
        c = self.cfg
        po = self.position_law(ref, meas, self.int_pos)
        if c.rate_source == "numeric" and not po.flags:
            qv = po.q_ref[1:4]
            if self._prev_qv is None:
                qd = (0.0, 0.0, 0.0)
            else:
                qd = tuple((qv[i] - self._prev_qv[i]) / c.dt_pos for i in range(3))
            qdd = tuple((qd[i] - self._prev_qv_dot[i]) / c.dt_pos for i in range(3)) if self._prev_qv else (0.0,) * 3
            self._prev_qv, self._prev_qv_dot = qv, qd
            po.qv_ref_dot, po.qv_ref_ddot = qd, qdd
        if not po.flags:
            self.int_pos = [self.int_pos[i] + po.pos_err[i] * c.dt_pos for i in range(3)]
        self.out = po
        return po

    def schedule(self, tick: int):
        from .loop import default_schedule
        return default_schedule(tick)

    def command(self):
        return (self.out.thrust, *self.tau)

    def q_ref(self):
        return self.out.q_ref

    def flags(self):
        return self.out.flags

    def attitude_step(self, meas):
        tau, eq = self.attitude_law(self.out, meas, self.int_att)
        self.int_att = [self.int_att[i] + eq[i] * self.cfg.dt_att for i in range(3)]
        self.tau = tau
        return (self.out.thrust, *tau)


def _rez(q):
    """Third column of R(q) (2): the thrust direction R e_z."""
    q0, q1, q2, q3 = q
    return 2 * (q0 * q2 + q1 * q3), 2 * (q2 * q3 - q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3


def _rot(q):
    """R(q) of (2), nested lists."""
    q0, q1, q2, q3 = q
    return [[1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q0 * q2 + q1 * q3)],
            [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)],
            [2 * (q1 * q3 - q0 * q2), 2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1 * q1 + q2 * q2)]]


def _add_drag_rates(acc_d, acc_dd, vr, ar, jr, k):
    """Derivatives of the drag feed-forward k |v_r| v_r: k (|v| a + (v.a)/|v| v) and the next one."""
    sp_ = math.sqrt(sum(x * x for x in vr))
    if sp_ < 1e-9:
        return acc_d, acc_dd
    va = sum(vr[i] * ar[i] for i in range(3))
    sd = va / sp_                                         # d|v|/dt
    sdd = (sum(ar[i] ** 2 for i in range(3)) + sum(vr[i] * jr[i] for i in range(3)) - sd * sd) / sp_
    d1 = [k * (sd * vr[i] + sp_ * ar[i]) for i in range(3)]
    d2 = [k * (sdd * vr[i] + 2 * sd * ar[i] + sp_ * jr[i]) for i in range(3)]
    return [acc_d[i] + d1[i] for i in range(3)], [acc_dd[i] + d2[i] for i in range(3)]
