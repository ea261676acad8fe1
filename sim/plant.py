"""The plant from Python: the unit-quaternion helpers of (3) that the Python side builds states and measurements
with, and the C plant (sim/csrc/fqs_plant.h: (29), (30), (3), (10), motors, lag, pushes) stepped one tick at a
time for Python loops that own the rest of the tick (the firmware path's Python engine, sim.firmware_python).
The closed loops themselves run whole in C (sim.cloop, sim.firmware); tests/plant_reference.py is the Python
transcription the C plant is tested against.
"""
from __future__ import annotations

import math

from flatquat.sim.params import PlantParams, Push


def quat_mul(p, q):
    """Hamilton product p (x) q, scalar first (the product of (3))."""
    p0, p1, p2, p3 = p
    q0, q1, q2, q3 = q
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0)


def quat_exp(u):
    """Unit quaternion of the rotation vector u (rad): [cos(|u|/2), sin(|u|/2) u/|u|]."""
    ux, uy, uz = u
    th2 = ux * ux + uy * uy + uz * uz
    if th2 < 1e-12:
        c = 1.0 - th2 / 8.0 + th2 * th2 / 384.0
        s = 0.5 - th2 / 48.0 + th2 * th2 / 3840.0      # sin(th/2)/th
    else:
        th = math.sqrt(th2)
        c = math.cos(0.5 * th)
        s = math.sin(0.5 * th) / th
    return (c, s * ux, s * uy, s * uz)


class Plant:
    """The C plant of `params` and `pushes`; z (13: p m, v m/s, omega rad/s, the applied wrench N, N m) and q (unit,
    scalar first) are passed in and returned as Python sequences."""

    def __init__(self, params: PlantParams, pushes: list[Push] | None = None):
        from flatquat.sim import cloop
        self.p = params
        self.ffi, self.lib = ffi, lib = cloop.load("double")
        self.s = cloop.plant_struct(ffi, params, list(pushes or []))
        self.st = ffi.new("fqs_state_t *")
        self.w = ffi.new("double[4]")
        self.out = ffi.new("double[4]")

    def _set(self, z, q, w_cmd):
        self.st.z, self.st.q = list(z), list(q)
        self.w[0:4] = list(w_cmd)

    def step(self, t, z, q, w_cmd, h):
        """One RK4 step of h seconds with the command w_cmd = (T N, tau N m) held: (z, q) at t + h."""
        self._set(z, q, w_cmd)
        self.lib.fqs_plant_step(self.s, t, self.st, self.w, h)
        return list(self.st.z), tuple(self.st.q)

    def acceleration(self, t, z, q, w_cmd):
        """xi_dd (m/s^2, world) of (29) at this state under w_cmd."""
        self._set(z, q, w_cmd)
        self.lib.fqs_acceleration(self.s, t, self.st, self.w, self.out)
        return [self.out[0], self.out[1], self.out[2]]

    def applied_wrench(self, z, w_cmd):
        """The wrench acting on the body now (after motor limits and lag)."""
        self._set(z, (1.0, 0.0, 0.0, 0.0), w_cmd)
        self.lib.fqs_applied_wrench(self.s, self.st, self.w, self.out)
        return tuple(self.out[0:4])
