"""The offboard position law of `flatquat fly --offboard` (the paper's Section 4.3 set-up; the flight itself:
crazyflie/groundstation.py): the position law (20) and the flat map (16)-(17) through the bindings
(`PositionLaw`), the legacy setpoint it sends (`legacy_setpoint`: the Crazyflie's units and signs, converted in
that one function), the flight plan as one function of time (`_offboard_reference`) and the descent by the same
law (`_offboard_descend`).
"""
from __future__ import annotations

import math

import numpy as np

from flatquat.crazyflie.flightlog import THRUST_MAX_PER_MOTOR

G = 9.81                                # the firmware's GRAVITY_MAGNITUDE
LEGACY_THRUST_MAX = 60000               # crtp_commander_rpyt.c MAX_THRUST
LEGACY_THRUST_MIN = 1000                # below: motors off (crtp_commander_rpyt.c MIN_THRUST)
YAW_GAIN = 2.0                          # 1/s: the yaw-rate command per rad of heading error (offboard)


# ---------------------------------------------------------------------------------------------------------------
# The Crazyflie's conventions, in one place
# ---------------------------------------------------------------------------------------------------------------
def legacy_setpoint(q_ref, thrust_n: float, yaw_now: float, thrust_max_per_motor: float = THRUST_MAX_PER_MOTOR):
    """The legacy setpoint (cflib Commander.send_setpoint(roll, pitch, yawrate, thrust)) for the reference
    attitude q_ref (scalar first, world frame) and the thrust (N), with the vehicle's heading yaw_now (rad).

    * roll, pitch: the Euler angles (11) of q_ref (fq_euler, ZYX), in degrees. cflib puts -pitch on the wire and
      the firmware (crtp_commander_rpyt.c, angle mode) stores it as the legacy setpoint pitch; the app takes
      -pitch of that (fq_app_setpoint.c fqa_manual_tick, legacy sign) and rebuilds the attitude with fqc_quat_from_rpy
      (ZYX, as the firmware's rpy2quat): so cflib's pitch argument is (11)'s pitch, unchanged.
    * yaw rate: the legacy packet carries a yaw rate (deg/s), inverted by the firmware (attitudeRate.yaw = -yaw);
      the heading error wrap(yaw_r - yaw_now) of (11) is turned into a rate YAW_GAIN * error, sent negated.
    * thrust: N -> legacy units, thrust / (4 THRUST_MAX) * 65535 (the app's inverse), at most 60000 (MAX_THRUST);
      at least LEGACY_THRUST_MIN while flying (below it the firmware stops the motors).
    Returns (roll_deg, pitch_deg, yawrate_deg_s, thrust_units)."""
    ffi, lib = _core()
    q = ffi.new("float[4]", [float(x) for x in q_ref])
    rpy = ffi.new("float[3]")
    lib.fq_euler(q, rpy)
    err = math.atan2(math.sin(rpy[2] - yaw_now), math.cos(rpy[2] - yaw_now))
    units = thrust_n / (4.0 * thrust_max_per_motor) * 65535.0
    units = int(min(max(units, LEGACY_THRUST_MIN), LEGACY_THRUST_MAX))
    return math.degrees(rpy[0]), math.degrees(rpy[1]), -math.degrees(YAW_GAIN * err), units


_CORE = None


def _core():
    global _CORE
    if _CORE is None:
        from flatquat.codegen import bindings
        _CORE = bindings.load("float")
    return _CORE


