"""Tracking figures of a run, and the feasibility report of a trajectory for a plant profile."""
from __future__ import annotations

import math

import numpy as np

from flatquat.sim.run import Run
from flatquat.sim.params import PlantParams, Push
from flatquat.sim.allocation import motors_from_wrench, motors_saturated
from flatquat.trajectories.trajectory import Trajectory

RECOVERY_BAND_M = 5e-3    # a push is recovered when |xi_r - xi| stays below 5 mm


def _window(run: Run, window):
    t0, t1 = window
    return (run.t >= t0 - 1e-9) & (run.t <= t1 + 1e-9)


def recovery_times(run: Run, pushes: list[Push], band: float = RECOVERY_BAND_M) -> list[float | None]:
    """Seconds from each push's start until the position error norm is back below `band` for good (until the
    next push or the end of the run); None if it never is."""
    err = np.linalg.norm(run.pos_err, axis=1)
    starts = [p.t0 for p in pushes]
    out = []
    for i, p in enumerate(pushes):
        t_next = starts[i + 1] if i + 1 < len(starts) else run.t[-1] + 1.0
        sel = (run.t >= p.t0 - 1e-9) & (run.t < t_next - 1e-9)
        ts, es = run.t[sel], err[sel]
        above = np.nonzero(es >= band)[0]
        if above.size == 0:
            out.append(0.0)
        elif above[-1] == es.size - 1:
            out.append(None)
        else:
            out.append(float(ts[above[-1] + 1] - p.t0))
    return out


def attitude_error_deg(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """Angle (deg) of the rotation from q_ref to q: 2 acos |<q, q_ref>| (q and -q are one rotation)."""
    d = np.abs(np.sum(np.asarray(q) * np.asarray(q_ref), axis=-1))
    return np.degrees(2.0 * np.arccos(np.clip(d, 0.0, 1.0)))


def tilt_deg(q: np.ndarray) -> np.ndarray:
    """Angle (deg) of the body z axis from the world's vertical: acos R_33, R from (2)."""
    q = np.asarray(q)
    return np.degrees(np.arccos(np.clip(1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2), -1.0, 1.0)))


def metrics(run: Run, window=None, pushes: list[Push] | None = None) -> dict:
    """The metrics table: RMS and max position error per axis (m), the attitude error as an angle (deg, RMS and
    max) and per component (max |q - q_r|), the largest tilt (deg), max thrust (N) and torque (N m), time
    saturated (s), recovery after each push (s)."""
    window = window or (run.t[0], run.t[-1])
    sel = _window(run, window)
    e = run.pos_err[sel]
    dt = float(np.median(np.diff(run.t))) if run.t.size > 1 else 0.0
    qerr = np.abs(run.q[sel] - run.q_ref[sel])
    m = {
        "window_s": [float(window[0]), float(window[1])],
        "rms_pos_err_m": np.sqrt(np.mean(e**2, axis=0)).tolist(),
        "max_pos_err_m": np.max(np.abs(e), axis=0).tolist(),
        "rms_pos_err_norm_m": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))),
        "max_q_err": np.max(qerr, axis=0).tolist(),
        "rms_att_err_deg": float(np.sqrt(np.mean(attitude_error_deg(run.q[sel], run.q_ref[sel]) ** 2))),
        "max_att_err_deg": float(np.max(attitude_error_deg(run.q[sel], run.q_ref[sel]))),
        "max_tilt_deg": float(np.max(tilt_deg(run.q[sel]))),
        "max_thrust_N": float(np.max(run.wrench_cmd[sel, 0])),
        "max_torque_Nm": np.max(np.abs(run.wrench_cmd[sel, 1:4]), axis=0).tolist(),
        "time_saturated_s": float(np.sum(run.saturated[sel]) * dt),
        "flagged_steps": int(np.count_nonzero(run.flags[sel])),
        "finite": bool(np.all(np.isfinite(run.pos)) and np.all(np.isfinite(run.wrench_cmd))),
    }
    if pushes:
        m["push_times_s"] = [p.t0 for p in pushes]
        m["push_forces_N"] = [list(p.force) for p in pushes]
        m["recovery_s"] = recovery_times(run, pushes)
    return m


def format_table(rows: dict[str, dict]) -> str:
    """Markdown table of several runs' metrics (errors in mm)."""
    head = ("| run | RMS x/y/z (mm) | max x/y/z (mm) | attitude error RMS/max (deg) | max tilt (deg) | max T (N) "
            "| max abs(tau) (mN m) | sat (s) | recovery (s) |")
    lines = [head, "|" + "---|" * 9]
    for name, m in rows.items():
        mm = lambda v: "/".join(f"{1e3 * x:.3g}" for x in v)   # noqa: E731
        rec = m.get("recovery_s")
        rec_s = "/".join("-" if r is None else f"{r:.2f}" for r in rec) if rec else ""
        lines.append(f"| {name} | {mm(m['rms_pos_err_m'])} | {mm(m['max_pos_err_m'])} | "
                     + f"{m['rms_att_err_deg']:.3g}/{m['max_att_err_deg']:.3g} | {m['max_tilt_deg']:.3g}"
                     + f" | {m['max_thrust_N']:.4g} | " + "/".join(f"{1e3 * x:.3g}" for x in m["max_torque_Nm"])
                     + f" | {m['time_saturated_s']:.3g} | {rec_s} |")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------------------------
