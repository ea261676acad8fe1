"""The closed loops in Python: the references the C loops (sim/csrc/fqs_loop.c, sim.cloop) are held to in
tests/test_sim_loop.py. Same controller core (called through cffi one step at a time), same plant
(tests/plant_reference.py, itself held to the C plant), written apart from the C loops.

continuous  the paper's Simulink set-up (ode4, 0.01 s): the controller is evaluated inside every RK4 stage, its
            integrators int(eps_xi), int(eps_q) are ODE states integrated with the plant.
firmware    the Crazyflie's schedule: 1 kHz plant step and tick, attitude step at 500 Hz, position step at 100 Hz,
            zero-order hold of the command between steps, optional sensor noise; the gating is the controller's
            own (`ctrl.schedule(tick)`), i.e. the core's rate logic when the C core flies.

`CoreController` is the C core behind the interface these loops call: `evaluate(ref, meas, int_pos, int_att)`
(continuous) and `schedule`, `position_step`, `attitude_step`, `command` (firmware).

Firmware mode: `schedule(tick)` is the app's gating (fq_oot_controller.c: attitude on even stabilizer ticks at
500 Hz, position on stabilizer ticks 1 mod 10 at 100 Hz, no tick does both) counted from stabilizer tick 1 at t = 0
(see default_schedule), and the core's `att_phase` is the 1 ms from a position step to the next attitude step, as
the app sets it.

Continuous mode (`evaluate`): the core's steps are pure functions of its struct apart from the integrators (used,
then advanced by forward Euler) and the numerical-rate history; so each stage copies the struct, writes the stage's
integrator values, runs the position and attitude steps, reads the command, and restores the copy. The first stage
of a step (t_k) is kept instead (the history advances once per 0.01 s step, as a Simulink derivative block does at
major steps). The integrators' time derivatives are the errors the core would integrate (zero where its
anti-windup holds them).
"""
from __future__ import annotations

import numpy as np

from flatquat.sim import c_core as core
from flatquat.sim.allocation import saturate_wrench
from flatquat.sim.params import Noise, noise_table
from flatquat.sim.rotation import quat_exp, quat_mul
from flatquat.sim.run import Run
from flatquat.sim.sympy_model import yaw_to_q3
from flatquat.trajectories.trajectory import RefSample, Trajectory
from plant_reference import Plant, rkmk4


def ref_rows(ref: RefSample) -> list[dict]:
    """Per-time dicts of plain tuples (fast to index in the Python loops)."""
    P, V, A, Jk, S, Y = (a.tolist() for a in (ref.pos, ref.vel, ref.acc, ref.jerk, ref.snap, ref.yaw))
    return [{"pos": P[i], "vel": V[i], "acc": A[i], "jerk": Jk[i], "snap": S[i], "yaw": Y[i]}
            for i in range(len(P))]


def _hemi(q):
    return q if q[0] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])


def simulate_continuous(plant: Plant, ctrl, traj: Trajectory, h: float = 0.01, t_end: float | None = None,
                        z0=None, q0=None) -> Run:
    t_end = traj.duration if t_end is None else t_end
    n = int(round(t_end / h))
    ref = traj.sample(np.arange(2 * n + 1) * (0.5 * h))           # the RK4 stage times t, t + h/2, t + h
    rows = ref_rows(ref)
    if z0 is None:
        z0, q0 = plant.initial_state(rows[0]["pos"])
    Z = list(z0) + [0.0] * 6
    q = tuple(q0)
    cap = {"on": False}

    with_acc = getattr(ctrl, "uses_acc", False)
    w_last = [tuple(z0[9:13])]                # the command of the last step (the acceleration's, no algebraic loop)

    def f(t, Z, q):
        i = int(round(t / (0.5 * h)))
        meas = {"pos": Z[0:3], "vel": Z[3:6], "q": q, "omega": Z[6:9]}
        if with_acc:
            meas["acc"] = plant.acceleration(t, Z[:13], q, w_last[0])
        w, e, eq, po = ctrl.evaluate(rows[i], meas, Z[13:16], Z[16:19], commit=cap["on"])
        zd, om = plant.deriv(t, Z[:13], q, w)
        if cap["on"]:                       # the first stage is the command at the step start: log it
            cap.update(on=False, w=w, po=po, sat=plant.saturated)
            w_last[0] = w
        return zd + list(e) + list(eq), om

    logs = _Logger(n + 1)
    for k in range(n + 1):
        t = k * h
        cap["on"] = True
        if k < n:
            Zn, qn = rkmk4(f, t, Z, q, h)
        else:
            f(t, Z, q)
        logs.add(t, Z, q, cap["po"].q_ref, cap["w"], plant.applied_wrench(Z, cap["w"]), cap["sat"],
                 cap["po"].flags)
        if k < n:
            Z, q = Zn, qn
    return logs.run(traj, info={"mode": "continuous", "h": h})


