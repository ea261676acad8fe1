"""The checks of a trajectory before it is flown (`flatquat simulate` runs them on every flight): one warning line
per problem, `--strict` makes any of them an exit 1 before the flight.

* infeasible: the exact flat inputs of the reference (metrics.feasibility, per-motor thrusts through the Crazyflie's
  allocation) need a motor outside [0, THRUST_MAX] (the one saturation measure: the results table's "sat (s)"
  counts the same condition on the flight's commanded motors, over the scored window), a tilt beyond the
  controller's guard (flatquat.vehicles.design.TILT_MAX) or a body rate beyond mintraj.Limits().rate_max;
  on a vehicle (the firmware path), as that vehicle flies it: its actual mass, its CG offset's torque and a
  motor fault's lost thrust in the per-motor demand, and the app's own limits (sim.firmware.AppLimits, read from
  the app as it initialises on that vehicle): its total-thrust cap (4 THRUST_MAX less the thrust reserve) and tilt limit;
  and whether the vehicle's motors can carry its weight level at all (`level_thrust_max`: roll and pitch held, no
  yaw torque), else the level descent the app will make and its speed;
* discontinuous: a jump of position, velocity or acceleration at a knot (between two pieces of a file, between the
  take-off and the trajectory), or a start that is not at rest (the vehicle starts hovering);
* too long for the vehicle: more pieces than the Crazyflie's trajectory memory holds (CF_MAX_PIECES);
* yaw that looks like degrees (the CSV's yaw is in rad);
* below the ground (z < 0 m: an absolute trajectory written for another origin).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flatquat.trajectories.trajectory import CF_MAX_PIECES, Flown, Poly7Trajectory, Trajectory, _knots

# A jump below these is rounding in a written file (crazyswarm's and uav_trajectories' files print 6 or more digits)
JUMP_TOL = (1e-3, 1e-2, 0.1)          # m, m/s, m/s^2
START_SPEED_TOL = 1e-2                # m/s
GROUND_TOL = 1e-3                     # m
GROSS_RMS_M = 0.2                     # m: a flight whose RMS position error is above this failed


@dataclass
class Check:
    warnings: list = field(default_factory=list)    # one line each
    report: dict = field(default_factory=dict)      # the feasibility report (metrics.feasibility + mintraj)


def _base_poly7(traj: Trajectory) -> Poly7Trajectory | None:
    while isinstance(traj, Flown):
        traj = traj.base
    return traj if isinstance(traj, Poly7Trajectory) else None


def jumps(traj: Trajectory, eps: float = 1e-7) -> list[tuple[float, np.ndarray]]:
    """[(knot time s, (3,) norms of the position, velocity, acceleration jumps there)] at every interior knot."""
    out = []
    for tk in _knots(traj):
        d = traj.sample([tk - eps, tk + eps]).derivs()[:3]            # (3, 2, 3): derivative, side, axis
        out.append((float(tk), np.linalg.norm(d[:, 1] - d[:, 0], axis=1)))
    return out


def thrust_demand(traj: Trajectory, plant, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, T): the thrust (N) the reference needs on the plant at the sample times, T = m |xi_dd + g e_z + k_D |v| v|
    ((17), (29) with the plant's drag (30) when it has drag)."""
    t = np.arange(0.0, traj.duration + 0.5 * dt, dt)
    r = traj.sample(t)
    a = r.acc + np.array([0.0, 0.0, plant.g])
    if plant.drag and plant.drag_k > 0.0:
        a = a + plant.drag_k / plant.mass * np.linalg.norm(r.vel, axis=1, keepdims=True) * r.vel
    return t, plant.mass * np.linalg.norm(a, axis=1)


def level_thrust_max(plant, cg_offset=(0.0, 0.0, 0.0), motor_gain=(1.0, 1.0, 1.0, 1.0)) -> float:
    """N: the most thrust the four motors give (each command at most THRUST_MAX, motor i giving motor_gain[i] of
    it) with the roll and pitch torques held at zero, the CG offset's -c x (T e_z) included, and no yaw torque: what
    a steady level flight can have, the plant having no yaw drag to balance a yaw torque (so a yaw that gives way
    buys no thrust for long). The thrust and torques of sim/csrc/fqs_fw.c vehicle_wrench.

    A linear programme in the motors' thrusts u_i = g_i f_i: three torque equations M u = 0 (of rank 3 for any CG
    inside the arms) leave one direction, M's null vector n, so u = s n with s >= 0; that is feasible only when n
    has no two signs, and then s goes up to the first motor at its limit, min g_i THRUST_MAX / n_i. Solved in that
    closed form: a solver (scipy.optimize.linprog; tests/test_degradation.py checks the two agree) costs every
    simulate 48 MB of imports."""
    g = np.asarray(motor_gain, dtype=float)
    a, k = 0.707106781 * plant.arm_length, plant.thrust2torque
    cx, cy = float(cg_offset[0]), float(cg_offset[1])
    M = np.array([[-a - cy, -a - cy, a - cy, a - cy],            # roll: arm (-u1 - u2 + u3 + u4) - T c_y
                  [-a + cx, a + cx, a + cx, -a + cx],            # pitch: arm (-u1 + u2 + u3 - u4) + T c_x
                  [-k, k, -k, k]])                               # yaw: k (-u1 + u2 - u3 + u4)
    n = np.linalg.svd(M)[2][-1]
    n = n if n.sum() > 0 else -n
    if np.any(n < -1e-12 * np.abs(n).max()) or np.any(g[n > 0] <= 0.0):
        return 0.0
    pos = n > 0
    s = float(np.min(g[pos] * plant.thrust_max / n[pos]))
    return s * float(n.sum())