def feasibility(traj: Trajectory, plant: PlantParams, dt: float = 0.002, drag: bool | None = None,
                cg_offset=(0.0, 0.0, 0.0), motor_gain=(1.0, 1.0, 1.0, 1.0), motor_fault=None) -> dict:
    """What the reference demands from the vehicle when flown exactly (flatness, (16)-(18)):
    thrust T = m |a| with a = xi_dd + g e_z - F_D/m ((17), (29)), attitude from (16), body rate omega = Q qv_dot (5)
    and torque (18) from the exact reference rates, then per-motor thrusts through the Crazyflie allocation.
    On a vehicle (sim/csrc/fqs_fw.c vehicle_wrench): the motors also hold the torque of the thrust acting at
    -cg_offset (m, body) from the centre of mass, and motor i gives motor_gain[i] (times the fault's gain in its
    window, motor_fault = (motor, gain, t0 s, duration s)) of its command: the motor figures are the commands.
    Reports max per-motor thrust vs the limit, max tilt, max body rate, and the time any motor is outside
    [0, THRUST_MAX] (or the flat map is outside its domain) over the whole trajectory and over its score window:
    the condition and the window of the flight's "sat (s)" (metrics()), here on the reference's exact demand."""
    from flatquat.sim.sympy_model import lambdified, yaw_to_q3
    f = lambdified()
    t = np.arange(0.0, traj.duration + 0.5 * dt, dt)
    r = traj.sample(t)
    use_drag = plant.drag if drag is None else drag
    k = plant.drag_k / plant.mass if use_drag else 0.0
    m, g = plant.mass, plant.g
    J = np.asarray(plant.J)
    Tmax_total = 4 * plant.thrust_max if plant.motors else None     # N
    out_T, tilt, rate, mot_max, mot_min, sat = [], [], [], [], [], 0
    sat_at = np.zeros(t.size, dtype=bool)      # the samples counted in time_saturated_s
    for i in range(t.size):
        v, a, j, s = r.vel[i], r.acc[i], r.jerk[i], r.snap[i]
        sp = float(np.linalg.norm(v))
        a_fm = a + k * sp * v                         # the flat maps see xi_dd - F_D/m
        ad, add = j.copy(), s.copy()
        if k > 0 and sp > 1e-9:
            sd = v @ a / sp
            sdd = (a @ a + v @ j - sd * sd) / sp
            ad = j + k * (sd * v + sp * a)
            add = s + k * (sdd * v + 2 * sd * a + sp * j)
        q3, q3d, q3dd = yaw_to_q3(*r.yaw[i])
        if f["flags"](*a_fm, q3, g):
            sat += 1
            sat_at[i] = True
            continue
        q0, q1, q2, T = f["flat"](*a_fm, q3, m, g)
        rr = f["rates"](*a_fm, *ad, *add, q3, q3d, q3dd, g)
        qv = np.array([q1, q2, q3])
        qd, qdd = np.array(rr[0:3]), np.array(rr[3:6])
        Qm = 2 * (q0 * np.eye(3) + np.outer(qv, qv) / q0 - _skew(qv))      # (4)-(6)
        w = Qm @ qd                                                          # (5)
        wdot = Qm @ qdd + qv * (w @ w) / (2 * q0)                            # (18): Q qv_dd + D_q[Q qv_d] qv_d
        tau = J * wdot + np.cross(w, J * w)                                  # (8)
        cg_x, cg_y = cg_offset[0], cg_offset[1]
        mot = motors_from_wrench(T, tau[0] + T * cg_y, tau[1] - T * cg_x, tau[2], plant)
        gain = list(motor_gain)
        if motor_fault is not None and motor_fault[2] - 1e-9 <= t[i] < motor_fault[2] + motor_fault[3] - 1e-9:
            gain[motor_fault[0]] *= motor_fault[1]
        mot = tuple(mi / gi if gi > 0.0 else (math.inf if mi > 0.0 else 0.0)      # a dead motor gives nothing
                    for mi, gi in zip(mot, gain))
        out_T.append(T)
        tilt.append(math.degrees(math.acos(max(-1.0, min(1.0, 1 - 2 * (q1 * q1 + q2 * q2))))))
        rate.append(float(np.linalg.norm(w)))
        mot_max.append(max(mot))
        mot_min.append(min(mot))
        if plant.motors and motors_saturated(mot, plant):        # the measure of the flight's "sat (s)"
            sat += 1
            sat_at[i] = True
    rep = {
        "trajectory": traj.name, "profile": plant.name, "drag": bool(use_drag),
        "max_thrust_N": float(max(out_T)), "max_total_thrust_N": Tmax_total,
        "max_tilt_deg": float(max(tilt)), "max_body_rate_rad_s": float(max(rate)),
        "max_motor_thrust_N": float(max(mot_max)), "min_motor_thrust_N": float(min(mot_min)),
        "motor_limit_N": plant.thrust_max if plant.motors else None,
        "time_saturated_s": float(sat * dt),
        # the same over the scored window, the window of the flight's metrics ("sat (s)" of format_table)
        "time_saturated_scored_s": float(np.count_nonzero(sat_at & (t >= traj.score_window[0] - 1e-9)
                                                          & (t <= traj.score_window[1] + 1e-9)) * dt),
    }
    rep["feasible"] = rep["time_saturated_s"] == 0.0
    return rep


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
