"""The commander of the simulated Crazyflie: the CRTP setpoints, the held setpoint and its watchdog.

  port 3    legacy setpoint (crtp_commander_rpyt.c): roll, pitch (deg), yaw rate (deg/s, inverted), thrust
            (uint16, locked until a 0, < 1000 -> 0, <= 60000); angle mode for roll and pitch, rate mode for yaw
  port 7    generic setpoints (crtp_commander_generic.c, ch 0): stop, velocity world, z distance, hover, full state
            (crazyswarm's cmdFullState, cflib's send_full_state_setpoint), position, manual; meta command
            notify-setpoint-stop (ch 1) relaxes the priority to the high-level commander

The commander (commander.c) holds the newest setpoint of the highest priority (high-level 1 < CRTP 2); the
supervisor's watchdog (supervisor.c) levels the vehicle when the setpoint is older than 500 ms
(COMMANDER_WDT_TIMEOUT_STABILIZE: x, y disabled, roll and pitch 0, yaw rate 0, z kept) and cuts the motors (the
null setpoint) when older than 2000 ms (COMMANDER_WDT_TIMEOUT_SHUTDOWN). A setpoint is a dict of setpoint_t's
fields (stabilizer_types.h): `mode` (axis -> "abs" or "velocity"; an absent axis disabled), position, velocity,
acceleration, jerk, attitude, attitudeRate, thrust, velocity_body.
"""
from __future__ import annotations

import math
import struct

from flatquat.crazyflie.simserver.crtp_common import Malformed

WDT_STABILIZE_MS, WDT_SHUTDOWN_MS = 500, 2000            # supervisor.c
PRIORITY_DISABLE, PRIORITY_HIGHLEVEL, PRIORITY_CRTP = 0, 1, 2   # commander.h
LEGACY_MIN_THRUST, LEGACY_MAX_THRUST = 1000, 60000     # crtp_commander_rpyt.c


def quat_decompress(comp: int) -> tuple:
    """quatcompress.h quatdecompress: the x, y, z, w quaternion of its 32-bit compression (the index of the largest
    component in the top 2 bits, the other three as 9-bit magnitudes of at most 1/sqrt(2) with a sign bit each,
    from w down to x), in float as there."""
    import numpy as np
    f = np.float32
    mask = (1 << 9) - 1
    i_largest = comp >> 30
    q = [f(0.0)] * 4
    sum_squares = f(0.0)
    for i in (3, 2, 1, 0):
        if i != i_largest:
            mag, neg = comp & mask, (comp >> 9) & 1
            comp >>= 10
            q[i] = f(f(0.70710678118654752440) * f(mag) / f(mask))
            if neg:
                q[i] = -q[i]
            sum_squares = f(sum_squares + q[i] * q[i])
    q[i_largest] = f(np.sqrt(f(1.0) - sum_squares))
    return tuple(float(v) for v in q)


def null_setpoint() -> dict:
    """The null setpoint: every axis disabled, thrust 0 (motors off)."""
    return {"mode": {}, "position": (0.0, 0.0, 0.0), "velocity": (0.0, 0.0, 0.0),
            "acceleration": (0.0, 0.0, 0.0), "jerk": (0.0, 0.0, 0.0), "attitude": (0.0, 0.0, 0.0),
            "attitudeRate": (0.0, 0.0, 0.0), "thrust": 0.0, "velocity_body": False}


