"""The closed loops.

continuous  the paper's Simulink set-up (ode4, 0.01 s): the controller is evaluated inside every RK4 stage, its
            integrators int(eps_xi), int(eps_q) are ODE states integrated with the plant.
firmware    the Crazyflie's schedule: 1 kHz plant step and tick, attitude step at 500 Hz, position step at 100 Hz,
            zero-order hold of the command between steps, optional sensor noise; the gating is the controller's
            own (`ctrl.schedule(tick)`), i.e. the core's rate logic when the C core flies.

A controller provides `evaluate(ref, meas, int_pos, int_att)` (continuous) and `schedule`, `position_step`,
`attitude_step`, `command` (firmware); see sim.c_core.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flatquat.sim.params import Noise, noise_table
from flatquat.sim.run import Run  # noqa: F401
from flatquat.sim.plant import Plant, quat_exp, quat_mul, rkmk4, saturate_wrench
from flatquat.trajectories.trajectory import RefSample, Trajectory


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