def check_trajectory(traj: Trajectory, plant, limits=None, dt: float = 0.005, vehicle=None,
                     app=None, motor_gain=None) -> Check:
    """Every check of the module docstring on the trajectory as it will be flown: on `vehicle` (VehicleParams: its
    CG offset and motor fault in the motors' demand) with the app's limits `app` (sim.firmware.AppLimits) when
    given; motor_gain: the simulated vehicle's drawn motor gains (sim.firmware.Draws), else nominal."""
    from flatquat.trajectories import mintraj
    limits = limits or mintraj.Limits(motor_frac=1.0, tilt_max=app.tilt_max_rad if app else None)
    effects = {}
    if vehicle is not None:
        effects = dict(cg_offset=tuple(vehicle.cg_offset), motor_fault=vehicle.motor_fault)
    chk = mintraj.check_limits(traj, plant, limits, dt=dt, **effects)
    rep = chk["report"]
    w = []
    if app is not None:
        t, T = thrust_demand(traj, plant, dt)
        over = T > app.thrust_max_N
        rep.update(app_thrust_cap_N=app.thrust_max_N, app_mass_kg=app.mass_kg, max_thrust_demand_N=float(T.max()),
                   time_over_app_thrust_cap_s=float(np.count_nonzero(over) * dt))
        if over.any():
            t_first = float(t[np.argmax(over)])
            w.append(f"infeasible for the app: the reference needs up to {T.max():.3f} N of thrust at this "
                     f"vehicle's mass ({plant.mass * 1e3:.1f} g), the app allows {app.thrust_max_N:.3f} N (its "
                     f"total-thrust cap: 4 THRUST_MAX less its thrust reserve), for {np.count_nonzero(over) * dt:.3g} s "
                     f"from t = {t_first:.2f} s")
    # -- feasibility: one line per kind
    what = []
    if effects and any(effects["cg_offset"]):
        what.append("its CG offset " + "/".join(f"{c * 1e3:.3g}" for c in effects["cg_offset"]) + " mm")
    if effects and effects["motor_fault"]:
        mf = effects["motor_fault"]
        what.append(f"m{mf[0] + 1} at {mf[1] * 100:g} % from {mf[2]:g} s")      # the firmware's m1-m4
    on = f" on this vehicle ({', '.join(what)})" if what else ""
    if plant.motors and (rep["time_saturated_s"] > 0 or rep["max_motor_thrust_N"] > plant.thrust_max
                         or rep["min_motor_thrust_N"] < 0):
        w.append(f"infeasible: the reference needs a motor outside [0, THRUST_MAX = {plant.thrust_max:g} N]{on} for "
                 f"{rep['time_saturated_s']:.3g} s, {rep['time_saturated_scored_s']:.3g} s of it in the scored "
                 f"window (motors {rep['min_motor_thrust_N']:.3g} to {rep['max_motor_thrust_N']:.3g} N; the "
                 "results' 'sat (s)' counts the same condition on the flight's commands)")
    if vehicle is not None and plant.motors:
        # the weight against the most level thrust this vehicle's motors give (a motor fault at its gain, from when
        # it acts)
        gain = list(motor_gain) if motor_gain is not None else [1.0, 1.0, 1.0, 1.0]
        if vehicle.motor_fault:
            gain[vehicle.motor_fault[0]] *= vehicle.motor_fault[1]
        level = level_thrust_max(plant, vehicle.cg_offset, gain)
        weight = plant.mass * plant.g
        rep.update(level_thrust_max_N=level, weight_N=weight)
        if level < weight:
            short = weight - level
            sink = (f"about {math.sqrt(short / plant.drag_k):.2g} m/s, where the drag (30) carries the {1e3 * short:.3g} "
                    "mN short" if plant.drag and plant.drag_k > 0.0 else "ever faster: the plant has no drag")
            w.append(f"infeasible: this vehicle's motors give at most {level:.3f} N with roll and pitch held and no "
                     f"yaw torque{on}, against its weight of {weight:.3f} N: the app gives way in yaw, then "
                     f"descends level, at {sink}")
    tilt = math.radians(rep["max_tilt_deg"])
    if tilt > limits.resolved_tilt():
        w.append(f"infeasible: the reference tilts up to {rep['max_tilt_deg']:.1f} deg, beyond the "
                 f"{'app' if app else 'controller'}'s tilt limit {math.degrees(limits.resolved_tilt()):.1f} deg")
    if rep["max_body_rate_rad_s"] > limits.rate_max:
        w.append(f"infeasible: the reference's body rate reaches {rep['max_body_rate_rad_s']:.3g} rad/s, beyond "
                 f"{limits.rate_max:g} rad/s")
    # -- continuity
    names = ("position", "velocity", "acceleration")
    units = ("m", "m/s", "m/s^2")
    jj = jumps(traj)
    for k in range(3):
        bad = [(j[k], tk) for tk, j in jj if j[k] > JUMP_TOL[k]]
        if not bad:
            continue
        size, tk = max(bad)
        n = len(bad)
        w.append(f"discontinuous: {names[k]} jumps at {n} knot{'s' if n > 1 else ''}, the largest "
                 f"{size:.3g} {units[k]} at t = {tk:.3f} s")
    v0 = float(np.linalg.norm(traj.sample(0.0).vel[0]))
    if v0 > START_SPEED_TOL:
        w.append(f"discontinuous: the reference starts moving ({v0:.3g} m/s at t = 0); the vehicle starts at rest")
    # -- the vehicle's trajectory memory
    p7 = _base_poly7(traj)
    if p7 is not None and p7.durations.size > CF_MAX_PIECES:
        w.append(f"{p7.durations.size} pieces: the Crazyflie's trajectory memory holds {CF_MAX_PIECES} pieces of "
                 "degree 7 (TRAJECTORY_MEMORY_SIZE 4096 bytes, 132 a piece); "
                 f"`flatquat simulate --profile crazyflie --trajectory {getattr(p7, 'source', None) or 'FILE'} "
                 f"--coordinates absolute --write-trajectory OUT.csv --pieces {CF_MAX_PIECES}` refits it (and flies "
                 "it once)")
    # -- yaw in degrees
    t = np.arange(0.0, traj.duration + 0.5 * dt, dt)
    r = traj.sample(t)
    yaw = r.yaw[:, 0]
    if np.max(np.abs(yaw)) > 2 * math.pi and np.ptp(yaw) < 2 * math.pi:
        big = float(yaw[np.argmax(np.abs(yaw))])
        w.append(f"yaw {big:.4g} rad (more than a turn, less than a turn of motion): it looks like degrees; the "
                 f"CSV's yaw is in rad ({big:.4g} deg = {math.radians(big):.4g} rad)")
    # -- the ground
    zmin = float(np.min(r.pos[:, 2]))
    if zmin < -GROUND_TOL:
        t_low = float(t[np.argmin(r.pos[:, 2])])
        w.append(f"below the ground: z = {zmin:.3g} m at t = {t_low:.2f} s (absolute coordinates of another "
                 "origin? --coordinates relative flies it from the hover point)")
    rep.update(pieces=None if p7 is None else int(p7.durations.size), warnings=list(w))
    return Check(w, rep)


def gross_error(m: dict) -> str | None:
    """The failure line of a flight whose RMS position error is gross, else None."""
    e = m.get("rms_pos_err_norm_m")
    if e is None or not math.isfinite(e):
        return None if e is None else "the flight diverged (non-finite state)"
    if e > GROSS_RMS_M:
        return (f"gross tracking error: RMS position error {e:.3g} m > {GROSS_RMS_M} m (the trajectory's warnings "
                "above say why)")
    return None


def check_flight(o, traj: Trajectory | None = None) -> Check:
    """`check_trajectory` of the flight SimOptions `o` describes, as it will be flown: on its plant, and on the
    firmware path on its vehicle with the app's limits there (the app's PARAM writes included)."""
    from flatquat.sim.simulation import build_plant, build_trajectory, build_vehicle
    traj = build_trajectory(o) if traj is None else traj
    plant = build_plant(o)
    if o.vehicle is None:
        return check_trajectory(traj, plant)
    from flatquat.sim import firmware
    v = build_vehicle(o)
    return check_trajectory(traj, plant, vehicle=v, app=firmware.app_limits(v, tuple(o.app_params)),
                            motor_gain=firmware.Draws.of(v, o.seed).motor_gain)