class Commander:
    """Ports 3 (`on_legacy`) and 7 (`on_generic`): the held setpoint, its time and priority. A CRTP setpoint
    stops the high-level commander, a notify-setpoint-stop tells it the state; its 100 Hz setpoint comes in by
    `tick_high_level`. The supervisor says when the motors may not run."""

    def __init__(self, veh, supervisor, highlevel):
        self.veh = veh
        self.supervisor = supervisor
        self.highlevel = highlevel
        self.setpoint = null_setpoint()
        self.sp_time_ms = 0
        self.priority = PRIORITY_DISABLE
        self.thrust_locked = True

    def set_setpoint(self, sp: dict, priority: int) -> None:
        """commanderSetSetpoint: accepted at or above the current priority; a CRTP setpoint stops the high-level
        planner."""
        if priority >= self.priority:
            self.setpoint, self.sp_time_ms, self.priority = sp, self.veh.ms, priority
            if priority > PRIORITY_HIGHLEVEL:
                self.highlevel.stop()

    def tick_high_level(self) -> None:
        """The high-level commander's setpoint of this 100 Hz tick, at its priority (none while disabled)."""
        sp = self.highlevel.setpoint()
        if sp is not None:
            self.set_setpoint(sp, PRIORITY_HIGHLEVEL)

    def effective_setpoint(self) -> tuple[dict, str]:
        """The setpoint the stabilizer uses after the supervisor (supervisorOverrideSetpoint)."""
        age = self.veh.ms - self.sp_time_ms
        blocked = self.supervisor.blocked()
        if blocked is not None:
            return null_setpoint(), blocked
        if age > WDT_SHUTDOWN_MS:
            return null_setpoint(), "watchdog-shutdown"
        sp = self.setpoint
        if age > WDT_STABILIZE_MS:
            sp = dict(sp)
            md = dict(sp["mode"])
            md.pop("x", None), md.pop("y", None)
            md.update(roll="abs", pitch="abs", yaw="velocity")
            sp["mode"] = md
            sp["attitude"] = (0.0, 0.0, sp["attitude"][2])
            sp["attitudeRate"] = (0.0, 0.0, 0.0)
            return sp, "watchdog-level"
        return sp, "ok"

    def on_legacy(self, ch, data):
        if ch != 0:
            raise Malformed("legacy setpoint channel")
        roll, pitch, yawrate, thrust = struct.unpack("<fffH", data[:14])
        if len(data) != 14:
            raise Malformed(f"legacy setpoint of {len(data)} bytes (14)")
        if self.priority == PRIORITY_DISABLE:
            self.thrust_locked = True
        if thrust == 0:
            self.thrust_locked = False
        sp = null_setpoint()
        sp["thrust"] = 0.0 if (self.thrust_locked or thrust < LEGACY_MIN_THRUST) else float(min(thrust,
                                                                                                 LEGACY_MAX_THRUST))
        sp["mode"] = {"roll": "abs", "pitch": "abs", "yaw": "velocity"}
        sp["attitude"] = (roll, pitch, 0.0)
        sp["attitudeRate"] = (0.0, 0.0, -yawrate)                         # legacy rate input is inverted
        self.set_setpoint(sp, PRIORITY_CRTP)

    def on_generic(self, ch, data):
        if ch == 1:
            if data[0] == 0 and len(data) == 5:                            # notify setpoint stop
                self.priority = PRIORITY_HIGHLEVEL                         # commanderRelaxPriority
                self.highlevel.tell_state()
                return
            raise Malformed("meta command")
        if ch != 0:
            raise Malformed("generic setpoint channel")
        kind, body = data[0], data[1:]
        sp = null_setpoint()
        if kind == 0:                                                      # stop
            if body:
                raise Malformed("stop setpoint carries no data")
        elif kind in (1, 8):                                               # velocity world (1: legacy yaw sign)
            vx, vy, vz, yr = struct.unpack("<ffff", body)
            sp["mode"] = {"x": "velocity", "y": "velocity", "z": "velocity", "yaw": "velocity"}
            sp["velocity"] = (vx, vy, vz)
            sp["attitudeRate"] = (0.0, 0.0, -yr if kind == 1 else yr)
        elif kind in (2, 9):                                               # z distance
            r, p, yr, z = struct.unpack("<ffff", body)
            sp["mode"] = {"z": "abs", "yaw": "velocity", "roll": "abs", "pitch": "abs"}
            sp["position"] = (0.0, 0.0, z)
            sp["attitude"] = (r, p, 0.0)
            sp["attitudeRate"] = (0.0, 0.0, -yr if kind == 2 else yr)
        elif kind in (5, 10):                                              # hover (body-frame velocity)
            vx, vy, yr, z = struct.unpack("<ffff", body)
            sp["mode"] = {"z": "abs", "yaw": "velocity", "x": "velocity", "y": "velocity"}
            sp["position"] = (0.0, 0.0, z)
            sp["velocity"] = (vx, vy, 0.0)
            sp["attitudeRate"] = (0.0, 0.0, -yr if kind == 5 else yr)
            sp["velocity_body"] = True
        elif kind == 6:                                                    # full state (fullStateDecoder)
            v = struct.unpack("<hhhhhhhhhIhhh", body)
            sp["mode"] = {"x": "abs", "y": "abs", "z": "abs", "quat": "abs"}      # roll, pitch, yaw disabled
            sp["position"] = tuple(x / 1000.0 for x in v[0:3])                   # mm -> m
            sp["velocity"] = tuple(x / 1000.0 for x in v[3:6])                   # mm/s -> m/s
            sp["acceleration"] = tuple(x / 1000.0 for x in v[6:9])               # mm/s^2 -> m/s^2
            sp["attitudeQuaternion"] = quat_decompress(v[9])
            mrad2deg = 180.0 / (math.pi * 1000.0)                                # milliradian/s -> deg/s
            sp["attitudeRate"] = tuple(mrad2deg * x for x in v[10:13])
        elif kind == 7:                                                    # position
            x, y, z, yaw = struct.unpack("<ffff", body)
            sp["mode"] = {"x": "abs", "y": "abs", "z": "abs", "yaw": "abs"}
            sp["position"] = (x, y, z)
            sp["attitude"] = (0.0, 0.0, yaw)
        elif kind == 11:                                                   # manual
            r, p, yr, thrust, rate = struct.unpack("<fffHB", body)
            if rate:
                sp["mode"] = {"roll": "velocity", "pitch": "velocity", "yaw": "velocity"}
                sp["attitudeRate"] = (r, p, yr)
            else:
                sp["mode"] = {"roll": "abs", "pitch": "abs", "yaw": "velocity"}
                sp["attitude"] = (r, p, 0.0)
                sp["attitudeRate"] = (0.0, 0.0, yr)
            sp["thrust"] = float(thrust)
        else:
            raise Malformed(f"generic setpoint type {kind} not served (stop, velocity, z distance, hover, "
                            "full state, position, manual)")
        self.set_setpoint(sp, PRIORITY_CRTP)