class PositionLaw:
    """(20) and the flat map (16)-(17) through the bindings, with the vehicle's own gains (ctrlFq)."""

    def __init__(self, cf, thrust_max_per_motor):
        ffi, lib = _core()
        self.ffi, self.lib = ffi, lib
        g = lambda n: float(cf.param.get_value(f"ctrlFq.{n}"))   # noqa: E731
        self.kp = ffi.new("float[3]", [g(f"KpXi_{c}") for c in "xyz"])
        self.kd = ffi.new("float[3]", [g(f"KdXi_{c}") for c in "xyz"])
        self.ki = ffi.new("float[3]", [g(f"KiXi_{c}") for c in "xyz"])
        self.int_max = [g(f"iXiMax_{c}") for c in "xyz"]
        self.band = g("iXiBand")
        self.mass = g("mass")
        self.tmax = thrust_max_per_motor
        self.integ = [0.0, 0.0, 0.0]
        self.b = {k: ffi.new("float[3]") for k in ("pe", "ve", "ie", "ar", "ac")}
        self.q = ffi.new("float[4]")
        self.T = ffi.new("float *")

    def step(self, dt, pos, vel, yaw, ref_pos, ref_vel, ref_acc, ref_yaw=0.0):
        b = self.b
        for i in range(3):
            e = ref_pos[i] - pos[i]
            b["pe"][i], b["ve"][i], b["ar"][i] = e, ref_vel[i] - vel[i], ref_acc[i]
            self.integ[i] = min(max(self.integ[i] + dt * min(max(e, -self.band), self.band), -self.int_max[i]),
                                self.int_max[i])
            b["ie"][i] = self.integ[i]
        self.lib.fq_position_law(b["pe"], b["ve"], b["ie"], b["ar"], self.kp, self.kd, self.ki, b["ac"])
        flag = self.lib.fq_flat_map(b["ac"], math.sin(ref_yaw / 2.0), self.mass, G, self.q, self.T)
        return legacy_setpoint(list(self.q), self.T[0], yaw, self.tmax), flag


def _offboard_reference(o, p0):
    """The flight plan as one function of time (s): climb from p0 to the reference's start (a jerk-free degree-7
    piece, as the high-level commander's takeoff), hover, the reference, hover, descend to the ground."""
    from flatquat.crazyflie.simserver import Planner
    from flatquat.trajectories.trajectory import make_trajectory
    traj = make_trajectory(o.scenario, o.period, o.trajectory)
    r0 = traj.sample(np.array([0.0]))
    r1 = traj.sample(np.array([traj.duration]))
    start, end = r0.pos[0], r1.pos[0]
    climb, land = Planner(), Planner()
    climb._one_piece(0.0, o.takeoff_time, [*p0, 0.0], np.zeros(4), np.zeros(4), [*start, 0.0])
    t_ref = o.takeoff_time + o.hover_time
    t_end = t_ref + traj.duration * o.time_scale
    land._one_piece(t_end + o.hover_time, o.land_time, [*end, 0.0], np.zeros(4), np.zeros(4),
                    [end[0], end[1], 0.0, 0.0])
    total = t_end + o.hover_time + o.land_time

    def ref(t):
        if t < t_ref:
            e = climb.eval(min(t, o.takeoff_time))
            return e.pos, e.vel, e.acc, 0.0
        if t < t_end + o.hover_time:
            s = np.array([min((t - t_ref) / o.time_scale, traj.duration)])
            r = traj.sample(s)
            k = 1.0 / o.time_scale
            moving = t < t_end
            return r.pos[0], r.vel[0] * k * moving, r.acc[0] * k * k * moving, float(r.yaw[0, 0])
        e = land.eval(t)
        return e.pos, e.vel, e.acc, 0.0
    return ref, traj, (t_ref, t_end), total


def _offboard_descend(o, rec, law, com):
    """A descent by the same law from where the vehicle is to the ground, over land_time."""
    from flatquat.crazyflie.simserver import Planner
    with rec.cond:
        p = [rec.latest[f"stateEstimate.{c}"] for c in "xyz"]
    pl = Planner()
    pl._one_piece(0.0, o.land_time, [*p, 0.0], np.zeros(4), np.zeros(4), [p[0], p[1], 0.0, 0.0])
    t0 = prev = rec.last_ms
    ts = t0
    while (ts - t0) / 1000.0 < o.land_time + 0.3:
        ts = rec.next_state(ts, check_fence=False)
        with rec.cond:
            st = dict(rec.latest)
        e = pl.eval((ts - t0) / 1000.0)
        (roll, pitch, yr, thrust), _ = law.step((ts - prev) / 1000.0, [st[f"stateEstimate.{c}"] for c in "xyz"],
                                                [st[f"stateEstimate.v{c}"] for c in "xyz"],
                                                math.radians(st["stateEstimate.yaw"]), e.pos, e.vel, e.acc)
        prev = ts
        com.send_setpoint(roll, pitch, yr, thrust)