def default_schedule(tick: int, pos_div: int = 10, att_div: int = 2):
    """(run_position, run_attitude) on simulation tick k (1 kHz): the gating of the Crazyflie app
    (firmware_shim/app/src/fq_oot_controller.c: attitude on even stabilizer ticks, 500 Hz; position on stabilizer
    ticks 1 mod 10, 100 Hz; no tick does both) with k = stabilizer tick - 1, so that the first position step is at
    t = 0 and each attitude step follows a position step by 1 ms (the core's att_phase)."""
    return tick % pos_div == 0, tick % att_div == 1 % att_div


def simulate_firmware(plant: Plant, ctrl, traj: Trajectory, dt: float = 0.001, t_end: float | None = None,
                      noise: Noise | None = None, rng: np.random.Generator | None = None, z0=None, q0=None,
                      log_every: int = 1) -> Run:
    t_end = traj.duration if t_end is None else t_end
    n = int(round(t_end / dt))
    ref = traj.sample(np.arange(n + 1) * dt)
    rows = ref_rows(ref)
    if z0 is None:
        z0, q0 = plant.initial_state(rows[0]["pos"])
    z, q = list(z0), tuple(q0)
    noisy = noise is not None and noise.any()
    if noisy:
        nz = noise_table(noise, n, rng or np.random.default_rng(0)).tolist()
    schedule = getattr(ctrl, "schedule", default_schedule)
    with_acc = getattr(ctrl, "uses_acc", False)
    logs = _Logger(n // log_every + 1)
    w_cmd = tuple(z[9:13])          # the actuators' state until the first attitude step
    for k in range(n + 1):
        t = k * dt
        if noisy:
            e = nz[k]
            meas = {"pos": [z[i] + e[i] for i in range(3)], "vel": [z[3 + i] + e[3 + i] for i in range(3)],
                    "q": quat_mul(q, quat_exp(e[6:9])), "omega": [z[6 + i] + e[9 + i] for i in range(3)]}
        else:
            meas = {"pos": z[0:3], "vel": z[3:6], "q": q, "omega": z[6:9]}
        run_pos, run_att = schedule(k)
        if run_pos:
            if with_acc:      # the acceleration feedback's measurement: xi_ddot now, under the held command
                a = plant.acceleration(t, z, q, w_cmd)
                meas["acc"] = [a[i] + e[12 + i] for i in range(3)] if noisy else a
            ctrl.position_step(rows[k], meas)
        if run_att:                        # the attitude step writes the command; other ticks leave it
            ctrl.attitude_step(meas)
            w_cmd = ctrl.command()
        if k % log_every == 0:
            sat = _sat(plant, w_cmd)
            logs.add(t, z, q, ctrl.q_ref(), w_cmd, plant.applied_wrench(z, w_cmd), sat, ctrl.flags())
        if k == n:
            break
        z, q = plant.step(t, z, q, w_cmd, dt)
    return logs.run(traj, info={"mode": "firmware", "dt": dt})


def _sat(plant, w):
    return saturate_wrench(w, plant.p)[1]


class _Logger:
    def __init__(self, n):
        self.n = 0
        self.t = np.zeros(n)
        self.x = np.zeros((n, 13))
        self.q = np.zeros((n, 4))
        self.qr = np.zeros((n, 4))
        self.wc = np.zeros((n, 4))
        self.w = np.zeros((n, 4))
        self.sat = np.zeros(n, dtype=bool)
        self.flags = np.zeros(n, dtype=int)

    def add(self, t, z, q, q_ref, w_cmd, w, sat, flags):
        i = self.n
        self.t[i] = t
        self.x[i] = z[:13]
        self.q[i] = _hemi(q)
        self.qr[i] = q_ref
        self.wc[i] = w_cmd
        self.w[i] = w
        self.sat[i] = sat
        self.flags[i] = flags
        self.n += 1

    def run(self, traj, info=None) -> Run:
        n = self.n
        t = self.t[:n]
        return Run(t=t, pos=self.x[:n, 0:3], vel=self.x[:n, 3:6], q=self.q[:n], omega=self.x[:n, 6:9],
                   ref=traj.sample(t), q_ref=self.qr[:n], wrench_cmd=self.wc[:n], wrench=self.w[:n],
                   saturated=self.sat[:n], flags=self.flags[:n], info=dict(info or {}))


class CoreController:
    """The C core behind the interface of the loops above."""

    def __init__(self, profile: str = "paper", precision: str = "float", rate_source: str = "analytic",
                 drag_feedforward: bool = False, att_rate_hz: float = 500.0, pos_rate_hz: float = 100.0,
                 model=None, params=None):
        self.ffi, self.lib = ffi, lib = core.load(precision)
        self.precision = precision
        k_drag = (model.drag_k / model.mass) if (drag_feedforward and model is not None) else 0.0
        self.att_div = max(1, int(round(1000.0 / att_rate_hz)))
        self.pos_div = max(1, int(round(1000.0 / pos_rate_hz)))
        self.params = params if params is not None else core.make_params(ffi, lib, profile, rate_source,
                                                                         k_drag, att_rate_hz, pos_rate_hz)
        self.s = ffi.new("fqc_state_t *")
        lib.fqc_init(self.s, self.params)
        self.s.mode = 1          # the loops' reference mode tag: no spurious reset on the first step
        self.ref = ffi.new("fqc_reference_t *")
        self.meas = ffi.new("fqc_measurement_t *")
        self.out = ffi.new("fqc_output_t *")
        self.qw = ffi.new("fq_real[4]")
        self._saved = ffi.new("fqc_state_t *")
        self._size = ffi.sizeof("fqc_state_t")
        self.out.thrust = float(self.params.mass * self.params.g)
        self.ref.mode = 1

    # -- plumbing --------------------------------------------------------------------------------------------
    def _set_ref(self, r):
        R = self.ref
        R.pos, R.vel, R.acc, R.jerk, R.snap = r["pos"], r["vel"], r["acc"], r["jerk"], r["snap"]
        R.yaw, R.yaw_rate, R.yaw_acc = r["yaw"]
        R.q3, R.q3_dot, R.q3_ddot = yaw_to_q3(*r["yaw"])     # used by the paper profile (q3 given directly)

    @property
    def uses_acc(self) -> bool:
        """The core reads the measured acceleration (its acceleration feedback is on)."""
        return float(self.params.dob_bw) > 0.0

    def _set_meas(self, m):
        M = self.meas
        M.pos, M.vel, M.q, M.omega = list(m["pos"]), list(m["vel"]), list(m["q"]), list(m["omega"])
        if "acc" in m:
            M.acc = list(m["acc"])

    # -- firmware mode ---------------------------------------------------------------------------------------
    def schedule(self, tick: int):
        return tick % self.pos_div == 0, tick % self.att_div == 1 % self.att_div

    def position_step(self, ref, meas):
        self._set_ref(ref)
        self._set_meas(meas)
        return self.lib.fqc_position_step(self.s, self.ref, self.meas)

    def attitude_step(self, meas):
        self._set_meas(meas)
        return self.lib.fqc_attitude_step(self.s, self.meas, self.out)

    def command(self):
        o = self.out
        return (o.thrust, o.torque[0], o.torque[1], o.torque[2])

    def q_ref(self):
        self.lib.fqc_reference_world(self.s, self.qw)
        return tuple(self.qw)

    def flags(self):
        return int(self.out.status)

    # -- continuous mode -------------------------------------------------------------------------------------
    def evaluate(self, ref, meas, int_pos, int_att, commit: bool = False):
        ffi, s = self.ffi, self.s
        if not commit:
            ffi.memmove(self._saved, s, self._size)
        s.int_xi = list(int_pos)
        s.int_q = list(int_att)
        self._set_ref(ref)
        self._set_meas(meas)
        st_p = self.lib.fqc_position_step(s, self.ref, self.meas)
        self.lib.fqc_attitude_step(s, self.meas, self.out)
        w = self.command()
        pos_free = not (st_p & (self.lib.FQC_ST_ACC_LIMITED | self.lib.FQC_ST_INT_RESET))
        band = float(self.params.int_xi_band)
        e = tuple(min(max(float(s.pos_err[i]), -band), band) if pos_free else 0.0 for i in range(3))
        ground = self.out.thrust < self.params.thrust_ground
        tau_free = [abs(self.out.torque[i]) < self.params.torque_max[i] and not ground for i in range(3)]
        e_int = s.w.att.e_int   # the integrand the step integrates: body frame ('Attitude layer') or qv_r - qv
        eq = tuple(float(e_int[i]) if (tau_free[i] and s.flags_ctc == 0) else 0.0 for i in range(3))
        info = _Info(self.q_ref(), int(self.out.status))
        if not commit:
            ffi.memmove(s, self._saved, self._size)
        return w, e, eq, info


class _Info:
    __slots__ = ("q_ref", "flags")

    def __init__(self, q_ref, flags):
        self.q_ref, self.flags = q_ref, flags


def build_controller(o):
    """The C core of SimOptions o with the *nominal* model of the profile (the plant may be scaled), as the C loops
    build it (sim.cloop._core)."""
    from flatquat.sim.params import plant_profile
    nominal = plant_profile(o.profile)
    k_drag = nominal.drag_k / nominal.mass if o.drag_feedforward else 0.0      # 1/m
    att_phase = 0.0 if o.resolved_mode() == "continuous" else 1e-3             # s
    ffi, lib = core.load(o.precision)
    p = core.make_params(ffi, lib, o.profile, o.rate_source, k_drag, o.att_rate_hz, o.pos_rate_hz, att_phase,
                         o.params)
    return CoreController(precision=o.precision, att_rate_hz=o.att_rate_hz, pos_rate_hz=o.pos_rate_hz, params=p)


def simulate(o) -> Run:
    """The continuous or core loop of SimOptions o in Python, from the state sim.simulation.simulate starts from."""
    from flatquat.sim.simulation import build_plant, build_pushes, build_trajectory, initial_state
    traj = build_trajectory(o)
    pp = build_plant(o)
    pushes = build_pushes(o, pp, traj)
    plant = Plant(pp, pushes)
    z0, q0 = initial_state(o, pp, traj)
    ctrl = build_controller(o)
    if o.resolved_mode() == "continuous":
        return simulate_continuous(plant, ctrl, traj, h=o.h, t_end=o.t_end, z0=z0, q0=q0)
    return simulate_firmware(plant, ctrl, traj, dt=o.dt, t_end=o.t_end, noise=o.noise,
                             rng=np.random.default_rng(o.seed), z0=z0, q0=q0)
